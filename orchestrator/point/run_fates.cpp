#include "orchestrator/point/run_fates.hpp"

#include <nlohmann/json.hpp>

#include "orchestrator/spec/spec.hpp"

namespace wetsweep {

using nlohmann::json;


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

std::optional<RunFate> earlier_fate(const RunRow& r) {
    if (!is_open(r.status) || r.continued_from.empty()) return std::nullopt;
    const json j = parse_stored_json(r.continued_from);
    if (!j.is_array() || j.empty() || !j.back().is_object()) return std::nullopt;
    const json& last = j.back();
    const double T = last.value("T", 0.0);
    if (!(T > 0)) return std::nullopt;
    RunFate f;
    f.F = r.F;
    f.seed = r.seed;
    f.outcome = Outcome::Undecided;
    f.horizon = f.t_end = T;
    f.events = last.value("events", 0.0);
    f.cpu_s = last.value("cpu_s", 0.0);
    return f;
}

std::vector<RunFate> run_fates(const std::vector<RunRow>& runs, double t_max) {
    std::vector<RunFate> out;
    for (const RunRow& r : runs) {
        if (r.status != RunStatus::Done) continue;
        RunFate f;
        f.F = r.F;
        f.seed = r.seed;
        const Outcome o = r.outcome.value_or(Outcome::Undecided);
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

}  // namespace wetsweep
