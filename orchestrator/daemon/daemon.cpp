#include "orchestrator/daemon/daemon.hpp"
#include "orchestrator/util/files.hpp"
#include "engine/hash.hpp"

#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "orchestrator/measure/estimator.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/run/run_contract.hpp"
#include "orchestrator/spec/scene_json.hpp"

namespace wetsweep {

using nlohmann::json;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool file_exists(const std::string& p) {
    struct stat sb {};
    return ::stat(p.c_str(), &sb) == 0;
}


void write_file(const std::string& path, const std::string& text) {
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out << text;
        if (!out) throw std::runtime_error("cannot write " + tmp);
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot write " + path);
}

Outcome outcome_from(const std::string& s) {
    if (s == "flowing") return Outcome::Flowing;
    if (s == "arrested") return Outcome::Arrested;
    return Outcome::Undecided;
}

}  // namespace

std::string run_key(const std::string& scene_json, bool early_stop, const std::string& engine_version) {
    // The judging is part of what a run is: runs judged before the E_y* rule (plain "judge")
    // are not reused for verdicts they never had.
    const std::string what =
        engine_version + "\n" + scene_json + "\n" + (early_stop ? "judge:ey_star+rho" : "judge:ey_star+rho,no-early-stop");
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a(what)));
    return buf;
}

Daemon::Daemon(Store& store, Executor& executor, DaemonOptions opt) : store_(store), exec_(executor), opt_(opt) {
    stats_.workers = exec_.capacity();
}

const PointSpec& Daemon::spec_of(const PointRow& p) {
    auto it = specs_.find(p.id);
    if (it == specs_.end()) it = specs_.emplace(p.id, point_spec_from_json(p.point_json)).first;
    return it->second;
}

void Daemon::recover() {
    const std::vector<RunRow> running = store_.runs_with_status("running");
    std::vector<Job> jobs;
    for (const RunRow& r : running) {
        Job j;
        j.run_id = r.id;
        j.dir = r.dir;
        j.label = "r" + std::to_string(r.id);
        j.timeout_s = opt_.run_timeout_s;
        jobs.push_back(j);
    }
    const std::vector<std::int64_t> adopted = exec_.adopt(jobs);
    for (const RunRow& r : running) {
        if (std::find(adopted.begin(), adopted.end(), r.id) != adopted.end()) {
            in_flight_.insert(r.id);
            spdlog::info("run {} still running in the executor: adopted", r.id);
            continue;
        }
        try {
            RunResult res = read_run_result(r.dir);
            res.host = r.host;
            store_.mark_run_done(r.id, res);
            spdlog::info("run {} finished while the daemon was down: recorded ({})", r.id, res.outcome);
        } catch (const std::exception&) {
            store_.mark_run_requeued(r.id, 0, "daemon restarted while the run was in flight", false);
            spdlog::info("run {} was in flight when the daemon stopped: queued again", r.id);
        }
    }
    all_dirty_ = true;
}

void Daemon::finish(const Finished& f) {
    in_flight_.erase(f.run_id);
    const bool asked_to_stop = canceling_.erase(f.run_id) > 0;
    for (std::int64_t p : store_.points_of_run(f.run_id)) dirty_.insert(p);
    const auto row = store_.run(f.run_id);
    if (!row) return;
    if (f.end == JobEnd::Canceled || (asked_to_stop && f.end != JobEnd::Succeeded)) {
        store_.mark_run_canceled(f.run_id, "no point wants it any more");
        return;
    }
    std::string why;
    if (f.end == JobEnd::Succeeded) {
        try {
            RunResult res = read_run_result(row->dir);
            if (f.cpu_s > 0) res.cpu_s = f.cpu_s;
            res.host = f.host;
            store_.mark_run_done(f.run_id, res);
            spdlog::info("run {} F = {:.5g}: {} at t = {:.1f} ({:.1f} CPU s)", f.run_id, row->F, res.outcome, res.t_end,
                         res.cpu_s);
            retain(f.run_id);
            return;
        } catch (const std::exception& e) {
            why = std::string("engine error: ") + e.what();
        }
    } else {
        why = std::string(to_string(f.end)) + " (" + f.detail + ")";
    }
    const bool engine_error = f.end == JobEnd::EngineError || f.end == JobEnd::Succeeded;
    if (row->failures + 1 < opt_.max_failures) {
        // An engine error may have come from a damaged checkpoint: start afresh then.
        if (engine_error) std::remove((row->dir + "/checkpoint.bin").c_str());
        store_.mark_run_requeued(f.run_id, f.cpu_s, why + "; retrying", true);
        spdlog::warn("run {}: {}; retrying ({} of {})", f.run_id, why, row->failures + 1, opt_.max_failures);
    } else {
        store_.mark_run_failed(f.run_id, f.cpu_s, why);
        spdlog::error("run {}: {}; failed after {} attempts", f.run_id, why, opt_.max_failures);
        retain(f.run_id);
    }
}

