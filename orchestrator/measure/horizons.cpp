#include "orchestrator/measure/horizons.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace wetsweep {

namespace {
double decided_at(const RunFate& r) { return r.t_decided > 0 ? r.t_decided : r.t_end; }
// The canonical order of a point's runs, and so of its trials: by amplitude, then seed (Trial
// and RunFate alike), so that nothing depends on the order runs finished in.
template <class A>
bool canonical(const A& a, const A& b) {
    return a.F != b.F ? a.F < b.F : a.seed < b.seed;
}
// Indices into runs in canonical order.
void sort_canonically(std::vector<std::size_t>& idx, const std::vector<RunFate>& runs) {
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return canonical(runs[a], runs[b]); });
}
}  // namespace

FateAt fate_at(const RunFate& r, double T) {
    if (r.outcome != Outcome::Undecided && decided_at(r) <= T)
        return r.outcome == Outcome::Flowing ? FateAt::Flowing : FateAt::Arrested;
    // Decided later than T (so watched through T), or undecided and watched through T.
    if (r.outcome != Outcome::Undecided || r.horizon >= T * (1 - 1e-9)) return FateAt::Undecided;
    return FateAt::Censored;
}

std::vector<double> report_horizons(double t_max, double t_max_long) {
    std::vector<double> Ts;
    for (double T = t_max; T <= t_max_long * (1 + 1e-12) && Ts.size() < 3; T *= 2) Ts.push_back(T);
    if (Ts.empty() || (Ts.back() < t_max_long * (1 - 1e-12) && Ts.size() < 3)) Ts.push_back(t_max_long);
    return Ts;
}

std::vector<HorizonEstimate> fex_by_horizon(const EstimatorSettings& settings, const std::vector<RunFate>& runs,
                                            const std::vector<double>& horizons) {
    std::vector<HorizonEstimate> out;
    for (double T : horizons) {
        HorizonEstimate h;
        h.T = T;
        std::vector<Trial> trials;
        for (const RunFate& r : runs) {
            const FateAt f = fate_at(r, T);
            if (f == FateAt::Censored) {
                ++h.censored;
                continue;
            }
            const Outcome o = f == FateAt::Flowing ? Outcome::Flowing
                              : f == FateAt::Arrested ? Outcome::Arrested
                                                      : Outcome::Undecided;
            trials.push_back({r.F, r.seed, o, r.cpu_s, r.events});
        }
        h.e = estimate(settings, trials);
        out.push_back(h);
    }
    return out;
}

std::vector<Trial> trials_by_horizon(const std::vector<RunFate>& runs, double T, Witness w, int* censored) {
    std::vector<Trial> trials;
    for (const RunFate& r : runs) {
        const FateAt f = fate_at(r, T);
        if (f == FateAt::Censored) {
            if (censored) ++*censored;
            continue;
        }
        const bool yes = w == Witness::Arrest ? f == FateAt::Arrested : f == FateAt::Flowing;
        // The estimator's step rises with F: "not arrested" and "flowing" are its upper side.
        const Outcome o = w == Witness::Arrest ? (yes ? Outcome::Arrested : Outcome::Flowing)
                                               : (yes ? Outcome::Flowing : Outcome::Arrested);
        trials.push_back({r.F, r.seed, o, r.cpu_s, r.events});
    }
    std::sort(trials.begin(), trials.end(), canonical<Trial>);
    return trials;
}

std::vector<ThresholdBracket> brackets_by_horizon(const EstimatorSettings& settings, const std::vector<RunFate>& runs,
                                                  const std::vector<double>& horizons) {
    std::vector<ThresholdBracket> out;
    for (double T : horizons) {
        ThresholdBracket b;
        b.T = T;
        b.arrest = estimate(settings, trials_by_horizon(runs, T, Witness::Arrest, &b.censored));
        b.flow = estimate(settings, trials_by_horizon(runs, T, Witness::Flow));
        for (const RunFate& r : runs) {
            const FateAt f = fate_at(r, T);
            b.arrested += f == FateAt::Arrested;
            b.flowing += f == FateAt::Flowing;
            b.neither += f == FateAt::Undecided;
        }
        out.push_back(b);
    }
    return out;
}

LateArrests late_arrests(const std::vector<RunFate>& runs, double F_ex, double near, double T1, double T2) {
    LateArrests a;
    a.T1 = T1;
    a.T2 = T2;
    if (!(F_ex > 0)) return a;
    for (const RunFate& r : runs) {
        if (!(std::abs(r.F / F_ex - 1) <= near)) continue;
        const FateAt f1 = fate_at(r, T1), f2 = fate_at(r, T2);
        // A run called flowing by T1 is flowing at T2 by the criterion's contract (a call is
        // final): counting it would only dilute the fraction. Whether such calls hold is what
        // the long validation runs check (studies/validation).
        if (f1 != FateAt::Undecided || f2 == FateAt::Censored) continue;
        ++a.not_arrested;
        if (f2 == FateAt::Arrested) ++a.arrested;
    }
    return a;
}

