// `wetsweep serve`: the resumable daemon. One process holds the database (a lock file beside
// it keeps a second daemon off the same store), runs the scheduler in its main thread and the
// HTTP API on a bounded pool of threads of its own.
#include <fcntl.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

#include "app/commands.hpp"
#include "app/self_executable.hpp"
#include "app/usage.hpp"
#include "orchestrator/daemon/daemon.hpp"
#include "orchestrator/executors/local_executor.hpp"
#include "orchestrator/executors/slurm_executor.hpp"
#include "orchestrator/store/store.hpp"
#include "server/api.hpp"

namespace wetsweep::app {

namespace {
volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::string absolute(const std::string& p) {
    if (!p.empty() && p[0] == '/') return p;
    char buf[PATH_MAX] = {};
    return std::string(getcwd(buf, sizeof buf) ? buf : ".") + "/" + p;
}

int parse_int(const std::string& name, const std::string& v, int lo, int hi) {
    std::size_t used = 0;
    long x = 0;
    try {
        x = std::stol(v, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used != v.size() || x < lo || x > hi)
        throw std::invalid_argument(name + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                    "], got '" + v + "'");
    return static_cast<int>(x);
}

// The page served at /: the installed one beside the binary (BIN/../share/wetsweep/web, where
// `cmake --install` and the .deb put it) when there is one, else the source tree's web/dist.
std::string default_web_dir() {
    const std::string exe = self_executable();
    const std::string installed = exe.substr(0, exe.rfind('/') + 1) + WETSWEEP_WEB_DIR_FROM_BIN;
    if (!exe.empty() && access((installed + "/index.html").c_str(), R_OK) == 0) return installed;
    return WETSWEEP_WEB_DIR;
}

double parse_seconds(const std::string& name, const std::string& v) {
    std::size_t used = 0;
    double x = -1;
    try {
        x = std::stod(v, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used != v.size() || !(x >= 0) || x > 1e9)
        throw std::invalid_argument(name + " must be a number of seconds >= 0, got '" + v + "'");
    return x;
}
}  // namespace

int serve_command(int argc, char** argv) {
    std::string db = "wetsweep.db", executor = "local", partition, web_dir = default_web_dir();
    ApiOptions api;
    int workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    int max_jobs = 100;
    double ckpt_every = 30, poll_s = 5;
    DaemonOptions dopt;
    if (const char* t = std::getenv("WETSWEEP_TOKEN")) api.token = t;
    try {
        for (int a = 1; a < argc; ++a) {
            const std::string arg = argv[a];
            auto value = [&]() -> std::string {
                if (a + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
                return argv[++a];
            };
            if (arg == "--db") db = value();
            else if (arg == "--workers") workers = parse_int(arg, value(), 1, 1024);
            else if (arg == "--port") api.port = parse_int(arg, value(), 0, 65535);
            else if (arg == "--host") api.host = value();
            else if (arg == "--token") api.token = value();
            else if (arg == "--web") web_dir = value();
            else if (arg == "--executor") executor = value();
            else if (arg == "--partition") partition = value();
            else if (arg == "--max-jobs") max_jobs = parse_int(arg, value(), 1, 100000);
            else if (arg == "--poll-interval") poll_s = parse_seconds(arg, value());
            else if (arg == "--max-failures") dopt.max_failures = parse_int(arg, value(), 1, 100);
            else if (arg == "--run-timeout") dopt.run_timeout_s = parse_seconds(arg, value());
            else if (arg == "--checkpoint-every") ckpt_every = parse_seconds(arg, value());
            else if (arg == "--keep-checkpoints") {
                const std::string v = value();
                if (!parse_keep_checkpoints(v, dopt.keep_checkpoints))
                    throw std::invalid_argument("--keep-checkpoints must be undecided, all or none, got '" + v + "'");
            }
            else if (arg == "--import-payload-limit")
                api.import_payload_limit = static_cast<std::size_t>(parse_int(arg, value(), 1, 512)) << 20;
            else if (arg == "--max-points") api.limits.max_points = static_cast<std::size_t>(parse_int(arg, value(), 1, 1000000));
            else throw std::invalid_argument((arg.empty() || arg[0] != '-' ? "unexpected argument " : "unknown option ") + arg);
        }
        if (executor != "local" && executor != "slurm")
            throw std::invalid_argument("--executor must be local or slurm, got '" + executor + "'");
        if (!(ckpt_every > 0)) throw std::invalid_argument("--checkpoint-every must be > 0");
    } catch (const std::exception& e) {
        return usage_error("serve", e.what());
    }
    db = absolute(db);

    // SIGTERM (systemctl stop) and SIGINT end the scheduler's loop, also when they come while
    // the store is opened and recovered: the stop below is then the same clean one.
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    signal(SIGPIPE, SIG_IGN);

    // One daemon per store: the lock is released by the kernel however this process ends.
    const std::string lock_path = db + ".lock";
    const int lock_fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (lock_fd < 0 || flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
        std::fprintf(stderr, "error: another wetsweep daemon is using %s (lock %s)\n", db.c_str(), lock_path.c_str());
        return 1;
    }
    try {
        Store store(db);
        std::unique_ptr<Executor> exec;
        const std::string bin = self_executable();
        if (executor == "local") {
            exec = std::make_unique<LocalExecutor>(LocalExecutorOptions{bin, workers, ckpt_every});
        } else {
            SlurmExecutorOptions so;
            so.wetsweep = bin;
            so.partition = partition;
            so.max_jobs = max_jobs;
            so.poll_interval_s = poll_s;
            so.checkpoint_every_s = ckpt_every;
            so.name_prefix = slurm_job_prefix(db);
            exec = std::make_unique<SlurmExecutor>(so);
        }
        Daemon daemon(store, *exec, dopt);
        daemon.recover();
        store.log("daemon_started", executor + " executor, " + std::to_string(exec->capacity()) + " workers");

        api.db_path = db;
        api.web_dir = web_dir;
        ApiServer server(api, [&daemon, executor] {
            DaemonGauges g;
            g.workers = daemon.stats().workers;
            g.workers_busy = daemon.stats().busy;
            g.queue_depth = daemon.stats().queued;
            g.executor = executor;
            return g;
        });
        server.start();
        spdlog::info("wetsweep {} serving {} on http://{}:{} ({} executor, {} workers)", WETSWEEP_VERSION, db, api.host,
                     server.port(), executor, exec->capacity());
        spdlog::info("web page from {}", web_dir);

        while (!g_stop) {
            bool changed = false;
            try {
                changed = daemon.tick();
            } catch (const std::exception& e) {  // e.g. the disk is full: keep serving, try again
                spdlog::error("scheduler: {}", e.what());
                std::this_thread::sleep_for(std::chrono::seconds(2));
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(changed ? 20 : 200));
        }
        spdlog::info(executor == "local"
                         ? "stopping: runs in flight will be resumed from their checkpoints at the next start"
                         : "stopping: the jobs in the cluster's queue go on and are adopted at the next start");
        server.stop();
        // A local child is killed and reaped here (its last checkpoint is whole: checkpoints
        // are written to a file and renamed), its run queued again with the CPU it used, to be
        // resumed at the next start. A cluster's jobs go on, their runs recorded as running.
        const int in_flight = daemon.stats().busy;
        const int stopped = daemon.stop();
        exec.reset();
        store.log("daemon_stopped", "signal; " + std::to_string(in_flight) + " runs in flight, " +
                                        std::to_string(stopped) + " of them stopped and queued again");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
    return 0;
}

}  // namespace wetsweep::app
