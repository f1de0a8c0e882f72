// From a scene to a running engine: the engine configuration and the random start of the
// model (uniform positions without overlap at the box's packing fraction, Maxwell velocities
// at T0 with zero total momentum), deterministic in the scene's seed.
#pragma once

#include <vector>

#include "engine/engine.hpp"
#include "engine/scene.hpp"

namespace wetsweep {

// The engine configuration of a completed, valid scene.
EngineConfig config_for(const Scene& s);

struct InitialState {
    std::vector<Vec3> pos, vel;
};

// Random sequential addition jams near packing fraction 0.38, below the 0.43 of the default
// box, so particles are put on randomly chosen sites of a lattice whose sites are more than a
// diameter apart and the lattice is melted by a hard-sphere run (no gravity, no bridges,
// walls on) of about 20 collisions per particle. Velocities are then drawn afresh.
InitialState initial_state(const Scene& s);

// Reorders particles (positions with their velocities) along the box in columns of about
// two diameters, bottom to top within a column, so that neighbours sit close in memory: a
// bed barely moves, and the engine's neighbour loops then stay in cache.
void sort_spatially(std::vector<Vec3>& pos, std::vector<Vec3>& vel, double Lx, double Ly);

// Gaussian velocities of granular temperature T (m <|v - <v>|^2> / 3 = T exactly) and zero
// total momentum.
std::vector<Vec3> maxwell_velocities(std::size_t n, double T, std::uint64_t seed);

}  // namespace wetsweep
