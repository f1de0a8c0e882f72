// `wetsweep report ID... --out DIR [--db PATH]`: a self-contained report of finished (or
// running) studies for a referee who checks a paper's figures against the store.
//
// DIR/report.md      the report (Markdown): studies and specs, notes on what is surprising,
//                    the table of points, the fitted constants, the collapse, the sections, the
//                    CPU time, the runs of every point
// DIR/points.csv     one row per point of the studies (the data behind the tables and fits)
// DIR/runs.csv       one row per (point, run) link, with the run's outcome and times
// DIR/fits.json      the fit report (server/fit_json.hpp), the same as GET /api/studies/{id}/fit
// DIR/spec-ID.json   each study's spec as submitted
// DIR/plots/         the PNGs and, beside each, the gnuplot script (NAME.gp) and the data files
//                    it reads; `cd DIR/plots && gnuplot NAME.gp` redraws NAME.png
// DIR/report-files.txt  every file written; a later report into the same DIR removes those
//                    (and only those) before writing its own, so no user file is touched.
//
// Points shared by two studies (the same parameters and seed, hence the same runs) enter the
// fits once, as the one with the most runs; a run shared by points or studies counts once in
// the CPU time. The fits are fit_all() over the complete points (orchestrator/fits.hpp), with
// each point's measured C_f the mean over its (at most 4) flowing runs nearest F_ex.
//
// Everything is read in one read transaction, so a report of a store the daemon is filling is
// a consistent snapshot. Nothing is written when the arguments, the database or a study id are
// wrong (exit 2) or when gnuplot is missing (exit 1).
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/study_id.hpp"
#include "app/usage.hpp"
#include "server/fit_json.hpp"
#include "orchestrator/fits.hpp"
#include "orchestrator/measured_cf.hpp"
#include "orchestrator/store.hpp"

namespace wetsweep::app {

namespace {

using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kZ95 = 1.959963984540054;
constexpr int kEyPanelsPerPage = 9;
constexpr std::size_t kEySamplesMax = 400;  // per run in the E_y data files (decimated beyond)
const char* const kDash = "\xE2\x80\x94";   // an em dash: a number that does not exist
const char* const kInfinity = "\xE2\x88\x9E";
const char* const kPlusMinus = "\xC2\xB1";

struct BadInput : std::invalid_argument {
    using std::invalid_argument::invalid_argument;
};

struct ReportArgs {
    std::vector<std::int64_t> ids;
    std::string out;
    std::string db = "wetsweep.db";
    bool help = false;
};

ReportArgs parse_args(int argc, char** argv) {
    ReportArgs a;
    bool have_out = false;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--out" || arg == "--db") {
            if (i + 1 >= argc || argv[i + 1][0] == '\0') throw BadInput(arg + " needs a value");
            (arg == "--out" ? a.out : a.db) = argv[++i];
            if (arg == "--out") have_out = true;
        } else if (arg == "-h" || arg == "--help") {
            a.help = true;
        } else if (!arg.empty() && arg[0] == '-') {
            throw BadInput("unknown option " + arg);
        } else {
            std::int64_t id = 0;
            try {
                id = parse_study_id(arg);
            } catch (const std::invalid_argument& e) {
                throw BadInput(e.what());
            }
            if (std::find(a.ids.begin(), a.ids.end(), id) == a.ids.end()) a.ids.push_back(id);
        }
    }
    if (a.help) return a;
    if (a.ids.empty()) throw BadInput("no study id given");
    if (!have_out) throw BadInput("--out DIR is required");
    return a;
}

// ------------------------------------------------------------------ formatting

bool finite(double x) { return std::isfinite(x); }

std::string g(double x, int sig = 4) {
    if (!finite(x)) return kDash;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", sig, x);
    return buf;
}

std::string fixed(double x, int decimals) {
    if (!finite(x)) return kDash;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", std::clamp(decimals, 0, 15), x);
    return buf;
}

// Decimals that show an uncertainty of size err with two significant digits.
int decimals_for(double err) {
    if (!(finite(err) && err > 0)) return -1;
    return std::clamp(1 - static_cast<int>(std::floor(std::log10(err))), 0, 15);
}

// "12.34 ± 0.56"; without an error, the value alone with 5 significant digits.
std::string pm(double v, double err) {
    if (!finite(v)) return kDash;
    const int d = decimals_for(err);
    if (d < 0) return g(v, 5);
    return fixed(v, d) + " " + kPlusMinus + " " + fixed(err, d);
}

// "[1.60, 2.24]", "[1.60, ∞)"; the decimals follow the interval's width.
std::string interval(double lo, double hi) {
    if (!finite(lo) && !finite(hi)) return kDash;
    if (finite(lo) && hi == std::numeric_limits<double>::infinity()) return "[" + g(lo, 4) + ", " + kInfinity + ")";
    if (!finite(lo) || !finite(hi)) return kDash;
    const int d = decimals_for((hi - lo) / 4);
    if (d < 0) return "[" + g(lo, 5) + ", " + g(hi, 5) + "]";
    return "[" + fixed(lo, d) + ", " + fixed(hi, d) + "]";
}

// A value shown with the decimals of its interval's bounds.
std::string value_in(double v, double lo, double hi) {
    if (!finite(v)) return kDash;
    if (!(finite(lo) && finite(hi))) return g(v, 4);
    const int d = decimals_for((hi - lo) / 4);
    return d < 0 ? g(v, 5) : fixed(v, d);
}

// Shortest round-trip-ish number for CSV and data files; empty (CSV) when it does not exist.
std::string csvnum(double x) {
    if (x == std::numeric_limits<double>::infinity()) return "inf";
    if (!finite(x)) return "";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return buf;
}

// For gnuplot data files: NaN is written as the missing-data marker "?" (set datafile missing).
std::string datnum(double x) {
    if (!finite(x)) return "?";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", x);
    return buf;
}

std::string csv_field(const std::string& s) {
    if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

// Text inside a Markdown table cell: no pipes, no line breaks.
std::string cell(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '|') o += "\\|";
        else if (c == '\n' || c == '\r') o += ' ';
        else o += c;
    }
    return o;
}

// A gnuplot string in double quotes (enhanced text left as is; a line break becomes \n).
std::string gp_quote(const std::string& s) {
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') o += std::string("\\") + c;
        else if (c == '\n') o += "\\n";
        else o += c;
    }
    return o + "\"";
}

std::string utc_time(double unix_s) {
    if (!(finite(unix_s) && unix_s > 0)) return kDash;
    const std::time_t t = static_cast<std::time_t>(unix_s);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[64];
    std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
    return buf;
}

