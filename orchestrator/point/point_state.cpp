#include "orchestrator/point/point_state.hpp"

#include <nlohmann/json.hpp>

#include "orchestrator/spec/spec.hpp"

namespace wetsweep {

using nlohmann::json;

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

namespace {
// A done run as a point sees it (run_fates).
RunFate fate_of(const RunRow& r, double t_max) {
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
    // The rho rule's verdict as the point sees it: at a horizon shorter than the run went to,
    // only a call made by then counts (else it was undecided then).
    f.second = r.outcome_rho;  // parsed (and refused when unknown) where the store read it
    f.second_t_decided = r.t_decided_rho;
    const bool cut = f.horizon < (r.horizon > 0 ? r.horizon : t_max);
    if (cut && !(r.t_decided_rho <= f.horizon)) f.second = Outcome::Undecided;
    return f;
}
}  // namespace

std::vector<RunFate> run_fates(const std::vector<RunRow>& runs, double t_max) {
    std::vector<RunFate> out;
    for (const RunRow& r : runs)
        if (r.status == RunStatus::Done) out.push_back(fate_of(r, t_max));
    return out;
}

PointState point_state(const PointRow& row, const PointSpec& spec, const std::vector<RunRow>& runs) {
    PointState pt;
    pt.id = row.id;
    pt.study_id = row.study_id;
    pt.status = row.status;
    pt.round = row.round;
    pt.message = row.message;
    pt.spec = spec;
    for (const RunRow& r : runs) {
        SeenRun s;
        s.id = r.id;
        s.status = r.status;
        s.fate.F = r.F;
        s.fate.seed = r.seed;
        if (s.status == RunStatus::Done) {
            s.fate = fate_of(r, spec.scene.t_max);
        } else if (s.status == RunStatus::Failed) {
            s.failure = r.stop_reason;
        } else if (const std::optional<RunFate> f = earlier_fate(r)) {
            s.fate = *f;
            s.earlier = true;
        }
        pt.runs.push_back(std::move(s));
    }
    return pt;
}

}  // namespace wetsweep
