// `wetsweep bench`: the engine's speed on fixed scenes, printed as one JSON object.
// Each scene runs in a child process so that its peak RSS is its own.
#include <time.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <iterator>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "app/commands.hpp"
#include "app/usage.hpp"
#include "engine/init.hpp"
#include "engine/version.hpp"
#include "orchestrator/util/files.hpp"

namespace wetsweep::app {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {
double cpu_now() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double temperature(const Engine& e) {
    const Vec3 p = e.momentum();
    const double n = static_cast<double>(e.size());
    const Sample s = e.measure();
    return (2.0 * s.kinetic - (p.x * p.x + p.y * p.y + p.z * p.z) / n) / (3.0 * n);
}

// The figures of a timed segment: events and the bookkeeping per event counted since `before`
// (the counters at the segment's start; zero for a run timed from its start).
json finish(const Engine& e, double wall, double cpu, double sim_time, const Counters& before = {}) {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    const Counters& c = e.counters();
    const std::uint64_t events = c.physical() - before.physical();
    const double ev = static_cast<double>(events);
    const double n = static_cast<double>(e.size());
    return {{"N", e.size()},
            {"events", events},
            {"wall_s", wall},
            {"events_per_s", ev / wall},
            {"cpu_s", cpu},
            {"cpu_s_per_event", cpu / ev},
            {"events_per_particle_time", ev / (n * sim_time)},
            {"temperature", temperature(e)},
            {"mean_list_length", e.mean_list_length()},
            {"stale_per_event", static_cast<double>(c.stale - before.stale) / ev},
            {"rebuilds_per_event", static_cast<double>(c.rebuilds - before.rebuilds) / ev},
            {"peak_rss_kb", ru.ru_maxrss},
            {"peak_rss_bytes_per_particle", ru.ru_maxrss * 1024.0 / n}};
}

// The engine's knobs of a bench run (--nl-skin, --list-frame), the same for every bed.
struct EngineKnobs {
    double nl_skin;
    std::string list_frame;  // "fixed" or "flow"
};

// The bench's beds: h = 5, E_cb = 3/8, s_cb = 1/16, T0 = 40 E_cb, seed 1, sampled every unit.
Scene bench_scene(double L, double F, const std::string& field, double t_max, const EngineKnobs& k) {
    Scene s;
    s.L = L;
    s.h = 5;
    s.F = F;
    s.field = field;
    s.t_max = t_max;
    s.sample_dt = 1.0;
    s.nl_skin = k.nl_skin;
    s.list_frame = k.list_frame;
    s.seed = 1;
    if (!complete_and_validate(s).empty()) throw std::logic_error("bench scene invalid");
    return s;
}

// Reference scene of the issue: L = 20, h = 5, E_cb = 3/8, s_cb = 1/16, T0 = 40 E_cb, F = 0,
// t = 0 to 50 (the setup of the random start is not timed). `forced`: the same with F = 0.7
// (a flowing bed) to t = 100; `large`: L = 60 (about 44,000 particles) to t = 5.
json bench_reference(const EngineKnobs& k, double L = 20, double t_max = 50, double F = 0, const char* field = "cosine") {
    const Scene s = bench_scene(L, F, field, t_max, k);
    const InitialState st = initial_state(s);
    Engine e(config_for(s), st.pos, st.vel);
    const auto t0 = Clock::now();
    const double c0 = cpu_now();
    e.run(s.t_max);
    const double cpu = cpu_now() - c0;
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    const double events = static_cast<double>(e.counters().physical());
    json j = finish(e, wall, cpu, s.t_max);
    j["bridges"] = e.bridges();
    if (F != 0) {
        j["F"] = F;
        j["kick_instants_per_event"] = static_cast<double>(e.counters().kick_instants) / events;
        j["kicks_per_event"] = static_cast<double>(e.counters().kicks) / events;
    }
    j["energy_drift"] = e.ledger().drift / e.ledger().initial;
    return j;
}

// Like-for-like scenes (issue 28): a bed brought to the state a study's runs spend their time
// in, then timed from there. The spin-up is run once and kept as a checkpoint in the cache
// directory (its name says the scene and the engine version), so that A/B timings of two builds
// start from the same bytes; a checkpoint this engine cannot read is made again.
struct SpunUpScene {
    double L;
    double F;
    std::string field;  // "cosine" or "uniform"
    double t_spin;      // spin-up from the hot start, not timed
    double t_run;       // timed segment
};

json bench_spun_up(const SpunUpScene& sc, const std::string& cache_dir, const EngineKnobs& k) {
    const Scene s = bench_scene(sc.L, sc.F, sc.field, sc.t_spin + sc.t_run, k);
    std::ostringstream name;
    name << cache_dir << "/spinup-engine" << kEngineVersion << "-L" << sc.L << "-F" << sc.F << "-" << sc.field << "-skin"
         << k.nl_skin << "-t" << sc.t_spin << (k.list_frame == "fixed" ? "" : "-" + k.list_frame) << ".ckpt";
    const std::string path = name.str();
    double spin_cpu = -1;  // -1: read from the cache
    auto engine = [&]() -> Engine {
        std::string text;
        if (read_file(path, text)) {
            try {
                std::istringstream in(text);
                return Engine::load(in, nullptr);
            } catch (const std::exception&) {
                // another engine's checkpoint, or damaged: made again below
            }
        }
        const InitialState st = initial_state(s);
        Engine e(config_for(s), st.pos, st.vel);
        const double c0 = cpu_now();
        e.run(sc.t_spin);
        spin_cpu = cpu_now() - c0;
        std::ostringstream out;
        e.save(out, "bench spin-up");
        make_dirs(cache_dir);
        if (!write_atomically(path, out.str())) throw std::runtime_error("cannot write " + path);
        return e;
    }();
    const Counters before = engine.counters();
    const auto t0 = Clock::now();
    const double c0 = cpu_now();
    engine.run(s.t_max);
    const double cpu = cpu_now() - c0;
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    json j = finish(engine, wall, cpu, sc.t_run, before);
    const double n = static_cast<double>(engine.size());
    j["kick_predictions_per_event"] =
        static_cast<double>(engine.counters().kicks - before.kicks) / static_cast<double>(j["events"].get<std::uint64_t>());
    j["F"] = sc.F;
    j["field"] = sc.field;
    j["t_from"] = sc.t_spin;
    j["t_to"] = s.t_max;
    j["spin_up_cpu_s"] = spin_cpu < 0 ? json(nullptr) : json(spin_cpu);
    // The state timed: flowing (E_y* per particle well above the settled bed's) or not.
    const Sample m = engine.measure();
    j["E_y_star_per_particle"] = m.E_y_star / n;
    j["c1"] = m.c1;
    j["bridges_per_particle"] = static_cast<double>(engine.bridges()) / n;
    return j;
}

// Pure hard spheres in a periodic cube (no gravity, no bridges, no walls) at packing
// fraction 0.43 with about 5,000 particles, equilibrated at T = 1 before timing. Its list
// radius defaults to 1.5 diameters (skin 0.5), the choice of the fastest published codes.
json bench_hardspheres(std::uint64_t events, double nl_skin) {
    const std::size_t n = 5000;
    const double phi = 0.43;
    const double L = std::cbrt(n * kSphereVolume / phi);
    const int m = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(n))));
    std::vector<Vec3> sites;
    for (int k = 0; k < m; ++k)
        for (int j = 0; j < m; ++j)
            for (int i = 0; i < m; ++i) sites.push_back({(i + 0.5) * L / m, (j + 0.5) * L / m, (k + 0.5) * L / m});
    std::mt19937_64 rng(7);
    for (std::size_t i = 0; i < n; ++i) std::swap(sites[i], sites[i + rng() % (sites.size() - i)]);
    sites.resize(n);
    EngineConfig c;
    c.Lx = c.Ly = c.H = L;
    c.walls = false;
    c.g = 0;
    c.bridges = false;
    c.F = 0;
    c.sample_dt = 0;
    c.nl_skin = nl_skin;
    Engine warm(c, sites, maxwell_velocities(n, 1.0, 11));
    warm.step(30 * n);  // melt the lattice and equilibrate
    std::vector<Vec3> pos(n);
    for (std::uint32_t i = 0; i < n; ++i) pos[i] = warm.position(i);
    std::vector<Vec3> vel(n);
    const double T = temperature(warm);
    for (std::uint32_t i = 0; i < n; ++i) {
        const Vec3 v = warm.velocity(i);
        const double f = 1.0 / std::sqrt(T);
        vel[i] = {v.x * f, v.y * f, v.z * f};
    }
    sort_spatially(pos, vel, L, L);
    Engine e(c, pos, vel);
    const auto t0 = Clock::now();
    const double c0 = cpu_now();
    while (e.counters().physical() < events) e.step(100000);
    const double cpu = cpu_now() - c0;
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    return finish(e, wall, cpu, e.time());
}

