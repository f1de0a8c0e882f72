// Collapse fits of the phase boundary. The models, weights, error convention and the
// statements for degenerate designs are documented in fits.hpp.
#include "orchestrator/measure/fits.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <numeric>

namespace wetsweep {

// ---------------------------------------------------------------- distributions
// Written here so that the service needs no statistics library. lgamma is avoided: glibc's
// writes the global signgam, a data race when the daemon fits on several threads.

namespace {

constexpr double kNaN = kFitNaN;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;

// Lanczos (g = 7, 9 terms): relative error ~1e-15 for x > 0.
double log_gamma(double x) {
    static const double c[9] = {0.99999999999980993,  676.5203681218851,     -1259.1392167224028,
                                771.32342877765313,   -176.61502916214059,   12.507343278686905,
                                -0.13857109526572012, 9.9843695780195716e-6, 1.5056327351493116e-7};
    if (x < 0.5) return std::log(kPi / std::sin(kPi * x)) - log_gamma(1 - x);
    x -= 1;
    double a = c[0];
    const double t = x + 7.5;
    for (int i = 1; i < 9; ++i) a += c[i] / (x + i);
    return 0.5 * std::log(2 * kPi) + (x + 0.5) * std::log(t) - t + std::log(a);
}

constexpr double kTiny = 1e-300;

// The continued fractions and the series below need of order sqrt(a) terms for large a.
int max_terms(double a) { return 200 + static_cast<int>(20 * std::sqrt(a)); }

// Continued fraction of the incomplete beta function (modified Lentz).
double beta_cf(double a, double b, double x) {
    const double qab = a + b, qap = a + 1, qam = a - 1;
    double c = 1, d = 1 - qab * x / qap;
    if (std::abs(d) < kTiny) d = kTiny;
    d = 1 / d;
    double h = d;
    const int terms = max_terms(std::max(a, b));
    for (int m = 1; m <= terms; ++m) {
        const int m2 = 2 * m;
        double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1 + aa * d;
        if (std::abs(d) < kTiny) d = kTiny;
        c = 1 + aa / c;
        if (std::abs(c) < kTiny) c = kTiny;
        d = 1 / d;
        h *= d * c;
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1 + aa * d;
        if (std::abs(d) < kTiny) d = kTiny;
        c = 1 + aa / c;
        if (std::abs(c) < kTiny) c = kTiny;
        d = 1 / d;
        const double del = d * c;
        h *= del;
        if (std::abs(del - 1) < 1e-15) break;
    }
    return h;
}

// Regularised incomplete beta I_x(a, b).
double inc_beta(double a, double b, double x) {
    if (!(x > 0)) return 0;
    if (!(x < 1)) return 1;
    const double front =
        std::exp(log_gamma(a + b) - log_gamma(a) - log_gamma(b) + a * std::log(x) + b * std::log1p(-x));
    if (x < (a + 1) / (a + b + 2)) return front * beta_cf(a, b, x) / a;
    return 1 - front * beta_cf(b, a, 1 - x) / b;
}

// Regularised upper incomplete gamma Q(a, x): series below a + 1, continued fraction above.
double inc_gamma_q(double a, double x) {
    if (!(x > 0)) return 1;
    if (std::isinf(x)) return 0;
    const double log_front = -x + a * std::log(x) - log_gamma(a);
    if (x < a + 1) {
        double ap = a, del = 1 / a, sum = del;
        for (int n = 0, terms = max_terms(a); n < terms; ++n) {
            ap += 1;
            del *= x / ap;
            sum += del;
            if (std::abs(del) < std::abs(sum) * 1e-16) break;
        }
        return std::max(0.0, 1 - sum * std::exp(log_front));
    }
    double b = x + 1 - a, c = 1 / kTiny, d = 1 / b, h = d;
    for (int i = 1, terms = max_terms(a); i < terms; ++i) {
        const double an = -i * (i - a);
        b += 2;
        d = an * d + b;
        if (std::abs(d) < kTiny) d = kTiny;
        c = b + an / c;
        if (std::abs(c) < kTiny) c = kTiny;
        d = 1 / d;
        const double del = d * c;
        h *= del;
        if (std::abs(del - 1) < 1e-16) break;
    }
    return std::exp(log_front) * h;
}

}  // namespace

double student_t_sf(double t, int dof) {
    if (dof < 1 || std::isnan(t)) return kNaN;
    if (std::isinf(t)) return t > 0 ? 0 : 1;
    const double nu = dof;
    const double half_tail = 0.5 * inc_beta(nu / 2, 0.5, nu / (nu + t * t));
    return t >= 0 ? half_tail : 1 - half_tail;
}

double student_t_quantile(double p, int dof) {
    if (dof < 1 || !(p > 0 && p < 1)) return kNaN;
    if (p == 0.5) return 0;
    if (p < 0.5) return -student_t_quantile(1 - p, dof);
    const double tail = 1 - p;
    double lo = 0, hi = 1;
    for (int i = 0; i < 200 && student_t_sf(hi, dof) > tail; ++i) hi *= 2;
    for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
        const double mid = 0.5 * (lo + hi);
        (student_t_sf(mid, dof) > tail ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

double chi2_sf(double x, int dof) {
    if (dof < 1 || std::isnan(x)) return kNaN;
    return inc_gamma_q(0.5 * dof, 0.5 * x);
}

double f_sf(double F, int d1, int d2) {
    if (d1 < 1 || d2 < 1 || std::isnan(F)) return kNaN;
    if (!(F > 0)) return 1;
    if (std::isinf(F)) return 0;
    return inc_beta(0.5 * d2, 0.5 * d1, d2 / (d2 + d1 * F));
}

// ---------------------------------------------------------------- helpers

const FitConstant* Fit::constant(const std::string& name) const {
    for (const FitConstant& c : constants)
        if (c.name == name) return &c;
    return nullptr;
}

const Fit* FitReport::find(const std::string& model) const {
    for (const Fit& f : fits)
        if (f.model == model) return &f;
    return nullptr;
}

namespace {

// The 95% interval is taken as +-1.96 sigma of a Gaussian (the estimator's 2.5% and 97.5%
// quantiles).
constexpr double kZ95 = 1.96;

}  // namespace

double fit_sigma(double lo, double hi, double L) { return (hi - lo) / (2 * kZ95) * L; }

namespace {

// Widths below this fraction of F_ex are a degenerate interval, not a measurement.
constexpr double kZeroWidthRel = 1e-12;

std::string num(double v, int digits = 6) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
}

std::string join(const std::vector<std::string>& parts, const std::string& sep) {
    std::string s;
    for (std::size_t i = 0; i < parts.size(); ++i) s += (i ? sep : "") + parts[i];
    return s;
}

// "a", "a and b", "a~, chi and b~".
std::string join_and(const std::vector<std::string>& parts) {
    if (parts.size() <= 1) return join(parts, "");
    std::vector<std::string> head(parts.begin(), parts.end() - 1);
    return join(head, ", ") + " and " + parts.back();
}

bool same_value(double a, double b, double rel) {
    return a == b || std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b));
}

// Empty when the point's parameters are usable, else why not.
std::string parameter_problem(const FitPoint& p) {
    auto positive = [](const char* name, double v) -> std::string {
        if (std::isfinite(v) && v > 0) return "";
        return std::string(name) + " = " + num(v) + " is not a positive number";
    };
    for (const std::string& s : {positive("L", p.L), positive("h", p.h), positive("s_cb", p.s_cb)})
        if (!s.empty()) return s;
    if (!(std::isfinite(p.E_cb) && p.E_cb >= 0)) return "E_cb = " + num(p.E_cb) + " is not a non-negative number";
    return "";
}

// Empty when the point's F_ex and interval can be weighted, else why not.
std::string interval_problem(const FitPoint& p) {
    if (!(std::isfinite(p.F_ex) && p.F_ex > 0)) return "F_ex = " + num(p.F_ex) + " is not a positive number";
    if (p.hi == kInf) return "hi = inf (unbracketed: only a lower bound)";
    if (!std::isfinite(p.hi)) return "hi = " + num(p.hi);
    if (std::isnan(p.lo)) return "lo = nan";
    if (p.lo <= 0) return "lo = " + num(p.lo) + " (unbracketed: only an upper bound)";
    const std::string iv = "[" + num(p.lo) + ", " + num(p.hi) + "]";
    if (p.hi < p.lo) return "interval " + iv + " is inverted";
    if (p.F_ex < p.lo || p.F_ex > p.hi) return "F_ex = " + num(p.F_ex) + " lies outside its interval " + iv;
    if (p.hi - p.lo <= kZeroWidthRel * p.F_ex)
        return "zero-width interval " + iv + " (sigma = 0 would force the fit through it)";
    return "";
}

std::string point_problem(const FitPoint& p) {
    const std::string s = parameter_problem(p);
    return s.empty() ? interval_problem(p) : s;
}

std::string point_label(const FitPoint& p) { return "point " + std::to_string(p.id); }

double y_of(const FitPoint& p) { return p.F_ex * p.L; }
double sigma_of(const FitPoint& p) { return fit_sigma(p.lo, p.hi, p.L); }

// All values of f over the points within a relative rel of the first one.
bool single_value(const std::vector<FitPoint>& pts, const std::function<double(const FitPoint&)>& f, double rel,
                  double* value) {
    if (pts.empty()) return false;
    const double v0 = f(pts.front());
    for (const FitPoint& p : pts)
        if (!same_value(f(p), v0, rel)) return false;
    *value = v0;
    return true;
}

double axis_value(const FitPoint& p, SectionAxis a) {
    switch (a) {
        case SectionAxis::L: return p.L;
        case SectionAxis::h: return p.h;
        case SectionAxis::E_cb: return p.E_cb;
        case SectionAxis::s_cb: return p.s_cb;
    }
    return kNaN;
}

const char* axis_name(SectionAxis a) {
    switch (a) {
        case SectionAxis::L: return "L";
        case SectionAxis::h: return "h";
        case SectionAxis::E_cb: return "E_cb";
        case SectionAxis::s_cb: return "s_cb";
    }
    return "";
}

// ---------------------------------------------------------------- the weighted solve

struct Solution {
    int rank = 0;
    Eigen::VectorXd beta;          // components not identified: the minimum-norm solution's, unused
    std::vector<bool> identified;
    Eigen::MatrixXd cov;           // plain covariance (stated sigmas); meaningful where identified
    Eigen::VectorXd fitted, fitted_var;  // fitted values and their plain variance
    double chi2 = 0;
};

// Weighted least squares of y on the columns of X, rows weighted 1 / sigma^2.
Solution solve_weighted(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::VectorXd& sigma,
                        double rank_tol) {
    const Eigen::Index n = X.rows(), p = X.cols();
    Eigen::MatrixXd A = X.array().colwise() / sigma.array();
    const Eigen::VectorXd b = y.array() / sigma.array();
    // Unit columns make the rank threshold independent of the units of the regressors
    // (E_cb ~ 0.4 against E_cb h / s_cb ~ 30).
    Eigen::VectorXd scale(p);
    for (Eigen::Index j = 0; j < p; ++j) {
        const double s = A.col(j).norm();
        scale(j) = (std::isfinite(s) && s > 0) ? s : 1;
        A.col(j) /= scale(j);
    }
    Solution S;
    Eigen::VectorXd beta_s;
    Eigen::MatrixXd cov_s;
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
    qr.setThreshold(rank_tol);
    S.rank = static_cast<int>(qr.rank());
    if (S.rank == p) {
        beta_s = qr.solve(b);
        const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(p, p).triangularView<Eigen::Upper>();
        const Eigen::MatrixXd R_inv =
            R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
        cov_s = qr.colsPermutation() * (R_inv * R_inv.transpose()) * qr.colsPermutation().transpose();
        S.identified.assign(static_cast<std::size_t>(p), true);
    } else {
        Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod;
        cod.setThreshold(rank_tol);
        cod.compute(A);
        S.rank = static_cast<int>(cod.rank());
        beta_s = cod.solve(b);
        const Eigen::MatrixXd pinv = cod.pseudoInverse();
        cov_s = pinv * pinv.transpose();
        // A constant is determined by the data exactly when its unit vector lies in the row
        // space of A, i.e. the projector pinv A onto that space leaves it alone.
        const Eigen::MatrixXd projector = pinv * A;
        S.identified.resize(static_cast<std::size_t>(p));
        for (Eigen::Index j = 0; j < p; ++j)
            S.identified[static_cast<std::size_t>(j)] = std::abs(1 - projector(j, j)) < 1e-8;
    }
    const Eigen::VectorXd fitted_w = A * beta_s;
    S.chi2 = (fitted_w - b).squaredNorm();
    S.fitted = fitted_w.array() * sigma.array();
    S.fitted_var.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
        const double v = A.row(i) * cov_s * A.row(i).transpose();
        S.fitted_var(i) = std::max(0.0, v) * sigma(i) * sigma(i);
    }
    const Eigen::VectorXd inv_scale = scale.cwiseInverse();
    S.beta = beta_s.cwiseProduct(inv_scale);
    S.cov = inv_scale.asDiagonal() * cov_s * inv_scale.asDiagonal();
    return S;
}

