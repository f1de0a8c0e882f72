// Invariants over long random runs of full scenes (together more than 1e7 physical events):
// the energy ledger closes to roundoff, x momentum is conserved (nothing acts along x), no
// overlap, every bridge within its well, bridge bookkeeping consistent; and the walls carry
// the weight of the bed: floor force - ceiling force = N m g on time average, exactly so once
// the change of the total z momentum is accounted for.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "engine/engine.hpp"
#include "engine/init.hpp"
#include "engine/scene.hpp"
#include "test_support.hpp"

namespace wetsweep {
namespace {

double sum_abs_vx(const Engine& e) {
    double s = 0;
    for (std::uint32_t i = 0; i < e.size(); ++i) s += std::fabs(e.velocity(i).x);
    return s;
}

// Runs to t_end, checking along the way (every `every` samples) the ledger, x momentum and the
// bridge bookkeeping, the full invariant check, and the z-momentum balance of the walls over
// each sample interval:
//   (floor force - ceiling force) dt = N g dt + P_z(t_k) - P_z(t_k-1).
void long_run(const Scene& s, double t_end, std::uint64_t min_events) {
    const InitialState st = initial_state(s);
    const EngineConfig cfg = config_for(s);
    Engine e(cfg, st.pos, st.vel);
    const double n = static_cast<double>(e.size());
    const double px0 = e.momentum().x;
    double worst_drift = 0, worst_px = 0, worst_balance = 0;
    double pz_prev = e.momentum().z, t_prev = 0;
    std::size_t k = 0;
    int failures = 0;
    e.run(t_end, [&](const Engine& en) {
        const Sample& smp = en.series().back();
        const double pz = en.momentum().z;
        if (en.series().size() > 1) {
            const double dt = smp.t - t_prev;
            const double lhs = (smp.floor_force - smp.ceiling_force) * dt;
            const double rhs = n * cfg.g * dt + (pz - pz_prev);
            worst_balance = std::max(worst_balance, std::fabs(lhs - rhs) / (n * dt));
        }
        pz_prev = pz;
        t_prev = smp.t;
        if (++k % 20 == 0) {
            const Ledger l = en.ledger();
            worst_drift = std::max(worst_drift, std::fabs(l.drift / l.initial));
            worst_px = std::max(worst_px, std::fabs(en.momentum().x - px0) / sum_abs_vx(en));
            const Counters& c = en.counters();
            if (en.bridges() != static_cast<std::int64_t>(c.bridges_formed - c.ruptures) && failures++ < 3)
                ADD_FAILURE() << "t = " << smp.t << ": bridges " << en.bridges() << " != formed - ruptured";
            if (smp.bridges != en.bridges() && failures++ < 3) ADD_FAILURE() << "sample bridges disagree";
            try {
                en.check_invariants();
            } catch (const std::exception& ex) {
                if (failures++ < 3) ADD_FAILURE() << "t = " << smp.t << ": " << ex.what();
            }
        }
        return false;
    });
    EXPECT_EQ(e.time(), t_end);
    EXPECT_GE(e.counters().physical(), min_events);
    std::printf("N = %zu, %llu physical events, %llu ruptures, work %.6g, drift / initial %.3g\n", e.size(),
                static_cast<unsigned long long>(e.counters().physical()),
                static_cast<unsigned long long>(e.counters().ruptures), e.ledger().work,
                e.ledger().drift / e.ledger().initial);
    const Ledger l = e.ledger();
    worst_drift = std::max(worst_drift, std::fabs(l.drift / l.initial));
    EXPECT_LT(worst_drift, 1e-9);
    EXPECT_LT(worst_px, 1e-12) << "x momentum not conserved";
    EXPECT_LT(worst_balance, 1e-9) << "wall impulses do not balance weight and z momentum";
    // the forcing did real work, and ruptures dissipated real energy
    if (s.F > 0) {
        EXPECT_GT(l.work, 0.1 * l.initial);
    }
    EXPECT_GT(l.dissipated, 0.1 * l.initial);
    EXPECT_GT(e.counters().ruptures, 1000u);
    EXPECT_GT(e.bridges(), 0);
    testing::expect_sound_state(e, "end of the long run");
}

TEST(Invariants, LongFlowingRunL10h4) { long_run(testing::bed_scene(10, 4, 2.0, 11), 220.0, 5'000'000); }

TEST(Invariants, LongRunL12h3) { long_run(testing::bed_scene(12, 3, 1.2, 12), 220.0, 5'000'000); }

TEST(Invariants, CheckEveryOnAShorterRun) {
    const Scene s = testing::bed_scene(10, 5, 1.5, 13);
    const InitialState st = initial_state(s);
    EngineConfig cfg = config_for(s);
    cfg.check_every = 4000;
    Engine e(cfg, st.pos, st.vel);
    EXPECT_NO_THROW(e.run(15.0));
    EXPECT_GT(e.counters().physical(), 300'000u);
    testing::expect_sound_state(e, "check_every run");
}

// A settled bed with no forcing: the time-averaged floor force minus the ceiling force is the
// weight N m g = N, within the statistical error of the finite average.
TEST(Invariants, FloorCarriesTheWeightOfTheSettledBed) {
    const Scene s = testing::bed_scene(10, 4, 0.0, 14);
    const InitialState st = initial_state(s);
    Engine e(config_for(s), st.pos, st.vel);
    const double n = static_cast<double>(e.size());
    const double t_settle = 30.0, t_end = 130.0;
    e.run(t_settle);
    e.run(t_end);
    double impulse = 0, span = 0;
    std::vector<double> block;  // 10-unit block means, for the statistical error
    double bsum = 0, bspan = 0;
    const auto& ser = e.series();
    for (std::size_t k = 1; k < ser.size(); ++k) {
        if (ser[k - 1].t < t_settle) continue;
        const double dt = ser[k].t - ser[k - 1].t;
        const double f = ser[k].floor_force - ser[k].ceiling_force;
        impulse += f * dt;
        span += dt;
        bsum += f * dt;
        bspan += dt;
        if (bspan >= 10.0 - 1e-9) {
            block.push_back(bsum / bspan);
            bsum = bspan = 0;
        }
    }
    ASSERT_NEAR(span, t_end - t_settle, 1e-9);
    ASSERT_EQ(block.size(), 10u);
    const double mean = impulse / span;
    double var = 0;
    for (double b : block) var += (b - mean) * (b - mean);
    const double sem = std::sqrt(var / (block.size() - 1) / block.size());
    EXPECT_NEAR(mean, n, std::max(4.0 * sem, 1e-3 * n)) << "N = " << n << ", block error " << sem;
    EXPECT_LT(sem, 0.01 * n);
    EXPECT_LT(e.measure().E_y / n, 0.1) << "the bed has not settled";
}

// step() takes no samples; a run() after it must not go back in time to take the samples
// step() passed over (their observables would describe no state the system was ever in:
// every particle back-extrapolated along its current flight, through its past collisions).
TEST(Sampling, RunAfterStepNeverGoesBackInTime) {
    const Scene s = testing::bed_scene(6, 2, 0.5, 3);
    const InitialState st = initial_state(s);
    Engine e(config_for(s), st.pos, st.vel);
    e.step(60000);
    const double t0 = e.time();
    ASSERT_GT(t0, 2 * s.sample_dt);  // step() ran past some sample times
    double earliest = t0;
    e.run(t0 + 2.0, [&](const Engine& en) {
        earliest = std::min(earliest, en.time());
        return false;
    });
    EXPECT_GE(earliest, t0) << "run() after step() rewound the clock to take samples";
    // step() took the samples it passed, as run() would have: one every sample_dt, in order
    const auto& ser = e.series();
    for (std::size_t k = 0; k < ser.size(); ++k) EXPECT_DOUBLE_EQ(ser[k].t, k * s.sample_dt);
    EXPECT_EQ(e.time(), t0 + 2.0);
    testing::expect_sound_state(e, "after step and run");
}

}  // namespace
}  // namespace wetsweep
