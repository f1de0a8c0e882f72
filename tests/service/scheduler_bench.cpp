// Benchmark of the scheduler (issue 17, item 6): the daemon's own cost with many queued points.
// A temporary store gets S studies of 4 points (submitted straight into it); the Daemon runs its
// loop as `wetsweep serve` does (tick, then 20 ms after a change or 200 ms) with a fake executor
// of W workers, each fake job "running" for D seconds on a thread of its own (which writes a
// result.json as a child would); the HTTP API (ApiServer) serves the same store. Measured:
//   1. the first pass (every point proposed once),
//   2. the scheduler thread's CPU over T seconds of steady state (workers busy, jobs ending),
//   3. GET /api/studies?limit=50 walking every page by its cursor (p50/p99), and the whole list,
//   4. a new study (POST /api/studies, priority 2) until its first run starts, with a worker
//      freed at the moment of the submission (its turn is then the next free worker's).
// One line of JSON on stdout. Exit code 0, or 1 when something did not work (never a speed).
//
//   scheduler_bench [--studies S] [--points P] [--workers W] [--run-s D] [--seconds T] [--probes K]
// (P points per study, default 4; a study of many points has all its queued runs ordered on each
// pick: within a study the run queued first starts first.)
#include <httplib.h>  // Debian's build options come from pkg-config (PkgConfig::HTTPLIB)

#include <spdlog/spdlog.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "engine/init.hpp"
#include "orchestrator/daemon/daemon.hpp"
#include "orchestrator/executors/executor.hpp"
#include "orchestrator/run/result_json.hpp"
#include "orchestrator/spec/scene_json.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/store.hpp"
#include "server/api.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

double wall_now() {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}
double thread_cpu_s() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// A study of 4 points at L = 6 (h = 2, 3, 4, 5).
// points_per_study 4: h = 2 to 5 (the figures of docs/speed.md); any other number: h = 2 and
// that many values of E_cb (one large grid, as a single study of a fine sweep would be).
std::string spec_text(const std::string& name, int seed, int priority = 1, int points_per_study = 4) {
    const json grid = points_per_study == 4
                          ? json{{"L", 6}, {"h", {2, 3, 4, 5}}}
                          : json{{"L", 6}, {"h", 2}, {"E_cb", {{"from", 0.1}, {"to", 0.6}, {"steps", points_per_study}}}};
    return json{{"name", name},
                {"priority", priority},
                {"grid", grid},
                {"protocol", {{"t_max", 100}, {"tolerance", 0.05}, {"batch", 2}, {"seed", seed}, {"max_runs", 40}}}}
        .dump();
}

// Jobs that take run_s seconds of wall-clock time each, on a thread standing in for the child
// processes; poll() only collects what that thread finished. release_one() ends the oldest job
// now (a worker frees at a chosen moment).
class SlowExecutor : public wetsweep::Executor {
public:
    SlowExecutor(int capacity, double run_s, std::string result_template)
        : capacity_(capacity), run_s_(run_s), template_(json::parse(result_template)), worker_([this] { work(); }) {}
    ~SlowExecutor() override {
        {
            std::lock_guard<std::mutex> l(mu_);
            stop_ = true;
        }
        cv_.notify_all();
        worker_.join();
    }
    int capacity() const override { return capacity_; }
    void start(const wetsweep::Job& job) override {
        std::lock_guard<std::mutex> l(mu_);
        running_.push_back({job, Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(run_s_))});
        cv_.notify_all();
    }
    std::vector<wetsweep::Finished> poll() override {
        std::lock_guard<std::mutex> l(mu_);
        std::vector<wetsweep::Finished> out(finished_.begin(), finished_.end());
        finished_.clear();
        return out;
    }
    void cancel(std::int64_t run_id) override {
        std::lock_guard<std::mutex> l(mu_);
        for (auto& r : running_)
            if (r.job.run_id == run_id) r.cancel = true, r.due = Clock::now();
        cv_.notify_all();
    }
    std::vector<std::int64_t> adopt(const std::vector<wetsweep::Job>&) override { return {}; }
    void release_one() {
        std::lock_guard<std::mutex> l(mu_);
        if (!running_.empty()) running_.front().due = Clock::now();
        cv_.notify_all();
    }

