// Study specs: good specs parse into the expected points (order, counts, defaults, links,
// seeds); every kind of bad input is refused with an error naming its field; huge grids and
// deep nesting are refused cheaply.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/spec/spec.hpp"

namespace wetsweep {
namespace {

using nlohmann::json;

json good_grid() {
    return json::parse(R"({
        "name": "h-section",
        "grid": {"L": [10, 15], "h": {"from": 3, "to": 7, "steps": 5}, "E_cb": 0.375, "s_cb": [0.0625]}
    })");
}

json good_points() {
    return json::parse(R"({
        "name": "pts",
        "points": [{"L": 10, "h": 5, "E_cb": 0.375, "s_cb": 0.0625},
                   {"L": 12, "h": 4},
                   {"L": 10, "h": 4, "s_cb": 0.05}]
    })");
}

std::string all(const std::vector<FieldError>& errors) { return format_spec_errors(errors); }

// The error naming `field`, or nullptr.
const FieldError* find(const std::vector<FieldError>& errors, const std::string& field) {
    for (const auto& e : errors)
        if (e.field == field) return &e;
    return nullptr;
}

void expect_error(const json& j, const std::string& field, const std::string& reason_part = "") {
    const SpecParse p = parse_spec(j);
    const FieldError* e = find(p.errors, field);
    ASSERT_NE(e, nullptr) << "no error for '" << field << "' in:\n" << all(p.errors) << "spec: " << j.dump();
    EXPECT_FALSE(e->reason.empty());
    if (!reason_part.empty()) {
        EXPECT_NE(e->reason.find(reason_part), std::string::npos) << e->reason;
    }
    EXPECT_TRUE(p.spec.points.empty());
}

TEST(Spec, GoodGridParsesWithDefaults) {
    const SpecParse p = parse_spec(good_grid());
    ASSERT_TRUE(p.errors.empty()) << all(p.errors);
    const StudySpec& s = p.spec;
    EXPECT_EQ(s.name, "h-section");
    EXPECT_EQ(s.priority, 1);
    EXPECT_EQ(s.seed, 1u);
    EXPECT_EQ(s.description, "");
    ASSERT_EQ(s.points.size(), 10u);
    const Scene d;
    const EstimatorSettings ds;
    const CriterionParams dc;
    for (const PointSpec& pt : s.points) {
        EXPECT_EQ(pt.scene.F, 0.0);
        EXPECT_EQ(pt.scene.aspect, 2.0);
        EXPECT_EQ(pt.scene.H, 1.5 * pt.scene.h);
        EXPECT_GT(pt.scene.N, 0);
        EXPECT_EQ(pt.scene.t_max, d.t_max);
        EXPECT_EQ(pt.scene.sample_dt, d.sample_dt);
        EXPECT_EQ(pt.scene.T0_over_Ecb, d.T0_over_Ecb);
        EXPECT_EQ(pt.scene.kick_dt, d.kick_dt);
        EXPECT_EQ(pt.scene.nl_skin, d.nl_skin);
        EXPECT_EQ(pt.settings.method, EstimatorMethod::Adaptive);
        EXPECT_EQ(pt.settings.tolerance, ds.tolerance);
        EXPECT_EQ(pt.settings.cpu_budget_s, ds.cpu_budget_s);
        EXPECT_EQ(pt.settings.max_runs, ds.max_runs);
        EXPECT_EQ(pt.settings.bracket_factor, ds.bracket_factor);
        EXPECT_DOUBLE_EQ(pt.settings.F_guess, 10.0 / pt.scene.L);  // default F_guess_L = 10
        EXPECT_EQ(pt.criterion.early_stop, dc.early_stop);
        EXPECT_EQ(pt.criterion.rho_flow, dc.rho_flow);
        EXPECT_EQ(pt.batch, 2);
        EXPECT_EQ(pt.scene.E_cb, 0.375);
        EXPECT_EQ(pt.scene.s_cb, 0.0625);
        // The scene is complete and valid as stored.
        Scene again = pt.scene;
        again.N = 0;  // complete_and_validate takes h or N, not both
        EXPECT_TRUE(complete_and_validate(again).empty());
        EXPECT_EQ(again.N, pt.scene.N);
    }
}

TEST(Spec, GridOrderIsLThenHThenEcbThenScb) {
    json j = good_grid();
    j["grid"]["E_cb"] = {0.5, 0.25};
    j["grid"]["s_cb"] = {0.0625, 0.05, 0.1};
    const SpecParse p = parse_spec(j);
    ASSERT_TRUE(p.errors.empty()) << all(p.errors);
    ASSERT_EQ(p.spec.points.size(), 2u * 5u * 2u * 3u);
    std::size_t i = 0;
    for (double L : {10.0, 15.0})
        for (double h : {3.0, 4.0, 5.0, 6.0, 7.0})
            for (double E : {0.5, 0.25})  // list order kept, not sorted
                for (double s : {0.0625, 0.05, 0.1}) {
                    const Scene& sc = p.spec.points[i++].scene;
                    EXPECT_EQ(sc.L, L);
                    EXPECT_EQ(sc.h, h);
                    EXPECT_EQ(sc.E_cb, E);
                    EXPECT_EQ(sc.s_cb, s);
                }
}

