#include "orchestrator/daemon/daemon.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "orchestrator/point/point.hpp"
#include "orchestrator/point/study_prior.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/run/run_contract.hpp"
#include "orchestrator/util/files.hpp"

namespace wetsweep {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

Daemon::Daemon(Store& store, Executor& executor, DaemonOptions opt) : store_(store), exec_(executor), opt_(opt) {
    stats_.workers = exec_.capacity();
}

const PointSpec& Daemon::spec_of(const PointRow& p) {
    auto it = specs_.find(p.id);
    if (it == specs_.end()) it = specs_.emplace(p.id, point_spec_from_json(p.point_json)).first;
    return it->second;
}

// A point read once: its settings, its runs, and the state they make (point_state.hpp).
PointState Daemon::state_of(const PointRow& p) {
    const PointSpec& spec = spec_of(p);
    const std::vector<RunRow> runs = store_.point_runs(p.id);
    PointState state = point_state(p, spec, runs);
    if (runs.empty() && !is_terminal(p.status)) state.twin = twin_of(p, spec);
    return state;
}

// The oldest finished point of another study that measures what p does (point.hpp,
// same_measurement), with every run done on this daemon's engine (a run of another engine
// version is another run: its key differs); none when there is no such point. Looked for only
// while p has no run: once for a point that finds one, at each look for one that waits without
// (one scan of the points table, which holds tens to hundreds of rows).
std::optional<Twin> Daemon::twin_of(const PointRow& p, const PointSpec& spec) {
    for (const PointRow& q : store_.complete_points_like(p)) {
        try {
            if (!same_measurement(spec_of(q), spec)) continue;
        } catch (const std::exception&) {  // a damaged row is nobody's twin
            continue;
        }
        const std::vector<RunRow> runs = store_.point_runs(q.id);
        const bool usable = !runs.empty() && std::all_of(runs.begin(), runs.end(), [&](const RunRow& r) {
            return r.status == RunStatus::Done && r.engine_version == opt_.engine_version;
        });
        if (!usable) continue;
        Twin t;
        t.point_id = q.id;
        t.study_id = q.study_id;
        const auto study = store_.study(q.study_id);
        t.study_name = study ? study->name : std::string();
        t.runs = static_cast<int>(runs.size());
        return t;
    }
    return std::nullopt;
}

// The states of a study's points whose settings can be read (a damaged row fails its point on
// its own).
std::vector<PointState> Daemon::study_states(std::int64_t study_id) {
    std::vector<PointState> out;
    for (const PointRow& q : store_.points(study_id)) {
        try {
            out.push_back(state_of(q));
        } catch (const std::exception&) {
        }
    }
    return out;
}

// Freezes the study's priors into its points (orchestrator/point/study_prior.hpp): the width
// prior into each point that goes on, once every point is a pilot or finished; the location
// prior into each point waiting for it, once every pilot has finished. False when neither was
// frozen now.
bool Daemon::freeze_study_priors(std::int64_t study_id) {
    bool any = false;
    for (const bool width : {true, false}) {
        const std::vector<PointState> states = study_states(study_id);
        std::vector<std::pair<std::int64_t, PointSpec>> frozen =
            width ? frozen_width_priors(states) : frozen_location_priors(states);
        if (frozen.empty()) continue;
        store_.transaction([&] {
            for (const auto& [id, f] : frozen) store_.set_point_json(id, point_spec_json(f));
        });
        for (auto& [id, f] : frozen) {
            if (width) {
                const WidthPrior& w = f.settings.w_prior;
                spdlog::info("point {} (study {}): width prior from {} points: w_rel {:.4g} (x/ {:.3g}), flat share {:.2g}",
                             id, study_id, w.points, w.flat ? 0.0 : std::exp(w.ln_mean), w.flat ? 0.0 : std::exp(w.ln_sd),
                             w.flat ? 1.0 : w.flat_weight);
            } else if (f.settings.location.given) {
                const LocationPrior& l = f.settings.location;
                spdlog::info("point {} (study {}): F_ex predicted {:.5g} (+- {:.2g}%) by {} from {} pilots", id, study_id, l.F,
                             100 * l.ln_sd, f.location_model, l.points);
            } else {
                spdlog::info("point {} (study {}): no prediction of F_ex ({}): it starts from F_guess", id, study_id,
                             f.location_model);
            }
            specs_[id] = std::move(f);
            dirty_.insert(id);
        }
        any = true;
    }
    return any;
}

void Daemon::recover() {
    const std::vector<RunRow> running = store_.runs_with_status(RunStatus::Running);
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
            spdlog::info("run {} finished while the daemon was down: recorded ({})", r.id, to_string(res.outcome));
        } catch (const std::exception&) {
            store_.mark_run_requeued(r.id, 0, "daemon restarted while the run was in flight", false);
            spdlog::info("run {} was in flight when the daemon stopped: queued again", r.id);
        }
    }
    all_dirty_ = true;
}

