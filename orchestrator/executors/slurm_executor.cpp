// SlurmExecutor: see slurm_executor.hpp for what it does and promises.
#include "orchestrator/executors/slurm_executor.hpp"
#include "orchestrator/util/files.hpp"
#include "orchestrator/util/text.hpp"
#include "engine/hash.hpp"

#include "orchestrator/run/run_contract.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

namespace wetsweep {

namespace {

// ---- running a command: fork/exec, no shell, stdout and stderr captured, a time limit ----

struct CommandResult {
    bool started = false;    // the process could be created
    bool timed_out = false;
    int exit_code = -1;      // when it exited
    int signal = 0;          // when a signal ended it
    std::string out, err;
    bool ok() const { return started && !timed_out && signal == 0 && exit_code == 0; }
    std::string describe() const {
        std::string s;
        if (!started) s = "could not be started";
        else if (timed_out) s = "timed out";
        else if (signal) s = "killed by signal " + std::to_string(signal);
        else s = "exit code " + std::to_string(exit_code);
        std::string e = err;
        while (!e.empty() && (e.back() == '\n' || e.back() == '\r')) e.pop_back();
        if (e.size() > 300) e = e.substr(0, 300) + "...";
        if (!e.empty()) s += ": " + e;
        return s;
    }
};

void close_inherited_fds() {
#ifdef SYS_close_range
    if (::syscall(SYS_close_range, 3u, ~0u, 0u) == 0) return;
#endif
    for (int fd = 3; fd < 4096; ++fd) ::close(fd);
}

CommandResult run_program(const std::vector<std::string>& argv, double timeout_s) {
    CommandResult r;
    if (argv.empty()) return r;
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);

    int out_pipe[2], err_pipe[2];
    if (::pipe2(out_pipe, O_CLOEXEC) != 0) {
        r.err = std::string("pipe: ") + std::strerror(errno);
        return r;
    }
    if (::pipe2(err_pipe, O_CLOEXEC) != 0) {
        r.err = std::string("pipe: ") + std::strerror(errno);
        ::close(out_pipe[0]);
        ::close(out_pipe[1]);
        return r;
    }
    const int devnull = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
    const pid_t pid = ::fork();
    if (pid < 0) {
        r.err = std::string("fork: ") + std::strerror(errno);
        for (int fd : {out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1], devnull})
            if (fd >= 0) ::close(fd);
        return r;
    }
    if (pid == 0) {
        // Only async-signal-safe calls from here on.
        ::setpgid(0, 0);  // its own process group, so that a timeout kills its children too
        if (devnull >= 0) ::dup2(devnull, 0);
        ::dup2(out_pipe[1], 1);
        ::dup2(err_pipe[1], 2);
        close_inherited_fds();
        ::signal(SIGPIPE, SIG_DFL);
        ::execvp(args[0], args.data());
        const char* msg = "exec failed: ";
        (void)!::write(2, msg, std::strlen(msg));
        (void)!::write(2, args[0], std::strlen(args[0]));
        ::_exit(127);
    }
    ::setpgid(pid, pid);  // also from here, whichever runs first
    ::close(out_pipe[1]);
    ::close(err_pipe[1]);
    if (devnull >= 0) ::close(devnull);
    r.started = true;

