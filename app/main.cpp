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
        "  wetsweep run SCENE.json --judge ...     (as the daemon runs it: stops when the outcome is plain)\n"
        "  wetsweep threshold POINT.json --out RESULT.json [--jobs N]\n"
        "  wetsweep serve [--db PATH] [--workers N] [--port P] [--host H --token T] [--web DIR]\n"
        "                 [--executor local|slurm] [--partition P] [--max-jobs K] [--poll-interval S]\n"
        "                 [--max-failures N] [--run-timeout S] [--checkpoint-every S] [--max-points N]\n"
        "  wetsweep submit SPEC.json [--db PATH] [--max-points N]\n"
        "  wetsweep status [ID] [--db PATH] [--json]\n"
        "  wetsweep cancel ID [--db PATH]\n"
        "  wetsweep export ID --csv [--points|--runs] [--db PATH]\n"
        "  wetsweep export --archive FILE [ID...] [--db PATH]   (every study when no id)\n"
        "  wetsweep import FILE [--db PATH]\n"
        "  wetsweep report ID... --out DIR [--db PATH]\n"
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
    if (cmd == "serve") return wetsweep::app::serve_command(argc - 1, argv + 1);
    if (cmd == "submit") return wetsweep::app::submit_command(argc - 1, argv + 1);
    if (cmd == "status") return wetsweep::app::status_command(argc - 1, argv + 1);
    if (cmd == "cancel") return wetsweep::app::cancel_command(argc - 1, argv + 1);
    if (cmd == "export") return wetsweep::app::export_command(argc - 1, argv + 1);
    if (cmd == "import") return wetsweep::app::import_command(argc - 1, argv + 1);
    if (cmd == "report") return wetsweep::app::report_command(argc - 1, argv + 1);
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
