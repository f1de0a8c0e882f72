// The local executor on real child processes (a shell script stands in for the wetsweep
// binary: the executor only forks, execs and reaps). Its stop() as the daemon stops: every
// child is killed and reaped, and the CPU each used is reported, so that the daemon can book it.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "orchestrator/executors/local_executor.hpp"

namespace wetsweep {
namespace {
namespace fs = std::filesystem;

struct TempDir {
    fs::path path;
    TempDir() {
        path = fs::temp_directory_path() / ("wetsweep-local-executor-test-" + std::to_string(getpid()));
        fs::create_directories(path);
    }
    ~TempDir() { fs::remove_all(path); }
};

std::string script(const fs::path& dir, const std::string& name, const std::string& body) {
    const std::string p = (dir / name).string();
    std::ofstream(p) << "#!/bin/sh\n" << body << "\n";
    chmod(p.c_str(), 0755);
    return p;
}

Job job_in(const fs::path& dir, std::int64_t id) {
    Job j;
    j.run_id = id;
    j.dir = (dir / ("r" + std::to_string(id))).string();
    fs::create_directories(j.dir);
    return j;
}

double children_cpu_s() {
    rusage ru{};
    getrusage(RUSAGE_CHILDREN, &ru);
    return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

TEST(LocalExecutor, StopKillsAndReapsEveryChildAndReportsTheCpuEachUsed) {
    TempDir t;
    LocalExecutorOptions opt;
    opt.wetsweep_binary = script(t.path, "busy.sh", "while :; do :; done");
    opt.workers = 2;
    LocalExecutor ex(opt);
    const double before = children_cpu_s();
    ex.start(job_in(t.path, 1));
    ex.start(job_in(t.path, 2));
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    EXPECT_TRUE(ex.poll().empty()) << "both children still busy";
    const std::vector<Finished> out = ex.stop();
    ASSERT_EQ(out.size(), 2u);
    double booked = 0;
    for (const Finished& f : out) {
        EXPECT_EQ(f.end, JobEnd::Stopped) << "run " << f.run_id << ": " << f.detail;
        EXPECT_GT(f.cpu_s, 0.0) << "run " << f.run_id << " ran busy for 0.6 s";
        booked += f.cpu_s;
    }
    // what the kernel counts for this process's reaped children: every one is reaped, its CPU
    // reported whole (rusage is in microseconds)
    EXPECT_NEAR(booked, children_cpu_s() - before, 1e-5);
    EXPECT_TRUE(ex.poll().empty()) << "nothing is left to report";
}

TEST(LocalExecutor, AChildThatEndedBeforeTheStopIsReportedAsItEnded) {
    TempDir t;
    LocalExecutorOptions opt;
    opt.wetsweep_binary = script(t.path, "quick.sh", "exit 0");
    LocalExecutor ex(opt);
    ex.start(job_in(t.path, 7));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // it exits, unpolled
    const std::vector<Finished> out = ex.stop();
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].run_id, 7);
    EXPECT_EQ(out[0].end, JobEnd::Succeeded) << out[0].detail;
}

}  // namespace
}  // namespace wetsweep