double doubling_decide_probability(const std::vector<RunFate>& runs, double t_max) {
    double n = 0, d = 0;
    if (t_max > 0)
        for (const RunFate& r : runs)
            for (double T = t_max; T <= r.horizon * (1 + 1e-9) && T < 1e12; T *= 2) {
                const bool open_at_half = r.outcome == Outcome::Undecided || decided_at(r) > T / 2;
                if (!open_at_half) break;
                n += 1;
                if (r.outcome != Outcome::Undecided && decided_at(r) <= T) {
                    d += 1;
                    break;
                }
            }
    return (d + 1) / (n + 2);
}

double decide_probability(double per_doubling, double T1, double T2) {
    if (!(T2 > T1) || !(T1 > 0)) return 0;
    const double p = std::clamp(per_doubling, 0.0, 1.0);
    return 1 - std::pow(1 - p, std::log2(T2 / T1));
}

std::vector<SurvivalCurve> survival_curves(const std::vector<RunFate>& runs) {
    std::map<double, std::vector<const RunFate*>> by_F;
    for (const RunFate& r : runs)
        if (r.F > 0) by_F[r.F].push_back(&r);
    std::vector<SurvivalCurve> out;
    for (const auto& [F, rs] : by_F) {
        SurvivalCurve c;
        c.F = F;
        c.runs = static_cast<int>(rs.size());
        // (time, kind): 0 = an arrest call, 1 = an undecided run's horizon (ties: arrests first).
        std::vector<std::pair<double, int>> ev;
        double t_last = 0;
        for (const RunFate* r : rs) {
            t_last = std::max(t_last, std::max(r->horizon, r->t_end));
            if (r->outcome == Outcome::Arrested) ev.push_back({decided_at(*r), 0});
            else if (r->outcome == Outcome::Undecided) ev.push_back({r->horizon, 1});
        }
        std::sort(ev.begin(), ev.end());
        double S = 1;
        int at_risk = static_cast<int>(rs.size());
        auto point = [&](double t) {
            c.t.push_back(t);
            c.S.push_back(S);
            c.at_risk.push_back(at_risk);
        };
        point(0);
        for (const auto& [t, kind] : ev) {
            if (kind == 0 && at_risk > 0) {
                point(t);  // the step: S holds until t, then drops
                S *= 1 - 1.0 / at_risk;
                --at_risk;
                point(t);
                continue;
            }
            if (kind == 1) {
                c.censored_t.push_back(t);
                c.censored_S.push_back(S);
            }
            at_risk -= 1;
        }
        point(t_last);
        out.push_back(std::move(c));
    }
    return out;
}

// ---------------------------------------------------------------- a point's runs, assessed

namespace {
bool watched_through(const RunFate& f, double T) { return f.horizon >= T * (1 - 1e-9); }

// The second opinion's trials on the point's observable, and how many done runs the two rules
// see differently (for ArrestByHorizon both through the same bit: arrested by T or not).
std::vector<Trial> second_opinion_trials(const PointProtocol& p, const std::vector<RunFate>& done, int& disagreeing) {
    std::vector<Trial> trials;
    disagreeing = 0;
    const double T = p.t_max;
    for (const RunFate& f : done) {
        Outcome second = f.second.value_or(Outcome::Undecided);
        Outcome primary = f.outcome;
        // A run censored at the point's horizon is left out of both (nobody watched it to T).
        if (p.observable == Observable::ArrestByHorizon && fate_at(f, T) == FateAt::Censored) continue;
        if (p.observable == Observable::ArrestByHorizon) {
            second = second == Outcome::Arrested && f.second_t_decided <= T * (1 + 1e-12) ? Outcome::Arrested
                                                                                           : Outcome::Flowing;
            primary = fate_at(f, T) == FateAt::Arrested ? Outcome::Arrested : Outcome::Flowing;
        }
        trials.push_back({f.F, f.seed, second, f.cpu_s, f.events});
        if (f.second && second != primary) ++disagreeing;
    }
    std::sort(trials.begin(), trials.end(), canonical<Trial>);
    return trials;
}

// Verdict: the done runs undecided short of t_max_long, in canonical order, as the estimator's
// options (a run another point ran further costs nothing here: the point sees it at its horizon).
std::vector<ContinuationOption> continuation_options(const PointProtocol& p, const std::vector<RunFate>& done,
                                                     std::vector<std::pair<std::size_t, double>>& runs) {
    std::vector<ContinuationOption> out;
    if (!(p.t_max_long > p.t_max)) return out;
    std::vector<std::size_t> cand;
    for (std::size_t i = 0; i < done.size(); ++i)
        if (done[i].outcome == Outcome::Undecided && done[i].horizon < p.t_max_long * (1 - 1e-9)) cand.push_back(i);
    if (cand.empty()) return out;
    sort_canonically(cand, done);
    const double per_doubling = doubling_decide_probability(done, p.t_max);
    for (std::size_t i : cand) {
        const RunFate& f = done[i];
        const double T1 = f.horizon, T2 = std::min(2 * T1, p.t_max_long);
        const double rate = f.events / (f.t_end > 0 ? f.t_end : T1);
        out.push_back({f.F, decide_probability(per_doubling, T1, T2), rate * (T2 - T1)});
        runs.emplace_back(i, T2);
    }
    return out;
}
}  // namespace

