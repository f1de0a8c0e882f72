// Load benchmark of the HTTP API: N client threads issue GET /api/studies/{id} on kept-alive
// loopback connections for a fixed time and report requests/s, p50/p99 latency and errors as
// one line of JSON on stdout. Exit code 0 without errors, 1 with errors, 2 for bad arguments.
//
//   api_load_bench [--seconds S] [--threads N] [--server-threads T] [--fill R] [--cache-s C]
//                  [--busy-runs K --wetsweep PATH]     K busy `wetsweep run` children meanwhile
//                  [--port P --study ID [--token T]]   an already running server on 127.0.0.1:P
//
// Without --port it starts its own ApiServer (port 0) on a temporary database holding one
// submitted study of 20 points; --fill R gives each point R finished runs (with a series of
// 200 samples), so the study's progress is counted over 20 R runs; --cache-s sets the server's
// ApiOptions::cache_s (default 1 s; 0 measures every request against the database). Loopback only; bounded: S <= 600, N <= 64, K <= 16, the children are killed
// at the end. Its ctest entry (label "bench") runs 3 s and asserts no errors, never a speed.
#include <httplib.h>  // Debian's build options come from pkg-config (PkgConfig::HTTPLIB)

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "orchestrator/store/store.hpp"
#include "server/api.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* kSpec = R"({"name": "load-bench",
  "grid": {"L": [6, 8], "h": {"from": 2, "to": 5, "steps": 10}, "E_cb": 0.375, "s_cb": 0.0625},
  "protocol": {"t_max": 60, "tolerance": 0.1, "seed": 7}})";

// A scene that keeps a core busy for much longer than any benchmark.
const char* kBusyScene = R"({"L": 12, "h": 5, "F": 1.5, "t_max": 1000000, "seed": 3})";

struct Args {
    double seconds = 10;
    int threads = 4, server_threads = 8, busy_runs = 0, port = 0, fill = 0;
    long long study = 0;
    double cache_s = 1;
    std::string wetsweep, token;
};

bool parse_args(int argc, char** argv, Args& a) {
    for (int i = 1; i < argc; ++i) {
        const std::string k = argv[i];
        if (i + 1 >= argc) {
            std::fprintf(stderr, "error: %s needs a value\n", k.c_str());
            return false;
        }
        const std::string v = argv[++i];
        try {
            if (k == "--seconds") a.seconds = std::stod(v);
            else if (k == "--threads") a.threads = std::stoi(v);
            else if (k == "--server-threads") a.server_threads = std::stoi(v);
            else if (k == "--busy-runs") a.busy_runs = std::stoi(v);
            else if (k == "--fill") a.fill = std::stoi(v);
            else if (k == "--cache-s") a.cache_s = std::stod(v);
            else if (k == "--wetsweep") a.wetsweep = v;
            else if (k == "--port") a.port = std::stoi(v);
            else if (k == "--study") a.study = std::stoll(v);
            else if (k == "--token") a.token = v;
            else {
                std::fprintf(stderr, "error: unknown option %s\n", k.c_str());
                return false;
            }
        } catch (const std::exception&) {
            std::fprintf(stderr, "error: %s: bad value '%s'\n", k.c_str(), v.c_str());
            return false;
        }
    }
    if (!(a.seconds > 0 && a.seconds <= 600) || a.threads < 1 || a.threads > 64 || a.server_threads < 1 ||
        a.server_threads > 256 || a.busy_runs < 0 || a.busy_runs > 16 || a.port < 0 || a.port > 65535 || a.fill < 0 || a.fill > 1000 || !(a.cache_s >= 0 && a.cache_s <= 60)) {
        std::fprintf(stderr,
                     "error: need 0 < seconds <= 600, 1 <= threads <= 64, 0 <= busy-runs <= 16, 0 <= fill <= 1000, 0 <= cache-s <= 60\n");
        return false;
    }
    if (a.busy_runs > 0 && a.wetsweep.empty()) {
        std::fprintf(stderr, "error: --busy-runs needs --wetsweep PATH\n");
        return false;
    }
    if (a.port > 0 && a.study <= 0) {
        std::fprintf(stderr, "error: --port needs --study ID\n");
        return false;
    }
    return true;
}

