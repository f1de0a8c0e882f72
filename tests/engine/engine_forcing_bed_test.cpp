// The forcing in a bed, where particles collide: the hard cases of issue 14.
// - A uniform force only moves the centre of mass (y is periodic): the same bed with and
//   without it must keep the same relative motion, bridge network and event counts.
// - A bonded dimer and a small bonded cluster in the cosine field converge at second order in
//   kick_dt to a reference run with a 64 times smaller step.
// - The energy ledger closes to roundoff in a forced bed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "engine/engine.hpp"
#include "engine/init.hpp"
#include "engine/scene.hpp"
#include "test_support.hpp"

namespace wetsweep {
namespace {

using testing::wrap_image;

Scene small_bed() {
    Scene s;
    s.L = 6;
    s.h = 3;  // N = 264
    s.F = 0;
    s.seed = 3;
    s.T0_over_Ecb = 4;
    EXPECT_TRUE(complete_and_validate(s).empty());
    return s;
}

TEST(ForcingBed, UniformFieldMovesOnlyTheCentreOfMass) {
    const Scene s = small_bed();
    const InitialState st = initial_state(s);
    EngineConfig free_cfg = (config_for(s));
    free_cfg.sample_dt = 0;
    EngineConfig pushed_cfg = free_cfg;
    pushed_cfg.F = 0.5;
    pushed_cfg.uniform_field = true;
    Engine a(free_cfg, st.pos, st.vel), b(pushed_cfg, st.pos, st.vel);
    const std::uint32_t n = static_cast<std::uint32_t>(a.size());
    // about 10 collisions per particle in the free bed
    double t = 0;
    while (a.counters().collisions < 10u * n) {
        t += 0.05;
        a.run(t);
    }
    b.run(t);
    std::printf("t = %g, %.1f collisions per particle, %lld bridges\n", t,
                static_cast<double>(a.counters().collisions) / n, static_cast<long long>(a.bridges()));
    ASSERT_GT(b.counters().kicks, 0u);
    // y of every particle moved by the same shift (F t^2 / 2 up to the leapfrog's F dt^2 / 8);
    // x and z did not move at all
    const EngineConfig& c = a.config();
    const double shift0 = wrap_image(b.position(0).y - a.position(0).y, c.Ly);
    EXPECT_NEAR(shift0, wrap_image(0.5 * pushed_cfg.F * t * t, c.Ly), pushed_cfg.F * c.kick_dt * c.kick_dt / 8 + 1e-9);
    double worst = 0, worst_v = 0;
    for (std::uint32_t i = 0; i < n; ++i) {
        const Vec3 p = a.position(i), q = b.position(i), u = a.velocity(i), v = b.velocity(i);
        worst = std::max({worst, std::fabs(q.x - p.x), std::fabs(q.z - p.z),
                          std::fabs(wrap_image(q.y - p.y - shift0, c.Ly))});
        worst_v = std::max({worst_v, std::fabs(v.x - u.x), std::fabs(v.z - u.z),
                            std::fabs(v.y - u.y - pushed_cfg.F * t)});
    }
    std::printf("largest difference of relative positions %.2e, of relative velocities %.2e\n", worst, worst_v);
    EXPECT_LT(worst, 1e-9);
    EXPECT_LT(worst_v, 1e-9);
    // the same bridge network and the same physical events
    EXPECT_EQ(a.bridges(), b.bridges());
    int network_differences = 0;
    for (std::uint32_t i = 0; i < n; ++i)
        for (std::uint32_t j = i + 1; j < n; ++j) network_differences += a.bridged(i, j) != b.bridged(i, j);
    EXPECT_EQ(network_differences, 0);
    const Counters &x = a.counters(), &y = b.counters();
    EXPECT_EQ(x.collisions, y.collisions);
    EXPECT_EQ(x.edge_reflections, y.edge_reflections);
    EXPECT_EQ(x.ruptures, y.ruptures);
    EXPECT_EQ(x.bridges_formed, y.bridges_formed);
    EXPECT_EQ(x.floor_hits, y.floor_hits);
    EXPECT_EQ(x.ceiling_hits, y.ceiling_hits);
    EXPECT_GT(x.ruptures, 0u);  // the network changed on the way: the test means something
}

// Few bonded particles in a periodic box without gravity, in the cosine field.
struct Cluster {
    std::vector<Vec3> pos, vel;
};

// A bonded dimer: random orientation, just apart and approaching (the bridge forms at once),
// random relative velocity of size v, zero total momentum.
Cluster dimer(std::uint64_t seed, double v) {
    std::mt19937_64 rng(seed);
    auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53 * 2.0 - 1.0; };
    Vec3 n{u(), u(), u()}, w{u(), u(), u()};
    const double nn = testing::norm(n);
    n = {n.x / nn, n.y / nn, n.z / nn};
    const double wn = testing::dot(w, n);
    w = {w.x - wn * n.x, w.y - wn * n.y, w.z - wn * n.z};  // tangential part, then an inward one
    const double ww = testing::norm(w);
    w = {v * (0.6 * w.x / ww - 0.8 * n.x), v * (0.6 * w.y / ww - 0.8 * n.y), v * (0.6 * w.z / ww - 0.8 * n.z)};
    const Vec3 c{2.0 + 6.0 * (u() + 1) / 2, 5.0, 5.0};
    const double r = 0.5005;
    return {{{c.x - r * n.x, c.y - r * n.y, c.z - r * n.z}, {c.x + r * n.x, c.y + r * n.y, c.z + r * n.z}},
            {{-0.5 * w.x, -0.5 * w.y, -0.5 * w.z}, {0.5 * w.x, 0.5 * w.y, 0.5 * w.z}}};
}

Cluster tetrahedron(std::uint64_t seed, double v) {
    // a tetrahedron of edge 1.002 with random velocities of size about v and zero sum
    const double e = 1.002;
    std::vector<Vec3> pos{{0, 0, 0}, {e, 0, 0}, {e / 2, e * std::sqrt(3.0) / 2, 0},
                          {e / 2, e * std::sqrt(3.0) / 6, e * std::sqrt(2.0 / 3.0)}};
    for (auto& p : pos) p = {p.x + 2.3, p.y + 4.0, p.z + 4.0};
    std::mt19937_64 rng(seed);
    std::vector<Vec3> vel(4);
    Vec3 mean;
    auto u = [&] { return 2.0 * v * (static_cast<double>(rng() >> 11) * 0x1.0p-53 - 0.5); };
    for (auto& w : vel) {
        w = {u(), u(), u()};
        mean = {mean.x + w.x / 4, mean.y + w.y / 4, mean.z + w.z / 4};
    }
    // less the mean, and inward towards the centre, so that every pair meets and bonds
    const Vec3 c{pos[0].x / 4 + pos[1].x / 4 + pos[2].x / 4 + pos[3].x / 4, pos[0].y / 4 + pos[1].y / 4 + pos[2].y / 4 + pos[3].y / 4,
                 pos[0].z / 4 + pos[1].z / 4 + pos[2].z / 4 + pos[3].z / 4};
    for (std::size_t i = 0; i < 4; ++i)
        vel[i] = {vel[i].x - mean.x - v * (pos[i].x - c.x), vel[i].y - mean.y - v * (pos[i].y - c.y),
                  vel[i].z - mean.z - v * (pos[i].z - c.z)};
    return {pos, vel};
}

struct Final {
    std::vector<Vec3> pos, vel;
    Counters counters;
    std::int64_t bridges;
};

EngineConfig cluster_box(double dt) {
    EngineConfig c = (testing::periodic_box(10.0, true));
    c.F = 0.3;
    c.E_cb = 2.0;  // deep enough that no bond breaks
    // A well of 0.25 instead of the model's 1/16 and F = 0.3: kick_dt = 0.2 is then already
    // small against the time between events, and four bonded bodies are not yet chaotic
    // within the horizon (with the narrow well they are: every kick_dt then errs by O(1) at t = 6).
    c.s_cb = 0.25;
    c.kick_dt = dt;
    return c;
}

// A time near T_max in the middle of the longest gap between two physical events of the
// reference run: the runs compared there have all made the same events.
double quiet_time(const Cluster& cl, double dt, double T_max) {
    Engine e(cluster_box(dt), cl.pos, cl.vel);
    std::vector<double> times;
    while (e.time() < T_max) {
        const std::uint64_t before = e.counters().physical();
        if (e.step(1) == 0) break;
        if (e.counters().physical() > before) times.push_back(e.time());
    }
    double best_gap = 0, T = T_max;
    for (std::size_t k = 1; k < times.size(); ++k)
        if (times[k] > 0.7 * T_max && times[k] - times[k - 1] > best_gap) {
            best_gap = times[k] - times[k - 1];
            T = 0.5 * (times[k] + times[k - 1]);
        }
    return T;
}

Final run_cluster(const Cluster& cl, double dt, double T) {
    Engine e(cluster_box(dt), cl.pos, cl.vel);
    e.run(T);
    Final f{{}, {}, e.counters(), e.bridges()};
    for (std::uint32_t i = 0; i < e.size(); ++i) {
        f.pos.push_back(e.position(i));
        f.vel.push_back(e.velocity(i));
    }
    return f;
}

double distance(const Final& a, const Final& b) {
    double d = 0;
    for (std::size_t i = 0; i < a.pos.size(); ++i) {
        d = std::max({d, std::fabs(wrap_image(a.pos[i].x - b.pos[i].x, 10.0)),
                      std::fabs(wrap_image(a.pos[i].y - b.pos[i].y, 10.0)),
                      std::fabs(wrap_image(a.pos[i].z - b.pos[i].z, 10.0))});
        d = std::max({d, std::fabs(a.vel[i].x - b.vel[i].x), std::fabs(a.vel[i].y - b.vel[i].y),
                      std::fabs(a.vel[i].z - b.vel[i].z)});
    }
    return d;
}

// Error of each kick_dt against the 64 times finer reference, as the median over an ensemble
// of clusters: the error of one event-driven run is O(dt^2) times a factor that depends on
// where each event falls within its step, erratic from one dt to the next, and a run whose
// near-simultaneous events come in another order than the reference's is an outlier.
void expect_second_order(const std::vector<Cluster>& ensemble, double T_max, const char* what) {
    const std::vector<double> dts{0.2, 0.1, 0.05, 0.025};
    std::vector<std::vector<double>> errs(dts.size());
    for (const Cluster& cl : ensemble) {
        const double T = quiet_time(cl, dts.back() / 64, T_max);
        const Final ref = run_cluster(cl, dts.back() / 64, T);
        ASSERT_GT(ref.bridges, 0) << what;
        ASSERT_GE(ref.counters.edge_reflections, 3u) << what;
        ASSERT_GE(ref.counters.collisions, 3u) << what;
        EXPECT_EQ(ref.counters.ruptures, 0u) << what;
        std::printf("%s: T = %.3f, %3llu collisions, %3llu reflections, errors", what, T,
                    static_cast<unsigned long long>(ref.counters.collisions),
                    static_cast<unsigned long long>(ref.counters.edge_reflections));
        for (std::size_t i = 0; i < dts.size(); ++i) {
            const double err = distance(run_cluster(cl, dts[i], T), ref);
            std::printf(" %.2e", err);
            errs[i].push_back(err);
        }
        std::printf("\n");
    }
    std::vector<double> log_err;
    for (auto& e : errs) {
        std::sort(e.begin(), e.end());
        log_err.push_back(std::log(0.5 * (e[(e.size() - 1) / 2] + e[e.size() / 2])));
    }
    // least-squares slope of log error against log kick_dt
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < dts.size(); ++i) {
        const double x = std::log(dts[i]), y = log_err[i];
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    const double m = static_cast<double>(dts.size());
    const double slope = (m * sxy - sx * sy) / (m * sxx - sx * sx);
    std::printf("%s: median errors", what);
    for (double l : log_err) std::printf(" %.2e", std::exp(l));
    std::printf(", observed order %.3f\n", slope);
    EXPECT_GE(slope, 1.9) << what;
    for (std::size_t i = 0; i + 1 < dts.size(); ++i)
        EXPECT_GE((log_err[i] - log_err[i + 1]) / std::log(2.0), 1.3) << what << ": kick_dt " << dts[i] << " -> " << dts[i + 1];
}

TEST(ForcingBed, BondedDimerConvergesAtSecondOrder) {
    std::vector<Cluster> ensemble;
    for (int k = 0; k < 8; ++k) ensemble.push_back(dimer(k + 1, 0.5));
    expect_second_order(ensemble, 6.0, "dimer");
}

TEST(ForcingBed, BondedTetrahedronConvergesAtSecondOrder) {
    std::vector<Cluster> ensemble;
    for (int k = 0; k < 8; ++k) ensemble.push_back(tetrahedron(k + 1, 0.5));
    expect_second_order(ensemble, 6.0, "tetrahedron");
}

TEST(ForcingBed, LedgerClosesInAForcedBed) {
    Scene s;
    s.L = 8;
    s.h = 3;
    s.F = 1.2;
    s.seed = 11;
    s.sample_dt = 0.5;
    ASSERT_TRUE(complete_and_validate(s).empty());
    const InitialState st = initial_state(s);
    Engine e((config_for(s)), st.pos, st.vel);
    e.run(30.0);
    const Ledger l = e.ledger();
    std::printf("work %.6g, dissipated %.6g, initial %.6g, drift %.2e\n", l.work, l.dissipated, l.initial, l.drift);
    EXPECT_GT(std::fabs(l.work), 0.05 * l.initial);  // the forcing did real work
    EXPECT_GT(e.counters().ruptures, 1000u);
    EXPECT_LT(std::fabs(l.drift), 1e-12 * l.initial);
    // every sample closes too, with the velocities of the moment
    for (const Sample& x : e.series())
        EXPECT_LT(std::fabs(x.kinetic + x.potential + x.dissipated - x.work - l.initial), 1e-12 * l.initial) << x.t;
}

}  // namespace
}  // namespace wetsweep

namespace wetsweep {
namespace {

TEST(ForcingBed, BridgedPairHeldAtFullStretchDoesNotLoop) {
    // A run of the F_ex measurement at L = 10 (point seed 1, third run) where a differential
    // force held a bonded pair at the bridge edge with no normal speed left: without the edge
    // rest speed it looped at one instant (t = 28.17499965) and ended in an engine error.
    Scene s;
    s.L = 10;
    s.h = 5;
    s.F = 1.6656229639397888;
    s.seed = 16171810823986729605ull;
    s.sample_dt = 0.5;
    ASSERT_TRUE(complete_and_validate(s).empty());
    const InitialState st = initial_state(s);
    Engine e(config_for(s), st.pos, st.vel);
    ASSERT_NO_THROW(e.run(28.2));
    EXPECT_NO_THROW(e.check_invariants());
    EXPECT_LT(std::fabs(e.ledger().drift), 1e-12 * e.ledger().initial);
}

}  // namespace
}  // namespace wetsweep
