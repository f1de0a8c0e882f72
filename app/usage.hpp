// The usage text of every subcommand, in one table (app/usage.cpp): what `wetsweep CMD --help`
// prints on stdout, and what follows the error line of a command given a bad option.
#pragma once

#include <stdexcept>
#include <string>

namespace wetsweep::app {

// Bad command-line usage (an unknown option, a missing value or argument): the command prints
// the message, then its usage, and exits 2.
struct UsageError : std::invalid_argument {
    using std::invalid_argument::invalid_argument;
};

// The one-line summary and the full usage text ("usage: wetsweep CMD ...", then the options)
// of a subcommand; nullptr for a name that is not one.
const char* command_summary(const std::string& cmd);
const char* command_usage(const std::string& cmd);

// Prints "error: MESSAGE" and the command's usage on stderr; returns 2, the exit code of bad input.
int usage_error(const std::string& cmd, const std::string& message);

}  // namespace wetsweep::app
