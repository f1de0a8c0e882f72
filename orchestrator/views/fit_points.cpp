#include "orchestrator/views/fit_points.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "orchestrator/spec/point_json.hpp"

namespace wetsweep {

namespace {

bool bracketed_interval(const PointRow& p) {
    return p.bracketed && std::isfinite(p.F_ex) && std::isfinite(p.lo) && std::isfinite(p.hi) && p.lo > 0;
}

// Points share their runs when their runs' scene (F = 0, the point's seed, the box with H and
// start_height, the protocol's engine settings) and judging are the same: that is the key. Two
// sections at the same (L, h, E_cb, s_cb) and seed in different boxes are two measurements.
// A row without a stored point_json (only made by tests) falls back to the parameters and seed.
std::string point_key(const PointRow& p) {
    const nlohmann::json j = parse_stored_json(p.point_json);
    if (j.is_object() && j.contains("scene"))
        return j["scene"].dump() + (j.value("early_stop", true) ? " early" : " late");
    char key[160];
    std::snprintf(key, sizeof key, "%a %a %a %a %llu", p.L, p.h, p.E_cb, p.s_cb,
                  static_cast<unsigned long long>(p.seed));
    return key;
}

// x is better evidence than y.
bool better(const PointRow& x, const PointRow& y) {
    const int cx = x.status == WorkStatus::Complete, cy = y.status == WorkStatus::Complete;
    if (cx != cy) return cx > cy;
    const int bx = bracketed_interval(x), by = bracketed_interval(y);
    if (bx != by) return bx > by;
    if (x.runs != y.runs) return x.runs > y.runs;
    const double wx = std::isfinite(x.hi - x.lo) ? x.hi - x.lo : 1e300;
    const double wy = std::isfinite(y.hi - y.lo) ? y.hi - y.lo : 1e300;
    if (wx != wy) return wx < wy;
    return x.id < y.id;
}

}  // namespace

FitSelection select_fit_points(const std::vector<PointRow>& rows, const std::vector<double>& C_f) {
    FitSelection sel;
    sel.stands_for.assign(rows.size(), 0);
    sel.fitted.assign(rows.size(), false);
    std::map<std::string, std::vector<std::size_t>> groups;
    for (std::size_t i = 0; i < rows.size(); ++i) groups[point_key(rows[i])].push_back(i);
    sel.distinct = static_cast<int>(groups.size());
    for (const auto& [key, members] : groups) {
        std::size_t best = members.front();
        for (std::size_t i : members)
            if (better(rows[i], rows[best])) best = i;
        for (std::size_t i : members) sel.stands_for[i] = rows[best].id;
        if (rows[best].status == WorkStatus::Complete) sel.fitted[best] = true;
    }
    for (std::size_t i = 0; i < rows.size(); ++i) {
        if (!sel.fitted[i]) continue;
        const PointRow& p = rows[i];
        FitPoint f;
        f.id = p.id;
        f.L = p.L;
        f.h = p.h;
        f.E_cb = p.E_cb;
        f.s_cb = p.s_cb;
        f.H = stored_box_height(p.point_json);
        f.F_ex = p.F_ex;
        f.lo = p.lo;
        f.hi = p.hi;
        if (i < C_f.size()) f.C_f = C_f[i];
        sel.points.push_back(f);
    }
    sel.complete = static_cast<int>(sel.points.size());
    return sel;
}

}  // namespace wetsweep
