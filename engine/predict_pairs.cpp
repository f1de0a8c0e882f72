#include "engine/predict_pairs.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace wetsweep::predict {

namespace {
#if defined(__SSE2__)
void loops_sse2(const Frame& f, Choice& c) { pair_loops_of<lanes::sse2::Set>(f, c); }
#endif
void loops_portable(const Frame& f, Choice& c) { pair_loops_of<lanes::portable::Set>(f, c); }
}  // namespace

const char* simd_name(Simd s) {
    switch (s) {
        case Simd::Avx2: return "avx2";
        case Simd::Sse2: return "sse2";
        case Simd::Portable: return "portable";
    }
    return "?";
}

bool simd_available(Simd s) {
    switch (s) {
        case Simd::Avx2:
#if defined(WETSWEEP_HAVE_AVX2_UNIT)
            return __builtin_cpu_supports("avx2");
#else
            return false;
#endif
        case Simd::Sse2:
#if defined(__SSE2__)
            return true;
#else
            return false;
#endif
        case Simd::Portable: return true;
    }
    return false;
}

Simd simd_from_environment() {
    const char* v = std::getenv("WETSWEEP_SIMD");
    if (v == nullptr || *v == '\0') {
        for (Simd s : {Simd::Avx2, Simd::Sse2})
            if (simd_available(s)) return s;
        return Simd::Portable;
    }
    for (Simd s : {Simd::Avx2, Simd::Sse2, Simd::Portable}) {
        if (std::string(v) != simd_name(s)) continue;
        if (!simd_available(s))
            throw std::invalid_argument(std::string("WETSWEEP_SIMD=") + v +
                                        ": this processor or build has no such path");
        return s;
    }
    throw std::invalid_argument(std::string("WETSWEEP_SIMD=") + v + ": expected avx2, sse2 or portable");
}

PairLoops pair_loops(Simd s) {
    switch (s) {
#if defined(WETSWEEP_HAVE_AVX2_UNIT)
        case Simd::Avx2: return pair_loops_avx2;
#endif
#if defined(__SSE2__)
        case Simd::Sse2: return loops_sse2;
#endif
        default: break;
    }
    return loops_portable;
}

}  // namespace wetsweep::predict
