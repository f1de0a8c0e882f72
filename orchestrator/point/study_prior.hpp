// What a study's points learn from each other: the width of the step (protocol.w_prior =
// "study"; the model is fit_width_prior in orchestrator/measure/estimator.hpp) and where the step
// lies (protocol.location_prior = "study"; the prediction is predict_F_ex in
// orchestrator/measure/fits.hpp, what the estimator does with it LocationPrior in estimator.hpp).
//
// The width. Every point of such a study starts with the flat prior. A point that is a pilot
// (bracketed with kWidthPriorPilotRuns decided runs) and not done waits for the others (decide()
// says Wait); once every point of the study is a pilot or has finished, the prior of each waiting
// point is fitted from the others' runs at that moment and frozen into its settings, and the
// points go on with it. What the points hold at that moment depends only on their own rounds,
// so the priors, and every later round, do not depend on timing, workers or restarts. A point
// done while a pilot keeps the flat prior (its estimate is final). A point waiting for the
// location prior (it has no run yet) neither blocks that freeze nor informs it: it gets the
// frozen width prior and starts with it later.
//
// The location. The study's pilots (its cheapest points, orchestrator/spec/spec.cpp) are measured
// from F_guess as without the key; every other point waits, with no run. Once every pilot has
// finished, each waiting point's F_ex is predicted from the complete pilots' estimates (the
// section through it, or the master model) with the prediction's error, frozen into its
// settings with the width the study's points share (the frozen width prior's median when there
// is one, else the pilots' median w_rel), and the points start from it. The pilots' runs are
// final when they are read, so the predictions, too, do not depend on timing, workers or
// restarts. When no prediction can be made (too few complete pilots, a design the fit cannot
// use), the point starts from F_guess and its frozen settings say why.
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

// Likewise for the location prior: empty while a pilot of the study has not finished (or when
// no point waits for it); else the settings of each waiting point, with its prediction frozen.
std::vector<std::pair<std::int64_t, PointSpec>> frozen_location_priors(const std::vector<PointState>& points);

}  // namespace wetsweep
