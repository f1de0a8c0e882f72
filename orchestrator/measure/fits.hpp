// Collapse fits of the phase boundary: the power-balance theory of engine/MODEL.md fitted to
// the F_ex measured at grid points (L, h, E_cb, s_cb). Plain structs in, plain structs out; the
// linear algebra (Eigen) stays in fits.cpp and orchestrator/measure/fit_json.hpp turns a FitReport into JSON.
//
// ## The fitted quantity and its weights
// Each point brings F_ex and its 95% interval [lo, hi]. The fits work with y = F_ex L, the
// forcing's power scale, whose interval is [lo L, hi L]. The interval of the adaptive estimator
// is slightly asymmetric; its half-width stands for a Gaussian error,
//     sigma = (hi - lo) / (2 * 1.96) * L,
// and every fit is a weighted least-squares fit with weights 1 / sigma^2.
//
// ## The models (F_ex L = y)
//   naive    y = a E_cb + b h                                    constants a, b
//   master   y = (1 + chi h / s_cb) a~ E_cb + b~ h                constants a~, chi, b~
//            fitted as linear in (a~, a~chi, b~) with the regressors E_cb, E_cb h / s_cb, h;
//            chi = (a~chi) / a~ with its error propagated from the covariance (to first order).
//            The constants are listed as a~, chi, b~, a~chi.
//   section  y = intercept + slope x, x the one parameter that varies:
//            section:L     h, E_cb, s_cb fixed (theory: slope 0, F_ex L constant; the weighted
//                          mean of y and a test of slope = 0 are reported as well);
//            section:h     L, E_cb, s_cb fixed (theory: slope chi a~ E_cb / s_cb + b~);
//            section:E_cb  L, h, s_cb fixed (theory: slope (1 + chi h / s_cb) a~, intercept b~ h);
//            section:s_cb  L, h and R = E_cb / s_cb fixed, E_cb = R s_cb varies with s_cb
//                          (theory: slope a~ R, intercept (a~ chi R + b~) h).
//   finite size  every section of L also gets F_ex L = c0 + c1 / L (+ c2 / L^2 when an F-test
//            asks for it), FitReport::finite_size (FiniteSizeFit below).
// fit_all() finds the sections by itself: points whose other three parameters agree (to a
// relative 1e-9) and that sit in the same box form one, if it has at least two points and two
// values of the varied one. The same box: the same H, or, along h only, the same H / h (the
// box that grows with the bed, H = 1.5 h by default, against the literature's fixed box, whose
// low ceiling the bed can touch at small h); the box is named among the fixed
// parameters ("H" or "H/h"). Points whose H is not known count as one box.
// A point may belong to several sections (the common centre of a study that crosses them).
// Sections are found among every point with valid parameters, so a section that loses points
// to unusable intervals is still reported, with what it lost.
//
// ## Solving
// The design matrix is whitened (rows divided by sigma) and its columns scaled to unit norm,
// then solved by column-pivoting Householder QR; no normal equations. The rank is the QR's,
// with pivots below 1e-10 of the largest counted as zero. A rank-deficient design is solved by
// the complete orthogonal decomposition (the same QR followed by a second one): constants the
// data determine keep their unique value and error, the others are "not identified"; fitted
// values, residuals and chi-square are unique in either case.
//
// ## Error convention
// The stated intervals fix the relative weights of the points; a scatter about the fit larger
// than they allow widens the errors, a smaller one does not narrow them. The reported error
// (std_error) is the covariance error (R^T R)^-1 times Fit::error_scale = max(1, sqrt(chi2 /
// dof)), the usual convention: points lying closer to the fit than their intervals say (by
// luck, or exactly on a line) do not make a constant better known than those intervals make it.
// std_error_plain is the covariance error alone: the error if the stated intervals are taken
// at face value. The 95% interval is value -/+ the wider of 1.96 std_error_plain (the stated
// intervals' own) and t(0.975, dof) sqrt(chi2 / dof) std_error_plain (Student's t at dof =
// n_used - rank, the scatter's), so for Gaussian errors it holds the true constant at least
// 95% of the time, exactly 95% when the stated sizes are too small by a common factor
// (tests/measure/orchestrator_fits_test.cpp measures both). The section of L's slope test uses the
// same rule (its p is below 0.05 iff 0 is outside the interval).
// Derived quantities (chi, nu, C_U dh) carry errors propagated to first order.
//
// ## Degenerate designs: what the report says (never a NaN without a flag, never a throw)
// - Points are excluded, each named with its reason in Fit::excluded and FitReport::excluded:
//   parameters not finite or not positive (E_cb may be 0), F_ex not finite or outside its
//   interval, an open interval (hi = inf or lo <= 0: an unbracketed estimate, only a bound),
//   a zero-width interval (hi - lo <= 1e-12 F_ex: sigma = 0 would give the point infinite weight
//   and force every fit through it; such a point is refused rather than given an invented
//   floor).
// - No usable point, or fewer points than constants: solved = false, message "too few points",
//   constants listed as not identified, no residuals.
// - As many points as the rank (dof = 0): an exact fit. Values are given, std_error and the
//   95% interval are not (has_error = false; std_error_plain, from the stated intervals, is).
// - Rank deficiency (a regressor does not vary, or two are proportional): ok = false; the
//   message names the constants not identified and why ("h / s_cb takes a single value (80)",
//   "E_cb / h takes a single value (0.075)"); identified constants are still reported.
// - A model parameter that takes a single value without making the design singular is noted:
//   with one h the naive model's b still has a unique value, b h being the intercept of y
//   against E_cb, but it rests entirely on the model's having no intercept: the message says
//   "h takes a single value (5): the dependence on h is not tested".
// - chi is not identified when a~ is 0 or not identified.
// NaN appears only where a flag says the number does not exist: FitConstant (value: !identified;
// std_error, lo95, hi95: !has_error; std_error_plain: !has_error), Fit (chi2, r2, ...: !solved;
// chi2_red, p_fit, residual prediction_error: dof == 0; r2: !r2_defined), SectionInfo (x range:
// n_used == 0), Consistency (!compared), CollapsePoint (!has_prediction, !has_prediction_error).
// Consistency::F is +inf when the master model fits exactly (chi2 = 0).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace wetsweep {

