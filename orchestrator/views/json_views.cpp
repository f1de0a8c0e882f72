#include "orchestrator/views/json_views.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>

#include "orchestrator/views/ceiling_view.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/point/point_state.hpp"
#include "orchestrator/views/observation_time.hpp"
#include "orchestrator/views/store_csv.hpp"

namespace wetsweep::api_detail {

std::string iso_time(double t) {
    if (!std::isfinite(t) || t <= 0 || t > 253402300799.0) return "";  // up to 9999-12-31
    const std::time_t s = static_cast<std::time_t>(std::floor(t));
    std::tm tm{};
    gmtime_r(&s, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

json num_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// A stored value outside the bounds of orchestrator/spec/spec.hpp (from an older store or a
// hand-edited one) is shown as null, like text that is not JSON: the value itself could not be
// copied or written out without recursing as deep as it nests.
json parse_stored(const std::string& text) {
    if (text.empty()) return nullptr;
    json j = parse_stored_json(text);
    return j.is_discarded() ? json(nullptr) : j;
}

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

namespace {

// "name": ISO or null, "name_unix": seconds or null.
void put_time(json& j, const char* name, double t) {
    const std::string iso = iso_time(t);
    j[name] = iso.empty() ? json(nullptr) : json(iso);
    j[std::string(name) + "_unix"] = iso.empty() ? json(nullptr) : json(t);
}

// remaining_s: the CPU seconds to go spread over the workers the study can use (no more than
// its runs to go), as if it had them to itself.
json progress_json(const Progress& p, int workers) {
    const int used = std::max(1, std::min(std::max(1, workers), p.runs_to_go));
    auto known = [](double v) { return v >= 0 ? num_or_null(v) : json(nullptr); };
    return {{"points_total", p.points_total},
            {"points_done", p.points_done},
            {"points_complete", p.points_complete},
            {"points_failed", p.points_failed},
            {"points_running", p.points_running},
            {"runs_done", p.runs_done},
            {"runs_running", p.runs_running},
            {"runs_queued", p.runs_queued},
            {"runs_failed", p.runs_failed},
            {"cpu_s", p.cpu_s},
            {"runs_expected", p.runs_expected >= 0 ? json(p.runs_expected) : json(nullptr)},
            {"runs_to_go", p.runs_to_go >= 0 ? json(p.runs_to_go) : json(nullptr)},
            {"remaining_cpu_s", known(p.remaining_s)},
            {"remaining_s", p.remaining_s >= 0 ? known(p.remaining_s / used) : json(nullptr)},
            {"workers", used},
            {"fraction", p.points_total > 0 ? json(static_cast<double>(p.points_done) / p.points_total) : json(0.0)}};
}

bool run_done(const RunRow& r) { return r.status == RunStatus::Done; }

}  // namespace

json study_links(std::int64_t id, bool all) {
    const std::string self = "/api/studies/" + std::to_string(id);
    if (!all) return {{"self", self}};
    return {{"self", self}, {"points", self + "/points"}, {"fit", self + "/fit"}, {"export", self + "/export.csv"}};
}

json study_summary(const StudyRow& s, int workers) {
    json j = {{"id", s.id},
              {"name", s.name},
              {"status", to_string(s.status)},
              {"priority", s.priority},
              {"progress", progress_json(s.progress, workers)}};
    put_time(j, "created_at", s.created_at);
    put_time(j, "updated_at", s.updated_at);
    put_time(j, "finished_at", s.finished_at);
    j["links"] = study_links(s.id, false);
    return j;
}

json study_detail(const StudyRow& s, int workers) {
    json j = study_summary(s, workers);
    json spec = parse_stored(s.spec_json);
    j["description"] = spec.is_object() && spec.contains("description") && spec["description"].is_string()
                           ? spec["description"]
                           : json("");
    j["message"] = s.message;
    j["spec"] = std::move(spec);
    j["links"] = study_links(s.id, true);
    return j;
}

json point_view(const PointRow& p) {
    const bool known = std::isfinite(p.F_ex);
    const json lo = known ? num_or_null(p.lo) : json(nullptr);
    const json hi = known ? num_or_null(p.hi) : json(nullptr);  // +inf: open
    json j = {{"id", p.id},
              {"study_id", p.study_id},
              {"idx", p.idx},
              {"L", p.L},
              {"h", p.h},
              {"E_cb", p.E_cb},
              {"s_cb", p.s_cb},
              {"N", p.N},
              {"H", num_or_null(stored_box_height(p.point_json))},
              {"seed", std::to_string(p.seed)},
              {"status", to_string(p.status)},
              {"round", p.round},
              {"bracketed", p.bracketed},
              {"F_ex", num_or_null(p.F_ex)},
              {"interval", json::array({lo, hi})},
              {"lo", lo},
              {"hi", hi},
              {"F_ex_L", known ? num_or_null(p.F_ex * p.L) : json(nullptr)},
              {"w", num_or_null(p.w)},
              {"w_rel", num_or_null(p.w_rel)},
              {"runs", p.runs},
              {"undecided", p.undecided},
              {"cpu_s", p.cpu_s},
              {"stop_reason", p.stop_reason},
              {"message", p.message}};
    // The rho rule's second opinion: F_ex from its verdicts with the same estimator, and the
    // number of done runs the two rules call differently.
    const bool known_rho = std::isfinite(p.F_ex_rho);
    j["second_opinion"] = {{"criterion", "rho"},
                           {"runs_disagreeing", p.disagreeing},
                           {"F_ex", num_or_null(p.F_ex_rho)},
                           {"interval", json::array({known_rho ? num_or_null(p.lo_rho) : json(nullptr),
                                                     known_rho ? num_or_null(p.hi_rho) : json(nullptr)})},
                           {"F_ex_L", known_rho ? num_or_null(p.F_ex_rho * p.L) : json(nullptr)}};
    put_time(j, "updated_at", p.updated_at);
    const std::string self = "/api/studies/" + std::to_string(p.study_id) + "/points/" + std::to_string(p.id);
    j["links"] = {{"self", self}, {"runs", self + "/runs"}};
    return j;
}

// The point's part in its study's location prior (protocol.location_prior "study",
// orchestrator/point/study_prior.hpp); null without one.
json location_prior_view(const PointSpec& ps) {
    if (ps.location_prior == LocationPriorRole::Off) return nullptr;
    const bool pilot = ps.location_prior == LocationPriorRole::Pilot;
    const LocationPrior& l = ps.settings.location;
    const bool given = !pilot && ps.location_frozen && l.given;
    std::string note;
    if (pilot) note = "a pilot: measured from F_guess, its estimate predicts the study's other points";
    else if (!ps.location_frozen) note = "waiting for the study's pilots to finish";
    else if (!given) note = "no prediction (" + ps.location_model + "): started from F_guess";
    return {{"role", pilot ? "pilot" : "predicted"},
            {"frozen", ps.location_frozen},
            {"F_ex", given ? json(l.F) : json(nullptr)},
            {"F_ex_L", given ? json(l.F * ps.scene.L) : json(nullptr)},
            {"rel_error", given ? json(l.ln_sd) : json(nullptr)},
            {"w_rel", given ? json(l.w_rel) : json(nullptr)},
            {"model", given ? json(ps.location_model) : json(nullptr)},
            {"points", ps.location_frozen ? l.points : 0},
            {"note", note}};
}

json point_detail(const PointRow& p, const std::vector<RunRow>& runs) {
    json j = point_view(p);
    j["settings"] = parse_stored(p.point_json);
    // F_ex against observation time (orchestrator/measure/horizons.hpp) and the study's location
    // prior; null for a damaged row.
    try {
        const PointSpec ps = point_spec_from_json(p.point_json);
        j["observation_time"] = horizons_json(ps, runs, p.F_ex);
        j["location_prior"] = location_prior_view(ps);
    } catch (const std::exception&) {
        j["observation_time"] = nullptr;
        j["location_prior"] = nullptr;
    }
    json list = json::array();
    for (const RunRow& r : runs) list.push_back(run_view(r, false, false));
    j["runs"] = std::move(list);
    j["ceiling"] = point_ceiling_view(p, runs);
    return j;
}

json run_view(const RunRow& r, bool detail, bool with_series) {
    const bool done = run_done(r);
    json j = {{"id", r.id}};
    if (r.round >= 0) j["round"] = r.round;
    j.update({{"F", r.F},
              {"seed", std::to_string(r.seed)},
              {"status", to_string(r.status)},
              {"outcome", done && r.outcome ? json(to_string(*r.outcome)) : json(nullptr)},
              {"stop_reason", r.stop_reason},
              {"verdict", r.verdict},
              {"outcome_rho", done && r.outcome_rho ? json(to_string(*r.outcome_rho)) : json(nullptr)},
              {"verdict_rho", r.verdict_rho},
              {"t_decided_rho",
               done && r.outcome_rho && r.outcome_rho != Outcome::Undecided ? num_or_null(r.t_decided_rho) : json(nullptr)},
              {"t_decided", done && r.outcome != Outcome::Undecided ? num_or_null(r.t_decided) : json(nullptr)},
              {"t_end", done ? num_or_null(r.t_end) : json(nullptr)},
              {"horizon", r.horizon > 0 ? json(r.horizon) : json(nullptr)},
              {"continued_from", continued_horizons(r.continued_from)},
              {"events", r.events},
              {"cpu_s", r.cpu_s},
              {"wall_s", r.wall_s},
              {"attempts", r.attempts},
              {"failures", r.failures},
              {"host", r.host},
              {"engine_version", r.engine_version}});
    put_time(j, "created_at", r.created_at);
    put_time(j, "started_at", r.started_at);
    put_time(j, "finished_at", r.finished_at);
    const std::string self = "/api/runs/" + std::to_string(r.id);
    j["links"] = {{"self", self}, {"series", self + "?series=1"}};
    if (detail) {
        j["summary"] = parse_stored(r.summary_json);
        j["scene"] = parse_stored(r.scene_json);
        j["dir"] = r.dir;
        j["job_id"] = r.job_id;
    }
    j["ceiling"] = run_ceiling_view(r);
    if (with_series) j["series"] = parse_stored(r.series_json);
    return j;
}

json run_ceiling_view(const RunRow& r) {
    const RunCeiling c = run_ceiling(r);
    if (!c.known) return nullptr;
    return {{"t_settled", num_or_null(c.t_settled)},
            {"hits_after_settling", c.hits_after_settling},
            {"t_first_hit", num_or_null(c.t_first_hit)},
            {"t_judged", num_or_null(c.t_judged)},
            {"touched_while_judged", c.touched_while_judged},
            {"hits_while_judged", c.hits_while_judged >= 0 ? json(c.hits_while_judged) : json(nullptr)},
            {"hit_rate", num_or_null(c.hit_rate)}};
}

json point_ceiling_view(const PointRow& p, const std::vector<RunRow>& runs) {
    const PointCeiling c = point_ceiling(runs, p.F_ex, p.lo, p.hi);
    return {{"runs_known", c.runs_known},
            {"runs_touched", c.runs_touched},
            {"runs_near_F_ex", c.runs_near},
            {"runs_near_F_ex_touched", c.runs_near_touched},
            {"near_F_ex_hit_rate", num_or_null(c.near_hit_rate)},
            {"flag", ceiling_flag_word(c.flag)},
            {"measuring_model_F_ex", c.flag == CeilingFlag::Unknown ? json(nullptr) : json(!ceiling_warns(c))},
            {"note", point_ceiling_note(c)}};
}

json event_view(const EventRow& e) {
    auto id_or_null = [](std::int64_t v) { return v > 0 ? json(v) : json(nullptr); };
    json j = {{"id", e.id}, {"kind", e.kind}, {"message", e.message}};
    put_time(j, "at", e.at);
    j["study_id"] = id_or_null(e.study_id);
    j["point_id"] = id_or_null(e.point_id);
    j["run_id"] = id_or_null(e.run_id);
    return j;
}

std::string points_csv(const std::vector<std::pair<PointRow, std::vector<RunRow>>>& points) {
    CsvWriter w(with_columns(point_csv_columns(), point_horizon_csv_columns()));
    for (const auto& [p, runs] : points) {
        point_csv_fields(w, p);
        point_horizon_csv_fields(w, p, runs);
        w.end_row();
    }
    return w.str();
}

std::string runs_csv(const std::vector<std::pair<std::int64_t, std::vector<RunRow>>>& runs_by_point) {
    CsvWriter w(with_columns(run_csv_columns(), run_horizon_csv_columns()));
    for (const auto& [pid, runs] : runs_by_point)
        for (const RunRow& r : runs) {
            run_csv_fields(w, pid, r);
            run_horizon_csv_fields(w, r);
            w.end_row();
        }
    return w.str();
}

}  // namespace wetsweep::api_detail
