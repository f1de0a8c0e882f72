// The data model of `wetsweep report`: what is loaded from the store for the studies asked
// for, and which points the fits use (orchestrator/views/fit_points.hpp, the API's rule).
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "orchestrator/measure/fits.hpp"
#include "orchestrator/store/store.hpp"

namespace wetsweep::app::report {

// A study id the store does not hold, and the like: nothing is written.
struct ReportInputError : std::invalid_argument {
    using std::invalid_argument::invalid_argument;
};

struct PointInfo {
    PointRow row;
    std::int64_t study_id = 0;
    std::vector<RunRow> runs;                                     // linked runs (no series), by id
    double tolerance = std::numeric_limits<double>::quiet_NaN();  // the estimator's requested relative half-width
    double C_f = std::numeric_limits<double>::quiet_NaN();        // mean C_f of the flowing runs nearest F_ex
    int n_C_f = 0;
    std::int64_t same_as = 0;  // another point (same parameters and seed) stands for this one in the fits
    bool fitted = false;       // given to fit_all
};

struct StudyInfo {
    StudyRow row;
    std::vector<std::size_t> points;  // indices into ReportData::points
};

struct ReportData {
    std::vector<StudyInfo> studies;
    std::vector<PointInfo> points;
    std::map<std::int64_t, RunRow> runs;              // every distinct run, by id
    std::map<std::int64_t, std::size_t> point_index;  // point id -> index
    FitReport fits;
    // The fits on the points at the largest L alone, when the fitted points have several L:
    // whether the master model holds where finite-size effects are smallest. The largest L
    // whose points fix the master model alone (its 3 constants and a degree of freedom); the
    // larger ones passed over, with their numbers of points.
    int n_L_values = 0;
    double largest_L = std::numeric_limits<double>::quiet_NaN();
    std::vector<std::pair<double, int>> larger_L_too_few;
    FitReport fits_largest_L;
    // When the points at largest_L are in more than one box (H), each box alone as well: a
    // section is one box (MODEL.md), and a box whose flows stay clear of its lid should give
    // the constants of the others. Empty when all are in one box, when the box follows h one
    // to one (H = 1.5 h: one geometry), or when a box is not known.
    struct BoxFit {
        double H = std::numeric_limits<double>::quiet_NaN();
        int n_points = 0;
        bool enough = false;  // the master model fixed (3 constants and a degree of freedom)
        FitReport fits;       // shown only when enough
    };
    std::vector<BoxFit> largest_L_by_box;
};

// Reads the studies in one read transaction (a consistent snapshot of a store the daemon is
// filling) and fits their points; ReportInputError names an unknown study.
ReportData load_report(Store& store, const std::vector<std::int64_t>& ids);

double rel_half_width(const PointRow& p);  // (hi - lo) / 2 / F_ex, NaN when unknown
bool bracketed_interval(const PointRow& p);
std::string point_params(const PointRow& p);  // "L = 6, h = 2, E_cb = 0.375, s_cb = 0.0625"
std::string point_name(const PointRow& p);    // "point 7 (L = ...)"

}  // namespace wetsweep::app::report
