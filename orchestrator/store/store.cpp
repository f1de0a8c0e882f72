#include "orchestrator/store/store.hpp"

#include <nlohmann/json.hpp>
#include <sqlite3.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <charconv>
#include <chrono>
#include <filesystem>
#include <cstdio>
#include <cmath>
#include <limits>
#include <map>
#include <unordered_set>

#include "orchestrator/measure/estimator.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "schema_sql.hpp"

namespace wetsweep {

namespace {
constexpr int kApplicationId = 0x57535750;  // 'WSWP'
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double now_s() {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Migrations from version v to v + 1, index v - 1. A change of the schema appends its
// statements here and bumps kSchemaVersion and schema.sql together (a new store is made
// from schema.sql directly).
const char* const kMigrations[] = {
    // 1 -> 2: the Idempotency-Key headers of submissions.
    "CREATE TABLE idempotency_keys (key TEXT PRIMARY KEY, study_id INTEGER NOT NULL REFERENCES studies(id), "
    "created_at REAL NOT NULL);",
    // 2 -> 3: the rho rule's second opinion. Runs done before it were judged by the rho rule
    // alone, so their verdict is that rule's: it is copied into the new columns (their E_y*
    // verdict needs a new run, which the changed run key asks for).
    "ALTER TABLE runs ADD COLUMN outcome_rho TEXT;"
    "ALTER TABLE runs ADD COLUMN verdict_rho TEXT NOT NULL DEFAULT '';"
    "ALTER TABLE runs ADD COLUMN t_decided_rho REAL;"
    "UPDATE runs SET outcome_rho=outcome, verdict_rho=verdict, t_decided_rho=t_decided WHERE status='done';"
    "ALTER TABLE points ADD COLUMN F_ex_rho REAL;"
    "ALTER TABLE points ADD COLUMN lo_rho REAL;"
    "ALTER TABLE points ADD COLUMN hi_rho REAL;"
    "ALTER TABLE points ADD COLUMN disagreeing INTEGER NOT NULL DEFAULT 0;",
    // 3 -> 4: runs continued to longer horizons. Runs done before it ran to their scene's t_max
    // (horizon NULL) and were never continued.
    "ALTER TABLE runs ADD COLUMN horizon REAL;"
    "ALTER TABLE runs ADD COLUMN continued_from TEXT NOT NULL DEFAULT '';"
    "ALTER TABLE point_runs ADD COLUMN horizon REAL;",
    // 4 -> 5: the states checked by SQLite (schema.sql): a store holding a word outside the
    // vocabulary is refused by the check before (check_and_migrate), not by the triggers.
    "CREATE TRIGGER studies_status_insert BEFORE INSERT ON studies WHEN NEW.status NOT IN ('queued','running','complete','failed','canceled') BEGIN SELECT RAISE(ABORT, 'studies.status must be one of queued, running, complete, failed, canceled'); END;"
    "CREATE TRIGGER studies_status_update BEFORE UPDATE OF status ON studies WHEN NEW.status NOT IN ('queued','running','complete','failed','canceled') BEGIN SELECT RAISE(ABORT, 'studies.status must be one of queued, running, complete, failed, canceled'); END;"
    "CREATE TRIGGER points_status_insert BEFORE INSERT ON points WHEN NEW.status NOT IN ('queued','running','complete','failed','canceled') BEGIN SELECT RAISE(ABORT, 'points.status must be one of queued, running, complete, failed, canceled'); END;"
    "CREATE TRIGGER points_status_update BEFORE UPDATE OF status ON points WHEN NEW.status NOT IN ('queued','running','complete','failed','canceled') BEGIN SELECT RAISE(ABORT, 'points.status must be one of queued, running, complete, failed, canceled'); END;"
    "CREATE TRIGGER runs_states_insert BEFORE INSERT ON runs WHEN NEW.status NOT IN ('queued','running','done','failed','canceled') OR IFNULL(NEW.outcome,'') NOT IN ('','flowing','arrested','undecided') OR IFNULL(NEW.outcome_rho,'') NOT IN ('','flowing','arrested','undecided') BEGIN SELECT RAISE(ABORT, 'runs.status must be one of queued, running, done, failed, canceled and runs.outcome, outcome_rho one of flowing, arrested, undecided'); END;"
    "CREATE TRIGGER runs_states_update BEFORE UPDATE OF status, outcome, outcome_rho ON runs WHEN NEW.status NOT IN ('queued','running','done','failed','canceled') OR IFNULL(NEW.outcome,'') NOT IN ('','flowing','arrested','undecided') OR IFNULL(NEW.outcome_rho,'') NOT IN ('','flowing','arrested','undecided') BEGIN SELECT RAISE(ABORT, 'runs.status must be one of queued, running, done, failed, canceled and runs.outcome, outcome_rho one of flowing, arrested, undecided'); END;",
};

// Binds by position, from 1. Doubles that are NaN are stored as NULL; +inf (an open bound)
// too: the column is read back as NaN or +inf by the caller's convention.
struct Binder {
    sqlite3_stmt* st;
    int i = 1;
    Binder& operator()(std::int64_t v) { sqlite3_bind_int64(st, i++, v); return *this; }
    Binder& operator()(int v) { sqlite3_bind_int64(st, i++, v); return *this; }
    Binder& operator()(double v) {
        if (std::isfinite(v)) sqlite3_bind_double(st, i++, v);
        else sqlite3_bind_null(st, i++);
        return *this;
    }
    Binder& operator()(const std::string& v) {
        sqlite3_bind_text(st, i++, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
        return *this;
    }
    Binder& operator()(const char* v) { return (*this)(std::string(v)); }
    // States cross into SQL as their words (states.hpp), and only here.
    Binder& operator()(WorkStatus v) { return (*this)(to_string(v)); }
    Binder& operator()(RunStatus v) { return (*this)(to_string(v)); }
};

std::string col_text(sqlite3_stmt* st, int c) {
    const unsigned char* p = sqlite3_column_text(st, c);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(st, c)))
             : std::string();
}
double col_double(sqlite3_stmt* st, int c, double if_null = kNaN) {
    return sqlite3_column_type(st, c) == SQLITE_NULL ? if_null : sqlite3_column_double(st, c);
}
std::int64_t col_int(sqlite3_stmt* st, int c) { return sqlite3_column_int64(st, c); }
// A seed as the store writes it (decimal digits); anything else (a damaged or hand-edited row)
// reads as 0 rather than throwing out of every read of the row.
std::uint64_t col_u64(sqlite3_stmt* st, int c) {
    const std::string text = col_text(st, c);
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
    return ec == std::errc() && end == text.data() + text.size() ? v : 0;
}

// Resets the statement on every exit path, so a throw never leaves it half-stepped.
struct Reset {
    sqlite3_stmt* st;
    ~Reset() {
        sqlite3_reset(st);
        sqlite3_clear_bindings(st);
    }
};

const char* kRunCols =
    "r.id, r.run_key, r.engine_version, r.scene_json, r.status, IFNULL(r.outcome,''), r.stop_reason, r.verdict, "
    "r.host, r.dir, r.job_id, r.F, r.seed, r.t_decided, r.t_end, r.cpu_s, r.wall_s, r.events, r.attempts, "
    "IFNULL(r.summary_json,''), r.created_at, r.started_at, r.finished_at, r.failures, IFNULL(r.outcome_rho,''), "
    "r.verdict_rho, r.t_decided_rho, r.horizon, r.continued_from";
constexpr int kRunColCount = 29;  // columns in kRunCols: what a query selects after them starts here

RunRow read_run(sqlite3_stmt* st, int c0 = 0) {
    RunRow r;
    int c = c0;
    r.id = col_int(st, c++);
    r.run_key = col_text(st, c++);
    r.engine_version = col_text(st, c++);
    r.scene_json = col_text(st, c++);
    r.status = parse_run_status(col_text(st, c++), "run " + std::to_string(r.id) + " status");
    r.outcome = parse_outcome(col_text(st, c++), "run " + std::to_string(r.id) + " outcome");
    r.stop_reason = col_text(st, c++);
    r.verdict = col_text(st, c++);
    r.host = col_text(st, c++);
    r.dir = col_text(st, c++);
    r.job_id = col_text(st, c++);
    r.F = col_double(st, c++, 0);
    r.seed = col_u64(st, c++);
    r.t_decided = col_double(st, c++, 0);
    r.t_end = col_double(st, c++, 0);
    r.cpu_s = col_double(st, c++, 0);
    r.wall_s = col_double(st, c++, 0);
    r.events = static_cast<std::uint64_t>(col_int(st, c++));
    r.attempts = static_cast<int>(col_int(st, c++));
    r.summary_json = col_text(st, c++);
    r.created_at = col_double(st, c++, 0);
    r.started_at = col_double(st, c++, 0);
    r.finished_at = col_double(st, c++, 0);
    r.failures = static_cast<int>(col_int(st, c++));
    r.outcome_rho = parse_outcome(col_text(st, c++), "run " + std::to_string(r.id) + " outcome_rho");
    r.verdict_rho = col_text(st, c++);
    r.t_decided_rho = col_double(st, c++, 0);
    r.horizon = col_double(st, c++, 0);
    r.continued_from = col_text(st, c++);
    return r;
}

const char* kPointCols =
    "id, study_id, idx, L, h, E_cb, s_cb, N, seed, point_json, status, stop_reason, message, round, bracketed, "
    "F_ex, lo, hi, w, w_rel, runs, undecided, cpu_s, updated_at, F_ex_rho, lo_rho, hi_rho, disagreeing";

PointRow read_point(sqlite3_stmt* st) {
    PointRow p;
    int c = 0;
    p.id = col_int(st, c++);
    p.study_id = col_int(st, c++);
    p.idx = static_cast<int>(col_int(st, c++));
    p.L = col_double(st, c++);
    p.h = col_double(st, c++);
    p.E_cb = col_double(st, c++);
    p.s_cb = col_double(st, c++);
    p.N = col_int(st, c++);
    p.seed = col_u64(st, c++);
    p.point_json = col_text(st, c++);
    p.status = parse_work_status(col_text(st, c++), "point " + std::to_string(p.id) + " status");
    p.stop_reason = col_text(st, c++);
    p.message = col_text(st, c++);
    p.round = static_cast<int>(col_int(st, c++));
    p.bracketed = col_int(st, c++) != 0;
    p.F_ex = col_double(st, c++);
    p.lo = col_double(st, c++);
    // An unknown upper bound of a bracketed or one-sided estimate is open: +inf.
    p.hi = col_double(st, c++, std::numeric_limits<double>::infinity());
    p.w = col_double(st, c++);
    p.w_rel = col_double(st, c++);
    p.runs = static_cast<int>(col_int(st, c++));
    p.undecided = static_cast<int>(col_int(st, c++));
    p.cpu_s = col_double(st, c++, 0);
    p.updated_at = col_double(st, c++, 0);
    p.F_ex_rho = col_double(st, c++);
    p.lo_rho = col_double(st, c++);
    p.hi_rho = col_double(st, c++, std::numeric_limits<double>::infinity());
    p.disagreeing = static_cast<int>(col_int(st, c++));
    if (std::isnan(p.F_ex)) p.hi = kNaN;  // nothing known at all
    if (std::isnan(p.F_ex_rho)) p.hi_rho = kNaN;
    return p;
}

// Every row of a prepared (and bound) SELECT of kPointCols.
std::vector<PointRow> read_points(sqlite3_stmt* st) {
    std::vector<PointRow> out;
    while (sqlite3_step(st) == SQLITE_ROW) out.push_back(read_point(st));
    return out;
}

}  // namespace

Store::Store(const std::string& path, bool read_only)
    : path_(path), runs_dir_(std::filesystem::absolute(path).lexically_normal().string() + ".runs"), read_only_(read_only) {
    struct stat sb {};
    const bool existed = ::stat(path.c_str(), &sb) == 0;
    if (existed && !S_ISREG(sb.st_mode)) throw StoreError("database " + path + " is not a regular file");
    if (read_only && !existed) throw StoreError("database " + path + " does not exist");
    const int flags = read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    if (sqlite3_open_v2(path.c_str(), &db_, flags | SQLITE_OPEN_NOMUTEX, nullptr) != SQLITE_OK) {
        const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
        sqlite3_close(db_);
        db_ = nullptr;
        throw StoreError("cannot open database " + path + ": " + msg);
    }
    sqlite3_busy_timeout(db_, 10000);
    sqlite3_extended_result_codes(db_, 1);
    try {
        check_and_migrate();
    } catch (...) {
        for (auto& s : stmts_) sqlite3_finalize(s.second);
        stmts_.clear();
        sqlite3_close(db_);
        db_ = nullptr;
        throw;
    }
}

Store::~Store() {
    for (auto& s : stmts_) sqlite3_finalize(s.second);
    if (db_) sqlite3_close(db_);
}

void Store::exec(const char* sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
        const std::string msg = err ? err : sqlite3_errmsg(db_);
        sqlite3_free(err);
        throw StoreError("database " + path_ + ": " + msg);
    }
}