std::string duration(double s) {
    if (!finite(s) || s < 0) return kDash;
    char buf[96];
    if (s < 120)
        std::snprintf(buf, sizeof buf, "%.1f s", s);
    else if (s < 2 * 3600)
        std::snprintf(buf, sizeof buf, "%.0f s (%.1f min)", s, s / 60);
    else
        std::snprintf(buf, sizeof buf, "%.0f s (%.2f h)", s, s / 3600);
    return buf;
}

std::string shell_quote(const std::string& s) {
    if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=./:,@%") ==
                          std::string::npos)
        return s;
    std::string o = "'";
    for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return o + "'";
}

std::string absolute_path(const std::string& p) {
    char buf[PATH_MAX];
    if (::realpath(p.c_str(), buf)) return buf;
    return p;
}

// The varied parameter as gnuplot enhanced text, with its unit.
std::string axis_label(const std::string& varied) {
    if (varied == "L") return "L  [d]";
    if (varied == "h") return "h  [d]";
    if (varied == "E_cb") return "E_{cb}  [m g d]";
    if (varied == "s_cb") return "s_{cb}  [d]   (E_{cb} = R s_{cb})";
    return varied;
}
std::string gp_name(const std::string& name) {  // "E_cb" -> "E_{cb}", "E_cb/s_cb" -> "E_{cb}/s_{cb}"
    std::string o;
    for (std::size_t i = 0; i < name.size(); ++i) {
        if (name.compare(i, 3, "_cb") == 0) {
            o += "_{cb}";
            i += 2;
        } else {
            o += name[i];
        }
    }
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

// ------------------------------------------------------------------ files

void write_file(const std::string& path, const std::string& content) {
    std::ofstream o(path, std::ios::binary | std::ios::trunc);
    if (!o) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
    o << content;
    o.close();
    if (!o) throw std::runtime_error("cannot write " + path);
}

bool is_dir(const std::string& p) {
    struct stat sb {};
    return ::stat(p.c_str(), &sb) == 0 && S_ISDIR(sb.st_mode);
}
bool exists(const std::string& p) {
    struct stat sb {};
    return ::lstat(p.c_str(), &sb) == 0;
}
long file_size(const std::string& p) {
    struct stat sb {};
    return ::stat(p.c_str(), &sb) == 0 && S_ISREG(sb.st_mode) ? static_cast<long>(sb.st_size) : -1;
}

void make_dirs(const std::string& path) {
    std::string cur;
    std::size_t i = 0;
    while (i <= path.size()) {
        const std::size_t j = path.find('/', i);
        cur = path.substr(0, j == std::string::npos ? path.size() : j);
        if (!cur.empty() && !is_dir(cur)) {
            if (::mkdir(cur.c_str(), 0777) != 0 && errno != EEXIST)
                throw std::runtime_error("cannot create directory " + cur + ": " + std::strerror(errno));
        }
        if (j == std::string::npos) break;
        i = j + 1;
    }
}

// Removes the files a previous report listed in DIR/report-files.txt (relative names without
// "..", regular files only), so that a report never leaves stale plots behind nor deletes
// anything it did not write.
void remove_previous_report(const std::string& dir) {
    std::ifstream in(dir + "/report-files.txt");
    if (!in) return;
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#' || line[0] == '/' || line.find("..") != std::string::npos) continue;
        const std::string p = dir + "/" + line;
        struct stat sb {};
        if (::lstat(p.c_str(), &sb) == 0 && S_ISREG(sb.st_mode)) ::unlink(p.c_str());
    }
}

// ------------------------------------------------------------------ gnuplot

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

// The PNG terminal line: pngcairo when this gnuplot has it, else the libgd png terminal.
struct Terminal {
    bool cairo = true;
    std::string line(int w, int h, int font = 12) const {
        char buf[160];
        if (cairo)
            std::snprintf(buf, sizeof buf, "set terminal pngcairo size %d,%d enhanced font 'Sans,%d' linewidth 1.2", w,
                          h, font);
        else
            std::snprintf(buf, sizeof buf, "set terminal png truecolor size %d,%d enhanced", w, h);
        return buf;
    }
    // An RGB colour with transparency alpha (0 opaque .. 255 invisible) where supported.
    std::string colour(const std::string& rgb, int alpha) const {
        char buf[32];
        std::snprintf(buf, sizeof buf, "#%02X%s", cairo ? alpha : 0, rgb.c_str() + 1);
        return buf;
    }
};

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

// ------------------------------------------------------------------ the data

struct PointInfo {
    PointRow row;
    std::int64_t study_id = 0;
    std::vector<RunRow> runs;  // linked runs (no series), by id
    double tolerance = kNaN;   // the estimator's requested relative half-width
    double C_f = kNaN;         // mean C_f of the flowing runs nearest F_ex
    int n_C_f = 0;
    std::int64_t same_as = 0;  // another point (same parameters and seed) stands for this one in the fits
    bool fitted = false;       // given to fit_all
};

struct StudyInfo {
    StudyRow row;
    std::vector<std::size_t> points;  // indices into Report::points
};

struct Report {
    std::string db_abs, out, command, generated_at;
    std::vector<StudyInfo> studies;
    std::vector<PointInfo> points;
    std::map<std::int64_t, RunRow> runs;  // every distinct run, by id
    std::map<std::int64_t, std::size_t> point_index;  // point id -> index
    FitReport fits;
    std::vector<std::string> written;  // relative to out
    std::vector<std::string> plot_errors;
};

double rel_half_width(const PointRow& p) {
    if (!(finite(p.F_ex) && finite(p.lo) && finite(p.hi) && p.F_ex > 0)) return kNaN;
    return (p.hi - p.lo) / 2 / p.F_ex;
}
bool bracketed_interval(const PointRow& p) {
    return p.bracketed && finite(p.F_ex) && finite(p.lo) && finite(p.hi) && p.lo > 0;
}

std::string point_params(const PointRow& p) {
    return "L = " + g(p.L, 6) + ", h = " + g(p.h, 6) + ", E_cb = " + g(p.E_cb, 6) + ", s_cb = " + g(p.s_cb, 6);
}
std::string point_name(const PointRow& p) { return "point " + std::to_string(p.id) + " (" + point_params(p) + ")"; }

void measure_C_f(PointInfo& pi) {
    const MeasuredCf m = measured_C_f(pi.runs, pi.row.F_ex);
    pi.C_f = m.C_f;
    pi.n_C_f = m.runs;
}

