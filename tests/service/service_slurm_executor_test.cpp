// SlurmExecutor against fake sbatch/squeue/scancel/sacct/scontrol scripts that record their
// calls and print canned output (SlurmFake.*), and against a real cluster (SlurmReal.*: skipped
// unless WETSWEEP_REAL_SLURM=1 and SLURM_CONF are set; tests/e2e/slurm_test.sh starts a cluster
// with scripts/slurm_up.sh and runs them).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "orchestrator/executors/slurm_executor.hpp"
#include "orchestrator/util/text.hpp"

namespace wetsweep {
namespace {

using Clock = std::chrono::steady_clock;

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}
void spit(const std::string& path, const std::string& text, bool executable = false) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
    if (executable) ::chmod(path.c_str(), 0755);
}
bool exists(const std::string& path) {
    struct stat st;
    return ::stat(path.c_str(), &st) == 0;
}
std::vector<std::string> lines_of(const std::string& path) {
    std::vector<std::string> out;
    std::istringstream in(slurp(path));
    std::string l;
    while (std::getline(in, l)) out.push_back(l);
    return out;
}
std::string make_temp_dir(const std::string& tag) {
    std::string tmpl = "/tmp/wetsweep-" + tag + "-XXXXXX";
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    return tmpl;
}
const Finished* find(const std::vector<Finished>& v, std::int64_t id) {
    for (const auto& f : v)
        if (f.run_id == id) return &f;
    return nullptr;
}

// A directory of fake Slurm commands. Each records its arguments, one call a line, in
// calls.NAME (and sbatch each call's arguments one a line in sbatch.N.args); squeue prints the
// file `queue`; mode.NAME = "fail" makes it fail, "hang" makes it sleep.
class SlurmFake : public ::testing::Test {
protected:
    void SetUp() override {
        root_ = make_temp_dir("slurmfake");
        const std::string common = "#!/bin/bash\nF=" + root_ + "\nname=$(basename \"$0\")\n"
                                   "echo \"$*\" >>\"$F/calls.$name\"\n"
                                   "mode=$(cat \"$F/mode.$name\" 2>/dev/null)\n"
                                   "if [ \"$mode\" = fail ]; then echo \"$name: error: canned failure\" >&2; exit 1; fi\n"
                                   "if [ \"$mode\" = hang ]; then sleep 30; fi\n";
        ::mkdir((root_ + "/bin").c_str(), 0755);
        spit(root_ + "/bin/sbatch",
             common + "n=$(cat \"$F/next_id\" 2>/dev/null || echo 100)\n"
                      "echo $((n + 1)) >\"$F/next_id\"\n"
                      "printf '%s\\n' \"$@\" >\"$F/sbatch.$n.args\"\n"
                      "if [ \"$mode\" = hang ]; then exit 0; fi\n"
                      "echo \"$n;cluster\"\n",
             true);
        spit(root_ + "/bin/squeue", common + "cat \"$F/queue\" 2>/dev/null\n", true);
        spit(root_ + "/bin/scancel", common, true);
        spit(root_ + "/bin/sacct", common + "cat \"$F/sacct_out\" 2>/dev/null\n", true);
        spit(root_ + "/bin/scontrol", common + "cat \"$F/config\" 2>/dev/null\n", true);
        spit(root_ + "/config",
             "Configuration data as of 2026-01-01T00:00:00\nAccountingStorageType   = accounting_storage/none\n"
             "MaxArraySize            = 1001\nMinJobAge               = 300 sec\n");
    }
    void TearDown() override {
        if (!HasFailure()) std::system(("rm -rf '" + root_ + "'").c_str());
    }

