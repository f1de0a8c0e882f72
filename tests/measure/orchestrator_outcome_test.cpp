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
#include "orchestrator/measure/ceiling_watch.hpp"
#include "orchestrator/measure/ey_star_criterion.hpp"
#include "orchestrator/measure/outcome.hpp"

namespace wetsweep {
namespace {

// ------------------------------------------------------------------------------------------
// Synthetic beds. Each is a set of functions of time; the stream integrates the collision and
// rupture counters, books dissipated = E_cb x ruptures and closes the energy ledger exactly
// (work = dissipated + change of kinetic + potential energy), as the engine does.
struct Bed {
    std::function<double(double)> theta_x, theta_z;  // 2 E_a / (N E_cb)
    std::function<double(double)> ey;                // E_y* / (N E_cb): along y, centre-of-mass frame
    std::function<double(double)> vcm;               // centre-of-mass velocity along y (empty: 0)
    std::function<double(double)> c1;                // cosine amplitude of v_y(x) (empty: 0)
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
        const double v = b.vcm ? b.vcm(t) : 0.0;
        s.E_y_star = b.ey(t) * kN * kEcb * nz(noise);
        s.P_y = kN * v;
        s.E_y = s.E_y_star + 0.5 * kN * v * v;  // the slide's energy on top
        s.c1 = b.c1 ? b.c1(t) * nz(noise) : 0.0;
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
    RhoCriterion c(scene10(), p);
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
    b.ey = [th](double t) { return 0.5 * th(t); };
    b.vcm = [](double t) { return std::sqrt(2 * 7.3e-5 * kEcb) * t; };  // N v^2/2 = 7.3e-5 t^2 N E_cb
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
    // Arrested: 3e-4 ruptures per collision, 0.0066 per particle per unit time at 22 collisions
    // (L = 10, F = 0.9 beds: 0.0072-0.0079 per unit time); the forcing then pays for no more.
    b.rho = [=](double t) { return hot(t, lerp_log(t, 0.14, 3e-4), 0.6); };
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
    RhoCriterion c(scene10());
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
// The primary rule (E_y*, orchestrator/ey_star_criterion.*) on synthetic beds. Its scales:
// e_perp = (E_x + E_z) / (2 N E_cb) (= theta / 2 here), rattling when e_y* <= 2 e_perp and
// 2 e_perp <= 0.4; a flowing block has c1 at least 5 thermal deviations of its block mean
// (2 sqrt(E_y*) / N / sqrt(samples), ~0.08 / sqrt(10) for the F = 2 flow, 0.02 / sqrt(10) for
// theta = 0.5); a window is frozen when its ruptures
// per particle are at most the rattling energy 2 e_perp + e_y* (in E_cb). Rupture rates from
// the measurements quoted in the brief of this rule: 3e-4 per particle per unit time in a bed
// arrested at F = 0 (L = 10), 7e-3 at F = 0.9 with today's forcing.

struct FedPrimary {
    Verdict v;
    double t_stop = -1;
    double t_end = 0;
};

FedPrimary feed_primary(const std::vector<Sample>& ss, bool early_stop = true) {
    EyStarCriterion c(scene10(), {}, early_stop);
    FedPrimary f;
    for (const Sample& s : ss) {
        f.t_end = s.t;
        if (c.observe(s)) {
            f.t_stop = s.t;
            break;
        }
    }
    f.v = f.t_stop >= 0 ? c.verdict() : c.finish(f.t_end);
    return f;
}

// A flow's cosine amplitude: 80% of its profile energy e_y* - e_perp (the thermal part of
// E_y*) in the cosine mode, c1^2 / 4 = 0.8 (e_y* - e_perp) E_cb.
double flow_c1(double ey, double e_perp) { return std::sqrt(4.0 * kEcb * 0.8 * std::max(0.0, ey - e_perp)); }

// A network frozen at rattling temperature theta_f (every direction alike) after the hot start,
// rupturing at nu per particle per unit time, sliding rigidly with v_cm = a t.
Bed frozen_bed(double theta_f, double nu, double a) {
    Bed b;
    auto th = [=](double t) { return theta_f + (1.0 - theta_f) * std::exp(-t / 8.0) + 39.0 * std::exp(-t); };
    const double coll = 20;
    b.theta_x = th;
    b.theta_z = th;
    b.ey = [th](double t) { return 0.5 * th(t); };
    b.vcm = [=](double t) { return a * t; };
    b.c1 = [](double) { return 0.0; };
    // the hot start's ruptures (thermal at theta), then nu
    b.rho = [=](double t) { return std::max(nu / coll, std::min(0.6, thermal_rho(th(t)) * std::exp(-t / 8.0))); };
    b.coll_rate = [=](double) { return coll; };
    b.bridges = [](double t) { return 3.6 * (1 - std::exp(-t / 3.0)); };
    return b;
}

Bed flowing_bed_c1() {
    Bed b = flowing_bed();
    b.c1 = [](double t) { return hot(t, flow_c1(4.4, 2.25 / 2), 0.0); };
    return b;
}

TEST(OutcomeSynthetic, ColdBedTheForcingKeepsWorkingOnIsNeverArrested) {
    // Cold by every local measure (theta 0.16, 0.03 ruptures per particle per unit time: 1.5e-3
    // per collision, rho and theta far below their thresholds), but the ruptures are paid by the
    // forcing: its work over a 400-collision window (20 time units) is 0.6 E_cb per particle,
    // 2.5 times the rattling energy 3 x 0.16 / 2 = 0.24 that could pay for them. That is the
    // plug-like flow of the large beds (L = 50: 10 to 25 times), which the rho rule without the
    // unfed test called arrested at t = 29.5. Now never arrested; without a hot stretch it is no
    // flow either: undecided at t_max.
    const Fed f = feed(stream(frozen_bed(0.16, 0.03, 0), 300), {});
    EXPECT_LT(f.t_stop, 0) << f.v.reason;
    EXPECT_EQ(f.v.outcome, Outcome::Undecided) << f.v.reason;
    // A third of the rattling energy's worth of work (0.004 per unit time) is arrested.
    const Fed g = feed(stream(frozen_bed(0.16, 0.004, 0), 300), {});
    EXPECT_EQ(g.v.outcome, Outcome::Arrested) << g.v.reason;
    EXPECT_NE(g.v.reason.find("unfed"), std::string::npos) << g.v.reason;
    // The threshold is the rattling energy: with unfed_budget 3 the 0.6 is allowed again.
    CriterionParams lax;
    lax.unfed_budget = 3;
    EXPECT_EQ(feed(stream(frozen_bed(0.16, 0.03, 0), 300), lax).v.outcome, Outcome::Arrested);
}

TEST(EyStarSynthetic, RigidSlideOfAFrozenNetworkIsArrested) {
    // Lab-frame E_y grows like t^2 (to 20 N E_cb at t = 300, five times the F = 2 flow's 4.4)
    // while the network rattles at theta = 0.16 and ruptures at the F = 0 rate.
    const double a = std::sqrt(2 * 20.0 * kEcb) / 300;
    const std::vector<Sample> ss = stream(frozen_bed(0.16, 3e-4, a), 300);
    EXPECT_GT(ss.back().E_y / (kN * kEcb), 15.0);
    EXPECT_LT(ss.back().E_y_star / (kN * kEcb), 0.1);
    const FedPrimary f = feed_primary(ss);
    EXPECT_EQ(f.v.outcome, Outcome::Arrested) << f.v.reason;
    ASSERT_GE(f.t_stop, 0);
    // Not before the bed rattles (e_y* <= 2 e_perp needs the hot start gone and theta(t) near
    // its floor: with e_y* = e_perp from the start, the window's ruptures decide: the hot start's
    // ~60 per particle must have left the 400-collision (20 time unit) window: t >= ~25).
    EXPECT_GE(f.v.t_decided, 20.0);
    EXPECT_LE(f.v.t_decided, 60.0);
    EXPECT_NE(f.v.reason.find("frozen"), std::string::npos) << f.v.reason;
}

TEST(EyStarSynthetic, FrozenBoundFollowsTheRattlingEnergy) {
    // theta = 0.16: rattling energy 2 e_perp + e_y* = 1.5 x 0.16 = 0.24 E_cb per particle; the
    // window is 400 collisions = 20 time units, so the bound is nu <= 0.24 / 20 = 0.012. A third
    // of it is arrested; 2.5 times it (a network still rearranging, however cold) is never.
    const FedPrimary below = feed_primary(stream(frozen_bed(0.16, 0.004, 0), 300));
    EXPECT_EQ(below.v.outcome, Outcome::Arrested) << below.v.reason;
    const FedPrimary above = feed_primary(stream(frozen_bed(0.16, 0.03, 0), 300), /*early_stop=*/false);
    EXPECT_NE(above.v.outcome, Outcome::Arrested) << above.v.reason;
    EXPECT_EQ(above.v.outcome, Outcome::Undecided) << above.v.reason;
    EXPECT_EQ(above.v.t_decided, 300.0);
}

TEST(EyStarSynthetic, CreepingBedIsNeverArrested) {
    // Cold (theta 0.3 < 0.4, e_y* at equipartition) but creeping: 0.045 ruptures per collision
    // at 19 collisions per unit time, nu = 0.86 per particle per unit time, 100 times the frozen
    // bound (0.45 / 21 = 0.021). Without a profile (c1 = 0) it is no flow either: undecided.
    Bed b;
    b.theta_x = [](double t) { return hot(t, 0.3, 40); };
    b.theta_z = [](double t) { return hot(t, 0.3, 40); };
    b.ey = [](double t) { return hot(t, 0.15, 20); };
    b.c1 = [](double) { return 0.0; };
    b.rho = [](double t) { return hot(t, 0.045, 0.6); };
    b.coll_rate = [](double t) { return hot(t, 19, 25); };
    b.bridges = [](double) { return 2.9; };
    const std::vector<Sample> ss = stream(b, 300);
    const FedPrimary f = feed_primary(ss, /*early_stop=*/false);
    EXPECT_EQ(f.v.outcome, Outcome::Undecided) << f.v.reason;
    // With a steady profile along the force (c1 = 0.3, 70 deviations) and the budget balanced it
    // is a slow steady flow: never arrested, flowing (weak: theta 0.3 < 1.1) only at t_max, and
    // only once its flowing stretch holds 300 ruptures per particle: at 0.86 per unit time that
    // needs t_max = 400 (300 is too short: undecided).
    b.c1 = [](double) { return 0.3; };
    EXPECT_EQ(feed_primary(stream(b, 300)).v.outcome, Outcome::Undecided);
    const FedPrimary g = feed_primary(stream(b, 400));
    EXPECT_LT(g.t_stop, 0) << g.v.reason;
    EXPECT_EQ(g.v.outcome, Outcome::Flowing) << g.v.reason;
    EXPECT_NE(g.v.reason.find("weak"), std::string::npos) << g.v.reason;
}

TEST(EyStarSynthetic, HotGasIsNeverArrested) {
    // A violently driven bed: every direction at 2E/(N E_cb) = 30 (a gas, e_y* at equipartition),
    // rupturing thermally at 0.8 per collision. Its rattling would pay for its ruptures, but it
    // is far hotter than the bonds (theta_bond 0.4): no network, never arrested.
    Bed b;
    b.theta_x = [](double t) { return hot(t, 30, 40); };
    b.theta_z = [](double t) { return hot(t, 30, 40); };
    b.ey = [](double t) { return hot(t, 15, 20); };
    b.rho = [](double) { return 0.8; };
    b.coll_rate = [](double) { return 30.0; };
    b.bridges = [](double) { return 0.2; };
    EXPECT_NE(feed_primary(stream(b, 200), false).v.outcome, Outcome::Arrested);
}

TEST(EyStarSynthetic, FlowingPlateauIsCalledEarly) {
    const FedPrimary f = feed_primary(stream(flowing_bed_c1(), 300));
    EXPECT_EQ(f.v.outcome, Outcome::Flowing) << f.v.reason;
    ASSERT_GE(f.t_stop, 0);
    // 150 ruptures per particle at 0.39 x 15 = 5.9 per unit time: a window of >= 26 time units
    // after the hot start (~4).
    EXPECT_GE(f.v.t_decided, 26.0);
    EXPECT_LE(f.v.t_decided, 60.0);
}

TEST(EyStarSynthetic, FlowWithoutBalancedBudgetOrWithDecliningProfileIsNotFlowing) {
    // The same flow with its profile energy (in E_y* and c1 alike) decaying with a time of 30:
    // over the first 150-rupture window (~28 time units from t = 6) E_y* = 1.125 + 3.275
    // exp(-t/30) falls to 0.76 of itself between the halves, beyond the 15% allowed, and by
    // t ~ 60 the profile holds less than e_perp: never called, neither early nor at t_max.
    Bed b = flowing_bed_c1();
    auto ey = [](double t) { return hot(t, 1.125 + (4.4 - 1.125) * std::exp(-t / 30.0), 20); };
    b.ey = ey;
    b.c1 = [ey](double t) { return hot(t, flow_c1(ey(t), 1.125), 0.0); };
    const FedPrimary f = feed_primary(stream(b, 300), false);
    EXPECT_NE(f.v.outcome, Outcome::Flowing) << f.v.reason;
    // A profile reversed against the force is no flow driven by it.
    Bed r = flowing_bed_c1();
    r.c1 = [](double t) { return -hot(t, flow_c1(4.4, 1.125), 0.0); };
    EXPECT_NE(feed_primary(stream(r, 300), false).v.outcome, Outcome::Flowing);
}

TEST(EyStarSynthetic, WeakSteadyFlowIsFlowingOnlyAtTmax) {
    Bed b = near_threshold_bed();
    auto flat = [](double v, double start) { return [=](double t) { return hot(t, v, start); }; };
    b.theta_x = flat(0.87, 40);
    b.theta_z = flat(0.82, 40);
    b.ey = flat(1.7, 20);
    b.c1 = flat(flow_c1(1.7, 0.845 / 2), 0);
    b.rho = flat(0.14, 0.6);
    b.coll_rate = flat(14.6, 25);
    const FedPrimary f = feed_primary(stream(b, 300));
    EXPECT_LT(f.t_stop, 0) << "a flow near its fold must not stop the run: " << f.v.reason;
    EXPECT_EQ(f.v.outcome, Outcome::Flowing) << f.v.reason;
    EXPECT_EQ(f.v.t_decided, 300.0);
    EXPECT_NE(f.v.reason.find("weak"), std::string::npos) << f.v.reason;
}

TEST(EyStarSynthetic, NearThresholdDeclineIsArrestedOnlyOnceFrozen) {
    // The F = 1.2 flow (t < 190) declines log-linearly to a network rattling at theta 0.19
    // (e_y* = e_perp = 0.095: equipartition) rupturing at
    // 3e-4 per collision (22 per unit time: nu = 0.0066) by t = 270. The frozen bound there
    // is 1.5 x 0.19 / 18 (400 collisions at 22) = 0.016: reached when nu(t) falls below it, at
    // mix ~ 0.9 (t ~ 262); a whole frozen window must follow. So: arrested in [262, 340].
    Bed b = near_threshold_bed();
    auto mix = [](double t) { return t <= 190 ? 0.0 : t >= 270 ? 1.0 : (t - 190) / 80.0; };
    auto lerp_log = [mix](double t, double a, double z) { return a * std::pow(z / a, mix(t)); };
    b.rho = [=](double t) { return hot(t, lerp_log(t, 0.14, 3e-4), 0.6); };
    b.ey = [=](double t) { return hot(t, lerp_log(t, 1.7, 0.095), 20); };  // to equipartition, e_perp = 0.095
    b.c1 = [=](double t) { return t < 270 ? hot(t, flow_c1(1.7, 0.42) * (1 - mix(t)), 0) : 0.0; };
    const FedPrimary f = feed_primary(stream(b, 400));
    EXPECT_EQ(f.v.outcome, Outcome::Arrested) << f.v.reason;
    EXPECT_GE(f.v.t_decided, 262.0);
    EXPECT_LE(f.v.t_decided, 340.0);
}

TEST(EyStarSynthetic, EarlyStopOffGivesTheSameVerdict) {
    const double a = std::sqrt(2 * 20.0 * kEcb) / 300;
    for (const auto& bed : {flowing_bed_c1(), frozen_bed(0.16, 3e-4, a)}) {
        const std::vector<Sample> ss = stream(bed, 400);
        const FedPrimary on = feed_primary(ss), off = feed_primary(ss, false);
        EXPECT_LT(off.t_stop, 0);
        EXPECT_EQ(off.t_end, 400.0);
        EXPECT_EQ(off.v.outcome, on.v.outcome) << on.v.reason << " | " << off.v.reason;
        EXPECT_EQ(off.v.t_decided, on.v.t_decided);
        EXPECT_EQ(off.v.reason, on.v.reason);
    }
}

// Both rules on one run (ArrestCriterion): the primary's verdict, the rho rule's second opinion,
// and an early stop only once both have decided.
TEST(ArrestCriterionPair, StopsWhenBothHaveDecidedAndKeepsBothVerdicts) {
    const double a = std::sqrt(2 * 20.0 * kEcb) / 300;
    const std::vector<Sample> ss = stream(frozen_bed(0.16, 3e-4, a), 300);
    const FedPrimary alone = feed_primary(ss);
    const Fed rho = feed(ss, {});
    ASSERT_EQ(alone.v.outcome, Outcome::Arrested);
    ASSERT_EQ(rho.v.outcome, Outcome::Arrested);
    ArrestCriterion c(scene10());
    double t_stop = -1;
    for (const Sample& s : ss)
        if (c.observe(s)) {
            t_stop = s.t;
            break;
        }
    EXPECT_EQ(t_stop, std::max(alone.t_stop, rho.t_stop));
    EXPECT_EQ(c.verdict().outcome, Outcome::Arrested);
    EXPECT_EQ(c.verdict().t_decided, alone.v.t_decided);
    const Verdict second = c.second_opinion(t_stop);
    EXPECT_EQ(second.outcome, Outcome::Arrested);
    EXPECT_EQ(second.t_decided, rho.v.t_decided);
    EXPECT_EQ(second.reason, rho.v.reason);
}

TEST(ArrestCriterionPair, AFlowingCallStopsTheRunWithoutWaitingForTheSecondOpinion) {
    // The F = 2 flow with its profile, but rupturing at 0.04 per collision: below the rho rule's
    // hot threshold (0.05) and far too warm for its cold one, so the rho rule never decides. The
    // primary calls it flowing early; the run stops there, the second opinion undecided by then.
    Bed b = flowing_bed_c1();
    b.rho = [](double t) { return hot(t, 0.04, 0.6); };
    const std::vector<Sample> ss = stream(b, 300);
    const FedPrimary alone = feed_primary(ss);
    ASSERT_EQ(alone.v.outcome, Outcome::Flowing) << alone.v.reason;
    ASSERT_GE(alone.t_stop, 0);
    ASSERT_LT(feed(ss, {}).t_stop, 0);
    // The pair as a run loop feeds it (judge_samples, what `wetsweep judge` replays).
    const Rejudgement r = judge_samples(scene10(), ss);
    EXPECT_EQ(r.t_stop, alone.t_stop);
    EXPECT_EQ(r.primary.outcome, Outcome::Flowing);
    EXPECT_EQ(r.primary.t_decided, alone.v.t_decided);
    EXPECT_EQ(r.second.outcome, Outcome::Undecided);
}

TEST(ArrestCriterionPair, TheTwoRulesDisagreeWhenTheRunEndsBetweenTheirCalls) {
    // A bed arresting after the hot start: the rho rule's unfed test reads the forcing's work,
    // which is small at once; the primary's frozen test reads the ruptures, and its window holds
    // the hot start's ~60 per particle until they have left it. So the rho rule calls it first,
    // and a run ending between the two calls carries two different verdicts, both kept.
    const std::vector<Sample> ss = stream(frozen_bed(0.16, 3e-4, 0), 300);
    const FedPrimary alone = feed_primary(ss);
    const Fed rho = feed(ss, {});
    ASSERT_EQ(alone.v.outcome, Outcome::Arrested);
    ASSERT_EQ(rho.v.outcome, Outcome::Arrested);
    ASSERT_LT(rho.t_stop + 2 * kDt, alone.t_stop);
    const double t_end = 0.5 * (rho.t_stop + alone.t_stop);
    ArrestCriterion c(scene10());
    bool stopped = false;
    for (const Sample& s : ss) {
        if (s.t > t_end) break;
        stopped = stopped || c.observe(s);
    }
    EXPECT_FALSE(stopped);
    const Verdict v = c.finish(t_end);
    EXPECT_EQ(v.outcome, Outcome::Undecided) << v.reason;
    const Verdict w = c.second_opinion(t_end);
    EXPECT_EQ(w.outcome, Outcome::Arrested) << w.reason;
    EXPECT_EQ(w.t_decided, rho.v.t_decided);
}

// The end of the hot start and the ceiling hits after it (orchestrator/ceiling_watch.*), on a
// hand-made series: kinetic energy 100 at t = 0, dissipation reaching it at t = 2.
TEST(CeilingWatch, CountsHitsAfterTheHotStartEnds) {
    std::vector<Sample> ss;
    const double dissipated[] = {0, 40, 80, 100, 120, 130, 140};
    const std::uint64_t hits[] = {0, 50, 20, 7, 0, 3, 1};
    for (int i = 0; i < 7; ++i) {
        Sample s{};
        s.t = 0.5 * i;
        s.kinetic = i == 0 ? 100 : 30;
        s.dissipated = dissipated[i];
        s.ceiling_hits = hits[i];
        ss.push_back(s);
    }
    const CeilingWatch w = watch_ceiling(ss);
    EXPECT_EQ(w.t_settled, 1.5);          // dissipated 100 >= the start's kinetic 100
    EXPECT_EQ(w.hits_hot_start, 77u);     // up to and including the settling sample
    EXPECT_EQ(w.hits, 4u);
    EXPECT_EQ(w.t_first_hit, 2.5);
    ss.resize(4);                         // settles, then no hit
    const CeilingWatch q = watch_ceiling(ss);
    EXPECT_EQ(q.hits, 0u);
    EXPECT_LT(q.t_first_hit, 0);
    ss.resize(3);                         // never settles
    EXPECT_LT(watch_ceiling(ss).t_settled, 0);
    EXPECT_EQ(watch_ceiling(ss).hits, 0u);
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
    RhoCriterion c(s, p);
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

TEST(OutcomeEngine, PrimaryRuleFarBelowAndFarAboveThreshold) {
    // The E_y* rule on the same engine runs: F = 0.8 (~0.55 F_ex) arrests, F = 3 (~2 F_ex) flows,
    // both called before t_max = 150.
    for (double F : {0.8, 3.0}) {
        Scene s;
        s.L = 8;
        s.h = 3;
        s.F = F;
        s.seed = 1;
        s.t_max = 150;
        ASSERT_TRUE(complete_and_validate(s).empty());
        const InitialState st = initial_state(s);
        Engine e(config_for(s), st.pos, st.vel);
        EyStarCriterion c(s);
        const bool stopped =
            e.run(s.t_max, [&](const Engine& en) { return c.observe(en.series().back()); }) == Engine::Stop::Requested;
        const Verdict v = stopped ? c.verdict() : c.finish(e.time());
        EXPECT_TRUE(stopped) << "F = " << F << ": " << v.reason;
        EXPECT_EQ(v.outcome, F < 1.45 ? Outcome::Arrested : Outcome::Flowing) << "F = " << F << ": " << v.reason;
    }
}

}  // namespace
}  // namespace wetsweep
