// Tests of the collapse fits (orchestrator/measure/fits.hpp) on synthetic grid points: F_ex generated
// from known constants of the naive or the master model (or a straight section line), with
// Gaussian noise of a known sigma and the 95% interval +-1.96 sigma around it. Every expected
// number comes from the generating constants or from statistical tables, never from the code
// under test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "orchestrator/measure/fit_json.hpp"
#include "orchestrator/measure/fits.hpp"

namespace {

using namespace wetsweep;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The generating constants.
constexpr double kA = 3.1, kChi = 0.02, kB = 1.7;  // master: a~, chi, b~
constexpr double kNaiveA = 5.0, kNaiveB = 2.0;      // naive: a, b

double master_y(double h, double E, double s, double a = kA, double chi = kChi, double b = kB) {
    return (1 + chi * h / s) * a * E + b * h;
}
double naive_y(double h, double E, double a = kNaiveA, double b = kNaiveB) { return a * E + b * h; }

struct Params {
    double L, h, E, s;
};

// A point whose F_ex L is y_true + z sigma_y, its interval +-1.96 sigma_y (divided by L).
FitPoint make_point(std::int64_t id, const Params& q, double y_true, double sigma_y, double z = 0) {
    FitPoint p;
    p.id = id;
    p.L = q.L;
    p.h = q.h;
    p.E_cb = q.E;
    p.s_cb = q.s;
    p.F_ex = (y_true + z * sigma_y) / q.L;
    const double half = 1.96 * sigma_y / q.L;
    p.lo = p.F_ex - half;
    p.hi = p.F_ex + half;
    return p;
}

// Every combination of L, h, E_cb, s_cb: 81 points.
std::vector<Params> full_design() {
    std::vector<Params> d;
    for (double L : {10.0, 20.0, 30.0})
        for (double h : {3.0, 5.0, 8.0})
            for (double E : {0.2, 0.375, 0.6})
                for (double s : {1.0 / 32, 1.0 / 16, 1.0 / 8}) d.push_back({L, h, E, s});
    return d;
}

// Sigma of y: 3% of it (the order of the estimator's 2% tolerance, for a somewhat coarse study).
constexpr double kRelSigma = 0.03;

std::vector<FitPoint> master_points(const std::vector<Params>& design, std::mt19937_64* rng = nullptr,
                                    double rel_sigma = kRelSigma, double chi = kChi) {
    std::normal_distribution<double> gauss;
    std::vector<FitPoint> pts;
    std::int64_t id = 1;
    for (const Params& q : design) {
        const double y = master_y(q.h, q.E, q.s, kA, chi, kB);
        pts.push_back(make_point(id++, q, y, rel_sigma * y, rng ? gauss(*rng) : 0));
    }
    return pts;
}

std::vector<FitPoint> naive_points(const std::vector<Params>& design, std::mt19937_64* rng = nullptr,
                                   double rel_sigma = kRelSigma) {
    std::normal_distribution<double> gauss;
    std::vector<FitPoint> pts;
    std::int64_t id = 1;
    for (const Params& q : design) {
        const double y = naive_y(q.h, q.E);
        pts.push_back(make_point(id++, q, y, rel_sigma * y, rng ? gauss(*rng) : 0));
    }
    return pts;
}

const FitConstant& get(const Fit& f, const std::string& name) {
    const FitConstant* c = f.constant(name);
    EXPECT_NE(c, nullptr) << f.model << " has no constant " << name;
    static const FitConstant missing;
    return c ? *c : missing;
}

void expect_rel(double value, double truth, double rel, const std::string& what) {
    EXPECT_NEAR(value, truth, rel * std::abs(truth)) << what;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// ---------------------------------------------------------------- every NaN is flagged

void expect_flagged(const FitConstant& c, const std::string& where) {
    const std::string w = where + " " + c.name;
    if (!c.identified) {
        EXPECT_FALSE(c.has_error) << w;
        return;
    }
    EXPECT_TRUE(std::isfinite(c.value)) << w;
    if (c.has_error) {
        EXPECT_TRUE(std::isfinite(c.std_error)) << w;
        EXPECT_TRUE(std::isfinite(c.std_error_plain)) << w;
        EXPECT_TRUE(std::isfinite(c.lo95) && std::isfinite(c.hi95)) << w;
        EXPECT_LE(c.lo95, c.value) << w;
        EXPECT_GE(c.hi95, c.value) << w;
    }
}

void expect_flagged(const Fit& f) {
    const std::string w = f.model;
    EXPECT_FALSE(f.message.empty() && !f.ok) << w << ": a fit that is not ok must say why";
    for (const FitConstant& c : f.constants) expect_flagged(c, w);
    if (!f.solved) {
        EXPECT_FALSE(f.ok) << w;
        EXPECT_TRUE(f.residuals.empty()) << w;
        for (const FitConstant& c : f.constants) EXPECT_FALSE(c.identified) << w << " " << c.name;
    } else {
        EXPECT_TRUE(std::isfinite(f.chi2)) << w;
        EXPECT_EQ(f.dof, f.n_used - f.rank) << w;
        if (f.dof > 0) {
            EXPECT_TRUE(std::isfinite(f.chi2_red) && std::isfinite(f.p_fit) && std::isfinite(f.error_scale)) << w;
        }
        if (f.r2_defined) {
            EXPECT_TRUE(std::isfinite(f.r2)) << w;
        }
        EXPECT_EQ(static_cast<int>(f.residuals.size()), f.n_used) << w;
        for (const FitResidual& r : f.residuals) {
            EXPECT_TRUE(std::isfinite(r.x) && std::isfinite(r.y) && std::isfinite(r.sigma) &&
                        std::isfinite(r.prediction) && std::isfinite(r.residual) && std::isfinite(r.normalized))
                << w << " point " << r.id;
            if (f.dof > 0) {
                EXPECT_TRUE(std::isfinite(r.prediction_error)) << w << " point " << r.id;
            }
        }
    }
    if (!f.section.varied.empty() && f.n_used > 0) {
        EXPECT_TRUE(std::isfinite(f.section.x_min) && std::isfinite(f.section.x_max)) << w;
    }
    if (f.section.varied == "L") {
        expect_flagged(f.section.mean, w);
        EXPECT_FALSE(f.section.slope_verdict.empty()) << w;
        if (f.section.slope_tested) {
            EXPECT_TRUE(std::isfinite(f.section.slope_p)) << w;
        }
    }
}

void expect_finite_numbers(const nlohmann::json& j, const std::string& path) {
    if (j.is_number_float()) {
        EXPECT_TRUE(std::isfinite(j.get<double>())) << path;
    } else if (j.is_array()) {
        for (std::size_t i = 0; i < j.size(); ++i) expect_finite_numbers(j[i], path + "[" + std::to_string(i) + "]");
    } else if (j.is_object()) {
        for (auto it = j.begin(); it != j.end(); ++it) expect_finite_numbers(it.value(), path + "." + it.key());
    }
}

void expect_flagged(const FitReport& rep) {
    for (const Fit& f : rep.fits) expect_flagged(f);
    const Consistency& c = rep.consistency;
    EXPECT_FALSE(c.verdict.empty());
    if (c.compared) {
        for (double v : {c.chi2_red_naive, c.chi2_red_master, c.p_F, c.delta_chi2, c.p_delta_chi2, c.p_fit_naive,
                         c.p_fit_master})
            EXPECT_TRUE(std::isfinite(v)) << c.verdict;
    }
    const Interpretation& in = rep.interpretation;
    EXPECT_FALSE(in.message.empty());
    for (const FitConstant* k : {&in.nu, &in.CU_dh, &in.C_f_measured, &in.nu_measured, &in.CU_dh_measured})
        expect_flagged(*k, "interpretation");
    for (const CollapsePoint& p : rep.collapse) {
        EXPECT_TRUE(std::isfinite(p.y) && std::isfinite(p.y_lo) && std::isfinite(p.y_hi)) << p.id;
        if (p.has_prediction) {
            EXPECT_TRUE(std::isfinite(p.prediction)) << p.id;
        }
        if (p.has_prediction_error) {
            EXPECT_TRUE(std::isfinite(p.prediction_error)) << p.id;
        }
    }
    // The JSON holds no non-finite number: the writer turns them into null.
    expect_finite_numbers(fit_report_json(rep), "");
}

// ---------------------------------------------------------------- distributions

TEST(FitStats, StudentTQuantileMatchesTables) {
    // t(0.975, dof) from statistical tables.
    const std::pair<int, double> table[] = {{1, 12.706204736}, {2, 4.302652730},  {5, 2.570581836},
                                            {10, 2.228138852}, {30, 2.042272456}, {1000, 1.962339081}};
    for (const auto& [dof, t] : table) EXPECT_NEAR(student_t_quantile(0.975, dof), t, 1e-8 * t) << dof;
    EXPECT_NEAR(student_t_quantile(0.025, 10), -2.228138852, 1e-8);
    EXPECT_NEAR(student_t_sf(2.228138852, 10), 0.025, 1e-9);
}

TEST(FitStats, ChiSquareAndFTailsMatchTables) {
    EXPECT_NEAR(chi2_sf(3.841458821, 1), 0.05, 1e-9);
    EXPECT_NEAR(chi2_sf(18.30703805, 10), 0.05, 1e-9);
    EXPECT_NEAR(chi2_sf(124.3421134, 100), 0.05, 1e-8);
    EXPECT_NEAR(f_sf(4.964602744, 1, 10), 0.05, 1e-9);  // F(0.95; 1, 10) = t(0.975, 10)^2
    EXPECT_NEAR(f_sf(3.325834530, 5, 10), 0.05, 1e-9);  // F(0.95; 5, 10)
}

// ---------------------------------------------------------------- exact data

TEST(FitExact, MasterConstantsRecovered) {
    const std::vector<FitPoint> pts = master_points(full_design());
    const Fit f = fit_master(pts);
    ASSERT_TRUE(f.ok) << f.message;
    EXPECT_EQ(f.n_used, 81);
    EXPECT_EQ(f.dof, 78);
    expect_rel(get(f, "a~").value, kA, 1e-10, "a~");
    expect_rel(get(f, "chi").value, kChi, 1e-10, "chi");
    expect_rel(get(f, "b~").value, kB, 1e-10, "b~");
    expect_rel(get(f, "a~chi").value, kA * kChi, 1e-10, "a~chi");
    for (const FitResidual& r : f.residuals) EXPECT_NEAR(r.normalized, 0, 1e-9) << r.id;
    EXPECT_NEAR(f.r2, 1, 1e-12);
    expect_flagged(f);
}

TEST(FitExact, NaiveConstantsRecovered) {
    const Fit f = fit_naive(naive_points(full_design()));
    ASSERT_TRUE(f.ok) << f.message;
    expect_rel(get(f, "a").value, kNaiveA, 1e-10, "a");
    expect_rel(get(f, "b").value, kNaiveB, 1e-10, "b");
    EXPECT_TRUE(f.message.empty()) << f.message;
}

TEST(FitExact, ReportCollapseAndInterpretation) {
    std::vector<FitPoint> pts = master_points(full_design());
    for (FitPoint& p : pts) p.C_f = 0.6;
    FitOptions opt;
    opt.C_f = 0.5;
    const FitReport rep = fit_all(pts, opt);
    EXPECT_EQ(rep.points_given, 81);
    EXPECT_EQ(rep.points_used, 81);
    ASSERT_EQ(rep.collapse.size(), 81u);
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const CollapsePoint& c = rep.collapse[i];
        ASSERT_TRUE(c.has_prediction);
        expect_rel(c.prediction, master_y(pts[i].h, pts[i].E_cb, pts[i].s_cb), 1e-10, "collapse prediction");
        EXPECT_NEAR(c.y_lo, pts[i].lo * pts[i].L, 1e-12 * c.y);
        EXPECT_NEAR(c.y_hi, pts[i].hi * pts[i].L, 1e-12 * c.y);
    }
    const Interpretation& in = rep.interpretation;
    ASSERT_TRUE(in.available) << in.message;
    expect_rel(in.nu.value, kA * 0.5 / 4, 1e-10, "nu");
    expect_rel(in.CU_dh.value, kB * 0.5 / 2, 1e-10, "C_U dh");
    EXPECT_EQ(in.n_C_f_measured, 81);
    expect_rel(in.C_f_measured.value, 0.6, 1e-12, "C_f measured");
    expect_rel(in.nu_measured.value, kA * 0.6 / 4, 1e-10, "nu (measured C_f)");
    expect_rel(in.CU_dh_measured.value, kB * 0.6 / 2, 1e-10, "C_U dh (measured C_f)");
    expect_flagged(rep);
}

// ---------------------------------------------------------------- coverage of the 95% intervals

// Fraction of draws whose 95% interval holds the truth, per constant.
struct Coverage {
    std::vector<std::string> names;
    std::vector<double> truth;
    std::vector<int> hits;
    int draws = 0;
    void add(const Fit& f) {
        ++draws;
        hits.resize(names.size());
        for (std::size_t k = 0; k < names.size(); ++k) {
            const FitConstant& c = get(f, names[k]);
            if (c.has_error && c.lo95 <= truth[k] && truth[k] <= c.hi95) ++hits[k];
        }
    }
    void expect_between(double lo, double hi, const std::string& model) const {
        for (std::size_t k = 0; k < names.size(); ++k) {
            const double frac = static_cast<double>(hits[k]) / draws;
            EXPECT_GE(frac, lo) << model << " " << names[k];
            EXPECT_LE(frac, hi) << model << " " << names[k];
        }
    }
};

// The 95% interval is value -/+ max(1.96 plain, t(0.975, dof) sqrt(chi2/dof) plain) (fits.hpp).
// For a Gaussian linear fit (value - truth) / plain is k Z, Z standard normal, and chi2 / dof is
// k^2 X / dof with X ~ chi2(dof) independent of Z, where k = true sigma / stated sigma. The
// fraction of intervals that hold the truth is therefore P(k |Z| <= max(1.96, t k sqrt(X / dof))),
// computed here by drawing Z and X directly (400000 draws: +-0.0005), not through the fits.
// t(0.975, dof) from statistical tables.
constexpr double kT78 = 1.9908, kT79 = 1.9905, kT10 = 2.228139, kT2 = 4.302653;

double expected_coverage(int dof, double t95, double k) {
    std::mt19937_64 rng(1234567);
    std::normal_distribution<double> z;
    std::chi_squared_distribution<double> x(dof);
    const int n = 400000;
    int hit = 0;
    for (int i = 0; i < n; ++i) {
        const double err = k * std::abs(z(rng));
        hit += err <= std::max(1.96, t95 * k * std::sqrt(x(rng) / dof));
    }
    return static_cast<double>(hit) / n;
}

// The fits' fraction over 2000 draws is that within its binomial spread (0.005; 3 sigma allowed).
constexpr int kDraws = 2000;
constexpr double kCoverSlack = 0.015;

TEST(FitCoverage, Master) {
    std::mt19937_64 rng(20240611);
    const std::vector<Params> design = full_design();
    Coverage cov{{"a~", "chi", "b~", "a~chi"}, {kA, kChi, kB, kA * kChi}, {}};
    for (int d = 0; d < kDraws; ++d) cov.add(fit_master(master_points(design, &rng)));
    const double e = expected_coverage(78, kT78, 1);
    EXPECT_GT(e, 0.95);
    cov.expect_between(e - kCoverSlack, e + kCoverSlack, "master");
}

TEST(FitCoverage, Naive) {
    std::mt19937_64 rng(77);
    const std::vector<Params> design = full_design();
    Coverage cov{{"a", "b"}, {kNaiveA, kNaiveB}, {}};
    for (int d = 0; d < kDraws; ++d) cov.add(fit_naive(naive_points(design, &rng)));
    const double e = expected_coverage(79, kT79, 1);
    cov.expect_between(e - kCoverSlack, e + kCoverSlack, "naive");
}

// h varied at fixed L, E_cb, s_cb, from the master model: a line with slope chi a~ E_cb / s_cb
// + b~ and intercept a~ E_cb. Twelve points: dof = 10. noise: true sigma / stated sigma.
void section_of_h_coverage(double noise, std::uint64_t seed, double expected_lo, double expected_hi) {
    const double L = 20, E = 0.375, s = 1.0 / 16;
    std::vector<Params> design;
    for (int k = 0; k < 12; ++k) design.push_back({L, 2.0 + k, E, s});
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> gauss;
    Coverage cov{{"intercept", "slope"}, {kA * E, kChi * kA * E / s + kB}, {}};
    for (int d = 0; d < kDraws; ++d) {
        std::vector<FitPoint> pts;
        std::int64_t id = 1;
        for (const Params& q : design) {
            const double y = master_y(q.h, q.E, q.s);
            pts.push_back(make_point(id++, q, y, kRelSigma * y, noise * gauss(rng)));
        }
        cov.add(fit_section(pts, SectionAxis::h));
    }
    const double e = expected_coverage(10, kT10, noise);
    EXPECT_GE(e, expected_lo) << noise;
    EXPECT_LE(e, expected_hi) << noise;
    cov.expect_between(e - kCoverSlack, e + kCoverSlack, "section:h, noise " + std::to_string(noise));
}

TEST(FitCoverage, SectionOfH) { section_of_h_coverage(1, 5, 0.95, 0.97); }

// Intervals stated too small (the true noise twice as large): the scatter widens the errors and
// the interval holds the truth 95% of the time, as Student's t promises.
TEST(FitCoverage, SectionOfHWithUnderstatedIntervals) { section_of_h_coverage(2, 8, 0.949, 0.953); }

// Intervals stated too large (the true noise half as large): the errors are not narrowed below
// the stated ones (max(1, sqrt(chi2/dof))), so the interval is conservative, not 95%.
TEST(FitCoverage, SectionOfHWithOverstatedIntervals) { section_of_h_coverage(0.5, 9, 0.999, 1.0); }

TEST(FitCoverage, SectionOfEcbWithTwoDegreesOfFreedom) {
    // Four points: the t quantile (4.30) carries the interval when the scatter is large.
    const double L = 20, h = 5, s = 1.0 / 16;
    std::vector<Params> design;
    for (double E : {0.2, 0.3, 0.45, 0.6}) design.push_back({L, h, E, s});
    std::mt19937_64 rng(6);
    Coverage cov{{"intercept", "slope"}, {kB * h, (1 + kChi * h / s) * kA}, {}};
    for (int d = 0; d < kDraws; ++d) cov.add(fit_section(master_points(design, &rng), SectionAxis::E_cb));
    const double e = expected_coverage(2, kT2, 1);
    cov.expect_between(e - kCoverSlack, e + kCoverSlack, "section:E_cb");
}

// ---------------------------------------------------------------- errors of exact data

// Points exactly on a line have chi2 = 0: their constants' errors are those their intervals
// give, the closed form of weighted least squares (S = sum w, Sx = sum w x, Sxx = sum w x^2,
// D = S Sxx - Sx^2: var(intercept) = Sxx / D, var(slope) = S / D), never zero.
TEST(FitErrors, PointsExactlyOnALineKeepTheirIntervalsErrors) {
    const double L = 20, E = 0.375, s = 1.0 / 16;
    const double intercept = 10, slope = 2;
    const double hs[] = {3, 4, 5, 6, 7};
    const double sig[] = {0.2, 0.3, 0.25, 0.4, 0.5};  // sigma of F_ex L at each point
    std::vector<FitPoint> pts;
    double S = 0, Sx = 0, Sxx = 0;
    for (int k = 0; k < 5; ++k) {
        pts.push_back(make_point(k + 1, {L, hs[k], E, s}, intercept + slope * hs[k], sig[k]));
        const double w = 1 / (sig[k] * sig[k]);
        S += w;
        Sx += w * hs[k];
        Sxx += w * hs[k] * hs[k];
    }
    const double D = S * Sxx - Sx * Sx;
    const double se_intercept = std::sqrt(Sxx / D), se_slope = std::sqrt(S / D);
    const Fit f = fit_section(pts, SectionAxis::h);
    ASSERT_TRUE(f.ok) << f.message;
    EXPECT_EQ(f.dof, 3);
    EXPECT_NEAR(f.chi2, 0, 1e-12);
    EXPECT_EQ(f.error_scale, 1.0);
    for (const auto& [name, value, se] : {std::tuple<const char*, double, double>{"intercept", intercept, se_intercept},
                                          {"slope", slope, se_slope}}) {
        const FitConstant& c = get(f, name);
        ASSERT_TRUE(c.has_error) << name;
        expect_rel(c.value, value, 1e-9, name);
        expect_rel(c.std_error_plain, se, 1e-9, std::string(name) + " plain error");
        expect_rel(c.std_error, se, 1e-9, std::string(name) + " error");
        // No scatter: the stated intervals' own 95% interval, +-1.96 sigma.
        expect_rel(c.hi95 - c.value, 1.96 * se, 1e-9, std::string(name) + " hi95");
        expect_rel(c.value - c.lo95, 1.96 * se, 1e-9, std::string(name) + " lo95");
    }
    for (const FitResidual& r : f.residuals) {
        // The fitted line's error at x: sqrt(var(a) + 2 x cov(a, b) + x^2 var(b)), cov = -Sx / D.
        const double var = (Sxx - 2 * r.x * Sx + r.x * r.x * S) / D;
        expect_rel(r.prediction_error, std::sqrt(var), 1e-9, "prediction error");
    }

    // A section of L with F_ex L the same at every L: its weighted mean's error is 1 / sqrt(S).
    std::vector<FitPoint> flat;
    double Sw = 0;
    for (int k = 0; k < 4; ++k) {
        flat.push_back(make_point(k + 1, {10.0 * (k + 1), 5, E, s}, 12, sig[k]));
        Sw += 1 / (sig[k] * sig[k]);
    }
    const Fit g = fit_section(flat, SectionAxis::L);
    ASSERT_TRUE(g.section.mean.has_error);
    expect_rel(g.section.mean.std_error, 1 / std::sqrt(Sw), 1e-9, "mean error");
    expect_rel(g.section.mean.hi95 - 12, 1.96 / std::sqrt(Sw), 1e-9, "mean hi95");
    EXPECT_TRUE(g.section.slope_consistent_with_zero);
    EXPECT_NEAR(g.section.slope_p, 1, 1e-9);
}

// A scatter larger than the intervals allow still widens the errors by sqrt(chi2/dof).
TEST(FitErrors, LargeScatterWidensTheErrors) {
    const double L = 20, E = 0.375, s = 1.0 / 16, sig = 0.1;
    const double off[] = {0.3, -0.3, -0.3, 0.3};  // residuals symmetric about the middle
    std::vector<FitPoint> pts;
    for (int k = 0; k < 4; ++k) pts.push_back(make_point(k + 1, {L, 3.0 + k, E, s}, 10 + 2 * (3.0 + k) + off[k], sig));
    const Fit f = fit_section(pts, SectionAxis::h);
    ASSERT_TRUE(f.ok) << f.message;
    // The symmetric residuals are orthogonal to the line: chi2 = 4 (0.3 / 0.1)^2 = 36, dof = 2.
    EXPECT_NEAR(f.chi2, 36, 1e-9);
    expect_rel(f.error_scale, std::sqrt(18.0), 1e-9, "error scale");
    const FitConstant& c = get(f, "slope");
    expect_rel(c.std_error, c.std_error_plain * std::sqrt(18.0), 1e-9, "slope error");
    expect_rel(c.hi95 - c.value, kT2 * c.std_error, 1e-6, "slope hi95");
}

// ---------------------------------------------------------------- consistency check

// Twelve points at L = 20 crossing h, E_cb and s_cb: what a combined (b) + (c) + (d) study holds.
std::vector<Params> small_design() {
    std::vector<Params> d;
    for (double h : {3.0, 5.0, 8.0})
        for (double E : {0.2, 0.6})
            for (double s : {1.0 / 32, 1.0 / 8}) d.push_back({20, h, E, s});
    return d;
}

TEST(FitConsistency, NaiveRejectedForMasterData) {
    std::mt19937_64 rng(11);
    for (int d = 0; d < 50; ++d) {
        const FitReport rep = fit_all(master_points(small_design(), &rng, 0.01, 0.05));
        const Consistency& c = rep.consistency;
        ASSERT_TRUE(c.compared) << c.verdict;
        EXPECT_TRUE(c.naive_rejected) << c.verdict;
        EXPECT_EQ(c.verdict.rfind("naive model rejected: chi2/dof ", 0), 0u) << c.verdict;
        EXPECT_GT(c.chi2_red_naive, 10 * c.chi2_red_master) << c.verdict;
        EXPECT_LT(c.p_F, 1e-6) << c.verdict;
        if (d == 0) expect_flagged(rep);
    }
}

TEST(FitConsistency, NaiveAdequateForNaiveData) {
    // The F-test is exact for Gaussian errors: the naive model passes at level 0.05 in 95% of draws.
    std::mt19937_64 rng(12);
    const int draws = 400;
    int adequate = 0;
    for (int d = 0; d < draws; ++d) {
        const FitReport rep = fit_all(naive_points(small_design(), &rng, 0.02));
        const Consistency& c = rep.consistency;
        ASSERT_TRUE(c.compared) << c.verdict;
        if (!c.naive_rejected) {
            ++adequate;
            EXPECT_EQ(c.verdict.rfind("naive model adequate: chi2/dof ", 0), 0u) << c.verdict;
        }
    }
    EXPECT_GE(adequate, 0.91 * draws);
    EXPECT_LE(adequate, 0.99 * draws);
}

TEST(FitConsistency, TooFewPointsToCompare) {
    const std::vector<Params> design{{20, 3, 0.2, 1.0 / 32}, {20, 5, 0.6, 1.0 / 16}, {20, 8, 0.375, 1.0 / 8}};
    const FitReport rep = fit_all(master_points(design));
    EXPECT_FALSE(rep.consistency.compared);
    EXPECT_TRUE(contains(rep.consistency.verdict, "too few points to compare")) << rep.consistency.verdict;
    // Three points, three constants: an exact master fit without errors.
    const Fit* m = rep.find("master");
    ASSERT_NE(m, nullptr);
    EXPECT_TRUE(m->ok) << m->message;
    EXPECT_EQ(m->dof, 0);
    EXPECT_TRUE(contains(m->message, "exact fit")) << m->message;
    expect_rel(get(*m, "chi").value, kChi, 1e-9, "chi from three points");
    EXPECT_FALSE(get(*m, "chi").has_error);
    expect_flagged(rep);
}

// ---------------------------------------------------------------- degenerate designs

TEST(FitDegenerate, TooFewPoints) {
    const FitReport one = fit_all(master_points({{20, 5, 0.375, 1.0 / 16}}));
    for (const char* model : {"naive", "master"}) {
        const Fit* f = one.find(model);
        ASSERT_NE(f, nullptr);
        EXPECT_FALSE(f->solved);
        EXPECT_TRUE(contains(f->message, "too few points: 1 used for")) << f->message;
    }
    EXPECT_EQ(one.fits.size(), 2u);  // no section from one point
    expect_flagged(one);

    // Two points, two constants: the naive model fits exactly, without errors.
    const FitReport two = fit_all(naive_points({{20, 3, 0.2, 1.0 / 16}, {20, 8, 0.6, 1.0 / 16}}));
    const Fit* n = two.find("naive");
    ASSERT_NE(n, nullptr);
    EXPECT_TRUE(n->ok) << n->message;
    EXPECT_TRUE(contains(n->message, "exact fit")) << n->message;
    expect_rel(get(*n, "a").value, kNaiveA, 1e-10, "a");
    expect_rel(get(*n, "b").value, kNaiveB, 1e-10, "b");
    EXPECT_FALSE(get(*n, "a").has_error);
    EXPECT_TRUE(std::isfinite(get(*n, "a").std_error_plain));
    EXPECT_TRUE(contains(two.find("master")->message, "too few points: 2 used for 3 constants"));
    expect_flagged(two);

    const Fit s = fit_section(master_points({{20, 5, 0.375, 1.0 / 16}}), SectionAxis::h);
    EXPECT_FALSE(s.solved);
    EXPECT_TRUE(contains(s.message, "too few points")) << s.message;
    expect_flagged(s);
}

TEST(FitDegenerate, ParameterNotVarying) {
    // E_cb varied at L = 20, h = 5, s_cb = 1/16: h / s_cb = 80 everywhere.
    std::vector<Params> design;
    for (double E : {0.2, 0.3, 0.375, 0.5, 0.6}) design.push_back({20, 5, E, 1.0 / 16});
    const FitReport rep = fit_all(master_points(design));
    const Fit* m = rep.find("master");
    ASSERT_NE(m, nullptr);
    EXPECT_FALSE(m->ok);
    EXPECT_EQ(m->rank, 2);
    EXPECT_FALSE(get(*m, "a~").identified);
    EXPECT_FALSE(get(*m, "chi").identified);
    EXPECT_FALSE(get(*m, "a~chi").identified);
    ASSERT_TRUE(get(*m, "b~").identified);  // b~ h is the intercept against E_cb
    expect_rel(get(*m, "b~").value, kB, 1e-10, "b~");
    EXPECT_TRUE(contains(m->message, "a~, chi and a~chi not identified: h / s_cb takes a single value (80)"))
        << m->message;
    // The naive model still has unique a and b (b h is the intercept), but its h dependence is
    // untested and the report says so.
    const Fit* n = rep.find("naive");
    ASSERT_NE(n, nullptr);
    EXPECT_TRUE(n->ok);
    EXPECT_TRUE(contains(n->message, "h takes a single value (5)")) << n->message;
    EXPECT_FALSE(rep.consistency.compared);
    EXPECT_TRUE(contains(rep.consistency.verdict, "cannot compare")) << rep.consistency.verdict;
    EXPECT_FALSE(rep.interpretation.nu.identified);
    EXPECT_TRUE(rep.interpretation.CU_dh.identified);
    expect_flagged(rep);

    // L alone varied: neither model's constants are separable.
    std::vector<Params> by_L;
    for (double L : {10.0, 20.0, 30.0, 40.0}) by_L.push_back({L, 5, 0.375, 1.0 / 16});
    const FitReport rl = fit_all(master_points(by_L));
    const Fit* nl = rl.find("naive");
    EXPECT_FALSE(nl->ok);
    EXPECT_TRUE(contains(nl->message, "a and b not identified: E_cb / h takes a single value (0.075)"))
        << nl->message;
    EXPECT_FALSE(rl.interpretation.available);
    expect_flagged(rl);
}

TEST(FitDegenerate, CollinearRegressors) {
    // E_cb = 0.075 h at every point, s_cb varied: E_cb and h are proportional.
    std::vector<Params> design;
    for (double h : {3.0, 5.0, 8.0})
        for (double s : {1.0 / 32, 1.0 / 16, 1.0 / 8}) design.push_back({20, h, 0.075 * h, s});
    const FitReport rep = fit_all(master_points(design));
    const Fit* n = rep.find("naive");
    EXPECT_FALSE(n->ok);
    EXPECT_EQ(n->rank, 1);
    EXPECT_TRUE(contains(n->message, "E_cb / h takes a single value (0.075): E_cb and h are proportional"))
        << n->message;
    const Fit* m = rep.find("master");
    EXPECT_FALSE(m->ok);
    EXPECT_EQ(m->rank, 2);
    EXPECT_FALSE(get(*m, "a~").identified);
    EXPECT_FALSE(get(*m, "b~").identified);
    EXPECT_FALSE(get(*m, "chi").identified);
    ASSERT_TRUE(get(*m, "a~chi").identified);  // the E_cb h / s_cb column stands apart
    expect_rel(get(*m, "a~chi").value, kA * kChi, 1e-9, "a~chi");
    EXPECT_TRUE(contains(m->message, "E_cb / h takes a single value (0.075)")) << m->message;
    // Fitted values are unique even so: the collapse still has them.
    for (std::size_t i = 0; i < rep.collapse.size(); ++i) {
        ASSERT_TRUE(rep.collapse[i].has_prediction);
        expect_rel(rep.collapse[i].prediction, master_y(design[i].h, design[i].E, design[i].s), 1e-9, "fitted");
    }
    expect_flagged(rep);
}

TEST(FitDegenerate, OpenAndBadIntervalsExcluded) {
    std::vector<FitPoint> pts = master_points(full_design());
    const std::size_t n = pts.size();
    pts[3].hi = kInf;                  // id 4: only a lower bound
    pts[10].lo = 0;                    // id 11: only an upper bound
    pts[20].hi = pts[20].lo = pts[20].F_ex;  // id 21: zero width
    pts[30].s_cb = 0;                  // id 31: bad parameter
    pts[40].F_ex = kNaN;               // id 41: no estimate
    const FitReport rep = fit_all(pts);
    EXPECT_EQ(rep.points_given, static_cast<int>(n));
    EXPECT_EQ(rep.points_used, static_cast<int>(n) - 5);
    const std::vector<std::pair<std::string, std::string>> expected = {
        {"point 4: ", "hi = inf"}, {"point 11: ", "lo = 0"}, {"point 21: ", "zero-width"},
        {"point 31: ", "s_cb = 0"}, {"point 41: ", "F_ex = nan"}};
    ASSERT_EQ(rep.excluded.size(), expected.size());
    for (std::size_t k = 0; k < expected.size(); ++k) {
        EXPECT_EQ(rep.excluded[k].rfind(expected[k].first, 0), 0u) << rep.excluded[k];
        EXPECT_TRUE(contains(rep.excluded[k], expected[k].second)) << rep.excluded[k];
    }
    const Fit* m = rep.find("master");
    EXPECT_TRUE(m->ok);
    EXPECT_EQ(m->n_used, static_cast<int>(n) - 5);
    EXPECT_EQ(m->excluded.size(), 5u);
    EXPECT_TRUE(contains(m->message, "76 of 81 points used (excluded: point 4: hi = inf")) << m->message;
    expect_rel(get(*m, "chi").value, kChi, 1e-10, "chi without the excluded points");
    for (const CollapsePoint& c : rep.collapse) EXPECT_TRUE(c.id != 4 && c.id != 11 && c.id != 21);
    // A section that lost a point says so.
    bool section_with_loss = false;
    for (const Fit& f : rep.fits)
        if (!f.section.varied.empty() && !f.excluded.empty()) {
            section_with_loss = true;
            EXPECT_TRUE(contains(f.message, "points used (excluded: point")) << f.message;
        }
    EXPECT_TRUE(section_with_loss);
    expect_flagged(rep);

    std::vector<FitPoint> none = master_points({{20, 5, 0.375, 1.0 / 16}, {20, 8, 0.375, 1.0 / 16}});
    for (FitPoint& p : none) p.hi = kInf;
    const FitReport r0 = fit_all(none);
    EXPECT_EQ(r0.points_used, 0);
    EXPECT_TRUE(contains(r0.find("naive")->message, "no usable points")) << r0.find("naive")->message;
    const Fit* sec = r0.find("section:h");  // the design still has its section, with nothing in it
    ASSERT_NE(sec, nullptr);
    EXPECT_FALSE(sec->solved);
    expect_flagged(r0);
}

TEST(FitDegenerate, TwoPointAndSinglePointSections) {
    // A centre, one point differing from it in h, one in L, and one differing in h and E_cb at
    // once (in no section).
    const std::vector<Params> design{
        {20, 5, 0.375, 1.0 / 16}, {20, 8, 0.375, 1.0 / 16}, {30, 5, 0.375, 1.0 / 16}, {20, 3, 0.6, 1.0 / 16}};
    const FitReport rep = fit_all(master_points(design));
    std::set<std::string> sections;
    for (const Fit& f : rep.fits)
        if (!f.section.varied.empty()) sections.insert(f.model);
    EXPECT_EQ(sections, (std::set<std::string>{"section:h", "section:L"}));
    const Fit* sh = rep.find("section:h");
    EXPECT_EQ(sh->n_used, 2);
    EXPECT_EQ(sh->used_ids, (std::vector<std::int64_t>{1, 2}));
    EXPECT_TRUE(contains(sh->message, "exact fit")) << sh->message;
    expect_rel(get(*sh, "slope").value, kChi * kA * 0.375 * 16 + kB, 1e-10, "h slope");
    const Fit* sl = rep.find("section:L");
    EXPECT_FALSE(sl->section.slope_tested);
    EXPECT_TRUE(contains(sl->section.slope_verdict, "untested: 2 points, no degree of freedom"))
        << sl->section.slope_verdict;
    expect_flagged(rep);

    // Points that differ in more than the varied parameter, fitted as a section anyway.
    const Fit odd = fit_section(master_points({design[0], design[1], design[3]}), SectionAxis::h);
    EXPECT_TRUE(contains(odd.message, "not a section: E_cb varies too")) << odd.message;
    expect_flagged(odd);
}

// ---------------------------------------------------------------- sections

TEST(FitSections, DetectedOnCrossedDesign) {
    // A "master" study: a centre and two points along each section through it; the s_cb
    // section keeps E_cb / s_cb = 6.
    const double L0 = 20, h0 = 5, E0 = 0.375, s0 = 1.0 / 16, R = E0 / s0;
    const std::vector<Params> design{{L0, h0, E0, s0},
                                     {10, h0, E0, s0},        {40, h0, E0, s0},
                                     {L0, 3, E0, s0},         {L0, 8, E0, s0},
                                     {L0, h0, 0.2, s0},       {L0, h0, 0.6, s0},
                                     {L0, h0, R / 32, 1.0 / 32}, {L0, h0, R / 8, 1.0 / 8}};
    const FitReport rep = fit_all(master_points(design));
    ASSERT_EQ(rep.fits.size(), 6u);
    const std::vector<std::string> models{"naive", "master", "section:L", "section:h", "section:E_cb", "section:s_cb"};
    for (std::size_t k = 0; k < models.size(); ++k) EXPECT_EQ(rep.fits[k].model, models[k]);
    const std::vector<std::vector<std::int64_t>> members{{1, 2, 3}, {1, 4, 5}, {1, 6, 7}, {1, 8, 9}};
    for (std::size_t k = 0; k < 4; ++k) {
        const Fit& f = rep.fits[k + 2];
        std::vector<std::int64_t> ids = f.used_ids;
        std::sort(ids.begin(), ids.end());
        EXPECT_EQ(ids, members[k]) << f.model;
        EXPECT_TRUE(f.ok) << f.model << ": " << f.message;
    }
    const double y0 = master_y(h0, E0, s0);
    const Fit* L = rep.find("section:L");
    EXPECT_NEAR(get(*L, "slope").value, 0, 1e-10 * y0);
    expect_rel(get(*L, "intercept").value, y0, 1e-10, "L intercept");
    expect_rel(L->section.mean.value, y0, 1e-12, "L mean");
    const Fit* h = rep.find("section:h");
    expect_rel(get(*h, "slope").value, kChi * kA * E0 / s0 + kB, 1e-10, "h slope");
    expect_rel(get(*h, "intercept").value, kA * E0, 1e-10, "h intercept");
    const Fit* E = rep.find("section:E_cb");
    expect_rel(get(*E, "slope").value, (1 + kChi * h0 / s0) * kA, 1e-10, "E_cb slope");
    expect_rel(get(*E, "intercept").value, kB * h0, 1e-10, "E_cb intercept");
    const Fit* s = rep.find("section:s_cb");
    expect_rel(get(*s, "slope").value, kA * R, 1e-10, "s_cb slope");
    expect_rel(get(*s, "intercept").value, (kA * kChi * R + kB) * h0, 1e-10, "s_cb intercept");
    ASSERT_EQ(s->section.fixed.size(), 3u);
    EXPECT_EQ(s->section.fixed[2].first, "E_cb/s_cb");
    EXPECT_DOUBLE_EQ(s->section.fixed[2].second, R);
    EXPECT_DOUBLE_EQ(s->section.x_min, 1.0 / 32);
    EXPECT_DOUBLE_EQ(s->section.x_max, 1.0 / 8);
    // The whole study determines the master model.
    const Fit* m = rep.find("master");
    ASSERT_TRUE(m->ok) << m->message;
    expect_rel(get(*m, "chi").value, kChi, 1e-10, "chi");
    expect_flagged(rep);
}

// Section (b) in three boxes at L = 20: the box that grows with the bed (H = 1.5 h, h = 3 to 7)
// and two fixed ones (H = 7.5 for h = 3 to 5, H = 10.5 for h = 3 to 7), with a made-up box
// effect, F_ex L lower by k (H - 1.5 h) in a box taller than 1.5 h. Each box is its own
// section, named among the fixed parameters; a point with H = 1.5 h in a fixed box (h = 5 in
// 7.5, h = 7 in 10.5) is in the growing box's section too, and the growing box's points there
// in the fixed box's. Pooled, the slope would be neither box's.
TEST(FitSections, SectionsOfHArePerBox) {
    const double L = 20, E = 0.375, s = 1.0 / 16, k = 0.5;
    std::vector<FitPoint> pts;
    std::int64_t id = 1;
    auto add = [&](double h, double H) {
        const double y = master_y(h, E, s) - k * (H - 1.5 * h);
        FitPoint p = make_point(id++, {L, h, E, s}, y, 0.02 * y);
        p.H = H;
        pts.push_back(p);
    };
    for (double h : {3, 4, 5, 6, 7}) add(h, 1.5 * h);  // ids 1-5
    for (double h : {3, 4, 5}) add(h, 7.5);            // ids 6-8
    for (double h : {3, 4, 5, 6, 7}) add(h, 10.5);     // ids 9-13
    const FitReport rep = fit_all(pts);
    std::map<std::string, std::vector<std::int64_t>> members;  // the box, as named -> ids
    std::map<std::string, double> slopes;
    for (const Fit& f : rep.fits) {
        if (f.model != "section:h") {
            EXPECT_TRUE(f.model == "naive" || f.model == "master") << f.model << ": every point is at one L, h = 5 in three boxes";
            continue;
        }
        ASSERT_EQ(f.section.fixed.size(), 4u);
        EXPECT_EQ(f.section.fixed[0], (std::pair<std::string, double>{"L", L}));
        const auto& [box, value] = f.section.fixed[3];
        std::ostringstream name_text;
        name_text << box << " = " << value;
        const std::string name = name_text.str();
        std::vector<std::int64_t> ids = f.used_ids;
        std::sort(ids.begin(), ids.end());
        members[name] = ids;
        slopes[name] = get(f, "slope").value;
        EXPECT_TRUE(f.ok) << name << ": " << f.message;
        EXPECT_LT(f.chi2_red, 1e-12) << name << ": the points of one box lie on a line";
    }
    // (The growing box's h = 5 and h = 7 are H = 7.5 and H = 10.5: in those sections too.)
    const std::map<std::string, std::vector<std::int64_t>> want{
        {"H = 7.5", {3, 6, 7, 8}}, {"H = 10.5", {5, 9, 10, 11, 12, 13}}, {"H/h = 1.5", {1, 2, 3, 4, 5, 8, 13}}};
    EXPECT_EQ(members, want);
    const double slope = kChi * kA * E / s + kB;
    expect_rel(slopes["H/h = 1.5"], slope, 1e-10, "the growing box's slope");
    expect_rel(slopes["H = 7.5"], slope + 1.5 * k, 1e-10, "a fixed box's slope");
    expect_rel(slopes["H = 10.5"], slope + 1.5 * k, 1e-10, "the other fixed box's slope");

    // The single fit over points of two boxes says so.
    std::vector<FitPoint> mixed(pts.begin(), pts.begin() + 5);
    mixed.push_back(pts[8]);  // h = 3 in H = 10.5
    const Fit f = fit_section(mixed, SectionAxis::h);
    EXPECT_TRUE(contains(f.message, "not a section: the box's height H varies too")) << f.message;
}

TEST(FitSections, SlopeOfLTested) {
    // F_ex L = 12 with residuals +d, -d, -d, +d at L = 10, 20, 30, 40: symmetric in L, so the
    // fitted slope is exactly 0 and the spread gives it an error.
    std::vector<FitPoint> flat;
    const double y0 = 12, d = 0.1, sig = 0.1;
    const double off[] = {d, -d, -d, d};
    for (int k = 0; k < 4; ++k) flat.push_back(make_point(k + 1, {10.0 * (k + 1), 5, 0.375, 1.0 / 16}, y0 + off[k], sig));
    const Fit f = fit_section(flat, SectionAxis::L);
    ASSERT_TRUE(f.section.slope_tested);
    EXPECT_TRUE(f.section.slope_consistent_with_zero) << f.section.slope_verdict;
    EXPECT_NEAR(f.section.slope_p, 1, 1e-9);
    EXPECT_NEAR(f.section.mean.value, y0, 1e-12);
    EXPECT_TRUE(contains(f.section.slope_verdict, "slope consistent with zero")) << f.section.slope_verdict;

    // F_ex L = 12 + 0.5 L with the same small residuals: a slope far outside its error.
    std::vector<FitPoint> rising;
    for (int k = 0; k < 4; ++k) {
        const double L = 10.0 * (k + 1);
        rising.push_back(make_point(k + 1, {L, 5, 0.375, 1.0 / 16}, y0 + 0.5 * L + off[k], sig));
    }
    const Fit g = fit_section(rising, SectionAxis::L);
    ASSERT_TRUE(g.section.slope_tested);
    EXPECT_FALSE(g.section.slope_consistent_with_zero) << g.section.slope_verdict;
    expect_rel(get(g, "slope").value, 0.5, 1e-12, "slope");
    EXPECT_TRUE(contains(g.section.slope_verdict, "slope not consistent with zero")) << g.section.slope_verdict;
    expect_flagged(g);
}

// ---------------------------------------------------------------- JSON

TEST(FitJson, ShapeAndNulls) {
    const FitReport rep = fit_all(master_points({{20, 3, 0.2, 1.0 / 32}, {20, 5, 0.6, 1.0 / 16},
                                                 {20, 8, 0.375, 1.0 / 8}, {30, 8, 0.375, 1.0 / 8}}));
    const nlohmann::json j = fit_report_json(rep);
    EXPECT_EQ(j["points_used"], 4);
    ASSERT_EQ(j["models"].size(), 2u);
    EXPECT_EQ(j["models"][1]["model"], "master");
    EXPECT_EQ(j["models"][1]["constants"][1]["name"], "chi");
    ASSERT_EQ(j["sections"].size(), 1u);  // L at h = 8, E_cb = 0.375, s_cb = 1/8
    const nlohmann::json& sec = j["sections"][0];
    EXPECT_EQ(sec["varied"], "L");
    EXPECT_EQ(sec["fixed"]["h"], 8.0);
    // Two points: an exact line, so no error, and null where the number does not exist.
    EXPECT_TRUE(sec["constants"][1]["stderr"].is_null());
    EXPECT_TRUE(sec["chi2_red"].is_null());
    EXPECT_FALSE(sec["slope_zero"]["tested"].get<bool>());
    EXPECT_EQ(sec["line"]["x"][0], 20.0);
    EXPECT_EQ(sec["line"]["x"][1], 30.0);
    EXPECT_TRUE(j["consistency"]["verdict"].is_string());
    EXPECT_EQ(j["collapse"].size(), 4u);
    EXPECT_TRUE(j["interpretation"]["measured"]["C_f"]["value"].is_null());
    expect_flagged(rep);
}

}  // namespace

