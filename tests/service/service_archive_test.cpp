// Store archives (orchestrator/store/archive.hpp): a store exported and imported into an empty one
// holds the same rows (and exports to the same bytes); import twice is import once; a merge
// into a store that already holds some of the runs shares them; every refusal (not an archive,
// newer format or schema, truncated at any length, any byte flipped, malformed content, a
// conflicting study) leaves the store untouched; the daemon never recomputes an imported run,
// also when the import happens while it runs; a continuation holds only what its base lacks and,
// imported on its base, gives the store the whole archive would.
#include <gtest/gtest.h>
#include <openssl/evp.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>
#include <sstream>
#include <string>

#include "orchestrator/store/archive.hpp"
#include "orchestrator/daemon/daemon.hpp"
#include "orchestrator/run/run_key.hpp"
#include "orchestrator/executors/executor.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string temp_path(const std::string& name) {
    static int n = 0;
    return (fs::temp_directory_path() /
            ("wetsweep-archive-test-" + std::to_string(getpid()) + "-" + std::to_string(n++) + "-" + name))
        .string();
}

void remove_store(const std::string& db) {
    for (const char* ext : {"", "-wal", "-shm"}) std::remove((db + ext).c_str());
    std::error_code ec;
    fs::remove_all(db + ".runs", ec);
}

// Changes a store behind its back (one SQL statement), as another program or a bad copy would.
void edit_store(const std::string& db, const char* sql) {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
    char* err = nullptr;
    EXPECT_EQ(sqlite3_exec(h, sql, nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "") << ": " << sql;
    sqlite3_free(err);
    sqlite3_close(h);
}

StudySpec spec_of(const std::string& text) {
    SpecParse sp = parse_spec_text(text);
    EXPECT_TRUE(sp.errors.empty()) << (sp.errors.empty() ? "" : sp.errors[0].field + ": " + sp.errors[0].reason);
    return sp.spec;
}

const char* kTwoPoints = R"({"name": "two", "grid": {"L": 6, "h": [2, 3]}, "protocol": {"seed": 5}})";

RunRequest request(double F, std::uint64_t seed) {
    RunRequest r;
    r.F = F;
    r.seed = seed;
    r.scene_json = "{\"L\":6,\"h\":2,\"F\":" + std::to_string(F) + ",\"seed\":" + std::to_string(seed) + "}";
    r.run_key = run_key(r.scene_json, true, "test");
    return r;
}

RunResult result(const std::string& outcome, double cpu_s, double t_end) {
    RunResult x;
    x.outcome = *parse_outcome(outcome);
    x.stop_reason = "decided";
    x.verdict = outcome + " for a while";
    x.t_decided = t_end - 1;
    x.t_end = t_end;
    x.cpu_s = cpu_s;
    x.wall_s = cpu_s + 0.25;
    x.events = 123456789012ull;
    x.host = "node7";
    x.summary_json = R"({"C_f":0.61,"ledger":{"drift":1e-12}})";
    x.series_json = R"({"t":[0,0.5,1],"E_x":[1,2,3],"E_y":[4.25,5,6],"E_z":[7,8,9.125]})";
    return x;
}

// A store with one study of two points: point 0 complete with three done runs (one shared by
// point 1), point 1 still running with one more run queued. NaN and +inf (open bound) included.
struct Filled {
    std::int64_t study = 0, p0 = 0, p1 = 0;
    std::vector<std::int64_t> runs;  // 1.5 (done), 2.5 (done, shared), 3.5 (done), 4.5 (queued)
};

// Point 0 of fill(): finished in its round 2 at F_ex (fill's is 2.0; tests move it).
PointUpdate point0_finished_at(double F_ex) {
    PointUpdate u;
    u.status = WorkStatus::Complete;
    u.round = 2;
    u.bracketed = true;
    u.F_ex = F_ex;
    u.lo = 1.5;
    u.hi = 2.5;
    u.w = 0.1;
    u.w_rel = 0.05;
    u.runs = 3;
    u.cpu_s = 6.5;
    u.stop_reason = "tolerance";
    return u;
}

Filled fill(Store& s) {
    Filled f;
    f.study = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const auto pts = s.points(f.study);
    f.p0 = pts[0].id;
    f.p1 = pts[1].id;
    const auto a = s.add_runs(f.p0, 1, {request(1.5, 11), request(2.5, 12)}, "test");
    const auto b = s.add_runs(f.p0, 2, {request(3.5, 13)}, "test");
    const auto c = s.add_runs(f.p1, 1, {request(2.5, 12), request(4.5, 14)}, "test");
    f.runs = {a[0], a[1], b[0], c[1]};
    s.mark_run_started(a[0], "job-1", "node7");
    s.mark_run_done(a[0], result("arrested", 2.5, 40));
    s.mark_run_done(a[1], result("flowing", 3.25, 30));
    s.mark_run_done(b[0], result("flowing", 1.0 / 3.0, 20));
    s.update_point(f.p0, point0_finished_at(2.0));
    PointUpdate v;
    v.status = WorkStatus::Running;
    v.round = 1;
    v.F_ex = 2.5;
    v.lo = 2.0;
    v.hi = std::numeric_limits<double>::infinity();
    v.w = v.w_rel = std::numeric_limits<double>::quiet_NaN();
    v.runs = 1;
    s.update_point(f.p1, v);
    return f;
}

// Every row of the tables an archive carries, as text, machine columns (dir, job_id) left out.
std::string dump_rows(const std::string& db) {
    sqlite3* h = nullptr;
    sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
    std::string out;
    for (const char* sql :
         {"SELECT * FROM studies ORDER BY id", "SELECT * FROM points ORDER BY id",
          "SELECT id, run_key, engine_version, scene_json, F, seed, status, outcome, stop_reason, verdict, t_decided, "
          "t_end, events, cpu_s, wall_s, attempts, failures, host, summary_json, series_json, created_at, started_at, "
          "finished_at FROM runs ORDER BY id",
          "SELECT * FROM point_runs ORDER BY point_id, run_id"}) {
        sqlite3_stmt* st = nullptr;
        sqlite3_prepare_v2(h, sql, -1, &st, nullptr);
        while (sqlite3_step(st) == SQLITE_ROW) {
            for (int c = 0; c < sqlite3_column_count(st); ++c) {
                char buf[64];
                switch (sqlite3_column_type(st, c)) {
                case SQLITE_NULL: out += "NULL"; break;
                case SQLITE_FLOAT:
                    std::snprintf(buf, sizeof buf, "%.17g", sqlite3_column_double(st, c));
                    out += std::string("R") + buf;
                    break;
                case SQLITE_INTEGER: out += "I" + std::to_string(sqlite3_column_int64(st, c)); break;
                default: out += "T" + std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, c)));
                }
                out += "|";
            }
            out += "\n";
        }
        sqlite3_finalize(st);
        out += "--\n";
    }
    sqlite3_close(h);
    return out;
}

std::int64_t count(const std::string& db, const std::string& sql) {
    sqlite3* h = nullptr;
    sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr);
    const std::int64_t n = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_int64(st, 0) : -1;
    sqlite3_finalize(st);
    sqlite3_close(h);
    return n;
}

// What a store holds, events included: a refused import must change none of it.
std::string fingerprint(const std::string& db) {
    return dump_rows(db) + std::to_string(count(db, "SELECT count(*) FROM events"));
}

std::string export_all(const std::string& db) {
    Store s(db, true);
    return write_archive(s, {});
}

std::string export_after(const std::string& db, const std::vector<ArchiveBase>& bases, ArchiveSummary* sum) {
    Store s(db, true);
    return write_archive(s, {}, sum, bases);
}

ImportCounts import_into(const std::string& db, const std::string& bytes) {
    Store s(db);
    return import_archive(s, bytes);
}

// sha256sum's answer for the bytes, an independent computation of the digest an archive names.
std::string sha256sum(const std::string& bytes) {
    const std::string f = temp_path("digest.bin");
    std::ofstream(f, std::ios::binary) << bytes;
    std::string out(64, '\0');
    FILE* p = popen(("sha256sum " + f).c_str(), "r");
    const std::size_t n = p ? std::fread(&out[0], 1, 64, p) : 0;
    if (p) pclose(p);
    std::remove(f.c_str());
    out.resize(n);
    return out;
}

TEST(Archive, RoundTripIntoAnEmptyStoreKeepsEveryRowAndTheBytes) {
    const std::string a = temp_path("a.db"), b = temp_path("b.db");
    Filled f;
    {
        Store s(a);
        f = fill(s);
        // 4.5 was in flight when a daemon stopped: queued again with the CPU of its attempt.
        ASSERT_TRUE(s.mark_run_started(f.runs[3], "job-4", "node7"));
        s.mark_run_requeued(f.runs[3], 4.75, "stopped with the daemon", false);
    }
    ArchiveSummary sum;
    std::string bytes;
    {
        Store s(a, true);
        bytes = write_archive(s, {}, &sum);
    }
    EXPECT_EQ(sum.studies, 1);
    EXPECT_EQ(sum.points, 2);
    EXPECT_EQ(sum.runs_done, 3);
    EXPECT_EQ(sum.runs_pending, 1);
    EXPECT_EQ(sum.links, 5);
    EXPECT_EQ(export_all(a), bytes) << "the same store content gives the same bytes";
    ImportCounts n;
    {
        Store s(b);
        n = import_archive(s, bytes);
    }
    EXPECT_EQ(n.studies_added, 1);
    EXPECT_EQ(n.points_added, 2);
    EXPECT_EQ(n.runs_added, 4);
    EXPECT_EQ(n.links_added, 5);
    EXPECT_EQ(n.runs_skipped + n.runs_completed + n.studies_matched + n.points_matched, 0);
    // Every column of every row, ids included, except the queued run's (a request and its CPU).
    edit_store(a, "UPDATE runs SET attempts=0, failures=0, wall_s=0, host='', started_at=NULL "
                  "WHERE status!='done'");
    EXPECT_EQ(dump_rows(b), dump_rows(a));
    EXPECT_EQ(export_all(b), bytes) << "an imported store exports to the archive it came from";
    Store s(b, true);
    const auto r0 = s.run(f.runs[0], true);
    ASSERT_TRUE(r0);
    EXPECT_EQ(r0->series_json, R"({"t":[0,0.5,1],"E_x":[1,2,3],"E_y":[4.25,5,6],"E_z":[7,8,9.125]})");
    EXPECT_EQ(r0->events, 123456789012ull);
    EXPECT_EQ(r0->dir, b + ".runs/r" + std::to_string(f.runs[0])) << "run directories are the importing store's";
    EXPECT_EQ(r0->job_id, "") << "an executor's handle does not travel";
    EXPECT_DOUBLE_EQ(s.run(f.runs[2])->cpu_s, 1.0 / 3.0);
    const auto queued = s.run(f.runs[3]);
    EXPECT_EQ(queued->status, RunStatus::Queued);
    EXPECT_FALSE(queued->outcome.has_value());
    EXPECT_DOUBLE_EQ(queued->cpu_s, 4.75) << "the CPU already spent on a queued run travels with it";
    const auto p1 = s.point(f.p1);
    EXPECT_TRUE(std::isinf(p1->hi)) << "an open bound stays open";
    EXPECT_TRUE(std::isnan(p1->w));
    EXPECT_EQ(s.study(f.study)->progress.runs_done, 3);
    remove_store(a);
    remove_store(b);
}

