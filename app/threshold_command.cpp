// `wetsweep threshold`: F_ex at one point (L, h, E_cb, s_cb) from the command line. The point
// is a one-point study in a scratch store, driven by the daemon's own scheduler (its rounds,
// its retries) through the local executor, so it makes exactly the runs a study with the same
// seed makes. A progress line is printed per finished run.
#include <signal.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "app/commands.hpp"
#include "app/usage.hpp"
#include "app/self_executable.hpp"
#include "orchestrator/daemon/daemon.hpp"
#include "orchestrator/executors/local_executor.hpp"
#include "orchestrator/spec/scene_json.hpp"
#include "orchestrator/store/store.hpp"
#include "orchestrator/views/ceiling_view.hpp"
#include "orchestrator/views/json_views.hpp"
#include "orchestrator/views/observation_time.hpp"

namespace wetsweep::app {

using nlohmann::json;

namespace {
// Ctrl-C or a kill: stop driving, so the runs in flight are killed and the scratch store removed.
volatile sig_atomic_t g_interrupted = 0;
void on_interrupt(int) { g_interrupted = 1; }

struct ThresholdArgs {
    std::string point_path, out_path;
    int jobs = 1;
};

// 0, or the exit code of bad arguments (the error printed).
int parse_threshold_args(int argc, char** argv, ThresholdArgs& a) {
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--out" && i + 1 < argc) a.out_path = argv[++i];
        else if (arg == "--jobs" && i + 1 < argc) {
            try {
                a.jobs = std::stoi(argv[++i]);
            } catch (const std::exception&) {
                a.jobs = 0;
            }
            if (a.jobs < 1 || a.jobs > 256) return usage_error("threshold", "--jobs must be an integer in [1, 256]");
        } else if (!arg.empty() && arg[0] != '-' && a.point_path.empty()) a.point_path = arg;
        else if (arg == "--out" || arg == "--jobs") return usage_error("threshold", arg + " needs a value");
        else if (!arg.empty() && arg[0] == '-') return usage_error("threshold", "unknown option " + arg);
        else return usage_error("threshold", "unexpected argument " + arg);
    }
    if (a.point_path.empty() || a.out_path.empty())
        return usage_error("threshold", a.point_path.empty() ? "no POINT.json given" : "--out RESULT.json is required");
    return 0;
}

bool read_point(const std::string& path, std::string& text, PointFileParse& pt) {
    std::ifstream in(path);
    if (!in) {
        std::fprintf(stderr, "error: cannot read point file %s\n", path.c_str());
        return false;
    }
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
    pt = parse_point_file(text);
    for (const auto& e : pt.errors)
        std::fprintf(stderr, "error: point field '%s': %s\n", e.field.c_str(), e.reason.c_str());
    return pt.errors.empty();
}

// A directory of its own under $TMPDIR, removed with everything in it at the end.
class ScratchDir {
public:
    ScratchDir() {
        const char* tmp = std::getenv("TMPDIR");
        std::string tmpl = std::string(tmp && *tmp ? tmp : "/tmp") + "/wetsweep-threshold.XXXXXX";
        if (!mkdtemp(tmpl.data())) throw std::runtime_error("cannot create a scratch directory in " + tmpl);
        path_ = tmpl;
    }
    ~ScratchDir() {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    const std::string& path() const { return path_; }

private:
    std::string path_;
};

const char* method_name(EstimatorMethod m) { return m == EstimatorMethod::Adaptive ? "adaptive" : "bisection"; }

// A progress line for each run of the point that is done and was not reported yet.
void report_new_runs(Store& store, std::int64_t point_id, std::set<std::int64_t>& reported) {
    const auto p = store.point(point_id);
    if (!p) return;
    for (const RunRow& r : store.point_runs(point_id)) {
        if (r.status != RunStatus::Done || !reported.insert(r.id).second) continue;
        spdlog::info("run {:3d}: F = {:.5g} -> {} at t = {:.1f} ({}), {:.1f} CPU s | F_ex = {:.5g} [{:.5g}, {:.5g}]",
                     reported.size(), r.F, outcome_text(r.outcome), r.t_end, r.verdict, r.cpu_s, p->F_ex, p->lo, p->hi);
    }
}

// The daemon's scheduler until the point is complete or failed.
PointRow drive(Store& store, Daemon& daemon, std::int64_t point_id) {
    std::set<std::int64_t> reported;
    daemon.recover();
    struct sigaction sa {};
    sa.sa_handler = on_interrupt;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    for (;;) {
        if (g_interrupted) throw std::runtime_error("interrupted: no result written");
        const bool changed = daemon.tick();
        report_new_runs(store, point_id, reported);
        const auto p = store.point(point_id);
        if (!p) throw std::runtime_error("the scratch store lost its point");
        if (is_terminal(p->status)) return *p;
        std::this_thread::sleep_for(std::chrono::milliseconds(changed ? 5 : 50));
    }
}

json runs_json(const std::vector<RunRow>& runs) {
    json out = json::array();
    for (const RunRow& r : runs)
        out.push_back({{"round", r.round},         {"F", r.F},
                       {"seed", r.seed},           {"outcome", r.status == RunStatus::Done ? outcome_text(r.outcome) : std::string(to_string(r.status))},
                       {"stop_reason", r.stop_reason}, {"reason", r.verdict},
                       {"t_decided", r.t_decided}, {"t_end", r.t_end},
                       {"cpu_s", r.cpu_s},         {"events", r.events},
                       {"ceiling", api_detail::run_ceiling_view(r)}});
    return out;
}

json threshold_result(const PointFileParse& pt, const PointRow& p, const std::vector<RunRow>& runs, double wall) {
    const PointSpec& ps = pt.point;
    json point = scene_to_json(ps.scene);
    point.erase("F");
    point["seed"] = pt.base_seed;
    return {{"point", point},
            {"point_seed", ps.scene.seed},
            {"method", method_name(ps.settings.method)},
            {"tolerance", ps.settings.tolerance},
            {"cpu_budget_s", ps.settings.cpu_budget_s},
            {"max_runs", ps.settings.max_runs},
            {"F_guess", ps.settings.F_guess},
            {"batch", ps.batch},
            {"early_stop", ps.criterion.early_stop},
            {"cost_aware", ps.settings.cost_aware},
            {"status", to_string(p.status)},
            {"bracketed", p.bracketed},
            {"F_ex", p.F_ex},
            {"interval", {p.lo, p.hi}},
            {"F_ex_L", p.F_ex * ps.scene.L},
            {"w", p.w},
            {"stop_reason", p.stop_reason},
            {"undecided", p.undecided},
            {"runs", runs_json(runs)},
            {"ceiling", api_detail::point_ceiling_view(p, runs)},
            {"observation_time", horizons_json(ps, runs, p.F_ex)},
            {"cpu_s", p.cpu_s},
            {"wall_s", wall}};
}

bool write_result(const std::string& path, const json& result) {
    {
        std::ofstream out(path + ".tmp");
        out << result.dump(1) << "\n";
        if (!out) return false;
    }
    return std::rename((path + ".tmp").c_str(), path.c_str()) == 0;
}

// The point as a one-point study in a scratch store, estimated by the daemon's scheduler.
json estimate_point(const PointFileParse& pt, const std::string& point_text, int jobs) {
    const auto wall0 = std::chrono::steady_clock::now();
    ScratchDir scratch;
    Store store(scratch.path() + "/store.sqlite");
    StudySpec study;
    study.name = "threshold";
    study.seed = pt.base_seed;
    study.points = {pt.point};
    store.insert_study(study, point_text);
    const std::int64_t point_id = store.points(store.studies().at(0).id).at(0).id;
    LocalExecutor exec(LocalExecutorOptions{self_executable(), jobs, 30});
    Daemon daemon(store, exec);
    const PointRow p = drive(store, daemon, point_id);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (p.status != WorkStatus::Complete) throw std::runtime_error(std::string("the point ") + to_string(p.status) + ": " + p.message);
    spdlog::info("F_ex = {:.5g}, 95% interval [{:.5g}, {:.5g}], w = {:.3g}, {} runs, {:.0f} CPU s, {:.0f} s wall ({})",
                 p.F_ex, p.lo, p.hi, p.w, p.runs, p.cpu_s, wall, p.stop_reason);
    std::vector<RunRow> runs = store.point_runs(point_id);
    for (RunRow& r : runs)  // with their series: the ceiling hits while judged are counted from it
        if (const auto full = store.run(r.id, true)) r.series_json = full->series_json;
    const PointCeiling ceiling = point_ceiling(runs, p.F_ex, p.lo, p.hi);
    if (const std::string note = point_ceiling_note(ceiling); !note.empty()) spdlog::warn("{}", note);
    return threshold_result(pt, p, runs, wall);
}
}  // namespace

int threshold_command(int argc, char** argv) {
    ThresholdArgs args;
    if (const int rc = parse_threshold_args(argc, argv, args)) return rc;
    std::string text;
    PointFileParse pt;
    if (!read_point(args.point_path, text, pt)) return 2;
    const PointSpec& ps = pt.point;
    spdlog::info("point L = {}, h = {}, N = {}, E_cb = {}, s_cb = {}; {} estimator, tolerance {}, budget {} CPU s, "
                 "batch {}, {} job(s)",
                 ps.scene.L, ps.scene.h, ps.scene.N, ps.scene.E_cb, ps.scene.s_cb, method_name(ps.settings.method),
                 ps.settings.tolerance, ps.settings.cpu_budget_s, ps.batch, args.jobs);
    json result;
    try {
        result = estimate_point(pt, text, args.jobs);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
    if (!write_result(args.out_path, result)) {
        std::fprintf(stderr, "error: cannot write %s\n", args.out_path.c_str());
        return 1;
    }
    return 0;
}

}  // namespace wetsweep::app
