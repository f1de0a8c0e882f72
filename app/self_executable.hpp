// The absolute path of the running wetsweep binary: the program a daemon's children run.
#pragma once

#include <unistd.h>

#include <climits>
#include <string>

namespace wetsweep::app {

inline std::string self_executable() {
    char buf[PATH_MAX] = {};
    const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
}

}  // namespace wetsweep::app
