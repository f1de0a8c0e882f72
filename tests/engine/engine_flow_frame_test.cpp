// The flow frame (EngineConfig::flow_frame, the scene's "list_frame": "flow"): list regions and
// centres that move along y with the bed's flow. It is bookkeeping, not physics, so:
// - over a horizon short enough that chaos has not amplified roundoff, a run in the flow frame
//   has the same events of every kind as the same run in the fixed frame, and the same state;
// - every invariant holds, checked after every few events, on the hard cases of the frame: a
//   bed sliding as one block, a box three cells long along y (every row scanned), a kick step
//   whose drift the frame must be slowed for, and a melt without gravity (spherical regions);
// - a block sliding under a uniform field leaves its regions in the fixed frame but not in a
//   frame that slides with it;
// - a checkpoint continues bit for bit, and one of a fixed-frame run stays in format 3.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "engine/geometry.hpp"
#include "engine/init.hpp"
#include "engine/scene.hpp"
#include "test_support.hpp"

namespace wetsweep {
namespace {

using testing::bits;

Engine start(const Scene& s, bool flow, std::uint64_t check_every = 0) {
    const InitialState st = initial_state(s);
    EngineConfig c = config_for(s);
    c.flow_frame = flow;
    c.check_every = check_every;
    return Engine(c, st.pos, st.vel);
}

TEST(FlowFrame, MaxAbsSinAgreesWithDenseSampling) {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> start(-20.0, 20.0), width(0.0, 4.0);
    for (int k = 0; k < 2000; ++k) {
        const double a = start(rng), b = a + (k % 10 == 0 ? 0.0 : width(rng));
        double sampled = 0;
        constexpr int kSamples = 20000;
        for (int j = 0; j <= kSamples; ++j) sampled = std::max(sampled, std::fabs(std::sin(a + (b - a) * j / kSamples)));
        const double m = geom::max_abs_sin(a, b);
        // never below any sampled value (it bounds the frame's shear), and within the sampling's
        // resolution of the true maximum: |sin| is flat to (width / samples)^2 / 2 at its top
        EXPECT_GE(m, sampled - 1e-15) << a << " " << b;
        EXPECT_LE(m, sampled + 1e-7) << a << " " << b;
    }
    EXPECT_EQ(geom::max_abs_sin(1.0, 1.0 + 3.2), 1.0);  // wider than pi
}

TEST(FlowFrame, CosRangeAgreesWithDenseSampling) {
    std::mt19937_64 rng(4);
    std::uniform_real_distribution<double> start(-20.0, 20.0), width(0.0, 7.0);
    for (int k = 0; k < 2000; ++k) {
        const double a = start(rng), b = a + (k % 10 == 0 ? 0.0 : width(rng));
        double lo_s = 2, hi_s = -2;
        constexpr int kSamples = 20000;
        for (int j = 0; j <= kSamples; ++j) {
            const double c = std::cos(a + (b - a) * j / kSamples);
            lo_s = std::min(lo_s, c);
            hi_s = std::max(hi_s, c);
        }
        double lo = 0, hi = 0;
        geom::cos_range(a, b, lo, hi);
        EXPECT_LE(lo, lo_s + 1e-15) << a << " " << b;
        EXPECT_GE(hi, hi_s - 1e-15) << a << " " << b;
        EXPECT_GE(lo, lo_s - 1e-6) << a << " " << b;
        EXPECT_LE(hi, hi_s + 1e-6) << a << " " << b;
    }
}

// A forced bed in a box of 16 particles: the same physics in either frame, event for event.
TEST(FlowFrame, SameEventsAsTheFixedFrameOverAShortHorizon) {
    EngineConfig c;
    c.Lx = c.Ly = 4.4;
    c.H = 6.0;
    c.F = 1.5;
    c.sample_dt = 0.0;
    std::vector<Vec3> pos;
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 3; ++i) pos.push_back({(i + 0.5 + 0.25 * k) * 4.4 / 3, (j + 0.5 + 0.25 * k) * 4.4 / 3, 1.0 + 2.0 * k});
    pos.resize(16);
    const std::vector<Vec3> vel = maxwell_velocities(pos.size(), 2.0, 7);
    EngineConfig cf = c;
    cf.flow_frame = true;
    cf.check_every = 1;
    Engine fixed(c, pos, vel), flow(cf, pos, vel);
    for (double t = 0.5; t <= 4.0; t += 0.5) {
        fixed.run(t);
        flow.run(t);
        const Counters &a = fixed.counters(), &b = flow.counters();
        ASSERT_EQ(a.collisions, b.collisions) << "t = " << t;
        ASSERT_EQ(a.ruptures, b.ruptures) << "t = " << t;
        ASSERT_EQ(a.edge_reflections, b.edge_reflections) << "t = " << t;
        ASSERT_EQ(a.floor_hits, b.floor_hits) << "t = " << t;
        double worst = 0;
        for (std::uint32_t i = 0; i < fixed.size(); ++i) {
            const Vec3 p = fixed.position(i), q = flow.position(i);
            worst = std::max({worst, std::fabs(testing::wrap_image(p.x - q.x, c.Lx)),
                              std::fabs(testing::wrap_image(p.y - q.y, c.Ly)), std::fabs(p.z - q.z)});
        }
        ASSERT_LT(worst, 1e-7) << "t = " << t;
    }
    EXPECT_GT(fixed.counters().physical(), 200u);
    EXPECT_GT(fixed.counters().kick_instants, 30u);
}

TEST(FlowFrame, InvariantsHoldInAFlowingBed) {
    Engine e = start(testing::bed_scene(10, 4, 1.3, 4), true, 400);
    EXPECT_NO_THROW(e.run(8.0));
    EXPECT_GT(e.counters().rebuilds, 10000u);
    EXPECT_GT(e.series().back().c1, 0.2) << "the bed must flow for the frame to move";
    testing::expect_sound_state(e, "t = 8");
}

// A uniform field moves only the centre of mass: the bed slides as a block, faster and faster
// (F t = 12 by t = 6). In the fixed frame every particle leaves its region again and again; in a
// frame that slides with the block only the bed's own motion takes them out.
TEST(FlowFrame, ASlidingBlockStaysInItsRegions) {
    Scene s = testing::bed_scene(10, 4, 2.0, 5);
    s.field = "uniform";
    Engine fixed = start(s, false), flow = start(s, true, 1000);
    fixed.run(6.0);
    EXPECT_NO_THROW(flow.run(6.0));
    EXPECT_NEAR(flow.momentum().y / static_cast<double>(flow.size()), 12.0, 0.5);
    EXPECT_LT(3 * flow.counters().rebuilds, fixed.counters().rebuilds)
        << "flow " << flow.counters().rebuilds << ", fixed " << fixed.counters().rebuilds;
    testing::expect_sound_state(flow, "t = 6");
}

// Three cells along y (L_y = 4.5): the slack reaches every row. A kick step of 0.5 under a strong
// field: the frame must be slowed to (|V0| + |U|) kick_dt <= L_y / 10.
TEST(FlowFrame, NarrowBoxAndLongKickStep) {
    Scene s;
    s.L = 10;
    s.aspect = 0.45;
    s.h = 3;
    s.F = 3.0;
    s.seed = 6;
    s.kick_dt = 0.5;
    s.field = "uniform";
    ASSERT_TRUE(complete_and_validate(s).empty());
    Engine e = start(s, true, 200);
    EXPECT_NO_THROW(e.run(5.0));
    EXPECT_GT(e.momentum().y / static_cast<double>(e.size()), 10.0) << "the frame must have been slowed";
    testing::expect_sound_state(e, "t = 5");
}

// No gravity, no walls: spherical regions around moving centres.
TEST(FlowFrame, MeltWithoutGravity) {
    EngineConfig c = testing::periodic_box(8.0, true);
    c.F = 2.0;
    c.flow_frame = true;
    c.check_every = 200;
    std::vector<Vec3> pos;
    for (int k = 0; k < 5; ++k)
        for (int j = 0; j < 5; ++j)
            for (int i = 0; i < 5; ++i) pos.push_back({(i + 0.5) * 1.6, (j + 0.5) * 1.6, (k + 0.5) * 1.6});
    Engine e(c, pos, maxwell_velocities(pos.size(), 1.0, 9));
    EXPECT_NO_THROW(e.run(6.0));
    EXPECT_GT(e.counters().collisions, 1000u);
    testing::expect_sound_state(e, "t = 6");
}

std::uint32_t format_of(const std::string& bytes) {
    std::uint32_t v = 0;
    std::memcpy(&v, bytes.data() + 8, sizeof v);  // after the 8-byte magic
    return v;
}

TEST(FlowFrame, CheckpointContinuesBitForBit) {
    const Scene s = testing::bed_scene(10, 4, 1.3, 7);
    Engine orig = start(s, true), straight = start(s, true);
    orig.run(3.37);
    std::stringstream buf;
    orig.save(buf, "flow");
    EXPECT_EQ(format_of(buf.str()), 4u);
    Engine loaded = Engine::load(buf, nullptr);
    std::stringstream again;
    loaded.save(again, "flow");
    EXPECT_TRUE(buf.str() == again.str()) << "a loaded checkpoint saves to the same bytes";
    loaded.run(6.0);
    straight.run(6.0);
    ASSERT_EQ(loaded.counters().physical(), straight.counters().physical());
    EXPECT_EQ(loaded.counters().rebuilds, straight.counters().rebuilds);
    for (std::uint32_t i = 0; i < loaded.size(); ++i) {
        ASSERT_EQ(bits(loaded.position(i).y), bits(straight.position(i).y)) << i;
        ASSERT_EQ(bits(loaded.velocity(i).x), bits(straight.velocity(i).x)) << i;
    }
    EXPECT_NO_THROW(loaded.check_invariants());
    // the fixed frame's checkpoints keep their format (and bytes): runs stored before the frame
    // existed resume as they were
    Engine fixed = start(s, false);
    fixed.run(1.0);
    std::stringstream f;
    fixed.save(f, "");
    EXPECT_EQ(format_of(f.str()), 3u);
}

}  // namespace
}  // namespace wetsweep
