// The life cycles of what the store holds, as types. Strings exist only where a state crosses
// a boundary (the SQLite columns, archives, the API's JSON, CSV): to_string and parse_* below
// are the one conversion each way, and an unknown string is refused (parse_* throws
// StateError naming it) instead of being read as some default.
//
//   studies and points: queued -> running -> complete | failed | canceled
//   runs:               queued -> running -> done | failed | canceled (and back to queued:
//                       a retry, a daemon restart, a continuation to a longer horizon)
#pragma once

#include <optional>
#include <stdexcept>
#include <string>

#include "orchestrator/measure/outcome.hpp"

namespace wetsweep {

class StateError : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

// A study's or a point's status (the same vocabulary).
enum class WorkStatus { Queued, Running, Complete, Failed, Canceled };
enum class RunStatus { Queued, Running, Done, Failed, Canceled };

const char* to_string(WorkStatus s);
const char* to_string(RunStatus s);
// what names the field in the error ("study status", "runs[3].status", ...).
WorkStatus parse_work_status(const std::string& s, const std::string& what = "status");
RunStatus parse_run_status(const std::string& s, const std::string& what = "status");

// A run's verdict as stored: none (a run not done, or no second opinion) is the empty word.
std::optional<Outcome> parse_outcome(const std::string& s, const std::string& what = "outcome");
std::string outcome_text(const std::optional<Outcome>& o);  // "" for none

// In JSON a state is its word, never the enum's number (nlohmann_json finds these by argument-
// dependent lookup; declared as templates so that this header needs no JSON header).
template <class Json> void to_json(Json& j, WorkStatus s) { j = to_string(s); }
template <class Json> void to_json(Json& j, RunStatus s) { j = to_string(s); }
template <class Json> void to_json(Json& j, Outcome o) { j = to_string(o); }

// After it nothing more is scheduled for the study or point.
constexpr bool is_terminal(WorkStatus s) {
    return s == WorkStatus::Complete || s == WorkStatus::Failed || s == WorkStatus::Canceled;
}
constexpr bool is_active(WorkStatus s) { return s == WorkStatus::Queued || s == WorkStatus::Running; }
// A run still to come for the points that want it (queued or being computed).
constexpr bool is_open(RunStatus s) { return s == RunStatus::Queued || s == RunStatus::Running; }

}  // namespace wetsweep
