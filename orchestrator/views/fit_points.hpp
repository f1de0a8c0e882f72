// Which stored points enter the collapse fits: the one rule that the API
// (GET /api/fit, GET /api/studies/{id}/fit), `wetsweep report` and its fits.json share.
#pragma once

#include <cstdint>
#include <vector>

#include "orchestrator/measure/fits.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep {

struct FitSelection {
    std::vector<FitPoint> points;  // given to fit_all(), in the order of the rows given
    // Parallel to the rows given: the point that stands for this one in the fits (its own id
    // when it is its group's representative), and whether it was given to the fits.
    std::vector<std::int64_t> stands_for;
    std::vector<bool> fitted;
    int distinct = 0;  // distinct points among the rows (shared ones counted once)
    int complete = 0;  // distinct points whose representative is complete (= points.size())
};

// The rule: complete points only, a point shared by several studies counted once.
// - Complete only: a running point's interval still shrinks and may still move; a fit over it
//   would change from one request to the next, and the report could not be reproduced.
// - Shared once: points with the same parameters (L, h, E_cb, s_cb) and seed share their runs
//   (a run is stored once, by its run key), so they are one measurement, not several; counting
//   one per study would double its weight and shrink the fits' errors, as a master study and
//   its sections did when they crossed at a common centre.
// Among a group the best evidence stands for all: complete, then bracketed, then more runs,
// then the narrower interval, then the lower id. C_f: each row's measured C_f (NaN: unknown),
// parallel to rows.
FitSelection select_fit_points(const std::vector<PointRow>& rows, const std::vector<double>& C_f);

}  // namespace wetsweep
