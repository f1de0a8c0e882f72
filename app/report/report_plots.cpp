#include "app/report/report_plots.hpp"
#include "orchestrator/spec/spec.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "app/report/report_files.hpp"
#include "app/report/report_format.hpp"
#include "app/report/report_views.hpp"
#include "orchestrator/spec/point_json.hpp"
#include "orchestrator/point/point_state.hpp"

namespace wetsweep::app::report {

namespace {

using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kEyPanelsPerPage = 9;
constexpr std::size_t kEySamplesMax = 400;  // per run in the E_y data files (decimated beyond)

// For gnuplot data files: NaN is written as the missing-data marker "?" (set datafile missing).
std::string gnuplot_number(double x) {
    if (!finite(x)) return "?";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", x);
    return buf;
}

// A gnuplot string in double quotes (enhanced text left as is; a line break becomes \n).
std::string gnuplot_quote(const std::string& s) {
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\')
            o += std::string("\\") + c;
        else if (c == '\n')
            o += "\\n";
        else
            o += c;
    }
    return o + "\"";
}

// The varied parameter as gnuplot enhanced text, with its unit.
std::string axis_label(const std::string& varied) {
    if (varied == "L") return "L  [d]";
    if (varied == "h") return "h  [d]";
    if (varied == "E_cb") return "E_{cb}  [m g d]";
    if (varied == "s_cb") return "s_{cb}  [d]   (E_{cb} = R s_{cb})";
    return varied;
}

// Runs `gnuplot ARGS...` in directory cwd with its output appended to log (or discarded);
// returns the exit status, 127 when gnuplot cannot be started.
int run_gnuplot(const std::vector<std::string>& args, const std::string& cwd, const std::string& log) {
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0) return 127;
    if (pid == 0) {
        if (!cwd.empty() && ::chdir(cwd.c_str()) != 0) ::_exit(126);
        const int fd = ::open(log.empty() ? "/dev/null" : log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0666);
        if (fd >= 0) {
            ::dup2(fd, 1);
            ::dup2(fd, 2);
            ::close(fd);
        }
        const int in = ::open("/dev/null", O_RDONLY);
        if (in >= 0) ::dup2(in, 0);
        std::vector<char*> av;
        av.push_back(const_cast<char*>("gnuplot"));
        for (const std::string& a : args) av.push_back(const_cast<char*>(a.c_str()));
        av.push_back(nullptr);
        ::execvp("gnuplot", av.data());
        ::_exit(127);
    }
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) return 127;
    }
    if (WIFEXITED(status)) return WEXITSTATUS(status);
    return 128;
}

}  // namespace

std::string Terminal::line(int w, int h, int font) const {
    char buf[160];
    if (cairo)
        std::snprintf(buf, sizeof buf, "set terminal pngcairo size %d,%d enhanced font 'Sans,%d' linewidth 1.2", w, h,
                      font);
    else
        std::snprintf(buf, sizeof buf, "set terminal png truecolor size %d,%d enhanced", w, h);
    return buf;
}

std::string Terminal::colour(const std::string& rgb, int alpha) const {
    char buf[32];
    std::snprintf(buf, sizeof buf, "#%02X%s", cairo ? alpha : 0, rgb.c_str() + 1);
    return buf;
}

Terminal find_terminal() {
    if (run_gnuplot({"--version"}, "", "") != 0)
        throw std::runtime_error(
            "gnuplot not found: the report draws its plots with gnuplot; install it (Debian: apt-get install "
            "gnuplot-nox) and run the report again");
    Terminal t;
    t.cairo = run_gnuplot({"-e", "set terminal pngcairo"}, "", "") == 0;
    if (!t.cairo && run_gnuplot({"-e", "set terminal png"}, "", "") != 0)
        throw std::runtime_error("this gnuplot has neither the pngcairo nor the png terminal");
    return t;
}

namespace {

class Plots {
public:
    Plots(ReportOutput& out, const Terminal& term) : out_(out), term_(term), dir_(out.out + "/plots") {}

    // Writes a data file under plots/.
    void data(const std::string& name, const std::string& content) {
        write_file(dir_ + "/" + name, content);
        out_.written.push_back("plots/" + name);
    }

