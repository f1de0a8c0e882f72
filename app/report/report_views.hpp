// Views of `wetsweep report`'s data shared by its renderers: how a section and a model are
// named, the notes on what is surprising, the totals of the runs.
#pragma once

#include <string>
#include <vector>

#include "app/report/report_model.hpp"
#include "orchestrator/measure/fits.hpp"

namespace wetsweep::app::report {

// "h = 5, E_cb = 0.375, s_cb = 0.0625" (gnuplot: in its enhanced text).
std::string fixed_text(const SectionInfo& s, bool gnuplot);
const char* section_letter(const std::string& varied);  // "(a)" .. "(d)" as in engine/MODEL.md
const char* section_theory(const std::string& varied);  // what the theory says of its line
std::string model_name(const Fit& f);                   // "master model", "section (b) (h varied, ...)"

// One section (h, E_cb or s_cb varied) measured at several L: the same fixed parameters but L.
struct SectionAtSizes {
    std::string varied;
    std::string fixed_but_L;          // "h = 5, s_cb = 0.0625"
    std::vector<const Fit*> by_L;     // the section's fits, by increasing L
};
// Every section of h, E_cb or s_cb that the fits hold at two or more values of L.
std::vector<SectionAtSizes> sections_at_sizes(const FitReport& fr);
double section_L(const Fit& f);  // the L a section of h, E_cb or s_cb holds fixed; NaN if none

// The notes: unfinished studies, sections and models that disagree with the theory, points
// that are unbracketed, off the collapse or wider than asked, failed runs and plot errors.
std::vector<std::string> make_notes(const ReportData& rep, const std::vector<std::string>& plot_errors);

// The distinct runs, counted once however many points or studies share them.
struct RunTotals {
    double cpu_s = 0, first_start = 0, last_end = 0;
    double point_cpu_s = 0;  // the points' own totals (a shared run counted in each)
    int done = 0, undecided = 0, failed = 0, other = 0, flowing = 0, arrested = 0;
};
RunTotals run_totals(const ReportData& rep);

}  // namespace wetsweep::app::report