inline constexpr double kFitNaN = std::numeric_limits<double>::quiet_NaN();

struct FitPoint {
    std::int64_t id = 0;
    double L = kFitNaN, h = kFitNaN, E_cb = kFitNaN, s_cb = kFitNaN;
    double H = kFitNaN;  // the box's height (its ceiling); NaN: not known (then one box for all)
    double F_ex = kFitNaN, lo = kFitNaN, hi = kFitNaN;  // critical amplitude and its 95% interval
    double C_f = kFitNaN;  // measured flow-profile shape at the point; NaN: not measured
};

// The error of y = F_ex L a point brings to every fit: its 95% interval [lo L, hi L] read as
// +-1.96 sigma of a Gaussian, sigma = (hi - lo) / (2 x 1.96) x L (the fits' weights are 1 / sigma^2).
double fit_sigma(double lo, double hi, double L);

struct FitOptions {
    double C_f = 0.5;             // stated C_f for the interpretation (a cosine profile)
    double test_level = 0.05;     // the consistency check rejects the naive model below this p
    double same_value_rel = 1e-9; // parameters closer than this (relative) are one value
    double rank_tol = 1e-10;      // QR pivots below this fraction of the largest count as zero
};

struct FitConstant {
    std::string name;
    double value = kFitNaN;            // NaN iff !identified
    double std_error = kFitNaN;        // the convention's error (see above); NaN iff !has_error
    double std_error_plain = kFitNaN;  // from the stated intervals alone
    double lo95 = kFitNaN, hi95 = kFitNaN;  // 95% interval (see above)
    bool identified = false;
    bool has_error = false;            // identified and dof > 0
};

struct FitResidual {
    std::int64_t id = 0;
    double x = kFitNaN;           // section: the varied parameter; naive, master: the prediction
    double y = kFitNaN;           // F_ex L
    double sigma = kFitNaN;       // its error (the weights are 1 / sigma^2)
    double prediction = kFitNaN;
    double prediction_error = kFitNaN;  // error of the fitted value, same convention; NaN if dof == 0
    double residual = kFitNaN;    // y - prediction
    double normalized = kFitNaN;  // residual / sigma
};

enum class SectionAxis { L, h, E_cb, s_cb };