TEST(Archive, ImportTwiceIsImportOnce) {
    const std::string a = temp_path("a.db"), b = temp_path("b.db");
    {
        Store s(a);
        fill(s);
    }
    const std::string bytes = export_all(a);
    {
        Store s(b);
        import_archive(s, bytes);
    }
    const std::string once = dump_rows(b);
    ImportCounts n;
    {
        Store s(b);
        n = import_archive(s, bytes);
    }
    EXPECT_EQ(dump_rows(b), once);
    EXPECT_EQ(n.studies_added + n.points_added + n.runs_added + n.runs_completed + n.links_added + n.points_updated, 0);
    EXPECT_EQ(n.studies_matched, 1);
    EXPECT_EQ(n.points_matched, 2);
    EXPECT_EQ(n.runs_skipped, 4);
    remove_store(a);
    remove_store(b);
}

TEST(Archive, MergeSharesTheRunsTheStoreAlreadyHolds) {
    const std::string a = temp_path("a.db"), c = temp_path("c.db");
    Filled f;
    {
        Store s(a);
        f = fill(s);
    }
    const std::string bytes = export_all(a);
    // Store c: the same spec submitted there (another submission: another study), which has
    // run 1.5 done with its own result, wants 2.5 (queued) and has a run of its own.
    std::int64_t own_15 = 0, own_25 = 0, own_99 = 0, own_study = 0;
    {
        Store s(c);
        own_study = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
        const auto pts = s.points(own_study);
        const auto ids = s.add_runs(pts[0].id, 1, {request(99, 1), request(1.5, 11), request(2.5, 12)}, "test");
        own_99 = ids[0];
        own_15 = ids[1];
        own_25 = ids[2];
        s.mark_run_done(own_15, result("arrested", 9.0, 50));
    }
    ImportCounts n;
    {
        Store s(c);
        n = import_archive(s, bytes);
    }
    EXPECT_EQ(n.studies_added, 1);
    EXPECT_EQ(n.studies_matched, 0) << "another submission of the same spec is another study";
    EXPECT_EQ(n.runs_skipped, 1);    // 1.5: done here already, kept as it is
    EXPECT_EQ(n.runs_completed, 1);  // 2.5: queued here, done in the archive
    EXPECT_EQ(n.runs_added, 2);      // 3.5 and 4.5
    EXPECT_EQ(count(c, "SELECT count(*) FROM runs"), 5) << "3 of its own + 2 new, none twice";
    EXPECT_EQ(count(c, "SELECT count(DISTINCT run_key) FROM runs"), 5);
    Store s(c, true);
    EXPECT_EQ(s.run(own_15)->cpu_s, 9.0) << "a run already done keeps its own result";
    const auto r25 = s.run(own_25, true);
    EXPECT_EQ(r25->status, RunStatus::Done);
    EXPECT_EQ(r25->outcome, Outcome::Flowing);
    EXPECT_EQ(r25->cpu_s, 3.25);
    EXPECT_EQ(r25->series_json, R"({"t":[0,0.5,1],"E_x":[1,2,3],"E_y":[4.25,5,6],"E_z":[7,8,9.125]})");
    EXPECT_EQ(s.run(own_99)->status, RunStatus::Queued);
    // The imported study's points use the store's rows of the shared runs.
    const auto studies = s.studies();
    ASSERT_EQ(studies.size(), 2u);
    const std::int64_t imported = studies[0].id == own_study ? studies[1].id : studies[0].id;
    const auto pts = s.points(imported);
    ASSERT_EQ(pts.size(), 2u);
    std::vector<std::int64_t> used;
    for (const RunRow& r : s.point_runs(pts[0].id)) used.push_back(r.id);
    ASSERT_EQ(used.size(), 3u);
    EXPECT_EQ(used[0], own_15);
    EXPECT_EQ(used[1], own_25);
    EXPECT_EQ(pts[0].status, WorkStatus::Complete);
    EXPECT_DOUBLE_EQ(pts[0].F_ex, 2.0);
    remove_store(a);
    remove_store(c);
}

TEST(Archive, RefusalsNameTheProblemAndLeaveTheStoreUntouched) {
    const std::string a = temp_path("a.db"), b = temp_path("b.db");
    {
        Store s(a);
        fill(s);
    }
    const std::string good = export_all(a);
    {
        // b holds the archive already, so an import that got through would still change
        // nothing visible: a fresh study is added to make any partial write show.
        Store s(b);
        s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    }
    const std::string before = fingerprint(b);
    auto refused = [&](const std::string& bytes, ArchiveError::Kind kind, const std::string& words,
                       const std::string& what) {
        try {
            Store s(b);
            import_archive(s, bytes);
            ADD_FAILURE() << what << ": accepted";
        } catch (const ArchiveError& e) {
            EXPECT_EQ(static_cast<int>(e.kind), static_cast<int>(kind)) << what << ": " << e.what();
            EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << what << ": " << e.what();
        }
    };
    refused("", ArchiveError::Kind::not_archive, "empty", "an empty file");
    refused("hello, world\n", ArchiveError::Kind::not_archive, "not a wetsweep archive", "a text file");
    refused(kTwoPoints, ArchiveError::Kind::not_archive, "JSON", "a spec");
    {
        std::ifstream in(a, std::ios::binary);
        std::stringstream ss;
        ss << in.rdbuf();
        refused(ss.str(), ArchiveError::Kind::not_archive, "SQLite database", "a store");
    }
    // A newer format: the version field (offset 12) raised; named with its producer.
    std::string newer = good;
    newer[12] = static_cast<char>(kArchiveFormat + 1);
    const std::string fmt = "format " + std::to_string(kArchiveFormat + 1);
    refused(newer, ArchiveError::Kind::unsupported, fmt + ", written by wetsweep " WETSWEEP_VERSION, fmt);
    // A store schema newer than this one's, in a well-formed archive.
    json p = json::parse(unpack_archive(good));
    p["schema_version"] = Store::kSchemaVersion + 1;
    refused(pack_archive(p.dump()), ArchiveError::Kind::unsupported, "schema version", "newer schema");
    // A column this store does not have.
    p = json::parse(unpack_archive(good));
    p["runs"][0]["colour"] = "blue";
    refused(pack_archive(p.dump()), ArchiveError::Kind::unsupported, "'colour'", "unknown column");
    // Well-formed containers around bad content.
    refused(pack_archive("not json"), ArchiveError::Kind::damaged, "not JSON", "not JSON");
    p = json::parse(unpack_archive(good));
    p["links"].push_back({{"point_id", 1}, {"run_id", 999}, {"round", 1}});
    refused(pack_archive(p.dump()), ArchiveError::Kind::damaged, "run 999", "a dangling link");
    p = json::parse(unpack_archive(good));
    p["runs"][1]["run_key"] = p["runs"][0]["run_key"];
    refused(pack_archive(p.dump()), ArchiveError::Kind::damaged, "appears twice", "a repeated run key");
    // Truncated at every length.
    for (std::size_t n = 1; n < good.size(); ++n)
        refused(good.substr(0, n), ArchiveError::Kind::damaged, "truncated", "truncated to " + std::to_string(n));
    // Trailing bytes.
    refused(good + "x", ArchiveError::Kind::damaged, "follow the end", "one byte appended");
    // Every byte flipped in turn: refused, whatever the byte held (magic, version, sizes,
    // compressed content, checksum); from the compressed content on, by the checksum.
    const std::size_t content = 34 + static_cast<std::size_t>(static_cast<unsigned char>(good[16]));
    for (std::size_t i = 0; i < good.size(); ++i) {
        std::string bad = good;
        bad[i] = static_cast<char>(bad[i] ^ 0x20);
        try {
            Store s(b);
            import_archive(s, bad);
            ADD_FAILURE() << "byte " << i << " flipped: accepted";
        } catch (const ArchiveError& e) {
            if (i >= content) {
                EXPECT_NE(std::string(e.what()).find("checksum mismatch"), std::string::npos)
                    << "byte " << i << ": " << e.what();
            }
        }
    }
    EXPECT_EQ(fingerprint(b), before);
    remove_store(a);
    remove_store(b);
}

TEST(Archive, AConflictingStudyRollsBackTheWholeImport) {
    const std::string a = temp_path("a.db"), b = temp_path("b.db");
    Filled f;
    {
        Store s(a);
        f = fill(s);
    }
    {
        Store s(b);
        import_archive(s, export_all(a));
    }
    // a gets a new run (which the next import would add first), b's copy of point 1 is changed.
    {
        Store s(a);
        const auto id = s.add_runs(f.p1, 2, {request(5.5, 15)}, "test");
        s.mark_run_done(id[0], result("flowing", 1, 10));
    }
    edit_store(b, "UPDATE points SET point_json='{}' WHERE idx=1");
    const std::string before = fingerprint(b);
    try {
        Store s(b);
        import_archive(s, export_all(a));
        ADD_FAILURE() << "accepted";
    } catch (const ArchiveError& e) {
        EXPECT_EQ(e.kind, ArchiveError::Kind::conflict) << e.what();
        EXPECT_NE(std::string(e.what()).find("idx 1 differs"), std::string::npos) << e.what();
    }
    EXPECT_EQ(fingerprint(b), before) << "the run added before the conflict was found is rolled back";
    remove_store(a);
    remove_store(b);
}