    using Clock = std::chrono::steady_clock;
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(timeout_s > 0 ? timeout_s : 1e9));
    pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
    int open_fds = 2;
    int status = 0;
    bool reaped = false, lost = false;
    Clock::time_point reaped_at{};
    char buf[65536];
    while (true) {
        const auto now = Clock::now();
        if (!reaped && now >= deadline) {
            r.timed_out = true;
            break;
        }
        // After the exit, what is left in the pipes; not for long (a child of it may hold them).
        if (reaped && (open_fds == 0 || now - reaped_at > std::chrono::milliseconds(200))) break;
        if (open_fds > 0) {
            const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now).count();
            const int n = ::poll(fds, 2, static_cast<int>(std::max<long long>(1, std::min<long long>(left, 50))));
            if (n < 0 && errno != EINTR) break;
            for (auto& f : fds) {
                if (f.fd < 0 || !(f.revents & (POLLIN | POLLHUP | POLLERR))) continue;
                const ssize_t got = ::read(f.fd, buf, sizeof buf);
                if (got > 0) {
                    (f.fd == out_pipe[0] ? r.out : r.err).append(buf, static_cast<std::size_t>(got));
                } else if (got == 0 || (errno != EINTR && errno != EAGAIN)) {
                    f.fd = -1;
                    --open_fds;
                }
            }
        } else {
            ::usleep(2000);
        }
        if (!reaped) {
            const pid_t w = ::waitpid(pid, &status, WNOHANG);
            if (w == pid) {
                reaped = true;
                reaped_at = Clock::now();
            } else if (w < 0 && errno == ECHILD) {  // reaped elsewhere (SIGCHLD ignored?)
                lost = true;
                break;
            }
        }
    }
    if (lost) {
        r.err += " (exit status lost: the process was reaped elsewhere)";
    } else if (!reaped) {
        ::kill(-pid, SIGKILL);
        ::kill(pid, SIGKILL);
        while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
        }
    } else if (open_fds > 0) {
        ::kill(-pid, SIGKILL);  // what it left behind, holding the pipes
    }
    ::close(out_pipe[0]);
    ::close(err_pipe[0]);
    if (!r.timed_out && !lost) {
        if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
        else if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
    }
    return r;
}

// ---- small helpers ----

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> parts;
    std::string cur;
    for (char c : s) {
        if (c == sep) {
            parts.push_back(cur);
            cur.clear();
        } else {
            cur += c;
        }
    }
    parts.push_back(cur);
    return parts;
}

std::vector<std::string> lines(const std::string& s) {
    std::vector<std::string> out;
    std::istringstream in(s);
    std::string line;
    while (std::getline(in, line)) {
        line = trim(line);
        if (!line.empty()) out.push_back(line);
    }
    return out;
}

// States in which a job is not over yet (squeue's long names).
bool is_active(const std::string& state) {
    static const std::set<std::string> active = {
        "PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "SUSPENDED", "REQUEUED", "REQUEUE_FED",
        "REQUEUE_HOLD", "RESIZING", "RESV_DEL_HOLD", "SIGNALING", "STAGE_OUT", "STOPPED", "SPECIAL_EXIT"};
    return active.count(state) > 0;
}

// Slurm's id of a job: "123" or, for an array task, "123_4". Its number part, for ordering.
long long id_number(const std::string& id) {
    try {
        return std::stoll(id.substr(0, id.find('_')));
    } catch (...) {
        return -1;
    }
}
int id_task(const std::string& id) {
    const auto u = id.find('_');
    if (u == std::string::npos) return -1;
    try {
        return std::stoi(id.substr(u + 1));
    } catch (...) {
        return -2;  // "123_[4-9]": a collapsed range, never one of ours under -r
    }
}

// DIR/slurm_job: "NAME TASK [ID]".
struct JobRecord {
    std::string name, id;
    int task = -1;
    bool valid = false;
};
JobRecord read_record(const std::string& dir) {
    JobRecord rec;
    std::string text;
    if (!read_file(dir + "/slurm_job", text)) return rec;
    std::istringstream in(text);
    if (!(in >> rec.name >> rec.task)) return rec;
    in >> rec.id;
    rec.valid = true;
    return rec;
}
void write_record(const std::string& dir, const std::string& name, int task, const std::string& id) {
    std::string text = name + " " + std::to_string(task);
    if (!id.empty()) text += " " + id;
    if (!write_atomically(dir + "/slurm_job", text + "\n"))
        spdlog::warn("slurm: cannot write {}/slurm_job", dir);
}

// perf.cpu_s of DIR/result.json when this attempt wrote it (not older than job.sh), else 0.
double read_cpu_s(const std::string& dir) {
    const double result_t = file_mtime(dir + "/result.json");
    const double script_t = file_mtime(dir + "/job.sh");
    if (result_t < 0 || (script_t >= 0 && result_t + 1e-3 < script_t)) return 0;
    return read_result_cpu_s(dir + "/result.json");
}

