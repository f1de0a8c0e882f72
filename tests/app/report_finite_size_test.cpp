// The report's finite-size section (app/report/report_markdown.cpp) on a synthetic store: a study at
// three L values whose estimates are written directly, F_ex L = (master model) + c1 / L with
// c1 = 20, so every section of L has a known c0 (the master model's value) and slope c1.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "app/report/report_format.hpp"
#include "app/report/report_markdown.hpp"
#include "app/report/report_model.hpp"
#include "app/report/report_plots.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/store.hpp"

namespace {

using namespace wetsweep;
namespace report = wetsweep::app::report;

constexpr double kA = 3.1, kChi = 0.02, kB = 1.7, kC1 = 20;
double c0_of(double h, double E, double s) { return (1 + kChi * h / s) * kA * E + kB * h; }

bool has(const std::string& md, const std::string& s) { return md.find(s) != std::string::npos; }

// The point complete, its F_ex L = c0 + kC1 / L exactly, with a 2% interval:
// sigma(F_ex L) = 0.04 F_ex L / 3.92.
void finish_on_the_model(Store& s, const PointRow& p) {
    PointUpdate u;
    u.status = WorkStatus::Complete;
    u.bracketed = true;
    u.F_ex = (c0_of(p.h, p.E_cb, p.s_cb) + kC1 / p.L) / p.L;
    u.lo = u.F_ex * 0.98;
    u.hi = u.F_ex * 1.02;
    u.w = u.w_rel = std::nan("");
    u.runs = 10;
    s.update_point(p.id, u);
}

TEST(ReportFiniteSize, SectionsAtThreeSizes) {
    const std::string db = "/tmp/wetsweep-report-fs-" + std::to_string(getpid()) + ".db";
    std::remove(db.c_str());
    const std::string text =
        R"({"name": "sizes", "grid": {"L": [10, 15, 20], "h": [3, 5], "E_cb": [0.2, 0.375], "s_cb": 0.0625},
            "protocol": {"seed": 3}})";
    std::int64_t id = 0;
    {
        Store s(db);
        SpecParse sp = parse_spec_text(text);
        ASSERT_TRUE(sp.errors.empty()) << sp.errors[0].field << ": " << sp.errors[0].reason;
        id = s.insert_study(sp.spec, text);
        const auto points = s.points(id);
        ASSERT_EQ(points.size(), 12u);
        for (const PointRow& p : points) finish_on_the_model(s, p);
    }
    Store s(db, true);
    const report::ReportData rep = report::load_report(s, {id});

    // The model: four sections of L (h x E_cb), each with c0 and c1 recovered exactly.
    ASSERT_EQ(rep.fits.finite_size.size(), 4u);
    for (const FiniteSizeFit& fs : rep.fits.finite_size) {
        const auto& fixed = fs.linear.section.fixed;
        ASSERT_EQ(fixed.size(), 4u);
        const double c0 = c0_of(fixed[0].second, fixed[1].second, fixed[2].second);
        // The box, from the points' stored scenes: the default H = 1.5 h.
        EXPECT_EQ(fixed[3].first, "H");
        EXPECT_DOUBLE_EQ(fixed[3].second, 1.5 * fixed[0].second);
        EXPECT_EQ(fs.chosen_order, 1);
        EXPECT_NEAR(fs.c0().value, c0, 1e-9 * c0);
        EXPECT_NEAR(fs.linear.constant("c1")->value, kC1, 1e-7);
        EXPECT_TRUE(fs.c0().lo95 < c0 && c0 < fs.c0().hi95);
        EXPECT_TRUE(fs.depends_on_L);
    }
    EXPECT_EQ(rep.n_L_values, 3);
    EXPECT_EQ(rep.largest_L, 20);
    const Fit* m20 = rep.fits_largest_L.find("master");
    ASSERT_NE(m20, nullptr);
    EXPECT_EQ(m20->n_used, 4);
    // The default box H = 1.5 h follows h one to one: one geometry, not a fit per box.
    EXPECT_TRUE(rep.largest_L_by_box.empty());
    // At L = 20 alone F_ex L = c0 + 1 exactly: the master model's a~ and chi are the generating
    // ones, b~ h absorbs the constant 1 only approximately (1 is not proportional to h), so
    // the fit is not exact and the consistency check is made.
    EXPECT_TRUE(rep.fits_largest_L.consistency.compared) << rep.fits_largest_L.consistency.verdict;

    report::ReportOutput out;
    out.db_abs = db;
    out.command = "wetsweep report";
    out.generated_at = "now";
    report::PlotSet plots;  // nothing drawn: the text must stand without the plots
    const std::string md = report::make_markdown(rep, out, plots);
    EXPECT_TRUE(has(md, "## Finite size")) << md;
    EXPECT_TRUE(has(md, "### F_ex L against 1/L (h = 3, E_cb = 0.2, s_cb = 0.0625, H = 4.5)"));
    EXPECT_TRUE(has(md, "#### 1/L model"));
    EXPECT_TRUE(has(md, "#### 1/L^2 model"));
    EXPECT_TRUE(has(md, "Model: `F_ex L = c0 + c1 / L + c2 / L^2`"));
    // Three L values, three points per section: the 1/L^2 model would be exact, so no F-test.
    EXPECT_TRUE(has(md, "**Chosen: 1/L model: the 1/L^2 model would pass exactly through the 3 points"));
    EXPECT_TRUE(has(md, "rejects it at the level 0.05"));
    EXPECT_TRUE(has(md, "**Does F_ex L depend on L?** F_ex L depends on L: c1 = 20 ["));
    EXPECT_TRUE(has(md, "3 values of L from 10 to 20."));
    // Sections of h (E_cb fixed; the box grows with h) and of E_cb (h fixed) at each L, side by side.
    EXPECT_TRUE(has(md, "### Sections at several sizes"));
    for (const char* L : {"10", "15", "20"}) {
        EXPECT_TRUE(has(md, std::string("| (b) h | E_cb = 0.2, s_cb = 0.0625, H/h = 1.5 | ") + L + " | 2 | ")) << L;
        EXPECT_TRUE(has(md, std::string("| (c) E_cb | h = 3, s_cb = 0.0625, H = 4.5 | ") + L + " | 2 | ")) << L;
    }
    EXPECT_TRUE(has(md, "### Master fit at the largest L alone and on all points"));
    EXPECT_TRUE(has(md, "| L = 20 alone | 4 | "));
    EXPECT_TRUE(has(md, "| all (3 values of L) | 12 | "));
    EXPECT_TRUE(has(md, "No fitted point has a measured C_f."));
    // The interpretation of the fit at L = 20 alone: nu = a~ C_f / 4 and C_U dh = b~ C_f / 2
    // with the stated C_f = 1/2, from that fit's own a~ and b~ (not the all-sizes fit's).
    const FitConstant* a20 = m20->constant("a~");
    const FitConstant* b20 = m20->constant("b~");
    ASSERT_TRUE(a20 && b20 && a20->identified && b20->identified);
    EXPECT_NEAR(rep.fits_largest_L.interpretation.nu.value, a20->value / 8, 1e-12);
    EXPECT_NEAR(rep.fits_largest_L.interpretation.CU_dh.value, b20->value / 4, 1e-12);
    EXPECT_TRUE(has(md, "| points | nu (stated C_f = 0.5) | C_U dh (stated C_f) | C_f measured |"));
    const auto line_of = [&](const std::string& start) {
        const std::size_t at = md.find("\n" + start);
        return at == std::string::npos ? std::string() : md.substr(at + 1, md.find('\n', at + 1) - at - 1);
    };
    const std::string alone = line_of("| L = 20 alone | " + report::value_with_error(
        rep.fits_largest_L.interpretation.nu.value, rep.fits_largest_L.interpretation.nu.std_error));
    EXPECT_FALSE(alone.empty()) << md;
    EXPECT_TRUE(has(alone, "| none measured | ")) << alone;
    EXPECT_FALSE(line_of("| all (3 values of L) | " + report::value_with_error(rep.fits.interpretation.nu.value,
                                                                              rep.fits.interpretation.nu.std_error))
                     .empty());
    // The sections' own slope of h at L = 10: F_ex L = c0(h) + 2, slope chi a~ E_cb / s_cb + b~
    // = 0.02 x 3.1 x 0.2 / 0.0625 + 1.7 = 1.8984 exactly.
    bool found = false;
    for (const Fit& f : rep.fits.fits)
        if (f.section.varied == "h" && f.section.fixed[0].second == 10 && f.section.fixed[1].second == 0.2) {
            EXPECT_NEAR(f.constant("slope")->value, 1.8984, 1e-9);
            found = true;
        }
    EXPECT_TRUE(found);
    std::remove(db.c_str());
}

