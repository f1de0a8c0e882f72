#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "app/commands.hpp"
#include "app/usage.hpp"

namespace {
struct Command {
    const char* name;
    int (*fn)(int, char**);
};

// The subcommands, in the order `wetsweep --help` lists them (their usage: app/usage.cpp).
const Command kCommands[] = {
    {"run", wetsweep::app::run_command},
    {"threshold", wetsweep::app::threshold_command},
    {"serve", wetsweep::app::serve_command},
    {"submit", wetsweep::app::submit_command},
    {"status", wetsweep::app::status_command},
    {"cancel", wetsweep::app::cancel_command},
    {"priority", wetsweep::app::priority_command},
    {"retry", wetsweep::app::retry_command},
    {"export", wetsweep::app::export_command},
    {"import", wetsweep::app::import_command},
    {"gc", wetsweep::app::gc_command},
    {"report", wetsweep::app::report_command},
    {"judge", wetsweep::app::judge_command},
    {"bench", wetsweep::app::bench_command},
};

void overview(std::FILE* to) {
    std::fputs("wetsweep " WETSWEEP_VERSION " - event-driven wet granular shear flow\n"
               "usage: wetsweep COMMAND [ARGS]    (wetsweep COMMAND --help: its usage and options)\n"
               "commands:\n",
               to);
    for (const Command& c : kCommands) {
        const char* s = wetsweep::app::command_summary(c.name);
        std::fprintf(to, "  %-10s %s\n", c.name, s ? s : "");
    }
    std::fputs("  --version  the version\n", to);
}

bool is_help(const char* a) { return std::strcmp(a, "-h") == 0 || std::strcmp(a, "--help") == 0; }
}  // namespace

int main(int argc, char** argv) {
    // Progress and logs go to stderr: stdout is kept for what a command prints as its answer.
    spdlog::set_default_logger(spdlog::stderr_color_mt("wetsweep"));
    if (argc < 2) {
        overview(stderr);
        return 2;
    }
    std::string cmd = argv[1];
    if (cmd == "--version") {
        std::puts(WETSWEEP_VERSION);
        return 0;
    }
    if (is_help(argv[1]) || cmd == "help") {
        if (argc < 3) {
            overview(stdout);
            return 0;
        }
        if (!wetsweep::app::command_usage(argv[2])) {
            std::fprintf(stderr, "error: unknown subcommand '%s'\n", argv[2]);
            overview(stderr);
            return 2;
        }
        std::fputs(wetsweep::app::command_usage(argv[2]), stdout);
        return 0;
    }
    for (const Command& c : kCommands) {
        if (cmd != c.name) continue;
        // -h or --help anywhere after the subcommand: its usage, nothing else done.
        for (int a = 2; a < argc; ++a)
            if (is_help(argv[a])) {
                const char* u = wetsweep::app::command_usage(c.name);
                std::fputs(u ? u : "", stdout);
                return u ? 0 : 1;
            }
        return c.fn(argc - 1, argv + 1);
    }
    std::fprintf(stderr, "error: unknown subcommand '%s'\n", cmd.c_str());
    overview(stderr);
    return 2;
}