std::string format_number(double v) {
    std::ostringstream ss;
    ss.precision(15);
    ss << v;
    return ss.str();
}

}  // namespace

// ---- public helpers ----

std::string slurm_job_prefix(const std::string& db_path) {
    const std::uint64_t h = fnv1a(db_path);  // folded to 32 bits
    const auto folded = static_cast<std::uint32_t>(h ^ (h >> 32));
    char buf[16];
    std::snprintf(buf, sizeof buf, "%08x", folded);
    return std::string("ws-") + buf + "-";
}

SlurmExecutor::SlurmExecutor(SlurmExecutorOptions options) : opt_(std::move(options)) {
    if (opt_.wetsweep.empty() || opt_.wetsweep[0] != '/')
        throw std::invalid_argument("slurm executor: the wetsweep binary must be an absolute path, not '" +
                                    opt_.wetsweep + "'");
    if (opt_.name_prefix.empty()) throw std::invalid_argument("slurm executor: empty job-name prefix");
    for (char c : opt_.name_prefix)
        if (c == '|' || c == ',' || std::isspace(static_cast<unsigned char>(c)))
            throw std::invalid_argument("slurm executor: job-name prefix may not hold '|', ',' or blanks");
    if (opt_.max_jobs < 1) opt_.max_jobs = 1;
    if (!(opt_.poll_interval_s >= 0)) opt_.poll_interval_s = 0;
    if (!(opt_.command_timeout_s > 0)) opt_.command_timeout_s = 20;
}

SlurmExecutor::~SlurmExecutor() {
    try {
        flush();  // the daemon counts these as in flight: do not drop them
    } catch (const std::exception& ex) {
        spdlog::error("slurm: submitting pending jobs at shutdown: {}", ex.what());
    }
}

int SlurmExecutor::capacity() const { return opt_.max_jobs; }

void SlurmExecutor::read_cluster_config() {
    if (config_read_) return;
    config_read_ = true;
    const CommandResult r = run_program({opt_.scontrol, "show", "config"}, opt_.command_timeout_s);
    if (!r.ok()) {
        spdlog::warn("slurm: scontrol show config {}; assuming MaxArraySize 1001", r.describe());
        return;
    }
    for (const auto& line : lines(r.out)) {
        const auto eq = line.find('=');
        if (eq == std::string::npos) continue;
        const std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
        if (key == "MaxArraySize") {
            try {
                max_array_size_ = std::max(1, std::stoi(value));
            } catch (...) {
            }
        } else if (key == "AccountingStorageType") {
            accounting_ = value != "accounting_storage/none";
        }
    }
    spdlog::info("slurm: MaxArraySize {}, accounting {}", max_array_size_, accounting_ ? "on" : "off");
}