private:
    struct Running {
        wetsweep::Job job;
        Clock::time_point due;
        bool cancel = false;
    };
    void work() {
        std::unique_lock<std::mutex> l(mu_);
        while (!stop_) {
            auto due = std::min_element(running_.begin(), running_.end(),
                                        [](const Running& a, const Running& b) { return a.due < b.due; });
            if (due == running_.end()) {
                cv_.wait(l);
                continue;
            }
            if (Clock::now() < due->due) {
                cv_.wait_until(l, due->due);
                continue;
            }
            const Running r = *due;
            running_.erase(due);
            if (r.cancel) {
                finished_.push_back({r.job.run_id, wetsweep::JobEnd::Canceled, "canceled", 0, "bench"});
                continue;
            }
            l.unlock();
            write_result(r.job.dir);
            l.lock();
            finished_.push_back({r.job.run_id, wetsweep::JobEnd::Succeeded, "exit code 0", 0.5, "bench"});
        }
    }
    // The child's result.json: flowing above F = 0.45 h (a sharp synthetic threshold).
    void write_result(const std::string& dir) {
        const json scene = json::parse(slurp(dir + "/scene.json"));
        const double F = scene.at("F").get<double>(), h = scene.at("h").get<double>();
        json r = template_;
        r["verdict"] = {{"outcome", F > 0.45 * h ? "flowing" : "arrested"}, {"t_decided", 20.0}, {"reason", "bench"}};
        r["perf"]["cpu_s"] = 0.5;
        std::ofstream(dir + "/result.json.tmp") << r.dump() << "\n";
        fs::rename(dir + "/result.json.tmp", dir + "/result.json");
    }
    int capacity_;
    double run_s_;
    json template_;
    std::mutex mu_;
    std::condition_variable cv_;
    std::vector<Running> running_;
    std::deque<wetsweep::Finished> finished_;
    bool stop_ = false;
    std::thread worker_;
};