// An executor that "runs" a job at once: flowing above F = 1.2, arrested below, and counts
// the jobs it was given. capacity 0 holds every run in the queue.
class InstantExecutor : public Executor {
public:
    int cap = 2;
    int started = 0;
    std::function<void()> on_first_start;  // called as the first job starts
    // Slow fates: every run is undecided at a horizon below 100 (keeping its checkpoint, as
    // real runs do) and decided at t = 90 when watched longer.
    bool slow = false;
    int capacity() const override { return cap; }
    void start(const Job& job) override {
        ++started;
        if (started == 1 && on_first_start) on_first_start();
        std::ifstream in(job.dir + "/scene.json");
        const json scene = json::parse(in);
        const double F = scene.at("F").get<double>();
        std::string outcome = F > 1.2 ? "flowing" : "arrested";
        double t_end = 5.0;
        const double horizon = job.t_max > 0 ? job.t_max : scene.at("t_max").get<double>();
        if (slow) {
            std::ofstream(job.dir + "/checkpoint.bin") << "checkpoint";
            t_end = horizon < 100 ? horizon : 90.0;
            if (horizon < 100) outcome = "undecided";
        }
        json r = {{"verdict", {{"outcome", outcome}, {"reason", "instant"}, {"t_decided", t_end}}},
                  {"stop_reason", outcome == "undecided" ? "t_max" : "decided"},
                  {"t_end", t_end},
                  {"run", {{"t_max", horizon}}},
                  {"counters", {{"physical_events", 1000}}},
                  {"perf", {{"cpu_s", 0.5}, {"wall_s", 0.5}}},
                  {"series", {{"t", {0, 5}}, {"E_x", {1, 1}}, {"E_y", {1, F > 1.2 ? 2 : 0}}, {"E_z", {1, 1}},
                              {"bridges", {0, 0}}}},
                  {"ledger", json::object()},
                  {"profiles", {{"C_f", 0.6}, {"x", json::array()}, {"v_y", json::array()}}},
                  {"floor_force", json::object()}};
        std::ofstream(job.dir + "/result.json") << r.dump();
        done_.push_back({job.run_id, JobEnd::Succeeded, "exit code 0", 0.5, "test-host"});
    }
    std::vector<Finished> poll() override { return std::exchange(done_, {}); }
    void cancel(std::int64_t) override {}
    std::vector<std::int64_t> adopt(const std::vector<Job>&) override { return {}; }

private:
    std::vector<Finished> done_;
};

const char* kSmall = R"({"name": "small", "grid": {"L": 6, "h": 2},
  "protocol": {"t_max": 60, "tolerance": 0.2, "batch": 2, "seed": 3, "cpu_budget_s": 0, "max_runs": 12}})";

bool all_finished(Store& s) {
    for (const StudyRow& st : s.studies())
        if (st.status == WorkStatus::Queued || st.status == WorkStatus::Running) return false;
    return true;
}

void run_daemon(Store& s, Daemon& d) {
    for (int i = 0; i < 200 && !all_finished(s); ++i) d.tick();
}

TEST(Archive, TheDaemonNeverRecomputesAnImportedRun) {
    const std::string a = temp_path("a.db"), b = temp_path("b.db"), c = temp_path("c.db");
    // Store a: a small study computed.
    std::vector<PointRow> original;
    {
        Store s(a);
        s.insert_study(spec_of(kSmall), kSmall);
        InstantExecutor ex;
        Daemon d(s, ex);
        d.recover();
        run_daemon(s, d);
        ASSERT_TRUE(all_finished(s));
        ASSERT_GT(ex.started, 2);
        original = s.points(1);
        ASSERT_EQ(original[0].status, WorkStatus::Complete);
    }
    const std::string bytes = export_all(a);
    // Store b: imported, then the same spec submitted again: every run it wants is known.
    {
        Store s(b);
        import_archive(s, bytes);
        const std::int64_t again = s.insert_study(spec_of(kSmall), kSmall);
        InstantExecutor ex;
        Daemon d(s, ex);
        d.recover();
        run_daemon(s, d);
        ASSERT_TRUE(all_finished(s));
        EXPECT_EQ(ex.started, 0) << "no run computed again";
        const auto p = s.points(again);
        EXPECT_EQ(p[0].status, WorkStatus::Complete);
        EXPECT_DOUBLE_EQ(p[0].F_ex, original[0].F_ex);
        EXPECT_EQ(p[0].runs, original[0].runs);
        EXPECT_EQ(s.points(1)[0].status, WorkStatus::Complete) << "the imported study itself is left done";
    }
    // Store c: the daemon already runs the study (its first runs queued, no worker free) when
    // the archive is imported through another connection.
    {
        Store s(c);
        const std::int64_t id = s.insert_study(spec_of(kSmall), kSmall);
        InstantExecutor ex;
        ex.cap = 0;
        Daemon d(s, ex);
        d.recover();
        d.tick();
        d.tick();
        ASSERT_GT(s.runs_with_status(RunStatus::Queued).size(), 0u);
        ImportCounts n;
        {
            Store other(c);
            n = import_archive(other, bytes);
        }
        EXPECT_GT(n.runs_completed, 0) << "the queued runs got the archive's results";
        ex.cap = 2;
        run_daemon(s, d);
        ASSERT_TRUE(all_finished(s));
        EXPECT_EQ(ex.started, 0) << "no run computed again";
        EXPECT_DOUBLE_EQ(s.points(id)[0].F_ex, original[0].F_ex);
    }
    remove_store(a);
    remove_store(b);
    remove_store(c);
}

TEST(Archive, ContinuedRunsTravelWithTheirHorizonsAndAreNeverRecomputed) {
    const std::string a = temp_path("a.db"), b = temp_path("b.db");
    const char* spec = R"({"name": "slow", "grid": {"L": 6, "h": 2},
      "protocol": {"t_max": 60, "t_max_long": 240, "tolerance": 0.2, "batch": 2, "seed": 3, "cpu_budget_s": 0,
                   "max_runs": 12, "observable": "verdict"}})";
    std::vector<RunRow> continued;
    PointRow original;
    {
        Store s(a);
        s.insert_study(spec_of(spec), spec);
        InstantExecutor ex;
        ex.slow = true;
        Daemon d(s, ex);
        d.recover();
        run_daemon(s, d);
        ASSERT_TRUE(all_finished(s));
        original = s.points(1)[0];
        for (const RunRow& r : s.point_runs(original.id))
            if (!r.continued_from.empty()) continued.push_back(r);
    }
    // Nothing was decided at t_max = 60, so the first runs were continued (to 120, where the
    // slow fates are decided at t = 90).
    ASSERT_FALSE(continued.empty());
    EXPECT_EQ(continued[0].continued_from.rfind(R"([{"T":60,)", 0), 0u) << continued[0].continued_from;
    EXPECT_EQ(continued[0].horizon, 120);
    EXPECT_EQ(continued[0].t_decided, 90);
    EXPECT_NE(continued[0].outcome, Outcome::Undecided);
    const std::string bytes = export_all(a);
    {
        Store s(b);
        import_archive(s, bytes);
        for (const RunRow& r : continued) {
            const auto got = s.run(r.id);
            ASSERT_TRUE(got);
            EXPECT_EQ(got->run_key, r.run_key);
            EXPECT_EQ(got->horizon, r.horizon);
            EXPECT_EQ(got->continued_from, r.continued_from);
            EXPECT_EQ(got->t_decided, r.t_decided);
            EXPECT_EQ(got->outcome, r.outcome);
        }
        // The same spec again: every run it wants is in the archive, the continued ones at the
        // horizons its rounds ask for (its rounds are the first study's): nothing is computed.
        const std::int64_t again = s.insert_study(spec_of(spec), spec);
        InstantExecutor ex;
        ex.slow = true;
        Daemon d(s, ex);
        d.recover();
        run_daemon(s, d);
        EXPECT_EQ(ex.started, 0) << "no imported run computed again";
        EXPECT_DOUBLE_EQ(s.points(again)[0].F_ex, original.F_ex);
    }
    remove_store(a);
    remove_store(b);
}

// A study exported half-way (some runs done, others queued or running) and imported into an
// empty store on another "machine" goes on there and ends as the uninterrupted one does.
TEST(Archive, AStudyExportedHalfWayFinishesElsewhereAsIfUninterrupted) {
    const std::string whole = temp_path("whole.db"), a = temp_path("a.db"), b = temp_path("b.db");
    PointRow uninterrupted;
    int runs_whole = 0;
    {
        Store s(whole);
        s.insert_study(spec_of(kSmall), kSmall);
        InstantExecutor ex;
        Daemon d(s, ex);
        d.recover();
        run_daemon(s, d);
        ASSERT_TRUE(all_finished(s));
        uninterrupted = s.points(1)[0];
        runs_whole = ex.started;
    }
    std::string bytes;
    int runs_a = 0;
    {
        Store s(a);
        s.insert_study(spec_of(kSmall), kSmall);
        InstantExecutor ex;
        Daemon d(s, ex);
        d.recover();
        for (int i = 0; i < 4; ++i) d.tick();  // round 2's runs started, not yet collected
        ASSERT_FALSE(all_finished(s));
        ASSERT_GT(s.runs_with_status(RunStatus::Running).size(), 0u);
        runs_a = static_cast<int>(s.runs_with_status(RunStatus::Done).size());
        ASSERT_GT(runs_a, 0);
        ArchiveSummary sum;
        bytes = write_archive(s, {}, &sum);
        EXPECT_EQ(sum.runs_done, runs_a);
        EXPECT_GT(sum.runs_pending, 0) << "the running ones travel as requests";
    }
    Store s(b);
    import_archive(s, bytes);
    InstantExecutor ex;
    Daemon d(s, ex);
    d.recover();
    run_daemon(s, d);
    ASSERT_TRUE(all_finished(s));
    const PointRow p = s.points(1)[0];
    EXPECT_EQ(p.status, WorkStatus::Complete);
    EXPECT_EQ(p.F_ex, uninterrupted.F_ex);
    EXPECT_EQ(p.lo, uninterrupted.lo);
    EXPECT_EQ(p.hi, uninterrupted.hi);
    EXPECT_EQ(p.runs, uninterrupted.runs);
    EXPECT_EQ(runs_a + ex.started, runs_whole) << "only the runs not done in a are computed in b";
    remove_store(whole);
    remove_store(a);
    remove_store(b);
}

