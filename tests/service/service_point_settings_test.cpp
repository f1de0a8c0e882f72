// One settings schema for a point: a study spec's protocol and a `wetsweep threshold` point
// file read the same keys with the same code, so every bad setting gets the same reason in
// both; a point file and a one-point study with the same seed describe the same point.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/spec/scene_json.hpp"
#include "orchestrator/spec/spec.hpp"

namespace wetsweep {
namespace {

using nlohmann::json;

const FieldError* find(const std::vector<FieldError>& errors, const std::string& field) {
    for (const auto& e : errors)
        if (e.field == field) return &e;
    return nullptr;
}

// The same settings as a spec's protocol and as a point file's top-level keys.
SpecParse as_spec(const json& settings) {
    json spec = {{"name", "one"}, {"points", {{{"L", 10}, {"h", 4}}}}, {"protocol", settings}};
    return parse_spec(spec);
}
PointFileParse as_point_file(const json& settings) {
    json point = settings;
    point["L"] = 10;
    point["h"] = 4;
    return parse_point_file(point.dump());
}

TEST(PointSettings, EveryBadSettingHasTheSameReasonInASpecAndInAPointFile) {
    const std::vector<std::pair<json, std::string>> cases = {
        {{{"tolerance", 0}}, "tolerance"},
        {{{"tolerance", 1.5}}, "tolerance"},
        {{{"cpu_budget_s", -1}}, "cpu_budget_s"},
        {{{"max_runs", 0}}, "max_runs"},
        {{{"max_runs", 2.5}}, "max_runs"},
        {{{"method", "newton"}}, "method"},
        {{{"cost_aware", "yes"}}, "cost_aware"},
        {{{"F_guess", -1}}, "F_guess"},
        {{{"F_guess_L", 0}}, "F_guess_L"},
        {{{"F_guess", 1}, {"F_guess_L", 10}}, "F_guess"},
        {{{"batch", 17}}, "batch"},
        {{{"early_stop", 1}}, "early_stop"},
        {{{"max_undecided_share", -0.1}}, "max_undecided_share"},
        {{{"max_undecided_share", 1.5}}, "max_undecided_share"},
        {{{"w_rel_min", 0}}, "w_rel_min"},
        {{{"w_rel_min", 5e-5}}, "w_rel_min"},
        {{{"w_rel_min", 0.2}}, "w_rel_min"},
        {{{"w_rel_min", "0.005"}}, "w_rel_min"},
    };
    for (const auto& [settings, key] : cases) {
        SCOPED_TRACE(settings.dump());
        const SpecParse s = as_spec(settings);
        const PointFileParse p = as_point_file(settings);
        const FieldError* in_spec = find(s.errors, "protocol." + key);
        const FieldError* in_point = find(p.errors, key);
        ASSERT_NE(in_spec, nullptr) << format_spec_errors(s.errors);
        ASSERT_NE(in_point, nullptr) << format_spec_errors(p.errors);
        EXPECT_EQ(in_spec->reason, in_point->reason);
        EXPECT_EQ(s.errors.size(), 1u) << format_spec_errors(s.errors);
        EXPECT_EQ(p.errors.size(), 1u) << format_spec_errors(p.errors);
    }
}

TEST(PointSettings, GoodSettingsGiveTheSamePointInASpecAndInAPointFile) {
    const json settings = {{"tolerance", 0.05}, {"cpu_budget_s", 0},   {"max_runs", 12},
                           {"method", "bisection"}, {"cost_aware", false}, {"F_guess_L", 12},
                           {"batch", 3},        {"early_stop", false}, {"seed", 7}, {"t_max", 50},
                           {"max_undecided_share", 0.25}};
    const SpecParse s = as_spec(settings);
    const PointFileParse p = as_point_file(settings);
    ASSERT_TRUE(s.errors.empty()) << format_spec_errors(s.errors);
    ASSERT_TRUE(p.errors.empty()) << format_spec_errors(p.errors);
    ASSERT_EQ(s.spec.points.size(), 1u);
    const PointSpec& a = s.spec.points[0];
    const PointSpec& b = p.point;
    // What the daemon stores and rebuilds a point from: scene, seed and every setting.
    EXPECT_EQ(point_spec_json(a), point_spec_json(b));
    EXPECT_EQ(p.base_seed, 7u);
    EXPECT_EQ(b.scene.seed, point_seed(7, 10, 4, 0.375, 0.0625));
    EXPECT_EQ(b.settings.F_guess, 1.2);  // F_guess_L / L
    EXPECT_FALSE(b.settings.cost_aware);
    EXPECT_EQ(b.settings.method, EstimatorMethod::Bisection);
    EXPECT_EQ(b.batch, 3);
    EXPECT_FALSE(b.criterion.early_stop);
    EXPECT_EQ(b.max_undecided_share, 0.25);
    EXPECT_EQ(point_spec_from_json(point_spec_json(b)).max_undecided_share, 0.25);
    // cost_aware survives the store's round trip (the daemon used to drop it).
    EXPECT_FALSE(point_spec_from_json(point_spec_json(b)).settings.cost_aware);
}

TEST(PointSettings, PointFileReadsTheDeprecatedBudgetAndRefusesItBesideCpuBudget) {
    const PointFileParse old = as_point_file({{"budget", 300}});
    ASSERT_TRUE(old.errors.empty()) << format_spec_errors(old.errors);
    EXPECT_EQ(old.point.settings.cpu_budget_s, 300);
    const PointFileParse bad_old = as_point_file({{"budget", -1}});
    ASSERT_NE(find(bad_old.errors, "budget"), nullptr);
    EXPECT_EQ(find(bad_old.errors, "budget")->reason, find(as_spec({{"cpu_budget_s", -1}}).errors, "protocol.cpu_budget_s")->reason);
    const PointFileParse both = as_point_file({{"budget", 300}, {"cpu_budget_s", 300}});
    ASSERT_NE(find(both.errors, "budget"), nullptr) << format_spec_errors(both.errors);
    // A spec never knew `budget`.
    EXPECT_NE(find(as_spec({{"budget", 300}}).errors, "protocol.budget"), nullptr);
}

TEST(PointSettings, PointFileRefusesFAndNamesSceneErrors) {
    json point = {{"L", 3}, {"h", 4}, {"F", 1}, {"colour", 1}};
    const PointFileParse p = parse_point_file(point.dump());
    ASSERT_NE(find(p.errors, "F"), nullptr);
    EXPECT_NE(find(p.errors, "F")->reason.find("estimator"), std::string::npos);
    EXPECT_NE(find(p.errors, "colour"), nullptr);
    EXPECT_NE(find(p.errors, "L"), nullptr);
    EXPECT_FALSE(parse_point_file("[1]").errors.empty());
    EXPECT_FALSE(parse_point_file("{").errors.empty());
}

TEST(PointSettings, StoredPointsWithoutCostAwareReadTheEstimatorDefault) {
    // A row written before cost_aware was stored: the daemon ran it with the default.
    const std::string old_row = R"({"scene": {"L": 10, "h": 4, "seed": 3}, "estimator": {"method": "adaptive",
        "F_guess": 1, "tolerance": 0.02, "cpu_budget_s": 600, "max_runs": 200}, "early_stop": true, "batch": 2})";
    EXPECT_EQ(point_spec_from_json(old_row).settings.cost_aware, EstimatorSettings{}.cost_aware);
}

