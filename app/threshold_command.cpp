// `wetsweep threshold`: F_ex at one point (L, h, E_cb, s_cb) from the command line. The
// estimator proposes amplitudes, worker threads run them judged by the arrest criterion,
// and a progress line is printed per finished run.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "app/commands.hpp"
#include "app/usage.hpp"
#include "orchestrator/scene_json.hpp"
#include "orchestrator/estimator.hpp"
#include "orchestrator/judged_run.hpp"

namespace wetsweep::app {

using nlohmann::json;

namespace {
struct PointFile {
    Scene scene;  // every field but F; scene.seed is the point's seed
    EstimatorSettings settings;
    CriterionParams criterion;
};

// The point's own keys besides the scene's; every error names its field.
std::vector<FieldError> parse_point(const std::string& text, PointFile& out) {
    json j;
    try {
        j = json::parse(text);
    } catch (const json::exception& e) {
        return {{"(json)", std::string("malformed JSON: ") + e.what()}};
    }
    if (!j.is_object()) return {{"(point)", "must be a JSON object"}};
    std::vector<FieldError> err;
    if (j.contains("F")) err.push_back({"F", "not allowed in a point: the estimator chooses the amplitudes"});
    auto num = [&](const char* key, double& dst, bool zero_ok) {
        if (!j.contains(key)) return;
        const json& v = j[key];
        const double x = v.is_number() ? v.get<double>() : -1.0;
        if (!v.is_number() || !std::isfinite(x) || x < 0.0 || (x == 0.0 && !zero_ok))
            err.push_back({key, std::string("must be a finite number ") + (zero_ok ? ">= 0" : "> 0") + ", got " + v.dump()});
        else dst = x;
    };
    num("tolerance", out.settings.tolerance, false);
    num("budget", out.settings.cpu_budget_s, true);  // 0: no limit
    num("F_guess", out.settings.F_guess, false);
    if (j.contains("max_runs")) {
        const json& v = j["max_runs"];
        if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 100000)
            err.push_back({"max_runs", "must be an integer in [1, 100000], got " + v.dump()});
        else out.settings.max_runs = v.get<int>();
    }
    if (j.contains("method")) {
        const json& v = j["method"];
        if (v == "adaptive") out.settings.method = EstimatorMethod::Adaptive;
        else if (v == "bisection") out.settings.method = EstimatorMethod::Bisection;
        else err.push_back({"method", "must be \"adaptive\" or \"bisection\", got " + v.dump()});
    }
    if (j.contains("cost_aware")) {
        if (!j["cost_aware"].is_boolean()) err.push_back({"cost_aware", "must be true or false"});
        else out.settings.cost_aware = j["cost_aware"].get<bool>();
    }
    if (j.contains("early_stop")) {
        if (!j["early_stop"].is_boolean()) err.push_back({"early_stop", "must be true or false"});
        else out.criterion.early_stop = j["early_stop"].get<bool>();
    }
    json scene_part = j;
    for (const char* k : {"F", "tolerance", "budget", "F_guess", "max_runs", "method", "early_stop", "cost_aware"}) scene_part.erase(k);
    scene_part["F"] = 0.0;  // validated as a scene with F = 0; each run sets its own F
    SceneParse sp = parse_scene(scene_part);
    for (auto& e : sp.errors) err.push_back(std::move(e));
    out.scene = sp.scene;
    return err;
}

const char* method_name(EstimatorMethod m) { return m == EstimatorMethod::Adaptive ? "adaptive" : "bisection"; }

bool trial_order(const Trial& a, const Trial& b) { return a.F != b.F ? a.F < b.F : a.seed < b.seed; }
}  // namespace

