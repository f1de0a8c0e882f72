// A study id given on the command line: what `submit`, `status`, `cancel`, `export` and
// `report` accept (the API's own rule for path ids is in server/routes.cpp).
#pragma once

#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string>

namespace wetsweep::app {

// A positive decimal integer; anything else throws std::invalid_argument naming the text.
inline std::int64_t parse_study_id(const std::string& s) {
    std::size_t used = 0;
    long long v = 0;
    try {
        v = std::stoll(s, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (s.empty() || used != s.size() || v < 1)
        throw std::invalid_argument("study id must be a positive integer, got '" + s + "'");
    return v;
}

}  // namespace wetsweep::app
