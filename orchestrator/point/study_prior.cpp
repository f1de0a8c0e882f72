#include "orchestrator/point/study_prior.hpp"

#include <algorithm>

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

}  // namespace wetsweep