void SlurmExecutor::start(const Job& job) {
    if (jobs_.count(job.run_id)) {
        spdlog::error("slurm: run {} is already in flight; second start ignored", job.run_id);
        return;
    }
    if (static_cast<int>(jobs_.size()) >= opt_.max_jobs)
        spdlog::warn("slurm: {} jobs in flight, more than max_jobs {}", jobs_.size() + 1, opt_.max_jobs);
    Tracked t;
    t.job = job;
    t.name = opt_.name_prefix + std::to_string(job.run_id);
    const std::string& d = job.dir;

    // What the attempt runs. Its own time limit is `timeout` (to the second); Slurm's --time is
    // only a backstop. An exit status of 137 after the limit is `timeout`'s KILL: a timeout too.
    std::ostringstream cmd;
    std::vector<std::string> argv =
        job_command_line(opt_.wetsweep, job_run_input(job.resume, job.t_max, opt_.checkpoint_every_s, job.early_stop));
    argv.insert(argv.end(), opt_.run_flags.begin(), opt_.run_flags.end());
    for (std::size_t i = 0; i < argv.size(); ++i) cmd << (i ? " " : "") << shell_quote(argv[i]);
    std::string label = job.label;  // goes into a comment: nothing that could end the line
    for (char& c : label)
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
    std::ostringstream sh;
    sh << "#!/bin/bash\n"
       << "# Written by wetsweep's SlurmExecutor: run " << job.run_id << " (" << label << ")\n"
       << "cd " << shell_quote(d) << " || exit 3\n"
       << "rm -f exit_code exit_code.tmp\n"
       << "hostname >host 2>/dev/null\n";
    if (job.timeout_s > 0) {
        const long long limit = static_cast<long long>(std::ceil(job.timeout_s));
        sh << "SECONDS=0\n"
           << "timeout --kill-after=30 " << limit << " " << cmd.str() << " >stdout.log 2>stderr.log\n"
           << "rc=$?\n"
           << "if [ \"$rc\" -eq 137 ] && [ \"$SECONDS\" -ge " << limit << " ]; then rc=124; fi\n";
    } else {
        sh << cmd.str() << " >stdout.log 2>stderr.log\n"
           << "rc=$?\n";
    }
    sh << "echo \"$rc\" >exit_code.tmp && mv -f exit_code.tmp exit_code\n";

    ::unlink((d + "/exit_code").c_str());
    ::unlink((d + "/exit_code.tmp").c_str());
    ::unlink((d + "/slurm_job").c_str());
    if (!write_atomically(d + "/job.sh", sh.str(), true)) {
        spdlog::error("slurm: cannot write {}/job.sh", d);
        ready_.push_back({job.run_id, JobEnd::Killed, "cannot write job.sh in " + d, 0, ""});
        return;
    }
    auto& tracked = jobs_[job.run_id] = std::move(t);
    if (!(opt_.bundle_window_s > 0)) {
        submit_plain(tracked);
        return;
    }
    if (pending_.empty()) pending_since_ = Clock::now();
    pending_.push_back(job.run_id);
    read_cluster_config();
    const bool full = static_cast<int>(pending_.size()) >= max_array_size_;
    const bool old = std::chrono::duration<double>(Clock::now() - pending_since_).count() >= opt_.bundle_window_s;
    if (full || old) flush();
}

std::vector<std::string> SlurmExecutor::common_sbatch_args(double timeout_s) const {
    std::vector<std::string> a = {opt_.sbatch, "--parsable", "--no-requeue"};
    if (timeout_s > 0) {
        const long long minutes = static_cast<long long>(std::ceil(timeout_s / 60.0)) + 1;
        a.push_back("--time=" + std::to_string(minutes));
    }
    if (!opt_.partition.empty()) a.push_back("--partition=" + opt_.partition);
    return a;
}

namespace {
// sbatch --parsable prints "ID" or "ID;CLUSTER".
std::string parse_job_id(const std::string& out) {
    for (const auto& line : lines(out)) {
        const std::string id = line.substr(0, line.find(';'));
        if (!id.empty() && std::all_of(id.begin(), id.end(), [](char c) { return c >= '0' && c <= '9'; }))
            return id;
    }
    return "";
}
}  // namespace

void SlurmExecutor::submit_plain(Tracked& t) {
    const std::string& d = t.job.dir;
    t.task = -1;
    t.submitted = true;
    write_record(d, t.name, -1, "");
    std::vector<std::string> a = common_sbatch_args(t.job.timeout_s);
    a.push_back("--job-name=" + t.name);
    a.push_back("--chdir=" + d);
    a.push_back("--output=" + d + "/slurm.out");
    for (const auto& x : opt_.sbatch_args) a.push_back(x);
    a.push_back(d + "/job.sh");
    const CommandResult r = run_program(a, opt_.command_timeout_s);
    const std::string id = r.ok() ? parse_job_id(r.out) : "";
    if (id.empty()) {
        t.submit_error = r.ok() ? "no job id in its output '" + trim(r.out) + "'" : r.describe();
        spdlog::warn("slurm: sbatch for run {} failed: {}", t.job.run_id, t.submit_error);
        return;
    }
    t.slurm_id = id;
    write_record(d, t.name, -1, id);
    spdlog::debug("slurm: run {} is job {}", t.job.run_id, id);
}

