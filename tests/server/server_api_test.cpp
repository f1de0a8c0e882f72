// The HTTP/JSON API (server/API.md) against a real ApiServer on a free port and a temporary
// database: happy paths, and bad input of every kind answered with the right 4xx, a JSON error
// naming what is wrong, and nothing stored.
#include <httplib.h>  // Debian's build options come from pkg-config (PkgConfig::HTTPLIB)

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sqlite3.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/report/report_model.hpp"
#include "orchestrator/store/archive.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/store.hpp"
#include "server/api.hpp"
#include "orchestrator/measure/fit_json.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using wetsweep::ApiOptions;
using wetsweep::ApiServer;
using wetsweep::DaemonGauges;
using wetsweep::Store;

namespace {

const char* kSpec = R"({
  "name": "api-test",
  "description": "two points",
  "grid": {"L": 6, "h": [2, 3], "E_cb": 0.375, "s_cb": 0.0625},
  "protocol": {"t_max": 60, "tolerance": 0.1, "batch": 2, "seed": 7, "cpu_budget_s": 0, "max_runs": 40}
})";

// Ends every point of a study with `status` (F_ex 1.2 [1.1, 1.3]); the study's new status.
std::string finish_every_point(Store& s, std::int64_t study, const std::string& status) {
    wetsweep::PointUpdate u;
    u.status = wetsweep::parse_work_status(status);
    u.F_ex = 1.2;
    u.lo = 1.1;
    u.hi = 1.3;
    for (const auto& p : s.points(study)) s.update_point(p.id, u);
    return wetsweep::to_string(s.refresh_study(study));
}

fs::path fresh_dir(const std::string& tag) {
    std::random_device rd;
    const fs::path d = fs::temp_directory_path() / ("wetsweep-api-" + tag + "-" + std::to_string(::getpid()) + "-" +
                                                    std::to_string(rd()));
    fs::create_directories(d);
    return d;
}

// A raw HTTP exchange, for what a well-behaved client would not send.
struct RawAnswer {
    int status = 0;
    std::string head, body;
};

RawAnswer raw_request(int port, const std::string& text) {
    RawAnswer a;
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
        ::close(fd);
        return a;
    }
    timeval tv{5, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    std::size_t sent = 0;
    while (sent < text.size()) {
        const ssize_t n = ::send(fd, text.data() + sent, text.size() - sent, MSG_NOSIGNAL);
        if (n <= 0) break;
        sent += static_cast<std::size_t>(n);
    }
    // Reads up to the end of the answer (its Content-Length), or until the server closes.
    std::string all;
    char buf[4096];
    while (true) {
        const std::size_t end = all.find("\r\n\r\n");
        if (end != std::string::npos) {
            std::string head = all.substr(0, end);
            for (char& c : head) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
            const std::size_t cl = head.find("content-length:");
            if (cl != std::string::npos && all.size() >= end + 4 + std::stoul(head.substr(cl + 15))) break;
        }
        const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
        if (n <= 0) break;
        all.append(buf, static_cast<std::size_t>(n));
    }
    ::close(fd);
    const std::size_t sp = all.find(' ');
    if (sp != std::string::npos) a.status = std::atoi(all.c_str() + sp + 1);
    const std::size_t end = all.find("\r\n\r\n");
    a.head = all.substr(0, end);
    if (end != std::string::npos) a.body = all.substr(end + 4);
    return a;
}

RawAnswer raw_get(int port, const std::string& target) {
    return raw_request(port, "GET " + target + " HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n");
}

class ApiTest : public ::testing::Test {
protected:
    fs::path dir;
    std::string db;
    std::unique_ptr<ApiServer> server;
    std::unique_ptr<httplib::Client> cli;
    std::atomic<int> gauge_calls{0};

    void SetUp() override {
        dir = fresh_dir("t");
        db = (dir / "w.db").string();
    }
    void TearDown() override {
        cli.reset();
        server.reset();
        std::error_code ec;
        fs::remove_all(dir, ec);
    }

    void start(ApiOptions o = {}) {
        o.db_path = db;
        o.port = 0;
        server = std::make_unique<ApiServer>(o, [this] {
            ++gauge_calls;
            DaemonGauges g;
            g.workers = 2;
            g.workers_busy = 1;
            g.queue_depth = 5;
            g.executor = "local";
            return g;
        });
        server->start();
        cli = std::make_unique<httplib::Client>("127.0.0.1", server->port());
        cli->set_read_timeout(10, 0);
    }

    static json body_of(const httplib::Result& r) {
        EXPECT_TRUE(r) << "no answer";
        if (!r) return nullptr;
        return json::parse(r->body, nullptr, false);
    }

    // The response is the JSON error {"error": {"code": code, "message": "...", ...}}.
    static json expect_error(const httplib::Result& r, int status, const std::string& code) {
        EXPECT_TRUE(r) << "no answer";
        if (!r) return nullptr;
        EXPECT_EQ(r->status, status) << r->body;
        EXPECT_EQ(r->get_header_value("Content-Type"), "application/json") << r->body;
        json j = json::parse(r->body, nullptr, false);
        EXPECT_TRUE(j.is_object() && j.contains("error")) << r->body;
        if (!j.is_object() || !j.contains("error")) return nullptr;
        EXPECT_EQ(j["error"]["code"], code) << r->body;
        EXPECT_TRUE(j["error"]["message"].is_string() && !j["error"]["message"].get<std::string>().empty());
        return j["error"];
    }

    httplib::Result post_spec(const std::string& body, const std::string& type = "application/json") {
        return cli->Post("/api/studies", body, type.c_str());
    }

    std::int64_t submit() {
        auto r = post_spec(kSpec);
        EXPECT_TRUE(r);
        if (!r) return 0;
        EXPECT_EQ(r->status, 201) << r->body;
        return body_of(r).value("id", std::int64_t{0});
    }

    // Nothing at all stored: no study, no point, no event.
    void expect_nothing_stored() {
        Store s(db, true);
        EXPECT_TRUE(s.studies().empty());
        EXPECT_TRUE(s.events(0, 10).empty());
    }
};

// ---------------------------------------------------------------------------------------
// Happy paths

TEST_F(ApiTest, SubmitListGetPointsCancel) {
    start();
    auto r = post_spec(kSpec);
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 201) << r->body;
    json created = json::parse(r->body);
    const std::int64_t id = created["id"];
    EXPECT_GT(id, 0);
    EXPECT_EQ(r->get_header_value("Location"), "/api/studies/" + std::to_string(id));
    EXPECT_EQ(created["status"], "queued");
    EXPECT_EQ(created["name"], "api-test");
    EXPECT_EQ(created["points_total"], 2);
    EXPECT_EQ(created["links"]["self"], "/api/studies/" + std::to_string(id));

    json list = body_of(cli->Get("/api/studies"));
    ASSERT_EQ(list["studies"].size(), 1u);
    EXPECT_EQ(list["studies"][0]["id"], id);
    EXPECT_EQ(list["studies"][0]["status"], "queued");
    EXPECT_EQ(list["studies"][0]["priority"], 1);
    EXPECT_EQ(list["studies"][0]["progress"]["points_total"], 2);
    EXPECT_TRUE(list["studies"][0]["progress"]["remaining_s"].is_null());

    json st = body_of(cli->Get("/api/studies/" + std::to_string(id)));
    EXPECT_EQ(st["spec"]["name"], "api-test");
    EXPECT_EQ(st["description"], "two points");
    EXPECT_EQ(st["progress"]["points_done"], 0);
    EXPECT_TRUE(st["created_at"].is_string());
    EXPECT_EQ(st["created_at"].get<std::string>().back(), 'Z');
    EXPECT_GT(st["created_at_unix"].get<double>(), 1.6e9);
    EXPECT_TRUE(st["finished_at"].is_null());
    EXPECT_EQ(st["links"]["points"], "/api/studies/" + std::to_string(id) + "/points");

    json pts = body_of(cli->Get("/api/studies/" + std::to_string(id) + "/points"));
    ASSERT_EQ(pts["points"].size(), 2u);
    const json& p0 = pts["points"][0];
    EXPECT_EQ(p0["L"], 6);
    EXPECT_EQ(p0["h"], 2);
    EXPECT_EQ(p0["E_cb"], 0.375);
    EXPECT_EQ(p0["s_cb"], 0.0625);
    EXPECT_GT(p0["N"].get<int>(), 0);
    EXPECT_TRUE(p0["seed"].is_string());
    EXPECT_EQ(p0["status"], "queued");
    EXPECT_TRUE(p0["F_ex"].is_null());
    EXPECT_TRUE(p0["interval"][0].is_null() && p0["interval"][1].is_null());
    EXPECT_TRUE(p0["F_ex_L"].is_null());
    EXPECT_EQ(p0["runs"], 0);

    // One point, by both of its paths.
    const std::string pid = std::to_string(p0["id"].get<std::int64_t>());
    json pd = body_of(cli->Get("/api/studies/" + std::to_string(id) + "/points/" + pid));
    EXPECT_TRUE(pd["settings"].is_object());
    EXPECT_TRUE(pd["runs"].is_array());
    EXPECT_EQ(body_of(cli->Get("/api/points/" + pid))["id"], pd["id"]);

    auto d = cli->Delete("/api/studies/" + std::to_string(id));
    ASSERT_TRUE(d);
    EXPECT_EQ(d->status, 202) << d->body;
    EXPECT_EQ(json::parse(d->body)["status"], "canceled");
    auto d2 = cli->Delete("/api/studies/" + std::to_string(id));  // idempotent
    ASSERT_TRUE(d2);
    EXPECT_EQ(d2->status, 202);
    json after = body_of(cli->Get("/api/studies/" + std::to_string(id)));
    EXPECT_EQ(after["status"], "canceled");
    EXPECT_FALSE(after["message"].get<std::string>().empty());
    EXPECT_TRUE(after["finished_at"].is_string());
    json pts2 = body_of(cli->Get("/api/studies/" + std::to_string(id) + "/points"));
    for (const json& p : pts2["points"]) EXPECT_EQ(p["status"], "canceled");
}

