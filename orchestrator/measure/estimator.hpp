// F_ex at one grid point: the smallest forcing amplitude that keeps the bed flowing.
//
// Near F_ex the outcome of one run depends on its random start, so the estimator models
// P(flow | F) as a smooth step of centre F_ex and width w with a small lapse rate, estimates
// both from every run at the point, and proposes the amplitudes that tell the most about
// F_ex. Everything here is a pure function of (settings, point seed, trials so far): a
// resumed estimate proposes exactly what an uninterrupted one would. Plain bisection is
// kept as the baseline. The engine runs themselves are someone else's job.
//
// ## Phases
// 1. Bracket. Until one decided run has flowed and one has arrested, amplitudes expand
//    geometrically (ratio bracket_factor) from F_guess: down from the smallest flowing
//    amplitude when everything so far flowed, up from the largest arrested one when
//    everything arrested, and F_guess, F_guess r, F_guess / r, F_guess r^2, ... while nothing
//    is decided yet. Runs in flight are assumed to continue the trend, so k cores expand k
//    steps at once. Both methods share this phase. With a location prior (settings.location,
//    below) the amplitudes are the rungs of a ladder around the predicted F_ex instead.
// 2. Refine, Adaptive (the default). The model:
//        P(flow | F) = lapse + (1 - 2 lapse) Phi(ln(F / F_ex) / s)
//    Phi the standard normal CDF. F_ex is the amplitude at which the bed flows with
//    probability 1/2; s = w_rel is the width of the step relative to F_ex (to first order
//    P ~ Phi((F - F_ex) / w) with w = s F_ex); lapse (fixed, settings.lapse) is the
//    probability that a run far from F_ex ends the "wrong" way (a misjudged run, a rare
//    start), so that one odd run cannot ruin the estimate. Prior: uniform in ln F_ex and in
//    ln s over [w_rel_min, w_rel_max] (or, in ln s, settings.w_prior: see below). The posterior lives on a grid of grid_F values of
//    ln F_ex times grid_w values of ln s. The F_ex range follows the data in two passes: a
//    coarse grid over all decided amplitudes (widened by a factor 1.5 each side), then a fine
//    grid over the part of it that holds all but 2e-4 of the posterior (widened again if mass
//    piles up at an edge), so 2% precision is resolved however wide the bracket was. Every
//    decided run counts, at its own amplitude (repeated amplitudes included).
//    Next amplitude (the Psi method of Kontsevich & Tyler 1999, in its "marginal" form of
//    Prins 2013: width as a nuisance parameter): among grid_candidates amplitudes spanning the
//    posterior of F_ex, the one with the largest expected information gain about F_ex
//    (entropy of the marginal posterior of ln F_ex now, minus its expected entropy after the
//    run). With k idle cores the first proposal is that one; each further one maximises the
//    expected gain averaged over the unknown outcomes of the runs in flight and of the
//    proposals before it: the posterior is split into one branch per combination of those
//    outcomes, weighted by its predictive probability (beyond max_branches the branches are
//    thinned by deterministic systematic resampling). That is the greedy maximisation of the
//    joint information of the batch: a second core gets a run that is still informative
//    whichever way the first one ends. A batch never repeats an amplitude of its own or one in
//    flight (the neighbouring candidate is as good when the posterior is narrower than the
//    step); separate calls may repeat an amplitude, with a fresh seed. The entropies are taken
//    over at most 64 bins of ln F_ex (a few fine cells each) to save logarithms.
//    Reported: F_ex = posterior median, [lo, hi] = 2.5% and 97.5% quantiles of the marginal
//    posterior of F_ex (a 95% credible interval), w_rel = posterior median of s, w = w_rel F_ex.
// 3. Refine, Bisection (the baseline, the literature's protocol). Next amplitude: the
//    midpoint of the closest pair of amplitudes with different outcomes (k cores: midpoints
//    of the largest gaps left between that pair and the runs in flight). F_ex = mean of that
//    pair, [lo, hi] = the pair itself. Bisection has no stochastic model, so [lo, hi] means
//    only "the two nearest amplitudes that ended differently". For a sharp threshold (w = 0,
//    no misjudged runs) it contains F_ex for certain. For w > 0 it is no confidence interval:
//    it shrinks onto a point that wanders within the width of the step, and its coverage of
//    the true F_ex falls far below 95% (tests/measure/orchestrator_estimator_test.cpp measures it).
//    w and w_rel are 0 for bisection (not estimated).
//
//
// ## Measured on synthetic points (tests/measure/orchestrator_estimator_test.cpp; F_ex log-uniform in
// [0.1, 5], guess 1, tolerance 0.02, defaults otherwise)
// Runs to stop / coverage of the 95% interval, 200 points each, w_rel = 0, 0.01, 0.03, 0.05,
// 0.1: adaptive 20 / 1.00, 22 / 0.99, 36 / 0.97, 62 / 0.92, 178 / 0.92; bisection stops
// after 8 runs at every width with coverage 1.00, 0.74, 0.41, 0.31, 0.13 (a lapse rate of
// 0.02 at w_rel = 0.03: adaptive 0.96, bisection 0.38 with RMS error 65%). Bisection's error
// stalls at about 0.6 w_rel; the adaptive one keeps falling (RMS 2% after 10-12 runs at
// w_rel = 0.04, 1% after ~35). Points that stop early (20-29 runs at w_rel = 0.05) are
// covered less often (~0.8) than the average: the data happened to look sharp. k = 2 cores
// need 0.50-0.55 of the rounds of k = 1, k = 4 about 0.28. A call takes about 1 ms at 40 runs,
// 3 ms at 200, 16 ms for k = 4 with 4 runs in flight at 200 runs.
//
// ## Undecided runs
// An undecided run is never counted as arrested (nor as flowing): it is left out of the
// likelihood and of the bracket, and counted in Estimate::undecided (and in runs and cpu_s:
// it used the machine). (Undecided runs tend to lie near F_ex; that hint is given up, so that
// a criterion still making up its mind can never bias the estimate.) An amplitude may be retried with fresh seeds, but once
// max_undecided_per_F runs within a relative distance undecided_radius of an amplitude came
// out undecided, no amplitude that close is proposed again (when every candidate is that
// close to such runs, the one with the fewest is taken), so the estimator never proposes the
// same F forever. Bisection treats such an amplitude as a point splitting its gap, like a run
// in flight.
//
// ## Cost-aware proposals (settings.cost_aware, the default)
// Near F_ex the runs are the slowest (a weak flow or a late arrest is called only after a long
// watch) and many end undecided at t_max, which costs a whole run and tells the likelihood
// nothing. So the adaptive score of a candidate amplitude F is
//        gain(F) * (1 - P_u(F)) / c(F)
// (expected information about ln F_ex per expected unit of cost, as cost-aware Bayesian
// optimisation does): P_u(F), the chance a run at F ends undecided, and c(F), its expected
// cost, are kernel averages over the runs already at the point (Gaussian in ln F of width
// cost_bandwidth), each shrunk towards the point's overall figure with the weight of one run,
// so an amplitude with no runs near it gets the point's mean cost and undecided fraction. The
// cost of a run is its number of physical events (Trial::events), which CPU time follows at
// one point but which, unlike CPU time, is the same whenever and wherever the run is made: a
// resumed or re-scheduled point still proposes exactly the same amplitudes. Without any
// undecided run P_u is 0, and without event counts c is 1, so the score is the plain Psi gain. The estimate itself (posterior, interval) is unchanged: this only
// moves proposals off amplitudes that keep ending undecided or that cost most per bit, which
// at a real point moves them from the middle of a band of undecided runs to its edges.
// Measured on synthetic points shaped like L = 20 (a 2.6% wide band of 90% undecided runs of
// 95 CPU s; EstimatorCost test): 26% less CPU and 60% fewer undecided runs, same coverage. The
// kernel must be narrower than the band to see it: with cost_bandwidth 0.02 there was no saving.
//
// ## Stopping (Estimate::done, stop_reason)
// "tolerance": bracketed and (hi - lo) / 2 / F_ex < tolerance; "cpu_budget": the sum of the
// trials' cpu_s reached cpu_budget_s; "max_runs": trials.size() >= max_runs (checked in this
// order). cpu_budget_s <= 0 or max_runs <= 0: no such limit. propose() counts the runs in
// flight against max_runs (it never proposes more than max_runs runs in all); the CPU budget
// can be overrun by the runs in flight, at most k - 1 runs.
//
// ## Without a bracket (bracketed = false) the estimate is a bound, never NaN:
// all decided runs flowing: lo = 0, hi = the smallest flowing amplitude, F_ex = hi /
// bracket_factor (the next amplitude to try); all arrested: lo = the largest arrested
// amplitude, hi = +infinity, F_ex = lo * bracket_factor; nothing decided: lo = 0,
// hi = +infinity, F_ex = the first amplitude to try. rel_half_width is +infinity (a JSON
// writer should store such an open bound as null).
//
// ## Determinism and seeds
// estimate() and propose() use no global state, no clock, no threads, no random numbers;
// their output depends only on their arguments, not on the order of the trials. The seed of
// the n-th run of a point (n = trials.size() + pending.size() + position in the batch) is
// splitmix64(point_seed ^ splitmix64(n)), skipping any seed already used at the point, so
// every run at a point has its own seed (repeated amplitudes get fresh seeds) and a resumed
// point proposes exactly what an uninterrupted one would.
// Trials with a non-positive or non-finite F are counted but carry no information.
#pragma once