TEST(Spec, RangesIncludeBothEndsAndMatchTypedDecimals) {
    json j = good_grid();
    j["grid"] = {{"L", 10}, {"h", {{"from", 3}, {"to", 4}, {"steps", 11}}}, {"s_cb", {{"from", 0.01}, {"to", 0.05}, {"steps", 5}}}};
    const SpecParse p = parse_spec(j);
    ASSERT_TRUE(p.errors.empty()) << all(p.errors);
    ASSERT_EQ(p.spec.points.size(), 55u);
    std::vector<double> h, s;
    for (std::size_t i = 0; i < 55; i += 5) h.push_back(p.spec.points[i].scene.h);
    for (std::size_t i = 0; i < 5; ++i) s.push_back(p.spec.points[i].scene.s_cb);
    // Bit-equal to the decimals a user would type.
    EXPECT_EQ(h, (std::vector<double>{3, 3.1, 3.2, 3.3, 3.4, 3.5, 3.6, 3.7, 3.8, 3.9, 4}));
    EXPECT_EQ(s, (std::vector<double>{0.01, 0.02, 0.03, 0.04, 0.05}));
}

TEST(Spec, LogRangeAndSingleStep) {
    json j = good_grid();
    j["grid"] = {{"L", {{"from", 10}, {"to", 10}, {"steps", 1}}},
                 {"h", 4},
                 {"E_cb", {{"from", 0.01}, {"to", 10}, {"steps", 4}, {"scale", "log"}}}};
    const SpecParse p = parse_spec(j);
    ASSERT_TRUE(p.errors.empty()) << all(p.errors);
    ASSERT_EQ(p.spec.points.size(), 4u);
    EXPECT_EQ(p.spec.points[0].scene.E_cb, 0.01);
    EXPECT_EQ(p.spec.points[1].scene.E_cb, 0.1);
    EXPECT_EQ(p.spec.points[2].scene.E_cb, 1.0);
    EXPECT_EQ(p.spec.points[3].scene.E_cb, 10.0);
    for (const auto& pt : p.spec.points) EXPECT_EQ(pt.scene.L, 10.0);

    j["grid"]["L"] = {{"from", 10}, {"to", 12}, {"steps", 1}};
    expect_error(j, "grid.L.to", "steps is 1");
    j["grid"]["L"] = {{"from", 12}, {"to", 10}, {"steps", 3}};
    expect_error(j, "grid.L.to", "greater than from");
    j["grid"]["L"] = {{"from", 10}, {"to", 12}, {"steps", 3}, {"scale", "cubic"}};
    expect_error(j, "grid.L.scale");
    j["grid"]["L"] = {{"from", 10}, {"to", 12}, {"steps", 3}, {"by", 1}};
    expect_error(j, "grid.L.by", "unknown key");
    j["grid"]["L"] = {{"from", 10}, {"steps", 3}};
    expect_error(j, "grid.L.to", "required");
}

TEST(Spec, PointsKeepTheirOrderAndDefaults) {
    const SpecParse p = parse_spec(good_points());
    ASSERT_TRUE(p.errors.empty()) << all(p.errors);
    ASSERT_EQ(p.spec.points.size(), 3u);
    EXPECT_EQ(p.spec.points[0].scene.L, 10.0);
    EXPECT_EQ(p.spec.points[1].scene.L, 12.0);
    EXPECT_EQ(p.spec.points[1].scene.E_cb, Scene{}.E_cb);
    EXPECT_EQ(p.spec.points[1].scene.s_cb, Scene{}.s_cb);
    EXPECT_EQ(p.spec.points[2].scene.s_cb, 0.05);
    EXPECT_EQ(p.spec.points[2].scene.h, 4.0);
}

TEST(Spec, DuplicatePointsAndAxisValuesAreRefused) {
    json j = good_points();
    j["points"].push_back({{"L", 12}, {"h", 4}, {"E_cb", 0.375}});  // same as points[1] with defaults
    expect_error(j, "points[3]", "repeats points[1]");
    json g = good_grid();
    g["grid"]["L"] = {10, 15, 10};
    expect_error(g, "grid.L[2]", "repeats grid.L[0]");
    g = good_grid();
    g["grid"]["h"] = {{"from", 3}, {"to", 3.0000000000001}, {"steps", 5}};
    expect_error(g, "grid.h", "twice");
}

