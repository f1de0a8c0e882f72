// F_ex against observation time (orchestrator/measure/horizons.hpp) on synthetic runs whose
// answers are computed by hand below: the censoring rule, the late arrests, the chance of a
// verdict per doubling, the survival curves. Bisection is used where an F_ex is checked: its
// estimate is the midpoint of the closest pair of amplitudes that ended differently, which a
// reader can work out from the table.
#include <gtest/gtest.h>

#include <vector>

#include "orchestrator/measure/horizons.hpp"

namespace wetsweep {
namespace {

RunFate fate(double F, Outcome o, double t_decided, double horizon) {
    RunFate r;
    r.F = F;
    r.seed = static_cast<std::uint64_t>(F * 1000 + t_decided);
    r.outcome = o;
    r.t_decided = o == Outcome::Undecided ? 0 : t_decided;
    r.horizon = horizon;
    r.t_end = o == Outcome::Undecided ? horizon : t_decided;
    r.events = 1000 * r.t_end;
    return r;
}

// t_max = 100, continued to 200 and 400:
//   F    fate                 horizon   at T = 100   200        400
//   1.0  arrested at 30        100      arrested     arrested   arrested
//   1.0  arrested at 60        100      arrested     arrested   arrested
//   1.0  undecided             100      undecided    censored   censored
//   1.2  arrested at 150       200      undecided    arrested   arrested
//   1.3  undecided             200      undecided    undecided  censored
//   1.4  undecided             100      undecided    censored   censored
//   1.6  flowing at 350        400      undecided    undecided  flowing
//   2.0  flowing at 20         100      flowing      flowing    flowing
std::vector<RunFate> table() {
    return {fate(1.0, Outcome::Arrested, 30, 100),  fate(1.0, Outcome::Arrested, 60, 100),
            fate(1.0, Outcome::Undecided, 0, 100),  fate(1.2, Outcome::Arrested, 150, 200),
            fate(1.3, Outcome::Undecided, 0, 200),  fate(1.4, Outcome::Undecided, 0, 100),
            fate(1.6, Outcome::Flowing, 350, 400),  fate(2.0, Outcome::Flowing, 20, 100)};
}

TEST(Horizons, FatesAtEachHorizonCensorRunsNotWatchedThatLong) {
    const std::vector<RunFate> runs = table();
    const FateAt want[8][3] = {
        {FateAt::Arrested, FateAt::Arrested, FateAt::Arrested},   {FateAt::Arrested, FateAt::Arrested, FateAt::Arrested},
        {FateAt::Undecided, FateAt::Censored, FateAt::Censored},  {FateAt::Undecided, FateAt::Arrested, FateAt::Arrested},
        {FateAt::Undecided, FateAt::Undecided, FateAt::Censored}, {FateAt::Undecided, FateAt::Censored, FateAt::Censored},
        {FateAt::Undecided, FateAt::Undecided, FateAt::Flowing},  {FateAt::Flowing, FateAt::Flowing, FateAt::Flowing}};
    const double T[3] = {100, 200, 400};
    for (std::size_t i = 0; i < runs.size(); ++i)
        for (int k = 0; k < 3; ++k) EXPECT_EQ(fate_at(runs[i], T[k]), want[i][k]) << "run " << i << " at T = " << T[k];
    EXPECT_EQ(report_horizons(100, 400), (std::vector<double>{100, 200, 400}));
    EXPECT_EQ(report_horizons(100, 100), (std::vector<double>{100}));  // no continuation: t_max only
    EXPECT_EQ(report_horizons(100, 300), (std::vector<double>{100, 200, 300}));
    EXPECT_EQ(report_horizons(100, 1000), (std::vector<double>{100, 200, 400}));
}

TEST(Horizons, FexAtEachHorizonFromTheFatesThenWithCensoredRunsLeftOut) {
    EstimatorSettings s;
    s.method = EstimatorMethod::Bisection;
    const std::vector<HorizonEstimate> h = fex_by_horizon(s, table(), {100, 200, 400});
    ASSERT_EQ(h.size(), 3u);
    // T = 100: decided 1.0 (arrested) and 2.0 (flowing): the pair (1.0, 2.0).
    EXPECT_DOUBLE_EQ(h[0].e.F_ex, 1.5);
    EXPECT_DOUBLE_EQ(h[0].e.lo, 1.0);
    EXPECT_DOUBLE_EQ(h[0].e.hi, 2.0);
    EXPECT_EQ(h[0].e.arrested, 2);
    EXPECT_EQ(h[0].e.flowing, 1);
    EXPECT_EQ(h[0].e.undecided, 5);
    EXPECT_EQ(h[0].censored, 0);
    // T = 200: 1.2 arrested by now: the pair (1.2, 2.0). Had the censored 1.4 been counted as
    // arrested, the pair would be (1.4, 2.0) and F_ex 1.7.
    EXPECT_DOUBLE_EQ(h[1].e.F_ex, 1.6);
    EXPECT_DOUBLE_EQ(h[1].e.lo, 1.2);
    EXPECT_DOUBLE_EQ(h[1].e.hi, 2.0);
    EXPECT_EQ(h[1].e.undecided, 2);
    EXPECT_EQ(h[1].censored, 2);
    EXPECT_EQ(h[1].e.runs, 6);
    // T = 400: 1.6 flowing: the pair (1.2, 1.6); three runs censored (1.0, 1.3, 1.4). Counting
    // them as arrested would give (1.4, 1.6) and 1.5.
    EXPECT_DOUBLE_EQ(h[2].e.F_ex, 1.4);
    EXPECT_DOUBLE_EQ(h[2].e.lo, 1.2);
    EXPECT_DOUBLE_EQ(h[2].e.hi, 1.6);
    EXPECT_EQ(h[2].e.undecided, 0);
    EXPECT_EQ(h[2].censored, 3);
    EXPECT_EQ(h[2].e.flowing + h[2].e.arrested, 5);
}

TEST(Horizons, LateArrestsCountOnlyRunsWatchedThroughBothHorizonsNearFex) {
    // Near F_ex = 1.4 within 20%: 1.2, 1.3, 1.4, 1.6 (1.0 and 2.0 are farther).
    // 100 -> 200: 1.2 (arrested by 200), 1.3, 1.6 not arrested at 100 and watched through 200;
    // 1.4 is censored at 200.
    const LateArrests a = late_arrests(table(), 1.4, 0.2, 100, 200);
    EXPECT_EQ(a.not_arrested, 3);
    EXPECT_EQ(a.arrested, 1);
    // 200 -> 400: 1.6 only (1.2 was arrested by 200, 1.3 is censored at 400); it flows.
    const LateArrests b = late_arrests(table(), 1.4, 0.2, 200, 400);
    EXPECT_EQ(b.not_arrested, 1);
    EXPECT_EQ(b.arrested, 0);
}

TEST(Horizons, ChanceOfAVerdictPerDoublingIsLearnedFromTheRuns) {
    // Doublings (50, 100], (100, 200], (200, 400] a run is watched through, while it is
    // undecided at their start: arrested at 60: 1 (decided); undecided to 100 (two runs): 1
    // each; arrested at 150: 2 (decided in the second); undecided to 200: 2; flowing at 350: 3
    // (decided in the third). Runs decided by t = 50 count in none. n = 10, d = 3:
    // (3 + 1) / (10 + 2) = 1/3.
    EXPECT_DOUBLE_EQ(doubling_decide_probability(table(), 100), 1.0 / 3.0);
    EXPECT_DOUBLE_EQ(doubling_decide_probability({}, 100), 0.5) << "the prior alone";
    EXPECT_DOUBLE_EQ(decide_probability(0.3, 100, 200), 0.3);
    EXPECT_NEAR(decide_probability(0.3, 100, 400), 1 - 0.7 * 0.7, 1e-12);
    EXPECT_EQ(decide_probability(0.3, 200, 200), 0);
}

TEST(Horizons, SurvivalIsKaplanMeierOverArrestCalls) {
    const std::vector<SurvivalCurve> c = survival_curves(table());
    ASSERT_EQ(c.size(), 6u);  // amplitudes 1.0, 1.2, 1.3, 1.4, 1.6, 2.0
    // F = 1.0: arrests at 30 (3 at risk: S = 2/3) and 60 (2 at risk: S = 1/3); the undecided
    // run leaves at its horizon 100, where the curve ends.
    EXPECT_EQ(c[0].F, 1.0);
    EXPECT_EQ(c[0].runs, 3);
    EXPECT_EQ(c[0].t, (std::vector<double>{0, 30, 30, 60, 60, 100}));
    ASSERT_EQ(c[0].S.size(), 6u);
    EXPECT_DOUBLE_EQ(c[0].S[2], 2.0 / 3.0);
    EXPECT_DOUBLE_EQ(c[0].S[4], 1.0 / 3.0);
    EXPECT_DOUBLE_EQ(c[0].S[5], 1.0 / 3.0);
    // F = 1.6: called flowing at 350, never arrested: 1 to its horizon.
    EXPECT_EQ(c[4].t, (std::vector<double>{0, 400}));
    EXPECT_EQ(c[4].S, (std::vector<double>{1, 1}));
    // F = 1.2: arrested at 150.
    EXPECT_EQ(c[1].S.back(), 0);
    // The runs at risk beside each point, and the censoring marks where undecided runs left.
    EXPECT_EQ(c[0].at_risk, (std::vector<int>{3, 3, 2, 2, 1, 0}));
    EXPECT_EQ(c[0].censored_t, (std::vector<double>{100}));
    ASSERT_EQ(c[0].censored_S.size(), 1u);
    EXPECT_DOUBLE_EQ(c[0].censored_S[0], 1.0 / 3.0);
    EXPECT_EQ(c[1].at_risk, (std::vector<int>{1, 1, 0, 0}));
    EXPECT_TRUE(c[1].censored_t.empty());
    EXPECT_EQ(c[2].at_risk, (std::vector<int>{1, 0}));  // F = 1.3: undecided to 200, censored there
    EXPECT_EQ(c[2].censored_t, (std::vector<double>{200}));
    EXPECT_EQ(c[2].censored_S, (std::vector<double>{1}));
    EXPECT_EQ(c[4].at_risk, (std::vector<int>{1, 1})) << "a flowing call never leaves the count";
    EXPECT_TRUE(c[4].censored_t.empty());
}

TEST(Horizons, SurvivalCensoringBeforeAnArrestShrinksItsDenominator) {
    // One amplitude: arrested at 50, undecided to 100, arrested at 150, flowing at 20 (watched
    // to 200). At 50: 4 at risk, S = 3/4. At 100 the undecided run leaves (S stays 3/4). At
    // 150: 2 at risk (the arrest and the flowing run), S = 3/4 * 1/2 = 3/8 (a censored run
    // counted as arrested would give 1/2 at 100; one counted at risk throughout, 1/2 at 150).
    const std::vector<SurvivalCurve> c =
        survival_curves({fate(1.0, Outcome::Arrested, 50, 100), fate(1.0, Outcome::Undecided, 0, 100),
                         fate(1.0, Outcome::Arrested, 150, 200), fate(1.0, Outcome::Flowing, 20, 200)});
    ASSERT_EQ(c.size(), 1u);
    EXPECT_EQ(c[0].runs, 4);
    EXPECT_EQ(c[0].t, (std::vector<double>{0, 50, 50, 150, 150, 200}));
    ASSERT_EQ(c[0].S.size(), 6u);
    EXPECT_DOUBLE_EQ(c[0].S[2], 0.75);
    EXPECT_DOUBLE_EQ(c[0].S[4], 0.375);
    EXPECT_EQ(c[0].at_risk, (std::vector<int>{4, 4, 3, 2, 1, 1}));
    EXPECT_EQ(c[0].censored_t, (std::vector<double>{100}));
    EXPECT_EQ(c[0].censored_S, (std::vector<double>{0.75}));
}

}  // namespace
}  // namespace wetsweep

