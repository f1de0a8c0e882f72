// The SQLite store: studies, their points, the runs, and an event log (schema in
// orchestrator/store/schema.sql). Everything the daemon knows lives here, so a daemon killed at any
// moment restarts from it: every state change is one transaction, and the file is in WAL mode,
// so readers (the HTTP API, `wetsweep status`) never wait for the daemon nor block it.
//
// One Store is one connection; it is not shared between threads (the API opens its own,
// read-only ones). Opening refuses, with a message naming the file, a file that is not an
// SQLite database, an SQLite database of another application, and one written by a newer
// schema; it never overwrites such a file. An older schema is migrated in one transaction.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/states.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace wetsweep {

class StoreError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct Progress {
    // points_done: finished, complete or failed (points_complete + points_failed).
    int points_total = 0, points_done = 0, points_complete = 0, points_failed = 0, points_running = 0;
    int runs_done = 0, runs_running = 0, runs_queued = 0, runs_failed = 0;
    double cpu_s = 0;           // CPU seconds of the study's finished runs (shared runs counted once per study)
    // What is still to come, from the estimator's expectation at each point
    // (orchestrator/measure/estimator.hpp: expected_runs_to_go); < 0: no estimate yet.
    int runs_expected = -1;     // runs of the points in all (done + to go)
    int runs_to_go = -1;
    double remaining_s = -1;    // estimated CPU seconds to go (runs to go x CPU per finished run)
};

struct StudyRow {
    std::int64_t id = 0;
    std::string name, spec_json, message;
    WorkStatus status = WorkStatus::Queued;
    int priority = 1;
    double created_at = 0, updated_at = 0, finished_at = 0;  // 0: not yet
    Progress progress;
};


struct PointRow {
    std::int64_t id = 0, study_id = 0;
    int idx = 0;
    double L = 0, h = 0, E_cb = 0, s_cb = 0;
    std::int64_t N = 0;
    std::uint64_t seed = 0;
    std::string point_json, stop_reason, message;
    WorkStatus status = WorkStatus::Queued;
    int round = 0;
    bool bracketed = false;
    // NaN when not known yet; hi = +inf for an open bound.
    double F_ex, lo, hi, w, w_rel;
    int runs = 0, undecided = 0;
    double cpu_s = 0, updated_at = 0;
    // The second opinion (the rho rule): F_ex from its verdicts (NaN, hi_rho +inf as above) and
    // the done runs the two rules call differently.
    double F_ex_rho = std::numeric_limits<double>::quiet_NaN();
    double lo_rho = std::numeric_limits<double>::quiet_NaN(), hi_rho = std::numeric_limits<double>::quiet_NaN();
    int disagreeing = 0;
};

struct RunRow {
    std::int64_t id = 0;
    std::string run_key, engine_version, scene_json, stop_reason, verdict, host, dir, job_id;
    RunStatus status = RunStatus::Queued;
    std::optional<Outcome> outcome;        // done runs
    std::optional<Outcome> outcome_rho;    // the rho rule's second opinion (none: no second opinion)
    std::string verdict_rho;
    double t_decided_rho = 0;
    double F = 0;
    std::uint64_t seed = 0;
    double t_decided = 0, t_end = 0, cpu_s = 0, wall_s = 0;
    std::uint64_t events = 0;
    int attempts = 0, failures = 0;
    std::string summary_json, series_json;  // series_json only when asked for
    double created_at = 0, started_at = 0, finished_at = 0;
    int round = -1;                         // in the context of a point; -1 otherwise
    // Continuation: the horizon it was (or is being) run to (0: its scene's t_max) and what it
    // was at the earlier horizons it was continued from, a JSON array of {"T", "events",
    // "cpu_s"} ("" when never continued); in a point's list, how long that point watches it
    // (watched_to; 0: its scene's t_max; -1 outside a point).
    double horizon = 0;
    std::string continued_from;
    double watched_to = -1;
};

// The horizons a run was continued from (continued_from's "T"s; plain numbers are read too;
// none when it is empty or not such a list).
std::vector<double> continued_horizons(const std::string& continued_from);
// One entry of continued_from: the horizon T a run reached, its events and the CPU spent to
// reach it, as the record holds them ({"T":..,"events":..,"cpu_s":..}).
std::string continued_entry(double T, unsigned long long events, double cpu_s);

struct EventRow {
    std::int64_t id = 0;
    double at = 0;
    std::string kind, message;
    std::int64_t study_id = 0, point_id = 0, run_id = 0;  // 0: none
};

