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
#include "orchestrator/measure/horizons.hpp"
#include "orchestrator/views/run_fates.hpp"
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

// The point's done runs undecided at the horizon it watches them to, short of its t_max_long,
// in canonical order (F, seed), as the estimator's options: the chance of a verdict by the next
// horizon (twice the last, at most t_max_long) and the events it costs at the run's own rate,
// both as the point sees its runs (so the same for a run another point has already run further,
// which then costs nothing here). A run without its checkpoint (an imported one) is computed
// from its start to the new horizon: the same trajectory. `ids` gets (run, horizon).
std::vector<ContinuationOption> continuation_options(const PointSpec& ps, const std::vector<RunRow>& runs,
                                                     std::vector<std::pair<std::int64_t, double>>& ids) {
    std::vector<ContinuationOption> out;
    const double t_max = ps.scene.t_max;
    if (!(ps.t_max_long > t_max)) return out;
    std::vector<const RunRow*> done;
    for (const RunRow& r : runs)
        if (r.status == "done") done.push_back(&r);
    std::vector<RunRow> done_rows;
    for (const RunRow* r : done) done_rows.push_back(*r);
    const std::vector<RunFate> fates = run_fates(done_rows, t_max);  // one per done run, in order
    std::vector<std::size_t> cand;
    for (std::size_t i = 0; i < fates.size(); ++i)
        if (fates[i].outcome == Outcome::Undecided && fates[i].horizon < ps.t_max_long * (1 - 1e-9)) cand.push_back(i);
    if (cand.empty()) return out;
    std::sort(cand.begin(), cand.end(), [&](std::size_t a, std::size_t b) {
        return fates[a].F != fates[b].F ? fates[a].F < fates[b].F : fates[a].seed < fates[b].seed;
    });
    const double per_doubling = doubling_decide_probability(fates, t_max);
    for (std::size_t i : cand) {
        const RunFate& f = fates[i];
        const double T1 = f.horizon;
        const double T2 = std::min(2 * T1, ps.t_max_long);
        const double rate = f.events / (f.t_end > 0 ? f.t_end : T1);
        out.push_back({f.F, decide_probability(per_doubling, T1, T2), rate * (T2 - T1)});
        ids.emplace_back(done[i]->id, T2);
    }
    return out;
}

// The continuations a point that met its tolerance with too many undecided runs makes in one
// round: as many as it needs to reach its share (at most its batch), the cheapest chance of a
// verdict first (p_decide per event: the runs at the shortest horizons), ties nearest F_ex, then
// in the options' canonical order. Empty when nothing can go further.
std::vector<int> undecided_to_continue(const PointSpec& ps, const Estimate& est,
                                       const std::vector<ContinuationOption>& options) {
    const int allowed = static_cast<int>(std::floor(ps.max_undecided_share * est.runs + 1e-9));
    const int needed = std::min({est.undecided - allowed, std::max(1, ps.batch), static_cast<int>(options.size())});
    if (needed <= 0) return {};
    std::vector<int> order(options.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    auto worth = [&](int i) {
        const ContinuationOption& o = options[static_cast<std::size_t>(i)];
        return o.p_decide / std::max(1.0, o.events);
    };
    auto distance = [&](int i) { return std::fabs(std::log(options[static_cast<std::size_t>(i)].F / est.F_ex)); };
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
        if (worth(a) != worth(b)) return worth(a) > worth(b);
        return distance(a) < distance(b);
    });
    order.resize(static_cast<std::size_t>(needed));
    return order;
}

// More of a point's runs undecided than its share allows (the stop rule of advance(), and the
// daemon's check of finished points at a start).
bool breaks_undecided_share(const PointSpec& ps, int undecided, int runs) {
    return undecided > ps.max_undecided_share * runs;
}

// The trials of a point as advance() gives them to the estimator: its done runs as it sees them
// (at the horizon it watches them to), in canonical order. open: a run still to come; failed: a
// failed run.
std::vector<Trial> seen_trials(const PointSpec& ps, const std::vector<RunRow>& runs, bool& open, bool& failed) {
    std::vector<Trial> trials;
    for (const RunRow& r : runs) {
        if (r.status == "done") {
            const RunFate f = run_fates({r}, ps.scene.t_max).at(0);
            trials.push_back({r.F, r.seed, f.outcome, f.cpu_s, f.events});
        } else if (r.status == "failed") {
            failed = true;
        } else {
            open = true;
        }
    }
    std::sort(trials.begin(), trials.end(),
              [](const Trial& a, const Trial& b) { return a.F != b.F ? a.F < b.F : a.seed < b.seed; });
    return trials;
}

