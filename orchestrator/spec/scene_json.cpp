#include "orchestrator/spec/scene_json.hpp"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "orchestrator/spec/spec.hpp"

namespace wetsweep {

using nlohmann::json;

namespace {
const char* type_name(const json& v) {
    return v.type_name();
}
}  // namespace

SceneParse parse_scene(const json& j, const std::vector<std::string>& allow) {
    SceneParse out;
    Scene& s = out.scene;
    auto& err = out.errors;
    if (!j.is_object()) {
        err.push_back({"(scene)", std::string("must be a JSON object, got ") + type_name(j)});
        return out;
    }
    const std::set<std::string> allowed(allow.begin(), allow.end());
    bool has_L = false, has_F = false;
    auto number = [&](const std::string& key, const json& v, double& dst) {
        if (!v.is_number()) {
            err.push_back({key, std::string("must be a number, got ") + type_name(v)});
            return;
        }
        dst = v.get<double>();
    };
    auto integer = [&](const std::string& key, const json& v, auto& dst, double max) {
        // is_number_integer() holds for unsigned values too: test unsigned first, so that a
        // seed above 2^63 is not read as a negative int64.
        if (!v.is_number_integer() || (!v.is_number_unsigned() && v.get<std::int64_t>() < 0)) {
            err.push_back({key, std::string("must be a non-negative integer, got ") + v.dump()});
            return;
        }
        if (v.is_number_unsigned() ? static_cast<double>(v.get<std::uint64_t>()) > max : false) {
            err.push_back({key, "is too large"});
            return;
        }
        dst = v.get<std::remove_reference_t<decltype(dst)>>();
    };
    for (auto it = j.begin(); it != j.end(); ++it) {
        const std::string& k = it.key();
        const json& v = it.value();
        if (k == "L") { number(k, v, s.L); has_L = true; }
        else if (k == "aspect") number(k, v, s.aspect);
        else if (k == "h") number(k, v, s.h);
        else if (k == "N") integer(k, v, s.N, 9.2e18);
        else if (k == "H") number(k, v, s.H);
        else if (k == "start_height") number(k, v, s.start_height);
        else if (k == "E_cb") number(k, v, s.E_cb);
        else if (k == "s_cb") number(k, v, s.s_cb);
        else if (k == "F") { number(k, v, s.F); has_F = true; }
        else if (k == "field") {
            if (v.is_string()) s.field = v.get<std::string>();
            else err.push_back({k, std::string("must be a string, got ") + type_name(v)});
        }
        else if (k == "list_frame") {
            if (v.is_string()) s.list_frame = v.get<std::string>();
            else err.push_back({k, std::string("must be a string, got ") + type_name(v)});
        }
        else if (k == "seed") integer(k, v, s.seed, 1.9e19);
        else if (k == "t_max") number(k, v, s.t_max);
        else if (k == "sample_dt") number(k, v, s.sample_dt);
        else if (k == "T0_over_Ecb") number(k, v, s.T0_over_Ecb);
        else if (k == "kick_dt") number(k, v, s.kick_dt);
        else if (k == "nl_skin") number(k, v, s.nl_skin);
        else if (!allowed.count(k)) err.push_back({k, "unknown key"});
    }
    if (!has_L) err.push_back({"L", "is required"});
    if (!has_F && !allowed.count("F")) err.push_back({"F", "is required"});
    // Value checks too, so that one answer lists every problem; a field already reported
    // (wrong type, missing) is not reported again for the default it was left at.
    std::set<std::string> reported;
    for (const auto& e : err) reported.insert(e.field);
    for (auto& e : complete_and_validate(s))
        if (!reported.count(e.field)) err.push_back(std::move(e));
    return out;
}

SceneParse parse_scene_text(const std::string& text, const std::vector<std::string>& allow) {
    json j;
    // A scene is flat; its text comes from users, the store and archives (stored JSON's bounds).
    if (std::string why = stored_json_error(text); !why.empty()) {
        SceneParse out;
        out.errors.push_back({"(json)", std::move(why)});
        return out;
    }
    try {
        j = json::parse(text);
    } catch (const json::out_of_range& e) {  // a number beyond the range of a double
        SceneParse out;
        out.errors.push_back({"(json)", std::string("number out of range: ") + e.what()});
        return out;
    } catch (const json::exception& e) {
        SceneParse out;
        out.errors.push_back({"(json)", std::string("malformed JSON: ") + e.what()});
        return out;
    }
    return parse_scene(j, allow);
}

json scene_to_json(const Scene& s) {
    json j{{"L", s.L},           {"aspect", s.aspect},   {"h", s.h},         {"N", s.N},
                {"H", s.H},           {"E_cb", s.E_cb},       {"s_cb", s.s_cb},   {"F", s.F},       {"field", s.field},
                {"seed", s.seed},     {"t_max", s.t_max},     {"sample_dt", s.sample_dt},
                {"T0_over_Ecb", s.T0_over_Ecb}, {"kick_dt", s.kick_dt}, {"nl_skin", s.nl_skin}};
    // Only when set: a scene without it keeps its JSON, and so its run key.
    if (s.start_height != 0.0) j["start_height"] = s.start_height;
    if (s.list_frame != "fixed") j["list_frame"] = s.list_frame;
    return j;
}

std::string format_errors(const std::vector<FieldError>& errors) {
    std::string out;
    for (const auto& e : errors) out += "error: scene field '" + e.field + "': " + e.reason + "\n";
    return out;
}

json scene_to_input_json(const Scene& s) {
    json j = scene_to_json(s);
    j.erase("N");
    return j;
}

}  // namespace wetsweep
