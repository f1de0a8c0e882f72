// What the floor of the width prior (EstimatorSettings::w_rel_min, protocol.w_rel_min) does to
// the F_ex estimator: coverage of its 95% interval, runs to its stop and the interval's
// half-width, on synthetic points whose step is narrower or wider than the floor, and a replay
// of real points' stored runs with each floor. Not a test (no ctest entry): its figures are in
// studies/coverage/README.md ("The floor of the width prior").
//
//   width_floor_bench [--points M] [--logistic] [--grid-w N] [--width S] [--replay DIR | --replay-only DIR]
//
// Synthetic points (as in tests/measure/orchestrator_estimator_test.cpp's coverage tests):
// F_ex log-uniform in [0.1, 5], guess 1, lapse 0.005 (the model assumes 0.01), the step a
// probit in ln F of sd s (--logistic: a logistic in F of the same sd), each run's outcome drawn
// from its seed through this program's own hash; tolerance 0.03, batch 2, flat prior, no CPU
// budget, the estimator's propose/estimate loop to its stop (--grid-w: the grid of ln s, default
// the estimator's 20, which a lower floor spreads over a wider range; --width S: only the true
// s = S, one of 0.002, 0.005, 0.01, 0.02, 0.05). The same M truths and point seeds
// for every floor, so the floors are compared on the same points.
// The replay (DIR: studies/coverage/results, `wetsweep threshold` results) re-estimates each
// point's stored runs with each floor, and finds the round after which that floor's interval
// would first have met the point's tolerance. The runs are the ones the floor-0.01 estimator
// chose: a lower floor would have proposed others after its first differing estimate.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/measure/synthetic_mix.hpp"
#include "orchestrator/measure/estimator.hpp"
#include "orchestrator/measure/outcome.hpp"

using namespace wetsweep;

