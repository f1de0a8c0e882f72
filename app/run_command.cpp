// `wetsweep run`: one engine run from a scene file to a result file, with periodic
// checkpoints and resumption. The arguments and the run itself are the run contract's
// (orchestrator/run/run_contract.hpp); this only maps its errors to exit codes.
#include <cstdio>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/usage.hpp"
#include "orchestrator/run/run_contract.hpp"

namespace wetsweep::app {

int run_command(int argc, char** argv) {
    RunInput in;
    try {
        in = parse_run_arguments(std::vector<std::string>(argv + 1, argv + argc));
    } catch (const RunInputError& ex) {
        return usage_error("run", ex.what());
    }
    try {
        run_to_result(in);
    } catch (const RunInputError& ex) {
        std::fprintf(stderr, "error: %s\n", ex.what());
        return 2;
    } catch (const std::exception& ex) {
        std::fprintf(stderr, "error: %s\n", ex.what());
        return 1;
    }
    return 0;
}

}  // namespace wetsweep::app
