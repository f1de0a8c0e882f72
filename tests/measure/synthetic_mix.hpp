// The synthetic points' own random numbers (estimator tests and width_floor_bench): MurmurHash3's
// finaliser, independent of the splitmix64 the estimator derives its seeds with, so a synthetic
// outcome is never correlated with the seed of the run it belongs to.
#pragma once

#include <cstdint>

namespace wetsweep::synthetic_mix {

inline std::uint64_t fmix64(std::uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    k *= 0xc4ceb9fe1a85ec53ULL;
    k ^= k >> 33;
    return k;
}
inline double uniform01(std::uint64_t key) {
    return static_cast<double>(fmix64(key ^ 0x243f6a8885a308d3ULL) >> 11) * 0x1.0p-53;
}

}  // namespace wetsweep::synthetic_mix
