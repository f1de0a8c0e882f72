#include "orchestrator/store/archive.hpp"

#include <lzma.h>
#include <openssl/evp.h>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/spec/scene_json.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/store.hpp"
#include "schema_sql.hpp"

namespace wetsweep {

using nlohmann::json;
using Kind = ArchiveError::Kind;

namespace {

// "\x89" keeps the file from looking like text; "\r\n" and "\x1a\n" catch a transfer that
// rewrote line ends (as PNG's signature does).
constexpr char kMagic[] = "\x89WSWPARC\r\n\x1a\n";
constexpr std::size_t kMagicSize = sizeof kMagic - 1;  // 12
constexpr std::size_t kDigestSize = 32;                // SHA-256
constexpr std::uint32_t kXzPreset = 6;                 // xz's default: ~94 MiB to compress, ~9 MiB to read

std::string producer() {
    return std::string("wetsweep ") + WETSWEEP_VERSION + " (engine " + WETSWEEP_VERSION + ", store schema " +
           std::to_string(Store::kSchemaVersion) + ")";
}

void put_le(std::string& out, std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
std::uint64_t get_le(const std::string& in, std::size_t at, int bytes) {
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(in[at + i])) << (8 * i);
    return v;
}

std::string sha256(const char* data, std::size_t n) {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    if (EVP_Digest(data, n, md, &len, EVP_sha256(), nullptr) != 1 || len != kDigestSize)
        throw std::runtime_error("SHA-256 is unavailable (libcrypto)");
    return std::string(reinterpret_cast<const char*>(md), len);
}

std::string hex(const std::string& s) {
    static const char* d = "0123456789abcdef";
    std::string out;
    for (unsigned char c : s) {
        out.push_back(d[c >> 4]);
        out.push_back(d[c & 15]);
    }
    return out;
}

std::string bytes_text(std::uint64_t n) { return std::to_string(n) + (n == 1 ? " byte" : " bytes"); }

[[noreturn]] void refuse(Kind k, const std::string& why, const std::string& field = "") {
    throw ArchiveError(k, why, field);
}

// What a file that is not an archive looks like, for the message.
std::string file_type(const std::string& b) {
    auto starts = [&](const char* p, std::size_t n) { return b.size() >= n && std::memcmp(b.data(), p, n) == 0; };
    if (starts("SQLite format 3", 16)) return ": it is an SQLite database (a wetsweep store? give it as --db)";
    if (starts("\x1f\x8b", 2)) return ": it is a gzip file";
    if (starts("\xfd" "7zXZ\0", 6)) return ": it is an xz file";
    if (starts("PK\x03\x04", 4)) return ": it is a zip file";
    const std::size_t first = b.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && (b[first] == '{' || b[first] == '[')) return ": it is JSON text (a study spec?)";
    return " (it does not start with an archive's header)";
}

}  // namespace

// ---------------------------------------------------------------------------------------
// The container
//
//   offset   size  what
//   0        12    magic "\x89WSWPARC\r\n\x1a\n"
//   12       4     format version, little-endian (1)
//   16       2     length n of the producer text
//   18       n     producer: "wetsweep 0.1.0 (engine 0.1.0, store schema 1)"
//   18+n     8     payload size once decompressed
//   26+n     8     compressed size c
//   34+n     c     the payload (JSON, see write_archive), xz-compressed (CRC64 inside)
//   34+n+c   32    SHA-256 of every byte before it
// Every later format keeps the first 18 + n bytes, so a newer archive is named as such.

std::string pack_archive(const std::string& payload, std::uint32_t format) {
    if (payload.size() > kArchiveMaxPayload)
        throw std::runtime_error("the archive's content (" + bytes_text(payload.size()) + ") is above the limit of " +
                                 bytes_text(kArchiveMaxPayload));
    std::string xz(lzma_stream_buffer_bound(payload.size()), '\0');
    std::size_t xz_size = 0;
    const lzma_ret rc = lzma_easy_buffer_encode(kXzPreset, LZMA_CHECK_CRC64, nullptr,
                                                reinterpret_cast<const std::uint8_t*>(payload.data()), payload.size(),
                                                reinterpret_cast<std::uint8_t*>(&xz[0]), &xz_size, xz.size());
    if (rc != LZMA_OK) throw std::runtime_error("xz compression failed (liblzma code " + std::to_string(rc) + ")");
    xz.resize(xz_size);
    const std::string who = producer();
    std::string out(kMagic, kMagicSize);
    put_le(out, format, 4);
    put_le(out, who.size(), 2);
    out += who;
    put_le(out, payload.size(), 8);
    put_le(out, xz.size(), 8);
    out += xz;
    out += sha256(out.data(), out.size());
    return out;
}

std::string unpack_archive(const std::string& b, std::uint32_t* format_out, const ArchiveLimits& limits) {
    const std::uint64_t size = b.size();
    if (size == 0) refuse(Kind::not_archive, "the file is empty, not a wetsweep archive");
    const std::size_t prefix = std::min<std::size_t>(b.size(), kMagicSize);
    if (std::memcmp(b.data(), kMagic, prefix) != 0)
        refuse(Kind::not_archive, "not a wetsweep archive" + file_type(b));
    auto truncated = [&](const std::string& where) {
        refuse(Kind::damaged, "the archive is truncated: it ends after " + bytes_text(size) + ", " + where);
    };
    if (size < 18) truncated("inside its header");
    const std::uint32_t format = static_cast<std::uint32_t>(get_le(b, 12, 4));
    const std::size_t n = static_cast<std::size_t>(get_le(b, 16, 2));
    const bool named = size >= 18 + n;
    const std::string who = named ? b.substr(18, n) : std::string("an unknown wetsweep");
    if (format > kArchiveFormat)
        refuse(Kind::unsupported, "the archive has format " + std::to_string(format) + ", written by " + who +
                                      "; this wetsweep (" WETSWEEP_VERSION ") reads formats 1 to " +
                                      std::to_string(kArchiveFormat) + ": upgrade wetsweep to import it");
    if (format == 0) refuse(Kind::unsupported, "the archive has format 0, which no wetsweep writes");
    if (size < 34 + n) truncated("inside its header");
    const std::uint64_t payload_size = get_le(b, 18 + n, 8);
    const std::uint64_t xz_size = get_le(b, 26 + n, 8);
    const std::uint64_t head = 34 + n;
    if (xz_size > size) truncated("where its header announces " + bytes_text(head + xz_size + kDigestSize));
    const std::uint64_t expected = head + xz_size + kDigestSize;
    if (size < expected) truncated("where its header announces " + bytes_text(expected));
    if (size > expected)
        refuse(Kind::damaged, "the archive is damaged: " + bytes_text(size - expected) +
                                  " follow the end its header announces (" + bytes_text(expected) + ")");
    const std::string digest = sha256(b.data(), static_cast<std::size_t>(head + xz_size));
    const std::string stored = b.substr(static_cast<std::size_t>(head + xz_size));
    if (digest != stored)
        refuse(Kind::damaged, "the archive is damaged: checksum mismatch (SHA-256 of its content is " +
                                  hex(digest).substr(0, 16) + "..., its trailer says " + hex(stored).substr(0, 16) +
                                  "...)");
    // Both bounds from the header alone, before a byte is allocated or decoded: a few hundred
    // bytes announcing 512 MiB once cost that much memory (and the writer's lock) until the
    // decoder found the lie.
    const std::uint64_t max_payload = std::min(limits.max_payload, kArchiveMaxPayload);
    if (payload_size > max_payload)
        refuse(Kind::too_large, "the archive's content (" + bytes_text(payload_size) + " once decompressed) is above " +
                                    "the limit of " + bytes_text(max_payload));
    if (limits.max_ratio > 0 && payload_size / limits.max_ratio > size)
        refuse(Kind::too_large, "the archive's content (" + bytes_text(payload_size) + " once decompressed) is more than " +
                                    std::to_string(limits.max_ratio) + " times the archive's " + bytes_text(size) +
                                    ", above what this wetsweep decompresses");
    // Decoded in steps, the output grown only as the content really decodes (to at most one
    // byte past the announced size, which is then refused).
    lzma_stream strm = LZMA_STREAM_INIT;
    if (lzma_stream_decoder(&strm, 256ull << 20, 0) != LZMA_OK)
        throw std::runtime_error("xz decompression is unavailable (liblzma)");
    struct End {
        lzma_stream* s;
        ~End() { lzma_end(s); }
    } end{&strm};
    std::string out;
    strm.next_in = reinterpret_cast<const std::uint8_t*>(b.data() + head);
    strm.avail_in = static_cast<std::size_t>(xz_size);
    std::size_t out_pos = 0;
    lzma_ret rc = LZMA_OK;
    while (rc == LZMA_OK) {
        if (out_pos == out.size()) {
            if (out.size() > payload_size) break;  // decodes to more than announced
            const std::uint64_t grown = std::max<std::uint64_t>(std::uint64_t{1} << 20, 2 * out.size());
            out.resize(static_cast<std::size_t>(std::min<std::uint64_t>(payload_size + 1, grown)));
        }
        strm.next_out = reinterpret_cast<std::uint8_t*>(&out[out_pos]);
        strm.avail_out = out.size() - out_pos;
        rc = lzma_code(&strm, LZMA_FINISH);
        out_pos = out.size() - strm.avail_out;
    }
    if (rc != LZMA_STREAM_END || out_pos != payload_size || strm.avail_in != 0)
        refuse(Kind::damaged, "the archive is damaged: its compressed content does not decode to the " +
                                  bytes_text(payload_size) + " its header announces (liblzma code " +
                                  std::to_string(rc) + ")");
    out.resize(out_pos);
    if (format_out) *format_out = format;
    return out;
}

