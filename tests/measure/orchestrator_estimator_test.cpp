// Tests of the F_ex estimator (orchestrator/measure/estimator.hpp) against synthetic points: a known
// psychometric function P(flow | F) (true F_ex, relative width w_rel, lapse rate, optionally a
// band of undecided runs) decides each proposed run from its seed through the test's own hash,
// so every simulated point is deterministic and every expected number comes from the synthetic
// truth, never from the code under test.
#include <gtest/gtest.h>

#include <algorithm>
#include <ctime>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <set>
#include <vector>

#include "tests/measure/synthetic_mix.hpp"
#include "orchestrator/measure/estimator.hpp"
#include "orchestrator/measure/fits.hpp"
#include "orchestrator/measure/outcome.hpp"

namespace {

using namespace wetsweep;

// ---------------------------------------------------------------- synthetic truth

using wetsweep::synthetic_mix::fmix64;
using wetsweep::synthetic_mix::uniform01;

struct Truth {
    double F_ex = 1;
    double w_rel = 0;           // sd of the step in ln F; 0: sharp
    double lapse = 0;           // probability of the wrong outcome far from F_ex
    double undecided_band = 0;  // |ln(F / F_ex)| below this: the run is undecided
    double cpu_s = 1;           // CPU seconds of every run (far from F_ex, with the two below at 0)
    bool logistic_in_F = false; // P = lapse + (1 - 2 lapse) / (1 + exp(-(F - F_ex) / (w_rel F_ex / 1.7)))
    // Real points (studies/tradeoff): decided runs near F_ex are slower, by slow_cpu_s at F_ex
    // falling off as a Gaussian of width slow_width in ln F, and a run inside the undecided
    // band ends undecided with probability undecided_p, after undecided_cpu_s (if > 0: a
    // run to t_max).
    double slow_cpu_s = 0, slow_width = 0.03;
    double undecided_p = 1, undecided_cpu_s = 0;
};

double run_cpu(const Truth& t, double F, Outcome o) {
    if (o == Outcome::Undecided && t.undecided_cpu_s > 0) return t.undecided_cpu_s;
    const double z = std::log(F / t.F_ex) / t.slow_width;
    return t.cpu_s + t.slow_cpu_s * std::exp(-0.5 * z * z);
}

double p_flow(const Truth& t, double F) {
    double step;
    if (t.w_rel <= 0) step = F >= t.F_ex ? 1.0 : 0.0;
    else if (t.logistic_in_F) step = 1 / (1 + std::exp(-(F - t.F_ex) / (t.w_rel * t.F_ex / 1.7)));
    else step = 0.5 * std::erfc(-std::log(F / t.F_ex) / (t.w_rel * std::sqrt(2.0)));
    return t.lapse + (1 - 2 * t.lapse) * step;
}

Outcome run_outcome(const Truth& t, double F, std::uint64_t seed) {
    if (t.undecided_band > 0 && std::abs(std::log(F / t.F_ex)) < t.undecided_band &&
        (t.undecided_p >= 1 || uniform01(seed ^ 0x5bd1e995ULL) < t.undecided_p))
        return Outcome::Undecided;
    return uniform01(seed) < p_flow(t, F) ? Outcome::Flowing : Outcome::Arrested;
}

// A truth with F_ex log-uniform in [0.1, 5] (F_ex L of order 5-20 for L = 10..60).
double random_F_ex(std::uint64_t key) { return std::exp(std::log(0.1) + uniform01(key) * std::log(50.0)); }

struct PointRun {
    std::vector<Trial> trials;
    std::vector<std::vector<Proposal>> batches;  // what propose() returned, round by round
    int rounds = 0;
    Estimate est;
};

// Rounds of k runs: propose k, run them all, repeat until propose() returns nothing.
PointRun run_point(const EstimatorSettings& s, const Truth& t, std::uint64_t point_seed, int k = 1,
                   int max_rounds = 100000) {
    PointRun r;
    while (r.rounds < max_rounds) {
        const std::vector<Proposal> props = propose(s, point_seed, r.trials, {}, k);
        if (props.empty()) break;
        r.batches.push_back(props);
        ++r.rounds;
        for (const Proposal& p : props) {
            const Outcome o = run_outcome(t, p.F, p.seed);
            const double cpu = run_cpu(t, p.F, o);
            r.trials.push_back({p.F, p.seed, o, cpu, 1e6 * cpu});  // a million events per CPU second
        }
    }
    r.est = estimate(s, r.trials);
    return r;
}

bool finite_estimate(const Estimate& e) {
    // lo and F_ex finite; hi finite or +inf (an open bound); nothing NaN.
    return std::isfinite(e.F_ex) && std::isfinite(e.lo) && !std::isnan(e.hi) && e.hi >= e.lo &&
           std::isfinite(e.w) && std::isfinite(e.w_rel) && !std::isnan(e.rel_half_width) && std::isfinite(e.cpu_s);
}

EstimatorSettings settings_for(EstimatorMethod m) {
    EstimatorSettings s;
    s.method = m;
    s.cpu_budget_s = 0;  // no CPU limit unless a test sets one
    return s;
}

// Settings that never stop on the tolerance (for tests that follow a long sequence).
EstimatorSettings endless(EstimatorMethod m) {
    EstimatorSettings s = settings_for(m);
    s.tolerance = 0;
    return s;
}

const EstimatorMethod kMethods[] = {EstimatorMethod::Adaptive, EstimatorMethod::Bisection};

// ---------------------------------------------------------------- bracket phase

TEST(EstimatorBracket, FromAGuessFarTooLow) {
    for (EstimatorMethod m : kMethods) {
        EstimatorSettings s = settings_for(m);
        s.F_guess = 0.01;
        const Truth t{3.0, 0.0};
        std::vector<Trial> trials;
        // 0.01, 0.02, ..., 2.56 arrest (9 runs), 5.12 flows: the 10th run brackets.
        for (int n = 0; n < 10; ++n) {
            ASSERT_FALSE(estimate(s, trials).bracketed);
            const auto p = propose(s, 7, trials, {}, 1);
            ASSERT_EQ(p.size(), 1u);
            EXPECT_DOUBLE_EQ(p[0].F, 0.01 * std::pow(2.0, n));
            trials.push_back({p[0].F, p[0].seed, run_outcome(t, p[0].F, p[0].seed), 1});
        }
        const Estimate e = estimate(s, trials);
        EXPECT_TRUE(e.bracketed);
        EXPECT_LE(e.lo, t.F_ex);
        EXPECT_GE(e.hi, t.F_ex);
        EXPECT_EQ(e.arrested, 9);
        EXPECT_EQ(e.flowing, 1);
    }
}

TEST(EstimatorBracket, FromAGuessFarTooHigh) {
    for (EstimatorMethod m : kMethods) {
        EstimatorSettings s = settings_for(m);
        s.F_guess = 100;
        const Truth t{0.15, 0.0};
        std::vector<Trial> trials;
        // 100, 50, ..., 0.195 flow (10 runs), 0.0977 arrests: the 11th run brackets.
        for (int n = 0; n < 11; ++n) {
            ASSERT_FALSE(estimate(s, trials).bracketed);
            const auto p = propose(s, 7, trials, {}, 1);
            ASSERT_EQ(p.size(), 1u);
            EXPECT_DOUBLE_EQ(p[0].F, 100 * std::pow(0.5, n));
            trials.push_back({p[0].F, p[0].seed, run_outcome(t, p[0].F, p[0].seed), 1});
        }
        const Estimate e = estimate(s, trials);
        EXPECT_TRUE(e.bracketed);
        EXPECT_LE(e.lo, t.F_ex);
        EXPECT_GE(e.hi, t.F_ex);
        // Without a bracket the estimate was a bound: hi = smallest flowing amplitude.
        std::vector<Trial> before(trials.begin(), trials.end() - 1);
        const Estimate b = estimate(s, before);
        EXPECT_FALSE(b.bracketed);
        EXPECT_EQ(b.lo, 0);
        EXPECT_DOUBLE_EQ(b.hi, 100 * std::pow(0.5, 9));
        EXPECT_TRUE(finite_estimate(b));
    }
}

TEST(EstimatorBracket, ParallelExpansionAssumesTheTrendOfRunsInFlight) {
    const EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    // Nothing known: the guess (default 1), then up and down alternately.
    auto p = propose(s, 1, {}, {}, 3);
    ASSERT_EQ(p.size(), 3u);
    EXPECT_DOUBLE_EQ(p[0].F, 1.0);
    EXPECT_DOUBLE_EQ(p[1].F, 2.0);
    EXPECT_DOUBLE_EQ(p[2].F, 0.5);
    // The same, one at a time with the earlier ones in flight.
    auto q1 = propose(s, 1, {}, {p[0]}, 1);
    ASSERT_EQ(q1.size(), 1u);
    EXPECT_DOUBLE_EQ(q1[0].F, 2.0);
    EXPECT_EQ(q1[0].seed, p[1].seed);
    // Everything flowed at 1: three steps down at once.
    std::vector<Trial> flowing{{1.0, 11, Outcome::Flowing, 1}};
    p = propose(s, 1, flowing, {}, 3);
    ASSERT_EQ(p.size(), 3u);
    EXPECT_DOUBLE_EQ(p[0].F, 0.5);
    EXPECT_DOUBLE_EQ(p[1].F, 0.25);
    EXPECT_DOUBLE_EQ(p[2].F, 0.125);
    // Everything arrested at 1 and 0.5: up from the largest arrested amplitude.
    std::vector<Trial> arrested{{1.0, 11, Outcome::Arrested, 1}, {0.5, 12, Outcome::Arrested, 1}};
    p = propose(s, 1, arrested, {}, 2);
    ASSERT_EQ(p.size(), 2u);
    EXPECT_DOUBLE_EQ(p[0].F, 2.0);
    EXPECT_DOUBLE_EQ(p[1].F, 4.0);
}

// ---------------------------------------------------------------- adaptive refinement

TEST(EstimatorAdaptive, ConvergesToTheTruthWithinItsInterval) {
    const EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    const Truth truths[] = {
        {0.2, 0.03, 0.0},   {1.3, 0.05, 0.01},  {4.0, 0.0, 0.0},
        {0.7, 0.02, 0.005}, {2.5, 0.03, 0.0, 0, 1, /*logistic_in_F=*/true},  // a different shape than the model's
    };
    int i = 0;
    for (const Truth& t : truths) {
        const PointRun r = run_point(s, t, 100 + i++);
        const Estimate& e = r.est;
        SCOPED_TRACE(testing::Message() << "truth F_ex " << t.F_ex << " w_rel " << t.w_rel << ": estimate " << e.F_ex
                                        << " [" << e.lo << ", " << e.hi << "] w_rel " << e.w_rel << " after " << e.runs
                                        << " runs");
        EXPECT_TRUE(e.done);
        EXPECT_EQ(e.stop_reason, "tolerance");
        EXPECT_TRUE(e.bracketed);
        EXPECT_LT(e.rel_half_width, s.tolerance);
        EXPECT_NEAR((e.hi - e.lo) / 2 / e.F_ex, e.rel_half_width, 1e-12);
        EXPECT_LE(e.lo, t.F_ex);
        EXPECT_GE(e.hi, t.F_ex);
        EXPECT_LT(std::abs(e.F_ex / t.F_ex - 1), 0.03);
        EXPECT_LT(e.runs, s.max_runs);
        EXPECT_NEAR(e.w, e.w_rel * e.F_ex, 1e-12 * e.F_ex);
        if (t.w_rel >= 0.03) {  // enough runs in the step to measure its width
            EXPECT_GT(e.w_rel, t.w_rel / 3);
            EXPECT_LT(e.w_rel, t.w_rel * 3);
        }
        if (t.w_rel == 0) {
            EXPECT_LT(e.w_rel, 0.02);  // a sharp step is seen as (nearly) sharp
        }
    }
}

TEST(EstimatorAdaptive, NinetyFivePercentIntervalCoverage) {
    // Many simulated points, truths spread over the scale of the problem: F_ex log-uniform in
    // [0.1, 5], w_rel log-uniform in [0.015, 0.05], lapse 0.005 (the model assumes 0.01).
    const int M = 200;
    const EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    const EstimatorSettings sb = settings_for(EstimatorMethod::Bisection);
    int covered = 0, covered_b = 0;
    double runs = 0, runs_b = 0;
    for (int m = 0; m < M; ++m) {
        Truth t;
        t.F_ex = random_F_ex(1000 + m);
        t.w_rel = std::exp(std::log(0.015) + uniform01(5000 + m) * std::log(0.05 / 0.015));
        t.lapse = 0.005;
        const PointRun r = run_point(s, t, 77000 + m);
        ASSERT_TRUE(r.est.done);
        covered += r.est.lo <= t.F_ex && t.F_ex <= r.est.hi;
        runs += r.est.runs;
        const PointRun rb = run_point(sb, t, 77000 + m);
        covered_b += rb.est.lo <= t.F_ex && t.F_ex <= rb.est.hi;
        runs_b += rb.est.runs;
    }
    const double cov = static_cast<double>(covered) / M, cov_b = static_cast<double>(covered_b) / M;
    std::printf("[ coverage ] adaptive: %.3f of %d points (mean %.1f runs); bisection's pair: %.3f (mean %.1f runs)\n",
                cov, M, runs / M, cov_b, runs_b / M);
    EXPECT_GE(cov, 0.88);
    EXPECT_LE(cov, 0.99);
    EXPECT_LT(cov_b, 0.8);  // bisection's interval is no 95% interval once w > 0
}

// ---------------------------------------------------------------- determinism

TEST(EstimatorDeterminism, SameInputsGiveTheSameProposalsInAnyTrialOrder) {
    for (EstimatorMethod m : kMethods) {
        const EstimatorSettings s = endless(m);
        const Truth t{0.8, 0.04, 0.01};
        PointRun r = run_point(s, t, 5, 1, 25);
        const std::vector<Proposal> pending{{0.79, 123}, {0.83, 456}};
        const auto a = propose(s, 5, r.trials, pending, 3);
        const auto b = propose(s, 5, r.trials, pending, 3);
        std::vector<Trial> shuffled(r.trials.rbegin(), r.trials.rend());
        std::rotate(shuffled.begin(), shuffled.begin() + 7, shuffled.end());
        const auto c = propose(s, 5, shuffled, pending, 3);
        ASSERT_EQ(a.size(), 3u);
        ASSERT_EQ(b.size(), 3u);
        ASSERT_EQ(c.size(), 3u);
        for (int i = 0; i < 3; ++i) {
            EXPECT_EQ(a[i].F, b[i].F);
            EXPECT_EQ(a[i].seed, b[i].seed);
            EXPECT_EQ(a[i].F, c[i].F);
            EXPECT_EQ(a[i].seed, c[i].seed);
        }
        const Estimate e1 = estimate(s, r.trials), e2 = estimate(s, shuffled);
        EXPECT_EQ(e1.F_ex, e2.F_ex);
        EXPECT_EQ(e1.lo, e2.lo);
        EXPECT_EQ(e1.hi, e2.hi);
        // A different point seed changes the seeds, not the amplitudes.
        const auto d = propose(s, 6, r.trials, pending, 3);
        for (int i = 0; i < 3; ++i) {
            EXPECT_EQ(a[i].F, d[i].F);
            EXPECT_NE(a[i].seed, d[i].seed);
        }
    }
}

TEST(EstimatorDeterminism, AResumedPointProposesWhatAnUninterruptedOneWould) {
    for (EstimatorMethod m : kMethods) {
        const EstimatorSettings s = endless(m);
        const Truth t{2.2, 0.03, 0.0};
        const PointRun full = run_point(s, t, 42, 1, 40);
        ASSERT_EQ(full.trials.size(), 40u);
        for (std::size_t cut : {1u, 9u, 23u}) {
            // "Restart": a new settings object and the trials as a store would give them back.
            const EstimatorSettings s2 = endless(m);
            std::vector<Trial> resumed;
            for (std::size_t i = 0; i < cut; ++i) {
                const Trial& x = full.trials[i];
                resumed.push_back({x.F, x.seed, x.outcome, x.cpu_s, x.events});
            }
            for (std::size_t i = cut; i < full.trials.size(); ++i) {
                const auto p = propose(s2, 42, resumed, {}, 1);
                ASSERT_EQ(p.size(), 1u);
                ASSERT_EQ(p[0].F, full.trials[i].F) << "run " << i << " after a restart at " << cut;
                ASSERT_EQ(p[0].seed, full.trials[i].seed);
                const Outcome o = run_outcome(t, p[0].F, p[0].seed);
                const double cpu = run_cpu(t, p[0].F, o);
                resumed.push_back({p[0].F, p[0].seed, o, cpu, 1e6 * cpu});
            }
        }
    }
}

TEST(EstimatorDeterminism, ABatchEqualsOneAtATimeWithTheEarlierOnesInFlight) {
    for (EstimatorMethod m : kMethods) {
        const EstimatorSettings s = endless(m);
        const Truth t{0.45, 0.03, 0.0};
        const PointRun r = run_point(s, t, 9, 1, 15);
        const auto batch = propose(s, 9, r.trials, {}, 3);
        ASSERT_EQ(batch.size(), 3u);
        std::vector<Proposal> pending;
        for (int i = 0; i < 3; ++i) {
            const auto one = propose(s, 9, r.trials, pending, 1);
            ASSERT_EQ(one.size(), 1u);
            EXPECT_EQ(one[0].F, batch[i].F);
            EXPECT_EQ(one[0].seed, batch[i].seed);
            pending.push_back(one[0]);
        }
    }
}

TEST(EstimatorDeterminism, SeedsFollowTheDocumentedRuleAndAreNeverReused) {
    // splitmix64 written out here from its published definition.
    auto sm = [](std::uint64_t x) {
        std::uint64_t z = x + 0x9e3779b97f4a7c15ULL;
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        return z ^ (z >> 31);
    };
    EXPECT_EQ(splitmix64(12345), sm(12345));
    const EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    const Truth t{1.7, 0.05, 0.0};
    const PointRun r = run_point(s, t, 314, 2, 30);
    std::set<std::uint64_t> seeds;
    for (std::size_t n = 0; n < r.trials.size(); ++n) {
        EXPECT_EQ(r.trials[n].seed, sm(314 ^ sm(n))) << "run " << n;
        seeds.insert(r.trials[n].seed);
    }
    EXPECT_EQ(seeds.size(), r.trials.size());
    // A run recorded under the seed the next index would get: that seed is skipped.
    std::vector<Trial> trials{{1.0, sm(314 ^ sm(2)), Outcome::Flowing, 1}, {0.5, 5, Outcome::Arrested, 1}};
    const auto p = propose(s, 314, trials, {}, 2);
    ASSERT_EQ(p.size(), 2u);
    EXPECT_EQ(p[0].seed, sm(314 ^ sm(3)));
    EXPECT_EQ(p[1].seed, sm(314 ^ sm(4)));
}

// ---------------------------------------------------------------- parallel proposals

TEST(EstimatorParallel, TwoCoresGetTwoDifferentInformativeAmplitudes) {
    const EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    for (const Truth& t : {Truth{1.1, 0.03, 0.0}, Truth{0.3, 0.0, 0.0}, Truth{3.0, 0.08, 0.01}}) {
        const PointRun r = run_point(s, t, 21, 1, 14);
        const Estimate e = estimate(s, r.trials);
        ASSERT_TRUE(e.bracketed);
        const auto one = propose(s, 21, r.trials, {}, 1);
        const auto two = propose(s, 21, r.trials, {}, 2);
        ASSERT_EQ(two.size(), 2u);
        EXPECT_EQ(two[0].F, one[0].F);  // the first is the single most informative one
        EXPECT_NE(two[0].F, two[1].F);
        EXPECT_NE(two[0].seed, two[1].seed);
        // Both where the outcome is still uncertain: within the current 95% interval of F_ex,
        // widened by two estimated widths of the step.
        for (const Proposal& p : two) {
            EXPECT_GE(p.F, e.lo * (1 - 2 * e.w_rel)) << "truth " << t.F_ex;
            EXPECT_LE(p.F, e.hi * (1 + 2 * e.w_rel)) << "truth " << t.F_ex;
        }
    }
}

TEST(EstimatorParallel, TwoCoresHalveTheRoundsToTheTolerance) {
    const int M = 30;
    const EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    double rounds[3] = {0, 0, 0}, runs[3] = {0, 0, 0};
    const int ks[3] = {1, 2, 4};
    for (int m = 0; m < M; ++m) {
        Truth t{random_F_ex(300 + m), 0.03, 0.0};
        for (int i = 0; i < 3; ++i) {
            const PointRun r = run_point(s, t, 9000 + m, ks[i]);
            ASSERT_EQ(r.est.stop_reason, "tolerance");
            rounds[i] += r.rounds;
            runs[i] += r.est.runs;
        }
    }
    std::printf("[ parallel ] w_rel 0.03, %d points: k=1 %.1f rounds (%.1f runs); k=2 %.1f rounds (%.1f runs); "
                "k=4 %.1f rounds (%.1f runs)\n",
                M, rounds[0] / M, runs[0] / M, rounds[1] / M, runs[1] / M, rounds[2] / M, runs[2] / M);
    EXPECT_LT(rounds[1] / rounds[0], 0.65);
    EXPECT_GT(rounds[1] / rounds[0], 0.4);
    EXPECT_LT(runs[1] / runs[0], 1.25);  // the second core's runs are nearly as useful as the first's
    EXPECT_LT(rounds[2] / rounds[0], 0.45);
}

// ---------------------------------------------------------------- adaptive against bisection

// Runs after which the RMS relative error over the points stays at or below target (up to N);
// N + 1 if it never does.
int runs_to_error(const std::vector<double>& sum_sq, int M, double target) {
    const int N = static_cast<int>(sum_sq.size()) - 1;
    int n = N;
    while (n >= 1 && std::sqrt(sum_sq[n] / M) <= target) --n;
    return n + 1;
}

TEST(EstimatorComparison, AdaptiveReachesAGivenErrorWithFewerRunsThanBisection) {
    const int M = 40, N = 50;
    struct Case {
        double w_rel, lapse;
    };
    const Case cases[] = {{0.0, 0.0}, {0.02, 0.0}, {0.04, 0.0}};
    for (const Case& c : cases) {
        int need[2][2];  // [method][target 2%, 1%]
        for (int mi = 0; mi < 2; ++mi) {
            EstimatorSettings s = settings_for(kMethods[mi]);
            s.tolerance = 0;  // never stop early: follow the error run by run
            s.max_runs = N;
            std::vector<double> sum_sq(N + 1, 0.0);
            for (int m = 0; m < M; ++m) {
                const Truth t{random_F_ex(600 + m), c.w_rel, c.lapse};
                const PointRun r = run_point(s, t, 31000 + m);
                ASSERT_EQ(static_cast<int>(r.trials.size()), N);
                std::vector<Trial> prefix;
                for (int n = 1; n <= N; ++n) {
                    prefix.push_back(r.trials[n - 1]);
                    const Estimate e = estimate(s, prefix);
                    const double err = e.bracketed ? e.F_ex / t.F_ex - 1 : 1.0;
                    sum_sq[n] += err * err;
                }
            }
            need[mi][0] = runs_to_error(sum_sq, M, 0.02);
            need[mi][1] = runs_to_error(sum_sq, M, 0.01);
            std::printf("[ compare  ] w_rel %.2f %-9s RMS error after 10/20/30/50 runs: %.4f %.4f %.4f %.4f\n", c.w_rel,
                        mi == 0 ? "adaptive" : "bisection", std::sqrt(sum_sq[10] / M), std::sqrt(sum_sq[20] / M),
                        std::sqrt(sum_sq[30] / M), std::sqrt(sum_sq[50] / M));
        }
        auto show = [&](int n) { return n > N ? std::string("never (>") + std::to_string(N) + ")" : std::to_string(n); };
        std::printf("[ compare  ] w_rel %.2f runs to RMS error 2%%: adaptive %s, bisection %s; to 1%%: adaptive %s, "
                    "bisection %s\n",
                    c.w_rel, show(need[0][0]).c_str(), show(need[1][0]).c_str(), show(need[0][1]).c_str(),
                    show(need[1][1]).c_str());
        if (c.w_rel >= 0.04) {
            // Bisection stalls at an error of the order of the width; the adaptive method does not.
            EXPECT_LE(need[0][0], 30);
            EXPECT_LT(2 * need[0][0], need[1][0]);
            EXPECT_LE(need[0][1], N);
            EXPECT_GT(need[1][1], N);
        }
        if (c.w_rel == 0) {
            // Sharp step: both get there, bisection at least as fast (it is optimal for it).
            EXPECT_LE(need[1][1], need[0][1]);
            EXPECT_LE(need[0][1], 20);
        }
    }
}

// ---------------------------------------------------------------- undecided runs

TEST(EstimatorUndecided, AreNeverCountedAsArrested) {
    for (EstimatorMethod m : kMethods) {
        const EstimatorSettings s = settings_for(m);
        // Flowing at 1, undecided at 0.5: no bracket (it would be one if undecided meant arrested).
        std::vector<Trial> trials{{1.0, 1, Outcome::Flowing, 1}, {0.5, 2, Outcome::Undecided, 1}};
        Estimate e = estimate(s, trials);
        EXPECT_FALSE(e.bracketed);
        EXPECT_EQ(e.arrested, 0);
        EXPECT_EQ(e.undecided, 1);
        EXPECT_EQ(e.runs, 2);
        EXPECT_DOUBLE_EQ(e.cpu_s, 2);
        EXPECT_DOUBLE_EQ(e.hi, 1.0);
        // One undecided run at 0.5: retry 0.5 with a fresh seed; two: go on to 0.25.
        auto p = propose(s, 3, trials, {}, 1);
        ASSERT_EQ(p.size(), 1u);
        EXPECT_DOUBLE_EQ(p[0].F, 0.5);
        EXPECT_NE(p[0].seed, 2u);
        trials.push_back({0.5, p[0].seed, Outcome::Undecided, 1});
        p = propose(s, 3, trials, {}, 1);
        ASSERT_EQ(p.size(), 1u);
        EXPECT_DOUBLE_EQ(p[0].F, 0.25);
        // Undecided runs change no estimate: the same F_ex, interval and width without them.
        const Truth t{0.9, 0.04, 0.0};
        const PointRun r = run_point(s, t, 17, 1, 20);
        std::vector<Trial> with = r.trials;
        for (int i = 0; i < 5; ++i) with.push_back({0.85 + 0.02 * i, 9000u + i, Outcome::Undecided, 3});
        const Estimate a = estimate(s, r.trials), b = estimate(s, with);
        EXPECT_EQ(a.F_ex, b.F_ex);
        EXPECT_EQ(a.lo, b.lo);
        EXPECT_EQ(a.hi, b.hi);
        EXPECT_EQ(a.w, b.w);
        EXPECT_EQ(b.undecided, a.undecided + 5);
        EXPECT_EQ(b.runs, a.runs + 5);
        EXPECT_EQ(b.flowing + b.arrested, a.flowing + a.arrested);
        EXPECT_DOUBLE_EQ(b.cpu_s, a.cpu_s + 15);
    }
}

TEST(EstimatorUndecided, AnAmplitudeThatStaysUndecidedIsNotProposedForever) {
    for (EstimatorMethod m : kMethods) {
        EstimatorSettings s = settings_for(m);
        s.max_runs = 80;
        // Every run within 3% of F_ex stays undecided (slow to show near the threshold).
        Truth t{1.4, 0.01, 0.0};
        t.undecided_band = 0.03;
        const PointRun r = run_point(s, t, 55);
        int undecided = 0, most_repeats = 0;
        for (const Trial& a : r.trials) {
            undecided += a.outcome == Outcome::Undecided;
            int same = 0;
            for (const Trial& b : r.trials) same += b.F == a.F && b.outcome == Outcome::Undecided;
            most_repeats = std::max(most_repeats, same);
        }
        std::printf("[ undecided] %s: %d of %zu runs undecided, at most %d at one amplitude; estimate %.4f [%.4f, %.4f]\n",
                    m == EstimatorMethod::Adaptive ? "adaptive" : "bisection", undecided, r.trials.size(), most_repeats,
                    r.est.F_ex, r.est.lo, r.est.hi);
        EXPECT_EQ(r.est.undecided, undecided);
        EXPECT_GT(undecided, 0);
        EXPECT_LE(most_repeats, s.max_undecided_per_F);
        EXPECT_TRUE(r.est.bracketed);
        EXPECT_TRUE(finite_estimate(r.est));
        // The decided runs all lie outside the band, so F_ex is pinned to within it.
        EXPECT_LT(std::abs(r.est.F_ex / t.F_ex - 1), 0.035);
    }
}

// A point shaped like the measured one at L = 20, h = 5 (studies/tradeoff/results/
// reference): a sharp step (w_rel 1%), and within 1.3% of F_ex 90% of the runs end undecided
// after a whole t_max (95 CPU s); decided runs take 20 s far from F_ex and up to 80 s close to it.
Truth slow_band_truth(double F_ex) {
    Truth t{F_ex, 0.01, 0.0};
    t.undecided_band = 0.013;
    t.undecided_p = 0.9;
    t.undecided_cpu_s = 95;
    t.cpu_s = 20;
    t.slow_cpu_s = 60;
    t.slow_width = 0.03;
    return t;
}

TEST(EstimatorCost, ProposalsLeaveABandOfSlowUndecidedRunsAndSpendLess) {
    // The plain Psi score keeps sampling the middle of the band, where the posterior is
    // widest and nothing gets decided; the cost-aware one moves to its edges.
    EstimatorSettings plain = settings_for(EstimatorMethod::Adaptive);
    plain.cost_aware = false;
    const EstimatorSettings aware = settings_for(EstimatorMethod::Adaptive);
    const int points = 40;
    double cpu[2] = {0, 0};
    int undecided[2] = {0, 0}, covered[2] = {0, 0}, done[2] = {0, 0}, runs[2] = {0, 0};
    for (int m = 0; m < points; ++m) {
        const Truth t = slow_band_truth(random_F_ex(900 + m));
        for (int a = 0; a < 2; ++a) {
            const PointRun r = run_point(a ? aware : plain, t, 4000 + m);
            cpu[a] += r.est.cpu_s;
            undecided[a] += r.est.undecided;
            runs[a] += r.est.runs;
            done[a] += r.est.stop_reason == "tolerance";
            covered[a] += r.est.lo <= t.F_ex && t.F_ex <= r.est.hi;
        }
    }
    for (int a = 0; a < 2; ++a)
        std::printf("[ cost] %d points, %s: %.0f CPU s, %.1f runs, %.1f undecided per point; coverage %.2f\n", points,
                    a ? "cost-aware" : "plain", cpu[a] / points, 1.0 * runs[a] / points, 1.0 * undecided[a] / points,
                    1.0 * covered[a] / points);
    EXPECT_EQ(done[0], points);
    EXPECT_EQ(done[1], points);
    EXPECT_LT(cpu[1], 0.85 * cpu[0]);
    EXPECT_LT(undecided[1], 0.6 * undecided[0]);
    // Both intervals stay honest: the decided runs all lie outside the band.
    EXPECT_GE(covered[1], 0.9 * points);
    EXPECT_GE(covered[0], 0.9 * points);
}

TEST(EstimatorCost, ProposalsFollowEventCountsNotCpuTime) {
    // CPU time varies with the machine's load; the proposals must not (a resumed daemon
    // proposes what an uninterrupted one would). The same runs with other CPU times: the same
    // next amplitudes. With other event counts: others.
    const Truth t = slow_band_truth(0.7);
    const EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    const PointRun r = run_point(s, t, 31, 1, 14);
    std::vector<Trial> busier = r.trials, other = r.trials;
    for (std::size_t i = 0; i < busier.size(); ++i) {
        busier[i].cpu_s *= 1.0 + 0.7 * uniform01(i);
        other[i].events = 1e6 * t.cpu_s;  // every run as costly as the cheapest
    }
    const auto a = propose(s, 31, r.trials, {}, 2), b = propose(s, 31, busier, {}, 2), c = propose(s, 31, other, {}, 2);
    ASSERT_EQ(a.size(), 2u);
    ASSERT_EQ(b.size(), 2u);
    EXPECT_EQ(a[0].F, b[0].F);
    EXPECT_EQ(a[1].F, b[1].F);
    ASSERT_EQ(c.size(), 2u);
    EXPECT_TRUE(a[0].F != c[0].F || a[1].F != c[1].F);
}

TEST(EstimatorCost, WithoutUndecidedRunsOrEventCountsTheScoreIsThePlainOne) {
    // Constant cost and no undecided run: the factor is the same for every candidate, so the
    // proposals are exactly those of the information-only score.
    EstimatorSettings plain = settings_for(EstimatorMethod::Adaptive);
    plain.cost_aware = false;
    const EstimatorSettings aware = settings_for(EstimatorMethod::Adaptive);
    for (double cpu : {0.0, 3.0}) {
        Truth t{0.8, 0.04, 0.01};
        t.cpu_s = cpu;
        const PointRun a = run_point(plain, t, 77), b = run_point(aware, t, 77);
        ASSERT_EQ(a.trials.size(), b.trials.size());
        for (std::size_t i = 0; i < a.trials.size(); ++i) EXPECT_EQ(a.trials[i].F, b.trials[i].F);
    }
}

// ---------------------------------------------------------------- stopping

TEST(EstimatorStopping, OnTheCpuBudget) {
    for (EstimatorMethod m : kMethods) {
        EstimatorSettings s = endless(m);
        s.cpu_budget_s = 50;
        Truth t{0.6, 0.05, 0.0};
        t.cpu_s = 7;  // 7 runs use 49 s, the 8th reaches the budget
        const PointRun r = run_point(s, t, 8);
        EXPECT_EQ(r.est.runs, 8);
        EXPECT_TRUE(r.est.done);
        EXPECT_EQ(r.est.stop_reason, "cpu_budget");
        EXPECT_DOUBLE_EQ(r.est.cpu_s, 56);
        EXPECT_TRUE(propose(s, 8, r.trials, {}, 4).empty());
    }
}

TEST(EstimatorStopping, OnTheToleranceAndNotBefore) {
    for (EstimatorMethod m : kMethods) {
        for (double tol : {0.05, 0.02}) {
            EstimatorSettings s = settings_for(m);
            s.tolerance = tol;
            const Truth t{1.9, 0.02, 0.0};
            const PointRun r = run_point(s, t, 12);
            EXPECT_EQ(r.est.stop_reason, "tolerance");
            EXPECT_LT(r.est.rel_half_width, tol);
            // One run earlier it was not done yet.
            std::vector<Trial> before(r.trials.begin(), r.trials.end() - 1);
            const Estimate b = estimate(s, before);
            EXPECT_FALSE(b.done);
            EXPECT_EQ(b.stop_reason, "");
            EXPECT_TRUE(!b.bracketed || b.rel_half_width >= tol);
        }
    }
}

TEST(EstimatorStopping, OnMaxRunsCountingTheRunsInFlight) {
    for (EstimatorMethod m : kMethods) {
        EstimatorSettings s = settings_for(m);
        s.max_runs = 10;
        s.tolerance = 0;
        const Truth t{0.33, 0.05, 0.0};
        const PointRun r = run_point(s, t, 4, 3);
        EXPECT_EQ(r.est.runs, 10);  // rounds of 3, 3, 3, then only 1 left
        EXPECT_EQ(r.batches.back().size(), 1u);
        EXPECT_EQ(r.est.stop_reason, "max_runs");
        std::vector<Trial> eight(r.trials.begin(), r.trials.begin() + 8);
        const std::vector<Proposal> one_in_flight{{0.3, 999}};
        EXPECT_EQ(propose(s, 4, eight, one_in_flight, 4).size(), 1u);
        EXPECT_TRUE(propose(s, 4, eight, {{0.3, 999}, {0.31, 998}}, 4).empty());
    }
}

// ---------------------------------------------------------------- degenerate inputs

TEST(EstimatorDegenerate, NoTrialsAllFlowingAllArrestedAndOddRuns) {
    for (EstimatorMethod m : kMethods) {
        EstimatorSettings s = settings_for(m);
        // No trials: the default guess, an open interval, no NaN.
        Estimate e = estimate(s, {});
        EXPECT_FALSE(e.bracketed);
        EXPECT_FALSE(e.done);
        EXPECT_EQ(e.runs, 0);
        EXPECT_TRUE(finite_estimate(e));
        EXPECT_GT(e.F_ex, 0);
        auto p = propose(s, 1, {}, {}, 1);
        ASSERT_EQ(p.size(), 1u);
        EXPECT_DOUBLE_EQ(p[0].F, 1.0);
        s.F_guess = 0.37;
        EXPECT_DOUBLE_EQ(propose(s, 1, {}, {}, 1)[0].F, 0.37);
        EXPECT_TRUE(propose(s, 1, {}, {}, 0).empty());

        // All flowing: F_ex below the smallest flowing amplitude.
        std::vector<Trial> flow{{2.0, 1, Outcome::Flowing, 1}, {1.0, 2, Outcome::Flowing, 1}, {1.0, 3, Outcome::Flowing, 1}};
        e = estimate(s, flow);
        EXPECT_FALSE(e.bracketed);
        EXPECT_TRUE(finite_estimate(e));
        EXPECT_DOUBLE_EQ(e.hi, 1.0);
        EXPECT_LT(e.F_ex, 1.0);
        p = propose(s, 1, flow, {}, 2);
        ASSERT_EQ(p.size(), 2u);
        EXPECT_LT(p[0].F, 1.0);
        EXPECT_LT(p[1].F, p[0].F);

        // All arrested: F_ex above the largest arrested amplitude.
        std::vector<Trial> arr{{0.2, 1, Outcome::Arrested, 1}, {0.4, 2, Outcome::Arrested, 1}};
        e = estimate(s, arr);
        EXPECT_FALSE(e.bracketed);
        EXPECT_TRUE(finite_estimate(e));
        EXPECT_DOUBLE_EQ(e.lo, 0.4);
        EXPECT_GT(e.F_ex, 0.4);
        p = propose(s, 1, arr, {}, 1);
        ASSERT_EQ(p.size(), 1u);
        EXPECT_GT(p[0].F, 0.4);

        // Only undecided runs: nothing known, the expansion goes on around the guess.
        std::vector<Trial> und{{0.37, 1, Outcome::Undecided, 1}, {0.37, 2, Outcome::Undecided, 1}};
        e = estimate(s, und);
        EXPECT_FALSE(e.bracketed);
        EXPECT_TRUE(finite_estimate(e));
        p = propose(s, 1, und, {}, 1);
        ASSERT_EQ(p.size(), 1u);
        EXPECT_DOUBLE_EQ(p[0].F, 0.74);

        // Runs with F <= 0 or NaN count but say nothing.
        std::vector<Trial> odd = arr;
        odd.push_back({0.0, 7, Outcome::Arrested, 1});
        odd.push_back({-1.0, 8, Outcome::Flowing, 1});
        odd.push_back({std::numeric_limits<double>::quiet_NaN(), 9, Outcome::Flowing, 1});
        e = estimate(s, odd);
        EXPECT_EQ(e.runs, 5);
        EXPECT_FALSE(e.bracketed);
        EXPECT_DOUBLE_EQ(e.lo, 0.4);
        EXPECT_TRUE(finite_estimate(e));

        // Both outcomes at a single amplitude, nothing else.
        std::vector<Trial> one_F{{0.8, 1, Outcome::Flowing, 1}, {0.8, 2, Outcome::Arrested, 1}};
        e = estimate(s, one_F);
        EXPECT_TRUE(e.bracketed);
        EXPECT_TRUE(finite_estimate(e));
        EXPECT_LE(e.lo, 0.8);
        EXPECT_GE(e.hi, 0.8);
        if (!e.done) {
            p = propose(s, 1, one_F, {}, 2);
            ASSERT_EQ(p.size(), 2u);
            for (const Proposal& q : p) EXPECT_TRUE(std::isfinite(q.F) && q.F > 0);
        }
        // Inverted data (arrested above flowing): still finite, F_ex between them.
        std::vector<Trial> inv{{0.5, 1, Outcome::Flowing, 1}, {0.6, 2, Outcome::Arrested, 1}};
        e = estimate(s, inv);
        EXPECT_TRUE(e.bracketed);
        EXPECT_TRUE(finite_estimate(e));
        EXPECT_GT(e.F_ex, 0.3);
        EXPECT_LT(e.F_ex, 1.0);
        p = propose(s, 1, inv, {}, 1);
        ASSERT_EQ(p.size(), 1u);
        EXPECT_TRUE(std::isfinite(p[0].F) && p[0].F > 0);
    }
}

// ---------------------------------------------------------------- bisection baseline

TEST(EstimatorBisection, HalvesTheClosestPairOfASharpStep) {
    EstimatorSettings s = settings_for(EstimatorMethod::Bisection);
    s.tolerance = 0.001;
    const Truth t{0.77, 0.0, 0.0};
    std::vector<Trial> trials{{0.5, 1, Outcome::Arrested, 1}, {1.0, 2, Outcome::Flowing, 1}};
    double lo = 0.5, hi = 1.0;
    for (int n = 0; n < 12; ++n) {
        const Estimate e = estimate(s, trials);
        EXPECT_DOUBLE_EQ(e.lo, lo);
        EXPECT_DOUBLE_EQ(e.hi, hi);
        EXPECT_DOUBLE_EQ(e.F_ex, (lo + hi) / 2);
        EXPECT_LE(e.lo, t.F_ex);
        EXPECT_GE(e.hi, t.F_ex);
        EXPECT_EQ(e.w, 0);
        if (e.done) break;
        const auto p = propose(s, 2, trials, {}, 1);
        ASSERT_EQ(p.size(), 1u);
        EXPECT_DOUBLE_EQ(p[0].F, (lo + hi) / 2);
        const Outcome o = run_outcome(t, p[0].F, p[0].seed);
        (o == Outcome::Flowing ? hi : lo) = p[0].F;
        trials.push_back({p[0].F, p[0].seed, o, 1});
    }
    EXPECT_LT((hi - lo) / (hi + lo), 0.001);
    // Two cores: the midpoint, then the midpoint of one of the halves.
    const auto two = propose(s, 2, {{0.5, 1, Outcome::Arrested, 1}, {1.0, 2, Outcome::Flowing, 1}}, {}, 2);
    ASSERT_EQ(two.size(), 2u);
    EXPECT_DOUBLE_EQ(two[0].F, 0.75);
    EXPECT_DOUBLE_EQ(two[1].F, 0.625);
}

// ---------------------------------------------------------------- speed

TEST(EstimatorSpeed, CallsStayFastAtTwoHundredRuns) {
    EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    s.tolerance = 0;
    const Truth t{0.25, 0.2, 0.01};  // a wide step: many distinct amplitudes, every row of the grid active
    const PointRun r = run_point(s, t, 3);
    ASSERT_EQ(r.est.runs, s.max_runs);
    const std::vector<Proposal> pending{{0.24, 1}, {0.26, 2}, {0.3, 3}, {0.2, 4}};
    // CPU time of this process (std::clock), so that other jobs on the machine do not count.
    auto ms = [](std::clock_t a, std::clock_t b) { return 1000.0 * static_cast<double>(b - a) / CLOCKS_PER_SEC; };
    double worst_est = 0, worst_prop = 0;
    for (int rep = 0; rep < 3; ++rep) {
        const std::clock_t t0 = std::clock();
        const Estimate e = estimate(s, r.trials);
        const std::clock_t t1 = std::clock();
        const auto p = propose(s, 3, std::vector<Trial>(r.trials.begin(), r.trials.end() - 10), pending, 4);
        const std::clock_t t2 = std::clock();
        EXPECT_TRUE(finite_estimate(e));
        EXPECT_EQ(p.size(), 4u);
        worst_est = std::max(worst_est, ms(t0, t1));
        worst_prop = std::max(worst_prop, ms(t1, t2));
    }
    std::printf("[ speed    ] 200 runs: estimate() %.2f ms, propose(k=4, 4 in flight) %.2f ms (CPU time)\n", worst_est, worst_prop);
#ifdef NDEBUG
    EXPECT_LT(worst_est, 50);
    EXPECT_LT(worst_prop, 50);
#endif
}

}  // namespace