TEST(Spec, ProtocolAndGeometryAreApplied) {
    json j = good_points();
    j["priority"] = 7;
    j["description"] = "a test";
    j["geometry"] = {{"aspect", 1.5}, {"H_over_h", 2}};
    j["protocol"] = {{"T0_over_Ecb", 20}, {"t_max", 150}, {"sample_dt", 0.25}, {"kick_dt", 0.02},
                     {"nl_skin", 0.3}, {"seed", 18446744073709551615ull}, {"tolerance", 0.05},
                     {"cpu_budget_s", 0}, {"max_runs", 50}, {"method", "bisection"}, {"F_guess_L", 12},
                     {"batch", 4}, {"early_stop", false}, {"list_frame", "flow"}};
    const SpecParse p = parse_spec(j);
    ASSERT_TRUE(p.errors.empty()) << all(p.errors);
    EXPECT_EQ(p.spec.priority, 7);
    EXPECT_EQ(p.spec.description, "a test");
    EXPECT_EQ(p.spec.seed, 18446744073709551615ull);
    for (const PointSpec& pt : p.spec.points) {
        EXPECT_EQ(pt.scene.aspect, 1.5);
        EXPECT_EQ(pt.scene.H, 2 * pt.scene.h);
        EXPECT_EQ(pt.scene.T0_over_Ecb, 20);
        EXPECT_EQ(pt.scene.t_max, 150);
        EXPECT_EQ(pt.scene.sample_dt, 0.25);
        EXPECT_EQ(pt.scene.kick_dt, 0.02);
        EXPECT_EQ(pt.scene.nl_skin, 0.3);
        EXPECT_EQ(pt.scene.list_frame, "flow");
        EXPECT_EQ(pt.settings.tolerance, 0.05);
        EXPECT_EQ(pt.settings.cpu_budget_s, 0);
        EXPECT_EQ(pt.settings.max_runs, 50);
        EXPECT_EQ(pt.settings.method, EstimatorMethod::Bisection);
        EXPECT_DOUBLE_EQ(pt.settings.F_guess, 12 / pt.scene.L);
        EXPECT_EQ(pt.batch, 4);
        EXPECT_FALSE(pt.criterion.early_stop);
    }
    j["geometry"] = {{"H", 12}};
    j["protocol"] = {{"F_guess", 0.7}};
    const SpecParse q = parse_spec(j);
    ASSERT_TRUE(q.errors.empty()) << all(q.errors);
    for (const PointSpec& pt : q.spec.points) {
        EXPECT_EQ(pt.scene.H, 12);
        EXPECT_EQ(pt.settings.F_guess, 0.7);
    }
}

TEST(Spec, StartHeightReachesEveryPointsScene) {
    json j = good_points();
    j["geometry"] = {{"H", 10.5}, {"start_height", 7.5}};
    const SpecParse p = parse_spec(j);
    ASSERT_TRUE(p.errors.empty()) << all(p.errors);
    for (const PointSpec& pt : p.spec.points) {
        EXPECT_EQ(pt.scene.H, 10.5);
        EXPECT_EQ(pt.scene.start_height, 7.5);
    }
    j.erase("geometry");  // default: the whole box, and no key in the point's scene
    const SpecParse q = parse_spec(j);
    ASSERT_TRUE(q.errors.empty()) << all(q.errors);
    for (const PointSpec& pt : q.spec.points) {
        EXPECT_EQ(pt.scene.start_height, 0);
        EXPECT_FALSE(spec_point_json(pt).contains("start_height"));
    }
}

TEST(Spec, LinkedAxis) {
    json j = json::parse(R"({"name": "linked", "grid": {"L": 10, "h": 4, "s_cb": [0.05, 0.0625]},
                            "link": {"E_cb": {"ratio": 6, "of": "s_cb"}}})");
    SpecParse p = parse_spec(j);
    ASSERT_TRUE(p.errors.empty()) << all(p.errors);
    ASSERT_EQ(p.spec.points.size(), 2u);
    EXPECT_EQ(p.spec.points[0].scene.E_cb, 0.3);  // 6 x 0.05 = 0.30000000000000004, rounded to 12 digits
    EXPECT_EQ(p.spec.points[1].scene.E_cb, 0.375);
    // The same point typed out gets the same seed.
    const SpecParse typed = parse_spec(json::parse(
        R"({"name": "typed", "points": [{"L": 10, "h": 4, "E_cb": 0.3, "s_cb": 0.05}]})"));
    ASSERT_TRUE(typed.errors.empty()) << all(typed.errors);
    EXPECT_EQ(typed.spec.points[0].scene.seed, p.spec.points[0].scene.seed);

    // Any one parameter can be linked to another, in a list too.
    j = json::parse(R"({"name": "hl", "points": [{"L": 10}, {"L": 12, "s_cb": 0.05}],
                        "link": {"h": {"ratio": 0.4, "of": "L"}}})");
    p = parse_spec(j);
    ASSERT_TRUE(p.errors.empty()) << all(p.errors);
    EXPECT_EQ(p.spec.points[0].scene.h, 4.0);
    EXPECT_EQ(p.spec.points[1].scene.h, 4.8);

    json bad = j;
    bad["points"][0]["h"] = 4;
    expect_error(bad, "points[0].h", "linked");
    bad = json::parse(R"({"name": "x", "grid": {"L": 10, "h": 4, "E_cb": 0.3}, "link": {"E_cb": {"ratio": 6, "of": "s_cb"}}})");
    expect_error(bad, "grid.E_cb", "linked");
    bad["grid"].erase("E_cb");
    bad["link"]["E_cb"]["of"] = "E_cb";
    expect_error(bad, "link.E_cb.of", "another");
    bad["link"]["E_cb"]["of"] = "N";
    expect_error(bad, "link.E_cb.of");
    bad["link"] = {{"E_cb", {{"ratio", 6}, {"of", "s_cb"}}}, {"h", {{"ratio", 1}, {"of", "L"}}}};
    expect_error(bad, "link", "exactly one");
    bad["link"] = {{"F", {{"ratio", 6}, {"of", "s_cb"}}}};
    expect_error(bad, "link.F", "unknown parameter");
    bad["link"] = {{"E_cb", {{"ratio", -1}, {"of", "s_cb"}, {"offset", 1}}}};
    expect_error(bad, "link.E_cb.ratio");
    expect_error(bad, "link.E_cb.offset", "unknown key");
    bad["link"] = {{"s_cb", {{"ratio", 1}, {"of", "E_cb"}}}};  // s_cb = E_cb = 0.3 ... fine; 2 x: too long
    bad["grid"]["E_cb"] = 0.3;
    EXPECT_TRUE(parse_spec(bad).errors.empty()) << all(parse_spec(bad).errors);
    bad["link"]["s_cb"]["ratio"] = 2;
    expect_error(bad, "grid (L=10, h=4, E_cb=0.3, s_cb=0.6).s_cb", "link.s_cb");
}