// Runs f in a child process and returns what it printed (JSON) parsed.
template <class F>
json in_child(F&& f) {
    int fd[2];
    if (pipe(fd) != 0) throw std::runtime_error("pipe failed");
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
        close(fd[0]);
        std::string out;
        try {
            out = f().dump();
        } catch (const std::exception& ex) {
            out = json{{"error", ex.what()}}.dump();
        }
        const char* p = out.data();
        std::size_t left = out.size();
        while (left > 0) {
            const ssize_t w = write(fd[1], p, left);
            if (w <= 0) break;
            p += w;
            left -= static_cast<std::size_t>(w);
        }
        close(fd[1]);
        _exit(0);
    }
    close(fd[1]);
    std::string text;
    char buf[4096];
    ssize_t r;
    while ((r = read(fd[0], buf, sizeof buf)) > 0) text.append(buf, static_cast<std::size_t>(r));
    close(fd[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    return json::parse(text);
}
}  // namespace

int bench_command(int argc, char** argv) {
    std::uint64_t events = 5'000'000;
    std::string only;
    std::string cache_dir = "state/bench";
    double skin = 0;  // 0: each scene's own default
    std::string list_frame = "fixed";
    static const char* const kScenes[] = {"reference", "hardspheres", "forced", "large", "memory",
                                          "uniform", "flowing", "settled_large", "flowing_large"};
    for (int a = 1; a < argc; ++a) {
        const std::string arg = argv[a];
        const bool takes_value =
            arg == "--events" || arg == "--only" || arg == "--nl-skin" || arg == "--cache" || arg == "--list-frame";
        if (!takes_value) return usage_error("bench", (arg.empty() || arg[0] != '-' ? "unexpected argument " : "unknown option ") + arg);
        if (a + 1 >= argc) return usage_error("bench", arg + " needs a value");
        const std::string v = argv[++a];
        if (arg == "--list-frame") {
            if (v != "fixed" && v != "flow") return usage_error("bench", "--list-frame must be fixed or flow, got '" + v + "'");
            list_frame = v;
            continue;
        }
        if (arg == "--cache") {
            if (v.empty()) return usage_error("bench", "--cache needs a directory");
            cache_dir = v;
            continue;
        }
        std::size_t used = 0;
        try {
            if (arg == "--events") events = std::stoull(v, &used);
            else if (arg == "--nl-skin") skin = std::stod(v, &used);
            else only = v, used = v.size();
        } catch (const std::exception&) {
            used = 0;
        }
        if (used != v.size() || v.empty() || (arg == "--events" && (events < 1 || v[0] == '-')) ||
            (arg == "--nl-skin" && !(skin > 0 && skin < 10)))
            return usage_error("bench", arg + (arg == "--events" ? " must be a positive integer" : " must be a number in (0, 10)") +
                                            ", got '" + v + "'");
        if (arg == "--only" && std::none_of(std::begin(kScenes), std::end(kScenes), [&](const char* k) { return only == k; })) {
            std::string names;
            for (const char* k : kScenes) names += std::string(names.empty() ? "" : ", ") + k;
            return usage_error("bench", "--only must be one of " + names + ", got '" + v + "'");
        }
    }
    auto wanted = [&](const char* scene) { return only.empty() || only == scene; };
    const EngineKnobs knobs{skin > 0 ? skin : Scene{}.nl_skin, list_frame};
    json out;
    if (wanted("reference")) out["reference"] = in_child([&] { return bench_reference(knobs); });
    if (wanted("hardspheres")) out["hardspheres"] = in_child([&] { return bench_hardspheres(events, skin > 0 ? skin : 0.5); });
    if (wanted("forced")) out["forced"] = in_child([&] { return bench_reference(knobs, 20, 100, 0.7); });
    // The literature's reference size (L = 60, about 44,000 particles), short run: cache
    // behaviour and memory at scale ("memory" is its former name).
    if (wanted("large") || only == "memory") out["large"] = in_child([&] { return bench_reference(knobs, 60, 5); });
    // The forcing's own cost: the reference scene under a uniform field so weak (the bed's
    // centre of mass gains 0.05 by t = 50) that it changes no collision statistics, against
    // F = 0: the difference is the kick instants.
    if (wanted("uniform")) out["uniform"] = in_child([&] { return bench_reference(knobs, 20, 50, 1e-3, "uniform"); });
    // Spun-up beds, timed after the hot start has gone: flowing at L = 20 (F = 0.85, about
    // 1.3 F_ex) and at L = 50 (F = 0.33, about 1.3 F_ex), settled at L = 50 (F = 0).
    if (wanted("flowing"))
        out["flowing"] = in_child([&] { return bench_spun_up({20, 0.85, "cosine", 60, 20}, cache_dir, knobs); });
    if (wanted("settled_large"))
        out["settled_large"] = in_child([&] { return bench_spun_up({50, 0, "cosine", 40, 10}, cache_dir, knobs); });
    if (wanted("flowing_large"))
        out["flowing_large"] = in_child([&] { return bench_spun_up({50, 0.33, "cosine", 40, 4}, cache_dir, knobs); });

    // Ratios within this one run (the machine is shared: compare only within a run).
    auto ratio = [&](const char* key, const char* a, const char* b, const char* field, bool inverse = false) {
        if (!out.contains(a) || !out.contains(b) || !out[a].contains(field) || !out[b].contains(field)) return;
        const double x = out[a][field].get<double>(), y = out[b][field].get<double>();
        out["ratios"][key] = inverse ? y / x : x / y;
    };
    ratio("forced_over_reference_cpu_per_event", "forced", "reference", "cpu_s_per_event");
    ratio("large_over_reference_events_per_cpu_s", "large", "reference", "cpu_s_per_event", true);
    ratio("uniform_over_reference_cpu_per_event", "uniform", "reference", "cpu_s_per_event");
    ratio("flowing_over_reference_cpu_per_event", "flowing", "reference", "cpu_s_per_event");
    ratio("settled_large_over_reference_events_per_cpu_s", "settled_large", "reference", "cpu_s_per_event", true);
    ratio("flowing_large_over_reference_events_per_cpu_s", "flowing_large", "reference", "cpu_s_per_event", true);
    ratio("flowing_large_over_settled_large_cpu_per_event", "flowing_large", "settled_large", "cpu_s_per_event");
    std::puts(out.dump(1).c_str());
    return 0;
}

}  // namespace wetsweep::app
