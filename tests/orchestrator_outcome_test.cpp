// The arrest criterion (orchestrator/outcome.*): synthetic sample streams of known behaviour,
// undecided and early_stop=false cases, and real engine runs far above, far below and near
// the threshold.
//
// Where the numbers come from. The synthetic beds are built from what the engine does at
// L = 10, h = 4 (E_cb = 3/8, s_cb = 1/16), measured by the author of the criterion:
//   - the hot start (T0 = 40 E_cb) has cooled within ~4 time units (60 ruptures per particle);
//   - steady flow at F = 2: 2E_x/(N E_cb) = 2.3, 2E_z/(N E_cb) = 2.2, E_y/(N E_cb) = 4.4,
//     ruptures per collision 0.39, 15 collisions per particle per unit time, 1.27 bridges/N;
//   - near-threshold flow at F = 1.2: 2E_x/(N E_cb) = 0.87, ruptures per collision 0.14, 14.6
//     collisions per particle per unit time; seed 1 flowed so until t ~ 190 and declined to
//     arrest over ~80 time units; 2 of 4 seeds arrested between t = 250 and 500;
//   - arrested beds: 2E_x/(N E_cb) = 0.10-0.21, 20-24 collisions per particle per unit time,
//     ruptures per collision close to erfc(sqrt(1/theta)) (the thermal chance that a pair's
//     normal relative kinetic energy exceeds E_cb), 3.6 bridges/N, and E_y growing like t^2
//     (the whole network slides along y: E_y/(N E_cb) = 6.7 at t = 300 for F = 0.6);
//   - at L = 20, h = 5, F = 0.65 the bed creeps (ruptures per collision 0.045, 2E/(N E_cb) = 0.5)
//     and bursts every ~110 time units.
// The real runs use L = 8, h = 3 (N = 469), where the author found (seeds 1, 2, t_max = 300):
// F <= 1.4 arrested, F = 1.5 a weak steady flow (2E_x/(N E_cb) = 0.95), F >= 1.6 flowing; so
// F_ex ~ 1.45 (F_ex L ~ 12, as at L = 10, h = 3..5 and L = 20, h = 5).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "engine/init.hpp"
#include "engine/scene.hpp"
#include "orchestrator/outcome.hpp"

