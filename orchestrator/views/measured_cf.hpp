// C_f measured by the engine at a grid point: the first Fourier coefficient of the flow
// profile v_y(x) relative to its amplitude (engine/MODEL.md), from the runs that flowed at the
// amplitudes nearest F_ex (an arrested run has no flow profile worth the name). The fits use
// it to turn the master model's constants into nu and C_U dh (orchestrator/measure/fits.hpp).
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

#include "orchestrator/store/store.hpp"

namespace wetsweep {

struct MeasuredCf {
    double C_f = std::numeric_limits<double>::quiet_NaN();  // NaN: no flowing run with a profile
    int runs = 0;                                           // runs averaged
};

// The mean C_f (summary_json "C_f") of the `nearest` done, flowing runs closest to F_ex.
MeasuredCf measured_C_f(const std::vector<RunRow>& runs, double F_ex, std::size_t nearest = 4);

}  // namespace wetsweep
