// The shear forcing F cos(2 pi x / L) along +y, applied kick-drift-kick: at the instants
// t_k = k kick_dt every particle takes the impulse F cos(k x_i) kick_dt (half of it at t_0), and
// observables report the velocity of the moment (the last impulse less its part not yet due).
// A free particle moving at constant v_x feels f(t) = F cos(k (x0 + v_x t)), k = 2 pi / L, so
// exactly v_y(t) = v_y0 + F / (k v_x) [sin k x(t) - sin k x0]. At kick instants the scheme is
// the composite trapezoid rule of f along the flight, with the leading error
//   sum - int_0^T f = dt^2 / 12 [f'(T) - f'(0)] + O(dt^4),
// and the energy ledger must book the forcing's work as the particle's kinetic energy change.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include <cmath>
#include <vector>

#include "engine/engine.hpp"
#include "engine/scene.hpp"
#include "test_support.hpp"

namespace wetsweep {
namespace {

constexpr double kL = 10.0, kF = 0.7, kVx = 1.3, kX0 = 0.0, kVy0 = 0.2, kT = 2.0;
const double kWave = 2.0 * kPi / kL;

double vy_exact(double t) {
    return kVy0 + kF / (kWave * kVx) * (std::sin(kWave * (kX0 + kVx * t)) - std::sin(kWave * kX0));
}
double fprime(double t) { return -kF * kWave * kVx * std::sin(kWave * (kX0 + kVx * t)); }

EngineConfig forcing_box(double dt) {
    EngineConfig c = testing::periodic_box(kL, true);
    c.F = kF;
    c.kick_dt = dt;
    return c;
}

struct Measured {
    double vy, work, kinetic0, kinetic, drift;
    std::uint64_t kicks;
};

Measured run_single(double dt) {
    Engine e(forcing_box(dt), {{kX0, 5.0, 5.0}}, {{kVx, kVy0, 0.0}});
    const double k0 = e.ledger().kinetic;
    // kick instants 0, dt, ..., T = 2 (a kick instant for every dt used here)
    e.run(kT);
    const Ledger l = e.ledger();
    return {e.velocity(0).y, l.work, k0, l.kinetic, l.drift, e.counters().kicks};
}

TEST(Forcing, KickDriftKickIsTheTrapezoidRuleAtSecondOrder) {
    const std::vector<double> dts{0.2, 0.1, 0.05, 0.025};
    std::vector<double> err;
    for (double dt : dts) {
        const Measured m = run_single(dt);
        EXPECT_EQ(m.kicks, static_cast<std::uint64_t>(std::llround(kT / dt)) + 1) << "dt = " << dt;
        err.push_back(m.vy - vy_exact(kT));
        // leading error term of the composite trapezoid rule (sign included)
        const double lead = dt * dt / 12.0 * (fprime(kT) - fprime(0.0));
        EXPECT_NEAR(err.back(), lead, 0.02 * std::fabs(lead)) << "dt = " << dt;
    }
    for (std::size_t i = 0; i < err.size(); ++i)
        std::printf("kick_dt %-6g  v_y error %.3e%s\n", dts[i], err[i],
                    i ? ("  order " + std::to_string(std::log2(std::fabs(err[i - 1] / err[i])))).c_str() : "");
    for (std::size_t i = 0; i + 1 < err.size(); ++i) {
        const double order = std::log2(std::fabs(err[i] / err[i + 1]));
        EXPECT_GT(order, 1.8) << "dt " << dts[i] << " -> " << dts[i + 1];
        EXPECT_LT(order, 2.2) << "dt " << dts[i] << " -> " << dts[i + 1];
    }
    EXPECT_LT(std::fabs(err.back()), 1e-4);
}

TEST(Forcing, LedgerBooksWorkAsKineticEnergyChange) {
    for (double dt : {0.1, 0.025}) {
        const Measured m = run_single(dt);
        // the forcing is the only thing acting: its work is the kinetic energy change
        EXPECT_NEAR(m.work, m.kinetic - m.kinetic0, 1e-13);
        EXPECT_NEAR(m.drift, 0.0, 1e-13);
        EXPECT_NEAR(m.kinetic - m.kinetic0, 0.5 * (m.vy * m.vy - kVy0 * kVy0), 1e-13);
        // and it converges to the exact work int F cos(kx) v_y dt = [v_y^2 / 2] of the exact flow
        const double w_exact = 0.5 * (vy_exact(kT) * vy_exact(kT) - kVy0 * kVy0);
        EXPECT_NEAR(m.work, w_exact, 0.6 * dt * dt * std::fabs(fprime(kT) - fprime(0.0)));
        EXPECT_GT(std::fabs(m.work), 0.1);  // the test means something: real work was done
    }
}

TEST(Forcing, ParticlesShareTheKickInstants) {
    // three free particles far apart in z (periodic z of 10, separations >= 3). Each receives
    // F cos(k x(t_j)) w_j at every t_j = j dt (w_0 = dt / 2, then dt), and at a time T between
    // kick instants reports that sum less the part of the last impulse not yet due,
    // (t_n + dt / 2 - T) F cos(k x(t_n)). That quadrature is done here; it converges at second
    // order to the exact flow.
    const double dt = 0.05;
    const std::vector<double> x0{0.3, 4.1, 7.7}, vx{1.3, -0.9, 2.1}, z{1.0, 4.5, 8.0};
    std::vector<Vec3> pos, vel;
    for (int i = 0; i < 3; ++i) {
        pos.push_back({x0[i], 5.0, z[i]});
        vel.push_back({vx[i], 0.0, 0.0});
    }
    Engine e(forcing_box(dt), pos, vel);
    for (double T : {1.8326, 1.85, 2.0161}) {
        e.run(T);
        const int n = static_cast<int>(std::floor(T / dt + 1e-9));  // last kick instant t_n <= T
        for (int i = 0; i < 3; ++i) {
            auto f = [&](int j) { return kF * std::cos(kWave * (x0[i] + vx[i] * j * dt)); };
            double sum = 0;
            for (int j = 0; j <= n; ++j) sum += (j == 0 ? 0.5 * dt : dt) * f(j);
            sum -= (n * dt + 0.5 * dt - T) * f(n);
            EXPECT_NEAR(e.velocity(i).y, sum, 1e-12) << "particle " << i << " T " << T;
            const double exact = kF / (kWave * vx[i]) * (std::sin(kWave * (x0[i] + vx[i] * T)) - std::sin(kWave * x0[i]));
            EXPECT_NEAR(e.velocity(i).y, exact, 0.5 * dt * dt) << "particle " << i;
            EXPECT_EQ(e.velocity(i).x, vx[i]);
        }
    }
    EXPECT_EQ(e.counters().kick_instants, static_cast<std::uint64_t>(std::floor(2.0161 / dt)) + 1);
    EXPECT_EQ(e.counters().kicks, 3 * e.counters().kick_instants);
    EXPECT_EQ(e.counters().physical(), 0u);
}

TEST(Forcing, NoForceNoKicks) {
    EngineConfig c = forcing_box(0.05);
    c.F = 0.0;
    Engine e(c, {{1.0, 5.0, 5.0}}, {{kVx, kVy0, 0.0}});
    e.run(5.0);
    EXPECT_EQ(e.counters().kicks, 0u);
    EXPECT_EQ(e.velocity(0).y, kVy0);
    EXPECT_EQ(e.ledger().work, 0.0);
}

TEST(Forcing, ImpulsesOfParticlesAtRest) {
    // particles at rest stay where they are, so at any time T each has taken F cos(k x_i) T:
    // the impulses dt/2 + n dt less the dt/2 - (T - t_n) not yet due. Same-z neighbours are 2
    // apart, so nothing ever collides.
    const int n = 10;
    const double dt = 0.05;
    std::vector<Vec3> pos, vel;
    for (int i = 0; i < n; ++i) {
        pos.push_back({(i + 0.5) * kL / n, 5.0, 1.0 + 4.0 * (i % 2)});
        vel.push_back({0, 0, 0});
    }
    Engine e(forcing_box(dt), pos, vel);
    for (double T : {0.5, 0.5312}) {
        e.run(T);
        double py = 0, py_expect = 0;
        for (int i = 0; i < n; ++i) {
            const double expect = T * kF * std::cos(kWave * pos[i].x);
            EXPECT_NEAR(e.velocity(i).y, expect, 1e-13) << "particle " << i;
            EXPECT_NEAR(e.position(i).x, pos[i].x, 1e-15);
            py += e.velocity(i).y;
            py_expect += expect;
        }
        EXPECT_NEAR(py, py_expect, 1e-12);
    }
    EXPECT_EQ(e.counters().kicks, 11u * n);  // instants 0, 0.05, ..., 0.5
    EXPECT_EQ(e.counters().physical(), 0u);
}

TEST(Forcing, UniformFieldGivesEveryParticleTheSameImpulse) {
    EngineConfig c = forcing_box(0.05);
    c.uniform_field = true;
    Engine e(c, {{0.3, 5.0, 1.0}, {5.0, 5.0, 5.0}}, {{kVx, 0.0, 0.0}, {0.0, 0.0, 0.0}});
    const double T = 1.234;
    e.run(T);
    for (std::uint32_t i = 0; i < 2; ++i) EXPECT_NEAR(e.velocity(i).y, kF * T, 1e-13);
    // y(T) = y0 + F T^2 / 2 up to the leapfrog's position error, at most F dt^2 / 8
    EXPECT_NEAR(e.position(1).y, 5.0 + 0.5 * kF * T * T, kF * 0.05 * 0.05 / 8 + 1e-13);
}

}  // namespace
}  // namespace wetsweep