struct SectionInfo {
    std::string varied;  // "L", "h", "E_cb", "s_cb"; empty for naive and master
    // The parameters held fixed, as in the first point: {"h", 5}, ...; an s_cb section holds
    // {"L", ..}, {"h", ..}, {"E_cb/s_cb", ..}. Then the box when known: {"H", 7.5}, or for a
    // section of h whose box grows with the bed {"H/h", 1.5}.
    std::vector<std::pair<std::string, double>> fixed;
    double x_min = kFitNaN, x_max = kFitNaN;  // range of the varied parameter over the points used
    // Sections of L only (theory: F_ex L independent of L).
    FitConstant mean;  // weighted mean of y, "mean"; its error by the same convention
    bool slope_tested = false;  // false without a degree of freedom or an identified slope
    bool slope_consistent_with_zero = false;
    double slope_p = kFitNaN;  // two-sided t-test of slope = 0
    std::string slope_verdict;
};

struct Fit {
    std::string model;    // "naive", "master", "section:L", "section:h", "section:E_cb", "section:s_cb"
    std::string formula;  // e.g. "F_ex L = a E_cb + b h"
    bool ok = false;      // solved and every constant identified
    bool solved = false;  // at least as many points as constants
    std::string message;  // what limits the fit, in words; empty when nothing does
    int n_used = 0;
    std::vector<std::int64_t> used_ids;
    std::vector<std::string> excluded;  // "point 7: hi = inf (unbracketed: only a lower bound)"
    std::vector<FitConstant> constants;
    int rank = 0;
    int dof = 0;  // n_used - rank
    double chi2 = kFitNaN, chi2_red = kFitNaN;
    double p_fit = kFitNaN;        // P(chi2 this large) if the stated sigmas were exact
    double r2 = kFitNaN;           // weighted, about the weighted mean of y (may be < 0 without intercept)
    bool r2_defined = false;       // false when y has no spread
    double error_scale = kFitNaN;  // std_error / std_error_plain = max(1, sqrt(chi2_red)); NaN iff dof == 0
    std::vector<FitResidual> residuals;  // one per point used
    SectionInfo section;

    const FitConstant* constant(const std::string& name) const;
};

// Model section (e): can the naive model fit every point at once?
struct Consistency {
    bool compared = false;  // both models solved with every constant identified, master dof >= 1
    bool naive_rejected = false;
    std::string verdict;    // in words, always set
    double chi2_red_naive = kFitNaN, chi2_red_master = kFitNaN;
    double F = kFitNaN, p_F = kFitNaN;  // F-test of the one extra constant (scale-free)
    double delta_chi2 = kFitNaN, p_delta_chi2 = kFitNaN;  // likelihood ratio, stated sigmas exact
    double p_fit_naive = kFitNaN, p_fit_master = kFitNaN; // goodness of fit of each
};

// Model: a = 4 nu / C_f, b = 2 C_U dh / C_f; read off the master's a~ and b~.
struct Interpretation {
    bool available = false;  // a~ or b~ identified
    std::string message;
    double C_f = 0.5;        // the stated value used
    FitConstant nu, CU_dh;   // nu = a~ C_f / 4, C_U dh = b~ C_f / 2 ("nu", "C_U dh")
    // From the C_f measured at the master's points: their mean weighted by the points' fit
    // weights 1 / sigma^2 (the points that fix a~ count most), with its error from the
    // weighted scatter; and nu, C_U dh that follow from it.
    int n_C_f_measured = 0;
    FitConstant C_f_measured, nu_measured, CU_dh_measured;
};

// One point of the collapse plot: measured y against the master model's prediction; on the
// diagonal when the model holds.
struct CollapsePoint {
    std::int64_t id = 0;
    double L = kFitNaN, h = kFitNaN, E_cb = kFitNaN, s_cb = kFitNaN;
    double y = kFitNaN, y_lo = kFitNaN, y_hi = kFitNaN;  // F_ex L and [lo L, hi L]
    double prediction = kFitNaN, prediction_error = kFitNaN;
    bool has_prediction = false, has_prediction_error = false;
};