// The master fit "at the largest L alone" is made at the largest L whose points fix it (three
// constants and a degree of freedom): a section's far end, one point at L = 30, is named and
// passed over.
TEST(ReportFiniteSize, LargestLWithPointsEnoughForTheMasterFit) {
    const std::string db = "/tmp/wetsweep-report-fs2-" + std::to_string(getpid()) + ".db";
    std::remove(db.c_str());
    const std::string text =
        R"({"name": "far end", "grid": {"L": [10, 20, 30], "h": [3, 5], "E_cb": [0.2, 0.375], "s_cb": 0.0625},
            "protocol": {"seed": 3}})";
    std::int64_t id = 0;
    {
        Store s(db);
        SpecParse sp = parse_spec_text(text);
        ASSERT_TRUE(sp.errors.empty());
        id = s.insert_study(sp.spec, text);
        bool one_at_30 = false;
        for (const PointRow& p : s.points(id)) {
            if (p.L == 30 && one_at_30) continue;  // the others at L = 30 are not finished
            one_at_30 = one_at_30 || p.L == 30;
            finish_on_the_model(s, p);
        }
    }
    Store s(db, true);
    const report::ReportData rep = report::load_report(s, {id});
    EXPECT_EQ(rep.n_L_values, 3);
    EXPECT_EQ(rep.largest_L, 20);
    EXPECT_EQ(rep.larger_L_too_few, (std::vector<std::pair<double, int>>{{30, 1}}));
    const Fit* m = rep.fits_largest_L.find("master");
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->n_used, 4);
    report::ReportOutput out;
    out.generated_at = "now";
    report::PlotSet plots;
    const std::string md = report::make_markdown(rep, out, plots);
    EXPECT_TRUE(has(md, "| L = 20 alone | 4 | ")) << md;
    EXPECT_TRUE(has(md, "> Larger sizes' points cannot fix the master model alone (3 constants and a degree of freedom): L = 30 (1 point)."));
    std::remove(db.c_str());
}

