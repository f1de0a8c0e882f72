// The route table of the API and its handlers (contract: server/API.md). Nothing here knows
// the HTTP library: requests and responses are the plain structs of server/router.hpp.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <exception>

#include "orchestrator/store/archive.hpp"
#include "orchestrator/views/measured_cf.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/views/fit_view.hpp"
#include "orchestrator/views/json_views.hpp"
#include "server/router.hpp"
#include "orchestrator/util/text.hpp"
#include "openapi_json.hpp"

namespace wetsweep::api_detail {

// ---------------------------------------------------------------------------------------
// Plumbing

const std::string* HttpRequest::header(const std::string& lower_name) const {
    auto it = headers.find(lower_name);
    return it == headers.end() ? nullptr : &it->second;
}

const std::string* HttpRequest::param(const std::string& name) const {
    auto it = query.find(name);
    return it == query.end() ? nullptr : &it->second;
}

HttpResponse error_response(int status, const std::string& code, const std::string& message,
                            const std::string& field) {
    json e = {{"code", code}, {"message", message}};
    if (!field.empty()) e["field"] = field;
    HttpResponse r;
    r.status = status;
    r.body = dump(json{{"error", e}});
    return r;
}

std::string library_error_body(int status) {
    std::string code = "http_" + std::to_string(status), message = "HTTP error " + std::to_string(status);
    switch (status) {
    case 400: code = "bad_request"; message = "the request could not be read as HTTP"; break;
    case 404: code = "not_found"; message = "no such route"; break;
    case 405: code = "method_not_allowed"; message = "method not allowed"; break;
    case 408: code = "timeout"; message = "the request was not received in time"; break;
    case 413: code = "payload_too_large"; message = "the request body is above the size limit"; break;
    case 414: code = "uri_too_long"; message = "the request path is too long"; break;
    case 416: code = "range_not_satisfiable"; message = "the requested range is not satisfiable"; break;
    case 500: code = "internal"; message = "internal error"; break;
    case 503: code = "unavailable"; message = "service unavailable"; break;
    default: break;
    }
    return dump(json{{"error", {{"code", code}, {"message", message}}}});
}

std::unique_ptr<Store> StorePool::acquire() {
    {
        std::lock_guard<std::mutex> lock(mu_);
        if (!free_.empty()) {
            auto s = std::move(free_.back());
            free_.pop_back();
            return s;
        }
    }
    return std::make_unique<Store>(path_, true);
}

void StorePool::release(std::unique_ptr<Store> s) {
    std::lock_guard<std::mutex> lock(mu_);
    if (free_.size() < keep_) free_.push_back(std::move(s));
}

namespace {

using Params = std::map<std::string, std::string>;

// A failure that answers the request: the handler stops with this response.
struct Reply {
    HttpResponse res;
};

[[noreturn]] void fail(int status, const std::string& code, const std::string& message, const std::string& field = "") {
    throw Reply{error_response(status, code, message, field)};
}

HttpResponse json_response(int status, const json& j) {
    HttpResponse r;
    r.status = status;
    r.body = dump(j);
    return r;
}

// A positive decimal id of at most 18 digits (no sign, no leading zero).
std::int64_t parse_id(const std::string& text, const std::string& field, const char* what) {
    const bool ok = !text.empty() && text.size() <= 18 && text[0] != '0' &&
                    std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
    if (!ok) {
        std::string shown = text.substr(0, 40);
        for (char& c : shown)
            if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
        fail(400, "bad_parameter", std::string(what) + " id must be a positive integer, got '" + shown + "'", field);
    }
    return std::stoll(text);
}

long long int_param(const HttpRequest& req, const std::string& name, long long dflt, long long lo, long long hi) {
    const std::string* v = req.param(name);
    if (!v) return dflt;
    const bool digits = !v->empty() && v->size() <= 18 &&
                        std::all_of(v->begin(), v->end(), [](unsigned char c) { return std::isdigit(c) != 0; });
    const long long x = digits ? std::stoll(*v) : -1;
    if (!digits || x < lo || x > hi)
        fail(400, "bad_parameter",
             "'" + name + "' must be an integer from " + std::to_string(lo) + " to " + std::to_string(hi), name);
    return x;
}

bool bool_param(const HttpRequest& req, const std::string& name) {
    const std::string* v = req.param(name);
    if (!v) return false;
    if (*v == "1" || *v == "true") return true;
    if (*v == "0" || *v == "false" || v->empty()) return false;
    fail(400, "bad_parameter", "'" + name + "' must be 0, 1, true or false", name);
}

// Runs fn(store) on a read-only connection of the pool, in one read transaction (one
// snapshot of the database). A connection that saw a store error is closed, not pooled.
template <class F>
auto with_read(Context& ctx, F&& fn) {
    std::unique_ptr<Store> s;
    try {
        s = ctx.reads.acquire();
    } catch (const StoreError& e) {
        fail(503, "store_unavailable", e.what());
    }
    using R = decltype(fn(*s));
    R out{};
    try {
        s->transaction([&] { out = fn(*s); });
    } catch (const StoreError& e) {
        fail(503, "store_unavailable", e.what());
    } catch (...) {  // an answer such as 404: the connection is fine
        ctx.reads.release(std::move(s));
        throw;
    }
    ctx.reads.release(std::move(s));
    return out;
}

// Runs fn(store) on the read-write connection, one request at a time; SQLite's busy timeout
// waits for the daemon's transactions. After a store error the connection is reopened.
template <class F>
void with_write(Context& ctx, F&& fn) {
    std::lock_guard<std::mutex> lock(ctx.write_mu);
    try {
        fn(ctx.writer());
    } catch (const StoreError& e) {
        ctx.drop_writer();
        HttpResponse r = error_response(503, "store_unavailable", e.what());
        r.headers.emplace_back("Retry-After", "1");
        throw Reply{r};
    }
}

// 422 naming every bad field: code invalid_spec for a spec, invalid_body (what: "the body")
// for the body of a change such as PATCH /api/studies/{id}.
HttpResponse spec_errors(const std::vector<FieldError>& errors, const std::string& code = "invalid_spec",
                         const std::string& what = "the spec") {
    json fields = json::array();
    std::string msg = what + " has " + std::to_string(errors.size()) + (errors.size() == 1 ? " error: " : " errors: ");
    for (std::size_t i = 0; i < errors.size(); ++i) {
        fields.push_back({{"field", errors[i].field}, {"reason", errors[i].reason}});
        if (i < 5) msg += (i ? "; '" : "'") + errors[i].field + "': " + errors[i].reason;
    }
    if (errors.size() > 5) msg += "; ...";
    HttpResponse r;
    r.status = 422;
    r.body = dump(json{{"error", {{"code", code}, {"message", msg}, {"fields", fields}}}});
    return r;
}

StudyRow need_study(Store& s, std::int64_t id) {
    auto st = s.study(id);
    if (!st) fail(404, "not_found", "no study " + std::to_string(id), "id");
    return *st;
}

// The point pid; with a study id, it must belong to that study.
PointRow need_point(Store& s, std::int64_t pid, std::int64_t study_id) {
    auto p = s.point(pid);
    if (!p || (study_id > 0 && p->study_id != study_id))
        fail(404, "not_found",
             "no point " + std::to_string(pid) + (study_id > 0 ? " in study " + std::to_string(study_id) : ""), "pid");
    return *p;
}

// ---------------------------------------------------------------------------------------
// Submitting a study

// "malformed JSON: [json.exception.parse_error.101] parse error at ..." ->
// "malformed JSON: parse error at ...".
std::string json_message(const char* what) {
    std::string m = what;
    const std::size_t a = m.find("[json.exception."), b = m.find("] ", a == std::string::npos ? 0 : a);
    if (a != std::string::npos && b != std::string::npos) m.erase(a, b + 2 - a);
    return m;
}

std::string media_type(const std::string& content_type) {
    std::string t = content_type.substr(0, content_type.find(';'));
    t.erase(std::remove_if(t.begin(), t.end(), [](unsigned char c) { return std::isspace(c) != 0; }), t.end());
    std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return t;
}

// The Idempotency-Key header: "" when absent; 1 to 255 visible ASCII characters otherwise.
std::string idempotency_key(const HttpRequest& req) {
    const std::string* k = req.header("idempotency-key");
    if (!k) return "";
    const bool ok = !k->empty() && k->size() <= 255 &&
                    std::all_of(k->begin(), k->end(), [](unsigned char c) { return c > 0x20 && c < 0x7f; });
    if (!ok)
        fail(400, "bad_parameter", "Idempotency-Key must be 1 to 255 visible ASCII characters (no spaces)",
             "Idempotency-Key");
    return *k;
}

// 415 unless the body is sent as `type` (or without a Content-Type); `what` and the curl
// arguments that send it right are in the message.
void require_media_type(const HttpRequest& req, const std::string& type, const std::string& what,
                        const std::string& curl_data) {
    const std::string* ct = req.header("content-type");
    if (!ct) return;
    const std::string t = media_type(*ct);
    if (!t.empty() && t != type)
        fail(415, "unsupported_media_type",
             what + " is sent as " + type + ", not '" + t.substr(0, 80) + "' (curl: -H 'Content-Type: " + type + "' " +
                 curl_data + ")",
             "Content-Type");
}

HttpResponse post_study(Context& ctx, const HttpRequest& req, const Params&) {
    const std::string key = idempotency_key(req);
    require_media_type(req, "application/json", "a study spec", "--data-binary @spec.json");
    const std::size_t limit = std::min(ctx.opt.body_limit, ctx.opt.limits.max_bytes);
    if (req.body.size() > limit)
        fail(413, "payload_too_large",
             "the body has " + std::to_string(req.body.size()) + " bytes, above the limit of " + std::to_string(limit));
    if (req.body.find_first_not_of(" \t\r\n") == std::string::npos)
        fail(400, "malformed_json", "the body is empty: send a study spec (a JSON object)");
    // parse_spec_text checks the nesting depth before parsing, refuses duplicate keys and
    // names every bad field; its "(json)" errors are about the JSON itself.
    SpecParse sp = parse_spec_text(req.body, ctx.opt.limits);
    for (const FieldError& e : sp.errors)
        if (e.field == "(json)") fail(400, "malformed_json", json_message(e.reason.c_str()));
    if (!sp.errors.empty()) return spec_errors(sp.errors);
    if (sp.spec.points.empty()) return spec_errors({{"grid", "the spec has no grid point"}});
    const json j = json::parse(req.body);  // valid: parse_spec_text parsed it
    const std::string spec_json = dump(j);  // keys sorted, no spaces: equal for equal JSON

    // With a key: the lookup and the insert in one write transaction. A key seen before with
    // the same spec answers the study it made (200); with another spec, 422.
    StudyRow row;
    bool replayed = false;
    with_write(ctx, [&](Store& w) {
        w.transaction([&] {
            std::int64_t id = 0;
            if (!key.empty()) {
                if (const auto old = w.study_of_key(key)) {
                    auto s = w.study(*old);
                    if (!s) fail(500, "internal", "Idempotency-Key '" + key + "' names a study that is not stored");
                    if (s->spec_json != spec_json)
                        fail(422, "idempotency_conflict",
                             "Idempotency-Key '" + key + "' was used for study " + std::to_string(s->id) + " ('" +
                                 s->name + "') with another body; a new submission needs a new key",
                             "Idempotency-Key");
                    id = *old;
                    replayed = true;
                }
            }
            if (!replayed) id = w.insert_study(sp.spec, spec_json, key);
            auto s = w.study(id);
            if (!s) fail(500, "internal", "the study was stored but cannot be read back");
            row = *s;
        });
    });
    json out = {{"id", row.id},
                {"name", row.name},
                {"status", to_string(row.status)},
                {"priority", row.priority},
                {"points_total", row.progress.points_total},
                {"links", study_links(row.id, true)}};
    HttpResponse r = json_response(replayed ? 200 : 201, out);
    r.headers.emplace_back("Location", "/api/studies/" + std::to_string(row.id));
    if (replayed) r.headers.emplace_back("Idempotent-Replayed", "true");
    return r;
}

// ---------------------------------------------------------------------------------------
// Importing an archive (orchestrator/store/archive.hpp)

HttpResponse post_import(Context& ctx, const HttpRequest& req, const Params&) {
    require_media_type(req, "application/octet-stream", "an archive", "--data-binary @FILE");
    if (req.body.size() > ctx.opt.import_limit)
        fail(413, "payload_too_large",
             "the body has " + std::to_string(req.body.size()) + " bytes, above the limit of " +
                 std::to_string(ctx.opt.import_limit));
    if (req.body.empty()) fail(400, "empty_body", "the body is empty: send an archive (wetsweep export --archive)");
    ImportCounts n;
    try {
        // Decompressed, parsed and validated before the write lock: a large or hostile archive
        // costs its sender time, not every submission and cancel waiting behind it.
        ArchiveLimits limits;
        limits.max_payload = ctx.opt.import_payload_limit;
        const CheckedArchive archive = check_archive(req.body, limits);
        with_write(ctx, [&](Store& w) { n = import_archive(w, archive); });
    } catch (const ArchiveError& e) {
        static const char* codes[] = {"not_an_archive", "unsupported_archive", "damaged_archive", "conflict",
                                      "needs_base_archive", "invalid_archive", "archive_too_large"};
        const bool store_state = e.kind == ArchiveError::Kind::conflict || e.kind == ArchiveError::Kind::needs_base;
        const int status = store_state ? 409 : e.kind == ArchiveError::Kind::too_large ? 413 : 422;
        fail(status, codes[static_cast<int>(e.kind)], std::string(e.what()) + "; nothing was imported", e.field);
    }
    return json_response(200, json{{"studies", {{"added", n.studies_added}, {"matched", n.studies_matched},
                                                {"updated", n.studies_updated}}},
                                   {"points", {{"added", n.points_added}, {"matched", n.points_matched},
                                               {"updated", n.points_updated}}},
                                   {"runs", {{"added", n.runs_added}, {"completed", n.runs_completed},
                                             {"skipped", n.runs_skipped}, {"continued", n.runs_continued},
                                             {"from_base", n.runs_from_base}}},
                                   {"links_added", n.links_added}});
}

// ---------------------------------------------------------------------------------------
// Studies, points, runs

// Every study, or with ?limit= a page of them: oldest first after the id ?after=, or newest
// first (?order=desc) below the id ?before= (which implies order=desc); "next" is the cursor of
// the following page in the same order (its after= or before=), null on the last one.
HttpResponse list_studies(Context& ctx, const HttpRequest& req, const Params&) {
    const std::string* order = req.param("order");
    if (order && *order != "asc" && *order != "desc")
        fail(400, "bad_parameter", "'order' must be asc or desc", "order");
    const bool has_before = req.param("before") != nullptr, has_after = req.param("after") != nullptr;
    if (has_before && has_after)
        fail(400, "bad_parameter",
             "'before' and 'after' cannot be used together: after= pages oldest first, before= newest first", "before");
    const bool desc = has_before || (order && *order == "desc");
    if (has_before && order && *order == "asc")
        fail(400, "bad_parameter", "'before' pages newest first: it cannot be used with order=asc", "order");
    if (has_after && desc)
        fail(400, "bad_parameter", "'after' pages oldest first: with order=desc, page with before=", "after");
    constexpr long long kMaxId = 999999999999999999LL;
    const long long after = int_param(req, "after", 0, 0, kMaxId);
    const long long before = int_param(req, "before", kMaxId, 1, kMaxId);
    const int limit = req.param("limit") ? static_cast<int>(int_param(req, "limit", 100, 1, 1000)) : 0;
    return json_response(200, with_read(ctx, [&](Store& s) {
        json list = json::array();
        const int ask = limit > 0 ? limit + 1 : -1;
        const std::vector<StudyRow> rows = desc ? s.studies_before(before, ask) : s.studies(after, ask);
        const bool more = limit > 0 && static_cast<int>(rows.size()) > limit;
        const int workers = ctx.daemon_gauges().workers;
        for (std::size_t i = 0; i < rows.size() && (limit == 0 || static_cast<int>(i) < limit); ++i)
            list.push_back(study_summary(rows[i], workers));
        json next = more ? json(rows[static_cast<std::size_t>(limit) - 1].id) : json(nullptr);
        return json{{"studies", std::move(list)}, {"next", std::move(next)}};
    }));
}

HttpResponse get_study(Context& ctx, const HttpRequest&, const Params& p) {
    const std::int64_t id = parse_id(p.at("id"), "id", "study");
    const int workers = ctx.daemon_gauges().workers;
    return json_response(200, with_read(ctx, [&](Store& s) { return study_detail(need_study(s, id), workers); }));
}

HttpResponse delete_study(Context& ctx, const HttpRequest&, const Params& p) {
    const std::int64_t id = parse_id(p.at("id"), "id", "study");
    json out;
    with_write(ctx, [&](Store& w) {
        // One write transaction: the check and the cancel see the same state.
        w.transaction([&] {
            const StudyRow st = need_study(w, id);
            if (st.status == WorkStatus::Complete || st.status == WorkStatus::Failed)
                fail(409, "conflict",
                     "study " + std::to_string(id) + " is already " + to_string(st.status) + ": there is nothing to cancel");
            if (st.status != WorkStatus::Canceled) w.cancel_study(id, "canceled through the API");
            out = study_detail(need_study(w, id), ctx.daemon_gauges().workers);
        });
    });
    return json_response(202, out);
}

// Failed runs and points of a study go again (Store::retry_failed): for after an infrastructure
// failure is mended. Nothing to retry is not an error (the counts say 0): a client may retry
// blindly. A canceled study stays canceled.
HttpResponse retry_study(Context& ctx, const HttpRequest& req, const Params& p) {
    const std::int64_t id = parse_id(p.at("id"), "id", "study");
    if (req.body.find_first_not_of(" \t\r\n") != std::string::npos)
        fail(400, "unexpected_body", "a retry takes no body: POST /api/studies/" + std::to_string(id) + "/retry alone");
    json out;
    with_write(ctx, [&](Store& w) {
        w.transaction([&] {
            const RetryCounts r = w.retry_failed(id);
            if (!r.found) need_study(w, id);  // the 404
            if (r.was == WorkStatus::Canceled)
                fail(409, "conflict",
                     "study " + std::to_string(id) +
                         " is canceled, which is final: submit its spec again (its finished runs are reused)");
            out = study_detail(need_study(w, id), ctx.daemon_gauges().workers);
            out["retried"] = {{"was", to_string(r.was)}, {"runs_requeued", r.runs_requeued}, {"points_reopened", r.points_reopened}};
        });
    });
    return json_response(200, out);
}

// Changes a study's priority while it runs: the body {"priority": N}, read as the spec reads
// its priority. The spec stored with the study keeps the priority it was submitted with.
HttpResponse patch_study(Context& ctx, const HttpRequest& req, const Params& p) {
    const std::int64_t id = parse_id(p.at("id"), "id", "study");
    const std::string example = "{\"priority\": 50}";
    require_media_type(req, "application/json", "a change of a study", "--data '" + example + "'");
    // A change is a few bytes; the cap also bounds the nesting the JSON parser may meet.
    constexpr std::size_t kMaxBytes = 4096;
    if (req.body.size() > kMaxBytes)
        fail(413, "payload_too_large",
             "the body has " + std::to_string(req.body.size()) + " bytes, above the limit of " +
                 std::to_string(kMaxBytes) + " for a change of a study");
    if (req.body.find_first_not_of(" \t\r\n") == std::string::npos)
        fail(400, "malformed_json", "the body is empty: send a JSON object such as " + example);
    // Read as a spec is: a duplicate key is refused (the JSON library would keep the last).
    SpecLimits limits;
    limits.max_bytes = kMaxBytes;
    limits.max_depth = 8;
    json j;
    std::vector<FieldError> errors = parse_json_text(req.body, limits, j);
    for (const FieldError& e : errors)
        if (e.field == "(json)") fail(400, "malformed_json", json_message(e.reason.c_str()));
    if (!j.is_object())
        fail(400, "malformed_json",
             "the body must be a JSON object such as " + example + ", got " + std::string(j.type_name()));
    int priority = 0;
    for (auto it = j.begin(); it != j.end(); ++it)
        if (it.key() != "priority")
            errors.push_back({it.key().substr(0, 100), "unknown key (only priority can be changed)"});
    if (!j.contains("priority")) errors.push_back({"priority", "is required"});
    else read_priority(j["priority"], priority, errors);
    if (!errors.empty()) return spec_errors(errors, "invalid_body", "the body");

    json out;
    with_write(ctx, [&](Store& w) {
        w.transaction([&] {  // the answer shows the state the change left
            const PriorityChange r = w.set_study_priority(id, priority);
            if (!r.found) need_study(w, id);  // the 404
            if (r.refused)
                fail(409, "conflict",
                     "study " + std::to_string(id) + " is " + to_string(r.status) +
                         ": it has no run left to schedule, so its priority cannot change");
            out = study_detail(need_study(w, id), ctx.daemon_gauges().workers);
        });
    });
    return json_response(200, out);
}

HttpResponse get_points(Context& ctx, const HttpRequest&, const Params& p) {
    const std::int64_t id = parse_id(p.at("id"), "id", "study");
    return json_response(200, with_read(ctx, [&](Store& s) {
        need_study(s, id);
        json list = json::array();
        for (const PointRow& pt : s.points(id)) {
            list.push_back(point_view(pt));
            list.back()["ceiling"] = point_ceiling_view(pt, s.point_runs(pt.id));
        }
        return json{{"study_id", id}, {"points", std::move(list)}};
    }));
}

std::int64_t study_param(const Params& p) {
    auto it = p.find("id");
    return it == p.end() ? 0 : parse_id(it->second, "id", "study");
}

HttpResponse get_point(Context& ctx, const HttpRequest&, const Params& p) {
    const std::int64_t id = study_param(p);
    const std::int64_t pid = parse_id(p.at("pid"), "pid", "point");
    return json_response(200, with_read(ctx, [&](Store& s) {
        if (id > 0) need_study(s, id);
        const PointRow pt = need_point(s, pid, id);
        return point_detail(pt, s.point_runs(pid));
    }));
}

HttpResponse get_point_runs(Context& ctx, const HttpRequest&, const Params& p) {
    const std::int64_t id = study_param(p);
    const std::int64_t pid = parse_id(p.at("pid"), "pid", "point");
    return json_response(200, with_read(ctx, [&](Store& s) {
        if (id > 0) need_study(s, id);
        const PointRow pt = need_point(s, pid, id);
        json list = json::array();
        for (const RunRow& r : s.point_runs(pid)) list.push_back(run_view(r, false, false));
        return json{{"study_id", pt.study_id}, {"point_id", pid}, {"runs", std::move(list)}};
    }));
}

HttpResponse get_run(Context& ctx, const HttpRequest& req, const Params& p) {
    const std::int64_t rid = parse_id(p.at("rid"), "rid", "run");
    const bool series = bool_param(req, "series");
    return json_response(200, with_read(ctx, [&](Store& s) {
        auto r = s.run(rid, series);
        if (!r) fail(404, "not_found", "no run " + std::to_string(rid), "rid");
        return run_view(*r, true, series);
    }));
}

// ---------------------------------------------------------------------------------------
// Fits, exports, events

HttpResponse fit_of(Context& ctx, const std::vector<std::int64_t>& ids) {
    std::vector<double> C_f;
    const auto points = with_read(ctx, [&](Store& s) {
        std::vector<PointRow> all;
        C_f.clear();
        for (std::int64_t id : ids) {
            need_study(s, id);
            for (PointRow& pt : s.points(id)) {
                C_f.push_back(measured_C_f(s.point_runs(pt.id), pt.F_ex).C_f);
                all.push_back(std::move(pt));
            }
        }
        return all;
    });
    std::string why;
    FitSelection selection;
    json fit = collapse_fit(points, C_f, selection, why);
    if (fit.is_null()) fail(404, "no_fit", why);
    // The report as orchestrator/measure/fit_json.hpp writes it, with what it was made from beside it.
    fit["studies"] = ids;
    fit["points"] = points.size();
    fit["points_distinct"] = selection.distinct;
    fit["points_bracketed"] = selection.points.size();  // kept for old clients: = points_given
    return json_response(200, fit);
}

HttpResponse study_fit(Context& ctx, const HttpRequest&, const Params& p) {
    return fit_of(ctx, {parse_id(p.at("id"), "id", "study")});
}

HttpResponse multi_fit(Context& ctx, const HttpRequest& req, const Params&) {
    const std::string* v = req.param("studies");
    if (!v || v->empty())
        fail(400, "bad_parameter", "'studies' must list the study ids, e.g. ?studies=1,2,3", "studies");
    std::vector<std::int64_t> ids;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = v->find(',', start);
        const std::string item = v->substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        const bool ok = !item.empty() && item.size() <= 18 && item[0] != '0' &&
                        std::all_of(item.begin(), item.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
        if (!ok) fail(400, "bad_parameter", "'studies' must be a comma-separated list of study ids, e.g. 1,2,3", "studies");
        const std::int64_t id = std::stoll(item);
        if (std::find(ids.begin(), ids.end(), id) == ids.end()) ids.push_back(id);
        if (ids.size() > 100) fail(400, "bad_parameter", "'studies' lists more than 100 studies", "studies");
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return fit_of(ctx, ids);
}

HttpResponse export_csv(Context& ctx, const HttpRequest& req, const Params& p) {
    const std::int64_t id = parse_id(p.at("id"), "id", "study");
    const std::string* k = req.param("kind");
    const std::string kind = k ? *k : "points";
    if (kind != "points" && kind != "runs") fail(400, "bad_parameter", "'kind' must be points or runs", "kind");
    HttpResponse r;
    r.body = with_read(ctx, [&](Store& s) {
        need_study(s, id);
        std::vector<PointRow> pts = s.points(id);
        if (kind == "points") {
            std::vector<std::pair<PointRow, std::vector<RunRow>>> with_runs;
            for (PointRow& pt : pts) with_runs.emplace_back(pt, s.point_runs(pt.id));
            return points_csv(with_runs);
        }
        std::vector<std::pair<std::int64_t, std::vector<RunRow>>> runs;
        for (const PointRow& pt : pts) runs.emplace_back(pt.id, s.point_runs(pt.id));
        return runs_csv(runs);
    });
    r.content_type = "text/csv; charset=utf-8";
    r.headers.emplace_back("Content-Disposition",
                           "attachment; filename=\"study-" + std::to_string(id) + "-" + kind + ".csv\"");
    return r;
}

HttpResponse get_events(Context& ctx, const HttpRequest& req, const Params&) {
    const long long after = int_param(req, "after", 0, 0, 999999999999999999LL);
    const int limit = static_cast<int>(int_param(req, "limit", 100, 1, 1000));
    const std::int64_t run = req.param("run") ? parse_id(*req.param("run"), "run", "run") : 0;
    return json_response(200, with_read(ctx, [&](Store& s) {
        json list = json::array();
        std::int64_t next = after;
        for (const EventRow& e : s.events(after, limit, run)) {
            list.push_back(event_view(e));
            next = std::max(next, e.id);
        }
        return json{{"events", std::move(list)}, {"next_after", next}};
    }));
}

// ---------------------------------------------------------------------------------------
// Health and metrics

HttpResponse healthz(Context& ctx, const HttpRequest&, const Params&) {
    json db = {{"path", ctx.opt.db_path}, {"ok", true}};
    int status = 200;
    try {
        auto s = ctx.reads.acquire();
        s->run_counts();
        ctx.reads.release(std::move(s));
    } catch (const std::exception& e) {
        db["ok"] = false;
        db["error"] = e.what();
        status = 503;
    }
    const DaemonGauges g = ctx.daemon_gauges();
    return json_response(status, json{{"status", status == 200 ? "ok" : "error"},
                                      {"version", WETSWEEP_VERSION},
                                      {"db", db},
                                      {"executor", g.executor.empty() ? json(nullptr) : json(g.executor)}});
}

HttpResponse metrics(Context& ctx, const HttpRequest&, const Params&) {
    HttpResponse r;
    r.body = with_read(ctx, [&](Store& s) { return metrics_text(ctx, s); });
    r.content_type = "text/plain; version=0.0.4; charset=utf-8";
    return r;
}

// The OpenAPI document of this table (server/openapi.json), as compiled in.
HttpResponse openapi(Context&, const HttpRequest&, const Params&) {
    HttpResponse r;
    r.body = kOpenApiJson;
    return r;
}

// ---------------------------------------------------------------------------------------
// The table (each route is in server/openapi.json too; tests/server/openapi_test.sh compares them)

using Handler = HttpResponse (*)(Context&, const HttpRequest&, const Params&);

struct Route {
    const char* pattern;
    std::vector<std::pair<const char*, Handler>> methods;
    bool takes_no_body = false;  // its POST is a bare action
};

const std::vector<Route>& routes() {
    static const std::vector<Route> table = {
        {"/api/studies", {{"GET", list_studies}, {"POST", post_study}}},
        {"/api/studies/{id}", {{"GET", get_study}, {"PATCH", patch_study}, {"DELETE", delete_study}}},
        {"/api/studies/{id}/points", {{"GET", get_points}}},
        {"/api/studies/{id}/points/{pid}", {{"GET", get_point}}},
        {"/api/studies/{id}/points/{pid}/runs", {{"GET", get_point_runs}}},
        {"/api/studies/{id}/retry", {{"POST", retry_study}}, true},
        {"/api/studies/{id}/fit", {{"GET", study_fit}}},
        {"/api/studies/{id}/export.csv", {{"GET", export_csv}}},
        {"/api/points/{pid}", {{"GET", get_point}}},
        {"/api/points/{pid}/runs", {{"GET", get_point_runs}}},
        {"/api/runs/{rid}", {{"GET", get_run}}},
        {"/api/fit", {{"GET", multi_fit}}},
        {"/api/import", {{"POST", post_import}}},
        {"/api/events", {{"GET", get_events}}},
        {"/api/openapi.json", {{"GET", openapi}}},
        {"/healthz", {{"GET", healthz}}},
        {"/metrics", {{"GET", metrics}}},
    };
    return table;
}

std::vector<std::string> split(const std::string& path) {
    std::vector<std::string> out;
    std::size_t start = 1;  // path starts with '/'
    while (start <= path.size()) {
        const std::size_t slash = path.find('/', start);
        out.push_back(path.substr(start, slash == std::string::npos ? std::string::npos : slash - start));
        if (slash == std::string::npos) break;
        start = slash + 1;
    }
    return out;
}

// One trailing slash is forgiven ("/api/studies/" is "/api/studies").
std::string normalized(const std::string& path) {
    if (path.size() > 1 && path.back() == '/') return path.substr(0, path.size() - 1);
    return path;
}

const Route* match(const std::string& raw_path, Params& params) {
    const std::string path = normalized(raw_path);
    if (path.empty() || path[0] != '/') return nullptr;
    const std::vector<std::string> segs = split(path);
    for (const Route& r : routes()) {
        const std::vector<std::string> pat = split(r.pattern);
        if (pat.size() != segs.size()) continue;
        Params got;
        bool ok = true;
        for (std::size_t i = 0; ok && i < pat.size(); ++i) {
            if (pat[i].size() > 2 && pat[i].front() == '{') got[pat[i].substr(1, pat[i].size() - 2)] = segs[i];
            else ok = pat[i] == segs[i];
        }
        if (ok) {
            params = std::move(got);
            return &r;
        }
    }
    return nullptr;
}

// Paths the web page's files may never shadow.
bool reserved(const std::string& path) {
    auto under = [&](const char* p) {
        const std::size_t n = std::strlen(p);
        return path.compare(0, n, p) == 0 && (path.size() == n || path[n] == '/');
    };
    return under("/api") || under("/healthz") || under("/metrics");
}

// The file a static path asks for, relative to the web directory; "" if not a static path.
std::string static_relative(const std::string& path) {
    if (path.empty() || path[0] != '/' || reserved(path)) return "";
    if (path == "/" || path == "/web" || path == "/web/" || path == "/index.html") return "index.html";
    if (path.compare(0, 5, "/web/") == 0) return path.substr(5);
    return path.substr(1);
}

std::string allow_header(const Route& r) {
    std::string allow;
    for (const auto& [m, h] : r.methods) {
        allow += (allow.empty() ? "" : ", ") + std::string(m);
        if (std::strcmp(m, "GET") == 0) allow += ", HEAD";
    }
    return allow + ", OPTIONS";
}

// Token comparison in time independent of where the strings differ (the length may show).
bool same_token(const std::string& a, const std::string& b) {
    if (a.size() != b.size()) return false;
    unsigned char diff = 0;
    for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
    return diff == 0;
}


bool cookie_token(const HttpRequest& req, const std::string& token) {
    for (auto [it, end] = req.headers.equal_range("cookie"); it != end; ++it) {
        const std::string& c = it->second;
        std::size_t start = 0;
        while (start < c.size()) {
            const std::size_t semi = c.find(';', start);
            const std::string item = trim(c.substr(start, semi == std::string::npos ? std::string::npos : semi - start), " \t");
            const std::size_t eq = item.find('=');
            if (eq != std::string::npos && item.substr(0, eq) == "wetsweep_token" && same_token(item.substr(eq + 1), token))
                return true;
            if (semi == std::string::npos) break;
            start = semi + 1;
        }
    }
    return false;
}

// A token a browser can keep in a cookie (RFC 6265 cookie-octets).
bool cookie_safe(const std::string& t) {
    return std::all_of(t.begin(), t.end(), [](unsigned char c) {
        return c > 0x20 && c < 0x7f && c != '"' && c != ',' && c != ';' && c != '\\';
    });
}

// The answer for the path (and query) from the cache when it is fresh, else computed and,
// if 200, kept. The generation is read before computing, so an answer computed across a write
// is never kept as fresh.
template <class F>
HttpResponse cached(Context& ctx, const HttpRequest& req, F&& compute) {
    if (!(ctx.opt.cache_s > 0)) return compute();
    std::string key = req.path;
    for (const auto& [k, v] : req.query)
        if (k != "token") key += "\n" + k + "=" + v;
    const auto now = std::chrono::steady_clock::now();
    const std::uint64_t gen = ctx.generation.load();
    const auto ttl = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(ctx.opt.cache_s));
    {
        std::lock_guard<std::mutex> lock(ctx.cache_mu);
        auto it = ctx.cache.find(key);
        if (it != ctx.cache.end() && it->second.generation == gen && now - it->second.at < ttl) return it->second.res;
    }
    HttpResponse res = compute();
    if (res.status == 200) {
        std::lock_guard<std::mutex> lock(ctx.cache_mu);
        if (ctx.cache.size() >= 1000) ctx.cache.clear();  // bounded: at most 1000 answers
        ctx.cache[key] = Context::Cached{now, gen, res};
    }
    return res;
}

enum class Auth { ok, ok_set_cookie, refused };

Auth authenticate(const Context& ctx, const HttpRequest& req) {
    const std::string& token = ctx.opt.token;
    if (token.empty()) return Auth::ok;
    if (const std::string* h = req.header("authorization")) {
        const std::string v = trim(*h, " \t");  // only spaces and tabs around a header value (RFC 9110)
        if (v.size() > 7 && (v.compare(0, 7, "Bearer ") == 0 || v.compare(0, 7, "bearer ") == 0) &&
            same_token(trim(v.substr(7)), token))
            return Auth::ok;
    }
    if (cookie_token(req, token)) return Auth::ok;
    if (req.method == "GET" || req.method == "HEAD")
        if (const std::string* t = req.param("token"); t && same_token(*t, token)) return Auth::ok_set_cookie;
    return Auth::refused;
}

HttpResponse answer(Context& ctx, const HttpRequest& req) {
    const Auth auth = authenticate(ctx, req);
    if (auth == Auth::refused) {
        HttpResponse r = error_response(
            401, "unauthorized",
            req.header("authorization") ? "wrong token" : "a token is required: send Authorization: Bearer TOKEN",
            "Authorization");
        r.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"wetsweep\"");
        return r;
    }
    HttpResponse res = [&] {
        const bool get = req.method == "GET" || req.method == "HEAD";
        Params params;
        if (const Route* r = match(req.path, params)) {
            if (req.method == "OPTIONS") {
                HttpResponse o;
                o.status = 204;
                o.content_type.clear();
                o.headers.emplace_back("Allow", allow_header(*r));
                return o;
            }
            for (const auto& [m, h] : r->methods) {
                if (req.method == m || (get && std::strcmp(m, "GET") == 0)) {
                    if (get && (r->pattern == std::string("/api/studies") ||
                                r->pattern == std::string("/api/studies/{id}")))
                        return cached(ctx, req, [&] { return h(ctx, req, params); });
                    HttpResponse res = h(ctx, req, params);
                    if (!get) ++ctx.generation;  // a write: cached answers are stale
                    return res;
                }
            }
            HttpResponse e = error_response(405, "method_not_allowed",
                                            req.method + " is not allowed on " + r->pattern + " (allowed: " +
                                                allow_header(*r) + ")");
            e.headers.emplace_back("Allow", allow_header(*r));
            return e;
        }
        const std::string rel = static_relative(req.path);
        if (rel.empty()) return error_response(404, "not_found", "no such route (the API is under /api/)");
        if (req.method == "OPTIONS") {
            HttpResponse o;
            o.status = 204;
            o.content_type.clear();
            o.headers.emplace_back("Allow", "GET, HEAD, OPTIONS");
            return o;
        }
        if (!get) {
            HttpResponse e = error_response(405, "method_not_allowed", req.method + " is not allowed on a file of the web page");
            e.headers.emplace_back("Allow", "GET, HEAD, OPTIONS");
            return e;
        }
        return static_file(ctx.opt.web_dir, rel);
    }();
    if (auth == Auth::ok_set_cookie && cookie_safe(ctx.opt.token))
        res.headers.emplace_back("Set-Cookie", "wetsweep_token=" + ctx.opt.token + "; HttpOnly; SameSite=Strict; Path=/");
    return res;
}

}  // namespace

bool authorized(const Context& ctx, const HttpRequest& req) { return authenticate(ctx, req) != Auth::refused; }

std::string route_pattern(const std::string& path) {
    Params params;
    if (const Route* r = match(path, params)) return r->pattern;
    const std::string rel = static_relative(path);
    if (rel.empty()) return "unmatched";
    return normalized(path) == "/" ? "/" : "/web/{path}";
}

bool route_takes_no_body(const std::string& path) {
    Params params;
    const Route* r = match(path, params);
    return r && r->takes_no_body;
}

HttpResponse dispatch(Context& ctx, const HttpRequest& req) {
    try {
        return answer(ctx, req);
    } catch (const Reply& r) {
        return r.res;
    } catch (const StoreError& e) {
        HttpResponse r = error_response(503, "store_unavailable", e.what());
        r.headers.emplace_back("Retry-After", "1");
        return r;
    } catch (const std::exception& e) {
        return error_response(500, "internal", e.what());
    } catch (...) {
        return error_response(500, "internal", "unknown error");
    }
}

}  // namespace wetsweep::api_detail
