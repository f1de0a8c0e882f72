// The contract of one engine run, in one place: what a run is given (RunInput), the command
// line that carries it to a child process or a batch job (built and parsed here only), the
// one run loop (start or resume, checkpoints, judging, continuation to a longer horizon), and
// the result file it leaves (written and read back here only, versioned).
//
// `wetsweep run`, the local executor's children and the Slurm executor's jobs all go through
// run_to_result(); `wetsweep threshold` and the daemon start their runs as such jobs.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "orchestrator/measure/outcome.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep {

struct RunInput {
    std::string scene_path;            // the scene file (JSON, with F)
    std::string out_path;              // result.json
    std::string checkpoint_path;       // "": no checkpoints
    double checkpoint_every_s = 60;    // wall-clock seconds between checkpoints
    std::string resume_path;           // "": start afresh; else go on from this checkpoint (it must
                                       // belong to the scene; usually checkpoint_path itself)
    double t_max = 0;                  // > 0: run to this horizon instead of the scene's t_max (a
                                       // continuation of an undecided run, resumed from its checkpoint)
    bool judge = false;                // apply the arrest criterion (and stop when it has decided)
    CriterionParams criterion;         // early_stop
    std::uint64_t check_every = 0;     // debug: check every invariant after this many events
};

// Input the run cannot use (unreadable or invalid scene, foreign checkpoint): exit code 2.
class RunInputError : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

// The arguments after `wetsweep run`, and back. parse_run_arguments throws RunInputError
// naming the bad argument; parse(arguments(x)) == x.
std::vector<std::string> run_arguments(const RunInput& in);
RunInput parse_run_arguments(const std::vector<std::string>& args);

// A daemon's job (scene.json, result.json and checkpoint.bin in its directory, judged; with
// early_stop false judged but never stopped before t_max, as its point's protocol says): the
// input, and the whole command line with the binary first.
RunInput job_run_input(bool resume, double t_max, double checkpoint_every_s, bool early_stop);
std::vector<std::string> job_command_line(const std::string& wetsweep_binary, const RunInput& in);

// The run loop: starts the scene (or resumes it from its checkpoint), checkpoints every
// checkpoint_every_s and at the end, feeds every sample to the criterion (after a resume it
// first replays the samples the checkpoint holds, so a resumed or continued run stops exactly
// where an uninterrupted one would) and writes out_path atomically. Throws RunInputError for
// bad input (nothing written), std::runtime_error for a failure while running.
void run_to_result(const RunInput& in);

// result.json: version 1 is the file of wetsweep 0.1 (no format_version key); version 2 adds
// format_version, "run" (judging and horizon) and perf.resumed_from_t (where this attempt
// began, when it was resumed). Reading a file of an
// unknown version, or a missing or incomplete one, throws std::runtime_error naming it.
constexpr int kResultFormatVersion = 2;
RunResult read_run_result(const std::string& dir);
// A result file as a record to judge again (`wetsweep judge`): its scene, its samples and the
// verdicts it was written with. Throws std::runtime_error naming the file and what is missing
// or wrong (a series without a column the criteria read, an invalid scene).
struct RecordedRun {
    Scene scene;
    std::vector<Sample> samples;
    bool judged = false, has_rho = false;  // it carries a verdict, and a second opinion
    Verdict verdict, verdict_rho;          // as written
    bool early_stop = true;                // how it was run (a result without "run": true)
};
RecordedRun read_recorded_run(const std::string& result_path);
// The samples of a series as stored (result.json's "series", a run's series_json): every
// column a criterion reads. Throws std::runtime_error naming the first column missing.
std::vector<Sample> samples_of_series(const std::string& series_json);

// Only perf.cpu_s of a result file, of any version; 0 when the file or the value is missing.
double read_result_cpu_s(const std::string& path);

}  // namespace wetsweep