    SlurmExecutorOptions options() const {
        SlurmExecutorOptions o;
        o.wetsweep = "/opt/ws/bin/wetsweep";
        o.name_prefix = "ws-test-";
        o.poll_interval_s = 0;
        o.bundle_window_s = 0;
        o.command_timeout_s = 5;
        o.max_jobs = 100;
        o.sbatch = root_ + "/bin/sbatch";
        o.squeue = root_ + "/bin/squeue";
        o.scancel = root_ + "/bin/scancel";
        o.sacct = root_ + "/bin/sacct";
        o.scontrol = root_ + "/bin/scontrol";
        return o;
    }
    Job job(std::int64_t id, double timeout_s = 0, bool resume = false) const {
        const std::string dir = root_ + "/run-" + std::to_string(id);
        ::mkdir(dir.c_str(), 0755);
        spit(dir + "/scene.json", "{\"L\": 6, \"h\": 2, \"F\": 0.5, \"t_max\": 2}\n");
        return Job{id, dir, resume, timeout_s, "r" + std::to_string(id)};
    }
    std::string dir(std::int64_t id) const { return root_ + "/run-" + std::to_string(id); }
    int calls(const std::string& name) const {
        return static_cast<int>(lines_of(root_ + "/calls." + name).size());
    }
    void queue(const std::string& text) const { spit(root_ + "/queue", text); }
    void mode(const std::string& name, const std::string& m) const { spit(root_ + "/mode." + name, m); }
    std::vector<std::string> sbatch_args(int id) const { return lines_of(root_ + "/sbatch." + std::to_string(id) + ".args"); }
    static bool has(const std::vector<std::string>& v, const std::string& s) {
        return std::find(v.begin(), v.end(), s) != v.end();
    }

    std::string root_;
};

TEST_F(SlurmFake, PrefixIsStableAndNamesTheDatabase) {
    const std::string a = slurm_job_prefix("/data/studies.db");
    EXPECT_TRUE(std::regex_match(a, std::regex("ws-[0-9a-f]{8}-"))) << a;
    EXPECT_EQ(a, slurm_job_prefix("/data/studies.db"));
    EXPECT_NE(a, slurm_job_prefix("/data/other.db"));
}

TEST_F(SlurmFake, RefusesRelativeBinaryAndEmptyPrefix) {
    auto o = options();
    o.wetsweep = "build/wetsweep";
    EXPECT_THROW(SlurmExecutor{o}, std::invalid_argument);
    o = options();
    o.name_prefix.clear();
    EXPECT_THROW(SlurmExecutor{o}, std::invalid_argument);
}

TEST_F(SlurmFake, CapacityIsMaxJobs) {
    auto o = options();
    o.max_jobs = 3;
    SlurmExecutor ex(o);
    EXPECT_EQ(ex.capacity(), 3);
}

TEST_F(SlurmFake, StartWritesTheJobScriptAndSubmitsOnePlainJob) {
    auto o = options();
    o.partition = "short";
    o.sbatch_args = {"--mem=1G"};
    SlurmExecutor ex(o);
    ex.start(job(7, 90, true));
    ASSERT_EQ(calls("sbatch"), 1);
    const auto a = sbatch_args(100);
    for (const std::string s : {"--parsable", "--no-requeue", "--job-name=ws-test-7", "--time=3", "--partition=short",
                                "--mem=1G"})
        EXPECT_TRUE(has(a, s)) << s;
    EXPECT_TRUE(has(a, "--chdir=" + dir(7)));
    EXPECT_TRUE(has(a, "--output=" + dir(7) + "/slurm.out"));
    EXPECT_EQ(a.back(), dir(7) + "/job.sh");
    const std::string sh = slurp(dir(7) + "/job.sh");
    // Words go through shell_quote (orchestrator/util/text.hpp): bare when every character is
    // safe, as here, else in single quotes.
    EXPECT_NE(sh.find("cd " + dir(7) + " || exit 3"), std::string::npos) << sh;
    EXPECT_NE(sh.find("timeout --kill-after=30 90 /opt/ws/bin/wetsweep run scene.json --out result.json "
                      "--judge --checkpoint checkpoint.bin --checkpoint-every 30 --resume "
                      "checkpoint.bin >stdout.log 2>stderr.log"),
              std::string::npos)
        << sh;
    EXPECT_NE(sh.find("exit_code.tmp && mv -f exit_code.tmp exit_code"), std::string::npos);
    EXPECT_EQ(slurp(dir(7) + "/slurm_job"), "ws-test-7 -1 100\n");
    EXPECT_EQ(ex.in_flight(), 1u);

    // No timeout: no --time, no `timeout`; no resume.
    ex.start(job(8));
    const auto b = sbatch_args(101);
    for (const auto& s : b) EXPECT_EQ(s.rfind("--time", 0), std::string::npos) << s;
    const std::string sh8 = slurp(dir(8) + "/job.sh");
    EXPECT_EQ(sh8.find("timeout"), std::string::npos);
    EXPECT_EQ(sh8.find("--resume"), std::string::npos);
}