// What a study finished elsewhere brings back: the settings of its points there, and what the
// import into the first store counted.
struct FinishedElsewhere {
    std::vector<std::string> point_json;  // of `study`'s points in the second store, finished
    ImportCounts imported;                // the second store's archive imported into the first
};

// `prepare` fills store a, which is exported as it stands; the archive is imported into b, where
// the daemon finishes every study; b's archive is imported back into a. Leaves the two stores at
// a and b; the caller checks what the settings written in b must hold.
FinishedElsewhere finish_elsewhere_and_merge_back(const std::function<void(Store&)>& prepare, std::int64_t study,
                                                  const std::string& a, const std::string& b) {
    FinishedElsewhere out;
    std::string early;
    {
        Store s(a);
        prepare(s);
        early = write_archive(s, {});
    }
    std::string late;
    {
        Store s(b);
        import_archive(s, early);
        InstantExecutor ex;
        Daemon d(s, ex);
        d.recover();
        run_daemon(s, d);
        EXPECT_TRUE(all_finished(s));
        for (const PointRow& p : s.points(study)) out.point_json.push_back(p.point_json);
        late = write_archive(s, {});
    }
    Store s(a);
    out.imported = import_archive(s, late);
    return out;
}

// The points of `study` in store a are those finished elsewhere, settings and all, and complete.
void expect_points_as_finished_elsewhere(const std::string& a, std::int64_t study,
                                         const std::vector<std::string>& finished) {
    Store s(a);
    const auto points = s.points(study);
    ASSERT_EQ(points.size(), finished.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        EXPECT_EQ(points[i].point_json, finished[i]);
        EXPECT_EQ(points[i].status, WorkStatus::Complete);
    }
}

// A study exported before the daemon froze one of its study priors into the points' stored
// settings (`frozen_key`, absent from every point after `early_ticks` ticks), finished elsewhere
// (where it was frozen: point `probe` has the key then), and imported back into the first store:
// the points are the same but for the frozen prior, so the import is no conflict, and the store
// takes the frozen settings with the further estimate. The study has n_points points.
void expect_frozen_elsewhere_merges_back(const char* spec, std::size_t n_points, int early_ticks,
                                         const std::string& frozen_key, std::size_t probe, const std::string& a,
                                         const std::string& b) {
    const FinishedElsewhere r = finish_elsewhere_and_merge_back(
        [&](Store& s) {
            s.insert_study(spec_of(spec), spec);
            InstantExecutor ex;
            Daemon d(s, ex);
            d.recover();
            for (int i = 0; i < early_ticks; ++i) d.tick();
            for (const PointRow& p : s.points(1)) ASSERT_EQ(p.point_json.find(frozen_key), std::string::npos);
        },
        1, a, b);
    ASSERT_EQ(r.point_json.size(), n_points);
    ASSERT_NE(r.point_json[probe].find(frozen_key), std::string::npos) << r.point_json[probe];
    EXPECT_EQ(r.imported.points_matched, static_cast<int>(n_points));
    expect_points_as_finished_elsewhere(a, 1, r.point_json);
}

// The study width prior (w_prior "study"), exported before its prior was frozen.
TEST(Archive, AStudyWhoseWidthPriorWasFrozenElsewhereMergesBack) {
    const char* spec = R"({"name": "wprior", "grid": {"L": 6, "h": [2, 3]},
      "protocol": {"t_max": 60, "tolerance": 0.005, "batch": 2, "seed": 3, "cpu_budget_s": 0, "max_runs": 24,
                   "w_prior": "study"}})";
    const std::string a = temp_path("a.db"), b = temp_path("b.db");
    expect_frozen_elsewhere_merges_back(spec, 2, 4, "w_prior_frozen", 0, a, b);
    // A point whose other settings differ is still a conflict.
    {
        Store s(b);
        edit_store(a, "UPDATE points SET point_json=replace(point_json, '\"batch\":2', '\"batch\":3') WHERE idx=1");
        Store sa(a);
        EXPECT_THROW(import_archive(s, write_archive(sa, {})), ArchiveError);
    }
    remove_store(a);
    remove_store(b);
}

// The location prior (location_prior "study"), exported while its non-pilot points were still
// waiting for the pilots.
TEST(Archive, AStudyWhoseLocationPriorWasFrozenElsewhereMergesBack) {
    const char* spec = R"({"name": "lprior", "grid": {"L": 6, "h": [2, 3, 4]},
      "protocol": {"t_max": 60, "tolerance": 0.1, "batch": 2, "seed": 3, "cpu_budget_s": 0, "max_runs": 24,
                   "location_prior": "study"}})";
    const std::string a = temp_path("a.db"), b = temp_path("b.db");
    expect_frozen_elsewhere_merges_back(spec, 3, 2, "location_prior_frozen", 2, a, b);
    remove_store(a);
    remove_store(b);
}

// A point that took its twin's runs elsewhere (its settings then name the twin: runs_from),
// exported before it had, merges back: the same point but for the key the daemon wrote once.
TEST(Archive, APointThatTookItsTwinsRunsElsewhereMergesBack) {
    const char* twin = R"({"name": "twin", "grid": {"L": 6, "h": 3},
      "protocol": {"t_max": 60, "tolerance": 0.1, "batch": 2, "seed": 3, "cpu_budget_s": 0, "max_runs": 24}})";
    const char* again = R"({"name": "again", "grid": {"L": 6, "h": [3, 4]},
      "protocol": {"t_max": 60, "tolerance": 0.1, "batch": 2, "seed": 3, "cpu_budget_s": 0, "max_runs": 24}})";
    const std::string a = temp_path("a.db"), b = temp_path("b.db");
    const FinishedElsewhere r = finish_elsewhere_and_merge_back(
        [&](Store& s) {
            s.insert_study(spec_of(twin), twin);
            InstantExecutor ex;
            Daemon d(s, ex);
            d.recover();
            run_daemon(s, d);
            ASSERT_TRUE(all_finished(s));
            s.insert_study(spec_of(again), again);  // not looked at here
        },
        2, a, b);
    ASSERT_EQ(r.point_json.size(), 2u);
    ASSERT_NE(r.point_json[0].find("\"runs_from\""), std::string::npos) << r.point_json[0];
    EXPECT_EQ(r.imported.points_matched, 3);
    expect_points_as_finished_elsewhere(a, 2, r.point_json);
    {
        Store s(a);
        EXPECT_EQ(s.point_runs(s.points(2).at(0).id).size(), s.point_runs(s.points(1).at(0).id).size())
            << "the twin's runs, linked";
    }
    // Named differently on the two sides, it is a conflict.
    {
        edit_store(b, "UPDATE points SET point_json=replace(point_json, 'study twin', 'study other') WHERE study_id=2");
        Store sb(b);
        Store sa(a);
        EXPECT_THROW(import_archive(sa, write_archive(sb, {})), ArchiveError);
    }
    remove_store(a);
    remove_store(b);
}

// A daemon's pass has picked two queued runs to start when an import
// completes them. The first is running already (it goes on); the second is not started.
TEST(Archive, ARunCompletedByAnImportWhileBeingPickedIsNotStarted) {
    const std::string a = temp_path("a.db"), c = temp_path("c.db");
    {
        Store s(a);
        s.insert_study(spec_of(kSmall), kSmall);
        InstantExecutor ex;
        Daemon d(s, ex);
        d.recover();
        run_daemon(s, d);
        ASSERT_TRUE(all_finished(s));
    }
    const std::string bytes = export_all(a);
    Store s(c);
    s.insert_study(spec_of(kSmall), kSmall);
    InstantExecutor ex;
    ImportCounts n;
    ex.on_first_start = [&] {
        Store other(c);
        n = import_archive(other, bytes);
    };
    Daemon d(s, ex);
    d.recover();
    d.tick();  // proposes round 1 (two runs)
    d.tick();  // picks both; the import lands as the first starts
    EXPECT_EQ(n.runs_completed, 1) << "the second run, still queued, took the archive's result";
    EXPECT_EQ(n.runs_skipped, 1) << "the first, running, is left to the daemon";
    EXPECT_EQ(ex.started, 1);
    run_daemon(s, d);
    ASSERT_TRUE(all_finished(s));
    EXPECT_EQ(ex.started, 1) << "only the run that was running when the archive came";
    remove_store(a);
    remove_store(c);
}

}  // namespace
}  // namespace wetsweep