sqlite3_stmt* Store::prepare(const char* sql) {
    for (auto& s : stmts_)
        if (s.first == sql) return s.second;
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v3(db_, sql, -1, SQLITE_PREPARE_PERSISTENT, &st, nullptr) != SQLITE_OK)
        throw StoreError("database " + path_ + ": " + sqlite3_errmsg(db_) + " (preparing: " + sql + ")");
    stmts_.emplace_back(sql, st);
    return st;
}

void Store::begin() {
    if (depth_++ == 0) exec(read_only_ ? "BEGIN" : "BEGIN IMMEDIATE");
}
void Store::commit() {
    if (--depth_ == 0) exec("COMMIT");
}
void Store::rollback() {
    if (--depth_ == 0) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
}

// Before the states are checked by SQLite (migration 4 -> 5): a store whose rows hold a word
// outside the vocabulary is refused, naming the first, and left as it was.
void Store::refuse_unknown_states() {
    struct Check {
        const char* what;
        const char* sql;
    };
    static const Check checks[] = {
        {"studies.status", "SELECT id, status FROM studies WHERE status NOT IN ('queued','running','complete','failed','canceled') LIMIT 1"},
        {"points.status", "SELECT id, status FROM points WHERE status NOT IN ('queued','running','complete','failed','canceled') LIMIT 1"},
        {"runs.status", "SELECT id, status FROM runs WHERE status NOT IN ('queued','running','done','failed','canceled') LIMIT 1"},
        {"runs.outcome", "SELECT id, outcome FROM runs WHERE IFNULL(outcome,'') NOT IN ('','flowing','arrested','undecided') LIMIT 1"},
        {"runs.outcome_rho", "SELECT id, outcome_rho FROM runs WHERE IFNULL(outcome_rho,'') NOT IN ('','flowing','arrested','undecided') LIMIT 1"},
    };
    for (const Check& c : checks) {
        sqlite3_stmt* st = prepare(c.sql);
        Reset r{st};
        if (sqlite3_step(st) == SQLITE_ROW)
            throw StoreError("database " + path_ + " cannot be migrated: " + c.what + " of row " +
                             std::to_string(col_int(st, 0)) + " is '" + col_text(st, 1) +
                             "', not a state wetsweep knows; nothing was changed");
    }
}

