#include "orchestrator/point/point.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include <spdlog/fmt/fmt.h>

#include "orchestrator/point/run_fates.hpp"
#include "orchestrator/run/run_key.hpp"
#include "orchestrator/spec/scene_json.hpp"

namespace wetsweep {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The estimator proposed nothing although its estimate is not done: the point fails (both
// observables).
Decision estimator_failed(Decision d, const PointSpec& ps) {
    d.kind = Decision::Kind::Fail;
    d.update.status = WorkStatus::Failed;
    d.update.stop_reason = "estimator";
    d.update.message = "the estimator proposed no run although the estimate is not done";
    d.study_prior_may_freeze = ps.w_prior_study && !ps.w_prior_frozen;
    return d;
}

bool canonical(const Trial& a, const Trial& b) { return a.F != b.F ? a.F < b.F : a.seed < b.seed; }

// The rho rule's verdict of a done run as the point sees it: at a horizon shorter than the run
// went to, only a call made by then counts (else it was undecided then).
std::optional<Outcome> rho_seen(const RunRow& r, const RunFate& f, double t_max) {
    const bool cut = f.horizon < (r.horizon > 0 ? r.horizon : t_max);
    if (cut && !(r.t_decided_rho <= f.horizon)) return Outcome::Undecided;
    return r.outcome_rho;  // parsed (and refused when unknown) where the store read it
}

// The undecided done runs short of t_max_long, in canonical order, as the estimator's options
// (the chance of a verdict by the next horizon, twice the last and at most t_max_long, and the
// events it costs at the run's own rate, both as the point sees the run: a run another point
// ran further costs nothing here); `ids` gets (run, next horizon) of each option.
std::vector<ContinuationOption> continuation_options(const PointState& pt,
                                                     std::vector<std::pair<std::int64_t, double>>& ids) {
    std::vector<ContinuationOption> out;
    const PointSpec& ps = pt.spec;
    const double t_max = ps.scene.t_max;
    if (!(ps.t_max_long > t_max)) return out;
    std::vector<RunFate> fates;
    std::vector<std::int64_t> run_ids;
    for (const SeenRun& r : pt.runs)
        if (r.status == RunStatus::Done) {
            fates.push_back(r.fate);
            run_ids.push_back(r.id);
        }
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
        ids.emplace_back(run_ids[i], T2);
    }
    return out;
}

// More of a point's runs undecided than its share allows.
bool breaks_undecided_share(const PointSpec& ps, int undecided, int runs) {
    return undecided > ps.max_undecided_share * runs;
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

// The estimate as stored, and the second opinion beside it (the same estimator on the rho
// rule's verdicts: it only reports; proposals and stopping follow the primary).
PointUpdate recorded(const PointState& pt, const std::vector<Trial>& trials, const Estimate& est) {
    PointUpdate u;
    std::vector<Trial> trials_rho;
    int disagreeing = 0;
    for (const SeenRun& r : pt.runs) {
        if (r.status != RunStatus::Done) continue;
        Outcome rho = r.rho.value_or(Outcome::Undecided);
        Outcome primary = r.fate.outcome;
        if (pt.spec.observable == Observable::ArrestByHorizon) {
            // The same observable on the rho rule's calls: arrested by T or not.
            const double T = pt.spec.scene.t_max;
            rho = rho == Outcome::Arrested && r.rho_t_decided <= T * (1 + 1e-12) ? Outcome::Arrested : Outcome::Flowing;
            primary = fate_at(r.fate, T) == FateAt::Arrested ? Outcome::Arrested : Outcome::Flowing;
        }
        trials_rho.push_back({r.fate.F, r.fate.seed, rho, r.fate.cpu_s, r.fate.events});
        if (r.rho && rho != primary) ++disagreeing;
    }
    std::sort(trials_rho.begin(), trials_rho.end(), canonical);
    const Estimate second = estimate(pt.spec.settings, trials_rho);
    const bool any = std::any_of(trials_rho.begin(), trials_rho.end(),
                                 [](const Trial& t) { return t.outcome != Outcome::Undecided; });
    u.F_ex_rho = any ? second.F_ex : kNaN;
    u.lo_rho = any ? second.lo : kNaN;
    u.hi_rho = any ? second.hi : kNaN;
    u.disagreeing = disagreeing;
    u.round = pt.round;
    u.bracketed = est.bracketed;
    u.F_ex = trials.empty() ? kNaN : est.F_ex;
    u.lo = trials.empty() ? kNaN : est.lo;
    u.hi = trials.empty() ? kNaN : est.hi;  // +inf (open bound) is stored as NULL
    u.w = est.bracketed ? est.w : kNaN;
    u.w_rel = est.bracketed ? est.w_rel : kNaN;
    u.runs = est.runs;
    u.undecided = est.undecided;
    u.cpu_s = est.cpu_s;
    u.status = WorkStatus::Running;
    return u;
}
}  // namespace

PointState point_state(const PointRow& row, const PointSpec& spec, const std::vector<RunRow>& runs) {
    PointState pt;
    pt.id = row.id;
    pt.study_id = row.study_id;
    pt.status = row.status;
    pt.round = row.round;
    pt.spec = spec;
    const double t_max = spec.scene.t_max;
    for (const RunRow& r : runs) {
        SeenRun s;
        s.id = r.id;
        s.status = r.status;
        s.fate.F = r.F;
        s.fate.seed = r.seed;
        if (s.status == RunStatus::Done) {
            s.fate = run_fates({r}, t_max).at(0);
            s.rho = rho_seen(r, s.fate, t_max);
            s.rho_t_decided = r.t_decided_rho;
        } else if (s.status == RunStatus::Failed) {
            s.failure = r.stop_reason;
        } else if (const std::optional<RunFate> f = earlier_fate(r)) {
            s.fate = *f;
            s.earlier = true;
        }
        pt.runs.push_back(std::move(s));
    }
    return pt;
}

std::vector<RunFate> done_fates(const PointState& pt) {
    std::vector<RunFate> fates;
    for (const SeenRun& r : pt.runs)
        if (r.status == RunStatus::Done) fates.push_back(r.fate);
    return fates;
}

std::vector<Trial> seen_trials(const PointState& pt) {
    if (pt.spec.observable == Observable::ArrestByHorizon) {
        // A run being continued past T (the convergence check) was watched through T without an
        // arrest call: it is still "not arrested by T" while it goes on, so the estimate at T
        // does not change while the check runs.
        std::vector<RunFate> fates = done_fates(pt);
        const double T = pt.spec.scene.t_max;
        for (const SeenRun& r : pt.runs)
            if (r.earlier && r.fate.horizon >= T * (1 - 1e-9)) fates.push_back(r.fate);
        return trials_by_horizon(fates, T, Witness::Arrest);
    }
    std::vector<Trial> trials;
    for (const SeenRun& r : pt.runs)
        if (r.status == RunStatus::Done)
            trials.push_back({r.fate.F, r.fate.seed, r.fate.outcome, r.fate.cpu_s, r.fate.events});
    std::sort(trials.begin(), trials.end(), canonical);
    return trials;
}

bool is_pilot(const Estimate& e) { return e.done || (e.bracketed && e.flowing + e.arrested >= kWidthPriorPilotRuns); }

bool worth_reopening(const PointSpec& spec, const PointRow& row) {
    return breaks_undecided_share(spec, row.undecided, row.runs);
}

namespace {
bool watched_through(const RunFate& f, double T) { return f.horizon >= T * (1 - 1e-9); }

std::string estimate_text(const Estimate& e) {
    if (!e.bracketed) return "not bracketed";
    return fmt::format("{:.5g} [{:.5g}, {:.5g}]", e.F_ex, e.lo, e.hi);
}

// The runs near the step that F_arr(2 T) needs: not arrested by T (and not called flowing, a
// call being final), inside F_arr(T)'s 95% interval, not yet watched through 2 T; indices into
// fates, in canonical order.
std::vector<std::size_t> near_step(const PointSpec& ps, const std::vector<RunFate>& fates, const Estimate& at_T) {
    std::vector<std::size_t> out;
    const double T = ps.scene.t_max, T2 = 2 * T;
    if (!at_T.bracketed || ps.t_max_long < T2 * (1 - 1e-9)) return out;
    for (std::size_t i = 0; i < fates.size(); ++i) {
        const RunFate& f = fates[i];
        if (fate_at(f, T) == FateAt::Undecided && f.F >= at_T.lo && f.F <= at_T.hi && !watched_through(f, T2))
            out.push_back(i);
    }
    std::sort(out.begin(), out.end(), [&](std::size_t a, std::size_t b) {
        return fates[a].F != fates[b].F ? fates[a].F < fates[b].F : fates[a].seed < fates[b].seed;
    });
    return out;
}

std::vector<std::pair<std::int64_t, double>> near_step_to_double(const PointState& pt, const Estimate& at_T) {
    std::vector<std::int64_t> ids;
    for (const SeenRun& r : pt.runs)
        if (r.status == RunStatus::Done) ids.push_back(r.id);
    std::vector<std::pair<std::int64_t, double>> out;
    for (std::size_t i : near_step(pt.spec, done_fates(pt), at_T)) out.emplace_back(ids[i], 2 * pt.spec.scene.t_max);
    return out;
}
}  // namespace

Convergence convergence(const PointSpec& ps, const std::vector<RunFate>& fates) {
    Convergence c;
    const double T = ps.scene.t_max;
    std::vector<double> Ts;
    for (double t = T; t <= std::max(T, ps.t_max_long) * (1 + 1e-12) && Ts.size() < 3; t *= 2) Ts.push_back(t);
    c.brackets = brackets_by_horizon(ps.settings, fates, Ts);
    if (c.brackets.size() < 2 || !c.brackets[0].arrest.bracketed) return c;
    const Estimate& at_T = c.brackets[0].arrest;
    const Estimate& at_2T = c.brackets[1].arrest;
    c.checked = near_step(ps, fates, at_T).empty() && at_2T.bracketed;
    c.converged = c.checked && at_2T.F_ex >= at_T.lo && at_2T.F_ex <= at_T.hi;
    return c;
}

Convergence convergence(const PointState& pt) { return convergence(pt.spec, done_fates(pt)); }

// The point measured by "arrested by T = t_max" (Observable::ArrestByHorizon): new amplitudes
// until F_arr(T) meets the tolerance (a run costs at most T: an early call, either way, ends it,
// and neither changes whether it is arrested by T), then the runs near the step are continued to
// 2 T once, so that the point reports whether F_arr(2 T) stays inside F_arr(T)'s interval. No
// run is ever undecided: "not arrested by T" is an answer.
Decision decide_by_horizon(const PointState& pt, const std::vector<Trial>& trials, Decision d) {
    const PointSpec& ps = pt.spec;
    const Estimate& est = d.estimate;
    PointUpdate& u = d.update;
    const double T = ps.scene.t_max;
    if (!est.done) {
        const RoundPlan plan = plan_round(ps.settings, ps.scene.seed, trials, {}, std::max(1, ps.batch));
        if (plan.new_runs.empty()) return estimator_failed(std::move(d), ps);
        d.kind = Decision::Kind::Round;
        d.new_runs = plan.new_runs;
        return d;
    }
    // Met on the tolerance: the convergence check (a budget or run cap is a hard stop).
    if (est.stop_reason == "tolerance") {
        d.continued = near_step_to_double(pt, est);
        if (!d.continued.empty()) {
            d.kind = Decision::Kind::Round;
            return d;
        }
    }
    const Convergence c = convergence(pt);
    std::string msg = fmt::format("F_arr(T = {:g}) = {}", T, estimate_text(est));
    if (!c.brackets.empty()) msg += fmt::format(", F_flow(T) = {}", estimate_text(c.brackets[0].flow));
    if (c.checked)
        msg += fmt::format("; F_arr(2T = {:g}) = {}: {}", 2 * T, estimate_text(c.brackets[1].arrest),
                           c.converged ? "converged (inside F_arr(T)'s interval)" : "NOT converged (outside F_arr(T)'s interval)");
    else
        msg += ps.t_max_long < 2 * T * (1 - 1e-9) ? "; convergence not checked (t_max_long < 2T)" : "; convergence not checked";
    d.kind = Decision::Kind::Stop;
    u.status = WorkStatus::Complete;
    u.stop_reason = est.stop_reason;
    u.message = msg;
    return d;
}

Decision decide(const PointState& pt) {
    const PointSpec& ps = pt.spec;
    const std::vector<Trial> trials = seen_trials(pt);
    Decision d;
    d.estimate = estimate(ps.settings, trials);
    const Estimate& est = d.estimate;
    d.update = recorded(pt, trials, est);
    PointUpdate& u = d.update;
    const bool study_prior_open = ps.w_prior_study && !ps.w_prior_frozen;

    // A failed run fails its point (its study goes on with its other points).
    for (const SeenRun& r : pt.runs)
        if (r.status == RunStatus::Failed) {
            d.kind = Decision::Kind::Fail;
            d.failed_run = r.id;
            u.status = WorkStatus::Failed;
            u.stop_reason = "run_failed";
            u.message = "run " + std::to_string(r.id) + " (F = " + std::to_string(r.fate.F) + ") failed: " + r.failure;
            d.study_prior_may_freeze = study_prior_open;  // it may have been the last one waited for
            return d;
        }
    // A round is proposed only when every run of the last one has finished.
    if (std::any_of(pt.runs.begin(), pt.runs.end(), [](const SeenRun& r) { return is_open(r.status); })) {
        d.kind = Decision::Kind::Wait;
        return d;
    }
    // A study's width prior: a pilot waits for the others, then goes on with the frozen prior.
    if (study_prior_open && is_pilot(est)) {
        d.study_prior_may_freeze = true;
        if (!est.done) {
            d.kind = Decision::Kind::Wait;
            return d;
        }
    }
    if (ps.observable == Observable::ArrestByHorizon) return decide_by_horizon(pt, trials, std::move(d));
    std::vector<std::pair<std::int64_t, double>> continuable;  // run id, next horizon
    if (est.done) {
        // Met its tolerance on too few judged runs: the undecided ones go on first (they are
        // the runs nearest F_ex, whose verdicts would move it most). A budget or run cap is a
        // hard stop and is left alone.
        if (est.stop_reason == "tolerance" && breaks_undecided_share(ps, est.undecided, est.runs)) {
            const std::vector<ContinuationOption> options = continuation_options(pt, continuable);
            const std::vector<int> chosen = undecided_to_continue(ps, est, options);
            if (!chosen.empty()) {
                d.kind = Decision::Kind::Round;
                for (int i : chosen) d.continued.push_back(continuable[static_cast<std::size_t>(i)]);
                if (pt.status == WorkStatus::Complete)
                    d.reopen_study = "point " + std::to_string(pt.id) + " reopened: " + std::to_string(est.undecided) +
                                     " of " + std::to_string(est.runs) + " runs undecided";
                return d;
            }
            u.message = fmt::format(
                "{} of {} runs still undecided at the longest horizon (t_max_long {:g}), more than the share {:g} "
                "the point allows",
                est.undecided, est.runs, ps.t_max_long, ps.max_undecided_share);
        }
        d.kind = Decision::Kind::Stop;
        u.status = WorkStatus::Complete;
        u.stop_reason = est.stop_reason;
        return d;
    }
    // A round: new runs and continuations of undecided runs, chosen together by the estimator
    // from the finished runs in canonical order (so a round does not depend on timing either).
    const std::vector<ContinuationOption> options = continuation_options(pt, continuable);
    const RoundPlan plan = plan_round(ps.settings, ps.scene.seed, trials, options, std::max(1, ps.batch));
    if (plan.new_runs.empty() && plan.continued.empty()) return estimator_failed(std::move(d), ps);
    d.kind = Decision::Kind::Round;
    for (int i : plan.continued) d.continued.push_back(continuable[static_cast<std::size_t>(i)]);
    d.new_runs = plan.new_runs;
    return d;
}

PointChange change_of(const Decision& d, const PointSpec& spec, const std::string& engine_version) {
    PointChange c;
    c.update = d.update;
    c.fail_because_of = d.kind == Decision::Kind::Fail ? d.failed_run : 0;
    c.reopen_study = d.reopen_study;
    c.watch = d.continued;
    c.new_runs = run_requests(spec, d.new_runs, engine_version);
    c.refresh_study = d.kind == Decision::Kind::Fail || d.kind == Decision::Kind::Stop;
    return c;
}

std::vector<RunRequest> run_requests(const PointSpec& spec, const std::vector<Proposal>& new_runs,
                                     const std::string& engine_version) {
    std::vector<RunRequest> req;
    for (const Proposal& q : new_runs) {
        Scene s = spec.scene;
        s.F = q.F;
        s.seed = q.seed;
        nlohmann::json sj = scene_to_input_json(s);
        sj["seed"] = q.seed;
        RunRequest r;
        r.scene_json = sj.dump();
        r.run_key = run_key(r.scene_json, spec.criterion.early_stop, engine_version);
        r.F = q.F;
        r.seed = q.seed;
        req.push_back(std::move(r));
    }
    return req;
}

}  // namespace wetsweep
