#include "orchestrator/views/store_csv.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/point/point_state.hpp"

namespace wetsweep {

namespace {
constexpr int kHorizonColumns = 3;  // report_horizons gives at most three

// The scene's t_max of a run stored before continuations (NaN when the scene does not say).
double scene_t_max(const std::string& scene_json) {
    const nlohmann::json j = parse_stored_json(scene_json);
    if (j.is_object() && j.contains("t_max") && j["t_max"].is_number()) return j["t_max"].get<double>();
    return std::nan("");
}
}  // namespace

const std::vector<std::string>& point_csv_columns() {
    static const std::vector<std::string> c{
        "point_id", "idx", "L",  "h",      "E_cb", "s_cb",  "N",    "seed",      "status", "round",      "bracketed",
        "F_ex",     "lo",  "hi", "F_ex_L", "w",    "w_rel", "runs", "undecided", "cpu_s",  "stop_reason"};
    return c;
}

void point_csv_fields(CsvWriter& w, const PointRow& p) {
    const bool known = std::isfinite(p.F_ex);
    const double nan = std::nan("");
    w.integer(p.id).integer(p.idx).number(p.L).number(p.h).number(p.E_cb).number(p.s_cb).integer(p.N);
    w.unsigned_integer(p.seed).text(to_string(p.status)).integer(p.round).boolean(p.bracketed).number(p.F_ex);
    w.number(known ? p.lo : nan).number(known ? p.hi : nan).number(known ? p.F_ex * p.L : nan);
    w.number(p.w).number(p.w_rel).integer(p.runs).integer(p.undecided).number(p.cpu_s).text(p.stop_reason);
}

const std::vector<std::string>& run_csv_columns() {
    static const std::vector<std::string> c{"point_id", "round",   "run_id",      "F",         "seed",
                                            "status",   "outcome", "stop_reason", "t_decided", "t_end",
                                            "events",   "cpu_s",   "wall_s",      "attempts",  "host"};
    return c;
}

void run_csv_fields(CsvWriter& w, std::int64_t point_id, const RunRow& r) {
    const bool done = r.status == RunStatus::Done;
    const bool decided = done && r.outcome != Outcome::Undecided;
    w.integer(point_id).integer(r.round).integer(r.id).number(r.F).unsigned_integer(r.seed).text(to_string(r.status));
    if (done)
        w.text(outcome_text(r.outcome));
    else
        w.empty();
    w.text(r.stop_reason);
    if (decided)
        w.number(r.t_decided);
    else
        w.empty();
    if (done)
        w.number(r.t_end);
    else
        w.empty();
    w.unsigned_integer(r.events).number(r.cpu_s).number(r.wall_s).integer(r.attempts).text(r.host);
}

const std::vector<std::string>& run_horizon_csv_columns() {
    static const std::vector<std::string> c{"horizon", "continued_from", "outcome_rho", "t_decided_rho"};
    return c;
}

void run_horizon_csv_fields(CsvWriter& w, const RunRow& r) {
    w.number(r.horizon > 0 ? r.horizon : scene_t_max(r.scene_json));
    std::string from;
    for (double T : continued_horizons(r.continued_from)) from += (from.empty() ? "" : ";") + csv_number(T);
    w.text(from);
    const bool done = r.status == RunStatus::Done;
    if (done && r.outcome_rho)
        w.text(outcome_text(r.outcome_rho));
    else
        w.empty();
    if (done && r.outcome_rho && r.outcome_rho != Outcome::Undecided)
        w.number(r.t_decided_rho);
    else
        w.empty();
}

const std::vector<std::string>& point_horizon_csv_columns() {
    static const std::vector<std::string> c = [] {
        std::vector<std::string> names;
        for (int k = 1; k <= kHorizonColumns; ++k) {
            const std::string T = "T" + std::to_string(k);
            for (const std::string& n : {T, "F_ex_" + T, "lo_" + T, "hi_" + T}) names.push_back(n);
        }
        return names;
    }();
    return c;
}

void point_horizon_csv_fields(CsvWriter& w, const PointRow& p, const std::vector<RunRow>& runs) {
    std::vector<HorizonEstimate> hs;
    try {
        const PointSpec spec = point_spec_from_json(p.point_json);
        hs = fex_by_horizon(spec.settings, run_fates(runs, spec.scene.t_max),
                            report_horizons(spec.scene.t_max, spec.t_max_long));
    } catch (const std::exception&) {
        hs.clear();  // a damaged row: no horizons
    }
    const double nan = std::nan("");
    for (int k = 0; k < kHorizonColumns; ++k) {
        if (k >= static_cast<int>(hs.size())) {
            w.empty().empty().empty().empty();
            continue;
        }
        const HorizonEstimate& h = hs[k];
        const bool any = h.e.flowing + h.e.arrested > 0;  // as observation_time: unknown until a run is decided
        w.number(h.T).number(any ? h.e.F_ex : nan).number(any ? h.e.lo : nan).number(any ? h.e.hi : nan);
    }
}

std::vector<std::string> with_columns(const std::vector<std::string>& first, const std::vector<std::string>& more) {
    std::vector<std::string> all = first;
    all.insert(all.end(), more.begin(), more.end());
    return all;
}

}  // namespace wetsweep