namespace wetsweep {
namespace {

// A bracketed point with an undecided run at its centre: a continuation that is sure to decide
// and costs next to nothing must take a slot; one that can never decide must not; new runs get
// the seeds propose would give.
TEST(PlanRound, AContinuationTakesASlotOnlyWhenItIsTheCheaperInformation) {
    EstimatorSettings s;
    std::vector<Trial> trials;
    const double F[] = {0.8, 0.9, 0.95, 1.05, 1.1, 1.2};
    for (int i = 0; i < 6; ++i)
        trials.push_back({F[i], static_cast<std::uint64_t>(i + 1), F[i] < 1 ? Outcome::Arrested : Outcome::Flowing, 1,
                          1e6});
    trials.push_back({1.0, 99, Outcome::Undecided, 1, 1e6});
    const RoundPlan cheap = plan_round(s, 7, trials, {{1.0, 1.0, 1e3}}, 2);
    ASSERT_EQ(cheap.continued.size(), 1u);
    EXPECT_EQ(cheap.continued[0], 0);
    EXPECT_EQ(cheap.new_runs.size(), 1u);
    const RoundPlan never = plan_round(s, 7, trials, {{1.0, 0.0, 1e3}}, 2);
    EXPECT_TRUE(never.continued.empty());
    ASSERT_EQ(never.new_runs.size(), 2u);
    const std::vector<Proposal> p = propose(s, 7, trials, {}, 2);
    EXPECT_EQ(never.new_runs[0].F, p[0].F);
    EXPECT_EQ(never.new_runs[0].seed, p[0].seed);
    EXPECT_EQ(never.new_runs[1].seed, p[1].seed);
    // Dear (a million times a new run's cost for the same chance): a new run wins.
    const RoundPlan dear = plan_round(s, 7, trials, {{1.0, 0.5, 1e12}}, 2);
    EXPECT_TRUE(dear.continued.empty());
    // Nothing decided at all: the runs in hand go on first.
    const std::vector<Trial> none = {{1.0, 1, Outcome::Undecided, 1, 1e6}, {2.0, 2, Outcome::Undecided, 1, 1e6}};
    const RoundPlan first = plan_round(s, 7, none, {{1.0, 0.3, 1e6}, {2.0, 0.3, 1e6}}, 2);
    EXPECT_EQ(first.continued, (std::vector<int>{0, 1}));
    EXPECT_TRUE(first.new_runs.empty());
}

}  // namespace
}  // namespace wetsweep
