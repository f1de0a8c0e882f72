// The pair rules of the model: what happens to two equal spheres (m = 1) at hard-core
// contact and at the edge of a capillary bridge. Each rule takes the separation r = x_j - x_i
// and the relative velocity v = v_j - v_i at the moment of the event and returns the velocity
// change of j (i gets the opposite). The event loop decides when a rule applies; the rules
// decide what happens.
#pragma once

#include <cmath>

namespace wetsweep::rules {

struct Kick {
    double dx, dy, dz;  // velocity change of j; i receives -(dx, dy, dz)
};

// Elastic hard-core collision along the line of centres: v_n -> -v_n.
inline Kick contact(double rx, double ry, double rz, double vx, double vy, double vz) {
    const double rr = rx * rx + ry * ry + rz * rz;
    const double vn_over_r = (rx * vx + ry * vy + rz * vz) / rr;  // v_n / |r|
    // j changes by -v_n n = -(v.r / |r|^2) r; i by +v_n n.
    return {-vn_over_r * rx, -vn_over_r * ry, -vn_over_r * rz};
}

struct EdgeOutcome {
    Kick kick;
    bool ruptured;
};

// A bridged pair reaching r = 1 + s_cb moving apart with normal speed v_n. With reduced mass
// 1/2 the normal kinetic energy is v_n^2 / 4: above E_cb the bridge ruptures and
// v_n -> sqrt(v_n^2 - 4 E_cb) (exactly E_cb dissipated); otherwise v_n -> -v_n.
//
// Stable reflection: when roundoff has left the pair a hair outside the well (rr > edge2),
// a nearly tangential pair reflected with -v_n could lack the inward speed to re-enter and
// would then meet the edge again at once, forever. The reflected speed is therefore at least
// the one that brings it back inside; it differs from v_n only in that roundoff case, by an
// energy of the order of the roundoff itself.
inline EdgeOutcome edge(double rx, double ry, double rz, double vx, double vy, double vz,
                        double edge2, double E_cb) {
    const double rr = rx * rx + ry * ry + rz * rz;
    const double r = std::sqrt(rr);
    const double nx = rx / r, ny = ry / r, nz = rz / r;
    const double vn = nx * vx + ny * vy + nz * vz;
    if (vn * vn > 4.0 * E_cb) {
        const double dvn = std::sqrt(vn * vn - 4.0 * E_cb) - vn;  // change of v_n (< 0)
        const double half = 0.5 * dvn;
        return {{half * nx, half * ny, half * nz}, true};
    }
    double vn_in = vn > 0.0 ? vn : 0.0;
    const double over = rr - edge2;
    if (over > 0.0) {
        const double vt2 = vx * vx + vy * vy + vz * vz - vn * vn;
        const double need = 2.0 * std::sqrt((vt2 > 0.0 ? vt2 : 0.0) * over / edge2);
        if (vn_in < need) vn_in = need;
    }
    // relative normal velocity goes from vn to -vn_in; each particle takes half.
    const double half = 0.5 * (-vn_in - vn);
    return {{half * nx, half * ny, half * nz}, false};
}

}  // namespace wetsweep::rules
