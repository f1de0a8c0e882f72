// The per-sample observables along the force (engine Sample: P_y, E_y_star, c1, ceiling_hits)
// against independent computations on hand-made states: a rigid slide (E_y* = 0 and c1 = 0 to
// roundoff, however fast it slides), a pure cosine profile on an even lattice (c1 = its
// amplitude, E_y* = N u^2 / 4), random velocities (the plain formulas, evaluated here), and
// a particle bouncing between the walls (ceiling hits counted per sample interval, known
// from its flight times).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "engine/engine.hpp"

namespace wetsweep {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A free gas (no gravity, no forcing, no bridges) on a lattice of spacing 2 (no contacts at t = 0).
EngineConfig free_box(double L) {
    EngineConfig c;
    c.Lx = L;
    c.Ly = L;
    c.H = 9;
    c.g = 0;
    c.bridges = false;
    c.F = 0;
    c.sample_dt = 0.5;
    return c;
}

std::vector<Vec3> lattice(double L) {
    std::vector<Vec3> pos;
    for (double x = 0.5; x < L; x += 2)
        for (double y = 0.5; y < L; y += 2)
            for (double z = 2; z < 8; z += 2) pos.push_back({x, y, z});
    return pos;
}

Sample sample_now(const EngineConfig& c, const std::vector<Vec3>& pos, const std::vector<Vec3>& vel) {
    Engine e(c, pos, vel);
    e.run(0.0);  // takes the sample at t = 0
    EXPECT_EQ(e.series().size(), 1u);
    return e.series().back();
}

TEST(Observables, RigidSlideHasNoEnergyInTheCentreOfMassFrame) {
    const EngineConfig c = free_box(16);
    const std::vector<Vec3> pos = lattice(16);
    const double n = static_cast<double>(pos.size());
    for (double V : {0.3, -1.7, 40.0}) {
        std::vector<Vec3> vel(pos.size(), Vec3{0, V, 0});
        const Sample s = sample_now(c, pos, vel);
        EXPECT_NEAR(s.P_y, n * V, 1e-12 * n * std::fabs(V));
        EXPECT_NEAR(s.E_y, 0.5 * n * V * V, 1e-12 * n * V * V);
        // The slide carries all of E_y; none of it is motion relative to the centre of mass.
        EXPECT_LE(std::fabs(s.E_y_star), 1e-20 * n * V * V) << "V = " << V;
        EXPECT_LE(std::fabs(s.c1), 1e-13 * std::fabs(V)) << "V = " << V;
    }
}

TEST(Observables, CosineProfileOnAnEvenLatticeGivesItsAmplitude) {
    // x on 8 evenly spaced columns: sum cos(k x) = 0 and sum cos^2(k x) = N / 2 exactly, so
    // v_y = V + u cos(k x) has c1 = u, P_y = N V and E_y* = N u^2 / 4.
    const double L = 16, u = 0.8, V = 0.25;
    const EngineConfig c = free_box(L);
    const std::vector<Vec3> pos = lattice(L);
    const double n = static_cast<double>(pos.size());
    std::vector<Vec3> vel;
    for (const Vec3& r : pos) vel.push_back({0, V + u * std::cos(2 * kPi * r.x / L), 0});
    const Sample s = sample_now(c, pos, vel);
    EXPECT_NEAR(s.c1, u, 1e-12);
    EXPECT_NEAR(s.P_y, n * V, 1e-10);
    EXPECT_NEAR(s.E_y_star, n * u * u / 4, 1e-10);
    EXPECT_NEAR(s.E_y, n * (V * V / 2 + u * u / 4), 1e-10);
}

TEST(Observables, RandomVelocitiesMatchThePlainFormulas) {
    const double L = 12;
    const EngineConfig c = free_box(L);
    std::vector<Vec3> pos = lattice(L);
    std::mt19937_64 rng(5);
    std::normal_distribution<double> g(0.0, 1.0);
    std::uniform_real_distribution<double> jitter(-0.4, 0.4);
    std::vector<Vec3> vel;
    for (Vec3& r : pos) {
        r.x += jitter(rng);  // uneven in x: sum cos(k x) != 0
        vel.push_back({g(rng), 0.7 + g(rng), g(rng)});
    }
    const double n = static_cast<double>(pos.size());
    double py = 0, ey = 0;
    for (const Vec3& v : vel) {
        py += v.y;
        ey += 0.5 * v.y * v.y;
    }
    double c1 = 0;
    for (std::size_t i = 0; i < pos.size(); ++i) c1 += (vel[i].y - py / n) * std::cos(2 * kPi * pos[i].x / L);
    c1 *= 2 / n;
    const Sample s = sample_now(c, pos, vel);
    EXPECT_NEAR(s.P_y, py, 1e-10);
    EXPECT_NEAR(s.E_y_star, ey - py * py / (2 * n), 1e-9);
    EXPECT_NEAR(s.c1, c1, 1e-12);
}

TEST(Observables, CeilingHitsAreCountedPerSampleInterval) {
    // One particle in an empty box without gravity, going up at speed v from z = 1: it meets
    // the ceiling (centre at H - 1/2) at t_k = (H - 1.5) / v + 2 k (H - 1) / v.
    EngineConfig c = free_box(8);
    c.H = 6;
    const double v = 1.3;
    Engine e(c, {{4, 4, 1}}, {{0, 0, v}});
    e.run(40.0);
    std::uint64_t total = 0;
    for (std::size_t k = 0; k < e.series().size(); ++k) {
        const Sample& s = e.series()[k];
        auto hits_before = [&](double t) {  // hits in [0, t)
            const double first = (c.H - 1.5) / v, period = 2 * (c.H - 1) / v;
            return t <= first ? 0.0 : std::ceil((t - first) / period);
        };
        const double t0 = k == 0 ? 0.0 : e.series()[k - 1].t;
        const double expected = k == 0 ? 0.0 : hits_before(s.t) - hits_before(t0);
        EXPECT_EQ(static_cast<double>(s.ceiling_hits), expected) << "sample at t = " << s.t;
        total += s.ceiling_hits;
    }
    EXPECT_EQ(total, e.counters().ceiling_hits);
    EXPECT_EQ(total, 5u);  // at t = 2.69 + 7.69 k < 40: k = 0..4
}

}  // namespace
}  // namespace wetsweep
