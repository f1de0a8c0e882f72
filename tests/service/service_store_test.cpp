// The SQLite store (orchestrator/store/store.hpp): what is stored comes back, identical runs are
// shared, cancel is idempotent, fair share follows priority, foreign, newer and damaged files
// are refused without being touched.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "orchestrator/daemon/daemon.hpp"
#include "orchestrator/run/run_key.hpp"
#include "orchestrator/views/measured_cf.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/store.hpp"

#include <sqlite3.h>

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

// Turns a store back into one of schema 4 or older as far as the state checks go (schema 5).
const char* kDropStateTriggers = "DROP TRIGGER studies_status_insert; DROP TRIGGER studies_status_update; DROP TRIGGER points_status_insert; DROP TRIGGER points_status_update; DROP TRIGGER runs_states_insert; DROP TRIGGER runs_states_update;";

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
    EXPECT_EQ(st->status, WorkStatus::Queued);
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

// Progress in runs: the estimator's expectation at each point with an interval, the mean of
// those for a point without one, nothing at all while no point has an interval.
TEST(Store, ProgressCountsTheRunsStillExpected) {
    const std::string db = temp_path("progress.db");
    Store s(db);
    const char* text = R"({"name": "p", "grid": {"L": 6, "h": [2, 3]}, "protocol": {"seed": 5, "tolerance": 0.02, "max_runs": 200}})";
    const std::int64_t id = s.insert_study(spec_of(text), text);
    const auto pts = s.points(id);
    ASSERT_EQ(pts.size(), 2u);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    PointUpdate u;
    u.status = WorkStatus::Running;
    u.round = 2;
    u.F_ex = 1;
    u.lo = 0;
    u.hi = 2;  // all flowing so far: a bound, no bracket
    u.w = u.w_rel = nan;
    u.runs = 4;
    u.cpu_s = 40;
    s.update_point(pts[0].id, u);
    s.update_point(pts[1].id, u);
    auto st = s.study(id);
    EXPECT_EQ(st->progress.runs_expected, -1) << "no interval anywhere: no estimate";
    EXPECT_LT(st->progress.remaining_s, 0);
    // Point 0 bracketed at half-width 0.32 = 16 tolerances with 6 decided runs: 16^0.75 = 8
    // times the decided runs in all, 42 more. Point 1 has no interval: the mean of the points
    // that have one (48 runs in all), 44 more.
    u.bracketed = true;
    u.lo = 0.68;
    u.hi = 1.32;
    u.runs = 6;
    s.update_point(pts[0].id, u);
    st = s.study(id);
    EXPECT_EQ(st->progress.runs_to_go, 42 + 44);
    EXPECT_EQ(st->progress.runs_expected, 6 + 4 + 42 + 44);
    EXPECT_LT(st->progress.remaining_s, 0) << "no run has finished: no CPU per run to count with";
    std::remove(db.c_str());
}

// One count everywhere: a study of one complete and one failed point, whose points share a run,
// counts 1 complete + 1 failed of 2 points (2 finished), and its runs once each, in runs_done
// as in runs_expected (3 distinct runs: the shared one, one more done, one failed), although
// the points' own run counts add up to 4.
TEST(Store, ACompleteAndAFailedPointAreCountedOnceAndRunsOncePerRun) {
    const std::string db = temp_path("counts.db");
    Store s(db);
    const std::int64_t id = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const auto pts = s.points(id);
    const auto r0 = s.add_runs(pts[0].id, 1, {request(1.5, 11), request(2.5, 12)}, "test");
    const auto r1 = s.add_runs(pts[1].id, 1, {request(2.5, 12), request(3.5, 13)}, "test");
    ASSERT_EQ(r0[1], r1[0]);
    RunResult res;
    res.outcome = Outcome::Flowing;
    res.stop_reason = "decided";
    res.cpu_s = 1;
    s.mark_run_done(r0[0], res);
    s.mark_run_done(r0[1], res);
    s.mark_run_failed(r1[1], 1, "engine error");
    const double nan = std::numeric_limits<double>::quiet_NaN();
    PointUpdate u;
    u.F_ex = u.lo = u.hi = u.w = u.w_rel = nan;
    u.runs = 2;
    u.status = WorkStatus::Complete;
    u.stop_reason = "tolerance";
    s.update_point(pts[0].id, u);
    u.status = WorkStatus::Failed;
    u.stop_reason = "run_failed";
    s.update_point(pts[1].id, u);
    EXPECT_EQ(s.refresh_study(id), WorkStatus::Complete);
    const Progress p = s.study(id)->progress;
    EXPECT_EQ(p.points_total, 2);
    EXPECT_EQ(p.points_complete, 1);
    EXPECT_EQ(p.points_failed, 1);
    EXPECT_EQ(p.points_done, 2);
    EXPECT_EQ(p.runs_done, 2);
    EXPECT_EQ(p.runs_failed, 1);
    EXPECT_EQ(p.runs_expected, 3);
    EXPECT_EQ(p.runs_to_go, 0);
    std::remove(db.c_str());
}

