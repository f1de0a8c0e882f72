// The store's points and runs as CSV columns (orchestrator/views/csv.hpp's dialect): the columns of
// the API's export.csv and `wetsweep export --csv`, which the report's points.csv and runs.csv
// start with (they add their own after them).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "orchestrator/views/csv.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep {

// point_id,idx,L,h,E_cb,s_cb,N,seed,status,round,bracketed,F_ex,lo,hi,F_ex_L,w,w_rel,runs,
// undecided,cpu_s,stop_reason (lo, hi, F_ex_L empty while F_ex is unknown; an open hi is inf).
const std::vector<std::string>& point_csv_columns();
void point_csv_fields(CsvWriter& w, const PointRow& p);

// point_id,round,run_id,F,seed,status,outcome,stop_reason,t_decided,t_end,events,cpu_s,wall_s,
// attempts,host (outcome and t_end empty until done, t_decided empty unless decided).
const std::vector<std::string>& run_csv_columns();
void run_csv_fields(CsvWriter& w, std::int64_t point_id, const RunRow& r);

// Appended after those of the export (scripts read the columns by position, so new ones only
// ever go at the end). Runs: horizon (the t_max it was run to; a run stored before
// continuations: its scene's), continued_from (the earlier horizons it was continued from,
// ';'-separated, empty when never continued), outcome_rho, t_decided_rho (the rho rule's
// second opinion; t empty unless it decided).
const std::vector<std::string>& run_horizon_csv_columns();
void run_horizon_csv_fields(CsvWriter& w, const RunRow& r);
// Points: F_ex against observation time (run_fates.hpp, as the API's observation_time) at up
// to three horizons, T1,F_ex_T1,lo_T1,hi_T1,...,hi_T3 (T = t_max, 2 t_max, 4 t_max up to
// t_max_long; a point with fewer horizons, or a damaged row, has the rest empty; F_ex, lo, hi
// empty while no run is decided at T; an open hi is inf).
const std::vector<std::string>& point_horizon_csv_columns();
void point_horizon_csv_fields(CsvWriter& w, const PointRow& p, const std::vector<RunRow>& runs);

// A column list followed by more columns.
std::vector<std::string> with_columns(const std::vector<std::string>& first, const std::vector<std::string>& more);

}  // namespace wetsweep
