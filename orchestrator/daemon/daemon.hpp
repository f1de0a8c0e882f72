// The job manager: turns the store's studies into engine runs and their results into F_ex
// estimates. It keeps almost nothing in memory: every decision is read from and written to
// the store, one transaction per state change, so a daemon killed at any moment continues
// where it was when started again (recover()).
//
// ## How a point advances (deterministically)
// A point proceeds in rounds. In round r the estimator proposes `batch` amplitudes at once
// (orchestrator/measure/estimator.hpp: the first the most informative, each further one chosen as if
// the earlier outcomes were known), one run each; round r + 1 is proposed only when every run
// of round r has finished, from all finished runs of the point in a canonical order. The runs
// of a point therefore do not depend on which worker was free when, how many workers there
// are, or how often the daemon was restarted: the same spec gives the same runs and the same
// F_ex (the one exception: a CPU budget that binds, since CPU time is measured). Workers stay
// busy by working on several points, and several studies, at once.
//
// ## Continuations
// A done run undecided at its horizon (t_max at first) whose checkpoint is at hand may be
// continued, in a later round, to twice that horizon (at most the point's t_max_long): it goes
// back to the queue as the same run (same id and run key: the same trajectory, resumed from its
// checkpoint with a longer t_max), and the point waits for it as for a new run. Which runs a
// round continues and which amplitudes it adds is one estimator call (plan_round) on the
// finished runs in canonical order, so continuations keep a point independent of timing too.
// The round (point update, continued runs, new runs) is one transaction. A point sees each run
// at the horizon it watches it to (point_runs.horizon): a run continued further for another
// point is, for this one, what it was then (runs.continued_from keeps that), so a study
// submitted again, or imported elsewhere, takes the same rounds from the stored runs and
// computes nothing. A run whose checkpoint is not at hand (an imported one) is computed from
// its start to the new horizon: the same trajectory.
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
// ## A width prior learned across the study (protocol.w_prior = "study")
// Every point of such a study starts with the flat prior. A point that is a pilot (bracketed
// with kWidthPriorPilotRuns decided runs, estimator.hpp) and not done waits for the others;
// once every point of the study is a pilot or has finished, the prior of each waiting point is
// fitted from the others' runs at that moment (fit_width_prior) and frozen into its point_json
// in one transaction, and the points go on with it. What the points hold at that moment depends
// only on their own rounds, so the priors, and every later round, do not depend on timing,
// workers or restarts either; the report and the API read the frozen prior from point_json.
// A point done while a pilot keeps the flat prior (its estimate is final).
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

#include "orchestrator/daemon/retention.hpp"
#include "engine/version.hpp"
#include "orchestrator/executors/executor.hpp"
#include "orchestrator/spec/spec.hpp"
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
    const DaemonStats& stats() const { return stats_; }

private:
    void finish(const Finished& f);
    void retain(std::int64_t run_id);
    void advance(const PointRow& p);
    void start(const RunRow& r);
    const PointSpec& spec_of(const PointRow& p);
    bool freeze_width_priors(std::int64_t study_id);

    Store& store_;
    Executor& exec_;
    DaemonOptions opt_;
    DaemonStats stats_;
    std::set<std::int64_t> in_flight_;    // run ids the executor is running for us
    std::set<std::int64_t> canceling_;    // of those, asked to stop
    std::set<std::int64_t> dirty_;        // points to look at in the next pass
    bool all_dirty_ = true;
    std::int64_t last_study_id_ = 0;      // the newest study seen: those after it are new
    bool runnable_stale_ = true;          // runs may have become startable since the last look
    std::map<std::int64_t, PointSpec> specs_;  // parsed point_json, by point id
    StoreWatch outside_;                       // an import or a retry makes every point worth a look
};

// The key that identifies a run: a hash of what determines its result.
std::string run_key(const std::string& scene_json, bool early_stop, const std::string& engine_version);

}  // namespace wetsweep