// States are checked by SQLite (schema version 5): a write of a word outside the vocabulary
// fails whoever makes it, and an old store holding one is refused at its migration, unchanged.
void sql(const std::string& db, const std::string& text) {
    sqlite3* c = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &c), SQLITE_OK);
    char* err = nullptr;
    const int rc = sqlite3_exec(c, text.c_str(), nullptr, nullptr, &err);
    const std::string msg = err ? err : "";
    sqlite3_free(err);
    sqlite3_close(c);
    ASSERT_EQ(rc, SQLITE_OK) << msg;
}

std::string sql_error(const std::string& db, const std::string& text) {
    sqlite3* c = nullptr;
    sqlite3_open(db.c_str(), &c);
    char* err = nullptr;
    sqlite3_exec(c, text.c_str(), nullptr, nullptr, &err);
    const std::string msg = err ? err : "";
    sqlite3_free(err);
    sqlite3_close(c);
    return msg;
}

TEST(Store, AStateOutsideItsVocabularyIsRefusedBySQLite) {
    const std::string db = temp_path("states.db");
    std::int64_t id = 0;
    {
        Store s(db);
        id = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
        s.add_runs(s.points(id)[0].id, 1, {request(1.5, 11)}, "test");
    }
    EXPECT_NE(sql_error(db, "UPDATE points SET status='finished'").find("points.status must be one of"), std::string::npos);
    EXPECT_NE(sql_error(db, "UPDATE runs SET outcome='maybe'").find("runs.status must be one of"), std::string::npos);
    EXPECT_NE(sql_error(db, "UPDATE studies SET status='done'").find("studies.status must be one of"), std::string::npos);
    Store s(db);
    EXPECT_EQ(s.study(id)->status, WorkStatus::Running);  // as add_runs left it: nothing was written
}

