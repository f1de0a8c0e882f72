// The job manager: turns the store's studies into engine runs and their results into F_ex
// estimates. It keeps almost nothing in memory: every decision is read from and written to
// the store, one transaction per state change, so a daemon killed at any moment continues
// where it was when started again (recover()).
//
// ## How a point advances (deterministically)
// The rules of a point's life are in orchestrator/point/ (point.hpp: decide(); its README says
// which rule is where): the daemon reads a point once, asks decide() what to do, and applies
// the decision in one transaction. Rounds, continuations and the priors learned across a study
// (the step's width, where it lies: point/study_prior.hpp) are explained there; the daemon only
// makes them happen. A point proceeds in rounds,
// each proposed from all finished runs of the point in a canonical order, so the runs of a
// point do not depend on which worker was free when, how many workers there are, or how often
// the daemon was restarted (the one exception: a CPU budget that binds).
//
// ## Runs
// A run is started as a job of the executor (a child process, or a Slurm batch job) in its own
// directory with scene.json. A job that ends badly (engine error, killed, timed out) is
// retried up to max_failures times — resumed from its last checkpoint when killed or timed
// out, from the start after an engine error (its checkpoint is not trusted then) — and then
// marked failed with its reason; a point with a failed run is marked failed (its study goes
// on with its other points). Identical runs (same scene, seed, judging, engine version) are
// computed once: a point asking for a run another point already has shares it.
//
// ## Recovery (on start)
// Runs recorded as running: those the executor still follows (Slurm) are adopted; for the
// others, a complete result.json in the run's directory (the child finished while the daemon
// was down) is recorded as is, and the rest go back to the queue, to be resumed from their
// checkpoints. A finished run is never run again.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "orchestrator/daemon/retention.hpp"
#include "engine/version.hpp"
#include "orchestrator/executors/executor.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/point/point.hpp"
#include "orchestrator/run/run_key.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep {

struct DaemonOptions {
    int max_failures = 3;      // bad endings of one run before it is marked failed
    double run_timeout_s = 0;  // wall-clock limit of one attempt (<= 0: none)
    std::string engine_version = kEngineVersion;  // part of every run key
    // Which checkpoints a run keeps when it finishes (orchestrator/daemon/retention.hpp).
    KeepCheckpoints keep_checkpoints = KeepCheckpoints::Undecided;
};

struct DaemonStats {
    std::atomic<int> workers{0}, busy{0}, queued{0};
};

class Daemon {
public:
    Daemon(Store& store, Executor& executor, DaemonOptions opt = {});
    // Call once before the first tick: adopts or requeues what an earlier daemon left running.
    void recover();
    // One pass: collect finished jobs, cancel unwanted ones, advance points, start runs.
    // Returns true when something changed.
    bool tick();
    // Call once as the daemon stops (a signal), before the executor goes: the runs that die with
    // the daemon are queued again, with the CPU of their interrupted attempt booked (a restart
    // resumes them from their last checkpoint). Returns how many were stopped so.
    int stop();
    const DaemonStats& stats() const { return stats_; }

private:
    void finish(const Finished& f);
    void retain(std::int64_t run_id);
    void advance(const PointRow& p);
    void start(const RunRow& r);
    const PointSpec& spec_of(const PointRow& p);
    PointState state_of(const PointRow& p);
    std::optional<Twin> twin_of(const PointRow& p, const PointSpec& spec);
    bool freeze_study_priors(std::int64_t study_id);
    std::vector<PointState> study_states(std::int64_t study_id);

    Store& store_;
    Executor& exec_;
    DaemonOptions opt_;
    DaemonStats stats_;
    std::set<std::int64_t> in_flight_;    // run ids the executor is running for us
    std::set<std::int64_t> canceling_;    // of those, asked to stop
    std::set<std::int64_t> dirty_;        // points to look at in the next pass
    std::set<std::int64_t> prior_studies_;  // studies whose priors may be frozen after this pass
    bool all_dirty_ = true;
    std::int64_t last_study_id_ = 0;      // the newest study seen: those after it are new
    bool runnable_stale_ = true;          // runs may have become startable since the last look
    std::map<std::int64_t, PointSpec> specs_;  // parsed point_json, by point id
    StoreWatch outside_;                       // an import or a retry makes every point worth a look
};

}  // namespace wetsweep
