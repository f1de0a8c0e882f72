// A point's state as data, from its stored rows: its settings, its status and round, and its
// runs as the point sees them at the horizon it watches each to. This is the one place a stored
// run (RunRow) becomes what a point sees; the decision on that state is point.hpp's, and the
// fates F_ex(T) is estimated from are orchestrator/measure/horizons.hpp's.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "orchestrator/measure/horizons.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep {

// One run as the point sees it. A done run is its fate at the horizon the point watches it to
// (a run continued further for another point is, for this one, what it was then), with the rho
// rule's verdict at that horizon beside it (fate.second).
struct SeenRun {
    std::int64_t id = 0;
    RunStatus status = RunStatus::Queued;
    RunFate fate;         // done runs: as the point sees it (F and seed always)
    std::string failure;  // failed runs: why
    // A run being continued to a longer horizon: fate holds what it was at the last horizon it
    // reached, which a point measuring "arrested by T" still knows at T while the run goes on.
    bool earlier = false;
};

// A finished point of another study that measures what this one does (point.hpp,
// same_measurement), every run of it done on this engine: the daemon finds one for a point that
// has no run yet, and its runs may start this one (decide).
struct Twin {
    std::int64_t point_id = 0, study_id = 0;
    std::string study_name;
    int runs = 0;  // its runs (all done)
};

struct PointState {
    std::int64_t id = 0, study_id = 0;
    WorkStatus status = WorkStatus::Queued;
    int round = 0;
    std::string message;        // as stored (a complete point restated by today's rules: worth_reopening)
    PointSpec spec;
    std::vector<SeenRun> runs;  // in the store's order (the decision sorts what it needs)
    std::optional<Twin> twin;   // looked for only while the point has no run
};

// The state from stored rows.
PointState point_state(const PointRow& row, const PointSpec& spec, const std::vector<RunRow>& runs);

// The done runs (others are left out) as a point sees them: a run without a stored horizon ran
// to t_max; a run of a point's list (watched_to >= 0) run further than that point watches it
// (for another point) is what it was at the point's horizon (continued_from holds that: it
// was undecided then). Outside a point (watched_to < 0), as far as it was run.
std::vector<RunFate> run_fates(const std::vector<RunRow>& runs, double t_max);
// A run queued or running again to a longer horizon, as it was at the last horizon it reached
// (undecided there, or it would not have been continued); none for any other run.
std::optional<RunFate> earlier_fate(const RunRow& run);
// continued_horizons (the horizons a run was continued from): orchestrator/store/store.hpp.

}  // namespace wetsweep
