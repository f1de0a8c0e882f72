// Hard cases of event detection, each checked against closed-form kinematics of two (or a few)
// unit spheres: grazing impacts, pairs at exact contact, slow bridged pairs, ruptures at the
// threshold, particles resting on the floor, signed zeros, the periodic corner, a box three
// cells wide, and very hot and very cold starts of a full scene.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "engine/engine.hpp"
#include "engine/init.hpp"
#include "engine/scene.hpp"
#include "test_support.hpp"

namespace wetsweep {
namespace {

using testing::bits;
using testing::expect_sound_state;
using testing::norm;
using testing::periodic_box;
using testing::separation;

// ---------------------------------------------------------------------------------------------
// Grazing collisions. A rests at (5, 5, 5); B starts at (2, 5 + b, 5) moving along +x at speed 1.
// For impact parameter b < 1 they touch at t_c = 3 - sqrt(1 - b^2) with unit normal
// n = (-sqrt(1 - b^2), b, 0) from A to B; the elastic equal-mass rule exchanges the normal
// components: v_A' = (1 - b^2, -b sqrt(1 - b^2), 0), v_B' = (b^2, b sqrt(1 - b^2), 0).

struct Grazing {
    double b;
    Engine make(bool bridges = false) const {
        return Engine(periodic_box(10.0, bridges), {{5, 5, 5}, {2, 5 + b, 5}}, {{0, 0, 0}, {1, 0, 0}});
    }
};

void check_grazing_hit(double b, double vel_tol) {
    const double q = (1.0 - b) * (1.0 + b);  // 1 - b^2 without cancellation
    const double s = std::sqrt(q);
    const double t_c = 3.0 - s;
    Engine e = Grazing{b}.make();
    e.run(t_c - 1e-6);
    EXPECT_EQ(e.counters().collisions, 0u) << "b = " << b << ": collided before the closed-form time";
    e.run(t_c + 1e-6);
    ASSERT_EQ(e.counters().collisions, 1u) << "b = " << b << ": no collision although b < 1";
    const Vec3 va = e.velocity(0), vb = e.velocity(1);
    EXPECT_NEAR(va.x, q, vel_tol);
    EXPECT_NEAR(va.y, -b * s, vel_tol);
    EXPECT_NEAR(va.z, 0.0, vel_tol);
    EXPECT_NEAR(vb.x, b * b, vel_tol);
    EXPECT_NEAR(vb.y, b * s, vel_tol);
    EXPECT_NEAR(vb.z, 0.0, vel_tol);
    // momentum and energy exactly as before, to roundoff
    EXPECT_NEAR(va.x + vb.x, 1.0, 1e-14);
    EXPECT_NEAR(va.y + vb.y, 0.0, 1e-14);
    EXPECT_NEAR(testing::dot(va, va) + testing::dot(vb, vb), 1.0, 1e-14);
    // free flight after the contact: positions from the contact point on
    const double T = t_c + 1.5;
    e.run(T);
    EXPECT_EQ(e.counters().collisions, 1u);
    const Vec3 pa = e.position(0), pb = e.position(1);
    EXPECT_NEAR(pa.x, 5.0 + q * (T - t_c), 1e-8);
    EXPECT_NEAR(pa.y, 5.0 - b * s * (T - t_c), 1e-8);
    EXPECT_NEAR(pb.x, 2.0 + t_c + b * b * (T - t_c), 1e-8);
    EXPECT_NEAR(pb.y, 5.0 + b + b * s * (T - t_c), 1e-8);
    EXPECT_NO_THROW(e.check_invariants());
}

void check_grazing_miss(double b) {
    Engine e = Grazing{b}.make();
    e.run(6.0);
    EXPECT_EQ(e.counters().collisions, 0u) << "b = " << b << " > 1 must miss";
    const Vec3 va = e.velocity(0), vb = e.velocity(1);
    EXPECT_EQ(va.x, 0.0);
    EXPECT_EQ(va.y, 0.0);
    EXPECT_EQ(vb.x, 1.0);
    EXPECT_EQ(vb.y, 0.0);
    EXPECT_NEAR(e.position(1).x, 8.0, 1e-12);
    EXPECT_NEAR(e.position(1).y, 5.0 + b, 1e-12);
    EXPECT_EQ(e.position(0).x, 5.0);
}

TEST(HardCases, GrazingJustBelowContactCollides) {
    check_grazing_hit(1.0 - 1e-6, 1e-12);
    check_grazing_hit(1.0 - 1e-10, 1e-9);
}

TEST(HardCases, GrazingJustAboveContactMisses) {
    check_grazing_miss(1.0 + 1e-6);
    check_grazing_miss(1.0 + 1e-10);
}

// With bridges on, the same grazing impact (b = 0.99) forms a bridge; the pair then separates
// along the post-collision relative velocity v' = (2b^2 - 1, 2b sqrt(1-b^2), 0), |v'| = 1, and
// reaches r = 1 + s_cb with a normal speed far below the rupture threshold, so it is reflected.
TEST(HardCases, GrazingWithBridgeIsCapturedAndReflectedAtEdge) {
    const double b = 0.99, s = std::sqrt((1 - b) * (1 + b));
    const EngineConfig cfg = periodic_box(10.0, true);
    const double edge = 1.0 + cfg.s_cb;
    Engine e = Grazing{b}.make(true);
    const double t_c = 3.0 - s;
    const Vec3 rc{-s, b, 0}, vp{2 * b * b - 1, 2 * b * s, 0};
    const double beta = testing::dot(rc, vp);  // = s > 0: separating
    const double tau = -beta + std::sqrt(beta * beta + edge * edge - 1.0);
    const Vec3 re{rc.x + vp.x * tau, rc.y + vp.y * tau, 0};
    const double vn = testing::dot(re, vp) / edge;
    ASSERT_LT(vn * vn / 4.0, cfg.E_cb);  // the closed form says: reflection
    const Vec3 n{re.x / edge, re.y / edge, 0};
    const Vec3 vA{(1 - b * b) + vn * n.x, -b * s + vn * n.y, 0};
    const Vec3 vB{b * b - vn * n.x, b * s - vn * n.y, 0};
    const double t_e = t_c + tau;

    e.run(t_c + 1e-9);
    EXPECT_EQ(e.counters().collisions, 1u);
    EXPECT_TRUE(e.bridged(0, 1));
    EXPECT_TRUE(e.bridged(1, 0));
    EXPECT_EQ(e.counters().bridges_formed, 1u);
    e.run(t_e - 1e-7);
    EXPECT_EQ(e.counters().edge_reflections, 0u);
    e.run(t_e + 1e-7);
    ASSERT_EQ(e.counters().edge_reflections, 1u);
    EXPECT_EQ(e.counters().ruptures, 0u);
    EXPECT_TRUE(e.bridged(0, 1));
    EXPECT_NEAR(e.velocity(0).x, vA.x, 1e-10);
    EXPECT_NEAR(e.velocity(0).y, vA.y, 1e-10);
    EXPECT_NEAR(e.velocity(1).x, vB.x, 1e-10);
    EXPECT_NEAR(e.velocity(1).y, vB.y, 1e-10);
    EXPECT_NEAR(norm(separation(e, 0, 1)), edge, 1e-6);
    // and it stays bound: a long run never lets it out of the well
    e.run(200.0);
    EXPECT_TRUE(e.bridged(0, 1));
    EXPECT_EQ(e.counters().ruptures, 0u);
    const double r = norm(separation(e, 0, 1));
    EXPECT_GE(r, 1.0 - 1e-9);
    EXPECT_LE(r, edge + 1e-9);
    EXPECT_NEAR(e.ledger().drift, 0.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Pairs at exact contact.

TEST(HardCases, ExactContactApproachingCollidesAtOnce) {
    for (bool bridges : {false, true}) {
        // B touches A (r = 1 exactly) and moves onto it: the velocities are exchanged at t = 0.
        Engine e(periodic_box(10.0, bridges), {{5, 5, 5}, {6, 5, 5}}, {{0, 0, 0}, {-0.5, 0, 0}});
        ASSERT_EQ(e.step(1), 1u);
        EXPECT_EQ(e.time(), 0.0);
        EXPECT_EQ(e.counters().collisions, 1u);
        EXPECT_EQ(e.velocity(0).x, -0.5);
        EXPECT_EQ(e.velocity(1).x, 0.0);
        EXPECT_EQ(e.bridged(0, 1), bridges);
        if (!bridges) {
            e.run(2.0);
            EXPECT_EQ(e.counters().collisions, 1u);
            EXPECT_NEAR(e.position(0).x, 4.0, 1e-12);
            EXPECT_NEAR(e.position(1).x, 6.0, 1e-12);
        } else {
            // relative speed 0.5: v_n^2 / 4 = 1/16 < E_cb, so the bridge holds A back at
            // r = 1 + s_cb, reached at t = s_cb / 0.5.
            const double t_e = e.config().s_cb / 0.5;
            e.run(t_e + 1e-9);
            EXPECT_EQ(e.counters().edge_reflections, 1u);
            EXPECT_EQ(e.counters().ruptures, 0u);
            EXPECT_NEAR(e.velocity(0).x, 0.0, 1e-14);
            EXPECT_NEAR(e.velocity(1).x, -0.5, 1e-14);
        }
    }
    // Along a diagonal the computed |r|^2 is 1 only to roundoff (here it is a hair below 1):
    // an approaching pair still collides now, head-on, exchanging velocities.
    const Vec3 n{0.6, 0.8, 0.0};
    Engine e(periodic_box(), {{5, 5, 5}, {5 + n.x, 5 + n.y, 5}}, {{0, 0, 0}, {-n.x, -n.y, 0}});
    ASSERT_EQ(e.step(1), 1u);
    EXPECT_LT(e.time(), 1e-12);
    EXPECT_EQ(e.counters().collisions, 1u);
    EXPECT_NEAR(e.velocity(0).x, -n.x, 1e-12);
    EXPECT_NEAR(e.velocity(0).y, -n.y, 1e-12);
    EXPECT_NEAR(e.velocity(1).x, 0.0, 1e-12);
    EXPECT_NEAR(e.velocity(1).y, 0.0, 1e-12);
    e.run(3.0);
    EXPECT_EQ(e.counters().collisions, 1u);
}

TEST(HardCases, ExactContactAtRestNothingHappens) {
    for (bool bridges : {false, true}) {
        Engine e(periodic_box(10.0, bridges), {{5, 5, 5}, {6, 5, 5}, {4.4, 5.8, 5.0}},
                 {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}});
        // nothing can ever happen: no event is left at all
        EXPECT_EQ(e.step(10), 0u);
        e.run(100.0);
        EXPECT_EQ(e.time(), 100.0);
        EXPECT_EQ(e.counters().physical(), 0u);
        EXPECT_EQ(e.bridges(), 0);
        EXPECT_EQ(e.position(1).x, 6.0);
        EXPECT_EQ(e.position(0).x, 5.0);
    }
}

TEST(HardCases, ExactContactRecedingNothingHappens) {
    for (bool bridges : {false, true}) {
        Engine e(periodic_box(10.0, bridges), {{5, 5, 5}, {6, 5, 5}}, {{-0.25, 0, 0}, {0.25, 0, 0}});
        e.run(4.0);
        EXPECT_EQ(e.counters().physical(), 0u);
        EXPECT_FALSE(e.bridged(0, 1));
        EXPECT_NEAR(e.position(0).x, 4.0, 1e-12);
        EXPECT_NEAR(e.position(1).x, 7.0, 1e-12);
        EXPECT_EQ(e.velocity(0).x, -0.25);
        EXPECT_EQ(e.velocity(1).x, 0.25);
    }
    // a hair inside contact by roundoff along a diagonal, receding: still nothing
    const Vec3 n{0.6, 0.8, 0.0};
    Engine e(periodic_box(10.0, true), {{5, 5, 5}, {5 + n.x, 5 + n.y, 5}}, {{0, 0, 0}, {n.x, n.y, 0}});
    e.run(3.0);
    EXPECT_EQ(e.counters().physical(), 0u);
    EXPECT_EQ(e.bridges(), 0);
    EXPECT_NEAR(e.position(1).x, 5 + 4 * n.x, 1e-12);
    EXPECT_NEAR(e.position(1).y, 5 + 4 * n.y, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// A bridged pair whose relative speed is 1e-8: formed by a contact at t = 0, it then swings
// between r = 1 and r = 1 + s_cb, each crossing of the well taking t1 = s_cb / 1e-8 = 6.25e6.
// Its events must come at 0, t1, 2 t1, ... (contact, edge, contact, edge, ...), few in number.
TEST(HardCases, BridgedPairAtRelativeSpeed1e8SwingsWithoutZeroTimeLoop) {
    const EngineConfig cfg = periodic_box(10.0, true);
    const double u = 1e-8, t1 = cfg.s_cb / u;
    // line of centres along (1, 2, 2) / 3, so |r| = 1 holds only to roundoff
    const Vec3 n{1.0 / 3, 2.0 / 3, 2.0 / 3};
    Engine e(cfg, {{4, 4, 4}, {4 + n.x, 4 + n.y, 4 + n.z}},
             {{0.5 * u * n.x, 0.5 * u * n.y, 0.5 * u * n.z}, {-0.5 * u * n.x, -0.5 * u * n.y, -0.5 * u * n.z}});
    std::vector<double> when;
    std::vector<bool> was_edge;
    std::uint64_t steps = 0;
    while (when.size() < 6 && steps < 60) {
        const Counters before = e.counters();
        if (e.step(1) != 1) break;
        ++steps;
        const Counters& after = e.counters();
        if (after.physical() != before.physical()) {
            when.push_back(e.time());
            was_edge.push_back(after.edge_reflections != before.edge_reflections);
        }
    }
    ASSERT_EQ(when.size(), 6u) << "after " << steps << " events, time " << e.time();
    EXPECT_LT(steps, 30u) << "too many bookkeeping events for six physical ones";
    for (std::size_t k = 0; k < when.size(); ++k) {
        EXPECT_NEAR(when[k], k * t1, 1e-6 * t1 + 1e-6) << "event " << k;
        EXPECT_EQ(was_edge[k], k % 2 == 1) << "event " << k;
    }
    EXPECT_EQ(e.counters().ruptures, 0u);
    EXPECT_TRUE(e.bridged(0, 1));
    EXPECT_EQ(e.counters().bridges_formed, 1u);
    // relative speed unchanged in magnitude
    const Vec3 dv = testing::sub(e.velocity(1), e.velocity(0));
    EXPECT_NEAR(norm(dv), u, 1e-14);
    EXPECT_NO_THROW(e.check_invariants());
}

// ---------------------------------------------------------------------------------------------
// Rupture at the threshold. A and B touch and approach with relative speed u: the contact at
// t = 0 forms the bridge and turns them apart at speed u; they reach r = 1 + s_cb at s_cb / u.
// Normal kinetic energy (1/2)(1/2)u^2 = u^2 / 4 = E_cb (1 +- 1e-9).

Engine bridged_pair_heading_out(double u, const EngineConfig& cfg) {
    return Engine(cfg, {{5, 5, 5}, {6, 5, 5}}, {{0.5 * u, 0, 0}, {-0.5 * u, 0, 0}});
}

TEST(HardCases, RuptureJustAboveThreshold) {
    const EngineConfig cfg = periodic_box(10.0, true);
    const double u = 2.0 * std::sqrt(cfg.E_cb * (1.0 + 1e-9));
    const double t_e = cfg.s_cb / u;
    Engine e = bridged_pair_heading_out(u, cfg);
    e.run(0.5 * t_e);
    ASSERT_TRUE(e.bridged(0, 1));
    EXPECT_EQ(e.counters().collisions, 1u);
    e.run(t_e * 1.5);
    EXPECT_EQ(e.counters().ruptures, 1u);
    EXPECT_EQ(e.counters().edge_reflections, 0u);
    EXPECT_FALSE(e.bridged(0, 1));
    EXPECT_EQ(e.bridges(), 0);
    const double expect_vn = std::sqrt(u * u - 4.0 * cfg.E_cb);  // = 2 sqrt(E_cb 1e-9)
    const double vn = e.velocity(1).x - e.velocity(0).x;
    EXPECT_NEAR(vn, expect_vn, 1e-6 * expect_vn);
    EXPECT_NEAR(e.velocity(0).x + e.velocity(1).x, 0.0, 1e-15);
    // exactly E_cb dissipated, the rest kept as kinetic energy
    const Ledger l = e.ledger();
    EXPECT_DOUBLE_EQ(l.dissipated, cfg.E_cb);
    EXPECT_NEAR(l.kinetic, u * u / 4.0 - cfg.E_cb, 1e-14);
    EXPECT_NEAR(l.drift, 0.0, 1e-14);
    // free flight apart afterwards: no second event
    e.run(t_e * 1.5 + 100.0);
    EXPECT_EQ(e.counters().physical(), 2u);
    EXPECT_NEAR(norm(separation(e, 0, 1)), 1.0 + cfg.s_cb + expect_vn * (t_e * 0.5 + 100.0), 1e-6);
}

TEST(HardCases, RuptureJustBelowThresholdReflects) {
    const EngineConfig cfg = periodic_box(10.0, true);
    const double u = 2.0 * std::sqrt(cfg.E_cb * (1.0 - 1e-9));
    const double t_e = cfg.s_cb / u;
    Engine e = bridged_pair_heading_out(u, cfg);
    e.run(t_e * 1.5);
    EXPECT_EQ(e.counters().ruptures, 0u);
    EXPECT_EQ(e.counters().edge_reflections, 1u);
    EXPECT_TRUE(e.bridged(0, 1));
    const double vn = e.velocity(1).x - e.velocity(0).x;
    EXPECT_NEAR(vn, -u, 1e-14);  // v_n -> -v_n
    EXPECT_EQ(e.ledger().dissipated, 0.0);
    EXPECT_NEAR(e.ledger().kinetic, u * u / 4.0, 1e-14);
    // back at contact at 2 t_e, at the edge again at 3 t_e
    e.run(t_e * 2.5);
    EXPECT_EQ(e.counters().collisions, 2u);
    EXPECT_EQ(e.counters().edge_reflections, 1u);
    e.run(t_e * 3.5);
    EXPECT_EQ(e.counters().edge_reflections, 2u);
    EXPECT_EQ(e.counters().bridges_formed, 1u);  // the second contact forms no new bridge
    EXPECT_EQ(e.bridges(), 1);
}

// ---------------------------------------------------------------------------------------------
// Resting on the floor. Exactly, a particle at rest on the floor bounces infinitely often in
// no time; the engine lets it leave at 1e-8 (bounce period 2e-8 under g = 1). The run must
// progress in time, never sink, and count a finite number of bounces.

EngineConfig floor_box() {
    EngineConfig c;
    c.Lx = c.Ly = 6.0;
    c.H = 10.0;
    c.walls = true;
    c.g = 1.0;
    c.F = 0.0;
    c.sample_dt = 0.0;
    return c;
}

TEST(HardCases, ParticleAtRestOnFloor) {
    Engine e(floor_box(), {{3, 3, 0.5}}, {{0, 0, 0}});
    const std::uint64_t done = e.step(20000);
    EXPECT_EQ(done, 20000u);
    ASSERT_GT(e.time(), 1e-4) << "time does not advance";  // else run() below would never return
    EXPECT_LT(e.time(), 1e-3);
    const double rate = e.counters().floor_hits / e.time();
    EXPECT_GT(rate, 0.5 / 2e-8);  // finite bounce rate: 1 / (2 v_rest / g)
    EXPECT_LT(rate, 2.0 / 2e-8);
    const Vec3 p = e.position(0);
    EXPECT_GE(p.z, 0.5 - 1e-12);
    EXPECT_LE(p.z, 0.5 + 1e-12);
    EXPECT_EQ(p.x, 3.0);
    EXPECT_EQ(p.y, 3.0);
    e.run(1e-3);  // run() terminates too
    EXPECT_EQ(e.time(), 1e-3);
    EXPECT_GE(e.position(0).z, 0.5 - 1e-12);
    EXPECT_LT(e.counters().floor_hits, 2.0 * 1e-3 / 2e-8);
    EXPECT_NO_THROW(e.check_invariants());
    // the floor carries the particle's weight: mean floor force m g = 1 over every sample
    EngineConfig c = floor_box();
    c.sample_dt = 1e-4;
    Engine s(c, {{3, 3, 0.5}}, {{0, 0, 0}});  // the same start, which progresses (above)
    s.run(1e-3);
    ASSERT_GE(s.series().size(), 10u);
    for (std::size_t k = 1; k < s.series().size(); ++k)
        EXPECT_NEAR(s.series()[k].floor_force, 1.0, 1e-3) << "sample " << k;
}

TEST(HardCases, RestingColumnInContact) {
    // five spheres stacked on the floor, each touching the next, all at rest
    std::vector<Vec3> pos, vel;
    for (int k = 0; k < 5; ++k) {
        pos.push_back({3, 3, 0.5 + k});
        vel.push_back({0, 0, 0});
    }
    EngineConfig c = floor_box();
    c.check_every = 1000;
    Engine e(c, pos, vel);
    double last = e.time();
    for (int round = 0; round < 3; ++round) {
        ASSERT_EQ(e.step(100000), 100000u);
        EXPECT_GT(e.time(), last) << "no progress in time in round " << round;
        last = e.time();
    }
    EXPECT_GT(e.time(), 1e-5);
    for (std::uint32_t k = 0; k < 5; ++k) {
        const Vec3 p = e.position(k);
        EXPECT_GE(p.z, 0.5 + k - 1e-9) << "particle " << k << " sank";
        EXPECT_LE(p.z, 0.5 + k + 1e-6) << "particle " << k << " flew up";
        EXPECT_EQ(p.x, 3.0);
        EXPECT_EQ(p.y, 3.0);
        EXPECT_LT(std::fabs(e.velocity(k).z), 1e-6);
    }
    for (std::uint32_t k = 0; k + 1 < 5; ++k) {
        EXPECT_GE(e.position(k + 1).z - e.position(k).z, 1.0 - 1e-9) << "overlap " << k;
        EXPECT_TRUE(e.bridged(k, k + 1)) << "touching pair " << k << " collided but formed no bridge";
    }
    expect_sound_state(e, "column");
    // and the floor carries the weight of the column, 5 m g, on average over each sample
    c.sample_dt = 1e-4;
    c.check_every = 0;
    Engine s(c, pos, vel);  // the same start, which progresses (above)
    s.run(5e-4);
    ASSERT_GE(s.series().size(), 5u);
    for (std::size_t k = 1; k < s.series().size(); ++k)
        EXPECT_NEAR(s.series()[k].floor_force, 5.0, 0.05) << "sample " << k;
}

TEST(HardCases, RestingBilayerOnFloor) {
    // a square layer of 6 x 6 touching spheres on the floor and a second layer of 5 x 5 in its
    // hollows, each upper sphere touching four lower ones: sqrt(1/4 + 1/4 + 1/2) = 1. The box
    // (6.5) leaves a gap at the periodic sides, so no row closes into a ring (see
    // PeriodicRingOfTouchingSpheresLands).
    EngineConfig c = floor_box();
    c.Lx = c.Ly = 6.5;
    c.check_every = 20000;
    std::vector<Vec3> pos, vel;
    std::vector<double> z0;
    const double z2 = 0.5 + std::sqrt(0.5);
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) {
            pos.push_back({i + 0.0, j + 0.0, 0.5});
            if (i < 5 && j < 5) pos.push_back({i + 0.5, j + 0.5, z2});
        }
    for (const Vec3& p : pos) z0.push_back(p.z);
    vel.assign(pos.size(), Vec3{0, 0, 0});
    Engine e(c, pos, vel);
    ASSERT_EQ(e.step(200000), 200000u);
    EXPECT_GT(e.time(), 1e-7) << "no progress in time";
    const double t1 = e.time();
    ASSERT_EQ(e.step(200000), 200000u);
    EXPECT_GT(e.time(), t1) << "no progress in time";
    for (std::uint32_t k = 0; k < e.size(); ++k) {
        const Vec3 p = e.position(k);
        EXPECT_GE(p.z, z0[k] - 1e-9) << "particle " << k << " sank";
        EXPECT_LE(p.z, z0[k] + 1e-6) << "particle " << k << " flew up";
        EXPECT_NEAR(testing::wrap_image(p.x - pos[k].x, c.Lx), 0.0, 1e-6);
        EXPECT_NEAR(testing::wrap_image(p.y - pos[k].y, c.Ly), 0.0, 1e-6);
    }
    expect_sound_state(e, "bilayer");
}

// Six touching spheres in a row that exactly spans the periodic side (L_x = 6) form a closed
// ring. Dropped as a body from z = 1.5 they land together at t = sqrt(2); nothing can push
// along the ring, so they must simply bounce as a body. (In exact arithmetic every pair has
// r . v = 0 at the landing; an event loop that turns roundoff into contacts sends a pulse
// round the ring for ever, in zero time.)
TEST(HardCases, PeriodicRingOfTouchingSpheresLands) {
    EngineConfig c = floor_box();
    c.Lx = 6.0;
    std::vector<Vec3> pos, vel;
    for (int i = 0; i < 6; ++i) {
        pos.push_back({i + 0.0, 3.0, 1.5});
        vel.push_back({0, 0, 0});
    }
    Engine e(c, pos, vel);
    const double t_land = std::sqrt(2.0);
    e.step(200000);
    EXPECT_GT(e.time(), 2.0 * t_land) << "after " << e.counters().collisions << " collisions";
    EXPECT_EQ(e.counters().collisions, 0u);
    for (std::uint32_t k = 0; k < 6; ++k) {
        EXPECT_NEAR(e.position(k).x, k, 1e-9);
        EXPECT_LT(std::fabs(e.velocity(k).x), 1e-9);
    }
    expect_sound_state(e, "ring");
}

// A closed ring of exactly touching spheres with one of them pushed along the ring is a
// Newton's cradle without an end: the pulse passes round in zero time for ever, so the state
// has no hard-sphere evolution. The engine must say so, not hang.
TEST(HardCases, NewtonsCradleRingIsReportedNotLooped) {
    EngineConfig c = periodic_box(6.0, false);
    std::vector<Vec3> pos, vel;
    for (int i = 0; i < 6; ++i) {
        pos.push_back({i + 0.0, 3.0, 3.0});
        vel.push_back({i == 0 ? 1.0 : 0.0, 0, 0});
    }
    Engine e(c, pos, vel);
    try {
        e.step(100000000);
        FAIL() << "no error; t = " << e.time() << ", collisions " << e.counters().collisions;
    } catch (const std::runtime_error& ex) {
        EXPECT_NE(std::string(ex.what()).find("zero-time event loop"), std::string::npos) << ex.what();
        EXPECT_EQ(e.time(), 0.0);
    }
}

// ---------------------------------------------------------------------------------------------
// Signed zeros: -0.0 velocity components behave exactly as +0.0.

TEST(HardCases, NegativeZeroVelocities) {
    const double nz = -0.0;
    ASSERT_TRUE(std::signbit(nz));
    {   // a touching pair and a free particle, every velocity component -0.0 or +0.0: nothing
        Engine e(periodic_box(10.0, true), {{5, 5, 5}, {6, 5, 5}, {2, 2, 2}},
                 {{nz, nz, nz}, {0.0, nz, 0.0}, {nz, 0.0, nz}});
        EXPECT_EQ(e.step(10), 0u);
        e.run(50.0);
        EXPECT_EQ(e.counters().physical(), 0u);
        EXPECT_EQ(e.counters().rebuilds, 0u);
        EXPECT_EQ(e.position(0).x, 5.0);
        EXPECT_EQ(e.position(1).x, 6.0);
        EXPECT_EQ(e.position(2).z, 2.0);
    }
    {   // on the floor without gravity and vz = -0.0: not falling, no floor event
        EngineConfig c = floor_box();
        c.g = 0.0;
        Engine e(c, {{3, 3, 0.5}}, {{nz, nz, nz}});
        EXPECT_EQ(e.step(10), 0u);
        e.run(10.0);
        EXPECT_EQ(e.counters().floor_hits, 0u);
        EXPECT_EQ(e.position(0).z, 0.5);
    }
    {   // on the floor with gravity and vz = -0.0: falling, so it leaves at the rest speed
        Engine e(floor_box(), {{3, 3, 0.5}}, {{nz, nz, nz}});
        ASSERT_EQ(e.step(1), 1u);
        EXPECT_EQ(e.time(), 0.0);
        EXPECT_EQ(e.counters().floor_hits, 1u);
        EXPECT_GT(e.velocity(0).z, 0.0);
        EXPECT_LE(e.velocity(0).z, 1e-7);
        e.step(1000);
        EXPECT_GE(e.position(0).z, 0.5 - 1e-12);
        EXPECT_GT(e.time(), 0.0);
    }
    {   // a head-on collision where the target and the transverse components are -0.0
        Engine e(periodic_box(), {{5, 5, 5}, {7, 5, 5}}, {{nz, nz, nz}, {-1.0, nz, nz}});
        e.run(2.0);  // contact at t = 1
        EXPECT_EQ(e.counters().collisions, 1u);
        const Vec3 a = e.velocity(0), b = e.velocity(1);
        EXPECT_EQ(a.x, -1.0);
        EXPECT_EQ(b.x, 0.0);
        EXPECT_EQ(a.y, 0.0);
        EXPECT_EQ(b.z, 0.0);
        EXPECT_FALSE(std::isnan(a.y + a.z + b.y + b.z));
        EXPECT_NEAR(e.position(0).x, 4.0, 1e-12);  // A leaves at t = 1 from x = 5
        EXPECT_NEAR(e.position(1).x, 6.0, 1e-12);  // B stopped at x = 6
    }
}

// ---------------------------------------------------------------------------------------------
// The periodic corner. In a periodic cube of side L = 10 (three periodic directions) A starts
// at (a, a, a) and B at (L - a, L - a, L - a), moving towards the corner with velocities
// -(1, 1, 1) and +(1, 1, 1). Their minimum-image separation is 2 (a - t) sqrt(3), so they touch
// at t_c = a - 1 / (2 sqrt 3), with the contact point at the corner itself (which is a cell
// corner as well), and bounce back head-on (velocities exchanged).

TEST(HardCases, CollisionAcrossThePeriodicCorner) {
    const double L = 10.0, a = 1.0;
    const double t_c = a - 1.0 / (2.0 * std::sqrt(3.0));
    Engine e(periodic_box(L), {{a, a, a}, {L - a, L - a, L - a}}, {{-1, -1, -1}, {1, 1, 1}});
    e.run(t_c - 1e-9);
    EXPECT_EQ(e.counters().collisions, 0u);
    e.run(t_c + 1e-9);
    ASSERT_EQ(e.counters().collisions, 1u);
    for (double c : {e.velocity(0).x, e.velocity(0).y, e.velocity(0).z}) EXPECT_NEAR(c, 1.0, 1e-12);
    for (double c : {e.velocity(1).x, e.velocity(1).y, e.velocity(1).z}) EXPECT_NEAR(c, -1.0, 1e-12);
    const double T = 2.0;
    e.run(T);
    EXPECT_EQ(e.counters().collisions, 1u);
    const double ca = a - t_c + (T - t_c);  // each coordinate of A
    const Vec3 pa = e.position(0), pb = e.position(1);
    for (double c : {pa.x, pa.y, pa.z}) EXPECT_NEAR(c, ca, 1e-12);
    for (double c : {pb.x, pb.y, pb.z}) EXPECT_NEAR(c, L - ca, 1e-12);
    EXPECT_NO_THROW(e.check_invariants());
}

// The collision itself on the corner: A starts at (0.3, 0.3, 0.3) moving -(1, 1, 1), B rests at
// (L - d, L - d, L - d) with d = 1 / sqrt 3, i.e. at distance 1 from the corner. The
// minimum-image gap (0.3 + d - t) sqrt 3 reaches 1 at t = 0.3, just as A's centre arrives at the
// corner: the contact is processed with A on the periodic boundary in x, y and z at once
// (which is also a cell boundary). Head-on, A stops there and B leaves at -(1, 1, 1).
TEST(HardCases, CollisionWithACentreExactlyOnThePeriodicCorner) {
    const double L = 10.0, d = 1.0 / std::sqrt(3.0), t_c = 0.3;
    EngineConfig c = periodic_box(L);
    c.check_every = 1;
    Engine e(c, {{0.3, 0.3, 0.3}, {L - d, L - d, L - d}}, {{-1, -1, -1}, {0, 0, 0}});
    e.run(t_c - 1e-9);
    EXPECT_EQ(e.counters().collisions, 0u);
    e.run(t_c + 1e-9);
    ASSERT_EQ(e.counters().collisions, 1u);
    for (double q : {e.velocity(0).x, e.velocity(0).y, e.velocity(0).z}) EXPECT_NEAR(q, 0.0, 1e-12);
    for (double q : {e.velocity(1).x, e.velocity(1).y, e.velocity(1).z}) EXPECT_NEAR(q, -1.0, 1e-12);
    const double T = 3.0;  // B comes round to A's other side only at t_c + L - 2 d
    e.run(T);
    EXPECT_EQ(e.counters().collisions, 1u);
    const Vec3 pa = e.position(0), pb = e.position(1);
    for (double q : {pa.x, pa.y, pa.z}) {
        EXPECT_GE(q, 0.0);
        EXPECT_LT(q, L);
        EXPECT_NEAR(testing::wrap_image(q, L), 0.0, 1e-12);  // A sits on the corner
    }
    for (double q : {pb.x, pb.y, pb.z}) EXPECT_NEAR(q, L - d - (T - t_c), 1e-12);
}

// A crosses the corner (x, y and z through 0 at once) at t = 0.1 while it flies to meet B,
// which comes from (L - 2, L - 2, L - 2) at +(1, 1, 1); every invariant (including the
// completeness of the neighbour lists) is checked after every event, list rebuilds included.
// The minimum-image gap of 2.1 per axis closes at 2 per axis: contact when (2.1 - 2 t) sqrt 3 = 1.
TEST(HardCases, CornerCrossingThenCollision) {
    const double L = 10.0;
    const double t_c = (2.1 - 1.0 / std::sqrt(3.0)) / 2.0;
    EngineConfig c = periodic_box(L);
    c.check_every = 1;
    Engine e(c, {{0.1, 0.1, 0.1}, {L - 2, L - 2, L - 2}}, {{-1, -1, -1}, {1, 1, 1}});
    e.run(0.1);
    e.run(0.1 + 1e-12);
    const Vec3 p = e.position(0);
    for (double q : {p.x, p.y, p.z}) {
        EXPECT_GE(q, 0.0);
        EXPECT_LT(q, L);
    }
    e.run(t_c - 1e-9);
    EXPECT_EQ(e.counters().collisions, 0u);
    EXPECT_GE(e.counters().rebuilds, 2u);  // both flew further than any list region allows
    e.run(t_c + 1e-9);
    ASSERT_EQ(e.counters().collisions, 1u);
    const double T = 1.5;
    e.run(T);
    EXPECT_EQ(e.counters().collisions, 1u);
    // A: 0.1 - t_c + (T - t_c) per axis, modulo L; B: L - 2 + t_c - (T - t_c)
    const double ca = 0.1 - t_c + (T - t_c);
    const double cb = L - 2 + t_c - (T - t_c);
    const Vec3 pa = e.position(0), pb = e.position(1);
    for (double q : {pa.x, pa.y, pa.z}) EXPECT_NEAR(q, ca - L * std::floor(ca / L), 1e-12);
    for (double q : {pb.x, pb.y, pb.z}) EXPECT_NEAR(q, cb - L * std::floor(cb / L), 1e-12);
}

// ---------------------------------------------------------------------------------------------
// A box only three cells wide (cell side 1 + s_cb + nl_skin = 1.4625, box 4.4): every cell is a
// neighbour of every other; a gas with bridges runs with every invariant checked after each
// event, and conserves all three momentum components (no gravity, no walls, no forcing).

TEST(HardCases, BoxThreeCellsWide) {
    EngineConfig c = periodic_box(4.4, true);
    c.check_every = 1;
    std::vector<Vec3> pos;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k)
                if ((i + j + k) % 2 == 0) pos.push_back({(i + 0.5) * 4.4 / 3, (j + 0.5) * 4.4 / 3, (k + 0.5) * 4.4 / 3});
    const auto vel = maxwell_velocities(pos.size(), 1.0, 42);
    Engine e(c, pos, vel);
    const Vec3 p0 = e.momentum();
    const double E0 = e.ledger().kinetic;
    EXPECT_NO_THROW(e.run(30.0));
    EXPECT_GT(e.counters().collisions, 300u);
    EXPECT_GT(e.counters().ruptures, 10u);
    const Vec3 p1 = e.momentum();
    EXPECT_NEAR(p1.x, p0.x, 1e-12);
    EXPECT_NEAR(p1.y, p0.y, 1e-12);
    EXPECT_NEAR(p1.z, p0.z, 1e-12);
    const Ledger l = e.ledger();
    EXPECT_NEAR(l.kinetic + l.dissipated, E0, 1e-11 * E0);
    expect_sound_state(e, "three cells");
}

TEST(HardCases, BoxTwoCellsWideIsRefused) {
    // 4.3 / 1.4625 < 3 cells along x: the engine must refuse rather than miss pairs
    EngineConfig c = periodic_box(10.0, true);
    c.Lx = 4.3;
    EXPECT_THROW(Engine(c, {{1, 1, 1}}, {{0, 0, 0}}), std::invalid_argument);
    c.Lx = 10.0;
    c.Ly = 4.3;
    EXPECT_THROW(Engine(c, {{1, 1, 1}}, {{0, 0, 0}}), std::invalid_argument);
    c.Ly = 10.0;
    c.H = 4.3;  // periodic z too
    EXPECT_THROW(Engine(c, {{1, 1, 1}}, {{0, 0, 0}}), std::invalid_argument);
    c.walls = true;  // with walls a low box is fine
    c.H = 3.0;
    EXPECT_NO_THROW(Engine(c, {{1, 1, 1}}, {{0, 0, 0}}));
}

// A scene whose sides are past any the engine can divide into cells is refused by name, before
// a side is turned into a cell count (the archive fuzzer's find: a stored point with
// L = 4.5584e96 reached the int conversion of its cell count, undefined behaviour).
std::string reason_for(Scene s, const std::string& field) {
    for (const auto& e : complete_and_validate(s))
        if (e.field == field) return e.reason;
    return "";
}

TEST(SceneLimits, SidesPastTheEngineAreRefusedByName) {
    Scene s;
    s.F = 0.3;
    s.h = 5;
    s.L = 4.5584e96;
    EXPECT_NE(reason_for(s, "L").find("<= 1000000 diameters"), std::string::npos) << reason_for(s, "L");
    s.L = 6e5;  // aspect 2: L_y = 1.2e6
    EXPECT_NE(reason_for(s, "L").find("aspect*L = 1.2e+06"), std::string::npos) << reason_for(s, "L");
    s.L = 10;
    s.h = 1e300;  // N = 0.64 L^2 aspect h / (pi/6) would overflow int64
    EXPECT_NE(reason_for(s, "h").find("<= 1000000"), std::string::npos) << reason_for(s, "h");
    s.h = 3;
    s.H = 2e6;
    EXPECT_NE(reason_for(s, "H").find("<= 1000000"), std::string::npos) << reason_for(s, "H");
    // Sides within the limit, few particles, but a cell list too large: cells of 1 + 1/16 + 0.4 =
    // 1.4625 give floor(5000 / 1.4625) = 3418, floor(10000 / 1.4625) = 6837 and floor(10 / 1.4625)
    // = 6 of them, 1.402e8 in all, above 1e8; N = 0.64 x 5000 x 10000 x 0.001 / (pi/6) = 61,115.
    s.L = 5000;
    s.h = 0.001;
    s.H = 10;
    EXPECT_NE(reason_for(s, "L").find("needs 140213196 cells"), std::string::npos) << reason_for(s, "L");
    s.H = 5;  // floor(5 / 1.4625) = 3: 7.01e7 cells, within the limit
    EXPECT_TRUE(complete_and_validate(s).empty()) << reason_for(s, "L");
    EXPECT_EQ(s.N, 61115);
}

// ---------------------------------------------------------------------------------------------
// Very hot and very cold starts of a full scene (L = 6, h = 2: N = 176, H = 3).

Scene small_scene(double T0) {
    Scene s;
    s.L = 6;
    s.h = 2;
    s.F = 0.3;
    s.seed = 3;
    s.T0_over_Ecb = T0 / s.E_cb;
    EXPECT_TRUE(complete_and_validate(s).empty());
    return s;
}

void run_extreme_start(double T0, double t_end, std::uint64_t check_every, std::uint64_t min_events) {
    const Scene s = small_scene(T0);
    const InitialState st = initial_state(s);
    // the drawn velocities have the requested temperature
    double v2 = 0;
    for (const auto& v : st.vel) v2 += v.x * v.x + v.y * v.y + v.z * v.z;
    EXPECT_NEAR(v2 / (3.0 * st.vel.size()), T0, 1e-9 * T0);
    EngineConfig c = config_for(s);
    c.check_every = check_every;
    Engine e(c, st.pos, st.vel);
    const double px0 = e.momentum().x;
    auto sum_abs_vx = [&] {
        double s = 0;
        for (std::uint32_t i = 0; i < e.size(); ++i) s += std::fabs(e.velocity(i).x);
        return s;
    };
    double sum_vx = sum_abs_vx();
    ASSERT_NO_THROW(e.run(t_end));
    sum_vx = std::max(sum_vx, sum_abs_vx());
    EXPECT_EQ(e.time(), t_end);
    EXPECT_GT(e.counters().physical(), min_events);
    const Ledger l = e.ledger();
    EXPECT_LT(std::fabs(l.drift / l.initial), 1e-9) << "drift " << l.drift << " of " << l.initial;
    EXPECT_LT(std::fabs(e.momentum().x - px0), 1e-12 * sum_vx);
    expect_sound_state(e, "extreme start");
}

TEST(HardCases, VeryHotStart) { run_extreme_start(1e4, 0.03, 200, 5000); }

TEST(HardCases, VeryColdStart) {
    // speeds ~1e-4: the gas falls as a body, lands, and the first contacts trap it in bridges
    run_extreme_start(1e-8, 8.0, 100, 3000);
}

}  // namespace
}  // namespace wetsweep
