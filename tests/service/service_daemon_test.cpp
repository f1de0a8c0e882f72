// The daemon's scheduler (orchestrator/daemon/daemon.hpp) with a fake executor: rounds whose
// proposals depend only on the outcomes so far (not on the number of workers, the order in
// which jobs end, or restarts), retries of runs that end badly up to the limit, recovery of
// the runs a killed daemon left running, and fair share between studies.
//
// The fake executor does what a real child does, minus the engine run: it reads the job's
// scene.json, decides the outcome from a synthetic step P(flow | F) around a known F_ex, and
// writes result.json through the same writer as `wetsweep run` (app/result_json.hpp, on an
// engine that has not run, with the verdict and perf added as run_command adds them), so
// the daemon reads it back through its own code path.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "orchestrator/run/result_json.hpp"
#include "engine/init.hpp"
#include "orchestrator/daemon/daemon.hpp"
#include "orchestrator/measure/estimator.hpp"
#include "orchestrator/executors/executor.hpp"
#include "orchestrator/measure/outcome.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/spec/scene_json.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ---- the synthetic physics ----
// F_ex of a point: proportional to h (any known function would do), and a step of relative
// width 4%: P(flow | F) = 1 / (1 + exp(-(F - F_ex) / (0.04 F_ex))).
double true_F_ex(double h) { return 0.45 * h; }
double p_flow(double F, double h) {
    const double Fx = true_F_ex(h);
    return 1.0 / (1.0 + std::exp(-(F - Fx) / (0.04 * Fx)));
}
// The outcome of the run (F, seed): a uniform number from its seed and amplitude alone, so the
// same run always ends the same way.
Outcome synthetic_outcome(double F, std::uint64_t seed, double h) {
    std::uint64_t fb;
    std::memcpy(&fb, &F, sizeof fb);
    const double u = static_cast<double>(splitmix64(seed ^ splitmix64(fb)) >> 11) * 0x1.0p-53;
    return u < p_flow(F, h) ? Outcome::Flowing : Outcome::Arrested;
}
// Its cost in events: slower near the step, as real runs are (the cost-aware proposals read it).
double synthetic_events(double F, double h) {
    return std::floor(1e5 * (1.0 + 1.0 / (std::fabs(std::log(F / true_F_ex(h))) + 0.05)));
}

std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// With horizons: when the fate of the run (F, seed) becomes plain. Runs near F_ex take longest
// (as real ones do): 30 (1 + 0.1 / |ln(F / F_ex)|) times a factor in [0.5, 1.5) from the seed,
// so at t_max = 100 most runs within about 3% of F_ex end undecided, and some of them are
// decided by 200 or 400.
double synthetic_decision_time(double F, std::uint64_t seed, double h) {
    const double u = static_cast<double>(splitmix64(seed ^ 0x9e3779b97f4a7c15ull) >> 11) * 0x1.0p-53;
    return 30.0 * (1.0 + 0.1 / std::max(1e-9, std::fabs(std::log(F / true_F_ex(h))))) * (0.5 + u);
}

// What a child of `wetsweep run --judge` leaves in dir when it ends well. With horizons, the run
// is watched to its horizon (the job's t_max, else the scene's) and is undecided when its
// decision time lies beyond it; its events grow with the time run.
void write_child_result(const std::string& dir, double t_max = 0, bool horizons = false) {
    const SceneParse sp = parse_scene_text(slurp(dir + "/scene.json"));
    if (!sp.errors.empty()) throw std::runtime_error("fake child: bad scene.json in " + dir);
    Scene s = sp.scene;
    if (t_max > 0) s.t_max = t_max;
    const InitialState st = initial_state(s);
    const Engine e(config_for(s), st.pos, st.vel);
    Outcome o = synthetic_outcome(s.F, s.seed, s.h);
    double events = synthetic_events(s.F, s.h);
    double t_end = o == Outcome::Flowing ? 20.0 : 35.0;
    std::string stop = "decided";
    if (horizons) {
        const double t_d = synthetic_decision_time(s.F, s.seed, s.h);
        t_end = std::min(t_d, s.t_max);
        if (t_d > s.t_max) {
            o = Outcome::Undecided;
            stop = "t_max";
        }
        events = std::floor(1e4 * t_end);
    }
    json r = result_json(e, s, stop);
    r["t_end"] = t_end;
    r["counters"]["physical_events"] = events;
    r["verdict"] = {{"outcome", to_string(o)}, {"t_decided", t_end}, {"reason", "synthetic step"}};
    if (horizons) r["run"] = {{"judge", true}, {"early_stop", true}, {"t_max", s.t_max}};
    r["perf"] = {{"wall_s", events / 1e6}, {"events", events}, {"events_per_s", 1e6}, {"cpu_s", events / 1e6}};
    std::ofstream(dir + "/result.json.tmp") << r.dump(1) << "\n";
    fs::rename(dir + "/result.json.tmp", dir + "/result.json");
}

// How one attempt of a job ends. NoResult: exit code 0 but no result.json (a child that lied).
enum class Attempt { Succeeds, Killed, TimedOut, EngineError, NoResult };

class FakeExecutor : public Executor {
public:
    struct Start {
        std::int64_t run_id;
        bool resume;
        double t_max = 0;
        bool early_stop = true;
    };
    // plan(run_id, attempt): how attempt number `attempt` (1, 2, ...) of a run ends.
    FakeExecutor(int capacity, std::uint64_t order_seed = 0) : capacity_(capacity), rng_(order_seed), shuffle_(order_seed != 0) {}
    std::function<Attempt(std::int64_t, int)> plan = [](std::int64_t, int) { return Attempt::Succeeds; };
    bool hold = false;                 // jobs never end (a daemon about to be killed)
    bool horizons = false;             // runs near F_ex end undecided at their horizon (synthetic_decision_time)
    std::set<std::int64_t> adoptable;  // jobs an earlier daemon left that this executor still follows
    std::vector<Start> starts;         // every start(), in order

    int capacity() const override { return capacity_; }
    void start(const Job& job) override {
        EXPECT_TRUE(fs::exists(job.dir + "/scene.json")) << "run " << job.run_id;
        EXPECT_FALSE(fs::exists(job.dir + "/result.json")) << "a stale result.json is left for run " << job.run_id;
        EXPECT_LT(static_cast<int>(running_.size()), capacity_) << "more jobs than workers";
        starts.push_back({job.run_id, job.resume, job.t_max, job.early_stop});
        running_.push_back(job);
    }
    // Ends one job per call (the first, or a random one when shuffled), or none when holding.
    std::vector<Finished> poll() override {
        std::vector<Finished> out;
        for (auto it = running_.begin(); it != running_.end();)
            if (canceled_.erase(it->run_id)) {
                out.push_back({it->run_id, JobEnd::Canceled, "canceled", 0, "fake"});
                it = running_.erase(it);
            } else {
                ++it;
            }
        if (hold || running_.empty()) return out;
        const std::size_t k = shuffle_ ? rng_() % running_.size() : 0;
        const Job job = running_[k];
        running_.erase(running_.begin() + static_cast<std::ptrdiff_t>(k));
        out.push_back(end(job, plan(job.run_id, ++attempts_[job.run_id])));
        return out;
    }
    void cancel(std::int64_t run_id) override { canceled_.insert(run_id); }
    std::vector<std::int64_t> adopt(const std::vector<Job>& in_flight) override {
        std::vector<std::int64_t> out;
        for (const Job& j : in_flight)
            if (adoptable.count(j.run_id)) {
                running_.push_back(j);
                out.push_back(j.run_id);
            }
        return out;
    }
    // A local executor's stop: every job is killed, leaving its last checkpoint, and reported
    // with the CPU it had used (stopped_cpu_s each); one that had ended (ended_before_stop)
    // is reported as poll() would.
    double stopped_cpu_s = 0;
    std::set<std::int64_t> ended_before_stop;
    std::vector<Finished> stop() override {
        std::vector<Finished> out;
        for (const Job& job : running_) {
            if (ended_before_stop.count(job.run_id)) {
                out.push_back(end(job, Attempt::Succeeds));
                continue;
            }
            std::ofstream(job.dir + "/checkpoint.bin") << "checkpoint of run " << job.run_id;
            out.push_back({job.run_id, JobEnd::Stopped, "killed as the daemon stopped", stopped_cpu_s, "fake"});
        }
        running_.clear();
        return out;
    }
    std::size_t in_flight() const { return running_.size(); }
    std::vector<std::int64_t> running_ids() const {
        std::vector<std::int64_t> v;
        for (const Job& j : running_) v.push_back(j.run_id);
        return v;
    }

private:
    Finished end(const Job& job, Attempt a) {
        // A killed or timed-out child leaves its last checkpoint behind; so does one that
        // failed (whose checkpoint the daemon must then not trust).
        // With horizons, a run that ends well keeps its last checkpoint too, as real ones do.
        if (a != Attempt::Succeeds || horizons)
            std::ofstream(job.dir + "/checkpoint.bin") << "checkpoint of run " << job.run_id;
        switch (a) {
            case Attempt::Succeeds:
                write_child_result(job.dir, job.t_max, horizons);
                return {job.run_id, JobEnd::Succeeded, "exit code 0", 0, "fake"};
            case Attempt::NoResult: return {job.run_id, JobEnd::Succeeded, "exit code 0", 0, "fake"};
            case Attempt::Killed: return {job.run_id, JobEnd::Killed, "signal 9", 0, "fake"};
            case Attempt::TimedOut: return {job.run_id, JobEnd::TimedOut, "TIMEOUT", 0, "fake"};
            case Attempt::EngineError: return {job.run_id, JobEnd::EngineError, "exit code 1", 0, "fake"};
        }
        return {};
    }
    int capacity_;
    std::mt19937_64 rng_;
    bool shuffle_;
    std::vector<Job> running_;
    std::set<std::int64_t> canceled_;
    std::map<std::int64_t, int> attempts_;
};