// ---------------------------------------------------------------------------------------
// Rows as JSON objects, column by column (so columns added by a later schema travel too)

namespace {

struct Stmt {
    sqlite3* db;
    sqlite3_stmt* st = nullptr;
    Stmt(sqlite3* d, const std::string& sql) : db(d) {
        if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK)
            throw StoreError(std::string("database: ") + sqlite3_errmsg(db) + " (preparing: " + sql + ")");
    }
    ~Stmt() { sqlite3_finalize(st); }
    Stmt(const Stmt&) = delete;
    Stmt& operator=(const Stmt&) = delete;
    bool row() {
        const int rc = sqlite3_step(st);
        if (rc == SQLITE_ROW) return true;
        if (rc == SQLITE_DONE) return false;
        throw StoreError(std::string("database: ") + sqlite3_errmsg(db));
    }
    Stmt& bind(int i, std::int64_t v) {
        sqlite3_bind_int64(st, i, v);
        return *this;
    }
    Stmt& bind(int i, const std::string& v) {
        sqlite3_bind_text(st, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
        return *this;
    }
    std::int64_t integer(int c) { return sqlite3_column_int64(st, c); }
    std::string text(int c) {
        const unsigned char* p = sqlite3_column_text(st, c);
        return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(st, c)))
                 : std::string();
    }
};

json row_object(Stmt& s, const std::string& table) {
    json o = json::object();
    const int n = sqlite3_column_count(s.st);
    for (int c = 0; c < n; ++c) {
        const std::string name = sqlite3_column_name(s.st, c);
        switch (sqlite3_column_type(s.st, c)) {
        case SQLITE_NULL: o[name] = nullptr; break;
        case SQLITE_INTEGER: o[name] = s.integer(c); break;
        case SQLITE_FLOAT: o[name] = sqlite3_column_double(s.st, c); break;
        case SQLITE_TEXT: o[name] = s.text(c); break;
        default: throw std::runtime_error("cannot archive column " + table + "." + name + ": it holds binary data");
        }
    }
    return o;
}

// Binds a JSON scalar of the archive: null, integers, reals (a real that happens to be
// integral stays a real: 1.0 is written "1.0"), strings.
void bind_value(sqlite3_stmt* st, int i, const json& v, const std::string& where) {
    if (v.is_null()) sqlite3_bind_null(st, i);
    else if (v.is_boolean()) sqlite3_bind_int64(st, i, v.get<bool>() ? 1 : 0);
    else if (v.is_number_integer() && (v.is_number_unsigned() ? v.get<std::uint64_t>() <= INT64_MAX : true))
        sqlite3_bind_int64(st, i, v.get<std::int64_t>());
    else if (v.is_number_float()) sqlite3_bind_double(st, i, v.get<double>());
    else if (v.is_string()) {
        const std::string& s = v.get_ref<const std::string&>();
        sqlite3_bind_text(st, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
    } else refuse(Kind::damaged, "the archive is damaged: " + where + " is not a number, a string or null");
}

// The columns of a run that depend on the machine it ran on: never archived nor imported.
bool machine_column(const std::string& c) { return c == "dir" || c == "job_id"; }
// What a run that had not finished keeps: what is needed to compute it again.
// A run queued to be continued keeps its horizon and its record of the earlier ones (it is
// computed to that horizon, from its start where its checkpoint is not at hand), and the CPU
// already spent on it (attempts a stop or a lost job cut short), which the budget counts.
const std::set<std::string> kRequestColumns = {"id", "run_key", "engine_version", "scene_json", "F", "seed",
                                               "status", "created_at", "horizon", "continued_from", "cpu_s"};
// A continuation (a request whose continued_from is not empty) keeps the result of the horizon
// it was last computed to as well: the store shows it until the longer horizon's arrives, and
// a store rebuilt from the archive shows the same (without it, L = 60's point 26 read two of
// its runs as never run while they were being continued from 600 to 1,200). Which machine ran
// the attempts (host, times, attempts, failures) stays behind as for any request.
const std::set<std::string> kEarlierResultColumns = {"outcome", "stop_reason", "verdict", "outcome_rho",
                                                     "verdict_rho", "t_decided_rho", "t_decided", "t_end",
                                                     "events", "wall_s", "summary_json", "series_json"};
// A request row holds a continuation's earlier result.
bool carries_earlier_result(const json& row) {
    const json cf = row.value("continued_from", json()), o = row.value("outcome", json());
    return cf.is_string() && !cf.get_ref<const std::string&>().empty() && cf.get_ref<const std::string&>() != "[]" &&
           o.is_string() && !o.get_ref<const std::string&>().empty();
}

// The checked payload of an archive (import's checks, the header's format returned too).
json read_payload(const std::string& bytes, std::uint32_t* format);

// How far a run's result goes: the horizon it was watched to, or (a run that ran to its scene's
// t_max, horizon NULL) where it ended. The engine is deterministic, so a run key and this
// horizon are its result, wherever it was computed.
double reached(const json& row) {
    const json h = row.value("horizon", json()), t = row.value("t_end", json());
    if (h.is_number() && h.get<double>() > 0) return h.get<double>();
    return t.is_number() ? t.get<double>() : 0;
}

// What the bases of a continuation hold: the finished runs by run key (the archived row of a
// whole base; for a base that is itself a continuation, how far its own base had them), and
// the stored update time of each study (by submission: spec text and time) and point (by its
// study and idx), so that an importing store whose rows are still the base's takes the new
// ones whole.
struct BaseIndex {
    using StudyKey = std::pair<std::string, double>;
    std::map<std::string, json> rows;
    std::map<std::string, double> stub_reached;
    std::map<StudyKey, double> study_updated;
    std::map<std::pair<StudyKey, std::int64_t>, double> point_updated;
    json listing = json::array();  // {"file", "sha256"} of each base, as given

    static StudyKey study_key(const json& study) {
        return {study.at("spec_json").get<std::string>(), study.at("created_at").get<double>()};
    }

    explicit BaseIndex(const std::vector<ArchiveBase>& bases) {
        for (const ArchiveBase& b : bases) {
            json j;
            try {
                j = read_payload(b.bytes, nullptr);
            } catch (const ArchiveError& e) {
                throw ArchiveError(e.kind, "the base archive " + b.name + ": " + e.what());
            }
            for (json& r : j["runs"])
                if (r["status"] == to_string(RunStatus::Done)) {
                    std::string key = r["run_key"].get<std::string>();
                    rows[std::move(key)] = std::move(r);
                }
            if (j.contains("base_runs"))
                for (const json& r : j["base_runs"]) stub_reached[r["run_key"].get<std::string>()] = r["reached"].get<double>();
            std::map<std::int64_t, StudyKey> by_id;
            for (const json& st : j["studies"]) {
                by_id[st["id"].get<std::int64_t>()] = study_key(st);
                study_updated[study_key(st)] = st.value("updated_at", 0.0);
            }
            for (const json& pt : j["points"])
                point_updated[{by_id.at(pt["study_id"].get<std::int64_t>()), pt["idx"].get<std::int64_t>()}] =
                    pt.value("updated_at", 0.0);
            listing.push_back({{"file", b.name}, {"sha256", hex(sha256(b.bytes.data(), b.bytes.size()))}});
        }
    }
    // The base holds this finished run as the store does: the same row, or, through a base's
    // base, the same result (as far).
    bool holds(const json& row) const {
        const std::string& key = row.at("run_key").get_ref<const std::string&>();
        const auto r = rows.find(key);
        if (r != rows.end()) return r->second == row;
        const auto f = stub_reached.find(key);
        return f != stub_reached.end() && reached(row) == f->second;
    }
};

}  // namespace

