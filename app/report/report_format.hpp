// Text formatting of `wetsweep report`: numbers with their errors and intervals as a reader
// expects them, Markdown table cells, gnuplot's enhanced text, times.
#pragma once

#include <string>

namespace wetsweep::app::report {

extern const char* const kDash;  // an em dash: a number that does not exist
extern const char* const kInfinity;
extern const char* const kPlusMinus;

bool finite(double x);
std::string significant(double x, int digits = 4);  // "%.*g"; a dash when not finite
std::string fixed(double x, int decimals);          // "%.*f"; a dash when not finite
// Decimals that show an uncertainty of size err with two significant digits; -1 without one.
int decimals_for(double err);
// "12.34 ± 0.56"; without an error, the value alone with 5 significant digits.
std::string value_with_error(double v, double err);
// "[1.60, 2.24]", "[1.60, ∞)"; the decimals follow the interval's width.
std::string interval(double lo, double hi);
// A value shown with the decimals of its interval's bounds.
std::string value_in(double v, double lo, double hi);
// Text inside a Markdown table cell: no pipes, no line breaks.
std::string markdown_cell(const std::string& s);
std::string utc_time(double unix_s);  // "2025-03-01 12:00:05 UTC"
std::string duration(double s);       // "42.0 s", "300 s (5.0 min)", ...
// "E_cb" -> "E_{cb}", "E_cb/s_cb" -> "E_{cb}/s_{cb}" (gnuplot's enhanced text).
std::string gnuplot_name(const std::string& name);

}  // namespace wetsweep::app::report