// R finished runs per point of the study, as the daemon would record them.
void fill_study(const std::string& db, long long study, int runs_per_point) {
    wetsweep::Store s(db);
    json series = {{"t", json::array()}, {"E_x", json::array()}, {"E_y", json::array()}, {"E_z", json::array()}};
    for (int i = 0; i < 200; ++i) {
        series["t"].push_back(0.5 * i);
        for (const char* k : {"E_x", "E_y", "E_z"}) series[k].push_back(1000.0 / (1 + i));
    }
    const std::string series_text = series.dump();
    for (const wetsweep::PointRow& p : s.points(study)) {
        s.transaction([&] {
            for (int k = 0; k < runs_per_point; ++k) {
                wetsweep::RunRequest q;
                q.run_key = "bench-" + std::to_string(p.id) + "-" + std::to_string(k);
                q.F = 1 + 0.01 * k;
                q.seed = static_cast<std::uint64_t>(k + 1);
                q.scene_json = json{{"L", p.L}, {"h", p.h}, {"F", q.F}, {"seed", q.seed}}.dump();
                const std::int64_t id = s.add_runs(p.id, k / 2, {q}, "bench").at(0);
                s.mark_run_started(id, "0", "bench");
                wetsweep::RunResult x;
                x.outcome = k % 2 ? wetsweep::Outcome::Flowing : wetsweep::Outcome::Arrested;
                x.stop_reason = "decided";
                x.verdict = "bench";
                x.t_decided = x.t_end = 50;
                x.cpu_s = x.wall_s = 10;
                x.events = 1000000;
                x.host = "bench";
                x.summary_json = "{}";
                x.series_json = series_text;
                s.mark_run_done(id, x);
            }
        });
    }
}

double percentile(std::vector<double>& v, double q) {
    if (v.empty()) return 0;
    const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
}

}  // namespace

