// Scene files: JSON text <-> Scene, with an error naming the field for everything wrong
// (unknown keys, wrong types, bad values). Uses the forward header only: the JSON library's
// full header stays inside the .cpp files that need it.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "engine/scene.hpp"

namespace wetsweep {

struct SceneParse {
    Scene scene;
    std::vector<FieldError> errors;  // empty: scene is complete and valid
};

// Parses and validates; `allow` lists extra top-level keys the caller handles itself (they
// are left out of the scene, not rejected).
SceneParse parse_scene(const nlohmann::json& j, const std::vector<std::string>& allow = {});
SceneParse parse_scene_text(const std::string& text, const std::vector<std::string>& allow = {});

// The scene as run: every field, including the derived N, h and H.
nlohmann::json scene_to_json(const Scene& s);
// The scene as an input file that parses back to the same scene: like scene_to_json but
// without N, which the parser derives from h again (giving both is an error).
nlohmann::json scene_to_input_json(const Scene& s);

std::string format_errors(const std::vector<FieldError>& errors);

}  // namespace wetsweep