TEST(Spec, PointSeedMix) {
    // The documented formula.
    const std::uint64_t base = 42;
    auto bits = [](double x) {
        std::uint64_t u;
        std::memcpy(&u, &x, sizeof u);
        return u;
    };
    std::uint64_t z = splitmix64(base);
    for (double x : {10.0, 4.0, 0.375, 0.0625}) z = splitmix64(z ^ bits(x));
    EXPECT_EQ(point_seed(base, 10, 4, 0.375, 0.0625), z);

    // The same point in two different studies with the same base seed: the same seed.
    json a = good_grid(), b = good_points();
    a["protocol"] = {{"seed", 42}};
    b["protocol"] = {{"seed", 42}, {"tolerance", 0.05}};
    const SpecParse pa = parse_spec(a), pb = parse_spec(b);
    ASSERT_TRUE(pa.errors.empty() && pb.errors.empty());
    const PointSpec* in_a = nullptr;
    for (const auto& pt : pa.spec.points)
        if (pt.scene.L == 10 && pt.scene.h == 5) in_a = &pt;
    ASSERT_NE(in_a, nullptr);
    EXPECT_EQ(in_a->scene.seed, pb.spec.points[0].scene.seed);
    EXPECT_EQ(in_a->scene.seed, point_seed(42, 10, 5, 0.375, 0.0625));
    // Different points: different seeds; another base seed: other seeds.
    std::set<std::uint64_t> seeds;
    for (const auto& pt : pa.spec.points) seeds.insert(pt.scene.seed);
    EXPECT_EQ(seeds.size(), pa.spec.points.size());
    a["protocol"]["seed"] = 43;
    const SpecParse pc = parse_spec(a);
    ASSERT_TRUE(pc.errors.empty());
    for (std::size_t i = 0; i < pc.spec.points.size(); ++i)
        EXPECT_NE(pc.spec.points[i].scene.seed, pa.spec.points[i].scene.seed);
    // Each parameter changes the seed.
    const std::uint64_t s0 = point_seed(1, 10, 4, 0.375, 0.0625);
    EXPECT_NE(point_seed(1, 11, 4, 0.375, 0.0625), s0);
    EXPECT_NE(point_seed(1, 10, 4.5, 0.375, 0.0625), s0);
    EXPECT_NE(point_seed(1, 10, 4, 0.4, 0.0625), s0);
    EXPECT_NE(point_seed(1, 10, 4, 0.375, 0.05), s0);
    EXPECT_NE(point_seed(1, 4, 10, 0.375, 0.0625), s0);  // order matters
}

TEST(Spec, HugeGridIsRefusedQuicklyWithCountAndLimit) {
    json j = good_grid();
    for (const char* a : {"L", "h", "E_cb", "s_cb"})
        j["grid"][a] = {{"from", 0.01}, {"to", 0.5}, {"steps", 1000000}};
    const auto t0 = std::chrono::steady_clock::now();
    const SpecParse p = parse_spec(j);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(dt, 0.05);
    const FieldError* e = find(p.errors, "grid");
    ASSERT_NE(e, nullptr) << all(p.errors);
    EXPECT_NE(e->reason.find("1.8e19"), std::string::npos) << e->reason;
    EXPECT_NE(e->reason.find("1000"), std::string::npos) << e->reason;

    j = good_grid();
    j["grid"]["L"] = {{"from", 10}, {"to", 20}, {"steps", 1001}};
    const SpecParse q = parse_spec(j);
    e = find(q.errors, "grid");
    ASSERT_NE(e, nullptr) << all(q.errors);
    EXPECT_NE(e->reason.find("has 5005 points (L 1001 x h 5 x E_cb 1 x s_cb 1)"), std::string::npos) << e->reason;
    EXPECT_NE(e->reason.find("limit of 1000"), std::string::npos) << e->reason;
    // A smaller limit applies to lists too; a larger one lets the grid through.
    SpecLimits big;
    big.max_points = 6000;
    j["grid"]["h"] = 4;
    j["grid"]["L"] = {{"from", 10}, {"to", 20}, {"steps", 1001}};
    EXPECT_TRUE(parse_spec(j, big).errors.empty());
    SpecLimits two;
    two.max_points = 2;
    const SpecParse r = parse_spec(good_points(), two);
    ASSERT_NE(find(r.errors, "points"), nullptr) << all(r.errors);

    j["grid"]["L"] = {{"from", 10}, {"to", 20}, {"steps", 1000001}};
    expect_error(j, "grid.L.steps", "[1, 1000000]");
}

