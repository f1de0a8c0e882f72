// F_ex at one grid point: the smallest forcing amplitude that keeps the bed flowing.
//
// Near F_ex the outcome of one run depends on its random start, so the estimator models
// P(flow | F) as a smooth step of centre F_ex and width w with a small lapse rate, estimates
// both from every run at the point, and proposes the amplitudes that tell the most about
// F_ex. Everything here is a pure function of (settings, point seed, trials so far): a
// resumed estimate proposes exactly what an uninterrupted one would. Plain bisection is
// kept as the baseline. The engine runs themselves are someone else's job.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "orchestrator/outcome.hpp"

namespace wetsweep {

enum class EstimatorMethod { Adaptive, Bisection };

struct EstimatorSettings {
    EstimatorMethod method = EstimatorMethod::Adaptive;
    double F_guess = 0;       // first amplitude to try; 0: the estimator's default
    double tolerance = 0.02;  // stop when the 95% interval's half-width / F_ex is below this
    double cpu_budget_s = 600;  // stop when the runs at the point have used this much CPU
    int max_runs = 200;       // hard cap on runs at the point
};

struct Trial {
    double F = 0;
    std::uint64_t seed = 0;
    Outcome outcome = Outcome::Undecided;
    double cpu_s = 0;
};

struct Proposal {
    double F = 0;
    std::uint64_t seed = 0;  // the engine seed of that run
};

struct Estimate {
    bool bracketed = false;   // one arrested and one flowing amplitude seen
    double F_ex = 0;          // point estimate
    double lo = 0, hi = 0;    // 95% interval
    double w = 0;             // width of the step P(flow | F)
    int runs = 0, undecided = 0;
    double cpu_s = 0;
    bool done = false;        // interval narrow enough, budget or run cap spent
    std::string stop_reason;  // why done ("tolerance", "cpu_budget", "max_runs"), else ""
};

// The state of knowledge at a point.
Estimate estimate(const EstimatorSettings& settings, const std::vector<Trial>& trials);

// The next k runs to start, given the finished trials and the runs still in flight
// (pending: their outcomes unknown). The first is the most informative; each further one is
// chosen as if the outcomes of those before it were known. Empty when the estimate is done.
std::vector<Proposal> propose(const EstimatorSettings& settings, std::uint64_t point_seed,
                              const std::vector<Trial>& trials, const std::vector<Proposal>& pending, int k);

}  // namespace wetsweep
