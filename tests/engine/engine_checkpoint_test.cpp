// Determinism and checkpoints: the same scene and seed give bit-identical runs; a checkpoint
// taken mid-run and loaded continues bit-identically with the uninterrupted run; a damaged
// checkpoint is refused with an exception.
#include <gtest/gtest.h>

#include <sstream>
#include <stdexcept>
#include <string>

#include "engine/engine.hpp"
#include "engine/init.hpp"
#include "engine/scene.hpp"
#include "test_support.hpp"

namespace wetsweep {
namespace {

using testing::bits;

Scene scene(std::uint64_t seed) {
    Scene s;
    s.L = 8;
    s.h = 3;
    s.F = 1.5;
    s.seed = seed;
    s.sample_dt = 0.25;
    EXPECT_TRUE(complete_and_validate(s).empty());
    return s;
}

Engine start(const Scene& s) {
    const InitialState st = initial_state(s);
    return Engine(config_for(s), st.pos, st.vel);
}

// Bitwise equality of every observable state; returns how many things differ.
int differences(const Engine& a, const Engine& b) {
    int d = 0;
    auto same = [&](double x, double y, const char* what, std::size_t i) {
        if (bits(x) != bits(y)) {
            if (d < 10) ADD_FAILURE() << what << " differs at " << i << ": " << x << " vs " << y;
            ++d;
        }
    };
    if (a.size() != b.size() || bits(a.time()) != bits(b.time())) {
        ADD_FAILURE() << "size or time differ";
        return 1;
    }
    for (std::uint32_t i = 0; i < a.size(); ++i) {
        const Vec3 p = a.position(i), q = b.position(i), u = a.velocity(i), v = b.velocity(i);
        same(p.x, q.x, "x", i);
        same(p.y, q.y, "y", i);
        same(p.z, q.z, "z", i);
        same(u.x, v.x, "vx", i);
        same(u.y, v.y, "vy", i);
        same(u.z, v.z, "vz", i);
    }
    const Counters &c = a.counters(), &k = b.counters();
    const std::uint64_t ca[] = {c.collisions, c.edge_reflections, c.ruptures, c.bridges_formed, c.floor_hits,
                                c.ceiling_hits, c.kicks, c.rebuilds, c.stale};
    const std::uint64_t cb[] = {k.collisions, k.edge_reflections, k.ruptures, k.bridges_formed, k.floor_hits,
                                k.ceiling_hits, k.kicks, k.rebuilds, k.stale};
    for (int i = 0; i < 9; ++i)
        if (ca[i] != cb[i]) {
            ADD_FAILURE() << "counter " << i << " differs: " << ca[i] << " vs " << cb[i];
            ++d;
        }
    if (a.bridges() != b.bridges()) ++d;
    if (a.series().size() != b.series().size()) {
        ADD_FAILURE() << "series lengths differ";
        return d + 1;
    }
    for (std::size_t s = 0; s < a.series().size(); ++s) {
        const Sample &x = a.series()[s], &y = b.series()[s];
        for (auto [u, v] : {std::pair{x.t, y.t}, {x.E_x, y.E_x}, {x.E_y, y.E_y}, {x.E_z, y.E_z},
                            {x.kinetic, y.kinetic}, {x.potential, y.potential}, {x.work, y.work},
                            {x.dissipated, y.dissipated}, {x.floor_force, y.floor_force},
                            {x.ceiling_force, y.ceiling_force}, {x.P_y, y.P_y}, {x.E_y_star, y.E_y_star},
                            {x.c1, y.c1}})
            same(u, v, "sample", s);
        if (x.bridges != y.bridges || x.ruptures != y.ruptures || x.collisions != y.collisions ||
            x.ceiling_hits != y.ceiling_hits)
            ++d;
    }
    const Engine::Profiles pa = a.profiles(0.0), pb = b.profiles(0.0);
    for (std::size_t i = 0; i < pa.vy.size() && i < pb.vy.size(); ++i) same(pa.vy[i], pb.vy[i], "profile vy", i);
    for (std::size_t i = 0; i < pa.phi.size() && i < pb.phi.size(); ++i) same(pa.phi[i], pb.phi[i], "profile phi", i);
    same(a.ledger().drift, b.ledger().drift, "drift", 0);
    same(a.ledger().work, b.ledger().work, "work", 0);
    return d;
}

TEST(Determinism, SameSceneAndSeedBitIdentical) {
    const Scene s = scene(7);
    Engine a = start(s), b = start(s);
    a.run(12.0);
    b.run(12.0);
    EXPECT_GT(a.counters().physical(), 50000u);
    EXPECT_GT(a.series().size(), 40u);
    EXPECT_EQ(differences(a, b), 0);
    // and the comparison is not vacuous: another seed gives another run
    Engine c = start(scene(8));
    c.run(12.0);
    bool any = false;
    for (std::uint32_t i = 0; i < a.size() && !any; ++i) any = bits(a.position(i).x) != bits(c.position(i).x);
    EXPECT_TRUE(any);
}

TEST(Determinism, InitialStateIsAFunctionOfTheSeed) {
    const Scene s = scene(21);
    const InitialState x = initial_state(s), y = initial_state(s);
    ASSERT_EQ(x.pos.size(), static_cast<std::size_t>(s.N));
    for (std::size_t i = 0; i < x.pos.size(); ++i) {
        ASSERT_EQ(bits(x.pos[i].x), bits(y.pos[i].x));
        ASSERT_EQ(bits(x.pos[i].z), bits(y.pos[i].z));
        ASSERT_EQ(bits(x.vel[i].y), bits(y.vel[i].y));
    }
    // zero total momentum and the requested temperature, as the model's protocol says
    double px = 0, py = 0, pz = 0, v2 = 0;
    for (const auto& v : x.vel) {
        px += v.x;
        py += v.y;
        pz += v.z;
        v2 += v.x * v.x + v.y * v.y + v.z * v.z;
    }
    EXPECT_NEAR(px, 0.0, 1e-10);
    EXPECT_NEAR(py, 0.0, 1e-10);
    EXPECT_NEAR(pz, 0.0, 1e-10);
    EXPECT_NEAR(v2 / (3.0 * x.vel.size()), 40.0 * s.E_cb, 1e-10);
    // positions inside the box, no overlaps (placement by the melted lattice)
    Engine e(config_for(s), x.pos, x.vel);
    testing::expect_sound_state(e, "initial state");
}

TEST(Checkpoint, RoundTripAtAKickInstantAndASample) {
    // t = 4.5 is both a sample time and a kick instant (45 kick_dt of 0.1): the checkpoint is taken
    // with the sample and the kick of that instant done, and the run resumes bit for bit, also
    // against a run that never stopped there.
    const Scene s = scene(10);
    Engine orig = start(s), straight = start(s);
    orig.run(4.5);
    ASSERT_EQ(s.kick_dt, 0.1);
    ASSERT_EQ(orig.counters().kick_instants, 46u);  // t = 0, 0.1, ..., 4.5
    std::stringstream buf;
    orig.save(buf, "m");
    Engine loaded = Engine::load(buf, nullptr);
    EXPECT_EQ(differences(orig, loaded), 0) << "state right after the load";
    loaded.run(9.0);
    straight.run(9.0);
    EXPECT_EQ(differences(straight, loaded), 0) << "state at t = 9";
}

TEST(Checkpoint, RoundTripContinuesBitIdentically) {
    const Scene s = scene(9);
    Engine orig = start(s);
    orig.run(4.37);  // not a sample time, in the middle of the flight of most particles
    std::stringstream buf;
    orig.save(buf, "meta: scene 9");
    std::string meta;
    Engine loaded = Engine::load(buf, &meta);
    EXPECT_EQ(meta, "meta: scene 9");
    EXPECT_EQ(differences(orig, loaded), 0) << "state right after the load";
    // saving the loaded engine again reproduces the checkpoint byte for byte
    std::stringstream again;
    loaded.save(again, "meta: scene 9");
    EXPECT_TRUE(buf.str() == again.str());
    orig.run(10.0);
    loaded.run(10.0);
    EXPECT_GT(orig.counters().physical(), 50000u);
    EXPECT_EQ(differences(orig, loaded), 0) << "state at t2";
    EXPECT_NO_THROW(loaded.check_invariants());
}

TEST(Checkpoint, RoundTripOfStepDrivenRunWithChecks) {
    Scene s = scene(10);
    InitialState st = initial_state(s);
    EngineConfig c = config_for(s);
    c.check_every = 5000;
    Engine orig(c, st.pos, st.vel);
    orig.step(123457);  // stop between two events, at no special time
    std::stringstream buf;
    orig.save(buf, "");
    Engine loaded = Engine::load(buf, nullptr);
    orig.step(100000);
    loaded.step(100000);
    EXPECT_EQ(loaded.config().check_every, 5000u);
    EXPECT_EQ(differences(orig, loaded), 0);
}

class CorruptCheckpoint : public ::testing::Test {
protected:
    void SetUp() override {
        Engine e = start(scene(11));
        e.run(2.0);
        std::stringstream buf;
        e.save(buf, "corruption test");
        good_ = buf.str();
    }
    static void expect_refused(const std::string& bytes, const std::string& what) {
        std::stringstream in(bytes);
        EXPECT_ANY_THROW(Engine::load(in, nullptr)) << what;
    }
    std::string good_;
};

TEST_F(CorruptCheckpoint, IntactLoads) {
    std::stringstream in(good_);
    EXPECT_NO_THROW(Engine::load(in, nullptr));
}

TEST_F(CorruptCheckpoint, FlippedByteIsRefused) {
    ASSERT_GT(good_.size(), 1000u);
    // header (magic 0-7, version 8-11, payload size 12-19), payload at many places, and the
    // checksum. Bytes 15 and 16 of the size are left out: flipped, they announce a payload of
    // 2-4 GiB, which load() allocates and zero-fills before it finds the stream too short
    // (refused all the same, but at the cost of gigabytes; see the report).
    std::vector<std::size_t> at{0, 3, 7, 8, 11, 12, 13, 14, 17, 18, 19, 20, 40, good_.size() / 3, good_.size() / 2,
                                good_.size() - 9, good_.size() - 1};
    for (std::size_t k = 1; k < 64; ++k) at.push_back(k * (good_.size() / 64) + 5);
    for (std::size_t i : at) {
        for (unsigned char mask : {0x01, 0x80}) {
            std::string bad = good_;
            bad[i] = static_cast<char>(static_cast<unsigned char>(bad[i]) ^ mask);
            expect_refused(bad, "byte " + std::to_string(i) + " flipped with mask " + std::to_string(mask));
        }
    }
}

TEST_F(CorruptCheckpoint, TruncatedIsRefused) {
    for (std::size_t keep : {std::size_t{0}, std::size_t{5}, std::size_t{8}, std::size_t{12}, std::size_t{20},
                             good_.size() / 2, good_.size() - 9, good_.size() - 8, good_.size() - 1})
        expect_refused(good_.substr(0, keep), "kept " + std::to_string(keep) + " bytes of " + std::to_string(good_.size()));
}

TEST_F(CorruptCheckpoint, ForeignDataIsRefused) {
    expect_refused(std::string(good_.size(), '\0'), "zeros");
    expect_refused("{\"L\": 10, \"F\": 1}", "a scene file");
    std::string swapped = good_;
    std::swap(swapped[100], swapped[200]);
    if (swapped != good_) expect_refused(swapped, "two payload bytes swapped");
}

}  // namespace
}  // namespace wetsweep