// A finished run as the daemon records it.
struct RunResult {
    Outcome outcome = Outcome::Undecided;
    std::string stop_reason;  // decided, t_max
    std::string verdict;
    std::optional<Outcome> outcome_rho;  // the rho rule's second opinion (none when the result has none)
    std::string verdict_rho;
    double t_decided_rho = 0;
    double t_decided = 0, t_end = 0, cpu_s = 0, wall_s = 0;
    std::uint64_t events = 0;
    std::string host, summary_json, series_json;
    double horizon = 0;  // the t_max the run went to (result.json's run.t_max; 0: not known)
};

// The estimate of a point as the daemon records it.
struct PointUpdate {
    WorkStatus status = WorkStatus::Running;  // new status
    int round = 0;
    bool bracketed = false;
    double F_ex, lo, hi, w, w_rel;  // NaN: unknown
    int runs = 0, undecided = 0;
    double cpu_s = 0;
    std::string stop_reason, message;
    double F_ex_rho = std::numeric_limits<double>::quiet_NaN();  // the second opinion's estimate (NaN: unknown)
    double lo_rho = std::numeric_limits<double>::quiet_NaN(), hi_rho = std::numeric_limits<double>::quiet_NaN();
    int disagreeing = 0;
};

// What Store::set_study_priority did.
struct PriorityChange {
    bool found = false;
    bool refused = false;  // the study is finished
    WorkStatus status = WorkStatus::Queued;  // the study's status
    int was = 0;           // its priority before
};

// What Store::retry_failed did.
struct RetryCounts {
    bool found = false;
    WorkStatus was = WorkStatus::Queued, status = WorkStatus::Queued;  // the study's status before and after
    int runs_requeued = 0, points_reopened = 0;
};

// A run the daemon wants for a point.
struct RunRequest {
    std::string run_key, scene_json;
    double F = 0;
    std::uint64_t seed = 0;
    double horizon = 0;  // > 0: the point watches it to this horizon (its scene's t_max), not the point's t_max
};

// What the daemon writes for one decision about a point (orchestrator/point/point.hpp),
// applied by Store::apply in one transaction.
struct PointChange {
    PointUpdate update;                 // the point's estimate and new status
    std::int64_t fail_because_of = 0;   // the point fails because this run failed: only while it still has
    std::string reopen_study;           // non-empty: a complete study runs again, this in its event log
    std::vector<std::pair<std::int64_t, double>> watch;  // (run, longer horizon), as watch_runs
    std::vector<RunRequest> new_runs;   // added in round update.round + 1, as add_runs
    // > 0: the point takes every run link of this point (its twin: same rounds, same horizons),
    // its round becomes the twin's, and its settings become point_json (which names the twin).
    std::int64_t adopt_runs_of = 0;
    std::string point_json;
    bool refresh_study = false;         // the point finished: the study's status from its points
};

class Store;

// For the daemon: true when another connection has committed a change that makes every active
// point worth a look: an import (studies and results) or a retry (failed runs queued again).
// Reads the event log after the last event seen, a few rows a pass; the first call only starts
// watching.
class StoreWatch {
public:
    bool seen_new(Store& store);

private:
    std::int64_t last_event_ = -1;
};

class Store {
public:
    // Opens (creating if absent) the database at path. Throws StoreError with a clear
    // message for a file that is not ours. read_only: never writes (for readers).
    explicit Store(const std::string& path, bool read_only = false);
    ~Store();
    Store(const Store&) = delete;
    Store& operator=(const Store&) = delete;

    static constexpr int kSchemaVersion = 5;
    const std::string& path() const { return path_; }
    // Directory under which run directories are made: PATH.runs/ beside the database, as an
    // absolute path (a job changes into its directory, and a daemon may start elsewhere).
    const std::string& runs_dir() const { return runs_dir_; }

