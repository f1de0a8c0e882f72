#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "app/commands.hpp"

namespace {
void usage() {
    std::fputs(
        "wetsweep " WETSWEEP_VERSION " - event-driven wet granular shear flow\n"
        "usage:\n"
        "  wetsweep run SCENE.json --out RESULT.json [--checkpoint FILE --checkpoint-every SECONDS]\n"
        "                          [--resume FILE] [--check-every N]\n"
        "  wetsweep threshold POINT.json --out RESULT.json [--jobs N]\n"
        "  wetsweep bench [--events N] [--only reference|hardspheres|memory] [--nl-skin X]\n"
        "  wetsweep --version\n",
        stderr);
}
}  // namespace

int main(int argc, char** argv) {
    // Progress and logs go to stderr: stdout is kept for what a command prints as its answer.
    spdlog::set_default_logger(spdlog::stderr_color_mt("wetsweep"));
    if (argc < 2) {
        usage();
        return 2;
    }
    const std::string cmd = argv[1];
    if (cmd == "run") return wetsweep::app::run_command(argc - 1, argv + 1);
    if (cmd == "bench") return wetsweep::app::bench_command(argc - 1, argv + 1);
    if (cmd == "threshold") return wetsweep::app::threshold_command(argc - 1, argv + 1);
    if (cmd == "--version") {
        std::puts(WETSWEEP_VERSION);
        return 0;
    }
    if (cmd == "-h" || cmd == "--help" || cmd == "help") {
        usage();
        return 0;
    }
    std::fprintf(stderr, "error: unknown subcommand '%s'\n", cmd.c_str());
    usage();
    return 2;
}