// The retention policy, applied as a run finishes: its checkpoint goes unless it may be needed.
void Daemon::retain(std::int64_t run_id) {
    if (opt_.keep_checkpoints == KeepCheckpoints::All) return;
    const auto row = store_.run(run_id);
    if (!row) return;
    for (const Reclaimed& r : reclaim(opt_.keep_checkpoints, *row))
        spdlog::debug("run {}: {} removed ({} bytes)", run_id, r.path, r.bytes);
}

void Daemon::advance(const PointRow& p) {
    const PointSpec& ps = spec_of(p);
    const std::vector<RunRow> runs = store_.point_runs(p.id);
    std::vector<Trial> trials, trials_rho;  // the primary's verdicts and the rho rule's
    int disagreeing = 0;
    bool open = false;
    const RunRow* failed = nullptr;
    for (const RunRow& r : runs) {
        if (r.status == "done") {
            trials.push_back({r.F, r.seed, outcome_from(r.outcome), r.cpu_s, static_cast<double>(r.events)});
            trials_rho.push_back({r.F, r.seed, outcome_from(r.outcome_rho), r.cpu_s, static_cast<double>(r.events)});
            if (!r.outcome_rho.empty() && r.outcome_rho != r.outcome) ++disagreeing;
        }
        else if (r.status == "failed") failed = failed ? failed : &r;
        else open = true;
    }
    // The estimator sees the trials in a canonical order, whatever order they finished in.
    std::sort(trials.begin(), trials.end(),
              [](const Trial& a, const Trial& b) { return a.F != b.F ? a.F < b.F : a.seed < b.seed; });
    const Estimate est = estimate(ps.settings, trials);
    PointUpdate u;
    // The second opinion: the same estimator on the rho rule's verdicts (it only reports; the
    // proposals and the stopping follow the primary).
    {
        std::sort(trials_rho.begin(), trials_rho.end(),
                  [](const Trial& a, const Trial& b) { return a.F != b.F ? a.F < b.F : a.seed < b.seed; });
        const Estimate second = estimate(ps.settings, trials_rho);
        const bool any = std::any_of(trials_rho.begin(), trials_rho.end(),
                                     [](const Trial& t) { return t.outcome != Outcome::Undecided; });
        u.F_ex_rho = any ? second.F_ex : kNaN;
        u.lo_rho = any ? second.lo : kNaN;
        u.hi_rho = any ? second.hi : kNaN;
        u.disagreeing = disagreeing;
    }
    u.round = p.round;
    u.bracketed = est.bracketed;
    u.F_ex = trials.empty() ? kNaN : est.F_ex;
    u.lo = trials.empty() ? kNaN : est.lo;
    u.hi = trials.empty() ? kNaN : est.hi;  // +inf (open bound) is stored as NULL
    u.w = est.bracketed ? est.w : kNaN;
    u.w_rel = est.bracketed ? est.w_rel : kNaN;
    u.runs = est.runs;
    u.undecided = est.undecided;
    u.cpu_s = est.cpu_s;
    u.status = "running";
    if (failed) {
        u.status = "failed";
        u.stop_reason = "run_failed";
        u.message = "run " + std::to_string(failed->id) + " (F = " + std::to_string(failed->F) + ") failed: " +
                    failed->stop_reason;
        store_.update_point(p.id, u);
        store_.refresh_study(p.study_id);
        return;
    }
    if (open) {
        store_.update_point(p.id, u);
        return;
    }
    if (est.done) {
        u.status = "complete";
        u.stop_reason = est.stop_reason;
        store_.update_point(p.id, u);
        store_.refresh_study(p.study_id);
        spdlog::info("point {} (study {}): F_ex = {:.5g} [{:.5g}, {:.5g}] after {} runs ({})", p.id, p.study_id,
                     est.F_ex, est.lo, est.hi, est.runs, est.stop_reason);
        return;
    }
    const std::vector<Proposal> props = propose(ps.settings, ps.scene.seed, trials, {}, std::max(1, ps.batch));
    if (props.empty()) {
        u.status = "failed";
        u.stop_reason = "estimator";
        u.message = "the estimator proposed no run although the estimate is not done";
        store_.update_point(p.id, u);
        store_.refresh_study(p.study_id);
        return;
    }
    std::vector<RunRequest> req;
    for (const Proposal& q : props) {
        Scene s = ps.scene;
        s.F = q.F;
        s.seed = q.seed;
        json sj = scene_to_input_json(s);
        sj["seed"] = q.seed;
        RunRequest r;
        r.scene_json = sj.dump();
        r.run_key = run_key(r.scene_json, ps.criterion.early_stop, opt_.engine_version);
        r.F = q.F;
        r.seed = q.seed;
        req.push_back(std::move(r));
    }
    store_.update_point(p.id, u);
    store_.add_runs(p.id, p.round + 1, req, opt_.engine_version);
    dirty_.insert(p.id);  // a reused run may already be done
}