#include "engine/hash.hpp"  // splitmix64, the mixing function of the seeds

#include <cstdint>
#include <string>
#include <vector>

#include "orchestrator/measure/outcome.hpp"

namespace wetsweep {

enum class EstimatorMethod { Adaptive, Bisection };

// The prior over ln s (s = w_rel, the relative width of the step). Flat (the default): uniform
// in ln s over [w_rel_min, w_rel_max]. Otherwise the mixture, on the same range,
//     (1 - flat_weight) N(ln s; ln_mean, ln_sd) (truncated to the range) + flat_weight uniform,
// as fit_width_prior learns it from a study's other points (orchestrator/measure/README.md).
struct WidthPrior {
    bool flat = true;
    double ln_mean = 0, ln_sd = 1, flat_weight = 1;
    int points = 0;  // how many points it was learned from (reported; the estimator ignores it)
};

// Where the step is expected (protocol.location_prior "study"): F_ex predicted at the point from
// the study's finished points by the collapse fit that applies (fits.hpp, predict_F_ex), with
// its error. Not given (the default): the bracket starts at F_guess and expands by
// bracket_factor. Given: the first bracket is a ladder around F: rungs at F e^{+-u_j} with
// u_1 = h = max(kLocationPriorSpan ln_sd, kLocationPriorMinWidths max(w_rel, w_rel_min)) (at most
// ln bracket_factor), each further rung twice as far from F as the last (a step at most
// bracket_factor): the first runs go to F and F e^{+-h}, and a step outside the ladder's first
// rungs is still found, a few runs later. Only the amplitudes of the bracket phase move: the
// posterior stays flat in ln F_ex, so a wrong prediction costs runs, never the interval.
struct LocationPrior {
    bool given = false;
    double F = 0;       // the predicted F_ex
    double ln_sd = 0;   // its error, relative (in ln F)
    double w_rel = 0;   // the step's relative width the study's points share (0: not known)
    int points = 0;     // how many points it was predicted from (reported; the estimator ignores it)
};
// The first rung's distance from the prediction: this many prediction errors, and never fewer
// than this many step widths (a bracket inside the step would tell little).
constexpr double kLocationPriorSpan = 2.0;
constexpr double kLocationPriorMinWidths = 2.0;

struct EstimatorSettings {
    EstimatorMethod method = EstimatorMethod::Adaptive;
    double F_guess = 0;       // first amplitude to try; 0: the estimator's default (1.0)
    double tolerance = 0.02;  // stop when the 95% interval's half-width / F_ex is below this
    double cpu_budget_s = 600;  // stop when the runs at the point have used this much CPU (<= 0: no limit)
    int max_runs = 200;       // hard cap on runs at the point (<= 0: no cap)

