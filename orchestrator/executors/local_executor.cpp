#include "orchestrator/executors/local_executor.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <stdexcept>

#include "orchestrator/run/run_contract.hpp"

namespace wetsweep {

const char* to_string(JobEnd e) {
    switch (e) {
        case JobEnd::Succeeded: return "succeeded";
        case JobEnd::EngineError: return "engine error";
        case JobEnd::Killed: return "killed";
        case JobEnd::TimedOut: return "timed out";
        case JobEnd::Canceled: return "canceled";
        case JobEnd::Stopped: return "stopped with the daemon";
    }
    return "?";
}

namespace {
double steady_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

LocalExecutor::LocalExecutor(LocalExecutorOptions opt) : opt_(std::move(opt)) {
    char buf[256] = {};
    gethostname(buf, sizeof buf - 1);
    host_ = buf;
}

LocalExecutor::~LocalExecutor() { stop(); }  // the children die with the executor

void LocalExecutor::start(const Job& job) {
    // Everything the child needs is built before fork: after it, only async-signal-safe calls.
    const std::vector<std::string> args =
        job_command_line(opt_.wetsweep_binary, job_run_input(job.resume, job.t_max, opt_.checkpoint_every_s, job.early_stop));
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const std::string out_log = job.dir + "/stdout.log", err_log = job.dir + "/stderr.log";
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
    if (pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent) _exit(127);  // the daemon died before prctl took effect
        setpgid(0, 0);  // its own process group: a Ctrl-C at the daemon's terminal is the daemon's
        if (chdir(job.dir.c_str()) != 0) _exit(126);
        const int o = open(out_log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
        const int e = open(err_log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
        const int n = open("/dev/null", O_RDONLY);
        if (o < 0 || e < 0 || n < 0) _exit(126);
        dup2(n, 0);
        dup2(o, 1);
        dup2(e, 2);
        execv(argv[0], argv.data());
        _exit(127);
    }
    children_[job.run_id] = Child{pid, steady_s(), job.timeout_s};
}

std::vector<Finished> LocalExecutor::poll() {
    std::vector<Finished> out;
    const double now = steady_s();
    for (auto it = children_.begin(); it != children_.end();) {
        Child& c = it->second;
        if (c.timeout_s > 0 && !c.timed_out && !c.canceled && now - c.started > c.timeout_s) {
            c.timed_out = true;
            kill(c.pid, SIGKILL);
        }
        int status = 0;
        rusage ru{};
        const pid_t r = wait4(c.pid, &status, WNOHANG, &ru);
        if (r == 0 || (r < 0 && errno == EINTR)) {
            ++it;
            continue;
        }
        out.push_back(ended(it->first, c, r, status, ru));
        it = children_.erase(it);
    }
    return out;
}

Finished LocalExecutor::ended(std::int64_t run_id, const Child& c, pid_t r, int status, const rusage& ru) const {
    Finished f;
    f.run_id = run_id;
    f.host = host_;
    f.cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
              1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
    if (r < 0) {
        f.end = JobEnd::Killed;
        f.detail = std::string("lost the child: ") + std::strerror(errno);
    } else if (c.canceled) {
        f.end = JobEnd::Canceled;
        f.detail = "canceled";
    } else if (c.timed_out) {
        f.end = JobEnd::TimedOut;
        f.detail = "killed after " + std::to_string(static_cast<long>(c.timeout_s)) + " s";
    } else if (WIFEXITED(status)) {
        const int code = WEXITSTATUS(status);
        f.end = code == 0 ? JobEnd::Succeeded : JobEnd::EngineError;
        f.detail = "exit code " + std::to_string(code);
    } else if (c.stopped) {
        f.end = JobEnd::Stopped;
        f.detail = "killed as the daemon stopped";
    } else {
        f.end = JobEnd::Killed;
        f.detail = WIFSIGNALED(status) ? "signal " + std::to_string(WTERMSIG(status)) : "ended abnormally";
    }
    return f;
}

std::vector<Finished> LocalExecutor::stop() {
    for (auto& [id, c] : children_) {
        c.stopped = true;
        kill(c.pid, SIGKILL);
    }
    std::vector<Finished> out;
    for (const auto& [id, c] : children_) {
        int status = 0;
        rusage ru{};
        pid_t r;
        do r = wait4(c.pid, &status, 0, &ru);
        while (r < 0 && errno == EINTR);
        out.push_back(ended(id, c, r, status, ru));
    }
    children_.clear();
    return out;
}

void LocalExecutor::cancel(std::int64_t run_id) {
    auto it = children_.find(run_id);
    if (it == children_.end() || it->second.canceled) return;
    it->second.canceled = true;
    kill(it->second.pid, SIGKILL);
}

}  // namespace wetsweep