// PATCH /api/studies/{id} {"priority": N}: the study's priority in the store and in every
// view, one "priority" event, the detail view answered; the spec keeps what was submitted.
TEST_F(ApiTest, PatchChangesThePriorityOfAStudy) {
    start();
    const std::int64_t id = submit();
    const std::string path = "/api/studies/" + std::to_string(id);
    // Read first, so the polled answers are cached (ApiOptions::cache_s): the change refreshes them.
    EXPECT_EQ(body_of(cli->Get(path))["priority"], 1);
    EXPECT_EQ(body_of(cli->Get("/api/studies"))["studies"][0]["priority"], 1);
    auto r = cli->Patch(path, R"({"priority": 100})", "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    const json got = json::parse(r->body);
    EXPECT_EQ(got["priority"], 100);
    EXPECT_EQ(got["id"], id);
    EXPECT_EQ(got["status"], "queued");
    EXPECT_FALSE(got["spec"].contains("priority")) << "the spec is stored as submitted";
    json detail = body_of(cli->Get(path));
    detail.erase("progress");  // its remaining time may move between the two answers
    json patched = got;
    patched.erase("progress");
    EXPECT_EQ(patched, detail) << "the answer is the study's detail view";
    EXPECT_EQ(body_of(cli->Get("/api/studies"))["studies"][0]["priority"], 100);
    {
        Store s(db, true);
        EXPECT_EQ(s.study(id)->priority, 100);
        const auto ev = s.events(0, 100);
        ASSERT_FALSE(ev.empty());
        EXPECT_EQ(ev.back().kind, "priority");
        EXPECT_EQ(ev.back().message, "priority 1 -> 100");
        EXPECT_EQ(ev.back().study_id, id);
    }
    // The same priority again: 200, nothing new in the log; a charset is fine.
    auto again = cli->Patch(path, R"({"priority": 100})", "application/json; charset=utf-8");
    ASSERT_TRUE(again);
    EXPECT_EQ(again->status, 200) << again->body;
    auto down = cli->Patch(path, R"( {"priority": 1} )", "application/json");
    ASSERT_TRUE(down);
    EXPECT_EQ(down->status, 200) << down->body;
    EXPECT_EQ(json::parse(down->body)["priority"], 1);
    Store s(db, true);
    std::vector<std::string> log;
    for (const auto& e : s.events(0, 100))
        if (e.kind == "priority") log.push_back(e.message);
    EXPECT_EQ(log, (std::vector<std::string>{"priority 1 -> 100", "priority 100 -> 1"}));
}

TEST_F(ApiTest, PatchRefusesBadBodiesUnknownAndFinishedStudies) {
    start();
    const std::int64_t id = submit();
    const std::string path = "/api/studies/" + std::to_string(id);
    auto patch = [&](const std::string& body, const char* type = "application/json") {
        return cli->Patch(path, body, type);
    };
    // Not a change at all: 400 malformed_json.
    // (Nested deeper than a change can be: refused before parsing.)
    for (const char* body : {"", "  \n", "{", "{\"priority\": }", "[1]", "50", "\"priority\"", "null",
                             "{\"priority\": [[[[[[[[[50]]]]]]]]]}"})
        expect_error(patch(body), 400, "malformed_json");
    // A change that is wrong: 422 naming every bad field, with the spec's own reason.
    auto fields = [&](const std::string& body) {
        json e = expect_error(patch(body), 422, "invalid_body");
        std::map<std::string, std::string> out;
        if (e.is_object() && e.contains("fields"))
            for (const json& f : e["fields"]) out[f["field"]] = f["reason"];
        return out;
    };
    for (const char* body : {R"({"priority": 0})", R"({"priority": 101})", R"({"priority": -5})",
                             R"({"priority": 50.0})", R"({"priority": 5e1})", R"({"priority": "50"})",
                             R"({"priority": null})", R"({"priority": true})", R"({"priority": 1e30})"}) {
        const auto f = fields(body);
        ASSERT_EQ(f.size(), 1u) << body;
        EXPECT_EQ(f.count("priority"), 1u) << body;
        EXPECT_EQ(f.begin()->second.rfind("must be an integer in [1, 100], got ", 0), 0u) << body << ": " << f.begin()->second;
    }
    // The spec refuses the same values for the same reason (it reads priority the same way).
    wetsweep::SpecParse sp = wetsweep::parse_spec_text(R"({"name": "x", "priority": 101, "grid": {"L": 6, "h": 2}})");
    ASSERT_EQ(sp.errors.size(), 1u);
    EXPECT_EQ(sp.errors[0].field, "priority");
    EXPECT_EQ(fields(R"({"priority": 101})").at("priority"), sp.errors[0].reason);
    EXPECT_EQ(fields("{}"), (std::map<std::string, std::string>{{"priority", "is required"}}));
    const auto both = fields(R"({"priority": 50, "name": "renamed", "status": "queued"})");
    EXPECT_EQ(both.size(), 2u);
    EXPECT_EQ(both.count("name"), 1u);
    EXPECT_EQ(both.count("status"), 1u);
    EXPECT_EQ(fields(R"({"prio": 50})").size(), 2u) << "the unknown key and the missing priority";
    // A key given twice is refused as a spec refuses it (the JSON library would keep the last).
    const auto twice = fields(R"({"priority": 1, "priority": 9})");
    ASSERT_EQ(twice.count("priority"), 1u);
    EXPECT_EQ(twice.at("priority"), "given twice (the keys of a JSON object must differ)");
    EXPECT_EQ(body_of(cli->Get(path))["priority"], 1) << "every change above was refused";
    // Other media types and oversized bodies.
    expect_error(patch(R"({"priority": 50})", "text/plain"), 415, "unsupported_media_type");
    expect_error(patch(R"({"priority": 50})", "application/x-www-form-urlencoded"), 415, "unsupported_media_type");
    expect_error(patch(R"({"priority": 50})" + std::string(5000, ' ')), 413, "payload_too_large");
    // Unknown and malformed ids.
    json nf = expect_error(cli->Patch("/api/studies/999999", R"({"priority": 50})", "application/json"), 404, "not_found");
    EXPECT_EQ(nf.value("field", ""), "id");
    expect_error(cli->Patch("/api/studies/abc", R"({"priority": 50})", "application/json"), 400, "bad_parameter");
    // None of these changed anything.
    {
        Store s(db, true);
        EXPECT_EQ(s.study(id)->priority, 1);
        for (const auto& e : s.events(0, 100)) EXPECT_NE(e.kind, "priority") << e.message;
    }

    // A finished study has nothing left to schedule: 409, and it is left as it is.
    const std::int64_t done = submit(), failed = submit();
    {
        Store s(db);
        ASSERT_EQ(finish_every_point(s, done, "complete"), "complete");
        ASSERT_EQ(finish_every_point(s, failed, "failed"), "failed");
    }
    ASSERT_EQ(cli->Delete(path)->status, 202);
    for (std::int64_t sid : {id, done, failed}) {
        json e = expect_error(cli->Patch("/api/studies/" + std::to_string(sid), R"({"priority": 50})", "application/json"),
                              409, "conflict");
        Store s(db, true);
        EXPECT_EQ(s.study(sid)->priority, 1);
        EXPECT_NE(e["message"].get<std::string>().find(wetsweep::to_string(s.study(sid)->status)), std::string::npos) << e["message"];
    }
    Store s(db, true);
    for (const auto& e : s.events(0, 100)) EXPECT_NE(e.kind, "priority") << e.message;
}

// POST /api/studies/{id}/retry: a failed study runs again (200, the counts under "retried", the
// study's detail view); nothing to retry is 200 with zeros; a canceled study is 409, an unknown
// one 404, a body 400; none of the refusals changes anything.
TEST_F(ApiTest, RetryPutsAFailedStudyBackAndRefusesACanceledOne) {
    start();
    const std::int64_t failed = submit(), quiet = submit(), canceled = submit();
    {
        Store s(db);
        ASSERT_EQ(finish_every_point(s, failed, "failed"), "failed");
    }
    const std::string path = "/api/studies/" + std::to_string(failed) + "/retry";
    EXPECT_EQ(body_of(cli->Get("/api/studies/" + std::to_string(failed)))["status"], "failed");  // cached now
    auto r = cli->Post(path, "", "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    const json got = json::parse(r->body);
    EXPECT_EQ(got["id"], failed);
    EXPECT_EQ(got["status"], "running");
    EXPECT_EQ(got["retried"], (json{{"was", "failed"}, {"runs_requeued", 0}, {"points_reopened", 2}}));
    EXPECT_EQ(body_of(cli->Get("/api/studies/" + std::to_string(failed)))["status"], "running")
        << "the polled answer is refreshed";
    for (const json& p : body_of(cli->Get("/api/studies/" + std::to_string(failed) + "/points"))["points"])
        EXPECT_EQ(p["status"], "running");

    auto nothing = cli->Post("/api/studies/" + std::to_string(quiet) + "/retry", "", "application/json");
    ASSERT_TRUE(nothing);
    EXPECT_EQ(nothing->status, 200) << nothing->body;
    EXPECT_EQ(json::parse(nothing->body)["retried"], (json{{"was", "queued"}, {"runs_requeued", 0}, {"points_reopened", 0}}));

    ASSERT_EQ(cli->Delete("/api/studies/" + std::to_string(canceled))->status, 202);
    json e = expect_error(cli->Post("/api/studies/" + std::to_string(canceled) + "/retry", "", "application/json"), 409,
                          "conflict");
    EXPECT_NE(e["message"].get<std::string>().find("canceled"), std::string::npos) << e["message"];
    json nf = expect_error(cli->Post("/api/studies/999999/retry", "", "application/json"), 404, "not_found");
    EXPECT_EQ(nf.value("field", ""), "id");
    expect_error(cli->Post("/api/studies/abc/retry", "", "application/json"), 400, "bad_parameter");
    expect_error(cli->Post(path, R"({"runs": "all"})", "application/json"), 400, "unexpected_body");
    expect_error(cli->Get(path), 405, "method_not_allowed");
    Store s(db, true);
    EXPECT_EQ(s.study(canceled)->status, wetsweep::WorkStatus::Canceled);
    int retried = 0;
    for (const auto& ev : s.events(0, 1000)) retried += ev.kind == "retried";
    EXPECT_EQ(retried, 1) << "only the real retry is logged";
}

// The ids of a list answer, in the answer's order.
std::vector<std::int64_t> ids_of(const json& list) {
    std::vector<std::int64_t> out;
    for (const json& s : list["studies"]) out.push_back(s["id"].get<std::int64_t>());
    return out;
}

// Pages of the study list both ways: after= upwards (oldest first, as before), before= and
// order=desc downwards (newest first); next is the following page's cursor in the same order.
TEST_F(ApiTest, StudyListPagesBothWays) {
    start();
    std::vector<std::int64_t> id;
    for (int i = 0; i < 5; ++i) id.push_back(submit());
    ASSERT_EQ(id.size(), 5u);
    for (std::size_t i = 1; i < id.size(); ++i) ASSERT_GT(id[i], id[i - 1]);
    using V = std::vector<std::int64_t>;
    const auto get = [&](const std::string& q) { return body_of(cli->Get("/api/studies" + q)); };

    // Without the new parameters: every study oldest first, or pages upwards.
    json all = get("");
    EXPECT_EQ(ids_of(all), id);
    EXPECT_TRUE(all["next"].is_null());
    json p = get("?limit=2");
    EXPECT_EQ(ids_of(p), (V{id[0], id[1]}));
    EXPECT_EQ(p["next"], id[1]);
    p = get("?limit=2&after=" + std::to_string(id[1]));
    EXPECT_EQ(ids_of(p), (V{id[2], id[3]}));
    EXPECT_EQ(p["next"], id[3]);
    p = get("?limit=2&after=" + std::to_string(id[3]));
    EXPECT_EQ(ids_of(p), (V{id[4]}));
    EXPECT_TRUE(p["next"].is_null());
    EXPECT_EQ(get("?order=asc&limit=2"), get("?limit=2"));

    // Newest first: the first page, then before= the previous page's next.
    json d = get("?order=desc");
    EXPECT_EQ(ids_of(d), (V{id[4], id[3], id[2], id[1], id[0]}));
    EXPECT_TRUE(d["next"].is_null());
    d = get("?order=desc&limit=2");
    EXPECT_EQ(ids_of(d), (V{id[4], id[3]}));
    EXPECT_EQ(d["next"], id[3]);
    d = get("?limit=2&before=" + std::to_string(id[3]));
    EXPECT_EQ(ids_of(d), (V{id[2], id[1]}));
    EXPECT_EQ(d["next"], id[1]);
    EXPECT_EQ(get("?order=desc&limit=2&before=" + std::to_string(id[3])), d);  // before= implies desc
    d = get("?limit=2&before=" + std::to_string(id[1]));
    EXPECT_EQ(ids_of(d), (V{id[0]}));
    EXPECT_TRUE(d["next"].is_null());
    // A page that holds exactly the rest has no next; one short of it has.
    EXPECT_TRUE(get("?order=desc&limit=5")["next"].is_null());
    EXPECT_EQ(get("?order=desc&limit=4")["next"], id[1]);
    // Without limit, every study below the id; below the oldest, none.
    EXPECT_EQ(ids_of(get("?before=" + std::to_string(id[2]))), (V{id[1], id[0]}));
    d = get("?limit=3&before=" + std::to_string(id[0]));
    EXPECT_TRUE(d["studies"].empty());
    EXPECT_TRUE(d["next"].is_null());
    // A cursor need not be a stored id.
    EXPECT_EQ(ids_of(get("?limit=1&before=999999")), (V{id[4]}));
}

// Studies submitted while a client walks the pages: downwards, every study that existed at the
// first page comes exactly once and the new ones stay out (they are newer than the cursor);
// upwards, the walk sees the new ones too, each once.
TEST_F(ApiTest, StudyListPagesHaveNoGapsOrDuplicatesWhileStudiesAreSubmitted) {
    start();
    std::vector<std::int64_t> before_walk;
    for (int i = 0; i < 7; ++i) before_walk.push_back(submit());

    std::vector<std::int64_t> seen, added;
    json page = body_of(cli->Get("/api/studies?order=desc&limit=3"));
    for (int guard = 0; guard < 20; ++guard) {
        for (std::int64_t x : ids_of(page)) seen.push_back(x);
        added.push_back(submit());  // between two pages
        if (page["next"].is_null()) break;
        page = body_of(cli->Get("/api/studies?limit=3&before=" + std::to_string(page["next"].get<std::int64_t>())));
    }
    std::vector<std::int64_t> want(before_walk.rbegin(), before_walk.rend());
    EXPECT_EQ(seen, want);
    // The next first page starts with the newest.
    EXPECT_EQ(ids_of(body_of(cli->Get("/api/studies?order=desc&limit=1"))), std::vector<std::int64_t>{added.back()});

    seen.clear();
    page = body_of(cli->Get("/api/studies?limit=4"));
    std::int64_t last_added = 0;
    for (int guard = 0; guard < 20; ++guard) {
        for (std::int64_t x : ids_of(page)) seen.push_back(x);
        if (page["next"].is_null()) break;
        last_added = submit();
        page = body_of(cli->Get("/api/studies?limit=4&after=" + std::to_string(page["next"].get<std::int64_t>())));
    }
    Store s(db, true);
    std::vector<std::int64_t> stored;
    for (const auto& r : s.studies()) stored.push_back(r.id);
    EXPECT_EQ(seen, stored);  // strictly ascending, no gap, no duplicate, up to the last submitted
    EXPECT_EQ(seen.back(), last_added);
}

TEST_F(ApiTest, StudyListRefusesBadCursors) {
    start();
    submit();
    const std::pair<const char*, const char*> bad[] = {
        {"?before=abc", "before"},           {"?before=", "before"},
        {"?before=0", "before"},             {"?before=-3", "before"},
        {"?before=1e3", "before"},           {"?before=5&after=2", "before"},
        {"?limit=2&after=1&before=9", "before"}, {"?order=up", "order"},
        {"?order=DESC", "order"},            {"?order=", "order"},
        {"?before=5&order=asc", "order"},    {"?after=2&order=desc", "after"},
        {"?order=desc&limit=0", "limit"},    {"?order=desc&limit=1001", "limit"},
        {"?limit=2&before=1234567890123456789", "before"},
    };
    for (const auto& [q, field] : bad) {
        SCOPED_TRACE(q);
        json e = expect_error(cli->Get(std::string("/api/studies") + q), 400, "bad_parameter");
        if (e.is_object()) {
            EXPECT_EQ(e.value("field", ""), field);
        }
    }
    EXPECT_EQ(body_of(cli->Get("/api/studies"))["studies"].size(), 1u);  // nothing changed
}

// Idempotency-Key: a retry with the same key and the same body (spaces and key order aside)
// answers the first study, 200; another body under that key is 422 and stores nothing.
TEST_F(ApiTest, IdempotencyKeySameBodySameStudy) {
    start();
    const httplib::Headers key = {{"Idempotency-Key", "retry-1"}};
    auto first = cli->Post("/api/studies", key, kSpec, "application/json");
    ASSERT_TRUE(first);
    ASSERT_EQ(first->status, 201) << first->body;
    const json a = json::parse(first->body);
    EXPECT_FALSE(first->has_header("Idempotent-Replayed"));
    // The same JSON written otherwise: one line, keys in another order.
    const std::string same = json::parse(kSpec).dump();
    std::string reordered = R"({"protocol": {"max_runs": 40, "cpu_budget_s": 0, "seed": 7, "batch": 2, "tolerance": 0.1,)"
                            R"( "t_max": 60}, "grid": {"s_cb": 0.0625, "E_cb": 0.375, "h": [2, 3], "L": 6},)"
                            R"( "description": "two points", "name": "api-test"})";
    for (const std::string& body : {std::string(kSpec), same, reordered}) {
        auto again = cli->Post("/api/studies", key, body, "application/json");
        ASSERT_TRUE(again);
        EXPECT_EQ(again->status, 200) << again->body;
        const json b = json::parse(again->body);
        EXPECT_EQ(b["id"], a["id"]);
        EXPECT_EQ(b["name"], "api-test");
        EXPECT_EQ(b["points_total"], 2);
        EXPECT_EQ(again->get_header_value("Location"), "/api/studies/" + std::to_string(a["id"].get<std::int64_t>()));
        EXPECT_EQ(again->get_header_value("Idempotent-Replayed"), "true");
    }
    EXPECT_EQ(body_of(cli->Get("/api/studies"))["studies"].size(), 1u);
    // Another key, or no key: a new study each time.
    auto other = cli->Post("/api/studies", {{"Idempotency-Key", "retry-2"}}, kSpec, "application/json");
    ASSERT_TRUE(other);
    EXPECT_EQ(other->status, 201);
    EXPECT_NE(json::parse(other->body)["id"], a["id"]);
    EXPECT_EQ(submit() > 0, true);
    EXPECT_EQ(body_of(cli->Get("/api/studies"))["studies"].size(), 3u);
    Store s(db, true);
    int submitted = 0;
    for (const auto& e : s.events(0, 100)) submitted += e.kind == "submitted";
    EXPECT_EQ(submitted, 3);
}

TEST_F(ApiTest, IdempotencyKeyWithAnotherBodyIs422) {
    start();
    const httplib::Headers key = {{"Idempotency-Key", "k-42"}};
    auto first = cli->Post("/api/studies", key, kSpec, "application/json");
    ASSERT_TRUE(first);
    ASSERT_EQ(first->status, 201);
    const std::int64_t id = json::parse(first->body)["id"];
    json changed = json::parse(kSpec);
    changed["protocol"]["seed"] = 8;
    const json e = expect_error(cli->Post("/api/studies", key, changed.dump(), "application/json"), 422,
                                "idempotency_conflict");
    EXPECT_EQ(e["field"], "Idempotency-Key");
    const std::string msg = e["message"];
    EXPECT_NE(msg.find("k-42"), std::string::npos) << msg;
    EXPECT_NE(msg.find("study " + std::to_string(id)), std::string::npos) << msg;
    EXPECT_EQ(body_of(cli->Get("/api/studies"))["studies"].size(), 1u);
    // A body that is not a valid spec is refused as such, key or not, and stores no key.
    expect_error(cli->Post("/api/studies", {{"Idempotency-Key", "k-43"}}, "{\"name\": 3}", "application/json"), 422,
                 "invalid_spec");
    auto later = cli->Post("/api/studies", {{"Idempotency-Key", "k-43"}}, kSpec, "application/json");
    ASSERT_TRUE(later);
    EXPECT_EQ(later->status, 201) << later->body;
    // Malformed keys: with a space, a control character, too long. (An empty header field is
    // dropped by the HTTP library, so an empty key is no key.)
    for (const std::string& bad : {std::string("a b"), std::string("a\x7f"), std::string(256, 'x')}) {
        const json b = expect_error(cli->Post("/api/studies", {{"Idempotency-Key", bad}}, kSpec, "application/json"), 400,
                                    "bad_parameter");
        EXPECT_EQ(b["field"], "Idempotency-Key");
    }
    EXPECT_EQ(body_of(cli->Get("/api/studies"))["studies"].size(), 2u);
}

// Keys are in the store: a new server on the same database (a daemon restart) still knows them.
TEST_F(ApiTest, IdempotencyKeysSurviveARestart) {
    start();
    const httplib::Headers key = {{"Idempotency-Key", "before-restart"}};
    auto first = cli->Post("/api/studies", key, kSpec, "application/json");
    ASSERT_TRUE(first);
    ASSERT_EQ(first->status, 201);
    const std::int64_t id = json::parse(first->body)["id"];
    cli.reset();
    server.reset();
    start();
    auto again = cli->Post("/api/studies", key, kSpec, "application/json");
    ASSERT_TRUE(again);
    EXPECT_EQ(again->status, 200) << again->body;
    EXPECT_EQ(json::parse(again->body)["id"], id);
    json changed = json::parse(kSpec);
    changed["name"] = "renamed";
    expect_error(cli->Post("/api/studies", key, changed.dump(), "application/json"), 422, "idempotency_conflict");
    EXPECT_EQ(body_of(cli->Get("/api/studies"))["studies"].size(), 1u);
}

TEST_F(ApiTest, RunsAndSeriesOfAFinishedRun) {
    start();
    const std::int64_t id = submit();
    std::int64_t pid = 0, rid = 0, rid2 = 0;
    {
        Store s(db);
        pid = s.points(id).at(0).id;
        wetsweep::RunRequest q;
        q.run_key = "k1";
        q.scene_json = R"({"L": 6, "F": 1.25})";
        q.F = 1.25;
        q.seed = 18446744073709551615ull;  // above 2^53: must survive as a string
        wetsweep::RunRequest q2 = q;
        q2.run_key = "k2";
        q2.F = 1.5;
        const auto ids = s.add_runs(pid, 0, {q, q2}, "0.1.0");
        ASSERT_EQ(ids.size(), 2u);
        rid = ids[0];
        rid2 = ids[1];
        s.mark_run_started(rid, "1234", "node1");
        wetsweep::RunResult x;
        x.outcome = wetsweep::Outcome::Arrested;
        x.stop_reason = "decided";
        x.verdict = "cold";
        x.t_decided = 41.5;
        x.t_end = 42;
        x.cpu_s = 4.5;
        x.wall_s = 4.75;
        x.events = 5400000;
        x.host = "node1";
        x.summary_json = R"({"C_f": 0.5})";
        x.series_json = R"({"t": [0, 0.5, 1], "E_x": [1, 2, 3], "E_y": [4, 5, 6], "E_z": [7, 8, 9]})";
        x.outcome_rho = wetsweep::Outcome::Flowing;  // the rho rule's second opinion, here calling it differently
        x.verdict_rho = "hot";
        x.t_decided_rho = 30;
        s.mark_run_done(rid, x);
        wetsweep::PointUpdate u;
        u.status = wetsweep::WorkStatus::Running;
        u.F_ex = 1.3;
        u.lo = 1.2;
        u.hi = 1.4;
        u.w = u.w_rel = std::nan("");
        u.F_ex_rho = 1.2;
        u.lo_rho = 1.1;
        u.hi_rho = 1.25;
        u.disagreeing = 1;
        s.update_point(pid, u);
    }
    {
        const json pt = body_of(cli->Get("/api/studies/" + std::to_string(id) + "/points/" + std::to_string(pid)));
        const json& so = pt.at("second_opinion");
        EXPECT_EQ(so["criterion"], "rho");
        EXPECT_EQ(so["runs_disagreeing"], 1);
        EXPECT_EQ(so["F_ex"], 1.2);
        EXPECT_EQ(so["interval"], json::array({1.1, 1.25}));
        EXPECT_EQ(pt["F_ex"], 1.3);
    }
    const std::string base = "/api/studies/" + std::to_string(id) + "/points/" + std::to_string(pid) + "/runs";
    json runs = body_of(cli->Get(base));
    EXPECT_EQ(runs["point_id"], pid);
    ASSERT_EQ(runs["runs"].size(), 2u);
    const json& r0 = runs["runs"][0];
    EXPECT_EQ(r0["id"], rid);
    EXPECT_EQ(r0["round"], 0);
    EXPECT_EQ(r0["F"], 1.25);
    EXPECT_EQ(r0["seed"], "18446744073709551615");
    EXPECT_EQ(r0["status"], "done");
    EXPECT_EQ(r0["outcome"], "arrested");
    EXPECT_EQ(r0["stop_reason"], "decided");
    EXPECT_EQ(r0["verdict"], "cold");
    EXPECT_EQ(r0["outcome_rho"], "flowing");
    EXPECT_EQ(r0["verdict_rho"], "hot");
    EXPECT_EQ(r0["t_decided_rho"], 30);
    EXPECT_EQ(r0["t_decided"], 41.5);
    EXPECT_EQ(r0["t_end"], 42);
    EXPECT_EQ(r0["events"], 5400000);
    EXPECT_EQ(r0["cpu_s"], 4.5);
    EXPECT_EQ(r0["wall_s"], 4.75);
    EXPECT_EQ(r0["attempts"], 1);
    EXPECT_EQ(r0["host"], "node1");
    EXPECT_FALSE(r0.contains("series"));
    const json& r1 = runs["runs"][1];  // still queued: what is not known is null
    EXPECT_EQ(r1["status"], "queued");
    EXPECT_TRUE(r1["outcome"].is_null());
    EXPECT_TRUE(r1["outcome_rho"].is_null());
    EXPECT_TRUE(r1["t_end"].is_null());
    EXPECT_TRUE(r1["started_at"].is_null());
    EXPECT_EQ(body_of(cli->Get("/api/points/" + std::to_string(pid) + "/runs"))["runs"].size(), 2u);

    json one = body_of(cli->Get("/api/runs/" + std::to_string(rid)));
    EXPECT_EQ(one["summary"]["C_f"], 0.5);
    EXPECT_EQ(one["scene"]["F"], 1.25);
    EXPECT_FALSE(one.contains("series"));
    json with = body_of(cli->Get("/api/runs/" + std::to_string(rid) + "?series=1"));
    ASSERT_TRUE(with["series"].is_object());
    EXPECT_EQ(with["series"]["t"], json::parse("[0, 0.5, 1]"));
    EXPECT_EQ(with["series"]["E_y"], json::parse("[4, 5, 6]"));
    json none = body_of(cli->Get("/api/runs/" + std::to_string(rid2) + "?series=true"));
    EXPECT_TRUE(none["series"].is_null());
    expect_error(cli->Get("/api/runs/" + std::to_string(rid) + "?series=yes"), 400, "bad_parameter");
    expect_error(cli->Get("/api/runs/999999"), 404, "not_found");

    // The study's progress sees the finished run; the CSV export lists both runs.
    json st = body_of(cli->Get("/api/studies/" + std::to_string(id)));
    EXPECT_EQ(st["progress"]["runs_done"], 1);
    EXPECT_EQ(st["progress"]["runs_queued"], 1);
    EXPECT_EQ(st["progress"]["cpu_s"], 4.5);
    auto csv = cli->Get("/api/studies/" + std::to_string(id) + "/export.csv?kind=runs");
    ASSERT_TRUE(csv);
    EXPECT_EQ(csv->status, 200);
    EXPECT_EQ(csv->get_header_value("Content-Type"), "text/csv; charset=utf-8");
    EXPECT_EQ(csv->body.rfind("point_id,round,run_id,F,seed,status,outcome", 0), 0u) << csv->body;
    EXPECT_NE(csv->body.find(",18446744073709551615,done,arrested,decided,41.5,42,5400000,4.5,4.75,1,node1"),
              std::string::npos)
        << csv->body;
}

// The fields of one CSV line (no quoted fields in the lines this is used on), its CRLF removed.
std::vector<std::string> csv_fields(const std::string& line) {
    std::vector<std::string> f;
    std::string cur;
    for (char c : line) {
        if (c == '\r') continue;
        if (c == ',') {
            f.push_back(cur);
            cur.clear();
        } else {
            cur += c;
        }
    }
    f.push_back(cur);
    return f;
}

// The lines of a CSV body, by their first fields joined ("point_id,round,run_id" or "point_id").
std::vector<std::vector<std::string>> csv_rows(const std::string& body) {
    std::vector<std::vector<std::string>> rows;
    std::size_t start = 0;
    while (start < body.size()) {
        const std::size_t end = body.find("\r\n", start);
        rows.push_back(csv_fields(body.substr(start, end - start)));
        if (end == std::string::npos) break;
        start = end + 2;
    }
    return rows;
}

// A point whose runs were continued past t_max (t_max 60, t_max_long 240: horizons 60, 120, 240):
//   run  F    at 60       continued   fate
//   A    1.0  arrested at 40   -      arrested at 40 (horizon from its scene: 60)
//   D    1.0  undecided   to 120      arrested at 100
//   B    1.2  undecided   to 120      flowing at 90
//   C    1.2  undecided   -           undecided (censored after 60)
// Survival by hand (Kaplan-Meier over arrest calls): F = 1.0: 2 at risk, S = 1/2 at 40, 0 at
// 100, ends at 120; F = 1.2: C leaves at 60 (S = 1), B stays (a flowing call never leaves).
TEST_F(ApiTest, ContinuedRunsInTheSurvivalCurvesAndTheCsvHorizonColumns) {
    start();
    const std::int64_t id = submit();
    std::int64_t pid = 0, other = 0, A = 0, B = 0, C = 0, D = 0;
    {
        Store s(db);
        pid = s.points(id).at(0).id;
        other = s.points(id).at(1).id;
        auto request = [](const char* key, double F, std::uint64_t seed) {
            wetsweep::RunRequest q;
            q.run_key = key;
            q.scene_json = R"({"L": 6, "t_max": 60, "F": )" + std::to_string(F) + "}";
            q.F = F;
            q.seed = seed;
            return q;
        };
        const auto ids = s.add_runs(pid, 0, {request("a", 1.0, 1), request("d", 1.0, 4), request("b", 1.2, 2),
                                             request("c", 1.2, 3)}, "0.1.0");
        ASSERT_EQ(ids.size(), 4u);
        A = ids[0], D = ids[1], B = ids[2], C = ids[3];
        auto finish = [&](std::int64_t rid, const char* outcome, double t_decided, double t_end, double horizon) {
            ASSERT_TRUE(s.mark_run_started(rid, "", "node1"));
            wetsweep::RunResult x;
            x.outcome = *wetsweep::parse_outcome(outcome);
            x.stop_reason = t_decided > 0 ? "decided" : "t_max";
            x.t_decided = t_decided;
            x.t_end = t_end;
            x.horizon = horizon;
            x.events = 1000;
            x.cpu_s = 1;
            if (rid == A) {  // the rho rule's second opinion, on one run only
                x.outcome_rho = wetsweep::Outcome::Arrested;
                x.t_decided_rho = 35;
            }
            s.mark_run_done(rid, x);
        };
        finish(A, "arrested", 40, 40, 0);  // 0: stored before continuations, its scene's t_max
        finish(D, "undecided", 0, 60, 60);
        finish(B, "undecided", 0, 60, 60);
        finish(C, "undecided", 0, 60, 60);
        ASSERT_EQ(s.watch_runs(pid, {{D, 120}, {B, 120}}), 2);
        finish(D, "arrested", 100, 100, 120);
        finish(B, "flowing", 90, 90, 120);
    }
    const json pt = body_of(cli->Get("/api/studies/" + std::to_string(id) + "/points/" + std::to_string(pid)));
    const json& obs = pt.at("observation_time");
    EXPECT_EQ(obs["continued"], 2);
    const json& sv = obs.at("survival");
    ASSERT_EQ(sv.size(), 2u) << sv;
    EXPECT_EQ(sv[0]["F"], 1.0);
    EXPECT_EQ(sv[0]["runs"], 2);
    EXPECT_EQ(sv[0]["t"], json::parse("[0, 40, 40, 100, 100, 120]"));
    EXPECT_EQ(sv[0]["S"], json::parse("[1, 1, 0.5, 0.5, 0, 0]"));
    EXPECT_EQ(sv[0]["at_risk"], json::parse("[2, 2, 1, 1, 0, 0]"));
    EXPECT_EQ(sv[0]["censored"], json::array());
    EXPECT_EQ(sv[1]["F"], 1.2);
    EXPECT_EQ(sv[1]["t"], json::parse("[0, 120]"));
    EXPECT_EQ(sv[1]["S"], json::parse("[1, 1]"));
    EXPECT_EQ(sv[1]["at_risk"], json::parse("[2, 1]"));
    EXPECT_EQ(sv[1]["censored"], json::parse(R"([{"t": 60, "S": 1}])"));

    // The runs CSV: the export's columns unchanged, then horizon, continued_from, outcome_rho,
    // t_decided_rho.
    auto runs_csv = cli->Get("/api/studies/" + std::to_string(id) + "/export.csv?kind=runs");
    ASSERT_TRUE(runs_csv);
    const auto rr = csv_rows(runs_csv->body);
    ASSERT_EQ(rr.size(), 5u) << runs_csv->body;
    EXPECT_EQ(rr[0], csv_fields("point_id,round,run_id,F,seed,status,outcome,stop_reason,t_decided,t_end,events,cpu_s,"
                                "wall_s,attempts,host,horizon,continued_from,outcome_rho,t_decided_rho"));
    std::map<std::int64_t, std::vector<std::string>> by_run;
    for (std::size_t i = 1; i < rr.size(); ++i) by_run[std::stoll(rr[i].at(2))] = rr[i];
    auto tail = [&](std::int64_t rid) {
        const std::vector<std::string>& f = by_run[rid];
        return f.size() == 19 ? std::vector<std::string>(f.begin() + 15, f.end()) : f;
    };
    EXPECT_EQ(tail(A), (std::vector<std::string>{"60", "", "arrested", "35"}));
    EXPECT_EQ(tail(D), (std::vector<std::string>{"120", "60", "", ""}));
    EXPECT_EQ(tail(B), (std::vector<std::string>{"120", "60", "", ""}));
    EXPECT_EQ(tail(C), (std::vector<std::string>{"60", "", "", ""}));
    EXPECT_EQ(by_run[D].at(6), "arrested");
    EXPECT_EQ(by_run[D].at(8), "100");

    // The points CSV: the export's 21 columns, then T, F_ex, lo, hi at each of three horizons,
    // the same numbers as observation_time.
    auto pts_csv = cli->Get("/api/studies/" + std::to_string(id) + "/export.csv");
    ASSERT_TRUE(pts_csv);
    const auto pr = csv_rows(pts_csv->body);
    ASSERT_EQ(pr.size(), 3u) << pts_csv->body;
    ASSERT_EQ(pr[0].size(), 33u) << pts_csv->body;
    EXPECT_EQ(pr[0][20], "stop_reason");
    EXPECT_EQ(std::vector<std::string>(pr[0].begin() + 21, pr[0].end()),
              (std::vector<std::string>{"T1", "F_ex_T1", "lo_T1", "hi_T1", "T2", "F_ex_T2", "lo_T2", "hi_T2", "T3",
                                        "F_ex_T3", "lo_T3", "hi_T3"}));
    const std::vector<std::string>* mine = nullptr;
    const std::vector<std::string>* empty = nullptr;
    for (std::size_t i = 1; i < pr.size(); ++i) {
        if (pr[i].at(0) == std::to_string(pid)) mine = &pr[i];
        if (pr[i].at(0) == std::to_string(other)) empty = &pr[i];
    }
    ASSERT_TRUE(mine && empty) << pts_csv->body;
    ASSERT_EQ(mine->size(), 33u);
    const json& hs = obs.at("horizons");
    ASSERT_EQ(hs.size(), 3u) << obs;
    for (int k = 0; k < 3; ++k) {
        const std::string* f = &(*mine)[21 + 4 * k];
        EXPECT_EQ(std::stod(f[0]), hs[k]["T"].get<double>()) << "horizon " << k;
        EXPECT_EQ(std::stod(f[1]), hs[k]["F_ex"].get<double>()) << "horizon " << k;
        EXPECT_EQ(std::stod(f[2]), hs[k]["lo"].get<double>()) << "horizon " << k;
        if (hs[k]["hi"].is_null())
            EXPECT_EQ(f[3], "inf") << "an open upper bound";
        else
            EXPECT_EQ(std::stod(f[3]), hs[k]["hi"].get<double>()) << "horizon " << k;
    }
    EXPECT_EQ((*mine)[21], "60");
    EXPECT_EQ((*mine)[25], "120");
    EXPECT_EQ((*mine)[29], "240");
    EXPECT_EQ((*mine)[24], "inf") << "at 60 only an arrest: no flowing run bounds F_ex above";
    // At 120 and 240 the fates are the same (C is censored at both): the same estimate, between
    // the arrested 1.0 and the flowing 1.2.
    EXPECT_EQ((*mine)[26], (*mine)[30]);
    EXPECT_GT(std::stod((*mine)[26]), 1.0);
    EXPECT_LT(std::stod((*mine)[26]), 1.2);
    // A point without runs: its horizons, no estimate at any.
    EXPECT_EQ(std::vector<std::string>(empty->begin() + 21, empty->end()),
              (std::vector<std::string>{"60", "", "", "", "120", "", "", "", "240", "", "", ""}));
}

TEST_F(ApiTest, PointEstimatesOpenBoundsAndCompleteStudies) {
    start();
    const std::int64_t id = submit();
    {
        Store s(db);
        const auto pts = s.points(id);
        wetsweep::PointUpdate u;
        u.status = wetsweep::WorkStatus::Complete;
        u.bracketed = true;
        u.F_ex = 1.2;
        u.lo = 1.1;
        u.hi = 1.3;
        u.w = 0.02;
        u.w_rel = 0.0167;
        u.runs = 16;
        u.cpu_s = 70;
        u.stop_reason = "tolerance";
        s.update_point(pts[0].id, u);
        wetsweep::PointUpdate open = u;
        open.status = wetsweep::WorkStatus::Running;
        open.bracketed = false;
        open.hi = std::numeric_limits<double>::infinity();
        open.stop_reason = "";
        s.update_point(pts[1].id, open);
    }
    json pts = body_of(cli->Get("/api/studies/" + std::to_string(id) + "/points"));
    const json& a = pts["points"][0];
    EXPECT_EQ(a["F_ex"], 1.2);
    EXPECT_EQ(a["interval"], json::parse("[1.1, 1.3]"));
    EXPECT_EQ(a["lo"], 1.1);
    EXPECT_DOUBLE_EQ(a["F_ex_L"].get<double>(), 1.2 * 6);
    EXPECT_EQ(a["stop_reason"], "tolerance");
    EXPECT_EQ(a["bracketed"], true);
    const json& b = pts["points"][1];
    EXPECT_EQ(b["interval"][0], 1.1);
    EXPECT_TRUE(b["interval"][1].is_null());  // open
    EXPECT_TRUE(b["hi"].is_null());
    auto csv = cli->Get("/api/studies/" + std::to_string(id) + "/export.csv");
    ASSERT_TRUE(csv);
    EXPECT_NE(csv->body.find(",complete,0,true,1.2,1.1,1.3,"), std::string::npos) << csv->body;
    EXPECT_NE(csv->body.find(",running,0,false,1.2,1.1,inf,"), std::string::npos) << csv->body;  // open: inf
    expect_error(cli->Get("/api/studies/" + std::to_string(id) + "/export.csv?kind=nope"), 400, "bad_parameter");

    // Complete: a cancel has nothing to do and says so; the study is left as it is.
    {
        Store s(db);
        ASSERT_EQ(finish_every_point(s, id, "complete"), "complete");
    }
    json e = expect_error(cli->Delete("/api/studies/" + std::to_string(id)), 409, "conflict");
    EXPECT_EQ(body_of(cli->Get("/api/studies/" + std::to_string(id)))["status"], "complete");
    json st = body_of(cli->Get("/api/studies/" + std::to_string(id)));
    EXPECT_EQ(st["progress"]["fraction"], 1.0);
    EXPECT_TRUE(st["finished_at"].is_string());
}

TEST_F(ApiTest, FitIsNotFoundUntilAPointIsBracketed) {
    start();
    const std::int64_t id = submit();
    json e = expect_error(cli->Get("/api/studies/" + std::to_string(id) + "/fit"), 404, "no_fit");
    EXPECT_NE(e["message"].get<std::string>().find("bracketed"), std::string::npos) << e;
    expect_error(cli->Get("/api/fit?studies=" + std::to_string(id)), 404, "no_fit");
    expect_error(cli->Get("/api/studies/999/fit"), 404, "not_found");
    expect_error(cli->Get("/api/fit?studies=" + std::to_string(id) + ",999"), 404, "not_found");
    for (const char* bad : {"/api/fit", "/api/fit?studies=", "/api/fit?studies=a,b", "/api/fit?studies=1,,2",
                            "/api/fit?studies=-1", "/api/fit?studies=1.5"}) {
        json err = expect_error(cli->Get(bad), 400, "bad_parameter");
        EXPECT_EQ(err["field"], "studies") << bad;
    }

    // Bracketed estimates at both points (and one point of a second study): fits.
    const std::int64_t id2 = submit();
    {
        Store s(db);
        double F = 1.2;
        for (std::int64_t sid : {id, id2}) {
            for (const auto& p : s.points(sid)) {
                wetsweep::PointUpdate u;
                u.status = wetsweep::WorkStatus::Complete;
                u.bracketed = true;
                u.F_ex = F;
                u.lo = F - 0.05;
                u.hi = F + 0.05;
                F += 0.1;
                s.update_point(p.id, u);
                if (sid == id2) break;  // the second study's other point stays unbracketed
            }
        }
    }
    auto r = cli->Get("/api/studies/" + std::to_string(id) + "/fit");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    json fit = json::parse(r->body);
    EXPECT_EQ(fit["studies"], json::array({id}));
    EXPECT_EQ(fit["points"], 2);
    EXPECT_EQ(fit["points_bracketed"], 2);
    EXPECT_EQ(fit["points_given"], 2);
    ASSERT_TRUE(fit["models"].is_array());
    EXPECT_EQ(fit["models"][0]["model"], "naive");
    EXPECT_TRUE(fit["sections"].is_array());
    json both = body_of(cli->Get("/api/fit?studies=" + std::to_string(id) + "," + std::to_string(id2) + "," +
                                 std::to_string(id)));
    EXPECT_EQ(both["studies"], json::array({id, id2}));
    EXPECT_EQ(both["points"], 4);
    // The second study repeats the first one's points (same spec, same seeds, same runs): each
    // is counted once (orchestrator/views/fit_points.hpp).
    EXPECT_EQ(both["points_distinct"], 2);
    EXPECT_EQ(both["points_bracketed"], 2);
    EXPECT_EQ(both["points_given"], 2);
}

// A master study and two sections crossing it share points (same parameters and seed): the
// API's fit over the three counts each shared point once, leaves out a point that is not
// complete, and is the report's fits.json (app/report/report_model.hpp) key for key.
TEST_F(ApiTest, FitOverAMasterAndItsSectionsIsTheReports) {
    start();
    auto spec = [](const std::string& name, const std::string& h, const std::string& E) {
        return R"({"name": ")" + name + R"(", "grid": {"L": 6, "h": )" + h + R"(, "E_cb": )" + E +
               R"(, "s_cb": 0.0625}, "protocol": {"t_max": 60, "tolerance": 0.1, "batch": 2, "seed": 7,
               "cpu_budget_s": 0, "max_runs": 40}})";
    };
    auto submit_spec = [&](const std::string& body) {
        auto r = post_spec(body);
        EXPECT_TRUE(r && r->status == 201) << (r ? r->body : "no answer");
        return r ? body_of(r).value("id", std::int64_t{0}) : 0;
    };
    const std::int64_t master = submit_spec(spec("master", "[2, 3]", "[0.375, 0.5]"));  // 4 points
    const std::int64_t sec_h = submit_spec(spec("section h", "[2, 3]", "0.375"));       // both shared
    const std::int64_t sec_E = submit_spec(spec("section E", "2", "[0.375, 0.5, 0.6, 0.7]"));  // 2 shared
    {
        // What the daemon would store: the same estimate at a shared point (the same runs), and
        // at E_cb = 0.7 a bracketed estimate of a point still running.
        Store s(db);
        for (std::int64_t sid : {master, sec_h, sec_E})
            for (const auto& p : s.points(sid)) {
                wetsweep::PointUpdate u;
                const bool running = p.E_cb > 0.65;
                u.status = running ? wetsweep::WorkStatus::Running : wetsweep::WorkStatus::Complete;
                u.bracketed = true;
                u.F_ex = 0.5 + 0.1 * p.h + 2 * p.E_cb + 0.01 * (p.h * p.h);
                u.lo = u.F_ex * 0.95;
                u.hi = u.F_ex * 1.06;
                u.runs = 12;
                s.update_point(p.id, u);
            }
    }
    const std::string ids = std::to_string(master) + "," + std::to_string(sec_h) + "," + std::to_string(sec_E);
    const json api = body_of(cli->Get("/api/fit?studies=" + ids));
    EXPECT_EQ(api["points"], 10);          // rows of the three studies
    EXPECT_EQ(api["points_distinct"], 6);  // 4 of the master, E_cb = 0.6 and 0.7 of section E
    EXPECT_EQ(api["points_given"], 5);     // complete ones: not the running E_cb = 0.7
    EXPECT_EQ(api["points_used"], 5);

    json report;
    {
        Store s(db, true);
        const wetsweep::app::report::ReportData rep = wetsweep::app::report::load_report(s, {master, sec_h, sec_E});
        report = json::parse(wetsweep::fit_report_json(rep.fits).dump());
    }
    ASSERT_TRUE(report.is_object());
    for (auto it = report.begin(); it != report.end(); ++it) EXPECT_EQ(api[it.key()], it.value()) << it.key();
    EXPECT_EQ(api["points_given"], report["points_given"]);

    // One study alone: its own four points.
    const json one = body_of(cli->Get("/api/studies/" + std::to_string(master) + "/fit"));
    EXPECT_EQ(one["points_given"], 4);
}