// The payload: one JSON object, keys sorted (nlohmann's objects are ordered), rows by id.
//   {"format": "wetsweep-archive", "format_version": 1, "wetsweep_version": "0.1.0",
//    "engine_version": "0.1.0", "schema_version": 1,
//    "studies": [{column: value, ...}], "points": [...], "runs": [...],
//    "links": [{"point_id", "run_id", "round"}]}
// Runs that are done carry every column but dir and job_id; any other run is a request
// (kRequestColumns; a continued run also its earlier result, kEarlierResultColumns) with
// status "queued". A continuation (format 2) adds
//   "base": [{"file", "sha256"}], "base_runs": [{"id", "run_key", "reached"}],
//   "base_studies": [{"id", "updated_at"}], "base_points": [{"id", "updated_at"}]
// and leaves out of "runs" the finished runs its bases hold as they are, which links still
// name by id through "base_runs"; base_studies and base_points give the update time of the
// base's row of each study and point the base has.
std::string write_archive(Store& store, const std::vector<std::int64_t>& ids_in, ArchiveSummary* summary,
                          const std::vector<ArchiveBase>& bases) {
    const BaseIndex base(bases);
    json studies = json::array(), points = json::array(), runs = json::array(), links = json::array();
    json base_runs = json::array(), base_studies = json::array(), base_points = json::array();
    ArchiveSummary sum;
    store.transaction([&] {
        sqlite3* db = store.connection();
        std::vector<std::int64_t> ids = ids_in;
        if (ids.empty()) {
            Stmt s(db, "SELECT id FROM studies ORDER BY id");
            while (s.row()) ids.push_back(s.integer(0));
        }
        std::sort(ids.begin(), ids.end());
        ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
        std::set<std::int64_t> run_ids;
        std::map<std::int64_t, json> point_rows;
        std::set<std::tuple<std::int64_t, std::int64_t, std::int64_t>> link_rows;
        std::map<std::pair<std::int64_t, std::int64_t>, double> link_horizons;  // the links' horizons (version 4), when set
        for (std::int64_t id : ids) {
            Stmt s(db, "SELECT * FROM studies WHERE id=?");
            s.bind(1, id);
            if (!s.row()) throw std::runtime_error("no study " + std::to_string(id) + " in " + store.path());
            studies.push_back(row_object(s, "studies"));
            Stmt p(db, "SELECT * FROM points WHERE study_id=?");
            p.bind(1, id);
            while (p.row()) {
                json row = row_object(p, "points");
                const std::int64_t pid = row.at("id").get<std::int64_t>();
                point_rows[pid] = std::move(row);
            }
            Stmt l(db,
                   "SELECT pr.point_id, pr.run_id, pr.round, pr.horizon FROM point_runs pr JOIN points p ON "
                   "p.id=pr.point_id WHERE p.study_id=?");
            l.bind(1, id);
            while (l.row()) {
                link_rows.emplace(l.integer(0), l.integer(1), l.integer(2));
                if (sqlite3_column_type(l.st, 3) != SQLITE_NULL)
                    link_horizons[{l.integer(0), l.integer(1)}] = sqlite3_column_double(l.st, 3);
                run_ids.insert(l.integer(1));
            }
        }
        for (auto& [pid, row] : point_rows) points.push_back(std::move(row));
        for (const auto& [pid, rid, round] : link_rows) {
            json link = {{"point_id", pid}, {"run_id", rid}, {"round", round}};
            const auto h = link_horizons.find({pid, rid});
            if (h != link_horizons.end()) link["horizon"] = h->second;  // only when set: older archives' bytes stay
            links.push_back(std::move(link));
        }
        for (std::int64_t rid : run_ids) {
            Stmt s(db, "SELECT * FROM runs WHERE id=?");
            s.bind(1, rid);
            if (!s.row()) throw std::runtime_error("run " + std::to_string(rid) + " is linked but missing");
            json row = row_object(s, "runs");
            const bool done = row.value("status", "") == to_string(RunStatus::Done);
            json out = json::object();
            const bool earlier = !done && carries_earlier_result(row);
            for (auto& [k, v] : row.items())
                if (!machine_column(k) && (done || kRequestColumns.count(k) || (earlier && kEarlierResultColumns.count(k))))
                    out[k] = v;
            if (!done) out["status"] = to_string(RunStatus::Queued);
            if (done && !bases.empty() && base.holds(out)) {
                base_runs.push_back({{"id", out["id"]}, {"run_key", out["run_key"]}, {"reached", reached(out)}});
                ++sum.runs_in_base;
                continue;
            }
            (done ? sum.runs_done : sum.runs_pending) += 1;
            runs.push_back(std::move(out));
        }
    });
    if (!bases.empty()) {
        std::map<std::int64_t, BaseIndex::StudyKey> keys;
        for (const json& st : studies) {
            const auto k = BaseIndex::study_key(st);
            keys[st["id"].get<std::int64_t>()] = k;
            const auto u = base.study_updated.find(k);
            if (u != base.study_updated.end()) base_studies.push_back({{"id", st["id"]}, {"updated_at", u->second}});
        }
        for (const json& pt : points) {
            const auto u = base.point_updated.find({keys.at(pt["study_id"].get<std::int64_t>()), pt["idx"].get<std::int64_t>()});
            if (u != base.point_updated.end()) base_points.push_back({{"id", pt["id"]}, {"updated_at", u->second}});
        }
    }
    sum.studies = static_cast<int>(studies.size());
    sum.points = static_cast<int>(points.size());
    sum.links = static_cast<int>(links.size());
    if (summary) *summary = sum;
    const std::uint32_t format = bases.empty() ? kArchiveFormatFull : kArchiveFormat;
    json payload = {{"format", "wetsweep-archive"},
                    {"format_version", format},
                    {"wetsweep_version", WETSWEEP_VERSION},
                    {"engine_version", WETSWEEP_VERSION},
                    {"schema_version", Store::kSchemaVersion},
                    {"studies", std::move(studies)},
                    {"points", std::move(points)},
                    {"runs", std::move(runs)},
                    {"links", std::move(links)}};
    if (!bases.empty()) {
        payload["base"] = base.listing;
        payload["base_runs"] = std::move(base_runs);
        payload["base_studies"] = std::move(base_studies);
        payload["base_points"] = std::move(base_points);
    }
    std::string text;
    try {
        text = payload.dump();
    } catch (const json::exception& e) {
        throw std::runtime_error(std::string("cannot archive the store: ") + e.what());
    }
    return pack_archive(text, format);
}

// ---------------------------------------------------------------------------------------
// Import