TEST_F(SlurmFake, JobScriptQuotesItsPathsAndRecordsTheExitCode) {
    // A directory and a binary whose names a shell would expand; the fake engine echoes its
    // arguments and exits 2.
    const std::string odd = root_ + "/it's $HOME `id` dir";
    ASSERT_EQ(::mkdir(odd.c_str(), 0755), 0);
    const std::string bin = root_ + "/bin/wet sweep's";
    spit(bin, "#!/bin/bash\necho \"args: $*\"\necho oops >&2\nexit 2\n", true);
    auto o = options();
    o.wetsweep = bin;
    o.run_flags = {"--x=$(touch /tmp/wetsweep-injected)"};
    SlurmExecutor ex(o);
    ex.start(Job{1, odd, false, 0, "odd\ntouch /tmp/wetsweep-injected"});
    ASSERT_EQ(std::system(("bash '" + root_ + "/it'\\''s $HOME `id` dir/job.sh'").c_str()), 0);
    EXPECT_EQ(slurp(odd + "/exit_code"), "2\n");
    EXPECT_EQ(slurp(odd + "/stdout.log"),
              "args: run scene.json --out result.json --judge --checkpoint checkpoint.bin --checkpoint-every 30 "
              "--x=$(touch /tmp/wetsweep-injected)\n");
    EXPECT_EQ(slurp(odd + "/stderr.log"), "oops\n");
    EXPECT_TRUE(exists(odd + "/host"));
    EXPECT_FALSE(exists("/tmp/wetsweep-injected"));

    // The queue no longer lists it: EngineError from the exit code.
    queue("");
    const auto f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].end, JobEnd::EngineError);
    EXPECT_EQ(f[0].detail, "exit code 2");
    EXPECT_FALSE(f[0].host.empty());
}

TEST_F(SlurmFake, JobScriptTimeoutGivesExitCode124) {
    const std::string bin = root_ + "/bin/slow";
    spit(bin, "#!/bin/bash\nexec sleep 20\n", true);
    auto o = options();
    o.wetsweep = bin;
    SlurmExecutor ex(o);
    ex.start(job(1, 1));
    const auto t0 = Clock::now();
    ASSERT_EQ(std::system(("bash " + dir(1) + "/job.sh").c_str()), 0);
    EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 10);
    EXPECT_EQ(slurp(dir(1) + "/exit_code"), "124\n");
    queue("");
    const auto f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].end, JobEnd::TimedOut);
}

TEST_F(SlurmFake, OneSqueuePerPollForManyJobs) {
    auto o = options();
    o.bundle_window_s = 60;  // one sbatch (an array) for all of them, at the first poll
    SlurmExecutor ex(o);
    for (int i = 1; i <= 200; ++i) ex.start(job(i));
    queue("");
    EXPECT_TRUE(ex.poll().empty());
    ASSERT_EQ(calls("sbatch"), 1);
    EXPECT_EQ(calls("squeue"), 1);
    std::string name;
    for (const auto& s : sbatch_args(100))
        if (s.rfind("--job-name=", 0) == 0) name = s.substr(11);
    std::string q;
    for (int t = 0; t < 200; ++t) q += "100_" + std::to_string(t) + "|" + name + "|RUNNING|node" + std::to_string(t % 3) + "\n";
    q += "7|someone-else|RUNNING|node1\n";
    queue(q);
    for (int round = 2; round <= 4; ++round) {
        EXPECT_TRUE(ex.poll().empty());
        EXPECT_EQ(calls("squeue"), round);
    }
    EXPECT_EQ(ex.in_flight(), 200u);
    EXPECT_EQ(lines_of(root_ + "/calls.squeue")[0], "-h -r -t all --me -o %i|%j|%T|%N");

    // With an interval, polls in between ask nothing.
    auto o2 = options();
    o2.poll_interval_s = 60;
    o2.name_prefix = "ws-other-";
    SlurmExecutor ex2(o2);
    ex2.start(job(51));
    const int before = calls("squeue");
    for (int i = 0; i < 10; ++i) EXPECT_TRUE(ex2.poll().empty());
    EXPECT_EQ(calls("squeue"), before + 1);
}

