#include "orchestrator/run/run_key.hpp"

#include <cstdio>

#include "engine/hash.hpp"

namespace wetsweep {

std::string run_key(const std::string& scene_json, bool early_stop, const std::string& engine_version) {
    // The judging is part of what a run is: runs judged before the E_y* rule (plain "judge")
    // are not reused for verdicts they never had.
    const std::string what =
        engine_version + "\n" + scene_json + "\n" + (early_stop ? "judge:ey_star+rho" : "judge:ey_star+rho,no-early-stop");
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a(what)));
    return buf;
}

}  // namespace wetsweep