void Daemon::start(const RunRow& r) {
    make_dirs(r.dir);
    write_file(r.dir + "/scene.json", r.scene_json + "\n");
    std::remove((r.dir + "/result.json").c_str());
    Job j;
    j.run_id = r.id;
    j.dir = r.dir;
    j.resume = file_exists(r.dir + "/checkpoint.bin");
    j.timeout_s = opt_.run_timeout_s;
    j.label = "r" + std::to_string(r.id);
    // Recorded as running before it starts: a daemon that dies in between finds a run to
    // requeue, never a job it does not know about. A run an import completed since it was
    // picked is not started.
    if (!store_.mark_run_started(r.id, "", "")) {
        for (std::int64_t p : store_.points_of_run(r.id)) dirty_.insert(p);
        return;
    }
    exec_.start(j);
    in_flight_.insert(r.id);
    spdlog::info("run {} F = {:.5g} started{}", r.id, r.F, j.resume ? " (resumed from its checkpoint)" : "");
}

bool Daemon::tick() {
    bool changed = false;
    // An archive imported meanwhile (by another connection) may hold studies to go on with or
    // results that points here wait for: every active point is looked at again.
    if (imports_.seen_new(store_)) all_dirty_ = true;
    for (const Finished& f : exec_.poll()) {
        finish(f);
        changed = true;
    }
    for (const RunRow& r : store_.orphaned_running_runs()) {
        if (in_flight_.count(r.id) && !canceling_.count(r.id)) {
            exec_.cancel(r.id);
            canceling_.insert(r.id);
            changed = true;
        } else if (!in_flight_.count(r.id)) {
            store_.mark_run_canceled(r.id, "no point wants it any more");
        }
    }
    // What a pass looks at is what changed (its cost must not grow with what exists): after a
    // start or an import every active point; otherwise the points whose runs ended or were
    // added (dirty_) and those of the studies submitted since the last pass. A point's estimate
    // only changes when its runs do, so nothing else needs reading.
    const std::int64_t newest = store_.max_study_id();
    std::vector<PointRow> points;
    std::set<std::int64_t> todo;
    todo.swap(dirty_);  // advance() marks points for the next pass
    if (all_dirty_) {
        points = store_.active_points();
    } else {
        if (newest > last_study_id_) points = store_.active_points_of_studies(last_study_id_, newest);
        for (std::int64_t id : todo)
            if (auto p = store_.active_point(id)) points.push_back(std::move(*p));
        // The order of an all-points pass (study, point), so the runs get the same ids.
        std::sort(points.begin(), points.end(), [](const PointRow& a, const PointRow& b) {
            return a.study_id != b.study_id ? a.study_id < b.study_id : a.idx < b.idx;
        });
        points.erase(std::unique(points.begin(), points.end(),
                                 [](const PointRow& a, const PointRow& b) { return a.id == b.id; }),
                     points.end());
    }
    last_study_id_ = std::max(last_study_id_, newest);
    for (const PointRow& p : points) {
        try {
            advance(p);
        } catch (const std::exception& e) {  // a damaged row fails its point, not the daemon
            PointUpdate u;
            u.F_ex = u.lo = u.hi = u.w = u.w_rel = kNaN;
            u.status = "failed";
            u.stop_reason = "error";
            u.message = e.what();
            store_.update_point(p.id, u);
            store_.refresh_study(p.study_id);
        }
        changed = true;
    }
    const bool looked_at_all = all_dirty_;
    all_dirty_ = false;
    // The queue is read again only when something changed, or when the last look filled every
    // free worker (more may be waiting).
    const int free = exec_.capacity() - static_cast<int>(in_flight_.size());
    if (free > 0 && (changed || runnable_stale_ || looked_at_all)) {
        const std::vector<RunRow> runnable = store_.runnable_runs(free);
        runnable_stale_ = static_cast<int>(runnable.size()) == free;
        for (const RunRow& r : runnable) {
            try {
                start(r);
            } catch (const std::exception& e) {
                spdlog::error("run {} could not be started: {}", r.id, e.what());
                store_.mark_run_failed(r.id, 0, std::string("could not start: ") + e.what());
                for (std::int64_t p : store_.points_of_run(r.id)) dirty_.insert(p);
            }
            changed = true;
        }
    }
    if (!changed && !looked_at_all) return false;
    int queued = 0;
    for (const auto& [status, n] : store_.run_counts())
        if (status == "queued") queued = n;
    stats_.busy = static_cast<int>(in_flight_.size());
    stats_.queued = queued;
    return changed;
}

}  // namespace wetsweep