TEST(PointSettings, StoredPointsWithoutTheHorizonAndShareKeysReadTodaysDefaults) {
    // Rows of round 5 (before t_max_long and max_undecided_share were stored) follow the
    // protocol every point has now: continued up to 4 t_max, at most 10% undecided.
    const std::string old_row = R"({"scene": {"L": 10, "h": 4, "seed": 3, "t_max": 300}, "estimator": {"method":
        "adaptive", "F_guess": 1, "tolerance": 0.02, "cpu_budget_s": 600, "max_runs": 200}, "early_stop": true,
        "batch": 2})";
    const PointSpec p = point_spec_from_json(old_row);
    EXPECT_EQ(p.t_max_long, 1200);
    EXPECT_EQ(p.max_undecided_share, 0.1);
    const SpecParse s = as_spec({{"t_max", 300}});
    ASSERT_TRUE(s.errors.empty()) << format_spec_errors(s.errors);
    EXPECT_EQ(s.spec.points.at(0).t_max_long, p.t_max_long) << "what a spec gives without the keys";
    EXPECT_EQ(s.spec.points.at(0).max_undecided_share, p.max_undecided_share);
}

TEST(PointSettings, WidthPriorIsFlatOrStudyFlatLeavesTheStoredPointAsItWasAndAFrozenOneRoundTrips) {
    // A bad value, named; a point file has no study to learn from.
    const SpecParse bad = as_spec({{"w_prior", "hierarchical"}});
    ASSERT_NE(find(bad.errors, "protocol.w_prior"), nullptr) << format_spec_errors(bad.errors);
    EXPECT_NE(find(bad.errors, "protocol.w_prior")->reason.find("\"flat\" or \"study\""), std::string::npos);
    EXPECT_NE(find(as_spec({{"w_prior", 1}}).errors, "protocol.w_prior"), nullptr);
    const PointFileParse pf = as_point_file({{"w_prior", "study"}});
    ASSERT_NE(find(pf.errors, "w_prior"), nullptr) << format_spec_errors(pf.errors);
    EXPECT_TRUE(as_point_file({{"w_prior", "flat"}}).errors.empty());
    const SpecParse bis = as_spec({{"w_prior", "study"}, {"method", "bisection"}});
    ASSERT_NE(find(bis.errors, "protocol.w_prior"), nullptr) << format_spec_errors(bis.errors);
    EXPECT_NE(find(bis.errors, "protocol.w_prior")->reason.find("adaptive"), std::string::npos);
    // "flat" (given or not) stores exactly the row of before the key existed.
    const SpecParse none = as_spec(json::object()), flat = as_spec({{"w_prior", "flat"}}),
                    study = as_spec({{"w_prior", "study"}});
    ASSERT_TRUE(none.errors.empty() && flat.errors.empty() && study.errors.empty());
    const std::string row = point_spec_json(none.spec.points[0]);
    EXPECT_EQ(point_spec_json(flat.spec.points[0]), row);
    EXPECT_EQ(row.find("w_prior"), std::string::npos) << row;
    PointSpec st = study.spec.points[0];
    EXPECT_TRUE(st.w_prior_study);
    EXPECT_FALSE(st.w_prior_frozen);
    EXPECT_TRUE(st.settings.w_prior.flat);
    const PointSpec back = point_spec_from_json(point_spec_json(st));
    EXPECT_TRUE(back.w_prior_study);
    EXPECT_FALSE(back.w_prior_frozen);
    // Frozen: the prior comes back bit for bit (a point's estimate is a function of it).
    st.w_prior_frozen = true;
    st.settings.w_prior = {false, std::log(0.0137), 1.0 / 3.0, 0.2, 7};
    const PointSpec fr = point_spec_from_json(point_spec_json(st));
    EXPECT_TRUE(fr.w_prior_frozen);
    EXPECT_FALSE(fr.settings.w_prior.flat);
    EXPECT_EQ(fr.settings.w_prior.ln_mean, std::log(0.0137));
    EXPECT_EQ(fr.settings.w_prior.ln_sd, 1.0 / 3.0);
    EXPECT_EQ(fr.settings.w_prior.flat_weight, 0.2);
    EXPECT_EQ(fr.settings.w_prior.points, 7);
    EXPECT_EQ(point_spec_json(fr), point_spec_json(st));
    // Frozen flat (no other point was bracketed).
    st.settings.w_prior = WidthPrior{};
    const PointSpec ff = point_spec_from_json(point_spec_json(st));
    EXPECT_TRUE(ff.w_prior_frozen);
    EXPECT_TRUE(ff.settings.w_prior.flat);
}