TEST_F(SlurmFake, ExitCodesMapToEnds) {
    SlurmExecutor ex(options());
    for (int i = 1; i <= 7; ++i) ex.start(job(i));
    const std::map<int, std::string> codes = {{1, "0"}, {2, "1"}, {3, "2"}, {4, "137"}, {5, "124"}, {6, "garbage"}};
    for (const auto& [id, code] : codes) spit(dir(id) + "/exit_code", code + "\n");
    spit(dir(1) + "/result.json", "{\"perf\": {\"cpu_s\": 12.5, \"wall_s\": 13}}\n");
    spit(dir(1) + "/host", "nodeA\n");
    spit(root_ + "/sacct_out", "106|TIMEOUT\n");
    queue("");  // all have left the queue
    auto f = ex.poll();
    ASSERT_EQ(f.size(), 6u);
    EXPECT_EQ(find(f, 1)->end, JobEnd::Succeeded);
    EXPECT_DOUBLE_EQ(find(f, 1)->cpu_s, 12.5);
    EXPECT_EQ(find(f, 1)->host, "nodeA");
    EXPECT_EQ(find(f, 2)->end, JobEnd::EngineError);
    EXPECT_EQ(find(f, 2)->detail, "exit code 1");
    EXPECT_EQ(find(f, 3)->end, JobEnd::EngineError);
    EXPECT_EQ(find(f, 4)->end, JobEnd::Killed);
    EXPECT_EQ(find(f, 4)->detail, "signal 9");
    EXPECT_EQ(find(f, 5)->end, JobEnd::TimedOut);
    EXPECT_DOUBLE_EQ(find(f, 2)->cpu_s, 0);
    EXPECT_EQ(find(f, 6)->end, JobEnd::Killed);
    EXPECT_EQ(find(f, 6)->detail, "unreadable exit_code file");
    // 7 (no exit code) gets one more round, then ends without one.
    f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(find(f, 7)->end, JobEnd::Killed);
    EXPECT_EQ(find(f, 7)->detail, "vanished from queue without exit code");
    EXPECT_EQ(calls("sacct"), 0);  // the cluster keeps no accounting
    EXPECT_EQ(ex.in_flight(), 0u);
    EXPECT_TRUE(ex.poll().empty());
}

TEST_F(SlurmFake, StaleResultFromAnEarlierAttemptGivesNoCpuTime) {
    const Job j = job(1);
    spit(j.dir + "/result.json", "{\"perf\": {\"cpu_s\": 99}}\n");
    struct timespec old[2] = {{1000000000, 0}, {1000000000, 0}};
    ::utimensat(AT_FDCWD, (j.dir + "/result.json").c_str(), old, 0);
    SlurmExecutor ex(options());
    ex.start(j);
    spit(j.dir + "/exit_code", "1\n");
    queue("");
    const auto f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_DOUBLE_EQ(f[0].cpu_s, 0);
}

TEST_F(SlurmFake, SacctIsAskedOnceForVanishedJobsWhenAccountingIsOn) {
    spit(root_ + "/config", "AccountingStorageType   = accounting_storage/slurmdbd\nMaxArraySize = 1001\n");
    spit(root_ + "/sacct_out", "100|TIMEOUT\n101|NODE_FAIL\n");
    SlurmExecutor ex(options());
    ex.start(job(1));
    ex.start(job(2));
    ex.start(job(3));
    queue("102|ws-test-3|RUNNING|n1\n");
    EXPECT_TRUE(ex.poll().empty());  // first round without exit code: wait
    const auto f = ex.poll();
    ASSERT_EQ(f.size(), 2u);
    EXPECT_EQ(find(f, 1)->end, JobEnd::TimedOut);
    EXPECT_EQ(find(f, 2)->end, JobEnd::Killed);
    EXPECT_EQ(find(f, 2)->detail, "NODE_FAIL without exit code");
    ASSERT_EQ(calls("sacct"), 1);
    EXPECT_EQ(lines_of(root_ + "/calls.sacct")[0], "-n -P -X -j 100,101 -o JobID,State");
}

TEST_F(SlurmFake, FinalStatesShownByTheQueue) {
    SlurmExecutor ex(options());
    ex.start(job(1));
    ex.start(job(2));
    ex.start(job(3));
    spit(dir(3) + "/exit_code", "0\n");
    queue("100|ws-test-1|TIMEOUT|n1\n101|ws-test-2|OUT_OF_MEMORY|n1\n102|ws-test-3|COMPLETED|n2\n");
    auto f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(find(f, 3)->end, JobEnd::Succeeded);
    EXPECT_EQ(find(f, 3)->host, "n2");
    f = ex.poll();
    ASSERT_EQ(f.size(), 2u);
    EXPECT_EQ(find(f, 1)->end, JobEnd::TimedOut);
    EXPECT_EQ(find(f, 1)->detail, "TIMEOUT");
    EXPECT_EQ(find(f, 2)->end, JobEnd::Killed);
    EXPECT_EQ(find(f, 2)->detail, "OUT_OF_MEMORY without exit code");
}

