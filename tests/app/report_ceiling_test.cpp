// The report says which of its fitted points were flagged at the ceiling (the bed touched the
// lid near F_ex), beside the same point in a taller box (app/report/report_markdown.cpp). A
// synthetic store: one point in a low box whose runs near F_ex hit the lid at 0.1 per particle
// per unit time (a bed against the ceiling; the flag's threshold is 0.02), the same point in a
// taller box whose runs never hit it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "app/report/report_csv.hpp"
#include "app/report/report_markdown.hpp"
#include "app/report/report_model.hpp"
#include "app/report/report_plots.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/store.hpp"

namespace {

using namespace wetsweep;
namespace report = wetsweep::app::report;

bool has(const std::string& md, const std::string& s) { return md.find(s) != std::string::npos; }

void remove_store(const std::string& db) {
    for (const char* tail : {"", "-wal", "-shm"}) std::remove((db + tail).c_str());
}

std::string section_of(const std::string& md, const std::string& from, const std::string& to) {
    const auto a = md.find(from);
    if (a == std::string::npos) return "";
    return md.substr(a, md.find(to, a) - a);
}

// L = 10, h = 3: the run's scene gives N = 733 particles (particles_for_height), so 3,665 hits
// from t_settled = 1 to t_end = 51 are 3665 / (733 x 50) = 0.1 per particle per unit time.
std::int64_t study_with_one_point(Store& s, const std::string& name, double H, bool against_lid, double F_ex) {
    const std::string text = R"({"name": ")" + name +
                             R"(", "grid": {"L": 10, "h": 3, "E_cb": 0.375, "s_cb": 0.0625},
            "protocol": {"seed": 3}, "geometry": {"H": )" + std::to_string(H) + "}}";
    SpecParse sp = parse_spec_text(text);
    EXPECT_TRUE(sp.errors.empty());
    const std::int64_t id = s.insert_study(sp.spec, text);
    const PointRow p = s.points(id).at(0);
    // The arrested run just below F_ex and the flowing one just above: the pair it comes from.
    const double Fs[2] = {0.98 * F_ex, 1.02 * F_ex};
    std::vector<RunRequest> requests;
    for (double F : Fs) {
        RunRequest r;
        r.F = F;
        r.seed = 3;
        r.run_key = name + std::to_string(F);
        r.scene_json = nlohmann::json{{"L", 10}, {"h", 3}, {"F", F}, {"H", H}}.dump();
        requests.push_back(r);
    }
    const auto run_ids = s.add_runs(p.id, 1, requests, "test");
    for (std::size_t k = 0; k < run_ids.size(); ++k) {
        EXPECT_TRUE(s.mark_run_started(run_ids[k], "1", "here"));
        RunResult r;
        r.outcome = k == 0 ? Outcome::Arrested : Outcome::Flowing;
        r.stop_reason = "decided";
        r.t_decided = r.t_end = 51;
        nlohmann::json ceiling = {{"t_settled", 1.0}, {"hits_hot_start", 10}};
        ceiling["hits_after_settling"] = against_lid ? 3665 : 0;
        ceiling["t_first_hit"] = against_lid ? nlohmann::json(2.0) : nlohmann::json(nullptr);
        r.summary_json = nlohmann::json{{"ceiling", ceiling}}.dump();
        s.mark_run_done(run_ids[k], r);
    }
    PointUpdate u;
    u.status = WorkStatus::Complete;
    u.bracketed = true;
    u.F_ex = F_ex;
    u.lo = 0.97 * F_ex;
    u.hi = 1.03 * F_ex;
    u.w = u.w_rel = std::nan("");
    u.runs = 2;
    s.update_point(p.id, u);
    return id;
}

// The same point in a low box against the lid (F_ex = F_low) and in H = 10.5 clear of it
// (F_ex = F_tall), loaded as the report loads them; the studies' ids in low and tall.
report::ReportData two_boxes(const std::string& db, double H_low, double F_low, double F_tall, std::int64_t& low,
                             std::int64_t& tall) {
    remove_store(db);
    {
        Store s(db);
        low = study_with_one_point(s, "low lid", H_low, true, F_low);
        tall = study_with_one_point(s, "taller", 10.5, false, F_tall);
    }
    Store s(db, true);
    return report::load_report(s, {low, tall});
}

