// What the study width prior (protocol.w_prior = "study", orchestrator/measure/README.md) does
// to real points: replays the decided runs of a store's studies (e.g. an imported archive) with
// the flat prior and with the prior the daemon would have frozen. Per point: the flat estimate
// (as stored), the prior fitted from the other points' pilot runs (the rounds up to where each
// was bracketed with kWidthPriorPilotRuns decided runs), the estimate on all the point's runs
// with it, and the runs after which the 95% half-width first fell below the study's tolerance
// in the rounds as they were made (with the flat prior, then the frozen one after the pilot).
// The proposals would have differed after the freeze, so the last figure is a lower bound on
// the saving's reach, not a replay of it. Not a test (no ctest entry): the figures go in
// orchestrator/measure/README.md and docs/journal.md.   usage: width_prior_replay DB STUDY_ID...
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "orchestrator/measure/estimator.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/store/store.hpp"
#include "orchestrator/point/point_state.hpp"

using namespace wetsweep;

namespace {

struct Point {
    PointRow row;
    PointSpec spec;
    std::map<int, std::vector<Trial>> by_round;  // done runs as the point sees them
    std::vector<Trial> upto(int round) const {
        std::vector<Trial> t;
        for (const auto& [r, v] : by_round)
            if (r <= round) t.insert(t.end(), v.begin(), v.end());
        std::sort(t.begin(), t.end(), [](const Trial& a, const Trial& b) { return a.F != b.F ? a.F < b.F : a.seed < b.seed; });
        return t;
    }
    int last_round() const { return by_round.empty() ? 0 : by_round.rbegin()->first; }
    int pilot_round() const {  // the round after which it would wait for the others (or its last)
        for (const auto& [r, v] : by_round) {
            const Estimate e = estimate(spec.settings, upto(r));
            if (e.done || (e.bracketed && e.flowing + e.arrested >= kWidthPriorPilotRuns)) return r;
        }
        return last_round();
    }
};

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s DB STUDY_ID...\n", argv[0]);
        return 2;
    }
    Store store(argv[1]);
    for (int a = 2; a < argc; ++a) {
        const std::int64_t study = std::atoll(argv[a]);
        std::vector<Point> pts;
        for (const PointRow& p : store.points(study)) {
            Point q{p, point_spec_from_json(p.point_json), {}};
            for (const RunRow& r : store.point_runs(p.id)) {
                if (r.status != RunStatus::Done) continue;
                const RunFate f = run_fates({r}, q.spec.scene.t_max).at(0);
                q.by_round[r.round].push_back({r.F, r.seed, f.outcome, f.cpu_s, f.events});
            }
            if (!q.by_round.empty()) pts.push_back(std::move(q));
        }
        std::vector<std::vector<Trial>> pilots;
        for (const Point& q : pts) pilots.push_back(q.upto(q.pilot_round()));
        std::printf("study %lld (%zu points with runs)\n", static_cast<long long>(study), pts.size());
        std::printf("  %5s %5s %5s | %-28s %6s | %-22s | %-28s %6s | %s\n", "L", "h", "runs", "flat F_ex L [95%]", "+-%",
                    "prior w_rel (x/ sd)", "study F_ex L [95%]", "+-%", "runs to tol flat/study");
        for (std::size_t i = 0; i < pts.size(); ++i) {
            const Point& q = pts[i];
            std::vector<std::vector<Trial>> others;
            for (std::size_t j = 0; j < pts.size(); ++j)
                if (j != i) others.push_back(pilots[j]);
            EstimatorSettings st = q.spec.settings;
            st.w_prior = fit_width_prior(q.spec.settings, others);
            const std::vector<Trial> all = q.upto(q.last_round());
            const Estimate ef = estimate(q.spec.settings, all), es = estimate(st, all);
            const double L = q.row.L;
            // Runs after which each first met the tolerance, in the rounds as made.
            int nf = -1, ns = -1;
            const int pr = q.pilot_round();
            for (const auto& [r, v] : q.by_round) {
                const std::vector<Trial> t = q.upto(r);
                if (nf < 0 && estimate(q.spec.settings, t).rel_half_width < q.spec.settings.tolerance) nf = static_cast<int>(t.size());
                if (ns < 0 && estimate(r <= pr ? q.spec.settings : st, t).rel_half_width < q.spec.settings.tolerance)
                    ns = static_cast<int>(t.size());
            }
            char pw[64];
            if (st.w_prior.flat) std::snprintf(pw, sizeof pw, "flat");
            else std::snprintf(pw, sizeof pw, "%.4f (x/ %.2f) n=%d", std::exp(st.w_prior.ln_mean), std::exp(st.w_prior.ln_sd), st.w_prior.points);
            std::printf("  %5g %5g %5zu | %7.3f [%7.3f, %7.3f]   %6.2f | %-22s | %7.3f [%7.3f, %7.3f]   %6.2f | %d / %d%s\n", L,
                        q.row.h, all.size(), ef.F_ex * L, ef.lo * L, ef.hi * L, 100 * ef.rel_half_width, pw, es.F_ex * L,
                        es.lo * L, es.hi * L, 100 * es.rel_half_width, nf, ns,
                        std::abs(ef.F_ex - q.row.F_ex) > 1e-12 * ef.F_ex ? "  (flat differs from the stored F_ex!)" : "");
        }
    }
    return 0;
}