void load(Store& store, const ReportArgs& args, Report& rep) {
    store.transaction([&] {
        for (const std::int64_t id : args.ids) {
            auto s = store.study(id);
            if (!s) {
                std::string known;
                for (const StudyRow& k : store.studies()) known += (known.empty() ? "" : ", ") + std::to_string(k.id);
                throw BadInput("no study " + std::to_string(id) + " in " + store.path() +
                               (known.empty() ? " (it holds no studies)" : " (its studies: " + known + ")"));
            }
            StudyInfo si;
            si.row = *s;
            for (PointRow& p : store.points(id)) {
                PointInfo pi;
                pi.row = p;
                pi.study_id = id;
                pi.runs = store.point_runs(p.id);
                std::sort(pi.runs.begin(), pi.runs.end(), [](const RunRow& a, const RunRow& b) { return a.id < b.id; });
                for (const RunRow& r : pi.runs) rep.runs.emplace(r.id, r);
                try {
                    const json pj = json::parse(p.point_json);
                    if (pj.contains("estimator") && pj["estimator"].contains("tolerance") &&
                        pj["estimator"]["tolerance"].is_number())
                        pi.tolerance = pj["estimator"]["tolerance"].get<double>();
                } catch (const std::exception&) {
                }
                measure_C_f(pi);
                if (rep.point_index.count(p.id)) continue;  // cannot happen: a point has one study
                rep.point_index[p.id] = rep.points.size();
                si.points.push_back(rep.points.size());
                rep.points.push_back(std::move(pi));
            }
            rep.studies.push_back(std::move(si));
        }
    });

    // Points with the same parameters and seed share their runs: the one with the most
    // evidence stands for all of them in the fits.
    std::map<std::string, std::vector<std::size_t>> groups;
    for (std::size_t i = 0; i < rep.points.size(); ++i) {
        const PointRow& p = rep.points[i].row;
        char key[160];
        std::snprintf(key, sizeof key, "%a %a %a %a %llu", p.L, p.h, p.E_cb, p.s_cb,
                      static_cast<unsigned long long>(p.seed));
        groups[key].push_back(i);
    }
    auto better = [&](std::size_t a, std::size_t b) {  // a is better evidence than b
        const PointRow &x = rep.points[a].row, &y = rep.points[b].row;
        const int cx = x.status == "complete", cy = y.status == "complete";
        if (cx != cy) return cx > cy;
        const int bx = bracketed_interval(x), by = bracketed_interval(y);
        if (bx != by) return bx > by;
        if (x.runs != y.runs) return x.runs > y.runs;
        const double wx = finite(x.hi - x.lo) ? x.hi - x.lo : 1e300, wy = finite(y.hi - y.lo) ? y.hi - y.lo : 1e300;
        if (wx != wy) return wx < wy;
        return x.id < y.id;
    };
    std::vector<FitPoint> fp;
    for (auto& [key, idx] : groups) {
        std::size_t best = idx.front();
        for (std::size_t i : idx)
            if (better(i, best)) best = i;
        for (std::size_t i : idx)
            if (i != best) rep.points[i].same_as = rep.points[best].row.id;
        PointInfo& b = rep.points[best];
        if (b.row.status != "complete") continue;
        b.fitted = true;
    }
    for (const PointInfo& pi : rep.points) {
        if (!pi.fitted) continue;
        FitPoint f;
        f.id = pi.row.id;
        f.L = pi.row.L;
        f.h = pi.row.h;
        f.E_cb = pi.row.E_cb;
        f.s_cb = pi.row.s_cb;
        f.F_ex = pi.row.F_ex;
        f.lo = pi.row.lo;
        f.hi = pi.row.hi;
        f.C_f = pi.C_f;
        fp.push_back(f);
    }
    rep.fits = fit_all(fp, FitOptions{});
}

// ------------------------------------------------------------------ CSVs and specs

std::string points_csv(const Report& rep) {
    std::ostringstream o;
    o << "study_id,point_id,idx,L,h,E_cb,s_cb,N,seed,status,stop_reason,bracketed,F_ex,lo,hi,F_ex_L,F_ex_L_lo,"
         "F_ex_L_hi,w,w_rel,rel_half_width,tolerance,runs,undecided,cpu_s,C_f,C_f_runs,in_fits,same_as,message\n";
    for (const StudyInfo& s : rep.studies)
        for (std::size_t i : s.points) {
            const PointInfo& pi = rep.points[i];
            const PointRow& p = pi.row;
            o << s.row.id << ',' << p.id << ',' << p.idx << ',' << csvnum(p.L) << ',' << csvnum(p.h) << ','
              << csvnum(p.E_cb) << ',' << csvnum(p.s_cb) << ',' << p.N << ',' << p.seed << ',' << p.status << ','
              << csv_field(p.stop_reason) << ',' << (p.bracketed ? 1 : 0) << ',' << csvnum(p.F_ex) << ','
              << csvnum(p.lo) << ',' << csvnum(p.hi) << ',' << csvnum(p.F_ex * p.L) << ',' << csvnum(p.lo * p.L)
              << ',' << csvnum(p.hi * p.L) << ',' << csvnum(p.w) << ',' << csvnum(p.w_rel) << ','
              << csvnum(rel_half_width(p)) << ',' << csvnum(pi.tolerance) << ',' << p.runs << ',' << p.undecided
              << ',' << csvnum(p.cpu_s) << ',' << csvnum(pi.C_f) << ',' << pi.n_C_f << ',' << (pi.fitted ? 1 : 0)
              << ',' << (pi.same_as ? std::to_string(pi.same_as) : "") << ',' << csv_field(p.message) << '\n';
        }
    return o.str();
}

double run_C_f(const RunRow& r) {
    if (r.summary_json.empty()) return kNaN;
    try {
        const json s = json::parse(r.summary_json);
        if (s.is_object() && s.contains("C_f") && s["C_f"].is_number()) return s["C_f"].get<double>();
    } catch (const std::exception&) {
    }
    return kNaN;
}

std::string runs_csv(const Report& rep) {
    std::ostringstream o;
    o << "study_id,point_id,run_id,round,F,seed,status,outcome,stop_reason,t_decided,t_end,events,cpu_s,wall_s,"
         "attempts,failures,started_at,finished_at,C_f,engine_version,host,verdict\n";
    for (const StudyInfo& s : rep.studies)
        for (std::size_t i : s.points) {
            const PointInfo& pi = rep.points[i];
            for (const RunRow& r : pi.runs)
                o << s.row.id << ',' << pi.row.id << ',' << r.id << ',' << r.round << ',' << csvnum(r.F) << ','
                  << r.seed << ',' << r.status << ',' << r.outcome << ',' << csv_field(r.stop_reason) << ','
                  << (r.status == "done" ? csvnum(r.t_decided) : "") << ','
                  << (r.status == "done" ? csvnum(r.t_end) : "") << ',' << r.events << ',' << csvnum(r.cpu_s) << ','
                  << csvnum(r.wall_s) << ',' << r.attempts << ',' << r.failures << ','
                  << (r.started_at > 0 ? csvnum(r.started_at) : "") << ','
                  << (r.finished_at > 0 ? csvnum(r.finished_at) : "") << ',' << csvnum(run_C_f(r)) << ','
                  << csv_field(r.engine_version) << ',' << csv_field(r.host) << ',' << csv_field(r.verdict) << '\n';
        }
    return o.str();
}

