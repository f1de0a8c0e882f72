// Runs each job as a child process of the daemon: fork, then exec of the wetsweep binary in
// the job's directory, stdout and stderr to stdout.log and stderr.log there. The children die
// with the daemon (PR_SET_PDEATHSIG), so a restarted daemon never finds an orphan still
// writing a checkpoint it is about to resume. CPU time per attempt comes from wait4's rusage.
#pragma once

#include <sys/resource.h>
#include <sys/types.h>

#include <map>
#include <string>

#include "orchestrator/executors/executor.hpp"

namespace wetsweep {

struct LocalExecutorOptions {
    std::string wetsweep_binary;     // absolute path of the executable the children run
    int workers = 1;                 // jobs at once
    double checkpoint_every_s = 30;  // passed to the children
};

class LocalExecutor : public Executor {
public:
    explicit LocalExecutor(LocalExecutorOptions opt);
    ~LocalExecutor() override;  // kills what still runs
    int capacity() const override { return opt_.workers; }
    void start(const Job& job) override;
    std::vector<Finished> poll() override;
    void cancel(std::int64_t run_id) override;
    std::vector<std::int64_t> adopt(const std::vector<Job>&) override { return {}; }
    std::vector<Finished> stop() override;  // kills and reaps every child

private:
    struct Child {
        pid_t pid;
        double started;  // steady clock, seconds
        double timeout_s;
        bool canceled = false, timed_out = false, stopped = false;
    };
    // The child's end once wait4 returned r (its pid, or -1) with status and ru.
    Finished ended(std::int64_t run_id, const Child& c, pid_t r, int status, const rusage& ru) const;
    LocalExecutorOptions opt_;
    std::string host_;
    std::map<std::int64_t, Child> children_;
};

}  // namespace wetsweep
