// The project's two hash functions, in one place: FNV-1a (64 bits) for checksums and keys, and
// the splitmix64 output function for mixing seeds. Both are fixed forever by what they produce:
// checkpoint checksums, run keys and the seeds of every stored run depend on them.
#pragma once

#include <cstdint>
#include <string_view>

namespace wetsweep {

inline std::uint64_t fnv1a(std::string_view s) {
    std::uint64_t h = 0xcbf29ce484222325ull;  // the FNV-1a 64-bit offset basis
    for (unsigned char c : s) {
        h ^= c;
        h *= 0x100000001b3ull;  // the FNV 64-bit prime
    }
    return h;
}

inline std::uint64_t splitmix64(std::uint64_t x) {
    std::uint64_t z = x + 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

}  // namespace wetsweep
