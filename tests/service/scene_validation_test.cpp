// Scene files (orchestrator/spec/scene_json.hpp): every bad input is refused with an error naming its field;
// valid scenes derive N = round(0.64 L A L h / (pi / 6)) and H = 1.5 h. And a scene the
// validation accepts must be one the engine can start.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "orchestrator/spec/scene_json.hpp"
#include "engine/engine.hpp"
#include "engine/init.hpp"
#include "engine/scene.hpp"

namespace wetsweep {
namespace {


std::set<std::string> fields(const SceneParse& p) {
    std::set<std::string> f;
    for (const auto& e : p.errors) f.insert(e.field);
    return f;
}

// The text must be refused with an error naming `field`; any other error must name one of
// `also` (a consequence of the same mistake, e.g. no particle number once N is rejected), never
// a field that is fine.
void expect_refused(const std::string& text, const std::string& field, const std::set<std::string>& also = {}) {
    SceneParse p;
    ASSERT_NO_THROW(p = parse_scene_text(text)) << text;
    ASSERT_FALSE(p.errors.empty()) << "accepted: " << text;
    const std::set<std::string> f = fields(p);
    EXPECT_TRUE(f.count(field)) << text << " does not name " << field << ":\n" << format_errors(p.errors);
    for (const std::string& x : f)
        EXPECT_TRUE(x == field || also.count(x)) << text << " blames " << x << ":\n" << format_errors(p.errors);
    for (const auto& e : p.errors) EXPECT_FALSE(e.reason.empty()) << text;
}

TEST(SceneValidation, NegativeValuesNameTheirField) {
    expect_refused(R"({"L": -10, "h": 4, "F": 1})", "L");
    expect_refused(R"({"L": 10, "h": -4, "F": 1})", "h");
    expect_refused(R"({"L": 10, "h": 4, "F": -1})", "F");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "E_cb": -0.375})", "E_cb");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "aspect": -2})", "aspect");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "H": -6})", "H");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "t_max": -1})", "t_max");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "sample_dt": 0})", "sample_dt");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "kick_dt": -0.05})", "kick_dt");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "nl_skin": -0.4})", "nl_skin");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "T0_over_Ecb": 0})", "T0_over_Ecb");
    expect_refused(R"({"L": 10, "N": -5, "F": 1})", "N", {"h"});
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "seed": -1})", "seed");
}

TEST(SceneValidation, StartHeightIsCheckedAndWrittenOnlyWhenSet) {
    // L = 10, h = 3: N = 733, packing fraction 0.5 below a height of 3.838
    expect_refused(R"({"L": 10, "h": 3, "H": 7.5, "F": 1, "start_height": 8})", "start_height");
    expect_refused(R"({"L": 10, "h": 3, "H": 7.5, "F": 1, "start_height": 3.8})", "start_height");
    expect_refused(R"({"L": 10, "h": 3, "H": 7.5, "F": 1, "start_height": -2})", "start_height");
    expect_refused(R"({"L": 10, "h": 3, "H": 7.5, "F": 1, "start_height": "low"})", "start_height");
    const SceneParse ok = parse_scene_text(R"({"L": 10, "h": 3, "H": 7.5, "F": 1, "start_height": 4.5})");
    ASSERT_TRUE(ok.errors.empty()) << format_errors(ok.errors);
    EXPECT_EQ(ok.scene.start_height, 4.5);
    EXPECT_EQ(scene_to_json(ok.scene).at("start_height"), 4.5);
    // without it the scene's JSON (and so every run key) is what it was before the key existed
    const SceneParse plain = parse_scene_text(R"({"L": 10, "h": 3, "H": 7.5, "F": 1})");
    ASSERT_TRUE(plain.errors.empty());
    EXPECT_FALSE(scene_to_json(plain.scene).contains("start_height"));
    EXPECT_EQ(scene_to_json(plain.scene).size(), 15u);
}

