// The engine's version: it changes whenever the trajectories do, so that runs stored by another
// engine are never reused (it is part of every run key, orchestrator/daemon/daemon.cpp) and every
// result says which engine made it. Independent of the project's version.
#pragma once

namespace wetsweep {

// 2: kick-drift-kick forcing (all particles at the same instants, pair rules at the velocities
//    of the moment); 1 (reported as the project version 0.1.0): staggered per-particle kicks.
inline constexpr char kEngineVersion[] = "2";

}  // namespace wetsweep
