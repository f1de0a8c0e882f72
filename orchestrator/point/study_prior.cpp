#include "orchestrator/point/study_prior.hpp"

#include <algorithm>
#include <cmath>

#include "orchestrator/measure/fits.hpp"

namespace wetsweep {

std::vector<std::pair<std::int64_t, PointSpec>> frozen_width_priors(const std::vector<PointState>& points) {
    std::vector<std::vector<Trial>> trials(points.size());
    std::vector<char> goes_on(points.size(), 0);
    for (std::size_t i = 0; i < points.size(); ++i) {
        const PointState& q = points[i];
        if (!q.spec.w_prior_study || q.spec.w_prior_frozen) return {};  // frozen already: all at once
        trials[i] = seen_trials(q);
        const bool failed_run = std::any_of(q.runs.begin(), q.runs.end(),
                                            [](const SeenRun& r) { return r.status == RunStatus::Failed; });
        if (is_terminal(q.status) || failed_run) continue;
        if (waits_for_location_prior(q.spec)) {  // no run yet: it starts later, with the frozen prior
            goes_on[i] = 1;
            continue;
        }
        if (std::any_of(q.runs.begin(), q.runs.end(), [](const SeenRun& r) { return is_open(r.status); })) return {};
        const Estimate e = estimate(q.spec.settings, trials[i]);
        if (!is_pilot(e)) return {};
        goes_on[i] = !e.done;
    }
    std::vector<std::pair<std::int64_t, PointSpec>> frozen;
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (!goes_on[i]) continue;
        std::vector<std::vector<Trial>> others;
        for (std::size_t j = 0; j < points.size(); ++j)
            if (j != i) others.push_back(trials[j]);
        PointSpec f = points[i].spec;
        f.settings.w_prior = fit_width_prior(f.settings, others);
        f.w_prior_frozen = true;
        frozen.emplace_back(points[i].id, std::move(f));
    }
    return frozen;
}

namespace {
// A point's place in the fits: its four values and its box (F_ex and its interval unset).
FitPoint fit_point_at(std::int64_t id, const Scene& s) {
    FitPoint p;
    p.id = id;
    p.L = s.L;
    p.h = s.h;
    p.E_cb = s.E_cb;
    p.s_cb = s.s_cb;
    p.H = s.H;
    return p;
}
}  // namespace

std::vector<std::pair<std::int64_t, PointSpec>> frozen_location_priors(const std::vector<PointState>& points) {
    std::vector<FitPoint> known;
    std::vector<double> widths;
    bool any_waiting = false;
    for (const PointState& q : points) {
        if (waits_for_location_prior(q.spec)) any_waiting = true;
        if (q.spec.location_prior != LocationPriorRole::Pilot) continue;
        if (!is_terminal(q.status)) return {};  // a pilot still going
        if (q.status != WorkStatus::Complete) continue;
        const Estimate e = estimate(q.spec.settings, seen_trials(q));
        FitPoint p = fit_point_at(q.id, q.spec.scene);
        p.F_ex = e.F_ex;
        p.lo = e.lo;
        p.hi = e.hi;
        known.push_back(p);
        if (e.bracketed && e.w_rel > 0) widths.push_back(e.w_rel);
    }
    if (!any_waiting) return {};
    std::sort(widths.begin(), widths.end());
    const double pilots_width = widths.empty() ? 0 : widths[widths.size() / 2];
    std::vector<std::pair<std::int64_t, PointSpec>> frozen;
    for (const PointState& q : points) {
        if (!waits_for_location_prior(q.spec)) continue;
        PointSpec f = q.spec;
        const FexPrediction pr = predict_F_ex(known, fit_point_at(q.id, f.scene));
        LocationPrior& l = f.settings.location;
        l = LocationPrior{};
        l.points = pr.points;
        if (pr.ok) {
            const WidthPrior& w = f.settings.w_prior;
            l.given = true;
            l.F = pr.F_ex;
            l.ln_sd = pr.ln_sd;
            // The ladder's step width: the finished pilots' median width, the best the study knows
            // of it now. The width prior was frozen earlier, from the pilots' first runs, and can
            // sit at a bound of its range with a broad sd: in section (a) to L = 60 it froze at
            // w_rel 0.3 and 0.01 (pilots' widths 0.016 to 0.02), and 0.3 put a point's second run
            // at 1.8 times its prediction (docs/journal.md, 2026-12-24). Its mean serves only
            // when no pilot has a width.
            l.w_rel = pilots_width > 0 ? pilots_width : f.w_prior_frozen && !w.flat ? std::exp(w.ln_mean) : 0;
            f.location_model = pr.model;
        } else {
            f.location_model = known.empty() ? "no pilot completed" : pr.why;
        }
        f.location_frozen = true;
        frozen.emplace_back(q.id, std::move(f));
    }
    return frozen;
}

}  // namespace wetsweep