TEST(SceneValidation, ListFrameIsCheckedAndWrittenOnlyWhenNotFixed) {
    expect_refused(R"({"L": 10, "h": 3, "F": 1, "list_frame": "moving"})", "list_frame");
    expect_refused(R"({"L": 10, "h": 3, "F": 1, "list_frame": 1})", "list_frame");
    const SceneParse flow = parse_scene_text(R"({"L": 10, "h": 3, "F": 1, "list_frame": "flow"})");
    ASSERT_TRUE(flow.errors.empty()) << format_errors(flow.errors);
    EXPECT_EQ(scene_to_json(flow.scene).at("list_frame"), "flow");
    EXPECT_TRUE(config_for(flow.scene).flow_frame);
    // "fixed" is the default: the scene's JSON, and so its run key, is what it was before
    const SceneParse fixed = parse_scene_text(R"({"L": 10, "h": 3, "F": 1, "list_frame": "fixed"})");
    ASSERT_TRUE(fixed.errors.empty());
    EXPECT_FALSE(scene_to_json(fixed.scene).contains("list_frame"));
    EXPECT_EQ(scene_to_json(fixed.scene), scene_to_json(parse_scene_text(R"({"L": 10, "h": 3, "F": 1})").scene));
    EXPECT_FALSE(config_for(fixed.scene).flow_frame);
}

TEST(SceneValidation, NotANumberNamesItsField) {
    // JSON has no NaN or infinity: a string stands in for them, and so does a number that
    // overflows a double
    expect_refused(R"({"L": "NaN", "h": 4, "F": 1})", "L");
    expect_refused(R"({"L": 10, "h": "Infinity", "F": 1})", "h");
    expect_refused(R"({"L": 10, "h": 4, "F": "nan"})", "F");
    for (const char* text : {R"({"L": 1e400, "h": 4, "F": 1})", R"({"L": 10, "h": 4, "F": 1, "E_cb": -1e400})"}) {
        SceneParse p;
        try {
            p = parse_scene_text(text);
        } catch (const std::exception& ex) {
            FAIL() << "parse_scene_text let an exception escape for " << text << ": " << ex.what();
        }
        ASSERT_FALSE(p.errors.empty()) << text;
        const std::string f = p.errors.front().field;
        EXPECT_TRUE(f == "L" || f == "E_cb" || p.errors.front().reason.find("1e400") != std::string::npos)
            << text << ": " << format_errors(p.errors);
    }
}

TEST(SceneValidation, BridgeRangeMustBePositiveAndAtMostARadius) {
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "s_cb": 0})", "s_cb");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "s_cb": -0.0625})", "s_cb");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "s_cb": 0.6})", "s_cb");
    EXPECT_TRUE(parse_scene_text(R"({"L": 10, "h": 4, "F": 1, "s_cb": 0.5})").errors.empty());
}

TEST(SceneValidation, ParticlesThatCannotFitBelowH) {
    // L = 10, A = 2, H = 3: volume 600, at most 0.64 * 600 / (pi / 6) = 733.4 spheres at rcp
    expect_refused(R"({"L": 10, "N": 2000, "H": 3, "F": 1})", "N");
    expect_refused(R"({"L": 10, "N": 734, "H": 3, "F": 1})", "N");
    // fits at rcp but leaves a mean packing fraction above 0.5: no room for the random start
    expect_refused(R"({"L": 10, "N": 700, "H": 3, "F": 1})", "H");
    // h given with an H too low for it
    expect_refused(R"({"L": 10, "h": 4, "H": 3, "F": 1})", "N");
    // and a box lower than 2: no room between floor and ceiling
    expect_refused(R"({"L": 10, "N": 10, "H": 1.5, "F": 1})", "H");
    // fine: 500 spheres in that box give 0.436
    EXPECT_TRUE(parse_scene_text(R"({"L": 10, "N": 500, "H": 3, "F": 1})").errors.empty());
}

TEST(SceneValidation, BoxTooSmallForTheCellList) {
    // each periodic side must hold 3 cells of 1 + s_cb + nl_skin = 1.4625 by default
    expect_refused(R"({"L": 4, "h": 4, "F": 1})", "L");
    expect_refused(R"({"L": 4.38, "h": 4, "F": 1})", "L");
    expect_refused(R"({"L": 6, "h": 4, "F": 1, "aspect": 0.7})", "L");  // L_y = 4.2
    expect_refused(R"({"L": 6, "h": 4, "F": 1, "nl_skin": 1.0})", "L");  // cell 2.0625
    EXPECT_TRUE(parse_scene_text(R"({"L": 4.4, "h": 4, "F": 1})").errors.empty());
}

TEST(SceneValidation, UnknownKeysAreRefused) {
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "Ecb": 0.375})", "Ecb");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "l": 10})", "l");
    // a key the caller handles itself is let through
    const SceneParse p = parse_scene_text(R"({"L": 10, "h": 4, "F": 1, "label": "x"})", {"label"});
    EXPECT_TRUE(p.errors.empty()) << format_errors(p.errors);
}