    // Writes NAME.gp and runs it; true when NAME.png came out non-empty.
    bool draw(const std::string& name, const std::string& script) {
        write_file(dir_ + "/" + name + ".gp", script);
        out_.written.push_back("plots/" + name + ".gp");
        const std::string png = dir_ + "/" + name + ".png";
        const int rc = run_gnuplot({name + ".gp"}, dir_, dir_ + "/gnuplot.log");
        if (path_exists(png)) out_.written.push_back("plots/" + name + ".png");
        if (rc != 0 || file_size(png) <= 0) {
            out_.plot_errors.push_back("gnuplot failed on plots/" + name + ".gp (exit " + std::to_string(rc) +
                                       "; see plots/gnuplot.log)");
            return false;
        }
        return true;
    }

    std::string header(const std::string& name, const std::string& what, int w, int h, int font = 12) const {
        std::ostringstream o;
        o << "# " << what << "\n# Written by wetsweep report; redraw with: gnuplot " << name << ".gp\n"
          << term_.line(w, h, font) << "\nset output '" << name << ".png'\nset encoding utf8\n"
          << "set datafile missing '?'\nset grid lc rgb '#D0D0D0'\nset border lw 1\n";
        return o.str();
    }

    const Terminal& term() const { return term_; }

private:
    ReportOutput& out_;
    const Terminal& term_;
    std::string dir_;
};

// One PNG per section: F_ex L with its interval against the varied parameter, the fitted line.
SectionPlot draw_section(Plots& plots, const ReportData& rep, const Fit& f, const std::string& name) {
    SectionPlot sp;
    sp.fit = &f;
    sp.name = name;
    const SectionInfo& s = f.section;
    std::ostringstream dat;
    dat << "# " << f.model << " (" << fixed_text(s, false) << "): one line per point used\n"
        << "# point_id x F_ex_L F_ex_L_lo F_ex_L_hi F_ex lo hi L\n";
    double xmin = kNaN, xmax = kNaN;
    int n = 0;
    for (const FitResidual& r : f.residuals) {
        auto it = rep.point_index.find(r.id);
        if (it == rep.point_index.end()) continue;
        const PointRow& p = rep.points[it->second].row;
        dat << r.id << ' ' << gnuplot_number(r.x) << ' ' << gnuplot_number(p.F_ex * p.L) << ' '
            << gnuplot_number(p.lo * p.L) << ' ' << gnuplot_number(p.hi * p.L) << ' ' << gnuplot_number(p.F_ex) << ' '
            << gnuplot_number(p.lo) << ' ' << gnuplot_number(p.hi) << ' ' << gnuplot_number(p.L) << '\n';
        xmin = n ? std::min(xmin, r.x) : r.x;
        xmax = n ? std::max(xmax, r.x) : r.x;
        ++n;
    }
    if (n == 0) {
        sp.name.clear();
        return sp;
    }
    plots.data(name + ".dat", dat.str());
    const double span = xmax > xmin ? xmax - xmin : std::max(std::abs(xmax), 1.0);
    const double pad = 0.08 * span;
    const FitConstant* ic = f.constant("intercept");
    const FitConstant* sl = f.constant("slope");
    const bool line = f.solved && ic && sl && ic->identified && sl->identified;
    double ylo = kNaN, yhi = kNaN;
    auto widen = [&](double v) {
        if (!finite(v)) return;
        ylo = finite(ylo) ? std::min(ylo, v) : v;
        yhi = finite(yhi) ? std::max(yhi, v) : v;
    };
    for (const FitResidual& r : f.residuals) {
        auto it = rep.point_index.find(r.id);
        if (it == rep.point_index.end()) continue;
        const PointRow& p = rep.points[it->second].row;
        widen(p.lo * p.L);
        widen(p.hi * p.L);
    }
    if (line) {
        widen(ic->value + sl->value * (xmin - pad));
        widen(ic->value + sl->value * (xmax + pad));
    }
    const double yspan = yhi > ylo ? yhi - ylo : std::max(std::abs(yhi), 1.0) * 0.1;

    std::ostringstream o;
    o << plots.header(name, "Section " + f.section.varied + " (" + fixed_text(s, false) + ")", 900, 600);
    o << "set title "
      << gnuplot_quote(std::string("Section ") + section_letter(s.varied) + ": F_{ex} L against " +
                       gnuplot_name(s.varied) + "   (" + fixed_text(s, true) + ")")
      << "\nset xlabel " << gnuplot_quote(axis_label(s.varied)) << "\nset ylabel " << gnuplot_quote("F_{ex} L  [m g d]")
      << "\nset key top left Left reverse box opaque samplen 2\nset xrange [" << gnuplot_number(xmin - pad) << ":"
      << gnuplot_number(xmax + pad) << "]\nset yrange [" << gnuplot_number(ylo - 0.08 * yspan) << ":"
      << gnuplot_number(yhi + 0.35 * yspan) << "]   # room at the top for the key\nset samples 200\n";
    std::string plot = "plot '" + name +
                       ".dat' using 2:3:4:5 with yerrorbars pt 7 ps 1.4 lw 1.5 lc rgb '#1F77B4' "
                       "title 'measured F_{ex} L, 95% interval'";
    if (line) {
        o << "intercept = " << gnuplot_number(ic->value) << "\nslope = " << gnuplot_number(sl->value)
          << "\nf(x) = intercept + slope * x\n";
        std::string what = "fit: F_{ex} L = " + significant(ic->value, 4) + (sl->value < 0 ? " - " : " + ") +
                           significant(std::abs(sl->value), 4) + " " + gnuplot_name(s.varied);
        if (f.dof == 0) what += "  (exact: no degree of freedom)";
        plot += ", \\\n     f(x) with lines lw 2 lc rgb '#D62728' title " + gnuplot_quote(what);
    }
    if (s.varied == "L" && s.mean.identified) {
        o << "mean = " << gnuplot_number(s.mean.value) << '\n';
        plot += ", \\\n     mean with lines dt 2 lw 1.5 lc rgb '#555555' title " +
                gnuplot_quote("weighted mean " + significant(s.mean.value, 4));
    }
    o << plot << '\n';
    sp.drawn = plots.draw(name, o.str());
    return sp;
}

// "F_ex L = c0 + c1 / L" in gnuplot's enhanced text.
std::string enhanced_formula(std::string f) {
    for (std::size_t at = f.find("F_ex"); at != std::string::npos; at = f.find("F_ex", at + 6)) f.replace(at, 4, "F_{ex}");
    return f;
}

// F_ex L against 1/L for one section of L: the points, the chosen finite-size model with its
// 95% band, the other model dashed; L itself on the top axis.
FiniteSizePlot draw_finite_size(Plots& plots, const ReportData& rep, const FiniteSizeFit& fs, const std::string& name) {
    FiniteSizePlot fp;
    fp.name = name;
    const Fit& lin = fs.linear;
    std::ostringstream dat;
    dat << "# finite size (" << fixed_text(lin.section, false) << "): one line per point used\n"
        << "# point_id inv_L F_ex_L F_ex_L_lo F_ex_L_hi L\n";
    double ylo = kNaN, yhi = kNaN;
    auto widen = [&](double v) {
        if (!finite(v)) return;
        ylo = finite(ylo) ? std::min(ylo, v) : v;
        yhi = finite(yhi) ? std::max(yhi, v) : v;
    };
    std::set<double> Ls;
    for (const FitResidual& r : lin.residuals) {
        auto it = rep.point_index.find(r.id);
        if (it == rep.point_index.end()) continue;
        const PointRow& p = rep.points[it->second].row;
        dat << r.id << ' ' << gnuplot_number(1 / p.L) << ' ' << gnuplot_number(p.F_ex * p.L) << ' '
            << gnuplot_number(p.lo * p.L) << ' ' << gnuplot_number(p.hi * p.L) << ' ' << gnuplot_number(p.L) << '\n';
        widen(p.lo * p.L);
        widen(p.hi * p.L);
        Ls.insert(p.L);
    }
    if (Ls.empty()) {
        fp.name.clear();
        return fp;
    }
    plots.data(name + ".dat", dat.str());
    const bool band = !fs.band.empty();
    if (band) {
        std::ostringstream b;
        b << "# " << fs.chosen().formula << ", 95% band: inv_L F_ex_L lo95 hi95\n";
        for (const FiniteSizeBandPoint& q : fs.band) {
            b << gnuplot_number(q.inv_L) << ' ' << gnuplot_number(q.y) << ' ' << gnuplot_number(q.lo95) << ' '
              << gnuplot_number(q.hi95) << '\n';
            widen(q.lo95);
            widen(q.hi95);
            widen(q.y);
        }
        plots.data(name + "-band.dat", b.str());
    }
    const double xmax = 1.1 / *Ls.begin();
    const double yspan = yhi > ylo ? yhi - ylo : std::max(std::abs(yhi), 1.0) * 0.1;
    std::ostringstream o;
    o << plots.header(name, "Finite size: F_ex L against 1/L (" + fixed_text(lin.section, false) + ")", 900, 600);
    o << "set title " << gnuplot_quote("Finite size: F_{ex} L against 1/L   (" + fixed_text(lin.section, true) + ")")
      << "\nset xlabel '1/L  [1/d]     (top axis: L  [d])'\nset ylabel 'F_{ex} L  [m g d]'\nset xtics nomirror\n"
      << "set x2tics (";
    bool first = true;
    for (double L : Ls) {
        o << (first ? "" : ", ") << gnuplot_quote(significant(L, 4)) << ' ' << gnuplot_number(1 / L);
        first = false;
    }
    o << ")\nset key top left Left reverse box opaque samplen 2\nset xrange [0:" << gnuplot_number(xmax)
      << "]\nset x2range [0:" << gnuplot_number(xmax) << "]\nset yrange [" << gnuplot_number(ylo - 0.08 * yspan) << ":"
      << gnuplot_number(yhi + 0.4 * yspan) << "]   # room at the top for the key\nset samples 200\n";
    std::vector<std::string> parts;
    if (band) {
        const FitConstant& c0 = fs.c0();
        const bool has_band = finite(fs.band.front().lo95);
        if (has_band)
            parts.push_back("'" + name + "-band.dat' using 1:3:4 with filledcurves lc rgb '" +
                            plots.term().colour("#D62728", 0xB0) + "' title '95% band of the fit'");
        std::string what = "chosen: " + enhanced_formula(fs.chosen().formula) + ", c_0 = " +
                           (c0.has_error ? value_with_error(c0.value, c0.std_error) : significant(c0.value, 5));
        parts.push_back("'" + name + "-band.dat' using 1:2 with lines lw 2 lc rgb '#D62728' title " +
                        gnuplot_quote(what));
    }
    const Fit& other = fs.chosen_order == 2 ? fs.linear : fs.quadratic;
    if (other.ok) {
        std::string f = "g(x) = ";
        const char* powers[3] = {"", " * x", " * x**2"};
        for (std::size_t j = 0; j < other.constants.size() && j < 3; ++j)
            f += (j ? " + " : "") + gnuplot_number(other.constants[j].value) + powers[j];
        o << f << '\n';
        parts.push_back("g(x) with lines dt 2 lw 1.5 lc rgb '#555555' title " +
                        gnuplot_quote("not chosen: " + enhanced_formula(other.formula)));
    }
    parts.push_back("'" + name + ".dat' using 2:3:4:5 with yerrorbars pt 7 ps 1.4 lw 1.5 lc rgb '#1F77B4' " +
                    "title 'measured F_{ex} L, 95% interval'");
    o << "plot ";
    for (std::size_t i = 0; i < parts.size(); ++i) o << (i ? ", \\\n     " : "") << parts[i];
    o << '\n';
    fp.drawn = plots.draw(name, o.str());
    return fp;
}

// The measured C_f of every fitted point against L (the stated C_f as a line).
bool draw_C_f_L(Plots& plots, const ReportData& rep, const std::string& name) {
    std::ostringstream dat;
    dat << "# measured C_f against L: point_id L C_f runs_averaged h E_cb s_cb\n";
    int n = 0;
    double Lmin = kNaN, Lmax = kNaN, cmin = FitOptions{}.C_f, cmax = FitOptions{}.C_f;
    for (const PointInfo& pi : rep.points) {
        if (!pi.fitted || !finite(pi.C_f)) continue;
        const PointRow& p = pi.row;
        dat << p.id << ' ' << gnuplot_number(p.L) << ' ' << gnuplot_number(pi.C_f) << ' ' << pi.n_C_f << ' '
            << gnuplot_number(p.h) << ' ' << gnuplot_number(p.E_cb) << ' ' << gnuplot_number(p.s_cb) << '\n';
        Lmin = n ? std::min(Lmin, p.L) : p.L;
        Lmax = n ? std::max(Lmax, p.L) : p.L;
        cmin = std::min(cmin, pi.C_f);
        cmax = std::max(cmax, pi.C_f);
        ++n;
    }
    if (n == 0) return false;
    plots.data(name + ".dat", dat.str());
    const double pad = 0.08 * std::max(Lmax - Lmin, 1.0);
    std::ostringstream o;
    o << plots.header(name, "Measured C_f against L", 900, 600);
    o << "set title 'Measured flow-profile shape C_{f} against L (every fitted point)'\nset xlabel 'L  [d]'\n"
      << "set ylabel 'C_{f}'\nset key top right Left reverse box opaque samplen 2\nset xrange ["
      << gnuplot_number(Lmin - pad) << ":" << gnuplot_number(Lmax + pad) << "]\nset yrange ["
      << gnuplot_number(cmin - 0.1 * std::max(cmax - cmin, 0.01)) << ":"
      << gnuplot_number(cmax + 0.3 * std::max(cmax - cmin, 0.01)) << "]   # room at the top for the key\n"
      << "plot '" << name << ".dat' using 2:3 with points pt 7 ps 1.4 lc rgb '#1F77B4' title 'measured C_{f}', \\\n"
      << "     " << gnuplot_number(FitOptions{}.C_f) << " with lines dt 2 lw 1.5 lc rgb '#555555' title "
      << gnuplot_quote("stated C_{f} = " + significant(FitOptions{}.C_f, 3) + " (cosine profile)") << '\n';
    return plots.draw(name, o.str());
}

// Measured F_ex L against the master model's prediction (and the naive one's), the diagonal.
bool draw_collapse(Plots& plots, const ReportData& rep, const std::string& name) {
    const Fit* naive = rep.fits.find("naive");
    std::map<std::int64_t, double> naive_pred;
    if (naive && naive->solved)
        for (const FitResidual& r : naive->residuals) naive_pred[r.id] = r.prediction;
    // Every point the master or the naive model predicts, with its measured interval.
    std::map<std::int64_t, const CollapsePoint*> cps;
    for (const CollapsePoint& c : rep.fits.collapse) cps[c.id] = &c;
    std::ostringstream dat;
    dat << "# collapse: point_id F_ex_L F_ex_L_lo F_ex_L_hi master_prediction master_prediction_error "
           "naive_prediction L h E_cb s_cb\n";
    double lo = kNaN, hi = kNaN;
    int n_master = 0, n_naive = 0;
    auto widen = [&](double v) {
        if (!finite(v)) return;
        lo = finite(lo) ? std::min(lo, v) : v;
        hi = finite(hi) ? std::max(hi, v) : v;
    };
    std::set<std::int64_t> ids;
    for (const auto& [id, c] : cps) ids.insert(id);
    for (const auto& [id, v] : naive_pred) ids.insert(id);
    for (std::int64_t id : ids) {
        auto it = rep.point_index.find(id);
        if (it == rep.point_index.end()) continue;
        const PointRow& p = rep.points[it->second].row;
        const CollapsePoint* c = cps.count(id) ? cps[id] : nullptr;
        const double mp = c && c->has_prediction ? c->prediction : kNaN;
        const double me = c && c->has_prediction_error ? c->prediction_error : kNaN;
        const double np = naive_pred.count(id) ? naive_pred[id] : kNaN;
        if (finite(mp)) ++n_master;
        if (finite(np)) ++n_naive;
        if (!finite(mp) && !finite(np)) continue;
        dat << id << ' ' << gnuplot_number(p.F_ex * p.L) << ' ' << gnuplot_number(p.lo * p.L) << ' '
            << gnuplot_number(p.hi * p.L) << ' ' << gnuplot_number(mp) << ' ' << gnuplot_number(me) << ' '
            << gnuplot_number(np) << ' ' << gnuplot_number(p.L) << ' ' << gnuplot_number(p.h) << ' '
            << gnuplot_number(p.E_cb) << ' ' << gnuplot_number(p.s_cb) << '\n';
        widen(p.lo * p.L);
        widen(p.hi * p.L);
        widen(mp);
        widen(np);
    }
    if (n_master + n_naive == 0) return false;
    plots.data(name + ".dat", dat.str());
    const double pad = 0.06 * std::max(hi - lo, 0.05 * std::abs(hi) + 1e-12);
    const double a = lo - pad, b = hi + pad;
    std::ostringstream o;
    o << plots.header(name, "Collapse: measured F_ex L against the models' predictions", 900, 800);
    o << "set title 'Collapse: measured F_{ex} L against the fitted models'' predictions'\n"
      << "set xlabel 'predicted F_{ex} L  [m g d]'\nset ylabel 'measured F_{ex} L  [m g d]   (95% interval)'\n"
      << "set key top left Left reverse box opaque samplen 2\nset size ratio -1\nset xrange [" << gnuplot_number(a)
      << ":" << gnuplot_number(b) << "]\nset yrange [" << gnuplot_number(a) << ":" << gnuplot_number(b) << "]\n";
    std::vector<std::string> parts;
    parts.push_back("x with lines dt 2 lw 1.5 lc rgb '#555555' title 'diagonal: measured = predicted'");
    if (n_naive)
        parts.push_back("'" + name + ".dat' using 7:2:3:4 with yerrorbars pt 6 ps 1.3 lw 1.2 lc rgb '#FF7F0E' " +
                        "title " + gnuplot_quote("naive:  a E_{cb} + b h"));
    if (n_master)
        parts.push_back("'" + name + ".dat' using 5:2:3:4 with yerrorbars pt 7 ps 1.3 lw 1.5 lc rgb '#1F77B4' " +
                        "title " + gnuplot_quote("master:  (1 + \u03C7 h / s_{cb}) \u00E3 E_{cb} + b\u0303 h"));
    o << "plot ";
    for (std::size_t i = 0; i < parts.size(); ++i) o << (i ? ", \\\n     " : "") << parts[i];
    o << '\n';
    return plots.draw(name, o.str());
}

// E_y(t) / N of every run at each point (flowing, arrested, undecided in three colours), up
// to nine points per PNG.
std::vector<EyPage> draw_ey(Plots& plots, Store& store, const ReportData& rep, std::vector<std::string>& notes) {
    struct Panel {
        std::int64_t id;
        std::string title;
        int n[3] = {0, 0, 0};
    };
    std::vector<Panel> panels;
    const char* outcomes[3] = {"flowing", "arrested", "undecided"};
    int missing_series = 0;
    store.transaction([&] {
        for (const StudyInfo& s : rep.studies)
            for (std::size_t i : s.points) {
                const PointInfo& pi = rep.points[i];
                if (pi.same_as) continue;
                Panel panel;
                panel.id = pi.row.id;
                std::ostringstream dat[3];
                for (const RunRow& rr : pi.runs) {
                    if (rr.status != RunStatus::Done) continue;
                    int k = rr.outcome == Outcome::Flowing ? 0 : rr.outcome == Outcome::Arrested ? 1 : 2;
                    const auto full = store.run(rr.id, true);
                    if (!full || full->series_json.empty()) {
                        ++missing_series;
                        continue;
                    }
                    json sj;
                    try {
                        sj = parse_stored_json(full->series_json);
                    } catch (const std::exception&) {
                        ++missing_series;
                        continue;
                    }
                    if (!sj.is_object() || !sj.contains("t") || !sj.contains("E_y") || !sj["t"].is_array() ||
                        !sj["E_y"].is_array()) {
                        ++missing_series;
                        continue;
                    }
                    const json &t = sj["t"], &ey = sj["E_y"];
                    const std::size_t m = std::min(t.size(), ey.size());
                    const std::size_t step = m > kEySamplesMax ? (m + kEySamplesMax - 1) / kEySamplesMax : 1;
                    const double N = pi.row.N > 0 ? static_cast<double>(pi.row.N) : 1.0;
                    std::ostringstream run;
                    int written = 0;
                    for (std::size_t j = 0; j < m; j += step) {
                        if (!t[j].is_number() || !ey[j].is_number()) continue;
                        const double tv = t[j].get<double>(), e = ey[j].get<double>() / N;
                        if (!(finite(tv) && finite(e) && e > 0)) continue;
                        run << gnuplot_number(tv) << ' ' << gnuplot_number(e) << ' ' << rr.id << ' '
                            << gnuplot_number(rr.F) << '\n';
                        ++written;
                    }
                    if (!written) continue;
                    dat[k] << "# run " << rr.id << " F = " << gnuplot_number(rr.F) << " " << outcome_text(rr.outcome) << "\n"
                           << run.str() << "\n";
                    ++panel.n[k];
                }
                if (panel.n[0] + panel.n[1] + panel.n[2] == 0) continue;
                for (int k = 0; k < 3; ++k)
                    if (panel.n[k])
                        plots.data("ey-point-" + std::to_string(pi.row.id) + "-" + outcomes[k] + ".dat",
                                   "# E_y/N against t, point " + std::to_string(pi.row.id) + " (" +
                                       point_params(pi.row) + "), " + outcomes[k] +
                                       " runs; columns: t E_y/N run_id F; one block per run\n" + dat[k].str());
                panel.title = "point " + std::to_string(pi.row.id) + ":  L " + significant(pi.row.L, 6) + ", h " +
                              significant(pi.row.h, 6) + ", E_{cb} " + significant(pi.row.E_cb, 6) + ", s_{cb} " +
                              significant(pi.row.s_cb, 6) +
                              "\nF_{ex} = " + value_in(pi.row.F_ex, pi.row.lo, pi.row.hi) + " " +
                              interval(pi.row.lo, pi.row.hi);
                panels.push_back(panel);
            }
    });
    if (missing_series)
        notes.push_back(std::to_string(missing_series) +
                        " finished runs have no usable E_y series; they are missing "
                        "from the E_y plots");
    std::vector<EyPage> pages;
    const int n_pages = (static_cast<int>(panels.size()) + kEyPanelsPerPage - 1) / kEyPanelsPerPage;
    for (int pg = 0; pg < n_pages; ++pg) {
        EyPage page;
        page.name = "ey-" + std::to_string(pg + 1);
        const std::size_t first = pg * kEyPanelsPerPage;
        const std::size_t count = std::min<std::size_t>(kEyPanelsPerPage, panels.size() - first);
        const int cols = count <= 1 ? 1 : count <= 4 ? 2 : 3;
        const int rows = static_cast<int>((count + cols - 1) / cols);
        std::ostringstream o;
        o << plots.header(page.name, "E_y(t) / N of the runs, by point", 560 * cols, 430 * rows + 40, 10);
        o << "set multiplot layout " << rows << "," << cols << " title "
          << gnuplot_quote("E_y(t) / N of every run" +
                           (n_pages > 1 ? "  (page " + std::to_string(pg + 1) + " of " + std::to_string(n_pages) + ")"
                                        : std::string()))
          << " font ',12'\nset logscale y\nset format y '10^{%L}'\nset xlabel 't  [(d/g)^{1/2}]'\n"
          << "set ylabel 'E_y / N  [m g d]'\nset key top right Left reverse box opaque samplen 1.5 font ',9'\n";
        const std::string colours[3] = {plots.term().colour("#1F77B4", 0x50), plots.term().colour("#D62728", 0x50),
                                        plots.term().colour("#7F7F7F", 0x60)};
        for (std::size_t i = first; i < first + count; ++i) {
            const Panel& p = panels[i];
            page.point_ids.push_back(p.id);
            o << "set title " << gnuplot_quote(p.title) << " font ',10'\nplot ";
            bool any = false;
            for (int k = 0; k < 3; ++k) {
                if (!p.n[k]) continue;
                o << (any ? ", \\\n     " : "") << "'ey-point-" << p.id << "-" << outcomes[k]
                  << ".dat' using 1:2 with lines lw 1.2 lc rgb '" << colours[k] << "' title '" << outcomes[k] << " ("
                  << p.n[k] << ")'";
                any = true;
            }
            o << '\n';
        }
        o << "unset multiplot\n";
        page.drawn = plots.draw(page.name, o.str());
        pages.push_back(page);
    }
    return pages;
}

// Survival against t per amplitude at one point: the amplitudes nearest F_ex (at most 10), so
// the lines can be told apart; the F within 2% of F_ex drawn thick.
SurvivalPlot draw_survival(Plots& plots, const PointInfo& pi, const std::string& name) {
    SurvivalPlot sp;
    sp.point_id = pi.row.id;
    std::vector<SurvivalCurve> curves;
    try {
        curves = survival_curves(run_fates(pi.runs, point_spec_from_json(pi.row.point_json).scene.t_max));
    } catch (const std::exception&) {
        return sp;  // a damaged point row: no plot
    }
    sp.amplitudes = static_cast<int>(curves.size());
    if (curves.empty()) return sp;
    const double F_ex = pi.row.F_ex;
    if (finite(F_ex) && F_ex > 0)
        std::stable_sort(curves.begin(), curves.end(), [&](const SurvivalCurve& a, const SurvivalCurve& b) {
            return std::abs(std::log(a.F / F_ex)) < std::abs(std::log(b.F / F_ex));
        });
    if (curves.size() > 10) curves.resize(10);
    std::sort(curves.begin(), curves.end(), [](const SurvivalCurve& a, const SurvivalCurve& b) { return a.F < b.F; });
    sp.shown = static_cast<int>(curves.size());
    sp.name = name;
    std::ostringstream dat;
    dat << "# fraction of runs not yet called arrested against t, one block per amplitude: t S (F, runs in the "
           "block's header)\n";
    double t_hi = 0;
    for (const SurvivalCurve& c : curves) {
        dat << "# F = " << gnuplot_number(c.F) << ", " << c.runs << " runs\n";
        for (std::size_t i = 0; i < c.t.size(); ++i) {
            dat << gnuplot_number(c.t[i]) << ' ' << gnuplot_number(c.S[i]) << '\n';
            t_hi = std::max(t_hi, c.t[i]);
        }
        dat << "\n\n";
    }
    plots.data(name + ".dat", dat.str());
    std::ostringstream o;
    o << plots.header(name, "Survival of the runs of point " + std::to_string(pi.row.id), 900, 560);
    o << "set title " << gnuplot_quote("Point " + std::to_string(pi.row.id) + ": runs not yet called arrested") << '\n'
      << "set xlabel 't'\nset ylabel 'fraction not yet arrested'\nset yrange [-0.02:1.05]\nset xrange [0:"
      << gnuplot_number(t_hi > 0 ? t_hi * 1.02 : 1) << "]\nset key outside right top Left reverse samplen 2\nplot ";
    for (std::size_t i = 0; i < curves.size(); ++i) {
        const bool near = finite(F_ex) && std::abs(curves[i].F / F_ex - 1) <= 0.02;
        o << (i ? ", \\\n     " : "") << "'" << name << ".dat' index " << i << " using 1:2 with lines lw "
          << (near ? 3 : 1.5) << " title "
          << gnuplot_quote("F = " + significant(curves[i].F, 5) + " (" + std::to_string(curves[i].runs) + ")");
    }
    o << '\n';
    sp.drawn = plots.draw(name, o.str());
    return sp;
}

}  // namespace

