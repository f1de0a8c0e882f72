#include "server/fit_view.hpp"

#include <cmath>

namespace wetsweep::api_detail {

nlohmann::json collapse_fit(const std::vector<PointRow>& points, int& used, std::string& why) {
    used = 0;
    for (const PointRow& p : points)
        if (p.bracketed && std::isfinite(p.F_ex)) ++used;
    if (used == 0) {
        why = points.empty() ? "the study has no points" : "no point has a bracketed F_ex estimate yet";
        return nullptr;
    }
    why = "the collapse fits are not available in this build yet";
    return nullptr;
}

}  // namespace wetsweep::api_detail
