#include "orchestrator/run/run_contract.hpp"
#include "orchestrator/util/files.hpp"

#include <spdlog/spdlog.h>
#include <sys/resource.h>

#include <charconv>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "engine/init.hpp"
#include "orchestrator/run/result_json.hpp"
#include "orchestrator/spec/scene_json.hpp"

namespace wetsweep {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

// ---- files ----------------------------------------------------------------------------------

double process_cpu_seconds() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

// ---- the command line -----------------------------------------------------------------------

// Shortest decimal that reads back as x.
std::string number_text(double x) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, x);
    return std::string(buf, r.ptr);
}

double parse_number(const std::string& name, const std::string& text) {
    double x = 0;
    const auto r = std::from_chars(text.data(), text.data() + text.size(), x);
    if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(x))
        throw RunInputError(name + " needs a number, got '" + text + "'");
    return x;
}

std::uint64_t parse_count(const std::string& name, const std::string& text) {
    std::uint64_t n = 0;
    const auto r = std::from_chars(text.data(), text.data() + text.size(), n);
    if (r.ec != std::errc() || r.ptr != text.data() + text.size())
        throw RunInputError(name + " needs a non-negative integer, got '" + text + "'");
    return n;
}

// ---- the run loop ---------------------------------------------------------------------------

void save_checkpoint(const Engine& e, const std::string& path, const std::string& identity) {
    std::ostringstream buf;
    e.save(buf, identity);
    if (!write_atomically(path, buf.str())) throw std::runtime_error("cannot write checkpoint " + path);
}

Scene load_scene(const RunInput& in) {
    std::string text;
    if (!read_file(in.scene_path, text)) throw RunInputError("cannot read scene file " + in.scene_path);
    const SceneParse parsed = parse_scene_text(text);
    if (!parsed.errors.empty()) {  // one line per error once the caller puts "error: " before it
        std::string msg;
        for (const FieldError& e : parsed.errors)
            msg += (msg.empty() ? "" : "\nerror: ") + std::string("scene field '") + e.field + "': " + e.reason;
        throw RunInputError(msg);
    }
    Scene scene = parsed.scene;
    if (in.t_max > 0) scene.t_max = in.t_max;
    return scene;
}

// What a checkpoint must match to be resumed: the scene without t_max, so that a run can be
// continued further than it was first meant to.
std::string checkpoint_identity(const Scene& scene) {
    json identity = scene_to_json(scene);
    identity.erase("t_max");
    return identity.dump();
}

Engine resume_engine(const RunInput& in, const std::string& identity) {
    std::ifstream file(in.resume_path, std::ios::binary);
    if (!file) throw RunInputError("cannot read checkpoint " + in.resume_path);
    std::string saved;
    Engine engine = Engine::load(file, &saved);
    if (saved != identity) throw RunInputError("checkpoint " + in.resume_path + " belongs to another scene");
    spdlog::info("resumed from {} at t = {}", in.resume_path, engine.time());
    return engine;
}

Engine start_engine(const RunInput& in, const Scene& scene) {
    const auto wall0 = Clock::now();
    const InitialState st = initial_state(scene);
    EngineConfig cfg = config_for(scene);
    cfg.check_every = in.check_every;
    Engine engine(cfg, st.pos, st.vel);
    spdlog::info("N = {}, box {} x {} x {}, F = {}, start ready in {:.2f} s", scene.N, scene.L, scene.aspect * scene.L,
                 scene.H, scene.F, std::chrono::duration<double>(Clock::now() - wall0).count());
    return engine;
}

struct LoopEnd {
    bool stopped_early = false;  // the criterion asked to stop
    double wall_s = 0;
    std::uint64_t events = 0;    // physical events of this attempt
};

