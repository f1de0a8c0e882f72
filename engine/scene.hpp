// A scene: everything that defines one engine run, in the model's units (m = d = g = 1).
// Plain data plus validation; reading it from JSON is the command line's job (app/).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace wetsweep {

inline constexpr double kPhiRcp = 0.64;          // random close packing, defines h
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kSphereVolume = kPi / 6.0;  // d = 1
inline constexpr double kMaxBoxPacking = 0.5;    // random start needs room (see init.cpp)
inline constexpr double kMaxSide = 1e6;          // longest side (L, aspect L, H, h) a scene may ask for
inline constexpr double kMaxCells = 1e8;         // cells of the engine's cell list a scene may need

struct Scene {
    double L = 0.0;           // box length along x (the forcing wavelength); required
    double aspect = 2.0;      // L_y = aspect * L
    double h = 0.0;           // filling height at random close packing; or give N
    std::int64_t N = 0;       // particle number; derived from h when 0
    double H = 0.0;           // box height; 1.5 h when 0
    // The hot start's particles are placed below this height (a tall box started low, to tell
    // a low ceiling from the potential energy of a start spread over a tall box); 0: the whole box.
    double start_height = 0.0;
    double E_cb = 0.375;      // bridge energy
    double s_cb = 1.0 / 16.0; // rupture distance (bridge reaches r = 1 + s_cb)
    double F = 0.0;           // forcing amplitude, F cos(2 pi x / L) along +y; required
    // "cosine": the shear force above; "uniform": F along +y whatever x (a plain body force,
    // which only moves the centre of mass: y is periodic)
    std::string field = "cosine";
    std::uint64_t seed = 1;
    double t_max = 100.0;
    double sample_dt = 0.5;
    double T0_over_Ecb = 40.0;  // initial granular temperature in units of E_cb
    // Forcing accuracy knob: every kick_dt all particles take the force as an impulse at once
    // (kick-drift-kick, second order in kick_dt; engine/MODEL.md).
    double kick_dt = 0.1;
    // Engine knob, not physics: neighbour lists hold pairs within 1 + s_cb + nl_skin.
    double nl_skin = 0.4;
    // Engine knob, not physics: "fixed" list regions, or regions that move with the bed's flow
    // along y ("flow": far fewer list rebuilds in a flowing bed; other rounding, so other runs).
    std::string list_frame = "fixed";
};

struct FieldError {
    std::string field;
    std::string reason;
};

// Fills in N (from h) and H (1.5 h) and checks everything that can be wrong with the scene.
// Returns every error found, each naming its field; the scene is usable only if none.
std::vector<FieldError> complete_and_validate(Scene& s);

// N = round(phi_rcp * L * A L * h / (pi / 6)).
std::int64_t particles_for_height(double L, double aspect, double h);

}  // namespace wetsweep
