#include "orchestrator/store/states.hpp"

namespace wetsweep {

const char* to_string(WorkStatus s) {
    switch (s) {
        case WorkStatus::Queued: return "queued";
        case WorkStatus::Running: return "running";
        case WorkStatus::Complete: return "complete";
        case WorkStatus::Failed: return "failed";
        case WorkStatus::Canceled: return "canceled";
    }
    throw StateError("no such status");
}

const char* to_string(RunStatus s) {
    switch (s) {
        case RunStatus::Queued: return "queued";
        case RunStatus::Running: return "running";
        case RunStatus::Done: return "done";
        case RunStatus::Failed: return "failed";
        case RunStatus::Canceled: return "canceled";
    }
    throw StateError("no such run status");
}

WorkStatus parse_work_status(const std::string& s, const std::string& what) {
    for (WorkStatus v : {WorkStatus::Queued, WorkStatus::Running, WorkStatus::Complete, WorkStatus::Failed,
                         WorkStatus::Canceled})
        if (s == to_string(v)) return v;
    throw StateError(what + ": '" + s + "' is not one of queued, running, complete, failed, canceled");
}

RunStatus parse_run_status(const std::string& s, const std::string& what) {
    for (RunStatus v : {RunStatus::Queued, RunStatus::Running, RunStatus::Done, RunStatus::Failed, RunStatus::Canceled})
        if (s == to_string(v)) return v;
    throw StateError(what + ": '" + s + "' is not one of queued, running, done, failed, canceled");
}

std::optional<Outcome> parse_outcome(const std::string& s, const std::string& what) {
    if (s.empty()) return std::nullopt;
    Outcome o = Outcome::Undecided;
    if (!outcome_from_string(s, o))
        throw StateError(what + ": '" + s + "' is not one of flowing, arrested, undecided");
    return o;
}

std::string outcome_text(const std::optional<Outcome>& o) { return o ? to_string(*o) : ""; }

}  // namespace wetsweep