TEST(Spec, DeepNestingIsRefusedWithoutParsing) {
    const std::string deep(100000, '[');
    SpecParse p = parse_spec_text(deep);
    ASSERT_EQ(p.errors.size(), 1u);
    EXPECT_EQ(p.errors[0].field, "(json)");
    EXPECT_NE(p.errors[0].reason.find("nested deeper than 64"), std::string::npos);
    std::string nested = R"({"name": "x", "grid": {"L": 10, "h": 4}, "note": )";
    for (int i = 0; i < 70; ++i) nested += "{\"a\": ";
    nested += "1";
    for (int i = 0; i < 70; ++i) nested += "}";
    nested += "}";
    p = parse_spec_text(nested);
    ASSERT_FALSE(p.errors.empty());
    EXPECT_EQ(p.errors[0].field, "(json)");
    // Brackets inside strings do not count.
    const std::string in_string = R"({"name": "x", "description": ")" + std::string(1000, '[') +
                                  R"(", "grid": {"L": 10, "h": 4}})";
    p = parse_spec_text(in_string);
    EXPECT_TRUE(p.errors.empty()) << all(p.errors);
    // A deep value built in memory is neither copied nor dumped whole into a message (both
    // recurse). Built and placed by moves: copying it would recurse here.
    auto make_deep = [] {
        json d = 1;
        for (int i = 0; i < 10000; ++i) {
            json outer = json::array();
            outer.push_back(std::move(d));
            d = std::move(outer);
        }
        return d;
    };
    json j = good_grid();
    j["note"] = make_deep();
    j["grid"]["h"] = make_deep();
    const SpecParse q = parse_spec(j);
    ASSERT_NE(find(q.errors, "note"), nullptr);
    ASSERT_NE(find(q.errors, "grid.h[0]"), nullptr) << all(q.errors);
    EXPECT_LT(all(q.errors).size(), 1000u);
}

TEST(Spec, TextErrors) {
    SpecParse p = parse_spec_text("{\"name\": ");
    ASSERT_EQ(p.errors.size(), 1u);
    EXPECT_EQ(p.errors[0].field, "(json)");
    EXPECT_NE(p.errors[0].reason.find("malformed"), std::string::npos);
    p = parse_spec_text(R"({"name": "x", "grid": {"L": 1e400, "h": 4}})");
    ASSERT_EQ(p.errors.size(), 1u);
    EXPECT_NE(p.errors[0].reason.find("out of range"), std::string::npos);
    p = parse_spec_text("{\"name\": \xff\xfe}");  // the library quotes the bytes: kept ASCII
    ASSERT_EQ(p.errors.size(), 1u);
    EXPECT_NO_THROW((void)json(p.errors[0].reason).dump());
    p = parse_spec_text("[1, 2]");
    ASSERT_EQ(p.errors.size(), 1u);
    EXPECT_EQ(p.errors[0].field, "(spec)");
    EXPECT_NE(p.errors[0].reason.find("object"), std::string::npos);
    p = parse_spec_text(R"({"name": "x", "grid": {"L": 10, "h": 4, "h": 5}, "points": [{"L": 1, "L": 2}]})");
    EXPECT_NE(find(p.errors, "grid.h"), nullptr) << all(p.errors);
    EXPECT_NE(find(p.errors, "points[0].L"), nullptr) << all(p.errors);
    EXPECT_NE(find(p.errors, "grid.h")->reason.find("twice"), std::string::npos);
    SpecLimits small;
    small.max_bytes = 10;
    p = parse_spec_text(R"({"name": "x", "grid": {"L": 10, "h": 4}})", small);
    ASSERT_EQ(p.errors.size(), 1u);
    EXPECT_NE(p.errors[0].reason.find("limit of 10"), std::string::npos);
    p = parse_spec_text(R"({"name": "text", "grid": {"L": 10, "h": 4}})");
    EXPECT_TRUE(p.errors.empty()) << all(p.errors);
    EXPECT_EQ(p.spec.points.size(), 1u);
}