// ---------------------------------------------------------------- predictions at a new point

namespace {

TEST(FitPrediction, TheSectionThroughThePointOrTheMasterPredictsWithTheFittedValuesError) {
    // Along L: F_ex L = 12 + 8 / L exactly, 3% intervals at L = 10 and 20. The prediction at
    // L = 40 is the line's value; its error is the fitted value's from the stated intervals
    // (two points, no degree of freedom): sigma_y^2 (g^T (X^T W X)^-1 g), here worked out by hand.
    auto fs = [](double L) { return 12 + 8 / L; };
    std::vector<FitPoint> known;
    for (double L : {10.0, 20.0}) known.push_back(make_point(static_cast<std::int64_t>(L), {L, 5, 0.375, 0.0625}, fs(L), kRelSigma * fs(L)));
    FitPoint at = make_point(40, {40, 5, 0.375, 0.0625}, 0, 1);
    FexPrediction p = predict_F_ex(known, at);
    ASSERT_TRUE(p.ok) << p.why;
    EXPECT_EQ(p.model, "finite_size:1/L");
    EXPECT_EQ(p.points, 2);
    EXPECT_NEAR(p.F_ex, fs(40) / 40, 1e-9 * fs(40) / 40);
    // Two points, x = 1/L: the line through them evaluated at x0 = 1/40 has variance
    // ((x0 - x2) / (x1 - x2))^2 s1^2 + ((x0 - x1) / (x2 - x1))^2 s2^2.
    const double x1 = 0.1, x2 = 0.05, x0 = 0.025, s1 = kRelSigma * fs(10), s2 = kRelSigma * fs(20);
    const double sd = std::sqrt(std::pow((x0 - x2) / (x1 - x2), 2) * s1 * s1 + std::pow((x0 - x1) / (x2 - x1), 2) * s2 * s2);
    EXPECT_NEAR(p.ln_sd, sd / fs(40), 1e-9);
    // Along h: the section's line. Along s_cb at a fixed E_cb / s_cb, likewise.
    known = {make_point(1, {10, 3, 0.375, 0.0625}, 30, 0.9), make_point(2, {10, 4, 0.375, 0.0625}, 40, 1.2)};
    p = predict_F_ex(known, make_point(3, {10, 6, 0.375, 0.0625}, 0, 1));
    ASSERT_TRUE(p.ok) << p.why;
    EXPECT_EQ(p.model, "section:h");
    EXPECT_NEAR(p.F_ex, 60.0 / 10, 1e-9);
    known = {make_point(1, {10, 5, 0.2, 1.0 / 30}, 20, 0.6), make_point(2, {10, 5, 0.4, 2.0 / 30}, 24, 0.7)};
    p = predict_F_ex(known, make_point(3, {10, 5, 0.6, 0.1}, 0, 1));
    ASSERT_TRUE(p.ok) << p.why;
    EXPECT_EQ(p.model, "section:s_cb");
    EXPECT_NEAR(p.F_ex, 28.0 / 10, 1e-9);
    // Off every section of the known points: the master model, which needs three of them that fix it.
    std::vector<FitPoint> grid;
    std::int64_t id = 1;
    for (const Params& q : std::vector<Params>{{10, 3, 0.2, 0.0625}, {10, 5, 0.375, 0.0625}, {10, 8, 0.6, 1.0 / 32}, {20, 5, 0.2, 0.125}})
        grid.push_back(make_point(id++, q, master_y(q.h, q.E, q.s), kRelSigma * master_y(q.h, q.E, q.s)));
    const Params far{30, 4, 0.5, 0.1};
    p = predict_F_ex(grid, make_point(99, far, 0, 1));
    ASSERT_TRUE(p.ok) << p.why;
    EXPECT_EQ(p.model, "master");
    EXPECT_NEAR(p.F_ex, master_y(far.h, far.E, far.s) / far.L, 1e-9 * master_y(far.h, far.E, far.s));
    EXPECT_GT(p.ln_sd, 0);
    // Too few points, or none usable: no prediction, and why.
    p = predict_F_ex({known[0]}, make_point(3, {10, 5, 0.6, 0.1}, 0, 1));
    EXPECT_FALSE(p.ok);
    EXPECT_FALSE(p.why.empty());
    FitPoint open = known[1];
    open.hi = kInf;
    EXPECT_FALSE(predict_F_ex({known[0], open}, make_point(3, {10, 5, 0.6, 0.1}, 0, 1)).ok);
}

}  // namespace
