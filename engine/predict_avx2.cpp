// The 4-lane AVX2 pair loops (predict_pairs.hpp). This file alone is compiled with -mavx2 (and
// no FMA: -ffp-contract=off), and everything it defines apart from pair_loops_avx2 has internal
// linkage (the lane set is in an unnamed namespace, so are the templates' instances): no inline
// function compiled here with AVX instructions can be picked by the linker for the rest of the
// engine, which must run on any x86-64. engine_avx2_unit (tests/CMakeLists.txt) checks that.
#include <immintrin.h>

#include "engine/predict_pairs.hpp"

namespace wetsweep::predict {

namespace {

struct D4 {
    __m256d v;
};
struct M4 {
    __m256d m;
};

inline D4 operator+(D4 a, D4 b) { return {_mm256_add_pd(a.v, b.v)}; }
inline D4 operator-(D4 a, D4 b) { return {_mm256_sub_pd(a.v, b.v)}; }
inline D4 operator*(D4 a, D4 b) { return {_mm256_mul_pd(a.v, b.v)}; }
inline D4 operator/(D4 a, D4 b) { return {_mm256_div_pd(a.v, b.v)}; }
inline D4 sqrt(D4 a) { return {_mm256_sqrt_pd(a.v)}; }

// ordered, quiet: false for NaN like SSE2's cmplt / cmple and the scalar < and <=
inline M4 operator<(D4 a, D4 b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LT_OQ)}; }
inline M4 operator<=(D4 a, D4 b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LE_OQ)}; }
inline M4 operator&(M4 a, M4 b) { return {_mm256_and_pd(a.m, b.m)}; }
inline M4 and_not(M4 a, M4 b) { return {_mm256_andnot_pd(b.m, a.m)}; }  // a and not b
inline D4 select(M4 c, D4 yes, D4 no) { return {_mm256_blendv_pd(no.v, yes.v, c.m)}; }
inline int bits(M4 c) { return _mm256_movemask_pd(c.m); }

struct Avx2 {
    using D = D4;
    using M = M4;
    static constexpr int width = 4;
    static D splat(double a) { return {_mm256_set1_pd(a)}; }
    static void store(D a, double* out) { _mm256_storeu_pd(out, a.v); }
    static double min_of(double a, double b) { return _mm_cvtsd_f64(_mm_min_sd(_mm_set_sd(a), _mm_set_sd(b))); }
    // Four records as two 4 x 4 blocks, (x, y, z, t) and (vx, vy, vz, counter), transposed.
    static void load(const double* records, const std::uint32_t* j, lanes::Kin<D>& k) {
        const double* p0 = records + static_cast<std::size_t>(j[0]) * lanes::kRecordDoubles;
        const double* p1 = records + static_cast<std::size_t>(j[1]) * lanes::kRecordDoubles;
        const double* p2 = records + static_cast<std::size_t>(j[2]) * lanes::kRecordDoubles;
        const double* p3 = records + static_cast<std::size_t>(j[3]) * lanes::kRecordDoubles;
        {
            const __m256d a0 = _mm256_loadu_pd(p0), a1 = _mm256_loadu_pd(p1);
            const __m256d a2 = _mm256_loadu_pd(p2), a3 = _mm256_loadu_pd(p3);
            const __m256d lo01 = _mm256_unpacklo_pd(a0, a1), hi01 = _mm256_unpackhi_pd(a0, a1);  // x0 x1 z0 z1, y0 y1 t0 t1
            const __m256d lo23 = _mm256_unpacklo_pd(a2, a3), hi23 = _mm256_unpackhi_pd(a2, a3);
            k.x = {_mm256_permute2f128_pd(lo01, lo23, 0x20)};
            k.z = {_mm256_permute2f128_pd(lo01, lo23, 0x31)};
            k.y = {_mm256_permute2f128_pd(hi01, hi23, 0x20)};
            k.t = {_mm256_permute2f128_pd(hi01, hi23, 0x31)};
        }
        {
            const __m256d a0 = _mm256_loadu_pd(p0 + 4), a1 = _mm256_loadu_pd(p1 + 4);
            const __m256d a2 = _mm256_loadu_pd(p2 + 4), a3 = _mm256_loadu_pd(p3 + 4);
            const __m256d lo01 = _mm256_unpacklo_pd(a0, a1), hi01 = _mm256_unpackhi_pd(a0, a1);
            const __m256d lo23 = _mm256_unpacklo_pd(a2, a3), hi23 = _mm256_unpackhi_pd(a2, a3);
            k.vx = {_mm256_permute2f128_pd(lo01, lo23, 0x20)};
            k.vz = {_mm256_permute2f128_pd(lo01, lo23, 0x31)};
            k.vy = {_mm256_permute2f128_pd(hi01, hi23, 0x20)};
        }
    }
};

}  // namespace

void pair_loops_avx2(const Frame& f, Choice& c) { pair_loops_of<Avx2>(f, c); }

}  // namespace wetsweep::predict