// The same (L, h, E_cb, s_cb) and base seed in two boxes (section (b) at H = 7.5 and 10.5) is
// two measurements, not one shared point: their runs' scenes differ.
TEST_F(ApiTest, FitCountsOnePointInTwoBoxesTwice) {
    start();
    auto spec = [](const std::string& name, const std::string& H) {
        return R"({"name": ")" + name + R"(", "grid": {"L": 6, "h": 2}, "geometry": {"H": )" + H +
               R"(}, "protocol": {"t_max": 60, "tolerance": 0.1, "seed": 7}})";
    };
    std::vector<std::int64_t> ids;
    for (const auto& [name, H] : {std::pair<std::string, std::string>{"low", "4"}, {"tall", "6"}}) {
        auto r = post_spec(spec(name, H));
        ASSERT_TRUE(r && r->status == 201) << (r ? r->body : "no answer");
        ids.push_back(body_of(r).value("id", std::int64_t{0}));
    }
    {
        Store s(db);
        for (std::int64_t sid : ids)
            for (const auto& p : s.points(sid)) {
                wetsweep::PointUpdate u;
                u.status = wetsweep::WorkStatus::Complete;
                u.bracketed = true;
                u.F_ex = sid == ids[0] ? 1.5 : 1.2;
                u.lo = u.F_ex * 0.95;
                u.hi = u.F_ex * 1.05;
                u.runs = 12;
                s.update_point(p.id, u);
            }
    }
    const json api = body_of(cli->Get("/api/fit?studies=" + std::to_string(ids[0]) + "," + std::to_string(ids[1])));
    EXPECT_EQ(api["points"], 2);
    EXPECT_EQ(api["points_distinct"], 2);
    EXPECT_EQ(api["points_given"], 2);
}