void Store::check_and_migrate() {
    // The first read of the header: a file that is not SQLite fails here (SQLITE_NOTADB).
    auto pragma_int = [&](const char* sql) {
        sqlite3_stmt* st = nullptr;
        if (sqlite3_prepare_v2(db_, sql, -1, &st, nullptr) != SQLITE_OK) {
            const std::string msg = sqlite3_errmsg(db_);
            sqlite3_finalize(st);
            throw StoreError("database " + path_ + " cannot be used: " + msg);
        }
        int v = 0;
        const int rc = sqlite3_step(st);
        if (rc == SQLITE_ROW) v = sqlite3_column_int(st, 0);
        else if (rc != SQLITE_DONE) {
            const std::string msg = sqlite3_errmsg(db_);
            sqlite3_finalize(st);
            throw StoreError("database " + path_ + " cannot be used: " + msg);
        }
        sqlite3_finalize(st);
        return v;
    };
    const int app_id = pragma_int("PRAGMA application_id");
    const int version = pragma_int("PRAGMA user_version");
    const int tables = pragma_int("SELECT count(*) FROM sqlite_master");
    if (app_id != kApplicationId && (app_id != 0 || tables != 0))
        throw StoreError("database " + path_ + " belongs to another application (it is not a wetsweep store); "
                         "refusing to touch it");
    if (version > kSchemaVersion)
        throw StoreError("database " + path_ + " has schema version " + std::to_string(version) +
                         ", newer than this wetsweep's " + std::to_string(kSchemaVersion) + "; upgrade wetsweep");
    if (read_only_) {
        if (tables == 0) throw StoreError("database " + path_ + " is empty (no wetsweep store yet)");
        if (version < kSchemaVersion)
            throw StoreError("database " + path_ + " has an old schema; start the daemon once to migrate it");
        return;
    }
    exec("PRAGMA journal_mode = WAL");
    exec("PRAGMA synchronous = NORMAL");  // WAL: durable at checkpoints, never corrupt on a crash
    exec("PRAGMA foreign_keys = ON");
    if (tables == 0) {
        transaction([&] {
            exec(kSchemaSql);
            exec(("PRAGMA application_id = " + std::to_string(kApplicationId)).c_str());
            exec(("PRAGMA user_version = " + std::to_string(kSchemaVersion)).c_str());
        });
        return;
    }
    if (app_id != kApplicationId)
        throw StoreError("database " + path_ + " has tables but no wetsweep stamp; refusing to touch it");
    if (version < kSchemaVersion) {
        transaction([&] {
            for (int v = version; v < kSchemaVersion; ++v) {
                if (v < 1) throw StoreError("database " + path_ + " has no schema version; refusing to touch it");
                if (v == 4) refuse_unknown_states();
                exec(kMigrations[v - 1]);
            }
            exec(("PRAGMA user_version = " + std::to_string(kSchemaVersion)).c_str());
        });
    }
    // Run directories stored relative (a store opened through a relative path before they were
    // made absolute): relative to a working directory nobody recorded, and a job that changes
    // into one cannot open its logs (the local executor's exit code 126). Each is re-pointed to
    // its place in this store (a queued run gets a fresh directory there; a finished one's old
    // directory, if it still exists somewhere, only held its logs and checkpoint).
    {
        sqlite3_stmt* fix = prepare("UPDATE runs SET dir = ? || '/r' || id WHERE substr(dir, 1, 1) != '/'");
        Reset r{fix};
        Binder{fix}(runs_dir_);
        if (sqlite3_step(fix) != SQLITE_DONE) throw StoreError("database " + path_ + ": " + sqlite3_errmsg(db_));
        if (const int n = sqlite3_changes(db_); n > 0)
            spdlog::info("database {}: {} run directories were stored relative; now under {}", path_, n, runs_dir_);
    }
    // A quick structural check: a damaged file is reported before the daemon works on it.
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db_, "PRAGMA quick_check", -1, &st, nullptr) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW) {
        const std::string r = col_text(st, 0);
        sqlite3_finalize(st);
        if (r != "ok") throw StoreError("database " + path_ + " is damaged: " + r);
    } else {
        const std::string msg = sqlite3_errmsg(db_);
        sqlite3_finalize(st);
        throw StoreError("database " + path_ + " is damaged: " + msg);
    }
}

// ---------------------------------------------------------------------------------------
// Studies

std::int64_t Store::insert_study(const StudySpec& spec, const std::string& spec_json,
                                 const std::string& idempotency_key) {
    std::int64_t id = 0;
    transaction([&] {
        const double t = now_s();
        sqlite3_stmt* st = prepare(
            "INSERT INTO studies(name, spec_json, priority, status, created_at, updated_at) VALUES(?,?,?,'queued',?,?)");
        Reset r{st};
        Binder{st}(spec.name)(spec_json)(spec.priority)(t)(t);
        if (sqlite3_step(st) != SQLITE_DONE) throw StoreError(sqlite3_errmsg(db_));
        id = sqlite3_last_insert_rowid(db_);
        sqlite3_stmt* pst = prepare(
            "INSERT INTO points(study_id, idx, L, h, E_cb, s_cb, N, seed, point_json, status, updated_at) "
            "VALUES(?,?,?,?,?,?,?,?,?,'queued',?)");
        Reset rp{pst};
        for (std::size_t i = 0; i < spec.points.size(); ++i) {
            const PointSpec& p = spec.points[i];
            sqlite3_reset(pst);
            Binder{pst}(id)(static_cast<int>(i))(p.scene.L)(p.scene.h)(p.scene.E_cb)(p.scene.s_cb)(
                static_cast<std::int64_t>(p.scene.N))(std::to_string(p.scene.seed))(point_spec_json(p))(t);
            if (sqlite3_step(pst) != SQLITE_DONE) throw StoreError(sqlite3_errmsg(db_));
        }
        if (!idempotency_key.empty()) {
            sqlite3_stmt* kst = prepare("INSERT INTO idempotency_keys(key, study_id, created_at) VALUES(?,?,?)");
            Reset rk{kst};
            Binder{kst}(idempotency_key)(id)(t);
            if (sqlite3_step(kst) != SQLITE_DONE) throw StoreError(sqlite3_errmsg(db_));
        }
        log("submitted", spec.name + ": " + std::to_string(spec.points.size()) + " points", id);
    });
    return id;
}

std::optional<std::int64_t> Store::study_of_key(const std::string& idempotency_key) {
    sqlite3_stmt* st = prepare("SELECT study_id FROM idempotency_keys WHERE key=?");
    Reset r{st};
    Binder{st}(idempotency_key);
    if (sqlite3_step(st) != SQLITE_ROW) return std::nullopt;
    return col_int(st, 0);
}

bool Store::cancel_study(std::int64_t id, const std::string& why) {
    bool found = false;
    transaction([&] {
        auto s = study(id);
        if (!s) return;
        found = true;
        if (is_terminal(s->status)) return;
        const double t = now_s();
        sqlite3_stmt* st =
            prepare("UPDATE studies SET status='canceled', message=?, updated_at=?, finished_at=? WHERE id=?");
        Reset r{st};
        Binder{st}(why)(t)(t)(id);
        sqlite3_step(st);
        sqlite3_stmt* pt = prepare(
            "UPDATE points SET status='canceled', updated_at=? WHERE study_id=? AND status IN ('queued','running')");
        Reset rp{pt};
        Binder{pt}(t)(id);
        sqlite3_step(pt);
        log("canceled", why, id);
    });
    return found;
}

PriorityChange Store::set_study_priority(std::int64_t id, int priority) {
    PriorityChange c;
    transaction([&] {  // the check and the change see the same state
        auto s = study(id);
        if (!s) return;
        c.found = true;
        c.status = s->status;
        c.was = s->priority;
        c.refused = is_terminal(s->status);
        if (c.refused || s->priority == priority) return;
        sqlite3_stmt* st = prepare("UPDATE studies SET priority=?, updated_at=? WHERE id=?");
        Reset r{st};
        Binder{st}(priority)(now_s())(id);
        if (sqlite3_step(st) != SQLITE_DONE) throw StoreError(std::string("set priority: ") + sqlite3_errmsg(db_));
        log("priority", "priority " + std::to_string(s->priority) + " -> " + std::to_string(priority), id);
    });
    return c;
}