std::vector<Trial> point_trials(const PointProtocol& p, const std::vector<RunFate>& done,
                                const std::vector<RunFate>& continuing) {
    if (p.observable == Observable::ArrestByHorizon) {
        // A run being continued past T (the convergence check) was watched through T without an
        // arrest call: it is still "not arrested by T" while it goes on, so the estimate at T
        // does not change while the check runs.
        std::vector<RunFate> seen = done;
        for (const RunFate& f : continuing)
            if (watched_through(f, p.t_max)) seen.push_back(f);
        return trials_by_horizon(seen, p.t_max, Witness::Arrest);
    }
    std::vector<Trial> trials;
    for (const RunFate& f : done) trials.push_back({f.F, f.seed, f.outcome, f.cpu_s, f.events});
    std::sort(trials.begin(), trials.end(), canonical<Trial>);
    return trials;
}

std::vector<std::size_t> near_step(const PointProtocol& p, const std::vector<RunFate>& done, const Estimate& at_T) {
    std::vector<std::size_t> out;
    const double T = p.t_max, T2 = 2 * T;
    if (!at_T.bracketed || p.t_max_long < T2 * (1 - 1e-9)) return out;
    for (std::size_t i = 0; i < done.size(); ++i) {
        const RunFate& f = done[i];
        if (fate_at(f, T) == FateAt::Undecided && f.F >= at_T.lo && f.F <= at_T.hi && !watched_through(f, T2))
            out.push_back(i);
    }
    sort_canonically(out, done);
    if (!out.empty()) return out;
    // F_arr(2T) needs a run not arrested by 2T too. When the runs inside the interval are back
    // from 2T all arrested and no run is called flowing, none is left on the step's upper side at
    // 2T (the rule before stopped there, "convergence not checked", with F_arr(2T) already above
    // every one of them: point 25 at L = 60, h = 3). The lowest run above the interval that was
    // not arrested by T goes to 2T as well, one at a time until one is not arrested there.
    const bool upper_side_at_2T = std::any_of(done.begin(), done.end(), [&](const RunFate& f) {
        const FateAt at = fate_at(f, T2);
        return at == FateAt::Flowing || at == FateAt::Undecided;
    });
    if (upper_side_at_2T) return out;
    std::size_t next = done.size();
    for (std::size_t i = 0; i < done.size(); ++i) {
        const RunFate& f = done[i];
        if (fate_at(f, T) != FateAt::Undecided || f.F <= at_T.hi || watched_through(f, T2)) continue;
        if (next == done.size() || canonical(f, done[next])) next = i;
    }
    if (next < done.size()) out.push_back(next);
    return out;
}

Convergence convergence(const PointProtocol& p, const std::vector<RunFate>& done) {
    Convergence c;
    const double T = p.t_max;
    std::vector<double> Ts;
    for (double t = T; t <= std::max(T, p.t_max_long) * (1 + 1e-12) && Ts.size() < 3; t *= 2) Ts.push_back(t);
    c.brackets = brackets_by_horizon(p.estimator, done, Ts);
    if (c.brackets.size() < 2 || !c.brackets[0].arrest.bracketed) return c;
    const Estimate& at_T = c.brackets[0].arrest;
    const Estimate& at_2T = c.brackets[1].arrest;
    c.checked = near_step(p, done, at_T).empty() && at_2T.bracketed;
    c.drift_allowed = 0.5 * p.estimator.tolerance;
    if (!c.checked) return c;
    // The same runs at both horizons: a run censored at 2 T (not arrested by T, not continued)
    // is left out of F_arr(T) for the drift too, so the drift is what watching longer changed
    // (the runs arrested between T and 2 T), not which runs were read. Read against F_arr(T) of
    // every run, losing the censored runs above the step moved F_arr by itself: at L = 50 a
    // drift of +3.2% with no run arrested between 300 and 600.
    std::vector<RunFate> paired;
    for (const RunFate& f : done)
        if (fate_at(f, 2 * T) != FateAt::Censored) paired.push_back(f);
    const Estimate at_T_paired = estimate(p.estimator, trials_by_horizon(paired, T, Witness::Arrest));
    c.checked = at_T_paired.bracketed;
    if (c.checked) {
        c.F_arr_T_same_runs = at_T_paired.F_ex;
        c.drift = at_2T.F_ex / at_T_paired.F_ex - 1;
    }
    c.converged = c.checked && std::fabs(c.drift) <= c.drift_allowed;
    return c;
}