// ---------------------------------------------------------------- one linear fit

using RowFn = std::function<void(const FitPoint&, double*)>;
using XFn = std::function<double(const FitPoint&)>;

struct FitWork {
    Fit fit;
    std::vector<FitPoint> used;
    Solution sol;
    double t95 = kNaN;        // t(0.975, dof)
    double scatter = kNaN;    // sqrt(chi2 / dof), not clamped
    std::vector<std::string> causes;  // why constants are not identified
    std::vector<std::string> notes;   // what else limits the fit
};

// The errors are never scaled below the stated intervals' (fits.hpp, "Error convention").
double error_scale_of(double scatter) { return std::max(1.0, scatter); }

// Half-width of the 95% interval: the wider of the stated intervals' (1.96 plain) and the
// scatter's (Student's t at dof times the plain error scaled by sqrt(chi2 / dof)), so that it
// holds the truth at least 95% of the time whether the stated sizes are right or off by a
// common factor.
double half_width95(double plain, double scatter, double t95) {
    return std::max(kZ95 * plain, t95 * scatter * plain);
}

// Two-sided p of value = 0 matching half_width95: below 0.05 iff 0 is outside the interval.
double p_zero(double value, double plain, double scatter, int dof) {
    if (!(plain > 0)) return value == 0 ? 1.0 : 0.0;
    const double p_stated = std::erfc(std::abs(value) / plain / std::sqrt(2.0));
    const double p_scatter = scatter > 0 ? 2 * student_t_sf(std::abs(value) / (scatter * plain), dof) : 0.0;
    return std::max(p_stated, p_scatter);
}