// ---- helpers ----
struct TempDb {
    std::string path;
    TempDb() {
        static int n = 0;
        path = (fs::temp_directory_path() / ("wetsweep-daemon-test-" + std::to_string(getpid()) + "-" + std::to_string(n++)))
                   .string();
        fs::create_directories(path);
        path += "/db.sqlite";
    }
    ~TempDb() { fs::remove_all(fs::path(path).parent_path()); }
};

// Two points (h = 2 and 3) at L = 6; tolerance 15%, at most 16 runs each, 2 runs per round.
std::string spec_text(const std::string& name, int seed, double tolerance = 0.15, int priority = 1) {
    return json{{"name", name},
                {"priority", priority},
                {"grid", {{"L", 6}, {"h", {2, 3}}}},
                {"protocol",
                 {{"t_max", 100}, {"tolerance", tolerance}, {"batch", 2}, {"seed", seed}, {"cpu_budget_s", 0}, {"max_runs", 16}}}}
        .dump();
}

std::int64_t submit(Store& store, const std::string& text) {
    const SpecParse sp = parse_spec_text(text);
    EXPECT_TRUE(sp.errors.empty()) << format_spec_errors(sp.errors);
    return store.insert_study(sp.spec, text);
}

// Ticks until no point is left to estimate and no job runs; returns the ticks taken.
int drive(Daemon& d, FakeExecutor& ex, Store& store, int max_ticks = 5000) {
    for (int t = 0; t < max_ticks; ++t) {
        d.tick();
        if (store.active_points().empty() && ex.in_flight() == 0) return t + 1;
    }
    ADD_FAILURE() << "the study did not finish in " << max_ticks << " ticks";
    return max_ticks;
}

// A fresh daemon on `workers` workers whose jobs end in the order drawn from `order`, driven
// until the study is done.
void run_in_order(Store& store, int workers, std::uint64_t order) {
    FakeExecutor ex(workers, order);
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
}

// The daemon killed (with its jobs) every `ticks` ticks and started again on 3 workers, until
// the study is done or `max_lives` daemons have run; returns how many were started.
int run_with_kills(Store& store, int max_lives, std::uint64_t seed0, int ticks) {
    int restarts = 0;
    for (int life = 0; life < max_lives && !store.active_points().empty(); ++life) {
        FakeExecutor ex(3, seed0 + static_cast<std::uint64_t>(life));
        Daemon d(store, ex);
        d.recover();
        for (int t = 0; t < ticks; ++t) d.tick();
        ++restarts;
    }
    return restarts;
}

// What a point's runs and estimate came to, comparable across daemons: (round, F, seed,
// outcome) of every run, in a canonical order, and the stored estimate.
struct PointRecord {
    std::vector<std::tuple<int, double, std::uint64_t, std::string>> runs;
    std::string status, stop_reason;
    double F_ex = 0, lo = 0, hi = 0;
    int n_runs = 0;
    bool operator==(const PointRecord& o) const {
        return runs == o.runs && status == o.status && stop_reason == o.stop_reason && F_ex == o.F_ex && lo == o.lo &&
               hi == o.hi && n_runs == o.n_runs;
    }
};

std::vector<PointRecord> record(Store& store, std::int64_t study) {
    std::vector<PointRecord> out;
    for (const PointRow& p : store.points(study)) {
        PointRecord r;
        for (const RunRow& run : store.point_runs(p.id)) r.runs.emplace_back(run.round, run.F, run.seed, outcome_text(run.outcome));
        std::sort(r.runs.begin(), r.runs.end());
        r.status = to_string(p.status);
        r.stop_reason = p.stop_reason;
        r.F_ex = p.F_ex;
        r.lo = p.lo;
        r.hi = p.hi;
        r.n_runs = p.runs;
        out.push_back(std::move(r));
    }
    return out;
}

std::string describe(const std::vector<PointRecord>& rec) {
    std::ostringstream o;
    for (const auto& p : rec) {
        o << p.status << " F_ex " << p.F_ex << " [" << p.lo << ", " << p.hi << "] runs:";
        for (const auto& [round, F, seed, outcome] : p.runs) o << " " << round << ":" << F << ":" << outcome;
        o << "\n";
    }
    return o.str();
}

// A clean run of a spec: one worker, jobs ending in the order they started.
std::vector<PointRecord> reference(const std::string& text) {
    TempDb db;
    Store store(db.path);
    const std::int64_t id = submit(store, text);
    FakeExecutor ex(1);
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    return record(store, id);
}

// ---- rounds ----

TEST(DaemonScheduler, RoundsAreProposedFromTheOutcomesSoFarOnly) {
    const std::string text = spec_text("rounds", 7);
    TempDb db;
    Store store(db.path);
    const std::int64_t id = submit(store, text);
    FakeExecutor ex(1);
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    const StudySpec spec = parse_spec_text(text).spec;
    const auto points = store.points(id);
    ASSERT_EQ(points.size(), 2u);
    for (std::size_t k = 0; k < points.size(); ++k) {
        const PointRow& p = points[k];
        SCOPED_TRACE("point h = " + std::to_string(p.h));
        const PointSpec ps = point_spec_from_json(p.point_json);
        EXPECT_EQ(p.status, WorkStatus::Complete) << p.message;
        // Replay: round r holds exactly what the estimator proposes from the runs of the
        // rounds before it (sorted by F, then seed), `batch` at once.
        std::map<int, std::vector<std::pair<double, std::uint64_t>>> by_round;
        std::map<int, std::vector<Trial>> trials_of_round;
        for (const RunRow& r : store.point_runs(p.id)) {
            EXPECT_EQ(r.status, RunStatus::Done);
            by_round[r.round].push_back({r.F, r.seed});
            // The outcome the daemon stored is the fake child's.
            EXPECT_EQ(r.outcome, synthetic_outcome(r.F, r.seed, p.h)) << "run " << r.id;
            EXPECT_EQ(r.verdict, "synthetic step");
            trials_of_round[r.round].push_back({r.F, r.seed, synthetic_outcome(r.F, r.seed, p.h), r.cpu_s, synthetic_events(r.F, p.h)});
        }
        ASSERT_GE(by_round.size(), 2u) << "a point needs more than one round";
        EXPECT_EQ(by_round.begin()->first, 1) << "rounds count from 1";
        std::vector<Trial> before;
        for (auto& [round, runs] : by_round) {
            std::sort(before.begin(), before.end(),
                      [](const Trial& a, const Trial& b) { return a.F != b.F ? a.F < b.F : a.seed < b.seed; });
            std::vector<std::pair<double, std::uint64_t>> want;
            for (const Proposal& q : propose(ps.settings, ps.scene.seed, before, {}, ps.batch)) want.push_back({q.F, q.seed});
            std::sort(want.begin(), want.end());
            std::sort(runs.begin(), runs.end());
            EXPECT_EQ(runs, want) << "round " << round;
            EXPECT_EQ(static_cast<int>(runs.size()), ps.batch) << "round " << round;
            for (const Trial& t : trials_of_round[round]) before.push_back(t);
        }
        // The estimate is the estimator's over all the runs, and it found the synthetic step.
        const Estimate est = estimate(ps.settings, before);
        EXPECT_EQ(p.F_ex, est.F_ex);
        EXPECT_EQ(p.runs, static_cast<int>(before.size()));
        const double truth = true_F_ex(p.h);
        EXPECT_LE(p.lo, truth);
        EXPECT_GE(p.hi, truth);
        EXPECT_NEAR(p.F_ex, truth, 0.15 * truth);
    }
    EXPECT_EQ(store.study(id)->status, WorkStatus::Complete);
}

// protocol.early_stop = false reaches the jobs (their command line says --no-early-stop), and
// such runs are never shared with a study that stops early (the run key holds the choice).
TEST(DaemonScheduler, AStudyWithoutEarlyStopHandsItToEveryJob) {
    json late = json::parse(spec_text("late", 7));
    late["protocol"]["early_stop"] = false;
    TempDb db;
    Store store(db.path);
    const std::int64_t early_id = submit(store, spec_text("early", 7));
    const std::int64_t late_id = submit(store, late.dump());
    FakeExecutor ex(2);
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    std::map<std::int64_t, std::int64_t> study_of_run;
    for (const std::int64_t id : {early_id, late_id})
        for (const PointRow& p : store.points(id))
            for (const RunRow& r : store.point_runs(p.id)) {
                EXPECT_TRUE(study_of_run.emplace(r.id, id).second) << "run " << r.id << " shared by both studies";
            }
    ASSERT_FALSE(ex.starts.empty());
    int late_jobs = 0;
    for (const auto& st : ex.starts) {
        ASSERT_EQ(study_of_run.count(st.run_id), 1u) << "run " << st.run_id;
        const bool is_late = study_of_run[st.run_id] == late_id;
        late_jobs += is_late;
        EXPECT_EQ(st.early_stop, !is_late) << "run " << st.run_id;
    }
    EXPECT_GT(late_jobs, 0);
    EXPECT_LT(late_jobs, static_cast<int>(ex.starts.size()));
}