TEST_F(ApiTest, EventsHealthAndMetrics) {
    start();
    const std::int64_t id = submit();
    json ev = body_of(cli->Get("/api/events?after=0&limit=10"));
    ASSERT_GE(ev["events"].size(), 1u);
    EXPECT_EQ(ev["events"][0]["kind"], "submitted");
    EXPECT_EQ(ev["events"][0]["study_id"], id);
    EXPECT_TRUE(ev["events"][0]["run_id"].is_null());
    const std::int64_t next = ev["next_after"];
    json none = body_of(cli->Get("/api/events?after=" + std::to_string(next)));
    EXPECT_TRUE(none["events"].empty());
    EXPECT_EQ(none["next_after"], next);
    for (const char* bad : {"/api/events?limit=0", "/api/events?limit=1001", "/api/events?limit=x", "/api/events?after=-1"})
        expect_error(cli->Get(bad), 400, "bad_parameter");

    json h = body_of(cli->Get("/healthz"));
    EXPECT_EQ(h["status"], "ok");
    EXPECT_EQ(h["version"], WETSWEEP_VERSION);
    EXPECT_EQ(h["db"]["path"], db);
    EXPECT_EQ(h["db"]["ok"], true);
    EXPECT_EQ(h["executor"], "local");

    for (int i = 0; i < 3; ++i) cli->Get("/api/studies/" + std::to_string(id));
    cli->Get("/api/studies/424242");
    cli->Get("/no/such/thing/at/all");
    auto m = cli->Get("/metrics");
    ASSERT_TRUE(m);
    EXPECT_EQ(m->status, 200);
    EXPECT_EQ(m->get_header_value("Content-Type").rfind("text/plain; version=0.0.4", 0), 0u);
    const std::string& t = m->body;
    for (const char* needle :
         {"# HELP wetsweep_runs ", "# TYPE wetsweep_runs gauge", "wetsweep_runs{state=\"queued\"} 0",
          "# TYPE wetsweep_queue_depth gauge", "wetsweep_queue_depth 5", "wetsweep_workers 2", "wetsweep_workers_busy 1",
          "wetsweep_executor_info{executor=\"local\"} 1", "# TYPE wetsweep_events_simulated_total counter",
          "wetsweep_events_simulated_total 0", "wetsweep_studies{state=\"queued\"} 1",
          "# TYPE wetsweep_http_requests_total counter",
          "wetsweep_http_requests_total{method=\"GET\",route=\"/api/studies/{id}\",code=\"200\"} 3",
          "wetsweep_http_requests_total{method=\"GET\",route=\"/api/studies/{id}\",code=\"404\"} 1",
          "wetsweep_http_requests_total{method=\"POST\",route=\"/api/studies\",code=\"201\"} 1"})
        EXPECT_NE(t.find(needle), std::string::npos) << needle << "\n" << t;
    EXPECT_EQ(t.find("424242"), std::string::npos);  // the route's pattern, never the path
    EXPECT_GT(gauge_calls.load(), 0);
}