TEST(SceneValidation, RequiredFields) {
    expect_refused(R"({"h": 4, "F": 1})", "L");
    expect_refused(R"({"L": 10, "h": 4})", "F");
    expect_refused(R"({"L": 10, "F": 1})", "h");                 // neither h nor N
    expect_refused(R"({"L": 10, "h": 4, "N": 900, "F": 1})", "N");  // both
    const SceneParse p = parse_scene_text(R"({})");
    const std::set<std::string> f = fields(p);
    EXPECT_TRUE(f.count("L") && f.count("F")) << format_errors(p.errors);
    for (const std::string& x : f) EXPECT_TRUE(x == "L" || x == "F" || x == "h") << x;
}

TEST(SceneValidation, WrongTypes) {
    expect_refused(R"({"L": [10], "h": 4, "F": 1})", "L");
    expect_refused(R"({"L": 10, "h": true, "F": 1})", "h");
    expect_refused(R"({"L": 10, "h": 4, "F": null})", "F");
    expect_refused(R"({"L": 10, "h": 4, "F": {"value": 1}})", "F");
    expect_refused(R"({"L": 10, "N": 3.5, "F": 1})", "N", {"h"});
    expect_refused(R"({"L": 10, "N": "900", "F": 1})", "N", {"h"});
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "seed": 1.5})", "seed");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "seed": "abc"})", "seed");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "s_cb": "1/16"})", "s_cb");
}

TEST(SceneValidation, MalformedJson) {
    for (const char* text : {"", "{", R"({"L": 10, "h": 4, "F": 1)", R"({"L": 10,, "F": 1})", R"({L: 10})",
                             R"({"L": 10, "h": 4, "F": 1} trailing)", R"({"L": 1O})"}) {
        SceneParse p;
        ASSERT_NO_THROW(p = parse_scene_text(text)) << text;
        EXPECT_EQ(fields(p), std::set<std::string>{"(json)"}) << "'" << text << "'";
    }
    for (const char* text : {"[1, 2]", "10", R"("scene")", "null"}) {
        const SceneParse p = parse_scene_text(text);
        EXPECT_EQ(fields(p), std::set<std::string>{"(scene)"}) << text;
    }
}

// N = round(0.64 L (A L) h / (pi / 6)) and H = 1.5 h, computed here independently.
TEST(SceneValidation, ForceField) {
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "field": "sideways"})", "field");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "field": 1})", "field");
    expect_refused(R"({"L": 10, "h": 4, "F": 1, "field": ""})", "field");
    SceneParse p = parse_scene_text(R"({"L": 10, "h": 4, "F": 1})");
    ASSERT_TRUE(p.errors.empty());
    EXPECT_EQ(p.scene.field, "cosine");
    EXPECT_FALSE(config_for(p.scene).uniform_field);
    p = parse_scene_text(R"({"L": 10, "h": 4, "F": 1, "field": "uniform"})");
    ASSERT_TRUE(p.errors.empty()) << format_errors(p.errors);
    EXPECT_TRUE(config_for(p.scene).uniform_field);
    // and it survives the round trip through the scene as run
    const SceneParse q = parse_scene(scene_to_input_json(p.scene));
    ASSERT_TRUE(q.errors.empty()) << format_errors(q.errors);
    EXPECT_EQ(q.scene.field, "uniform");
}