// The points at the largest L in three boxes, each on its own master model (F_ex L exactly
// (1 + chi h / s_cb) a~ E_cb + b~ h with the box's constants): each box that can fix the model
// is fitted alone and recovers its own constants; the box of one point is named; the fit of
// every box together is the mix and fits none exactly.
TEST(ReportFiniteSize, TheLargestLFittedInEachBoxAlone) {
    const std::string db = "/tmp/wetsweep-report-fs3-" + std::to_string(getpid()) + ".db";
    std::remove(db.c_str());
    struct Box {
        double H, a, chi, b;
    };
    const Box low{7.5, kA, kChi, kB}, tall{10.5, 4.0, 0.01, 1.2}, odd{9, 1, 0, 1};
    auto box_of = [&](double H) { return H == low.H ? low : H == tall.H ? tall : odd; };
    const std::string specs[] = {
        R"({"name": "low", "grid": {"L": [10, 20], "h": [3, 5], "E_cb": [0.2, 0.375], "s_cb": 0.0625},
            "geometry": {"H": 7.5}, "protocol": {"seed": 3}})",
        R"({"name": "tall", "grid": {"L": 20, "h": [3, 5], "E_cb": [0.2, 0.375], "s_cb": 0.0625},
            "geometry": {"H": 10.5}, "protocol": {"seed": 3}})",
        R"({"name": "odd", "grid": {"L": 20, "h": 5, "E_cb": 0.375, "s_cb": 0.0625},
            "geometry": {"H": 9}, "protocol": {"seed": 3}})"};
    std::vector<std::int64_t> ids;
    {
        Store s(db);
        for (const std::string& text : specs) {
            SpecParse sp = parse_spec_text(text);
            ASSERT_TRUE(sp.errors.empty()) << sp.errors[0].field << ": " << sp.errors[0].reason;
            ids.push_back(s.insert_study(sp.spec, text));
        }
        const Box study_box[] = {low, tall, odd};  // as the specs' geometry says
        for (std::size_t k = 0; k < ids.size(); ++k)
            for (const PointRow& p : s.points(ids[k])) {
                const Box b = study_box[k];
                PointUpdate u;
                u.status = WorkStatus::Complete;
                u.bracketed = true;
                u.F_ex = ((1 + b.chi * p.h / p.s_cb) * b.a * p.E_cb + b.b * p.h) / p.L;
                u.lo = u.F_ex * 0.98;
                u.hi = u.F_ex * 1.02;
                u.w = u.w_rel = std::nan("");
                u.runs = 10;
                s.update_point(p.id, u);
            }
    }
    Store s(db, true);
    const report::ReportData rep = report::load_report(s, ids);
    EXPECT_EQ(rep.largest_L, 20);
    ASSERT_EQ(rep.largest_L_by_box.size(), 3u);
    EXPECT_EQ(rep.largest_L_by_box[0].H, 7.5);
    EXPECT_EQ(rep.largest_L_by_box[1].H, 9);
    EXPECT_EQ(rep.largest_L_by_box[2].H, 10.5);
    EXPECT_EQ(rep.largest_L_by_box[1].n_points, 1);
    EXPECT_FALSE(rep.largest_L_by_box[1].enough);
    for (const std::size_t i : {0u, 2u}) {
        const auto& box = rep.largest_L_by_box[i];
        const Box b = box_of(box.H);
        ASSERT_TRUE(box.enough) << box.H;
        EXPECT_EQ(box.n_points, 4);
        const Fit* m = box.fits.find("master");
        ASSERT_NE(m, nullptr);
        EXPECT_NEAR(m->constant("a~")->value, b.a, 1e-9 * b.a) << box.H;
        EXPECT_NEAR(m->constant("chi")->value, b.chi, 1e-9) << box.H;
        EXPECT_NEAR(m->constant("b~")->value, b.b, 1e-9 * b.b) << box.H;
        EXPECT_NEAR(box.fits.interpretation.nu.value, b.a / 8, 1e-9) << box.H;
    }
    // Every box together: 9 points on two models (and one on a third) leave residuals.
    const Fit* mix = rep.fits_largest_L.find("master");
    ASSERT_NE(mix, nullptr);
    EXPECT_EQ(mix->n_used, 9);
    EXPECT_GT(mix->chi2_red, 1);

    report::ReportOutput out;
    out.generated_at = "now";
    const std::string md = report::make_markdown(rep, out, report::PlotSet{});
    EXPECT_TRUE(has(md, "The points at L = 20 are in 3 boxes (H = 7.5, 9, 10.5): each box is fitted alone too")) << md;
    EXPECT_TRUE(has(md, "| L = 20 alone, every box | 9 | "));
    EXPECT_TRUE(has(md, "| L = 20, H = 7.5 alone | 4 | " + report::value_with_error(
        rep.largest_L_by_box[0].fits.find("master")->constant("a~")->value,
        rep.largest_L_by_box[0].fits.find("master")->constant("a~")->std_error)));
    EXPECT_TRUE(has(md, "| L = 20, H = 10.5 alone | 4 | "));
    EXPECT_FALSE(has(md, "| L = 20, H = 9 alone |"));
    EXPECT_TRUE(has(md, "> Boxes at L = 20 whose points cannot fix the master model alone (3 constants and a "
                        "degree of freedom): H = 9 (1 point)."));
    std::remove(db.c_str());
}