// ---------------------------------------------------------------- progress (runs to go)

// The expected runs to go, replayed along simulated points: at a moment of each point's run
// (a given fraction of the way from its bracket to its stop), runs so far +
// expected_runs_to_go against the runs it really took. The rule is an extrapolation, so only
// its typical error (the median ratio) is bounded.
TEST(EstimatorProgress, ExpectedRunsToGoTrackTheRunsTakenOnSimulatedPoints) {
    struct Case {
        EstimatorMethod method;
        double tolerance, at;
    };
    for (const Case c : {Case{EstimatorMethod::Adaptive, 0.02, 0.25}, Case{EstimatorMethod::Adaptive, 0.02, 0.75},
                         Case{EstimatorMethod::Adaptive, 0.1, 0.5}, Case{EstimatorMethod::Bisection, 0.05, 0.5}}) {
        EstimatorSettings s = settings_for(c.method);
        s.tolerance = c.tolerance;
        std::vector<double> ratio;
        for (int i = 0; i < 40; ++i) {
            Truth t;
            t.F_ex = random_F_ex(3000 + i);
            t.w_rel = c.method == EstimatorMethod::Bisection ? 0 : std::exp(std::log(0.015) + uniform01(3500 + i) * std::log(0.05 / 0.015));
            const PointRun r = run_point(s, t, 91000 + i);
            ASSERT_TRUE(r.est.done);
            int first = -1;  // trials at the first bracketed estimate
            for (std::size_t n = 1; n <= r.trials.size() && first < 0; ++n)
                if (estimate(s, {r.trials.begin(), r.trials.begin() + static_cast<long>(n)}).bracketed) first = static_cast<int>(n);
            ASSERT_GT(first, 0);
            const int total = static_cast<int>(r.trials.size());
            const int at = first + static_cast<int>(c.at * (total - first));
            if (at >= total) continue;  // stopped right at the bracket: nothing to predict
            const Estimate mid = estimate(s, {r.trials.begin(), r.trials.begin() + at});
            const double to_go = expected_runs_to_go(s, mid);
            ASSERT_GE(to_go, 0) << "bracketed, so an estimate is known";
            ratio.push_back((at + to_go) / total);
        }
        std::sort(ratio.begin(), ratio.end());
        ASSERT_GE(ratio.size(), 15u);
        const double median = ratio[ratio.size() / 2], q10 = ratio[ratio.size() / 10], q90 = ratio[ratio.size() * 9 / 10];
        std::printf("[ progress ] %s, tolerance %.2f, %.0f%% of the way: predicted / taken runs, median %.2f, 10%% %.2f, "
                    "90%% %.2f (%zu points)\n",
                    c.method == EstimatorMethod::Adaptive ? "adaptive" : "bisection", c.tolerance, 100 * c.at, median, q10,
                    q90, ratio.size());
        EXPECT_GT(median, 0.75);
        EXPECT_LT(median, 1.33);
    }
}

