// `wetsweep report`: placeholder until the report lands.
#include <cstdio>

#include "app/commands.hpp"

namespace wetsweep::app {
int report_command(int, char**) {
    std::fputs("error: wetsweep report is not available yet\n", stderr);
    return 2;
}
}  // namespace wetsweep::app