PlotSet draw_plots(Store& store, const ReportData& rep, ReportOutput& out, const Terminal& term) {
    Plots plots(out, term);
    PlotSet set;
    std::map<std::string, int> per_axis;
    for (const Fit& f : rep.fits.fits) {
        if (f.section.varied.empty()) continue;
        const std::string name = "section-" + f.section.varied + "-" + std::to_string(++per_axis[f.section.varied]);
        set.sections.push_back(draw_section(plots, rep, f, name));
    }
    for (std::size_t i = 0; i < rep.fits.finite_size.size(); ++i)
        set.finite_size.push_back(
            draw_finite_size(plots, rep, rep.fits.finite_size[i], "finite-size-" + std::to_string(i + 1)));
    if (rep.n_L_values >= 2) set.C_f_L = draw_C_f_L(plots, rep, "C_f-L");
    set.collapse = draw_collapse(plots, rep, "collapse");
    set.ey = draw_ey(plots, store, rep, set.notes);
    for (const StudyInfo& st : rep.studies)
        for (std::size_t i : st.points) {
            const PointInfo& pi = rep.points[i];
            if (pi.same_as) continue;
            set.survival.push_back(draw_survival(plots, pi, "survival-" + std::to_string(pi.row.id)));
        }
    return set;
}

}  // namespace wetsweep::app::report