TEST_F(SlurmFake, FailingOrHangingSqueueDeclaresNothing) {
    auto o = options();
    o.command_timeout_s = 1;
    SlurmExecutor ex(o);
    for (int i = 1; i <= 3; ++i) ex.start(job(i));
    spit(dir(1) + "/exit_code", "0\n");
    queue("");
    mode("squeue", "fail");
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(ex.poll().empty());
    EXPECT_EQ(calls("squeue"), 3);
    mode("squeue", "hang");
    const auto t0 = Clock::now();
    EXPECT_TRUE(ex.poll().empty());
    const double took = std::chrono::duration<double>(Clock::now() - t0).count();
    EXPECT_GT(took, 0.9);
    EXPECT_LT(took, 5);
    EXPECT_EQ(ex.in_flight(), 3u);
    // squeue works again: the one with an exit code ends, the others wait a round, then end.
    mode("squeue", "");
    auto f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].run_id, 1);
    EXPECT_EQ(f[0].end, JobEnd::Succeeded);
    f = ex.poll();
    EXPECT_EQ(f.size(), 2u);
}

TEST_F(SlurmFake, CancelCallsScancelAndReportsCanceled) {
    SlurmExecutor ex(options());
    ex.start(job(1));
    ex.start(job(2));
    queue("100|ws-test-1|RUNNING|n1\n101|ws-test-2|RUNNING|n1\n");
    EXPECT_TRUE(ex.poll().empty());
    ex.cancel(1);
    ex.cancel(12345);  // unknown: ignored
    ASSERT_EQ(calls("scancel"), 1);
    EXPECT_EQ(lines_of(root_ + "/calls.scancel")[0], "100");
    EXPECT_TRUE(ex.poll().empty());  // still listed as running
    queue("100|ws-test-1|CANCELLED|n1\n101|ws-test-2|RUNNING|n1\n");
    const auto f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].run_id, 1);
    EXPECT_EQ(f[0].end, JobEnd::Canceled);
    EXPECT_EQ(f[0].host, "n1");
    // A failing scancel is tried again at the next poll.
    mode("scancel", "fail");
    ex.cancel(2);
    EXPECT_EQ(calls("scancel"), 2);
    mode("scancel", "");
    EXPECT_TRUE(ex.poll().empty());
    EXPECT_EQ(calls("scancel"), 3);
    queue("");
    ASSERT_EQ(ex.poll().size(), 1u);
}

TEST_F(SlurmFake, AdoptFollowsQueuedJobsByNameAndThoseThatLeftAnExitCode) {
    // 7 runs under its name; 8 has left the queue with an exit code; 9's only row is an
    // earlier attempt that completed, and it left no exit code; 10 is listed under another
    // database's prefix; 11 recorded its array task, which is pending.
    queue("300|ws-test-7|RUNNING|node1\n250|ws-test-9|COMPLETED|node1\n301|ws-else-10|RUNNING|node1\n"
          "400_2|ws-test-a5.abc|PENDING|\n400_3|ws-test-a5.abc|PENDING|\n");
    std::vector<Job> in_flight;
    for (int i = 7; i <= 11; ++i) in_flight.push_back(job(i));
    spit(dir(8) + "/exit_code", "0\n");
    spit(dir(11) + "/slurm_job", "ws-test-a5.abc 2\n");
    SlurmExecutor ex(options());
    auto got = ex.adopt(in_flight);
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, (std::vector<std::int64_t>{7, 8, 11}));
    EXPECT_EQ(calls("squeue"), 1);
    EXPECT_EQ(slurp(dir(7) + "/slurm_job"), "ws-test-7 -1 300\n");
    EXPECT_EQ(slurp(dir(11) + "/slurm_job"), "ws-test-a5.abc 2 400_2\n");
    // The next poll reports 8 (ended while no daemon watched).
    auto f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].run_id, 8);
    EXPECT_EQ(f[0].end, JobEnd::Succeeded);
    ex.cancel(7);
    ex.cancel(11);
    EXPECT_EQ(lines_of(root_ + "/calls.scancel"), (std::vector<std::string>{"300", "400_2"}));
}

