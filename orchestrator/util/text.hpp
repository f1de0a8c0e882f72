// Small text helpers shared by the executors, the API and the command line.
#pragma once

#include <string>
#include <string_view>

namespace wetsweep {

// s without the leading and trailing characters of ws.
inline std::string trim(std::string_view s, std::string_view ws = " \t\r\n") {
    const std::size_t a = s.find_first_not_of(ws);
    if (a == std::string_view::npos) return "";
    return std::string(s.substr(a, s.find_last_not_of(ws) - a + 1));
}

// A word for a POSIX shell: as it is when it has only safe characters, else in single quotes
// (nothing in it is expanded).
inline std::string shell_quote(std::string_view s) {
    if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=./:,@%") ==
                          std::string_view::npos)
        return std::string(s);
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

}  // namespace wetsweep
