// Pure geometric functions of the engine: minimum images and the times at which a free
// flight meets a surface. No state, no physics rules: those live in pair_rules.hpp.
//
// Stable event detection is done here. Every time function takes the overlap function
// f(t) of the surface (for a pair f = |r|^2 - sigma^2, for a wall the signed distance) and
// decides with f and its derivative at t = 0, not with a root alone:
//   - already across the surface (f on the wrong side by roundoff) and moving further in:
//     the event is now (0), never a negative time;
//   - across the surface but moving back out: no event from that crossing;
//   - otherwise the first root, computed in the cancellation-free form.
// So roundoff can never let a particle through a wall, two cores pass through each other or a
// bridged pair leave its well unseen, and no time returned is ever negative.
#pragma once

#include <cmath>
#include <limits>

namespace wetsweep::geom {

inline constexpr double kNever = std::numeric_limits<double>::infinity();

// Minimum image of a separation along a periodic axis of length L (|d| < L on entry).
inline double min_image(double d, double L, double half_L) {
    d = d > half_L ? d - L : d;
    return d < half_L - L ? d + L : d;  // half_L - L = -half_L, without a negation
}

// Number of whole cells of at least `cell` along a side L. The relative slack absorbs the
// roundoff of L / cell for a side of exactly k cells; a cell short of `cell` by 1e-9 of its
// size changes nothing, since the list radius holds the skin far beyond the interaction range.
inline int cells_along(double L, double cell) {
    return static_cast<int>(std::floor(L / cell * (1.0 + 1e-9)));
}

// Time until an approaching pair reaches |r| = sigma from outside (hard-core contact).
// rr = |r|^2, b = r.v, vv = |v|^2. Returns kNever if the pair is not approaching, misses, or
// cannot meet before `horizon` (the caller's best event so far): that last test compares
// squares, so most pairs are rejected before the square root and the division. Comparisons
// are written so that an infinite horizon (and inf * 0 = NaN) never rejects.
inline double contact_time(double rr, double b, double vv, double sigma2, double horizon) {
    if (!(b < 0.0)) return kNever;  // receding or tangential (also -0.0): no contact
    const double c = rr - sigma2;
    if (c <= 0.0) return 0.0;        // overlapped by roundoff and approaching: now
    const double disc = b * b - vv * c;
    if (disc < 0.0) return kNever;   // misses
    // t = c / (-b + sqrt(disc)) >= horizon  <=>  c + horizon b >= horizon sqrt(disc)
    const double x = c + horizon * b;
    if (x >= 0.0 && x * x >= horizon * horizon * disc) return kNever;
    return c / (-b + std::sqrt(disc));
}

// Time until a pair inside |r| < sigma reaches |r| = sigma moving outward (bridge edge),
// or kNever if not before `horizon` (same square test as contact_time). A bridged pair
// always has this event: its separation is bounded by the well.
inline double exit_time(double rr, double b, double vv, double sigma2, double horizon = kNever) {
    const double c = sigma2 - rr;    // > 0 inside
    if (c <= 0.0 && b > 0.0) return 0.0;  // outside by roundoff and receding: now
    if (vv == 0.0) return kNever;
    double disc = b * b + vv * c;
    // Outside by roundoff and moving in too slowly to re-enter (disc < 0): the reflection rule
    // in pair_rules.hpp never leaves a pair so; for safety fall back to closest approach.
    if (disc < 0.0) disc = 0.0;
    if (b > 0.0) {
        // t = c / (b + s) >= horizon  <=>  c - horizon b >= horizon s
        const double x = c - horizon * b;
        if (x >= 0.0 && x * x >= horizon * horizon * disc) return kNever;
        return c / (b + std::sqrt(disc));
    }
    // t = (s - b) / vv >= horizon  <=>  s >= horizon vv + b
    const double y = horizon * vv + b;
    if (y <= 0.0 || disc >= y * y) return kNever;
    return (std::sqrt(disc) - b) / vv;
}

// The next event of bridged pairs, one per lane (lanes.hpp; S is a lane set): hard-core
// contact if the pair approaches and meets the core, else the bridge edge, which a bridged pair
// always has. Each lane's time is bit for bit contact_time(rr, b, vv, 1, kNever) if that is
// finite, else exit_time(rr, b, vv, edge2); `contact` says which. No branch (whether a bond
// approaches or recedes is a coin toss for a branch predictor): one square root and one division
// whichever case applies, chosen by masks.
template <class S>
typename S::D bond_time(typename S::D rr, typename S::D b, typename S::D vv, typename S::D edge2,
                        typename S::M& contact) {
    using D = typename S::D;
    using M = typename S::M;
    const D zero = S::splat(0.0), one = S::splat(1.0), never = S::splat(kNever);
    const D c1 = rr - one;      // contact_time's c: > 0 outside the core
    const D ce = edge2 - rr;    // exit_time's c: > 0 inside the well
    const D bb = b * b;
    const D disc_c = bb - vv * c1;
    const D disc_e = bb + vv * ce;
    const M hit = and_not(b < zero, disc_c < zero);  // approaching and not missing
    const M out = zero < b;                          // moving outward
    // exit_time clamps a negative discriminant to 0 (a roundoff case)
    const D s = sqrt(select(hit, disc_c, select(disc_e < zero, zero, disc_e)));
    // contact: c1 / (-b + s); edge moving out: ce / (b + s); edge moving in: (s - b) / vv
    const D num = select(hit, c1, select(out, ce, s - b));
    const D den = select(hit, s - b, select(out, b + s, vv));
    D t = num / den;
    t = select(hit & (c1 <= zero), zero, t);               // overlapped by roundoff, approaching
    t = select(and_not(out & (ce <= zero), hit), zero, t);  // outside by roundoff, receding
    t = select(and_not(vv <= zero, hit), never, t);         // at rest relative to each other
    contact = hit;
    return t;
}

// The largest |sin| over the interval [a, b] (radians, a <= b): 1 if it holds an odd multiple of
// pi / 2, else the larger of the ends (sin is monotonic between its extrema).
inline double max_abs_sin(double a, double b) {
    constexpr double pi = 3.14159265358979323846;
    if (b - a >= pi) return 1.0;
    const double n = std::ceil((a - 0.5 * pi) / pi);  // first extremum at or after a
    if (0.5 * pi + n * pi <= b) return 1.0;
    return std::fmax(std::fabs(std::sin(a)), std::fabs(std::sin(b)));
}

// The range [lo, hi] of cos over the interval [a, b] (radians, a <= b): an extremum where the
// interval holds a multiple of pi, else the ends (cos is monotonic between its extrema).
inline void cos_range(double a, double b, double& lo, double& hi) {
    constexpr double pi = 3.14159265358979323846;
    const double ca = std::cos(a), cb = std::cos(b);
    lo = std::fmin(ca, cb);
    hi = std::fmax(ca, cb);
    if (b - a >= 2.0 * pi) {
        lo = -1.0;
        hi = 1.0;
        return;
    }
    const double n = std::ceil(a / pi);  // first multiple of pi at or after a
    for (double m = n; m * pi <= b; m += 1.0) {
        if (std::fmod(std::fabs(m), 2.0) == 0.0) hi = 1.0;
        else lo = -1.0;
    }
}

// Time until z(t) = z + vz t - g t^2 / 2 comes down to the floor plane z = zf (g >= 0).
inline double floor_time(double z, double vz, double g, double zf) {
    const double dz = z - zf;
    const bool falling = vz < 0.0 || (g > 0.0 && vz == 0.0);
    if (dz <= 0.0 && falling) return 0.0;  // on or below the floor and falling: now
    if (g == 0.0) return vz < 0.0 ? dz / -vz : kNever;
    const double d = vz * vz + 2.0 * g * dz;
    const double s = std::sqrt(d > 0.0 ? d : 0.0);
    if (vz <= 0.0) return 2.0 * dz / (s - vz);  // s - vz > 0 here
    return (vz + s) / g;
}

// Time until z(t) rises to the ceiling plane z = zc, or kNever if its apex stays below.
inline double ceiling_time(double z, double vz, double g, double zc) {
    if (!(vz > 0.0)) return kNever;
    const double dz = zc - z;
    if (dz <= 0.0) return 0.0;  // at or above the ceiling and rising: now
    const double d = vz * vz - 2.0 * g * dz;
    if (d < 0.0) return kNever;
    return 2.0 * dz / (vz + std::sqrt(d));
}

// Time until dz(t) = dz0 + vz t - g t^2 / 2 leaves [-a, a].
inline double leave_slab_time(double dz0, double vz, double g, double a) {
    const double up = ceiling_time(dz0, vz, g, a);
    const double down = floor_time(dz0, vz, g, -a);
    return up < down ? up : down;
}

}  // namespace wetsweep::geom
