#include "orchestrator/run/result_json.hpp"

#include <cmath>

#include "orchestrator/measure/ceiling_watch.hpp"
#include "engine/version.hpp"
#include "orchestrator/spec/scene_json.hpp"

namespace wetsweep {

using nlohmann::json;

namespace {
// Mean and standard error of the mean of a per-sample series over its second half.
json second_half_stats(const std::vector<Sample>& s, double t_from, double Sample::*field) {
    double sum = 0, sum2 = 0;
    int n = 0;
    for (const auto& x : s)
        if (x.t >= t_from && x.t > 0) {
            sum += x.*field;
            sum2 += (x.*field) * (x.*field);
            ++n;
        }
    const double mean = n ? sum / n : 0.0;
    const double var = n > 1 ? std::max(0.0, (sum2 - n * mean * mean) / (n - 1)) : 0.0;
    return {{"mean", mean}, {"stderr", n > 1 ? std::sqrt(var / n) : 0.0}, {"samples", n}, {"from_t", t_from}};
}
}  // namespace

json result_json(const Engine& e, const Scene& scene, const std::string& stop_reason) {
    json r;
    r["engine_version"] = kEngineVersion;
    r["scene"] = scene_to_json(scene);
    r["t_end"] = e.time();
    r["stop_reason"] = stop_reason;
    const auto& ser = e.series();
    json series;
    auto col = [&](const char* name, auto get) {
        json a = json::array();
        for (const auto& s : ser) a.push_back(get(s));
        series[name] = std::move(a);
    };
    col("t", [](const Sample& s) { return s.t; });
    col("E_x", [](const Sample& s) { return s.E_x; });
    col("E_y", [](const Sample& s) { return s.E_y; });
    col("E_z", [](const Sample& s) { return s.E_z; });
    col("P_y", [](const Sample& s) { return s.P_y; });
    col("E_y_star", [](const Sample& s) { return s.E_y_star; });
    col("c1", [](const Sample& s) { return s.c1; });
    col("kinetic", [](const Sample& s) { return s.kinetic; });
    col("potential", [](const Sample& s) { return s.potential; });
    col("work", [](const Sample& s) { return s.work; });
    col("dissipated", [](const Sample& s) { return s.dissipated; });
    col("bridges", [](const Sample& s) { return s.bridges; });
    col("ruptures", [](const Sample& s) { return s.ruptures; });
    col("collisions", [](const Sample& s) { return s.collisions; });
    col("floor_force", [](const Sample& s) { return s.floor_force; });
    col("ceiling_force", [](const Sample& s) { return s.ceiling_force; });
    col("ceiling_hits", [](const Sample& s) { return s.ceiling_hits; });
    r["series"] = std::move(series);
    const CeilingWatch cw = watch_ceiling(ser);
    r["ceiling"] = {{"t_settled", cw.t_settled >= 0 ? json(cw.t_settled) : json(nullptr)},
                    {"hits_after_settling", cw.hits},
                    {"t_first_hit", cw.t_first_hit >= 0 ? json(cw.t_first_hit) : json(nullptr)},
                    {"hits_hot_start", cw.hits_hot_start}};

    const Ledger l = e.ledger();
    r["ledger"] = {{"kinetic", l.kinetic}, {"potential", l.potential}, {"dissipated", l.dissipated},
                   {"work", l.work},       {"initial", l.initial},     {"drift", l.drift},
                   {"relative_drift", l.initial != 0 ? l.drift / l.initial : l.drift}};
    const Counters& c = e.counters();
    r["counters"] = {{"collisions", c.collisions}, {"edge_reflections", c.edge_reflections},
                     {"ruptures", c.ruptures},     {"bridges_formed", c.bridges_formed},
                     {"bridges", e.bridges()},     {"floor_hits", c.floor_hits},
                     {"ceiling_hits", c.ceiling_hits}, {"kicks", c.kicks},
                     {"rebuilds", c.rebuilds},     {"stale", c.stale},
                     {"physical_events", c.physical()}};
    const double t_from = 0.5 * e.time();
    const Engine::Profiles p = e.profiles(t_from);
    r["profiles"] = {{"from_t", t_from}, {"samples", p.samples}, {"x", p.x}, {"v_y", p.vy}, {"dv_y", p.dvy},
                     {"c1", p.c1},       {"C_f", p.C_f},         {"z", p.z}, {"phi", p.phi}};
    r["floor_force"] = second_half_stats(ser, t_from, &Sample::floor_force);
    r["ceiling_force"] = second_half_stats(ser, t_from, &Sample::ceiling_force);
    return r;
}

}  // namespace wetsweep