TEST(DaemonScheduler, SameRunsWhateverTheWorkersTheOrderOfEndingsAndRestarts) {
    const std::string text = spec_text("order", 11);
    const std::vector<PointRecord> want = reference(text);
    ASSERT_EQ(want.size(), 2u);
    // Four workers, jobs ending in a random order.
    for (std::uint64_t order : {1u, 2u, 3u}) {
        TempDb db;
        Store store(db.path);
        const std::int64_t id = submit(store, text);
        run_in_order(store, 4, order);
        const auto got = record(store, id);
        EXPECT_TRUE(got == want) << "order seed " << order << ":\n" << describe(got) << "want:\n" << describe(want);
    }
    // Three workers, and the daemon killed (with its jobs) every few ticks.
    {
        TempDb db;
        Store store(db.path);
        const std::int64_t id = submit(store, text);
        const int restarts = run_with_kills(store, 500, 100, 4);
        const auto got = record(store, id);
        EXPECT_TRUE(got == want) << "after " << restarts << " restarts:\n" << describe(got) << "want:\n" << describe(want);
        EXPECT_GT(restarts, 3);
    }
}

// ---- retries ----

TEST(DaemonScheduler, RunsEndingBadlyAreRetriedUpToTheLimitThenFailTheirPoint) {
    const std::string text = spec_text("retries", 7);
    TempDb db;
    Store store(db.path);
    const std::int64_t id = submit(store, text);
    const auto points = store.points(id);
    FakeExecutor ex(1);
    // The runs of the first point: the first run started is killed twice (then resumed from its
    // checkpoint), the second fails in the engine once (then restarted from scratch), the
    // third exits 0 without a result once. Every run of the second point times out.
    std::map<std::int64_t, int> order;  // run id -> how many distinct runs of point 0 started before it
    auto of_point = [&](std::int64_t rid) {
        for (std::size_t k = 0; k < points.size(); ++k)
            for (const RunRow& r : store.point_runs(points[k].id))
                if (r.id == rid) return static_cast<int>(k);
        return -1;
    };
    ex.plan = [&](std::int64_t rid, int attempt) {
        if (of_point(rid) == 1) return Attempt::TimedOut;
        const int n = order.emplace(rid, static_cast<int>(order.size())).first->second;
        if (n == 0 && attempt <= 2) return Attempt::Killed;
        if (n == 1 && attempt == 1) return Attempt::EngineError;
        if (n == 2 && attempt == 1) return Attempt::NoResult;
        return Attempt::Succeeds;
    };
    DaemonOptions opt;
    opt.max_failures = 3;
    Daemon d(store, ex, opt);
    d.recover();
    drive(d, ex, store);

    auto starts_of = [&](std::int64_t rid) {
        std::vector<bool> resumes;
        for (const auto& s : ex.starts)
            if (s.run_id == rid) resumes.push_back(s.resume);
        return resumes;
    };
    std::map<int, std::int64_t> nth;
    for (const auto& [rid, n] : order) nth[n] = rid;
    ASSERT_GE(nth.size(), 3u);
    const auto killed = store.run(nth[0]), broken = store.run(nth[1]), silent = store.run(nth[2]);
    EXPECT_EQ(killed->status, RunStatus::Done);
    EXPECT_EQ(killed->attempts, 3);
    EXPECT_EQ(killed->failures, 2);
    EXPECT_EQ(starts_of(nth[0]), (std::vector<bool>{false, true, true})) << "a killed run goes on from its checkpoint";
    EXPECT_EQ(broken->status, RunStatus::Done);
    EXPECT_EQ(broken->failures, 1);
    EXPECT_EQ(starts_of(nth[1]), (std::vector<bool>{false, false})) << "after an engine error the checkpoint is not trusted";
    EXPECT_EQ(silent->status, RunStatus::Done);
    EXPECT_EQ(silent->failures, 1);
    EXPECT_EQ(starts_of(nth[2]), (std::vector<bool>{false, false})) << "exit 0 without a result counts as an engine error";

    // The second point: its runs failed after exactly max_failures attempts, and so did it.
    int failed_runs = 0;
    for (const RunRow& r : store.point_runs(points[1].id)) {
        if (r.status != RunStatus::Failed) continue;
        ++failed_runs;
        EXPECT_EQ(r.attempts, 3);
        EXPECT_EQ(starts_of(r.id).size(), 3u) << "run " << r.id << " started again after it failed";
        EXPECT_NE(r.stop_reason.find("TIMEOUT"), std::string::npos) << r.stop_reason;
    }
    EXPECT_GE(failed_runs, 1);
    const auto p1 = store.point(points[1].id);
    EXPECT_EQ(p1->status, WorkStatus::Failed);
    EXPECT_EQ(p1->stop_reason, "run_failed");
    EXPECT_NE(p1->message.find("failed"), std::string::npos) << p1->message;

    // The first point went on as if nothing had happened; the study finished with one failed point.
    const auto clean = reference(text);
    EXPECT_TRUE(record(store, id)[0] == clean[0]) << describe(record(store, id)) << "want:\n" << describe(clean);
    EXPECT_EQ(store.study(id)->status, WorkStatus::Complete);
    EXPECT_EQ(store.study(id)->progress.points_failed, 1);
}

// A study one of whose points failed (its runs timed out three times: a node lost, say) is
// retried once the cause is mended, through another connection as `wetsweep retry` or the API
// would: the daemon, still running, notices it and the point goes on from its stored runs to
// the same runs and F_ex as a daemon that never saw a failure.
TEST(DaemonScheduler, ARetriedStudyGoesOnAsIfItsFailuresHadNotHappened) {
    const std::string text = spec_text("retried", 7);
    TempDb db;
    Store store(db.path);
    const std::int64_t id = submit(store, text);
    const auto points = store.points(id);
    FakeExecutor ex(1);
    bool mended = false;
    auto of_second_point = [&](std::int64_t rid) {
        for (const RunRow& r : store.point_runs(points[1].id))
            if (r.id == rid) return true;
        return false;
    };
    ex.plan = [&](std::int64_t rid, int) {
        return !mended && of_second_point(rid) ? Attempt::TimedOut : Attempt::Succeeds;
    };
    DaemonOptions opt;
    opt.max_failures = 3;
    Daemon d(store, ex, opt);
    d.recover();
    drive(d, ex, store);
    ASSERT_EQ(store.point(points[1].id)->status, WorkStatus::Failed);
    ASSERT_EQ(store.study(id)->status, WorkStatus::Complete);
    std::int64_t failed_run = 0;
    for (const RunRow& r : store.point_runs(points[1].id))
        if (r.status == RunStatus::Failed) failed_run = r.id;
    ASSERT_NE(failed_run, 0);

    mended = true;
    {
        Store other(db.path);  // as the terminal client or the API would
        const RetryCounts c = other.retry_failed(id);
        EXPECT_EQ(c.was, WorkStatus::Complete);
        EXPECT_EQ(c.status, WorkStatus::Running);
        EXPECT_EQ(c.points_reopened, 1);
        EXPECT_GE(c.runs_requeued, 1);
    }
    drive(d, ex, store);
    const auto clean = reference(text);
    EXPECT_TRUE(record(store, id) == clean) << describe(record(store, id)) << "want:\n" << describe(clean);
    EXPECT_EQ(store.study(id)->status, WorkStatus::Complete);
    EXPECT_EQ(store.study(id)->progress.points_failed, 0);
    const auto row = store.run(failed_run);
    EXPECT_EQ(row->status, RunStatus::Done);
    EXPECT_EQ(row->attempts, 4) << "three that failed, one after the retry";
    EXPECT_EQ(row->failures, 0);
}

// ---- recovery ----

// A daemon with three jobs in flight is killed. Of them, run a finished while no daemon was
// up (its result.json is complete), run b had written a checkpoint, run c nothing.
struct KilledDaemon {
    std::int64_t study = 0, a = 0, b = 0, c = 0;
    std::string dir_a, dir_b;
};
KilledDaemon kill_with_three_in_flight(Store& store, const std::string& text) {
    KilledDaemon k;
    k.study = submit(store, text);
    FakeExecutor ex(3);
    ex.hold = true;
    Daemon d(store, ex);
    d.recover();
    d.tick();
    const auto ids = ex.running_ids();
    EXPECT_EQ(store.runs_with_status(RunStatus::Running).size(), 3u);
    if (ids.size() != 3) {
        ADD_FAILURE() << ids.size() << " jobs in flight, not 3";
        return k;
    }
    k.a = ids[0];
    k.b = ids[1];
    k.c = ids[2];
    k.dir_a = store.run(k.a)->dir;
    k.dir_b = store.run(k.b)->dir;
    write_child_result(k.dir_a);
    std::ofstream(k.dir_b + "/checkpoint.bin") << "checkpoint";
    return k;  // the daemon and its executor go away here
}

TEST(DaemonScheduler, RecoveryRecordsFinishedRunsAndRequeuesTheRest) {
    const std::string text = spec_text("recovery", 7);
    TempDb db;
    Store store(db.path);
    const KilledDaemon k = kill_with_three_in_flight(store, text);
    ASSERT_NE(k.c, 0);
    const std::string outcome_a = json::parse(slurp(k.dir_a + "/result.json"))["verdict"]["outcome"];

    FakeExecutor ex(2);  // a local executor: the children died with their daemon
    Daemon d(store, ex);
    d.recover();
    const auto a = store.run(k.a), b = store.run(k.b), c = store.run(k.c);
    EXPECT_EQ(a->status, RunStatus::Done);
    EXPECT_EQ(outcome_text(a->outcome), outcome_a);
    EXPECT_EQ(b->status, RunStatus::Queued);
    EXPECT_EQ(c->status, RunStatus::Queued);
    EXPECT_EQ(b->failures, 0) << "a restart is not the run's fault";
    EXPECT_EQ(c->failures, 0);
    d.tick();
    ASSERT_EQ(ex.starts.size(), 2u);
    std::map<std::int64_t, bool> resumed;
    for (const auto& s : ex.starts) resumed[s.run_id] = s.resume;
    EXPECT_EQ(resumed.count(k.a), 0u) << "a finished run is never run again";
    EXPECT_TRUE(resumed.count(k.b) && resumed[k.b]) << "b goes on from its checkpoint";
    EXPECT_TRUE(resumed.count(k.c) && !resumed[k.c]) << "c starts afresh";
    drive(d, ex, store);
    for (const auto& s : ex.starts) EXPECT_NE(s.run_id, k.a);
    const auto got = record(store, k.study), want = reference(text);
    EXPECT_TRUE(got == want) << describe(got) << "want:\n" << describe(want);
}

