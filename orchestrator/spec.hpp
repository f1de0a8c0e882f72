// Study specs: the JSON a user submits, validated into the list of grid points the daemon
// estimates F_ex at. The format is documented in the README and in studies/study.schema.json;
// every error names its field (a JSON path such as "grid.h.steps") and the reason.
// Uses the JSON library's forward header only.
#pragma once

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "engine/scene.hpp"
#include "orchestrator/estimator.hpp"
#include "orchestrator/outcome.hpp"

namespace wetsweep {

// One grid point: the scene of its runs without F (scene.F = 0; scene.seed is the point's
// seed, from which the estimator derives each run's seed), how to estimate F_ex there, and
// how to judge each run.
struct PointSpec {
    Scene scene;                 // complete and valid (N, H filled in), F = 0
    EstimatorSettings settings;  // tolerance, budget, method, F_guess, max_runs
    CriterionParams criterion;
    int batch = 2;               // runs proposed together per round (the estimator's k)
};

struct StudySpec {
    std::string name;
    int priority = 1;               // share of the workers relative to other studies (>= 1)
    std::vector<PointSpec> points;  // in a canonical order (the grid's, or the list's)
};

struct SpecLimits {
    std::size_t max_points = 1000;  // a grid above this is refused
};

struct SpecParse {
    StudySpec spec;
    std::vector<FieldError> errors;  // empty: spec usable
};

SpecParse parse_spec(const nlohmann::json& j, const SpecLimits& limits = {});
SpecParse parse_spec_text(const std::string& text, const SpecLimits& limits = {});

}  // namespace wetsweep
