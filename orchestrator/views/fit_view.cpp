#include "orchestrator/views/fit_view.hpp"

#include <cmath>
#include <exception>

#include "orchestrator/measure/fits.hpp"
#include "orchestrator/measure/fit_json.hpp"

namespace wetsweep::api_detail {

nlohmann::json collapse_fit(const std::vector<PointRow>& points, const std::vector<double>& C_f,
                            FitSelection& selection, std::string& why) {
    selection = select_fit_points(points, C_f);
    int bracketed = 0;
    for (std::size_t i = 0; i < points.size(); ++i)
        bracketed += selection.fitted[i] && points[i].bracketed && std::isfinite(points[i].F_ex);
    if (bracketed == 0) {
        why = points.empty()
                  ? "no fit: the study has no points"
                  : "no fit yet: no complete point has a bracketed F_ex estimate (" + std::to_string(points.size()) +
                        " points, " + std::to_string(selection.complete) + " distinct complete)";
        return nullptr;
    }
    try {
        return fit_report_json(fit_all(selection.points));
    } catch (const std::exception& e) {
        why = std::string("the collapse fits cannot be made: ") + e.what();
        return nullptr;
    }
}

}  // namespace wetsweep::api_detail