namespace {

// Two stored rows of one point agree: the same text, or the same but for what the daemon writes
// into a point's settings once as it goes, which one of them has since and the other not yet: the
// study priors (width, location) frozen into it (a study with w_prior or location_prior "study",
// orchestrator/point/study_prior.hpp), and the twin whose runs it started from (runs_from,
// orchestrator/point/point.hpp). 1: agree, the archive's holds such keys the store's lacks;
// 0: agree; -1: differ.
int compare_point_json(const std::string& store_row, const std::string& archive_row) {
    if (store_row == archive_row) return 0;
    try {
        json a = parse_stored_json(store_row), b = parse_stored_json(archive_row);
        if (a.is_discarded() || b.is_discarded()) return -1;
        bool store_more = false, archive_more = false;
        auto written_once = [&](json& in_store, json& in_archive, const char* key) {
            const bool fa = in_store.contains(key), fb = in_archive.contains(key);
            if (fa && fb && in_store[key] != in_archive[key]) return false;
            store_more = store_more || (fa && !fb);
            archive_more = archive_more || (fb && !fa);
            in_store.erase(key);
            in_archive.erase(key);
            return true;
        };
        json& ea = a.at("estimator");
        json& eb = b.at("estimator");
        for (const char* key : {"w_prior_frozen", "location_prior_frozen"})
            if (!written_once(ea, eb, key)) return -1;
        if (!written_once(a, b, "runs_from")) return -1;
        if (a != b || (store_more && archive_more)) return -1;
        if (!store_more && !archive_more) return -1;  // the texts differ, the rows do not: another writer's
        return archive_more ? 1 : 0;
    } catch (const json::exception&) {
        return -1;
    }
}

[[noreturn]] void malformed(const std::string& what) {
    refuse(Kind::damaged, "the archive's content is malformed: " + what);
}

const json& need(const json& row, const char* key, const std::string& where) {
    auto it = row.find(key);
    if (it == row.end()) malformed(where + " has no '" + key + "'");
    return *it;
}
std::int64_t need_int(const json& row, const char* key, const std::string& where) {
    const json& v = need(row, key, where);
    if (!v.is_number_integer()) malformed(where + "'s '" + key + "' is not an integer");
    return v.get<std::int64_t>();
}
const std::string& need_text(const json& row, const char* key, const std::string& where) {
    const json& v = need(row, key, where);
    if (!v.is_string()) malformed(where + "'s '" + key + "' is not a string");
    return v.get_ref<const std::string&>();
}
// An id the store and the API can live with (kArchiveMaxId): 0, negative ids and ids near
// 2^63 were once kept, hidden from the listing or unaddressable, and the last one made SQLite
// give every later study a random 19-digit id.
std::int64_t need_id(const json& row, const char* key, const std::string& where, const std::string& field) {
    const json& v = need(row, key, where);
    if (!v.is_number_integer() || (v.is_number_unsigned() && v.get<std::uint64_t>() > std::uint64_t(kArchiveMaxId)) ||
        v.get<std::int64_t>() < 1 || v.get<std::int64_t>() > kArchiveMaxId)
        refuse(Kind::invalid,
               "the archive's " + field + " is " + v.dump().substr(0, 40) + ": an id must be an integer from 1 to " +
                   std::to_string(kArchiveMaxId),
               field);
    return v.get<std::int64_t>();
}
double need_number(const json& row, const char* key, const std::string& where) {
    const json& v = need(row, key, where);
    if (!v.is_number()) malformed(where + "'s '" + key + "' is not a number");
    return v.get<double>();
}

const json& table(const json& j, const char* key) {
    auto it = j.find(key);
    if (it == j.end() || !it->is_array()) malformed(std::string("no '") + key + "' list");
    for (const json& row : *it)
        if (!row.is_object()) malformed(std::string("an entry of '") + key + "' is not an object");
    return *it;
}

// The whole content is checked before the store is touched: types of the keys the merge
// uses, unique ids, and every reference resolved inside the archive.
void check_payload(const json& j, std::uint32_t format) {
    if (!j.is_object() || j.value("format", "") != "wetsweep-archive") malformed("it is not a wetsweep archive's");
    if (!j.contains("format_version") || !j["format_version"].is_number_integer() ||
        j["format_version"].get<std::int64_t>() != format)
        malformed("its format version differs from its header's");
    const bool continuation = format >= 2;
    if (!continuation && (j.contains("base") || j.contains("base_runs")))
        malformed("a format-1 archive names a base");
    for (const char* k : {"wetsweep_version", "engine_version"})
        if (j.contains(k) && !j[k].is_string())
            refuse(Kind::invalid, std::string("the archive's '") + k + "' is " + j[k].dump().substr(0, 40) + ", not a string", k);
    const json& sv = need(j, "schema_version", "the archive");
    if (!sv.is_number_integer()) malformed("'schema_version' is not an integer");
    if (sv.get<std::int64_t>() > Store::kSchemaVersion)
        refuse(Kind::unsupported, "the archive was written from a store of schema version " +
                                      std::to_string(sv.get<std::int64_t>()) + " by wetsweep " +
                                      j.value("wetsweep_version", "?") + ", newer than this wetsweep's schema " +
                                      std::to_string(Store::kSchemaVersion) + ": upgrade wetsweep to import it");
    std::set<std::int64_t> studies, points, runs;
    std::set<std::string> keys;
    std::set<std::pair<std::int64_t, std::int64_t>> slots;
    std::size_t i = 0;
    for (const json& s : table(j, "studies")) {
        const std::int64_t id = need_id(s, "id", "a study", "studies[" + std::to_string(i++) + "].id");
        const std::string w = "study " + std::to_string(id);
        need_text(s, "spec_json", w);
        need_number(s, "created_at", w);
        if (!studies.insert(id).second) malformed("study id " + std::to_string(id) + " appears twice");
    }
    i = 0;
    for (const json& p : table(j, "points")) {
        const std::int64_t id = need_id(p, "id", "a point", "points[" + std::to_string(i++) + "].id");
        const std::string w = "point " + std::to_string(id);
        const std::int64_t sid = need_int(p, "study_id", w);
        const std::int64_t idx = need_int(p, "idx", w);
        need_int(p, "round", w);
        need_text(p, "point_json", w);
        need_text(p, "status", w);
        if (!studies.count(sid)) malformed(w + " belongs to study " + std::to_string(sid) + ", which is not in it");
        if (!points.insert(id).second) malformed("point id " + std::to_string(id) + " appears twice");
        if (!slots.emplace(sid, idx).second)
            malformed("study " + std::to_string(sid) + " has two points at idx " + std::to_string(idx));
    }
    i = 0;
    for (const json& r : table(j, "runs")) {
        const std::int64_t id = need_id(r, "id", "a run", "runs[" + std::to_string(i++) + "].id");
        const std::string w = "run " + std::to_string(id);
        const std::string& status = need_text(r, "status", w);
        RunStatus st = RunStatus::Queued;
        try {
            st = parse_run_status(status, w + " status");
        } catch (const StateError& e) {
            malformed(e.what());
        }
        if (st != RunStatus::Done && st != RunStatus::Queued) malformed(w + " has status '" + status + "'");
        if (!keys.insert(need_text(r, "run_key", w)).second) malformed(w + "'s run key appears twice");
        if (!runs.insert(id).second) malformed("run id " + std::to_string(id) + " appears twice");
    }
    if (continuation) {
        for (const json& b : table(j, "base")) {
            need_text(b, "file", "a base");
            need_text(b, "sha256", "a base");
        }
        if (j["base"].empty()) malformed("a continuation names no base");
        i = 0;
        for (const json& r : table(j, "base_runs")) {
            const std::int64_t id = need_id(r, "id", "a base run", "base_runs[" + std::to_string(i++) + "].id");
            const std::string w = "base run " + std::to_string(id);
            need_number(r, "reached", w);
            if (!keys.insert(need_text(r, "run_key", w)).second) malformed(w + "'s run key appears twice");
            if (!runs.insert(id).second) malformed("run id " + std::to_string(id) + " appears twice");
        }
    }
    if (continuation) {
        for (const auto& [list, ids, what] : {std::tuple<const char*, const std::set<std::int64_t>*, const char*>{
                                                  "base_studies", &studies, "study"},
                                              {"base_points", &points, "point"}}) {
            for (const json& m : table(j, list)) {
                const std::int64_t id = need_int(m, "id", std::string("an entry of ") + list);
                need_number(m, "updated_at", std::string(list) + " " + std::to_string(id));
                if (!ids->count(id))
                    malformed(std::string(list) + " names " + what + " " + std::to_string(id) + ", which is not in it");
            }
        }
    }
    for (const json& l : table(j, "links")) {
        const std::int64_t pid = need_int(l, "point_id", "a link"), rid = need_int(l, "run_id", "a link");
        need_int(l, "round", "a link");
        if (!points.count(pid) || !runs.count(rid))
            malformed("a link joins point " + std::to_string(pid) + " and run " + std::to_string(rid) +
                      ", which are not both in it");
    }
}

// The columns of this wetsweep's schema (the store an archive is imported into is migrated to
// it), read from the compiled schema in a private in-memory database, so that an archive is
// checked entirely before the store's write lock is taken.
struct Column {
    char type = 'T';  // I: INTEGER, R: REAL, T: TEXT
    bool not_null = false;
};
using Columns = std::map<std::string, Column>;
const std::map<std::string, Columns>& schema_columns() {
    static const std::map<std::string, Columns> cols = [] {
        sqlite3* db = nullptr;
        if (sqlite3_open(":memory:", &db) != SQLITE_OK || sqlite3_exec(db, kSchemaSql, nullptr, nullptr, nullptr) != SQLITE_OK) {
            sqlite3_close(db);
            throw std::runtime_error("the compiled store schema does not load into SQLite");
        }
        std::map<std::string, Columns> out;
        for (const char* t : {"studies", "points", "runs"}) {
            Stmt s(db, std::string("PRAGMA table_info(") + t + ")");
            while (s.row()) {
                const std::string type = s.text(2);
                out[t][s.text(1)] = {type == "INTEGER" ? 'I' : type == "REAL" ? 'R' : 'T', s.integer(3) != 0};
            }
        }
        sqlite3_close(db);
        return out;
    }();
    return cols;
}

// Every key of every row must be a column of the store's table (the archive's schema is not
// newer, so an unknown key means a damaged or hand-made archive), holding the column's type:
// an integer, a number or a text, null only where the column allows it.
void check_columns(const json& rows, const std::string& name) {
    const Columns& cols = schema_columns().at(name);
    std::size_t i = 0;
    for (const json& row : rows) {
        for (auto it = row.begin(); it != row.end(); ++it) {
            const auto c = cols.find(it.key());
            if (c == cols.end() || (name == "runs" && machine_column(it.key())))
                refuse(Kind::unsupported, "the archive's " + name + " have a column '" + it.key() +
                                              "' that this store does not know");
            const json& v = it.value();
            const bool ok = v.is_null() ? !c->second.not_null && it.key() != "id"
                            : c->second.type == 'I' ? v.is_number_integer() && !(v.is_number_unsigned() && v.get<std::uint64_t>() > INT64_MAX)
                            : c->second.type == 'R' ? v.is_number()
                                                    : v.is_string();
            if (!ok) {
                const std::string field = name + "[" + std::to_string(i) + "]." + it.key();
                const char* want = c->second.type == 'I' ? "an integer" : c->second.type == 'R' ? "a number" : "a string";
                refuse(Kind::invalid, "the archive's " + field + " is " + v.dump().substr(0, 40) + ": it must be " + want +
                                          (c->second.not_null ? "" : " or null"),
                       field);
            }
        }
        ++i;
    }
}

[[noreturn]] void invalid(const std::string& field, const std::string& why) {
    refuse(Kind::invalid, "the archive's " + field + " " + why, field);
}

// A seed column: the decimal digits of an unsigned 64-bit integer, as the store writes it (a
// value past 2^64 - 1 would be refused by every read of the row).
void check_seed(const json& row, const std::string& field) {
    const auto it = row.find("seed");
    if (it == row.end() || !it->is_string()) return;
    const std::string& text = it->get_ref<const std::string&>();
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    if (text.empty() || ec != std::errc() || end != text.data() + text.size())
        invalid(field + ".seed", "is '" + text.substr(0, 40) + "', not an unsigned 64-bit integer (0 to 18446744073709551615)");
}

// A text column holding JSON: within the bounds of every stored JSON value (spec.hpp).
void check_stored_json(const json& row, const char* key, const std::string& field) {
    const auto it = row.find(key);
    if (it == row.end() || !it->is_string() || it->get_ref<const std::string&>().empty()) return;
    const std::string why = stored_json_error(it->get_ref<const std::string&>());
    if (!why.empty()) invalid(field + "." + key, "is refused: " + why);
}

// A state word of the archive, read by the store's one conversion (states.hpp).
bool is_work_status(const std::string& s) {
    try {
        (void)parse_work_status(s);
        return true;
    } catch (const StateError&) {
        return false;
    }
}

// What each row holds, validated by the code that validates what it came from: a study's spec
// by parse_spec_text (as a submission), its priority as PATCH reads one, a point's settings as
// the daemon reads them back, a run's scene as a run reads its scene file; states from the
// schema's vocabulary, counts not negative, every JSON text within the stored bounds.
void check_rows(const json& j) {
    std::map<std::int64_t, std::size_t> points_of;  // study id -> its points in the archive
    for (const json& p : j["points"]) ++points_of[p["study_id"].get<std::int64_t>()];
    std::map<std::int64_t, std::size_t> grid;  // study id -> points of its spec
    std::size_t i = 0;
    for (const json& s : j["studies"]) {
        const std::string f = "studies[" + std::to_string(i++) + "]";
        check_stored_json(s, "spec_json", f);
        SpecLimits limits;
        // the spec made the archive's points: as many are allowed as it holds
        limits.max_points = std::max(limits.max_points, points_of[s["id"].get<std::int64_t>()]);
        const SpecParse sp = parse_spec_text(s["spec_json"].get<std::string>(), limits);
        if (!sp.errors.empty())
            invalid(f + ".spec_json", "is not a valid spec: " + sp.errors[0].field + ": " + sp.errors[0].reason +
                                          (sp.errors.size() > 1 ? " (and " + std::to_string(sp.errors.size() - 1) + " more)" : ""));
        grid[s["id"].get<std::int64_t>()] = sp.spec.points.size();
        if (s.contains("priority")) {
            int priority = 0;
            std::vector<FieldError> errors;
            if (!read_priority(s["priority"], priority, errors)) invalid(f + ".priority", errors[0].reason);
        }
        if (s.contains("status") && !is_work_status(s["status"].get<std::string>()))
            invalid(f + ".status", "is '" + s["status"].get<std::string>().substr(0, 40) + "', not a study's state");
    }
    i = 0;
    for (const json& p : j["points"]) {
        const std::string f = "points[" + std::to_string(i++) + "]";
        check_stored_json(p, "point_json", f);
        check_seed(p, f);
        try {
            (void)point_spec_from_json(p["point_json"].get<std::string>());
        } catch (const std::exception& e) {
            invalid(f + ".point_json", std::string("is not a point's settings: ") + e.what());
        }
        const std::int64_t idx = p["idx"].get<std::int64_t>();
        const std::size_t n = grid.at(p["study_id"].get<std::int64_t>());
        if (idx < 0 || static_cast<std::uint64_t>(idx) >= n)
            invalid(f + ".idx", "is " + std::to_string(idx) + ", but its study's spec has " + std::to_string(n) + " points");
        if (!is_work_status(p["status"].get<std::string>()))
            invalid(f + ".status", "is '" + p["status"].get<std::string>().substr(0, 40) + "', not a point's state");
        for (const char* k : {"round", "runs", "undecided", "N", "disagreeing"})
            if (p.contains(k) && p[k].is_number() && p[k].get<double>() < 0) invalid(f + "." + k, "is negative");
    }
    i = 0;
    for (const json& r : j["runs"]) {
        const std::string f = "runs[" + std::to_string(i++) + "]";
        for (const char* k : {"scene_json", "summary_json", "series_json", "continued_from"}) check_stored_json(r, k, f);
        check_seed(r, f);
        if (r.contains("scene_json") && r["scene_json"].is_string()) {
            const SceneParse sc = parse_scene_text(r["scene_json"].get<std::string>());
            if (!sc.errors.empty())
                invalid(f + ".scene_json", "is not a valid scene: " + sc.errors[0].field + ": " + sc.errors[0].reason);
        }
        if (r["status"] == to_string(RunStatus::Done)) {
            const json o = r.value("outcome", json());
            bool ok = o.is_string() && !o.get_ref<const std::string&>().empty();
            try {
                if (ok) (void)parse_outcome(o.get<std::string>());
            } catch (const StateError&) {
                ok = false;
            }
            if (!ok) invalid(f + ".outcome", "is " + o.dump().substr(0, 40) + ": a done run's is flowing, arrested or undecided");
        }
        const json cf = r.value("continued_from", json());
        if (cf.is_string() && !cf.get_ref<const std::string&>().empty() && !parse_stored_json(cf.get<std::string>()).is_array())
            invalid(f + ".continued_from", "is not a JSON array");
        if (r["status"] != to_string(RunStatus::Done)) {
            // A request holds what computing the run needs and, only as a continuation, the
            // result of its last horizon: undecided there (only undecided runs are continued),
            // ended at or before the last horizon its record names. Nothing else: a queued
            // row's other columns (a result without its outcome, a host) would be shown as if
            // the run had them.
            const json o = r.value("outcome", json());
            const bool with_result = !o.is_null() && !(o.is_string() && o.get_ref<const std::string&>().empty());
            for (auto it = r.begin(); it != r.end(); ++it)
                if (!kRequestColumns.count(it.key()) && !(with_result && kEarlierResultColumns.count(it.key())) &&
                    !it.value().is_null())
                    invalid(f + "." + it.key(), with_result || !kEarlierResultColumns.count(it.key())
                                                    ? "is set on a queued run: a request carries only what computing it needs"
                                                    : "is set on a queued run without an outcome: a request carries a result "
                                                      "only as a continuation's earlier one");
            if (with_result) {
                if (o != to_string(Outcome::Undecided))
                    invalid(f + ".outcome", "is " + o.dump().substr(0, 40) + " on a queued run: a continuation's earlier "
                                            "result is undecided (only undecided runs are continued)");
                const std::vector<double> T = cf.is_string() ? continued_horizons(cf.get<std::string>()) : std::vector<double>{};
                if (T.empty())
                    invalid(f + ".outcome", "is set on a queued run with no earlier horizon (continued_from): a request "
                                            "carries only a continuation's earlier result");
                const json t = r.value("t_end", json());
                if (!t.is_number())
                    invalid(f + ".t_end", "is " + t.dump().substr(0, 40) + ": a continuation's earlier result ends at a time");
                if (t.get<double>() > T.back() * (1 + 1e-12))
                    invalid(f + ".t_end", "is " + t.dump() + ", past the last earlier horizon of the queued run (" +
                                              json(T.back()).dump() + ")");
            }
        }
        for (const char* k : {"events", "cpu_s", "wall_s", "attempts", "failures", "horizon", "t_end"})
            if (r.contains(k) && r[k].is_number() && !(r[k].get<double>() >= 0))
                invalid(f + "." + k, "is negative");
    }
    i = 0;
    for (const json& l : j["links"]) {
        const std::string f = "links[" + std::to_string(i++) + "]";
        if (l["round"].get<std::int64_t>() < 0) invalid(f + ".round", "is negative");
        if (l.contains("horizon") && !l["horizon"].is_null() && !l["horizon"].is_number())
            invalid(f + ".horizon", "is not a number");
    }
}

struct Importer {
    Store& store;
    sqlite3* db;
    ImportCounts n;

