// One engine run judged by the arrest criterion: starts the scene, feeds every sample to
// the criterion and stops the run as soon as the outcome is plain (or at t_max).
#pragma once

#include <string>

#include "engine/scene.hpp"
#include "orchestrator/outcome.hpp"

namespace wetsweep {

struct JudgedRun {
    Verdict verdict;
    Verdict second_verdict;   // the rho rule's (ArrestCriterion::second_opinion)
    double t_end = 0;
    double cpu_s = 0;         // CPU time of the calling thread for this run
    double wall_s = 0;
    std::uint64_t events = 0; // physical events
    std::string stop_reason;  // "decided" (early stop) or "t_max"
};

// scene must be complete and valid (complete_and_validate).
JudgedRun run_judged(const Scene& scene, const CriterionParams& criterion);

}  // namespace wetsweep
