#include "orchestrator/views/observation_time.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "orchestrator/point/run_fates.hpp"

namespace wetsweep {

using nlohmann::json;

namespace {
// "Near F_ex" for the late arrests: within 5% of it (the band where runs end undecided at
// L = 20 to 30 is 2.5 to 20% wide).
constexpr double kNear = 0.05;

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// The report's survival curves (horizons.hpp), one per amplitude in increasing F.
json survival_json(const std::vector<RunFate>& fates) {
    json out = json::array();
    for (const SurvivalCurve& c : survival_curves(fates)) {
        json censored = json::array();
        for (std::size_t i = 0; i < c.censored_t.size(); ++i)
            censored.push_back({{"t", c.censored_t[i]}, {"S", c.censored_S[i]}});
        out.push_back({{"F", c.F},
                       {"runs", c.runs},
                       {"t", c.t},
                       {"S", c.S},
                       {"at_risk", c.at_risk},
                       {"censored", std::move(censored)}});
    }
    return out;
}
}  // namespace

json horizons_json(const PointSpec& spec, const std::vector<RunRow>& runs, double F_ex) {
    const double t_max = spec.scene.t_max;
    const std::vector<RunFate> fates = run_fates(runs, t_max);
    const std::vector<double> Ts = report_horizons(t_max, spec.t_max_long);
    json hs = json::array();
    for (const HorizonEstimate& h : fex_by_horizon(spec.settings, fates, Ts)) {
        const bool any = h.e.flowing + h.e.arrested > 0;
        hs.push_back({{"T", h.T},
                      {"F_ex", any ? number(h.e.F_ex) : json(nullptr)},
                      {"lo", any ? number(h.e.lo) : json(nullptr)},
                      {"hi", any ? number(h.e.hi) : json(nullptr)},
                      {"bracketed", h.e.bracketed},
                      {"flowing", h.e.flowing},
                      {"arrested", h.e.arrested},
                      {"undecided", h.e.undecided},
                      {"censored", h.censored}});
    }
    json late = json::array();
    for (std::size_t i = 0; i + 1 < Ts.size(); ++i) {
        const LateArrests a = late_arrests(fates, F_ex, kNear, Ts[i], Ts[i + 1]);
        late.push_back({{"from", a.T1},
                        {"to", a.T2},
                        {"near", kNear},
                        {"not_arrested", a.not_arrested},
                        {"arrested", a.arrested},
                        {"fraction", a.not_arrested > 0 ? json(static_cast<double>(a.arrested) / a.not_arrested)
                                                        : json(nullptr)}});
    }
    int continued = 0;
    for (const RunRow& r : runs) continued += !continued_horizons(r.continued_from).empty();
    return {{"t_max", t_max},
            {"t_max_long", spec.t_max_long},
            {"continued", continued},
            {"horizons", std::move(hs)},
            {"late_arrests", std::move(late)},
            {"survival", survival_json(fates)}};
}

}  // namespace wetsweep