    void step(sqlite3_stmt* st, const std::string& what) {
        const int rc = sqlite3_step(st);
        if (rc == SQLITE_DONE || rc == SQLITE_ROW) return;
        const int base = rc & 0xff;
        const std::string msg = sqlite3_errmsg(db);
        if (base == SQLITE_CONSTRAINT || base == SQLITE_MISMATCH || base == SQLITE_TOOBIG)
            refuse(Kind::damaged, "the archive's " + what + " cannot be stored: " + msg);
        throw StoreError("database " + store.path() + ": " + msg);
    }

    bool id_free(const char* table, std::int64_t id) {
        Stmt s(db, std::string("SELECT 1 FROM ") + table + " WHERE id=?");
        s.bind(1, id);
        return !s.row();
    }

    // INSERT of the row's columns but those in skip; the archive's id is kept when it is free.
    std::int64_t insert(const char* table, const json& row, const std::set<std::string>& skip, const std::string& what) {
        const bool keep_id = id_free(table, row.at("id").get<std::int64_t>());
        std::string cols, marks;
        std::vector<const json*> vals;
        for (auto it = row.begin(); it != row.end(); ++it) {
            if (skip.count(it.key()) || (it.key() == "id" && !keep_id)) continue;
            cols += (cols.empty() ? "" : ", ") + it.key();
            marks += marks.empty() ? "?" : ", ?";
            vals.push_back(&it.value());
        }
        Stmt s(db, std::string("INSERT INTO ") + table + "(" + cols + ") VALUES(" + marks + ")");
        for (std::size_t i = 0; i < vals.size(); ++i) bind_value(s.st, static_cast<int>(i + 1), *vals[i], what);
        step(s.st, what);
        return sqlite3_last_insert_rowid(db);
    }