// A daemon stopped by a signal with jobs in flight: each is queued again at once with the CPU
// its attempt used (before, the next start requeued it with 0 CPU s, and a run's cpu_s left out
// every attempt a stop interrupted); one that had ended unpolled is recorded as done. The next
// daemon resumes the stopped ones from their checkpoints, and the study ends as uninterrupted.
TEST(DaemonScheduler, AStopBooksTheCpuOfTheInterruptedAttemptsAndTheNextStartResumesThem) {
    const std::string text = spec_text("stop", 7);
    TempDb db;
    Store store(db.path);
    const std::int64_t study = submit(store, text);
    std::int64_t a = 0, b = 0, c = 0;
    {
        FakeExecutor ex(3);
        ex.hold = true;
        Daemon d(store, ex);
        d.recover();
        d.tick();
        const auto ids = ex.running_ids();
        ASSERT_EQ(ids.size(), 3u);
        a = ids[0], b = ids[1], c = ids[2];
        ex.stopped_cpu_s = 12.5;
        ex.ended_before_stop = {c};
        EXPECT_EQ(d.stop(), 2);
    }
    for (std::int64_t id : {a, b}) {
        const auto r = store.run(id);
        EXPECT_EQ(r->status, RunStatus::Queued) << "run " << id;
        EXPECT_DOUBLE_EQ(r->cpu_s, 12.5) << "run " << id << ": the interrupted attempt's CPU";
        EXPECT_EQ(r->failures, 0) << "a stop is not the run's fault";
    }
    EXPECT_EQ(store.run(c)->status, RunStatus::Done) << "a run that ended before the stop is recorded";
    EXPECT_EQ(store.runs_with_status(RunStatus::Running).size(), 0u);

    FakeExecutor ex(2);
    Daemon d(store, ex);
    d.recover();
    d.tick();
    std::map<std::int64_t, bool> resumed;
    for (const auto& s : ex.starts) resumed[s.run_id] = s.resume;
    EXPECT_TRUE(resumed.count(a) && resumed[a]) << "a goes on from its checkpoint";
    EXPECT_TRUE(resumed.count(b) && resumed[b]) << "b goes on from its checkpoint";
    EXPECT_EQ(resumed.count(c), 0u) << "a finished run is never run again";
    drive(d, ex, store);
    for (std::int64_t id : {a, b}) EXPECT_GT(store.run(id)->cpu_s, 12.5) << "both attempts' CPU, run " << id;
    const auto got = record(store, study), want = reference(text);
    EXPECT_TRUE(got == want) << describe(got) << "want:\n" << describe(want);
}

TEST(DaemonScheduler, RecoveryAdoptsTheJobsTheExecutorStillRuns) {
    const std::string text = spec_text("adoption", 7);
    TempDb db;
    Store store(db.path);
    const KilledDaemon k = kill_with_three_in_flight(store, text);
    ASSERT_NE(k.c, 0);

    FakeExecutor ex(3);  // a cluster's executor: b is still in the queue
    ex.adoptable = {k.b};
    Daemon d(store, ex);
    d.recover();
    EXPECT_EQ(store.run(k.a)->status, RunStatus::Done);
    EXPECT_EQ(store.run(k.b)->status, RunStatus::Running) << "an adopted job stays running";
    EXPECT_EQ(store.run(k.c)->status, RunStatus::Queued);
    drive(d, ex, store);
    for (const auto& s : ex.starts) {
        EXPECT_NE(s.run_id, k.a);
        EXPECT_NE(s.run_id, k.b) << "an adopted job is not started a second time";
    }
    EXPECT_EQ(store.run(k.b)->status, RunStatus::Done);
    EXPECT_EQ(store.run(k.b)->attempts, 1);
    const auto got = record(store, k.study), want = reference(text);
    EXPECT_TRUE(got == want) << describe(got) << "want:\n" << describe(want);
}

// ---- fair share ----

TEST(DaemonScheduler, WorkersAreSharedBetweenStudiesByPriority) {
    for (int workers : {1, 2}) {
        SCOPED_TRACE(std::to_string(workers) + " workers");
        TempDb db;
        Store store(db.path);
        // A tight tolerance keeps both studies busy for all the starts compared below.
        const std::int64_t low = submit(store, spec_text("low", 1, 0.01, 1));
        const std::int64_t high = submit(store, spec_text("high", 2, 0.01, 3));
        FakeExecutor ex(workers);
        Daemon d(store, ex);
        d.recover();
        drive(d, ex, store);
        std::map<std::int64_t, std::int64_t> study_of;
        for (std::int64_t s : {low, high})
            for (const PointRow& p : store.points(s))
                for (const RunRow& r : store.point_runs(p.id)) study_of[r.id] = s;
        // The rule, computed here: the next run goes to the study with the fewest runs given so
        // far per unit of priority, counting the one it would get; ties to the older study.
        std::map<std::int64_t, int> given, priority{{low, 1}, {high, 3}};
        std::vector<std::int64_t> want, got;
        for (int n = 0; n < 20; ++n) {
            const double s_low = (given[low] + 1.0) / priority[low], s_high = (given[high] + 1.0) / priority[high];
            const std::int64_t pick = s_high < s_low ? high : low;
            ++given[pick];
            want.push_back(pick);
            got.push_back(study_of.at(ex.starts.at(n).run_id));
        }
        EXPECT_EQ(got, want);
        EXPECT_EQ(std::count(want.begin(), want.end(), high), 15) << "3 of every 4 runs";
        EXPECT_EQ(store.study(low)->status, WorkStatus::Complete) << "the low-priority study is not starved";
        EXPECT_EQ(store.study(high)->status, WorkStatus::Complete);
    }
}


// Within a study the run queued first starts first, whatever its point: a point that keeps
// proposing rounds does not hold the study's other points back (at L = 60 a study's second
// pilot once waited 2.7 hours that way, and the points waiting for both pilots with it).
TEST(DaemonScheduler, WithinAStudyTheRunQueuedFirstStartsFirstSoNoPointWaitsForAnother) {
    TempDb db;
    Store store(db.path);
    const std::int64_t study = submit(store, spec_text("two", 1, 0.01));  // two points, tight: many rounds
    FakeExecutor ex(1);
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    const auto points = store.points(study);
    ASSERT_EQ(points.size(), 2u);
    std::map<std::int64_t, std::size_t> point_of;
    for (std::size_t i = 0; i < points.size(); ++i)
        for (const RunRow& r : store.point_runs(points[i].id)) point_of[r.id] = i;
    // Run ids grow as runs are queued, so oldest-first on one worker starts them in id order.
    std::vector<std::int64_t> started;
    for (const auto& s : ex.starts) started.push_back(s.run_id);
    ASSERT_GT(started.size(), 8u);
    EXPECT_TRUE(std::is_sorted(started.begin(), started.end())) << "a run started before an older queued one";
    // The symptom: the second point's rounds run between the first point's, not after them.
    std::size_t first_of_second = started.size(), last_of_first = 0;
    for (std::size_t k = 0; k < started.size(); ++k) {
        if (point_of.at(started[k]) == 1) first_of_second = std::min(first_of_second, k);
        else last_of_first = k;
    }
    EXPECT_LT(first_of_second, 4u) << "the second point's first round waited";
    EXPECT_LT(first_of_second, last_of_first);
    EXPECT_EQ(store.study(study)->status, WorkStatus::Complete);
}

// ---- continuations of undecided runs ----

// One point (L = 6, h = 2) whose runs within ~1% of F_ex end undecided at t_max = 100
// (synthetic_decision_time); t_max_long 400: continued to 200, then 400.
// The verdicts' observable (continuations of undecided runs) unless another is named.
std::string horizon_spec_text(const std::string& name, double t_max_long = 400, double max_undecided_share = 0.1,
                              double tolerance = 0.03, int max_runs = 24, const std::string& observable = "verdict") {
    return json{{"name", name},
                {"grid", {{"L", 6}, {"h", 2}}},
                {"protocol",
                 {{"t_max", 100}, {"t_max_long", t_max_long}, {"tolerance", tolerance}, {"batch", 2}, {"seed", 5},
                  {"cpu_budget_s", 0}, {"max_runs", max_runs}, {"max_undecided_share", max_undecided_share},
                  {"observable", observable}}}}
        .dump();
}

