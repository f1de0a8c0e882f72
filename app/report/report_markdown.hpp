// The report's Markdown (report.md): studies, summary, notes, points, fitted constants,
// collapse, sections, runs, files.
#pragma once

#include <string>

#include "app/report/report_model.hpp"
#include "app/report/report_plots.hpp"

namespace wetsweep::app::report {

std::string make_markdown(const ReportData& rep, const ReportOutput& out, const PlotSet& plots);

}  // namespace wetsweep::app::report
