#include "app/report/report_csv.hpp"
#include "orchestrator/spec/spec.hpp"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "app/report/report_format.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/views/ceiling_view.hpp"
#include "orchestrator/views/store_csv.hpp"

namespace wetsweep::app::report {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double run_C_f(const RunRow& r) {
    if (r.summary_json.empty()) return kNaN;
    try {
        const nlohmann::json s = parse_stored_json(r.summary_json);
        if (s.is_object() && s.contains("C_f") && s["C_f"].is_number()) return s["C_f"].get<double>();
    } catch (const std::exception&) {
    }
    return kNaN;
}

}  // namespace

std::string points_csv(const ReportData& rep) {
    // H: the box's height, which the API's points leave to the study's spec; a report mixing
    // boxes (fixed H = 7.5 and 10.5) needs it to say which box a row ran in.
    CsvWriter w(with_columns(point_csv_columns(), {"study_id", "H", "F_ex_L_lo", "F_ex_L_hi", "rel_half_width", "tolerance",
                                                   "C_f", "C_f_runs", "in_fits", "same_as", "message"}));
    for (const StudyInfo& s : rep.studies)
        for (std::size_t i : s.points) {
            const PointInfo& pi = rep.points[i];
            const PointRow& p = pi.row;
            point_csv_fields(w, p);
            const bool known = finite(p.F_ex);
            w.integer(s.row.id).number(stored_box_height(p.point_json)).number(known ? p.lo * p.L : kNaN).number(known ? p.hi * p.L : kNaN);
            w.number(rel_half_width(p)).number(pi.tolerance).number(pi.C_f).integer(pi.n_C_f).boolean(pi.fitted);
            if (pi.same_as)
                w.integer(pi.same_as);
            else
                w.empty();
            w.text(p.message);
            w.end_row();
        }
    return w.str();
}

std::string runs_csv(const ReportData& rep) {
    CsvWriter w(with_columns(
        run_csv_columns(), {"study_id", "failures", "started_at", "finished_at", "C_f", "lid_hits", "lid_hit_rate",
                            "engine_version", "verdict"}));
    for (const StudyInfo& s : rep.studies)
        for (std::size_t i : s.points) {
            const PointInfo& pi = rep.points[i];
            for (const RunRow& r : pi.runs) {
                run_csv_fields(w, pi.row.id, r);
                w.integer(s.row.id).integer(r.failures);
                w.number(r.started_at > 0 ? r.started_at : kNaN).number(r.finished_at > 0 ? r.finished_at : kNaN);
                w.number(run_C_f(r));
                // The lid after the hot start (orchestrator/views/ceiling_view.hpp): its hits, and
                // per particle per unit time; empty for a run without the record.
                const RunCeiling lid = run_ceiling(r);
                if (lid.known)
                    w.unsigned_integer(lid.hits_after_settling);
                else
                    w.empty();
                w.number(lid.known ? lid.hit_rate : kNaN);
                w.text(r.engine_version).text(r.verdict);
                w.end_row();
            }
        }
    return w.str();
}

}  // namespace wetsweep::app::report
