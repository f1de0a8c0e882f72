// F_ex against observation time at a point, as the API and the report show it.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <vector>

#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep {

// {"horizons": [{"T", "F_ex", "lo", "hi", "bracketed", "flowing", "arrested", "undecided",
//   "censored"}], "late_arrests": [{"from", "to", "near", "not_arrested", "arrested",
//   "fraction"}], "survival": [{"F", "runs", "t", "S", "at_risk", "censored": [{"t", "S"}]}]
//   (survival_curves), "continued": runs continued, "t_max", "t_max_long"} for a point (settings
// and t_max from its point_json); F_ex is the headline estimate "near" is measured from.
nlohmann::json horizons_json(const PointSpec& spec, const std::vector<RunRow>& runs, double F_ex);

}  // namespace wetsweep
