#include "app/report/report_views.hpp"

#include <algorithm>
#include <cmath>

#include "app/report/report_format.hpp"

namespace wetsweep::app::report {

std::string fixed_text(const SectionInfo& s, bool gnuplot) {
    std::string o;
    for (const auto& [k, v] : s.fixed)
        o += (o.empty() ? "" : ", ") + (gnuplot ? gnuplot_name(k) : k) + " = " + significant(v, 6);
    return o;
}

const char* section_letter(const std::string& varied) {
    if (varied == "L") return "(a)";
    if (varied == "h") return "(b)";
    if (varied == "E_cb") return "(c)";
    if (varied == "s_cb") return "(d)";
    return "";
}
const char* section_theory(const std::string& varied) {
    if (varied == "L") return "Theory: F_ex L does not depend on L (slope 0)";
    if (varied == "h") return "Theory: slope = chi a~ E_cb / s_cb + b~";
    if (varied == "E_cb") return "Theory: slope = (1 + chi h / s_cb) a~, intercept = b~ h";
    if (varied == "s_cb") return "Theory: slope = a~ R, intercept = (a~ chi R + b~) h, R = E_cb / s_cb";
    return "";
}

std::string model_name(const Fit& f) {
    if (!f.section.varied.empty())
        return std::string("section ") + section_letter(f.section.varied) + " (" + f.section.varied + " varied, " +
               fixed_text(f.section, false) + ")";
    return f.model + " model";
}

double section_L(const Fit& f) {
    for (const auto& [k, v] : f.section.fixed)
        if (k == "L") return v;
    return std::nan("");
}

std::vector<SectionAtSizes> sections_at_sizes(const FitReport& fr) {
    std::vector<SectionAtSizes> out;
    for (const Fit& f : fr.fits) {
        if (f.section.varied.empty() || f.section.varied == "L" || !finite(section_L(f))) continue;
        std::string key;
        for (const auto& [k, v] : f.section.fixed)
            if (k != "L") key += (key.empty() ? "" : ", ") + k + " = " + significant(v, 6);
        auto it = std::find_if(out.begin(), out.end(), [&](const SectionAtSizes& g) {
            return g.varied == f.section.varied && g.fixed_but_L == key;
        });
        if (it == out.end()) {
            out.push_back({f.section.varied, key, {}});
            it = out.end() - 1;
        }
        it->by_L.push_back(&f);
    }
    std::vector<SectionAtSizes> kept;
    for (SectionAtSizes& g : out) {
        std::stable_sort(g.by_L.begin(), g.by_L.end(),
                         [](const Fit* a, const Fit* b) { return section_L(*a) < section_L(*b); });
        if (g.by_L.size() >= 2 && section_L(*g.by_L.front()) != section_L(*g.by_L.back())) kept.push_back(g);
    }
    return kept;
}

namespace {

// Studies that are not finished.
void study_notes(const ReportData& rep, std::vector<std::string>& notes) {
    for (const StudyInfo& s : rep.studies)
        if (s.row.status != WorkStatus::Complete) {
            int done = 0;
            for (std::size_t i : s.points) done += rep.points[i].row.status == WorkStatus::Complete;
            notes.push_back("Study " + std::to_string(s.row.id) + " (" + s.row.name + ") is " + to_string(s.row.status) + ": " +
                            std::to_string(done) + " of " + std::to_string(s.points.size()) +
                            " points complete. This report is a snapshot; the fits use the complete points only." +
                            (s.row.message.empty() ? "" : " Message: " + s.row.message));
        }
}

// Sections of L whose F_ex L depends on L, or where that is not tested.
void section_notes(const FitReport& fr, std::vector<std::string>& notes) {
    for (const Fit& f : fr.fits) {
        if (f.section.varied != "L") continue;
        const SectionInfo& s = f.section;
        const FitConstant* sl = f.constant("slope");
        if (s.slope_tested && !s.slope_consistent_with_zero && sl)
            notes.push_back("F_ex L is NOT constant in L at this precision (" + fixed_text(s, false) +
                            "): slope = " + value_with_error(sl->value, sl->std_error) + " per unit L, 95% interval " +
                            interval(sl->lo95, sl->hi95) + " (p = " + significant(s.slope_p, 2) +
                            " for slope 0), over L = " + significant(s.x_min, 4) + " to " + significant(s.x_max, 4) +
                            ". The theory says F_ex L does not depend on L.");
        else if (!s.slope_tested)
            notes.push_back("Section L (" + fixed_text(s, false) + "): " + s.slope_verdict +
                            "; whether F_ex L depends on L is not tested.");
    }
}

// The models: the consistency verdict, a master model that misfits, points off its collapse,
// a measured C_f unlike the stated one, exact fits.
void model_notes(const ReportData& rep, std::vector<std::string>& notes) {
    const FitReport& fr = rep.fits;
    const Consistency& c = fr.consistency;
    auto without = [](std::string v, const std::string& prefix) {
        return v.compare(0, prefix.size(), prefix) == 0 ? v.substr(prefix.size()) : v;
    };
    if (c.compared && c.naive_rejected)
        notes.push_back(
            "The naive model F_ex L = a E_cb + b h is rejected: " + without(c.verdict, "naive model rejected: ") + ".");
    else if (c.compared)
        notes.push_back("The naive model is NOT rejected (the theory expects sections (b) and (c) to need chi): " +
                        without(c.verdict, "naive model adequate: ") + ".");
    const Fit* master = fr.find("master");
    if (master && master->solved && master->dof > 0 && finite(master->p_fit) && master->p_fit < 1e-3)
        notes.push_back("The master model does not fit the stated intervals: chi2/dof = " +
                        significant(master->chi2_red, 3) + " (p = " + significant(master->p_fit, 2) +
                        "); its errors are widened by a factor " + significant(master->error_scale, 3) + ".");
    if (master && master->solved && master->dof > 0)
        for (const FitResidual& r : master->residuals)
            if (finite(r.normalized) && std::abs(r.normalized) > 3) {
                auto it = rep.point_index.find(r.id);
                notes.push_back("Point " + std::to_string(r.id) +
                                (it != rep.point_index.end() ? " (" + point_params(rep.points[it->second].row) + ")"
                                                             : std::string()) +
                                " lies off the master collapse by " + significant(r.normalized, 2) +
                                " sigma (F_ex L = " + significant(r.y, 4) + ", predicted " +
                                significant(r.prediction, 4) + ").");
            }
    const Interpretation& in = fr.interpretation;
    if (in.C_f_measured.has_error && finite(in.C_f) && (in.C_f < in.C_f_measured.lo95 || in.C_f > in.C_f_measured.hi95))
        notes.push_back("The measured flow-profile shape C_f = " +
                        value_with_error(in.C_f_measured.value, in.C_f_measured.std_error) + " (95% interval " +
                        interval(in.C_f_measured.lo95, in.C_f_measured.hi95) + ") differs from the stated C_f = " +
                        significant(in.C_f, 3) + " used for nu and C_U dh; both are given below.");
    // Fits without a degree of freedom.
    for (const Fit& f : fr.fits)
        if (f.solved && f.dof == 0)
            notes.push_back("The " + model_name(f) + " fit is exact (" + std::to_string(f.n_used) + " points for " +
                            std::to_string(f.rank) + " constants): its constants have no errors.");
}

// Points failed, canceled, unbracketed, wider than asked or mostly undecided.
void point_notes(const ReportData& rep, std::vector<std::string>& notes) {
    for (const PointInfo& pi : rep.points) {
        const PointRow& p = pi.row;
        const std::string who = "Point " + std::to_string(p.id) + " (" + point_params(p) + ")";
        if (pi.same_as) {
            if (p.status == WorkStatus::Failed || p.status == WorkStatus::Canceled || (p.status == WorkStatus::Complete && !bracketed_interval(p)))
                notes.push_back(who + " of study " + std::to_string(pi.study_id) + " " +
                                (p.status == WorkStatus::Complete ? std::string("is unbracketed") : std::string(to_string(p.status))) +
                                "; the same point (same seed, same runs) as point " + std::to_string(pi.same_as) +
                                " stands for it in the fits.");
            continue;
        }
        if (p.status == WorkStatus::Failed || p.status == WorkStatus::Canceled)
            notes.push_back(who + " " + to_string(p.status) + (p.message.empty() ? "" : ": " + p.message) + ".");
        else if (p.status != WorkStatus::Complete)
            continue;  // said with its study
        else if (!bracketed_interval(p))
            notes.push_back(who + " is unbracketed (" + (finite(p.lo) ? "F_ex > " + significant(p.lo, 4) : "no bound") +
                            ", stop: " + p.stop_reason + "): only a bound, left out of the fits.");
        else if (finite(pi.tolerance) && rel_half_width(p) > pi.tolerance)
            notes.push_back(who + ": the 95% interval's half-width is " + fixed(100 * rel_half_width(p), 1) +
                            "% of F_ex, wider than the requested tolerance " + significant(100 * pi.tolerance, 3) +
                            "% (stopped: " + p.stop_reason + ").");
        if (p.runs >= 4 && p.undecided * 3 > p.runs)
            notes.push_back(who + ": " + std::to_string(p.undecided) + " of " + std::to_string(p.runs) +
                            " runs undecided at t_max (they carry no information on F_ex).");
    }
}

}  // namespace

std::vector<std::string> make_notes(const ReportData& rep, const std::vector<std::string>& plot_errors) {
    std::vector<std::string> notes;
    study_notes(rep, notes);
    section_notes(rep.fits, notes);
    model_notes(rep, notes);
    point_notes(rep, notes);
    int failed_runs = 0;
    for (const auto& [id, r] : rep.runs) failed_runs += r.status == RunStatus::Failed;
    if (failed_runs) notes.push_back(std::to_string(failed_runs) + " runs failed (see runs.csv, status failed).");
    for (const std::string& e : plot_errors) notes.push_back("Plot error: " + e + ".");
    return notes;
}

RunTotals run_totals(const ReportData& rep) {
    RunTotals t;
    for (const auto& [id, r] : rep.runs) {
        t.cpu_s += r.cpu_s;
        if (r.status == RunStatus::Done) {
            ++t.done;
            t.undecided += r.outcome == Outcome::Undecided;
            t.flowing += r.outcome == Outcome::Flowing;
            t.arrested += r.outcome == Outcome::Arrested;
        } else if (r.status == RunStatus::Failed) {
            ++t.failed;
        } else {
            ++t.other;
        }
        if (r.started_at > 0) t.first_start = t.first_start > 0 ? std::min(t.first_start, r.started_at) : r.started_at;
        if (r.finished_at > 0) t.last_end = std::max(t.last_end, r.finished_at);
    }
    for (const PointInfo& pi : rep.points) t.point_cpu_s += pi.row.cpu_s;
    return t;
}

}  // namespace wetsweep::app::report
