// F_ex against observation time, from the runs' fates and decision times (issue 15, item 5),
// what the daemon needs to decide whether an undecided run is worth continuing, and the one
// call a point's decision makes into measure/ (assess, at the end).
//
// A run watched to its horizon (the t_max it last ran to) has at an observation time T:
//   - its verdict, when it was decided at t_decided <= T (a call is final in the criterion: a
//     run called flowing at t_d is flowing at every T >= t_d; only undecided runs are ever
//     continued, so a decided run's verdict is its fate at every later horizon);
//   - no verdict (undecided at T), when it was watched through T without one;
//   - nothing (censored), when its horizon ended before T without a verdict. A censored run is
//     left out, never counted as arrested (nor as undecided: nobody watched it at T).
// F_ex(T) is the estimator's posterior (orchestrator/measure/estimator.hpp) on the fates at T.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "orchestrator/measure/estimator.hpp"

namespace wetsweep {

struct RunFate {
    double F = 0;
    std::uint64_t seed = 0;
    Outcome outcome = Outcome::Undecided;  // its verdict at its horizon
    double t_decided = 0;                  // when it was decided (decided runs)
    double horizon = 0;                    // how long it was watched
    double events = 0, t_end = 0, cpu_s = 0;
    // The second opinion (the rho rule) at the same horizon: none when the run has none.
    std::optional<Outcome> second;
    double second_t_decided = 0;  // when it made its call (a call)
};

enum class FateAt { Flowing, Arrested, Undecided, Censored };
FateAt fate_at(const RunFate& r, double T);

// The horizons F_ex(T) is reported at: t_max, 2 t_max, 4 t_max, those up to t_max_long (a point
// that may not continue its runs has only t_max: beyond it every fate but a call is censored, so
// further rows would only repeat the calls), and t_max_long itself when it falls between.
std::vector<double> report_horizons(double t_max, double t_max_long);

struct HorizonEstimate {
    double T = 0;
    Estimate e;        // on the fates at T (e.undecided: watched through T without a verdict)
    int censored = 0;  // left out: watched less than T, no verdict
};
std::vector<HorizonEstimate> fex_by_horizon(const EstimatorSettings& settings, const std::vector<RunFate>& runs,
                                            const std::vector<double>& horizons);

// ## The arrest threshold at a horizon (protocol.observable "arrest_by_horizon")
// Whether a run has been called arrested by T is a yes or no known for every run watched
// through T (or called before it): a run called flowing, or still undecided at T, is "not
// arrested by T". P(arrested by T | F) steps down at F_arr(T): the estimator's step on these
// trials (Arrest witness: arrested by T -> Arrested, otherwise -> Flowing). An arrest call is
// final (the long-run validation: no arrested bed flowed again), so a run arrested by T is
// arrested by every later horizon and F_arr(T) can only rise with T; it approaches F_ex from
// below. Called flowing by T (Flow witness: flowing by T -> Flowing, otherwise -> Arrested)
// steps at F_flow(T), which can only fall with T and approaches F_ex from above. A run watched
// less than T without a call is censored at T: left out of both.
enum class Witness { Arrest, Flow };
std::vector<Trial> trials_by_horizon(const std::vector<RunFate>& runs, double T, Witness w, int* censored = nullptr);

struct ThresholdBracket {
    double T = 0;
    Estimate arrest;   // F_arr(T)
    Estimate flow;     // F_flow(T)
    int censored = 0;  // left out of both
    int arrested = 0, flowing = 0, neither = 0;  // called arrested, called flowing, neither by T
};
std::vector<ThresholdBracket> brackets_by_horizon(const EstimatorSettings& settings, const std::vector<RunFate>& runs,
                                                  const std::vector<double>& horizons);

// Runs within a relative distance `near` of F_ex undecided at T1 and watched through T2, and of
// those the ones called arrested by T2 (a flowing call is final, so only undecided runs count).
struct LateArrests {
    double T1 = 0, T2 = 0;
    int not_arrested = 0, arrested = 0;
};
LateArrests late_arrests(const std::vector<RunFate>& runs, double F_ex, double near, double T1, double T2);

// The chance that a run undecided at T is decided by 2 T, learned from the point's runs: over
// the doublings (T/2, T], T = t_max 2^j, the runs undecided at T/2 and watched through T, and
// of those the ones decided in it, pooled, with one decided and one undecided run of prior
// weight ((d + 1) / (n + 2)): the decision rate of late calls is scale-free enough in time for
// a doubling to tell about the next one, and every continuation adds to it.
double doubling_decide_probability(const std::vector<RunFate>& runs, double t_max);
// The same for a continuation from T1 to T2 (T2 / T1 doublings).
double decide_probability(double per_doubling, double T1, double T2);

// Fraction of runs not yet called arrested against t at one amplitude (Kaplan-Meier: an arrest
// call at t_decided is an event; an undecided run leaves the count at its horizon; a flowing
// call never does). Points (t, S) of the step function from (0, 1), ending at the last horizon.
// at_risk beside them: the runs still watched and not yet called arrested (at a drop, the
// first of its two points counts the run arrested there, the second no longer does); the
// censoring marks (censored_t, censored_S): where an undecided run left the count.
struct SurvivalCurve {
    double F = 0;
    int runs = 0;
    std::vector<double> t, S;
    std::vector<int> at_risk;
    std::vector<double> censored_t, censored_S;
};
std::vector<SurvivalCurve> survival_curves(const std::vector<RunFate>& runs);

// ## A point's runs, assessed in one call
// What a point measures (protocol.observable; orchestrator/point/README.md, "The observable").
//   ArrestByHorizon: F_arr(T), the step of "called arrested by the horizon T = t_max" in F; every
//     run is decided at min(t_arrest, T), and no run is left undecided. A spec's default.
//   Verdict: F_ex from the runs' verdicts, flowing or arrested; a run undecided at t_max tells
//     nothing and may be continued (max_undecided_share). Every point stored before the key.
enum class Observable { Verdict, ArrestByHorizon };

// How a point is measured: the estimator's settings and the point's seed (its runs' seeds derive
// from it), what it measures, its horizon T = t_max and the longest one a run may be continued
// to, and how many runs a round has.
struct PointProtocol {
    EstimatorSettings estimator;
    std::uint64_t seed = 0;
    Observable observable = Observable::Verdict;
    double t_max = 0, t_max_long = 0;
    int batch = 1;
};

// F_arr's convergence at a point measured by ArrestByHorizon: F_arr and F_flow at T, 2 T, 4 T
// (as far as t_max_long goes); checked once 2 T is within t_max_long and every run near the step
// was watched through 2 T. drift = F_arr(2 T) / F_arr(T) - 1 on the same runs read at two
// horizons: those censored at 2 T are left out at T too, so a drift is made only by runs arrested
// between T and 2 T (with none, it is 0).
// Converged when |drift| is at most half the tolerance: a doubling of T then moves F_arr by less
// than half the interval's stated half-width. (Inside F_arr(T)'s interval, the rule before, lets
// a drift as large as the tolerance itself pass: the 1% drift seen at L = 10 and 40 at a 3%
// tolerance could not have failed it.)
struct Convergence {
    std::vector<ThresholdBracket> brackets;
    bool checked = false, converged = false;
    double drift = 0;          // when checked
    double F_arr_T_same_runs = 0;  // when checked: F_arr(T) of the runs read at 2T, the drift's reference
    double drift_allowed = 0;  // half the tolerance
};
Convergence convergence(const PointProtocol& p, const std::vector<RunFate>& done);

// ## The horizon a point measures at (ArrestByHorizon)
// A point starts at T = t_max. Once F_arr(T) has met the tolerance and its check at 2 T says NOT
// converged, the point's horizon doubles: it measures F_arr(2 T) from then on (new runs run to
// 2 T, the runs near the new step go on to 4 T for the next check), while 2 T is within
// t_max_long. Why: at L = 50, F_arr(300) rose by 3.2% by t = 600 at a 3% tolerance (docs/journal.md,
// 2026-12-24); the time a flow needs to show itself grows with L (about like L^2), so a fixed T
// serves small beds and biases large ones low. The check measures that time instead of a guessed
// power of L, and F_arr(T) only rises with T, so each doubling moves the answer towards F_ex.
// The horizon doubles only to one the point can check in turn (4 T within t_max_long: with the
// default t_max_long = 4 t_max, once). At 2 T, a run not arrested by T and not continued (it lay
// outside F_arr(T)'s interval) is censored: left out of the step (nobody watched it to 2 T), but
// counted in the run cap and the CPU budget, and its seed is not used again. Each check is judged
// on every run the point has, those at 2 T too: the drift measured on more runs is the better
// measurement, so a point whose runs at 2 T bring the drift at T within half the tolerance stops
// at T, converged, like a point that never doubled (at L = 50 the drift from 300 to 600 was +3.2%
// on the first runs read at 600 and +1.15% once four more had run there; both read against F_arr(T)
// of every run, before the drift was paired: on the same runs it is +1.1%). A check in flight
// (runs being continued from T) holds the horizon at T until they are back. A pure function of
// the runs: a daemon resumed, or a store imported elsewhere, finds the same.
struct WorkingHorizon {
    PointProtocol at;                        // the protocol at the working horizon (t_max), its
                                             // run cap and budget less what the censored runs took
    std::vector<double> passed, drifts;      // each horizon left behind (t_max first) and its drift
    std::vector<std::uint64_t> unseen_seeds; // the censored runs' seeds
    int censored = 0;
    double censored_cpu_s = 0;
};
WorkingHorizon working_horizon(const PointProtocol& p, const std::vector<RunFate>& done,
                               const std::vector<RunFate>& continuing);
// The runs F_arr(2 T) needs (indices into done, in canonical order): not arrested by T and not
// called flowing (a call is final), inside F_arr(T)'s 95% interval, not yet watched through 2 T;
// once those are watched, if every run seen at 2 T is arrested (no upper side), the lowest run
// above the interval not arrested by T and not watched through 2 T, alone.
std::vector<std::size_t> near_step(const PointProtocol& p, const std::vector<RunFate>& done, const Estimate& at_T);

// The trials the estimator sees at a point: the done runs at its horizon in canonical order
// (F, seed), whatever order they finished in; for ArrestByHorizon "arrested by T" or not, with
// the runs being continued past T (the convergence check) as they were at T.
std::vector<Trial> point_trials(const PointProtocol& p, const std::vector<RunFate>& done,
                                const std::vector<RunFate>& continuing);

// Everything a decision about a point needs from its runs, at its working horizon (ArrestByHorizon).
// done: its done runs, in its order;
// continuing: the runs queued or running again to a longer horizon, as at the last one they
// reached. next_step: the point may move on (its decision says so: no run open or failed,
// nothing to wait for), so the round's plan, and for a done F_arr(T) the runs near its step and
// the convergence, are worked out too.
struct Assessment {
    std::vector<Trial> trials;  // point_trials
    Estimate estimate;          // the primary rule's, on the trials
    Estimate second;            // the second opinion's, on the same observable (it only reports)
    bool second_called = false; // some run has a call of the second opinion
    int disagreeing = 0;        // done runs the two rules see differently
    // Verdict: the done runs undecided short of t_max_long (canonical order), each as the
    // estimator's option (the chance of a verdict by its next horizon, twice the last and at most
    // t_max_long, and the events that costs at the run's own rate); option_runs[i]: the index
    // into done of options[i] and that next horizon.
    std::vector<ContinuationOption> options;
    std::vector<std::pair<std::size_t, double>> option_runs;
    RoundPlan plan;                      // the estimate's; next_step and not done: the round (plan_round)
    std::vector<std::size_t> near_step;  // next_step, ArrestByHorizon and done: as near_step()
    Convergence convergence;             // the same: as convergence()
    WorkingHorizon horizon;              // ArrestByHorizon: where the point measures (Verdict: p itself)
};
Assessment assess(const PointProtocol& p, const std::vector<RunFate>& done, const std::vector<RunFate>& continuing,
                  bool next_step);

}  // namespace wetsweep
