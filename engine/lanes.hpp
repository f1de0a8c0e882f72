// Two doubles at once, for the engine's loops over a particle's neighbours: SSE2 (part of
// every x86-64) where it exists, a plain pair of doubles elsewhere. Each lane goes through
// exactly the IEEE operations scalar code would make (no fused multiply-add, no reordering),
// so results are bit for bit those of the scalar formulas. Masks are all ones or all zeros
// per lane; select takes one of its inputs unchanged.
#pragma once

#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace wetsweep::lanes {

#if defined(__SSE2__)

struct D2 {
    __m128d v;
};
struct M2 {
    __m128d m;
};

inline D2 splat(double a) { return {_mm_set1_pd(a)}; }
// {p0[0], p1[0]} and {p0[1], p1[1]}: two neighbouring fields of two particles.
inline void load_pairs(const double* p0, const double* p1, D2& first, D2& second) {
    const __m128d a = _mm_loadu_pd(p0), b = _mm_loadu_pd(p1);
    first = {_mm_unpacklo_pd(a, b)};
    second = {_mm_unpackhi_pd(a, b)};
}
inline D2 load_one(const double* p0, const double* p1) { return {_mm_loadh_pd(_mm_load_sd(p0), p1)}; }
inline double lane0(D2 a) { return _mm_cvtsd_f64(a.v); }
inline double lane1(D2 a) { return _mm_cvtsd_f64(_mm_unpackhi_pd(a.v, a.v)); }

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
// bit 0: lane 0 set, bit 1: lane 1 set
inline int bits(M2 c) { return _mm_movemask_pd(c.m); }
// a < b ? a : b, without a branch
inline double min_of(double a, double b) { return _mm_cvtsd_f64(_mm_min_sd(_mm_set_sd(a), _mm_set_sd(b))); }

#else

struct D2 {
    double a, b;
};
struct M2 {
    bool a, b;
};

inline D2 splat(double x) { return {x, x}; }
inline void load_pairs(const double* p0, const double* p1, D2& first, D2& second) {
    first = {p0[0], p1[0]};
    second = {p0[1], p1[1]};
}
inline D2 load_one(const double* p0, const double* p1) { return {*p0, *p1}; }
inline double lane0(D2 x) { return x.a; }
inline double lane1(D2 x) { return x.b; }

inline D2 operator+(D2 x, D2 y) { return {x.a + y.a, x.b + y.b}; }
inline D2 operator-(D2 x, D2 y) { return {x.a - y.a, x.b - y.b}; }
inline D2 operator*(D2 x, D2 y) { return {x.a * y.a, x.b * y.b}; }
inline D2 operator/(D2 x, D2 y) { return {x.a / y.a, x.b / y.b}; }
inline D2 sqrt(D2 x) { return {std::sqrt(x.a), std::sqrt(x.b)}; }

inline M2 operator<(D2 x, D2 y) { return {x.a < y.a, x.b < y.b}; }
inline M2 operator<=(D2 x, D2 y) { return {x.a <= y.a, x.b <= y.b}; }
inline M2 operator&(M2 x, M2 y) { return {x.a && y.a, x.b && y.b}; }
inline M2 and_not(M2 x, M2 y) { return {x.a && !y.a, x.b && !y.b}; }
inline D2 select(M2 c, D2 yes, D2 no) { return {c.a ? yes.a : no.a, c.b ? yes.b : no.b}; }
inline int bits(M2 c) { return (c.a ? 1 : 0) | (c.b ? 2 : 0); }
inline double min_of(double a, double b) { return a < b ? a : b; }

#endif

// Minimum image along a periodic axis, both lanes: d - L, d + L or d itself bit for bit,
// as geom::min_image (d - (+0.0) == d, also for d = -0.0).
inline D2 min_image(D2 d, D2 L, D2 half_L, D2 neg_half_L, D2 neg_L) {
    const D2 zero = splat(0.0);
    const D2 shift = select(half_L < d, L, select(d < neg_half_L, neg_L, zero));
    return d - shift;
}

}  // namespace wetsweep::lanes