// (F, seed, outcome, horizon, continued_from, t_decided) of every run of the study, sorted; the
// point's estimate.
struct HorizonRecord {
    std::vector<std::tuple<double, std::uint64_t, std::string, double, std::string, double>> runs;
    double F_ex = 0, lo = 0, hi = 0;
    std::string status;
    bool operator==(const HorizonRecord& o) const {
        return runs == o.runs && F_ex == o.F_ex && lo == o.lo && hi == o.hi && status == o.status;
    }
};
HorizonRecord horizon_record(Store& store, std::int64_t study) {
    HorizonRecord h;
    const PointRow p = store.points(study).at(0);
    for (const RunRow& r : store.point_runs(p.id))
        h.runs.emplace_back(r.F, r.seed, outcome_text(r.outcome), r.horizon, r.continued_from, r.t_decided);
    std::sort(h.runs.begin(), h.runs.end());
    h.F_ex = p.F_ex;
    h.lo = p.lo;
    h.hi = p.hi;
    h.status = to_string(p.status);
    return h;
}
std::string describe(const HorizonRecord& h) {
    std::ostringstream o;
    o << h.status << " F_ex " << h.F_ex << " [" << h.lo << ", " << h.hi << "]:";
    for (const auto& [F, seed, outcome, horizon, from, t_d] : h.runs)
        o << " " << F << ":" << outcome << "@" << horizon << from;
    return o.str();
}

HorizonRecord horizon_reference(const std::string& text) {
    TempDb db;
    Store store(db.path);
    const std::int64_t id = submit(store, text);
    FakeExecutor ex(1);
    ex.horizons = true;
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    return horizon_record(store, id);
}

TEST(DaemonContinuation, UndecidedRunsAreContinuedFromTheirCheckpointsAsTheSameRun) {
    const std::string text = horizon_spec_text("continue");
    TempDb db;
    Store store(db.path);
    const std::int64_t id = submit(store, text);
    FakeExecutor ex(1);
    ex.horizons = true;
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    const PointRow p = store.points(id).at(0);
    EXPECT_EQ(p.status, WorkStatus::Complete) << p.message;
    int continued = 0, decided_late = 0, still_undecided = 0;
    std::map<std::int64_t, int> starts_of;
    for (const auto& st : ex.starts) ++starts_of[st.run_id];
    for (const RunRow& r : store.point_runs(p.id)) {
        ASSERT_EQ(r.status, RunStatus::Done);
        const double t_d = synthetic_decision_time(r.F, r.seed, p.h);
        if (r.continued_from.empty()) {
            EXPECT_EQ(r.horizon, 100) << "run " << r.id;
            EXPECT_EQ(starts_of[r.id], 1) << "run " << r.id;
            continue;
        }
        ++continued;
        // Continued runs: undecided at each earlier horizon (t_d beyond it), continued by
        // doubling, each continuation a resumed start of the same run to the new horizon.
        const json from = json::parse(r.continued_from);
        ASSERT_TRUE(from.is_array() && !from.empty()) << r.continued_from;
        double T = 100;
        for (const json& t : from) {
            EXPECT_EQ(t.at("T").get<double>(), T) << "run " << r.id;
            EXPECT_EQ(t.at("events").get<double>(), std::floor(1e4 * T)) << "what it was at T";
            EXPECT_GT(t_d, T) << "run " << r.id << " was decided by t = " << T << " and yet continued";
            T *= 2;
        }
        EXPECT_EQ(r.horizon, T) << "run " << r.id;
        EXPECT_LE(r.horizon, 400) << "never beyond t_max_long";
        EXPECT_EQ(starts_of[r.id], 1 + static_cast<int>(from.size())) << "run " << r.id;
        int resumed_to_T = 0;
        for (const auto& st : ex.starts)
            if (st.run_id == r.id && st.resume && st.t_max > 0) ++resumed_to_T;
        EXPECT_EQ(resumed_to_T, static_cast<int>(from.size())) << "continuations resume from the checkpoint";
        if (t_d <= r.horizon) {
            ++decided_late;
            EXPECT_EQ(r.outcome, synthetic_outcome(r.F, r.seed, p.h)) << "run " << r.id;
            EXPECT_DOUBLE_EQ(r.t_decided, t_d) << "the time its fate became plain";
        } else {
            ++still_undecided;
            EXPECT_EQ(r.outcome, Outcome::Undecided);
        }
    }
    EXPECT_GT(continued, 0) << "no undecided run was continued: " << describe(horizon_record(store, id));
    EXPECT_GT(decided_late, 0) << "no continuation gave a verdict";
    // The estimate is the estimator's on the final verdicts.
    std::vector<Trial> trials;
    for (const RunRow& r : store.point_runs(p.id)) {
        const Outcome o = r.outcome.value_or(Outcome::Undecided);
        trials.push_back({r.F, r.seed, o, r.cpu_s, static_cast<double>(r.events)});
    }
    std::sort(trials.begin(), trials.end(),
              [](const Trial& a, const Trial& b) { return a.F != b.F ? a.F < b.F : a.seed < b.seed; });
    EXPECT_EQ(p.F_ex, estimate(point_spec_from_json(p.point_json).settings, trials).F_ex);
    std::printf("continued %d runs (%d decided late, %d still undecided at 400); %d runs in all\n", continued,
                decided_late, still_undecided, static_cast<int>(trials.size()));
}

TEST(DaemonContinuation, WithoutALongerHorizonNothingIsContinued) {
    const std::string text = horizon_spec_text("no-continue", 100);
    const HorizonRecord h = horizon_reference(text);
    bool undecided = false;
    for (const auto& [F, seed, outcome, horizon, from, t_d] : h.runs) {
        EXPECT_EQ(from, "") << F;
        EXPECT_EQ(horizon, 100);
        undecided = undecided || outcome == "undecided";
    }
    EXPECT_TRUE(undecided) << "the synthetic physics has runs undecided at t_max";
}

TEST(DaemonContinuation, AStudySubmittedAgainSeesContinuedRunsAsItsRoundsAskAndComputesNothing) {
    const std::string text = horizon_spec_text("again");
    TempDb db;
    Store store(db.path);
    const std::int64_t first = submit(store, text);
    FakeExecutor ex(2);
    ex.horizons = true;
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    const std::size_t starts = ex.starts.size();
    const std::int64_t again = submit(store, text);
    drive(d, ex, store);
    EXPECT_EQ(ex.starts.size(), starts) << "no run computed for the identical study";
    const PointRow a = store.points(first).at(0), b = store.points(again).at(0);
    EXPECT_EQ(b.status, WorkStatus::Complete);
    EXPECT_EQ(b.F_ex, a.F_ex);
    EXPECT_EQ(b.lo, a.lo);
    EXPECT_EQ(b.hi, a.hi);
    EXPECT_EQ(b.round, a.round);
    std::vector<std::pair<std::int64_t, double>> la, lb;
    for (const RunRow& r : store.point_runs(a.id)) la.push_back({r.id, r.watched_to});
    for (const RunRow& r : store.point_runs(b.id)) lb.push_back({r.id, r.watched_to});
    EXPECT_EQ(la, lb) << "the same runs, each watched as long";
}

// A study with the points h of spec_text's protocol at L = 6 (the twin tests).
std::string spec_with_h(const std::string& name, int seed, const std::vector<double>& h) {
    json j = json::parse(spec_text(name, seed));
    j["grid"]["h"] = h;
    return j.dump();
}

TEST(DaemonTwin, APointAFinishedStudyHasMeasuredTakesItsRunsAndComputesNoneOfItsOwn) {
    TempDb db;
    Store store(db.path);
    const std::int64_t first = submit(store, spec_with_h("first", 7, {2, 3}));
    FakeExecutor ex(2);
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    const PointRow a = store.points(first).at(1);  // h = 3
    ASSERT_EQ(a.status, WorkStatus::Complete);
    const std::size_t starts = ex.starts.size();
    // The same protocol and seed at h = 3 and 4: h = 3 is the first study's point again.
    const std::int64_t second = submit(store, spec_with_h("second", 7, {3, 4}));
    drive(d, ex, store);
    const PointRow b = store.points(second).at(0), other = store.points(second).at(1);
    ASSERT_EQ(b.h, 3);
    EXPECT_EQ(b.status, WorkStatus::Complete) << b.message;
    EXPECT_EQ(b.F_ex, a.F_ex);
    EXPECT_EQ(b.lo, a.lo);
    EXPECT_EQ(b.hi, a.hi);
    EXPECT_EQ(b.runs, a.runs);
    std::vector<std::pair<std::int64_t, int>> la, lb;
    for (const RunRow& r : store.point_runs(a.id)) la.push_back({r.id, r.round});
    for (const RunRow& r : store.point_runs(b.id)) lb.push_back({r.id, r.round});
    std::sort(la.begin(), la.end());
    std::sort(lb.begin(), lb.end());
    EXPECT_EQ(la, lb) << "the twin's runs, in their rounds";
    EXPECT_NE(b.message.find("started from the runs of the same point of study first; F_arr"), std::string::npos) << b.message;
    EXPECT_EQ(point_spec_from_json(b.point_json).runs_from, "the same point of study first");
    // What was computed is h = 4's runs and nothing else.
    const std::vector<RunRow> h4 = store.point_runs(other.id);
    EXPECT_EQ(other.status, WorkStatus::Complete);
    EXPECT_EQ(ex.starts.size() - starts, h4.size());
    bool logged = false;
    for (const EventRow& e : store.events(0, 10000))
        logged = logged || (e.kind == "adopted" && e.point_id == b.id);
    EXPECT_TRUE(logged) << "the event log says which runs the point took";

    // Another seed is another measurement: its runs are its own.
    const std::size_t before = ex.starts.size();
    const std::int64_t third = submit(store, spec_with_h("third", 8, {3}));
    drive(d, ex, store);
    const PointRow c = store.points(third).at(0);
    EXPECT_EQ(c.status, WorkStatus::Complete);
    EXPECT_EQ(point_spec_from_json(c.point_json).runs_from, "");
    EXPECT_EQ(ex.starts.size() - before, store.point_runs(c.id).size());
}