// /metrics counts studies by state (a count in the database, not a list of every study).
TEST_F(ApiTest, MetricsCountStudiesByState) {
    start();
    const std::int64_t a = submit();
    submit();
    submit();
    ASSERT_TRUE(cli->Delete("/api/studies/" + std::to_string(a)));
    auto m = cli->Get("/metrics");
    ASSERT_TRUE(m);
    for (const char* needle : {"wetsweep_studies{state=\"queued\"} 2\n", "wetsweep_studies{state=\"canceled\"} 1\n",
                               "wetsweep_studies{state=\"running\"} 0\n", "wetsweep_studies{state=\"complete\"} 0\n",
                               "wetsweep_studies{state=\"failed\"} 0\n"})
        EXPECT_NE(m->body.find(needle), std::string::npos) << needle << "\n" << m->body;
}

TEST_F(ApiTest, PolledAnswersAreReusedBrieflyAndWritesRefreshThem) {
    ApiOptions o;
    o.cache_s = 0.5;
    start(o);
    const std::int64_t id = submit();
    const std::string path = "/api/studies/" + std::to_string(id);
    EXPECT_EQ(body_of(cli->Get(path))["progress"]["runs_queued"], 0);
    const auto changed = std::chrono::steady_clock::now();
    {
        Store s(db);  // the daemon's side
        wetsweep::RunRequest q;
        q.run_key = "k";
        q.scene_json = "{}";
        q.F = 1;
        s.add_runs(s.points(id).at(0).id, 0, {q}, "0.1.0");
    }
    // Within cache_s the answer may be the earlier one; after it, it is the new one.
    std::this_thread::sleep_until(changed + std::chrono::milliseconds(600));
    EXPECT_EQ(body_of(cli->Get(path))["progress"]["runs_queued"], 1);
    EXPECT_EQ(body_of(cli->Get(path))["status"], "running");
    // A write through the API is seen at once, by the list and by the study.
    EXPECT_EQ(body_of(cli->Get("/api/studies"))["studies"].size(), 1u);
    submit();
    EXPECT_EQ(body_of(cli->Get("/api/studies"))["studies"].size(), 2u);
    ASSERT_EQ(cli->Delete(path)->status, 202);
    EXPECT_EQ(body_of(cli->Get(path))["status"], "canceled");
    EXPECT_EQ(body_of(cli->Get("/api/studies"))["studies"][0]["status"], "canceled");
}

