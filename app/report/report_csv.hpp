// The report's points.csv and runs.csv: the columns of the API's export.csv (one dialect,
// orchestrator/views/csv.hpp) up to its horizon columns, followed by the report's own (F_ex
// against observation time is in report.md).
#pragma once

#include <string>

#include "app/report/report_model.hpp"

namespace wetsweep::app::report {

// export.csv?kind=points's columns, then study_id, H (the box), F_ex_L_lo, F_ex_L_hi, rel_half_width,
// tolerance, C_f, C_f_runs, in_fits (given to the fits), same_as (the point standing for it),
// message.
std::string points_csv(const ReportData& rep);
// export.csv?kind=runs's columns, then study_id, failures, started_at, finished_at (unix
// seconds), C_f, lid_hits and lid_hit_rate (ceiling hits after the hot start, and per particle
// per unit time), engine_version, verdict.
std::string runs_csv(const ReportData& rep);

}  // namespace wetsweep::app::report