void SlurmExecutor::submit_array(const std::vector<std::int64_t>& ids) {
    std::vector<Tracked*> ts;
    for (auto id : ids) ts.push_back(&jobs_.at(id));
    const std::string& d0 = ts.front()->job.dir;
    ++bundles_;
    char token[32];
    std::snprintf(token, sizeof token, "%llx", static_cast<unsigned long long>(
                                                   std::chrono::system_clock::now().time_since_epoch().count() / 1000 +
                                                   bundles_));
    const std::string name = opt_.name_prefix + "a" + std::to_string(ts.front()->job.run_id) + "." + token;
    std::ostringstream sh;
    sh << "#!/bin/bash\n"
       << "# Written by wetsweep's SlurmExecutor: " << ts.size() << " runs as one job array\n"
       << "case \"${SLURM_ARRAY_TASK_ID:-}\" in\n";
    double timeout_s = 0;
    bool unlimited = false;
    for (std::size_t i = 0; i < ts.size(); ++i) {
        Tracked& t = *ts[i];
        t.name = name;
        t.task = static_cast<int>(i);
        t.submitted = true;
        write_record(t.job.dir, name, t.task, "");
        sh << i << ") d=" << shell_quote(t.job.dir) << " ;;\n";
        if (t.job.timeout_s > 0) timeout_s = std::max(timeout_s, t.job.timeout_s);
        else unlimited = true;
    }
    sh << "*) echo \"no job for array task ${SLURM_ARRAY_TASK_ID:-}\" >&2; exit 3 ;;\n"
       << "esac\n"
       << "cd \"$d\" || exit 3\n"
       << "exec /bin/bash ./job.sh >>slurm.out 2>&1\n";
    const std::string script = d0 + "/array.sh";
    std::string error;
    std::string array_id;
    if (!write_atomically(script, sh.str(), true)) {
        error = "cannot write " + script;
    } else {
        std::vector<std::string> a = common_sbatch_args(unlimited ? 0 : timeout_s);
        const int n = static_cast<int>(ts.size());
        a.push_back("--job-name=" + name);
        a.push_back("--array=0-" + std::to_string(n - 1) + "%" + std::to_string(std::min(n, opt_.max_jobs)));
        a.push_back("--output=/dev/null");
        for (const auto& x : opt_.sbatch_args) a.push_back(x);
        a.push_back(script);
        const CommandResult r = run_program(a, opt_.command_timeout_s);
        array_id = r.ok() ? parse_job_id(r.out) : "";
        if (array_id.empty()) error = r.ok() ? "no job id in its output '" + trim(r.out) + "'" : r.describe();
    }
    if (!error.empty()) {
        spdlog::warn("slurm: sbatch of an array of {} runs failed: {}", ts.size(), error);
        for (Tracked* t : ts) t->submit_error = error;
        return;
    }
    for (Tracked* t : ts) {
        t->slurm_id = array_id + "_" + std::to_string(t->task);
        write_record(t->job.dir, name, t->task, t->slurm_id);
    }
    spdlog::debug("slurm: {} runs are array job {}", ts.size(), array_id);
}

void SlurmExecutor::flush() {
    if (pending_.empty()) return;
    read_cluster_config();
    std::vector<std::int64_t> all;
    all.swap(pending_);
    const std::size_t chunk = static_cast<std::size_t>(std::max(1, max_array_size_));
    for (std::size_t b = 0; b < all.size(); b += chunk) {
        std::vector<std::int64_t> part(all.begin() + static_cast<std::ptrdiff_t>(b),
                                       all.begin() + static_cast<std::ptrdiff_t>(std::min(all.size(), b + chunk)));
        if (part.size() == 1) submit_plain(jobs_.at(part.front()));
        else submit_array(part);
    }
    // Cancels asked for while they waited to be submitted.
    for (auto id : all) {
        auto it = jobs_.find(id);
        if (it != jobs_.end() && it->second.cancel_requested) send_cancel(it->second);
    }
}

