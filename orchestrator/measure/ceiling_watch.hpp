// Ceiling hits after the hot start: whether a run's bed touched the top wall while it was
// being judged (the literature's flows never do; a run whose bed does is not measuring the
// model's F_ex). The engine counts the hits per sample interval (Sample::ceiling_hits); this
// says when the hot start is over and counts what comes after.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/engine.hpp"

namespace wetsweep {

struct CeilingWatch {
    // The hot start is over at the first sample where the ruptures have dissipated the start's
    // kinetic energy (dissipated >= kinetic at t = 0: 60 E_cb per particle at T_g = 40 E_cb,
    // t ~ 4). Until then the gas is hot enough to reach any ceiling; its hits say nothing
    // about the bed. A run whose hot start never ends has t_settled < 0.
    double t_settled = -1;
    std::uint64_t hits = 0;      // ceiling hits in the sample intervals that end after t_settled
    double t_first_hit = -1;     // end of the first such interval that holds a hit (< 0: none);
                                 // the hit lies within one sample_dt before it
    std::uint64_t hits_hot_start = 0;  // hits before (a hot gas's, expected)
};

CeilingWatch watch_ceiling(const std::vector<Sample>& series);

}  // namespace wetsweep
