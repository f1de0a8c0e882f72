// The SQLite store (orchestrator/store.hpp): what is stored comes back, identical runs are
// shared, cancel is idempotent, fair share follows priority, foreign, newer and damaged files
// are refused without being touched.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "orchestrator/daemon.hpp"
#include "orchestrator/measured_cf.hpp"
#include "orchestrator/point_json.hpp"
#include "orchestrator/spec.hpp"
#include "orchestrator/store.hpp"

namespace wetsweep {
namespace {

std::string temp_path(const std::string& name) {
    static int n = 0;
    return "/tmp/wetsweep-store-test-" + std::to_string(getpid()) + "-" + std::to_string(n++) + "-" + name;
}

std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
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

TEST(Store, RunKeyIncludesTheEngineVersion) {
    // runs of another engine (other trajectories) must never be reused
    const std::string scene = R"({"L": 10, "h": 4, "F": 1})";
    EXPECT_NE(run_key(scene, true, "1"), run_key(scene, true, "2"));
    EXPECT_EQ(run_key(scene, true, "2"), run_key(scene, true, "2"));
    EXPECT_EQ(DaemonOptions{}.engine_version, std::string(kEngineVersion));
    EXPECT_NE(std::string(kEngineVersion), "0.1.0");  // the staggered-kick engine's runs
}

TEST(Store, StudyAndPointsRoundTrip) {
    const std::string db = temp_path("a.db");
    Store s(db);
    const StudySpec spec = spec_of(kTwoPoints);
    const std::int64_t id = s.insert_study(spec, kTwoPoints);
    auto st = s.study(id);
    ASSERT_TRUE(st);
    EXPECT_EQ(st->name, "two");
    EXPECT_EQ(st->status, "queued");
    EXPECT_EQ(st->spec_json, kTwoPoints);
    EXPECT_EQ(st->progress.points_total, 2);
    EXPECT_LT(st->progress.remaining_s, 0) << "no estimate before a point has finished";
    const auto pts = s.points(id);
    ASSERT_EQ(pts.size(), 2u);
    EXPECT_EQ(pts[0].h, 2);
    EXPECT_EQ(pts[1].h, 3);
    EXPECT_TRUE(std::isnan(pts[0].F_ex));
    // The stored point rebuilds the same PointSpec (seed exact, above 2^53 included).
    const PointSpec back = point_spec_from_json(pts[1].point_json);
    EXPECT_EQ(back.scene.seed, spec.points[1].scene.seed);
    EXPECT_EQ(pts[1].seed, spec.points[1].scene.seed);
    EXPECT_EQ(back.scene.N, spec.points[1].scene.N);
    EXPECT_EQ(back.settings.tolerance, spec.points[1].settings.tolerance);
    EXPECT_EQ(back.batch, spec.points[1].batch);
    std::remove(db.c_str());
}

TEST(Store, IdenticalRunsAreSharedAcrossStudies) {
    const std::string db = temp_path("b.db");
    Store s(db);
    const std::int64_t a = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const std::int64_t b = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const auto pa = s.points(a), pb = s.points(b);
    const auto ra = s.add_runs(pa[0].id, 1, {request(1.5, 11), request(2.5, 12)}, "test");
    const auto rb = s.add_runs(pb[0].id, 1, {request(2.5, 12), request(3.5, 13)}, "test");
    ASSERT_EQ(ra.size(), 2u);
    ASSERT_EQ(rb.size(), 2u);
    EXPECT_EQ(ra[1], rb[0]) << "the same scene and seed is one run";
    EXPECT_NE(rb[1], ra[0]);
    EXPECT_EQ(s.runs_with_status("queued").size(), 3u);
    EXPECT_EQ(s.points_of_run(ra[1]).size(), 2u);
    RunResult res;
    res.outcome = "flowing";
    res.stop_reason = "decided";
    res.cpu_s = 2;
    res.series_json = R"({"t":[0,1],"E_x":[1,2],"E_y":[3,4],"E_z":[5,6]})";
    s.mark_run_done(ra[1], res);
    EXPECT_EQ(s.run(ra[1], true)->series_json, res.series_json);
    EXPECT_EQ(s.run(ra[1], false)->series_json, "");
    EXPECT_EQ(s.study(a)->progress.runs_done, 1);
    EXPECT_EQ(s.study(b)->progress.runs_done, 1);
    EXPECT_DOUBLE_EQ(s.study(b)->progress.cpu_s, 2);
    std::remove(db.c_str());
}

TEST(Store, CancelIsIdempotentAndLeavesOtherStudies) {
    const std::string db = temp_path("c.db");
    Store s(db);
    const std::int64_t a = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const std::int64_t b = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    EXPECT_TRUE(s.cancel_study(a, "test"));
    EXPECT_TRUE(s.cancel_study(a, "again"));
    EXPECT_FALSE(s.cancel_study(999, "none"));
    EXPECT_EQ(s.study(a)->status, "canceled");
    EXPECT_EQ(s.study(a)->message, "test") << "the second cancel changes nothing";
    for (const auto& p : s.points(a)) EXPECT_EQ(p.status, "canceled");
    EXPECT_EQ(s.study(b)->status, "queued");
    EXPECT_EQ(s.active_points().size(), 2u);
    std::remove(db.c_str());
}

TEST(Store, FairShareFollowsPriority) {
    const std::string db = temp_path("d.db");
    Store s(db);
    StudySpec low = spec_of(kTwoPoints), high = spec_of(kTwoPoints);
    high.priority = 3;
    const std::int64_t a = s.insert_study(low, kTwoPoints);
    const std::int64_t b = s.insert_study(high, kTwoPoints);
    std::uint64_t seed = 100;
    for (std::int64_t st : {a, b})
        for (const auto& p : s.points(st)) {
            std::vector<RunRequest> req;
            for (int i = 0; i < 4; ++i) req.push_back(request(1.0 + st, seed++));
            s.add_runs(p.id, 1, req, "test");
        }
    // 8 queued runs each; of the first 8 picks, the study of priority 3 gets 6, the other 2.
    const auto order = s.runnable_runs(8);
    ASSERT_EQ(order.size(), 8u);
    int of_b = 0;
    for (const auto& r : order) of_b += s.points_of_run(r.id).size() == 1 && s.point(s.points_of_run(r.id)[0])->study_id == b;
    EXPECT_EQ(of_b, 6);
    std::remove(db.c_str());
}

TEST(Store, FairShareCountsRunsAlreadyGiven) {
    // With fewer workers than studies, a study that has had its runs waits for one that has
    // had none, however the ties of the moment fall.
    const std::string db = temp_path("f.db");
    Store s(db);
    const std::int64_t a = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const std::int64_t b = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const auto ra = s.add_runs(s.points(a)[0].id, 1, {request(1.1, 1), request(1.2, 2), request(1.3, 3)}, "test");
    s.add_runs(s.points(b)[0].id, 1, {request(2.1, 4)}, "test");
    RunResult done;
    done.outcome = "arrested";
    s.mark_run_done(ra[0], done);
    s.mark_run_done(ra[1], done);
    const auto next = s.runnable_runs(1);
    ASSERT_EQ(next.size(), 1u);
    EXPECT_EQ(s.point(s.points_of_run(next[0].id)[0])->study_id, b);
    std::remove(db.c_str());
}

TEST(MeasuredCf, MeanOfTheFlowingRunsNearestFex) {
    auto run = [](double F, const char* outcome, double C_f) {
        RunRow r;
        r.F = F;
        r.status = "done";
        r.outcome = outcome;
        r.summary_json = "{\"C_f\": " + std::to_string(C_f) + "}";
        return r;
    };
    // Near F_ex = 1: flowing at 1.02, 1.05, 1.1, 1.2 (C_f 0.6, 0.62, 0.64, 0.66) and 2.0 (0.9, too
    // far: the 5th nearest), arrested at 0.99 (0.1: no flow profile).
    const std::vector<RunRow> runs = {run(2.0, "flowing", 0.9), run(1.05, "flowing", 0.62), run(0.99, "arrested", 0.1),
                                      run(1.2, "flowing", 0.66), run(1.02, "flowing", 0.6), run(1.1, "flowing", 0.64)};
    const MeasuredCf m = measured_C_f(runs, 1.0);
    EXPECT_EQ(m.runs, 4);
    EXPECT_NEAR(m.C_f, (0.6 + 0.62 + 0.64 + 0.66) / 4, 1e-12);
    EXPECT_TRUE(std::isnan(measured_C_f({run(0.9, "arrested", 0.5)}, 1.0).C_f));
}

TEST(Store, RefusesForeignNewerAndDamagedFilesUntouched) {
    // Not SQLite at all.
    const std::string junk = temp_path("junk.db");
    {
        std::ofstream o(junk, std::ios::binary);
        for (int i = 0; i < 4096; ++i) o.put(static_cast<char>((i * 7919) & 0xff));
    }
    const std::string before = slurp(junk);
    EXPECT_THROW(Store{junk}, StoreError);
    EXPECT_EQ(slurp(junk), before);
    // Another application's SQLite file.
    const std::string other = temp_path("other.db");
    {
        sqlite3* d = nullptr;
        sqlite3_open(other.c_str(), &d);
        sqlite3_exec(d, "CREATE TABLE t(x); INSERT INTO t VALUES(1);", nullptr, nullptr, nullptr);
        sqlite3_close(d);
    }
    const std::string other_before = slurp(other);
    try {
        Store s(other);
        ADD_FAILURE() << "a foreign database was opened";
    } catch (const StoreError& e) {
        EXPECT_NE(std::string(e.what()).find("another application"), std::string::npos) << e.what();
    }
    EXPECT_EQ(slurp(other), other_before);
    // Ours, but from a newer schema.
    const std::string newer = temp_path("newer.db");
    { Store s(newer); }
    {
        sqlite3* d = nullptr;
        sqlite3_open(newer.c_str(), &d);
        sqlite3_exec(d, "PRAGMA user_version = 99", nullptr, nullptr, nullptr);
        sqlite3_close(d);
    }
    try {
        Store s(newer);
        ADD_FAILURE() << "a newer schema was opened";
    } catch (const StoreError& e) {
        EXPECT_NE(std::string(e.what()).find("newer"), std::string::npos) << e.what();
    }
    // Read-only readers never create a file.
    const std::string absent = temp_path("absent.db");
    EXPECT_THROW(Store(absent, true), StoreError);
    EXPECT_NE(access(absent.c_str(), F_OK), 0);
    for (const auto& p : {junk, other, newer}) std::remove(p.c_str());
}

TEST(Store, FailedTransactionLeavesNothing) {
    const std::string db = temp_path("e.db");
    Store s(db);
    EXPECT_THROW(s.transaction([&] {
        s.insert_study(spec_of(kTwoPoints), kTwoPoints);
        throw std::runtime_error("disk full, say");
    }),
                 std::runtime_error);
    EXPECT_TRUE(s.studies().empty());
    EXPECT_TRUE(s.events(0, 100).empty());
    std::remove(db.c_str());
}

}  // namespace
}  // namespace wetsweep