// One L only: no finite-size section at all.
TEST(ReportFiniteSize, OneSizeHasNoSection) {
    const std::string db = "/tmp/wetsweep-report-fs1-" + std::to_string(getpid()) + ".db";
    std::remove(db.c_str());
    const std::string text = R"({"name": "one", "grid": {"L": 10, "h": [3, 5]}, "protocol": {"seed": 3}})";
    std::int64_t id = 0;
    {
        Store s(db);
        SpecParse sp = parse_spec_text(text);
        ASSERT_TRUE(sp.errors.empty());
        id = s.insert_study(sp.spec, text);
        for (const PointRow& p : s.points(id)) {
            PointUpdate u;
            u.status = WorkStatus::Complete;
            u.bracketed = true;
            u.F_ex = 1 + 0.1 * p.h;
            u.lo = u.F_ex * 0.98;
            u.hi = u.F_ex * 1.02;
            u.w = u.w_rel = std::nan("");
            s.update_point(p.id, u);
        }
    }
    Store s(db, true);
    const report::ReportData rep = report::load_report(s, {id});
    EXPECT_TRUE(rep.fits.finite_size.empty());
    EXPECT_EQ(rep.n_L_values, 1);
    report::ReportOutput out;
    const std::string md = report::make_markdown(rep, out, report::PlotSet{});
    EXPECT_FALSE(has(md, "## Finite size"));
    std::remove(db.c_str());
}

}  // namespace
