#include "engine/scene.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "engine/geometry.hpp"

namespace wetsweep {

std::int64_t particles_for_height(double L, double aspect, double h) {
    return std::llround(kPhiRcp * L * aspect * L * h / kSphereVolume);
}

namespace {
bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }
std::string str(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
}
}  // namespace

std::vector<FieldError> complete_and_validate(Scene& s) {
    std::vector<FieldError> err;
    auto need_positive = [&](const char* name, double v) {
        if (!finite_positive(v)) {
            err.push_back({name, "must be a finite number > 0, got " + str(v)});
            return false;
        }
        return true;
    };
    const bool L_ok = need_positive("L", s.L);
    const bool A_ok = need_positive("aspect", s.aspect);
    need_positive("E_cb", s.E_cb);
    need_positive("s_cb", s.s_cb);
    need_positive("t_max", s.t_max);
    need_positive("sample_dt", s.sample_dt);
    need_positive("T0_over_Ecb", s.T0_over_Ecb);
    need_positive("kick_dt", s.kick_dt);
    need_positive("nl_skin", s.nl_skin);
    if (s.list_frame != "fixed" && s.list_frame != "flow")
        err.push_back({"list_frame", "must be \"fixed\" or \"flow\", got \"" + s.list_frame + "\""});
    if (s.field != "cosine" && s.field != "uniform")
        err.push_back({"field", "must be \"cosine\" or \"uniform\", got \"" + s.field + "\""});
    if (!std::isfinite(s.F) || s.F < 0.0) err.push_back({"F", "must be a finite number >= 0, got " + str(s.F)});
    if (s.s_cb > 0.5) err.push_back({"s_cb", "must be <= 0.5 (a bridge longer than a radius is outside the model)"});
    if (std::isfinite(s.t_max) && std::isfinite(s.sample_dt) && s.sample_dt > 0 && s.t_max / s.sample_dt > 1e7)
        err.push_back({"sample_dt", "gives more than 1e7 samples over t_max"});

    const bool h_given = s.h != 0.0;
    if (h_given && !finite_positive(s.h)) err.push_back({"h", "must be a finite number > 0, got " + str(s.h)});
    if (s.N < 0) err.push_back({"N", "must be > 0"});
    if (h_given && s.N > 0) err.push_back({"N", "give either h or N, not both"});
    if (!h_given && s.N == 0) err.push_back({"h", "one of h or N is required"});
    // Sides past kMaxSide are refused before any is divided into cells or particles: a cell
    // count must fit an int, and N (about L^2 h) an int64, long before the particle limit says no.
    const std::string max_side = "<= " + std::to_string(static_cast<long long>(kMaxSide)) + " diameters";
    const bool sides_ok = L_ok && A_ok && s.L <= kMaxSide && s.aspect * s.L <= kMaxSide;
    if (L_ok && A_ok && !sides_ok)
        err.push_back({"L", "L and aspect*L must be " + max_side + ", got L = " + str(s.L) + " and aspect*L = " + str(s.aspect * s.L)});
    if (h_given && finite_positive(s.h) && s.h > kMaxSide) err.push_back({"h", "must be " + max_side + ", got " + str(s.h)});
    const double cell = 1.0 + s.s_cb + s.nl_skin;
    // the engine's own test (engine.cpp, setup_derived): at least 3 whole cells per side
    if (sides_ok && std::isfinite(cell) && (geom::cells_along(s.L, cell) < 3 || geom::cells_along(s.aspect * s.L, cell) < 3))
        err.push_back({"L", "box too small for the cell list: L and aspect*L must be >= 3 (1 + s_cb + nl_skin) = " +
                                str(3.0 * cell)});
    if (!err.empty()) return err;

    if (h_given) s.N = particles_for_height(s.L, s.aspect, s.h);
    else s.h = s.N * kSphereVolume / (kPhiRcp * s.L * s.aspect * s.L);
    if (s.N < 1) err.push_back({"h", "gives no particle (N = 0)"});
    if (s.N > 20'000'000) err.push_back({"N", "above the engine's limit of 2e7 particles"});
    if (s.H == 0.0) s.H = 1.5 * s.h;
    if (!finite_positive(s.H)) {
        err.push_back({"H", "must be a finite number > 0, got " + str(s.H)});
        return err;
    }
    if (s.H < 2.0) err.push_back({"H", "must be >= 2 (room for a particle to move between floor and ceiling)"});
    if (s.H > kMaxSide) {
        err.push_back({"H", "must be " + max_side + ", got " + str(s.H)});
        return err;
    }
    if (std::isfinite(cell)) {  // the engine's cell list (engine.cpp, setup_derived), one int head per cell
        const double cells = static_cast<double>(geom::cells_along(s.L, cell)) * geom::cells_along(s.aspect * s.L, cell) *
                             std::max(1, geom::cells_along(s.H, cell));
        if (cells > kMaxCells)
            err.push_back({"L", "the box needs " + std::to_string(static_cast<long long>(cells)) + " cells of its cell list, above the engine's limit of " +
                                    std::to_string(static_cast<long long>(kMaxCells))});
    }
    const double volume = s.L * s.aspect * s.L * s.H;
    const double phi_box = s.N * kSphereVolume / volume;
    if (s.N * kSphereVolume > kPhiRcp * volume)
        err.push_back({"N", "cannot fit below H at random close packing (N = " + std::to_string(s.N) +
                                ", box packing fraction " + str(phi_box) + " > 0.64)"});
    else if (phi_box > kMaxBoxPacking)
        err.push_back({"H", "leaves a mean packing fraction of " + str(phi_box) +
                                " > 0.5; the random start needs a higher box"});
    if (s.start_height != 0.0) {  // the start's own region gets the box's checks
        if (!finite_positive(s.start_height))
            err.push_back({"start_height", "must be a finite number > 0 (0: the whole box), got " + str(s.start_height)});
        else if (s.start_height > s.H)
            err.push_back({"start_height", "must be <= H = " + str(s.H) + ", got " + str(s.start_height)});
        else if (s.start_height < 2.0)
            err.push_back({"start_height", "must be >= 2 (room for a particle to move), got " + str(s.start_height)});
        else {
            const double phi_start = s.N * kSphereVolume / (s.L * s.aspect * s.L * s.start_height);
            if (phi_start > kMaxBoxPacking)
                err.push_back({"start_height", str(s.start_height) + " cannot hold N = " + std::to_string(s.N) +
                                                   ": packing fraction " + str(phi_start) +
                                                   " > 0.5 below it; the random start needs more room"});
        }
    }
    return err;
}

}  // namespace wetsweep