FitConstant make_constant(const std::string& name, double value, double var_plain, const FitWork& w) {
    FitConstant c;
    c.name = name;
    if (!std::isfinite(value) || !std::isfinite(var_plain)) return c;
    c.identified = true;
    c.value = value;
    c.std_error_plain = std::sqrt(std::max(0.0, var_plain));
    if (w.fit.dof > 0) {
        c.has_error = true;
        c.std_error = c.std_error_plain * w.fit.error_scale;
        const double half = half_width95(c.std_error_plain, w.scatter, w.t95);
        c.lo95 = value - half;
        c.hi95 = value + half;
    }
    return c;
}

// Excludes unusable points, solves, fills constants (the linear coefficients, names in order),
// statistics and residuals. x_of: the abscissa of a section; null for the models.
FitWork linear_fit(const std::string& model, const std::string& formula, const std::vector<std::string>& names,
                   const std::vector<FitPoint>& points, const RowFn& row_of, const XFn& x_of,
                   const FitOptions& opt) {
    FitWork w;
    Fit& f = w.fit;
    f.model = model;
    f.formula = formula;
    for (const FitPoint& p : points) {
        const std::string problem = point_problem(p);
        if (problem.empty()) w.used.push_back(p);
        else f.excluded.push_back(point_label(p) + ": " + problem);
    }
    const int n = static_cast<int>(w.used.size()), p = static_cast<int>(names.size());
    f.n_used = n;
    for (const FitPoint& q : w.used) f.used_ids.push_back(q.id);
    if (n < p) {
        for (const std::string& name : names) f.constants.push_back(FitConstant{name});
        return w;
    }
    Eigen::MatrixXd X(n, p);
    Eigen::VectorXd y(n), sigma(n);
    std::vector<double> row(static_cast<std::size_t>(p));
    for (int i = 0; i < n; ++i) {
        row_of(w.used[static_cast<std::size_t>(i)], row.data());
        for (int j = 0; j < p; ++j) X(i, j) = row[static_cast<std::size_t>(j)];
        y(i) = y_of(w.used[static_cast<std::size_t>(i)]);
        sigma(i) = sigma_of(w.used[static_cast<std::size_t>(i)]);
    }
    w.sol = solve_weighted(X, y, sigma, opt.rank_tol);
    const Solution& S = w.sol;
    f.solved = true;
    f.rank = S.rank;
    f.dof = n - S.rank;
    f.chi2 = S.chi2;
    if (f.dof > 0) {
        f.chi2_red = S.chi2 / f.dof;
        w.scatter = std::sqrt(f.chi2_red);
        f.error_scale = error_scale_of(w.scatter);
        f.p_fit = chi2_sf(S.chi2, f.dof);
        w.t95 = student_t_quantile(0.975, f.dof);
    }
    const Eigen::VectorXd wt = sigma.array().square().inverse();
    const double y_mean = wt.dot(y) / wt.sum();
    const double ss_tot = (wt.array() * (y.array() - y_mean).square()).sum();
    const double ss_scale = (wt.array() * y.array().square()).sum();
    f.r2_defined = ss_tot > 1e-20 * ss_scale;
    if (f.r2_defined) f.r2 = 1 - S.chi2 / ss_tot;
    for (int j = 0; j < p; ++j) {
        if (S.identified[static_cast<std::size_t>(j)])
            f.constants.push_back(make_constant(names[static_cast<std::size_t>(j)], S.beta(j), S.cov(j, j), w));
        else
            f.constants.push_back(FitConstant{names[static_cast<std::size_t>(j)]});
    }
    for (int i = 0; i < n; ++i) {
        FitResidual r;
        const FitPoint& q = w.used[static_cast<std::size_t>(i)];
        r.id = q.id;
        r.y = y(i);
        r.sigma = sigma(i);
        r.prediction = S.fitted(i);
        if (f.dof > 0) r.prediction_error = std::sqrt(S.fitted_var(i)) * f.error_scale;
        r.residual = r.y - r.prediction;
        r.normalized = r.residual / r.sigma;
        r.x = x_of ? x_of(q) : r.prediction;
        f.residuals.push_back(r);
    }
    return w;
}

// Puts the message together and settles ok.
void finish(FitWork& w, const std::vector<std::string>& names_for_too_few) {
    Fit& f = w.fit;
    std::vector<std::string> parts;
    const int total = f.n_used + static_cast<int>(f.excluded.size());
    if (!f.excluded.empty())
        parts.push_back(std::to_string(f.n_used) + " of " + std::to_string(total) +
                        " points used (excluded: " + join(f.excluded, ", ") + ")");
    if (!f.solved) {
        if (f.n_used == 0)
            parts.push_back("no usable points");
        else
            parts.push_back("too few points: " + std::to_string(f.n_used) + " used for " +
                            std::to_string(names_for_too_few.size()) + " constants (" +
                            join_and(names_for_too_few) + "); nothing fitted");
    } else {
        std::vector<std::string> missing;
        for (const FitConstant& c : f.constants)
            if (!c.identified) missing.push_back(c.name);
        if (!missing.empty()) {
            std::string s = join_and(missing) + " not identified";
            if (!w.causes.empty()) s += ": " + join(w.causes, ", ");
            parts.push_back(s);
        }
        if (f.dof == 0)
            parts.push_back("exact fit: " + std::to_string(f.n_used) + " points for " + std::to_string(f.rank) +
                            " independent constants, no degree of freedom: no errors or intervals "
                            "(std_error_plain, from the stated intervals alone, is given)");
        f.ok = missing.empty();
    }
    for (const std::string& s : w.notes) parts.push_back(s);
    f.message = join(parts, "; ");
}

