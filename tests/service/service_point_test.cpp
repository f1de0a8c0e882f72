// A point's decision (orchestrator/point/point.hpp) without a store: each rule of a point's
// life on a hand-made state whose answer follows from the rule itself (a failed run fails its
// point, a run in flight makes it wait, a bracket narrower than the tolerance stops it, a
// point over its undecided share continues the undecided runs first, ...).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "orchestrator/point/point.hpp"
#include "orchestrator/point/study_prior.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/store/states.hpp"

namespace wetsweep {
namespace {

PointSpec spec_with(double tolerance, int max_runs, double t_max = 100, double t_max_long = 400,
                    Observable observable = Observable::Verdict) {
    PointSpec ps;
    ps.observable = observable;
    ps.scene.L = 6;
    ps.scene.h = 2;
    ps.scene.t_max = t_max;
    ps.scene.seed = 7;
    ps.settings.tolerance = tolerance;
    ps.settings.max_runs = max_runs;
    ps.settings.cpu_budget_s = 0;
    ps.settings.F_guess = 1.0;
    ps.batch = 2;
    ps.t_max_long = t_max_long;
    return ps;
}

SeenRun done(std::int64_t id, double F, std::uint64_t seed, Outcome o, double horizon = 100) {
    SeenRun r;
    r.id = id;
    r.status = RunStatus::Done;
    r.fate.F = F;
    r.fate.seed = seed;
    r.fate.outcome = o;
    r.fate.t_decided = o == Outcome::Undecided ? 0 : horizon / 2;
    r.fate.horizon = horizon;
    r.fate.t_end = o == Outcome::Undecided ? horizon : horizon / 2;
    r.fate.events = 1e6;
    r.fate.cpu_s = 1;
    r.fate.second = o;
    return r;
}

// Done runs at each F, with ids (and seeds 100 + id) counted on from `id`.
void add_done(std::vector<SeenRun>& runs, std::int64_t& id, std::initializer_list<double> Fs, Outcome o,
              double horizon = 100) {
    for (double F : Fs) {
        runs.push_back(done(id, F, 100 + id, o, horizon));
        ++id;
    }
}

PointState state(const PointSpec& ps, std::vector<SeenRun> runs, WorkStatus status = WorkStatus::Running) {
    PointState pt;
    pt.id = 3;
    pt.study_id = 1;
    pt.status = status;
    pt.round = 1;
    pt.spec = ps;
    pt.runs = std::move(runs);
    return pt;
}

TEST(PointDecision, AFreshPointAsksForItsFirstRoundAtItsGuess) {
    const Decision d = decide(state(spec_with(0.05, 50), {}));
    ASSERT_EQ(d.kind, Decision::Kind::Round);
    ASSERT_EQ(d.new_runs.size(), 2u);  // its batch
    // Nothing is known: the bracket phase starts at F_guess and expands by bracket_factor.
    EXPECT_DOUBLE_EQ(d.new_runs[0].F, 1.0);
    EXPECT_TRUE(d.continued.empty());
    EXPECT_EQ(d.update.status, WorkStatus::Running);
}

TEST(PointDecision, APointStartingFromTheStudysPredictionWaitsForItThenStartsThere) {
    PointSpec ps = spec_with(0.05, 50);
    ps.location_prior = LocationPriorRole::FromPilots;
    Decision d = decide(state(ps, {}, WorkStatus::Queued));
    EXPECT_EQ(d.kind, Decision::Kind::Wait);
    EXPECT_TRUE(d.new_runs.empty());
    EXPECT_EQ(d.update.status, WorkStatus::Queued);  // it has not started
    EXPECT_TRUE(d.study_prior_may_freeze);
    // Frozen: its first runs are at the prediction and one rung above it (not at F_guess).
    ps.location_frozen = true;
    ps.settings.location = {true, 1.7, 0.03, 0.02, 2};
    d = decide(state(ps, {}, WorkStatus::Queued));
    ASSERT_EQ(d.kind, Decision::Kind::Round);
    ASSERT_EQ(d.new_runs.size(), 2u);
    EXPECT_DOUBLE_EQ(d.new_runs[0].F, 1.7);
    EXPECT_NEAR(d.new_runs[1].F, 1.7 * std::exp(2 * 0.03), 1e-12);
    // A pilot's end may let the others start.
    PointSpec pilot = spec_with(0.01, 2);
    pilot.location_prior = LocationPriorRole::Pilot;
    d = decide(state(pilot, {done(1, 1.0, 11, Outcome::Flowing), done(2, 0.5, 12, Outcome::Flowing)}));
    ASSERT_EQ(d.kind, Decision::Kind::Stop);
    EXPECT_TRUE(d.study_prior_may_freeze);
}

TEST(PointDecision, ARunInFlightMakesThePointWait) {
    std::vector<SeenRun> runs = {done(1, 1.0, 11, Outcome::Flowing)};
    SeenRun open;
    open.id = 2;
    open.status = RunStatus::Running;
    open.fate.F = 0.5;
    runs.push_back(open);
    const Decision d = decide(state(spec_with(0.05, 50), runs));
    EXPECT_EQ(d.kind, Decision::Kind::Wait);
    EXPECT_TRUE(d.new_runs.empty());
    EXPECT_EQ(d.update.runs, 1);  // the estimate of what is done is still recorded
}

TEST(PointDecision, AFailedRunFailsThePointAndNamesIt) {
    std::vector<SeenRun> runs = {done(1, 1.0, 11, Outcome::Flowing)};
    SeenRun bad;
    bad.id = 9;
    bad.status = RunStatus::Failed;
    bad.fate.F = 0.5;
    bad.failure = "engine error: boom";
    runs.push_back(bad);
    const Decision d = decide(state(spec_with(0.05, 50), runs));
    EXPECT_EQ(d.kind, Decision::Kind::Fail);
    EXPECT_EQ(d.failed_run, 9);
    EXPECT_EQ(d.update.status, WorkStatus::Failed);
    EXPECT_EQ(d.update.stop_reason, "run_failed");
    EXPECT_NE(d.update.message.find("boom"), std::string::npos);
}

TEST(PointDecision, ABracketNarrowerThanTheToleranceStopsThePoint) {
    // A sharp step between 0.95 and 1.05, sampled on both sides: the 95% interval lies inside
    // [0.95, 1.05] (half-width at most 5%), so a tolerance of 20% is met.
    std::vector<SeenRun> runs;
    std::int64_t id = 1;
    add_done(runs, id, {0.5, 0.8, 0.9, 0.95}, Outcome::Arrested);
    add_done(runs, id, {1.05, 1.1, 1.2, 2.0}, Outcome::Flowing);
    const Decision d = decide(state(spec_with(0.2, 50), runs));
    ASSERT_EQ(d.kind, Decision::Kind::Stop);
    EXPECT_EQ(d.update.status, WorkStatus::Complete);
    EXPECT_EQ(d.update.stop_reason, "tolerance");
    EXPECT_GE(d.update.lo, 0.95 * (1 - 1e-9) * 0.9);
    EXPECT_LE(d.update.hi, 1.05 * 1.1);
    EXPECT_GT(d.update.F_ex, 0.95);
    EXPECT_LT(d.update.F_ex, 1.05);
}

TEST(PointDecision, TheRunCapStopsThePointWhateverItsInterval) {
    std::vector<SeenRun> runs = {done(1, 1.0, 11, Outcome::Flowing), done(2, 0.5, 12, Outcome::Flowing)};
    const Decision d = decide(state(spec_with(0.01, 2), runs));
    ASSERT_EQ(d.kind, Decision::Kind::Stop);
    EXPECT_EQ(d.update.stop_reason, "max_runs");
}

// Met its tolerance with more undecided runs than its share (10%): the undecided runs go on to
// twice their horizon, at most `batch` of them, before anything stops.
std::vector<SeenRun> bracket_with_undecided(int undecided, double horizon) {
    std::vector<SeenRun> runs;
    std::int64_t id = 1;
    add_done(runs, id, {0.5, 0.8, 0.9, 0.95}, Outcome::Arrested);
    add_done(runs, id, {1.05, 1.1, 1.2, 2.0}, Outcome::Flowing);
    for (int i = 0; i < undecided; ++i) {
        runs.push_back(done(id, 1.0 + 0.001 * i, 100 + id, Outcome::Undecided, horizon));
        ++id;
    }
    return runs;
}

TEST(PointDecision, TooManyUndecidedRunsAreContinuedBeforeThePointStops) {
    const Decision d = decide(state(spec_with(0.2, 50), bracket_with_undecided(3, 100)));
    ASSERT_EQ(d.kind, Decision::Kind::Round);
    EXPECT_TRUE(d.new_runs.empty());
    ASSERT_EQ(d.continued.size(), 2u);  // 3 undecided of 11 allow 1: 2 more to decide, batch 2
    for (const auto& [id, T] : d.continued) {
        EXPECT_GE(id, 9);
        EXPECT_DOUBLE_EQ(T, 200);  // twice the horizon they were watched to
    }
    EXPECT_TRUE(d.reopen_study.empty());
}

TEST(PointDecision, ACompletePointOverItsShareReopensItsStudy) {
    const Decision d = decide(state(spec_with(0.2, 50), bracket_with_undecided(3, 100), WorkStatus::Complete));
    ASSERT_EQ(d.kind, Decision::Kind::Round);
    EXPECT_NE(d.reopen_study.find("3 of 11 runs undecided"), std::string::npos);
    EXPECT_TRUE(worth_reopening(state(spec_with(0.2, 50), bracket_with_undecided(3, 100), WorkStatus::Complete)));
    EXPECT_FALSE(worth_reopening(state(spec_with(0.2, 50), bracket_with_undecided(0, 100), WorkStatus::Complete)));
}

TEST(PointDecision, UndecidedRunsAtTheLongestHorizonLetThePointStopAndSaySo) {
    const Decision d = decide(state(spec_with(0.2, 50), bracket_with_undecided(3, 400)));
    ASSERT_EQ(d.kind, Decision::Kind::Stop);
    EXPECT_EQ(d.update.stop_reason, "tolerance");
    EXPECT_NE(d.update.message.find("3 of 11 runs still undecided"), std::string::npos);
}

// ---- a twin: a finished point of another study measuring the same thing ----

Twin twin_with(int runs) {
    Twin t;
    t.point_id = 42;
    t.study_id = 9;
    t.study_name = "section-a";
    t.runs = runs;
    return t;
}

TEST(PointDecision, AFreshPointWithAFinishedTwinTakesItsRunsInsteadOfAskingForAny) {
    PointState pt = state(spec_with(0.05, 50), {}, WorkStatus::Queued);
    pt.round = 0;
    pt.twin = twin_with(26);
    const Decision d = decide(pt);
    ASSERT_EQ(d.kind, Decision::Kind::Round);
    EXPECT_EQ(d.adopt_runs_of, 42);
    EXPECT_TRUE(d.new_runs.empty()) << "no run is asked for: the twin's are the point's";
    EXPECT_TRUE(d.continued.empty());
    EXPECT_NE(d.update.message.find("26 runs of the same point of study section-a (point id 42, study id 9)"), std::string::npos) << d.update.message;
    // The store is told to link them and to keep, in the point's settings, where they came from.
    const PointChange c = change_of(d, pt.spec, "engine-x");
    EXPECT_EQ(c.adopt_runs_of, 42);
    EXPECT_TRUE(c.new_runs.empty());
    const PointSpec stored = point_spec_from_json(c.point_json);
    EXPECT_EQ(stored.runs_from, "the same point of study section-a");
    EXPECT_TRUE(same_measurement(stored, point_spec_from_json(point_spec_json(pt.spec))))
        << "naming the twin changes nothing of what the point measures";
    // A point waiting for its study's pilots takes them too: they need no prediction of the step.
    PointSpec waiting = spec_with(0.05, 50);
    waiting.location_prior = LocationPriorRole::FromPilots;
    PointState w = state(waiting, {}, WorkStatus::Queued);
    w.twin = twin_with(3);
    EXPECT_EQ(decide(w).adopt_runs_of, 42);
}

TEST(PointDecision, APointWithRunsIgnoresATwinAndAStartedPointNamesItWhenItStops) {
    std::vector<SeenRun> runs;
    std::int64_t id = 1;
    add_done(runs, id, {0.5, 0.6, 0.7, 0.8}, Outcome::Arrested);
    add_done(runs, id, {1.05, 1.15, 1.25, 1.35}, Outcome::Flowing);
    PointState pt = state(spec_with(0.2, 50), runs);
    pt.twin = twin_with(8);
    Decision d = decide(pt);
    EXPECT_EQ(d.adopt_runs_of, 0);
    ASSERT_EQ(d.kind, Decision::Kind::Stop);
    EXPECT_EQ(d.update.message.find("started from"), std::string::npos) << d.update.message;
    pt.spec.runs_from = "the same point of study section-a";
    d = decide(pt);
    ASSERT_EQ(d.kind, Decision::Kind::Stop);
    EXPECT_EQ(d.update.message.rfind("started from the runs of the same point of study section-a", 0), 0u) << d.update.message;
}

TEST(PointDecision, TwinsShareSceneSeedJudgingObservableAndLongestHorizonNotTolerances) {
    const PointSpec a = spec_with(0.05, 50, 100, 400, Observable::ArrestByHorizon);
    PointSpec b = a;
    b.settings.tolerance = 0.02;
    b.settings.max_runs = 10;
    b.settings.F_guess = 3;
    b.location_prior = LocationPriorRole::FromPilots;
    EXPECT_TRUE(same_measurement(a, b)) << "how many runs a point wants is not what a run is";
    auto differs = [&](auto change, const char* what) {
        PointSpec c = a;
        change(c);
        EXPECT_FALSE(same_measurement(a, c)) << what;
        EXPECT_FALSE(same_measurement(c, a)) << what;
    };
    differs([](PointSpec& c) { c.scene.seed = 8; }, "seed");
    differs([](PointSpec& c) { c.scene.E_cb = 0.3; }, "E_cb");
    differs([](PointSpec& c) { c.scene.H = 10.5; }, "box height");
    differs([](PointSpec& c) { c.scene.kick_dt = 0.05; }, "kick_dt");
    differs([](PointSpec& c) { c.scene.list_frame = "flow"; }, "list_frame (other rounding, other runs)");
    differs([](PointSpec& c) { c.scene.t_max = 200; }, "t_max");
    differs([](PointSpec& c) { c.t_max_long = 800; }, "t_max_long");
    differs([](PointSpec& c) { c.criterion.early_stop = !c.criterion.early_stop; }, "early_stop");
    differs([](PointSpec& c) { c.observable = Observable::Verdict; }, "observable");
}

TEST(PointDecision, APilotOfAStudyPriorWaitsForTheOthers) {
    PointSpec ps = spec_with(0.001, 200);  // far from its tolerance: it would go on alone
    ps.w_prior_study = true;
    std::vector<SeenRun> runs;
    std::int64_t id = 1;
    add_done(runs, id, {0.5, 0.8, 0.9, 0.95}, Outcome::Arrested);
    add_done(runs, id, {1.05, 1.1, 1.2, 2.0}, Outcome::Flowing);
    const Decision d = decide(state(ps, runs));
    EXPECT_EQ(d.kind, Decision::Kind::Wait);  // 8 decided, bracketed: a pilot
    EXPECT_TRUE(d.study_prior_may_freeze);
    // Alone in its study, every point is a pilot: the prior is frozen now, from no other point
    // (flat, learned from 0 points).
    const auto frozen = frozen_width_priors({state(ps, runs)});
    ASSERT_EQ(frozen.size(), 1u);
    EXPECT_TRUE(frozen[0].second.w_prior_frozen);
    EXPECT_EQ(frozen[0].second.settings.w_prior.points, 0);
    // A second point still short of a pilot holds it back.
    PointState other = state(ps, {done(20, 1.0, 5, Outcome::Flowing)});
    other.id = 4;
    EXPECT_TRUE(frozen_width_priors({state(ps, runs), other}).empty());
}

TEST(PointDecision, TrialsAreSeenInCanonicalOrderWhateverOrderRunsFinishedIn) {
    const PointState a = state(spec_with(0.05, 50), {done(1, 2.0, 3, Outcome::Flowing), done(2, 0.5, 9, Outcome::Arrested),
                                                   done(3, 0.5, 4, Outcome::Arrested)});
    const std::vector<Trial> t = seen_trials(a);
    ASSERT_EQ(t.size(), 3u);
    EXPECT_EQ(t[0].seed, 4u);
    EXPECT_EQ(t[1].seed, 9u);
    EXPECT_DOUBLE_EQ(t[2].F, 2.0);
    PointState b = a;
    std::swap(b.runs[0], b.runs[2]);
    const Decision da = decide(a), db = decide(b);
    ASSERT_EQ(da.new_runs.size(), db.new_runs.size());
    for (std::size_t i = 0; i < da.new_runs.size(); ++i) {
        EXPECT_EQ(da.new_runs[i].F, db.new_runs[i].F);
        EXPECT_EQ(da.new_runs[i].seed, db.new_runs[i].seed);
    }
}

// Arrested by T: a run undecided at T is "not arrested by T", so a point whose runs near the
// step all end undecided at T still has a bracket at T: arrested runs up to 0.95, undecided ones
// at 1.0-1.04, flowing ones above. The step of "arrested by T" lies between 0.95 and 1.0.
std::vector<SeenRun> undecided_band(double horizon_of_undecided) {
    std::vector<SeenRun> runs;
    std::int64_t id = 1;
    add_done(runs, id, {0.5, 0.8, 0.9, 0.95}, Outcome::Arrested);
    add_done(runs, id, {1.0, 1.02, 1.04}, Outcome::Undecided, horizon_of_undecided);
    add_done(runs, id, {1.2, 2.0}, Outcome::Flowing);
    return runs;
}

TEST(PointHorizon, RunsUndecidedAtTheHorizonAreNotArrestedByItAndThePointDecidesAtT) {
    const PointSpec ps = spec_with(0.2, 50, 100, 400, Observable::ArrestByHorizon);
    const Decision d = decide(state(ps, undecided_band(100)));
    EXPECT_EQ(d.update.undecided, 0);
    EXPECT_TRUE(d.update.bracketed);
    EXPECT_GT(d.update.F_ex, 0.95);
    EXPECT_LT(d.update.F_ex, 1.0);
    // Met its tolerance at T: the not-arrested runs inside the interval go to 2T, once.
    ASSERT_EQ(d.kind, Decision::Kind::Round);
    EXPECT_TRUE(d.new_runs.empty());
    ASSERT_FALSE(d.continued.empty());
    for (const auto& [id, T] : d.continued) {
        EXPECT_DOUBLE_EQ(T, 200);
        EXPECT_GE(id, 5);  // the undecided ones (ids 5 to 7), not the flowing calls
        EXPECT_LE(id, 7);
    }
    // The same point under the verdicts has no bracket narrower than 0.95..1.2 and keeps the
    // undecided runs out: it would continue them for its share instead.
    const Decision v = decide(state(spec_with(0.2, 50), undecided_band(100)));
    EXPECT_EQ(v.update.undecided, 3);
}

TEST(PointHorizon, AfterTheCheckAtTwiceTheHorizonThePointStopsIfConvergedElseMeasuresThere) {
    const PointSpec ps = spec_with(0.2, 50, 100, 400, Observable::ArrestByHorizon);
    // Watched through 2T and still not arrested: F_arr(2T) = F_arr(T), converged.
    std::vector<SeenRun> runs = undecided_band(200);
    Decision d = decide(state(ps, runs));
    ASSERT_EQ(d.kind, Decision::Kind::Stop);
    EXPECT_EQ(d.update.stop_reason, "tolerance");
    EXPECT_NE(d.update.message.find("F_arr(T = 100)"), std::string::npos) << d.update.message;
    // Every run read at both horizons: the drift's F_arr(T) is the point's.
    char same_runs[160];
    std::snprintf(same_runs, sizeof same_runs,
                  "drift +0.00%% from F_arr(T) = %.5g of the same runs, converged: within half the tolerance (10%%)",
                  d.update.F_ex);
    EXPECT_NE(d.update.message.find(same_runs), std::string::npos) << d.update.message;
    EXPECT_TRUE(convergence(state(ps, runs)).converged);
    // The three arrest between T and 2T: "arrested by 2T" moves the step up past 1.04, outside
    // F_arr(T)'s interval (which lies below 1.0), a drift of more than the 10% allowed: not
    // converged at T = 100, so the point measures at 200 from then on. There the step lies
    // between 1.04 (arrested) and 1.2 (flowing), too wide for the tolerance: new runs, to 200.
    for (SeenRun& r : runs)
        if (r.fate.outcome == Outcome::Undecided) {
            r.fate.outcome = Outcome::Arrested;
            r.fate.t_decided = 150;
        }
    d = decide(state(ps, runs));
    ASSERT_EQ(d.kind, Decision::Kind::Round) << d.update.message;
    EXPECT_FALSE(d.new_runs.empty());
    EXPECT_DOUBLE_EQ(d.new_runs_horizon, 200);
    EXPECT_GT(d.update.F_ex, 1.04);
    const WorkingHorizon wh = working_horizon(state(ps, runs));
    EXPECT_DOUBLE_EQ(wh.at.t_max, 200);
    ASSERT_EQ(wh.passed.size(), 1u);
    EXPECT_DOUBLE_EQ(wh.passed[0], 100);
    EXPECT_GT(wh.drifts[0], 0.1);
    // F_flow(T) at the new horizon: called flowing by 200 only at 1.2 and 2.0, above the band.
    const Convergence c = convergence(state(ps, runs));
    EXPECT_GT(c.brackets[0].flow.F_ex, 1.04);
    // The same runs at t_max_long = 2T: the check at T says NOT converged, but 2T could not be
    // checked in turn, so the horizon does not double: the point stops at T and says why.
    const Decision unchecked = decide(state(spec_with(0.2, 50, 100, 200, Observable::ArrestByHorizon), runs));
    ASSERT_EQ(unchecked.kind, Decision::Kind::Stop);
    EXPECT_LT(unchecked.update.F_ex, 1.0);
    EXPECT_NE(unchecked.update.message.find("NOT converged"), std::string::npos) << unchecked.update.message;
    EXPECT_NE(unchecked.update.message.find("the horizon doubles only to one it can check, 4T within t_max_long 200"),
              std::string::npos)
        << unchecked.update.message;
    // The same runs at t_max_long = T: no check can be made, the point stays at T and stops there.
    const Decision fixed = decide(state(spec_with(0.2, 50, 100, 100, Observable::ArrestByHorizon), runs));
    ASSERT_EQ(fixed.kind, Decision::Kind::Stop);
    EXPECT_LT(fixed.update.F_ex, 1.0);
    EXPECT_NE(fixed.update.message.find("convergence not checked (t_max_long < 2T)"), std::string::npos)
        << fixed.update.message;
}

// The horizon issue's premise, a fixed T, failed at L = 50 (F_arr(300) +3.2% by 600 at a 3%
// tolerance). Here F_arr(100) meets a 5% tolerance, the runs near its step all arrest between
// 100 and 200, and the step at 200 moves by far more than 2.5%: the point now measures at 200.
// The runs not arrested by 100 that were not continued are censored at 200: the step there is
// seen between the last arrested run and the first flowing call, too wide for the tolerance, so
// new runs go to 200. Those censored runs still count in the point's runs and CPU, and their
// seeds are not used again. The same runs stored as a complete point (the rule before stopped it
// NOT converged) reopen it, and its study.
TEST(PointHorizon, ADriftOfMoreThanHalfTheToleranceDoublesTheHorizonAndNewRunsGoThere) {
    const PointSpec ps = spec_with(0.05, 50, 100, 400, Observable::ArrestByHorizon);
    std::vector<SeenRun> runs;
    std::int64_t id = 1;
    add_done(runs, id, {0.5, 0.8, 0.85, 0.9, 0.92, 0.93, 0.94, 0.95}, Outcome::Arrested);
    add_done(runs, id, {0.96, 0.97, 0.98, 0.99, 1.0, 1.01, 1.02, 1.05, 1.1, 1.15}, Outcome::Undecided, 100);
    add_done(runs, id, {1.3, 2.0}, Outcome::Flowing);
    const Decision first = decide(state(ps, runs));
    ASSERT_EQ(first.kind, Decision::Kind::Round) << first.update.message;
    ASSERT_TRUE(first.new_runs.empty()) << first.update.F_ex << " [" << first.update.lo << ", " << first.update.hi << "]";
    ASSERT_FALSE(first.continued.empty());
    ASSERT_LT(first.continued.size(), 10u);  // not every undecided run: some stay censored at 200
    for (const auto& [rid, T] : first.continued) {
        EXPECT_DOUBLE_EQ(T, 200);
        SeenRun& r = runs[static_cast<std::size_t>(rid - 1)];
        r.fate.outcome = Outcome::Arrested;
        r.fate.t_decided = 150;
        r.fate.horizon = 200;
        r.fate.second = Outcome::Arrested;  // the second opinion calls every run as the primary does
        r.fate.second_t_decided = 150;
    }
    const Decision d = decide(state(ps, runs));
    ASSERT_EQ(d.kind, Decision::Kind::Round) << d.update.message;
    EXPECT_TRUE(d.continued.empty());
    ASSERT_FALSE(d.new_runs.empty());
    EXPECT_DOUBLE_EQ(d.new_runs_horizon, 200);
    EXPECT_GT(d.update.F_ex, first.update.F_ex);  // F_arr only rises with T
    EXPECT_EQ(d.update.runs, static_cast<int>(runs.size()));
    EXPECT_DOUBLE_EQ(d.update.cpu_s, static_cast<double>(runs.size()));  // 1 CPU s each
    // The second opinion, calling every run as the primary does, sees the same runs at 200 (the
    // censored ones left out of both) and so the same step.
    EXPECT_EQ(d.update.disagreeing, 0);
    EXPECT_DOUBLE_EQ(d.update.F_ex_rho, d.update.F_ex);
    for (const Proposal& q : d.new_runs)
        for (const SeenRun& r : runs) EXPECT_NE(q.seed, r.fate.seed) << "a censored run's seed used again";
    const WorkingHorizon wh = working_horizon(state(ps, runs));
    EXPECT_DOUBLE_EQ(wh.at.t_max, 200);
    EXPECT_EQ(wh.censored, 10 - static_cast<int>(first.continued.size()));
    ASSERT_EQ(wh.drifts.size(), 1u);
    EXPECT_GT(wh.drifts[0], 0.025);
    // The run requests carry the horizon.
    for (const RunRequest& q : change_of(d, ps, "test").new_runs) EXPECT_DOUBLE_EQ(q.horizon, 200);
    // Stored complete by the rule before: worth reopening, and the decision reopens the study.
    const PointState stored = state(ps, runs, WorkStatus::Complete);
    EXPECT_TRUE(worth_reopening(stored));
    const Decision reopened = decide(stored);
    EXPECT_NE(reopened.reopen_study.find("horizon doubled"), std::string::npos) << reopened.reopen_study;
    // A converged complete point is not (the first test's band watched through 2T: no drift).
    EXPECT_FALSE(worth_reopening(state(spec_with(0.2, 50, 100, 400, Observable::ArrestByHorizon), undecided_band(200),
                                       WorkStatus::Complete)));
}

// A check in flight holds the horizon where it is. The band's runs all arrest between 100 and
// 200 (the point measures at 200, as in the test above); one more run, not arrested by 200, is
// being continued from 200 to 400 (queued again, what it was at 200 known). The point waits at
// 200 and its headline stays F_arr(200): the rule before read any run in flight as "no horizon
// known", and went back to F_arr(100) for as long as the check ran.
TEST(PointHorizon, ACheckInFlightHoldsTheHorizonWhereItIs) {
    const PointSpec ps = spec_with(0.2, 50, 100, 400, Observable::ArrestByHorizon);
    std::vector<SeenRun> runs = undecided_band(200);
    for (SeenRun& r : runs)
        if (r.fate.outcome == Outcome::Undecided) {
            r.fate.outcome = Outcome::Arrested;
            r.fate.t_decided = 150;
        }
    SeenRun going_on = done(20, 1.1, 999, Outcome::Undecided, 200);
    going_on.status = RunStatus::Queued;
    going_on.earlier = true;
    runs.push_back(going_on);
    const WorkingHorizon wh = working_horizon(state(ps, runs));
    EXPECT_DOUBLE_EQ(wh.at.t_max, 200);
    ASSERT_EQ(wh.passed.size(), 1u);
    const Decision waiting = decide(state(ps, runs));
    EXPECT_EQ(waiting.kind, Decision::Kind::Wait);
    EXPECT_GT(waiting.update.F_ex, 1.04) << "the headline is F_arr(200) while the check runs";
    EXPECT_EQ(waiting.update.runs, static_cast<int>(runs.size()));
}

// Converged means F_arr moved by at most half the tolerance from T to 2T. Only the run at
// F = 1.0 arrests between T and 2T: F_arr(2T) stays inside F_arr(T)'s wide interval (nine runs:
// the rule before called this converged) but the step moves by more than half of a 4% tolerance.
TEST(PointHorizon, ConvergedMeansADriftOfAtMostHalfTheToleranceNotInsideTheInterval) {
    const PointSpec ps = spec_with(0.04, 50, 100, 400, Observable::ArrestByHorizon);
    std::vector<SeenRun> runs = undecided_band(200);
    const Convergence still = convergence(state(ps, runs));
    ASSERT_TRUE(still.checked);
    EXPECT_DOUBLE_EQ(still.drift, 0.0);  // nothing arrested between T and 2T: the same step
    EXPECT_TRUE(still.converged);
    for (SeenRun& r : runs)
        if (r.fate.outcome == Outcome::Undecided && r.fate.F == 1.0) {
            r.fate.outcome = Outcome::Arrested;
            r.fate.t_decided = 150;
        }
    const Convergence c = convergence(state(ps, runs));
    ASSERT_TRUE(c.checked);
    const Estimate& at_T = c.brackets[0].arrest;
    const Estimate& at_2T = c.brackets[1].arrest;
    ASSERT_GE(at_2T.F_ex, at_T.lo);  // inside F_arr(T)'s interval ...
    ASSERT_LE(at_2T.F_ex, at_T.hi);
    EXPECT_DOUBLE_EQ(c.drift, at_2T.F_ex / at_T.F_ex - 1);
    EXPECT_DOUBLE_EQ(c.drift_allowed, 0.02);
    EXPECT_GT(c.drift, 0.02);  // ... but moved by more than half the tolerance
    EXPECT_FALSE(c.converged);
}

// The drift compares the same runs at both horizons. Two runs above the step were not arrested
// by T and not continued (outside F_arr(T)'s interval): censored at 2T. No run arrested between T
// and 2T, so watching longer changed nothing: drift 0, converged. Read against F_arr(T) of every
// run (the rule before), losing those two runs moved F_arr(2T) by itself.
TEST(PointHorizon, TheDriftIsMadeOnlyByRunsArrestedBetweenTAndTwiceT) {
    const PointSpec ps = spec_with(0.04, 50, 100, 400, Observable::ArrestByHorizon);
    std::vector<SeenRun> runs = undecided_band(200);
    runs.push_back(done(20, 1.6, 500, Outcome::Undecided, 100));
    runs.push_back(done(21, 1.8, 501, Outcome::Undecided, 100));
    const Convergence c = convergence(state(ps, runs));
    ASSERT_TRUE(c.checked);
    const Estimate& at_T = c.brackets[0].arrest;
    const Estimate& at_2T = c.brackets[1].arrest;
    ASSERT_LT(at_T.hi, 1.6) << "the two runs lie outside the interval: not near the step";
    ASSERT_EQ(c.brackets[1].censored, 2);
    ASSERT_GT(std::fabs(at_2T.F_ex / at_T.F_ex - 1), 1e-6) << "the rule before saw a drift";
    EXPECT_DOUBLE_EQ(c.drift, 0.0);
    EXPECT_DOUBLE_EQ(c.F_arr_T_same_runs, at_2T.F_ex) << "the reference the drift names: F_arr(T) without the two";
    EXPECT_NE(c.F_arr_T_same_runs, at_T.F_ex);
    EXPECT_TRUE(c.converged);
}

// F_arr(2T) needs a run on the step's upper side at 2T. No run is ever called flowing here (as
// at L = 60, h = 3, where the beds above the step stay undecided): arrested up to 0.95, not
// arrested by T at 1.0-1.04 (inside F_arr(T)'s interval) and at 1.2 and 2.0 (outside it). The
// three inside arrest between T and 2T: nothing seen at 2T is left above the step. The rule
// before stopped there, "convergence not checked", at F_arr(T) below 1.0 though F_arr(2T) lies
// above 1.04; now the lowest run above the interval, 1.2, goes to 2T too, alone; then 2.0 if 1.2
// arrests as well; and once one is not arrested by 2T the check is made, and here it fails (the
// step moved from below 1.0 to above 1.04: more than half of a 20% tolerance), so the horizon
// doubles.
TEST(PointHorizon, WithEveryRunSeenAtTwiceTArrestedTheNextRunAboveGoesThereToo) {
    const PointSpec ps = spec_with(0.2, 50, 100, 400, Observable::ArrestByHorizon);
    std::vector<SeenRun> runs;
    std::int64_t id = 1;
    add_done(runs, id, {0.5, 0.8, 0.9, 0.95}, Outcome::Arrested);
    add_done(runs, id, {1.0, 1.02, 1.04}, Outcome::Undecided, 100);  // ids 5 to 7
    add_done(runs, id, {1.2, 2.0}, Outcome::Undecided, 100);         // ids 8 and 9
    const Decision first = decide(state(ps, runs));
    ASSERT_EQ(first.kind, Decision::Kind::Round);
    ASSERT_EQ(first.continued.size(), 3u) << "the three inside F_arr(T)'s interval";
    for (const auto& [rid, T] : first.continued) {
        EXPECT_GE(rid, 5);
        EXPECT_LE(rid, 7);
        EXPECT_DOUBLE_EQ(T, 200);
    }
    const double F_arr_T = first.update.F_ex;
    ASSERT_LT(F_arr_T, 1.0);
    // Back from 200, all three arrested by 150.
    for (SeenRun& r : runs)
        if (r.id >= 5 && r.id <= 7) {
            r.fate.outcome = Outcome::Arrested;
            r.fate.t_decided = r.fate.t_end = 150;
            r.fate.horizon = 200;
        }
    const Decision second = decide(state(ps, runs));
    ASSERT_EQ(second.kind, Decision::Kind::Round) << second.update.message;
    ASSERT_EQ(second.continued.size(), 1u);
    EXPECT_EQ(second.continued[0].first, 8) << "the lowest run above the interval";
    EXPECT_DOUBLE_EQ(second.continued[0].second, 200);
    EXPECT_TRUE(second.new_runs.empty());
    EXPECT_FALSE(convergence(state(ps, runs)).checked);
    // Stored complete by the rule before: worth reopening.
    EXPECT_TRUE(worth_reopening(state(ps, runs, WorkStatus::Complete)));
    // 1.2 arrests by 200 too: 2.0 goes next.
    runs[7].fate.outcome = Outcome::Arrested;
    runs[7].fate.t_decided = runs[7].fate.t_end = 180;
    runs[7].fate.horizon = 200;
    const Decision third = decide(state(ps, runs));
    ASSERT_EQ(third.continued.size(), 1u);
    EXPECT_EQ(third.continued[0].first, 9);
    // 1.2 not arrested by 200 instead: the check is made, with the step at 2T above 1.04.
    runs[7].fate.outcome = Outcome::Undecided;
    runs[7].fate.t_decided = 0;
    runs[7].fate.t_end = 200;
    const WorkingHorizon wh = working_horizon(state(ps, runs));
    EXPECT_DOUBLE_EQ(wh.at.t_max, 200);
    ASSERT_EQ(wh.drifts.size(), 1u);
    EXPECT_GT(wh.drifts[0], 0.1);
    const Decision fourth = decide(state(ps, runs));
    EXPECT_GT(fourth.update.F_ex, 1.04) << "F_arr(200): between 1.04 (arrested) and 1.2 (not)";
    EXPECT_LT(fourth.update.F_ex, 1.2);
}

// While the convergence check runs, the runs continued past T are queued again; what they were
// at T (not arrested) is still known, so the point's estimate at T does not change meanwhile.
TEST(PointHorizon, TheEstimateAtTStaysWhileTheNearStepRunsGoOnToTwiceT) {
    const PointSpec ps = spec_with(0.2, 50, 100, 400, Observable::ArrestByHorizon);
    const Decision before = decide(state(ps, undecided_band(100)));
    std::vector<SeenRun> runs = undecided_band(100);
    for (SeenRun& r : runs)
        if (r.fate.outcome == Outcome::Undecided) {
            r.status = RunStatus::Queued;  // continued to 200: back in the queue
            r.earlier = true;              // what it was at 100 (undecided there)
        }
    const Decision during = decide(state(ps, runs));
    EXPECT_EQ(during.kind, Decision::Kind::Wait);
    EXPECT_DOUBLE_EQ(during.update.F_ex, before.update.F_ex);
    EXPECT_DOUBLE_EQ(during.update.lo, before.update.lo);
    EXPECT_DOUBLE_EQ(during.update.hi, before.update.hi);
    EXPECT_EQ(during.update.runs, before.update.runs);
}

TEST(States, EveryStatusRoundTripsAndUnknownOnesAreRefused) {
    for (WorkStatus s : {WorkStatus::Queued, WorkStatus::Running, WorkStatus::Complete, WorkStatus::Failed,
                         WorkStatus::Canceled})
        EXPECT_EQ(parse_work_status(to_string(s)), s);
    for (RunStatus s : {RunStatus::Queued, RunStatus::Running, RunStatus::Done, RunStatus::Failed, RunStatus::Canceled})
        EXPECT_EQ(parse_run_status(to_string(s)), s);
    EXPECT_THROW(parse_work_status("done"), StateError);  // a run's word, not a point's
    EXPECT_THROW(parse_run_status("complete"), StateError);
    EXPECT_THROW(parse_run_status(""), StateError);
}

}  // namespace
}  // namespace wetsweep

#include <nlohmann/json.hpp>
namespace wetsweep {
namespace {
TEST(States, AStateInJsonIsItsWordNeverANumber) {
    const nlohmann::json j = {{"s", WorkStatus::Canceled}, {"r", RunStatus::Done}, {"o", Outcome::Arrested}};
    EXPECT_EQ(j.dump(), R"({"o":"arrested","r":"done","s":"canceled"})");
}
}  // namespace
}  // namespace wetsweep