TEST(PointSettings, LocationPriorIsFlatOrStudyThePilotsAreTheCheapestAndAFrozenOneRoundTrips) {
    // A bad value, named; a point file has no study to predict from.
    const SpecParse bad = as_spec({{"location_prior", "fit"}});
    ASSERT_NE(find(bad.errors, "protocol.location_prior"), nullptr) << format_spec_errors(bad.errors);
    EXPECT_NE(find(bad.errors, "protocol.location_prior")->reason.find("\"flat\" or \"study\""), std::string::npos);
    EXPECT_NE(find(as_spec({{"location_prior", true}}).errors, "protocol.location_prior"), nullptr);
    const PointFileParse pf = as_point_file({{"location_prior", "study"}});
    ASSERT_NE(find(pf.errors, "location_prior"), nullptr) << format_spec_errors(pf.errors);
    EXPECT_TRUE(as_point_file({{"location_prior", "flat"}}).errors.empty());
    // "flat" (given or not) stores exactly the row of before the key existed.
    const SpecParse none = as_spec(json::object()), flat = as_spec({{"location_prior", "flat"}});
    ASSERT_TRUE(none.errors.empty() && flat.errors.empty());
    const std::string row = point_spec_json(none.spec.points[0]);
    EXPECT_EQ(point_spec_json(flat.spec.points[0]), row);
    EXPECT_EQ(row.find("location_prior"), std::string::npos) << row;
    // A section along L: the two cheapest points (fewest particles: the smallest L) are the
    // pilots, whatever their order in the spec; the others start from their prediction.
    json section = {{"name", "a"},
                    {"grid", {{"L", {40, 10, 20, 15}}, {"h", 5}}},
                    {"geometry", {{"H", 7.5}}},
                    {"protocol", {{"location_prior", "study"}}}};
    const SpecParse sec = parse_spec(section);
    ASSERT_TRUE(sec.errors.empty()) << format_spec_errors(sec.errors);
    std::map<double, LocationPriorRole> role;
    for (const PointSpec& p : sec.spec.points) role[p.scene.L] = p.location_prior;
    EXPECT_EQ(role[10], LocationPriorRole::Pilot);
    EXPECT_EQ(role[15], LocationPriorRole::Pilot);
    EXPECT_EQ(role[20], LocationPriorRole::FromPilots);
    EXPECT_EQ(role[40], LocationPriorRole::FromPilots);
    // Along two parameters the master model needs three.
    section["grid"] = {{"L", 10}, {"h", {3, 4, 5}}, {"E_cb", {0.2, 0.375}}};
    const SpecParse grid = parse_spec(section);
    ASSERT_TRUE(grid.errors.empty()) << format_spec_errors(grid.errors);
    int pilots = 0;
    for (const PointSpec& p : grid.spec.points) pilots += p.location_prior == LocationPriorRole::Pilot;
    EXPECT_EQ(pilots, 3);
    // The roles and a frozen prediction come back bit for bit from the store.
    PointSpec st = sec.spec.points[0];
    ASSERT_EQ(st.location_prior, LocationPriorRole::FromPilots);
    EXPECT_FALSE(point_spec_from_json(point_spec_json(st)).location_frozen);
    EXPECT_EQ(point_spec_from_json(point_spec_json(st)).location_prior, LocationPriorRole::FromPilots);
    st.location_frozen = true;
    st.settings.location = {true, 0.3141, 1.0 / 3.0 * 0.1, 0.0173, 2};
    st.location_model = "finite_size:1/L";
    const PointSpec fr = point_spec_from_json(point_spec_json(st));
    EXPECT_TRUE(fr.location_frozen);
    EXPECT_TRUE(fr.settings.location.given);
    EXPECT_EQ(fr.settings.location.F, 0.3141);
    EXPECT_EQ(fr.settings.location.ln_sd, 1.0 / 3.0 * 0.1);
    EXPECT_EQ(fr.settings.location.w_rel, 0.0173);
    EXPECT_EQ(fr.settings.location.points, 2);
    EXPECT_EQ(fr.location_model, "finite_size:1/L");
    EXPECT_EQ(point_spec_json(fr), point_spec_json(st));
    // Frozen without a prediction: it starts from F_guess, and says why.
    st.settings.location = LocationPrior{};
    st.location_model = "no pilot completed";
    const PointSpec none_frozen = point_spec_from_json(point_spec_json(st));
    EXPECT_TRUE(none_frozen.location_frozen);
    EXPECT_FALSE(none_frozen.settings.location.given);
    EXPECT_EQ(none_frozen.location_model, "no pilot completed");
}

