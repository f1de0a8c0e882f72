#include "app/report/report_markdown.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "app/report/report_format.hpp"
#include "app/report/report_views.hpp"
#include "orchestrator/measure/fits.hpp"
#include "orchestrator/views/ceiling_view.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/point/point.hpp"
#include "orchestrator/point/point_state.hpp"

namespace wetsweep::app::report {

namespace {

// A constant in one cell of a table of fits: value +- error, the value alone, or "not identified".
std::string constant_cell(const FitConstant* c) {
    if (!c || !c->identified) return "not identified";
    return c->has_error ? value_with_error(c->value, c->std_error) : significant(c->value, 5);
}

std::string constant_row(const FitConstant& c) {
    if (!c.identified) return "| " + markdown_cell(c.name) + " | not identified | " + kDash + " | " + kDash + " |\n";
    std::string plain = finite(c.std_error_plain) ? significant(c.std_error_plain, 2) : kDash;
    if (c.has_error)
        return "| " + markdown_cell(c.name) + " | " + value_with_error(c.value, c.std_error) + " | " +
               interval(c.lo95, c.hi95) + " | " + plain + " |\n";
    return "| " + markdown_cell(c.name) + " | " + significant(c.value, 5) + " (no error: no degree of freedom) | " +
           kDash + " | " + plain + " |\n";
}

const char* kConstantHeader =
    "| constant | value "
    "\xC2\xB1"
    " error | 95% interval | error from the stated intervals alone |\n"
    "|---|---|---|---|\n";

std::string fit_stats(const Fit& f) {
    std::ostringstream o;
    if (!f.solved) {
        o << "Not fitted (" << f.n_used << " points used).";
        return o.str();
    }
    o << f.n_used << " points, " << f.dof << (f.dof == 1 ? " degree" : " degrees") << " of freedom; ";
    if (f.dof > 0)
        o << "chi2/dof = " << significant(f.chi2_red, 3) << " (p = " << significant(f.p_fit, 2)
          << " if the stated intervals were exact; "
          << "errors scaled by max(1, sqrt(chi2/dof)) = " << significant(f.error_scale, 3) << ")";
    else
        o << "an exact fit through the points";
    o << "; R^2 = " << (f.r2_defined ? significant(f.r2, 4) : std::string(kDash) + " (F_ex L has no spread)") << ".";
    return o.str();
}

void write_fit(std::ostringstream& md, const Fit& f) {
    md << "Model: `" << f.formula << "`. " << fit_stats(f) << "\n\n";
    if (!f.constants.empty()) {
        md << kConstantHeader;
        for (const FitConstant& c : f.constants) md << constant_row(c);
        md << '\n';
    }
    if (!f.message.empty()) md << "> " << f.message << "\n\n";
}

std::string md_point_table_header() {
    return "| point | L | h | E_cb | s_cb | N | F_ex | 95% interval | F_ex L | 95% interval | half-width / F_ex "
           "(tolerance) | w | runs | undecided | CPU s | status: stop reason |\n"
           "|---:|---:|---:|---:|---:|---:|---:|---|---:|---|---|---:|---:|---:|---:|---|\n";
}

std::string md_point_row(const ReportData& rep, const PointInfo& pi) {
    const PointRow& p = pi.row;
    const double rh = rel_half_width(p);
    std::string tol = finite(rh) ? fixed(100 * rh, 1) + "%" : std::string(kDash);
    if (finite(pi.tolerance)) tol += " (" + significant(100 * pi.tolerance, 3) + "%)";
    std::string status = to_string(p.status) + (p.stop_reason.empty() ? "" : ": " + p.stop_reason);
    if (pi.same_as) {
        const auto it = rep.point_index.find(pi.same_as);
        const bool fitted = it != rep.point_index.end() && rep.points[it->second].fitted;
        status += (fitted ? "; the fits use point " : "; same runs as point ") + std::to_string(pi.same_as);
    }
    if (!p.message.empty() && p.status != WorkStatus::Complete) status += " (" + p.message + ")";
    // What the F_ex column holds: the verdicts' F_ex, or F_arr at the point's horizon.
    try {
        const PointSpec spec = point_spec_from_json(p.point_json);
        // At the horizon the point works at, which doubles from t_max while F_arr has not
        // converged (the same working_horizon as the daemon's and the convergence sentence's).
        if (spec.observable == Observable::ArrestByHorizon)
            status += "; F_ex is F_arr(T = " + significant(working_horizon(spec, pi.runs).at.t_max, 6) + ")";
        // Its runs (and their CPU) were made for a point of another study: not this one's cost.
        if (!spec.runs_from.empty()) status += "; its runs are those of " + spec.runs_from;
    } catch (const std::exception&) {
    }
    std::ostringstream o;
    o << "| " << p.id << " | " << significant(p.L, 6) << " | " << significant(p.h, 6) << " | " << significant(p.E_cb, 6)
      << " | " << significant(p.s_cb, 6) << " | " << p.N << " | " << value_in(p.F_ex, p.lo, p.hi) << " | "
      << interval(p.lo, p.hi) << " | " << value_in(p.F_ex * p.L, p.lo * p.L, p.hi * p.L) << " | "
      << interval(p.lo * p.L, p.hi * p.L) << " | " << tol << " | " << significant(p.w, 3) << " | " << p.runs << " | "
      << p.undecided << " | " << fixed(p.cpu_s, 1) << " | " << markdown_cell(status) << " |\n";
    return o.str();
}

std::string md_image(const std::string& alt, const std::string& file) {
    return "![" + alt + "](plots/" + file + ")\n\n";
}

// The title, where the data come from, the units.
void write_header(std::ostringstream& md, const ReportData& rep, const ReportOutput& out) {
    std::string names;
    for (const StudyInfo& s : rep.studies)
        names += (names.empty() ? "" : ", ") + std::to_string(s.row.id) + " " + s.row.name;
    md << "# wetsweep report: " << names << "\n\n";
    md << "- Generated: " << out.generated_at << " by wetsweep " << WETSWEEP_VERSION << "\n";
    md << "- Database: `" << out.db_abs << "` (read-only, one consistent snapshot)\n";
    md << "- Command: `" << out.command << "`\n";
    std::set<std::string> engines;
    for (const auto& [id, r] : rep.runs)
        if (!r.engine_version.empty()) engines.insert(r.engine_version);
    if (!engines.empty()) {
        std::string e;
        for (const std::string& v : engines) e += (e.empty() ? "" : ", ") + v;
        md << "- Engine version of the runs: " << e << "\n";
    }
    md << "- Units: lengths in particle diameters d, forces in m g, energies in m g d, time in (d/g)^1/2.\n\n";
}

// The studies and, folded, their specs.
void write_studies(std::ostringstream& md, const ReportData& rep) {
    md << "## Studies\n\n| id | name | status | points complete / total | submitted | finished | message |\n"
          "|---:|---|---|---|---|---|---|\n";
    for (const StudyInfo& s : rep.studies) {
        md << "| " << s.row.id << " | " << markdown_cell(s.row.name) << " | " << to_string(s.row.status) << " | "
           << s.row.progress.points_complete << " / " << s.row.progress.points_total << " | " << utc_time(s.row.created_at) << " | " << utc_time(s.row.finished_at) << " | "
           << markdown_cell(s.row.message) << " |\n";
    }
    md << "\n";
    for (const StudyInfo& s : rep.studies) {
        md << "<details><summary>Spec of study " << s.row.id << " (" << markdown_cell(s.row.name)
           << ") as submitted: spec-" << s.row.id << ".json</summary>\n\n";
        if (s.row.spec_json.size() <= 20000) {
            std::string spec = s.row.spec_json;
            // A fence longer than any run of backticks inside.
            std::size_t longest = 0, run = 0;
            for (char ch : spec) {
                run = ch == '`' ? run + 1 : 0;
                longest = std::max(longest, run);
            }
            const std::string fence(std::max<std::size_t>(3, longest + 1), '`');
            md << fence << "json\n" << spec << (spec.empty() || spec.back() != '\n' ? "\n" : "") << fence << "\n\n";
        } else {
            md << "(" << s.row.spec_json.size() << " bytes: see the file.)\n\n";
        }
        md << "</details>\n\n";
    }
}

// How many points, runs and CPU seconds, and when.
void write_summary(std::ostringstream& md, const ReportData& rep) {
    int distinct = 0, fitted = 0;
    for (const PointInfo& pi : rep.points) {
        distinct += pi.same_as == 0;
        fitted += pi.fitted;
    }
    const RunTotals t = run_totals(rep);
    md << "## Summary\n\n";
    md << "- Points: " << rep.points.size() << " in the studies";
    if (distinct < static_cast<int>(rep.points.size()))
        md << ", " << distinct
           << " distinct (a point repeated by another study with the same seed shares its runs and enters the fits "
              "once)";
    md << "; " << fitted << " complete and given to the fits, " << rep.fits.points_used
       << " used by the naive and master models.\n";
    md << "- Runs: " << rep.runs.size() << " distinct runs: " << t.done << " done (" << t.flowing << " flowing, "
       << t.arrested << " arrested, " << t.undecided << " undecided), " << t.failed << " failed"
       << (t.other ? ", " + std::to_string(t.other) + " queued, running or canceled" : std::string()) << ".\n";
    md << "- CPU time: " << duration(t.cpu_s)
       << " over the distinct runs (a run shared by points or studies counted once";
    if (t.point_cpu_s > t.cpu_s * (1 + 1e-9) + 1e-9)
        md << "; the points' own totals add up to " << duration(t.point_cpu_s);
    md << ").\n";
    if (t.first_start > 0) {
        md << "- Wall time: first run started " << utc_time(t.first_start) << ", last run finished "
           << (t.last_end > 0 ? utc_time(t.last_end) : std::string("(none yet)"));
        if (t.last_end >= t.first_start) md << " (span " << duration(t.last_end - t.first_start) << ")";
        md << ".\n\n";
    } else {
        md << "- Wall time: no run has started yet.\n\n";
    }
}

// What is surprising (report_views.hpp).
void write_notes(std::ostringstream& md, const ReportData& rep, const ReportOutput& out,
                 const std::vector<std::string>& plot_notes) {
    std::vector<std::string> notes = make_notes(rep, out.plot_errors);
    notes.insert(notes.end(), plot_notes.begin(), plot_notes.end());
    md << "## Notes\n\n";
    if (notes.empty()) md << "Nothing unexpected: every section behaves as the theory says at this precision.\n\n";
    for (const std::string& n : notes) md << "- " << n << "\n";
    if (!notes.empty()) md << "\n";
}

// Under a study's point table: a warning line per point whose runs touched the ceiling while
// being judged (orchestrator/views/ceiling_view.hpp), and how many points have no record.
void write_ceiling_warnings(std::ostringstream& md, const ReportData& rep, const StudyInfo& s) {
    int unknown = 0, flagged = 0;
    for (std::size_t i : s.points) {
        const PointInfo& pi = rep.points[i];
        const PointCeiling c = point_ceiling(pi.runs, pi.row.F_ex, pi.row.lo, pi.row.hi);
        if (c.flag == CeilingFlag::Unknown) ++unknown;
        const std::string note = point_ceiling_note(c);
        if (note.empty()) continue;
        md << (flagged++ ? "" : "Ceiling (hits after the hot start while the criterion judged the run):\n\n");
        md << "- " << (ceiling_warns(c) ? "**warning**: " : "") << point_name(pi.row) << ": " << note << "\n";
    }
    if (flagged) md << "\n";
    if (unknown > 0)
        md << "Ceiling: " << unknown << " of " << s.points.size()
           << " points have no run with a ceiling record (runs made before it existed, or none done).\n\n";
}

// The table of points, per study.
void write_points(std::ostringstream& md, const ReportData& rep) {
    md << "## Points\n\nF_ex with its 95% interval (the estimator's credible interval), F_ex L with [lo L, hi L], "
          "w the width of the step P(flow | F) in units of F, half-width = (hi - lo) / 2 against the requested "
          "tolerance. All in points.csv.\n\n";
    for (const StudyInfo& s : rep.studies) {
        md << "### Study " << s.row.id << ": " << s.row.name << "\n\n" << md_point_table_header();
        for (std::size_t i : s.points) md << md_point_row(rep, rep.points[i]);
        md << "\n";
        write_ceiling_warnings(md, rep, s);
    }
}

// The same point (L, h, E_cb, s_cb), whatever its box and seed.
bool same_parameters(const PointRow& a, const PointRow& b) {
    return a.L == b.L && a.h == b.h && a.E_cb == b.E_cb && a.s_cb == b.s_cb;
}

// The fits take every complete point (orchestrator/views/fit_points.hpp), a point whose bed
// touched the lid near F_ex too: its F_ex is still a measurement of the box it ran in, and
// whether the lid moved it is a question for the same point in a taller box (the studies run
// one where the flag says so). So the fits keep it, and say which of their points are flagged,
// beside the taller box's point when the report holds one.
void write_ceiling_flagged_in_fits(std::ostringstream& md, const ReportData& rep) {
    std::vector<std::string> flagged;
    for (const PointInfo& pi : rep.points) {
        if (!pi.fitted || !ceiling_warns(point_ceiling(pi.runs, pi.row.F_ex, pi.row.lo, pi.row.hi))) continue;
        const double H = stored_box_height(pi.row.point_json);
        std::string line = point_name(pi.row) + " in H = " + significant(H, 4) + ": F_ex L = " +
                           significant(pi.row.F_ex * pi.row.L, 4) + " " +
                           interval(pi.row.lo * pi.row.L, pi.row.hi * pi.row.L);
        for (const PointInfo& tall : rep.points) {
            if (!tall.fitted || !same_parameters(tall.row, pi.row)) continue;
            const double H_tall = stored_box_height(tall.row.point_json);
            if (!(H_tall > H)) continue;
            line += "; in H = " + significant(H_tall, 4) + " (point " + std::to_string(tall.row.id) +
                    "): " + significant(tall.row.F_ex * tall.row.L, 4) + " " +
                    interval(tall.row.lo * tall.row.L, tall.row.hi * tall.row.L);
        }
        flagged.push_back(line);
    }
    if (flagged.empty()) return;
    md << "Fitted points whose bed touched the ceiling near F_ex (flagged in Points: not measuring the model's "
          "F_ex, whose flows never touch it), kept in the fits:\n\n";
    for (const std::string& f : flagged) md << "- " << f << "\n";
    md << "\n";
}

// The models' constants, their consistency and what they mean.
void write_constants(std::ostringstream& md, const ReportData& rep) {
    const FitReport& fr = rep.fits;
    md << "## Fitted constants\n\nWeighted least squares on y = F_ex L with sigma = (hi - lo) L / (2 x 1.96); "
          "the error is the covariance error scaled by max(1, sqrt(chi2/dof)), so never below what the stated "
          "intervals give, and the error from the stated intervals alone is shown beside it; the 95% interval is "
          "the wider of the stated intervals' (+-1.96 of that error) and the scatter's (Student's t at the fit's "
          "degrees of freedom) (orchestrator/measure/fits.hpp). "
       << fr.points_used << " of " << fr.points_given << " points used.\n\n";
    write_ceiling_flagged_in_fits(md, rep);
    if (!fr.excluded.empty()) {
        md << "Excluded:\n\n";
        for (const std::string& e : fr.excluded) md << "- " << e << "\n";
        md << "\n";
    }
    for (const char* model : {"naive", "master"}) {
        const Fit* f = fr.find(model);
        if (!f) continue;
        md << "### " << (std::string(model) == "naive" ? "Naive" : "Master") << " model\n\n";
        write_fit(md, *f);
    }
    md << "### Consistency of the naive model\n\n" << fr.consistency.verdict << ".\n\n";
    if (fr.consistency.compared) {
        const Consistency& c = fr.consistency;
        md << "| chi2/dof naive | chi2/dof master | F (one extra constant) | p_F | delta chi2 | p (delta chi2) | "
              "p_fit naive | p_fit master |\n|---:|---:|---:|---:|---:|---:|---:|---:|\n"
           << "| " << significant(c.chi2_red_naive, 3) << " | " << significant(c.chi2_red_master, 3) << " | "
           << (c.F == std::numeric_limits<double>::infinity() ? std::string(kInfinity) : significant(c.F, 3)) << " | "
           << significant(c.p_F, 2) << " | " << significant(c.delta_chi2, 3) << " | " << significant(c.p_delta_chi2, 2)
           << " | " << significant(c.p_fit_naive, 2) << " | " << significant(c.p_fit_master, 2) << " |\n\n";
    }
    const Interpretation& in = fr.interpretation;
    md << "### Interpretation\n\na = 4 nu / C_f and b = 2 C_U dh / C_f, read off the master model's a~ and b~ "
          "(engine/MODEL.md).\n\n";
    if (in.available) {
        md << kConstantHeader;
        FitConstant nu = in.nu, cu = in.CU_dh;
        nu.name = "nu (stated C_f = " + significant(in.C_f, 3) + ")";
        cu.name = "C_U dh (stated C_f = " + significant(in.C_f, 3) + ")";
        md << constant_row(nu) << constant_row(cu);
        if (in.n_C_f_measured > 0) {
            FitConstant c = in.C_f_measured, n2 = in.nu_measured, c2 = in.CU_dh_measured;
            c.name = "C_f measured (" + std::to_string(in.n_C_f_measured) + " points)";
            n2.name = "nu (measured C_f)";
            c2.name = "C_U dh (measured C_f)";
            md << constant_row(c) << constant_row(n2) << constant_row(c2);
        }
        md << "\n";
    }
    if (!in.message.empty()) md << "> " << in.message << "\n\n";
}

// The collapse plot.
void write_collapse(std::ostringstream& md, bool collapse_drawn) {
    md << "## Collapse\n\n";
    if (collapse_drawn)
        md << md_image("measured F_ex L against the predictions of the master and naive models", "collapse.png")
           << "Measured F_ex L (95% interval) against each model's fitted prediction; on the diagonal when the model "
              "holds. Data: plots/collapse.dat.\n\n";
    else
        md << "No collapse plot: neither model predicts any point (see the models' messages above).\n\n";
}

// Each section: its plot, the theory's expectation, its fit.
void write_sections(std::ostringstream& md, const std::vector<SectionPlot>& sections) {
    md << "## Sections\n\n";
    if (sections.empty())
        md << "No section: no two complete points differ in exactly one parameter (the others held fixed).\n\n";
    for (const SectionPlot& sp : sections) {
        const Fit& f = *sp.fit;
        const SectionInfo& s = f.section;
        md << "### Section " << section_letter(s.varied) << ": " << s.varied << " varied (" << fixed_text(s, false)
           << ")\n\n";
        if (!sp.name.empty() && sp.drawn) md << md_image("F_ex L against " + s.varied, sp.name + ".png");
        md << section_theory(s.varied) << ". " << s.varied << " from " << significant(s.x_min, 4) << " to "
           << significant(s.x_max, 4) << ".\n\n";
        write_fit(md, f);
        if (s.varied == "L") {
            md << "Weighted mean of F_ex L: "
               << (s.mean.identified
                       ? value_with_error(s.mean.value, s.mean.has_error ? s.mean.std_error : s.mean.std_error_plain) +
                             (s.mean.has_error ? ", 95% interval " + interval(s.mean.lo95, s.mean.hi95)
                                               : std::string(" (error from the stated intervals alone)"))
                       : std::string(kDash))
               << ". " << s.slope_verdict << ".\n\n";
        }
    }
}

// The same point measured in two boxes: what the lid did to its F_ex, beside what the ceiling
// flag of the lower box said. The flag reads hit rates near F_ex; the pair reads F_ex itself, so
// the pair is the measurement and the flag the prediction it checks. One row per pair of fitted
// points with the same L, h, E_cb and s_cb in different boxes (the lower box first); points of
// different study seeds pair too, each a measurement of its own.
void write_two_boxes(std::ostringstream& md, const ReportData& rep) {
    std::vector<double> H;  // each point's box, read once
    for (const PointInfo& pi : rep.points) H.push_back(stored_box_height(pi.row.point_json));
    struct Pair {
        std::size_t low, tall;  // indices into rep.points
    };
    std::vector<Pair> pairs;
    for (std::size_t i = 0; i < rep.points.size(); ++i)
        for (std::size_t j = 0; j < rep.points.size(); ++j)
            if (rep.points[i].fitted && rep.points[j].fitted && H[j] > H[i] &&
                same_parameters(rep.points[i].row, rep.points[j].row))
                pairs.push_back({i, j});
    if (pairs.empty()) return;
    md << "## Points in two boxes\n\n"
          "The same point in a lower and a taller box: Delta = F_ex L (lower) - F_ex L (taller), sigma of each "
          "from its 95% interval as in the fits, z = Delta / sqrt(sigma_lower^2 + sigma_taller^2); the lid moved "
          "F_ex when |z| > 1.96. Beside it the lower box's ceiling flag near F_ex (a bed against the lid at "
          "0.02 hits per particle per unit time or more: a warning; below: stray particles), which predicts "
          "a move when it warns and none when it does not.\n\n"
          "| point (lower) | point (taller) | L | h | E_cb | s_cb | H lower | F_ex L lower | H taller | F_ex L taller "
          "| Delta | z | lower box's flag near F_ex | lid moved F_ex | flag agrees |\n"
          "|---:|---:|---:|---:|---:|---:|---:|---|---:|---|---:|---:|---|---|---|\n";
    int disagree = 0;
    for (const Pair& p : pairs) {
        const PointRow& a = rep.points[p.low].row;
        const PointRow& b = rep.points[p.tall].row;
        const double delta = (a.F_ex - b.F_ex) * a.L;
        const double sa = fit_sigma(a.lo, a.hi, a.L), sb = fit_sigma(b.lo, b.hi, b.L);
        const double z = delta / std::sqrt(sa * sa + sb * sb);
        const PointCeiling c = point_ceiling(rep.points[p.low].runs, a.F_ex, a.lo, a.hi);
        const bool moved = std::abs(z) > 1.96;  // two-sided, at the 5% level
        const bool known = c.flag != CeilingFlag::Unknown;
        const bool agree = moved == ceiling_warns(c);
        if (known && !agree) ++disagree;
        md << "| " << a.id << " | " << b.id << " | " << significant(a.L, 4) << " | " << significant(a.h, 4) << " | "
           << significant(a.E_cb, 4) << " | " << significant(a.s_cb, 4) << " | "
           << significant(H[p.low], 4) << " | " << significant(a.F_ex * a.L, 4) << " "
           << interval(a.lo * a.L, a.hi * a.L) << " | " << significant(H[p.tall], 4) << " | "
           << significant(b.F_ex * b.L, 4) << " " << interval(b.lo * b.L, b.hi * b.L) << " | "
           << significant(delta, 3) << " (" << significant(100 * delta / (b.F_ex * b.L), 2) << "%) | "
           << significant(z, 2) << " | " << ceiling_flag_word(c.flag) << " ("
           << significant(c.near_hit_rate, 2) << ") | " << (moved ? "yes" : "no") << " | "
           << (!known ? "-" : agree ? "yes" : "no") << " |\n";
    }
    md << "\n";
    if (disagree > 0)
        md << "The flag and the measured move disagree at " << disagree << " of " << pairs.size()
           << " pairs: there the hit rate near F_ex did not say whether the lid moved F_ex.\n\n";
}

// Finite size: the 1/L models of each section of L, the same sections at several L side by
// side, the master fit at the largest L alone and on all points, C_f against L.
void write_finite_size(std::ostringstream& md, const ReportData& rep, const PlotSet& plots) {
    const FitReport& fr = rep.fits;
    const std::vector<SectionAtSizes> pairs = sections_at_sizes(fr);
    if (fr.finite_size.empty() && pairs.empty() && rep.n_L_values < 2) return;
    md << "## Finite size\n\n";
    if (fr.finite_size.empty())
        md << "No section of L (points with the same h, E_cb, s_cb at several L): no finite-size model.\n\n";
    else
        md << "Each section of L is fitted with F_ex L = c0 + c1 / L and with F_ex L = c0 + c1 / L + c2 / L^2; "
              "the second is chosen when the F-test of c2 = 0 (nested models, F(1, dof of the second)) rejects "
              "it at the level "
           << significant(fr.finite_size.front().test_level, 2)
           << ", which needs three L values and one point more than its three constants. c0 is F_ex L "
              "extrapolated to L = infinity, with the errors and 95% intervals of the other fits. The theory "
              "says F_ex L does not depend on L (c1 = c2 = 0).\n\n";
    for (std::size_t i = 0; i < fr.finite_size.size(); ++i) {
        const FiniteSizeFit& fs = fr.finite_size[i];
        md << "### F_ex L against 1/L (" << fixed_text(fs.linear.section, false) << ")\n\n";
        if (i < plots.finite_size.size() && plots.finite_size[i].drawn)
            md << md_image("F_ex L against 1/L with the finite-size fit and its 95% band",
                           plots.finite_size[i].name + ".png")
               << "The chosen model (red) with its 95% band, the other dashed. Data: plots/"
               << plots.finite_size[i].name << ".dat and -band.dat.\n\n";
        md << fs.n_L_values << " values of L from " << significant(fs.L_min, 4) << " to " << significant(fs.L_max, 4)
           << ".\n\n";
        md << "#### 1/L model\n\n";
        write_fit(md, fs.linear);
        md << "#### 1/L^2 model\n\n";
        write_fit(md, fs.quadratic);
        const FitConstant& c0 = fs.c0();
        md << "**Chosen: " << fs.choice << ".** c0 (L = infinity) = "
           << (c0.has_error ? value_with_error(c0.value, c0.std_error) + ", 95% interval " + interval(c0.lo95, c0.hi95)
               : c0.identified ? significant(c0.value, 5) + " (no error)"
                               : std::string("not identified"))
           << ".\n\n**Does F_ex L depend on L?** " << fs.verdict << ".\n\n";
    }
    if (!pairs.empty()) {
        md << "### Sections at several sizes\n\nThe same section (the same fixed parameters but L) fitted at each "
              "L; the theory has F_ex L independent of L, so slope and intercept should agree between sizes.\n\n"
           << "| section | fixed | L | points | intercept " << kPlusMinus << " error | 95% interval | slope "
           << kPlusMinus << " error | 95% interval | chi2/dof |\n|---|---|---:|---:|---|---|---|---|---:|\n";
        for (const SectionAtSizes& g : pairs)
            for (const Fit* f : g.by_L) {
                const FitConstant* ic = f->constant("intercept");
                const FitConstant* sl = f->constant("slope");
                auto cell = [](const FitConstant* c) {
                    if (!c || !c->identified) return std::string("not identified | ") + kDash;
                    if (!c->has_error) return significant(c->value, 5) + " (no error) | " + kDash;
                    return value_with_error(c->value, c->std_error) + " | " + interval(c->lo95, c->hi95);
                };
                md << "| " << section_letter(g.varied) << " " << g.varied << " | " << markdown_cell(g.fixed_but_L)
                   << " | " << significant(section_L(*f), 4) << " | " << f->n_used << " | " << cell(ic) << " | "
                   << cell(sl) << " | " << (f->dof > 0 ? significant(f->chi2_red, 3) : std::string(kDash)) << " |\n";
            }
        md << "\n";
    }
    if (rep.n_L_values >= 2) {
        md << "### Master fit at the largest L alone and on all points\n\n";
        const std::string L_text = "L = " + significant(rep.largest_L, 4);
        if (!rep.largest_L_by_box.empty()) {
            md << "The points at " << L_text << " are in " << rep.largest_L_by_box.size() << " boxes (H =";
            for (std::size_t i = 0; i < rep.largest_L_by_box.size(); ++i)
                md << (i ? ", " : " ") << significant(rep.largest_L_by_box[i].H, 4);
            md << "): each box is fitted alone too, as a section is one box; boxes whose flows stay clear of "
                  "the lid should give the same constants.\n\n";
        }
        md << "| points | n | a~ | chi | b~ | chi2/dof | consistency of the naive model |\n"
              "|---|---:|---|---|---|---:|---|\n";
        auto row = [&](const std::string& what, const FitReport& r) {
            const Fit* m = r.find("master");
            auto k = [&](const char* name) { return constant_cell(m ? m->constant(name) : nullptr); };
            md << "| " << what << " | " << (m ? m->n_used : 0) << " | " << k("a~") << " | " << k("chi") << " | "
               << k("b~") << " | " << (m && m->dof > 0 ? significant(m->chi2_red, 3) : std::string(kDash)) << " | "
               << markdown_cell(r.consistency.verdict) << " |\n";
        };
        const std::string at_largest = L_text + (rep.largest_L_by_box.empty() ? " alone" : " alone, every box");
        const std::string on_all = "all (" + std::to_string(rep.n_L_values) + " values of L)";
        auto box_label = [&](const ReportData::BoxFit& b) {
            return L_text + ", H = " + significant(b.H, 4) + " alone";
        };
        row(at_largest, rep.fits_largest_L);
        for (const ReportData::BoxFit& b : rep.largest_L_by_box)
            if (b.enough) row(box_label(b), b.fits);
        row(on_all, fr);
        md << "\n";
        // The interpretation of each master fit: the constants the theory names, where finite
        // size is smallest beside those of every size mixed.
        md << "The interpretation of each (as in Interpretation above: nu = a~ C_f / 4, C_U dh = b~ C_f / 2):\n\n"
           << "| points | nu (stated C_f = " << significant(fr.interpretation.C_f, 3) << ") | C_U dh (stated C_f) | "
           << "C_f measured | nu (measured C_f) | C_U dh (measured C_f) |\n|---|---|---|---|---|---|\n";
        auto interpretation_row = [&](const std::string& what, const Interpretation& in) {
            auto k = [&](const FitConstant& c) { return constant_cell(in.available ? &c : nullptr); };
            const bool measured = in.n_C_f_measured > 0;
            md << "| " << what << " | " << k(in.nu) << " | " << k(in.CU_dh) << " | "
               << (measured ? k(in.C_f_measured) + " (" + std::to_string(in.n_C_f_measured) + " points)"
                            : std::string("none measured"))
               << " | " << (measured ? k(in.nu_measured) : std::string(kDash)) << " | "
               << (measured ? k(in.CU_dh_measured) : std::string(kDash)) << " |\n";
        };
        interpretation_row(at_largest, rep.fits_largest_L.interpretation);
        for (const ReportData::BoxFit& b : rep.largest_L_by_box)
            if (b.enough) interpretation_row(box_label(b), b.fits.interpretation);
        interpretation_row(on_all, fr.interpretation);
        md << "\n";
        const Fit* ml = rep.fits_largest_L.find("master");
        if (ml && !ml->message.empty()) md << "> At " << L_text << ": " << ml->message << "\n\n";
        for (const ReportData::BoxFit& b : rep.largest_L_by_box) {
            const Fit* mb = b.enough ? b.fits.find("master") : nullptr;
            if (mb && !mb->message.empty())
                md << "> At " << L_text << " in H = " << significant(b.H, 4) << ": " << mb->message << "\n\n";
        }
        // Boxes, and larger sizes, whose points cannot fix the master model alone: named with their counts.
        auto too_few = [&](const std::string& whose, const std::vector<std::pair<std::string, int>>& named) {
            if (named.empty()) return;
            md << "> " << whose << " cannot fix the master model alone (3 constants and a degree of freedom):";
            for (std::size_t i = 0; i < named.size(); ++i)
                md << (i ? "," : "") << " " << named[i].first << " (" << named[i].second
                   << (named[i].second == 1 ? " point)" : " points)");
            md << ".\n\n";
        };
        std::vector<std::pair<std::string, int>> boxes, sizes;
        for (const ReportData::BoxFit& b : rep.largest_L_by_box)
            if (!b.enough) boxes.emplace_back("H = " + significant(b.H, 4), b.n_points);
        for (const auto& [L, n] : rep.larger_L_too_few) sizes.emplace_back("L = " + significant(L, 4), n);
        too_few("Boxes at " + L_text + " whose points", boxes);
        too_few("Larger sizes' points", sizes);
        md << "### Measured C_f against L\n\n";
        if (plots.C_f_L)
            md << md_image("measured C_f against L", "C_f-L.png")
               << "C_f of every fitted point (mean of its flowing runs nearest F_ex) against L; the dashed line is the "
                  "stated C_f of the interpretation. Data: plots/C_f-L.dat.\n\n";
        else
            md << "No fitted point has a measured C_f.\n\n";
    }
}

// E_y(t) of the runs and, folded, the runs of every point.
void write_runs(std::ostringstream& md, const ReportData& rep, const std::vector<EyPage>& ey) {
    md << "## Runs\n\nE_y(t) / N of every finished run (log scale): flowing blue, arrested red, undecided grey. "
          "Runs in runs.csv.\n\n";
    if (ey.empty()) md << "No finished run with an E_y series yet.\n\n";
    for (const EyPage& p : ey)
        if (p.drawn) md << md_image("E_y(t)/N of the runs", p.name + ".png");
    for (const StudyInfo& s : rep.studies) {
        for (std::size_t i : s.points) {
            const PointInfo& pi = rep.points[i];
            int n[3] = {0, 0, 0};
            for (const RunRow& r : pi.runs)
                if (r.status == RunStatus::Done) ++n[r.outcome == Outcome::Flowing ? 0 : r.outcome == Outcome::Arrested ? 1 : 2];
            md << "<details><summary>Study " << s.row.id << ", " << markdown_cell(point_name(pi.row)) << ": "
               << pi.runs.size() << " runs (" << n[0] << " flowing, " << n[1] << " arrested, " << n[2]
               << " undecided)</summary>\n\n";
            std::vector<const RunRow*> rs;
            for (const RunRow& r : pi.runs) rs.push_back(&r);
            std::sort(rs.begin(), rs.end(),
                      [](const RunRow* a, const RunRow* b) { return a->F != b->F ? a->F < b->F : a->id < b->id; });
            if (!rs.empty()) {
                md << "| run | F | outcome | t_end | t_decided | CPU s | round "
                      "|\n|---:|---:|---|---:|---:|---:|---:|\n";
                for (const RunRow* r : rs) {
                    const bool d = r->status == RunStatus::Done;
                    md << "| " << r->id << " | " << significant(r->F, 5) << " | "
                       << (d ? outcome_text(r->outcome)
                             : to_string(r->status) + (r->stop_reason.empty() ? "" : ": " + markdown_cell(r->stop_reason)))
                       << " | " << (d ? significant(r->t_end, 4) : kDash) << " | "
                       << (d && r->outcome != Outcome::Undecided ? significant(r->t_decided, 4) : kDash) << " | "
                       << fixed(r->cpu_s, 1) << " | " << r->round << " |\n";
                }
                md << "\n";
            }
            md << "</details>\n\n";
        }
    }
}

// The point's part in its study's location prior (protocol.location_prior "study"), one
// sentence, empty without one: a pilot, or where the study's prediction put it and how far the
// point's own F_ex landed from it.
std::string location_prior_text(const PointSpec& spec, const PointRow& row) {
    if (spec.location_prior == LocationPriorRole::Off) return "";
    if (spec.location_prior == LocationPriorRole::Pilot)
        return " A pilot of the study's location prior: started from F_guess; its F_ex predicts the study's other points.";
    if (!spec.location_frozen) return " Location prior: waiting for the study's pilots.";
    const LocationPrior& l = spec.settings.location;
    if (!l.given) return " Location prior: no prediction (" + spec.location_model + "); started from F_guess.";
    const double L = spec.scene.L;
    std::string t = " Started from the study's location prior: F_ex L = " + significant(l.F * L, 5) + " predicted (+-" +
                    significant(100 * l.ln_sd, 2) + "%, " + spec.location_model + ", from " + std::to_string(l.points) +
                    " points)";
    if (row.bracketed && std::isfinite(row.F_ex) && row.F_ex > 0)
        t += "; the point measured " + significant(row.F_ex * L, 5) + ", " + significant(100 * (row.F_ex / l.F - 1), 2) +
             "% from it";
    return t + ".";
}

// The convergence check of a point measuring F_arr(T) (orchestrator/measure/horizons.hpp), one
// sentence: the drift F_arr(2T) / F_arr(T) - 1 against half the tolerance. F_arr(T) is named
// because it is that of the runs read at both horizons, not the table's row at T, which also
// counts the runs above the step that were not continued (point 20 at L = 60: 0.17301 in the
// table, 0.17345 at both horizons, drift +0%).
std::string convergence_text(const WorkingHorizon& wh, const Convergence& c) {
    std::string doubled;
    for (std::size_t i = 0; i < wh.passed.size(); ++i)
        doubled += (doubled.empty() ? "" : ", ") + std::string("F_arr(") + significant(wh.passed[i], 6) + ") drifted " +
                   (wh.drifts[i] >= 0 ? "+" : "") + significant(100 * wh.drifts[i], 2) + "% by " +
                   significant(2 * wh.passed[i], 6);
    if (!doubled.empty())
        doubled = "the horizon doubled to T = " + significant(wh.at.t_max, 6) + " (" + doubled +
                  ", more than half the tolerance); at T = " + significant(wh.at.t_max, 6) + ", ";
    if (!c.checked)
        return "Convergence: " + doubled + "not checked (F_arr(T) not bracketed, 2T beyond t_max_long, or runs near the step not "
               "watched through 2T).\n\n";
    return "Convergence: " + doubled + "F_arr(2T) / F_arr(T) - 1 = " + std::string(c.drift >= 0 ? "+" : "") +
           significant(100 * c.drift, 2) + "% on the same runs (F_arr(T) = " + significant(c.F_arr_T_same_runs, 5) +
           " without those not watched through 2T), " + (c.converged ? "within" : "more than") + " half the tolerance (" +
           significant(100 * c.drift_allowed, 2) + "%): " + (c.converged ? "converged" : "NOT converged") + ".\n\n";
}

// F_ex against observation time, per point: the estimator on the runs' fates at t_max, 2 t_max
// and 4 t_max (orchestrator/measure/horizons.hpp), the late arrests near F_ex, the survival plot.
void write_observation_time(std::ostringstream& md, const ReportData& rep, const std::vector<SurvivalPlot>& survival) {
    md << "## F_ex against observation time\n\n"
          "At each horizon T the estimator is run on the fates of the point's runs at T: a run decided at "
          "t_decided <= T counts with its verdict (a call is final; only undecided runs are continued), one "
          "watched through T without a verdict is undecided, one whose horizon ended before T without a "
          "verdict is censored (left out, never counted as arrested). The headline F_ex (Points) is the "
          "estimator's on every run's last verdict. Late arrests: runs within 5% of F_ex undecided at the "
          "shorter horizon, watched through the longer one, and called arrested by it (a call is final, so "
          "a run called flowing is not counted; studies/validation checks such calls on long runs). Only "
          "horizons up to the point's t_max_long are shown. The survival plot: "
          "fraction of the runs at one amplitude not yet called arrested against t (an undecided run leaves "
          "the count at its horizon), the amplitudes nearest F_ex.\n\n";
    std::map<std::int64_t, const SurvivalPlot*> plot_of;
    for (const SurvivalPlot& sp : survival) plot_of[sp.point_id] = &sp;
    for (const StudyInfo& s : rep.studies)
        for (std::size_t i : s.points) {
            const PointInfo& pi = rep.points[i];
            if (pi.same_as) continue;
            PointSpec spec;
            try {
                spec = point_spec_from_json(pi.row.point_json);
            } catch (const std::exception&) {
                continue;
            }
            const std::vector<RunFate> fates = run_fates(pi.runs, spec.scene.t_max);
            if (fates.empty()) continue;
            int continued = 0;
            for (const RunRow& r : pi.runs) continued += !continued_horizons(r.continued_from).empty();
            md << "### " << markdown_cell(point_name(pi.row)) << "\n\nt_max " << significant(spec.scene.t_max, 6)
               << ", t_max_long " << significant(spec.t_max_long, 6) << "; " << continued << " run"
               << (continued == 1 ? "" : "s") << " continued. Measures "
               << (spec.observable == Observable::ArrestByHorizon ? "F_arr(T = t_max), arrested by the horizon"
                                                                   : "F_ex from the verdicts")
               << "; F_arr(T) and F_flow(T) are the steps of \"called arrested by T\" and \"called flowing by T\", "
                  "between which F_ex lies." << location_prior_text(spec, pi.row) << "\n\n"
               << "| T | F_arr(T) [95%] | F_flow(T) [95%] | F_ex | 95% interval | flowing | arrested | undecided | censored |\n"
                  "|---:|---|---|---:|---|---:|---:|---:|---:|\n";
            const std::vector<double> Ts = report_horizons(spec.scene.t_max, spec.t_max_long);
            const std::vector<ThresholdBracket> brackets = brackets_by_horizon(spec.settings, fates, Ts);
            auto step_text = [](const Estimate& e) {
                return e.flowing > 0 && e.arrested > 0 ? value_in(e.F_ex, e.lo, e.hi) + " " + interval(e.lo, e.hi)
                                                       : std::string(kDash);
            };
            std::size_t k = 0;
            for (const HorizonEstimate& h : fex_by_horizon(spec.settings, fates, Ts)) {
                const bool any = h.e.flowing + h.e.arrested > 0;
                md << "| " << significant(h.T, 6) << " | " << step_text(brackets[k].arrest) << " | "
                   << step_text(brackets[k].flow) << " | " << (any ? value_in(h.e.F_ex, h.e.lo, h.e.hi) : kDash)
                   << " | " << (any ? interval(h.e.lo, h.e.hi) : kDash) << " | " << h.e.flowing << " | "
                   << h.e.arrested << " | " << h.e.undecided << " | " << h.censored << " |\n";
                ++k;
            }
            md << "\n";
            if (spec.observable == Observable::ArrestByHorizon) {
                const WorkingHorizon wh = working_horizon(spec, pi.runs);
                md << convergence_text(wh, convergence(wh.at, fates));
            }
            std::string late;
            for (std::size_t k = 0; k + 1 < Ts.size(); ++k) {
                const LateArrests a = late_arrests(fates, pi.row.F_ex, 0.05, Ts[k], Ts[k + 1]);
                if (a.not_arrested == 0) continue;
                late += (late.empty() ? "" : "; ") + std::to_string(a.arrested) + " of " +
                        std::to_string(a.not_arrested) + " between t = " + significant(a.T1, 6) + " and " +
                        significant(a.T2, 6);
            }
            md << "Late arrests near F_ex: " << (late.empty() ? std::string("no run near F_ex watched past t_max") : late)
               << ".\n\n";
            const auto it = plot_of.find(pi.row.id);
            if (it != plot_of.end() && it->second->drawn) {
                md << md_image("runs not yet called arrested against t", it->second->name + ".png");
                if (it->second->shown < it->second->amplitudes)
                    md << "(" << it->second->shown << " of " << it->second->amplitudes
                       << " amplitudes shown, the nearest F_ex.)\n\n";
            }
        }
}

// Item 3 of issue 15: the points where the two criteria call some run differently.
void write_disagreements(std::ostringstream& md, const ReportData& rep) {
    md << "## Where the two criteria disagree\n\n";
    std::ostringstream rows;
    int n = 0;
    for (const StudyInfo& s : rep.studies)
        for (std::size_t i : s.points) {
            const PointRow& p = rep.points[i].row;
            if (p.disagreeing <= 0 || rep.points[i].same_as) continue;
            ++n;
            int done = 0;
            for (const RunRow& r : rep.points[i].runs) done += r.status == RunStatus::Done;
            rows << "| " << markdown_cell(point_name(p)) << " | " << p.disagreeing << " of " << done << " | "
                 << value_in(p.F_ex, p.lo, p.hi) << " " << interval(p.lo, p.hi) << " | "
                 << value_in(p.F_ex_rho, p.lo_rho, p.hi_rho) << " " << interval(p.lo_rho, p.hi_rho) << " |\n";
        }
    if (n == 0) {
        md << "Nowhere: at every point the E_y* rule and the rho rule call every done run the same.\n\n";
        return;
    }
    md << "Points where the E_y* rule (the verdicts) and the rho rule (the second opinion) call at least one run "
          "differently, and the F_ex each gives with the same estimator (95% intervals).\n\n"
          "| point | runs called differently | F_ex, E_y* rule | F_ex, rho rule |\n|---|---:|---|---|\n"
       << rows.str() << "\n";
}

// The files written beside report.md.
void write_files(std::ostringstream& md, const ReportData& rep) {
    md << "## Files\n\n- `report.md` this report\n- `points.csv` one row per point (in_fits: given to the fits; "
          "same_as: the point standing for it)\n- `runs.csv` one row per (point, run)\n- `fits.json` the fit report "
          "(as GET /api/studies/{id}/fit)\n";
    for (const StudyInfo& s : rep.studies)
        md << "- `spec-" << s.row.id << ".json` the spec of study " << s.row.id << "\n";
    md << "- `plots/` the PNGs with their gnuplot scripts and data: `cd plots && gnuplot NAME.gp` redraws NAME.png\n"
          "- `report-files.txt` the files written (removed and rewritten by the next report into this directory)\n";
}

}  // namespace

std::string make_markdown(const ReportData& rep, const ReportOutput& out, const PlotSet& plots) {
    std::ostringstream md;
    write_header(md, rep, out);
    write_studies(md, rep);
    write_summary(md, rep);
    write_notes(md, rep, out, plots.notes);
    write_points(md, rep);
    write_constants(md, rep);
    write_collapse(md, plots.collapse);
    write_sections(md, plots.sections);
    write_two_boxes(md, rep);
    write_finite_size(md, rep, plots);
    write_observation_time(md, rep, plots.survival);
    write_disagreements(md, rep);
    write_runs(md, rep, plots.ey);
    write_files(md, rep);
    return md.str();
}

}  // namespace wetsweep::app::report