    void update(const char* table, std::int64_t id, const json& row, const std::set<std::string>& skip,
                const std::string& what) {
        std::string set;
        std::vector<const json*> vals;
        for (auto it = row.begin(); it != row.end(); ++it) {
            if (skip.count(it.key())) continue;
            set += (set.empty() ? "" : ", ") + it.key() + "=?";
            vals.push_back(&it.value());
        }
        Stmt s(db, std::string("UPDATE ") + table + " SET " + set + " WHERE id=?");
        int i = 1;
        for (const json* v : vals) bind_value(s.st, i++, *v, what);
        sqlite3_bind_int64(s.st, i, id);
        step(s.st, what);
    }

    // The store's row of a run, as the merge rules read it.
    struct StoredRun {
        std::int64_t id = 0;
        RunStatus status = RunStatus::Queued;
        std::optional<Outcome> outcome;
        double reached = 0;   // how far its result goes (0: no result)
        double horizon = 0;   // the horizon it is (or was last) computed to (0: its scene's t_max)
        double continued = 0;  // the longest horizon its record of earlier ones holds (0: none)
        double cpu_s = 0;      // the CPU spent on it so far
    };
    std::optional<StoredRun> stored_run(const std::string& key) {
        Stmt f(db, "SELECT id, status, IFNULL(outcome, ''), IFNULL(horizon, IFNULL(t_end, 0)), IFNULL(horizon, 0), "
                   "IFNULL(continued_from, ''), IFNULL(cpu_s, 0) FROM runs WHERE run_key=?");
        f.bind(1, key);
        if (!f.row()) return std::nullopt;
        return StoredRun{f.integer(0), parse_run_status(f.text(1), "run status"), parse_outcome(f.text(2), "run outcome"),
                         sqlite3_column_double(f.st, 3),
                         sqlite3_column_double(f.st, 4), furthest_continued(f.text(5)), sqlite3_column_double(f.st, 6)};
    }
    // The longest horizon of a run's continued_from record (0: none).
    static double furthest_continued(const std::string& continued_from) {
        const std::vector<double> T = continued_horizons(continued_from);
        return T.empty() ? 0 : *std::max_element(T.begin(), T.end());
    }
    static bool at_least(double a, double b) { return a >= b * (1 - 1e-12); }

    // The record of earlier horizons of a run the archive continues from an earlier result than
    // the store's own: the archive's, with the store's entries it lacks and the store's own
    // result (reached, its events and CPU) as one more, in order of T, each as continued_entry
    // writes one. The archive's text as it is when it lacks none of them.
    std::string merged_record(std::int64_t id, const std::string& archive_record, double reached) {
        Stmt f(db, "SELECT IFNULL(events, 0), IFNULL(cpu_s, 0), IFNULL(continued_from, '') FROM runs WHERE id=?");
        f.bind(1, id);
        if (!f.row()) return archive_record;
        std::vector<std::pair<double, json>> entries;
        auto holds = [&](double T) {
            for (const auto& e : entries)
                if (std::abs(e.first - T) <= 1e-12 * std::max(1.0, T)) return true;
            return false;
        };
        auto add = [&](const std::string& record) {
            if (record.empty()) return;
            const json list = parse_stored_json(record);
            if (!list.is_array()) return;
            for (const json& e : list)
                if (e.is_object() && e.contains("T") && e["T"].is_number() && !holds(e["T"].get<double>()))
                    entries.emplace_back(e["T"].get<double>(), e);
        };
        add(archive_record);
        const std::size_t from_archive = entries.size();
        add(f.text(2));
        if (!holds(reached))
            entries.emplace_back(reached, json{{"T", reached}, {"events", f.integer(0)}, {"cpu_s", sqlite3_column_double(f.st, 1)}});
        if (entries.size() == from_archive) return archive_record;
        std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
        std::string out = "[";
        for (const auto& [T, e] : entries) {
            const json ev = e.value("events", json(0)), cpu = e.value("cpu_s", json(0));
            const unsigned long long events = ev.is_number_unsigned() ? ev.get<unsigned long long>()
                                              : ev.is_number_integer() && ev.get<long long>() > 0
                                                  ? static_cast<unsigned long long>(ev.get<long long>())
                                                  : 0;
            out += (out.size() > 1 ? "," : "") + continued_entry(T, events, cpu.is_number() ? cpu.get<double>() : 0);
        }
        return out + "]";
    }

