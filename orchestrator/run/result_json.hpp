// The result file of one run: the scene as run, time series, energy ledger, counters,
// profiles and wall forces. Everything in it is a function of the scene and seed alone
// (perf, the only timing-dependent part, is added by the caller: orchestrator/run/run_contract.cpp,
// which also reads the file back).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "engine/engine.hpp"
#include "engine/scene.hpp"

namespace wetsweep {

nlohmann::json result_json(const Engine& e, const Scene& scene, const std::string& stop_reason);

}  // namespace wetsweep
