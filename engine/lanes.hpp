// Lane sets for the engine's loops over a particle's neighbours (predict_pairs.hpp): two
// doubles in SSE2 (part of every x86-64) and a plain pair of doubles (any machine); the 4-lane
// AVX2 set lives in predict_avx2.cpp, compiled apart. Each lane goes through exactly the IEEE
// operations scalar code would make (no fused multiply-add, no reordering), so results are bit
// for bit those of the scalar formulas whichever set runs. Masks are all ones or all zeros per
// lane; select takes one of its inputs unchanged.
//
// A set S gives S::D (doubles), S::M (masks), S::width, S::splat, S::store (lanes to memory,
// lane 0 first), S::min_of (scalar a < b ? a : b) and S::load (the neighbours' particle
// records, Kin below); the operators, sqrt, select, and_not and bits take S::D and S::M.
#pragma once

#include <cmath>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace wetsweep::lanes {

// A particle record as the engine stores it: x, y, z, t, vx, vy, vz, then its change counter
// (Engine::Particle, 64 bytes; engine.cpp checks the layout).
inline constexpr int kRecordDoubles = 8;

// The free-flight state of `width` neighbours, one per lane.
template <class D>
struct Kin {
    D x, y, z, t, vx, vy, vz;
};

namespace portable {

struct D2 {
    double a, b;
};
struct M2 {
    bool a, b;
};

inline D2 operator+(D2 x, D2 y) { return {x.a + y.a, x.b + y.b}; }
inline D2 operator-(D2 x, D2 y) { return {x.a - y.a, x.b - y.b}; }
inline D2 operator*(D2 x, D2 y) { return {x.a * y.a, x.b * y.b}; }
inline D2 operator/(D2 x, D2 y) { return {x.a / y.a, x.b / y.b}; }
inline D2 sqrt(D2 x) { return {std::sqrt(x.a), std::sqrt(x.b)}; }

inline M2 operator<(D2 x, D2 y) { return {x.a < y.a, x.b < y.b}; }
inline M2 operator<=(D2 x, D2 y) { return {x.a <= y.a, x.b <= y.b}; }
inline M2 operator&(M2 x, M2 y) { return {x.a && y.a, x.b && y.b}; }
inline M2 and_not(M2 x, M2 y) { return {x.a && !y.a, x.b && !y.b}; }  // x and not y
inline D2 select(M2 c, D2 yes, D2 no) { return {c.a ? yes.a : no.a, c.b ? yes.b : no.b}; }
// bit k: lane k set
inline int bits(M2 c) { return (c.a ? 1 : 0) | (c.b ? 2 : 0); }

struct Set {
    using D = D2;
    using M = M2;
    static constexpr int width = 2;
    static D splat(double x) { return {x, x}; }
    static void store(D x, double* out) {
        out[0] = x.a;
        out[1] = x.b;
    }
    static double min_of(double a, double b) { return a < b ? a : b; }
    static void load(const double* records, const std::uint32_t* j, Kin<D>& k) {
        const double* p0 = records + static_cast<std::size_t>(j[0]) * kRecordDoubles;
        const double* p1 = records + static_cast<std::size_t>(j[1]) * kRecordDoubles;
        k = {{p0[0], p1[0]}, {p0[1], p1[1]}, {p0[2], p1[2]}, {p0[3], p1[3]},
             {p0[4], p1[4]}, {p0[5], p1[5]}, {p0[6], p1[6]}};
    }
};

}  // namespace portable

#if defined(__SSE2__)
namespace sse2 {

struct D2 {
    __m128d v;
};
struct M2 {
    __m128d m;
};

inline D2 operator+(D2 a, D2 b) { return {_mm_add_pd(a.v, b.v)}; }
inline D2 operator-(D2 a, D2 b) { return {_mm_sub_pd(a.v, b.v)}; }
inline D2 operator*(D2 a, D2 b) { return {_mm_mul_pd(a.v, b.v)}; }
inline D2 operator/(D2 a, D2 b) { return {_mm_div_pd(a.v, b.v)}; }
inline D2 sqrt(D2 a) { return {_mm_sqrt_pd(a.v)}; }

inline M2 operator<(D2 a, D2 b) { return {_mm_cmplt_pd(a.v, b.v)}; }
inline M2 operator<=(D2 a, D2 b) { return {_mm_cmple_pd(a.v, b.v)}; }
inline M2 operator&(M2 a, M2 b) { return {_mm_and_pd(a.m, b.m)}; }
inline M2 and_not(M2 a, M2 b) { return {_mm_andnot_pd(b.m, a.m)}; }  // a and not b
inline D2 select(M2 c, D2 yes, D2 no) { return {_mm_or_pd(_mm_and_pd(c.m, yes.v), _mm_andnot_pd(c.m, no.v))}; }
inline int bits(M2 c) { return _mm_movemask_pd(c.m); }

struct Set {
    using D = D2;
    using M = M2;
    static constexpr int width = 2;
    static D splat(double a) { return {_mm_set1_pd(a)}; }
    static void store(D a, double* out) {
        out[0] = _mm_cvtsd_f64(a.v);
        out[1] = _mm_cvtsd_f64(_mm_unpackhi_pd(a.v, a.v));
    }
    static double min_of(double a, double b) { return _mm_cvtsd_f64(_mm_min_sd(_mm_set_sd(a), _mm_set_sd(b))); }
    // two neighbouring fields of two records at once: (x, y), (z, t), (vx, vy), then vz
    static void load(const double* records, const std::uint32_t* j, Kin<D>& k) {
        const double* p0 = records + static_cast<std::size_t>(j[0]) * kRecordDoubles;
        const double* p1 = records + static_cast<std::size_t>(j[1]) * kRecordDoubles;
        auto pairs = [](const double* a, const double* b, D& first, D& second) {
            const __m128d u = _mm_loadu_pd(a), w = _mm_loadu_pd(b);
            first = {_mm_unpacklo_pd(u, w)};
            second = {_mm_unpackhi_pd(u, w)};
        };
        pairs(p0, p1, k.x, k.y);
        pairs(p0 + 2, p1 + 2, k.z, k.t);
        pairs(p0 + 4, p1 + 4, k.vx, k.vy);
        k.vz = {_mm_loadh_pd(_mm_load_sd(p0 + 6), p1 + 6)};
    }
};

}  // namespace sse2
#endif

// Minimum image along a periodic axis, every lane: d - L, d + L or d itself bit for bit, as
// geom::min_image (d - (+0.0) == d, also for d = -0.0).
template <class S>
typename S::D min_image(typename S::D d, typename S::D L, typename S::D half_L, typename S::D neg_half_L,
                        typename S::D neg_L) {
    const typename S::D zero = S::splat(0.0);
    const typename S::D shift = select(half_L < d, L, select(d < neg_half_L, neg_L, zero));
    return d - shift;
}

}  // namespace wetsweep::lanes