    // The runs a continuation takes from its base must be in the store at least as far as the
    // base had them: finished (decided, or undecided as late), or queued or running to a
    // horizon as long. Their store ids, for the links.
    std::map<std::int64_t, std::int64_t> base_runs(const json& j) {
        std::map<std::int64_t, std::int64_t> ids;
        if (!j.contains("base_runs")) return ids;
        int missing = 0, behind = 0;
        std::string example;
        for (const json& r : j["base_runs"]) {
            const std::string& key = r.at("run_key").get_ref<const std::string&>();
            const double T = r.at("reached").get<double>();
            const auto s = stored_run(key);
            const bool ok = s && ((s->status == RunStatus::Done && (s->outcome != Outcome::Undecided || at_least(s->reached, T))) ||
                                  (is_open(s->status) && at_least(s->horizon, T)));
            if (ok) {
                ids[r.at("id").get<std::int64_t>()] = s->id;
                ++n.runs_from_base;
                continue;
            }
            ++(s ? behind : missing);
            if (example.empty()) example = key;
        }
        if (missing + behind > 0) {
            std::string names;
            for (const json& b : j["base"])
                names += (names.empty() ? "" : ", then ") + b.at("file").get<std::string>() + " (SHA-256 " +
                         b.at("sha256").get<std::string>().substr(0, 12) + "...)";
            std::string what;
            if (missing) what = std::to_string(missing) + " are not in this store";
            if (behind)
                what += (what.empty() ? "" : " and ") + std::to_string(behind) +
                        " are in it but not as far (queued, failed or at a shorter horizon)";
            refuse(Kind::needs_base, "the archive continues " + names + ": of the " +
                                         std::to_string(j["base_runs"].size()) +
                                         " finished runs it takes from there, " + what + " (run key " + example +
                                         (missing + behind > 1 ? " and others" : "") + "): import that first");
        }
        return ids;
    }

    // Runs by run key: absent, added; present, merged by how far each side's result goes.
    std::map<std::int64_t, std::int64_t> runs(const json& rows) {
        std::map<std::int64_t, std::int64_t> ids;
        for (const json& r : rows) {
            const std::int64_t aid = r.at("id").get<std::int64_t>();
            const std::string what = "run " + std::to_string(aid);
            if (const auto s = stored_run(r.at("run_key").get<std::string>())) {
                ids[aid] = s->id;
                const bool done = r.at("status") == to_string(RunStatus::Done);
                const double T = done ? reached(r) : r.value("horizon", json()).is_number() ? r["horizon"].get<double>() : 0;
                // A result the store waits for (queued to no longer horizon, or failed), or an
                // undecided run continued further elsewhere: taken. A run running now is left
                // to the daemon that runs it; a store's queued continuation is not undone by
                // an earlier result.
                const bool take =
                    done && (((s->status == RunStatus::Queued || s->status == RunStatus::Failed) && (s->horizon == 0 || at_least(T, s->horizon))) ||
                             (s->status == RunStatus::Done && s->outcome == Outcome::Undecided && T > s->reached));
                // An undecided run the archive is continuing to a longer horizon: queued to it,
                // as the daemon would (Store::watch_runs); its earlier result stays until then
                // (the store's, or the archive's where that goes further).
                const bool follow = !done && T > 0 && s->status == RunStatus::Done && s->outcome == Outcome::Undecided && T > s->reached;
                // A run waiting in the store (queued as it was in flight when the base was made,
                // or failed) that the archive ran to a horizon since and is continuing further:
                // taken as the archive has it, queued, so its earlier horizons' record is not lost.
                const json& cf = r.contains("continued_from") ? r["continued_from"] : json();
                const bool advance = !done && (s->status == RunStatus::Queued || s->status == RunStatus::Failed) &&
                                     cf.is_string() && furthest_continued(cf.get<std::string>()) > s->continued;
                if (take) {
                    update("runs", s->id, r, {"id", "run_key", "created_at"}, what);
                    Stmt j(db, "UPDATE runs SET job_id='' WHERE id=?");
                    j.bind(1, s->id);
                    step(j.st, what);
                    ++n.runs_completed;
                } else if (follow && carries_earlier_result(r) && furthest_continued(cf.get<std::string>()) > s->reached) {
                    // ... and its earlier result goes further than the store's: taken too.
                    update("runs", s->id, r, {"id", "run_key", "created_at"}, what);
                    Stmt q(db, "UPDATE runs SET status='queued', job_id='' WHERE id=?");
                    q.bind(1, s->id);
                    step(q.st, what);
                    ++n.runs_continued;
                } else if (follow) {
                    // The store's result stays; the record keeps its horizon too (without it the
                    // row would end past its record's last horizon, which no archive may hold).
                    Stmt q(db, "UPDATE runs SET status='queued', job_id='', horizon=?, continued_from=? WHERE id=?");
                    sqlite3_bind_double(q.st, 1, T);
                    q.bind(2, merged_record(s->id, cf.is_string() ? cf.get<std::string>() : std::string(), s->reached))
                        .bind(3, s->id);
                    step(q.st, what);
                    ++n.runs_continued;
                } else if (advance) {
                    update("runs", s->id, r, {"id", "run_key", "created_at"}, what);
                    Stmt q(db, "UPDATE runs SET status='queued', job_id='' WHERE id=?");
                    q.bind(1, s->id);
                    step(q.st, what);
                    ++n.runs_continued;
                } else if (!done && (s->status == RunStatus::Queued || s->status == RunStatus::Failed) && !s->outcome &&
                           carries_earlier_result(r) && furthest_continued(cf.get<std::string>()) == s->continued) {
                    // Queued here to the same record without its earlier result (an archive
                    // written before requests carried it): the result only.
                    json result = json::object();
                    for (const std::string& k : kEarlierResultColumns)
                        if (r.contains(k)) result[k] = r[k];
                    update("runs", s->id, result, {}, what);
                    ++n.runs_continued;
                } else {
                    ++n.runs_skipped;
                }
                // The CPU spent on the run: the larger of the two records. Both sides usually
                // hold the same computation at two stages (a stop's booked attempt here, its
                // finish there); adding them would count it twice, so the budget reads a lower
                // bound. A run running here is the daemon's to book, a finished one its own.
                const json& cpu = r.contains("cpu_s") ? r["cpu_s"] : json();
                const bool merge_cpu = take || follow || advance || s->status == RunStatus::Queued || s->status == RunStatus::Failed;
                if (merge_cpu && cpu.is_number() && cpu.get<double>() != s->cpu_s) {
                    Stmt c(db, "UPDATE runs SET cpu_s=? WHERE id=?");
                    sqlite3_bind_double(c.st, 1, std::max(cpu.get<double>(), s->cpu_s));
                    c.bind(2, s->id);
                    step(c.st, what);
                }
                continue;
            }
            json row = r;
            row["dir"] = "";  // NOT NULL; set below from the id
            const std::int64_t id = insert("runs", row, {}, what);
            Stmt d(db, "UPDATE runs SET dir=? WHERE id=?");
            d.bind(1, store.runs_dir() + "/r" + std::to_string(id)).bind(2, id);
            step(d.st, what);
            ids[aid] = id;
            ++n.runs_added;
        }
        return ids;
    }

    // A continuation's update times of its base's rows, by archive id ("base_studies",
    // "base_points"): a store whose row still has that time holds the base's row unchanged.
    static std::map<std::int64_t, double> base_times(const json& j, const char* list) {
        std::map<std::int64_t, double> out;
        if (j.contains(list))
            for (const json& m : j[list]) out[m.at("id").get<std::int64_t>()] = m.at("updated_at").get<double>();
        return out;
    }

    // Studies are the same when they are the same submission: the same spec text submitted at
    // the same (stored) time. A spec submitted again elsewhere is another study, whose runs
    // are shared all the same (they have the same run keys). A matched study whose row is
    // still the continuation's base's takes the archive's row (status, priority, times).
    std::map<std::int64_t, std::pair<std::int64_t, bool>> studies(const json& rows, const std::map<std::int64_t, double>& base,
                                                                  std::set<std::int64_t>& touched) {
        std::map<std::int64_t, std::pair<std::int64_t, bool>> ids;  // archive id -> (store id, added)
        for (const json& s : rows) {
            const std::int64_t aid = s.at("id").get<std::int64_t>();
            Stmt f(db, "SELECT id, updated_at FROM studies WHERE spec_json=? AND created_at=?");
            f.bind(1, s.at("spec_json").get<std::string>());
            sqlite3_bind_double(f.st, 2, s.at("created_at").get<double>());
            if (f.row()) {
                const std::int64_t id = f.integer(0);
                ids[aid] = {id, false};
                ++n.studies_matched;
                const auto b = base.find(aid);
                if (b != base.end() && sqlite3_column_double(f.st, 1) == b->second && s.value("updated_at", json()) != b->second) {
                    update("studies", id, s, {"id"}, "study " + std::to_string(aid));
                    ++n.studies_updated;
                    touched.insert(id);
                }
                continue;
            }
            ids[aid] = {insert("studies", s, {}, "study " + std::to_string(aid)), true};
            ++n.studies_added;
        }
        return ids;
    }

