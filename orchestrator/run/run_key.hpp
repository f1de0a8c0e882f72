// What identifies a run: a hash of what determines its result (the scene with F and seed, the
// judging, the engine version). Two points asking for the same run share one row of the store.
#pragma once

#include <string>

namespace wetsweep {

std::string run_key(const std::string& scene_json, bool early_stop, const std::string& engine_version);

}  // namespace wetsweep