TEST(EstimatorProgress, TheRuleAtItsEdges) {
    EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    s.tolerance = 0.02;
    s.max_runs = 200;
    Estimate e;
    e.runs = 6;
    e.flowing = 3;
    e.arrested = 3;
    EXPECT_EQ(expected_runs_to_go(s, e), -1) << "no bracket: nothing to extrapolate";
    e.bracketed = true;
    e.F_ex = 1;
    e.lo = 0.68;
    e.hi = 1.32;  // half-width 0.32 = 16 tolerances: 16^0.75 = 8 times the decided runs in all
    EXPECT_EQ(expected_runs_to_go(s, e), 42);
    e.runs = 8;
    e.undecided = 2;  // a quarter undecided: 42 decided runs more cost 56 runs
    EXPECT_EQ(expected_runs_to_go(s, e), 56);
    s.max_runs = 20;
    EXPECT_EQ(expected_runs_to_go(s, e), 12) << "capped by max_runs";
    s.max_runs = 200;
    s.cpu_budget_s = 100;
    e.cpu_s = 80;  // 10 CPU s per run: 2 more runs in the budget
    EXPECT_EQ(expected_runs_to_go(s, e), 2);
    e.done = true;
    EXPECT_EQ(expected_runs_to_go(s, e), 0);
    EstimatorSettings b = settings_for(EstimatorMethod::Bisection);
    b.tolerance = 0.01;
    Estimate eb;
    eb.bracketed = true;
    eb.runs = 5;
    eb.F_ex = 1;
    eb.lo = 0.9;
    eb.hi = 1.1;  // half-width 0.1: 10 tolerances, ceil(log2 10) = 4 halvings
    EXPECT_EQ(expected_runs_to_go(b, eb), 4);
}

