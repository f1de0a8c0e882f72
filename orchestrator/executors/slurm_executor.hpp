// SlurmExecutor: engine runs as Slurm batch jobs on a cluster that shares the filesystem with
// the daemon (job directories must be visible under the same path on the compute nodes).
//
// start(job) writes DIR/job.sh, which (in DIR) runs the run contract's command line
// (orchestrator/run/run_contract.hpp: job_command_line, then run_flags), every word quoted,
//     'WETSWEEP' 'run' 'scene.json' '--out' 'result.json' '--judge' '--checkpoint' ... >stdout.log 2>stderr.log
// under coreutils' `timeout` when the job has a timeout, then writes the command's exit status
// to DIR/exit_code (through exit_code.tmp and a rename) and the node's name to DIR/host.
//
// Submission. Starts are bundled: those made within bundle_window_s of the first pending one
// (and at the latest at the next poll()) go to sbatch as one job array
//     sbatch --parsable --job-name=PREFIXa<token> --array=0-(n-1)%k DIR0/array.sh
// (n at most the cluster's MaxArraySize, read once with `scontrol show config`, 1001 when that
// fails; k = min(n, max_jobs)); array.sh maps SLURM_ARRAY_TASK_ID to the job directories and is
// copied by sbatch at submission. A bundle of one, or bundle_window_s <= 0, is a plain job
//     sbatch --parsable --job-name=PREFIX<run_id> --chdir=DIR --output=DIR/slurm.out DIR/job.sh
// Both get --no-requeue (one Slurm job is one attempt), --time = ceil(timeout_s / 60) + 1
// minutes when timeout_s > 0 (a backstop: job.sh's own `timeout` fires first, to the second)
// and --partition when one is given, then sbatch_args. DIR/slurm_job records "NAME TASK [ID]"
// (TASK -1 for a plain job), so that adopt() finds the job again.
//
// poll(): at most one `squeue -h -r -t all --me -o "%i|%j|%T|%N"` per poll_interval_s for all
// jobs, rows filtered by the name prefix. A job still pending or running goes on. A job in a
// final state, or no longer listed, has ended: by DIR/exit_code (0 Succeeded; 124 TimedOut;
// 128+n Killed "signal n"; anything else EngineError "exit code N"); without one, after one
// more round (the file may be late on a network filesystem), by the state Slurm showed: TIMEOUT
// or DEADLINE TimedOut, otherwise Killed; for a job no longer listed `sacct` is asked once for
// all such jobs when the cluster keeps accounting, and else the detail is "vanished from queue
// without exit code". A job canceled through cancel() is Canceled whatever it left. cpu_s comes
// from DIR/result.json's perf.cpu_s when that file was written by this attempt, else 0; host
// from squeue, else DIR/host. Each command runs without a shell and with command_timeout_s:
// when squeue fails or hangs a warning is logged and no job is declared ended that round. A
// failed sbatch is resolved by the next good squeue: the job is followed if it is listed under
// its name after all (sbatch may have timed out after submitting), else it ends Killed with
// "sbatch failed: ...".
//
// adopt(in_flight): one squeue (three tries). A job is followed when the queue lists it as
// pending or running, found by the id in DIR/slurm_job or else by its name (PREFIX<run_id>, or
// the array name and task recorded in DIR/slurm_job). A job that has left the queue, or is listed
// in a final state under the recorded id, is adopted too when DIR/exit_code is present or the
// recorded id is listed in a final state: the next poll() reports it as ended. Any other job is
// not adopted (the daemon starts it again). When squeue cannot be run at all, every job is
// adopted and later polls sort them out, so that no run is ever started twice.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "orchestrator/executors/executor.hpp"

namespace wetsweep {

struct SlurmExecutorOptions {
    std::string wetsweep;                     // absolute path of the wetsweep binary (on the nodes too)
    std::string partition;                    // empty: the cluster's default partition
    int max_jobs = 64;                        // jobs in flight (queued or running): capacity()
    double poll_interval_s = 2;               // at most one squeue this often
    std::string name_prefix;                  // job-name prefix of this daemon's database: slurm_job_prefix()
    std::vector<std::string> sbatch_args;     // extra sbatch arguments, e.g. {"--mem=2G"}
    std::vector<std::string> run_flags;       // extra arguments after the run contract's own (tests)
    double checkpoint_every_s = 30;
    double bundle_window_s = 0.5;             // starts this close go out as one array; <= 0: one job each
    double command_timeout_s = 20;            // limit of each sbatch/squeue/scancel/sacct/scontrol call
    std::string sbatch = "sbatch", squeue = "squeue", scancel = "scancel", sacct = "sacct",
                scontrol = "scontrol";        // commands (PATH is searched); tests put fakes here
};

// "ws-" and 8 hex digits of a hash of the database's path, and "-": the job names of one
// daemon's database, e.g. "ws-1a2b3c4d-42".
std::string slurm_job_prefix(const std::string& db_path);

class SlurmExecutor : public Executor {
public:
    explicit SlurmExecutor(SlurmExecutorOptions options);  // throws std::invalid_argument
    ~SlurmExecutor() override;
    SlurmExecutor(const SlurmExecutor&) = delete;
    SlurmExecutor& operator=(const SlurmExecutor&) = delete;

    int capacity() const override;
    void start(const Job& job) override;
    std::vector<Finished> poll() override;
    void cancel(std::int64_t run_id) override;
    std::vector<std::int64_t> adopt(const std::vector<Job>& in_flight) override;

    // Jobs followed (pending submission, queued or running).
    std::size_t in_flight() const { return jobs_.size(); }

private:
    using Clock = std::chrono::steady_clock;
    struct Tracked {
        Job job;
        std::string name;          // Slurm job name
        int task = -1;             // index in its array, -1 for a plain job
        std::string slurm_id;      // "123" or "123_4"; empty while unknown
        bool submitted = false;    // sbatch has been run for it (or it was adopted)
        std::string submit_error;  // sbatch failed: resolved by the next good squeue
        bool cancel_requested = false;
        bool cancel_sent = false;
        bool ended_at_adopt = false;
        int rounds_without_exit_code = 0;
        std::string host;
        std::string last_state;
    };
    struct Row {
        std::string id, name, state, node;
    };

    void flush();
    void submit_plain(Tracked& t);
    void submit_array(const std::vector<std::int64_t>& ids);
    std::vector<std::string> common_sbatch_args(double timeout_s) const;
    void poll_queue(std::vector<Finished>& out);
    bool query_queue(std::vector<Row>& rows);
    void read_cluster_config();
    void send_cancel(Tracked& t);
    Finished finish(const Tracked& t, const std::string& state, const std::string& sacct_state) const;

    SlurmExecutorOptions opt_;
    std::map<std::int64_t, Tracked> jobs_;
    std::vector<std::int64_t> pending_;   // started, not yet submitted (in start order)
    Clock::time_point pending_since_{};
    std::vector<Finished> ready_;         // ended without needing the queue (failed start, ...)
    bool have_last_query_ = false;
    Clock::time_point last_query_{};
    bool config_read_ = false;
    int max_array_size_ = 1001;
    bool accounting_ = true;              // sacct may know; false once it is known not to
    std::uint64_t bundles_ = 0;
};

}  // namespace wetsweep
