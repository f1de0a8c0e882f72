// Inside the API server: the JSON (and CSV) shapes of the store's rows, as server/API.md
// documents them. Unknown values are null, never 0 or NaN; seeds are decimal strings.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "orchestrator/store/store.hpp"

namespace wetsweep::api_detail {

using nlohmann::json;

// "2025-03-01T12:00:05Z" (UTC, to the second); "" for t <= 0 or not finite.
std::string iso_time(double unix_s);
// A finite number, or null.
json num_or_null(double v);
// Parses stored JSON text into a value; null for empty or damaged text.
json parse_stored(const std::string& text);
// Serializes for a response (invalid UTF-8 in stored text is replaced, never a throw).
std::string dump(const json& j);

json study_links(std::int64_t id, bool all);
// workers: the daemon's, for progress.remaining_s (wall-clock); 0 when not known (counted as 1).
json study_summary(const StudyRow& s, int workers = 0);
json study_detail(const StudyRow& s, int workers = 0);
json point_view(const PointRow& p);
// The point with its settings (point_json) and runs.
json point_detail(const PointRow& p, const std::vector<RunRow>& runs);
// A run in a list (with its round when it has one); detail: summary, scene, dir, job_id;
// with_series: series (null when absent).
json run_view(const RunRow& r, bool detail, bool with_series);
json event_view(const EventRow& e);
// Ceiling hits after the hot start (ceiling_view.hpp): a run's record (null when it has none)
// and a point's count over its runs, with the flag and its note in words.
json run_ceiling_view(const RunRow& r);
json point_ceiling_view(const PointRow& p, const std::vector<RunRow>& runs);

// The points with their runs (for F_ex against observation time, whose columns follow the
// point's: store_csv.hpp).
std::string points_csv(const std::vector<std::pair<PointRow, std::vector<RunRow>>>& points);
// One line per (point, run) link: the runs of each point, in order, their horizon columns last.
std::string runs_csv(const std::vector<std::pair<std::int64_t, std::vector<RunRow>>>& runs_by_point);

}  // namespace wetsweep::api_detail
