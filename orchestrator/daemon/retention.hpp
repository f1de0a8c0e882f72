// Disk retention of run directories: which files of a finished run may go. A run directory
// holds scene.json, result.json, the logs and checkpoint.bin (the engine's whole state: up to
// ~10 MB at L = 60); the result and the series are in the store, which this never touches.
// A checkpoint is worth keeping only for a run that may be continued (an undecided one, to a
// longer horizon); left-over temporary files (*.tmp of an interrupted write) never are.
// Only finished runs (done, failed) are touched: a queued run may resume from its checkpoint,
// a running one is writing it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "orchestrator/store/store.hpp"

namespace wetsweep {

enum class KeepCheckpoints {
    Undecided,  // keep those of undecided runs (they may be continued); the default
    All,        // keep every checkpoint
    None,       // keep none
};

// "undecided", "all", "none"; false for anything else.
bool parse_keep_checkpoints(const std::string& text, KeepCheckpoints& out);
const char* to_string(KeepCheckpoints k);

struct Reclaimed {
    std::int64_t run_id = 0;
    std::string path;
    std::uintmax_t bytes = 0;
    bool checkpoint = false;  // checkpoint.bin (else a *.tmp leftover)
};

// The files of one finished run that the policy lets go; none for a run that is not done or
// failed.
std::vector<Reclaimed> reclaimable(KeepCheckpoints keep, const RunRow& run);

// Removes what reclaimable() names (nothing with dry_run); returns what was (or would be) freed.
std::vector<Reclaimed> reclaim(KeepCheckpoints keep, const RunRow& run, bool dry_run = false);

struct GcReport {
    int runs_seen = 0;            // finished runs looked at
    int checkpoints_kept = 0;     // checkpoints the policy keeps
    std::vector<Reclaimed> freed;
    std::uintmax_t bytes() const;
};

// reclaim() over every finished run of the store. Each run's status is read again just before
// its files go, so a run that a daemon started again meanwhile is left alone.
GcReport collect_garbage(Store& store, KeepCheckpoints keep, bool dry_run);

// Checkpoints taken over from another store's run directories. An archive carries no checkpoint,
// so a store imported from one recomputes from t = 0 every run that was in flight and every
// continuation of an undecided run (the same trajectory, at the full cost: a continuation of an
// L = 60 run from 300 to 600 then costs about 600 time units instead of 300). When the old run
// directories are still at hand (the same machine, or copied), each run of `store` that may use
// a checkpoint (queued, or done undecided: it may be continued) and has none in its directory
// gets a copy of the checkpoint.bin of the directory under `from_runs_dir` whose scene.json is
// its scene. The resume checks the checkpoint against the scene again. Returns the copies made.
struct Adopted {
    std::int64_t run_id = 0;
    std::string from;  // the checkpoint copied
    std::uintmax_t bytes = 0;
};
std::vector<Adopted> adopt_checkpoints(Store& store, const std::string& from_runs_dir);

}  // namespace wetsweep