// Notes on model parameters that take a single value over the points used.
void note_single_values(FitWork& w, const std::vector<std::pair<std::string, XFn>>& params, double rel) {
    for (const auto& [name, f] : params) {
        double v;
        if (single_value(w.used, f, rel, &v))
            w.notes.push_back(name + " takes a single value (" + num(v) + "): the dependence on " + name +
                              " is not tested");
    }
}

double E_of(const FitPoint& p) { return p.E_cb; }
double h_of(const FitPoint& p) { return p.h; }
double s_of(const FitPoint& p) { return p.s_cb; }

// A ratio that takes a single value: a proportionality between two regressors.
void cause_ratio(FitWork& w, const std::string& ratio_name, const XFn& ratio, const std::string& what,
                 double rel) {
    double v;
    if (single_value(w.used, ratio, rel, &v))
        w.causes.push_back(ratio_name + " takes a single value (" + num(v) + "): " + what + " are proportional");
}

void cause_zero_E(FitWork& w, double rel) {
    double v;
    if (single_value(w.used, E_of, rel, &v) && v == 0) w.causes.push_back("E_cb = 0 at every point");
}

FitWork naive_work(const std::vector<FitPoint>& points, const FitOptions& opt) {
    const std::vector<std::string> names{"a", "b"};
    FitWork w = linear_fit(
        "naive", "F_ex L = a E_cb + b h", names, points,
        [](const FitPoint& p, double* r) {
            r[0] = p.E_cb;
            r[1] = p.h;
        },
        nullptr, opt);
    if (w.fit.solved) {
        const double rel = opt.same_value_rel;
        if (w.fit.rank < 2) {
            cause_zero_E(w, rel);
            if (w.causes.empty())
                cause_ratio(w, "E_cb / h", [](const FitPoint& p) { return p.E_cb / p.h; }, "E_cb and h", rel);
            if (w.causes.empty()) w.causes.push_back("E_cb and h are linearly dependent over the points used");
        }
        note_single_values(w, {{"E_cb", E_of}, {"h", h_of}}, rel);
    }
    finish(w, names);
    return w;
}

FitWork master_work(const std::vector<FitPoint>& points, const FitOptions& opt) {
    const std::vector<std::string> names{"a~", "a~chi", "b~"};
    FitWork w = linear_fit(
        "master", "F_ex L = (1 + chi h / s_cb) a~ E_cb + b~ h", names, points,
        [](const FitPoint& p, double* r) {
            r[0] = p.E_cb;
            r[1] = p.E_cb * p.h / p.s_cb;
            r[2] = p.h;
        },
        nullptr, opt);
    Fit& f = w.fit;
    // Reported as a~, chi, b~, a~chi: the model's constants first, the fitted product last.
    const FitConstant a = f.constants[0], ac = f.constants[1], b = f.constants[2];
    FitConstant chi{"chi"};
    if (f.solved && a.identified && ac.identified && a.value != 0) {
        const double g0 = -ac.value / (a.value * a.value), g1 = 1 / a.value;
        const Eigen::Matrix2d C = w.sol.cov.topLeftCorner(2, 2);
        const double var = g0 * g0 * C(0, 0) + 2 * g0 * g1 * C(0, 1) + g1 * g1 * C(1, 1);
        chi = make_constant("chi", ac.value / a.value, var, w);
        if (a.has_error && a.lo95 <= 0 && a.hi95 >= 0)
            w.notes.push_back("a~ is consistent with zero: chi = (a~chi) / a~ is ill-determined");
    }
    f.constants = {a, chi, b, ac};
    if (f.solved) {
        const double rel = opt.same_value_rel;
        if (f.rank < 3) {
            cause_zero_E(w, rel);
            if (w.causes.empty()) {  // E_cb = 0 makes every ratio below single-valued too
                cause_ratio(w, "h / s_cb", [](const FitPoint& p) { return p.h / p.s_cb; },
                            "E_cb and E_cb h / s_cb", rel);
                cause_ratio(w, "E_cb / h", [](const FitPoint& p) { return p.E_cb / p.h; }, "E_cb and h", rel);
                cause_ratio(w, "E_cb / s_cb", [](const FitPoint& p) { return p.E_cb / p.s_cb; },
                            "E_cb h / s_cb and h", rel);
            }
            if (w.causes.empty())
                w.causes.push_back("E_cb, E_cb h / s_cb and h are linearly dependent over the points used");
        } else if (a.identified && ac.identified && a.value == 0) {
            w.causes.push_back("a~ = 0");
        }
        note_single_values(w, {{"E_cb", E_of}, {"h", h_of}, {"s_cb", s_of}}, rel);
    }
    finish(w, names);
    return w;
}

FitConstant weighted_mean_constant(const std::vector<FitResidual>& res) {
    FitConstant c{"mean"};
    if (res.empty()) return c;
    double sw = 0, swy = 0;
    for (const FitResidual& r : res) {
        const double wt = 1 / (r.sigma * r.sigma);
        sw += wt;
        swy += wt * r.y;
    }
    c.identified = true;
    c.value = swy / sw;
    c.std_error_plain = 1 / std::sqrt(sw);
    const int dof = static_cast<int>(res.size()) - 1;
    if (dof > 0) {
        double chi2 = 0;
        for (const FitResidual& r : res) chi2 += std::pow((r.y - c.value) / r.sigma, 2);
        c.has_error = true;
        const double scatter = std::sqrt(chi2 / dof);
        c.std_error = c.std_error_plain * error_scale_of(scatter);
        const double half = half_width95(c.std_error_plain, scatter, student_t_quantile(0.975, dof));
        c.lo95 = c.value - half;
        c.hi95 = c.value + half;
    }
    return c;
}

// The parameters a section holds fixed (from its first valid point), with a note for each that
// varies over the points after all.
void describe_fixed(FitWork& w, const std::vector<FitPoint>& points, SectionAxis axis, double rel) {
    SectionInfo& sec = w.fit.section;
    std::vector<std::pair<std::string, XFn>> others;
    const XFn L_of = [](const FitPoint& p) { return p.L; };
    if (axis != SectionAxis::L) others.emplace_back("L", L_of);
    if (axis != SectionAxis::h) others.emplace_back("h", h_of);
    if (axis == SectionAxis::s_cb) {
        others.emplace_back("E_cb/s_cb", [](const FitPoint& p) { return p.E_cb / p.s_cb; });
    } else {
        if (axis != SectionAxis::E_cb) others.emplace_back("E_cb", E_of);
        others.emplace_back("s_cb", s_of);
    }
    std::vector<FitPoint> valid;
    for (const FitPoint& p : points)
        if (parameter_problem(p).empty()) valid.push_back(p);
    if (!valid.empty()) {
        for (const auto& [name, g] : others) {
            sec.fixed.emplace_back(name, g(valid.front()));
            double v;
            if (!single_value(valid, g, rel, &v)) w.notes.push_back("not a section: " + name + " varies too");
        }
    }
    // The box: one H, or along h one H / h; not named when no point's H is known.
    const bool any_H = std::any_of(valid.begin(), valid.end(), [](const FitPoint& p) { return std::isfinite(p.H); });
    const bool all_H = std::all_of(valid.begin(), valid.end(), [](const FitPoint& p) { return std::isfinite(p.H); });
    if (any_H && !all_H) {
        w.notes.push_back("not a section: the box's height H is known for some points only");
    } else if (any_H) {
        const XFn H_of = [](const FitPoint& p) { return p.H; };
        const XFn H_per_h = [](const FitPoint& p) { return p.H / p.h; };
        double v;
        if (single_value(valid, H_of, rel, &v)) sec.fixed.emplace_back("H", v);
        else if (axis == SectionAxis::h && single_value(valid, H_per_h, rel, &v)) sec.fixed.emplace_back("H/h", v);
        else w.notes.push_back("not a section: the box's height H varies too");
    }
}