TEST_F(ApiTest, HeadAndOptions) {
    start();
    auto h = cli->Head("/api/studies");
    ASSERT_TRUE(h);
    EXPECT_EQ(h->status, 200);
    EXPECT_TRUE(h->body.empty());
    auto o = cli->Options("/api/studies/1");
    ASSERT_TRUE(o);
    EXPECT_EQ(o->status, 204);
    EXPECT_EQ(o->get_header_value("Allow"), "GET, HEAD, PATCH, DELETE, OPTIONS");
}

// ---------------------------------------------------------------------------------------
// Bad input: the right 4xx, a JSON error naming the problem, nothing stored

TEST_F(ApiTest, MalformedJsonIsRefused) {
    start();
    for (const char* body : {"{", "{\"name\": }", "not json", "{\"name\": \"a\",}", "[1, 2", "\"unterminated",
                             "{\"name\": \"\xff\xfe\"}", "{} trailing"}) {
        json e = expect_error(post_spec(body), 400, "malformed_json");
        EXPECT_EQ(e["message"].get<std::string>().find("[json.exception"), std::string::npos) << e;
    }
    expect_error(post_spec(""), 400, "malformed_json");
    expect_error(post_spec("   \n"), 400, "malformed_json");
    expect_nothing_stored();
}

TEST_F(ApiTest, HugeNumbersAndDeepNestingAreRefused) {
    start();
    // A number beyond the range of a double is malformed; a huge but finite one is a bad value.
    std::string spec = kSpec;
    json e = expect_error(post_spec(R"({"name": "x", "priority": 1e999, "grid": {"L": 6, "h": 2, "E_cb": 0.375, "s_cb": 0.0625}})"),
                          400, "malformed_json");
    EXPECT_NE(e["message"].get<std::string>().find("range"), std::string::npos) << e;
    json j = json::parse(kSpec);
    j["priority"] = 1e300;
    e = expect_error(post_spec(j.dump()), 422, "invalid_spec");
    EXPECT_EQ(e["fields"][0]["field"], "priority") << e;
    j = json::parse(kSpec);
    j["grid"]["L"] = 123456789012345678901234567890.0;
    e = expect_error(post_spec(j.dump()), 422, "invalid_spec");
    EXPECT_NE(e.dump().find("grid"), std::string::npos) << e;

    std::string deep(100000, '[');
    deep += std::string(100000, ']');
    e = expect_error(post_spec(deep), 400, "malformed_json");
    EXPECT_NE(e["message"].get<std::string>().find("nested"), std::string::npos) << e;
    std::string deep_obj = "{\"name\": \"x\", \"grid\": ";
    for (int i = 0; i < 70; ++i) deep_obj += "{\"a\": ";
    deep_obj += "1" + std::string(70, '}') + "}";
    expect_error(post_spec(deep_obj), 400, "malformed_json");
    expect_nothing_stored();
}

TEST_F(ApiTest, InvalidSpecsNameEveryBadField) {
    start();
    auto fields_of = [](const json& e) {
        std::vector<std::string> f;
        for (const json& x : e["fields"]) {
            EXPECT_TRUE(x["reason"].is_string() && !x["reason"].get<std::string>().empty()) << x;
            f.push_back(x["field"]);
        }
        return f;
    };
    auto has = [](const std::vector<std::string>& v, const std::string& s) {
        return std::find(v.begin(), v.end(), s) != v.end();
    };
    // Wrong types, two at once: both named.
    json j = json::parse(kSpec);
    j["name"] = 5;
    j["priority"] = "high";
    json e = expect_error(post_spec(j.dump()), 422, "invalid_spec");
    auto f = fields_of(e);
    EXPECT_TRUE(has(f, "name") && has(f, "priority")) << e;
    EXPECT_NE(e["message"].get<std::string>().find("priority"), std::string::npos);
    // An unknown field.
    j = json::parse(kSpec);
    j["colour"] = "blue";
    e = expect_error(post_spec(j.dump()), 422, "invalid_spec");
    EXPECT_TRUE(has(fields_of(e), "colour")) << e;
    j = json::parse(kSpec);
    j["grid"]["T"] = 1;
    e = expect_error(post_spec(j.dump()), 422, "invalid_spec");
    EXPECT_TRUE(has(fields_of(e), "grid.T")) << e;
    // A grid above the limit of points.
    j = json::parse(kSpec);
    j["grid"]["h"] = {{"from", 1}, {"to", 5}, {"steps", 100}};
    j["grid"]["L"] = {{"from", 6}, {"to", 20}, {"steps", 100}};
    e = expect_error(post_spec(j.dump()), 422, "invalid_spec");
    EXPECT_TRUE(has(fields_of(e), "grid")) << e;
    // Not an object; a duplicate key; a missing name.
    expect_error(post_spec("[1, 2, 3]"), 422, "invalid_spec");
    expect_error(post_spec("42"), 422, "invalid_spec");
    e = expect_error(post_spec(R"({"name": "a", "name": "b", "grid": {"L": 6, "h": 2, "E_cb": 0.375, "s_cb": 0.0625}})"),
                     422, "invalid_spec");
    EXPECT_TRUE(has(fields_of(e), "name")) << e;
    j = json::parse(kSpec);
    j.erase("name");
    e = expect_error(post_spec(j.dump()), 422, "invalid_spec");
    EXPECT_TRUE(has(fields_of(e), "name")) << e;
    expect_nothing_stored();
}

TEST_F(ApiTest, BodyLimitAndContentType) {
    ApiOptions o;
    o.body_limit = 4096;
    start(o);
    std::string big = "{\"name\": \"" + std::string(10000, 'a') + "\"}";
    auto r = post_spec(big);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 413);
    json e = json::parse(r->body, nullptr, false);
    ASSERT_TRUE(e.is_object()) << r->body;
    EXPECT_EQ(e["error"]["code"], "payload_too_large");
    // Far above the limit, with a Content-Length the server refuses before reading it all.
    std::string huge(8 << 20, ' ');
    r = post_spec(huge);
    if (r) {
        EXPECT_EQ(r->status, 413);  // the server may also just close the connection
    }
    // The wrong media type: 415, naming the header; a missing one and parameters are fine.
    e = expect_error(post_spec(kSpec, "text/plain"), 415, "unsupported_media_type");
    EXPECT_EQ(e["field"], "Content-Type");
    expect_error(post_spec(kSpec, "application/x-www-form-urlencoded"), 415, "unsupported_media_type");
    expect_nothing_stored();
    auto ok = post_spec(kSpec, "application/json; charset=utf-8");
    ASSERT_TRUE(ok);
    EXPECT_EQ(ok->status, 201) << ok->body;
    RawAnswer raw = raw_request(server->port(), "POST /api/studies HTTP/1.1\r\nHost: x\r\nConnection: close\r\n"
                                                "Content-Length: " + std::to_string(std::string(kSpec).size()) +
                                                    "\r\n\r\n" + kSpec);
    EXPECT_EQ(raw.status, 201) << raw.head << raw.body;
    // A body of unknown length is refused at once (not after the server's read timeout, with
    // the connection kept open as curl does), saying how to send one; a chunked one is read,
    // within the same limit.
    const auto t_unknown = std::chrono::steady_clock::now();
    raw = raw_request(server->port(), "POST /api/studies HTTP/1.1\r\nHost: x\r\n\r\n");
    EXPECT_LT(std::chrono::steady_clock::now() - t_unknown, std::chrono::seconds(2));
    EXPECT_EQ(raw.status, 411) << raw.head;
    EXPECT_NE(raw.body.find("\"length_required\""), std::string::npos) << raw.body;
    EXPECT_NE(raw.body.find("\"field\":\"Content-Length\""), std::string::npos) << raw.body;
    auto chunked = [](const std::string& body) {
        char len[32];
        std::snprintf(len, sizeof len, "%zx", body.size());
        return "POST /api/studies HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Type: application/json\r\n"
               "Transfer-Encoding: chunked\r\n\r\n" +
               std::string(len) + "\r\n" + body + "\r\n0\r\n\r\n";
    };
    raw = raw_request(server->port(), chunked(kSpec));
    EXPECT_EQ(raw.status, 201) << raw.head << raw.body;
    raw = raw_request(server->port(), chunked(big));
    EXPECT_EQ(raw.status, 413) << raw.head << raw.body;
    EXPECT_NE(raw.body.find("payload_too_large"), std::string::npos) << raw.body;
    Store s(db, true);
    EXPECT_EQ(s.studies().size(), 3u);
}