TEST(SceneValidation, DerivedParticleNumberAndHeight) {
    struct Case {
        double L, aspect, h;
        long long N_by_hand;  // from a hand calculation
    };
    // 0.64 * 10 * 20 * 4 / 0.5235988 = 977.8 ; 0.64 * 12 * 24 * 3 / 0.5235988 = 1056.1 ;
    // 0.64 * 20 * 40 * 5 / 0.5235988 = 4889.2 ; the literature's L = 60, h = 5: 44003.2 ;
    // 0.64 * 10 * 15 * 2 / 0.5235988 = 366.7
    for (const Case c : {Case{10, 2, 4, 978}, Case{12, 2, 3, 1056}, Case{20, 2, 5, 4889}, Case{60, 2, 5, 44003},
                         Case{10, 1.5, 2, 367}}) {
        const std::string text = "{\"L\": " + std::to_string(c.L) + ", \"aspect\": " + std::to_string(c.aspect) +
                                 ", \"h\": " + std::to_string(c.h) + ", \"F\": 0.5}";
        const SceneParse p = parse_scene_text(text);
        ASSERT_TRUE(p.errors.empty()) << text << "\n" << format_errors(p.errors);
        const double pi = std::acos(-1.0);
        const long long N = std::llround(0.64 * c.L * (c.aspect * c.L) * c.h / (pi / 6.0));
        EXPECT_EQ(N, c.N_by_hand);
        EXPECT_EQ(p.scene.N, N) << text;
        EXPECT_DOUBLE_EQ(p.scene.H, 1.5 * c.h) << text;
        EXPECT_DOUBLE_EQ(p.scene.h, c.h);
        EXPECT_DOUBLE_EQ(p.scene.F, 0.5);
        // mean packing fraction of the default box: 0.64 / 1.5
        EXPECT_NEAR(N * (pi / 6.0) / (c.L * c.aspect * c.L * p.scene.H), 0.64 / 1.5, 0.002);
    }
    // N given instead of h: h is derived back, H given is kept
    const SceneParse p = parse_scene_text(R"({"L": 10, "N": 500, "H": 5, "F": 0})");
    ASSERT_TRUE(p.errors.empty()) << format_errors(p.errors);
    EXPECT_EQ(p.scene.N, 500);
    EXPECT_NEAR(p.scene.h, 500 * (std::acos(-1.0) / 6.0) / (0.64 * 10 * 20), 1e-12);
    EXPECT_EQ(p.scene.H, 5.0);
    // defaults of the model
    EXPECT_EQ(p.scene.E_cb, 0.375);
    EXPECT_EQ(p.scene.s_cb, 1.0 / 16.0);
    EXPECT_EQ(p.scene.aspect, 2.0);
    EXPECT_EQ(p.scene.T0_over_Ecb, 40.0);
}

// ---------------------------------------------------------------------------------------------
// A scene that passes validation must start: initial_state and the engine must accept it.

void expect_starts(Scene s, const std::string& what) {
    ASSERT_TRUE(complete_and_validate(s).empty()) << what;
    InitialState st;
    try {
        st = initial_state(s);
        Engine e(config_for(s), st.pos, st.vel);
        e.run(0.5);
        EXPECT_NO_THROW(e.check_invariants()) << what;
    } catch (const std::invalid_argument& ex) {
        FAIL() << what << " passes complete_and_validate but cannot start: " << ex.what();
    }
}

TEST(SceneStart, TypicalScenesStart) {
    for (double L : {6.0, 10.0}) {
        Scene s;
        s.L = L;
        s.h = 3;
        s.F = 1;
        ASSERT_TRUE(complete_and_validate(s).empty());
        const InitialState st = initial_state(s);
        ASSERT_EQ(st.pos.size(), static_cast<std::size_t>(s.N));
        Engine e(config_for(s), st.pos, st.vel);
        e.run(1.0);
        EXPECT_NO_THROW(e.check_invariants());
    }
}

TEST(SceneStart, SmallestBoxAcceptedByValidationStarts) {
    // 4.4 >= 3 (1 + 1/16 + 0.4) = 4.3875, so validation accepts it; the melt of the random
    // start (initial_state) runs without bridges with nl_skin = 0.5, i.e. cells of 1.5, and
    // needs L >= 4.5.
    Scene s;
    s.L = 4.4;
    s.h = 2;
    s.F = 0;
    expect_starts(s, "L = 4.4, h = 2");
}

TEST(SceneStart, BoxExactlyThreeCellsWideConstructs) {
    // L = 3 (1 + s_cb + nl_skin) in floating point passes the validation's L < 3 cell test, but
    // floor(L / (1 + s_cb + nl_skin)) can round to 2 in the engine.
    Scene s;
    s.s_cb = 0.125;
    s.nl_skin = 0.4;
    s.L = 3.0 * (1.0 + s.s_cb + s.nl_skin);
    s.h = 3;
    s.F = 0;
    expect_starts(s, "L = 3 (1 + s_cb + nl_skin) = 4.575 with s_cb = 1/8");
}

TEST(SceneStart, ThinBedStarts) {
    // h = 1.5, H = 2.25: box packing 0.427 like every default box, but two lattice layers only
    Scene s;
    s.L = 8;
    s.h = 1.5;
    s.F = 0;
    expect_starts(s, "L = 8, h = 1.5");
}

}  // namespace
}  // namespace wetsweep
