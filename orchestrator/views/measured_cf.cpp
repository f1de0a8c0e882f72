#include "orchestrator/views/measured_cf.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "orchestrator/spec/spec.hpp"
#include <utility>

namespace wetsweep {

MeasuredCf measured_C_f(const std::vector<RunRow>& runs, double F_ex, std::size_t nearest) {
    MeasuredCf out;
    if (!std::isfinite(F_ex)) return out;
    std::vector<std::pair<double, double>> near;  // (|F - F_ex|, C_f)
    for (const RunRow& r : runs) {
        if (r.status != RunStatus::Done || r.outcome != Outcome::Flowing || r.summary_json.empty()) continue;
        const nlohmann::json s = parse_stored_json(r.summary_json);
        if (!s.is_object() || !s.contains("C_f") || !s["C_f"].is_number()) continue;
        const double c = s["C_f"].get<double>();
        if (std::isfinite(c)) near.emplace_back(std::abs(r.F - F_ex), c);
    }
    std::sort(near.begin(), near.end());
    if (near.size() > nearest) near.resize(nearest);
    if (near.empty()) return out;
    double sum = 0;
    for (const auto& dc : near) sum += dc.second;
    out.C_f = sum / static_cast<double>(near.size());
    out.runs = static_cast<int>(near.size());
    return out;
}

}  // namespace wetsweep