namespace wetsweep {
namespace {

std::set<std::string> keys_of(const json& rows) {
    std::set<std::string> out;
    for (const json& r : rows) out.insert(r.at("run_key").get<std::string>());
    return out;
}

// Every row as an archive carries it: studies, points and links whole; a finished run with
// every column but the machine's (dir, job_id); any other run as the request it travels as,
// which for a run being continued (a record of earlier horizons and an outcome) holds the
// result of its last horizon as well, but not the attempts' machine, times and counts.
std::string dump_as_archived(const std::string& db) {
    sqlite3* h = nullptr;
    sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
    std::string out;
    auto dump = [&](const std::string& sql, const std::set<std::string>& only_if_not_done) {
        sqlite3_stmt* st = nullptr;
        sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr);
        while (sqlite3_step(st) == SQLITE_ROW) {
            bool done = true, continued = false, has_outcome = false;
            for (int c = 0; c < sqlite3_column_count(st); ++c) {
                const std::string name = sqlite3_column_name(st, c);
                const char* text = reinterpret_cast<const char*>(sqlite3_column_text(st, c));
                if (name == "status" && !only_if_not_done.empty()) done = std::string(text) == "done";
                if (name == "continued_from") continued = text && std::string(text) != "" && std::string(text) != "[]";
                if (name == "outcome") has_outcome = text && std::string(text) != "";
            }
            const bool request_only = !done && !(continued && has_outcome);
            static const std::set<std::string> kAttempts = {"attempts", "failures", "host", "started_at", "finished_at"};
            for (int c = 0; c < sqlite3_column_count(st); ++c) {
                const std::string name = sqlite3_column_name(st, c);
                if (!only_if_not_done.empty() &&
                    (name == "dir" || name == "job_id" ||
                     (!done && !only_if_not_done.count(name) && (request_only || kAttempts.count(name)))))
                    continue;
                char buf[64];
                out += name + "=";
                switch (sqlite3_column_type(st, c)) {
                case SQLITE_NULL: out += "NULL"; break;
                case SQLITE_FLOAT:
                    std::snprintf(buf, sizeof buf, "%.17g", sqlite3_column_double(st, c));
                    out += buf;
                    break;
                case SQLITE_INTEGER: out += std::to_string(sqlite3_column_int64(st, c)); break;
                default: out += reinterpret_cast<const char*>(sqlite3_column_text(st, c));
                }
                out += "|";
            }
            out += "\n";
        }
        sqlite3_finalize(st);
        out += "--\n";
    };
    dump("SELECT * FROM studies ORDER BY id", {});
    dump("SELECT * FROM points ORDER BY id", {});
    dump("SELECT * FROM runs ORDER BY id", {"id", "run_key", "engine_version", "scene_json", "F", "seed", "status",
                                            "created_at", "horizon", "continued_from", "cpu_s"});
    dump("SELECT * FROM point_runs ORDER BY point_id, run_id", {});
    sqlite3_close(h);
    return out;
}

RunResult undecided_at(double T, double cpu_s) {
    RunResult r = result("undecided", cpu_s, T);
    r.stop_reason = "t_max";
    r.horizon = T;
    return r;
}

// A run in flight when the base was made (queued there, no result) that ran to its horizon and
// was queued to a longer one before the continuation was made: on the base, the continuation
// queues it to the longer horizon with its record of the earlier one, as the whole archive
// would. (Section (c) at L = 60, run 390: skipped as "queued on both sides", it lost its
// t = 300 record and 1,088 CPU s of it.)
TEST(Archive, ARunInFlightInTheBaseAndContinuedSinceArrivesQueuedToItsLongerHorizon) {
    const std::string a = temp_path("a.db"), merged = temp_path("m.db"), whole = temp_path("w.db");
    Filled f;
    std::int64_t late = 0;
    {
        Store s(a);
        f = fill(s);
        late = s.add_runs(f.p1, 1, {request(6.5, 16)}, "test")[0];
        ASSERT_TRUE(s.mark_run_started(late, "42", "node7"));  // in flight at the export
    }
    const std::string base = export_all(a);
    {
        Store s(a);
        s.mark_run_done(late, undecided_at(50, 3));
        ASSERT_EQ(s.watch_runs(f.p1, {{late, 100}}), 1);  // queued to t = 100, not yet run
    }
    const std::string cont = export_after(a, {{"round1.wsa", base}}, nullptr);
    import_into(merged, base);
    EXPECT_EQ(count(merged, "SELECT count(*) FROM runs WHERE status='queued' AND continued_from=''"), 2)
        << "4.5 and 6.5 wait in the base as requests";
    const ImportCounts n = import_into(merged, cont);
    EXPECT_EQ(n.runs_continued, 1) << "6.5";
    import_into(whole, export_all(a));
    EXPECT_EQ(dump_as_archived(merged), dump_as_archived(whole));
    EXPECT_EQ(count(merged, "SELECT count(*) FROM runs WHERE status='queued' AND horizon=100 AND "
                            "continued_from LIKE '[{\"T\":50,%'"),
              1)
        << "queued to t = 100 with the record of its t = 50";
    // Imported again, nothing moves (the store's record now goes as far as the archive's).
    const std::string before = dump_as_archived(merged);
    EXPECT_EQ(import_into(merged, cont).runs_continued, 0);
    EXPECT_EQ(dump_as_archived(merged), before);
    for (const std::string& db : {a, merged, whole}) remove_store(db);
}

// A run's state and result as the store shows them, and its record of earlier horizons.
std::string result_row(const std::string& db, const std::string& key) {
    sqlite3* h = nullptr;
    sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(h,
                       ("SELECT status, horizon, outcome, stop_reason, verdict, t_decided, t_end, events, wall_s, "
                        "summary_json, series_json, continued_from, cpu_s FROM runs WHERE run_key='" + key + "'")
                           .c_str(),
                       -1, &st, nullptr);
    std::string out;
    if (sqlite3_step(st) == SQLITE_ROW)
        for (int c = 0; c < sqlite3_column_count(st); ++c) {
            const unsigned char* t = sqlite3_column_text(st, c);
            out += std::string(t ? reinterpret_cast<const char*>(t) : "NULL") + "|";
        }
    sqlite3_finalize(st);
    sqlite3_close(h);
    return out;
}

// Run 6.5 of point 1 of fill(), run on node7 and undecided at t = 50 (3 CPU s): the run the
// continuation tests continue.
std::int64_t undecided_at_50(Store& s, const Filled& f) {
    const std::int64_t id = s.add_runs(f.p1, 1, {request(6.5, 16)}, "test")[0];
    s.mark_run_started(id, "job-9", "node7");
    s.mark_run_done(id, undecided_at(50, 3));
    return id;
}

// A run being continued travels with the result of the horizon it reached (what the store shows
// until the longer one's arrives): imported into an empty store it reads as in the store it came
// from, and on a base that has it at an earlier horizon the further result is taken. (L = 60,
// session 24: runs 491 and 533, being continued from 600 to 1,200 at the stop, arrived as
// requests with no outcome, and the imported daemon's point 26 read two fewer runs.)
TEST(Archive, ARunBeingContinuedTravelsWithTheResultOfItsLastHorizon) {
    const std::string a = temp_path("a.db"), empty = temp_path("e.db"), merged = temp_path("m.db"),
                      whole = temp_path("w.db");
    Filled f;
    std::int64_t slow = 0;
    {
        Store s(a);
        f = fill(s);
        slow = undecided_at_50(s, f);
    }
    const std::string base = export_all(a);  // 6.5 done, undecided at t = 50
    {
        Store s(a);
        ASSERT_EQ(s.watch_runs(f.p1, {{slow, 100}}), 1);
        s.mark_run_done(slow, undecided_at(100, 5));
        ASSERT_EQ(s.watch_runs(f.p1, {{slow, 200}}), 1);  // queued to t = 200, not yet run
    }
    auto row_text = [](const std::string& db) { return result_row(db, request(6.5, 16).run_key); };
    const std::string live = row_text(a);
    ASSERT_EQ(live.rfind("queued|200.0|undecided|t_max|", 0), 0u) << live;

    import_into(empty, export_all(a));
    EXPECT_EQ(row_text(empty), live) << "queued to t = 200 with its result at t = 100, as in the store it came from";
    EXPECT_EQ(count(empty, "SELECT count(*) FROM runs WHERE status='queued' AND host='' AND attempts=0 AND "
                           "t_end=100 AND events=123456789012"),
              1)
        << "the result travels, the attempts' machine does not";

    // On its base (done there at t = 50): the continuation's further result is taken.
    import_into(merged, base);
    const ImportCounts n = import_into(merged, export_after(a, {{"round1.wsa", base}}, nullptr));
    EXPECT_EQ(n.runs_continued, 1);
    EXPECT_EQ(row_text(merged), live);
    import_into(whole, export_all(a));
    EXPECT_EQ(dump_as_archived(merged), dump_as_archived(whole));
    for (const std::string& db : {a, empty, merged, whole}) remove_store(db);
}

// The store ran a run further (to t = 100) than the archive that continues it from t = 50 to
// 200: the store's result stays and its record keeps t = 100, so the merged store exports an
// archive that imports (a row ending past its record's last horizon would be refused).
TEST(Archive, AContinuationFromAnEarlierResultThanTheStoresKeepsTheStoresHorizonInItsRecord) {
    const std::string a = temp_path("a.db"), b = temp_path("b.db"), c = temp_path("c.db");
    Filled f;
    std::int64_t slow = 0;
    {
        Store s(a);
        f = fill(s);
        slow = undecided_at_50(s, f);
    }
    const std::string base = export_all(a);
    import_into(b, base);
    {
        Store s(b);
        ASSERT_EQ(s.watch_runs(f.p1, {{slow, 100}}), 1);
        s.mark_run_done(slow, undecided_at(100, 5));
    }
    {
        Store s(a);
        ASSERT_EQ(s.watch_runs(f.p1, {{slow, 200}}), 1);
    }
    EXPECT_EQ(import_into(b, export_after(a, {{"round1.wsa", base}}, nullptr)).runs_continued, 1);
    const std::string merged = result_row(b, request(6.5, 16).run_key);
    EXPECT_EQ(merged.rfind("queued|200.0|undecided|t_max|", 0), 0u) << merged;
    EXPECT_NE(merged.find("|100.0|123456789012|"), std::string::npos) << "the store's result at t = 100 stays: " << merged;
    // Each entry holds the CPU spent to reach its horizon: 3 s to t = 50, 3 + 5 s to t = 100.
    EXPECT_NE(merged.find(R"([{"T":50,"events":123456789012,"cpu_s":3},{"T":100,"events":123456789012,"cpu_s":8}])"),
              std::string::npos)
        << merged;
    import_into(c, export_all(b));
    EXPECT_EQ(result_row(c, request(6.5, 16).run_key), merged);
    for (const std::string& db : {a, b, c}) remove_store(db);
}

// A chain whose older archive carried a continuation as a bare request (before requests carried
// the earlier result) and whose newer one carries it with the same record: the result arrives.
TEST(Archive, AnEarlierResultArrivesOnARequestAnOlderArchiveLeftBare) {
    const std::string a = temp_path("a.db"), m = temp_path("m.db");
    Filled f;
    std::int64_t slow = 0;
    {
        Store s(a);
        f = fill(s);
        slow = undecided_at_50(s, f);
        ASSERT_EQ(s.watch_runs(f.p1, {{slow, 100}}), 1);
    }
    const std::string whole = export_all(a);
    json old = json::parse(unpack_archive(whole));
    for (json& r : old["runs"])
        if (r["status"] == "queued")
            for (const char* k : {"outcome", "stop_reason", "verdict", "outcome_rho", "verdict_rho", "t_decided_rho",
                                  "t_decided", "t_end", "events", "wall_s", "summary_json", "series_json"})
                r.erase(k);
    import_into(m, pack_archive(old.dump()));
    EXPECT_EQ(count(m, "SELECT count(*) FROM runs WHERE status='queued' AND outcome IS NULL AND horizon=100"), 1);
    EXPECT_EQ(import_into(m, whole).runs_continued, 1);
    EXPECT_EQ(result_row(m, request(6.5, 16).run_key), result_row(a, request(6.5, 16).run_key));
    EXPECT_EQ(import_into(m, whole).runs_continued, 0) << "once";
    for (const std::string& db : {a, m}) remove_store(db);
}

// A run a daemon's stop cut short is queued with the CPU of its attempt (711 s); it finishes
// after the export (300 s more). A store rebuilt from the chain reads the 1,011 s the whole
// archive does, not the 300 s of the last attempt. (L = 60, session 22: runs 370 and 428 lost
// 1,028 CPU s this way, 25.18 CPU-h from the chain against 25.47 in the live store.)
TEST(Archive, TheCpuAStopBookedTravelsAndAChainImportKeepsTheLargerRecord) {
    const std::string a = temp_path("a.db"), chain = temp_path("c.db"), busy = temp_path("b.db"),
                      whole = temp_path("w.db");
    Filled f;
    std::int64_t late = 0;
    {
        Store s(a);
        f = fill(s);
        late = s.add_runs(f.p1, 1, {request(6.5, 16)}, "test")[0];
        ASSERT_TRUE(s.mark_run_started(late, "42", "node7"));
        s.mark_run_requeued(late, 711, "stopped with the daemon", false);
    }
    const std::string base = export_all(a);
    const std::string cpu_of_late = "SELECT count(*) FROM runs WHERE run_key='" + request(6.5, 16).run_key + "' AND ";
    import_into(chain, base);
    EXPECT_EQ(count(chain, cpu_of_late + "status='queued' AND cpu_s=711"), 1) << "the booked CPU arrives with the request";
    import_into(busy, base);
    {
        // This store's daemon took the run up and was stopped too: 500 s more booked here.
        Store s(busy);
        std::int64_t id = 0;
        for (const RunRow& r : s.runs_with_status(RunStatus::Queued))
            if (r.run_key == request(6.5, 16).run_key) id = r.id;
        ASSERT_TRUE(s.mark_run_started(id, "7", "here"));
        s.mark_run_requeued(id, 500, "stopped with the daemon", false);
    }
    {
        Store s(a);
        ASSERT_TRUE(s.mark_run_started(late, "43", "node7"));
        s.mark_run_done(late, result("flowing", 300, 40));
    }
    const std::string cont = export_after(a, {{"round1.wsa", base}}, nullptr);
    EXPECT_EQ(import_into(chain, cont).runs_completed, 1);
    EXPECT_EQ(count(chain, cpu_of_late + "status='done' AND cpu_s=1011"), 1) << "711 booked there, then 300 to finish";
    import_into(whole, export_all(a));
    EXPECT_EQ(dump_as_archived(chain), dump_as_archived(whole));
    EXPECT_EQ(import_into(busy, cont).runs_completed, 1);
    EXPECT_EQ(count(busy, cpu_of_late + "status='done' AND cpu_s=1211"), 1)
        << "711 + 500 booked here against 711 + 300 there: the larger record, never the sum of both";
    // The base again on the finished run: skipped, its CPU stays that of the finished record.
    EXPECT_EQ(import_into(chain, base).runs_skipped, 5);
    EXPECT_EQ(count(chain, cpu_of_late + "cpu_s=1011"), 1);
    for (const std::string& db : {a, chain, busy, whole}) remove_store(db);
}

TEST(Archive, AContinuationHoldsWhatItsBaseLacksAndOnItsBaseGivesWhatTheWholeArchiveWould) {
    const std::string a = temp_path("a.db"), base_only = temp_path("b.db"), merged = temp_path("m.db"),
                      whole = temp_path("w.db"), empty = temp_path("e.db"), own = temp_path("o.db");
    Filled f;
    std::int64_t slow = 0, slower = 0;
    {
        Store s(a);
        f = fill(s);
        // Two runs undecided at t = 50, which point 1 continues to t = 100 after the base is
        // made: the first finishes there, the second is still queued at the next export.
        slow = s.add_runs(f.p1, 1, {request(6.5, 16)}, "test")[0];
        s.mark_run_done(slow, undecided_at(50, 1));
        slower = s.add_runs(f.p1, 1, {request(8.5, 18)}, "test")[0];
        s.mark_run_done(slower, undecided_at(50, 1));
    }
    const std::string base = export_all(a);
    {
        Store s(a);
        s.mark_run_done(f.runs[3], result("arrested", 2, 60));               // queued in the base
        const auto added = s.add_runs(f.p1, 2, {request(5.5, 15)}, "test");  // new since
        s.mark_run_done(added[0], result("flowing", 1, 10));
        ASSERT_EQ(s.watch_runs(f.p1, {{slow, 100}, {slower, 100}}), 2);
        s.mark_run_done(slow, undecided_at(100, 2));
        // Point 0 changes within its round (no "further" for the old merge rule), point 1
        // finishes, so the study does; its priority changed before.
        const PointUpdate u = point0_finished_at(2.05);
        s.update_point(f.p0, u);
        PointUpdate v = u;
        v.F_ex = 3.0;
        v.lo = 2.5;
        v.hi = 3.5;
        v.runs = 4;
        s.update_point(f.p1, v);
        EXPECT_FALSE(s.set_study_priority(f.study, 7).refused);
        EXPECT_EQ(s.refresh_study(f.study), WorkStatus::Complete);
    }
    ArchiveSummary sum;
    const std::string cont = export_after(a, {{"round1.wsa", base}}, &sum);
    EXPECT_EQ(sum.runs_in_base, 3) << "1.5, 2.5 and 3.5 are in the base as they are";
    EXPECT_EQ(sum.runs_done, 3) << "4.5 finished since, 5.5 is new, 6.5 was continued";
    EXPECT_EQ(sum.runs_pending, 1) << "8.5, queued to be continued";
    EXPECT_EQ(static_cast<unsigned char>(cont[12]), 2) << "a continuation is format 2";
    EXPECT_EQ(static_cast<unsigned char>(base[12]), 1) << "a whole archive stays format 1, which every wetsweep reads";
    EXPECT_EQ(export_after(a, {{"round1.wsa", base}}, nullptr), cont) << "deterministic";
    const json jc = json::parse(unpack_archive(cont));
    EXPECT_EQ(keys_of(jc["runs"]), (std::set<std::string>{request(4.5, 14).run_key, request(5.5, 15).run_key,
                                                          request(6.5, 16).run_key, request(8.5, 18).run_key}));
    EXPECT_EQ(keys_of(jc["base_runs"]), (std::set<std::string>{request(1.5, 11).run_key, request(2.5, 12).run_key,
                                                               request(3.5, 13).run_key}));
    EXPECT_EQ(jc["base"], json::parse(R"([{"file": "round1.wsa", "sha256": ")" + sha256sum(base) + R"("}])"));
    EXPECT_EQ(jc["links"], json::parse(unpack_archive(export_all(a)))["links"]) << "links name base runs by id";

    // Without its base: refused, naming the base, and nothing written.
    {
        Store s(empty);
    }
    const std::string untouched = fingerprint(empty);
    try {
        import_into(empty, cont);
        ADD_FAILURE() << "accepted without its base";
    } catch (const ArchiveError& e) {
        EXPECT_EQ(e.kind, ArchiveError::Kind::needs_base) << e.what();
        const std::string m = e.what();
        EXPECT_NE(m.find("round1.wsa"), std::string::npos) << m;
        EXPECT_NE(m.find("of the 3 finished runs it takes from there, 3 are not in this store"), std::string::npos) << m;
        EXPECT_NE(m.find("import that first"), std::string::npos) << m;
    }
    EXPECT_EQ(fingerprint(empty), untouched);

    // On its base: every row as the whole archive of the same store gives it.
    import_into(base_only, base);
    import_into(merged, base);
    const ImportCounts n = import_into(merged, cont);
    EXPECT_EQ(n.runs_from_base, 3);
    EXPECT_EQ(n.runs_added, 1) << "5.5";
    EXPECT_EQ(n.runs_completed, 2) << "4.5 was queued there, 6.5 undecided at t = 50: both take the newer result";
    EXPECT_EQ(n.runs_continued, 1) << "8.5 is queued to t = 100, as the daemon there would";
    EXPECT_EQ(n.points_updated, 2);
    EXPECT_EQ(n.studies_updated, 1);
    import_into(whole, export_all(a));
    EXPECT_EQ(dump_as_archived(merged), dump_as_archived(whole));
    EXPECT_EQ(count(merged, "SELECT count(*) FROM runs WHERE horizon=100 AND t_end=100 AND continued_from LIKE '[{%'"), 1)
        << "the continued run arrives with its horizon and its record of the earlier one";
    EXPECT_EQ(count(merged, "SELECT count(*) FROM runs WHERE status='queued' AND horizon=100 AND t_end=50"), 1)
        << "the run queued to be continued keeps its earlier result until it is";

    // A store that moved on by itself since the base keeps its own rows (the usual rules).
    import_into(own, base);
    {
        Store s(own);
        s.update_point(f.p0, point0_finished_at(1.95));
    }
    import_into(own, cont);
    {
        Store s(own, true);
        EXPECT_DOUBLE_EQ(s.point(f.p0)->F_ex, 1.95) << "its own estimate, made after the base, is kept";
        EXPECT_DOUBLE_EQ(s.point(f.p1)->F_ex, 3.0) << "the point it had not touched takes the new row";
    }

    // A continuation of the continuation, naming only it: its base's base is reached through it.
    {
        Store s(a);
        const auto added = s.add_runs(f.p1, 3, {request(7.5, 17)}, "test");
        s.mark_run_done(added[0], result("flowing", 1, 10));
        s.mark_run_done(slower, undecided_at(100, 2));
    }
    ArchiveSummary sum2;
    const std::string cont2 = export_after(a, {{"round2.wsa", cont}}, &sum2);
    EXPECT_EQ(sum2.runs_in_base, 6) << "three through the first base, 4.5, 5.5 and 6.5 in the second";
    EXPECT_EQ(sum2.runs_done, 2) << "7.5 and 8.5";
    try {
        import_into(base_only, cont2);
        ADD_FAILURE() << "accepted with only the first base";
    } catch (const ArchiveError& e) {
        EXPECT_EQ(e.kind, ArchiveError::Kind::needs_base) << e.what();
        EXPECT_NE(std::string(e.what()).find("1 are not in this store and 2 are in it but not as far"), std::string::npos)
            << "5.5 absent; 4.5 queued and 6.5 at t = 50 there: " << e.what();
    }
    import_into(merged, cont2);
    remove_store(whole);
    import_into(whole, export_all(a));
    EXPECT_EQ(dump_as_archived(merged), dump_as_archived(whole));

    // A base that is not an archive is named; nothing is written.
    try {
        export_after(a, {{"notes.txt", "hello"}}, nullptr);
        ADD_FAILURE() << "a text file taken as a base";
    } catch (const ArchiveError& e) {
        EXPECT_NE(std::string(e.what()).find("the base archive notes.txt: not a wetsweep archive"), std::string::npos)
            << e.what();
    }
    // Malformed continuations.
    auto damaged = [&](json p, std::uint32_t format, const std::string& words) {
        try {
            import_into(merged, pack_archive(p.dump(), format));
            ADD_FAILURE() << words << ": accepted";
        } catch (const ArchiveError& e) {
            EXPECT_EQ(e.kind, ArchiveError::Kind::damaged) << e.what();
            EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
        }
    };
    json p = jc;
    p["base_runs"][0]["id"] = p["runs"][0]["id"];
    damaged(p, 2, "appears twice");
    p = jc;
    p["base_runs"].erase(0);
    damaged(p, 2, "which are not both in it");
    p = jc;
    p["base"] = json::array();
    damaged(p, 2, "names no base");
    p = jc;
    p["base_points"].push_back({{"id", 999}, {"updated_at", 1.0}});
    damaged(p, 2, "base_points names point 999");
    p = jc;
    p["format_version"] = 1;
    damaged(p, 1, "a format-1 archive names a base");
    damaged(jc, 1, "format version differs");
    for (const std::string& db : {a, base_only, merged, whole, empty, own}) remove_store(db);
}

// ---------------------------------------------------------------------------------------
// An archive is input like any other (issue 29): validated, bounded, unable to hurt the store.

std::string read_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::string regression(const std::string& name) {
    const std::string bytes = read_bytes(std::string(WETSWEEP_SOURCE_DIR) + "/tests/fuzz/archive_regressions/" + name);
    EXPECT_FALSE(bytes.empty()) << name;
    return bytes;
}

std::string integrity(const std::string& db) {
    sqlite3* h = nullptr;
    sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(h, "PRAGMA integrity_check", -1, &st, nullptr);
    std::string out = sqlite3_step(st) == SQLITE_ROW ? reinterpret_cast<const char*>(sqlite3_column_text(st, 0)) : "?";
    sqlite3_finalize(st);
    sqlite3_close(h);
    return out;
}

// The hand-made archives of tests/fuzz/archive_regressions (written by Python's lzma and
// hashlib, tests/fuzz/make_archive_regressions.py, from the committed section (a) archive):
// good.wsa imports, and each of the others, which today's main imported (or answered with a
// 500, or took 537 MB for), is refused naming its field; the store keeps what it had.
TEST(ArchiveInput, TheHandMadeArchivesOfIssue29AreRefusedNamingTheField) {
    const std::string db = temp_path("regress.db");
    {
        Store s(db);
        fill(s);
    }
    const std::string before = fingerprint(db);
    struct Case {
        const char* file;
        ArchiveError::Kind kind;
        const char* field;
        const char* words;
    };
    using K = ArchiveError::Kind;
    const Case cases[] = {
        {"deep-spec.wsa", K::invalid, "studies[0].spec_json", "nested deeper than 64 levels"},
        {"deep-point.wsa", K::invalid, "points[0].point_json", "nested deeper than 64 levels"},
        {"deep-series.wsa", K::invalid, "runs[0].series_json", "nested deeper than 64 levels"},
        {"version-number.wsa", K::invalid, "wetsweep_version", "not a string"},
        {"study-id-max.wsa", K::invalid, "studies[0].id", "from 1 to 9007199254740991"},
        {"study-id-zero.wsa", K::invalid, "studies[0].id", "from 1 to 9007199254740991"},
        {"study-id-negative.wsa", K::invalid, "studies[0].id", "is -3"},
        {"run-id-max.wsa", K::invalid, "runs[0].id", "from 1 to 9007199254740991"},
        {"spec-L-negative.wsa", K::invalid, "studies[0].spec_json", "grid.L"},
        {"point-round-text.wsa", K::invalid, "points[0].round", "must be an integer"},
        {"point-L-huge.wsa", K::invalid, "points[0].point_json", "<= 1000000 diameters"},
        {"claims-512MiB.wsa", K::too_large, "", "more than 1000 times the archive's 171 bytes"},
    };
    for (const Case& c : cases) {
        try {
            Store s(db);
            import_archive(s, regression(c.file));
            ADD_FAILURE() << c.file << ": accepted";
        } catch (const ArchiveError& e) {
            EXPECT_EQ(static_cast<int>(e.kind), static_cast<int>(c.kind)) << c.file << ": " << e.what();
            EXPECT_EQ(e.field, c.field) << c.file << ": " << e.what();
            EXPECT_NE(std::string(e.what()).find(c.words), std::string::npos) << c.file << ": " << e.what();
        }
    }
    EXPECT_EQ(fingerprint(db), before) << "a refused import wrote nothing, not even an event";
    EXPECT_EQ(integrity(db), "ok");
    // The forger is right about everything else: its unchanged archive imports, at its ids.
    {
        Store s(db);
        const ImportCounts n = import_archive(s, regression("good.wsa"));
        EXPECT_EQ(n.studies_added, 1);
        EXPECT_EQ(n.points_added, 1);
        EXPECT_EQ(n.runs_added, 1);
        EXPECT_EQ(n.links_added, 1);
    }
    const std::string empty = temp_path("regress-empty.db");
    {
        Store s(empty);
        import_archive(s, regression("good.wsa"));
        ASSERT_EQ(s.studies().size(), 1u);
        EXPECT_EQ(s.studies()[0].id, 1) << "the committed archive's study id, kept in an empty store";
    }
    remove_store(db);
    remove_store(empty);
}

// Ids: an archive may not give a row an id the API cannot address (0, negative, beyond 2^53 - 1,
// the integers a JSON client holds exactly); at the edge it is kept, and the store's next own
// id is its largest plus one, so every row stays addressable and new ids stay sequential.
TEST(ArchiveInput, IdsOutsideWhatTheApiAddressesAreRefusedAndNewIdsStaySequential) {
    const std::string a = temp_path("ids-a.db"), b = temp_path("ids-b.db");
    {
        Store s(a);
        fill(s);
    }
    const json good = json::parse(unpack_archive(export_all(a)));
    {
        Store s(b);
        s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    }
    const std::string before = fingerprint(b);
    const std::int64_t edge = (std::int64_t{1} << 53) - 1;  // 9007199254740991
    for (const auto& [table, column, value] :
         std::vector<std::tuple<std::string, std::string, json>>{{"studies", "id", 0},
                                                                 {"studies", "id", -3},
                                                                 {"studies", "id", edge + 1},
                                                                 {"studies", "id", INT64_MAX},
                                                                 {"studies", "id", 18446744073709551615ull},
                                                                 {"studies", "id", 1.5},
                                                                 {"points", "id", 0},
                                                                 {"runs", "id", edge + 1}}) {
        json p = good;
        const json old = p[table][0][column];
        p[table][0][column] = value;
        // keep the archive's own references consistent, so the id alone is what is wrong
        if (table == "studies")
            for (json& pt : p["points"]) pt["study_id"] = value;
        if (table == "points")
            for (json& l : p["links"])
                if (l["point_id"] == old) l["point_id"] = value;
        if (table == "runs")
            for (json& l : p["links"])
                if (l["run_id"] == old) l["run_id"] = value;
        try {
            Store s(b);
            import_archive(s, pack_archive(p.dump()));
            ADD_FAILURE() << table << ".id = " << value << ": accepted";
        } catch (const ArchiveError& e) {
            EXPECT_EQ(static_cast<int>(e.kind), static_cast<int>(ArchiveError::Kind::invalid)) << e.what();
            const std::string field = table + "[0]." + column;
            EXPECT_EQ(e.field, field) << e.what();
        }
    }
    EXPECT_EQ(fingerprint(b), before);
    // At the edge: kept, and the next submission takes edge + 1, addressable (< 10^18).
    json p = good;
    p["studies"][0]["id"] = edge;
    for (json& pt : p["points"]) pt["study_id"] = edge;
    {
        Store s(b);
        import_archive(s, pack_archive(p.dump()));
        ASSERT_TRUE(s.study(edge));
        EXPECT_EQ(s.insert_study(spec_of(kTwoPoints), kTwoPoints), edge + 1);
    }
    EXPECT_EQ(integrity(b), "ok");
    remove_store(a);
    remove_store(b);
}

// Every column's type and every state, range and setting, by the code that checks what the row
// came from; a wrong one is refused naming its row and column (the API's 422 with that field).
TEST(ArchiveInput, RowsAreValidatedAsTheSubmissionTheyCameFromWouldBe) {
    const std::string a = temp_path("rows-a.db"), b = temp_path("rows-b.db");
    {
        Store s(a);
        fill(s);
    }
    const json good = json::parse(unpack_archive(export_all(a)));
    {
        Store s(b);
        s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    }
    const std::string before = fingerprint(b);
    auto refused = [&](const std::function<void(json&)>& change, const std::string& field, const std::string& words) {
        json p = good;
        change(p);
        try {
            Store s(b);
            import_archive(s, pack_archive(p.dump()));
            ADD_FAILURE() << field << ": accepted";
        } catch (const ArchiveError& e) {
            EXPECT_EQ(static_cast<int>(e.kind), static_cast<int>(ArchiveError::Kind::invalid)) << field << ": " << e.what();
            EXPECT_EQ(e.field, field) << e.what();
            EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << field << ": " << e.what();
        }
    };
    auto spec_with = [](const char* text) { return [text](json& p) { p["studies"][0]["spec_json"] = text; }; };
    refused(spec_with(R"({"name": "two", "grid": {"L": -5, "h": [2, 3]}, "protocol": {"seed": 5}})"),
            "studies[0].spec_json", "grid.L: must be a number in (0, 10000]");
    refused(spec_with(R"({"name": "two", "grid": {"L": 6, "h": [2, 3]}, "protocol": {"seed": 5}, "colour": 1})"),
            "studies[0].spec_json", "colour");
    refused(spec_with("not json"), "studies[0].spec_json", "not a valid spec");
    refused([](json& p) { p["studies"][0]["priority"] = 0; }, "studies[0].priority", "");
    refused([](json& p) { p["studies"][0]["priority"] = "high"; }, "studies[0].priority", "must be an integer");
    refused([](json& p) { p["studies"][0]["status"] = "zombie"; }, "studies[0].status", "not a study's state");
    refused([](json& p) { p["studies"][0]["name"] = nullptr; }, "studies[0].name", "must be a string");
    refused([](json& p) { p["points"][1]["idx"] = 2; }, "points[1].idx", "its study's spec has 2 points");
    refused([](json& p) { p["points"][0]["status"] = "done"; }, "points[0].status", "not a point's state");
    refused([](json& p) { p["points"][0]["round"] = -1; }, "points[0].round", "negative");
    refused([](json& p) { p["points"][0]["point_json"] = R"({"scene": {"L": 6}})"; }, "points[0].point_json",
            "not a point's settings");
    refused([](json& p) { p["points"][0]["F_ex"] = "2.0"; }, "points[0].F_ex", "must be a number or null");
    refused([](json& p) { p["runs"][0]["outcome"] = "melted"; }, "runs[0].outcome", "flowing, arrested or undecided");
    refused([](json& p) { p["runs"][0]["scene_json"] = R"({"L": -6, "h": 2})"; }, "runs[0].scene_json",
            "not a valid scene");
    refused([](json& p) { p["runs"][0]["cpu_s"] = -1.0; }, "runs[0].cpu_s", "negative");
    refused([](json& p) { p["runs"][0]["F"] = "1.5"; }, "runs[0].F", "must be a number");
    refused([](json& p) { p["runs"][0]["continued_from"] = R"({"T": 40})"; }, "runs[0].continued_from",
            "not a JSON array");
    // A request (run 4.5, queued) holds a result only as a continuation's earlier one.
    ASSERT_EQ(good["runs"][3]["status"], "queued");
    refused([](json& p) { p["runs"][3]["outcome"] = "undecided"; }, "runs[3].outcome", "no earlier horizon");
    auto continued = [](json& p) { p["runs"][3]["continued_from"] = R"([{"T": 40, "events": 7, "cpu_s": 1}])"; };
    for (const char* o : {"melted", "arrested", "flowing"})
        refused(
            [&](json& p) {
                continued(p);
                p["runs"][3]["outcome"] = o;
                p["runs"][3]["t_end"] = 40.0;
            },
            "runs[3].outcome", "a continuation's earlier result is undecided");
    refused(
        [&](json& p) {
            continued(p);
            p["runs"][3]["outcome"] = "undecided";
            p["runs"][3]["t_end"] = 60.0;
        },
        "runs[3].t_end", "past the last earlier horizon of the queued run (40");
    refused(
        [&](json& p) {
            continued(p);
            p["runs"][3]["outcome"] = "undecided";
        },
        "runs[3].t_end", "ends at a time");
    refused([](json& p) { p["runs"][3]["verdict"] = "arrested at t = 3"; }, "runs[3].verdict",
            "without an outcome: a request carries a result only as a continuation's earlier one");
    refused([](json& p) { p["runs"][3]["host"] = "node7"; }, "runs[3].host", "only what computing it needs");
    refused(
        [&](json& p) {
            continued(p);
            p["runs"][3]["outcome"] = "undecided";
            p["runs"][3]["t_end"] = 40.0;
            p["runs"][3]["attempts"] = 2;
        },
        "runs[3].attempts", "only what computing it needs");
    refused([](json& p) { p["runs"][0]["summary_json"] = std::string(100, '{') + std::string(100, '}'); },
            "runs[0].summary_json", "nested deeper than 64 levels");
    // 2^64 + 2,741,149,071,912,150,000: past an unsigned 64-bit seed (the archive fuzzer's find;
    // it was imported and then every read of the point threw).
    refused([](json& p) { p["points"][0]["seed"] = "21187893145622701560"; }, "points[0].seed",
            "not an unsigned 64-bit integer");
    refused([](json& p) { p["runs"][0]["seed"] = "12x"; }, "runs[0].seed", "not an unsigned 64-bit integer");
    refused([](json& p) { p["links"][0]["round"] = -2; }, "links[0].round", "negative");
    refused([](json& p) { p["engine_version"] = json::array(); }, "engine_version", "not a string");
    EXPECT_EQ(fingerprint(b), before);
    EXPECT_EQ(integrity(b), "ok");
    remove_store(a);
    remove_store(b);
}

// The archive's own JSON is bounded too, before it is parsed: a row nested deeply is refused.
TEST(ArchiveInput, ThePayloadItselfIsBoundedInDepth) {
    const std::string deep = R"({"format": "wetsweep-archive", "format_version": 1, "schema_version": 4, "studies": [)" +
                             std::string(100000, '[') + std::string(100000, ']') + R"(], "points": [], "runs": [], "links": []})";
    try {
        check_archive(pack_archive(deep));
        ADD_FAILURE() << "accepted";
    } catch (const ArchiveError& e) {
        EXPECT_NE(std::string(e.what()).find("nested deeper than 8 levels"), std::string::npos) << e.what();
    }
}

// The raw SHA-256 of the bytes (libcrypto), to reseal an archive whose header a test changed.
std::string sha256_bytes(const std::string& b) {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    EVP_Digest(b.data(), b.size(), md, &len, EVP_sha256(), nullptr);
    return std::string(reinterpret_cast<const char*>(md), len);
}

std::int64_t peak_rss_kb() {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("VmHWM:", 0) == 0) return std::stoll(line.substr(6));
    return -1;
}

