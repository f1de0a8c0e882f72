// Moved to orchestrator/result_json.hpp with the run contract; this name stays for code written
// against the old place (tests/service_daemon_test.cpp on main). New code includes the new one.
#pragma once

#include "orchestrator/result_json.hpp"

namespace wetsweep::app {
using wetsweep::result_json;
}  // namespace wetsweep::app