namespace {

using wetsweep::synthetic_mix::fmix64;
using wetsweep::synthetic_mix::uniform01;

struct Truth {
    double F_ex = 1, s = 0.01, lapse = 0.005;
    bool logistic = false;
};

double p_flow(const Truth& t, double F) {
    // A logistic of scale a has sd a pi / sqrt(3) = 1.81 a: scale s F_ex / 1.81 gives sd s F_ex.
    const double step = t.logistic ? 1 / (1 + std::exp(-(F - t.F_ex) / (t.s * t.F_ex * std::sqrt(3.0) / M_PI)))
                                   : 0.5 * std::erfc(-std::log(F / t.F_ex) / (t.s * std::sqrt(2.0)));
    return t.lapse + (1 - 2 * t.lapse) * step;
}

struct PointResult {
    bool covered = false, done = false;
    int runs = 0;
    double rel_half_width = 0, rel_error = 0;  // (hi - lo) / 2 / F_ex; F_ex's estimate / truth - 1
    std::string stop_reason;
};

PointResult run_point(const EstimatorSettings& s, const Truth& t, std::uint64_t point_seed, int k) {
    std::vector<Trial> trials;
    for (;;) {
        const std::vector<Proposal> props = propose(s, point_seed, trials, {}, k);
        if (props.empty()) break;
        for (const Proposal& p : props) {
            const Outcome o = uniform01(p.seed) < p_flow(t, p.F) ? Outcome::Flowing : Outcome::Arrested;
            trials.push_back({p.F, p.seed, o, 1, 1e6});
        }
    }
    const Estimate e = estimate(s, trials);
    return {e.lo <= t.F_ex && t.F_ex <= e.hi, e.done, e.runs, e.rel_half_width, e.F_ex / t.F_ex - 1, e.stop_reason};
}

double median(std::vector<double> v) {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

const double kWidths[] = {0.002, 0.005, 0.01, 0.02, 0.05};
const double kFloors[] = {0.01, 0.005, 0.002};

void synthetic(int M, bool logistic, int grid_w, double only_width) {
    std::printf("## Synthetic points: %d per cell, step %s, lapse 0.005, tolerance 0.03, batch 2, flat prior, grid_w %d\n\n",
                M, logistic ? "logistic in F" : "probit in ln F", grid_w);
    std::printf("| true s | w_rel_min | coverage (+- 1 se) | mean runs | median half-width | RMS error | max_runs stops | CPU s |\n");
    std::printf("| --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (double w : kWidths) {
        if (only_width > 0 && w != only_width) continue;
        for (double floor : kFloors) {
            EstimatorSettings s;
            s.tolerance = 0.03;
            s.cpu_budget_s = 0;
            s.w_rel_min = floor;
            s.grid_w = grid_w;
            const auto t0 = std::chrono::steady_clock::now();
            int covered = 0, capped = 0;
            double runs = 0, sq_error = 0;
            std::vector<double> hw;
            for (int m = 0; m < M; ++m) {
                Truth t;
                t.F_ex = std::exp(std::log(0.1) + uniform01(1000 + m) * std::log(50.0));
                t.s = w;
                t.logistic = logistic;
                const PointResult r = run_point(s, t, 91000 + m, 2);
                covered += r.covered;
                capped += r.stop_reason == "max_runs";
                runs += r.runs;
                sq_error += r.rel_error * r.rel_error;
                hw.push_back(r.rel_half_width);
            }
            const double cpu = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const double p = static_cast<double>(covered) / M;
            std::printf("| %.3f | %.3f | %.3f +- %.3f | %.1f | %.2f%% | %.2f%% | %d | %.0f |\n", w, floor, p,
                        std::sqrt(p * (1 - p) / M), runs / M, 100 * median(hw), 100 * std::sqrt(sq_error / M), capped,
                        cpu);
            std::fflush(stdout);
        }
    }
    std::printf("\n");
}

struct RealPoint {
    std::string name;
    EstimatorSettings settings;  // tolerance and limits of the stored point
    double L = 0, F_ex_stored = 0;
    std::vector<std::pair<int, Trial>> runs;  // (round, trial)
};

bool read_point(const std::filesystem::path& file, RealPoint& p) {
    std::ifstream in(file);
    nlohmann::json j;
    try {
        in >> j;
        p.name = file.filename().string();
        p.L = j.at("point").at("L").get<double>();
        p.F_ex_stored = j.at("F_ex").get<double>();
        if (j.at("method") != "adaptive") return false;
        p.settings.tolerance = j.at("tolerance").get<double>();
        p.settings.cpu_budget_s = j.at("cpu_budget_s").get<double>();
        p.settings.max_runs = j.at("max_runs").get<int>();
        p.settings.cost_aware = j.value("cost_aware", true);
        for (const auto& r : j.at("runs")) {
            Trial t;
            t.F = r.at("F").get<double>();
            t.seed = r.at("seed").get<std::uint64_t>();
            if (!outcome_from_string(r.at("outcome").get<std::string>(), t.outcome)) return false;
            t.cpu_s = r.value("cpu_s", 0.0);
            t.events = r.value("events", 0.0);
            p.runs.push_back({r.value("round", 0), t});
        }
    } catch (const std::exception& ex) {
        std::fprintf(stderr, "%s: %s\n", file.c_str(), ex.what());
        return false;
    }
    return true;
}

void replay(const std::string& dir) {
    std::vector<RealPoint> pts;
    std::vector<std::filesystem::path> files;
    for (const auto& f : std::filesystem::directory_iterator(dir))
        if (f.path().extension() == ".json") files.push_back(f.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
        RealPoint p;
        if (read_point(f, p)) pts.push_back(p);
    }
    std::printf("## Replay of %zu real points (%s), each re-estimated on its stored runs\n\n", pts.size(), dir.c_str());
    double stored_mean = 0;
    for (const RealPoint& p : pts) stored_mean += p.F_ex_stored * p.L / static_cast<double>(pts.size());
    std::printf("| w_rel_min | mean F_ex L | sd (%%) | median half-width | half-widths (%%) | hold own mean | hold stored mean %.3f | w_rel (median) | first round below tolerance: runs |\n",
                stored_mean);
    std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (double floor : kFloors) {
        std::vector<Estimate> est;
        std::vector<int> stop_runs;
        for (const RealPoint& p : pts) {
            EstimatorSettings s = p.settings;
            s.w_rel_min = floor;
            std::vector<Trial> all;
            for (const auto& [r, t] : p.runs) all.push_back(t);
            est.push_back(estimate(s, all));
            // The round after which this floor's interval first met the tolerance, on the runs
            // as they were made (rounds in order).
            int last = 0;
            for (const auto& [r, t] : p.runs) last = std::max(last, r);
            int stop = -1;
            for (int round = 1; round <= last && stop < 0; ++round) {
                std::vector<Trial> upto;
                for (const auto& [r, t] : p.runs)
                    if (r <= round) upto.push_back(t);
                const Estimate e = estimate(s, upto);
                if (e.bracketed && e.rel_half_width < s.tolerance) stop = static_cast<int>(upto.size());
            }
            stop_runs.push_back(stop);
        }
        double mean = 0, sd = 0;
        const double n = static_cast<double>(pts.size());
        for (std::size_t i = 0; i < pts.size(); ++i) mean += est[i].F_ex * pts[i].L / n;
        for (std::size_t i = 0; i < pts.size(); ++i) sd += std::pow(est[i].F_ex * pts[i].L - mean, 2) / (n - 1);
        sd = std::sqrt(sd);
        int hold_own = 0, hold_stored = 0;
        std::vector<double> hw, wr;
        std::string hws, stops;
        for (std::size_t i = 0; i < pts.size(); ++i) {
            const double lo = est[i].lo * pts[i].L, hi = est[i].hi * pts[i].L;
            hold_own += lo <= mean && mean <= hi;
            hold_stored += lo <= stored_mean && stored_mean <= hi;
            hw.push_back(est[i].rel_half_width);
            wr.push_back(est[i].w_rel);
            char b[32];
            std::snprintf(b, sizeof b, "%s%.1f", i ? " " : "", 100 * est[i].rel_half_width);
            hws += b;
            std::snprintf(b, sizeof b, "%s%d", i ? " " : "", stop_runs[i]);
            stops += b;
        }
        std::printf("| %.3f | %.3f | %.2f | %.2f%% | %s | %d / %zu | %d / %zu | %.4f | %s |\n", floor, mean,
                    100 * sd / mean, 100 * median(hw), hws.c_str(), hold_own, pts.size(), hold_stored, pts.size(),
                    median(wr), stops.c_str());
    }
    std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
    int M = 200, grid_w = EstimatorSettings{}.grid_w;
    double only_width = 0;  // --width: that true s only
    bool logistic = false, run_synthetic = true;
    std::string replay_dir;
    for (int a = 1; a < argc; ++a) {
        if (!std::strcmp(argv[a], "--points") && a + 1 < argc) M = std::atoi(argv[++a]);
        else if (!std::strcmp(argv[a], "--logistic")) logistic = true;
        else if (!std::strcmp(argv[a], "--grid-w") && a + 1 < argc) grid_w = std::atoi(argv[++a]);
        else if (!std::strcmp(argv[a], "--width") && a + 1 < argc) only_width = std::atof(argv[++a]);
        else if (!std::strcmp(argv[a], "--replay") && a + 1 < argc) replay_dir = argv[++a];
        else if (!std::strcmp(argv[a], "--replay-only") && a + 1 < argc) {
            replay_dir = argv[++a];
            run_synthetic = false;
        } else {
            std::fprintf(stderr, "usage: %s [--points M] [--logistic] [--grid-w N] [--width S] [--replay DIR | --replay-only DIR]\n", argv[0]);
            return 2;
        }
    }
    if (M < 1 || grid_w < 2) {
        std::fprintf(stderr, "--points must be at least 1, --grid-w at least 2\n");
        return 2;
    }
    if (!replay_dir.empty()) replay(replay_dir);
    if (run_synthetic) synthetic(M, logistic, grid_w, only_width);
    return 0;
}