TEST_F(SlurmFake, AdoptByRecordedIdSeesAFinalState) {
    queue("500|ws-test-3|TIMEOUT|n1\n");
    const Job j = job(3);
    spit(j.dir + "/slurm_job", "ws-test-3 -1 500\n");
    SlurmExecutor ex(options());
    EXPECT_EQ(ex.adopt({j}), (std::vector<std::int64_t>{3}));
    const auto f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].end, JobEnd::TimedOut);
}

TEST_F(SlurmFake, AdoptWhenSqueueFailsFollowsEveryJob) {
    mode("squeue", "fail");
    SlurmExecutor ex(options());
    const auto got = ex.adopt({job(1), job(2)});
    EXPECT_EQ(got.size(), 2u);
    EXPECT_EQ(calls("squeue"), 3);  // three tries
    mode("squeue", "");
    queue("120|ws-test-2|RUNNING|n\n");
    EXPECT_TRUE(ex.poll().empty());
    const auto f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].run_id, 1);
    EXPECT_EQ(f[0].end, JobEnd::Killed);
    EXPECT_EQ(ex.in_flight(), 1u);
}

TEST_F(SlurmFake, FailedSbatchEndsAfterTheQueueIsChecked) {
    mode("sbatch", "fail");
    SlurmExecutor ex(options());
    ex.start(job(1));
    queue("");
    const auto f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].end, JobEnd::Killed);
    EXPECT_NE(f[0].detail.find("sbatch failed: exit code 1: sbatch: error: canned failure"), std::string::npos)
        << f[0].detail;
}

TEST_F(SlurmFake, SbatchThatTimedOutAfterSubmittingIsFoundByName) {
    mode("sbatch", "hang");
    auto o = options();
    o.command_timeout_s = 1;
    SlurmExecutor ex(o);
    ex.start(job(3));
    mode("sbatch", "");
    queue("555|ws-test-3|RUNNING|n1\n");
    EXPECT_TRUE(ex.poll().empty());
    EXPECT_EQ(slurp(dir(3) + "/slurm_job"), "ws-test-3 -1 555\n");
    ex.cancel(3);
    EXPECT_EQ(lines_of(root_ + "/calls.scancel"), (std::vector<std::string>{"555"}));
}

TEST_F(SlurmFake, BundledStartsGoOutAsArraysWithinMaxArraySize) {
    spit(root_ + "/config", "AccountingStorageType = accounting_storage/none\nMaxArraySize = 3\n");
    auto o = options();
    o.bundle_window_s = 60;  // only a full bundle or poll() sends them
    o.max_jobs = 2;
    SlurmExecutor ex(o);
    for (int i = 1; i <= 8; ++i) ex.start(job(i, i == 2 ? 200 : 100));
    EXPECT_EQ(calls("scontrol"), 1);
    ASSERT_EQ(calls("sbatch"), 2);  // two full arrays of MaxArraySize; 7 and 8 wait
    ex.cancel(8);                   // never submitted
    EXPECT_EQ(calls("scancel"), 0);
    auto name_of = [&](int sbatch_id) {
        for (const auto& s : sbatch_args(sbatch_id))
            if (s.rfind("--job-name=", 0) == 0) return s.substr(11);
        return std::string();
    };
    const std::string name = name_of(100), name2 = name_of(101);
    EXPECT_EQ(name.rfind("ws-test-a1.", 0), 0u) << name;
    EXPECT_EQ(name2.rfind("ws-test-a4.", 0), 0u) << name2;
    std::string q;
    for (int t = 0; t < 3; ++t)
        q += "100_" + std::to_string(t) + "|" + name + "|PENDING|\n101_" + std::to_string(t) + "|" + name2 +
             "|PENDING|\n";
    queue(q + "102|ws-test-7|PENDING|\n");
    auto f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].run_id, 8);
    EXPECT_EQ(f[0].end, JobEnd::Canceled);
    ASSERT_EQ(calls("sbatch"), 3);  // 7 alone: a plain job
    const auto a = sbatch_args(100), b = sbatch_args(101), c = sbatch_args(102);
    EXPECT_TRUE(has(a, "--array=0-2%2"));
    EXPECT_TRUE(has(a, "--time=5"));  // the longest of the three: 200 s
    EXPECT_TRUE(has(a, "--output=/dev/null"));
    EXPECT_TRUE(has(b, "--array=0-2%2"));
    EXPECT_TRUE(has(b, "--time=3"));
    EXPECT_TRUE(has(c, "--job-name=ws-test-7"));
    EXPECT_EQ(a.back(), dir(1) + "/array.sh");
    EXPECT_EQ(b.back(), dir(4) + "/array.sh");
    const std::string sh = slurp(dir(1) + "/array.sh");
    EXPECT_NE(sh.find("1) d=" + dir(2) + " ;;"), std::string::npos) << sh;
    EXPECT_EQ(slurp(dir(2) + "/slurm_job"), name + " 1 100_1\n");
    // Tasks 0 and 2 of the first array still run; task 1 has finished. The second array and 7
    // are no longer listed under our prefix ("x"): they get a round of grace.
    queue("100_0|" + name + "|RUNNING|n1\n100_2|" + name + "|PENDING|\n101_0|x|RUNNING|n1\n");
    spit(dir(2) + "/exit_code", "0\n");
    f = ex.poll();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].run_id, 2);
    EXPECT_EQ(f[0].end, JobEnd::Succeeded);
    ex.cancel(3);
    EXPECT_EQ(lines_of(root_ + "/calls.scancel"), (std::vector<std::string>{"100_2"}));
}