RetryCounts Store::retry_failed(std::int64_t study_id) {
    RetryCounts c;
    transaction([&] {
        const auto s = study(study_id);
        if (!s) return;
        c.found = true;
        c.was = c.status = s->status;
        if (s->status == WorkStatus::Canceled) return;
        const double t = now_s();
        // The runs of the points that go on (failed ones, and active ones that may have a failed
        // run they have not seen yet). A complete point's run that failed later, continued for
        // another study, is that study's to retry: nothing here would ever start it.
        sqlite3_stmt* rq = prepare(
            "UPDATE runs SET status='queued', failures=0, stop_reason='', job_id='', finished_at=NULL "
            "WHERE status='failed' AND id IN (SELECT pr.run_id FROM point_runs pr JOIN points p ON p.id = pr.point_id "
            "WHERE p.study_id=? AND p.status IN ('failed','queued','running'))");
        Reset r1{rq};
        Binder{rq}(study_id);
        if (sqlite3_step(rq) != SQLITE_DONE) throw StoreError(std::string("retry runs: ") + sqlite3_errmsg(db_));
        c.runs_requeued = sqlite3_changes(db_);
        sqlite3_stmt* pq = prepare(
            "UPDATE points SET status='running', stop_reason='', message='', updated_at=? WHERE study_id=? AND "
            "status='failed'");
        Reset r2{pq};
        Binder{pq}(t)(study_id);
        if (sqlite3_step(pq) != SQLITE_DONE) throw StoreError(std::string("retry points: ") + sqlite3_errmsg(db_));
        c.points_reopened = sqlite3_changes(db_);
        if (c.runs_requeued == 0 && c.points_reopened == 0) return;
        if (c.points_reopened > 0 && (s->status == WorkStatus::Complete || s->status == WorkStatus::Failed)) {
            sqlite3_stmt* st = prepare(
                "UPDATE studies SET status='running', message='', updated_at=?, finished_at=NULL WHERE id=?");
            Reset r3{st};
            Binder{st}(t)(study_id);
            if (sqlite3_step(st) != SQLITE_DONE) throw StoreError(std::string("retry study: ") + sqlite3_errmsg(db_));
            c.status = WorkStatus::Running;
        }
        log("retried",
            std::to_string(c.runs_requeued) + " failed runs queued again, " + std::to_string(c.points_reopened) +
                " failed points running again (study was " + to_string(c.was) + ")",
            study_id);
    });
    return c;
}

bool StoreWatch::seen_new(Store& store) {
    if (last_event_ < 0) {
        sqlite3_stmt* st = store.prepare("SELECT IFNULL(max(id), 0) FROM events");
        Reset r{st};
        last_event_ = sqlite3_step(st) == SQLITE_ROW ? col_int(st, 0) : 0;
        return false;
    }
    sqlite3_stmt* st = store.prepare("SELECT id, kind FROM events WHERE id > ? ORDER BY id");
    Reset r{st};
    Binder{st}(last_event_);
    bool any = false;
    while (sqlite3_step(st) == SQLITE_ROW) {
        last_event_ = col_int(st, 0);
        const std::string kind = col_text(st, 1);
        any = any || kind == "imported" || kind == "retried";
    }
    return any;
}

// ---------------------------------------------------------------------------------------
// Reads

namespace {
const char* kStudySelect =
    "SELECT s.id, s.name, s.spec_json, s.status, s.message, s.priority, s.created_at, s.updated_at, "
    "IFNULL(s.finished_at,0) FROM studies s ";

StudyRow read_study(sqlite3_stmt* st) {
    StudyRow s;
    int c = 0;
    s.id = col_int(st, c++);
    s.name = col_text(st, c++);
    s.spec_json = col_text(st, c++);
    s.status = parse_work_status(col_text(st, c++), "study " + std::to_string(s.id) + " status");
    s.message = col_text(st, c++);
    s.priority = static_cast<int>(col_int(st, c++));
    s.created_at = col_double(st, c++, 0);
    s.updated_at = col_double(st, c++, 0);
    s.finished_at = col_double(st, c++, 0);
    return s;
}
}  // namespace

std::vector<StudyRow> Store::studies() {
    static const std::string sql = std::string(kStudySelect) + "ORDER BY s.id";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    std::vector<StudyRow> out;
    while (sqlite3_step(st) == SQLITE_ROW) out.push_back(read_study(st));
    for (StudyRow& s : out) fill_progress(s);
    return out;
}

std::vector<StudyRow> Store::studies(std::int64_t after_id, int limit) {
    static const std::string sql = std::string(kStudySelect) + "WHERE s.id > ? ORDER BY s.id LIMIT ?";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    Binder{st}(after_id)(limit);
    std::vector<StudyRow> out;
    while (sqlite3_step(st) == SQLITE_ROW) out.push_back(read_study(st));
    for (StudyRow& s : out) fill_progress(s);
    return out;
}

std::vector<StudyRow> Store::studies_before(std::int64_t before_id, int limit) {
    static const std::string sql = std::string(kStudySelect) + "WHERE s.id < ? ORDER BY s.id DESC LIMIT ?";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    Binder{st}(before_id)(limit);
    std::vector<StudyRow> out;
    while (sqlite3_step(st) == SQLITE_ROW) out.push_back(read_study(st));
    for (StudyRow& s : out) fill_progress(s);
    return out;
}

std::optional<StudyRow> Store::study(std::int64_t id) {
    static const std::string sql = std::string(kStudySelect) + "WHERE s.id=?";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    Binder{st}(id);
    if (sqlite3_step(st) != SQLITE_ROW) return std::nullopt;
    StudyRow row = read_study(st);
    fill_progress(row);
    return row;
}

std::optional<StudyRow> Store::study_named(const std::string& name) {
    static const std::string sql = std::string(kStudySelect) + "WHERE s.name=? ORDER BY s.id LIMIT 1";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    Binder{st}(name);
    if (sqlite3_step(st) != SQLITE_ROW) return std::nullopt;
    StudyRow row = read_study(st);
    fill_progress(row);
    return row;
}

// Two grouped passes, over the study's points and over the distinct runs its points use (a
// run shared by two of its points counted once); the row data of the runs is not read.
void Store::fill_progress(StudyRow& s) {
    Progress& p = s.progress;
    p = Progress{};
    // Per point: its status and estimate, for the counts and for the runs still expected.
    int known = 0, unknown_runs_sum = 0, unknown = 0, runs_sum = 0;
    double known_total = 0, to_go = 0;
    {
        sqlite3_stmt* st = prepare(
            "SELECT id, status, bracketed, F_ex, lo, hi, runs, undecided, cpu_s, point_json FROM points WHERE study_id=?");
        Reset r{st};
        Binder{st}(s.id);
        while (sqlite3_step(st) == SQLITE_ROW) {
            const WorkStatus status = parse_work_status(col_text(st, 1), "point " + std::to_string(col_int(st, 0)) + " status");
            p.points_total += 1;
            if (status == WorkStatus::Complete || status == WorkStatus::Failed) p.points_done += 1;
            if (status == WorkStatus::Complete) p.points_complete += 1;
            if (status == WorkStatus::Failed) p.points_failed += 1;
            if (status == WorkStatus::Running) p.points_running += 1;
            Estimate e;
            e.runs = static_cast<int>(col_int(st, 6));
            runs_sum += e.runs;
            if (is_terminal(status)) {
                ++known;
                known_total += e.runs;
                continue;
            }
            const std::int64_t id = col_int(st, 0);
            auto it = settings_.find(id);
            if (it == settings_.end()) {
                EstimatorSettings es;
                try {
                    es = point_spec_from_json(col_text(st, 9)).settings;
                } catch (const std::exception&) {
                    es.tolerance = 0;  // a damaged row: no estimate for it
                }
                it = settings_.emplace(id, es).first;
            }
            e.bracketed = col_int(st, 2) != 0;
            e.F_ex = col_double(st, 3);
            e.lo = col_double(st, 4);
            e.hi = col_double(st, 5, std::numeric_limits<double>::infinity());
            e.undecided = static_cast<int>(col_int(st, 7));
            e.cpu_s = col_double(st, 8, 0);
            const double more = expected_runs_to_go(it->second, e);
            if (more >= 0) {
                ++known;
                known_total += e.runs + more;
                to_go += more;
            } else {
                ++unknown;
                unknown_runs_sum += e.runs;
            }
        }
    }
    {
        sqlite3_stmt* st = prepare(
            "SELECT r.status, count(*), IFNULL(sum(r.cpu_s),0) FROM (SELECT DISTINCT pr.run_id FROM points p JOIN "
            "point_runs pr ON pr.point_id=p.id WHERE p.study_id=?) x JOIN runs r ON r.id=x.run_id GROUP BY r.status");
        Reset r{st};
        Binder{st}(s.id);
        while (sqlite3_step(st) == SQLITE_ROW) {
            const RunStatus status = parse_run_status(col_text(st, 0), "run status");
            const int n = static_cast<int>(col_int(st, 1));
            const double cpu = col_double(st, 2, 0);
            if (status == RunStatus::Done) p.runs_done = n;
            else if (status == RunStatus::Running) p.runs_running = n;
            else if (status == RunStatus::Queued) p.runs_queued = n;
            else if (status == RunStatus::Failed) p.runs_failed = n;
            if (status == RunStatus::Done || status == RunStatus::Failed) p.cpu_s += cpu;
        }
    }
    // To go: the estimator's expectation at every point that has an interval (0 at a finished
    // one); a point without one yet is expected to take the mean of the points that do. While
    // no point has an interval and none has finished, nothing honest can be said.
    // Runs are counted as runs_done is, once per distinct run of the study (a run two of its
    // points share, or a failed point's failed run, is one run), so that runs_expected is never
    // below what is already done.
    const int runs_in_hand = p.runs_done + p.runs_failed + p.runs_running + p.runs_queued;
    if (is_terminal(s.status)) {
        p.runs_expected = p.runs_done + p.runs_failed;
        p.runs_to_go = 0;
        p.remaining_s = 0;
        return;
    }
    if (known == 0) return;
    const double mean_total = known_total / known;
    to_go += std::max(0.0, mean_total * unknown - unknown_runs_sum);
    p.runs_to_go = static_cast<int>(std::ceil(to_go - 1e-6));
    p.runs_expected = std::max(runs_sum, runs_in_hand) + p.runs_to_go;
    const int finished = p.runs_done + p.runs_failed;
    if (finished > 0) p.remaining_s = p.cpu_s / finished * p.runs_to_go;
}