TEST(DaemonTwin, ATwinMeasuredByAnotherEngineIsNotTaken) {
    // Its runs are other runs (their keys name the engine): a point of this engine makes its own.
    TempDb db;
    Store store(db.path);
    const std::int64_t first = submit(store, spec_with_h("first", 7, {3}));
    {
        FakeExecutor ex(1);
        DaemonOptions old;
        old.engine_version = "an-older-engine";
        Daemon d(store, ex, old);
        d.recover();
        drive(d, ex, store);
    }
    ASSERT_EQ(store.points(first).at(0).status, WorkStatus::Complete);
    const std::int64_t second = submit(store, spec_with_h("second", 7, {3}));
    FakeExecutor ex(1);
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    const PointRow b = store.points(second).at(0);
    EXPECT_EQ(b.status, WorkStatus::Complete);
    EXPECT_EQ(point_spec_from_json(b.point_json).runs_from, "");
    const std::vector<RunRow> runs = store.point_runs(b.id);
    EXPECT_EQ(ex.starts.size(), runs.size()) << "every run of the point computed by this engine";
    for (const RunRow& r : runs) EXPECT_EQ(r.engine_version, kEngineVersion);
}

TEST(DaemonTwin, APointWhoseTwinIsStillGoingMeasuresOnItsOwn) {
    // Submitted together: neither point has finished when the other starts, so neither takes
    // the other's runs (what a point holds never depends on which finished first); their first
    // rounds are the same runs all the same (the same keys).
    TempDb db;
    Store store(db.path);
    const std::int64_t first = submit(store, spec_with_h("first", 7, {3}));
    const std::int64_t second = submit(store, spec_with_h("second", 7, {3}));
    FakeExecutor ex(2);
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    const PointRow a = store.points(first).at(0), b = store.points(second).at(0);
    EXPECT_EQ(a.status, WorkStatus::Complete);
    EXPECT_EQ(b.status, WorkStatus::Complete);
    EXPECT_EQ(point_spec_from_json(b.point_json).runs_from, "");
    EXPECT_EQ(b.F_ex, a.F_ex);
}

// The study of `text` (its runs near F_ex undecided at their horizons) ends with the same runs,
// horizons and estimate whatever the workers' order, and after a kill -9 with each continuation
// in flight.
void expect_same_runs_and_horizons_whatever_the_order_and_kills(const std::string& text, const HorizonRecord& want) {
    for (std::uint64_t order : {1u, 2u}) {
        TempDb db;
        Store store(db.path);
        const std::int64_t id = submit(store, text);
        FakeExecutor ex(3, order);
        ex.horizons = true;
        Daemon d(store, ex);
        d.recover();
        drive(d, ex, store);
        const HorizonRecord got = horizon_record(store, id);
        EXPECT_TRUE(got == want) << "order " << order << "\n" << describe(got) << "\nwant:\n" << describe(want);
    }
    // A daemon killed (kill -9: nothing but the store and the run directories survive) while
    // a continuation is in flight, every time one is: the continuation is requeued and resumed
    // to its new horizon, and the point ends as the uninterrupted one did.
    TempDb db;
    Store store(db.path);
    const std::int64_t id = submit(store, text);
    int kills = 0;
    std::set<std::int64_t> killed_once;  // each continuation is killed once, then let finish
    for (int life = 0; life < 50; ++life) {
        FakeExecutor ex(2);
        ex.horizons = true;
        Daemon d(store, ex);
        d.recover();
        bool killed = false;
        for (int t = 0; t < 5000 && !killed; ++t) {
            d.tick();
            for (const std::int64_t rid : ex.running_ids()) {
                const auto r = store.run(rid);
                if (r && !r->continued_from.empty() && killed_once.insert(rid).second) {
                    EXPECT_EQ(r->status, RunStatus::Running);
                    killed = true;  // this daemon and its executor are dropped with the job in flight
                }
            }
            if (store.active_points().empty() && ex.in_flight() == 0) break;
        }
        if (!killed) break;
        ++kills;
    }
    EXPECT_GT(kills, 0) << "no continuation was ever in flight";
    const HorizonRecord got = horizon_record(store, id);
    EXPECT_TRUE(got == want) << kills << " kills\n" << describe(got) << "\nwant:\n" << describe(want);
}

TEST(DaemonContinuation, SameRunsAndHorizonsWhateverTheWorkersOrderAndKills) {
    const std::string text = horizon_spec_text("order");
    expect_same_runs_and_horizons_whatever_the_order_and_kills(text, horizon_reference(text));
}

// The same for a point whose horizon doubles (arrested by T: the synthetic point's F_arr(100)
// drifts by more than half the tolerance, DaemonHorizon below): its new runs to 200 and its
// checks at 200 and 400 do not depend on the order of endings or on kills either.
TEST(DaemonHorizon, ADoublingHorizonIsTheSameWhateverTheWorkersOrderAndKills) {
    const std::string text = horizon_spec_text("order-doubling", 400, 0.1, 0.03, 200, "arrest_by_horizon");
    const HorizonRecord want = horizon_reference(text);
    int fresh_at_200 = 0;
    for (const auto& [F, seed, outcome, horizon, from, t_d] : want.runs) fresh_at_200 += from.empty() && horizon == 200;
    ASSERT_GT(fresh_at_200, 0) << "the reference did not double: " << describe(want);
    expect_same_runs_and_horizons_whatever_the_order_and_kills(text, want);
}

// The undecided share (protocol.max_undecided_share): a point whose interval meets its
// tolerance while more than that share of its runs are undecided continues them first.
// Met by the synthetic point before any run cap (a point stopped by its cap keeps its runs).
constexpr double kShareTolerance = 0.06;
int undecided_of(const HorizonRecord& h) {
    int n = 0;
    for (const auto& run : h.runs) n += std::get<2>(run) == "undecided";
    return n;
}
// Every undecided run of the record has gone as far as t_max_long allows.
bool undecided_at_longest(const HorizonRecord& h, double t_max_long) {
    for (const auto& run : h.runs)
        if (std::get<2>(run) == "undecided" && std::get<3>(run) < t_max_long) return false;
    return true;
}

