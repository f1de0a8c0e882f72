// The engine against a brute-force simulation of the same model (tests/test_support.hpp:
// every pair and wall tested at every step, global clock, no cells or lists). Both start from
// the same state; over a horizon short enough that the chaos of the gas has not amplified
// roundoff beyond the tolerance, they must count the same events of every kind and agree on
// every position and velocity.
#include <gtest/gtest.h>

#include <vector>

#include "engine/engine.hpp"
#include "engine/init.hpp"
#include "test_support.hpp"

namespace wetsweep {
namespace {

using testing::Reference;

std::vector<Vec3> lattice(double Lx, double Ly, double z0, double z1, int nx, int ny, int nz, std::size_t n) {
    std::vector<Vec3> p;
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const double z = nz > 1 ? z0 + (z1 - z0) * k / (nz - 1) : z0;
                p.push_back({(i + 0.5 + 0.25 * (k % 2)) * Lx / nx, (j + 0.5 + 0.25 * (k % 2)) * Ly / ny, z});
            }
    p.resize(n);
    return p;
}

void compare(const Engine& e, const Reference& ref, double tol, const std::string& where) {
    const EngineConfig& c = e.config();
    ASSERT_EQ(e.size(), ref.size());
    const Counters& k = e.counters();
    const Reference::Count& m = ref.count();
    EXPECT_EQ(k.collisions, m.collisions) << where;
    EXPECT_EQ(k.edge_reflections, m.edges) << where;
    EXPECT_EQ(k.ruptures, m.ruptures) << where;
    EXPECT_EQ(k.bridges_formed, m.formed) << where;
    EXPECT_EQ(k.floor_hits, m.floor) << where;
    EXPECT_EQ(k.ceiling_hits, m.ceiling) << where;
    double worst_r = 0, worst_v = 0;
    for (std::uint32_t i = 0; i < e.size(); ++i) {
        const Vec3 a = e.position(i), b = ref.position(i);
        double dz = a.z - b.z;
        if (!c.walls) dz = testing::wrap_image(dz, c.H);
        const Vec3 d{testing::wrap_image(a.x - b.x, c.Lx), testing::wrap_image(a.y - b.y, c.Ly), dz};
        worst_r = std::max(worst_r, testing::norm(d));
        worst_v = std::max(worst_v, testing::norm(testing::sub(e.velocity(i), ref.velocity(i))));
        for (std::uint32_t j = i + 1; j < e.size(); ++j)
            EXPECT_EQ(e.bridged(i, j), ref.bridged(i, j)) << where << ": pair " << i << " " << j;
    }
    EXPECT_LT(worst_r, tol) << where;
    EXPECT_LT(worst_v, tol) << where;
}

void run_against_reference(const EngineConfig& c, const std::vector<Vec3>& pos, const std::vector<Vec3>& vel,
                           double t_end, int checkpoints, double tol, std::uint64_t min_events) {
    EngineConfig ce = c;
    ce.check_every = 1;
    Engine e(ce, pos, vel);
    Reference ref(c, pos, vel);
    for (int s = 1; s <= checkpoints; ++s) {
        const double t = t_end * s / checkpoints;
        e.run(t);
        ref.run(t);
        compare(e, ref, tol, "t = " + std::to_string(t));
        if (::testing::Test::HasFailure()) return;
    }
    EXPECT_GE(e.counters().physical(), min_events) << "the comparison must cover enough events to mean something";
}

TEST(Reference, ThreeCellPeriodicGasWithBridges) {
    EngineConfig c = testing::periodic_box(4.4, true);
    const auto pos = lattice(4.4, 4.4, 0.7, 3.7, 3, 3, 3, 12);
    run_against_reference(c, pos, maxwell_velocities(pos.size(), 1.0, 5), 6.0, 12, 1e-7, 150);
}

TEST(Reference, PeriodicHardSpheresNoBridges) {
    EngineConfig c = testing::periodic_box(6.0, false);
    const auto pos = lattice(6.0, 6.0, 0.75, 5.25, 4, 4, 4, 40);
    run_against_reference(c, pos, maxwell_velocities(pos.size(), 1.0, 6), 6.0, 12, 1e-7, 150);
}

TEST(Reference, WallsGravityAndBridges) {
    EngineConfig c;
    c.Lx = c.Ly = 4.4;
    c.H = 6.0;
    c.walls = true;
    c.g = 1.0;
    c.F = 0.0;
    c.sample_dt = 0.0;
    const auto pos = lattice(4.4, 4.4, 1.0, 5.0, 3, 3, 3, 16);
    run_against_reference(c, pos, maxwell_velocities(pos.size(), 2.0, 7), 4.0, 16, 1e-7, 150);
}

TEST(Reference, WiderBoxManyListRebuilds) {
    EngineConfig c;
    c.Lx = 10.0;
    c.Ly = 8.0;
    c.H = 5.0;
    c.walls = true;
    c.g = 1.0;
    c.F = 0.0;
    c.sample_dt = 0.0;
    c.nl_skin = 0.2;  // small regions: many rebuilds across cells and periodic sides
    const auto pos = lattice(10.0, 8.0, 1.0, 4.0, 6, 5, 2, 60);
    run_against_reference(c, pos, maxwell_velocities(pos.size(), 3.0, 8), 1.5, 10, 1e-7, 150);
}

}  // namespace
}  // namespace wetsweep