bool SlurmExecutor::query_queue(std::vector<Row>& rows) {
    rows.clear();
    const CommandResult r =
        run_program({opt_.squeue, "-h", "-r", "-t", "all", "--me", "-o", "%i|%j|%T|%N"}, opt_.command_timeout_s);
    if (!r.ok()) {
        spdlog::warn("slurm: squeue {}; no job is judged this round", r.describe());
        return false;
    }
    for (const auto& line : lines(r.out)) {
        const auto f = split(line, '|');
        if (f.size() < 3) continue;
        Row row{trim(f[0]), trim(f[1]), trim(f[2]), f.size() > 3 ? trim(f[3]) : ""};
        if (row.name.compare(0, opt_.name_prefix.size(), opt_.name_prefix) != 0) continue;
        // Long state names; squeue may append a reason ("CANCELLED by 0").
        row.state = row.state.substr(0, row.state.find(' '));
        rows.push_back(std::move(row));
    }
    return true;
}

void SlurmExecutor::send_cancel(Tracked& t) {
    if (t.slurm_id.empty()) return;
    const CommandResult r = run_program({opt_.scancel, t.slurm_id}, opt_.command_timeout_s);
    if (r.ok()) {
        t.cancel_sent = true;
        spdlog::info("slurm: canceled run {} (job {})", t.job.run_id, t.slurm_id);
    } else {
        spdlog::warn("slurm: scancel {} for run {} {}; trying again at the next poll", t.slurm_id, t.job.run_id,
                     r.describe());
    }
}

void SlurmExecutor::cancel(std::int64_t run_id) {
    auto it = jobs_.find(run_id);
    if (it == jobs_.end()) return;
    Tracked& t = it->second;
    t.cancel_requested = true;
    const auto p = std::find(pending_.begin(), pending_.end(), run_id);
    if (p != pending_.end()) {  // never submitted: nothing to tell Slurm
        pending_.erase(p);
        ready_.push_back({run_id, JobEnd::Canceled, "canceled before submission", 0, ""});
        jobs_.erase(it);
        return;
    }
    send_cancel(t);
}

Finished SlurmExecutor::finish(const Tracked& t, const std::string& state, const std::string& sacct_state) const {
    Finished f;
    f.run_id = t.job.run_id;
    f.cpu_s = read_cpu_s(t.job.dir);
    f.host = t.host;
    if (f.host.empty()) {
        std::string h;
        if (read_file(t.job.dir + "/host", h)) f.host = trim(h);
    }
    std::string text;
    const bool have_code = read_file(t.job.dir + "/exit_code", text);
    int code = -1;
    if (have_code) {
        try {
            code = std::stoi(trim(text));
        } catch (...) {
            code = -1;
        }
    }
    if (t.cancel_requested) {
        f.end = JobEnd::Canceled;
        f.detail = have_code ? "canceled (exit code " + trim(text) + ")" : "canceled";
        return f;
    }
    if (have_code && code < 0) {
        f.end = JobEnd::Killed;
        f.detail = "unreadable exit_code file";
        return f;
    }
    if (have_code) {
        if (code == 0) {
            f.end = JobEnd::Succeeded;
            f.detail = "exit code 0";
        } else if (code == 124) {
            f.end = JobEnd::TimedOut;
            f.detail = "timed out after " + format_number(std::ceil(t.job.timeout_s)) + " s";
        } else if (code > 128 && code < 160) {
            f.end = JobEnd::Killed;
            f.detail = "signal " + std::to_string(code - 128);
        } else {
            f.end = JobEnd::EngineError;
            f.detail = "exit code " + std::to_string(code);
        }
        return f;
    }
    const std::string& s = !state.empty() ? state : sacct_state;
    if (s == "TIMEOUT" || s == "DEADLINE") {
        f.end = JobEnd::TimedOut;
        f.detail = s;
    } else if (state.empty() && sacct_state.empty()) {
        f.end = JobEnd::Killed;
        f.detail = "vanished from queue without exit code";
    } else {
        f.end = JobEnd::Killed;
        f.detail = s == "CANCELLED" ? "CANCELLED outside wetsweep" : s + " without exit code";
    }
    return f;
}