std::vector<PointRow> Store::points(std::int64_t study_id) {
    static const std::string sql = std::string("SELECT ") + kPointCols + " FROM points WHERE study_id=? ORDER BY idx";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    Binder{st}(study_id);
    return read_points(st);
}

std::optional<PointRow> Store::point(std::int64_t id) {
    static const std::string sql = std::string("SELECT ") + kPointCols + " FROM points WHERE id=?";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    Binder{st}(id);
    if (sqlite3_step(st) != SQLITE_ROW) return std::nullopt;
    return read_point(st);
}

std::vector<PointRow> Store::active_points() {
    static const std::string sql = std::string("SELECT ") + kPointCols +
                                   " FROM points WHERE status IN ('queued','running') AND study_id IN "
                                   "(SELECT id FROM studies WHERE status IN ('queued','running')) ORDER BY study_id, idx";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    return read_points(st);
}

std::vector<PointRow> Store::points_finished_on_tolerance() {
    static const std::string sql = std::string("SELECT ") + kPointCols +
                                   " FROM points WHERE status = 'complete' AND stop_reason = 'tolerance' "
                                   "AND study_id IN (SELECT id FROM studies WHERE status IN ('queued','running','complete')) "
                                   "ORDER BY study_id, idx";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    return read_points(st);
}

std::int64_t Store::max_study_id() {
    sqlite3_stmt* st = prepare("SELECT IFNULL(max(id), 0) FROM studies");
    Reset r{st};
    return sqlite3_step(st) == SQLITE_ROW ? col_int(st, 0) : 0;
}

std::vector<PointRow> Store::active_points_of_studies(std::int64_t after, std::int64_t upto) {
    static const std::string sql = std::string("SELECT ") + kPointCols +
                                   " FROM points WHERE study_id > ? AND study_id <= ? AND status IN ('queued','running') AND EXISTS "
                                   "(SELECT 1 FROM studies s WHERE s.id=points.study_id AND s.status IN "
                                   "('queued','running')) ORDER BY study_id, idx";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    Binder{st}(after)(upto);
    return read_points(st);
}

std::optional<PointRow> Store::active_point(std::int64_t point_id) {
    static const std::string sql = std::string("SELECT ") + kPointCols +
                                   " FROM points WHERE id=? AND status IN ('queued','running') AND EXISTS "
                                   "(SELECT 1 FROM studies s WHERE s.id=points.study_id AND s.status IN "
                                   "('queued','running'))";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    Binder{st}(point_id);
    if (sqlite3_step(st) != SQLITE_ROW) return std::nullopt;
    return read_point(st);
}

std::vector<RunRow> Store::point_runs(std::int64_t point_id) {
    static const std::string sql = std::string("SELECT ") + kRunCols +
                                   ", pr.round, pr.horizon FROM point_runs pr JOIN runs r ON r.id=pr.run_id WHERE "
                                   "pr.point_id=? ORDER BY pr.round, r.id";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    Binder{st}(point_id);
    std::vector<RunRow> out;
    while (sqlite3_step(st) == SQLITE_ROW) {
        out.push_back(read_run(st));
        out.back().round = static_cast<int>(col_int(st, kRunColCount));
        out.back().watched_to = col_double(st, kRunColCount + 1, 0);
    }
    return out;
}

std::optional<RunRow> Store::run(std::int64_t id, bool with_series) {
    static const std::string sql =
        std::string("SELECT ") + kRunCols + ", IFNULL(r.series_json,'') FROM runs r WHERE r.id=?";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    Binder{st}(id);
    if (sqlite3_step(st) != SQLITE_ROW) return std::nullopt;
    RunRow row = read_run(st);
    if (with_series) row.series_json = col_text(st, kRunColCount);
    return row;
}

std::vector<RunRow> Store::runs_with_status(RunStatus status) {
    static const std::string sql = std::string("SELECT ") + kRunCols + " FROM runs r WHERE r.status=? ORDER BY r.id";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    Binder{st}(status);
    std::vector<RunRow> out;
    while (sqlite3_step(st) == SQLITE_ROW) out.push_back(read_run(st));
    return out;
}

std::vector<EventRow> Store::events(std::int64_t after_id, int limit, std::int64_t run_id) {
    sqlite3_stmt* st = prepare(
        "SELECT id, at, kind, message, IFNULL(study_id,0), IFNULL(point_id,0), IFNULL(run_id,0) FROM events "
        "WHERE id > ? AND (? = 0 OR run_id = ?) ORDER BY id LIMIT ?");
    Reset r{st};
    Binder{st}(after_id)(run_id)(run_id)(limit);
    std::vector<EventRow> out;
    while (sqlite3_step(st) == SQLITE_ROW) {
        EventRow e;
        e.id = col_int(st, 0);
        e.at = col_double(st, 1, 0);
        e.kind = col_text(st, 2);
        e.message = col_text(st, 3);
        e.study_id = col_int(st, 4);
        e.point_id = col_int(st, 5);
        e.run_id = col_int(st, 6);
        out.push_back(std::move(e));
    }
    return out;
}

std::vector<std::pair<RunStatus, int>> Store::run_counts() {
    sqlite3_stmt* st = prepare("SELECT status, count(*) FROM runs GROUP BY status ORDER BY status");
    Reset r{st};
    std::vector<std::pair<RunStatus, int>> out;
    while (sqlite3_step(st) == SQLITE_ROW)
        out.emplace_back(parse_run_status(col_text(st, 0), "run status"), static_cast<int>(col_int(st, 1)));
    return out;
}

std::vector<std::pair<WorkStatus, int>> Store::study_counts() {
    sqlite3_stmt* st = prepare("SELECT status, count(*) FROM studies GROUP BY status ORDER BY status");
    Reset r{st};
    std::vector<std::pair<WorkStatus, int>> out;
    while (sqlite3_step(st) == SQLITE_ROW)
        out.emplace_back(parse_work_status(col_text(st, 0), "study status"), static_cast<int>(col_int(st, 1)));
    return out;
}

