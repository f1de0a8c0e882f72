// Tests of the finite-size model (orchestrator/measure/fits.hpp, FiniteSizeFit) on synthetic sections of
// L: F_ex L generated from known c0, c1, c2 with Gaussian noise of a known sigma and the 95%
// interval +-1.96 sigma around it. Expected numbers come from the generating constants, from
// the weighted least-squares formulas written out here, or from the test level (the F-test's
// false-alarm rate when c2 = 0), never from the code under test.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "orchestrator/measure/fits.hpp"
#include "orchestrator/measure/fit_json.hpp"

namespace {

using namespace wetsweep;

// Section (a) of issue 16: L = 10, 15, 20, 30, 40 with two seeds at 10, 15 and 20.
const std::vector<double> kStudyL{10, 10, 15, 15, 20, 20, 30, 40};

double truth(double L, double c0, double c1, double c2) { return c0 + c1 / L + c2 / (L * L); }

// A point of the section h = 5, E_cb = 0.375, s_cb = 1/16 whose F_ex L is y + z sigma_y.
FitPoint point(std::int64_t id, double L, double y, double sigma_y, double z = 0, double h = 5) {
    FitPoint p;
    p.id = id;
    p.L = L;
    p.h = h;
    p.E_cb = 0.375;
    p.s_cb = 1.0 / 16;
    p.F_ex = (y + z * sigma_y) / L;
    p.lo = p.F_ex - 1.96 * sigma_y / L;
    p.hi = p.F_ex + 1.96 * sigma_y / L;
    return p;
}

std::vector<FitPoint> section(const std::vector<double>& Ls, double c0, double c1, double c2, double rel_sigma,
                              std::mt19937_64* rng = nullptr, double h = 5, std::int64_t first_id = 1) {
    std::normal_distribution<double> gauss;
    std::vector<FitPoint> pts;
    std::int64_t id = first_id;
    for (double L : Ls) {
        const double y = truth(L, c0, c1, c2);
        pts.push_back(point(id++, L, y, rel_sigma * y, rng ? gauss(*rng) : 0, h));
    }
    return pts;
}

bool inside(const FitConstant& c, double v) { return c.has_error && c.lo95 <= v && v <= c.hi95; }

TEST(FiniteSize, ExactLineRecoveredWithTheIntervalsErrors) {
    const double c0 = 12.5, c1 = 8;
    const std::vector<FitPoint> pts = section(kStudyL, c0, c1, 0, 0.02);
    const FiniteSizeFit fs = fit_finite_size(pts);
    ASSERT_TRUE(fs.linear.ok) << fs.linear.message;
    EXPECT_EQ(fs.chosen_order, 1) << fs.choice;
    EXPECT_TRUE(fs.f_tested);
    EXPECT_NEAR(fs.c0().value, c0, 1e-9);
    EXPECT_NEAR(fs.linear.constant("c1")->value, c1, 1e-8);
    // Weighted least squares for y = c0 + c1 x, x = 1/L: var(c0) = Sxx / (S Sxx - Sx^2).
    double S = 0, Sx = 0, Sxx = 0;
    for (const FitPoint& p : pts) {
        const double sigma = (p.hi - p.lo) / (2 * 1.96) * p.L, w = 1 / (sigma * sigma), x = 1 / p.L;
        S += w;
        Sx += w * x;
        Sxx += w * x * x;
    }
    const double se0 = std::sqrt(Sxx / (S * Sxx - Sx * Sx));
    EXPECT_NEAR(fs.c0().std_error_plain, se0, 1e-9 * se0);
    // Points exactly on the line: the errors are the intervals' (scale 1), never zero.
    EXPECT_NEAR(fs.c0().std_error, se0, 1e-9 * se0);
    EXPECT_NEAR(fs.c0().lo95, c0 - 1.96 * se0, 1e-9 * se0);
    EXPECT_NEAR(fs.c0().hi95, c0 + 1.96 * se0, 1e-9 * se0);
    EXPECT_TRUE(fs.depends_on_L);
    EXPECT_NE(fs.verdict.find("depends on L"), std::string::npos) << fs.verdict;
    EXPECT_EQ(fs.n_L_values, 5);
    EXPECT_EQ(fs.L_min, 10);
    EXPECT_EQ(fs.L_max, 40);
    // The band: the curve itself, at 1/L = 0 exactly c0's interval, at 1/L_min the fitted value.
    ASSERT_EQ(fs.band.size(), 41u);
    EXPECT_EQ(fs.band.front().inv_L, 0);
    EXPECT_NEAR(fs.band.front().y, c0, 1e-9);
    EXPECT_NEAR(fs.band.front().lo95, fs.c0().lo95, 1e-9);
    EXPECT_NEAR(fs.band.front().hi95, fs.c0().hi95, 1e-9);
    EXPECT_NEAR(fs.band.back().inv_L, 0.1, 1e-15);
    EXPECT_NEAR(fs.band.back().y, truth(10, c0, c1, 0), 1e-9);
    for (const FiniteSizeBandPoint& b : fs.band) {
        EXPECT_LT(b.lo95, b.y);
        EXPECT_GT(b.hi95, b.y);
    }
}

TEST(FiniteSize, ConstantFExLDoesNotDependOnL) {
    const std::vector<FitPoint> pts = section(kStudyL, 12.5, 0, 0, 0.02);
    const FiniteSizeFit fs = fit_finite_size(pts);
    EXPECT_EQ(fs.chosen_order, 1);
    EXPECT_TRUE(fs.depends_on_L_tested);
    EXPECT_FALSE(fs.depends_on_L) << fs.verdict;
    EXPECT_NE(fs.verdict.find("does not depend on L"), std::string::npos) << fs.verdict;
}

// With c2 = 0 the F-test picks the 1/L^2 model at the rate of its level (5%), and the chosen
// model's intervals hold c0 and c1 at least 95% of the time.
TEST(FiniteSize, NoCurvatureKeepsTheOneOverLModel) {
    std::mt19937_64 rng(160007);
    const double c0 = 12.5, c1 = 8;
    const int n = 2000;
    int quadratic = 0, c0_in = 0, c1_in = 0;
    for (int k = 0; k < n; ++k) {
        const FiniteSizeFit fs = fit_finite_size(section(kStudyL, c0, c1, 0, 0.02, &rng));
        ASSERT_TRUE(fs.f_tested) << fs.choice;
        if (fs.chosen_order == 2) ++quadratic;
        c0_in += inside(fs.c0(), c0);
        c1_in += inside(*fs.chosen().constant("c1"), c1);
    }
    std::printf("[ measured ] c2 = 0: 1/L^2 chosen in %d of %d draws; c0 inside its 95%% interval %d, c1 %d\n",
                quadratic, n, c0_in, c1_in);
    // Binomial sd of a 5% rate over 2000: 0.5%.
    EXPECT_GT(quadratic, 0.035 * n);
    EXPECT_LT(quadratic, 0.065 * n);
    EXPECT_GE(c0_in, 0.94 * n);
    EXPECT_GE(c1_in, 0.94 * n);
    EXPECT_LT(c0_in, n);  // the intervals are not so wide that they always hold it
}

TEST(FiniteSize, StrongCurvatureChoosesTheOneOverLSquaredModel) {
    std::mt19937_64 rng(160008);
    // At L = 10 the 1/L^2 term is 10, eight times the 1/L term; 1% errors (about 0.2 at L = 10).
    const double c0 = 12.5, c1 = -10, c2 = 1000;
    const int n = 400;
    int quadratic = 0, c0_in = 0, c2_in = 0;
    for (int k = 0; k < n; ++k) {
        const FiniteSizeFit fs = fit_finite_size(section(kStudyL, c0, c1, c2, 0.01, &rng));
        if (fs.chosen_order != 2) continue;
        ++quadratic;
        c0_in += inside(fs.c0(), c0);
        c2_in += inside(*fs.quadratic.constant("c2"), c2);
        EXPECT_TRUE(fs.depends_on_L);
    }
    std::printf("[ measured ] c2 = 1000: 1/L^2 chosen in %d of %d draws; c0 inside %d, c2 inside %d\n", quadratic,
                n, c0_in, c2_in);
    EXPECT_GE(quadratic, 0.99 * n);
    EXPECT_GE(c0_in, 0.93 * quadratic);
    EXPECT_GE(c2_in, 0.93 * quadratic);
    // Without noise the three constants come back exactly.
    const FiniteSizeFit exact = fit_finite_size(section(kStudyL, c0, c1, c2, 0.01));
    EXPECT_EQ(exact.chosen_order, 2) << exact.choice;
    EXPECT_NEAR(exact.c0().value, c0, 1e-7);
    EXPECT_NEAR(exact.quadratic.constant("c1")->value, c1, 1e-5);
    EXPECT_NEAR(exact.quadratic.constant("c2")->value, c2, 1e-4);
    EXPECT_NEAR(exact.band.front().y, c0, 1e-7);
}

TEST(FiniteSize, TwoLValuesOnlyKeepTheOneOverLModelUntested) {
    const FiniteSizeFit fs = fit_finite_size(section({10, 10, 20, 20}, 12, 8, 0, 0.02));
    EXPECT_TRUE(fs.linear.ok);
    EXPECT_EQ(fs.linear.dof, 2);
    EXPECT_FALSE(fs.quadratic.ok);
    EXPECT_FALSE(fs.quadratic.constant("c2")->identified);
    EXPECT_NE(fs.quadratic.message.find("L takes 2 values"), std::string::npos) << fs.quadratic.message;
    EXPECT_FALSE(fs.f_tested);
    EXPECT_EQ(fs.chosen_order, 1);
    EXPECT_NEAR(fs.c0().value, 12, 1e-9);
    EXPECT_EQ(fs.n_L_values, 2);

    // Two points: the line passes through both, no error, nothing tested.
    const FiniteSizeFit two = fit_finite_size(section({10, 20}, 12, 8, 0, 0.02));
    EXPECT_TRUE(two.linear.ok);
    EXPECT_EQ(two.linear.dof, 0);
    EXPECT_FALSE(two.c0().has_error);
    EXPECT_FALSE(two.depends_on_L_tested);
    EXPECT_NE(two.verdict.find("untested"), std::string::npos) << two.verdict;
    EXPECT_FALSE(two.band.empty());
    EXPECT_TRUE(std::isnan(two.band.front().lo95));

    // Three L values, three points: the 1/L^2 model would be exact, so the F-test is not made.
    const FiniteSizeFit three = fit_finite_size(section({10, 20, 40}, 12, 8, 50, 0.02));
    EXPECT_TRUE(three.quadratic.ok);
    EXPECT_EQ(three.quadratic.dof, 0);
    EXPECT_FALSE(three.f_tested);
    EXPECT_EQ(three.chosen_order, 1);
    EXPECT_NE(three.choice.find("one point more"), std::string::npos) << three.choice;
}

TEST(FiniteSize, OneLValue) {
    const FiniteSizeFit fs = fit_finite_size(section({20, 20, 20}, 12, 8, 0, 0.02));
    EXPECT_FALSE(fs.linear.ok);
    EXPECT_FALSE(fs.linear.constant("c1")->identified);
    EXPECT_NE(fs.linear.message.find("L takes 1 value"), std::string::npos) << fs.linear.message;
    EXPECT_FALSE(fs.f_tested);
    EXPECT_FALSE(fs.depends_on_L_tested);
    EXPECT_TRUE(fs.band.empty());
    // fit_all finds no section of L, hence no finite-size model.
    EXPECT_TRUE(fit_all(section({20, 20, 20}, 12, 8, 0, 0.02)).finite_size.empty());
    EXPECT_TRUE(fit_all({}).finite_size.empty());
}

TEST(FiniteSize, OnePerSectionOfSeveral) {
    // Two sections of L (h = 3 and h = 5) and an h section at L = 20 crossing them.
    std::vector<FitPoint> pts = section({10, 20, 30, 40}, 9, 5, 0, 0.02, nullptr, 3, 1);
    const std::vector<FitPoint> b = section({10, 15, 20, 30}, 14, -6, 0, 0.02, nullptr, 5, 11);
    pts.insert(pts.end(), b.begin(), b.end());
    pts.push_back(point(21, 20, 20, 0.4, 0, 7));
    const FitReport rep = fit_all(pts);
    ASSERT_EQ(rep.finite_size.size(), 2u);
    for (const FiniteSizeFit& fs : rep.finite_size) {
        ASSERT_EQ(fs.linear.section.fixed.size(), 3u);
        const double h = fs.linear.section.fixed[0].second;
        EXPECT_EQ(fs.linear.section.fixed[0].first, "h");
        EXPECT_EQ(fs.linear.n_used, 4);
        EXPECT_TRUE(fs.linear.message.empty()) << fs.linear.message;
        EXPECT_NEAR(fs.c0().value, h == 3 ? 9 : 14, 1e-9);
        EXPECT_NEAR(fs.linear.constant("c1")->value, h == 3 ? 5 : -6, 1e-8);
    }
    // Given points of several sections, the fit says it is not a section.
    const FiniteSizeFit mixed = fit_finite_size(pts);
    EXPECT_NE(mixed.linear.message.find("not a section: h varies too"), std::string::npos)
        << mixed.linear.message;
}

TEST(FiniteSize, Json) {
    const FitReport rep = fit_all(section(kStudyL, 12.5, 8, 0, 0.02));
    const nlohmann::json j = fit_report_json(rep);
    ASSERT_TRUE(j.contains("finite_size"));
    ASSERT_EQ(j["finite_size"].size(), 1u);
    const nlohmann::json& fs = j["finite_size"][0];
    EXPECT_EQ(fs["chosen"], "finite_size:1/L");
    EXPECT_EQ(fs["chosen_order"], 1);
    EXPECT_EQ(fs["models"].size(), 2u);
    EXPECT_EQ(fs["models"][1]["model"], "finite_size:1/L^2");
    EXPECT_EQ(fs["models"][0]["varied"], "1/L");
    EXPECT_EQ(fs["fixed"]["h"], 5);
    EXPECT_NEAR(fs["c0"]["value"].get<double>(), 12.5, 1e-9);
    EXPECT_TRUE(fs["f_test"]["tested"].get<bool>());
    EXPECT_EQ(fs["f_test"]["level"], 0.05);
    EXPECT_EQ(fs["band"].size(), 41u);
    EXPECT_TRUE(fs["models"][0]["line"].is_null());  // no intercept/slope: not a straight section line
    EXPECT_TRUE(fs["depends_on_L"]["depends"].get<bool>());
    // Exact points: the 1/L^2 fit has chi2 = 0 and F = 0 / 0 taken as no evidence.
    EXPECT_EQ(fs["f_test"]["p"], 1);
}

}  // namespace