// ---------------------------------------------------------------- a width prior learned across a study

namespace {

// A study with the study prior, as the daemon runs it: every point with the flat prior until it
// is bracketed with kWidthPriorPilotRuns decided runs (or done); then every point not done gets
// the prior fitted from the others' trials at that moment and goes on to its stop. flat = true:
// the same points with the flat prior all along (the same seeds, so the first runs coincide).
// only >= 0: only that point goes on past its pilot (the others' later runs do not matter to it).
std::vector<PointRun> run_study(const EstimatorSettings& s, const std::vector<Truth>& truths, std::uint64_t seed0,
                                bool flat, int only = -1) {
    std::vector<PointRun> pts(truths.size());
    auto step = [&](std::size_t j, const EstimatorSettings& sj) {
        const std::vector<Proposal> props = propose(sj, seed0 + j, pts[j].trials, {}, 1);
        for (const Proposal& p : props) {
            const Outcome o = run_outcome(truths[j], p.F, p.seed);
            pts[j].trials.push_back({p.F, p.seed, o, 1, 1e6});
        }
        ++pts[j].rounds;
        return !props.empty();
    };
    if (flat) {
        for (std::size_t j = 0; j < truths.size(); ++j)
            if (only < 0 || static_cast<int>(j) == only)
                while (step(j, s)) {
                }
    } else {
        for (std::size_t j = 0; j < truths.size(); ++j)
            for (;;) {
                const Estimate e = estimate(s, pts[j].trials);
                if (e.done || (e.bracketed && e.flowing + e.arrested >= kWidthPriorPilotRuns)) break;
                if (!step(j, s)) break;
            }
        std::vector<EstimatorSettings> sj(truths.size(), s);
        for (std::size_t j = 0; j < truths.size(); ++j) {
            std::vector<std::vector<Trial>> others;
            for (std::size_t q = 0; q < truths.size(); ++q)
                if (q != j) others.push_back(pts[q].trials);
            sj[j].w_prior = fit_width_prior(s, others);
        }
        for (std::size_t j = 0; j < truths.size(); ++j)
            if ((only < 0 || static_cast<int>(j) == only) && !estimate(s, pts[j].trials).done)
                while (step(j, sj[j])) {
                }
        for (std::size_t j = 0; j < truths.size(); ++j) pts[j].est = estimate(sj[j], pts[j].trials);
        return pts;
    }
    for (std::size_t j = 0; j < truths.size(); ++j) pts[j].est = estimate(s, pts[j].trials);
    return pts;
}

struct StudyFigures {
    double runs = 0, covered = 0, n = 0;
    void add(const PointRun& r, const Truth& t) {
        runs += r.est.runs;
        covered += r.est.lo <= t.F_ex && t.F_ex <= r.est.hi;
        n += 1;
    }
    double mean_runs() const { return runs / n; }
    double coverage() const { return covered / n; }
};

// Studies of 8 points, F_ex log-uniform in [0.1, 5], the widths given; lapse 0.005 (the model
// assumes 0.01). Returns (flat, study) figures over the points selected by `count` (all: -1).
std::pair<StudyFigures, StudyFigures> compare(const std::vector<double>& widths, int studies, std::uint64_t key,
                                              int count = -1) {
    const EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    StudyFigures flat, study;
    for (int m = 0; m < studies; ++m) {
        std::vector<Truth> truths;
        for (std::size_t j = 0; j < widths.size(); ++j) {
            Truth t;
            t.F_ex = random_F_ex(key + 97 * m + j);
            t.w_rel = widths[j];
            t.lapse = 0.005;
            truths.push_back(t);
        }
        const std::uint64_t seed0 = 0x51u * (key + m) + 1;
        const auto a = run_study(s, truths, seed0, true, count);
        const auto b = run_study(s, truths, seed0, false, count);
        for (std::size_t j = 0; j < truths.size(); ++j) {
            if (count >= 0 && static_cast<int>(j) != count) continue;
            EXPECT_TRUE(a[j].est.done && b[j].est.done);
            flat.add(a[j], truths[j]);
            study.add(b[j], truths[j]);
        }
    }
    return {flat, study};
}

}  // namespace