    // Points of an added study are added; those of a matched study are found by their place in
    // the study (idx) and must have the same settings; they take the archive's row when the
    // store's is still the continuation's base's, else its estimate when the archive's point
    // got further (more rounds, or as many and finished).
    std::map<std::int64_t, std::int64_t> points(const json& rows,
                                                const std::map<std::int64_t, std::pair<std::int64_t, bool>>& sids,
                                                const std::map<std::int64_t, double>& base,
                                                std::set<std::int64_t>& touched_studies) {
        std::map<std::int64_t, std::int64_t> ids;
        for (const json& p : rows) {
            const std::int64_t aid = p.at("id").get<std::int64_t>();
            const std::string what = "point " + std::to_string(aid);
            const auto [sid, added] = sids.at(p.at("study_id").get<std::int64_t>());
            if (added) {
                json row = p;
                row["study_id"] = sid;
                ids[aid] = insert("points", row, {}, what);
                ++n.points_added;
                continue;
            }
            const std::int64_t idx = p.at("idx").get<std::int64_t>();
            Stmt f(db, "SELECT id, point_json, status, round, updated_at FROM points WHERE study_id=? AND idx=?");
            f.bind(1, sid).bind(2, idx);
            const int settings = f.row() ? compare_point_json(f.text(1), p.at("point_json").get<std::string>()) : -1;
            if (settings < 0)
                refuse(Kind::conflict, "the archive's study " + std::to_string(p.at("study_id").get<std::int64_t>()) +
                                           " is study " + std::to_string(sid) +
                                           " of the store (same spec, same submission time), but its point at idx " +
                                           std::to_string(idx) + " differs; nothing was imported");
            const std::int64_t id = f.integer(0);
            const std::string status = f.text(2);
            const std::int64_t round = f.integer(3);
            ids[aid] = id;
            ++n.points_matched;
            const auto b = base.find(aid);
            const bool as_base = b != base.end() && sqlite3_column_double(f.st, 4) == b->second;
            const std::int64_t a_round = p.at("round").get<std::int64_t>();
            const bool further =
                a_round > round || (a_round == round && is_terminal(parse_work_status(p.at("status").get<std::string>(), "points[].status")) &&
                                    !is_terminal(parse_work_status(status, "point status")));
            if (as_base && p.value("updated_at", json()) == b->second) continue;  // unchanged since the base
            if (settings > 0 && !further && !as_base) {  // the store's point is as far without the prior
                Stmt u(db, "UPDATE points SET point_json=? WHERE id=?");
                u.bind(1, p.at("point_json").get<std::string>()).bind(2, id);
                step(u.st, what);
            }
            if (further || as_base) {
                update("points", id, p, settings > 0 || as_base ? std::set<std::string>{"id", "study_id", "idx"}
                                                                : std::set<std::string>{"id", "study_id", "idx", "point_json"},
                       what);
                ++n.points_updated;
                touched_studies.insert(sid);
            }
        }
        return ids;
    }

    void links(const json& rows, const std::map<std::int64_t, std::int64_t>& pids,
               const std::map<std::int64_t, std::int64_t>& rids) {
        Stmt s(db, "INSERT OR IGNORE INTO point_runs(point_id, run_id, round) VALUES(?,?,?)");
        // A link's horizon (how long its point watches the run) goes with it; a longer one wins.
        Stmt h(db, "UPDATE point_runs SET horizon=? WHERE point_id=? AND run_id=? AND (horizon IS NULL OR horizon < ?)");
        for (const json& l : rows) {
            sqlite3_reset(s.st);
            const std::int64_t pid = pids.at(l.at("point_id").get<std::int64_t>());
            const std::int64_t rid = rids.at(l.at("run_id").get<std::int64_t>());
            s.bind(1, pid).bind(2, rid).bind(3, l.at("round").get<std::int64_t>());
            step(s.st, "link");
            n.links_added += sqlite3_changes(db);
            if (l.contains("horizon") && l["horizon"].is_number()) {
                sqlite3_reset(h.st);
                const double T = l["horizon"].get<double>();
                sqlite3_bind_double(h.st, 1, T);
                h.bind(2, pid).bind(3, rid);
                sqlite3_bind_double(h.st, 4, T);
                step(h.st, "link");
            }
        }
    }
};

}  // namespace

namespace {
// The payload itself nests 3 levels (the object, its lists, their rows); the JSON texts its rows
// hold are strings, bounded by check_rows.
constexpr int kPayloadMaxDepth = 8;

json read_payload(const std::string& bytes, std::uint32_t* format_out, const ArchiveLimits& limits) {
    std::uint32_t format = 0;
    const std::string payload = unpack_archive(bytes, &format, limits);
    json j;
    if (const std::string why = json_depth_error(payload, kPayloadMaxDepth); !why.empty())
        malformed("it is " + why + ", where an archive's content nests " + std::to_string(3));
    try {
        j = json::parse(payload);
    } catch (const json::exception& e) {
        malformed(std::string("it is not JSON (") + e.what() + ")");
    }
    try {
        // Types column by column first, so a wrong one is refused naming its row and column.
        if (!j.is_object()) malformed("it is not a wetsweep archive's");
        for (const char* t : {"studies", "points", "runs"}) check_columns(table(j, t), t);
        check_payload(j, format);
        check_rows(j);
    } catch (const json::exception& e) {
        malformed(e.what());
    }
    if (format_out) *format_out = format;
    return j;
}
json read_payload(const std::string& bytes, std::uint32_t* format_out) { return read_payload(bytes, format_out, {}); }
}  // namespace

struct CheckedArchive::Content {
    json j;
};
CheckedArchive::CheckedArchive(std::unique_ptr<Content> c) : content_(std::move(c)) {}
CheckedArchive::CheckedArchive(CheckedArchive&&) noexcept = default;
CheckedArchive::~CheckedArchive() = default;

CheckedArchive check_archive(const std::string& bytes, const ArchiveLimits& limits) {
    return CheckedArchive(std::make_unique<CheckedArchive::Content>(CheckedArchive::Content{read_payload(bytes, nullptr, limits)}));
}

ImportCounts import_archive(Store& store, const std::string& bytes, const ArchiveLimits& limits) {
    return import_archive(store, check_archive(bytes, limits));
}

ImportCounts import_archive(Store& store, const CheckedArchive& archive) {
    const json& j = archive.content().j;
    Importer im{store, store.connection(), {}};
    store.transaction([&] {
        auto rids = im.base_runs(j);
        rids.merge(im.runs(j["runs"]));
        std::set<std::int64_t> touched;
        const auto sids = im.studies(j["studies"], Importer::base_times(j, "base_studies"), touched);
        const auto pids = im.points(j["points"], sids, Importer::base_times(j, "base_points"), touched);
        im.links(j["links"], pids, rids);
        for (std::int64_t sid : touched) store.refresh_study(sid);
        const ImportCounts& c = im.n;
        store.log("imported",
                  "archive of wetsweep " + j.value("wetsweep_version", "?") + ": studies +" +
                      std::to_string(c.studies_added) + " (" + std::to_string(c.studies_matched) + " known" +
                      (c.studies_updated ? ", " + std::to_string(c.studies_updated) + " updated" : std::string()) +
                      "), points +" + std::to_string(c.points_added) + " (" + std::to_string(c.points_updated) +
                      " updated), runs +" + std::to_string(c.runs_added) + " (" + std::to_string(c.runs_completed) +
                      " completed, " +
                      (c.runs_continued ? std::to_string(c.runs_continued) + " continued, " : std::string()) +
                      std::to_string(c.runs_skipped) + " known" +
                      (c.runs_from_base ? ", " + std::to_string(c.runs_from_base) + " from its base" : std::string()) +
                      ")");
    });
    return im.n;
}

}  // namespace wetsweep