namespace {
// The protocol at horizon T: limits less what the runs censored at T took.
PointProtocol at_horizon(const PointProtocol& p, double T, const std::vector<RunFate>& done, WorkingHorizon& wh) {
    PointProtocol q = p;
    q.t_max = T;
    wh.unseen_seeds.clear();
    wh.censored = 0;
    wh.censored_cpu_s = 0;
    for (const RunFate& f : done)
        if (fate_at(f, T) == FateAt::Censored) {
            ++wh.censored;
            wh.censored_cpu_s += f.cpu_s;
            wh.unseen_seeds.push_back(f.seed);
        }
    std::sort(wh.unseen_seeds.begin(), wh.unseen_seeds.end());
    if (q.estimator.max_runs > 0) q.estimator.max_runs = std::max(1, q.estimator.max_runs - wh.censored);
    if (q.estimator.cpu_budget_s > 0)
        q.estimator.cpu_budget_s = std::max(1e-9, q.estimator.cpu_budget_s - wh.censored_cpu_s);
    return q;
}
}  // namespace

WorkingHorizon working_horizon(const PointProtocol& p, const std::vector<RunFate>& done,
                               const std::vector<RunFate>& continuing) {
    WorkingHorizon wh;
    wh.at = p;
    if (p.observable != Observable::ArrestByHorizon || !(p.t_max > 0)) return wh;
    // Every run the point has, a run being continued as it was at the last horizon it reached
    // (known there, and at every shorter one).
    std::vector<RunFate> seen = done;
    seen.insert(seen.end(), continuing.begin(), continuing.end());
    double T = p.t_max;
    wh.at = at_horizon(p, T, done, wh);
    while (4 * T <= p.t_max_long * (1 + 1e-12)) {
        // A check in flight at T: runs being continued from T (or from before it) are not back.
        if (std::any_of(continuing.begin(), continuing.end(), [&](const RunFate& f) { return f.horizon <= T * (1 + 1e-9); }))
            break;
        const PointProtocol q = wh.at;
        // F_arr(T) is the check's first bracket (the same trials as point_trials at T): one estimate.
        const Convergence c = convergence(q, seen);
        const Estimate& e = c.brackets.front().arrest;
        if (!e.done || e.stop_reason != "tolerance" || !near_step(q, seen, e).empty()) break;
        if (!c.checked || c.converged) break;
        wh.passed.push_back(T);
        wh.drifts.push_back(c.drift);
        T *= 2;
        wh.at = at_horizon(p, T, done, wh);
    }
    return wh;
}

Assessment assess(const PointProtocol& p_asked, const std::vector<RunFate>& done, const std::vector<RunFate>& continuing,
                  bool next_step) {
    Assessment a;
    a.horizon = working_horizon(p_asked, done, continuing);
    const PointProtocol& p = a.horizon.at;
    const bool by_horizon = p.observable == Observable::ArrestByHorizon;
    // What the runs are to the estimator, by the primary rule and by the second opinion.
    a.trials = point_trials(p, done, continuing);
    const std::vector<Trial> second = second_opinion_trials(p, done, a.disagreeing);
    if (!by_horizon) a.options = continuation_options(p, done, a.option_runs);
    // The second opinion only reports; the primary's estimate and, for a point that may move on,
    // its next round come from one analysis.
    a.second = estimate(p.estimator, second);
    a.second_called = std::any_of(second.begin(), second.end(), [](const Trial& t) { return t.outcome != Outcome::Undecided; });
    a.plan = plan_round(p.estimator, p.seed, a.trials, a.options, next_step ? std::max(1, p.batch) : 0,
                        a.horizon.unseen_seeds);
    a.estimate = a.plan.estimate;
    if (next_step && by_horizon && a.estimate.done) {
        a.near_step = near_step(p, done, a.estimate);
        a.convergence = convergence(p, done);
    }
    return a;
}

}  // namespace wetsweep
