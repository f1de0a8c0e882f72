// A point's life in one place: one pure decision on its state (point_state.hpp).
//
// The daemon reads a point once (its row, its settings, its runs as the point sees them at the
// horizon it watches each to), calls decide(), and applies the Decision in one transaction. No
// rule about when a point waits, fails, stops, continues a run or asks for new ones lives
// anywhere else: this file holds them, and what it needs to know from the runs it asks measure/
// in one call (assess, orchestrator/measure/horizons.hpp: the estimate, the second opinion, the
// continuations' worth, the next round, the convergence at 2 T); orchestrator/point/README.md
// says which rule is where. Everything here is a pure function of its arguments (no store, no
// clock), so a resumed daemon decides exactly what an uninterrupted one would, and the rules are
// tested without a store (tests/service/service_point_test.cpp).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "orchestrator/measure/estimator.hpp"
#include "orchestrator/measure/horizons.hpp"
#include "orchestrator/point/point_state.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/states.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep {

// What to do with a point.
//   Wait:  runs are still to come (or it is a width-prior pilot waiting for the others, or a
//          point waiting for its study's location prior); the estimate is recorded.
//   Fail:  a run failed (failed_run), or the estimator proposed nothing although not done.
//   Stop:  the point is complete (update.stop_reason says why, update.message more).
//   Round: continue `continued` runs to longer horizons and add `new_runs` (or, for a point with
//          no run yet, take its finished twin's runs: adopt_runs_of); a complete point
//          reopened by the undecided-share rule reopens its study too (reopen_study).
struct Decision {
    enum class Kind { Wait, Fail, Stop, Round };
    Kind kind = Kind::Wait;
    PointUpdate update;                  // the estimate and status to store, whatever the kind
    Estimate estimate;                   // the primary's estimate (for the log)
    std::int64_t failed_run = 0;         // Fail because of this run (0: the estimator)
    std::vector<std::pair<std::int64_t, double>> continued;  // (run id, new horizon)
    std::vector<Proposal> new_runs;
    // > 0: a Round that links this point's twin's runs (PointState::twin) to it, in their rounds
    // and at their horizons, instead of asking for runs; the point decides on them next.
    std::int64_t adopt_runs_of = 0;
    std::string runs_from;               // then: which point that is, kept in the point's settings
    double new_runs_horizon = 0;         // > 0: the new runs go to this horizon, not their scene's t_max
    std::string reopen_study;            // non-empty: reopen the study, with this reason
    // The study's priors may be frozen now (protocol.w_prior or location_prior "study"): this
    // point is a width pilot or has finished, or a location pilot has finished (study_prior.hpp
    // decides whether every point is ready).
    bool study_prior_may_freeze = false;
};

Decision decide(const PointState& point);

// What the store writes for a decision (Store::apply, one transaction): the update, the runs
// watched further, the new runs as requests keyed for engine_version.
PointChange change_of(const Decision& d, const PointSpec& spec, const std::string& engine_version);

// The trials the estimator sees (orchestrator/measure/horizons.hpp, point_trials).
std::vector<Trial> seen_trials(const PointState& point);

// A complete point that the rules of today would not have stopped: one stored before
// max_undecided_share with too many undecided runs, or one measured by arrested by T whose check
// said NOT converged before its horizon could double. Worth a look at a daemon's start.
bool worth_reopening(const PointState& point);

// The runs to store for a round's new amplitudes: the point's scene at each (F, seed), keyed by
// what determines its result; horizon > 0: run to it (the scene's t_max), watched to it.
std::vector<RunRequest> run_requests(const PointSpec& spec, const std::vector<Proposal>& new_runs,
                                     const std::string& engine_version, double horizon = 0);

// Where a point measured by ArrestByHorizon measures (horizons.hpp, working_horizon), and F_arr's
// convergence there (horizons.hpp, convergence), on its done runs.
WorkingHorizon working_horizon(const PointState& point);
WorkingHorizon working_horizon(const PointSpec& spec, const std::vector<RunRow>& runs);  // the point's runs
Convergence convergence(const PointState& point);

// Two points whose runs are interchangeable: the same scene (box, forcing, engine settings,
// t_max) and point seed, so the same seeds give the same runs, judged the same way
// (early_stop), seen through the same observable and allowed the same longest horizon. Their
// tolerances, budgets and priors may differ: those decide how many runs a point wants, not what
// a run is.
bool same_measurement(const PointSpec& a, const PointSpec& b);

// A point that can serve the others as a pilot of the study's width prior.
bool is_pilot(const Estimate& e);
// A point that starts from its study's location prior and has not got it yet (it waits for the
// study's pilots, with no run).
bool waits_for_location_prior(const PointSpec& spec);

}  // namespace wetsweep