TEST(PointSettings, WidthFloorIsReadChecksItsRangeAndIsStoredOnlyWhenNotTheDefault) {
    // The reason names the allowed range (which lies below the prior's ceiling of 0.3).
    const SpecParse high = as_spec({{"w_rel_min", 0.3}});
    ASSERT_NE(find(high.errors, "protocol.w_rel_min"), nullptr) << format_spec_errors(high.errors);
    EXPECT_NE(find(high.errors, "protocol.w_rel_min")->reason.find(", 0.1], got 0.3"), std::string::npos)
        << find(high.errors, "protocol.w_rel_min")->reason;
    // The ends of the range are allowed.
    EXPECT_TRUE(as_spec({{"w_rel_min", 1e-4}}).errors.empty());
    EXPECT_TRUE(as_point_file({{"w_rel_min", 0.1}}).errors.empty());
    // Given: the point's estimator has it, in a spec and a point file alike, and it survives
    // the store's round trip.
    const SpecParse s = as_spec({{"w_rel_min", 0.002}});
    const PointFileParse p = as_point_file({{"w_rel_min", 0.002}});
    ASSERT_TRUE(s.errors.empty()) << format_spec_errors(s.errors);
    ASSERT_TRUE(p.errors.empty()) << format_spec_errors(p.errors);
    EXPECT_EQ(s.spec.points.at(0).settings.w_rel_min, 0.002);
    EXPECT_EQ(p.point.settings.w_rel_min, 0.002);
    EXPECT_EQ(point_spec_json(s.spec.points[0]), point_spec_json(p.point));
    const std::string row = point_spec_json(p.point);
    EXPECT_NE(row.find("\"w_rel_min\":0.002"), std::string::npos) << row;
    const PointSpec back = point_spec_from_json(row);
    EXPECT_EQ(back.settings.w_rel_min, 0.002);
    EXPECT_EQ(point_spec_json(back), row);
    // Not given, or given as the default 0.01: the row of before the key existed, with no such
    // key, read back with the default.
    const SpecParse none = as_spec(json::object()), dflt = as_spec({{"w_rel_min", 0.01}});
    ASSERT_TRUE(none.errors.empty() && dflt.errors.empty());
    const std::string plain = point_spec_json(none.spec.points[0]);
    EXPECT_EQ(plain.find("w_rel_min"), std::string::npos) << plain;
    EXPECT_EQ(point_spec_json(dflt.spec.points[0]), plain);
    EXPECT_EQ(point_spec_from_json(plain).settings.w_rel_min, 0.01);
    const std::string old_row = R"({"scene": {"L": 10, "h": 4, "seed": 3}, "estimator": {"method": "adaptive",
        "F_guess": 1, "tolerance": 0.02, "cpu_budget_s": 600, "max_runs": 200}, "early_stop": true, "batch": 2})";
    EXPECT_EQ(point_spec_from_json(old_row).settings.w_rel_min, 0.01);
}

}  // namespace
}  // namespace wetsweep