// Every kind of error, each naming its field.
TEST(Spec, EveryErrorNamesItsField) {
    struct Case {
        std::function<void(json&)> edit;
        std::string field;
        std::string reason_part;
    };
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const std::vector<Case> cases = {
        {[](json& j) { j.erase("name"); }, "name", "required"},
        {[](json& j) { j["name"] = 5; }, "name", "string"},
        {[](json& j) { j["name"] = ""; }, "name", "1 to 100"},
        {[](json& j) { j["name"] = std::string(101, 'a'); }, "name", "1 to 100"},
        {[](json& j) { j["name"] = "a/b"; }, "name", "only contain"},
        {[](json& j) { j["name"] = " a"; }, "name", "space"},
        {[](json& j) { j["description"] = 1; }, "description", "string"},
        {[](json& j) { j["priority"] = 0; }, "priority", "[1, 100]"},
        {[](json& j) { j["priority"] = 101; }, "priority", "[1, 100]"},
        {[](json& j) { j["priority"] = 2.0; }, "priority", "decimal point"},
        {[](json& j) { j["priority"] = "2"; }, "priority", "integer"},
        {[](json& j) { j["colour"] = "red"; }, "colour", "unknown key"},
        {[](json& j) { j["h"] = 4; }, "h", "grid or points"},
        {[](json& j) { j[""] = 4; }, "(spec)[\"\"]", "unknown key"},  // found by the fuzzer
        {[](json& j) { j["grid"]["a b"] = 4; }, "grid[\"a b\"]", "unknown key"},
        {[](json& j) { j["grid"][std::string(50, 'x')] = 4; }, "grid[\"" + std::string(40, 'x') + "...\"]", "unknown key"},
        {[](json& j) { j["seed"] = 4; }, "seed", "protocol"},
        {[](json& j) { j.erase("grid"); }, "grid", "required"},
        {[](json& j) { j["points"] = json::array(); }, "points", "not both"},
        {[](json& j) { j["grid"] = 3; }, "grid", "object"},
        {[](json& j) { j["grid"].erase("L"); }, "grid.L", "required"},
        {[](json& j) { j["grid"]["F"] = 1; }, "grid.F", "estimator"},
        {[](json& j) { j["grid"]["N"] = 1000; }, "grid.N", "unknown key"},
        {[](json& j) { j["grid"]["L"] = "10"; }, "grid.L", "the string \"10\""},
        {[](json& j) { j["grid"]["L"] = json::array(); }, "grid.L", "empty"},
        {[](json& j) { j["grid"]["L"] = {10, "x"}; }, "grid.L[1]", "number"},
        {[](json& j) { j["grid"]["L"] = -10; }, "grid.L", "(0, 10000]"},
        {[](json& j) { j["grid"]["L"] = 0; }, "grid.L", "(0, 10000]"},
        {[](json& j) { j["grid"]["L"] = 1e308; }, "grid.L", "1e+308"},
        {[nan](json& j) { j["grid"]["L"] = nan; }, "grid.L", "number"},
        {[](json& j) { j["grid"]["L"] = nullptr; }, "grid.L", "null"},
        {[](json& j) { j["grid"]["L"] = true; }, "grid.L", "true"},
        {[](json& j) { j["grid"]["s_cb"] = 0.6; }, "grid.s_cb", "(0, 0.5]"},
        {[](json& j) { j["grid"]["E_cb"] = 1e7; }, "grid.E_cb", "(0, 1e+06]"},
        {[](json& j) { j["grid"]["h"]["steps"] = 0; }, "grid.h.steps", "[1, 1000000]"},
        {[](json& j) { j["grid"]["h"]["steps"] = 2.5; }, "grid.h.steps", "integer"},
        {[](json& j) { j["grid"]["h"]["from"] = "3"; }, "grid.h.from", "number"},
        {[](json& j) { j["grid"]["h"].erase("steps"); }, "grid.h.steps", "required"},
        {[](json& j) { j["geometry"] = {{"aspect", 0}}; }, "geometry.aspect", "(0, 100]"},
        {[](json& j) { j["geometry"] = {{"H", 10}, {"H_over_h", 2}}; }, "geometry.H", "not both"},
        {[](json& j) { j["geometry"] = {{"Lz", 10}}; }, "geometry.Lz", "unknown key"},
        {[](json& j) { j["geometry"] = "tall"; }, "geometry", "object"},
        {[](json& j) { j["protocol"] = json::array(); }, "protocol", "object"},
        {[](json& j) { j["protocol"] = {{"t_max", -1}}; }, "protocol.t_max", "(0, 1e+07]"},
        {[](json& j) { j["protocol"] = {{"sample_dt", "0.5"}}; }, "protocol.sample_dt", "number"},
        {[](json& j) { j["protocol"] = {{"kick_dt", 0}}; }, "protocol.kick_dt", ""},
        {[](json& j) { j["protocol"] = {{"nl_skin", 1e300}}; }, "protocol.nl_skin", ""},
        {[](json& j) { j["protocol"] = {{"list_frame", "moving"}}; }, "protocol.list_frame", "\"fixed\" or \"flow\""},
        {[](json& j) { j["protocol"] = {{"list_frame", true}}; }, "protocol.list_frame", "string"},
        {[](json& j) { j["protocol"] = {{"T0_over_Ecb", -40}}; }, "protocol.T0_over_Ecb", ""},
        {[](json& j) { j["protocol"] = {{"seed", -1}}; }, "protocol.seed", "18446744073709551615"},
        {[](json& j) { j["protocol"] = {{"seed", 1.5}}; }, "protocol.seed", "integer"},
        {[](json& j) { j["protocol"] = {{"tolerance", 0}}; }, "protocol.tolerance", "(0, 1]"},
        {[](json& j) { j["protocol"] = {{"cpu_budget_s", -1}}; }, "protocol.cpu_budget_s", "[0, 1e+09]"},
        {[](json& j) { j["protocol"] = {{"max_runs", 0}}; }, "protocol.max_runs", "[1, 100000]"},
        {[](json& j) { j["protocol"] = {{"method", "newton"}}; }, "protocol.method", "bisection"},
        {[](json& j) { j["protocol"] = {{"F_guess_L", 0}}; }, "protocol.F_guess_L", ""},
        {[](json& j) { j["protocol"] = {{"F_guess", 1}, {"F_guess_L", 10}}; }, "protocol.F_guess", "not both"},
        {[](json& j) { j["protocol"] = {{"batch", 17}}; }, "protocol.batch", "[1, 16]"},
        {[](json& j) { j["protocol"] = {{"early_stop", 1}}; }, "protocol.early_stop", "true or false"},
        {[](json& j) { j["protocol"] = {{"budget", 10}}; }, "protocol.budget", "cpu_budget_s"},
        {[](json& j) { j["protocol"] = {{"F", 1}}; }, "protocol.F", "estimator"},
        {[](json& j) { j["protocol"] = {{"sample_dt", 1e-6}}; }, "protocol.sample_dt", "1e7 samples"},
        {[](json& j) { j["link"] = 6; }, "link", "object"},
        // Scene validation of each point, named by the point.
        {[](json& j) { j["grid"]["L"] = {10, 3}; }, "grid (L=3, h=3, E_cb=0.375, s_cb=0.0625).L", "box too small"},
        {[](json& j) { j["grid"]["h"] = {{"from", 0.001}, {"to", 7}, {"steps", 5}}; },
         "grid (L=10, h=0.001, E_cb=0.375, s_cb=0.0625).h", "no particle"},
        {[](json& j) { j["geometry"] = {{"H_over_h", 0.5}}; }, "grid (L=10, h=3, E_cb=0.375, s_cb=0.0625).H", "geometry.H_over_h"},
        {[](json& j) { j["geometry"] = {{"H", 5}}; }, "grid (L=10, h=7, E_cb=0.375, s_cb=0.0625).N", "fit"},
        // the hot start below start_height: above H; too low to hold N (h = 4 at L = 10: N = 978,
        // 978 pi/6 / (10 x 20 x 4.5) = 0.569 > 0.5; h = 3 gives 0.427 and passes)
        {[](json& j) { j["geometry"] = {{"H", 10.5}, {"start_height", 12}}; },
         "grid (L=10, h=3, E_cb=0.375, s_cb=0.0625).start_height", "<= H = 10.5"},
        {[](json& j) { j["geometry"] = {{"H", 10.5}, {"start_height", 4.5}}; },
         "grid (L=10, h=4, E_cb=0.375, s_cb=0.0625).start_height", "cannot hold N = 978"},
        {[](json& j) { j["geometry"] = {{"start_height", -1}}; }, "geometry.start_height", "(0, 1e+06]"},
        {[](json& j) { j["geometry"] = {{"start_height", "low"}}; }, "geometry.start_height", ""},
        {[](json& j) { j["grid"] = {{"L", 3000}, {"h", 3000}}; }, "grid (L=3000, h=3000, E_cb=0.375, s_cb=0.0625).N", "limit"},
    };
    for (const Case& c : cases) {
        json j = good_grid();
        c.edit(j);
        SCOPED_TRACE(c.field);
        expect_error(j, c.field, c.reason_part);
    }
    // Points: errors named by the point's index.
    const std::vector<Case> point_cases = {
        {[](json& j) { j["points"] = 3; }, "points", "list"},
        {[](json& j) { j["points"] = json::array(); }, "points", "empty"},
        {[](json& j) { j["points"][1] = 3; }, "points[1]", "object"},
        {[](json& j) { j["points"][1].erase("L"); }, "points[1].L", "required"},
        {[](json& j) { j["points"][1]["F"] = 2; }, "points[1].F", "estimator"},
        {[](json& j) { j["points"][1]["N"] = 2; }, "points[1].N", "unknown key"},
        {[](json& j) { j["points"][2]["s_cb"] = "0.05"; }, "points[2].s_cb", "number"},
        {[](json& j) { j["points"][2]["h"] = 0.0001; }, "points[2].h", "no particle"},
        {[](json& j) { j["points"][0]["L"] = 2; }, "points[0].L", "box too small"},
    };
    for (const Case& c : point_cases) {
        json j = good_points();
        c.edit(j);
        SCOPED_TRACE(c.field);
        expect_error(j, c.field, c.reason_part);
    }
}