namespace wetsweep {
namespace {

// ------------------------------------------------------------------------------------------
// Synthetic beds. Each is a set of functions of time; the stream integrates the collision and
// rupture counters, books dissipated = E_cb x ruptures and closes the energy ledger exactly
// (work = dissipated + change of kinetic + potential energy), as the engine does.
struct Bed {
    std::function<double(double)> theta_x, theta_z;  // 2 E_a / (N E_cb)
    std::function<double(double)> ey;                // E_y / (N E_cb)
    std::function<double(double)> rho;               // ruptures per collision
    std::function<double(double)> coll_rate;         // collisions per particle per unit time
    std::function<double(double)> bridges;           // per particle
};

constexpr double kN = 978, kEcb = 0.375, kDt = 0.5;

// Small deterministic fluctuations (a few per cent), as a real bed shows from sample to sample.
struct Noise {
    std::uint64_t s = 0x9E3779B97F4A7C15ull;
    double operator()(double amp) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        const double u = static_cast<double>(s >> 11) / 9007199254740992.0;  // [0, 1)
        return 1.0 + amp * (2.0 * u - 1.0);
    }
};

std::vector<Sample> stream(const Bed& b, double t_max, double noise = 0.03) {
    Noise nz;
    std::vector<Sample> out;
    double coll = 0, rup = 0;
    const double pot = 2934.0;  // bed potential energy (L = 10, h = 4), constant here
    double e0 = 0;
    for (int i = 0;; ++i) {
        const double t = i * kDt;
        if (t > t_max + 1e-9) break;
        if (i > 0) {
            const double tm = t - 0.5 * kDt;
            const double dc = b.coll_rate(tm) * kN * kDt * nz(noise);
            coll += dc;
            rup += b.rho(tm) * dc * nz(noise);
        }
        Sample s{};
        s.t = t;
        s.E_x = 0.5 * b.theta_x(t) * kN * kEcb * nz(noise);
        s.E_z = 0.5 * b.theta_z(t) * kN * kEcb * nz(noise);
        s.E_y = b.ey(t) * kN * kEcb * nz(noise);
        s.kinetic = s.E_x + s.E_y + s.E_z;
        s.potential = pot;
        s.collisions = static_cast<std::uint64_t>(coll);
        s.ruptures = static_cast<std::uint64_t>(rup);
        s.dissipated = kEcb * static_cast<double>(s.ruptures);
        if (i == 0) e0 = s.kinetic + s.potential;
        s.work = s.dissipated + s.kinetic + s.potential - e0;
        s.bridges = static_cast<std::int64_t>(b.bridges(t) * kN);
        out.push_back(s);
    }
    return out;
}

Scene scene10() {
    Scene s;
    s.L = 10;
    s.h = 4;
    s.F = 1.0;
    s.t_max = 300;
    EXPECT_TRUE(complete_and_validate(s).empty());
    EXPECT_EQ(s.N, 978);
    return s;
}

// The hot start: T0 = 40 E_cb relaxing with a time of 1 onto the state that follows.
double hot(double t, double later, double start) { return later + (start - later) * std::exp(-t); }

struct Fed {
    Verdict v;
    double t_stop = -1;    // time of the sample at which observe() first returned true
    int stops = 0;         // how many times observe() returned true
    double t_end = 0;
};

// Feeds the stream; with stop_on_true the feeding ends at the first true, as Engine::run does.
Fed feed(const std::vector<Sample>& ss, const CriterionParams& p, bool stop_on_true = true) {
    ArrestCriterion c(scene10(), p);
    Fed f;
    for (const Sample& s : ss) {
        f.t_end = s.t;
        if (c.observe(s)) {
            ++f.stops;
            if (f.t_stop < 0) f.t_stop = s.t;
            if (stop_on_true) break;
        }
    }
    f.v = f.t_stop >= 0 && stop_on_true ? c.verdict() : c.finish(f.t_end);
    return f;
}

Bed flowing_bed() {  // F = 2 at L = 10, h = 4
    Bed b;
    b.theta_x = [](double t) { return hot(t, 2.3, 40); };
    b.theta_z = [](double t) { return hot(t, 2.2, 40); };
    b.ey = [](double t) { return hot(t, 4.4, 20); };
    b.rho = [](double t) { return hot(t, 0.39, 0.6); };
    b.coll_rate = [](double t) { return hot(t, 15, 25); };
    b.bridges = [](double t) { return 1.27 * (1 - std::exp(-t)); };
    return b;
}

double thermal_rho(double theta) { return std::erfc(std::sqrt(1.0 / theta)); }

Bed arresting_bed() {  // exponential decay to the arrested residual, with rigid sliding along y
    Bed b;
    auto th = [](double t) { return 0.16 + (1.0 - 0.16) * std::exp(-t / 8.0) + 39.0 * std::exp(-t); };
    b.theta_x = th;
    b.theta_z = th;
    b.ey = [th](double t) { return 0.5 * th(t) + 7.3e-5 * t * t; };
    b.rho = [th](double t) { return std::min(0.6, thermal_rho(th(t))); };
    b.coll_rate = [](double t) { return 20.0 + 5.0 * std::exp(-t); };
    b.bridges = [](double t) { return 3.6 * (1 - std::exp(-t / 3.0)); };
    return b;
}

// Near threshold: a weak flow (F = 1.2 level) that declines from t = 190 and has arrested by
// t = 270 (seed 1 at L = 10, h = 4, F = 1.2).
Bed near_threshold_bed() {
    Bed b;
    auto mix = [](double t) {  // 0 while flowing, 1 once arrested, log-linear in between
        if (t <= 190) return 0.0;
        if (t >= 270) return 1.0;
        return (t - 190) / 80.0;
    };
    auto lerp_log = [mix](double t, double a, double z) { return a * std::pow(z / a, mix(t)); };
    b.theta_x = [=](double t) { return hot(t, lerp_log(t, 0.87, 0.19), 40); };
    b.theta_z = [=](double t) { return hot(t, lerp_log(t, 0.82, 0.19), 40); };
    b.ey = [=](double t) { return hot(t, lerp_log(t, 1.7, 0.3), 20); };
    b.rho = [=](double t) { return hot(t, lerp_log(t, 0.14, 0.002), 0.6); };
    b.coll_rate = [=](double t) { return hot(t, lerp_log(t, 14.6, 22), 25); };
    b.bridges = [=](double t) { return lerp_log(t + 1, 2.2, 3.5); };
    return b;
}

// ------------------------------------------------------------------------------------------
TEST(OutcomeStrings, RoundTrip) {
    for (Outcome o : {Outcome::Flowing, Outcome::Arrested, Outcome::Undecided}) {
        Outcome back = Outcome::Undecided;
        ASSERT_TRUE(outcome_from_string(to_string(o), back));
        EXPECT_EQ(back, o);
    }
    EXPECT_STREQ(to_string(Outcome::Flowing), "flowing");
    EXPECT_STREQ(to_string(Outcome::Arrested), "arrested");
    EXPECT_STREQ(to_string(Outcome::Undecided), "undecided");
    Outcome o = Outcome::Flowing;
    EXPECT_FALSE(outcome_from_string("jammed", o));
    EXPECT_FALSE(outcome_from_string("", o));
    EXPECT_EQ(o, Outcome::Flowing);
}

TEST(OutcomeSynthetic, FlowingPlateauIsCalledEarlyAndStops) {
    const Fed f = feed(stream(flowing_bed(), 300), {});
    EXPECT_EQ(f.v.outcome, Outcome::Flowing) << f.v.reason;
    ASSERT_GE(f.t_stop, 0) << "never asked to stop";
    EXPECT_EQ(f.v.t_decided, f.t_stop);
    // Not on the hot start alone: the steady state has to be watched for a few of its own
    // time scales (blocks of ~100 collisions per particle, ~7 time units at 15 per unit time).
    EXPECT_GE(f.v.t_decided, 15.0);
    // The engine run at F = 2 was called at t = 31.5; plainly before t_max.
    EXPECT_LE(f.v.t_decided, 60.0);
    EXPECT_NE(f.v.reason.find("flowing"), std::string::npos);
}

TEST(OutcomeSynthetic, DecayToResidualIsArrestedDespiteGrowingEy) {
    const std::vector<Sample> ss = stream(arresting_bed(), 300);
    // E_y alone would mislead: the sliding network ends with more E_y than the flowing bed.
    EXPECT_GT(ss.back().E_y / (kN * kEcb), 4.4);
    const Fed f = feed(ss, {});
    EXPECT_EQ(f.v.outcome, Outcome::Arrested) << f.v.reason;
    ASSERT_GE(f.t_stop, 0);
    EXPECT_EQ(f.v.t_decided, f.t_stop);
    // Not before the bed is colder than the coldest steady flow measured (ruptures per
    // collision 0.06, theta = 0.6): theta(t) = 0.16 + 0.84 exp(-t/8) reaches 0.6 at t = 5.1.
    EXPECT_GE(f.v.t_decided, 5.1 + 10.0);
    EXPECT_LE(f.v.t_decided, 60.0);
}

TEST(OutcomeSynthetic, NearThresholdDecayIsNotCalledEarly) {
    const Fed f = feed(stream(near_threshold_bed(), 400), {});
    // The weak flow is never called flowing; the run is called arrested only once the
    // decline (t = 190..270) has brought it to the arrested level.
    EXPECT_EQ(f.v.outcome, Outcome::Arrested) << f.v.reason;
    EXPECT_GE(f.v.t_decided, 230.0);
    EXPECT_LE(f.v.t_decided, 330.0);
}

TEST(OutcomeSynthetic, WeakSteadyFlowIsFlowingOnlyAtTmax) {
    Bed b = near_threshold_bed();
    auto flat = [](double v, double start) { return [=](double t) { return hot(t, v, start); }; };
    b.theta_x = flat(0.87, 40);
    b.theta_z = flat(0.82, 40);
    b.ey = flat(1.7, 20);
    b.rho = flat(0.14, 0.6);
    b.coll_rate = flat(14.6, 25);
    const std::vector<Sample> ss = stream(b, 300);
    const Fed f = feed(ss, {});
    EXPECT_LT(f.t_stop, 0) << "a flow near its fold must not stop the run";
    EXPECT_EQ(f.v.outcome, Outcome::Flowing) << f.v.reason;
    EXPECT_EQ(f.v.t_decided, 300.0);
    EXPECT_NE(f.v.reason.find("weak"), std::string::npos) << f.v.reason;

    CriterionParams strict;
    strict.weak_flow_is_flowing = false;
    const Fed g = feed(ss, strict);
    EXPECT_EQ(g.v.outcome, Outcome::Undecided) << g.v.reason;
    EXPECT_EQ(g.v.t_decided, 300.0);
}

TEST(OutcomeSynthetic, CreepingBedIsUndecidedAtTmax) {
    Bed b;  // neither flowing nor arrested: the creep phase of L = 20, h = 5, F = 0.65
    b.theta_x = [](double t) { return hot(t, 0.52, 40); };
    b.theta_z = [](double t) { return hot(t, 0.48, 40); };
    b.ey = [](double t) { return hot(t, 1.5, 20); };
    b.rho = [](double t) { return hot(t, 0.045, 0.6); };
    b.coll_rate = [](double t) { return hot(t, 19, 25); };
    b.bridges = [](double) { return 2.9; };
    const Fed f = feed(stream(b, 300), {});
    EXPECT_LT(f.t_stop, 0);
    EXPECT_EQ(f.v.outcome, Outcome::Undecided) << f.v.reason;
    EXPECT_EQ(f.v.t_decided, 300.0);
    EXPECT_NE(f.v.reason.find("undecided"), std::string::npos);
}

TEST(OutcomeSynthetic, StickSlipBedIsUndecidedAtTmax) {
    // Creep (rupture fraction 0.045) for 50 time units, then a burst that ramps the bed up to
    // 0.25 and drops back within 60: the relaxation oscillation seen at L = 20, F = 0.65.
    auto phase = [](double t) {
        const double u = std::fmod(t, 110.0);
        return u < 50 ? 0.0 : std::sin(3.14159265358979 * (u - 50) / 60.0);
    };
    Bed b;
    b.theta_x = [=](double t) { return hot(t, 0.5 + 3.5 * phase(t), 40); };
    b.theta_z = [=](double t) { return hot(t, 0.48 + 1.0 * phase(t), 40); };
    b.ey = [=](double t) { return hot(t, 1.5 + 5.0 * phase(t), 20); };
    b.rho = [=](double t) { return hot(t, 0.045 + 0.2 * phase(t), 0.6); };
    b.coll_rate = [](double t) { return hot(t, 17, 25); };
    b.bridges = [=](double) { return 2.5; };
    const Fed f = feed(stream(b, 300), {});
    EXPECT_LT(f.t_stop, 0) << f.v.reason;
    EXPECT_EQ(f.v.outcome, Outcome::Undecided) << f.v.reason;
}

TEST(OutcomeSynthetic, TooShortRunIsUndecided) {
    // A flowing bed stopped at t = 10 has shown too little steady flow to be called.
    const Fed f = feed(stream(flowing_bed(), 10), {});
    EXPECT_LT(f.t_stop, 0);
    EXPECT_EQ(f.v.outcome, Outcome::Undecided) << f.v.reason;
    EXPECT_EQ(f.v.t_decided, 10.0);
}

TEST(OutcomeSynthetic, EarlyStopOffGivesTheSameVerdict) {
    CriterionParams off;
    off.early_stop = false;
    for (const auto& bed : {flowing_bed(), arresting_bed(), near_threshold_bed()}) {
        const std::vector<Sample> ss = stream(bed, 400);
        const Fed on = feed(ss, {});
        const Fed all = feed(ss, off, /*stop_on_true=*/false);
        EXPECT_EQ(all.stops, 0) << "early_stop = false must never ask to stop";
        EXPECT_EQ(all.t_end, 400.0);
        EXPECT_EQ(all.v.outcome, on.v.outcome) << on.v.reason << " | " << all.v.reason;
        EXPECT_EQ(all.v.t_decided, on.v.t_decided);
        EXPECT_EQ(all.v.reason, on.v.reason);
    }
}

TEST(OutcomeSynthetic, FinishIsIdempotentAndObserveAfterADecisionKeepsTheVerdict) {
    ArrestCriterion c(scene10());
    const std::vector<Sample> ss = stream(arresting_bed(), 300);
    std::size_t i = 0;
    while (i < ss.size() && !c.observe(ss[i])) ++i;
    ASSERT_LT(i, ss.size());
    const Verdict v = c.verdict();
    for (std::size_t j = i + 1; j < ss.size(); ++j) EXPECT_TRUE(c.observe(ss[j]));
    EXPECT_EQ(c.verdict().t_decided, v.t_decided);
    const Verdict a = c.finish(300), b = c.finish(300);
    EXPECT_EQ(a.outcome, Outcome::Arrested);
    EXPECT_EQ(a.t_decided, v.t_decided);
    EXPECT_EQ(b.reason, a.reason);
}

// ------------------------------------------------------------------------------------------
// Real engine runs at L = 8, h = 3.
struct EngineRun {
    Verdict v;
    bool stopped = false;
    double t_end = 0;
    double theta_end = 0;  // 2 E_x / (N E_cb) at the last sample, straight from the engine
};

EngineRun run_engine(double F, double t_max, std::uint64_t seed, bool early_stop = true) {
    Scene s;
    s.L = 8;
    s.h = 3;
    s.F = F;
    s.seed = seed;
    s.t_max = t_max;
    EXPECT_TRUE(complete_and_validate(s).empty());
    const InitialState st = initial_state(s);
    Engine e(config_for(s), st.pos, st.vel);
    CriterionParams p;
    p.early_stop = early_stop;
    ArrestCriterion c(s, p);
    EngineRun r;
    r.stopped = e.run(s.t_max, [&](const Engine& en) { return c.observe(en.series().back()); }) ==
                Engine::Stop::Requested;
    r.t_end = e.series().back().t;
    r.v = r.stopped ? c.verdict() : c.finish(r.t_end);
    r.theta_end = 2.0 * e.series().back().E_x / (static_cast<double>(s.N) * s.E_cb);
    return r;
}

TEST(OutcomeEngine, FarBelowThresholdArrestsAndStopsEarly) {
    const EngineRun r = run_engine(0.8, 300, 1);  // F / F_ex ~ 0.55
    EXPECT_EQ(r.v.outcome, Outcome::Arrested) << r.v.reason;
    EXPECT_TRUE(r.stopped);
    EXPECT_EQ(r.v.t_decided, r.t_end);
    EXPECT_LT(r.t_end, 100.0) << "seen at t = 37 in the experiments";
    EXPECT_LT(r.theta_end, 0.3) << "the arrested residual measured is 2E_x/(N E_cb) <= 0.21";
}

TEST(OutcomeEngine, FarAboveThresholdFlowsAndStopsEarly) {
    const EngineRun r = run_engine(3.0, 300, 1);  // F / F_ex ~ 2
    EXPECT_EQ(r.v.outcome, Outcome::Flowing) << r.v.reason;
    EXPECT_TRUE(r.stopped);
    EXPECT_EQ(r.v.t_decided, r.t_end);
    EXPECT_LT(r.t_end, 100.0) << "seen at t = 29 in the experiments";
    EXPECT_GT(r.theta_end, 1.0);
}

TEST(OutcomeEngine, EarlyStopOffRunsToTmaxWithTheSameVerdict) {
    const EngineRun on = run_engine(0.8, 100, 2);
    const EngineRun off = run_engine(0.8, 100, 2, /*early_stop=*/false);
    EXPECT_TRUE(on.stopped);
    EXPECT_FALSE(off.stopped);
    EXPECT_EQ(off.t_end, 100.0);
    EXPECT_EQ(off.v.outcome, Outcome::Arrested);
    EXPECT_EQ(off.v.outcome, on.v.outcome);
    EXPECT_EQ(off.v.t_decided, on.v.t_decided);
}

TEST(OutcomeEngine, NearThresholdIsNotCalledBefore150) {
    // F = 1.5 ~ 1.03 F_ex: both seeds tried flowed weakly (2E_x/(N E_cb) = 0.95) for 300 time
    // units. Near-threshold flows of this strength at L = 10, h = 4 arrested after 250 and 500
    // time units in 2 of 4 seeds, after looking steady for more than 200: before t = 150 any
    // flowing call would be a guess. The run must not stop before t_max; at t_max it is a
    // weak flow (or, if it has arrested by then, cold).
    const EngineRun r = run_engine(1.5, 150, 1);
    EXPECT_FALSE(r.stopped) << r.v.reason;
    EXPECT_EQ(r.t_end, 150.0);
    EXPECT_EQ(r.v.t_decided, 150.0);
    if (r.v.outcome == Outcome::Flowing) {
        EXPECT_NE(r.v.reason.find("weak"), std::string::npos) << r.v.reason;
    }
    if (r.v.outcome == Outcome::Arrested) {
        EXPECT_LT(r.theta_end, 0.3) << r.v.reason;
    }
}

}  // namespace
}  // namespace wetsweep