FitWork section_work(const std::vector<FitPoint>& points, SectionAxis axis, const FitOptions& opt) {
    const std::string x_name = axis_name(axis);
    const std::vector<std::string> names{"intercept", "slope"};
    const XFn x_of = [axis](const FitPoint& p) { return axis_value(p, axis); };
    FitWork w = linear_fit(
        "section:" + x_name, "F_ex L = intercept + slope " + x_name, names, points,
        [axis](const FitPoint& p, double* r) {
            r[0] = 1;
            r[1] = axis_value(p, axis);
        },
        x_of, opt);
    Fit& f = w.fit;
    SectionInfo& sec = f.section;
    sec.varied = x_name;
    const double rel = opt.same_value_rel;

    describe_fixed(w, points, axis, rel);
    if (!w.used.empty()) {
        sec.x_min = sec.x_max = x_of(w.used.front());
        for (const FitPoint& p : w.used) {
            sec.x_min = std::min(sec.x_min, x_of(p));
            sec.x_max = std::max(sec.x_max, x_of(p));
        }
    }
    if (f.solved && f.rank < 2) {
        double v;
        if (single_value(w.used, x_of, rel, &v))
            w.causes.push_back(x_name + " takes a single value (" + num(v) + ")");
    }

    if (axis == SectionAxis::L) {
        sec.mean = weighted_mean_constant(f.residuals);
        const FitConstant& slope = f.constants[1];
        if (slope.has_error) {
            sec.slope_tested = true;
            sec.slope_consistent_with_zero = slope.lo95 <= 0 && slope.hi95 >= 0;
            sec.slope_p = p_zero(slope.value, slope.std_error_plain, w.scatter, f.dof);
            if (sec.slope_consistent_with_zero)
                sec.slope_verdict = "slope consistent with zero (p = " + num(sec.slope_p, 2) +
                                    "): F_ex L = " + num(sec.mean.value, 4) + " +- " +
                                    num(sec.mean.has_error ? sec.mean.std_error : sec.mean.std_error_plain, 2) +
                                    " does not depend on L";
            else
                sec.slope_verdict = "slope not consistent with zero (p = " + num(sec.slope_p, 2) +
                                    "): F_ex L depends on L (slope " + num(slope.value, 4) + " +- " +
                                    num(slope.std_error, 2) + ")";
        } else if (!f.solved) {
            sec.slope_verdict = "slope untested: too few points";
        } else if (!slope.identified) {
            sec.slope_verdict = "slope untested: not identified";
        } else {
            sec.slope_verdict = "slope untested: " + std::to_string(f.n_used) +
                                " points, no degree of freedom";
        }
    }
    finish(w, names);
    return w;
}

// ---------------------------------------------------------------- finite size

FitWork finite_size_work(const std::vector<FitPoint>& points, int order, const FitOptions& opt) {
    std::vector<std::string> names{"c0", "c1"};
    if (order == 2) names.push_back("c2");
    const XFn inv_L = [](const FitPoint& p) { return 1 / p.L; };
    FitWork w = linear_fit(
        order == 2 ? "finite_size:1/L^2" : "finite_size:1/L",
        order == 2 ? "F_ex L = c0 + c1 / L + c2 / L^2" : "F_ex L = c0 + c1 / L", names, points,
        [order](const FitPoint& p, double* r) {
            r[0] = 1;
            r[1] = 1 / p.L;
            if (order == 2) r[2] = 1 / (p.L * p.L);
        },
        inv_L, opt);
    Fit& f = w.fit;
    f.section.varied = "1/L";
    describe_fixed(w, points, SectionAxis::L, opt.same_value_rel);
    if (!w.used.empty()) {
        f.section.x_min = f.section.x_max = inv_L(w.used.front());
        for (const FitPoint& q : w.used) {
            f.section.x_min = std::min(f.section.x_min, inv_L(q));
            f.section.x_max = std::max(f.section.x_max, inv_L(q));
        }
    }
    if (f.solved && f.rank < order + 1) {
        std::vector<double> Ls;
        for (const FitPoint& q : w.used) Ls.push_back(q.L);
        std::sort(Ls.begin(), Ls.end());
        int distinct = 0;
        for (std::size_t i = 0; i < Ls.size(); ++i)
            if (i == 0 || !same_value(Ls[i], Ls[i - 1], opt.same_value_rel)) ++distinct;
        w.causes.push_back("L takes " + std::to_string(distinct) + (distinct == 1 ? " value" : " values") +
                           ", the model needs " + std::to_string(order + 1));
    }
    finish(w, names);
    return w;
}

// The fitted curve and its 95% band (half-width as for the constants) at x = 1/L.
std::vector<FiniteSizeBandPoint> finite_size_band(const FitWork& w, double x_max) {
    std::vector<FiniteSizeBandPoint> band;
    const Fit& f = w.fit;
    if (!f.ok || !(x_max > 0)) return band;
    const Eigen::Index p = w.sol.beta.size();
    constexpr int kSteps = 40;
    for (int i = 0; i <= kSteps; ++i) {
        FiniteSizeBandPoint b;
        b.inv_L = x_max * i / kSteps;
        Eigen::VectorXd g(p);
        for (Eigen::Index j = 0; j < p; ++j) g(j) = std::pow(b.inv_L, static_cast<double>(j));
        b.y = g.dot(w.sol.beta);
        if (f.dof > 0) {
            const double plain = std::sqrt(std::max(0.0, static_cast<double>(g.transpose() * w.sol.cov * g)));
            const double half = half_width95(plain, w.scatter, w.t95);
            b.lo95 = b.y - half;
            b.hi95 = b.y + half;
        }
        band.push_back(b);
    }
    return band;
}

