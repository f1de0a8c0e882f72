// A point's life in one place: its state as data and one pure decision on it.
//
// The daemon reads a point once (its row, its settings, its runs as the point sees them at the
// horizon it watches each to), calls decide(), and applies the Decision in one transaction. No
// rule about when a point waits, fails, stops, continues a run or asks for new ones lives
// anywhere else: this file and the estimator it calls (orchestrator/measure/estimator.hpp) hold
// them all, and orchestrator/point/README.md says which rule is where. Everything here is a
// pure function of its arguments (no store, no clock), so a resumed daemon decides exactly what
// an uninterrupted one would, and the rules are tested without a store
// (tests/service/service_point_test.cpp).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "orchestrator/measure/estimator.hpp"
#include "orchestrator/measure/horizons.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/states.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep {

// One run as the point sees it. A done run is its fate at the horizon the point watches it to
// (a run continued further for another point is, for this one, what it was then), with the rho
// rule's verdict at that horizon beside it.
struct SeenRun {
    std::int64_t id = 0;
    RunStatus status = RunStatus::Queued;
    RunFate fate;                           // done runs: as the point sees it (F and seed always)
    std::optional<Outcome> rho;             // done runs with a second opinion
    double rho_t_decided = 0;               // when the rho rule called it (a call)
    std::string failure;                    // failed runs: why
    // A run being continued to a longer horizon: fate holds what it was at the last horizon it
    // reached, which a point measuring "arrested by T" still knows at T while the run goes on.
    bool earlier = false;
};

struct PointState {
    std::int64_t id = 0, study_id = 0;
    WorkStatus status = WorkStatus::Queued;
    int round = 0;
    PointSpec spec;
    std::vector<SeenRun> runs;  // in the store's order (the decision sorts what it needs)
};

// The state from stored rows (the one place a RunRow becomes what a point sees).
PointState point_state(const PointRow& row, const PointSpec& spec, const std::vector<RunRow>& runs);

// What to do with a point.
//   Wait:  runs are still to come (or it is a study-prior pilot waiting for the others); the
//          estimate is recorded.
//   Fail:  a run failed (failed_run), or the estimator proposed nothing although not done.
//   Stop:  the point is complete (update.stop_reason says why, update.message more).
//   Round: continue `continued` runs to longer horizons and add `new_runs`; a complete point
//          reopened by the undecided-share rule reopens its study too (reopen_study).
struct Decision {
    enum class Kind { Wait, Fail, Stop, Round };
    Kind kind = Kind::Wait;
    PointUpdate update;                  // the estimate and status to store, whatever the kind
    Estimate estimate;                   // the primary's estimate (for the log)
    std::int64_t failed_run = 0;         // Fail because of this run (0: the estimator)
    std::vector<std::pair<std::int64_t, double>> continued;  // (run id, new horizon)
    std::vector<Proposal> new_runs;
    std::string reopen_study;            // non-empty: reopen the study, with this reason
    // The study's width prior may be frozen now (protocol.w_prior "study"): this point is a
    // pilot or has finished (study_prior.hpp decides whether every point is ready).
    bool study_prior_may_freeze = false;
};

Decision decide(const PointState& point);

// What the store writes for a decision (Store::apply, one transaction): the update, the runs
// watched further, the new runs as requests keyed for engine_version.
PointChange change_of(const Decision& d, const PointSpec& spec, const std::string& engine_version);

// The trials the estimator sees: the done runs at the point's horizon, in canonical order
// (F, seed), whatever order they finished in; for Observable::ArrestByHorizon, "arrested by
// T = t_max" or not (orchestrator/measure/horizons.hpp, trials_by_horizon).
std::vector<Trial> seen_trials(const PointState& point);

// A finished point that the stop rule of today would not have stopped (one stored before
// max_undecided_share, with too many undecided runs): worth a look at a daemon's start.
bool worth_reopening(const PointSpec& spec, const PointRow& row);

// The runs to store for a round's new amplitudes: the point's scene at each (F, seed), keyed by
// what determines its result.
std::vector<RunRequest> run_requests(const PointSpec& spec, const std::vector<Proposal>& new_runs,
                                     const std::string& engine_version);

// The arrest threshold's convergence at a point measured by ArrestByHorizon: F_arr and F_flow at
// T and 2 T, and whether F_arr(2 T) lies inside F_arr(T)'s 95% interval (checked: 2 T within
// t_max_long and the runs near the step watched through 2 T).
struct Convergence {
    std::vector<ThresholdBracket> brackets;  // at T, 2 T, 4 T as far as t_max_long goes
    bool checked = false, converged = false;
};
Convergence convergence(const PointState& point);
Convergence convergence(const PointSpec& spec, const std::vector<RunFate>& fates);  // the same, on fates
// The done runs' fates, in the point's order.
std::vector<RunFate> done_fates(const PointState& point);

// A point that can serve the others as a pilot of the study's width prior.
bool is_pilot(const Estimate& e);

}  // namespace wetsweep