// ------------------------------------------------------------------ plots

class Plots {
public:
    Plots(Report& rep, const Terminal& term) : rep_(rep), term_(term), dir_(rep.out + "/plots") {}

    // Writes a data file under plots/.
    void data(const std::string& name, const std::string& content) {
        write_file(dir_ + "/" + name, content);
        rep_.written.push_back("plots/" + name);
    }

    // Writes NAME.gp and runs it; true when NAME.png came out non-empty.
    bool draw(const std::string& name, const std::string& script) {
        write_file(dir_ + "/" + name + ".gp", script);
        rep_.written.push_back("plots/" + name + ".gp");
        const std::string png = dir_ + "/" + name + ".png";
        const int rc = run_gnuplot({name + ".gp"}, dir_, dir_ + "/gnuplot.log");
        if (exists(png)) rep_.written.push_back("plots/" + name + ".png");
        if (rc != 0 || file_size(png) <= 0) {
            rep_.plot_errors.push_back("gnuplot failed on plots/" + name + ".gp (exit " + std::to_string(rc) +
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
    Report& rep_;
    const Terminal& term_;
    std::string dir_;
};

// One PNG per section: F_ex L with its interval against the varied parameter, the fitted line.
struct SectionPlot {
    const Fit* fit = nullptr;
    std::string name;  // file stem; empty if not drawn
    bool drawn = false;
};

std::string fixed_text(const SectionInfo& s, bool gnuplot) {
    std::string o;
    for (const auto& [k, v] : s.fixed) o += (o.empty() ? "" : ", ") + (gnuplot ? gp_name(k) : k) + " = " + g(v, 6);
    return o;
}

SectionPlot draw_section(Plots& plots, const Report& rep, const Fit& f, const std::string& name) {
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
        dat << r.id << ' ' << datnum(r.x) << ' ' << datnum(p.F_ex * p.L) << ' ' << datnum(p.lo * p.L) << ' '
            << datnum(p.hi * p.L) << ' ' << datnum(p.F_ex) << ' ' << datnum(p.lo) << ' ' << datnum(p.hi) << ' '
            << datnum(p.L) << '\n';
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
    o << "set title " << gp_quote(std::string("Section ") + section_letter(s.varied) + ": F_{ex} L against " +
                                   gp_name(s.varied) + "   (" + fixed_text(s, true) + ")")
      << "\nset xlabel " << gp_quote(axis_label(s.varied)) << "\nset ylabel " << gp_quote("F_{ex} L  [m g d]")
      << "\nset key top left Left reverse box opaque samplen 2\nset xrange [" << datnum(xmin - pad) << ":"
      << datnum(xmax + pad) << "]\nset yrange [" << datnum(ylo - 0.08 * yspan) << ":" << datnum(yhi + 0.35 * yspan)
      << "]   # room at the top for the key\nset samples 200\n";
    std::string plot = "plot '" + name + ".dat' using 2:3:4:5 with yerrorbars pt 7 ps 1.4 lw 1.5 lc rgb '#1F77B4' "
                       "title 'measured F_{ex} L, 95% interval'";
    if (line) {
        o << "intercept = " << datnum(ic->value) << "\nslope = " << datnum(sl->value) << "\nf(x) = intercept + slope * x\n";
        std::string what = "fit: F_{ex} L = " + g(ic->value, 4) + (sl->value < 0 ? " - " : " + ") +
                           g(std::abs(sl->value), 4) + " " + gp_name(s.varied);
        if (f.dof == 0) what += "  (exact: no degree of freedom)";
        plot += ", \\\n     f(x) with lines lw 2 lc rgb '#D62728' title " + gp_quote(what);
    }
    if (s.varied == "L" && s.mean.identified) {
        o << "mean = " << datnum(s.mean.value) << '\n';
        plot += ", \\\n     mean with lines dt 2 lw 1.5 lc rgb '#555555' title " +
                gp_quote("weighted mean " + g(s.mean.value, 4));
    }
    o << plot << '\n';
    sp.drawn = plots.draw(name, o.str());
    return sp;
}

// Measured F_ex L against the master model's prediction (and the naive one's), the diagonal.
bool draw_collapse(Plots& plots, const Report& rep, const std::string& name) {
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
        dat << id << ' ' << datnum(p.F_ex * p.L) << ' ' << datnum(p.lo * p.L) << ' ' << datnum(p.hi * p.L) << ' '
            << datnum(mp) << ' ' << datnum(me) << ' ' << datnum(np) << ' ' << datnum(p.L) << ' ' << datnum(p.h) << ' '
            << datnum(p.E_cb) << ' ' << datnum(p.s_cb) << '\n';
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
      << "set key top left Left reverse box opaque samplen 2\nset size ratio -1\nset xrange [" << datnum(a) << ":" << datnum(b)
      << "]\nset yrange [" << datnum(a) << ":" << datnum(b) << "]\n";
    std::vector<std::string> parts;
    parts.push_back("x with lines dt 2 lw 1.5 lc rgb '#555555' title 'diagonal: measured = predicted'");
    if (n_naive)
        parts.push_back("'" + name + ".dat' using 7:2:3:4 with yerrorbars pt 6 ps 1.3 lw 1.2 lc rgb '#FF7F0E' " +
                        "title " + gp_quote("naive:  a E_{cb} + b h"));
    if (n_master)
        parts.push_back("'" + name + ".dat' using 5:2:3:4 with yerrorbars pt 7 ps 1.3 lw 1.5 lc rgb '#1F77B4' " +
                        "title " + gp_quote("master:  (1 + \u03C7 h / s_{cb}) \u00E3 E_{cb} + b\u0303 h"));
    o << "plot ";
    for (std::size_t i = 0; i < parts.size(); ++i) o << (i ? ", \\\n     " : "") << parts[i];
    o << '\n';
    return plots.draw(name, o.str());
}

struct EyPage {
    std::string name;
    std::vector<std::int64_t> point_ids;
    bool drawn = false;
};

// E_y(t) / N of every run at each point (flowing, arrested, undecided in three colours), up
// to nine points per PNG.
std::vector<EyPage> draw_ey(Plots& plots, Store& store, const Report& rep, std::vector<std::string>& notes) {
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
                    if (rr.status != "done") continue;
                    int k = rr.outcome == "flowing" ? 0 : rr.outcome == "arrested" ? 1 : 2;
                    const auto full = store.run(rr.id, true);
                    if (!full || full->series_json.empty()) {
                        ++missing_series;
                        continue;
                    }
                    json sj;
                    try {
                        sj = json::parse(full->series_json);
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
                        run << datnum(tv) << ' ' << datnum(e) << ' ' << rr.id << ' ' << datnum(rr.F) << '\n';
                        ++written;
                    }
                    if (!written) continue;
                    dat[k] << "# run " << rr.id << " F = " << datnum(rr.F) << " " << rr.outcome << "\n"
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
                panel.title = "point " + std::to_string(pi.row.id) + ":  L " + g(pi.row.L, 6) + ", h " +
                              g(pi.row.h, 6) + ", E_{cb} " + g(pi.row.E_cb, 6) + ", s_{cb} " + g(pi.row.s_cb, 6) +
                              "\nF_{ex} = " + value_in(pi.row.F_ex, pi.row.lo, pi.row.hi) + " " +
                              interval(pi.row.lo, pi.row.hi);
                panels.push_back(panel);
            }
    });
    if (missing_series)
        notes.push_back(std::to_string(missing_series) + " finished runs have no usable E_y series; they are missing "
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
          << gp_quote("E_y(t) / N of every run" +
                      (n_pages > 1 ? "  (page " + std::to_string(pg + 1) + " of " + std::to_string(n_pages) + ")"
                                   : std::string()))
          << " font ',12'\nset logscale y\nset format y '10^{%L}'\nset xlabel 't  [(d/g)^{1/2}]'\n"
          << "set ylabel 'E_y / N  [m g d]'\nset key top right Left reverse box opaque samplen 1.5 font ',9'\n";
        const std::string colours[3] = {plots.term().colour("#1F77B4", 0x50), plots.term().colour("#D62728", 0x50),
                                        plots.term().colour("#7F7F7F", 0x60)};
        for (std::size_t i = first; i < first + count; ++i) {
            const Panel& p = panels[i];
            page.point_ids.push_back(p.id);
            o << "set title " << gp_quote(p.title) << " font ',10'\nplot ";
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

// ------------------------------------------------------------------ the Markdown

std::string constant_row(const FitConstant& c) {
    if (!c.identified) return "| " + cell(c.name) + " | not identified | " + kDash + " | " + kDash + " |\n";
    std::string plain = finite(c.std_error_plain) ? g(c.std_error_plain, 2) : kDash;
    if (c.has_error)
        return "| " + cell(c.name) + " | " + pm(c.value, c.std_error) + " | " + interval(c.lo95, c.hi95) + " | " +
               plain + " |\n";
    return "| " + cell(c.name) + " | " + g(c.value, 5) + " (no error: no degree of freedom) | " + kDash + " | " + plain +
           " |\n";
}

const char* kConstantHeader =
    "| constant | value " "\xC2\xB1" " error | 95% interval | error from the stated intervals alone |\n"
    "|---|---|---|---|\n";

std::string fit_stats(const Fit& f) {
    std::ostringstream o;
    if (!f.solved) {
        o << "Not fitted (" << f.n_used << " points used).";
        return o.str();
    }
    o << f.n_used << " points, " << f.dof << (f.dof == 1 ? " degree" : " degrees") << " of freedom; ";
    if (f.dof > 0)
        o << "chi2/dof = " << g(f.chi2_red, 3) << " (p = " << g(f.p_fit, 2) << " if the stated intervals were exact; "
          << "errors scaled by sqrt(chi2/dof) = " << g(f.error_scale, 3) << ")";
    else
        o << "an exact fit through the points";
    o << "; R^2 = " << (f.r2_defined ? g(f.r2, 4) : std::string(kDash) + " (F_ex L has no spread)") << ".";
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

std::string md_point_row(const Report& rep, const PointInfo& pi) {
    const PointRow& p = pi.row;
    const double rh = rel_half_width(p);
    std::string tol = finite(rh) ? fixed(100 * rh, 1) + "%" : std::string(kDash);
    if (finite(pi.tolerance)) tol += " (" + g(100 * pi.tolerance, 3) + "%)";
    std::string status = p.status + (p.stop_reason.empty() ? "" : ": " + p.stop_reason);
    if (pi.same_as) {
        const auto it = rep.point_index.find(pi.same_as);
        const bool fitted = it != rep.point_index.end() && rep.points[it->second].fitted;
        status += (fitted ? "; the fits use point " : "; same runs as point ") + std::to_string(pi.same_as);
    }
    if (!p.message.empty() && p.status != "complete") status += " (" + p.message + ")";
    std::ostringstream o;
    o << "| " << p.id << " | " << g(p.L, 6) << " | " << g(p.h, 6) << " | " << g(p.E_cb, 6) << " | " << g(p.s_cb, 6)
      << " | " << p.N << " | " << value_in(p.F_ex, p.lo, p.hi) << " | " << interval(p.lo, p.hi) << " | "
      << value_in(p.F_ex * p.L, p.lo * p.L, p.hi * p.L) << " | " << interval(p.lo * p.L, p.hi * p.L) << " | " << tol
      << " | " << g(p.w, 3) << " | " << p.runs << " | " << p.undecided << " | " << fixed(p.cpu_s, 1) << " | "
      << cell(status) << " |\n";
    return o.str();
}

std::string model_name(const Fit& f) {
    if (!f.section.varied.empty())
        return std::string("section ") + section_letter(f.section.varied) + " (" + f.section.varied + " varied, " +
               fixed_text(f.section, false) + ")";
    return f.model + " model";
}

std::vector<std::string> make_notes(const Report& rep) {
    std::vector<std::string> notes;
    const FitReport& fr = rep.fits;
    // Studies that are not finished.
    for (const StudyInfo& s : rep.studies)
        if (s.row.status != "complete") {
            int done = 0;
            for (std::size_t i : s.points) done += rep.points[i].row.status == "complete";
            notes.push_back("Study " + std::to_string(s.row.id) + " (" + s.row.name + ") is " + s.row.status + ": " +
                            std::to_string(done) + " of " + std::to_string(s.points.size()) +
                            " points complete. This report is a snapshot; the fits use the complete points only." +
                            (s.row.message.empty() ? "" : " Message: " + s.row.message));
        }
    // Sections of L.
    for (const Fit& f : fr.fits) {
        if (f.section.varied != "L") continue;
        const SectionInfo& s = f.section;
        const FitConstant* sl = f.constant("slope");
        if (s.slope_tested && !s.slope_consistent_with_zero && sl)
            notes.push_back("F_ex L is NOT constant in L at this precision (" + fixed_text(s, false) + "): slope = " +
                            pm(sl->value, sl->std_error) + " per unit L, 95% interval " + interval(sl->lo95, sl->hi95) +
                            " (p = " + g(s.slope_p, 2) + " for slope 0), over L = " + g(s.x_min, 4) + " to " +
                            g(s.x_max, 4) + ". The theory says F_ex L does not depend on L.");
        else if (!s.slope_tested)
            notes.push_back("Section L (" + fixed_text(s, false) + "): " + s.slope_verdict +
                            "; whether F_ex L depends on L is not tested.");
    }
    // The models.
    const Consistency& c = fr.consistency;
    auto without = [](std::string v, const std::string& prefix) {
        return v.compare(0, prefix.size(), prefix) == 0 ? v.substr(prefix.size()) : v;
    };
    if (c.compared && c.naive_rejected)
        notes.push_back("The naive model F_ex L = a E_cb + b h is rejected: " +
                        without(c.verdict, "naive model rejected: ") + ".");
    else if (c.compared)
        notes.push_back("The naive model is NOT rejected (the theory expects sections (b) and (c) to need chi): " +
                        without(c.verdict, "naive model adequate: ") + ".");
    const Fit* master = fr.find("master");
    if (master && master->solved && master->dof > 0 && finite(master->p_fit) && master->p_fit < 1e-3)
        notes.push_back("The master model does not fit the stated intervals: chi2/dof = " + g(master->chi2_red, 3) +
                        " (p = " + g(master->p_fit, 2) + "); its errors are widened by a factor " +
                        g(master->error_scale, 3) + ".");
    if (master && master->solved && master->dof > 0)
        for (const FitResidual& r : master->residuals)
            if (finite(r.normalized) && std::abs(r.normalized) > 3) {
                auto it = rep.point_index.find(r.id);
                notes.push_back("Point " + std::to_string(r.id) +
                                (it != rep.point_index.end() ? " (" + point_params(rep.points[it->second].row) + ")"
                                                             : std::string()) +
                                " lies off the master collapse by " + g(r.normalized, 2) + " sigma (F_ex L = " +
                                g(r.y, 4) + ", predicted " + g(r.prediction, 4) + ").");
            }
    const Interpretation& in = fr.interpretation;
    if (in.C_f_measured.has_error && finite(in.C_f) &&
        (in.C_f < in.C_f_measured.lo95 || in.C_f > in.C_f_measured.hi95))
        notes.push_back("The measured flow-profile shape C_f = " +
                        pm(in.C_f_measured.value, in.C_f_measured.std_error) + " (95% interval " +
                        interval(in.C_f_measured.lo95, in.C_f_measured.hi95) + ") differs from the stated C_f = " +
                        g(in.C_f, 3) + " used for nu and C_U dh; both are given below.");
    // Fits without a degree of freedom.
    for (const Fit& f : fr.fits)
        if (f.solved && f.dof == 0)
            notes.push_back("The " + model_name(f) + " fit is exact (" + std::to_string(f.n_used) + " points for " +
                            std::to_string(f.rank) + " constants): its constants have no errors.");
    // Points.
    std::set<std::int64_t> said;
    for (const PointInfo& pi : rep.points) {
        const PointRow& p = pi.row;
        const std::string who = "Point " + std::to_string(p.id) + " (" + point_params(p) + ")";
        if (pi.same_as) {
            if (p.status == "failed" || p.status == "canceled" || (p.status == "complete" && !bracketed_interval(p)))
                notes.push_back(who + " of study " + std::to_string(pi.study_id) + " " +
                                (p.status == "complete" ? std::string("is unbracketed") : p.status) +
                                "; the same point (same seed, same runs) as point " + std::to_string(pi.same_as) +
                                " stands for it in the fits.");
            continue;
        }
        if (p.status == "failed" || p.status == "canceled")
            notes.push_back(who + " " + p.status + (p.message.empty() ? "" : ": " + p.message) + ".");
        else if (p.status != "complete")
            continue;  // said with its study
        else if (!bracketed_interval(p))
            notes.push_back(who + " is unbracketed (" + (finite(p.lo) ? "F_ex > " + g(p.lo, 4) : "no bound") +
                            ", stop: " + p.stop_reason + "): only a bound, left out of the fits.");
        else if (finite(pi.tolerance) && rel_half_width(p) > pi.tolerance)
            notes.push_back(who + ": the 95% interval's half-width is " + fixed(100 * rel_half_width(p), 1) +
                            "% of F_ex, wider than the requested tolerance " + g(100 * pi.tolerance, 3) +
                            "% (stopped: " + p.stop_reason + ").");
        if (p.runs >= 4 && p.undecided * 3 > p.runs)
            notes.push_back(who + ": " + std::to_string(p.undecided) + " of " + std::to_string(p.runs) +
                            " runs undecided at t_max (they carry no information on F_ex).");
    }
    int failed_runs = 0;
    for (const auto& [id, r] : rep.runs) failed_runs += r.status == "failed";
    if (failed_runs) notes.push_back(std::to_string(failed_runs) + " runs failed (see runs.csv, status failed).");
    for (const std::string& e : rep.plot_errors) notes.push_back("Plot error: " + e + ".");
    return notes;
}

std::string md_image(const std::string& alt, const std::string& file) { return "![" + alt + "](plots/" + file + ")\n\n"; }

std::string make_markdown(Report& rep, const std::vector<SectionPlot>& sections, bool collapse_drawn,
                          const std::vector<EyPage>& ey, const std::vector<std::string>& extra_notes) {
    std::ostringstream md;
    std::string names;
    for (const StudyInfo& s : rep.studies)
        names += (names.empty() ? "" : ", ") + std::to_string(s.row.id) + " " + s.row.name;
    md << "# wetsweep report: " << names << "\n\n";
    md << "- Generated: " << rep.generated_at << " by wetsweep " << WETSWEEP_VERSION << "\n";
    md << "- Database: `" << rep.db_abs << "` (read-only, one consistent snapshot)\n";
    md << "- Command: `" << rep.command << "`\n";
    std::set<std::string> engines;
    for (const auto& [id, r] : rep.runs)
        if (!r.engine_version.empty()) engines.insert(r.engine_version);
    if (!engines.empty()) {
        std::string e;
        for (const std::string& v : engines) e += (e.empty() ? "" : ", ") + v;
        md << "- Engine version of the runs: " << e << "\n";
    }
    md << "- Units: lengths in particle diameters d, forces in m g, energies in m g d, time in (d/g)^1/2.\n\n";

    // ---- studies
    md << "## Studies\n\n| id | name | status | points complete / total | submitted | finished | message |\n"
          "|---:|---|---|---|---|---|---|\n";
    for (const StudyInfo& s : rep.studies) {
        int done = 0;
        for (std::size_t i : s.points) done += rep.points[i].row.status == "complete";
        md << "| " << s.row.id << " | " << cell(s.row.name) << " | " << s.row.status << " | " << done << " / "
           << s.points.size() << " | " << utc_time(s.row.created_at) << " | " << utc_time(s.row.finished_at) << " | "
           << cell(s.row.message) << " |\n";
    }
    md << "\n";
    for (const StudyInfo& s : rep.studies) {
        md << "<details><summary>Spec of study " << s.row.id << " (" << cell(s.row.name)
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

    // ---- summary
    int distinct = 0, fitted = 0;
    for (const PointInfo& pi : rep.points) {
        distinct += pi.same_as == 0;
        fitted += pi.fitted;
    }
    double cpu = 0, first_start = 0, last_end = 0, point_cpu = 0;
    int done = 0, undecided = 0, failed = 0, other = 0, flowing = 0, arrested = 0;
    for (const auto& [id, r] : rep.runs) {
        cpu += r.cpu_s;
        if (r.status == "done") {
            ++done;
            undecided += r.outcome == "undecided";
            flowing += r.outcome == "flowing";
            arrested += r.outcome == "arrested";
        } else if (r.status == "failed") {
            ++failed;
        } else {
            ++other;
        }
        if (r.started_at > 0) first_start = first_start > 0 ? std::min(first_start, r.started_at) : r.started_at;
        if (r.finished_at > 0) last_end = std::max(last_end, r.finished_at);
    }
    for (const PointInfo& pi : rep.points) point_cpu += pi.row.cpu_s;
    md << "## Summary\n\n";
    md << "- Points: " << rep.points.size() << " in the studies";
    if (distinct < static_cast<int>(rep.points.size()))
        md << ", " << distinct
           << " distinct (a point repeated by another study with the same seed shares its runs and enters the fits "
              "once)";
    md << "; " << fitted << " complete and given to the fits, " << rep.fits.points_used
       << " used by the naive and master models.\n";
    md << "- Runs: " << rep.runs.size() << " distinct runs: " << done << " done (" << flowing << " flowing, "
       << arrested << " arrested, " << undecided << " undecided), " << failed << " failed"
       << (other ? ", " + std::to_string(other) + " queued, running or canceled" : std::string()) << ".\n";
    md << "- CPU time: " << duration(cpu) << " over the distinct runs (a run shared by points or studies counted once";
    if (point_cpu > cpu * (1 + 1e-9) + 1e-9) md << "; the points' own totals add up to " << duration(point_cpu);
    md << ").\n";
    if (first_start > 0) {
        md << "- Wall time: first run started " << utc_time(first_start) << ", last run finished "
           << (last_end > 0 ? utc_time(last_end) : std::string("(none yet)"));
        if (last_end >= first_start) md << " (span " << duration(last_end - first_start) << ")";
        md << ".\n\n";
    } else {
        md << "- Wall time: no run has started yet.\n\n";
    }

    // ---- notes
    std::vector<std::string> notes = make_notes(rep);
    notes.insert(notes.end(), extra_notes.begin(), extra_notes.end());
    md << "## Notes\n\n";
    if (notes.empty()) md << "Nothing unexpected: every section behaves as the theory says at this precision.\n\n";
    for (const std::string& n : notes) md << "- " << n << "\n";
    if (!notes.empty()) md << "\n";

    // ---- points
    md << "## Points\n\nF_ex with its 95% interval (the estimator's credible interval), F_ex L with [lo L, hi L], "
          "w the width of the step P(flow | F) in units of F, half-width = (hi - lo) / 2 against the requested "
          "tolerance. All in points.csv.\n\n";
    for (const StudyInfo& s : rep.studies) {
        md << "### Study " << s.row.id << ": " << s.row.name << "\n\n" << md_point_table_header();
        for (std::size_t i : s.points) md << md_point_row(rep, rep.points[i]);
        md << "\n";
    }

    // ---- constants
    const FitReport& fr = rep.fits;
    md << "## Fitted constants\n\nWeighted least squares on y = F_ex L with sigma = (hi - lo) L / (2 x 1.96); "
          "the error is the covariance error scaled by sqrt(chi2/dof), the 95% interval uses Student's t at the "
          "fit's degrees of freedom (orchestrator/fits.hpp). "
       << fr.points_used << " of " << fr.points_given << " points used.\n\n";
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
           << "| " << g(c.chi2_red_naive, 3) << " | " << g(c.chi2_red_master, 3) << " | "
           << (c.F == std::numeric_limits<double>::infinity() ? std::string(kInfinity) : g(c.F, 3)) << " | "
           << g(c.p_F, 2) << " | " << g(c.delta_chi2, 3) << " | " << g(c.p_delta_chi2, 2) << " | "
           << g(c.p_fit_naive, 2) << " | " << g(c.p_fit_master, 2) << " |\n\n";
    }
    const Interpretation& in = fr.interpretation;
    md << "### Interpretation\n\na = 4 nu / C_f and b = 2 C_U dh / C_f, read off the master model's a~ and b~ "
          "(engine/MODEL.md).\n\n";
    if (in.available) {
        md << kConstantHeader;
        FitConstant nu = in.nu, cu = in.CU_dh;
        nu.name = "nu (stated C_f = " + g(in.C_f, 3) + ")";
        cu.name = "C_U dh (stated C_f = " + g(in.C_f, 3) + ")";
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

    // ---- collapse
    md << "## Collapse\n\n";
    if (collapse_drawn)
        md << md_image("measured F_ex L against the predictions of the master and naive models", "collapse.png")
           << "Measured F_ex L (95% interval) against each model's fitted prediction; on the diagonal when the model "
              "holds. Data: plots/collapse.dat.\n\n";
    else
        md << "No collapse plot: neither model predicts any point (see the models' messages above).\n\n";

    // ---- sections
    md << "## Sections\n\n";
    if (sections.empty())
        md << "No section: no two complete points differ in exactly one parameter (the others held fixed).\n\n";
    for (const SectionPlot& sp : sections) {
        const Fit& f = *sp.fit;
        const SectionInfo& s = f.section;
        md << "### Section " << section_letter(s.varied) << ": " << s.varied << " varied (" << fixed_text(s, false)
           << ")\n\n";
        if (!sp.name.empty() && sp.drawn) md << md_image("F_ex L against " + s.varied, sp.name + ".png");
        md << section_theory(s.varied) << ". " << s.varied << " from " << g(s.x_min, 4) << " to " << g(s.x_max, 4)
           << ".\n\n";
        write_fit(md, f);
        if (s.varied == "L") {
            md << "Weighted mean of F_ex L: "
               << (s.mean.identified
                       ? pm(s.mean.value, s.mean.has_error ? s.mean.std_error : s.mean.std_error_plain) +
                             (s.mean.has_error ? ", 95% interval " + interval(s.mean.lo95, s.mean.hi95)
                                               : std::string(" (error from the stated intervals alone)"))
                       : std::string(kDash))
               << ". " << s.slope_verdict << ".\n\n";
        }
    }

    // ---- runs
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
                if (r.status == "done") ++n[r.outcome == "flowing" ? 0 : r.outcome == "arrested" ? 1 : 2];
            md << "<details><summary>Study " << s.row.id << ", " << cell(point_name(pi.row)) << ": " << pi.runs.size()
               << " runs (" << n[0] << " flowing, " << n[1] << " arrested, " << n[2] << " undecided)</summary>\n\n";
            std::vector<const RunRow*> rs;
            for (const RunRow& r : pi.runs) rs.push_back(&r);
            std::sort(rs.begin(), rs.end(), [](const RunRow* a, const RunRow* b) {
                return a->F != b->F ? a->F < b->F : a->id < b->id;
            });
            if (!rs.empty()) {
                md << "| run | F | outcome | t_end | t_decided | CPU s | round |\n|---:|---:|---|---:|---:|---:|---:|\n";
                for (const RunRow* r : rs) {
                    const bool d = r->status == "done";
                    md << "| " << r->id << " | " << g(r->F, 5) << " | "
                       << (d ? r->outcome : r->status + (r->stop_reason.empty() ? "" : ": " + cell(r->stop_reason)))
                       << " | " << (d ? g(r->t_end, 4) : kDash) << " | "
                       << (d && r->outcome != "undecided" ? g(r->t_decided, 4) : kDash) << " | " << fixed(r->cpu_s, 1)
                       << " | " << r->round << " |\n";
                }
                md << "\n";
            }
            md << "</details>\n\n";
        }
    }

    // ---- files
    md << "## Files\n\n- `report.md` this report\n- `points.csv` one row per point (in_fits: given to the fits; "
          "same_as: the point standing for it)\n- `runs.csv` one row per (point, run)\n- `fits.json` the fit report "
          "(as GET /api/studies/{id}/fit)\n";
    for (const StudyInfo& s : rep.studies) md << "- `spec-" << s.row.id << ".json` the spec of study " << s.row.id << "\n";
    md << "- `plots/` the PNGs with their gnuplot scripts and data: `cd plots && gnuplot NAME.gp` redraws NAME.png\n"
          "- `report-files.txt` the files written (removed and rewritten by the next report into this directory)\n";
    return md.str();
}

// ------------------------------------------------------------------ the command

int make_report(const ReportArgs& args, const std::string& command) {
    struct stat sb {};
    if (::stat(args.db.c_str(), &sb) != 0) throw BadInput("database " + args.db + " does not exist");
    std::unique_ptr<Store> store;
    try {
        store = std::make_unique<Store>(args.db, true);
    } catch (const StoreError& e) {
        throw BadInput(e.what());
    }
    Report rep;
    rep.db_abs = absolute_path(args.db);
    rep.out = args.out;
    while (rep.out.size() > 1 && rep.out.back() == '/') rep.out.pop_back();
    rep.command = command;
    rep.generated_at = utc_time(static_cast<double>(std::time(nullptr)));
    load(*store, args, rep);

    if (exists(rep.out) && !is_dir(rep.out)) throw BadInput("--out " + rep.out + " exists and is not a directory");
    const Terminal term = find_terminal();  // before anything is written

    make_dirs(rep.out + "/plots");
    remove_previous_report(rep.out);
    ::unlink((rep.out + "/plots/gnuplot.log").c_str());

    for (const StudyInfo& s : rep.studies) {
        std::string spec = s.row.spec_json;
        write_file(rep.out + "/spec-" + std::to_string(s.row.id) + ".json",
                   spec + (spec.empty() || spec.back() != '\n' ? "\n" : ""));
        rep.written.push_back("spec-" + std::to_string(s.row.id) + ".json");
    }
    write_file(rep.out + "/points.csv", points_csv(rep));
    rep.written.push_back("points.csv");
    write_file(rep.out + "/runs.csv", runs_csv(rep));
    rep.written.push_back("runs.csv");
    write_file(rep.out + "/fits.json", fit_report_json(rep.fits).dump(1) + "\n");
    rep.written.push_back("fits.json");

    Plots plots(rep, term);
    std::vector<SectionPlot> sections;
    std::map<std::string, int> per_axis;
    for (const Fit& f : rep.fits.fits) {
        if (f.section.varied.empty()) continue;
        const std::string name = "section-" + f.section.varied + "-" + std::to_string(++per_axis[f.section.varied]);
        sections.push_back(draw_section(plots, rep, f, name));
    }
    const bool collapse = draw_collapse(plots, rep, "collapse");
    std::vector<std::string> extra_notes;
    const std::vector<EyPage> ey = draw_ey(plots, *store, rep, extra_notes);
    if (exists(rep.out + "/plots/gnuplot.log")) rep.written.push_back("plots/gnuplot.log");

    write_file(rep.out + "/report.md", make_markdown(rep, sections, collapse, ey, extra_notes));
    rep.written.push_back("report.md");
    std::string manifest = "# Files written by `" + rep.command + "` at " + rep.generated_at +
                           "; the next report into this directory removes them first.\n";
    for (const std::string& w : rep.written) manifest += w + "\n";
    manifest += "report-files.txt\n";
    write_file(rep.out + "/report-files.txt", manifest);

    int pngs = 0;
    for (const std::string& w : rep.written) pngs += w.size() > 4 && w.compare(w.size() - 4, 4, ".png") == 0;
    std::printf("%s\n", json{{"report", rep.out + "/report.md"},
                             {"studies", args.ids},
                             {"points", rep.points.size()},
                             {"runs", rep.runs.size()},
                             {"plots", pngs},
                             {"plot_errors", rep.plot_errors}}
                            .dump()
                            .c_str());
    for (const std::string& e : rep.plot_errors) std::fprintf(stderr, "error: %s\n", e.c_str());
    return rep.plot_errors.empty() ? 0 : 1;
}

}  // namespace

int report_command(int argc, char** argv) {
    try {
        const ReportArgs args = parse_args(argc, argv);
        if (args.help) {
            std::fputs(command_usage("report"), stdout);
            return 0;
        }
        std::string command = "wetsweep";
        for (int i = 0; i < argc; ++i) command += " " + shell_quote(argv[i]);
        return make_report(args, command);
    } catch (const BadInput& e) {
        return usage_error("report", e.what());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
}

}  // namespace wetsweep::app