TEST(Spec, AllErrorsAreCollected) {
    json j = good_grid();
    j.erase("name");
    j["priority"] = -3;
    j["grid"]["L"] = "ten";
    j["protocol"] = {{"t_max", "long"}, {"method", 1}, {"zzz", 0}};
    j["geometry"] = {{"aspect", -1}};
    const SpecParse p = parse_spec(j);
    for (const char* f : {"name", "priority", "grid.L", "protocol.t_max", "protocol.method", "protocol.zzz",
                          "geometry.aspect"})
        EXPECT_NE(find(p.errors, f), nullptr) << f << " missing in:\n" << all(p.errors);
}

TEST(Spec, PointErrorsAreListedForTwentyPointsThenCounted) {
    json j = good_grid();
    j["grid"] = {{"L", 10}, {"h", {{"from", 0.0001}, {"to", 0.0002}, {"steps", 30}}}};
    const SpecParse p = parse_spec(j);
    std::set<std::string> named;  // points with errors listed (each has two: h and H)
    for (const auto& e : p.errors)
        if (e.field.rfind("grid (", 0) == 0) named.insert(e.field.substr(0, e.field.rfind('.')));
    EXPECT_EQ(named.size(), 20u) << all(p.errors);
    const FieldError* rest = find(p.errors, "grid");
    ASSERT_NE(rest, nullptr) << all(p.errors);
    EXPECT_NE(rest->reason.find("10 more points"), std::string::npos) << rest->reason;
    // A protocol error that every point would raise is said once.
    j = good_grid();
    j["protocol"] = {{"sample_dt", 1e-6}};
    const SpecParse q = parse_spec(j);
    EXPECT_EQ(q.errors.size(), 1u) << all(q.errors);
}

