// The plots of `wetsweep report`, drawn by gnuplot: one per section, F_ex L against 1/L per
// section of L, the measured C_f against L, the collapse, E_y(t) of the runs. Each PNG under DIR/plots/ has its script (NAME.gp) and data files beside it.
#pragma once

#include <string>
#include <vector>

#include "app/report/report_model.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep::app::report {

// Where the report is written and what it has written so far (relative to out).
struct ReportOutput {
    std::string db_abs, out, command, generated_at;
    std::vector<std::string> written;
    std::vector<std::string> plot_errors;
};

// The PNG terminal line: pngcairo when this gnuplot has it, else the libgd png terminal.
struct Terminal {
    bool cairo = true;
    std::string line(int w, int h, int font = 12) const;
    // An RGB colour with transparency alpha (0 opaque .. 255 invisible) where supported.
    std::string colour(const std::string& rgb, int alpha) const;
};
// Throws (with what to install) when gnuplot or a PNG terminal is missing.
Terminal find_terminal();

struct SectionPlot {
    const Fit* fit = nullptr;
    std::string name;  // file stem; empty if not drawn
    bool drawn = false;
};

struct EyPage {
    std::string name;
    std::vector<std::int64_t> point_ids;
    bool drawn = false;
};

struct FiniteSizePlot {
    std::string name;  // file stem; empty if not drawn
    bool drawn = false;
};

// The survival plot of one point: fraction of runs not yet called arrested against t, one line
// per amplitude (orchestrator/measure/horizons.hpp, survival_curves).
struct SurvivalPlot {
    std::int64_t point_id = 0;
    std::string name;
    int amplitudes = 0, shown = 0;  // amplitudes with done runs, and those drawn (nearest F_ex)
    bool drawn = false;
};

struct PlotSet {
    std::vector<SectionPlot> sections;  // one per section fit, in the fits' order
    std::vector<FiniteSizePlot> finite_size;  // one per FitReport::finite_size, in its order
    bool C_f_L = false;                  // measured C_f against L
    bool collapse = false;
    std::vector<EyPage> ey;
    std::vector<SurvivalPlot> survival;
    std::vector<std::string> notes;  // what the plots could not show
};

// Draws every plot into out.out/plots; the store is read for the runs' series.
PlotSet draw_plots(Store& store, const ReportData& rep, ReportOutput& out, const Terminal& term);

}  // namespace wetsweep::app::report