TEST_F(ApiTest, UnknownAndMalformedIds) {
    start();
    const std::int64_t id = submit();
    expect_error(cli->Get("/api/studies/999"), 404, "not_found");
    expect_error(cli->Delete("/api/studies/999"), 404, "not_found");
    for (const char* bad : {"/api/studies/abc", "/api/studies/0", "/api/studies/-1", "/api/studies/1.5",
                            "/api/studies/0x10", "/api/studies/007", "/api/studies/99999999999999999999",
                            "/api/studies/abc/points"}) {
        json e = expect_error(cli->Get(bad), 400, "bad_parameter");
        EXPECT_EQ(e["field"], "id") << bad;
    }
    json e = expect_error(cli->Get("/api/studies/" + std::to_string(id) + "/points/xyz/runs"), 400, "bad_parameter");
    EXPECT_EQ(e["field"], "pid");
    e = expect_error(cli->Get("/api/runs/r1"), 400, "bad_parameter");
    EXPECT_EQ(e["field"], "rid");
    expect_error(cli->Delete("/api/studies/abc"), 400, "bad_parameter");
    // A point of another study is not found under this one.
    const std::int64_t other = submit();
    std::int64_t pid_other = 0;
    {
        Store s(db, true);
        pid_other = s.points(other).at(0).id;
    }
    expect_error(cli->Get("/api/studies/" + std::to_string(id) + "/points/" + std::to_string(pid_other)), 404,
                 "not_found");
    expect_error(cli->Get("/api/studies/" + std::to_string(id) + "/points/999999/runs"), 404, "not_found");
    expect_error(cli->Get("/api/points/999999"), 404, "not_found");
    Store s(db, true);
    EXPECT_EQ(s.studies().size(), 2u);
    EXPECT_EQ(s.study(id)->status, wetsweep::WorkStatus::Queued);
}

TEST_F(ApiTest, UnknownRoutesAndWrongMethods) {
    start();
    for (const char* path : {"/api", "/api/", "/api/nope", "/api/studies/1/nope", "/api/studies/1/points/2/runs/3",
                             "/healthz/x", "/metricsx/../api"})
        expect_error(cli->Get(path), 404, "not_found");
    auto r = cli->Put("/api/studies", kSpec, "application/json");
    json e = expect_error(r, 405, "method_not_allowed");
    EXPECT_EQ(r->get_header_value("Allow"), "GET, HEAD, POST, OPTIONS");
    r = cli->Post("/api/studies/1", kSpec, "application/json");
    expect_error(r, 405, "method_not_allowed");
    EXPECT_EQ(r->get_header_value("Allow"), "GET, HEAD, PATCH, DELETE, OPTIONS");
    r = cli->Delete("/healthz");
    expect_error(r, 405, "method_not_allowed");
    EXPECT_EQ(r->get_header_value("Allow"), "GET, HEAD, OPTIONS");
    expect_error(cli->Patch("/api/runs/1", "{}", "application/json"), 405, "method_not_allowed");
    expect_error(cli->Delete("/api/studies"), 405, "method_not_allowed");
    expect_error(cli->Post("/index.html", "x", "text/plain"), 405, "method_not_allowed");
    // A request the HTTP library cannot parse: still a JSON error.
    RawAnswer raw = raw_request(server->port(), "BREW /api/studies HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
    EXPECT_EQ(raw.status, 400) << raw.head;
    EXPECT_NE(raw.body.find("\"error\""), std::string::npos) << raw.body;
    expect_nothing_stored();
}

// ---------------------------------------------------------------------------------------
// Authentication

TEST(ApiServerOptions, NonLoopbackNeedsAToken) {
    ApiOptions o;
    o.db_path = "/nonexistent/never-opened.db";
    for (const char* host : {"0.0.0.0", "192.168.1.10", "::", "example.org"}) {
        o.host = host;
        try {
            ApiServer s(o, {});
            ADD_FAILURE() << host << " accepted without a token";
        } catch (const std::runtime_error& e) {
            EXPECT_NE(std::string(e.what()).find("token"), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find(host), std::string::npos) << e.what();
        }
    }
    o.host = "0.0.0.0";
    o.token = "secret";
    EXPECT_NO_THROW(ApiServer(o, {}));
    o.token.clear();
    for (const char* host : {"127.0.0.1", "127.1.2.3", "::1", "localhost"}) {
        o.host = host;
        EXPECT_NO_THROW(ApiServer(o, {})) << host;
    }
    o.host = "127.0.0.1";
    o.threads = 0;
    EXPECT_THROW(ApiServer(o, {}), std::runtime_error);
}

TEST(ApiServerOptions, StartNamesTheAddressOrTheDatabase) {
    const fs::path dir = fresh_dir("o");
    ApiOptions o;
    o.db_path = (dir / "w.db").string();
    o.port = 0;
    ApiServer a(o, {});
    a.start();
    o.port = a.port();
    ApiServer b(o, {});
    try {
        b.start();
        ADD_FAILURE() << "two servers on one port";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(o.port)), std::string::npos) << e.what();
    }
    a.stop();
    a.stop();  // idempotent
    std::ofstream(dir / "foreign.db") << "this is not a database, and it must stay untouched";
    o.db_path = (dir / "foreign.db").string();
    o.port = 0;
    ApiServer c(o, {});
    try {
        c.start();
        ADD_FAILURE() << "a foreign file accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("foreign.db"), std::string::npos) << e.what();
    }
    std::ifstream in(dir / "foreign.db");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(text, "this is not a database, and it must stay untouched");
    fs::remove_all(dir);
}

TEST_F(ApiTest, TokenIsCheckedOnEveryRoute) {
    ApiOptions o;
    o.token = "s3cret-token";
    start(o);
    for (const char* path : {"/api/studies", "/api/studies/1", "/healthz", "/metrics", "/", "/api/nope"}) {
        auto r = cli->Get(path);
        json e = expect_error(r, 401, "unauthorized");
        EXPECT_EQ(r->get_header_value("WWW-Authenticate"), "Bearer realm=\"wetsweep\"") << path;
    }
    expect_error(post_spec(kSpec), 401, "unauthorized");
    cli->set_bearer_token_auth("wrong-token");
    expect_error(cli->Get("/api/studies"), 401, "unauthorized");
    expect_error(post_spec(kSpec), 401, "unauthorized");
    expect_error(cli->Delete("/api/studies/1"), 401, "unauthorized");
    expect_error(cli->Patch("/api/studies/1", "{\"priority\": 50}", "application/json"), 401, "unauthorized");
    cli->set_bearer_token_auth("s3cret-token-and-more");
    expect_error(cli->Get("/api/studies"), 401, "unauthorized");
    expect_nothing_stored();

    cli->set_bearer_token_auth("s3cret-token");
    auto ok = cli->Get("/api/studies");
    ASSERT_TRUE(ok);
    EXPECT_EQ(ok->status, 200);
    EXPECT_EQ(post_spec(kSpec)->status, 201);

    // A browser: ?token= once sets the cookie, which then stands for the header.
    httplib::Client b("127.0.0.1", server->port());
    auto first = b.Get("/healthz?token=s3cret-token");
    ASSERT_TRUE(first);
    EXPECT_EQ(first->status, 200);
    const std::string cookie = first->get_header_value("Set-Cookie");
    EXPECT_EQ(cookie.rfind("wetsweep_token=s3cret-token;", 0), 0u) << cookie;
    EXPECT_NE(cookie.find("HttpOnly"), std::string::npos);
    EXPECT_NE(cookie.find("SameSite=Strict"), std::string::npos);
    auto with_cookie = b.Get("/api/studies", {{"Cookie", "theme=dark; wetsweep_token=s3cret-token"}});
    ASSERT_TRUE(with_cookie);
    EXPECT_EQ(with_cookie->status, 200);
    expect_error(b.Get("/api/studies", {{"Cookie", "wetsweep_token=nope"}}), 401, "unauthorized");
    expect_error(b.Get("/api/studies?token=nope"), 401, "unauthorized");
    // The query token is for a browser's first GET only, never a write.
    expect_error(b.Post("/api/studies?token=s3cret-token", kSpec, "application/json"), 401, "unauthorized");
}

// ---------------------------------------------------------------------------------------
// POST /api/import

TEST_F(ApiTest, ImportTakesAnArchiveOnceAndRefusesBadOnes) {
    // An archive of another store holding one study.
    const std::string src = (dir / "src.db").string();
    std::string archive;
    {
        Store s(src);
        s.insert_study(wetsweep::parse_spec_text(kSpec).spec, kSpec);
        archive = wetsweep::write_archive(s, {});
    }
    ApiOptions o;
    o.token = "tok";
    o.import_limit = archive.size() + 100;
    start(o);
    // Without the token: refused, also before a large body would be read.
    expect_error(cli->Post("/api/import", archive, "application/octet-stream"), 401, "unauthorized");
    cli->set_bearer_token_auth("tok");
    auto r = cli->Post("/api/import", archive, "application/octet-stream");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    json j = json::parse(r->body);
    EXPECT_EQ(j["studies"]["added"], 1) << j;
    EXPECT_EQ(j["points"]["added"], 2) << j;
    EXPECT_EQ(j["runs"]["added"], 0) << j;
    // The imported study is seen at once, cache or not.
    auto list = cli->Get("/api/studies");
    ASSERT_TRUE(list);
    EXPECT_EQ(json::parse(list->body)["studies"].size(), 1u);
    // Again: nothing added, the study matched.
    r = cli->Post("/api/import", archive, "application/octet-stream");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    j = json::parse(r->body);
    EXPECT_EQ(j["studies"]["added"], 0) << j;
    EXPECT_EQ(j["studies"]["matched"], 1) << j;
    // Refusals, each naming what is wrong; nothing stored.
    std::string damaged = archive;
    damaged[damaged.size() / 2] = static_cast<char>(damaged[damaged.size() / 2] ^ 1);
    json e = expect_error(cli->Post("/api/import", damaged, "application/octet-stream"), 422, "damaged_archive");
    EXPECT_NE(e["message"].get<std::string>().find("checksum"), std::string::npos) << e;
    e = expect_error(cli->Post("/api/import", archive.substr(0, 40), "application/octet-stream"), 422,
                     "damaged_archive");
    EXPECT_NE(e["message"].get<std::string>().find("truncated"), std::string::npos) << e;
    std::string newer = archive;
    newer[12] = 7;
    e = expect_error(cli->Post("/api/import", newer, "application/octet-stream"), 422, "unsupported_archive");
    EXPECT_NE(e["message"].get<std::string>().find("format 7"), std::string::npos) << e;
    expect_error(cli->Post("/api/import", kSpec, "application/octet-stream"), 422, "not_an_archive");
    e = expect_error(cli->Post("/api/import", archive, "application/x-www-form-urlencoded"), 415,
                     "unsupported_media_type");
    EXPECT_NE(e["message"].get<std::string>().find("octet-stream"), std::string::npos) << e;
    expect_error(cli->Post("/api/import", "", "application/octet-stream"), 400, "empty_body");
    expect_error(cli->Post("/api/import", archive + std::string(200, 'x'), "application/octet-stream"), 413,
                 "payload_too_large");
    expect_error(cli->Get("/api/import"), 405, "method_not_allowed");
    Store s(db, true);
    EXPECT_EQ(s.studies().size(), 1u);
    EXPECT_EQ(s.points(s.studies()[0].id).size(), 2u);
}

// ---------------------------------------------------------------------------------------
// Static files

