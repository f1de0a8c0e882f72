// Where engine runs execute. The daemon hands each run to an executor as a job: a directory
// holding scene.json, in which the job runs the command line of the run contract
// (orchestrator/run/run_contract.hpp: job_command_line), judged, checkpointing to checkpoint.bin,
// as a process of its own (so a crash or a hang never takes the daemon down). The executor
// reports how each job ended; reading result.json and deciding on retries is the daemon's job.
// Two implementations: LocalExecutor (child processes of the daemon) and SlurmExecutor
// (batch jobs on a cluster sharing the filesystem).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace wetsweep {

struct Job {
    std::int64_t run_id = 0;
    std::string dir;         // absolute path; scene.json is in it
    bool resume = false;     // checkpoint.bin exists and belongs to this run: go on from it
    double timeout_s = 0;    // wall-clock limit of this attempt (<= 0: none)
    std::string label;       // for names and logs, e.g. "s3-p12-r40" (study, point, run)
    double t_max = 0;        // > 0: a continuation, resumed to this horizon instead of the scene's t_max
    bool early_stop = true;  // false: judged, but run to t_max even once decided (protocol.early_stop)
};

enum class JobEnd {
    Succeeded,   // exit code 0: result.json is complete
    EngineError, // exit code 1 or 2: the engine or its input failed (stderr.log says why)
    Killed,      // ended by a signal (or vanished from the cluster's queue)
    TimedOut,    // exceeded timeout_s and was killed by the executor
    Canceled,    // stopped through cancel()
    Stopped,     // ended by stop(), as the daemon stops: its run resumes at the next start
};

struct Finished {
    std::int64_t run_id = 0;
    JobEnd end = JobEnd::Killed;
    std::string detail;   // "exit code 1", "signal 9", "TIMEOUT", ...
    double cpu_s = 0;     // CPU seconds of this attempt when known (0 when not)
    std::string host;     // where it ran
};

const char* to_string(JobEnd e);

class Executor {
public:
    virtual ~Executor() = default;
    // Jobs that may be in flight at once.
    virtual int capacity() const = 0;
    virtual void start(const Job& job) = 0;
    // Jobs that ended since the last call (never blocks for long).
    virtual std::vector<Finished> poll() = 0;
    // Stops a job; it is reported by a later poll() as Canceled. Unknown ids are ignored.
    virtual void cancel(std::int64_t run_id) = 0;
    // After a restart of the daemon: the jobs of an earlier daemon that still run. Jobs listed
    // here are followed by poll() as if started by this daemon; any other job recorded as in
    // flight is gone and must be started again. (A local executor's children die with their
    // daemon, so it returns none.)
    virtual std::vector<std::int64_t> adopt(const std::vector<Job>& in_flight) = 0;
    // The daemon stops: the jobs that die with it are ended now and reported as Stopped, with
    // the CPU they used, so that an interrupted attempt's CPU is booked; a job that had ended by
    // itself first is reported as poll() would. Jobs that go on without the daemon (a cluster's,
    // adopted at the next start) are neither touched nor reported.
    virtual std::vector<Finished> stop() { return {}; }
};

}  // namespace wetsweep