TEST(EstimatorWidthPrior, AFlatMixtureIsTheFlatPrior) {
    // flat_weight 1: the mixture is the uniform prior, whatever its normal; the posterior must be
    // the flat one (to rounding), through the prior's own code path.
    EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    const PointRun r = run_point(s, Truth{1.7, 0.03, 0.005}, 4242);
    EstimatorSettings m = s;
    m.w_prior = {false, std::log(0.2), 0.3, 1.0};
    const Estimate a = estimate(s, r.trials), b = estimate(m, r.trials);
    EXPECT_NEAR(a.F_ex, b.F_ex, 1e-9 * a.F_ex);
    EXPECT_NEAR(a.lo, b.lo, 1e-9 * a.F_ex);
    EXPECT_NEAR(a.hi, b.hi, 1e-9 * a.F_ex);
    EXPECT_NEAR(a.w_rel, b.w_rel, 1e-9);
    // A narrow prior at the wrong width (no flat share) moves the width's posterior towards it.
    m.w_prior = {false, std::log(0.2), 0.05, 0.0};
    EXPECT_GT(estimate(m, r.trials).w_rel, 0.1);
    m.w_prior = {false, std::log(0.01), 0.05, 0.0};
    EXPECT_LT(estimate(m, r.trials).w_rel, 0.013);
}