// Runs to scene.t_max (or until the criterion has decided), checkpointing on the way.
LoopEnd run_loop(Engine& engine, const Scene& scene, const RunInput& in, const std::string& identity,
                 std::optional<ArrestCriterion>& criterion) {
    bool decided = false;
    if (criterion)
        for (const Sample& s : engine.series()) decided = decided || criterion->observe(s);
    const std::uint64_t events0 = engine.counters().physical();
    const auto t0 = Clock::now();
    auto last_ckpt = t0, last_log = t0;
    Engine::Stop stop = Engine::Stop::Requested;
    if (!decided) stop = engine.run(scene.t_max, [&](const Engine& e) {
        const auto now = Clock::now();
        if (!in.checkpoint_path.empty() &&
            std::chrono::duration<double>(now - last_ckpt).count() >= in.checkpoint_every_s) {
            save_checkpoint(e, in.checkpoint_path, identity);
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
    LoopEnd end;
    end.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
    end.stopped_early = criterion && stop == Engine::Stop::Requested;
    end.events = engine.counters().physical() - events0;
    return end;
}

json result_document(const Engine& engine, const Scene& scene, const RunInput& in, const LoopEnd& end,
                     std::optional<ArrestCriterion>& criterion, double resumed_from_t) {
    json result = result_json(engine, scene, end.stopped_early ? "decided" : "t_max");
    result["format_version"] = kResultFormatVersion;
    result["run"] = {{"judge", in.judge}, {"early_stop", in.criterion.early_stop}, {"t_max", scene.t_max}};
    if (criterion) {
        const Verdict v = end.stopped_early ? criterion->verdict() : criterion->finish(engine.time());
        result["verdict"] = {{"outcome", to_string(v.outcome)}, {"t_decided", v.t_decided}, {"reason", v.reason}};
        // The rho rule's second opinion (orchestrator/measure/outcome.hpp), closed where the run ended.
        const Verdict w = criterion->second_opinion(engine.time());
        result["verdict_rho"] = {{"outcome", to_string(w.outcome)}, {"t_decided", w.t_decided}, {"reason", w.reason}};
    }
    result["perf"] = {{"wall_s", end.wall_s},
                      {"events", end.events},
                      {"events_per_s", end.wall_s > 0 ? end.events / end.wall_s : 0.0},
                      {"cpu_s", process_cpu_seconds()}};
    // Where this attempt began: perf holds all that differs between attempts of one run.
    if (resumed_from_t >= 0) result["perf"]["resumed_from_t"] = resumed_from_t;
    return result;
}

// ---- reading result.json --------------------------------------------------------------------

int result_version(const json& j, const std::string& dir) {
    if (!j.contains("format_version")) return 1;  // wetsweep 0.1 wrote none
    const json& v = j["format_version"];
    if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > kResultFormatVersion)
        throw std::runtime_error("result.json in " + dir + " has format_version " + v.dump() + ": this wetsweep (" +
                                 WETSWEEP_VERSION + ") reads versions 1 to " + std::to_string(kResultFormatVersion));
    return v.get<int>();
}

// The columns of a result's series kept with the run in the store beside t, E_x, E_y and E_z:
// what the page plots and every column a criterion reads.
constexpr const char* kJudgedColumns[] = {"P_y",  "E_y_star",   "c1",      "ceiling_hits", "kinetic",   "potential",
                                          "work", "dissipated", "bridges", "ruptures",     "collisions"};

std::string summary_of(const json& j) {
    const json& s = j.at("series");
    json summary = {{"ledger", j.at("ledger")},
                    {"counters", j.at("counters")},
                    {"C_f", j.at("profiles").at("C_f")},
                    {"profile", {{"x", j.at("profiles").at("x")}, {"v_y", j.at("profiles").at("v_y")}}},
                    {"floor_force", j.at("floor_force")}};
    if (j.contains("ceiling")) summary["ceiling"] = j.at("ceiling");
    const std::size_t n = s.at("t").size();
    if (n > 0)
        summary["last_sample"] = {{"t", s["t"][n - 1]},     {"E_x", s["E_x"][n - 1]}, {"E_y", s["E_y"][n - 1]},
                                  {"E_z", s["E_z"][n - 1]}, {"bridges", s["bridges"][n - 1]}};
    return summary.dump();
}

}  // namespace

// ---- the command line -----------------------------------------------------------------------

std::vector<std::string> run_arguments(const RunInput& in) {
    std::vector<std::string> a = {in.scene_path, "--out", in.out_path};
    if (in.judge) a.push_back("--judge");
    if (!in.criterion.early_stop) a.push_back("--no-early-stop");
    if (!in.checkpoint_path.empty())
        a.insert(a.end(), {"--checkpoint", in.checkpoint_path, "--checkpoint-every", number_text(in.checkpoint_every_s)});
    if (!in.resume_path.empty()) a.insert(a.end(), {"--resume", in.resume_path});
    if (in.t_max > 0) a.insert(a.end(), {"--t-max", number_text(in.t_max)});
    if (in.check_every > 0) a.insert(a.end(), {"--check-every", std::to_string(in.check_every)});
    return a;
}

RunInput parse_run_arguments(const std::vector<std::string>& args) {
    RunInput in;
    bool every_given = false;
    for (std::size_t a = 0; a < args.size(); ++a) {
        const std::string& arg = args[a];
        auto value = [&]() -> const std::string& {
            if (a + 1 >= args.size()) throw RunInputError(arg + " needs a value");
            return args[++a];
        };
        if (arg == "--out") in.out_path = value();
        else if (arg == "--checkpoint") in.checkpoint_path = value();
        else if (arg == "--checkpoint-every") {
            in.checkpoint_every_s = parse_number(arg, value());
            every_given = true;
        } else if (arg == "--resume") in.resume_path = value();
        else if (arg == "--t-max") {
            in.t_max = parse_number(arg, value());
            if (!(in.t_max > 0)) throw RunInputError("--t-max must be > 0");
        } else if (arg == "--judge") in.judge = true;
        else if (arg == "--no-early-stop") in.criterion.early_stop = false;
        else if (arg == "--check-every") in.check_every = parse_count(arg, value());
        else if (!arg.empty() && arg[0] == '-') throw RunInputError("unknown option " + arg);
        else if (in.scene_path.empty()) in.scene_path = arg;
        else throw RunInputError("unexpected argument " + arg);
    }
    if (in.scene_path.empty() || in.out_path.empty())
        throw RunInputError(in.scene_path.empty() ? "no SCENE.json given" : "--out RESULT.json is required");
    if (!every_given || !(in.checkpoint_every_s > 0)) in.checkpoint_every_s = 60;
    return in;
}

RunInput job_run_input(bool resume, double t_max, double checkpoint_every_s, bool early_stop) {
    RunInput in;
    in.scene_path = "scene.json";
    in.out_path = "result.json";
    in.checkpoint_path = "checkpoint.bin";
    in.checkpoint_every_s = checkpoint_every_s;
    if (resume) in.resume_path = in.checkpoint_path;
    in.t_max = t_max;
    in.judge = true;
    in.criterion.early_stop = early_stop;
    return in;
}

std::vector<std::string> job_command_line(const std::string& wetsweep_binary, const RunInput& in) {
    std::vector<std::string> argv = {wetsweep_binary, "run"};
    for (std::string& a : run_arguments(in)) argv.push_back(std::move(a));
    return argv;
}

// ---- the run loop ---------------------------------------------------------------------------

void run_to_result(const RunInput& in) {
    const Scene scene = load_scene(in);
    const std::string identity = checkpoint_identity(scene);
    const bool resume = !in.resume_path.empty();
    Engine engine = resume ? resume_engine(in, identity) : start_engine(in, scene);
    const double resumed_from_t = resume ? engine.time() : -1.0;
    std::optional<ArrestCriterion> criterion;
    if (in.judge) criterion.emplace(scene, in.criterion);
    const LoopEnd end = run_loop(engine, scene, in, identity, criterion);
    // The last checkpoint is kept: an undecided run can be continued from it to a longer horizon.
    if (!in.checkpoint_path.empty()) save_checkpoint(engine, in.checkpoint_path, identity);
    const json result = result_document(engine, scene, in, end, criterion, resumed_from_t);
    if (!write_atomically(in.out_path, result.dump(1) + "\n")) throw std::runtime_error("cannot write " + in.out_path);
    // The drift relative to the initial energy, as the result's ledger and the tests state it: the
    // absolute figure grows with N and the hot start's energy and reads as lost precision.
    const Ledger& ledger = engine.ledger();
    spdlog::info("done: t = {}, {} events in {:.2f} s ({:.3g} events/s), energy drift {:.2e} of the initial energy",
                 engine.time(), end.events, end.wall_s, end.wall_s > 0 ? end.events / end.wall_s : 0.0,
                 ledger.initial != 0 ? ledger.drift / ledger.initial : ledger.drift);
}

// ---- reading result.json --------------------------------------------------------------------

RunResult read_run_result(const std::string& dir) {
    std::ifstream in(dir + "/result.json");
    if (!in) throw std::runtime_error("no result.json in " + dir);
    json j;
    try {
        j = json::parse(in);
    } catch (const json::exception& e) {
        throw std::runtime_error("result.json in " + dir + " is unreadable: " + e.what());
    }
    if (!j.is_object()) throw std::runtime_error("result.json in " + dir + " is not a JSON object");
    result_version(j, dir);  // versions 1 and 2 hold the same fields read below
    if (!j.contains("verdict")) throw std::runtime_error("result.json in " + dir + " has no verdict");
    RunResult r;
    try {
        const json& v = j.at("verdict");
        const std::optional<Outcome> o = parse_outcome(v.at("outcome").get<std::string>(), "verdict.outcome");
        if (!o) throw StateError("verdict.outcome is empty");
        r.outcome = *o;
        r.verdict = v.at("reason").get<std::string>();
        r.t_decided = v.at("t_decided").get<double>();
        if (j.contains("verdict_rho")) {  // the second opinion (results written before it have none)
            const json& w = j.at("verdict_rho");
            r.outcome_rho = parse_outcome(w.at("outcome").get<std::string>(), "verdict_rho.outcome");
            r.verdict_rho = w.at("reason").get<std::string>();
            r.t_decided_rho = w.at("t_decided").get<double>();
        }
        r.stop_reason = j.at("stop_reason").get<std::string>();
        r.t_end = j.at("t_end").get<double>();
        r.events = j.at("counters").at("physical_events").get<std::uint64_t>();
        r.cpu_s = j.at("perf").value("cpu_s", 0.0);
        r.wall_s = j.at("perf").value("wall_s", 0.0);
        if (j.contains("run") && j["run"].is_object() && j["run"].contains("t_max") && j["run"]["t_max"].is_number())
            r.horizon = j["run"]["t_max"].get<double>();  // version 2: the horizon it ran to
        const json& s = j.at("series");
        json stored{{"t", s.at("t")}, {"E_x", s.at("E_x")}, {"E_y", s.at("E_y")}, {"E_z", s.at("E_z")}};
        // With the counters and the ledger, a stored run can be judged again by a later rule
        // (samples_of_series, `wetsweep judge --db`); the wall forces are left in result.json.
        for (const char* c : kJudgedColumns)
            if (s.contains(c)) stored[c] = s.at(c);
        r.series_json = stored.dump();
        r.summary_json = summary_of(j);
    } catch (const json::exception& e) {
        throw std::runtime_error("result.json in " + dir + " is incomplete: " + e.what());
    }
    return r;
}

namespace {
template <class T>
void column(const json& s, const char* name, std::vector<Sample>& out, T Sample::*field) {
    if (!s.contains(name) || !s[name].is_array()) throw std::runtime_error(std::string("series has no column ") + name);
    const json& a = s[name];
    if (a.size() != out.size())
        throw std::runtime_error(std::string("series column ") + name + " has " + std::to_string(a.size()) +
                                 " values, t has " + std::to_string(out.size()));
    for (std::size_t i = 0; i < out.size(); ++i) out[i].*field = a[i].get<T>();
}

std::vector<Sample> samples_of(const json& s) {
    if (!s.is_object() || !s.contains("t") || !s["t"].is_array()) throw std::runtime_error("series has no column t");
    std::vector<Sample> out(s["t"].size(), Sample{});
    column(s, "t", out, &Sample::t);
    column(s, "E_x", out, &Sample::E_x);
    column(s, "E_y", out, &Sample::E_y);
    column(s, "E_z", out, &Sample::E_z);
    column(s, "P_y", out, &Sample::P_y);
    column(s, "E_y_star", out, &Sample::E_y_star);
    column(s, "c1", out, &Sample::c1);
    column(s, "kinetic", out, &Sample::kinetic);
    column(s, "potential", out, &Sample::potential);
    column(s, "work", out, &Sample::work);
    column(s, "dissipated", out, &Sample::dissipated);
    column(s, "bridges", out, &Sample::bridges);
    column(s, "ruptures", out, &Sample::ruptures);
    column(s, "collisions", out, &Sample::collisions);
    if (s.contains("ceiling_hits")) column(s, "ceiling_hits", out, &Sample::ceiling_hits);
    return out;
}

Verdict verdict_of(const json& v) {
    Verdict out;
    const std::optional<Outcome> o = parse_outcome(v.at("outcome").get<std::string>(), "outcome");
    out.outcome = o ? *o : Outcome::Undecided;
    out.t_decided = v.at("t_decided").get<double>();
    out.reason = v.at("reason").get<std::string>();
    return out;
}
}  // namespace

std::vector<Sample> samples_of_series(const std::string& series_json) {
    try {
        return samples_of(json::parse(series_json));
    } catch (const json::exception& e) {
        throw std::runtime_error(std::string("series: ") + e.what());
    }
}

RecordedRun read_recorded_run(const std::string& path) {
    std::string text;
    if (!read_file(path, text)) throw std::runtime_error(path + ": cannot be read");
    RecordedRun r;
    try {
        const json j = json::parse(text);
        result_version(j, path);
        json scene = j.at("scene");
        scene.erase("N");  // the scene as run carries the N derived from h; the parser derives it again
        const SceneParse sp = parse_scene(scene);
        if (!sp.errors.empty()) throw std::runtime_error("its scene is invalid: " + format_errors(sp.errors));
        r.scene = sp.scene;
        r.samples = samples_of(j.at("series"));
        if (j.contains("verdict")) {
            r.judged = true;
            r.verdict = verdict_of(j.at("verdict"));
        }
        if (j.contains("verdict_rho")) {
            r.has_rho = true;
            r.verdict_rho = verdict_of(j.at("verdict_rho"));
        }
        if (j.contains("run") && j["run"].is_object()) r.early_stop = j["run"].value("early_stop", true);
    } catch (const json::exception& e) {
        throw std::runtime_error(path + ": " + e.what());
    } catch (const std::exception& e) {
        throw std::runtime_error(path + ": " + e.what());
    }
    return r;
}

double read_result_cpu_s(const std::string& path) {
    std::string text;
    if (!read_file(path, text)) return 0;
    try {
        const json j = json::parse(text);
        if (j.is_object() && j.contains("perf") && j["perf"].is_object() && j["perf"].contains("cpu_s") &&
            j["perf"]["cpu_s"].is_number())
            return j["perf"]["cpu_s"].get<double>();
    } catch (const std::exception&) {
    }
    return 0;
}

}  // namespace wetsweep
