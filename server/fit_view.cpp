#include "server/fit_view.hpp"

#include <cmath>
#include <exception>

#include "server/fit_json.hpp"
#include "orchestrator/fits.hpp"

namespace wetsweep::api_detail {

nlohmann::json collapse_fit(const std::vector<PointRow>& points, const std::vector<double>& C_f, int& used,
                            std::string& why) {
    std::vector<FitPoint> given;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const PointRow& p = points[i];
        if (!p.bracketed || !std::isfinite(p.F_ex)) continue;
        FitPoint f;
        f.id = p.id;
        f.L = p.L;
        f.h = p.h;
        f.E_cb = p.E_cb;
        f.s_cb = p.s_cb;
        f.F_ex = p.F_ex;
        f.lo = p.lo;
        f.hi = p.hi;
        if (i < C_f.size()) f.C_f = C_f[i];
        given.push_back(f);
    }
    used = static_cast<int>(given.size());
    if (given.empty()) {
        why = points.empty() ? "no fit: the study has no points"
                             : "no fit yet: no point has a bracketed F_ex estimate (" + std::to_string(points.size()) +
                                   " points, none bracketed)";
        return nullptr;
    }
    try {
        return fit_report_json(fit_all(given));
    } catch (const std::exception& e) {
        why = std::string("the collapse fits cannot be made: ") + e.what();
        return nullptr;
    }
}

}  // namespace wetsweep::api_detail
