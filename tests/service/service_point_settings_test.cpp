// One settings schema for a point: a study spec's protocol and a `wetsweep threshold` point
// file read the same keys with the same code, so every bad setting gets the same reason in
// both; a point file and a one-point study with the same seed describe the same point.
#include <gtest/gtest.h>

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
                           {"batch", 3},        {"early_stop", false}, {"seed", 7}, {"t_max", 50}};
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

}  // namespace
}  // namespace wetsweep
