// The engine's version: it changes whenever the trajectories do, so that runs stored by another
// engine are never reused (it is part of every run key, orchestrator/daemon/daemon.cpp) and every
// result says which engine made it. Independent of the project's version.
#pragma once

namespace wetsweep {

// 3: flat list-region cylinder (theta = 20 degrees instead of 45) and kick_dt 0.1 by default
//    (0.05 before; a paired measurement at L = 20 found the same F_arr to +-1.4%, docs/journal.md
//    2026-12-24); 2: kick-drift-kick forcing (all particles at the same instants, pair rules at the velocities
//    of the moment); 1 (reported as the project version 0.1.0): staggered per-particle kicks.
inline constexpr char kEngineVersion[] = "3";

}  // namespace wetsweep
