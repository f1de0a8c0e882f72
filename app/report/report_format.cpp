#include "app/report/report_format.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>

namespace wetsweep::app::report {

const char* const kDash = "\xE2\x80\x94";
const char* const kInfinity = "\xE2\x88\x9E";
const char* const kPlusMinus = "\xC2\xB1";

bool finite(double x) { return std::isfinite(x); }

std::string significant(double x, int sig) {
    if (!finite(x)) return kDash;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", sig, x);
    return buf;
}

std::string fixed(double x, int decimals) {
    if (!finite(x)) return kDash;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", std::clamp(decimals, 0, 15), x);
    return buf;
}

int decimals_for(double err) {
    if (!(finite(err) && err > 0)) return -1;
    return std::clamp(1 - static_cast<int>(std::floor(std::log10(err))), 0, 15);
}

std::string value_with_error(double v, double err) {
    if (!finite(v)) return kDash;
    const int d = decimals_for(err);
    if (d < 0) return significant(v, 5);
    return fixed(v, d) + " " + kPlusMinus + " " + fixed(err, d);
}

std::string interval(double lo, double hi) {
    if (!finite(lo) && !finite(hi)) return kDash;
    if (finite(lo) && hi == std::numeric_limits<double>::infinity())
        return "[" + significant(lo, 4) + ", " + kInfinity + ")";
    if (!finite(lo) || !finite(hi)) return kDash;
    const int d = decimals_for((hi - lo) / 4);
    if (d < 0) return "[" + significant(lo, 5) + ", " + significant(hi, 5) + "]";
    return "[" + fixed(lo, d) + ", " + fixed(hi, d) + "]";
}

std::string value_in(double v, double lo, double hi) {
    if (!finite(v)) return kDash;
    if (!(finite(lo) && finite(hi))) return significant(v, 4);
    const int d = decimals_for((hi - lo) / 4);
    return d < 0 ? significant(v, 5) : fixed(v, d);
}

std::string markdown_cell(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '|')
            o += "\\|";
        else if (c == '\n' || c == '\r')
            o += ' ';
        else
            o += c;
    }
    return o;
}

std::string utc_time(double unix_s) {
    if (!(finite(unix_s) && unix_s > 0)) return kDash;
    const std::time_t t = static_cast<std::time_t>(unix_s);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[64];
    std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
    return buf;
}

std::string duration(double s) {
    if (!finite(s) || s < 0) return kDash;
    char buf[96];
    if (s < 120)
        std::snprintf(buf, sizeof buf, "%.1f s", s);
    else if (s < 2 * 3600)
        std::snprintf(buf, sizeof buf, "%.0f s (%.1f min)", s, s / 60);
    else
        std::snprintf(buf, sizeof buf, "%.0f s (%.2f h)", s, s / 3600);
    return buf;
}

std::string gnuplot_name(const std::string& name) {
    std::string o;
    for (std::size_t i = 0; i < name.size(); ++i) {
        if (name.compare(i, 3, "_cb") == 0) {
            o += "_{cb}";
            i += 2;
        } else {
            o += name[i];
        }
    }
    return o;
}

}  // namespace wetsweep::app::report
