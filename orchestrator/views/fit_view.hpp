// Inside the API server: the collapse fits (orchestrator/measure/fits.hpp) over stored points, as
// orchestrator/measure/fit_json.hpp writes them.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "orchestrator/views/fit_points.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep::api_detail {

// fit_report_json(fit_all(...)) over the points select_fit_points() picks (the report's rule,
// orchestrator/views/fit_points.hpp); null (with why) when no selected point has a bracketed
// estimate or no fit can be made. C_f: each point's measured C_f (orchestrator/views/measured_cf.hpp;
// NaN when unknown), parallel to points. selection: what was picked.
nlohmann::json collapse_fit(const std::vector<PointRow>& points, const std::vector<double>& C_f,
                            FitSelection& selection, std::string& why);

}  // namespace wetsweep::api_detail