double quantile(std::vector<double> v, double q) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
    using namespace wetsweep;
    int studies = 2500, workers = 2, probes = 5, points_per_study = 4;
    double run_s = 2, seconds = 30;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string k = argv[i], v = argv[i + 1];
        if (k == "--studies") studies = std::stoi(v);
        else if (k == "--points") points_per_study = std::stoi(v);
        else if (k == "--workers") workers = std::stoi(v);
        else if (k == "--run-s") run_s = std::stod(v);
        else if (k == "--seconds") seconds = std::stod(v);
        else if (k == "--probes") probes = std::stoi(v);
        else {
            std::fprintf(stderr, "usage: scheduler_bench [--studies S] [--points P] [--workers W] [--run-s D] [--seconds T] [--probes K]\n");
            return 2;
        }
    }
    spdlog::set_level(spdlog::level::warn);  // the daemon logs every run otherwise
    const fs::path dir = fs::temp_directory_path() / ("wetsweep-scheduler-bench-" + std::to_string(getpid()));
    fs::create_directories(dir);
    const std::string db = (dir / "db.sqlite").string();
    json out;
    int rc = 0;
    try {
        // A result.json of a real (tiny) scene: the fake children fill in their verdicts.
        const SceneParse sp = parse_scene_text(R"({"L": 6, "h": 2, "F": 1, "t_max": 100, "seed": 1})");
        if (!sp.errors.empty()) throw std::runtime_error("the bench's scene is refused");
        const Scene& s = sp.scene;
        const InitialState st = initial_state(s);
        const Engine e(config_for(s), st.pos, st.vel);
        const std::string tmpl = result_json(e, s, "decided").dump();

        Store store(db);
        auto t0 = Clock::now();
        for (int i = 0; i < studies; ++i) {
            const std::string text = spec_text("bench-" + std::to_string(i), i + 1, 1, points_per_study);
            const SpecParse sp = parse_spec_text(text);
            if (!sp.errors.empty()) throw std::runtime_error(format_spec_errors(sp.errors));
            store.insert_study(sp.spec, text);
        }
        out["studies"] = studies;
        out["points"] = studies * points_per_study;
        out["submit_s"] = std::chrono::duration<double>(Clock::now() - t0).count();

        SlowExecutor exec(workers, run_s, tmpl);
        Daemon daemon(store, exec);
        daemon.recover();
        ApiOptions api;
        api.db_path = db;
        api.port = 0;
        api.cache_s = 0;  // every answer computed from the database: the worst case
        ApiServer server(api, [] { return DaemonGauges{}; });
        server.start();

        // The scheduler's loop, as in app/serve_command.cpp, with its CPU time per phase.
        std::atomic<bool> stop{false};
        std::atomic<int> phase{0};
        std::atomic<double> first_pass_s{0};
        std::vector<double> phase_cpu(4, 0), phase_wall(4, 0);
        std::atomic<long> ticks{0};
        std::atomic<int> booked{-1};  // the last phase whose figures are in
        std::vector<double> steady_tick_ms;  // the ticks of phase 1
        std::thread loop([&] {
            int cur = 0;
            double cpu0 = thread_cpu_s();
            auto w0 = Clock::now();
            bool first = true;
            while (!stop) {
                const auto a = Clock::now();
                bool changed = false;
                try {
                    changed = daemon.tick();
                } catch (const std::exception& ex) {
                    std::fprintf(stderr, "scheduler: %s\n", ex.what());
                }
                if (cur == 1) steady_tick_ms.push_back(1e3 * std::chrono::duration<double>(Clock::now() - a).count());
                if (first) first_pass_s = std::chrono::duration<double>(Clock::now() - a).count(), first = false;
                ++ticks;
                std::this_thread::sleep_for(std::chrono::milliseconds(changed ? 20 : 200));
                if (phase != cur) {  // the phase changed: book the CPU time to the one that ended
                    phase_cpu[cur] = thread_cpu_s() - cpu0;
                    phase_wall[cur] = std::chrono::duration<double>(Clock::now() - w0).count();
                    cpu0 = thread_cpu_s();
                    w0 = Clock::now();
                    booked = cur;
                    cur = phase;
                }
            }
        });
        struct Joiner {  // the loop ends with main's scope, also on an error
            std::atomic<bool>& stop;
            std::thread& t;
            ~Joiner() {
                stop = true;
                if (t.joinable()) t.join();
            }
        } joiner{stop, loop};
        // Phase 0: until the first pass is over and both workers are busy.
        while (first_pass_s == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
        std::this_thread::sleep_for(std::chrono::seconds(1));
        out["first_pass_s"] = first_pass_s.load();
        // Phase 1: steady state, nothing but the jobs ending.
        phase = 1;
        const long ticks1 = ticks;
        std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
        phase = 2;
        while (booked < 1) std::this_thread::sleep_for(std::chrono::milliseconds(10));
        out["steady_s"] = phase_wall[1];
        out["steady_ticks"] = ticks - ticks1;
        out["steady_tick_p50_ms"] = quantile(steady_tick_ms, 0.5);
        out["load_average"] = nullptr;
        {
            std::ifstream la("/proc/loadavg");
            double l1 = 0;
            if (la >> l1) out["load_average"] = l1;
        }
        out["steady_tick_max_ms"] = quantile(steady_tick_ms, 1.0);
        out["scheduler_cpu_percent"] = phase_wall[1] > 0 ? 100.0 * phase_cpu[1] / phase_wall[1] : 0;
        int done = 0, queued = 0;
        for (const auto& [k, n] : store.run_counts()) {
            if (k == RunStatus::Done) done = n;
            if (k == RunStatus::Queued) queued = n;
        }
        out["runs_done"] = done;
        out["runs_queued"] = queued;

        // Phase 2: the list, page by page, and whole.
        httplib::Client cli("127.0.0.1", server.port());
        cli.set_read_timeout(60, 0);
        std::vector<double> page_ms, full_ms;
        int pages = 0;
        for (int walk = 0; walk < 5; ++walk) {
            std::string after;
            for (;;) {
                const std::string path = "/api/studies?limit=50" + (after.empty() ? "" : "&after=" + after);
                const auto a = Clock::now();
                auto res = cli.Get(path);
                page_ms.push_back(1e3 * std::chrono::duration<double>(Clock::now() - a).count());
                if (!res || res->status != 200) throw std::runtime_error("GET " + path + " failed");
                const json j = json::parse(res->body);
                ++pages;
                if (!j.contains("next") || j.at("next").is_null()) break;
                after = std::to_string(j.at("next").get<long long>());
            }
        }
        for (int i = 0; i < 3; ++i) {
            const auto a = Clock::now();
            auto res = cli.Get("/api/studies");
            full_ms.push_back(1e3 * std::chrono::duration<double>(Clock::now() - a).count());
            if (!res || res->status != 200) throw std::runtime_error("GET /api/studies failed");
        }
        // The same pages read straight from the store, in CPU time of this thread (what a page
        // costs, whatever else the machine runs), and the scheduler's pick of the next run.
        {
            Store direct(db, true);
            std::vector<double> cpu_ms, pick_ms;
            for (int walk = 0; walk < 2; ++walk) {
                std::int64_t after = 0;
                for (;;) {
                    const double c0 = thread_cpu_s();
                    const std::vector<StudyRow> page = direct.studies(after, 51);
                    cpu_ms.push_back(1e3 * (thread_cpu_s() - c0));
                    if (page.size() < 51) break;
                    after = page[49].id;
                }
            }
            for (int i = 0; i < 5; ++i) {
                const double c0 = thread_cpu_s();
                direct.runnable_runs(1);
                pick_ms.push_back(1e3 * (thread_cpu_s() - c0));
            }
            out["list_page_store_cpu_p50_ms"] = quantile(cpu_ms, 0.5);
            out["list_page_store_cpu_p99_ms"] = quantile(cpu_ms, 0.99);
            out["runnable_pick_cpu_ms"] = quantile(pick_ms, 0.5);
        }
        out["list_pages"] = pages;
        out["list_page_p50_ms"] = quantile(page_ms, 0.5);
        out["list_page_p99_ms"] = quantile(page_ms, 0.99);
        out["list_page_max_ms"] = quantile(page_ms, 1.0);
        out["list_whole_ms"] = quantile(full_ms, 0.5);

        // Phase 3: new studies, each submitted as a worker frees.
        Store reader(db, true);
        std::vector<double> lat;
        for (int k = 0; k < probes; ++k) {
            const std::string text = spec_text("probe-" + std::to_string(k), 1000000 + k, 2);
            const double t_sub = wall_now();
            auto res = cli.Post("/api/studies", text, "application/json");
            exec.release_one();
            if (!res || res->status != 201)
                throw std::runtime_error("POST /api/studies failed: " + (res ? std::to_string(res->status) + " " + res->body : "no answer"));
            const std::int64_t id = json::parse(res->body).at("id").get<std::int64_t>();
            double started = 0;
            for (int w = 0; w < 6000 && started == 0; ++w) {
                std::this_thread::sleep_for(std::chrono::milliseconds(5));
                for (const PointRow& p : reader.points(id))
                    for (const RunRow& r : reader.point_runs(p.id))
                        if (r.started_at > 0) started = started == 0 ? r.started_at : std::min(started, r.started_at);
            }
            if (started == 0) throw std::runtime_error("the probe study's first run did not start within 30 s");
            lat.push_back(started - t_sub);
            std::this_thread::sleep_for(std::chrono::milliseconds(500));
        }
        out["first_run_latency_s_max"] = quantile(lat, 1.0);
        out["first_run_latency_s_median"] = quantile(lat, 0.5);
        phase = 3;
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        stop = true;
        loop.join();
        server.stop();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        rc = 1;
    }
    std::printf("%s\n", out.dump().c_str());
    std::error_code ec;
    fs::remove_all(dir, ec);
    return rc;
}
