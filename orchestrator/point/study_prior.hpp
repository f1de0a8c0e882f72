// A width prior learned across a study's points (protocol.w_prior = "study"; the model is
// fit_width_prior in orchestrator/measure/estimator.hpp).
//
// Every point of such a study starts with the flat prior. A point that is a pilot (bracketed
// with kWidthPriorPilotRuns decided runs) and not done waits for the others (decide() says
// Wait); once every point of the study is a pilot or has finished, the prior of each waiting
// point is fitted from the others' runs at that moment and frozen into its settings, and the
// points go on with it. What the points hold at that moment depends only on their own rounds,
// so the priors, and every later round, do not depend on timing, workers or restarts. A point
// done while a pilot keeps the flat prior (its estimate is final).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "orchestrator/point/point.hpp"

namespace wetsweep {

// The points of one study (those whose settings could be read: a damaged point fails on its
// own and neither blocks nor informs the others). Empty when the prior is not to be frozen now
// (a point still running short of a pilot, a prior frozen already, not a study-prior study);
// else the settings of each point that goes on, with the frozen prior.
std::vector<std::pair<std::int64_t, PointSpec>> frozen_width_priors(const std::vector<PointState>& points);

}  // namespace wetsweep
