// A grid point as stored (points.point_json): the scene of its runs (F = 0), the estimator's
// settings, the criterion's switches and the batch size, so the daemon can rebuild the
// PointSpec exactly after a restart.
#pragma once

#include <string>

#include "orchestrator/spec/spec.hpp"

namespace wetsweep {

std::string point_spec_json(const PointSpec& p);
// Throws std::runtime_error naming what is wrong (a damaged row).
PointSpec point_spec_from_json(const std::string& text);
// The box's height (its ceiling, H) of a stored point's scene; NaN when the text has none (a
// damaged row, or one made by a test without a scene). Never throws.
double stored_box_height(const std::string& text);

}  // namespace wetsweep