int Daemon::stop() {
    int stopped = 0;
    for (const Finished& f : exec_.stop()) {
        if (f.end != JobEnd::Stopped) {  // it had ended by itself, unpolled
            finish(f);
            continue;
        }
        in_flight_.erase(f.run_id);
        canceling_.erase(f.run_id);
        store_.mark_run_requeued(f.run_id, f.cpu_s, "the daemon stopped while the run was in flight", false);
        spdlog::info("run {} stopped with the daemon ({:.1f} CPU s booked): queued, to resume from its checkpoint", f.run_id,
                     f.cpu_s);
        ++stopped;
    }
    return stopped;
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
            spdlog::info("run {} F = {:.5g}: {} at t = {:.1f} ({:.1f} CPU s)", f.run_id, row->F, to_string(res.outcome), res.t_end,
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

// A point: read once, decided (orchestrator/point/point.hpp), the decision applied in one
// transaction (Store::apply). A daemon killed here finds either the old state or the whole new
// one. A study whose priors may be frozen now is looked at after the pass (tick).
void Daemon::advance(const PointRow& p) {
    const PointState state = state_of(p);
    const Decision d = decide(state);
    const PointChange change = change_of(d, state.spec, opt_.engine_version);
    if (!store_.apply(p.id, p.study_id, change, opt_.engine_version)) {
        dirty_.insert(p.id);  // a retry queued the failed run again since it was read: look again
        return;
    }
    if (d.study_prior_may_freeze) prior_studies_.insert(p.study_id);
    if (d.adopt_runs_of > 0) {
        specs_.erase(p.id);  // its settings now name the twin
        spdlog::info("point {} (study {}): {}", p.id, p.study_id, d.update.message);
    }
    const Estimate& est = d.estimate;
    switch (d.kind) {
        case Decision::Kind::Wait: break;
        case Decision::Kind::Fail: spdlog::warn("point {} (study {}) failed: {}", p.id, p.study_id, d.update.message); break;
        case Decision::Kind::Stop:
            spdlog::info("point {} (study {}): F_ex = {:.5g} [{:.5g}, {:.5g}] after {} runs ({}){}", p.id, p.study_id,
                         est.F_ex, est.lo, est.hi, est.runs, est.stop_reason,
                         d.update.message.empty() ? std::string() : "; " + d.update.message);
            break;
        case Decision::Kind::Round:
            for (const auto& [id, T] : d.continued)
                spdlog::info("point {}: run {} continued to t = {:.6g}", p.id, id, T);
            dirty_.insert(p.id);  // a reused run may already be done
            break;
    }
}

void Daemon::start(const RunRow& r) {
    make_dirs(r.dir);
    if (!write_atomically(r.dir + "/scene.json", r.scene_json + "\n")) throw std::runtime_error("cannot write " + r.dir + "/scene.json");
    std::remove((r.dir + "/result.json").c_str());
    Job j;
    j.run_id = r.id;
    j.dir = r.dir;
    j.resume = path_exists(r.dir + "/checkpoint.bin");
    // A continued run goes on to its new horizon (from its checkpoint: the same trajectory). A
    // run is given a horizon before it is done only by a continuation (and by the daemons of
    // 0569fa1, for a new run to a doubled horizon: such a run still goes there).
    if (r.horizon > 0) j.t_max = r.horizon;
    // The points sharing a run share its early_stop (it is part of the run key): any one says.
    for (std::int64_t pid : store_.points_of_run(r.id))
        if (const auto p = store_.point(pid)) {
            j.early_stop = spec_of(*p).criterion.early_stop;
            break;
        }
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
    spdlog::info("run {} F = {:.5g} started{}{}", r.id, r.F, j.resume ? " (resumed from its checkpoint)" : "",
                 j.t_max > 0 ? fmt::format(" to t = {:g}", j.t_max) : std::string());
}

bool Daemon::tick() {
    bool changed = false;
    // An archive imported meanwhile (by another connection) may hold studies to go on with or
    // results that points here wait for, and a retry puts failed points back: every active
    // point is looked at again. (An import may also have brought a point's frozen study priors:
    // the parsed specs are read again.)
    if (outside_.seen_new(store_)) {
        all_dirty_ = true;
        specs_.clear();
    }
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
        // A finished point the rules of today would not have stopped (one stored before
        // max_undecided_share with too many undecided runs, or before the horizon could double)
        // is looked at again: it reopens when it can go further.
        for (PointRow& p : store_.points_finished_on_tolerance()) {
            try {
                if (worth_reopening(state_of(p))) points.push_back(std::move(p));
            } catch (const std::exception&) {  // a damaged row stays as it is
            }
        }
    } else {
        if (newest > last_study_id_) points = store_.active_points_of_studies(last_study_id_, newest);
        for (std::int64_t id : todo)
            if (auto p = store_.active_point(id)) points.push_back(std::move(*p));
    }
    // Every pass in (study, point) order, so the runs get the same ids whatever changed.
    std::sort(points.begin(), points.end(), [](const PointRow& a, const PointRow& b) {
        return a.study_id != b.study_id ? a.study_id < b.study_id : a.idx < b.idx;
    });
    points.erase(std::unique(points.begin(), points.end(),
                             [](const PointRow& a, const PointRow& b) { return a.id == b.id; }),
                 points.end());
    last_study_id_ = std::max(last_study_id_, newest);
    for (const PointRow& p : points) {
        try {
            advance(p);
        } catch (const std::exception& e) {  // a damaged row fails its point, not the daemon
            PointChange failed;
            PointUpdate& u = failed.update;
            u.F_ex = u.lo = u.hi = u.w = u.w_rel = kNaN;
            u.status = WorkStatus::Failed;
            u.stop_reason = "error";
            u.message = e.what();
            failed.refresh_study = true;
            store_.apply(p.id, p.study_id, failed, opt_.engine_version);
            prior_studies_.insert(p.study_id);  // the other points of a study-prior study may be waiting for this one
        }
        changed = true;
    }
    // The studies whose priors may be frozen now (a point became a pilot or finished).
    std::set<std::int64_t> priors;
    priors.swap(prior_studies_);
    for (std::int64_t sid : priors) {
        try {
            if (freeze_study_priors(sid)) changed = true;
        } catch (const std::exception& e) {
            spdlog::error("study {}: the study's priors could not be frozen: {}", sid, e.what());
        }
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
        if (status == RunStatus::Queued) queued = n;
    stats_.busy = static_cast<int>(in_flight_.size());
    stats_.queued = queued;
    return changed;
}

}  // namespace wetsweep