TEST(EstimatorWidthPrior, TheFitFindsTheCommonWidthAndWidensForMixedOnes) {
    EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    s.tolerance = 0.05;  // points of 15-60 runs: enough to see their widths
    for (double w : {0.015, 0.03, 0.06}) {
        std::vector<std::vector<Trial>> pts;
        for (int j = 0; j < 12; ++j) pts.push_back(run_point(s, Truth{random_F_ex(300 + j), w, 0.005}, 900 + j).trials);
        const WidthPrior p = fit_width_prior(s, pts);
        SCOPED_TRACE(testing::Message() << "true w_rel " << w << ": prior median " << std::exp(p.ln_mean) << " sd "
                                        << p.ln_sd);
        EXPECT_FALSE(p.flat);
        EXPECT_EQ(p.points, 12);
        // Within a factor 2 of the truth (points of 15-60 runs look a little sharper than they
        // are: the fit comes out 1.6 times low at 0.03 and 0.06).
        EXPECT_LT(std::abs(p.ln_mean - std::log(w)), std::log(2.0));
        EXPECT_GE(p.ln_sd, kWidthPriorMinSd);
        EXPECT_LT(p.ln_sd, 1.5 * kWidthPriorMinSd);
        // The order of the points does not matter.
        std::reverse(pts.begin(), pts.end());
        const WidthPrior q = fit_width_prior(s, pts);
        EXPECT_EQ(q.ln_mean, p.ln_mean);
        EXPECT_EQ(q.ln_sd, p.ln_sd);
    }
    // Widths 0.01 and 0.3 (a factor 30, ln 30 = 3.4: an sd of 1.7 in ln s): the fitted spread
    // must be wider than the floor.
    std::vector<std::vector<Trial>> pts;
    for (int j = 0; j < 12; ++j)
        pts.push_back(run_point(s, Truth{random_F_ex(700 + j), j % 2 ? 0.3 : 0.01, 0.005}, 1900 + j).trials);
    const WidthPrior mixed = fit_width_prior(s, pts);
    EXPECT_GT(mixed.ln_sd, 1.3 * kWidthPriorMinSd) << "median " << std::exp(mixed.ln_mean);
    // Nothing bracketed: the flat prior.
    EXPECT_TRUE(fit_width_prior(s, {{}, {{1.0, 5, Outcome::Flowing, 1}}}).flat);
}