TEST(Store, AnOldStoreIsMigratedToCheckedStatesAndOneWithAnUnknownWordIsRefusedUnchanged) {
    // A store of schema 4 (no triggers), with what a store of that time holds.
    const std::string db = temp_path("v4.db");
    std::int64_t id = 0;
    {
        Store s(db);
        id = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    }
    const std::string to_v4 =
        "DROP TRIGGER studies_status_insert; DROP TRIGGER studies_status_update; DROP TRIGGER points_status_insert;"
        "DROP TRIGGER points_status_update; DROP TRIGGER runs_states_insert; DROP TRIGGER runs_states_update;"
        "PRAGMA user_version = 4;";
    sql(db, to_v4);
    {
        Store s(db);  // migrated
        EXPECT_EQ(s.study(id)->status, WorkStatus::Queued);
    }
    EXPECT_NE(sql_error(db, "UPDATE points SET status='finished'").find("points.status"), std::string::npos);
    // The same old store with a point in a state no wetsweep wrote: refused, named, unchanged.
    sql(db, to_v4);
    sql(db, "UPDATE points SET status='finished' WHERE idx=1");
    try {
        Store s(db);
        FAIL() << "a store with an unknown state was opened";
    } catch (const StoreError& e) {
        EXPECT_NE(std::string(e.what()).find("points.status of row"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("'finished'"), std::string::npos) << e.what();
    }
    sqlite3* c = nullptr;
    sqlite3_open(db.c_str(), &c);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(c, "PRAGMA user_version", -1, &st, nullptr);
    ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
    EXPECT_EQ(sqlite3_column_int(st, 0), 4) << "the refused store is left as it was";
    sqlite3_finalize(st);
    sqlite3_close(c);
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
    EXPECT_EQ(s.runs_with_status(RunStatus::Queued).size(), 3u);
    EXPECT_EQ(s.points_of_run(ra[1]).size(), 2u);
    RunResult res;
    res.outcome = Outcome::Flowing;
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

// A store opened through a relative path makes its run directories absolute (a job changes
// into its directory, and the daemon may be started from elsewhere later), and a store whose
// rows hold relative directories (written before) has them re-pointed into it when opened.
TEST(Store, RunDirectoriesAreAbsoluteEvenThroughARelativePath) {
    const std::string dir = temp_path("reldir");
    ASSERT_EQ(::mkdir(dir.c_str(), 0755), 0);
    // Back to the test's directory on every way out (a failed ASSERT returns from here).
    struct BackTo {
        std::filesystem::path where = std::filesystem::current_path();
        ~BackTo() { std::filesystem::current_path(where); }
    } back_to;
    ASSERT_EQ(::chdir(dir.c_str()), 0);
    std::int64_t run = 0;
    {
        Store s("rel.db");
        EXPECT_EQ(s.runs_dir(), dir + "/rel.db.runs");
        const std::int64_t a = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
        run = s.add_runs(s.points(a)[0].id, 1, {request(1.5, 11)}, "test").at(0);
        EXPECT_EQ(s.run(run, false)->dir, dir + "/rel.db.runs/r" + std::to_string(run));
    }
    // As an older wetsweep stored it.
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open("rel.db", &db), SQLITE_OK);
    const std::string sql = "UPDATE runs SET dir = 'rel.db.runs/r" + std::to_string(run) + "'";
    ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
    std::filesystem::current_path(back_to.where);  // opened again from elsewhere, through an absolute path
    {
        Store s(dir + "/rel.db");
        EXPECT_EQ(s.run(run, false)->dir, dir + "/rel.db.runs/r" + std::to_string(run));
    }
    std::filesystem::remove_all(dir);
}

TEST(Store, CancelIsIdempotentAndLeavesOtherStudies) {
    const std::string db = temp_path("c.db");
    Store s(db);
    const std::int64_t a = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const std::int64_t b = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    EXPECT_TRUE(s.cancel_study(a, "test"));
    EXPECT_TRUE(s.cancel_study(a, "again"));
    EXPECT_FALSE(s.cancel_study(999, "none"));
    EXPECT_EQ(s.study(a)->status, WorkStatus::Canceled);
    EXPECT_EQ(s.study(a)->message, "test") << "the second cancel changes nothing";
    for (const auto& p : s.points(a)) EXPECT_EQ(p.status, WorkStatus::Canceled);
    EXPECT_EQ(s.study(b)->status, WorkStatus::Queued);
    EXPECT_EQ(s.active_points().size(), 2u);
    std::remove(db.c_str());
}

// retry_failed: the failed runs of the study's points are queued again with their failure count
// reset (attempts and CPU kept), its failed points run again, a finished study is running
// again; a second retry finds nothing; another study's point sharing a run keeps its status;
// a canceled study is left alone.
TEST(Store, RetryQueuesFailedRunsAgainAndReopensFailedPoints) {
    const std::string db = temp_path("retry.db");
    Store s(db);
    const std::int64_t a = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const std::int64_t b = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const auto pa = s.points(a), pb = s.points(b);
    // Point a0 has a done run and a failed one; a1 a failed run that b0 shares.
    const auto ra = s.add_runs(pa[0].id, 1, {request(1.0, 1), request(1.1, 2)}, "test");
    const auto shared = s.add_runs(pa[1].id, 1, {request(1.2, 3)}, "test");
    EXPECT_EQ(s.add_runs(pb[0].id, 1, {request(1.2, 3)}, "test"), shared) << "the identical run is shared";
    RunResult done;
    done.outcome = Outcome::Flowing;
    done.stop_reason = "decided";
    ASSERT_TRUE(s.mark_run_started(ra[0], "j", "h"));
    s.mark_run_done(ra[0], done);
    for (const std::int64_t r : {ra[1], shared[0]}) {
        for (int k = 0; k < 3; ++k) {
            ASSERT_TRUE(s.mark_run_started(r, "j", "h"));
            if (k < 2) s.mark_run_requeued(r, 1.5, "timeout; retrying", true);
        }
        s.mark_run_failed(r, 1.5, "timeout");
    }
    PointUpdate u;
    u.F_ex = u.lo = u.hi = u.w = u.w_rel = std::numeric_limits<double>::quiet_NaN();
    u.status = WorkStatus::Failed;
    u.stop_reason = "run_failed";
    u.message = "run failed: timeout";
    for (const auto& p : {pa[0], pa[1], pb[0]}) s.update_point(p.id, u);
    EXPECT_EQ(s.refresh_study(a), WorkStatus::Failed);
    const std::int64_t last_event = s.events(0, 100000).back().id;

    const RetryCounts c = s.retry_failed(a);
    EXPECT_TRUE(c.found);
    EXPECT_EQ(c.was, WorkStatus::Failed);
    EXPECT_EQ(c.status, WorkStatus::Running);
    EXPECT_EQ(c.runs_requeued, 2);
    EXPECT_EQ(c.points_reopened, 2);
    EXPECT_EQ(s.study(a)->status, WorkStatus::Running);
    EXPECT_EQ(s.study(a)->finished_at, 0);
    for (const auto& p : s.points(a)) {
        EXPECT_EQ(p.status, WorkStatus::Running);
        EXPECT_EQ(p.stop_reason, "");
        EXPECT_EQ(p.message, "");
    }
    for (const std::int64_t r : {ra[1], shared[0]}) {
        const auto row = s.run(r);
        EXPECT_EQ(row->status, RunStatus::Queued);
        EXPECT_EQ(row->failures, 0) << "a retried run gets the full number of attempts again";
        EXPECT_EQ(row->attempts, 3) << "its history is kept";
        EXPECT_DOUBLE_EQ(row->cpu_s, 4.5) << "so is the CPU it has cost";
        EXPECT_EQ(row->stop_reason, "");
    }
    EXPECT_EQ(s.run(ra[0])->status, RunStatus::Done) << "a done run is left as it is";
    EXPECT_EQ(s.point(pb[0].id)->status, WorkStatus::Failed) << "the other study's point is that study's to retry";
    const auto events = s.events(last_event, 100);
    ASSERT_EQ(events.size(), 1u);
    EXPECT_EQ(events[0].kind, "retried");
    EXPECT_EQ(events[0].study_id, a);

    const RetryCounts again = s.retry_failed(a);
    EXPECT_EQ(again.runs_requeued + again.points_reopened, 0);
    EXPECT_EQ(again.status, WorkStatus::Running);
    EXPECT_EQ(s.events(last_event, 100).size(), 1u) << "nothing to retry logs nothing";

    EXPECT_FALSE(s.retry_failed(999).found);
    s.cancel_study(b, "test");
    const RetryCounts canceled = s.retry_failed(b);
    EXPECT_EQ(canceled.was, WorkStatus::Canceled);
    EXPECT_EQ(canceled.runs_requeued + canceled.points_reopened, 0);
    EXPECT_EQ(s.study(b)->status, WorkStatus::Canceled);
    EXPECT_EQ(s.point(pb[0].id)->status, WorkStatus::Failed);

    // A complete study whose finished run failed later (continued for another study): nothing
    // of it would ever start that run, so it is left alone and the study stays complete.
    const std::int64_t sc = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const auto pc = s.points(sc);
    const std::int64_t rc = s.add_runs(pc[0].id, 1, {request(1.3, 4)}, "test").at(0);
    ASSERT_TRUE(s.mark_run_started(rc, "j", "h"));
    s.mark_run_done(rc, done);
    u.status = WorkStatus::Complete;
    u.stop_reason = "tolerance";
    u.message = "";
    for (const auto& p : pc) s.update_point(p.id, u);
    ASSERT_EQ(s.refresh_study(sc), WorkStatus::Complete);
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(raw, ("UPDATE runs SET status = 'failed' WHERE id = " + std::to_string(rc)).c_str(), nullptr,
                           nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(raw);
    const RetryCounts none = s.retry_failed(sc);
    EXPECT_EQ(none.runs_requeued + none.points_reopened, 0);
    EXPECT_EQ(none.status, WorkStatus::Complete);
    EXPECT_EQ(s.study(sc)->status, WorkStatus::Complete);
    EXPECT_EQ(s.run(rc)->status, RunStatus::Failed);
    std::remove(db.c_str());
}

// The race between a retry and the daemon: the daemon has read a failed run and is about to
// fail its point when a retry queues the run again. The point must not be failed then (it
// would stay failed with its run queued); it is once the run fails again.
TEST(Store, APointIsNotFailedForARunARetryQueuedAgain) {
    const std::string db = temp_path("fail-point.db");
    Store s(db);
    const std::int64_t a = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const auto pa = s.points(a);
    const std::int64_t r = s.add_runs(pa[0].id, 1, {request(1.1, 2)}, "test").at(0);
    auto fail_run = [&] {
        for (int k = 0; k < 3; ++k) {
            ASSERT_TRUE(s.mark_run_started(r, "j", "h"));
            if (k < 2) s.mark_run_requeued(r, 1.5, "timeout; retrying", true);
        }
        s.mark_run_failed(r, 1.5, "timeout");
    };
    fail_run();
    PointUpdate u;
    u.F_ex = u.lo = u.hi = u.w = u.w_rel = std::numeric_limits<double>::quiet_NaN();
    u.status = WorkStatus::Failed;
    u.stop_reason = "run_failed";
    u.message = "run failed: timeout";
    // The daemon read the run failed; the retry commits before the daemon writes.
    EXPECT_EQ(s.retry_failed(a).runs_requeued, 1);
    EXPECT_FALSE(s.fail_point(pa[0].id, r, u));
    EXPECT_EQ(s.point(pa[0].id)->status, WorkStatus::Running) << "the point goes on with its queued run";
    EXPECT_EQ(s.run(r)->status, RunStatus::Queued);
    fail_run();
    EXPECT_TRUE(s.fail_point(pa[0].id, r, u));
    EXPECT_EQ(s.point(pa[0].id)->status, WorkStatus::Failed);
    EXPECT_EQ(s.point(pa[0].id)->message, "run failed: timeout");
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
    done.outcome = Outcome::Arrested;
    s.mark_run_done(ra[0], done);
    s.mark_run_done(ra[1], done);
    const auto next = s.runnable_runs(1);
    ASSERT_EQ(next.size(), 1u);
    EXPECT_EQ(s.point(s.points_of_run(next[0].id)[0])->study_id, b);
    std::remove(db.c_str());
}

TEST(Store, FairShareCountsOnlyTheRunsGivenSinceTheYoungestStudyCame) {
    // A study that had ten runs before another was submitted beside it (an imported study, a
    // long one) does not wait for the newcomer to catch up on them: from the newcomer's
    // submission on, priority 5 against 1 gives it 5 of the first 6 picks. Counting its whole
    // history (11/5 against 1/1 at the first pick) gave it 4, the newcomer first twice.
    const std::string db = temp_path("since.db");
    Store s(db);
    StudySpec old_spec = spec_of(kTwoPoints);
    old_spec.priority = 5;
    const std::int64_t a = s.insert_study(old_spec, kTwoPoints);
    std::uint64_t seed = 1;
    std::vector<RunRequest> before;
    for (int i = 0; i < 10; ++i) before.push_back(request(1.0 + 0.01 * i, seed++));
    RunResult done;
    done.outcome = Outcome::Arrested;
    for (std::int64_t r : s.add_runs(s.points(a)[0].id, 1, before, "test")) {
        ASSERT_TRUE(s.mark_run_started(r, "j", "h"));
        s.mark_run_done(r, done);
    }
    const std::int64_t b = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    std::vector<RunRequest> more_a, more_b;
    for (int i = 0; i < 6; ++i) more_a.push_back(request(1.5 + 0.01 * i, seed++));
    for (int i = 0; i < 6; ++i) more_b.push_back(request(2.5 + 0.01 * i, seed++));
    s.add_runs(s.points(a)[1].id, 1, more_a, "test");
    s.add_runs(s.points(b)[0].id, 1, more_b, "test");
    const auto order = s.runnable_runs(6);
    ASSERT_EQ(order.size(), 6u);
    int of_a = 0;
    for (const auto& r : order) of_a += s.point(s.points_of_run(r.id)[0])->study_id == a;
    EXPECT_EQ(of_a, 5);
    std::remove(db.c_str());
}

TEST(Store, RaisedPriorityIsSeenAtTheNextPick) {
    // Two studies of priority 1 with a queued run each and none given: a tie, which the older
    // study wins. Raised to 2 through another connection (the API's), the younger one's share
    // (0 + 1) / 2 is below the older one's (0 + 1) / 1, so the daemon's connection picks it.
    const std::string db = temp_path("p.db");
    Store daemon(db);
    const std::int64_t a = daemon.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const std::int64_t b = daemon.insert_study(spec_of(kTwoPoints), kTwoPoints);
    daemon.add_runs(daemon.points(a)[0].id, 1, {request(1.1, 1)}, "test");
    const std::int64_t rb = daemon.add_runs(daemon.points(b)[0].id, 1, {request(2.1, 2)}, "test")[0];
    ASSERT_EQ(daemon.runnable_runs(1).size(), 1u);
    EXPECT_NE(daemon.runnable_runs(1)[0].id, rb) << "equal shares: the older study first";
    const auto events_before = daemon.events(0, 1000).size();
    {
        Store api(db);
        const PriorityChange c = api.set_study_priority(b, 2);
        EXPECT_TRUE(c.found && !c.refused);
        EXPECT_EQ(c.was, 1);
        EXPECT_EQ(c.status, WorkStatus::Running) << "its runs were added";
        EXPECT_EQ(api.set_study_priority(b, 2).was, 2) << "unchanged: no second event";
        EXPECT_FALSE(api.set_study_priority(999, 5).found);
    }
    EXPECT_EQ(daemon.study(b)->priority, 2);
    EXPECT_EQ(daemon.study(a)->priority, 1);
    const auto next = daemon.runnable_runs(1);
    ASSERT_EQ(next.size(), 1u);
    EXPECT_EQ(next[0].id, rb);
    const auto ev = daemon.events(0, 1000);
    ASSERT_EQ(ev.size(), events_before + 1);
    EXPECT_EQ(ev.back().kind, "priority");
    EXPECT_EQ(ev.back().message, "priority 1 -> 2");
    EXPECT_EQ(ev.back().study_id, b);
    // A finished study has nothing left to schedule: the store itself refuses the change.
    daemon.cancel_study(a, "test");
    const PriorityChange refused = daemon.set_study_priority(a, 9);
    EXPECT_TRUE(refused.found && refused.refused);
    EXPECT_EQ(refused.status, WorkStatus::Canceled);
    EXPECT_EQ(daemon.study(a)->priority, 1);
    EXPECT_EQ(daemon.events(0, 1000).back().kind, "canceled") << "a refused change logs nothing";
    std::remove(db.c_str());
}

TEST(MeasuredCf, MeanOfTheFlowingRunsNearestFex) {
    auto run = [](double F, const char* outcome, double C_f) {
        RunRow r;
        r.F = F;
        r.status = RunStatus::Done;
        r.outcome = parse_outcome(outcome);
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

// A version-1 store (made before the Idempotency-Key table) is migrated on opening: its
// studies are kept, the table is there, the version is 2; a reader refuses it until then.
TEST(Store, Version1StoreIsMigrated) {
    const std::string db = temp_path("v1.db");
    std::int64_t id = 0;
    {
        Store s(db);
        id = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    }
    {
        sqlite3* d = nullptr;
        sqlite3_open(db.c_str(), &d);
        // A version-1 file: no idempotency keys (2), no second opinion (3), no continuations (4),
        // no state checks (5).
        ASSERT_EQ(sqlite3_exec(d, kDropStateTriggers, nullptr, nullptr, nullptr), SQLITE_OK);
        ASSERT_EQ(sqlite3_exec(d,
                               "DROP TABLE idempotency_keys; ALTER TABLE runs DROP COLUMN outcome_rho;"
                               "ALTER TABLE runs DROP COLUMN verdict_rho; ALTER TABLE runs DROP COLUMN t_decided_rho;"
                               "ALTER TABLE points DROP COLUMN F_ex_rho; ALTER TABLE points DROP COLUMN lo_rho;"
                               "ALTER TABLE points DROP COLUMN hi_rho; ALTER TABLE points DROP COLUMN disagreeing;"
                               "ALTER TABLE runs DROP COLUMN horizon; ALTER TABLE runs DROP COLUMN continued_from;"
                               "ALTER TABLE point_runs DROP COLUMN horizon;"
                               "PRAGMA user_version = 1;",
                               nullptr, nullptr, nullptr),
                  SQLITE_OK);
        sqlite3_close(d);
    }
    EXPECT_THROW(Store(db, true), StoreError);
    {
        Store s(db);
        ASSERT_TRUE(s.study(id));
        EXPECT_EQ(s.study(id)->name, "two");
        EXPECT_EQ(s.points(id).size(), 2u);
        const std::int64_t id2 = s.insert_study(spec_of(kTwoPoints), kTwoPoints, "key-1");
        EXPECT_EQ(s.study_of_key("key-1"), id2);
    }
    sqlite3* d = nullptr;
    sqlite3_open(db.c_str(), &d);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(d, "PRAGMA user_version", -1, &st, nullptr);
    ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
    EXPECT_EQ(sqlite3_column_int(st, 0), Store::kSchemaVersion);
    sqlite3_finalize(st);
    sqlite3_close(d);
    std::remove(db.c_str());
}

// A key names one study; a key stored twice is refused and the second study is not stored.
TEST(Store, IdempotencyKeysAndStudiesByName) {
    const std::string db = temp_path("keys.db");
    Store s(db);
    EXPECT_FALSE(s.study_of_key("k"));
    EXPECT_FALSE(s.study_named("two"));
    const std::int64_t a = s.insert_study(spec_of(kTwoPoints), kTwoPoints, "k");
    const std::int64_t b = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    EXPECT_EQ(s.study_of_key("k"), a);
    EXPECT_THROW(s.insert_study(spec_of(kTwoPoints), kTwoPoints, "k"), StoreError);
    EXPECT_EQ(s.studies().size(), 2u);
    ASSERT_TRUE(s.study_named("two"));
    EXPECT_EQ(s.study_named("two")->id, std::min(a, b));  // the oldest of that name
    EXPECT_EQ(s.study_named("two")->progress.points_total, 2);
    EXPECT_FALSE(s.study_named("tw"));
    std::remove(db.c_str());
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

TEST(Store, SecondOpinionRoundTripsOnRunsAndPoints) {
    const std::string db = temp_path("f.db");
    Store s(db);
    const std::int64_t id = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
    const std::int64_t pid = s.points(id)[0].id;
    const auto ids = s.add_runs(pid, 1, {request(1.0, 1), request(2.0, 2)}, "test");
    RunResult r;
    r.outcome = Outcome::Undecided;
    r.stop_reason = "t_max";
    r.verdict = "creeping";
    r.outcome_rho = Outcome::Arrested;
    r.verdict_rho = "cold";
    r.t_decided_rho = 31.5;
    r.t_end = 100;
    s.mark_run_done(ids[0], r);
    RunResult old;  // a result without a second opinion
    old.outcome = Outcome::Flowing;
    old.stop_reason = "decided";
    s.mark_run_done(ids[1], old);
    const auto a = s.run(ids[0]), b = s.run(ids[1]);
    EXPECT_EQ(a->outcome_rho, Outcome::Arrested);
    EXPECT_EQ(a->verdict_rho, "cold");
    EXPECT_EQ(a->t_decided_rho, 31.5);
    EXPECT_FALSE(b->outcome_rho.has_value());
    PointUpdate u;
    u.status = WorkStatus::Running;
    u.F_ex = 1.5;
    u.lo = 1.4;
    u.hi = 1.6;
    u.w = u.w_rel = std::nan("");
    u.F_ex_rho = 1.2;
    u.lo_rho = 1.1;
    u.hi_rho = std::numeric_limits<double>::infinity();  // open: stored as NULL, read back +inf
    u.disagreeing = 1;
    s.update_point(pid, u);
    const auto p = s.point(pid);
    EXPECT_EQ(p->F_ex_rho, 1.2);
    EXPECT_EQ(p->lo_rho, 1.1);
    EXPECT_TRUE(std::isinf(p->hi_rho));
    EXPECT_EQ(p->disagreeing, 1);
    EXPECT_TRUE(std::isnan(s.points(id)[1].F_ex_rho));
    std::remove(db.c_str());
}

TEST(Store, SchemaTwoIsMigratedWithTheRhoVerdictsAsTheSecondOpinion) {
    // A version-2 store: today's file with the version-3 columns dropped and the stamp set back.
    // Its done runs were judged by the rho rule alone; the migration keeps their verdict and
    // files it as that rule's.
    const std::string db = temp_path("g.db");
    std::int64_t run_id = 0, pid = 0;
    {
        Store s(db);
        const std::int64_t id = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
        pid = s.points(id)[0].id;
        run_id = s.add_runs(pid, 1, {request(1.0, 1)}, "test")[0];
        RunResult r;
        r.outcome = Outcome::Arrested;
        r.stop_reason = "decided";
        r.verdict = "arrested: ruptures per collision 0.001";
        r.t_decided = 30;
        s.mark_run_done(run_id, r);
    }
    {
        sqlite3* d = nullptr;
        ASSERT_EQ(sqlite3_open(db.c_str(), &d), SQLITE_OK);
        ASSERT_EQ(sqlite3_exec(d, kDropStateTriggers, nullptr, nullptr, nullptr), SQLITE_OK);
        for (const char* sql :
             {"ALTER TABLE runs DROP COLUMN outcome_rho", "ALTER TABLE runs DROP COLUMN verdict_rho",
              "ALTER TABLE runs DROP COLUMN t_decided_rho", "ALTER TABLE points DROP COLUMN F_ex_rho",
              "ALTER TABLE points DROP COLUMN lo_rho", "ALTER TABLE points DROP COLUMN hi_rho",
              "ALTER TABLE points DROP COLUMN disagreeing", "ALTER TABLE runs DROP COLUMN horizon",
              "ALTER TABLE runs DROP COLUMN continued_from", "ALTER TABLE point_runs DROP COLUMN horizon",
              "PRAGMA user_version = 2"})
            ASSERT_EQ(sqlite3_exec(d, sql, nullptr, nullptr, nullptr), SQLITE_OK) << sql << ": " << sqlite3_errmsg(d);
        sqlite3_close(d);
    }
    EXPECT_THROW(Store(db, true), StoreError) << "a reader must not migrate";
    {
        Store s(db);
        const auto r = s.run(run_id);
        ASSERT_TRUE(r);
        EXPECT_EQ(r->outcome, Outcome::Arrested);
        EXPECT_EQ(r->outcome_rho, Outcome::Arrested);
        EXPECT_EQ(r->verdict_rho, "arrested: ruptures per collision 0.001");
        EXPECT_EQ(r->t_decided_rho, 30);
        EXPECT_EQ(s.point(pid)->disagreeing, 0);
        EXPECT_TRUE(std::isnan(s.point(pid)->F_ex_rho));
    }
    Store reader(db, true);  // migrated: readers accept it now
    EXPECT_EQ(reader.run(run_id)->outcome_rho, Outcome::Arrested);
    std::remove(db.c_str());
}


TEST(Store, SchemaThreeIsMigratedAndUndecidedRunsAreContinuedInPlace) {
    // A version-3 store: today's file without the continuation columns. Its runs ran to their
    // scene's t_max (horizon unknown: 0) and were never continued.
    const std::string db = temp_path("h.db");
    std::int64_t undecided = 0, arrested = 0, pid = 0;
    {
        Store s(db);
        const std::int64_t id = s.insert_study(spec_of(kTwoPoints), kTwoPoints);
        pid = s.points(id)[0].id;
        const auto ids = s.add_runs(pid, 1, {request(1.0, 1), request(1.1, 2)}, "test");
        undecided = ids[0];
        arrested = ids[1];
        RunResult r;
        r.outcome = Outcome::Undecided;
        r.stop_reason = "t_max";
        r.t_end = 100;
        s.mark_run_done(undecided, r);
        r.outcome = Outcome::Arrested;
        r.stop_reason = "decided";
        r.t_decided = r.t_end = 40;
        s.mark_run_done(arrested, r);
    }
    {
        sqlite3* d = nullptr;
        ASSERT_EQ(sqlite3_open(db.c_str(), &d), SQLITE_OK);
        ASSERT_EQ(sqlite3_exec(d, kDropStateTriggers, nullptr, nullptr, nullptr), SQLITE_OK);
        for (const char* sql : {"ALTER TABLE runs DROP COLUMN horizon", "ALTER TABLE runs DROP COLUMN continued_from",
                                "ALTER TABLE point_runs DROP COLUMN horizon", "PRAGMA user_version = 3"})
            ASSERT_EQ(sqlite3_exec(d, sql, nullptr, nullptr, nullptr), SQLITE_OK) << sql << ": " << sqlite3_errmsg(d);
        sqlite3_close(d);
    }
    Store s(db);
    EXPECT_EQ(s.run(undecided)->horizon, 0) << "unknown: the scene's t_max";
    EXPECT_EQ(s.run(undecided)->continued_from, "");
    EXPECT_EQ(s.point_runs(pid).at(0).watched_to, 0) << "links of old stores: the scene's t_max";
    // Continued: back to the queue with its new horizon, what it was at the old one (its t_end,
    // as none was stored) recorded; the link watches it to 200; the decided run is left alone.
    EXPECT_EQ(s.watch_runs(pid, {{undecided, 200}, {arrested, 200}}), 1);
    auto u = s.run(undecided);
    EXPECT_EQ(u->status, RunStatus::Queued);
    EXPECT_EQ(u->horizon, 200);
    EXPECT_EQ(u->continued_from, R"([{"T":100,"events":0,"cpu_s":0}])");
    EXPECT_EQ(s.run(arrested)->status, RunStatus::Done);
    EXPECT_EQ(s.run(arrested)->continued_from, "");
    for (const RunRow& r : s.point_runs(pid)) EXPECT_EQ(r.watched_to, 200) << "run " << r.id;
    // Done again at 200, still undecided, continued to 400: the list grows; the id stays.
    ASSERT_TRUE(s.mark_run_started(undecided, "", ""));
    RunResult r;
    r.outcome = Outcome::Undecided;
    r.stop_reason = "t_max";
    r.t_end = 200;
    r.horizon = 200;
    r.events = 7;
    r.cpu_s = 0.5;
    s.mark_run_done(undecided, r);
    EXPECT_EQ(s.watch_runs(pid, {{undecided, 400}}), 1);
    u = s.run(undecided);
    EXPECT_EQ(u->horizon, 400);
    EXPECT_EQ(u->continued_from, R"([{"T":100,"events":0,"cpu_s":0},{"T":200,"events":7,"cpu_s":0.5}])");
    EXPECT_EQ(s.watch_runs(pid, {{undecided, 800}}), 0) << "a queued run is not continued";
    // Another point watching a run already run to 400 only moves its link.
    RunResult done400 = r;
    done400.horizon = 400;
    ASSERT_TRUE(s.mark_run_started(undecided, "", ""));
    s.mark_run_done(undecided, done400);
    const std::int64_t other = s.points(s.insert_study(spec_of(kTwoPoints), kTwoPoints)).at(0).id;
    s.add_runs(other, 1, {request(1.0, 1)}, "test");
    EXPECT_EQ(s.watch_runs(other, {{undecided, 400}}), 0);
    EXPECT_EQ(s.run(undecided)->status, RunStatus::Done);
    EXPECT_EQ(s.point_runs(other).at(0).watched_to, 400);
    std::remove(db.c_str());
}

}  // namespace
}  // namespace wetsweep