std::vector<Finished> SlurmExecutor::poll() {
    std::vector<Finished> out;
    poll_queue(out);
    for (const auto& f : out)
        spdlog::info("slurm: run {} ended: {} ({})", f.run_id, to_string(f.end), f.detail);
    return out;
}

void SlurmExecutor::poll_queue(std::vector<Finished>& out) {
    flush();
    out.swap(ready_);
    // Jobs adopted after they had ended: no need to ask the queue.
    for (auto it = jobs_.begin(); it != jobs_.end();) {
        if (it->second.ended_at_adopt) {
            out.push_back(finish(it->second, it->second.last_state, ""));
            it = jobs_.erase(it);
        } else {
            ++it;
        }
    }
    if (jobs_.empty()) return;
    const auto now = Clock::now();
    if (have_last_query_ && std::chrono::duration<double>(now - last_query_).count() < opt_.poll_interval_s)
        return;
    have_last_query_ = true;
    last_query_ = now;
    std::vector<Row> rows;
    if (!query_queue(rows)) return;
    last_query_ = Clock::now();

    std::map<std::string, const Row*> by_id;
    for (const auto& r : rows) by_id[r.id] = &r;
    // The newest active row under a name (and array task) for jobs whose id is not known.
    auto find_by_name = [&](const Tracked& t) -> const Row* {
        const Row* best = nullptr;
        for (const auto& r : rows) {
            if (r.name != t.name || id_task(r.id) != t.task || !is_active(r.state)) continue;
            if (!best || id_number(r.id) > id_number(best->id)) best = &r;
        }
        return best;
    };

    std::vector<std::int64_t> vanished;  // no row and no exit code, for the second time
    for (auto it = jobs_.begin(); it != jobs_.end();) {
        Tracked& t = it->second;
        if (!t.submitted) {  // waits in pending_ (cannot happen after flush, kept for safety)
            ++it;
            continue;
        }
        if (t.slurm_id.empty()) {
            const Row* r = find_by_name(t);
            if (r) {
                spdlog::info("slurm: run {} found in the queue as job {} ({})", t.job.run_id, r->id, r->state);
                t.slurm_id = r->id;
                t.submit_error.clear();
                write_record(t.job.dir, t.name, t.task, t.slurm_id);
                if (t.cancel_requested && !t.cancel_sent) send_cancel(t);
            } else if (!t.submit_error.empty()) {
                out.push_back({t.job.run_id, t.cancel_requested ? JobEnd::Canceled : JobEnd::Killed,
                               t.cancel_requested ? "canceled" : "sbatch failed: " + t.submit_error, 0, ""});
                it = jobs_.erase(it);
                continue;
            }
        }
        const auto row_it = t.slurm_id.empty() ? by_id.end() : by_id.find(t.slurm_id);
        const Row* row = row_it == by_id.end() ? nullptr : row_it->second;
        if (row && is_active(row->state)) {
            if (!row->node.empty() && row->node != "(null)") t.host = row->node;
            t.last_state = row->state;
            t.rounds_without_exit_code = 0;
            if (t.cancel_requested && !t.cancel_sent) send_cancel(t);
            ++it;
            continue;
        }
        if (row) {
            t.last_state = row->state;
            if (!row->node.empty() && row->node != "(null)") t.host = row->node;
        }
        // Ended (a final state) or gone from the queue.
        if (!t.cancel_requested && !path_exists(t.job.dir + "/exit_code") && t.rounds_without_exit_code == 0) {
            t.rounds_without_exit_code = 1;  // the file may not be visible yet: look once more
            ++it;
            continue;
        }
        if (!row && !t.cancel_requested && !path_exists(t.job.dir + "/exit_code")) {
            vanished.push_back(t.job.run_id);
            ++it;
            continue;
        }
        out.push_back(finish(t, row ? row->state : "", ""));
        it = jobs_.erase(it);
    }

    if (!vanished.empty()) {
        std::map<std::string, std::string> sacct_states;
        read_cluster_config();
        if (accounting_) {
            std::string ids;
            for (auto id : vanished) {
                const auto& t = jobs_.at(id);
                if (t.slurm_id.empty()) continue;
                if (!ids.empty()) ids += ",";
                ids += t.slurm_id;
            }
            if (!ids.empty()) {
                const CommandResult r = run_program(
                    {opt_.sacct, "-n", "-P", "-X", "-j", ids, "-o", "JobID,State"}, opt_.command_timeout_s);
                if (r.ok()) {
                    for (const auto& line : lines(r.out)) {
                        const auto f = split(line, '|');
                        if (f.size() >= 2) sacct_states[trim(f[0])] = trim(f[1]).substr(0, trim(f[1]).find(' '));
                    }
                } else if (r.err.find("disabled") != std::string::npos) {
                    spdlog::info("slurm: sacct {}; not asking it again", r.describe());
                    accounting_ = false;
                } else {
                    spdlog::warn("slurm: sacct {}", r.describe());
                }
            }
        }
        for (auto id : vanished) {
            auto it = jobs_.find(id);
            const auto s = sacct_states.find(it->second.slurm_id);
            out.push_back(finish(it->second, "", s == sacct_states.end() ? "" : s->second));
            jobs_.erase(it);
        }
    }
}