std::uint64_t Store::events_simulated() {
    sqlite3_stmt* st = prepare("SELECT IFNULL(sum(events),0) FROM runs WHERE status='done'");
    Reset r{st};
    return sqlite3_step(st) == SQLITE_ROW ? static_cast<std::uint64_t>(col_int(st, 0)) : 0;
}

// ---------------------------------------------------------------------------------------
// The daemon
//
// A decision about a point is written by apply() in one BEGIN IMMEDIATE. Its parts are the
// write_* helpers below, which open no transaction of their own: each runs inside the one its
// caller holds (apply, or the public call of the same name, which is one transaction around it).

std::vector<std::int64_t> Store::write_new_runs(std::int64_t point_id, int round, const std::vector<RunRequest>& runs,
                                                const std::string& engine_version) {
    std::vector<std::int64_t> ids;
    const double t = now_s();
    sqlite3_stmt* find = prepare("SELECT id FROM runs WHERE run_key=?");
    sqlite3_stmt* ins = prepare(
        "INSERT INTO runs(run_key, engine_version, scene_json, F, seed, status, dir, created_at) "
        "VALUES(?,?,?,?,?,'queued','',?)");
    sqlite3_stmt* dir = prepare("UPDATE runs SET dir=? WHERE id=?");
    sqlite3_stmt* link =
        prepare("INSERT OR IGNORE INTO point_runs(point_id, run_id, round, horizon) VALUES(?,?,?,?)");
    for (const RunRequest& q : runs) {
        std::int64_t id = 0;
        {
            Reset r{find};
            Binder{find}(q.run_key);
            if (sqlite3_step(find) == SQLITE_ROW) id = col_int(find, 0);
        }
        if (id == 0) {
            Reset r{ins};
            Binder{ins}(q.run_key)(engine_version)(q.scene_json)(q.F)(std::to_string(q.seed))(t);
            if (sqlite3_step(ins) != SQLITE_DONE) throw StoreError(sqlite3_errmsg(db_));
            id = sqlite3_last_insert_rowid(db_);
            Reset rd{dir};
            Binder{dir}(runs_dir() + "/r" + std::to_string(id))(id);
            sqlite3_step(dir);
        } else {
            log("reused", "identical run already known", 0, point_id, id);
        }
        {
            Reset rl{link};
            Binder{link}(point_id)(id)(round)(q.horizon > 0 ? q.horizon : kNaN);
            sqlite3_step(link);
        }
        ids.push_back(id);
    }
    sqlite3_stmt* up = prepare("UPDATE points SET round=?, status='running', updated_at=? WHERE id=?");
    Reset ru{up};
    Binder{up}(round)(t)(point_id);
    sqlite3_step(up);
    sqlite3_stmt* ss = prepare(
        "UPDATE studies SET status='running', updated_at=? WHERE status='queued' AND id=(SELECT study_id FROM "
        "points WHERE id=?)");
    Reset rs{ss};
    Binder{ss}(t)(point_id);
    sqlite3_step(ss);
    return ids;
}

std::vector<std::int64_t> Store::add_runs(std::int64_t point_id, int round, const std::vector<RunRequest>& runs,
                                          const std::string& engine_version) {
    std::vector<std::int64_t> ids;
    transaction([&] { ids = write_new_runs(point_id, round, runs, engine_version); });
    return ids;
}

void Store::set_point_json(std::int64_t point_id, const std::string& point_json) {
    sqlite3_stmt* st = prepare("UPDATE points SET point_json=?, updated_at=? WHERE id=?");
    Reset r{st};
    Binder{st}(point_json)(now_s())(point_id);
    if (sqlite3_step(st) != SQLITE_DONE) throw StoreError(sqlite3_errmsg(db_));
    settings_.erase(point_id);
}

void Store::write_adopted_runs(std::int64_t point_id, std::int64_t study_id, std::int64_t twin_id,
                               const std::string& point_json) {
    sqlite3_stmt* link = prepare(
        "INSERT OR IGNORE INTO point_runs(point_id, run_id, round, horizon) "
        "SELECT ?, run_id, round, horizon FROM point_runs WHERE point_id=?");
    {
        Reset r{link};
        Binder{link}(point_id)(twin_id);
        if (sqlite3_step(link) != SQLITE_DONE) throw StoreError(sqlite3_errmsg(db_));
    }
    const int linked = sqlite3_changes(db_);
    sqlite3_stmt* up = prepare(
        "UPDATE points SET round=(SELECT IFNULL(max(round), 0) FROM point_runs WHERE point_id=?), point_json=?, "
        "updated_at=? WHERE id=?");
    {
        Reset r{up};
        Binder{up}(point_id)(point_json)(now_s())(point_id);
        if (sqlite3_step(up) != SQLITE_DONE) throw StoreError(sqlite3_errmsg(db_));
    }
    settings_.erase(point_id);
    log("adopted", fmt::format("{} runs of point {} (the same measurement) taken as this point's", linked, twin_id),
        study_id, point_id);
}

std::vector<PointRow> Store::complete_points_like(const PointRow& like) {
    static const std::string sql = std::string("SELECT ") + kPointCols +
                                   " FROM points WHERE status = 'complete' AND study_id <> ? AND L=? AND h=? AND E_cb=? "
                                   "AND s_cb=? AND seed=? AND study_id IN (SELECT id FROM studies WHERE status IN "
                                   "('queued','running','complete')) ORDER BY id";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    Binder{st}(like.study_id)(like.L)(like.h)(like.E_cb)(like.s_cb)(std::to_string(like.seed));
    return read_points(st);
}

void Store::write_point_update(std::int64_t point_id, std::int64_t study_id, const PointUpdate& u) {
    sqlite3_stmt* st = prepare(
        "UPDATE points SET status=?, round=?, bracketed=?, F_ex=?, lo=?, hi=?, w=?, w_rel=?, runs=?, undecided=?, "
        "cpu_s=?, stop_reason=?, message=?, updated_at=?, F_ex_rho=?, lo_rho=?, hi_rho=?, disagreeing=? WHERE id=?");
    Reset r{st};
    Binder{st}(u.status)(u.round)(u.bracketed ? 1 : 0)(u.F_ex)(u.lo)(u.hi)(u.w)(u.w_rel)(u.runs)(u.undecided)(
        u.cpu_s)(u.stop_reason)(u.message)(now_s())(u.F_ex_rho)(u.lo_rho)(u.hi_rho)(u.disagreeing)(point_id);
    if (sqlite3_step(st) != SQLITE_DONE) throw StoreError(sqlite3_errmsg(db_));
    if (is_terminal(u.status))
        log(std::string("point_") + to_string(u.status), u.stop_reason + (u.message.empty() ? "" : ": " + u.message),
            study_id, point_id);
}

void Store::update_point(std::int64_t point_id, const PointUpdate& u) {
    transaction([&] {
        const auto p = point(point_id);
        write_point_update(point_id, p ? p->study_id : 0, u);
    });
}

bool Store::run_still_failed(std::int64_t run_id) {
    sqlite3_stmt* st = prepare("SELECT 1 FROM runs WHERE id=? AND status='failed'");
    Reset r{st};
    Binder{st}(run_id);
    return sqlite3_step(st) == SQLITE_ROW;
}

bool Store::apply(std::int64_t point_id, std::int64_t study_id, const PointChange& c, const std::string& engine_version) {
    Transaction t(*this);
    // BEGIN IMMEDIATE: a retry commits wholly before this reads the failed run or after it writes.
    if (c.fail_because_of != 0 && !run_still_failed(c.fail_because_of)) return false;
    if (!c.reopen_study.empty()) write_study_reopened(study_id, c.reopen_study);
    write_point_update(point_id, study_id, c.update);
    if (!c.watch.empty()) write_watch(point_id, c.watch);
    if (!c.new_runs.empty()) write_new_runs(point_id, c.update.round + 1, c.new_runs, engine_version);
    if (c.adopt_runs_of > 0) write_adopted_runs(point_id, study_id, c.adopt_runs_of, c.point_json);
    if (c.refresh_study) settle_study(study_id);
    t.commit();
    return true;
}