int threshold_command(int argc, char** argv) {
    std::string point_path, out_path;
    int jobs = 1;
    for (int a = 1; a < argc; ++a) {
        const std::string arg = argv[a];
        if (arg == "--out" && a + 1 < argc) out_path = argv[++a];
        else if (arg == "--jobs" && a + 1 < argc) {
            try {
                jobs = std::stoi(argv[++a]);
            } catch (const std::exception&) {
                jobs = 0;
            }
            if (jobs < 1 || jobs > 256) return usage_error("threshold", "--jobs must be an integer in [1, 256]");
        } else if (!arg.empty() && arg[0] != '-' && point_path.empty()) point_path = arg;
        else if (arg == "--out" || arg == "--jobs") return usage_error("threshold", arg + " needs a value");
        else if (!arg.empty() && arg[0] == '-') return usage_error("threshold", "unknown option " + arg);
        else return usage_error("threshold", "unexpected argument " + arg);
    }
    if (point_path.empty() || out_path.empty())
        return usage_error("threshold", point_path.empty() ? "no POINT.json given" : "--out RESULT.json is required");
    std::ifstream in(point_path);
    if (!in) {
        std::fprintf(stderr, "error: cannot read point file %s\n", point_path.c_str());
        return 2;
    }
    std::stringstream ss;
    ss << in.rdbuf();
    PointFile pt;
    const auto errors = parse_point(ss.str(), pt);
    if (!errors.empty()) {
        for (const auto& e : errors) std::fprintf(stderr, "error: point field '%s': %s\n", e.field.c_str(), e.reason.c_str());
        return 2;
    }
    const std::uint64_t point_seed = pt.scene.seed;
    spdlog::info("point L = {}, h = {}, N = {}, E_cb = {}, s_cb = {}; {} estimator, tolerance {}, budget {} CPU s, "
                 "{} job(s)",
                 pt.scene.L, pt.scene.h, pt.scene.N, pt.scene.E_cb, pt.scene.s_cb, method_name(pt.settings.method),
                 pt.settings.tolerance, pt.settings.cpu_budget_s, jobs);

    struct Done {
        Proposal p;
        JudgedRun r;
    };
    std::mutex mu;
    std::condition_variable cv;
    std::vector<Done> finished;  // guarded by mu
    std::vector<std::thread> threads;
    std::vector<Proposal> pending;
    std::vector<Trial> trials;
    json runs = json::array();
    const auto wall0 = std::chrono::steady_clock::now();
    Estimate est = estimate(pt.settings, trials);
    for (;;) {
        if (!est.done && static_cast<int>(pending.size()) < jobs) {
            const auto props = propose(pt.settings, point_seed, trials, pending, jobs - static_cast<int>(pending.size()));
            for (const Proposal& p : props) {
                pending.push_back(p);
                Scene s = pt.scene;
                s.F = p.F;
                s.seed = p.seed;
                threads.emplace_back([&, s, p] {
                    JudgedRun r;
                    try {
                        r = run_judged(s, pt.criterion);
                    } catch (const std::exception& ex) {  // a failed run is undecided, never arrested
                        r.verdict.reason = std::string("engine error: ") + ex.what();
                        r.stop_reason = "error";
                    }
                    std::lock_guard<std::mutex> lock(mu);
                    finished.push_back({p, std::move(r)});
                    cv.notify_all();
                });
            }
        }
        if (pending.empty()) break;
        std::vector<Done> batch;
        {
            std::unique_lock<std::mutex> lock(mu);
            cv.wait(lock, [&] { return !finished.empty(); });
            batch.swap(finished);
        }
        for (Done& d : batch) {
            pending.erase(std::find_if(pending.begin(), pending.end(),
                                       [&](const Proposal& q) { return q.F == d.p.F && q.seed == d.p.seed; }));
            trials.push_back({d.p.F, d.p.seed, d.r.verdict.outcome, d.r.cpu_s, static_cast<double>(d.r.events)});
            runs.push_back({{"F", d.p.F}, {"seed", d.p.seed}, {"outcome", to_string(d.r.verdict.outcome)},
                            {"stop_reason", d.r.stop_reason}, {"reason", d.r.verdict.reason},
                            {"t_decided", d.r.verdict.t_decided}, {"t_end", d.r.t_end}, {"cpu_s", d.r.cpu_s},
                            {"events", d.r.events}});
        }
        // The estimator sees the trials in a canonical order, so its answer does not depend
        // on which of the parallel runs happened to finish first.
        std::sort(trials.begin(), trials.end(), trial_order);
        est = estimate(pt.settings, trials);
        for (const Done& d : batch)
            spdlog::info("run {:3d}: F = {:.5g} -> {} at t = {:.1f} ({}), {:.1f} CPU s | F_ex = {:.5g} [{:.5g}, {:.5g}]",
                         trials.size(), d.p.F, to_string(d.r.verdict.outcome), d.r.t_end, d.r.verdict.reason,
                         d.r.cpu_s, est.F_ex, est.lo, est.hi);
    }
    for (auto& t : threads) t.join();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

    json point = scene_to_json(pt.scene);
    point.erase("F");
    json result = {{"point", point},
                   {"method", method_name(pt.settings.method)},
                   {"tolerance", pt.settings.tolerance},
                   {"budget", pt.settings.cpu_budget_s},
                   {"early_stop", pt.criterion.early_stop},
                   {"cost_aware", pt.settings.cost_aware},
                   {"bracketed", est.bracketed},
                   {"F_ex", est.F_ex},
                   {"interval", {est.lo, est.hi}},
                   {"F_ex_L", est.F_ex * pt.scene.L},
                   {"w", est.w},
                   {"stop_reason", est.stop_reason},
                   {"undecided", est.undecided},
                   {"runs", runs},
                   {"cpu_s", est.cpu_s},
                   {"wall_s", wall}};
    std::ofstream out(out_path + ".tmp");
    out << result.dump(1) << "\n";
    out.close();
    if (!out || std::rename((out_path + ".tmp").c_str(), out_path.c_str()) != 0) {
        std::fprintf(stderr, "error: cannot write %s\n", out_path.c_str());
        return 1;
    }
    spdlog::info("F_ex = {:.5g}, 95% interval [{:.5g}, {:.5g}], w = {:.3g}, {} runs, {:.0f} CPU s, {:.0f} s wall ({})",
                 est.F_ex, est.lo, est.hi, est.w, trials.size(), est.cpu_s, wall, est.stop_reason);
    return 0;
}

}  // namespace wetsweep::app
