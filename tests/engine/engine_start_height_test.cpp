// The hot start below start_height (engine/init.cpp): a tall box started low, to tell a low
// ceiling from the potential energy of a start spread over a tall box.
// - Without start_height the start is bit for bit the one of the build before it existed:
//   the hashes below were computed by the main build (commit 7b451ac) with the same flags
//   (an FNV-1a over the bytes of every position and velocity, as here).
// - With it, every centre lies in [1/2, start_height - 1/2], without overlap, spread over that
//   region (mean height its middle), and the box above is empty.
// - The scene's checks: start_height in [2, H], and N below it at a packing fraction <= 0.5.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <set>
#include <string>

#include "engine/init.hpp"
#include "engine/scene.hpp"
#include "test_support.hpp"

namespace wetsweep {
namespace {

std::uint64_t fnv(const InitialState& st) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    auto eat = [&](double d) {
        unsigned char b[8];
        std::memcpy(b, &d, 8);
        for (unsigned char c : b) {
            h ^= c;
            h *= 0x100000001b3ull;
        }
    };
    for (const auto* v : {&st.pos, &st.vel})
        for (const Vec3& q : *v) {
            eat(q.x);
            eat(q.y);
            eat(q.z);
        }
    return h;
}

Scene scene(double L, double h, double H, std::uint64_t seed, double start_height = 0) {
    Scene s;
    s.L = L;
    s.h = h;
    s.H = H;
    s.seed = seed;
    s.F = 1;
    s.start_height = start_height;
    const auto err = complete_and_validate(s);
    EXPECT_TRUE(err.empty()) << (err.empty() ? "" : err.front().field + ": " + err.front().reason);
    return s;
}

std::set<std::string> fields_of(Scene s) {
    std::set<std::string> f;
    for (const auto& e : complete_and_validate(s)) f.insert(e.field);
    return f;
}

TEST(StartHeight, DefaultStartIsTheMainBuildsBitForBit) {
    EXPECT_EQ(fnv(initial_state(scene(10, 3, 0, 7))), 0x62fefe4699f02e4dull);    // H = 1.5 h = 4.5, N = 733
    EXPECT_EQ(fnv(initial_state(scene(10, 3, 7.5, 7))), 0x50b42df185013308ull);  // a tall box
    EXPECT_EQ(fnv(initial_state(scene(8, 5, 0, 3))), 0x5a3d91fe926987d6ull);     // N = 782
    // start_height = H is the whole box: the same start
    EXPECT_EQ(fnv(initial_state(scene(10, 3, 7.5, 7, 7.5))), 0x50b42df185013308ull);
}

TEST(StartHeight, EveryParticleStartsBelowItWithoutOverlap) {
    const Scene s = scene(10, 3, 7.5, 7, 4.5);
    const InitialState st = initial_state(s);
    ASSERT_EQ(st.pos.size(), 733u);
    double zmin = 1e9, zmax = -1e9, zsum = 0, dmin = 1e9;
    for (std::size_t i = 0; i < st.pos.size(); ++i) {
        const Vec3& a = st.pos[i];
        zmin = std::min(zmin, a.z);
        zmax = std::max(zmax, a.z);
        zsum += a.z;
        EXPECT_GE(a.x, 0.0);
        EXPECT_LT(a.x, 10.0);
        EXPECT_GE(a.y, 0.0);
        EXPECT_LT(a.y, 20.0);
        for (std::size_t j = i + 1; j < st.pos.size(); ++j) {
            const Vec3& b = st.pos[j];
            const Vec3 d{testing::wrap_image(a.x - b.x, 10.0), testing::wrap_image(a.y - b.y, 20.0), a.z - b.z};
            dmin = std::min(dmin, testing::norm(d));
        }
    }
    EXPECT_GE(zmin, 0.5 - 1e-12);
    EXPECT_LE(zmax, 4.5 - 0.5 + 1e-12);  // the centres' ceiling of the start region
    EXPECT_GT(zmax, 3.5);                // and the region is filled to its top
    EXPECT_GE(dmin, 1.0 - 1e-9);
    // spread over [0.5, 4]: a uniform gas has its mean height in the middle, 2.25 (hard spheres
    // at phi = 0.49 crowd the walls a little; 0.15 is about 7% of the region's half height)
    EXPECT_NEAR(zsum / st.pos.size(), 2.25, 0.15);
    // the same box started over its whole height reaches far above 4.5
    const InitialState whole = initial_state(scene(10, 3, 7.5, 7));
    double whole_max = 0;
    for (const Vec3& p : whole.pos) whole_max = std::max(whole_max, p.z);
    EXPECT_GT(whole_max, 6.0);
    // the velocities are drawn as before: the same Maxwell draw (seed stream 2), reordered
    double t_low = 0, t_whole = 0;
    for (const Vec3& v : st.vel) t_low += v.x * v.x + v.y * v.y + v.z * v.z;
    for (const Vec3& v : whole.vel) t_whole += v.x * v.x + v.y * v.y + v.z * v.z;
    EXPECT_NEAR(t_low, t_whole, 1e-9 * t_whole);
}

TEST(StartHeight, SceneChecksItsRange) {
    // L = 10, h = 3: N = 733, N pi/6 = 383.8 in a 10 x 20 floor: packing fraction 0.5 at a
    // height of 3.838
    Scene s;
    s.L = 10;
    s.h = 3;
    s.H = 7.5;
    s.F = 1;
    s.start_height = 3.9;  // 0.492
    EXPECT_TRUE(fields_of(s).empty());
    s.start_height = 3.8;  // 0.505
    EXPECT_EQ(fields_of(s), std::set<std::string>{"start_height"});
    s.start_height = 8;  // above H
    EXPECT_EQ(fields_of(s), std::set<std::string>{"start_height"});
    s.start_height = -1;
    EXPECT_EQ(fields_of(s), std::set<std::string>{"start_height"});
    s.start_height = NAN;
    EXPECT_EQ(fields_of(s), std::set<std::string>{"start_height"});
    s.N = 10;  // a few particles: the floor of 2 still holds
    s.h = 0;
    s.start_height = 1.5;
    EXPECT_EQ(fields_of(s), std::set<std::string>{"start_height"});
}

}  // namespace
}  // namespace wetsweep
