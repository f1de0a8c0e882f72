#include "orchestrator/point/point.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include <spdlog/fmt/fmt.h>

#include "orchestrator/run/run_key.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/spec/scene_json.hpp"

namespace wetsweep {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// What measure/ is given of a point: its done runs, and the runs being continued as they were
// at the last horizon they reached. ids: the run id of each done run.
struct MeasuredRuns {
    std::vector<RunFate> done, continuing;
    std::vector<std::int64_t> ids;
};
MeasuredRuns measured_runs(const PointState& pt) {
    MeasuredRuns m;
    for (const SeenRun& r : pt.runs) {
        if (r.status == RunStatus::Done) {
            m.done.push_back(r.fate);
            m.ids.push_back(r.id);
        } else if (r.earlier) {
            m.continuing.push_back(r.fate);
        }
    }
    return m;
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

// The estimate as stored, and the second opinion beside it (it only reports: proposals and
// stopping follow the primary).
PointUpdate recorded(const PointState& pt, const Assessment& a) {
    PointUpdate u;
    const Estimate& est = a.estimate;
    u.F_ex_rho = a.second_called ? a.second.F_ex : kNaN;
    u.lo_rho = a.second_called ? a.second.lo : kNaN;
    u.hi_rho = a.second_called ? a.second.hi : kNaN;
    u.disagreeing = a.disagreeing;
    u.round = pt.round;
    u.bracketed = est.bracketed;
    const bool none = a.trials.empty();
    u.F_ex = none ? kNaN : est.F_ex;
    u.lo = none ? kNaN : est.lo;
    u.hi = none ? kNaN : est.hi;  // +inf (open bound) is stored as NULL
    u.w = est.bracketed ? est.w : kNaN;
    u.w_rel = est.bracketed ? est.w_rel : kNaN;
    // At a doubled horizon the runs censored there count too: what the point ran and spent.
    u.runs = est.runs + a.horizon.censored;
    u.undecided = est.undecided;
    u.cpu_s = est.cpu_s + a.horizon.censored_cpu_s;
    u.status = WorkStatus::Running;
    return u;
}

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

std::string estimate_text(const Estimate& e) {
    if (!e.bracketed) return "not bracketed";
    return fmt::format("{:.5g} [{:.5g}, {:.5g}]", e.F_ex, e.lo, e.hi);
}

// How the point's horizon moved, for its message: "" at t_max.
std::string doublings_text(const WorkingHorizon& wh) {
    std::string out;
    for (std::size_t i = 0; i < wh.passed.size(); ++i)
        out += fmt::format("{}F_arr({:g}) drifted {:+.2f}% by {:g}", out.empty() ? "" : ", ", wh.passed[i],
                           100 * wh.drifts[i], 2 * wh.passed[i]);
    return out.empty() ? out : "horizon doubled (" + out + "): ";
}

// The point measured by "arrested by T" (Observable::ArrestByHorizon) at its working horizon T
// (t_max, doubled while the check says NOT converged: horizons.hpp, working_horizon): new
// amplitudes until F_arr(T) meets the tolerance (a run costs at most T: an early call, either
// way, ends it, and neither changes whether it is arrested by T), then the runs near the step are
// continued to 2 T, so that the point reports F_arr(2 T) and the drift; a drift of more than half
// the tolerance doubles the horizon and the point goes on there. No run is ever undecided: "not
// arrested by T" is an answer.
Decision decide_by_horizon(const PointState& pt, const Assessment& a, const MeasuredRuns& m, Decision d) {
    const PointSpec& ps = pt.spec;
    const Estimate& est = a.estimate;
    const double T = a.horizon.at.t_max;
    const bool reopened = pt.status == WorkStatus::Complete;
    if (!est.done) {
        if (a.plan.new_runs.empty()) return estimator_failed(std::move(d), ps);
        d.kind = Decision::Kind::Round;
        d.new_runs = a.plan.new_runs;
        d.new_runs_horizon = T > ps.scene.t_max * (1 + 1e-12) ? T : 0;
        if (reopened)
            d.reopen_study = fmt::format("point {} reopened: {}new runs to t = {:g}", pt.id, doublings_text(a.horizon), T);
        return d;
    }
    // Met on the tolerance: the convergence check (a budget or run cap is a hard stop).
    if (est.stop_reason == "tolerance" && !a.near_step.empty()) {
        for (std::size_t i : a.near_step) d.continued.emplace_back(m.ids[i], 2 * T);
        d.kind = Decision::Kind::Round;
        if (reopened)
            d.reopen_study = fmt::format("point {} reopened: {}the runs near the step continued to t = {:g}", pt.id,
                                         doublings_text(a.horizon), 2 * T);
        return d;
    }
    const Convergence& c = a.convergence;
    std::string msg = doublings_text(a.horizon) + fmt::format("F_arr(T = {:g}) = {}", T, estimate_text(est));
    if (!c.brackets.empty()) msg += fmt::format(", F_flow(T) = {}", estimate_text(c.brackets[0].flow));
    if (c.checked)
        msg += fmt::format("; F_arr(2T = {:g}) = {}: drift {:+.2f}% from F_arr(T) = {:.5g} of the same runs, {} half the "
                           "tolerance ({:.2g}%)",
                           2 * T, estimate_text(c.brackets[1].arrest), 100 * c.drift, c.F_arr_T_same_runs,
                           c.converged ? "converged: within" : "NOT converged: more than", 100 * c.drift_allowed);
    else
        msg += ps.t_max_long < 2 * T * (1 - 1e-9) ? "; convergence not checked (t_max_long < 2T)" : "; convergence not checked";
    if (c.checked && !c.converged && est.stop_reason == "tolerance")
        msg += fmt::format(" (the horizon doubles only to one it can check, 4T within t_max_long {:g})", ps.t_max_long);
    d.kind = Decision::Kind::Stop;
    d.update.status = WorkStatus::Complete;
    d.update.stop_reason = est.stop_reason;
    d.update.message = msg;
    return d;
}

// The point measured by its runs' verdicts (Observable::Verdict).
Decision decide_by_verdicts(const PointState& pt, const Assessment& a, const MeasuredRuns& m, Decision d) {
    const PointSpec& ps = pt.spec;
    const Estimate& est = a.estimate;
    PointUpdate& u = d.update;
    if (est.done) {
        // Met its tolerance on too few judged runs: the undecided ones go on first (they are
        // the runs nearest F_ex, whose verdicts would move it most). A budget or run cap is a
        // hard stop and is left alone.
        if (est.stop_reason == "tolerance" && breaks_undecided_share(ps, est.undecided, est.runs)) {
            const std::vector<int> chosen = undecided_to_continue(ps, est, a.options);
            if (!chosen.empty()) {
                d.kind = Decision::Kind::Round;
                for (int i : chosen) {
                    const auto& [run, T] = a.option_runs[static_cast<std::size_t>(i)];
                    d.continued.emplace_back(m.ids[run], T);
                }
                if (pt.status == WorkStatus::Complete)
                    d.reopen_study = fmt::format("point {} reopened: {} of {} runs undecided", pt.id, est.undecided, est.runs);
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
    if (a.plan.new_runs.empty() && a.plan.continued.empty()) return estimator_failed(std::move(d), ps);
    d.kind = Decision::Kind::Round;
    for (int i : a.plan.continued) {
        const auto& [run, T] = a.option_runs[static_cast<std::size_t>(i)];
        d.continued.emplace_back(m.ids[run], T);
    }
    d.new_runs = a.plan.new_runs;
    return d;
}
}  // namespace

std::vector<Trial> seen_trials(const PointState& pt) {
    const MeasuredRuns m = measured_runs(pt);
    return point_trials(working_horizon(pt.spec.protocol(), m.done, m.continuing).at, m.done, m.continuing);
}

WorkingHorizon working_horizon(const PointState& pt) {
    const MeasuredRuns m = measured_runs(pt);
    return working_horizon(pt.spec.protocol(), m.done, m.continuing);
}

WorkingHorizon working_horizon(const PointSpec& spec, const std::vector<RunRow>& runs) {
    std::vector<RunFate> continuing;
    for (const RunRow& r : runs)
        if (const std::optional<RunFate> f = earlier_fate(r)) continuing.push_back(*f);
    return working_horizon(spec.protocol(), run_fates(runs, spec.scene.t_max), continuing);
}

Convergence convergence(const PointState& pt) {
    const MeasuredRuns m = measured_runs(pt);
    return convergence(working_horizon(pt.spec.protocol(), m.done, m.continuing).at, m.done);
}

bool is_pilot(const Estimate& e) { return e.done || (e.bracketed && e.flowing + e.arrested >= kWidthPriorPilotRuns); }

bool worth_reopening(const PointState& pt) {
    if (pt.status != WorkStatus::Complete) return false;
    if (pt.spec.observable == Observable::ArrestByHorizon) {
        // It goes on at its doubled horizon, or its runs already converged there (the rule before
        // stopped it at t_max): then it is restated once, with F_arr at that horizon.
        const Decision d = decide(pt);
        return d.kind == Decision::Kind::Round ||
               (d.kind == Decision::Kind::Stop && !working_horizon(pt).passed.empty() && d.update.message != pt.message);
    }
    const Estimate e = estimate(pt.spec.settings, seen_trials(pt));
    return e.stop_reason == "tolerance" && breaks_undecided_share(pt.spec, e.undecided, e.runs);
}

Decision decide(const PointState& pt) {
    const PointSpec& ps = pt.spec;
    const auto failed = std::find_if(pt.runs.begin(), pt.runs.end(),
                                     [](const SeenRun& r) { return r.status == RunStatus::Failed; });
    const bool open = std::any_of(pt.runs.begin(), pt.runs.end(), [](const SeenRun& r) { return is_open(r.status); });
    const bool awaits_pilots = waits_for_location_prior(ps);
    const MeasuredRuns m = measured_runs(pt);
    // The one call into measure/: a point that may move on gets its next step worked out too.
    const Assessment a = assess(ps.protocol(), m.done, m.continuing, failed == pt.runs.end() && !open && !awaits_pilots);
    Decision d;
    d.estimate = a.estimate;
    d.update = recorded(pt, a);
    PointUpdate& u = d.update;
    const bool study_prior_open = ps.w_prior_study && !ps.w_prior_frozen;
    // A study's location prior: its pilots' end may let the others start.
    const bool location_pilot = ps.location_prior == LocationPriorRole::Pilot;

    // A point with no run yet whose twin (a finished point of another study measuring the same
    // thing) is at hand starts from the twin's runs: the same seeds would make the same runs, so
    // its first rounds would only re-ask for what the store has, at other amplitudes. It then
    // decides on them by its own rules (tolerance, priors), which may ask for more. Before the
    // wait for the study's pilots: those runs need no prediction of where the step lies.
    if (pt.runs.empty() && pt.twin) {
        d.kind = Decision::Kind::Round;
        d.adopt_runs_of = pt.twin->point_id;
        d.runs_from = "the same point of study " + pt.twin->study_name;
        u.message = fmt::format("started from the {} runs of {} (point id {}, study id {}): the same measurement",
                                pt.twin->runs, d.runs_from, pt.twin->point_id, pt.twin->study_id);
        return d;
    }

    // A point that starts from the study's prediction waits, with no run, for the pilots (the
    // daemon freezes the prediction into its settings once they have all finished).
    if (awaits_pilots) {
        d.kind = Decision::Kind::Wait;
        u.status = WorkStatus::Queued;
        u.message = "waiting for the study's pilots to predict where its F_ex lies (location_prior)";
        d.study_prior_may_freeze = true;  // a daemon started after the last pilot ended looks again
        return d;
    }

    // A failed run fails its point (its study goes on with its other points).
    if (failed != pt.runs.end()) {
        d.kind = Decision::Kind::Fail;
        d.failed_run = failed->id;
        u.status = WorkStatus::Failed;
        u.stop_reason = "run_failed";
        u.message = "run " + std::to_string(failed->id) + " (F = " + std::to_string(failed->fate.F) +
                    ") failed: " + failed->failure;
        d.study_prior_may_freeze = study_prior_open || location_pilot;  // it may have been the last one waited for
        return d;
    }
    // A round is proposed only when every run of the last one has finished.
    if (open) {
        d.kind = Decision::Kind::Wait;
        return d;
    }
    // A study's width prior: a pilot waits for the others, then goes on with the frozen prior.
    if (study_prior_open && is_pilot(a.estimate)) {
        d.study_prior_may_freeze = true;
        if (!a.estimate.done) {
            d.kind = Decision::Kind::Wait;
            return d;
        }
    }
    d = ps.observable == Observable::ArrestByHorizon ? decide_by_horizon(pt, a, m, std::move(d))
                                                      : decide_by_verdicts(pt, a, m, std::move(d));
    if (location_pilot && (d.kind == Decision::Kind::Stop || d.kind == Decision::Kind::Fail))
        d.study_prior_may_freeze = true;
    if (d.kind == Decision::Kind::Stop && !ps.runs_from.empty())
        u.message = "started from the runs of " + ps.runs_from +
                    (u.message.empty() ? std::string() : "; " + u.message);
    return d;
}

bool same_measurement(const PointSpec& a, const PointSpec& b) {
    nlohmann::json sa = scene_to_input_json(a.scene), sb = scene_to_input_json(b.scene);
    sa["seed"] = a.scene.seed;  // a uint64, compared exactly
    sb["seed"] = b.scene.seed;
    return sa == sb && a.criterion.early_stop == b.criterion.early_stop && a.observable == b.observable &&
           a.t_max_long == b.t_max_long;
}

bool waits_for_location_prior(const PointSpec& spec) {
    return spec.location_prior == LocationPriorRole::FromPilots && !spec.location_frozen;
}

PointChange change_of(const Decision& d, const PointSpec& spec, const std::string& engine_version) {
    PointChange c;
    c.update = d.update;
    c.fail_because_of = d.kind == Decision::Kind::Fail ? d.failed_run : 0;
    c.reopen_study = d.reopen_study;
    c.watch = d.continued;
    c.new_runs = run_requests(spec, d.new_runs, engine_version, d.new_runs_horizon);
    if (d.adopt_runs_of > 0) {
        c.adopt_runs_of = d.adopt_runs_of;
        PointSpec with = spec;
        with.runs_from = d.runs_from;
        c.point_json = point_spec_json(with);
    }
    c.refresh_study = d.kind == Decision::Kind::Fail || d.kind == Decision::Kind::Stop;
    return c;
}

std::vector<RunRequest> run_requests(const PointSpec& spec, const std::vector<Proposal>& new_runs,
                                     const std::string& engine_version, double horizon) {
    std::vector<RunRequest> req;
    for (const Proposal& q : new_runs) {
        Scene s = spec.scene;
        s.F = q.F;
        s.seed = q.seed;
        // A run to a doubled horizon is a scene of its own (its key too): a run another point
        // started to t_max is never taken for it, nor it for one.
        if (horizon > 0) s.t_max = horizon;
        nlohmann::json sj = scene_to_input_json(s);
        sj["seed"] = q.seed;
        RunRequest r;
        r.scene_json = sj.dump();
        r.run_key = run_key(r.scene_json, spec.criterion.early_stop, engine_version);
        r.F = q.F;
        r.seed = q.seed;
        r.horizon = horizon;
        req.push_back(std::move(r));
    }
    return req;
}

}  // namespace wetsweep