FiniteSizeFit finite_size_fit(const std::vector<FitPoint>& points, const FitOptions& opt) {
    FiniteSizeFit fs;
    fs.test_level = opt.test_level;
    const FitWork lin = finite_size_work(points, 1, opt);
    const FitWork quad = finite_size_work(points, 2, opt);
    fs.linear = lin.fit;
    fs.quadratic = quad.fit;
    std::vector<double> Ls;
    for (const FitPoint& q : lin.used) Ls.push_back(q.L);
    std::sort(Ls.begin(), Ls.end());
    for (std::size_t i = 0; i < Ls.size(); ++i)
        if (i == 0 || !same_value(Ls[i], Ls[i - 1], opt.same_value_rel)) ++fs.n_L_values;
    if (!Ls.empty()) {
        fs.L_min = Ls.front();
        fs.L_max = Ls.back();
    }

    const Fit& l = fs.linear;
    const Fit& q = fs.quadratic;
    const std::string level = num(opt.test_level, 2);
    if (!l.ok) {
        fs.choice = "1/L model: " + (l.message.empty() ? std::string("not fitted") : l.message) +
                    "; the 1/L^2 model is not tried";
    } else if (!q.ok) {
        fs.choice = "1/L model: the 1/L^2 model cannot be fitted (" + q.message + ")";
    } else if (q.dof < 1) {
        fs.choice = "1/L model: the 1/L^2 model would pass exactly through the " + std::to_string(q.n_used) +
                    " points (the F-test needs one point more than its 3 constants)";
    } else {
        fs.f_tested = true;
        // Points on the 1/L curve to rounding (chi2 is in units of the points' sigmas) give
        // no evidence for c2: 0 / 0 is not a test.
        const bool on_curve = l.chi2 < 1e-20 * l.n_used;
        const double delta = on_curve ? 0.0 : std::max(0.0, l.chi2 - q.chi2);
        if (q.chi2 > 0) {
            fs.F = delta / (q.chi2 / q.dof);
            fs.p_F = f_sf(fs.F, 1, q.dof);
        } else {
            fs.F = delta > 0 ? kInf : 0;
            fs.p_F = delta > 0 ? 0 : 1;
        }
        const std::string numbers = "F-test of c2 = 0: F = " + num(fs.F, 3) + ", p = " + num(fs.p_F, 2) +
                                    " (F(1, " + std::to_string(q.dof) + "), level " + level + ")";
        if (fs.p_F < opt.test_level) {
            fs.chosen_order = 2;
            fs.choice = "1/L^2 model: " + numbers + ": the data need the 1/L^2 term";
        } else {
            fs.choice = "1/L model: " + numbers + ": the data do not need a 1/L^2 term";
        }
    }

    const Fit& c = fs.chosen();
    const FitConstant& c0 = c.constants[0];
    const FitConstant& c1 = c.constants[1];
    if (fs.chosen_order == 2) {
        fs.depends_on_L_tested = true;
        fs.depends_on_L = true;
        fs.verdict = "F_ex L depends on L: the 1/L^2 term is needed (p = " + num(fs.p_F, 2) + ")";
    } else if (c1.has_error) {
        fs.depends_on_L_tested = true;
        fs.depends_on_L = !(c1.lo95 <= 0 && c1.hi95 >= 0);
        const std::string c1s = "c1 = " + num(c1.value, 4) + " [" + num(c1.lo95, 4) + ", " + num(c1.hi95, 4) + "]";
        fs.verdict = fs.depends_on_L ? "F_ex L depends on L: " + c1s + " excludes 0"
                                     : "F_ex L does not depend on L within the errors: " + c1s + " includes 0";
    } else if (c.ok) {
        fs.verdict = "untested: " + std::to_string(c.n_used) + " points for the 2 constants of the 1/L model, "
                     "no degree of freedom";
    } else {
        fs.verdict = "untested: " + (c.message.empty() ? std::string("no fit") : c.message);
    }
    if (c0.has_error)
        fs.verdict += "; extrapolated to L = infinity F_ex L = c0 = " + num(c0.value, 4) + " [" + num(c0.lo95, 4) +
                      ", " + num(c0.hi95, 4) + "]";
    fs.band = finite_size_band(fs.chosen_order == 2 ? quad : lin, std::isfinite(fs.L_min) ? 1 / fs.L_min : kNaN);
    return fs;
}

// ---------------------------------------------------------------- consistency, interpretation

Consistency compare_models(const Fit& naive, const Fit& master, const FitOptions& opt) {
    Consistency c;
    if (master.n_used < 4) {
        c.verdict = "too few points to compare the models: " + std::to_string(master.n_used) +
                    " used; the master model needs at least 4 (3 constants and one degree of freedom)";
        return c;
    }
    for (const Fit* f : {&naive, &master}) {
        std::vector<std::string> missing;
        for (const FitConstant& k : f->constants)
            if (!k.identified) missing.push_back(k.name);
        if (!missing.empty()) {
            c.verdict = "cannot compare the models: the " + f->model + " model's " + join_and(missing) +
                        (missing.size() > 1 ? " are" : " is") + " not identified (see its message)";
            return c;
        }
    }
    if (master.dof < 1) {
        c.verdict = "cannot compare the models: the master model has no degree of freedom";
        return c;
    }
    c.compared = true;
    c.chi2_red_naive = naive.chi2_red;
    c.chi2_red_master = master.chi2_red;
    c.p_fit_naive = naive.p_fit;
    c.p_fit_master = master.p_fit;
    // The models are nested (naive = master with chi = 0), so the difference is >= 0 up to roundoff.
    c.delta_chi2 = std::max(0.0, naive.chi2 - master.chi2);
    c.p_delta_chi2 = chi2_sf(c.delta_chi2, 1);
    if (master.chi2 > 0) {
        c.F = c.delta_chi2 / (master.chi2 / master.dof);
        c.p_F = f_sf(c.F, 1, master.dof);
    } else {
        c.F = c.delta_chi2 > 0 ? kInf : 0;
        c.p_F = c.delta_chi2 > 0 ? 0 : 1;
    }
    c.naive_rejected = c.p_F < opt.test_level;
    const std::string numbers = "chi2/dof " + num(c.chi2_red_naive, 3) + " vs " + num(c.chi2_red_master, 3) +
                                " for the master model (F-test p = " + num(c.p_F, 2) +
                                "; chi-square difference " + num(c.delta_chi2, 3) + ", p = " +
                                num(c.p_delta_chi2, 2) + " if the stated intervals are exact)";
    if (c.naive_rejected)
        c.verdict = "naive model rejected: " + numbers;
    else
        c.verdict = "naive model adequate: " + numbers + "; the data do not need chi";
    if (c.p_fit_master < 1e-3)
        c.verdict += "; but the master model does not fit the stated intervals either (chi2/dof " +
                     num(c.chi2_red_master, 3) + ", p = " + num(c.p_fit_master, 2) + ")";
    return c;
}