TEST_F(SlurmFake, ArrayScriptRunsTheJobOfItsTask) {
    auto o = options();
    o.bundle_window_s = 60;
    const std::string bin = root_ + "/bin/echoer";
    spit(bin, "#!/bin/bash\npwd\nexit 0\n", true);
    o.wetsweep = bin;
    SlurmExecutor ex(o);
    ex.start(job(1));
    ex.start(job(2));
    queue("");
    ex.poll();
    ASSERT_EQ(std::system(("cd /tmp && SLURM_ARRAY_TASK_ID=1 bash " + dir(1) + "/array.sh").c_str()), 0);
    EXPECT_EQ(slurp(dir(2) + "/exit_code"), "0\n");
    EXPECT_EQ(slurp(dir(2) + "/stdout.log"), dir(2) + "\n");
    EXPECT_FALSE(exists(dir(1) + "/exit_code"));
}

// ---- against a real cluster ----

std::string wetsweep_binary() {
    if (const char* b = std::getenv("WETSWEEP_BIN")) return b;
    char buf[4096];
    const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
    if (n <= 0) return "";
    std::string self(buf, static_cast<std::size_t>(n));
    self = self.substr(0, self.rfind('/'));  // build/tests
    return self.substr(0, self.rfind('/')) + "/wetsweep";
}