std::vector<std::int64_t> SlurmExecutor::adopt(const std::vector<Job>& in_flight) {
    std::vector<std::int64_t> adopted;
    if (in_flight.empty()) return adopted;
    std::vector<Row> rows;
    bool queue_ok = false;
    for (int attempt = 0; attempt < 3 && !queue_ok; ++attempt) {
        if (attempt) ::usleep(500000);
        queue_ok = query_queue(rows);
    }
    have_last_query_ = true;
    last_query_ = Clock::now();
    for (const Job& job : in_flight) {
        if (jobs_.count(job.run_id)) {
            adopted.push_back(job.run_id);
            continue;
        }
        Tracked t;
        t.job = job;
        t.submitted = true;
        const JobRecord rec = read_record(job.dir);
        if (rec.valid && rec.name.compare(0, opt_.name_prefix.size(), opt_.name_prefix) == 0) {
            t.name = rec.name;
            t.task = rec.task;
            t.slurm_id = rec.id;
        } else {
            t.name = opt_.name_prefix + std::to_string(job.run_id);
            t.task = -1;
        }
        const bool have_code = path_exists(job.dir + "/exit_code");
        if (!queue_ok) {  // cannot tell: follow it; polls will sort it out
            jobs_[job.run_id] = std::move(t);
            adopted.push_back(job.run_id);
            continue;
        }
        const Row* row = nullptr;
        if (!t.slurm_id.empty()) {
            for (const auto& r : rows)
                if (r.id == t.slurm_id) row = &r;
        } else {
            for (const auto& r : rows) {
                if (r.name != t.name || id_task(r.id) != t.task || !is_active(r.state)) continue;
                if (!row || id_number(r.id) > id_number(row->id)) row = &r;
            }
            if (row) {
                t.slurm_id = row->id;
                write_record(job.dir, t.name, t.task, t.slurm_id);
            }
        }
        if (row && !row->node.empty() && row->node != "(null)") t.host = row->node;
        if (row && is_active(row->state)) {
            t.last_state = row->state;
            spdlog::info("slurm: adopted run {} (job {}, {})", job.run_id, t.slurm_id, row->state);
        } else if (have_code || row) {
            // Ended while no daemon watched: the next poll() reports it.
            t.ended_at_adopt = true;
            t.last_state = row ? row->state : "";
            spdlog::info("slurm: adopted run {}, which has ended{}", job.run_id,
                         row ? " (" + row->state + ")" : "");
        } else {
            spdlog::info("slurm: run {} is not in the queue and left no exit code: not adopted", job.run_id);
            continue;
        }
        jobs_[job.run_id] = std::move(t);
        adopted.push_back(job.run_id);
    }
    if (!queue_ok) spdlog::warn("slurm: squeue failed; adopted all {} jobs to be safe", adopted.size());
    return adopted;
}

}  // namespace wetsweep
