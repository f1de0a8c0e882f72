// The pair loops of Engine::predict_time (the engine's hottest code): a particle's next contact
// or bridge edge among its neighbours, written once over a lane set (lanes.hpp) and compiled for
// SSE2 and the portable pair (predict_pairs.cpp) and for 4-lane AVX2 (predict_avx2.cpp, built
// with -mavx2 alone). The set is chosen at run time: the best the processor has, or the one
// WETSWEEP_SIMD names (avx2, sse2 or portable). Every set makes each lane's scalar operations and
// decides the winners in list order, so all give the same trajectories bit for bit.
#pragma once

#include <cstdint>

#include "engine/geometry.hpp"
#include "engine/lanes.hpp"

namespace wetsweep::predict {

// What the loops read, copied from the engine.
struct Frame {
    const double* records;      // particle records (lanes::kRecordDoubles each)
    const std::uint32_t* list;  // the particle's neighbour list: nb bonds first (bit 31 set), then plain ones
    std::uint32_t nb, n;
    double now, g;
    double Lx, hLx, Ly, hLy, H, hLz;
    bool periodic_z;
    double edge2;                 // (1 + s_cb)^2
    double ax, ay, az, avx, avy, avz;  // the particle itself, at now
};

// The earliest event so far: in, that of the list region and the walls; out, after the pairs.
// kind is an EventKind code (engine.hpp; engine.cpp checks kContact and kEdge against it).
struct Choice {
    double best;  // time from now
    std::uint32_t kind;
    std::uint32_t partner;
};
inline constexpr std::uint32_t kContact = 1, kEdge = 2;
inline constexpr std::uint32_t kIdMask = 0x7fffffffu;

using PairLoops = void (*)(const Frame&, Choice&);

enum class Simd { Avx2, Sse2, Portable };
const char* simd_name(Simd s);
bool simd_available(Simd s);
// WETSWEEP_SIMD if set (throws std::invalid_argument naming a bad or unavailable value), else the
// best the processor has.
Simd simd_from_environment();
PairLoops pair_loops(Simd s);  // s must be available
void pair_loops_avx2(const Frame& f, Choice& c);  // predict_avx2.cpp: call only if available

template <class S>
inline void pair_loops_of(const Frame& f, Choice& out) {
    using D = typename S::D;
    using M = typename S::M;
    constexpr int W = S::width;
    struct Rel {
        D rr, rv, vv;
    };
    const D now = S::splat(f.now), g2 = S::splat(f.g), half_g = S::splat(0.5 * f.g);
    const D Lx = S::splat(f.Lx), hLx = S::splat(f.hLx), nLx = S::splat(-f.Lx), nhLx = S::splat(f.hLx - f.Lx);
    const D Ly = S::splat(f.Ly), hLy = S::splat(f.hLy), nLy = S::splat(-f.Ly), nhLy = S::splat(f.hLy - f.Ly);
    const D Lz = S::splat(f.H), hLz = S::splat(f.hLz), nLz = S::splat(-f.H), nhLz = S::splat(f.hLz - f.H);
    const D ax = S::splat(f.ax), ay = S::splat(f.ay), az = S::splat(f.az);
    const D avx = S::splat(f.avx), avy = S::splat(f.avy), avz = S::splat(f.avz);
    const bool periodic_z = f.periodic_z;
    const double* records = f.records;
    // Pair kinematics at now: the particle is there already, each neighbour's local clock is
    // brought forward here, exactly as the scalar formulas would.
    auto relative = [&](const std::uint32_t* j) __attribute__((always_inline)) {
        lanes::Kin<D> k;
        S::load(records, j, k);
        const D dtj = now - k.t;
        const D rx = lanes::min_image<S>(k.x + k.vx * dtj - ax, Lx, hLx, nhLx, nLx);
        const D ry = lanes::min_image<S>(k.y + k.vy * dtj - ay, Ly, hLy, nhLy, nLy);
        D rz = k.z + (k.vz - half_g * dtj) * dtj - az;
        if (periodic_z) rz = lanes::min_image<S>(rz, Lz, hLz, nhLz, nLz);
        const D wx = k.vx - avx, wy = k.vy - avy, wz = k.vz - g2 * dtj - avz;
        return Rel{rx * rx + ry * ry + rz * rz, rx * wx + ry * wy + rz * wz, wx * wx + wy * wy + wz * wz};
    };
    const std::uint32_t* list = f.list;
    const std::uint32_t nb = f.nb, n = f.n;
    double best = out.best;
    std::uint32_t kind = out.kind, partner = out.partner;

    // Bridged partners, kept at the front of the list: hard-core contact or the bridge edge,
    // without branches (geom::bond_time). The lanes are taken in list order, so ties go as in a
    // scalar loop; lanes past the last bond repeat it (a twin cannot beat it: the test is <).
    const D edge2 = S::splat(f.edge2);
    for (std::uint32_t k = 0; k < nb; k += W) {
        std::uint32_t j[W];
        j[0] = list[k] & kIdMask;
        for (int w = 1; w < W; ++w) j[w] = k + w < nb ? list[k + w] & kIdMask : j[w - 1];
        const Rel q = relative(j);
        M contact;
        const D t = geom::bond_time<S>(q.rr, q.rv, q.vv, edge2, contact);
        const int hit = bits(contact);
        double tw[W];
        S::store(t, tw);
        for (int w = 0; w < W; ++w) {
            // selects, not branches: which bond wins is as unpredictable as the rest
            const std::uint32_t won = 0u - static_cast<std::uint32_t>(tw[w] < best);
            best = S::min_of(tw[w], best);
            const std::uint32_t kw = (hit >> w & 1) ? kContact : kEdge;
            kind = (kw & won) | (kind & ~won);
            partner = (j[w] & won) | (partner & ~won);
        }
    }
    // Unbridged partners: contact only. The usual answer (receding, missing, or not before
    // best) comes in no order a branch predictor could learn, so the lanes are screened with
    // masks against the best at the start of the group and the square root is taken only for a
    // lane that survives, which is then decided with exactly the scalar test against the best so
    // far. The screen is monotone in the horizon (a smaller best rejects at least as much), so it
    // never drops a lane the scalar loop would take.
    auto try_contact = [&](double c, double disc, double rv, std::uint32_t j) __attribute__((always_inline)) {
        const double x = c + best * rv;
        const bool later = (x >= 0.0) & (x * x >= best * best * disc);
        if ((rv < 0.0) & (disc >= 0.0) & !later) {
            const double t = c <= 0.0 ? 0.0 : c / (-rv + std::sqrt(disc));
            if (t < best) {
                best = t;
                kind = kContact;
                partner = j;
            }
        }
    };
    const D zero = S::splat(0.0), one = S::splat(1.0);
    for (std::uint32_t k = nb; k < n; k += W) {
        std::uint32_t j[W];
        j[0] = list[k];
        for (int w = 1; w < W; ++w) j[w] = k + w < n ? list[k + w] : j[w - 1];
        const Rel q = relative(j);
        const D c = q.rr - one;
        const D disc = q.rv * q.rv - q.vv * c;
        const D h = S::splat(best);
        const D x = c + h * q.rv;
        const M later = (zero <= x) & (h * h * disc <= x * x);
        const int maybe = bits(and_not((q.rv < zero) & (zero <= disc), later));
        if (maybe == 0) continue;
        double cw[W], dw[W], rw[W];
        S::store(c, cw);
        S::store(disc, dw);
        S::store(q.rv, rw);
        for (int w = 0; w < W; ++w)
            if (maybe >> w & 1) try_contact(cw[w], dw[w], rw[w], j[w]);
    }
    out = {best, kind, partner};
}

}  // namespace wetsweep::predict
