// `wetsweep run`: one engine run from a scene file to a result file, with periodic
// checkpoints and resumption.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "app/commands.hpp"
#include "app/result_json.hpp"
#include "orchestrator/scene_json.hpp"
#include "engine/init.hpp"
#include "orchestrator/outcome.hpp"

#include <sys/resource.h>

namespace wetsweep::app {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {
bool read_file(const std::string& path, std::string& text) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    std::ostringstream ss;
    ss << in.rdbuf();
    text = ss.str();
    return true;
}

// Writes through a temporary file and a rename, so a reader (or a kill) never sees half a file.
bool write_atomically(const std::string& path, const std::string& data) {
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) return false;
        out.write(data.data(), static_cast<std::streamsize>(data.size()));
        out.flush();
        if (!out) return false;
    }
    return std::rename(tmp.c_str(), path.c_str()) == 0;
}

double process_cpu_seconds() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

void save_checkpoint(const Engine& e, const std::string& path, const std::string& meta) {
    std::ostringstream buf;
    e.save(buf, meta);
    if (!write_atomically(path, buf.str())) throw std::runtime_error("cannot write checkpoint " + path);
}
}  // namespace

int run_command(int argc, char** argv) {
    std::string scene_path, out_path, ckpt_path, resume_path;
    double ckpt_every = 0;
    std::uint64_t check_every = 0;
    bool judge = false, early_stop = true;
    for (int a = 1; a < argc; ++a) {
        const std::string arg = argv[a];
        auto value = [&](const char* name) -> std::string {
            if (a + 1 >= argc) throw std::invalid_argument(std::string(name) + " needs a value");
            return argv[++a];
        };
        try {
            if (arg == "--out") out_path = value("--out");
            else if (arg == "--checkpoint") ckpt_path = value("--checkpoint");
            else if (arg == "--checkpoint-every") ckpt_every = std::stod(value("--checkpoint-every"));
            else if (arg == "--resume") resume_path = value("--resume");
            else if (arg == "--judge") judge = true;
            else if (arg == "--no-early-stop") early_stop = false;
            else if (arg == "--check-every") check_every = std::stoull(value("--check-every"));
            else if (!arg.empty() && arg[0] == '-') throw std::invalid_argument("unknown option " + arg);
            else if (scene_path.empty()) scene_path = arg;
            else throw std::invalid_argument("unexpected argument " + arg);
        } catch (const std::exception& ex) {
            std::fprintf(stderr, "error: %s\n", ex.what());
            return 2;
        }
    }
    if (scene_path.empty() || out_path.empty()) {
        std::fputs("error: usage: wetsweep run SCENE.json --out RESULT.json\n", stderr);
        return 2;
    }
    if (!ckpt_path.empty() && !(ckpt_every > 0)) ckpt_every = 60;
    std::string text;
    if (!read_file(scene_path, text)) {
        std::fprintf(stderr, "error: cannot read scene file %s\n", scene_path.c_str());
        return 2;
    }
    const SceneParse parsed = parse_scene_text(text);
    if (!parsed.errors.empty()) {
        std::fputs(format_errors(parsed.errors).c_str(), stderr);
        return 2;
    }
    const Scene& scene = parsed.scene;
    // What a checkpoint must match to be resumed: the scene without t_max, so that a run can
    // also be resumed to go on further than it was first meant to.
    json identity = scene_to_json(scene);
    identity.erase("t_max");
    const std::string meta = identity.dump();

    try {
        const auto wall0 = Clock::now();
        std::optional<Engine> engine;
        if (!resume_path.empty()) {
            std::ifstream in(resume_path, std::ios::binary);
            if (!in) {
                std::fprintf(stderr, "error: cannot read checkpoint %s\n", resume_path.c_str());
                return 2;
            }
            std::string saved;
            engine.emplace(Engine::load(in, &saved));
            if (saved != meta) {
                std::fprintf(stderr, "error: checkpoint %s belongs to another scene\n", resume_path.c_str());
                return 2;
            }
            spdlog::info("resumed from {} at t = {}", resume_path, engine->time());
        } else {
            const InitialState st = initial_state(scene);
            EngineConfig cfg = config_for(scene);
            cfg.check_every = check_every;
            engine.emplace(cfg, st.pos, st.vel);
            spdlog::info("N = {}, box {} x {} x {}, F = {}, start ready in {:.2f} s", scene.N, scene.L,
                         scene.aspect * scene.L, scene.H, scene.F,
                         std::chrono::duration<double>(Clock::now() - wall0).count());
        }
        // The arrest criterion (--judge) sees every sample from t = 0: after a resume it first
        // replays the samples the checkpoint holds, so a resumed run stops exactly where an
        // uninterrupted one would.
        std::optional<ArrestCriterion> criterion;
        bool decided = false;
        if (judge) {
            CriterionParams cp;
            cp.early_stop = early_stop;
            criterion.emplace(scene, cp);
            for (const Sample& s : engine->series()) decided = decided || criterion->observe(s);
        }
        const std::uint64_t events0 = engine->counters().physical();
        const auto t0 = Clock::now();
        auto last_ckpt = t0, last_log = t0;
        Engine::Stop stop = Engine::Stop::Requested;
        if (!decided) stop = engine->run(scene.t_max, [&](const Engine& e) {
            const auto now = Clock::now();
            if (!ckpt_path.empty() && std::chrono::duration<double>(now - last_ckpt).count() >= ckpt_every) {
                save_checkpoint(e, ckpt_path, meta);
                last_ckpt = now;
            }
            if (std::chrono::duration<double>(now - last_log).count() >= 5.0) {
                const Sample& s = e.series().back();
                spdlog::info("t = {:.1f} / {}  E_y/N = {:.4g}  bridges = {}  events = {}", s.t, scene.t_max,
                             s.E_y / scene.N, s.bridges, e.counters().physical());
                last_log = now;
            }
            return criterion ? criterion->observe(e.series().back()) : false;
        });
        const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
        if (!ckpt_path.empty()) save_checkpoint(*engine, ckpt_path, meta);
        const bool stopped_early = criterion && stop == Engine::Stop::Requested;
        json result = result_json(*engine, scene, stopped_early ? "decided" : "t_max");
        if (criterion) {
            const Verdict v = stopped_early ? criterion->verdict() : criterion->finish(engine->time());
            result["verdict"] = {{"outcome", to_string(v.outcome)}, {"t_decided", v.t_decided}, {"reason", v.reason}};
            // The rho rule's second opinion (orchestrator/outcome.hpp), closed where the run ended.
            const Verdict w = criterion->second_opinion(engine->time());
            result["verdict_rho"] = {{"outcome", to_string(w.outcome)}, {"t_decided", w.t_decided}, {"reason", w.reason}};
        }
        const std::uint64_t events = engine->counters().physical() - events0;
        result["perf"] = {{"wall_s", wall},
                          {"events", events},
                          {"events_per_s", wall > 0 ? events / wall : 0.0},
                          {"cpu_s", process_cpu_seconds()}};
        if (!write_atomically(out_path, result.dump(1) + "\n")) {
            std::fprintf(stderr, "error: cannot write %s\n", out_path.c_str());
            return 1;
        }
        spdlog::info("done: t = {}, {} events in {:.2f} s ({:.3g} events/s), energy drift {:.2e}", engine->time(),
                     events, wall, wall > 0 ? events / wall : 0.0, engine->ledger().drift);
    } catch (const std::exception& ex) {
        std::fprintf(stderr, "error: %s\n", ex.what());
        return 1;
    }
    return 0;
}

}  // namespace wetsweep::app