FitConstant scaled_constant(const std::string& name, const FitConstant& c, double k) {
    FitConstant s{name};
    if (!c.identified || !std::isfinite(k)) return s;
    s.identified = true;
    s.value = c.value * k;
    s.std_error_plain = c.std_error_plain * std::abs(k);
    if (c.has_error) {
        s.has_error = true;
        s.std_error = c.std_error * std::abs(k);
        s.lo95 = std::min(c.lo95 * k, c.hi95 * k);
        s.hi95 = std::max(c.lo95 * k, c.hi95 * k);
    }
    return s;
}

// k x value * C (k a number, value and C independent), errors to first order.
FitConstant product_constant(const std::string& name, const FitConstant& v, const FitConstant& C, double k,
                             int dof) {
    FitConstant s{name};
    if (!v.identified || !C.identified) return s;
    s.identified = true;
    s.value = k * v.value * C.value;
    auto combine = [&](double ev, double eC) {
        return std::abs(k) * std::sqrt(C.value * C.value * ev * ev + v.value * v.value * eC * eC);
    };
    s.std_error_plain = combine(v.std_error_plain, C.has_error ? C.std_error_plain : 0.0);
    if (v.has_error && C.has_error && dof > 0) {
        s.has_error = true;
        s.std_error = combine(v.std_error, C.std_error);
        const double t = student_t_quantile(0.975, dof);
        s.lo95 = s.value - t * s.std_error;
        s.hi95 = s.value + t * s.std_error;
    }
    return s;
}

Interpretation interpret(const FitWork& master, const FitOptions& opt) {
    Interpretation in;
    in.C_f = opt.C_f;
    in.nu.name = "nu";
    in.CU_dh.name = "C_U dh";
    in.C_f_measured.name = "C_f (measured)";
    in.nu_measured.name = "nu";
    in.CU_dh_measured.name = "C_U dh";
    const Fit& f = master.fit;
    const FitConstant& a = *f.constant("a~");
    const FitConstant& b = *f.constant("b~");
    std::vector<std::string> parts;
    in.available = f.solved && (a.identified || b.identified);
    if (!in.available) {
        in.message = "no interpretation: the master model's a~ and b~ are not determined (" +
                     (f.message.empty() ? std::string("no fit") : f.message) + ")";
        return in;
    }
    if (std::isfinite(opt.C_f) && opt.C_f > 0) {
        in.nu = scaled_constant("nu", a, opt.C_f / 4);
        in.CU_dh = scaled_constant("C_U dh", b, opt.C_f / 2);
        parts.push_back("nu = a~ C_f / 4 and C_U dh = b~ C_f / 2 with the stated C_f = " + num(opt.C_f));
    } else {
        parts.push_back("stated C_f = " + num(opt.C_f) + " is not a positive number");
    }
    if (!a.identified) parts.push_back("a~ not identified: no nu");
    if (!b.identified) parts.push_back("b~ not identified: no C_U dh");

    // The C_f of the points that fix a~ and b~ count as much as those points do.
    double sw = 0, swc = 0;
    std::vector<std::pair<double, double>> wc;  // (weight, C_f)
    for (const FitPoint& p : master.used) {
        if (!(std::isfinite(p.C_f) && p.C_f > 0)) continue;
        const double s = sigma_of(p), wt = 1 / (s * s);
        wc.emplace_back(wt, p.C_f);
        sw += wt;
        swc += wt * p.C_f;
    }
    const int m = static_cast<int>(wc.size());
    in.n_C_f_measured = m;
    if (m == 0) {
        parts.push_back("no measured C_f at the master's points");
    } else {
        FitConstant& C = in.C_f_measured;
        C.identified = true;
        C.value = swc / sw;
        if (m >= 2) {
            double s2 = 0;
            for (const auto& [wt, c] : wc) s2 += wt * wt * (c - C.value) * (c - C.value);
            C.has_error = true;
            C.std_error = C.std_error_plain = std::sqrt(s2 * m / (m - 1.0)) / sw;
            const double t = student_t_quantile(0.975, m - 1);
            C.lo95 = C.value - t * C.std_error;
            C.hi95 = C.value + t * C.std_error;
        }
        const int dof = std::min(f.dof, m - 1);
        in.nu_measured = product_constant("nu", a, C, 0.25, dof);
        in.CU_dh_measured = product_constant("C_U dh", b, C, 0.5, dof);
        parts.push_back("measured C_f at " + std::to_string(m) + " of " + std::to_string(f.n_used) +
                        " points: weighted mean " + num(C.value, 4) +
                        (m >= 2 ? "" : " (one value: no error)"));
    }
    in.message = join(parts, "; ");
    return in;
}

}  // namespace

// ---------------------------------------------------------------- public entry points

Fit fit_naive(const std::vector<FitPoint>& points, const FitOptions& opt) { return naive_work(points, opt).fit; }
Fit fit_master(const std::vector<FitPoint>& points, const FitOptions& opt) { return master_work(points, opt).fit; }
Fit fit_section(const std::vector<FitPoint>& points, SectionAxis varied, const FitOptions& opt) {
    return section_work(points, varied, opt).fit;
}
FiniteSizeFit fit_finite_size(const std::vector<FitPoint>& points, const FitOptions& opt) {
    return finite_size_fit(points, opt);
}