// The header's announced size is bounded (a limit, and a ratio to the archive's own size)
// before anything is allocated; memory then grows with what the content really decodes to.
TEST(ArchiveInput, DecompressionIsBoundedBeforeItAllocates) {
    const std::string claim = regression("claims-512MiB.wsa");  // 171 bytes announcing 512 MiB
    const std::int64_t before = peak_rss_kb();
    try {
        (void)unpack_archive(claim);
        ADD_FAILURE() << "accepted";
    } catch (const ArchiveError& e) {
        EXPECT_EQ(static_cast<int>(e.kind), static_cast<int>(ArchiveError::Kind::too_large)) << e.what();
    }
    // 512 MiB touched would raise the peak by 524288 kB; the refusal costs nothing measurable.
    EXPECT_LT(peak_rss_kb() - before, 16 * 1024) << "kB of peak memory added by the refusal";
    // The daemon's limit (ApiOptions::import_payload_limit), from the header alone.
    const std::string payload(3u << 20, ' ');  // 3 MiB of spaces: compresses about 7000-fold
    ArchiveLimits small;
    small.max_payload = 2u << 20;
    small.max_ratio = 0;  // the limit alone
    try {
        (void)unpack_archive(pack_archive(payload), nullptr, small);
        ADD_FAILURE() << "accepted";
    } catch (const ArchiveError& e) {
        EXPECT_EQ(static_cast<int>(e.kind), static_cast<int>(ArchiveError::Kind::too_large)) << e.what();
        EXPECT_NE(std::string(e.what()).find("above the limit of 2097152 bytes"), std::string::npos) << e.what();
    }
    ArchiveLimits roomy;
    roomy.max_ratio = 0;
    EXPECT_EQ(unpack_archive(pack_archive(payload), nullptr, roomy).size(), payload.size());
    // The default ratio refuses it: more than 1000 times the archive's size.
    EXPECT_THROW((void)unpack_archive(pack_archive(payload)), ArchiveError);
    // A header announcing more than the content holds (within the bounds) is refused once what
    // is there is decoded, with memory for that only.
    std::string lie = pack_archive("{}");
    const std::size_t at = 18 + static_cast<unsigned char>(lie[16]);  // the payload size
    lie[at] = 100;
    lie = lie.substr(0, lie.size() - 32) + sha256_bytes(lie.substr(0, lie.size() - 32));
    try {
        (void)unpack_archive(lie);
        ADD_FAILURE() << "accepted";
    } catch (const ArchiveError& e) {
        EXPECT_NE(std::string(e.what()).find("does not decode to the 100 bytes its header announces"), std::string::npos)
            << e.what();
    }
    // Committed archives decode within the default bounds (ratios 2.45-2.53).
    for (const char* f : {"round9-studies.wsa", "round10-studies.wsa"})
        EXPECT_NO_THROW(check_archive(read_bytes(std::string(WETSWEEP_SOURCE_DIR) + "/studies/results/archives/" + f)))
            << f;
}

// A store written before these bounds (or edited by hand) may hold a value nested deeper than
// they allow: it is read as no value (null), never recursed into; the point's settings name it.
TEST(ArchiveInput, StoredValuesBeyondTheBoundsAreReadAsNoValue) {
    const std::string deep = std::string(1000000, '[') + std::string(1000000, ']');
    std::string why;
    EXPECT_TRUE(parse_stored_json(deep, &why).is_discarded());
    EXPECT_NE(why.find("nested deeper than 64 levels (at byte 64)"), std::string::npos) << why;
    EXPECT_FALSE(parse_stored_json(std::string(64, '[') + std::string(64, ']')).is_discarded()) << "64 levels are allowed";
    EXPECT_TRUE(parse_stored_json(std::string(65, '[') + std::string(65, ']')).is_discarded());
    EXPECT_TRUE(parse_stored_json("\"" + std::string(kStoredJsonMaxBytes, 'x') + "\"", &why).is_discarded());
    EXPECT_NE(why.find("above the limit of 16777216"), std::string::npos) << why;
    try {
        (void)point_spec_from_json(deep);
        ADD_FAILURE() << "a deep point read";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("nested deeper than 64 levels"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace wetsweep