// The finite-size model of one L section (h, E_cb, s_cb fixed, several L), against x = 1/L:
//   linear     F_ex L = c0 + c1 / L               ("finite_size:1/L")
//   quadratic  F_ex L = c0 + c1 / L + c2 / L^2    ("finite_size:1/L^2")
// The quadratic is chosen when the F-test of the nested models, F = (chi2_lin - chi2_quad) /
// (chi2_quad / dof_quad) against F(1, dof_quad), rejects the linear one at opt.test_level; the
// test needs the quadratic identified (three L values) and a degree of freedom left (four
// points). c0 is F_ex L extrapolated to L = infinity, with the error convention of the other fits.
struct FiniteSizeBandPoint {
    double inv_L = kFitNaN, y = kFitNaN;    // 1/L and the chosen model's F_ex L there
    double lo95 = kFitNaN, hi95 = kFitNaN;  // 95% band of the fitted curve (NaN: no error)
};

struct FiniteSizeFit {
    Fit linear, quadratic;  // each with section.varied = "1/L" and the fixed h, E_cb, s_cb
    int chosen_order = 1;   // 1: linear, 2: quadratic
    bool f_tested = false;
    double F = kFitNaN, p_F = kFitNaN, test_level = kFitNaN;
    std::string choice;        // which model and why, in words
    bool depends_on_L_tested = false;
    bool depends_on_L = false;  // the 1/L terms of the chosen model are not zero within 95%
    std::string verdict;       // in plain words, always set
    double L_min = kFitNaN, L_max = kFitNaN;
    int n_L_values = 0;
    std::vector<FiniteSizeBandPoint> band;  // 1/L from 0 to 1/L_min; empty when not fitted

    const Fit& chosen() const { return chosen_order == 2 ? quadratic : linear; }
    const FitConstant& c0() const { return chosen().constants.front(); }
};

struct FitReport {
    int points_given = 0;
    int points_used = 0;                // usable by the naive and master fits
    std::vector<std::string> excluded;  // every point left out, with its reason
    std::vector<Fit> fits;              // naive, master, then the sections (by axis, then fixed values)
    Consistency consistency;
    Interpretation interpretation;
    std::vector<CollapsePoint> collapse;  // the master's points
    std::vector<FiniteSizeFit> finite_size;  // one per L section, in the order of the section:L fits

    const Fit* find(const std::string& model) const;  // first fit of that model, or nullptr
};

FitReport fit_all(const std::vector<FitPoint>& points, const FitOptions& opt = {});

// The single fits fit_all() is made of, on exactly the points given (unusable ones excluded).
// fit_section() states in its message when the points differ in more than the varied parameter.
Fit fit_naive(const std::vector<FitPoint>& points, const FitOptions& opt = {});
Fit fit_master(const std::vector<FitPoint>& points, const FitOptions& opt = {});
Fit fit_section(const std::vector<FitPoint>& points, SectionAxis varied, const FitOptions& opt = {});
FiniteSizeFit fit_finite_size(const std::vector<FitPoint>& points, const FitOptions& opt = {});

// F_ex expected at a point not measured yet from the points measured (a study's location prior,
// estimator.hpp): when the known points and the new one lie on one section, that section's fit
// (along L the finite-size model F_ex L = c0 + c1 / L, along h, E_cb or s_cb the section's
// line), else the master model; F_ex is the fitted F_ex L at the point over its L, ln_sd the
// relative error of that fitted value by the error convention above (the stated intervals'
// covariance, scaled by max(1, sqrt(chi2 / dof)) when there is a degree of freedom). Not ok when
// that fit is not solved with every constant identified (too few points, or a design that does
// not fix it), or predicts F_ex L <= 0; why says which.
struct FexPrediction {
    bool ok = false;
    double F_ex = kFitNaN, ln_sd = kFitNaN;
    std::string model;  // the fit's model name ("finite_size:1/L", "section:h", "master", ...)
    int points = 0;     // the points it used
    std::string why;    // when not ok
};
FexPrediction predict_F_ex(const std::vector<FitPoint>& known, const FitPoint& at, const FitOptions& opt = {});

// The distributions behind the intervals and tests, written here (no statistics library).
double student_t_quantile(double p, int dof);  // inverse CDF, dof >= 1, 0 < p < 1
double student_t_sf(double t, int dof);        // P(T > t)
double chi2_sf(double x, int dof);             // P(X > x)
double f_sf(double F, int d1, int d2);         // P(X > F)

}  // namespace wetsweep