    // Bracket phase (both methods).
    double bracket_factor = 2;  // ratio of successive amplitudes until a bracket is seen (> 1)
    // Model (Adaptive).
    double lapse = 0.01;        // probability that a run far from F_ex ends the wrong way; clamped to [1e-4, 0.2]
    // Prior range of the relative width s = w / F_ex (log-uniform). A step narrower than about
    // half the tolerance cannot be told from a sharp one at that precision, and a lower floor
    // lets a run of data that happens to look sharp shrink the interval too far: with 0.002
    // the 95% interval covered the truth only ~89% of the time at s = 0.05 (0.95 with 0.01).
    double w_rel_min = 0.01;
    double w_rel_max = 0.3;
    WidthPrior w_prior;  // flat unless a study's points gave one (fit_width_prior)
    LocationPrior location;  // not given unless a study's points predicted F_ex here
    // Numerics (Adaptive). With the defaults a call takes a few ms at 100-200 runs.
    int grid_F = 200;           // fine grid: values of ln F_ex (range chosen from the data)
    int grid_w = 20;            // values of ln s over [w_rel_min, w_rel_max]
    int grid_candidates = 48;   // amplitudes scored for each proposal
    int max_branches = 16;      // outcome branches kept when scoring a batch or with runs in flight
    // Undecided runs (both methods).
    int max_undecided_per_F = 2;      // undecided runs near an amplitude before it is avoided
    double undecided_radius = 0.005;  // "near": |ln F - ln F'| at most this (relative distance)
    // Cost-aware proposals (Adaptive): score a candidate by its expected information per
    // expected cost (events), times the chance that it ends decided, both learned from the runs
    // already at the point within about cost_bandwidth (relative) of it. false: information only.
    bool cost_aware = true;
    double cost_bandwidth = 0.01;
};

struct Trial {
    double F = 0;
    std::uint64_t seed = 0;
    Outcome outcome = Outcome::Undecided;
    double cpu_s = 0;   // what it used of the machine (budget, reports); varies with the load
    double events = 0;  // its physical events: the cost model of the proposals (the same for the
                        // same scene and seed, so proposals never depend on timing)
};

struct Proposal {
    double F = 0;
    std::uint64_t seed = 0;  // the engine seed of that run
};

struct Estimate {
    bool bracketed = false;   // one arrested and one flowing amplitude seen
    double F_ex = 0;          // point estimate
    double lo = 0, hi = 0;    // 95% interval (Adaptive); the closest pair of different outcomes (Bisection)
    double w = 0;             // width of the step P(flow | F) in units of F (w_rel F_ex); 0 for Bisection
    int runs = 0, undecided = 0;
    double cpu_s = 0;
    bool done = false;        // interval narrow enough, budget or run cap spent
    std::string stop_reason;  // why done ("tolerance", "cpu_budget", "max_runs"), else ""
    // Added:
    int flowing = 0, arrested = 0;  // decided runs (runs = flowing + arrested + undecided + runs with F <= 0)
    double w_rel = 0;               // relative width s = w / F_ex, posterior median; 0 for Bisection
    double rel_half_width = 0;      // (hi - lo) / 2 / F_ex, compared with tolerance; +inf without bracket
};

// The state of knowledge at a point.
Estimate estimate(const EstimatorSettings& settings, const std::vector<Trial>& trials);

// The next k runs to start, given the finished trials and the runs still in flight
// (pending: their outcomes unknown). The first is the most informative; each further one is
// chosen as if the outcomes of those before it were known. Empty when the estimate is done.
std::vector<Proposal> propose(const EstimatorSettings& settings, std::uint64_t point_seed,
                              const std::vector<Trial>& trials, const std::vector<Proposal>& pending, int k);

// ## A prior over the width learned across a study's points (issue 15)
// The points of a study share their physics, so their steps have similar widths, while each
// point alone spends runs learning its own. The hierarchical model: ln s_j ~ N(m, tau) over the
// points j. fit_width_prior takes the trials of the other points, the marginal posterior of ln s
// of each bracketed one under the flat prior (proportional to its marginal likelihood, F_ex
// integrated out), and fits (m, tau) by maximum marginal likelihood (type-II, on a grid), with
// tau >= kWidthPriorMinSd so that a study of sharp points cannot make the prior a spike; the
// prior is that normal mixed with the flat one (weight kWidthPriorFlatWeight), so that a point
// whose step really differs (another L or h) is still overruled by its own data. No bracketed
// point: the flat prior. Deterministic: the same trials give the same prior in any order of
// the points.
// The floor and the flat share are set by the hard case, a point 5 times wider than the
// others (EstimatorWidthPrior tests): 0.5 and 0.1 saved 30% of the runs of sharp points but
// covered that point only 76% of the time; 1.0 and 0.2 save 10-12% and cover it 88% (flat: 93%).
constexpr double kWidthPriorMinSd = 1.0;       // in ln s: a factor e = 2.7 either way
constexpr double kWidthPriorFlatWeight = 0.2;  // the flat prior's share of the mixture
// A point is a pilot for the others once it is bracketed with this many decided runs.
constexpr int kWidthPriorPilotRuns = 8;
WidthPrior fit_width_prior(const EstimatorSettings& settings, const std::vector<std::vector<Trial>>& points);

// ## Continuations (plan_round)
// A run undecided at its horizon T1 can be continued from its checkpoint to T2 > T1 (the same
// run: it stays one trial). Continuing it costs (T2 - T1) worth of its events and gives a
// verdict at its amplitude with probability p_decide (orchestrator/measure/horizons.hpp learns
// it from the point's runs). A round of k slots is filled slot by slot: a slot goes to the
// continuation with the largest gain(F) * p_decide / events when that beats the best new
// amplitude's gain(F) (1 - P_u(F)) / c(F) (the cost-aware score above, same units: information
// per expected event), and the batch's later slots are scored as if its earlier ones were known
// (as in propose). Only the adaptive, cost-aware method compares the two; without a bracket new
// runs go first, except while no run at the point is decided at all (then the runs in hand are
// continued first: a horizon too short for all of them would be so for new ones too).
struct ContinuationOption {
    double F = 0;         // the run's amplitude
    double p_decide = 0;  // chance that the continuation ends decided
    double events = 0;    // its expected cost: events between the two horizons
};
// A round from one analysis of the trials: the estimate it rests on, and the round itself.
struct RoundPlan {
    Estimate estimate;               // estimate(settings, trials)
    std::vector<int> continued;      // indices into the options, in the order chosen
    std::vector<Proposal> new_runs;  // with seeds, as propose gives them
};
// The trials include the undecided runs the options are of. No round when the estimate is done,
// and none asked for with k = 0 (the estimate alone). unseen_seeds: the seeds of the point's runs
// that the trials leave out (runs censored at a point's doubled horizon); new runs never reuse
// them, and they count in the n of "the n-th run's seed".
RoundPlan plan_round(const EstimatorSettings& settings, std::uint64_t point_seed, const std::vector<Trial>& trials,
                     const std::vector<ContinuationOption>& options, int k,
                     const std::vector<std::uint64_t>& unseen_seeds = {});

// The runs a point is still expected to need before it stops (progress, issue 17), from what
// the estimate knows: its interval, its tolerance, its limits. The rule (Adaptive): with n
// decided runs and a relative half-width r, the point stops after n (r / tolerance)^0.75
// decided runs in all, i.e. the interval narrows as n^(-4/3). That exponent is measured on
// this estimator (EstimatorProgress test, synthetic points of w_rel 1.5-5%, tolerance 0.02 and
// 0.1): the 1/sqrt(n) law of a fit with fixed design predicted 3 times the runs taken, since
// the proposals move onto the step as it is found; with 0.75 the median of predicted / taken
// is 0.9-1.2 anywhere between the bracket and the stop. Bisection halves its interval with
// each decided run: log2(r / tolerance) more. Undecided runs are expected at the point's rate
// so far (each decided run costs runs / decided runs), and max_runs and cpu_budget_s (at the
// point's CPU per run so far) cap the answer. A done estimate needs 0; -1 while nothing is
// known (no bracket yet: no interval to extrapolate).
double expected_runs_to_go(const EstimatorSettings& settings, const Estimate& est);

}  // namespace wetsweep