TEST(EstimatorWidthPrior, FewerRunsAtTheSameCoverageForACommonWidth) {
    // 20 studies of 8 points (160 points) per width; the figures are in orchestrator/measure/README.md.
    for (double w : {0.01, 0.03}) {
        const auto [flat, study] = compare(std::vector<double>(8, w), 20, w < 0.02 ? 11000 : 21000);
        std::printf("[ w_prior ] w_rel %.2f: flat %.1f runs, coverage %.3f; study %.1f runs, coverage %.3f (%g points)\n",
                    w, flat.mean_runs(), flat.coverage(), study.mean_runs(), study.coverage(), study.n);
        EXPECT_GE(study.coverage(), 0.92) << "w_rel " << w;
        EXPECT_LT(study.mean_runs(), flat.mean_runs()) << "w_rel " << w;
    }
}

TEST(EstimatorWidthPrior, MixedWidthsAcrossTheStudyKeepTheirCoverage) {
    // 8 widths from 0.01 to 0.05 (log-spaced) in each of 15 studies (120 points).
    std::vector<double> widths;
    for (int j = 0; j < 8; ++j) widths.push_back(0.01 * std::pow(5.0, j / 7.0));
    const auto [flat, study] = compare(widths, 15, 41000);
    std::printf("[ w_prior ] mixed w_rel 0.01-0.05: flat %.1f runs, coverage %.3f; study %.1f runs, coverage %.3f (%g points)\n",
                flat.mean_runs(), flat.coverage(), study.mean_runs(), study.coverage(), study.n);
    EXPECT_GE(study.coverage(), 0.9);
    EXPECT_LT(study.mean_runs(), flat.mean_runs());
}

TEST(EstimatorWidthPrior, APointFiveTimesWiderThanTheOthersKeepsItsCoverage) {
    // 7 points at w_rel 0.01 and one at 0.05 (the last), 100 studies: the odd point's coverage.
    std::vector<double> widths(8, 0.01);
    widths.back() = 0.05;
    const auto [flat, study] = compare(widths, 100, 31000, 7);
    std::printf("[ w_prior ] odd point w_rel 0.05 among 0.01: flat %.1f runs, coverage %.3f; study %.1f runs, coverage %.3f (%g points)\n",
                flat.mean_runs(), flat.coverage(), study.mean_runs(), study.coverage(), study.n);
    // The measured cost (orchestrator/measure/README.md): 0.88 against the flat prior's 0.93; a
    // tighter prior (floor 0.5, flat share 0.1) gave 0.76.
    EXPECT_GE(flat.coverage(), 0.9);
    EXPECT_GE(study.coverage(), 0.85);
    EXPECT_LT(study.mean_runs(), flat.mean_runs());
}

// ---------------------------------------------------------------- a location prior from the study