    // ---- studies (any client) ----
    // idempotency_key: stored with the study (unique; a key already stored throws StoreError).
    std::int64_t insert_study(const StudySpec& spec, const std::string& spec_json,
                              const std::string& idempotency_key = "");
    // The study submitted under an Idempotency-Key, if any.
    std::optional<std::int64_t> study_of_key(const std::string& idempotency_key);
    // Marks a study and its unfinished points canceled; true if it exists. Idempotent.
    bool cancel_study(std::int64_t id, const std::string& why);
    // Sets a queued or running study's priority (the scheduler reads it at its next pick) and
    // logs a "priority" event when it changes; one transaction. A finished study (complete,
    // failed, canceled) has nothing left to schedule: refused, unchanged.
    PriorityChange set_study_priority(std::int64_t id, int priority);
    // Gives a study's failures another go, after whatever made them fail (a full disk, a node
    // lost, a bug since fixed) is mended: every failed run of its failed (or active) points goes back to the queue
    // with its failure count reset (its attempts, CPU and directory kept; the old error stays in
    // the event log), every failed point runs again, and a complete or failed study with such a
    // point is running again. A canceled study is left as it is (status says so). One
    // transaction; one "retried" event, which a running daemon notices (StoreWatch).
    RetryCounts retry_failed(std::int64_t study_id);

    // ---- reads ----
    std::vector<StudyRow> studies();
    // A page of studies, oldest first: at most limit (> 0) of those with id > after_id.
    std::vector<StudyRow> studies(std::int64_t after_id, int limit);
    // A page of studies, newest first: at most limit (> 0; -1: all) of those with id < before_id.
    std::vector<StudyRow> studies_before(std::int64_t before_id, int limit);
    std::optional<StudyRow> study(std::int64_t id);
    std::optional<StudyRow> study_named(const std::string& name);  // the oldest of that name
    std::vector<PointRow> points(std::int64_t study_id);
    std::optional<PointRow> point(std::int64_t id);
    std::vector<RunRow> point_runs(std::int64_t point_id);
    std::optional<RunRow> run(std::int64_t id, bool with_series = false);
    std::vector<EventRow> events(std::int64_t after_id, int limit, std::int64_t run_id = 0);
    // Counts of runs by status, for metrics.
    std::vector<std::pair<RunStatus, int>> run_counts();
    std::vector<std::pair<WorkStatus, int>> study_counts();  // studies by status, likewise
    std::uint64_t events_simulated();  // sum of events over done runs

    // ---- the daemon ----
    // Points of active studies that are not finished.
    std::vector<PointRow> active_points();
    // Complete points that stopped on their tolerance, of studies not canceled (the daemon asks
    // at a start whether today's rules would have stopped them: point.hpp, worth_reopening).
    std::vector<PointRow> points_finished_on_tolerance();
    // The scheduler's reads of what changed: the newest study's id (0: none), the active points
    // of the studies with after < id <= upto, and one point if it and its study are active.
    std::int64_t max_study_id();
    std::vector<PointRow> active_points_of_studies(std::int64_t after, std::int64_t upto);
    std::optional<PointRow> active_point(std::int64_t point_id);
    // Creates (or finds, when an identical run exists) each requested run, links it to the
    // point in round `round`, and stores the point's new round; one transaction.
    std::vector<std::int64_t> add_runs(std::int64_t point_id, int round, const std::vector<RunRequest>& runs,
                                       const std::string& engine_version);
    void update_point(std::int64_t point_id, const PointUpdate& u);
    // The point fails (u.status "failed") because run run_id failed, unless that run is no
    // longer failed when this commits: a retry may have queued it again since the daemon read
    // it, and the point must then go on. Returns whether the point was written.
    bool fail_point(std::int64_t point_id, std::int64_t run_id, const PointUpdate& u);
    // One decision about a point, whole or not at all: one BEGIN IMMEDIATE, no nested one
    // (reopen the study, write the estimate and status, watch runs further, add the new runs,
    // settle the study's status). False, and nothing written, when it fails the point because of
    // a run that a retry has queued again since.
    bool apply(std::int64_t point_id, std::int64_t study_id, const PointChange& change, const std::string& engine_version);
    // Replaces a point's stored settings (the daemon freezing a study's width prior into them).
    void set_point_json(std::int64_t point_id, const std::string& point_json);
    // Recomputes a study's status from its points (complete when every point has finished,
    // failed when every point failed); returns the new status.
    WorkStatus refresh_study(std::int64_t study_id);
    // A complete study one of whose points goes on again (the daemon's undecided-share rule):
    // running, its finish time cleared, `why` in the event log. Any other status: unchanged.
    void reopen_study(std::int64_t study_id, const std::string& why);
    // Queued runs that some active point still wants, in the order to start them: studies by
    // fair share (runs given so far per unit of priority), then point order.
    std::vector<RunRow> runnable_runs(int limit);
    std::vector<RunRow> runs_with_status(RunStatus status);
    // The point watches each run to a longer horizon: the link's horizon is set, and a done run
    // undecided at a shorter horizon than that goes back to the queue to be continued (same
    // run), what it was at its old horizon appended to continued_from; a run already run that
    // far (for another point) is left as it is. One transaction (apply makes a round in one);
    // returns the runs queued again.
    int watch_runs(std::int64_t point_id, const std::vector<std::pair<std::int64_t, double>>& run_horizons);
    // False, and nothing written, when the run is no longer queued (an import completed it).
    bool mark_run_started(std::int64_t run_id, const std::string& job_id, const std::string& host);
    void mark_run_done(std::int64_t run_id, const RunResult& r);
    // Back to the queue (to be resumed or restarted); failed_attempt: the attempt ended badly
    // (counted against the retry limit), rather than being cut short by a daemon restart.
    void mark_run_requeued(std::int64_t run_id, double cpu_s, const std::string& why, bool failed_attempt);
    void mark_run_failed(std::int64_t run_id, double cpu_s, const std::string& why);
    void mark_run_canceled(std::int64_t run_id, const std::string& why);
    // Running runs that no active point wants any more (their studies were canceled).
    std::vector<RunRow> orphaned_running_runs();
    // The complete points of other studies (not canceled) at the same L, h, E_cb, s_cb and seed
    // as `like`, oldest first: the candidates for its twin (point.hpp, same_measurement).
    std::vector<PointRow> complete_points_like(const PointRow& like);
    // Points (active ones) linked to a run.
    std::vector<std::int64_t> points_of_run(std::int64_t run_id);
    void log(const std::string& kind, const std::string& message, std::int64_t study_id = 0,
             std::int64_t point_id = 0, std::int64_t run_id = 0);

