// Inside the API server: the collapse fits (orchestrator/fits.hpp) over stored points, as
// server/fit_json.hpp writes them.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "orchestrator/store.hpp"

namespace wetsweep::api_detail {

// fit_report_json(fit_all(...)) over the points with a bracketed estimate; null (with why) when
// no fit can be made. C_f: each point's measured C_f (orchestrator/measured_cf.hpp; NaN when
// unknown), parallel to points. bracketed: the points given to the fits.
nlohmann::json collapse_fit(const std::vector<PointRow>& points, const std::vector<double>& C_f, int& bracketed,
                            std::string& why);

}  // namespace wetsweep::api_detail