namespace {

// A synthetic section (a): F_ex L = c0 + c1 / L at L = 10, 15, 20, 30, 40, 50, 60 (c0 in
// [11, 14], c1 in [-15, 15]: F_ex L moves by up to 10% between L = 10 and 60, as a finite-size
// effect could), steps of w_rel 0.02 (section (a) measured 1.2-3.4%), lapse 0.005.
const double kSectionL[] = {10, 15, 20, 30, 40, 50, 60};
constexpr int kSectionPilots = 2;  // the cheapest points, L = 10 and 15, start flat

std::vector<Truth> section_truths(std::uint64_t key, double w_rel = 0.02) {
    const double c0 = 11 + 3 * uniform01(key), c1 = -15 + 30 * uniform01(key ^ 0x77);
    std::vector<Truth> out;
    for (double L : kSectionL) {
        Truth t;
        t.F_ex = (c0 + c1 / L) / L;
        t.w_rel = w_rel;
        t.lapse = 0.005;
        out.push_back(t);
    }
    return out;
}

// As a study spec's protocol would: tolerance 3%, the first guess F_guess_L / L with the
// default F_guess_L = 10.
EstimatorSettings section_settings(double L) {
    EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    s.tolerance = 0.03;
    s.F_guess = 10 / L;
    return s;
}

FitPoint fit_point(std::size_t j, const Estimate& e) {
    FitPoint p;
    p.id = static_cast<std::int64_t>(j) + 1;
    p.L = kSectionL[j];
    p.h = 5;
    p.E_cb = 0.375;
    p.s_cb = 0.0625;
    p.H = 7.5;
    p.F_ex = e.F_ex;
    p.lo = e.lo;
    p.hi = e.hi;
    return p;
}

struct SectionFigures {
    double runs = 0, covered = 0, n = 0, predicted = 0, pred_err = 0;
    double far = 0;  // runs at 1.5 F_ex or more, or at F_ex / 1.5 or less
    void add(const PointRun& r, const Truth& t) {
        runs += r.est.runs;
        covered += r.est.lo <= t.F_ex && t.F_ex <= r.est.hi;
        n += 1;
        for (const Trial& q : r.trials) far += std::abs(std::log(q.F / t.F_ex)) >= std::log(1.5);
    }
    double mean_far() const { return far / n; }
    double mean_runs() const { return runs / n; }
    double coverage() const { return covered / n; }
};

// One study of the section, k runs a round: the pilots flat; then each other point flat
// (prior = false) or from the prediction of the pilots' fit (predict_F_ex) with the pilots'
// median width, that prediction moved by the factor (1 + error) when error != 0 (a wrong prior
// claiming the same precision). Figures over the points after the pilots.
void run_section(const std::vector<Truth>& truths, std::uint64_t seed0, bool prior, double error, int k,
                 SectionFigures& f, double F_guess_L = 10) {
    std::vector<PointRun> pilots;
    std::vector<FitPoint> known;
    std::vector<double> widths;
    for (int j = 0; j < kSectionPilots; ++j) {
        pilots.push_back(run_point(section_settings(kSectionL[j]), truths[j], seed0 + j, k));
        known.push_back(fit_point(j, pilots.back().est));
        widths.push_back(pilots.back().est.w_rel);
    }
    std::sort(widths.begin(), widths.end());
    for (std::size_t j = kSectionPilots; j < truths.size(); ++j) {
        EstimatorSettings s = section_settings(kSectionL[j]);
        s.F_guess = F_guess_L / kSectionL[j];
        if (prior) {
            FitPoint at = fit_point(j, Estimate{});
            const FexPrediction pr = predict_F_ex(known, at);
            EXPECT_TRUE(pr.ok) << pr.why;
            EXPECT_EQ(pr.model, "finite_size:1/L");
            s.location = {true, pr.F_ex * (1 + error), pr.ln_sd, widths[widths.size() / 2], kSectionPilots};
            f.predicted += 1;
            f.pred_err += std::abs(std::log(pr.F_ex / truths[j].F_ex));
        }
        const PointRun r = run_point(s, truths[j], seed0 + j, k);
        EXPECT_TRUE(r.est.done);
        f.add(r, truths[j]);
    }
}

}  // namespace

TEST(EstimatorLocationPrior, TheLadderStartsAtThePredictionAndWidensOutside) {
    EstimatorSettings s = settings_for(EstimatorMethod::Adaptive);
    s.F_guess = 0.5;  // ignored once a prediction is given
    s.location = {true, 1.3, 0.02, 0.01, 2};
    // h = max(2 x 0.02, 2 x 0.01) = 0.04: the first runs at the prediction and one rung either side.
    const double h = 0.04;
    auto p = propose(s, 1, {}, {}, 3);
    ASSERT_EQ(p.size(), 3u);
    EXPECT_DOUBLE_EQ(p[0].F, 1.3);
    EXPECT_NEAR(p[1].F, 1.3 * std::exp(h), 1e-12);
    EXPECT_NEAR(p[2].F, 1.3 * std::exp(-h), 1e-12);
    // Everything flowed down to the first rung below: the rungs below go 2h, 4h, 8h from the
    // prediction (each step as long as the distance covered), so a step 20% below is reached in
    // three more runs.
    std::vector<Trial> flowing{{1.3, 11, Outcome::Flowing, 1}, {1.3 * std::exp(-h), 12, Outcome::Flowing, 1}};
    p = propose(s, 1, flowing, {}, 3);
    ASSERT_EQ(p.size(), 3u);
    EXPECT_NEAR(p[0].F, 1.3 * std::exp(-2 * h), 1e-12);
    EXPECT_NEAR(p[1].F, 1.3 * std::exp(-4 * h), 1e-12);
    EXPECT_NEAR(p[2].F, 1.3 * std::exp(-8 * h), 1e-12);
    // The unbracketed estimate names the next rung.
    EXPECT_NEAR(estimate(s, flowing).F_ex, 1.3 * std::exp(-2 * h), 1e-12);
    // Far off, the steps stop growing at bracket_factor.
    std::vector<Trial> arrested{{1.3 * std::exp(3.0), 13, Outcome::Arrested, 1}};
    p = propose(s, 1, arrested, {}, 1);
    ASSERT_EQ(p.size(), 1u);
    EXPECT_GT(p[0].F, 1.3 * std::exp(3.0));
    EXPECT_LE(p[0].F, 1.3 * std::exp(3.0) * 2 * (1 + 1e-12));
    // The floor: a precise prediction still brackets two step widths either side.
    s.location = {true, 1.3, 0.001, 0.03, 2};
    p = propose(s, 1, {}, {}, 2);
    EXPECT_NEAR(p[1].F, 1.3 * std::exp(0.06), 1e-12);
    // Without a prediction: today's bracket from F_guess.
    s.location = LocationPrior{};
    p = propose(s, 1, {}, {}, 2);
    EXPECT_DOUBLE_EQ(p[0].F, 0.5);
    EXPECT_DOUBLE_EQ(p[1].F, 1.0);
}

TEST(EstimatorLocationPrior, PredictionFromTheSectionSavesRunsAtTheSameCoverage) {
    // 30 synthetic studies of section (a), 5 points each after the two pilots (150 points).
    for (int k : {1, 2}) {
        SectionFigures flat, study, guessed;
        for (int m = 0; m < 30; ++m) {
            const std::vector<Truth> truths = section_truths(61000 + m);
            const std::uint64_t seed0 = 0x1234u * (m + 1) + 7;
            run_section(truths, seed0, false, 0, k, flat);
            run_section(truths, seed0, true, 0, k, study);
            // The flat start from a guess as good on average as a user's who knew F_ex L ~ 12.5.
            run_section(truths, seed0, false, 0, k, guessed, 12.5);
        }
        std::printf("[ location ] batch %d: flat from F_guess_L 12.5 (the section's mean): %.2f runs (%.2f far off), "
                    "coverage %.3f\n",
                    k, guessed.mean_runs(), guessed.mean_far(), guessed.coverage());
        std::printf("[ location ] batch %d: flat %.2f runs (%.2f at 1.5x F_ex or more off), coverage %.3f; study prior "
                    "%.2f runs (%+.0f%%; %.2f far off), coverage %.3f; mean |ln(prediction / F_ex)| %.4f (%g points)\n",
                    k, flat.mean_runs(), flat.mean_far(), flat.coverage(), study.mean_runs(),
                    100 * (study.mean_runs() / flat.mean_runs() - 1), study.mean_far(), study.coverage(),
                    study.pred_err / study.predicted, study.n);
        // The measured saving is 13-16% (docs/journal.md, 2026-12-23); asserted: a saving, no
        // run far off, the coverage of the flat start.
        EXPECT_LT(study.mean_runs(), 0.95 * flat.mean_runs()) << "batch " << k;
        EXPECT_LT(study.mean_far(), 0.5 * flat.mean_far()) << "batch " << k;
        EXPECT_GE(study.coverage(), 0.9) << "batch " << k;
    }
}

TEST(EstimatorLocationPrior, AWrongPredictionIsStillFoundAndCovered) {
    // The same studies with the prediction moved 10% and 20% either way, its claimed error kept.
    auto studies = [](double error) {
        SectionFigures f;
        for (int m = 0; m < 30; ++m) run_section(section_truths(61000 + m), 0x1234u * (m + 1) + 7, true, error, 2, f);
        return f;
    };
    const SectionFigures right = studies(0);
    for (double error : {-0.2, -0.1, 0.1, 0.2}) {
        const SectionFigures wrong = studies(error);
        std::printf("[ location ] prediction off by %+.0f%%: %.2f runs (right: %.2f, %+.2f; %.2f far off), coverage %.3f "
                    "(right: %.3f)\n",
                    100 * error, wrong.mean_runs(), right.mean_runs(), wrong.mean_runs() - right.mean_runs(),
                    wrong.mean_far(), wrong.coverage(), right.coverage());
        // Found (every point done on its tolerance, checked in run_section) and covered as
        // often; the extra cost is a few runs (measured: +0.4 to +2.7).
        EXPECT_GE(wrong.coverage(), 0.9) << "error " << error;
        EXPECT_LT(wrong.mean_runs(), right.mean_runs() + 6) << "error " << error;
    }
}