bool Store::fail_point(std::int64_t point_id, std::int64_t run_id, const PointUpdate& u) {
    bool wrote = false;
    transaction([&] {
        if (!run_still_failed(run_id)) return;
        const auto p = point(point_id);
        write_point_update(point_id, p ? p->study_id : 0, u);
        wrote = true;
    });
    return wrote;
}

std::optional<WorkStatus> Store::settle_study(std::int64_t study_id) {
    // The counts of a going study's points by status, in one read (not the whole progress). It
    // finishes when every point has: failed when every one failed.
    sqlite3_stmt* q = prepare(
        "SELECT count(p.id), IFNULL(sum(p.status IN ('complete','failed')),0), IFNULL(sum(p.status='failed'),0) "
        "FROM studies s LEFT JOIN points p ON p.study_id=s.id WHERE s.id=? AND s.status IN ('queued','running') "
        "GROUP BY s.id");
    int total = 0, finished = 0, failed = 0;
    {
        Reset r{q};
        Binder{q}(study_id);
        if (sqlite3_step(q) != SQLITE_ROW) return std::nullopt;  // finished already, or no such study
        total = static_cast<int>(col_int(q, 0));
        finished = static_cast<int>(col_int(q, 1));
        failed = static_cast<int>(col_int(q, 2));
    }
    if (finished < total) return std::nullopt;
    const WorkStatus status = failed == total ? WorkStatus::Failed : WorkStatus::Complete;
    const double t = now_s();
    sqlite3_stmt* st = prepare("UPDATE studies SET status=?, message=?, updated_at=?, finished_at=? WHERE id=?");
    Reset r{st};
    const std::string msg = failed ? fmt::format("{} of {} points failed", failed, total) : "";
    Binder{st}(status)(msg)(t)(t)(study_id);
    sqlite3_step(st);
    log(std::string("study_") + to_string(status), msg, study_id);
    return status;
}

WorkStatus Store::refresh_study(std::int64_t study_id) {
    WorkStatus status = WorkStatus::Queued;
    transaction([&] {
        settle_study(study_id);
        if (const auto s = study(study_id)) status = s->status;
    });
    return status;
}

void Store::write_study_reopened(std::int64_t study_id, const std::string& why) {
    // Only a complete study runs again (a canceled or failed one stays as it is).
    sqlite3_stmt* st = prepare(
        "UPDATE studies SET status='running', message='', updated_at=?, finished_at=NULL WHERE id=? AND "
        "status='complete'");
    Reset r{st};
    Binder{st}(now_s())(study_id);
    if (sqlite3_step(st) != SQLITE_DONE) throw StoreError(std::string("reopen study: ") + sqlite3_errmsg(db_));
    if (sqlite3_changes(db_) > 0) log("study_reopened", why, study_id);
}

void Store::reopen_study(std::int64_t study_id, const std::string& why) {
    transaction([&] { write_study_reopened(study_id, why); });
}

std::vector<RunRow> Store::runnable_runs(int limit) {
    // Fair share over time: the study that has been given the fewest runs (running or
    // finished) per unit of priority goes first (ties: the older study); within a study, the
    // run queued first (lowest id) goes first, whatever its point. Taking the points in order
    // instead starved a study's later points while an earlier one kept proposing rounds: at
    // L = 60 the second pilot of section (c), which the study's other points wait for, had two
    // runs queued for 2.7 hours while the first pilot's newer rounds ran. (A continued run keeps
    // its id, so it goes before the newer rounds: its point waits for it.)
    // Counting only the runs running now would starve the younger studies whenever there are
    // fewer workers than studies (ties go to the older).
    // The time is the one the active studies share: runs given before the youngest of them was
    // submitted do not count. Counting a study's whole history instead gave an imported study
    // of 134 runs at priority 5 no worker at all for the first 14 runs of a study submitted
    // beside it at priority 1 (and would have for 27).
    // The queue is not scanned: the studies are put in that order and asked, best first, for
    // their next queued runs (an indexed read each), so a pick costs about the number of active
    // studies, not the number of queued runs.
    if (limit <= 0) return {};
    struct Share {
        std::int64_t study;
        int priority, given = 0;
        bool exhausted = false;
        std::vector<std::int64_t> next;  // its queued runs, in order, not yet taken
        std::size_t pos = 0;
    };
    std::vector<Share> studies;
    double since = 0;  // the youngest active study's submission
    {
        sqlite3_stmt* st =
            prepare("SELECT id, priority, created_at FROM studies WHERE status IN ('queued','running') ORDER BY id");
        Reset r{st};
        while (sqlite3_step(st) == SQLITE_ROW) {
            Share s;
            s.study = col_int(st, 0);
            s.priority = static_cast<int>(col_int(st, 1));
            since = std::max(since, sqlite3_column_double(st, 2));
            studies.push_back(std::move(s));
        }
    }
    if (studies.empty()) return {};
    {
        std::map<std::int64_t, int> given;
        sqlite3_stmt* rs = prepare(
            "SELECT p.study_id, count(DISTINCT r.id) FROM runs r JOIN point_runs pr ON pr.run_id=r.id JOIN points p ON "
            "p.id=pr.point_id WHERE r.status IN ('running','done','failed') AND "
            "IFNULL(r.started_at, IFNULL(r.finished_at, r.created_at)) >= ? GROUP BY p.study_id");
        Reset rr{rs};
        Binder{rs}(since);
        while (sqlite3_step(rs) == SQLITE_ROW) given[col_int(rs, 0)] = static_cast<int>(col_int(rs, 1));
        for (Share& s : studies) s.given = given.count(s.study) ? given[s.study] : 0;
    }
    sqlite3_stmt* q = prepare(
        // The join order is forced (CROSS JOIN): from the study's points, not from every queued
        // run of the store, which SQLite's planner picks for ORDER BY r.id otherwise.
        "SELECT DISTINCT r.id FROM points p CROSS JOIN point_runs pr CROSS JOIN runs r WHERE p.study_id=? AND "
        "p.status IN ('queued','running') AND pr.point_id=p.id AND r.id=pr.run_id AND r.status='queued' "
        "ORDER BY r.id LIMIT ?");
    std::unordered_set<std::int64_t> taken;  // a run wanted by two points (or studies) is given once
    std::vector<RunRow> out;
    while (static_cast<int>(out.size()) < limit) {
        Share* best = nullptr;
        double best_share = 0;
        for (Share& s : studies) {
            if (s.exhausted) continue;
            const double share = (s.given + 1.0) / std::max(1, s.priority);
            if (!best || share < best_share) {  // first in order wins ties: the older study
                best = &s;
                best_share = share;
            }
        }
        if (!best) break;
        if (best->pos >= best->next.size()) {  // ask the study for (more of) its queued runs
            Reset r{q};
            Binder{q}(best->study)(static_cast<int>(best->next.size()) + limit);
            best->next.clear();
            best->pos = 0;
            while (sqlite3_step(q) == SQLITE_ROW) best->next.push_back(col_int(q, 0));
            while (best->pos < best->next.size() && taken.count(best->next[best->pos])) ++best->pos;
            if (best->pos >= best->next.size()) {
                best->exhausted = true;
                continue;
            }
        }
        const std::int64_t id = best->next[best->pos++];
        while (best->pos < best->next.size() && taken.count(best->next[best->pos])) ++best->pos;
        if (!taken.insert(id).second) continue;
        best->given += 1;
        if (auto row = run(id)) out.push_back(std::move(*row));
    }
    return out;
}