// A point that can serve the others as a pilot of the study's width prior.
bool is_pilot(const Estimate& e) {
    return e.done || (e.bracketed && e.flowing + e.arrested >= kWidthPriorPilotRuns);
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

// Freezes the study's width prior into each of its points that goes on, once every point is a
// pilot or finished (daemon.hpp); false when not yet (or nothing to freeze).
bool Daemon::freeze_width_priors(std::int64_t study_id) {
    const std::vector<PointRow> points = store_.points(study_id);
    std::vector<std::vector<Trial>> trials(points.size());
    std::vector<char> goes_on(points.size(), 0);
    for (std::size_t i = 0; i < points.size(); ++i) {
        const PointRow& q = points[i];
        const PointSpec* qp = nullptr;
        try {
            qp = &spec_of(q);
        } catch (const std::exception&) {
            continue;  // a damaged row: that point fails on its own, it neither blocks nor informs
        }
        const PointSpec& qs = *qp;
        if (!qs.w_prior_study || qs.w_prior_frozen) return false;  // frozen already: all at once
        bool open = false, failed = false;
        trials[i] = seen_trials(qs, store_.point_runs(q.id), open, failed);
        if (q.status == "complete" || q.status == "failed" || q.status == "canceled" || failed) continue;
        if (open) return false;
        const Estimate e = estimate(qs.settings, trials[i]);
        if (!is_pilot(e)) return false;
        goes_on[i] = !e.done;
    }
    std::vector<std::pair<std::int64_t, PointSpec>> frozen;
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (!goes_on[i]) continue;
        std::vector<std::vector<Trial>> others;
        for (std::size_t j = 0; j < points.size(); ++j)
            if (j != i) others.push_back(trials[j]);
        PointSpec f = spec_of(points[i]);
        f.settings.w_prior = fit_width_prior(f.settings, others);
        f.w_prior_frozen = true;
        frozen.emplace_back(points[i].id, std::move(f));
    }
    if (frozen.empty()) return false;
    store_.transaction([&] {
        for (const auto& [id, f] : frozen) store_.set_point_json(id, point_spec_json(f));
    });
    for (auto& [id, f] : frozen) {
        const WidthPrior& w = f.settings.w_prior;
        spdlog::info("point {} (study {}): width prior from {} points: w_rel {:.4g} (x/ {:.3g}), flat share {:.2g}", id,
                     study_id, w.points, w.flat ? 0.0 : std::exp(w.ln_mean), w.flat ? 0.0 : std::exp(w.ln_sd),
                     w.flat ? 1.0 : w.flat_weight);
        specs_[id] = std::move(f);
        dirty_.insert(id);
    }
    return true;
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
            // As this point sees it: at the horizon it watches the run to (a run continued
            // further for another point is what it was then), so a point's rounds never depend
            // on what other points asked of a shared run.
            const RunFate f = run_fates({r}, ps.scene.t_max).at(0);
            const bool cut = f.horizon < (r.horizon > 0 ? r.horizon : ps.scene.t_max);
            const std::string rho = cut && !(r.t_decided_rho <= f.horizon) ? "undecided" : r.outcome_rho;
            trials.push_back({r.F, r.seed, f.outcome, f.cpu_s, f.events});
            trials_rho.push_back({r.F, r.seed, outcome_from(rho), f.cpu_s, f.events});
            if (!rho.empty() && rho != to_string(f.outcome)) ++disagreeing;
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
        if (!store_.fail_point(p.id, failed->id, u)) {  // retried since it was read: look again
            dirty_.insert(p.id);
            return;
        }
        store_.refresh_study(p.study_id);
        if (ps.w_prior_study && !ps.w_prior_frozen) freeze_width_priors(p.study_id);  // it may have been the last
        return;
    }
    if (open) {
        store_.update_point(p.id, u);
        return;
    }
    // A study's width prior: a pilot waits for the others, then goes on with the frozen prior.
    if (ps.w_prior_study && !ps.w_prior_frozen && is_pilot(est)) {
        const bool done = est.done;  // (ps may be replaced by the freeze)
        freeze_width_priors(p.study_id);
        if (!done) {
            store_.update_point(p.id, u);
            return;
        }
    }
    if (est.done) {
        // Met its tolerance on too few judged runs: the undecided ones go on first (they are
        // the runs nearest F_ex, whose verdicts would move it most). A budget or run cap is a
        // hard stop and is left alone.
        if (est.stop_reason == "tolerance" && breaks_undecided_share(ps, est.undecided, est.runs)) {
            std::vector<std::pair<std::int64_t, double>> continuable;
            const std::vector<ContinuationOption> options = continuation_options(ps, runs, continuable);
            const std::vector<int> chosen = undecided_to_continue(ps, est, options);
            if (!chosen.empty()) {
                std::vector<std::pair<std::int64_t, double>> continued;
                for (int i : chosen) continued.push_back(continuable[static_cast<std::size_t>(i)]);
                store_.transaction([&] {
                    if (p.status == "complete")
                        store_.reopen_study(p.study_id, "point " + std::to_string(p.id) + " reopened: " +
                                                            std::to_string(est.undecided) + " of " +
                                                            std::to_string(est.runs) + " runs undecided");
                    store_.update_point(p.id, u);
                    store_.watch_runs(p.id, continued);
                });
                for (const auto& [id, T] : continued)
                    spdlog::info("point {}: {} of {} runs undecided (more than {:.3g}): run {} continued to t = {:.6g}",
                                 p.id, est.undecided, est.runs, ps.max_undecided_share, id, T);
                dirty_.insert(p.id);
                return;
            }
            u.message = fmt::format(
                "{} of {} runs still undecided at the longest horizon (t_max_long {:g}), more than the share {:g} "
                "the point allows",
                est.undecided, est.runs, ps.t_max_long, ps.max_undecided_share);
        }
        u.status = "complete";
        u.stop_reason = est.stop_reason;
        store_.update_point(p.id, u);
        store_.refresh_study(p.study_id);
        spdlog::info("point {} (study {}): F_ex = {:.5g} [{:.5g}, {:.5g}] after {} runs ({})", p.id, p.study_id,
                     est.F_ex, est.lo, est.hi, est.runs, est.stop_reason);
        return;
    }
    // A round: new runs and continuations of undecided runs, chosen together by the estimator
    // from the finished runs in canonical order (so a round does not depend on timing either).
    std::vector<std::pair<std::int64_t, double>> continuable;  // run id, next horizon
    const std::vector<ContinuationOption> options = continuation_options(ps, runs, continuable);
    const RoundPlan plan = plan_round(ps.settings, ps.scene.seed, trials, options, std::max(1, ps.batch));
    const std::vector<Proposal>& props = plan.new_runs;
    if (props.empty() && plan.continued.empty()) {
        u.status = "failed";
        u.stop_reason = "estimator";
        u.message = "the estimator proposed no run although the estimate is not done";
        store_.update_point(p.id, u);
        store_.refresh_study(p.study_id);
        if (ps.w_prior_study && !ps.w_prior_frozen) freeze_width_priors(p.study_id);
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
    std::vector<std::pair<std::int64_t, double>> continued;
    for (int i : plan.continued) continued.push_back(continuable[static_cast<std::size_t>(i)]);
    // One transaction: a daemon killed here finds either the old round or the whole new one.
    store_.transaction([&] {
        store_.update_point(p.id, u);
        if (!continued.empty()) store_.watch_runs(p.id, continued);
        store_.add_runs(p.id, p.round + 1, req, opt_.engine_version);
    });
    for (const auto& [id, T] : continued)
        spdlog::info("point {}: run {} undecided, continued to t = {:.6g}", p.id, id, T);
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
    // A continued run goes on to its new horizon (from its checkpoint: the same trajectory).
    if (!r.continued_from.empty() && r.horizon > 0) j.t_max = r.horizon;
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
    // point is looked at again. (An import may also have brought a point's frozen width prior:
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
        // A finished point the stop rule of today would not have stopped (one stored before
        // max_undecided_share, with too many undecided runs) is looked at again: it reopens
        // when one of them can go further.
        for (PointRow& p : store_.points_finished_with_undecided()) {
            try {
                if (breaks_undecided_share(spec_of(p), p.undecided, p.runs)) points.push_back(std::move(p));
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
            PointUpdate u;
            u.F_ex = u.lo = u.hi = u.w = u.w_rel = kNaN;
            u.status = "failed";
            u.stop_reason = "error";
            u.message = e.what();
            store_.update_point(p.id, u);
            store_.refresh_study(p.study_id);
            try {  // the other points of a study-prior study may be waiting for this one
                freeze_width_priors(p.study_id);
            } catch (const std::exception&) {
            }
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
