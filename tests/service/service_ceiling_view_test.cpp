// Ceiling hits after the hot start per run and per point (orchestrator/views/ceiling_view.hpp),
// on hand-made rows: every count below is worked out by hand from the series written here.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "orchestrator/views/ceiling_view.hpp"
#include "orchestrator/views/json_views.hpp"

namespace wetsweep {
namespace {

using nlohmann::json;

// t = 0, 0.5, ..., 5 (sample_dt 0.5) and the hits of each interval.
const std::vector<double> kT = {0, 0.5, 1, 1.5, 2, 2.5, 3, 3.5, 4, 4.5, 5};
const std::vector<std::uint64_t> kHits = {9, 5, 0, 2, 0, 0, 3, 1, 0, 0, 4};

TEST(CeilingView, CountsTheHitsAfterTheHotStartAndWhileJudged) {
    // settled at t = 1: the samples after it hold 2 (1.5), 3 (3), 1 (3.5), 4 (5); judged to 3.5
    const CeilingCount c = count_ceiling_hits(kT, kHits, 1.0, 3.5);
    EXPECT_EQ(c.hits_after_settling, 10u);
    EXPECT_EQ(c.t_first_hit, 1.5);
    EXPECT_EQ(c.hits_while_judged, 6u);
    // the sample at t_judged counts (its hits lie before it), the one after does not
    EXPECT_EQ(count_ceiling_hits(kT, kHits, 1.0, 3.0).hits_while_judged, 5u);
    EXPECT_EQ(count_ceiling_hits(kT, kHits, 1.0, 1.0).hits_while_judged, 0u);
    // settled at t = 3.5: only 4 hits after it, at t = 5, after the decision at 4
    const CeilingCount late = count_ceiling_hits(kT, kHits, 3.5, 4.0);
    EXPECT_EQ(late.hits_after_settling, 4u);
    EXPECT_EQ(late.t_first_hit, 5.0);
    EXPECT_EQ(late.hits_while_judged, 0u);
    // a hot start that never ended: nothing counts
    const CeilingCount hot = count_ceiling_hits(kT, kHits, std::nan(""), 5.0);
    EXPECT_EQ(hot.hits_after_settling, 0u);
    EXPECT_TRUE(std::isnan(hot.t_first_hit));
}

RunRow run(double F, const std::string& outcome, double t_decided, double t_first_hit, bool with_series = false) {
    RunRow r;
    r.status = RunStatus::Done;
    r.F = F;
    r.outcome = parse_outcome(outcome);
    r.t_decided = t_decided;
    r.t_end = outcome == "undecided" ? 300 : t_decided;
    json ceiling = {{"t_settled", 1.0}, {"hits_after_settling", 10}, {"hits_hot_start", 14}};
    ceiling["t_first_hit"] = std::isnan(t_first_hit) ? json(nullptr) : json(t_first_hit);
    r.summary_json = json{{"ceiling", ceiling}, {"C_f", 0.5}}.dump();
    if (with_series) r.series_json = json{{"t", kT}, {"E_y", kT}, {"ceiling_hits", kHits}}.dump();
    return r;
}

TEST(CeilingView, RunTouchedWhileJudgedWhenItsFirstHitComesByTheDecision) {
    const RunCeiling a = run_ceiling(run(1.0, "arrested", 3.5, 1.5, true));
    EXPECT_TRUE(a.known);
    EXPECT_EQ(a.t_settled, 1.0);
    EXPECT_EQ(a.t_judged, 3.5);
    EXPECT_TRUE(a.touched_while_judged);
    EXPECT_EQ(a.hits_while_judged, 6);  // from the series, as above
    EXPECT_EQ(run_ceiling(run(1.0, "arrested", 3.5, 1.5)).hits_while_judged, -1);  // no series loaded
    EXPECT_TRUE(std::isnan(a.hit_rate));  // no particle number in the row
    // 10 hits after t_settled = 1 to t_end = 11 among 100 particles: 10 / (100 x 10)
    RunRow rated = run(1.0, "flowing", 11, 2);
    rated.scene_json = R"({"L": 6, "N": 100, "F": 1})";
    EXPECT_DOUBLE_EQ(run_ceiling(rated).hit_rate, 0.01);
    // a scene file with h instead of N (as the daemon writes it): L = 10, h = 3 gives N = 733
    rated.scene_json = R"({"L": 10, "h": 3, "F": 1})";
    EXPECT_DOUBLE_EQ(run_ceiling(rated).hit_rate, 10.0 / (733 * 10));
    EXPECT_TRUE(run_ceiling(run(1.0, "flowing", 1.5, 1.5)).touched_while_judged);  // the same sample
    EXPECT_FALSE(run_ceiling(run(1.0, "flowing", 1.0, 1.5)).touched_while_judged);
    EXPECT_FALSE(run_ceiling(run(1.0, "flowing", 40, std::nan(""))).touched_while_judged);
    // undecided: judged to t_end (300)
    EXPECT_EQ(run_ceiling(run(1.0, "undecided", 0, 250)).t_judged, 300.0);
    EXPECT_TRUE(run_ceiling(run(1.0, "undecided", 0, 250)).touched_while_judged);
    // no record: runs before it existed, runs not done
    RunRow old = run(1.0, "flowing", 40, 2);
    old.summary_json = R"({"C_f": 0.5})";
    EXPECT_FALSE(run_ceiling(old).known);
    EXPECT_TRUE(api_detail::run_ceiling_view(old).is_null());
    RunRow queued = run(1.0, "flowing", 40, 2);
    queued.status = RunStatus::Queued;
    EXPECT_FALSE(run_ceiling(queued).known);
    RunRow damaged = run(1.0, "flowing", 40, 2);
    damaged.summary_json = "{not json";
    EXPECT_FALSE(run_ceiling(damaged).known);
}

TEST(CeilingView, PointFlagsRunsNearFExThatTouched) {
    const double nan = std::nan("");
    // F_ex = 0.95 from the arrested run at 0.9 and the flowing run at 1.0; interval [0.92, 0.98]
    // holds no run, so the runs near F_ex are those two.
    std::vector<RunRow> runs = {run(0.8, "arrested", 60, nan), run(0.9, "arrested", 80, 10),
                                run(1.0, "flowing", 50, 20),   run(1.1, "flowing", 40, nan),
                                run(1.5, "flowing", 30, 5)};
    PointCeiling p = point_ceiling(runs, 0.95, 0.92, 0.98);
    EXPECT_EQ(p.runs_known, 5);
    EXPECT_EQ(p.runs_touched, 3);
    EXPECT_EQ(p.runs_near, 2);
    EXPECT_EQ(p.runs_near_touched, 2);
    EXPECT_EQ(p.flag, CeilingFlag::NearFEx);
    EXPECT_NE(point_ceiling_note(p).find("not measuring the model's F_ex"), std::string::npos);
    // a wider interval [0.85, 1.05] takes the same two; [0.75, 1.2] adds 0.8 and 1.1
    EXPECT_EQ(point_ceiling(runs, 0.95, 0.75, 1.2).runs_near, 4);
    // the two near F_ex did not touch (their first hits come after their decisions): only the
    // run at 1.5 did, far from F_ex
    runs[1] = run(0.9, "arrested", 80, 90);
    runs[2] = run(1.0, "flowing", 50, 60);
    p = point_ceiling(runs, 0.95, 0.92, 0.98);
    EXPECT_EQ(p.runs_touched, 1);
    EXPECT_EQ(p.runs_near_touched, 0);
    EXPECT_EQ(p.flag, CeilingFlag::Touched);
    EXPECT_NE(point_ceiling_note(p).find("none of them near F_ex"), std::string::npos);
    // an open interval (hi = +inf) holds every run above lo
    EXPECT_EQ(point_ceiling(runs, 0.95, 0.92, INFINITY).runs_near, 4);
    runs.pop_back();
    EXPECT_EQ(point_ceiling(runs, 0.95, 0.92, 0.98).flag, CeilingFlag::None);
    EXPECT_EQ(point_ceiling_note(point_ceiling(runs, 0.95, 0.92, 0.98)), "");
    // no F_ex yet: nothing is near, touched runs still count
    runs[3] = run(1.1, "flowing", 40, 3);
    p = point_ceiling(runs, nan, nan, nan);
    EXPECT_EQ(p.runs_near, 0);
    EXPECT_EQ(p.flag, CeilingFlag::Touched);
    // no run with a record
    for (RunRow& r : runs) r.summary_json = "{}";
    EXPECT_EQ(point_ceiling(runs, 0.95, 0.92, 0.98).flag, CeilingFlag::Unknown);
}

// The hit rate near F_ex tells a bed against the ceiling (>= 0.02 hits per particle per unit
// time) from stray particles: 100 particles, settled at t = 1, decided at t = 51.
RunRow rated(double F, const std::string& outcome, std::uint64_t hits) {
    RunRow r = run(F, outcome, 51, 10);
    r.scene_json = R"({"L": 6, "N": 100})";
    json s = json::parse(r.summary_json);
    s["ceiling"]["hits_after_settling"] = hits;
    r.summary_json = s.dump();
    return r;
}

TEST(CeilingView, PointTellsABedAgainstTheCeilingFromStrayParticles) {
    // 50 and 160 hits over 50 time units among 100 particles: 0.01 and 0.032, mean 0.021: a bed
    PointCeiling p = point_ceiling({rated(0.9, "arrested", 50), rated(1.0, "flowing", 160)}, 0.95, 0.92, 0.98);
    EXPECT_DOUBLE_EQ(p.near_hit_rate, 0.021);
    EXPECT_EQ(p.flag, CeilingFlag::NearFEx);
    // 20 and 30 hits: 0.004 and 0.006, mean 0.005: stray particles
    p = point_ceiling({rated(0.9, "arrested", 20), rated(1.0, "flowing", 30)}, 0.95, 0.92, 0.98);
    EXPECT_DOUBLE_EQ(p.near_hit_rate, 0.005);
    EXPECT_EQ(p.flag, CeilingFlag::Stray);
    EXPECT_EQ(p.runs_near_touched, 2);
    EXPECT_NE(point_ceiling_note(p).find("stray particles"), std::string::npos);
    PointRow pt;
    pt.F_ex = 0.95;
    pt.lo = 0.92;
    pt.hi = 0.98;
    EXPECT_EQ(api_detail::point_ceiling_view(pt, {rated(0.9, "arrested", 20)})["measuring_model_F_ex"], true);
}

TEST(CeilingView, PointJsonSaysWhetherItMeasuresTheModelsFEx) {
    PointRow pt;
    pt.F_ex = 0.95;
    pt.lo = 0.92;
    pt.hi = 0.98;
    const double nan = std::nan("");
    json j = api_detail::point_ceiling_view(pt, {run(0.9, "arrested", 80, 10), run(1.0, "flowing", 50, nan)});
    EXPECT_EQ(j["flag"], "near_F_ex");
    EXPECT_EQ(j["runs_touched"], 1);
    EXPECT_EQ(j["measuring_model_F_ex"], false);
    j = api_detail::point_ceiling_view(pt, {run(0.9, "arrested", 80, nan), run(1.0, "flowing", 50, nan)});
    EXPECT_EQ(j["flag"], "none");
    EXPECT_EQ(j["measuring_model_F_ex"], true);
    EXPECT_EQ(j["note"], "");
    EXPECT_TRUE(api_detail::point_ceiling_view(pt, {})["measuring_model_F_ex"].is_null());
}

}  // namespace
}  // namespace wetsweep