TEST_F(ApiTest, StaticFilesNeverLeaveTheWebDirectory) {
    const fs::path web = dir / "web";
    fs::create_directories(web / "assets");
    fs::create_directories(dir / "outside");
    std::ofstream(web / "index.html") << "<!doctype html><title>wetsweep</title>";
    std::ofstream(web / "assets" / "app.js") << "console.log(1);";
    std::ofstream(web / ".hidden") << "hidden";
    std::ofstream(dir / "secret.txt") << "SECRET";
    std::ofstream(dir / "outside" / "x.js") << "SECRET";
    fs::create_symlink(dir / "secret.txt", web / "link.txt");
    fs::create_directory_symlink(dir / "outside", web / "linkdir");
    fs::create_symlink(web / "assets" / "app.js", web / "inside.js");  // a symlink within: fine
    ApiOptions o;
    o.web_dir = web.string();
    start(o);

    for (const char* path : {"/", "/web", "/web/", "/index.html"}) {
        auto r = cli->Get(path);
        ASSERT_TRUE(r) << path;
        EXPECT_EQ(r->status, 200) << path;
        EXPECT_EQ(r->body, "<!doctype html><title>wetsweep</title>") << path;
        EXPECT_EQ(r->get_header_value("Content-Type"), "text/html; charset=utf-8");
        EXPECT_EQ(r->get_header_value("Cache-Control"), "no-cache");
    }
    for (const char* path : {"/web/assets/app.js", "/assets/app.js", "/inside.js"}) {
        auto r = cli->Get(path);
        ASSERT_TRUE(r) << path;
        EXPECT_EQ(r->status, 200) << path;
        EXPECT_EQ(r->body, "console.log(1);");
        EXPECT_EQ(r->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
    }
    const int port = server->port();
    for (const std::string target :
         {"/web/../secret.txt", "/../secret.txt", "/web/%2e%2e/secret.txt", "/%2E%2E/secret.txt",
          "/web/..%2fsecret.txt", "/web/assets/%2e%2e/%2e%2e/secret.txt", "/web/%2e%2e%2fsecret.txt",
          "/web//etc/passwd", "//etc/passwd", "/web/%2fetc%2fpasswd", "/web/link.txt", "/link.txt",
          "/web/linkdir/x.js", "/linkdir/x.js", "/web/.hidden", "/.hidden", "/web/assets/./app.js",
          "/web/assets\\..\\..\\secret.txt", "/web/%00index.html", "/web/index.html%00.js", "/web/nope.js",
          "/web/assets", "/web/%252e%252e/secret.txt"}) {
        RawAnswer a = raw_get(port, target);
        EXPECT_EQ(a.status, 404) << target << "\n" << a.head << "\n" << a.body;
        EXPECT_EQ(a.body.find("SECRET"), std::string::npos) << target;
        EXPECT_NE(a.body.find("\"not_found\""), std::string::npos) << target << ": " << a.body;
    }
}

TEST_F(ApiTest, WithoutAWebDirectoryTheRootSaysSo) {
    start();
    json e = expect_error(cli->Get("/"), 404, "not_found");
    EXPECT_NE(e["message"].get<std::string>().find("web"), std::string::npos) << e;
}

// ---------------------------------------------------------------------------------------
// Concurrency

TEST_F(ApiTest, ASlowClientDoesNotBlockOthers) {
    ApiOptions o;
    o.threads = 4;
    o.read_timeout_s = 3;
    start(o);
    const std::int64_t id = submit();
    // Two clients that connect and send half a request, then nothing.
    std::vector<int> slow;
    for (int i = 0; i < 2; ++i) {
        const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in addr{};
        addr.sin_family = AF_INET;
        addr.sin_port = htons(static_cast<std::uint16_t>(server->port()));
        addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
        const char part[] = "GET /api/studies HTTP/1.1\r\nHost: x\r\n";
        ::send(fd, part, sizeof part - 1, MSG_NOSIGNAL);
        slow.push_back(fd);
    }
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 20; ++i) {
        auto r = cli->Get("/api/studies/" + std::to_string(id));
        ASSERT_TRUE(r);
        EXPECT_EQ(r->status, 200);
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(s, 2.0) << "20 requests took " << s << " s beside two stalled clients";
    for (int fd : slow) ::close(fd);
}

TEST_F(ApiTest, ConcurrentReadersAndWriters) {
    start();
    submit();
    std::atomic<int> bad{0};
    std::vector<std::thread> threads;
    for (int t = 0; t < 6; ++t) {
        threads.emplace_back([&, t] {
            httplib::Client c("127.0.0.1", server->port());
            for (int i = 0; i < 30; ++i) {
                httplib::Result r = (t == 0 && i % 5 == 0) ? c.Post("/api/studies", kSpec, "application/json")
                                                           : c.Get(i % 2 ? "/api/studies" : "/api/studies/1/points");
                if (!r || (r->status != 200 && r->status != 201)) ++bad;
            }
        });
    }
    for (auto& th : threads) th.join();
    EXPECT_EQ(bad.load(), 0);
    Store s(db, true);
    EXPECT_EQ(s.studies().size(), 7u);
}

// ---------------------------------------------------------------------------------------
// An archive is input like any other (issue 29)

std::string source_file(const std::string& rel) {
    std::ifstream in(std::string(WETSWEEP_SOURCE_DIR) + "/" + rel, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::string sql_text(const std::string& db, const std::string& sql) {
    sqlite3* h = nullptr;
    sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr);
    std::string out;
    if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_text(st, 0))
        out = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    sqlite3_finalize(st);
    sqlite3_close(h);
    return out;
}

// Each hand-made archive of tests/fuzz/archive_regressions is refused with the status, code and
// field below; the daemon stays up and the store holds nothing of them. On main f33cfa7 the deep
// ones imported with 200 and the next GET of the study killed the process (SIGSEGV), the
// version-number one answered 500, the ids were kept.
TEST_F(ApiTest, HandMadeArchivesAreRefusedNamingTheFieldAndTheDaemonStaysUp) {
    start();
    struct Case {
        const char* file;
        int status;
        const char* code;
        const char* field;
    };
    const Case cases[] = {
        {"deep-spec.wsa", 422, "invalid_archive", "studies[0].spec_json"},
        {"deep-point.wsa", 422, "invalid_archive", "points[0].point_json"},
        {"deep-series.wsa", 422, "invalid_archive", "runs[0].series_json"},
        {"version-number.wsa", 422, "invalid_archive", "wetsweep_version"},
        {"study-id-max.wsa", 422, "invalid_archive", "studies[0].id"},
        {"study-id-zero.wsa", 422, "invalid_archive", "studies[0].id"},
        {"study-id-negative.wsa", 422, "invalid_archive", "studies[0].id"},
        {"run-id-max.wsa", 422, "invalid_archive", "runs[0].id"},
        {"spec-L-negative.wsa", 422, "invalid_archive", "studies[0].spec_json"},
        {"point-round-text.wsa", 422, "invalid_archive", "points[0].round"},
        {"point-L-huge.wsa", 422, "invalid_archive", "points[0].point_json"},
        {"claims-512MiB.wsa", 413, "archive_too_large", nullptr},
    };
    for (const Case& c : cases) {
        const std::string bytes = source_file(std::string("tests/fuzz/archive_regressions/") + c.file);
        ASSERT_FALSE(bytes.empty()) << c.file;
        json e = expect_error(cli->Post("/api/import", bytes, "application/octet-stream"), c.status, c.code);
        if (c.field) {
            EXPECT_EQ(e.value("field", ""), c.field) << c.file << ": " << e;
        }
        EXPECT_NE(e.value("message", "").find("nothing was imported"), std::string::npos) << e;
        auto h = cli->Get("/healthz");
        ASSERT_TRUE(h) << c.file << ": the daemon is down";
        EXPECT_EQ(h->status, 200);
    }
    expect_nothing_stored();
    EXPECT_EQ(sql_text(db, "PRAGMA integrity_check"), "ok");
    // The same archive unchanged: imported, and every view of it reads.
    auto r = cli->Post("/api/import", source_file("tests/fuzz/archive_regressions/good.wsa"), "application/octet-stream");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    const std::string pid = sql_text(db, "SELECT id FROM points"), rid = sql_text(db, "SELECT id FROM runs");
    for (const std::string& path : {std::string("/api/studies/1"), "/api/points/" + pid, "/api/runs/" + rid + "?series=1"}) {
        auto g = cli->Get(path);
        ASSERT_TRUE(g) << path;
        EXPECT_EQ(g->status, 200) << path << ": " << g->body;
    }
    // New studies take the next small id.
    EXPECT_EQ(submit(), 2);
}

// A store that already holds values nested a million levels deep (written before the bounds,
// or by hand): the study, its point and its run's series read as null, and the daemon stays up.
// On main f33cfa7 each of these GETs killed the process with SIGSEGV.
TEST_F(ApiTest, DeepValuesAlreadyStoredAreReadAsNullWithoutRecursing) {
    std::int64_t id = 0, pid = 0, rid = 0;
    {
        Store s(db);
        id = s.insert_study(wetsweep::parse_spec_text(kSpec).spec, kSpec);
        pid = s.points(id).at(0).id;
        wetsweep::RunRequest q;
        q.run_key = "k1";
        q.scene_json = R"({"L": 6, "F": 1.25})";
        q.F = 1.25;
        q.seed = 7;
        rid = s.add_runs(pid, 0, {q}, "0.1.0").at(0);
        wetsweep::RunResult x;
        x.outcome = wetsweep::Outcome::Arrested;
        x.stop_reason = "decided";
        x.t_end = 42;
        x.series_json = std::string(1000000, '[') + std::string(1000000, ']');
        s.mark_run_done(rid, x);
    }
    {
        sqlite3* h = nullptr;
        ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
        std::string nested;
        for (int i = 0; i < 100000; ++i) nested += "{\"a\":";
        nested += "1" + std::string(100000, '}');
        for (const char* sql : {"UPDATE studies SET spec_json=?1", "UPDATE points SET point_json=?1"}) {
            sqlite3_stmt* st = nullptr;
            sqlite3_prepare_v2(h, sql, -1, &st, nullptr);
            sqlite3_bind_text(st, 1, nested.data(), static_cast<int>(nested.size()), SQLITE_TRANSIENT);
            EXPECT_EQ(sqlite3_step(st), SQLITE_DONE);
            sqlite3_finalize(st);
        }
        sqlite3_close(h);
    }
    start();
    auto g = cli->Get("/api/studies/" + std::to_string(id));
    ASSERT_TRUE(g) << "the daemon is down";
    ASSERT_EQ(g->status, 200) << g->body;
    EXPECT_TRUE(json::parse(g->body)["spec"].is_null()) << g->body.substr(0, 200);
    g = cli->Get("/api/points/" + std::to_string(pid));
    ASSERT_TRUE(g) << "the daemon is down";
    ASSERT_EQ(g->status, 200) << g->body;
    EXPECT_TRUE(json::parse(g->body)["settings"].is_null()) << g->body.substr(0, 200);
    g = cli->Get("/api/runs/" + std::to_string(rid) + "?series=1");
    ASSERT_TRUE(g) << "the daemon is down";
    ASSERT_EQ(g->status, 200) << g->body;
    EXPECT_TRUE(json::parse(g->body)["series"].is_null()) << g->body.substr(0, 200);
    g = cli->Get("/api/studies/" + std::to_string(id) + "/points");
    ASSERT_TRUE(g) << "the daemon is down";
    auto h = cli->Get("/healthz");
    ASSERT_TRUE(h);
    EXPECT_EQ(h->status, 200);
}

// The decompressed size is a daemon setting (ApiOptions::import_payload_limit), refused from the
// header before the write lock: a submission made meanwhile is never held behind it.
TEST_F(ApiTest, ImportPayloadLimitIsRefusedFromTheHeader) {
    const std::string src = (dir / "src.db").string();
    std::string archive;
    {
        Store s(src);
        s.insert_study(wetsweep::parse_spec_text(kSpec).spec, kSpec);
        archive = wetsweep::write_archive(s, {});
    }
    ApiOptions o;
    o.import_payload_limit = 1000;  // below this archive's content
    start(o);
    json e = expect_error(cli->Post("/api/import", archive, "application/octet-stream"), 413, "archive_too_large");
    EXPECT_NE(e["message"].get<std::string>().find("above the limit of 1000 bytes"), std::string::npos) << e;
    expect_nothing_stored();
}

// RFC 9112, 6.3: a Content-Length that is not one decimal number is a 400, before any body is
// read; the library alone read "12abc", and the first of two different ones, as 12.
TEST_F(ApiTest, ConflictingOrMalformedContentLengthIs400) {
    start();
    const std::string body = std::string(kSpec);
    const std::string n = std::to_string(body.size());
    for (const std::string& headers :
         {"Content-Length: " + n + "\r\nContent-Length: 12\r\n", "Content-Length: " + n + "abc\r\n",
          "Content-Length: -" + n + "\r\n", "Content-Length: " + n + ", " + n + "\r\n",
          "Content-Length: 0x" + n + "\r\n"}) {
        RawAnswer a = raw_request(server->port(), "POST /api/studies HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n" +
                                                      headers + "\r\n" + body);
        EXPECT_EQ(a.status, 400) << headers << a.head << a.body;
        const json j = json::parse(a.body, nullptr, false);
        EXPECT_EQ(j.is_object() ? j["error"].value("code", "") : "", "bad_content_length") << headers << a.body;
    }
    expect_nothing_stored();
    // The same value twice is one length (RFC 9110, 8.6): accepted.
    RawAnswer a = raw_request(server->port(), "POST /api/studies HTTP/1.1\r\nHost: x\r\nConnection: close\r\n"
                                              "Content-Type: application/json\r\nContent-Length: " + n +
                                                  "\r\nContent-Length: " + n + "\r\n\r\n" + body);
    EXPECT_EQ(a.status, 201) << a.head << a.body;
}

}  // namespace
