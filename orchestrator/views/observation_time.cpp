#include "orchestrator/views/observation_time.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "orchestrator/point/point.hpp"
#include "orchestrator/point/point_state.hpp"
#include "orchestrator/spec/spec.hpp"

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
    const std::vector<ThresholdBracket> brackets = brackets_by_horizon(spec.settings, fates, Ts);
    auto step = [](const Estimate& e, json& j, const char* name) {
        const bool any = e.flowing > 0 && e.arrested > 0;  // both sides of the step seen
        j[name] = any ? number(e.F_ex) : json(nullptr);
        j[std::string(name) + "_lo"] = any ? number(e.lo) : json(nullptr);
        j[std::string(name) + "_hi"] = any ? number(e.hi) : json(nullptr);
    };
    std::size_t k = 0;
    for (const HorizonEstimate& h : fex_by_horizon(spec.settings, fates, Ts)) {
        const bool any = h.e.flowing + h.e.arrested > 0;
        // F_arr(T) and F_flow(T): the steps of "called arrested by T" and "called flowing by T"
        // (orchestrator/point/README.md, "The observable"), whatever the point's observable.
        json b;
        step(brackets[k].arrest, b, "F_arr");
        step(brackets[k].flow, b, "F_flow");
        ++k;
        hs.push_back({{"T", h.T},
                      {"F_arr", b["F_arr"]},
                      {"F_arr_lo", b["F_arr_lo"]},
                      {"F_arr_hi", b["F_arr_hi"]},
                      {"F_flow", b["F_flow"]},
                      {"F_flow_lo", b["F_flow_lo"]},
                      {"F_flow_hi", b["F_flow_hi"]},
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
    const bool by_horizon = spec.observable == Observable::ArrestByHorizon;
    // Only a point measuring arrested by T has a convergence check (its estimates are computed
    // once more at T, 2T and 4T: not worth it for the others).
    json converged = nullptr, drift = nullptr, drift_allowed = nullptr, horizon = t_max;
    json doublings = json::array();
    if (by_horizon) {
        // At the point's working horizon (t_max, doubled while the check said NOT converged).
        const WorkingHorizon wh = working_horizon(spec, runs);
        horizon = wh.at.t_max;
        for (std::size_t i = 0; i < wh.passed.size(); ++i)
            doublings.push_back({{"from", wh.passed[i]}, {"to", 2 * wh.passed[i]}, {"drift", wh.drifts[i]}});
        const Convergence c = convergence(wh.at, fates);
        drift_allowed = c.drift_allowed;
        if (c.checked) {
            converged = c.converged;
            drift = c.drift;
        }
    }
    return {{"observable", by_horizon ? "arrest_by_horizon" : "verdict"},
            {"converged", converged},
            {"drift", drift},
            {"drift_allowed", drift_allowed},
            {"t_max", t_max},
            {"horizon", horizon},
            {"doublings", std::move(doublings)},
            {"t_max_long", spec.t_max_long},
            {"continued", continued},
            {"horizons", std::move(hs)},
            {"late_arrests", std::move(late)},
            {"survival", survival_json(fates)}};
}

}  // namespace wetsweep