int main(int argc, char** argv) {
    Args a;
    if (!parse_args(argc, argv, a)) return 2;

    std::random_device rd;
    const fs::path dir = fs::temp_directory_path() / ("wetsweep-load-" + std::to_string(::getpid()) + "-" +
                                                      std::to_string(rd()));
    fs::create_directories(dir);
    int status = 0;
    std::vector<pid_t> children;
    try {
        std::unique_ptr<wetsweep::ApiServer> server;
        int port = a.port;
        long long study = a.study;
        if (port == 0) {
            wetsweep::ApiOptions o;
            o.db_path = (dir / "bench.db").string();
            o.port = 0;
            o.threads = a.server_threads;
            o.cache_s = a.cache_s;
            server = std::make_unique<wetsweep::ApiServer>(o, [] {
                wetsweep::DaemonGauges g;
                g.executor = "none";
                return g;
            });
            server->start();
            port = server->port();
            httplib::Client c("127.0.0.1", port);
            auto r = c.Post("/api/studies", kSpec, "application/json");
            if (!r || r->status != 201) {
                std::fprintf(stderr, "error: cannot submit the study: %s\n", r ? r->body.c_str() : "no answer");
                fs::remove_all(dir);
                return 1;
            }
            study = json::parse(r->body)["id"].get<long long>();
            if (a.fill > 0) fill_study(o.db_path, study, a.fill);
        }

        // Busy engine runs on the cores, as the daemon's workers would be.
        if (a.busy_runs > 0) {
            std::ofstream(dir / "busy.json") << kBusyScene;
            for (int k = 0; k < a.busy_runs; ++k) {
                const std::string scene = (dir / "busy.json").string(), out = (dir / ("busy" + std::to_string(k) + ".json")).string();
                std::vector<std::string> args = {a.wetsweep, "run", scene, "--out", out};
                std::vector<char*> cargs;
                for (auto& s : args) cargs.push_back(s.data());
                cargs.push_back(nullptr);
                posix_spawn_file_actions_t fa;
                posix_spawn_file_actions_init(&fa);
                posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
                pid_t pid = 0;
                if (posix_spawn(&pid, a.wetsweep.c_str(), &fa, nullptr, cargs.data(), environ) == 0)
                    children.push_back(pid);
                posix_spawn_file_actions_destroy(&fa);
            }
            if (static_cast<int>(children.size()) != a.busy_runs)
                throw std::runtime_error("cannot start " + a.wetsweep + " run");
            std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let them reach full speed
            for (pid_t p : children)
                if (waitpid(p, nullptr, WNOHANG) != 0) throw std::runtime_error("a busy run ended at once");
        }

        const std::string path = "/api/studies/" + std::to_string(study);
        std::atomic<bool> go{false}, stop{false};
        std::vector<std::vector<double>> lat(static_cast<std::size_t>(a.threads));
        std::vector<long long> errors(static_cast<std::size_t>(a.threads), 0);
        std::vector<std::string> first_error(static_cast<std::size_t>(a.threads));
        std::vector<std::thread> threads;
        for (int t = 0; t < a.threads; ++t) {
            threads.emplace_back([&, t] {
                httplib::Client c("127.0.0.1", port);
                c.set_keep_alive(true);
                c.set_read_timeout(10, 0);
                if (!a.token.empty()) c.set_bearer_token_auth(a.token.c_str());
                auto& mine = lat[static_cast<std::size_t>(t)];
                mine.reserve(1 << 16);
                while (!go) std::this_thread::yield();
                while (!stop && mine.size() < 10000000) {
                    const auto t0 = std::chrono::steady_clock::now();
                    auto r = c.Get(path.c_str());
                    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
                    mine.push_back(ms);
                    if (!r || r->status != 200) {
                        if (errors[static_cast<std::size_t>(t)]++ == 0)
                            first_error[static_cast<std::size_t>(t)] =
                                r ? "HTTP " + std::to_string(r->status) + ": " + r->body.substr(0, 200)
                                  : "no answer: " + httplib::to_string(r.error());
                    }
                }
            });
        }
        const auto t0 = std::chrono::steady_clock::now();
        go = true;
        std::this_thread::sleep_for(std::chrono::duration<double>(a.seconds));
        stop = true;
        for (auto& th : threads) th.join();
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

        std::vector<double> all;
        long long errs = 0;
        std::string why;
        for (std::size_t t = 0; t < lat.size(); ++t) {
            all.insert(all.end(), lat[t].begin(), lat[t].end());
            errs += errors[t];
            if (why.empty()) why = first_error[t];
        }
        const double n = static_cast<double>(all.size());
        double max_ms = all.empty() ? 0 : *std::max_element(all.begin(), all.end());
        const double p50 = percentile(all, 0.50), p99 = percentile(all, 0.99);
        json out = {{"route", "GET /api/studies/{id}"},
                    {"requests", all.size()},
                    {"seconds", elapsed},
                    {"rps", n / elapsed},
                    {"p50_ms", p50},
                    {"p99_ms", p99},
                    {"max_ms", max_ms},
                    {"errors", errs},
                    {"client_threads", a.threads},
                    {"server_threads", a.port ? json(nullptr) : json(a.server_threads)},
                    {"busy_runs", a.busy_runs},
                    {"runs_in_study", a.port ? json(nullptr) : json(20 * a.fill)},
                    {"cache_s", a.port ? json(nullptr) : json(a.cache_s)},
                    {"cores", std::thread::hardware_concurrency()}};
        if (!why.empty()) out["first_error"] = why;
        std::printf("%s\n", out.dump().c_str());
        status = errs == 0 && !all.empty() ? 0 : 1;
        if (server) server->stop();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        status = 1;
    }
    for (pid_t p : children) {
        ::kill(p, SIGTERM);
        ::waitpid(p, nullptr, 0);
    }
    std::error_code ec;
    fs::remove_all(dir, ec);
    return status;
}