bool Store::mark_run_started(std::int64_t run_id, const std::string& job_id, const std::string& host) {
    bool started = false;
    transaction([&] {
        sqlite3_stmt* st = prepare(
            "UPDATE runs SET status='running', attempts=attempts+1, job_id=?, host=?, started_at=IFNULL(started_at, ?) "
            "WHERE id=? AND status='queued'");
        Reset r{st};
        Binder{st}(job_id)(host)(now_s())(run_id);
        sqlite3_step(st);
        started = sqlite3_changes(db_) > 0;
        if (started) log("run_started", "job " + job_id + " on " + host, 0, 0, run_id);
    });
    return started;
}

void Store::mark_run_done(std::int64_t run_id, const RunResult& x) {
    transaction([&] {
        sqlite3_stmt* st = prepare(
            "UPDATE runs SET status='done', outcome=?, stop_reason=?, verdict=?, t_decided=?, t_end=?, events=?, "
            "cpu_s=cpu_s+?, wall_s=?, host=?, summary_json=?, series_json=?, finished_at=?, outcome_rho=NULLIF(?,''), "
            "verdict_rho=?, t_decided_rho=?, horizon=IFNULL(?, horizon) WHERE id=?");
        Reset r{st};
        Binder{st}(std::string(to_string(x.outcome)))(x.stop_reason)(x.verdict)(x.t_decided)(x.t_end)(static_cast<std::int64_t>(x.events))(
            x.cpu_s)(x.wall_s)(x.host)(x.summary_json)(x.series_json)(now_s())(outcome_text(x.outcome_rho))(x.verdict_rho)(
            !x.outcome_rho ? kNaN : x.t_decided_rho)(x.horizon > 0 ? x.horizon : kNaN)(run_id);
        if (sqlite3_step(st) != SQLITE_DONE) throw StoreError(sqlite3_errmsg(db_));
        log("run_done", std::string(to_string(x.outcome)) + " (" + x.stop_reason + "): " + x.verdict, 0, 0, run_id);
    });
}

int Store::write_watch(std::int64_t point_id, const std::vector<std::pair<std::int64_t, double>>& run_horizons) {
    int n = 0;
    sqlite3_stmt* link = prepare("UPDATE point_runs SET horizon=? WHERE point_id=? AND run_id=?");
    sqlite3_stmt* st = prepare(
        "UPDATE runs SET status='queued', job_id='', horizon=?, continued_from=? WHERE id=? AND status='done' AND "
        "outcome='undecided'");
    for (const auto& [id, T] : run_horizons) {
        {
            Reset r{link};
            Binder{link}(T)(point_id)(id);
            if (sqlite3_step(link) != SQLITE_DONE) throw StoreError(sqlite3_errmsg(db_));
        }
        const auto row = run(id);
        const double reached = row ? (row->horizon > 0 ? row->horizon : row->t_end) : 0;
        // Already run that far (for another point), or on its way: nothing to compute.
        if (!row || row->status != RunStatus::Done || row->outcome != Outcome::Undecided || reached >= T * (1 - 1e-12)) continue;
        const std::string snap = continued_entry(reached, static_cast<unsigned long long>(row->events), row->cpu_s);
        const std::string list = row->continued_from.empty() || row->continued_from == "[]"
                                     ? "[" + snap + "]"
                                     : row->continued_from.substr(0, row->continued_from.size() - 1) + "," + snap + "]";
        Reset r{st};
        Binder{st}(T)(list)(id);
        if (sqlite3_step(st) != SQLITE_DONE) throw StoreError(sqlite3_errmsg(db_));
        if (sqlite3_changes(db_) == 0) continue;
        ++n;
        char msg[96];
        std::snprintf(msg, sizeof msg, "undecided at t = %.6g: continued to t = %.6g", reached, T);
        log("run_continued", msg, 0, point_id, id);
    }
    return n;
}

int Store::watch_runs(std::int64_t point_id, const std::vector<std::pair<std::int64_t, double>>& run_horizons) {
    int n = 0;
    transaction([&] { n = write_watch(point_id, run_horizons); });
    return n;
}

void Store::mark_run_requeued(std::int64_t run_id, double cpu_s, const std::string& why, bool failed_attempt) {
    transaction([&] {
        sqlite3_stmt* st =
            prepare("UPDATE runs SET status='queued', cpu_s=cpu_s+?, failures=failures+?, job_id='' WHERE id=?");
        Reset r{st};
        Binder{st}(cpu_s)(failed_attempt ? 1 : 0)(run_id);
        sqlite3_step(st);
        log("run_requeued", why, 0, 0, run_id);
    });
}

void Store::mark_run_failed(std::int64_t run_id, double cpu_s, const std::string& why) {
    transaction([&] {
        sqlite3_stmt* st = prepare(
            "UPDATE runs SET status='failed', stop_reason=?, cpu_s=cpu_s+?, job_id='', finished_at=? WHERE id=?");
        Reset r{st};
        Binder{st}(why)(cpu_s)(now_s())(run_id);
        sqlite3_step(st);
        log("run_failed", why, 0, 0, run_id);
    });
}

void Store::mark_run_canceled(std::int64_t run_id, const std::string& why) {
    transaction([&] {
        // Back to queued, not a terminal state: if another study later wants the same run, it
        // starts again (from its checkpoint); nothing of it is lost.
        sqlite3_stmt* st = prepare("UPDATE runs SET status='queued', job_id='' WHERE id=? AND status='running'");
        Reset r{st};
        Binder{st}(run_id);
        sqlite3_step(st);
        log("run_canceled", why, 0, 0, run_id);
    });
}

std::vector<RunRow> Store::orphaned_running_runs() {
    static const std::string sql = std::string("SELECT ") + kRunCols +
        " FROM runs r WHERE r.status='running' AND NOT EXISTS (SELECT 1 FROM point_runs pr JOIN points p ON "
        "p.id=pr.point_id JOIN studies s ON s.id=p.study_id WHERE pr.run_id=r.id AND p.status IN ('queued','running') "
        "AND s.status IN ('queued','running')) ORDER BY r.id";
    sqlite3_stmt* st = prepare(sql.c_str());
    Reset r{st};
    std::vector<RunRow> out;
    while (sqlite3_step(st) == SQLITE_ROW) out.push_back(read_run(st));
    return out;
}

std::vector<std::int64_t> Store::points_of_run(std::int64_t run_id) {
    sqlite3_stmt* st = prepare(
        "SELECT p.id FROM point_runs pr JOIN points p ON p.id=pr.point_id JOIN studies s ON s.id=p.study_id "
        "WHERE pr.run_id=? AND p.status IN ('queued','running') AND s.status IN ('queued','running') ORDER BY p.id");
    Reset r{st};
    Binder{st}(run_id);
    std::vector<std::int64_t> out;
    while (sqlite3_step(st) == SQLITE_ROW) out.push_back(col_int(st, 0));
    return out;
}

void Store::log(const std::string& kind, const std::string& message, std::int64_t study_id, std::int64_t point_id,
                std::int64_t run_id) {
    sqlite3_stmt* st =
        prepare("INSERT INTO events(at, kind, study_id, point_id, run_id, message) VALUES(?,?,NULLIF(?,0),NULLIF(?,0),"
                "NULLIF(?,0),?)");
    Reset r{st};
    Binder{st}(now_s())(kind)(study_id)(point_id)(run_id)(message);
    if (sqlite3_step(st) != SQLITE_DONE) throw StoreError(std::string("event log: ") + sqlite3_errmsg(db_));
}

std::string continued_entry(double T, unsigned long long events, double cpu_s) {
    char snap[160];
    std::snprintf(snap, sizeof snap, "{\"T\":%.17g,\"events\":%llu,\"cpu_s\":%.17g}", T, events, cpu_s);
    return snap;
}

std::vector<double> continued_horizons(const std::string& continued_from) {
    std::vector<double> out;
    if (continued_from.empty()) return out;
    const nlohmann::json j = parse_stored_json(continued_from);
    if (!j.is_array()) return out;
    for (const nlohmann::json& e : j) {
        if (e.is_number()) out.push_back(e.get<double>());
        else if (e.is_object() && e.contains("T") && e["T"].is_number()) out.push_back(e["T"].get<double>());
    }
    return out;
}

}  // namespace wetsweep
