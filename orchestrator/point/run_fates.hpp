// The stored runs of a point as the fates F_ex(T) is estimated from
// (orchestrator/measure/horizons.hpp): how a point sees a run at the horizon it watches it to.
#pragma once

#include <optional>
#include <vector>

#include "orchestrator/measure/horizons.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep {

// The done runs (others are left out) as a point sees them: a run without a stored horizon ran
// to t_max; a run of a point's list (watched_to >= 0) run further than that point watches it
// (for another point) is what it was at the point's horizon (continued_from holds that: it
// was undecided then). Outside a point (watched_to < 0), as far as it was run.
std::vector<RunFate> run_fates(const std::vector<RunRow>& runs, double t_max);
// A run queued or running again to a longer horizon, as it was at the last horizon it reached
// (undecided there, or it would not have been continued); none for any other run.
std::optional<RunFate> earlier_fate(const RunRow& run);
// The horizons a run was continued from (continued_from's "T"s; plain numbers are read too).
std::vector<double> continued_horizons(const std::string& continued_from);


}  // namespace wetsweep