// The observable "arrested by T" on the same synthetic point, whose runs near F_ex are called
// only after t_max = 100 (synthetic_decision_time): an arrested run at a relative distance d
// below F_ex is called at 30 (1 + 0.1 / d) (0.5 + u), u uniform in [0, 1), so by T only the runs
// farther than about 0.1 / (T / 30 - 1) below F_ex are arrested: F_arr(T) lies some 4% below
// F_ex at T = 100 and 2% at 200. The drift from 100 to 200, about 2%, is more than half the 3%
// tolerance: the point's horizon doubles to 200, its new runs go there, and from 200 to 400 the
// drift (about 1%) is within it, so the point stops there, converged. Every run is decided by
// its horizon (none undecided), none goes beyond 400 = t_max_long, and F_arr lies below the true
// F_ex, since a run arrested by T is arrested (the step can only rise with T towards F_ex), up
// to its interval.
TEST(DaemonHorizon, EveryRunIsDecidedByTheHorizonWhichDoublesUntilFArrConvergesBelowFEx) {
    TempDb db;
    Store store(db.path);
    const std::int64_t id = submit(store, horizon_spec_text("arrest", 400, 0.1, 0.03, 200, "arrest_by_horizon"));
    FakeExecutor ex(2);
    ex.horizons = true;
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    const PointRow p = store.points(id).at(0);
    const std::vector<RunRow> runs = store.point_runs(p.id);
    ASSERT_EQ(p.status, WorkStatus::Complete) << p.message;
    EXPECT_EQ(p.stop_reason, "tolerance") << p.message;
    EXPECT_EQ(p.undecided, 0) << "no run is undecided: not arrested by T is an answer";
    EXPECT_EQ(p.runs, static_cast<int>(runs.size())) << "the runs censored at 200 count too";
    int continued = 0, started_at_200 = 0;
    for (const RunRow& r : runs) {
        ASSERT_EQ(r.status, RunStatus::Done);
        EXPECT_LE(r.t_end, 400 + 1e-9) << "run " << r.id << ": computed beyond t_max_long";
        continued += !r.continued_from.empty();
        started_at_200 += r.continued_from.empty() && r.horizon == 200;
    }
    EXPECT_GT(continued, 0) << "the runs near the step were continued for the convergence checks";
    EXPECT_GT(started_at_200, 0) << "new runs go to the doubled horizon";
    for (const FakeExecutor::Start& s : ex.starts)
        if (!s.resume) {
            EXPECT_TRUE(s.t_max == 0 || s.t_max == 200) << "a fresh run went to " << s.t_max;
        }
    // F_arr(200) lies about 2% below F_ex, inside a 95% interval of half-width 3%: its interval
    // must not lie above F_ex, nor wholly below 0.96 F_ex (where F_arr(100) lay).
    EXPECT_LT(p.lo, true_F_ex(p.h)) << "F_arr(T) approaches F_ex from below";
    EXPECT_GT(p.hi, true_F_ex(p.h) * (1 - 0.04)) << "F_arr(200) lies within about 2% of F_ex";
    EXPECT_NE(p.message.find("horizon doubled (F_arr(100) drifted +"), std::string::npos) << p.message;
    EXPECT_NE(p.message.find("F_arr(T = 200)"), std::string::npos) << p.message;
    EXPECT_NE(p.message.find("F_arr(2T = 400)"), std::string::npos) << p.message;
    EXPECT_NE(p.message.find("converged: within"), std::string::npos) << p.message;

    // The same point as the rule before stored it: stopped at T = 100, NOT converged, F_arr(100)
    // as its headline. A daemon's start restates it by today's rule, once, computing nothing.
    auto complete_events = [&] {
        int n = 0;
        for (const EventRow& e : store.events(0, 100000)) n += e.kind == "point_complete" && e.point_id == p.id;
        return n;
    };
    {
        sqlite3* h = nullptr;
        ASSERT_EQ(sqlite3_open(db.path.c_str(), &h), SQLITE_OK);
        const std::string sql = "UPDATE points SET F_ex = 0.86, message = 'F_arr(T = 100) = 0.86: NOT converged' WHERE id = " +
                                std::to_string(p.id);
        EXPECT_EQ(sqlite3_exec(h, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
        sqlite3_close(h);
    }
    const std::size_t starts = ex.starts.size();
    const int events_before = complete_events();
    for (int restart = 0; restart < 2; ++restart) {
        Daemon again(store, ex);
        again.recover();
        drive(again, ex, store);
    }
    const PointRow restated = store.points(id).at(0);
    EXPECT_EQ(restated.status, WorkStatus::Complete);
    EXPECT_EQ(restated.message, p.message);
    EXPECT_DOUBLE_EQ(restated.F_ex, p.F_ex);
    EXPECT_EQ(ex.starts.size(), starts) << "a restated point computes nothing";
    EXPECT_EQ(complete_events(), events_before + 1) << "restated once, not at every start";
}

TEST(DaemonContinuation, APointDoesNotStopOnItsToleranceWithMoreUndecidedRunsThanItsShare) {
    // Share 1: the tolerance alone stops the point; this synthetic point then ends with more
    // than 10% of its runs undecided, some of which could have gone further.
    const HorizonRecord loose = horizon_reference(horizon_spec_text("share-1", 400, 1.0, kShareTolerance, 200));
    ASSERT_EQ(loose.status, "complete");
    ASSERT_GT(undecided_of(loose), 0.1 * static_cast<double>(loose.runs.size())) << describe(loose);
    ASSERT_FALSE(undecided_at_longest(loose, 400)) << describe(loose);
    // Share 0.1: it stops only once at most 10% are undecided, or none can go further.
    const HorizonRecord strict = horizon_reference(horizon_spec_text("share-0.1", 400, 0.1, kShareTolerance, 200));
    EXPECT_EQ(strict.status, "complete");
    EXPECT_TRUE(undecided_of(strict) <= 0.1 * static_cast<double>(strict.runs.size()) ||
                undecided_at_longest(strict, 400))
        << describe(strict);
    EXPECT_LT(static_cast<double>(undecided_of(strict)) / static_cast<double>(strict.runs.size()),
              static_cast<double>(undecided_of(loose)) / static_cast<double>(loose.runs.size()))
        << describe(strict) << "\nshare 1:\n" << describe(loose);
    std::printf("share 1: %d of %zu undecided; share 0.1: %d of %zu\n", undecided_of(loose), loose.runs.size(),
                undecided_of(strict), strict.runs.size());
}

TEST(DaemonContinuation, AFinishedPointWithTooManyUndecidedRunsIsReopenedAtTheNextStart) {
    // A study finished under share 1, then its point held to 0.1 (as a row stored before the
    // key is read): the next daemon start reopens the point and its study, continues the
    // undecided runs, and ends where a point held to 0.1 from the start may end.
    TempDb db;
    Store store(db.path);
    const std::int64_t id = submit(store, horizon_spec_text("reopen", 400, 1.0, kShareTolerance, 200));
    {
        FakeExecutor ex(2);
        ex.horizons = true;
        Daemon d(store, ex);
        d.recover();
        drive(d, ex, store);
        const HorizonRecord before = horizon_record(store, id);
        ASSERT_EQ(store.study(id)->status, WorkStatus::Complete);
        ASSERT_GT(undecided_of(before), 0.1 * static_cast<double>(before.runs.size())) << describe(before);
        const PointRow p = store.points(id).at(0);
        PointSpec ps = point_spec_from_json(p.point_json);
        ps.max_undecided_share = 0.1;
        store.set_point_json(p.id, point_spec_json(ps));
        // A pass of a running daemon does not read finished points (its cost must not grow
        // with what exists): only a start does.
        d.tick();
        EXPECT_EQ(store.points(id).at(0).status, WorkStatus::Complete);
    }
    const HorizonRecord before = horizon_record(store, id);
    {
        FakeExecutor ex(2);
        ex.horizons = true;
        Daemon d(store, ex);
        d.recover();
        d.tick();
        EXPECT_EQ(store.points(id).at(0).status, WorkStatus::Running) << "reopened at the start";
        EXPECT_EQ(store.study(id)->status, WorkStatus::Running);
        drive(d, ex, store);
        int resumed = 0;
        for (const auto& st : ex.starts) resumed += st.resume && st.t_max > 0;
        EXPECT_GT(resumed, 0) << "the undecided runs are continued from their checkpoints";
    }
    const HorizonRecord after = horizon_record(store, id);
    EXPECT_EQ(after.status, "complete");
    EXPECT_EQ(store.study(id)->status, WorkStatus::Complete);
    EXPECT_LT(undecided_of(after), undecided_of(before)) << describe(after);
    EXPECT_TRUE(undecided_of(after) <= 0.1 * static_cast<double>(after.runs.size()) || undecided_at_longest(after, 400))
        << describe(after);
    bool logged = false;
    for (const EventRow& e : store.events(0, 1000))
        logged = logged || (e.kind == "study_reopened" && e.study_id == id);
    EXPECT_TRUE(logged) << "the reopening is in the event log";
    // A third start finds nothing to do.
    FakeExecutor ex(2);
    ex.horizons = true;
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    EXPECT_EQ(ex.starts.size(), 0u);
}

// Retention as runs finish (--keep-checkpoints): every run is killed once (leaving a
// checkpoint), then resumed to a decided end. By default (undecided) and with none, a decided
// run's checkpoint goes as it finishes; with all it stays. The result is stored either way.
TEST(DaemonScheduler, AFinishedDecidedRunKeepsItsCheckpointOnlyWithKeepAll) {
    for (const KeepCheckpoints keep : {KeepCheckpoints::Undecided, KeepCheckpoints::None, KeepCheckpoints::All}) {
        TempDb db;
        Store store(db.path);
        submit(store, spec_text("retention", 3));
        FakeExecutor ex(2);
        ex.plan = [](std::int64_t, int attempt) { return attempt == 1 ? Attempt::Killed : Attempt::Succeeds; };
        DaemonOptions opt;
        opt.keep_checkpoints = keep;
        Daemon d(store, ex, opt);
        d.recover();
        for (int t = 0; t < 12; ++t) d.tick();  // a few runs killed, resumed, finished
        const std::vector<RunRow> done = store.runs_with_status(RunStatus::Done);
        ASSERT_FALSE(done.empty());
        for (const RunRow& r : done) {
            ASSERT_NE(r.outcome, Outcome::Undecided);  // the synthetic runs always decide
            EXPECT_TRUE(fs::exists(r.dir + "/result.json")) << "run " << r.id;
            EXPECT_EQ(fs::exists(r.dir + "/checkpoint.bin"), keep == KeepCheckpoints::All)
                << "run " << r.id << " with --keep-checkpoints " << to_string(keep);
            EXPECT_FALSE(store.run(r.id, true)->series_json.empty()) << "the series stays in the store";
        }
        // A run killed and queued again keeps its checkpoint whatever the policy: it resumes from it.
        for (const RunRow& r : store.runs_with_status(RunStatus::Queued)) {
            if (r.attempts > 0) {
                EXPECT_TRUE(fs::exists(r.dir + "/checkpoint.bin")) << "run " << r.id;
            }
        }
    }
}

// ---- a width prior learned across the study (protocol.w_prior = "study") ----

// Four points (h = 2, 2.5, 3, 3.5) at L = 6: tolerance 5%, at most 40 runs each, 2 per round.
std::string width_prior_spec_text(const std::string& w_prior) {
    return json{{"name", "wprior"},
                {"grid", {{"L", 6}, {"h", {2, 2.5, 3, 3.5}}}},
                {"protocol",
                 {{"t_max", 100}, {"tolerance", 0.05}, {"batch", 2}, {"seed", 5}, {"cpu_budget_s", 0}, {"max_runs", 40},
                  {"w_prior", w_prior}}}}
        .dump();
}

std::vector<std::string> point_jsons(Store& store, std::int64_t study) {
    std::vector<std::string> out;
    for (const PointRow& p : store.points(study)) out.push_back(p.point_json);
    return out;
}

// The study of `text` run by four workers with jobs ending in two random orders, and by a daemon
// killed (with its jobs) every few ticks (kill seeds from kill_seed): every point's record and
// stored settings as in the clean run (want, want_json).
void expect_same_whatever_the_workers_order_and_restarts(const std::string& text, const std::vector<PointRecord>& want,
                                                         const std::vector<std::string>& want_json,
                                                         std::uint64_t kill_seed) {
    for (std::uint64_t order : {1u, 2u}) {
        TempDb db;
        Store store(db.path);
        const std::int64_t id = submit(store, text);
        run_in_order(store, 4, order);
        const auto got = record(store, id);
        EXPECT_TRUE(got == want) << "order " << order << ":\n" << describe(got) << "want:\n" << describe(want);
        EXPECT_EQ(point_jsons(store, id), want_json);
    }
    TempDb db;
    Store store(db.path);
    const std::int64_t id = submit(store, text);
    const int restarts = run_with_kills(store, 2000, kill_seed, 3);
    const auto got = record(store, id);
    EXPECT_TRUE(got == want) << "after " << restarts << " restarts:\n" << describe(got) << "want:\n" << describe(want);
    EXPECT_EQ(point_jsons(store, id), want_json);
    EXPECT_GT(restarts, 3);
}

TEST(DaemonWidthPrior, FrozenFromTheOtherPointsAndTheSameWhateverTheWorkersOrderAndRestarts) {
    const std::string text = width_prior_spec_text("study");
    TempDb ref_db;
    Store ref(ref_db.path);
    const std::int64_t ref_id = submit(ref, text);
    {
        FakeExecutor ex(1);
        Daemon d(ref, ex);
        d.recover();
        drive(d, ex, ref);
    }
    const std::vector<PointRecord> want = record(ref, ref_id);
    const std::vector<std::string> want_json = point_jsons(ref, ref_id);
    // Every point that went on past its pilot holds the prior fitted from the others' runs of
    // the rounds before it went on, and its later rounds follow the estimator with that prior.
    const auto points = ref.points(ref_id);
    int frozen = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const PointSpec ps = point_spec_from_json(points[i].point_json);
        EXPECT_TRUE(ps.w_prior_study);
        EXPECT_EQ(points[i].status, WorkStatus::Complete) << points[i].message;
        if (!ps.w_prior_frozen) continue;
        ++frozen;
        EXPECT_FALSE(ps.settings.w_prior.flat);
        EXPECT_EQ(ps.settings.w_prior.points, 3);
        // Replay: the pilot rounds with the flat prior, the rest with the frozen one.
        std::map<int, std::vector<std::pair<double, std::uint64_t>>> by_round;
        for (const RunRow& r : ref.point_runs(points[i].id)) by_round[r.round].push_back({r.F, r.seed});
        PointSpec flat = ps;
        flat.settings.w_prior = WidthPrior{};
        std::vector<Trial> before;
        bool pilot_seen = false;
        for (auto& [round, runs] : by_round) {
            std::sort(before.begin(), before.end(),
                      [](const Trial& a, const Trial& b) { return a.F != b.F ? a.F < b.F : a.seed < b.seed; });
            const Estimate e = estimate(flat.settings, before);
            const bool pilot = e.bracketed && e.flowing + e.arrested >= kWidthPriorPilotRuns;
            pilot_seen = pilot_seen || pilot;
            std::vector<std::pair<double, std::uint64_t>> got = runs, wanted;
            for (const Proposal& q : propose(pilot ? ps.settings : flat.settings, ps.scene.seed, before, {}, ps.batch))
                wanted.push_back({q.F, q.seed});
            std::sort(got.begin(), got.end());
            std::sort(wanted.begin(), wanted.end());
            EXPECT_EQ(got, wanted) << "point " << i << " round " << round;
            for (const auto& [F, seed] : runs)
                before.push_back({F, seed, synthetic_outcome(F, seed, points[i].h), 0, synthetic_events(F, points[i].h)});
        }
        EXPECT_TRUE(pilot_seen);
    }
    EXPECT_GT(frozen, 0) << "no point went on past its pilot";
    // The same with the flat prior gives other runs at some point: the prior is used.
    {
        TempDb db;
        Store store(db.path);
        const std::int64_t id = submit(store, width_prior_spec_text("flat"));
        FakeExecutor ex(1);
        Daemon d(store, ex);
        d.recover();
        drive(d, ex, store);
        EXPECT_FALSE(record(store, id) == want);
        for (const std::string& pj : point_jsons(store, id)) EXPECT_EQ(pj.find("w_prior"), std::string::npos) << pj;
    }
    expect_same_whatever_the_workers_order_and_restarts(text, want, want_json, 200);
}

// ---- where the step lies, learned across the study (protocol.location_prior = "study") ----

// Four points (h = 2, 3, 4, 5) at L = 6: tolerance 5%, at most 40 runs each, 2 per round. The
// two with the fewest particles (h = 2, 3) are the pilots; F_ex = 0.45 h, so the section's line
// through the pilots predicts the others.
std::string location_prior_spec_text(const std::string& location_prior, const std::string& w_prior = "flat") {
    return json{{"name", "lprior"},
                {"grid", {{"L", 6}, {"h", {2, 3, 4, 5}}}},
                {"protocol",
                 {{"t_max", 100}, {"tolerance", 0.05}, {"batch", 2}, {"seed", 9}, {"cpu_budget_s", 0}, {"max_runs", 40},
                  {"location_prior", location_prior}, {"w_prior", w_prior}}}}
        .dump();
}

TEST(DaemonLocationPrior, ThePilotsPredictWhereTheOthersStartTheSameWhateverTheWorkersOrderAndRestarts) {
    const std::string text = location_prior_spec_text("study");
    TempDb ref_db;
    Store ref(ref_db.path);
    const std::int64_t ref_id = submit(ref, text);
    {
        FakeExecutor ex(1);
        Daemon d(ref, ex);
        d.recover();
        drive(d, ex, ref);
    }
    const std::vector<PointRecord> want = record(ref, ref_id);
    const std::vector<std::string> want_json = point_jsons(ref, ref_id);
    std::int64_t last_pilot_run = 0, first_other_run = std::numeric_limits<std::int64_t>::max();
    int predicted = 0;
    for (const PointRow& p : ref.points(ref_id)) {
        const PointSpec ps = point_spec_from_json(p.point_json);
        EXPECT_EQ(p.status, WorkStatus::Complete) << p.message;
        const std::vector<RunRow> runs = ref.point_runs(p.id);
        ASSERT_FALSE(runs.empty());
        if (p.h <= 3) {
            EXPECT_EQ(ps.location_prior, LocationPriorRole::Pilot) << "h " << p.h;
            EXPECT_FALSE(ps.location_frozen);
            for (const RunRow& r : runs) last_pilot_run = std::max(last_pilot_run, r.id);
            continue;
        }
        EXPECT_EQ(ps.location_prior, LocationPriorRole::FromPilots) << "h " << p.h;
        ASSERT_TRUE(ps.location_frozen);
        const LocationPrior& l = ps.settings.location;
        ASSERT_TRUE(l.given) << ps.location_model;
        ++predicted;
        EXPECT_EQ(ps.location_model, "section:h");
        EXPECT_EQ(l.points, 2);
        EXPECT_GT(l.ln_sd, 0);
        EXPECT_GT(l.w_rel, 0);
        // The pilots' line predicts the truth within its error (and a few per cent).
        EXPECT_LT(std::fabs(std::log(l.F / true_F_ex(p.h))), 3 * l.ln_sd + 0.01) << "h " << p.h << ": " << l.F;
        for (const RunRow& r : runs) first_other_run = std::min(first_other_run, r.id);
        // Its first round is the ladder's first rungs around the prediction.
        std::vector<double> first;
        for (const RunRow& r : runs)
            if (r.round == 1) first.push_back(r.F);
        std::sort(first.begin(), first.end());
        std::vector<double> rungs;
        for (const Proposal& q : propose(ps.settings, ps.scene.seed, {}, {}, ps.batch)) rungs.push_back(q.F);
        std::sort(rungs.begin(), rungs.end());
        EXPECT_EQ(first, rungs) << "h " << p.h;
        EXPECT_NE(std::find(first.begin(), first.end(), l.F), first.end());
    }
    EXPECT_EQ(predicted, 2);
    EXPECT_GT(first_other_run, last_pilot_run) << "a point started before the pilots had finished";
    expect_same_whatever_the_workers_order_and_restarts(text, want, want_json, 300);
    // Without the key nothing waits and no row says a word of it.
    {
        TempDb db;
        Store store(db.path);
        const std::int64_t id = submit(store, location_prior_spec_text("flat"));
        FakeExecutor ex(1);
        Daemon d(store, ex);
        d.recover();
        drive(d, ex, store);
        for (const std::string& pj : point_jsons(store, id)) EXPECT_EQ(pj.find("location_prior"), std::string::npos) << pj;
    }
}

TEST(DaemonLocationPrior, WithTheWidthPriorTooTheStudyFinishes) {
    // The width prior's pilots wait for every point to be one, the location prior's waiting points
    // for the pilots to finish: the waiting points must not block the width prior's freeze.
    TempDb db;
    Store store(db.path);
    const std::int64_t id = submit(store, location_prior_spec_text("study", "study"));
    FakeExecutor ex(2);
    Daemon d(store, ex);
    d.recover();
    drive(d, ex, store);
    std::vector<double> pilot_widths;
    for (const PointRow& p : store.points(id))
        if (point_spec_from_json(p.point_json).location_prior == LocationPriorRole::Pilot) pilot_widths.push_back(p.w_rel);
    ASSERT_EQ(pilot_widths.size(), 2u);
    std::sort(pilot_widths.begin(), pilot_widths.end());
    for (const PointRow& p : store.points(id)) {
        EXPECT_EQ(p.status, WorkStatus::Complete) << "h " << p.h << ": " << p.message;
        const PointSpec ps = point_spec_from_json(p.point_json);
        if (ps.location_prior != LocationPriorRole::FromPilots) continue;
        EXPECT_TRUE(ps.w_prior_frozen) << "h " << p.h;
        ASSERT_TRUE(ps.location_frozen) << "h " << p.h;
        EXPECT_TRUE(ps.settings.location.given) << ps.location_model;
        // The width the bracket keeps is the finished pilots' median (of two: the upper), not
        // the width prior's mean, which was frozen from the pilots' first runs.
        EXPECT_DOUBLE_EQ(ps.settings.location.w_rel, pilot_widths[1]);
    }
}

}  // namespace
}  // namespace wetsweep