    // The connection itself, for orchestrator/store/archive.cpp only: archives copy whole rows
    // (every column, NULLs kept), inside transaction().
    sqlite3* connection() { return db_; }

    // One transaction as a scope: BEGIN IMMEDIATE when made, COMMIT at commit(), ROLLBACK when
    // left without it (a throw, or an early return that writes nothing). Nested ones join the
    // outermost.
    class Transaction {
    public:
        explicit Transaction(Store& s) : s_(s) { s_.begin(); }
        ~Transaction() {
            if (!done_) s_.rollback();
        }
        void commit() {
            done_ = true;
            s_.commit();
        }
        Transaction(const Transaction&) = delete;
        Transaction& operator=(const Transaction&) = delete;

    private:
        Store& s_;
        bool done_ = false;
    };
    // Runs a function in one transaction (BEGIN IMMEDIATE ... COMMIT; ROLLBACK on throw).
    template <class F>
    void transaction(F&& f) {
        Transaction t(*this);
        f();
        t.commit();
    }

private:
    friend class StoreWatch;  // reads the event log through the cached statements
    void exec(const char* sql);
    sqlite3_stmt* prepare(const char* sql);  // cached by the text's address
    void begin();
    void commit();
    void rollback();
    void check_and_migrate();
    void refuse_unknown_states();
    void fill_progress(StudyRow& s);
    // The parts of a decision about a point (apply) and of the public calls of the same name:
    // each writes inside the transaction its caller holds and opens none of its own.
    bool run_still_failed(std::int64_t run_id);
    void write_point_update(std::int64_t point_id, std::int64_t study_id, const PointUpdate& u);
    int write_watch(std::int64_t point_id, const std::vector<std::pair<std::int64_t, double>>& run_horizons);
    std::vector<std::int64_t> write_new_runs(std::int64_t point_id, int round, const std::vector<RunRequest>& runs,
                                             const std::string& engine_version);
    // The study's status from its points' when every one has finished (its new status), or none.
    std::optional<WorkStatus> settle_study(std::int64_t study_id);
    void write_study_reopened(std::int64_t study_id, const std::string& why);
    void write_adopted_runs(std::int64_t point_id, std::int64_t study_id, std::int64_t twin_id,
                            const std::string& point_json);
    int depth_ = 0;  // nested transaction() calls join the outermost one
    std::map<std::int64_t, EstimatorSettings> settings_;  // parsed from point_json, by point id (set_point_json drops one)

    std::string path_;
    std::string runs_dir_;
    bool read_only_ = false;
    sqlite3* db_ = nullptr;
    std::vector<std::pair<const char*, sqlite3_stmt*>> stmts_;
};

}  // namespace wetsweep