TEST(ReportCeiling, FittedPointsAgainstTheLidAreNamedBesideTheTallerBoxs) {
    const std::string db = "/tmp/wetsweep-report-ceiling-" + std::to_string(getpid()) + ".db";
    std::int64_t low = 0, tall = 0;
    const report::ReportData rep = two_boxes(db, 4.5, 1.3, 1.1, low, tall);
    const std::int64_t low_point = rep.studies.at(0).row.id == low ? rep.points.at(rep.studies[0].points[0]).row.id : 0;
    const std::int64_t tall_point = rep.points.at(rep.studies.at(1).points.at(0)).row.id;
    ASSERT_NE(low_point, 0);
    report::ReportOutput out;
    out.db_abs = db;
    out.command = "wetsweep report";
    out.generated_at = "now";
    const std::string md = report::make_markdown(rep, out, report::PlotSet{});

    // Both points are fitted (two boxes, two measurements); the low one is flagged in Points...
    EXPECT_TRUE(has(md, "2 of 2 points used.")) << md;
    EXPECT_TRUE(has(section_of(md, "### Study " + std::to_string(low), "### Study " + std::to_string(tall)),
                    "**warning**: point " + std::to_string(low_point)));
    // ...and the fits name it, with F_ex L = 13 in H = 4.5 and the taller box's 11 beside it.
    const std::string fits = section_of(md, "## Fitted constants", "### Naive model");
    EXPECT_TRUE(has(fits, "Fitted points whose bed touched the ceiling near F_ex")) << fits;
    EXPECT_TRUE(has(fits, "- point " + std::to_string(low_point) +
                              " (L = 10, h = 3, E_cb = 0.375, s_cb = 0.0625) in H = 4.5: F_ex L = 13 ["))
        << fits;
    EXPECT_TRUE(has(fits, "; in H = 10.5 (point " + std::to_string(tall_point) + "): 11 [")) << fits;
    // The taller box's point is not flagged itself.
    EXPECT_FALSE(has(fits, "- point " + std::to_string(tall_point))) << fits;

    // The pair's row: Delta = 13 - 11 = 2 (2 / 11 = 18%); sigma from the 95% intervals
    // (+-3% of F_ex): 0.06 x 13 / 3.92 = 0.1990 and 0.06 x 11 / 3.92 = 0.1684, so
    // z = 2 / sqrt(0.1990^2 + 0.1684^2) = 7.67; the lower box warns (0.1 hits per particle per
    // unit time) and the lid moved F_ex: the flag agrees.
    const std::string pairs = section_of(md, "## Points in two boxes", "## F_ex against observation time");
    EXPECT_TRUE(has(pairs, "| " + std::to_string(low_point) + " | " + std::to_string(tall_point) +
                               " | 10 | 3 | 0.375 | 0.0625 | 4.5 | 13 ["))
        << pairs;
    EXPECT_TRUE(has(pairs, "| 2 (18%) | 7.7 | near_F_ex (0.1) | yes | yes |")) << pairs;
    EXPECT_FALSE(has(pairs, "disagree")) << pairs;

    // runs.csv carries each run's lid: 3,665 hits, 3665 / (733 x 50) = 0.1 per particle per
    // unit time in the low box; none in the taller one; and points.csv each point's box.
    const std::string runs = report::runs_csv(rep);
    const std::string head = runs.substr(0, runs.find('\n'));
    EXPECT_TRUE(has(head, ",C_f,lid_hits,lid_hit_rate,engine_version,verdict")) << head;
    int low_rows = 0, tall_rows = 0;
    for (std::size_t at = runs.find('\n') + 1; at < runs.size();) {
        const std::size_t end = runs.find('\n', at);
        const std::string row = runs.substr(at, end - at);
        at = end + 1;
        if (row.rfind(std::to_string(low_point) + ",", 0) == 0) {
            ++low_rows;
            EXPECT_TRUE(has(row, ",3665,0.1,")) << row;
        } else if (row.rfind(std::to_string(tall_point) + ",", 0) == 0) {
            ++tall_rows;
            EXPECT_TRUE(has(row, ",0,0,")) << row;
        }
    }
    EXPECT_EQ(low_rows, 2);
    EXPECT_EQ(tall_rows, 2);
    const std::string points = report::points_csv(rep);
    EXPECT_TRUE(has(points, ",study_id,H,F_ex_L_lo,")) << points.substr(0, points.find('\n'));
    EXPECT_TRUE(has(points, "," + std::to_string(low) + ",4.5,")) << points;
    EXPECT_TRUE(has(points, "," + std::to_string(tall) + ",10.5,")) << points;
    remove_store(db);
}

// A bed against the lower lid whose F_ex the taller box measures the same: the flag warned of a
// move that did not happen, and the report says the two disagree.
TEST(ReportCeiling, APairSaysWhenTheFlagWarnedOfAMoveThatDidNotHappen) {
    const std::string db = "/tmp/wetsweep-report-ceiling3-" + std::to_string(getpid()) + ".db";
    std::int64_t low = 0, tall = 0;
    const report::ReportData rep = two_boxes(db, 7.5, 1.1, 1.1, low, tall);
    report::ReportOutput out;
    out.db_abs = db;
    const std::string md = report::make_markdown(rep, out, report::PlotSet{});
    const std::string pairs = section_of(md, "## Points in two boxes", "## F_ex against observation time");
    EXPECT_TRUE(has(pairs, "| 7.5 | 11 [")) << pairs;
    EXPECT_TRUE(has(pairs, "| 0 (0%) | 0 | near_F_ex (0.1) | no | no |")) << pairs;
    EXPECT_TRUE(has(pairs, "The flag and the measured move disagree at 1 of 1 pairs")) << pairs;
    remove_store(db);
}

TEST(ReportCeiling, NoLineWhenNoFittedPointTouchedTheLid) {
    const std::string db = "/tmp/wetsweep-report-ceiling2-" + std::to_string(getpid()) + ".db";
    remove_store(db);
    std::int64_t tall = 0;
    {
        Store s(db);
        tall = study_with_one_point(s, "taller", 10.5, false, 1.1);
    }
    const report::ReportData rep = [&] {
        Store s(db, true);
        return report::load_report(s, {tall});
    }();
    report::ReportOutput out;
    out.db_abs = db;
    const std::string md = report::make_markdown(rep, out, report::PlotSet{});
    EXPECT_TRUE(has(md, "1 of 1 points used.")) << md;
    EXPECT_FALSE(has(md, "touched the ceiling near F_ex")) << md;
    EXPECT_FALSE(has(md, "## Points in two boxes")) << md;
    remove_store(db);
}

}  // namespace