FitReport fit_all(const std::vector<FitPoint>& points, const FitOptions& opt) {
    FitReport rep;
    rep.points_given = static_cast<int>(points.size());
    std::vector<FitPoint> valid;  // parameters usable: candidates for sections
    for (const FitPoint& p : points) {
        const std::string problem = point_problem(p);
        if (!problem.empty()) rep.excluded.push_back(point_label(p) + ": " + problem);
        if (parameter_problem(p).empty()) valid.push_back(p);
    }
    const FitWork naive = naive_work(points, opt);
    const FitWork master = master_work(points, opt);
    rep.points_used = master.fit.n_used;
    rep.fits.push_back(naive.fit);
    rep.fits.push_back(master.fit);

    // Sections: one value index per parameter (values within same_value_rel are one), then
    // groups of points whose other three indices agree.
    const double rel = opt.same_value_rel;
    auto value_ids = [&](const std::function<double(const FitPoint&)>& g) {
        std::vector<std::size_t> order(valid.size());
        std::iota(order.begin(), order.end(), 0);
        std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return g(valid[i]) < g(valid[j]); });
        std::vector<int> ids(valid.size());
        int id = -1;
        double start = 0;
        for (std::size_t k = 0; k < order.size(); ++k) {
            const double v = g(valid[order[k]]);
            if (k == 0 || !same_value(v, start, rel)) {
                ++id;
                start = v;
            }
            ids[order[k]] = id;
        }
        return ids;
    };
    const std::vector<int> iL = value_ids([](const FitPoint& p) { return p.L; });
    const std::vector<int> ih = value_ids(h_of);
    const std::vector<int> iE = value_ids(E_of);
    const std::vector<int> is = value_ids(s_of);
    const std::vector<int> iR = value_ids([](const FitPoint& p) { return p.E_cb / p.s_cb; });
    // The box (NaN H: all one value, sorted last), and along h also the box that grows with h.
    const std::vector<int> iH = value_ids([](const FitPoint& p) { return std::isfinite(p.H) ? p.H : kInf; });
    const std::vector<int> iHh = value_ids([](const FitPoint& p) { return std::isfinite(p.H) ? p.H / p.h : kInf; });
    enum Box { fixed_H = 0, H_per_h = 1 };
    for (SectionAxis axis : {SectionAxis::L, SectionAxis::h, SectionAxis::E_cb, SectionAxis::s_cb}) {
        std::map<std::array<int, 5>, std::vector<std::size_t>> groups;
        for (std::size_t i = 0; i < valid.size(); ++i) {
            std::array<int, 3> key{};
            switch (axis) {
                case SectionAxis::L: key = {ih[i], iE[i], is[i]}; break;
                case SectionAxis::h: key = {iL[i], iE[i], is[i]}; break;
                case SectionAxis::E_cb: key = {iL[i], ih[i], is[i]}; break;
                case SectionAxis::s_cb: key = {iL[i], ih[i], iR[i]}; break;
            }
            groups[{key[0], key[1], key[2], fixed_H, iH[i]}].push_back(i);
            // Along h a point is also in the section of its box's H / h (at h = 5 the fixed
            // box H = 7.5 and the growing one H = 1.5 h are one box, shared by both).
            if (axis == SectionAxis::h && std::isfinite(valid[i].H)) groups[{key[0], key[1], key[2], H_per_h, iHh[i]}].push_back(i);
        }
        const std::vector<int>& ix = axis == SectionAxis::L ? iL
                                     : axis == SectionAxis::h ? ih
                                     : axis == SectionAxis::E_cb ? iE
                                                                 : is;
        for (const auto& [key, members] : groups) {
            std::vector<int> xs;
            for (std::size_t i : members) xs.push_back(ix[i]);
            std::sort(xs.begin(), xs.end());
            if (std::unique(xs.begin(), xs.end()) - xs.begin() < 2) continue;
            std::vector<FitPoint> pts;
            for (std::size_t i : members) pts.push_back(valid[i]);
            rep.fits.push_back(section_work(pts, axis, opt).fit);
            if (axis == SectionAxis::L) rep.finite_size.push_back(finite_size_fit(pts, opt));
        }
    }

    rep.consistency = compare_models(naive.fit, master.fit, opt);
    rep.interpretation = interpret(master, opt);

    for (std::size_t i = 0; i < master.used.size(); ++i) {
        const FitPoint& p = master.used[i];
        CollapsePoint c;
        c.id = p.id;
        c.L = p.L;
        c.h = p.h;
        c.E_cb = p.E_cb;
        c.s_cb = p.s_cb;
        c.y = y_of(p);
        c.y_lo = p.lo * p.L;
        c.y_hi = p.hi * p.L;
        if (master.fit.solved) {
            const FitResidual& r = master.fit.residuals[i];
            c.has_prediction = true;
            c.prediction = r.prediction;
            c.has_prediction_error = master.fit.dof > 0;
            c.prediction_error = r.prediction_error;
        }
        rep.collapse.push_back(c);
    }
    return rep;
}

// ---------------------------------------------------------------- a prediction at a new point

namespace {

// The known points and the new one lie on one section along axis: its other parameters (for
// s_cb: L, h and E_cb / s_cb) and the box (one H, or along h one H / h, or no H known) agree.
bool one_section(const std::vector<FitPoint>& pts, SectionAxis axis, double rel) {
    std::vector<XFn> others;
    if (axis != SectionAxis::L) others.push_back([](const FitPoint& p) { return p.L; });
    if (axis != SectionAxis::h) others.push_back(h_of);
    if (axis == SectionAxis::s_cb) {
        others.push_back([](const FitPoint& p) { return p.E_cb / p.s_cb; });
    } else {
        if (axis != SectionAxis::E_cb) others.push_back(E_of);
        others.push_back(s_of);
    }
    double v;
    for (const XFn& g : others)
        if (!single_value(pts, g, rel, &v)) return false;
    const bool any_H = std::any_of(pts.begin(), pts.end(), [](const FitPoint& p) { return std::isfinite(p.H); });
    if (!any_H) return true;
    if (!std::all_of(pts.begin(), pts.end(), [](const FitPoint& p) { return std::isfinite(p.H); })) return false;
    return single_value(pts, [](const FitPoint& p) { return p.H; }, rel, &v) ||
           (axis == SectionAxis::h && single_value(pts, [](const FitPoint& p) { return p.H / p.h; }, rel, &v));
}

}  // namespace

FexPrediction predict_F_ex(const std::vector<FitPoint>& known, const FitPoint& at, const FitOptions& opt) {
    FexPrediction out;
    if (!parameter_problem(at).empty()) {
        out.why = "the point's parameters: " + parameter_problem(at);
        return out;
    }
    std::vector<FitPoint> with_at = known;
    with_at.push_back(at);
    // The model: the section through the point if the known points lie on one with it (F_ex L
    // against 1/L along L, linear in the varied parameter along the others), else the master.
    FitWork w;
    std::vector<double> row;
    bool found = false;
    for (SectionAxis axis : {SectionAxis::L, SectionAxis::h, SectionAxis::E_cb, SectionAxis::s_cb}) {
        if (!one_section(with_at, axis, opt.same_value_rel)) continue;
        if (axis == SectionAxis::L) {
            w = finite_size_work(known, 1, opt);
            row = {1, 1 / at.L};
        } else {
            w = section_work(known, axis, opt);
            row = {1, axis_value(at, axis)};
        }
        found = true;
        break;
    }
    if (!found) {
        w = master_work(known, opt);
        row = {at.E_cb, at.E_cb * at.h / at.s_cb, at.h};
    }
    out.model = w.fit.model;
    out.points = w.fit.n_used;
    if (!w.fit.ok) {
        out.why = w.fit.model + ": " + (w.fit.message.empty() ? "not solved" : w.fit.message);
        return out;
    }
    // The fitted value at the point and its error by the fits' convention (the stated intervals'
    // error scaled up by the scatter when there is a degree of freedom to see it).
    const Eigen::Index p = w.sol.beta.size();
    Eigen::VectorXd g(p);
    for (Eigen::Index j = 0; j < p; ++j) g(j) = row[static_cast<std::size_t>(j)];
    const double y = g.dot(w.sol.beta);
    const double plain = std::sqrt(std::max(0.0, static_cast<double>(g.transpose() * w.sol.cov * g)));
    const double sd = w.fit.dof > 0 ? plain * w.fit.error_scale : plain;
    if (!(y > 0) || !std::isfinite(sd)) {
        out.why = w.fit.model + ": the fitted F_ex L at the point is " + num(y);
        return out;
    }
    out.ok = true;
    out.F_ex = y / at.L;
    out.ln_sd = sd / y;
    return out;
}

}  // namespace wetsweep
