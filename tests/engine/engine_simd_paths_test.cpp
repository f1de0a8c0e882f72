// The neighbour loops' lane sets (engine/predict_pairs.hpp: AVX2, SSE2, portable) give the same
// trajectories bit for bit: a forced bed with bridges (random start and melt included) and a
// hard-sphere cube are run through every set the processor has, forced with WETSWEEP_SIMD as a
// user would, and their final states compared bit for bit with those of the portable set (plain
// scalar doubles, two lanes). A bad WETSWEEP_SIMD is refused by name.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "engine/init.hpp"
#include "engine/scene.hpp"
#include "test_support.hpp"

namespace wetsweep {
namespace {

// Sets WETSWEEP_SIMD for one scope and restores what was there.
class SimdEnv {
public:
    explicit SimdEnv(const char* value) {
        if (const char* old = std::getenv("WETSWEEP_SIMD")) old_ = old, had_ = true;
        setenv("WETSWEEP_SIMD", value, 1);
    }
    ~SimdEnv() {
        if (had_) setenv("WETSWEEP_SIMD", old_.c_str(), 1);
        else unsetenv("WETSWEEP_SIMD");
    }

private:
    std::string old_;
    bool had_ = false;
};

// Everything that defines where a run ended, as raw bits.
struct Final {
    std::string simd;
    std::vector<std::uint64_t> bits;
    Counters counters;
    std::int64_t bridges = 0;
};

void put(std::vector<std::uint64_t>& out, double x) {
    std::uint64_t b;
    std::memcpy(&b, &x, sizeof b);
    out.push_back(b);
}

Final final_state(const Engine& e) {
    Final f;
    f.simd = e.simd();
    put(f.bits, e.time());
    for (std::uint32_t i = 0; i < e.size(); ++i) {
        const Vec3 r = e.position(i), v = e.velocity(i);
        for (double x : {r.x, r.y, r.z, v.x, v.y, v.z}) put(f.bits, x);
    }
    const Ledger l = e.ledger();
    for (double x : {l.kinetic, l.potential, l.dissipated, l.work}) put(f.bits, x);
    f.counters = e.counters();
    f.bridges = e.bridges();
    return f;
}

// A forced bed (L = 8, h = 4, F = 0.7: flowing, bridges forming and breaking), from its random
// start (whose melt runs through the same loops) to t = 4.
Final forced_bed() {
    Scene s;
    s.L = 8;
    s.h = 4;
    s.F = 0.7;
    s.seed = 3;
    s.t_max = 4;
    EXPECT_TRUE(complete_and_validate(s).empty());
    const InitialState st = initial_state(s);
    Engine e(config_for(s), st.pos, st.vel);
    e.run(s.t_max);
    return final_state(e);
}

// Hard spheres in a periodic cube at packing fraction 0.43 (the bench's scene, 1,000 spheres),
// from random lattice sites: `events` events.
Final hard_spheres(std::uint64_t events = 200000) {
    const std::size_t n = 1000;
    const double L = std::cbrt(n * kSphereVolume / 0.43);
    const int m = 10;
    std::vector<Vec3> sites;
    for (int k = 0; k < m; ++k)
        for (int j = 0; j < m; ++j)
            for (int i = 0; i < m; ++i) sites.push_back({(i + 0.5) * L / m, (j + 0.5) * L / m, (k + 0.5) * L / m});
    std::mt19937_64 rng(7);
    std::shuffle(sites.begin(), sites.end(), rng);
    EngineConfig c = testing::periodic_box(L);
    c.nl_skin = 0.5;
    Engine e(c, sites, maxwell_velocities(n, 1.0, 11));
    e.step(events);
    return final_state(e);
}

// The paths this processor has, narrowest first (asked of the processor, not of the engine).
std::vector<std::string> paths_here() {
    std::vector<std::string> paths{"portable"};
#if defined(__x86_64__)
    paths.push_back("sse2");  // every x86-64 has SSE2
    if (__builtin_cpu_supports("avx2")) paths.push_back("avx2");
#endif
    return paths;
}

void expect_same(const Final& a, const Final& b) {
    EXPECT_EQ(a.bits.size(), b.bits.size());
    std::size_t differ = 0;
    for (std::size_t k = 0; k < a.bits.size() && k < b.bits.size(); ++k) differ += a.bits[k] != b.bits[k];
    EXPECT_EQ(differ, 0u) << b.simd << " differs from " << a.simd << " in " << differ << " of " << a.bits.size()
                          << " doubles";
    EXPECT_EQ(a.counters.collisions, b.counters.collisions) << b.simd;
    EXPECT_EQ(a.counters.edge_reflections, b.counters.edge_reflections) << b.simd;
    EXPECT_EQ(a.counters.ruptures, b.counters.ruptures) << b.simd;
    EXPECT_EQ(a.counters.bridges_formed, b.counters.bridges_formed) << b.simd;
    EXPECT_EQ(a.counters.floor_hits, b.counters.floor_hits) << b.simd;
    EXPECT_EQ(a.counters.rebuilds, b.counters.rebuilds) << b.simd;
    EXPECT_EQ(a.counters.stale, b.counters.stale) << b.simd;
    EXPECT_EQ(a.bridges, b.bridges) << b.simd;
}

TEST(SimdPaths, ForcedBedBitForBitOnEveryPath) {
    if (paths_here().size() < 2) GTEST_SKIP() << "one lane set on this processor";
    std::vector<Final> runs;
    for (const std::string& p : paths_here()) {
        SimdEnv env(p.c_str());
        runs.push_back(forced_bed());
        EXPECT_EQ(runs.back().simd, p) << "WETSWEEP_SIMD was not obeyed";
    }
    ASSERT_GE(runs.size(), 2u);
    // the scene reaches both pair loops: bonds (contact or edge) and plain contacts
    EXPECT_GT(runs[0].counters.edge_reflections, 1000u);
    EXPECT_GT(runs[0].counters.ruptures, 100u);
    EXPECT_GT(runs[0].counters.collisions, 10000u);
    EXPECT_GT(runs[0].bridges, 0);
    for (std::size_t k = 1; k < runs.size(); ++k) expect_same(runs[0], runs[k]);
}

TEST(SimdPaths, HardSpheresBitForBitOnEveryPath) {
    if (paths_here().size() < 2) GTEST_SKIP() << "one lane set on this processor";
    std::vector<Final> runs;
    for (const std::string& p : paths_here()) {
        SimdEnv env(p.c_str());
        runs.push_back(hard_spheres());
        EXPECT_EQ(runs.back().simd, p) << "WETSWEEP_SIMD was not obeyed";
    }
    ASSERT_GE(runs.size(), 2u);
    EXPECT_GT(runs[0].counters.collisions, 100000u);
    for (std::size_t k = 1; k < runs.size(); ++k) expect_same(runs[0], runs[k]);
}

TEST(SimdPaths, DefaultIsTheWidestTheProcessorHas) {
    SimdEnv env("");  // empty: as if unset
    const Final f = hard_spheres(0);
    EXPECT_EQ(f.simd, paths_here().back());
}

TEST(SimdPaths, UnknownValueIsRefusedByName) {
    SimdEnv env("avx9");
    try {
        hard_spheres(0);
        FAIL() << "WETSWEEP_SIMD=avx9 accepted";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("WETSWEEP_SIMD=avx9"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace wetsweep