TEST(SlurmReal, RunsCancelsTimesOutAndAdopts) {
    const char* real = std::getenv("WETSWEEP_REAL_SLURM");
    if (!real || std::string(real) != "1" || !std::getenv("SLURM_CONF"))
        GTEST_SKIP() << "needs WETSWEEP_REAL_SLURM=1 and SLURM_CONF (tests/e2e/slurm_test.sh)";
    const std::string bin = wetsweep_binary();
    ASSERT_TRUE(exists(bin)) << bin;
    const std::string root = make_temp_dir("slurmreal");

    // Runs 3 and 4 must go on until they are canceled or time out, whatever a judged run of the
    // engine would decide: a wrapper stands in for the engine in directories marked "endless".
    const std::string wrapper = root + "/wetsweep-or-sleep";
    spit(wrapper, "#!/bin/bash\nif [ -e endless ]; then exec sleep 3600; fi\nexec '" + bin + "' \"$@\"\n", true);
    SlurmExecutorOptions o;
    o.wetsweep = wrapper;
    o.name_prefix = slurm_job_prefix(root + "/db.sqlite");
    o.poll_interval_s = 0.25;
    o.bundle_window_s = 0.5;
    auto make = [&](std::int64_t id, const std::string& scene, double timeout_s, bool endless = false) {
        const std::string d = root + "/run-" + std::to_string(id);
        ::mkdir(d.c_str(), 0755);
        spit(d + "/scene.json", scene);
        if (endless) spit(d + "/endless", "");
        return Job{id, d, false, timeout_s, "real" + std::to_string(id)};
    };
    const std::string tiny = "{\"L\": 6, \"h\": 2, \"F\": 0.5, \"t_max\": 2}\n";
    const std::vector<Job> jobs = {make(1, tiny, 0), make(2, tiny, 120), make(3, tiny, 0, true),
                                   make(4, tiny, 3, true), make(5, "{\"L\": -1}\n", 0)};
    std::map<std::int64_t, Finished> ended;
    std::map<std::int64_t, double> took;
    auto wait_for = [&](Executor& ex, const std::set<std::int64_t>& want, double limit_s, Clock::time_point t0) {
        const auto deadline = Clock::now() + std::chrono::duration<double>(limit_s);
        while (Clock::now() < deadline) {
            for (const auto& f : ex.poll()) {
                ended[f.run_id] = f;
                took[f.run_id] = std::chrono::duration<double>(Clock::now() - t0).count();
            }
            bool all = true;
            for (auto id : want) all = all && ended.count(id);
            if (all) return true;
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        return false;
    };

    {
        SlurmExecutor ex(o);
        const auto t0 = Clock::now();
        for (const auto& j : jobs) ex.start(j);  // within the window: one array of five
        ASSERT_TRUE(wait_for(ex, {1, 2, 4, 5}, 120, t0)) << "jobs did not end";
        EXPECT_EQ(ended[1].end, JobEnd::Succeeded) << ended[1].detail << slurp(jobs[0].dir + "/stderr.log");
        EXPECT_EQ(ended[2].end, JobEnd::Succeeded) << ended[2].detail << slurp(jobs[1].dir + "/stderr.log");
        EXPECT_EQ(ended[4].end, JobEnd::TimedOut) << ended[4].detail;
        EXPECT_EQ(ended[5].end, JobEnd::EngineError) << ended[5].detail;
        EXPECT_EQ(ended[5].detail, "exit code 2");
        EXPECT_FALSE(ended[1].host.empty());
        EXPECT_TRUE(exists(jobs[0].dir + "/result.json"));
        EXPECT_EQ(slurp(jobs[0].dir + "/slurm_job").find(o.name_prefix + "a1."), 0u);
        std::printf("latency from start to reported end: run 1 %.2f s, run 2 %.2f s, run 5 %.2f s; "
                    "timeout of 3 s reported after %.2f s; run 1 on %s, cpu_s %.3f\n",
                    took[1], took[2], took[5], took[4], ended[1].host.c_str(), ended[1].cpu_s);
        EXPECT_FALSE(ended.count(3));
        // The executor goes away (a daemon restart); run 3 goes on in the cluster.
    }
    {
        // A new daemon adopts run 3 and cancels it; it also starts one plain job.
        SlurmExecutorOptions o2 = o;
        o2.bundle_window_s = 0;
        SlurmExecutor ex(o2);
        // 3 still runs; 1 has ended and left its exit code: adopted too, and reported again.
        EXPECT_EQ(ex.adopt({jobs[2], jobs[0]}), (std::vector<std::int64_t>{3, 1}));
        ended.erase(1);
        const auto t0 = Clock::now();
        const Job plain = make(6, tiny, 0);
        ex.start(plain);
        EXPECT_EQ(slurp(plain.dir + "/slurm_job").find(o.name_prefix + "6 -1 "), 0u);
        ASSERT_TRUE(wait_for(ex, {1, 6}, 60, t0));
        EXPECT_EQ(ended[1].end, JobEnd::Succeeded) << ended[1].detail;
        EXPECT_EQ(ended[6].end, JobEnd::Succeeded) << ended[6].detail;
        std::printf("plain job: %.2f s from start to reported end\n", took[6]);
        ex.cancel(3);
        ASSERT_TRUE(wait_for(ex, {3}, 60, Clock::now()));
        EXPECT_EQ(ended[3].end, JobEnd::Canceled) << ended[3].detail;
        EXPECT_EQ(ex.in_flight(), 0u);
    }
    if (!::testing::Test::HasFailure()) std::system(("rm -rf '" + root + "'").c_str());
}

}  // namespace
}  // namespace wetsweep

namespace wetsweep {
namespace {
// The job scripts' quoting: whatever a word holds, bash reads back the same word.
TEST(ShellQuote, BashReadsBackEveryWordAsItWas) {
    for (const std::string& w : {std::string("plain/path-1.0"), std::string("with space"), std::string("it's"),
                                std::string("$HOME `x` \"q\" \\ ;|&*?"), std::string("")}) {
        const std::string cmd = "bash -c " + shell_quote("printf %s " + shell_quote(w));
        FILE* p = ::popen(cmd.c_str(), "r");
        ASSERT_NE(p, nullptr);
        std::string out;
        char buf[256];
        while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
        EXPECT_EQ(::pclose(p), 0);
        EXPECT_EQ(out, w);
    }
    EXPECT_EQ(shell_quote("plain/path-1.0"), "plain/path-1.0");  // safe words stay readable
}
}  // namespace
}  // namespace wetsweep
