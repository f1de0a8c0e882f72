// The subcommands of the wetsweep executable. Each returns the process exit code:
// 0 success, 1 failure while running, 2 bad input (nothing written).
#pragma once

namespace wetsweep::app {

int run_command(int argc, char** argv);
int bench_command(int argc, char** argv);
int threshold_command(int argc, char** argv);
int serve_command(int argc, char** argv);
int submit_command(int argc, char** argv);
int status_command(int argc, char** argv);
int cancel_command(int argc, char** argv);
int priority_command(int argc, char** argv);
int retry_command(int argc, char** argv);
int export_command(int argc, char** argv);
int import_command(int argc, char** argv);
int gc_command(int argc, char** argv);
int report_command(int argc, char** argv);
int judge_command(int argc, char** argv);

}  // namespace wetsweep::app