TEST(Spec, ErrorListIsCapped) {
    json j = good_points();
    j["points"] = json::array();
    for (int i = 0; i < 500; ++i) j["points"].push_back({{"L", "x"}, {"h", "y"}, {"E_cb", 1}, {"s_cb", 0.01 + i * 1e-4}});
    const SpecParse p = parse_spec(j);
    EXPECT_EQ(p.errors.size(), 101u);
    EXPECT_EQ(p.errors.back().field, "(spec)");
    EXPECT_NE(p.errors.back().reason.find("900 more errors"), std::string::npos) << p.errors.back().reason;
}

TEST(Spec, PointJsonAndLabel) {
    const SpecParse p = parse_spec(good_points());
    ASSERT_TRUE(p.errors.empty());
    const PointSpec& pt = p.spec.points[2];
    EXPECT_EQ(point_label(pt), "L=10, h=4, E_cb=0.375, s_cb=0.05");
    const json j = spec_point_json(pt);
    EXPECT_EQ(j.at("L"), 10.0);
    EXPECT_EQ(j.at("h"), 4.0);
    EXPECT_EQ(j.at("E_cb"), 0.375);
    EXPECT_EQ(j.at("s_cb"), 0.05);
    EXPECT_EQ(j.at("aspect"), 2.0);
    EXPECT_EQ(j.at("H"), 6.0);
    EXPECT_EQ(j.at("N").get<std::int64_t>(), pt.scene.N);
    EXPECT_EQ(j.at("seed").get<std::uint64_t>(), pt.scene.seed);
    EXPECT_EQ(j.size(), 8u);
    EXPECT_EQ(format_spec_errors({{"grid.h", "is required"}}), "error: spec field 'grid.h': is required\n");
}

}  // namespace
}  // namespace wetsweep

namespace wetsweep {
namespace {
// protocol.observable: arrested by the horizon unless the verdicts are asked for; a stored point
// without the key (every point before it) measures the verdicts; a bad word names the field.
TEST(Spec, TheObservableIsArrestByHorizonByDefaultAndAStoredPointWithoutItMeasuresTheVerdicts) {
    auto parsed = [](const std::string& protocol) {
        return parse_spec_text(R"({"name": "o", "grid": {"L": 6, "h": 2}, "protocol": {)" + protocol + "}}");
    };
    const SpecParse def = parsed("");
    ASSERT_TRUE(def.errors.empty());
    EXPECT_EQ(def.spec.points.at(0).observable, Observable::ArrestByHorizon);
    const SpecParse verdict = parsed(R"("observable": "verdict")");
    ASSERT_TRUE(verdict.errors.empty());
    EXPECT_EQ(verdict.spec.points.at(0).observable, Observable::Verdict);
    const SpecParse bad = parsed(R"("observable": "rho")");
    ASSERT_EQ(bad.errors.size(), 1u);
    EXPECT_EQ(bad.errors[0].field, "protocol.observable");
    // Round trip through the stored row; a row without the key is read as the verdicts.
    EXPECT_EQ(point_spec_from_json(point_spec_json(def.spec.points.at(0))).observable, Observable::ArrestByHorizon);
    nlohmann::json row = nlohmann::json::parse(point_spec_json(def.spec.points.at(0)));
    row.erase("observable");
    EXPECT_EQ(point_spec_from_json(row.dump()).observable, Observable::Verdict);
}
}  // namespace
}  // namespace wetsweep
