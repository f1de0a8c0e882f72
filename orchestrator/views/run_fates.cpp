#include "orchestrator/views/run_fates.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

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

std::vector<double> continued_horizons(const std::string& continued_from) {
    std::vector<double> out;
    if (continued_from.empty()) return out;
    const json j = parse_stored_json(continued_from);
    if (!j.is_array()) return out;
    for (const json& e : j) {
        if (e.is_number()) out.push_back(e.get<double>());
        else if (e.is_object() && e.contains("T") && e["T"].is_number()) out.push_back(e["T"].get<double>());
    }
    return out;
}

std::vector<RunFate> run_fates(const std::vector<RunRow>& runs, double t_max) {
    std::vector<RunFate> out;
    for (const RunRow& r : runs) {
        if (r.status != "done") continue;
        RunFate f;
        f.F = r.F;
        f.seed = r.seed;
        Outcome o = Outcome::Undecided;
        outcome_from_string(r.outcome, o);
        f.outcome = o;
        f.t_decided = r.t_decided;
        f.horizon = r.horizon > 0 ? r.horizon : t_max;
        f.events = static_cast<double>(r.events);
        f.t_end = r.t_end;
        f.cpu_s = r.cpu_s;
        const double W = r.watched_to > 0 ? r.watched_to : t_max;
        if (r.watched_to >= 0 && f.horizon > W * (1 + 1e-12)) {
            // Watched less long than it was run: as it was at W (undecided there, or it would
            // not have been continued), from its record of that horizon.
            f.outcome = Outcome::Undecided;
            f.t_decided = 0;
            f.horizon = f.t_end = W;
            const json j = parse_stored_json(r.continued_from.empty() ? "[]" : r.continued_from);
            bool found = false;
            if (j.is_array())
                for (const json& e : j)
                    if (e.is_object() && e.value("T", -1.0) == W) {
                        f.events = e.value("events", f.events);
                        f.cpu_s = e.value("cpu_s", f.cpu_s);
                        found = true;
                    }
            if (!found && o != Outcome::Undecided && r.t_decided <= W) {  // no record: judged by its decision time
                f.outcome = o;
                f.t_decided = r.t_decided;
                f.t_end = r.t_decided;
            }
        }
        out.push_back(f);
    }
    return out;
}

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
