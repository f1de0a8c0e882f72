#include "orchestrator/views/ceiling_view.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "orchestrator/spec/spec.hpp"

#include "engine/scene.hpp"

namespace wetsweep {

using nlohmann::json;

CeilingCount count_ceiling_hits(const std::vector<double>& t, const std::vector<std::uint64_t>& hits,
                                double t_settled, double t_judged) {
    CeilingCount c;
    if (!std::isfinite(t_settled)) return c;  // still hot: nothing counts
    const std::size_t n = std::min(t.size(), hits.size());
    for (std::size_t i = 0; i < n; ++i) {
        if (!(t[i] > t_settled)) continue;
        c.hits_after_settling += hits[i];
        if (hits[i] > 0 && std::isnan(c.t_first_hit)) c.t_first_hit = t[i];
        if (t[i] <= t_judged) c.hits_while_judged += hits[i];
    }
    return c;
}

namespace {
double number_or_nan(const json& j, const char* key) {
    return j.contains(key) && j[key].is_number() ? j[key].get<double>() : std::numeric_limits<double>::quiet_NaN();
}
}  // namespace

RunCeiling run_ceiling(const RunRow& r) {
    RunCeiling c;
    if (r.status != RunStatus::Done || r.summary_json.empty()) return c;
    const json s = parse_stored_json(r.summary_json);
    if (!s.is_object() || !s.contains("ceiling") || !s["ceiling"].is_object()) return c;
    const json& w = s["ceiling"];
    c.known = true;
    c.t_settled = number_or_nan(w, "t_settled");
    c.t_judged = r.outcome == Outcome::Undecided ? r.t_end : r.t_decided;
    c.hits_after_settling = w.value("hits_after_settling", std::uint64_t{0});
    c.t_first_hit = number_or_nan(w, "t_first_hit");
    c.touched_while_judged = std::isfinite(c.t_first_hit) && c.t_first_hit <= c.t_judged;
    const json scene = parse_stored_json(r.scene_json);
    // the run's scene file names h, not N (scene_to_input_json): N as the engine derives it
    double n = scene.is_object() ? number_or_nan(scene, "N") : std::numeric_limits<double>::quiet_NaN();
    if (!(n > 0) && scene.is_object() && number_or_nan(scene, "L") > 0 && number_or_nan(scene, "h") > 0)
        n = static_cast<double>(particles_for_height(scene["L"].get<double>(),
                                                     scene.contains("aspect") ? number_or_nan(scene, "aspect") : 2.0,
                                                     scene["h"].get<double>()));
    if (n > 0 && std::isfinite(c.t_settled) && r.t_end > c.t_settled)
        c.hit_rate = static_cast<double>(c.hits_after_settling) / (n * (r.t_end - c.t_settled));
    if (r.series_json.empty()) return c;
    const json ser = parse_stored_json(r.series_json);
    if (!ser.is_object() || !ser.contains("t") || !ser.contains("ceiling_hits")) return c;
    try {
        const auto t = ser["t"].get<std::vector<double>>();
        const auto hits = ser["ceiling_hits"].get<std::vector<std::uint64_t>>();
        c.hits_while_judged = static_cast<long long>(count_ceiling_hits(t, hits, c.t_settled, c.t_judged).hits_while_judged);
    } catch (const json::exception&) {  // a damaged series: the count stays unknown
    }
    return c;
}

PointCeiling point_ceiling(const std::vector<RunRow>& runs, double F_ex, double lo, double hi) {
    PointCeiling p;
    // the pair F_ex comes from: the closest arrested run below it, the closest flowing run above
    double below = -std::numeric_limits<double>::infinity(), above = std::numeric_limits<double>::infinity();
    if (std::isfinite(F_ex))
        for (const RunRow& r : runs) {
            if (r.status != RunStatus::Done) continue;
            if (r.outcome == Outcome::Arrested && r.F <= F_ex) below = std::max(below, r.F);
            if (r.outcome == Outcome::Flowing && r.F >= F_ex) above = std::min(above, r.F);
        }
    double rate_sum = 0;
    int rated = 0;
    for (const RunRow& r : runs) {
        const RunCeiling c = run_ceiling(r);
        if (!c.known) continue;
        ++p.runs_known;
        if (c.touched_while_judged) ++p.runs_touched;
        const bool decided = r.outcome == Outcome::Flowing || r.outcome == Outcome::Arrested;
        const bool in_interval = std::isfinite(F_ex) && std::isfinite(lo) && r.F >= lo && r.F <= hi;  // hi may be +inf
        const bool near = decided && (in_interval || r.F == below || r.F == above);
        if (!near) continue;
        ++p.runs_near;
        if (c.touched_while_judged) ++p.runs_near_touched;
        if (std::isfinite(c.hit_rate)) {
            rate_sum += c.hit_rate;
            ++rated;
        }
    }
    if (rated > 0) p.near_hit_rate = rate_sum / rated;
    if (p.runs_known == 0) p.flag = CeilingFlag::Unknown;
    else if (p.runs_near_touched > 0)
        p.flag = p.near_hit_rate < kBedHitRate ? CeilingFlag::Stray : CeilingFlag::NearFEx;  // NaN: NearFEx
    else if (p.runs_touched > 0) p.flag = CeilingFlag::Touched;
    else p.flag = CeilingFlag::None;
    return p;
}

const char* ceiling_flag_word(CeilingFlag f) {
    switch (f) {
        case CeilingFlag::Unknown: return "unknown";
        case CeilingFlag::None: return "none";
        case CeilingFlag::Touched: return "touched";
        case CeilingFlag::Stray: return "stray";
        case CeilingFlag::NearFEx: return "near_F_ex";
    }
    return "unknown";
}

namespace {
std::string rate_words(double rate) {
    if (!std::isfinite(rate)) return "hit rate unknown";
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.2g hits per particle per unit time", rate);
    return buf;
}
}  // namespace

std::string point_ceiling_note(const PointCeiling& c) {
    const std::string of = std::to_string(c.runs_touched) + " of " + std::to_string(c.runs_known) + " runs";
    if (ceiling_warns(c))
        return "the bed touched the ceiling while being judged in " + of + ", " + std::to_string(c.runs_near_touched) +
               " of the " + std::to_string(c.runs_near) +
               " near F_ex (" + rate_words(c.near_hit_rate) +
               "): this point is not measuring the model's F_ex (the literature's flows never touch the ceiling)";
    if (c.flag == CeilingFlag::Stray)
        return "stray particles reached the ceiling while being judged in " + of + ", " +
               std::to_string(c.runs_near_touched) + " of the " + std::to_string(c.runs_near) + " near F_ex (" +
               rate_words(c.near_hit_rate) + ", below the bed's 0.02)";
    if (c.flag == CeilingFlag::Touched)
        return "the bed touched the ceiling while being judged in " + of + ", none of them near F_ex";
    return "";
}

}  // namespace wetsweep
