// `wetsweep report ID... --out DIR [--db PATH]`: a self-contained report of finished (or
// running) studies for a referee who checks a paper's figures against the store.
//
// DIR/report.md      the report (Markdown): studies and specs, notes on what is surprising,
//                    the table of points, the fitted constants, the collapse, the sections, the
//                    CPU time, the runs of every point
// DIR/points.csv     one row per point of the studies (the data behind the tables and fits)
// DIR/runs.csv       one row per (point, run) link, with the run's outcome and times
// DIR/fits.json      the fit report (orchestrator/measure/fit_json.hpp), the same as GET /api/fit?studies=ID,...
// DIR/spec-ID.json   each study's spec as submitted
// DIR/plots/         the PNGs and, beside each, the gnuplot script (NAME.gp) and the data files
//                    it reads; `cd DIR/plots && gnuplot NAME.gp` redraws NAME.png
// DIR/report-files.txt  every file written; a later report into the same DIR removes those
//                    (and only those) before writing its own, so no user file is touched.
//
// The pieces: report_model (what is read and which points are fitted: the API's rule,
// orchestrator/views/fit_points.hpp), report_views (notes, totals, names), and the renderers
// report_markdown, report_plots (gnuplot) and report_csv (orchestrator/views/csv.hpp's dialect).
// A run shared by points or studies counts once in the CPU time; each point's measured C_f is
// the mean over its (at most 4) flowing runs nearest F_ex.
//
// The studies, points and runs are read in one read transaction, so the tables and fits of a
// store the daemon is filling are a consistent snapshot (the runs' E_y series are read after
// it, for the plots). Nothing is written when the arguments, the database or a study id are
// wrong (exit 2) or when gnuplot is missing (exit 1).
#include <limits.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "app/report/report_csv.hpp"
#include "app/report/report_files.hpp"
#include "app/report/report_format.hpp"
#include "app/report/report_markdown.hpp"
#include "app/report/report_model.hpp"
#include "app/report/report_plots.hpp"
#include "app/study_id.hpp"
#include "app/usage.hpp"
#include "orchestrator/util/text.hpp"
#include "orchestrator/store/store.hpp"
#include "orchestrator/measure/fit_json.hpp"

namespace wetsweep::app {

namespace {

using nlohmann::json;
using namespace report;

using BadInput = ReportInputError;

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

std::string absolute_path(const std::string& p) {
    char buf[PATH_MAX];
    if (::realpath(p.c_str(), buf)) return buf;
    return p;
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
    ReportOutput out;
    out.db_abs = absolute_path(args.db);
    out.out = args.out;
    while (out.out.size() > 1 && out.out.back() == '/') out.out.pop_back();
    out.command = command;
    out.generated_at = utc_time(static_cast<double>(std::time(nullptr)));
    const ReportData rep = load_report(*store, args.ids);

    if (path_exists(out.out) && !is_dir(out.out)) throw BadInput("--out " + out.out + " exists and is not a directory");
    const Terminal term = find_terminal();  // before anything is written

    make_dirs(out.out + "/plots");
    remove_previous_report(out.out);
    ::unlink((out.out + "/plots/gnuplot.log").c_str());

    auto write = [&](const std::string& name, const std::string& content) {
        write_file(out.out + "/" + name, content);
        out.written.push_back(name);
    };
    for (const StudyInfo& s : rep.studies) {
        const std::string& spec = s.row.spec_json;
        write("spec-" + std::to_string(s.row.id) + ".json", spec + (spec.empty() || spec.back() != '\n' ? "\n" : ""));
    }
    write("points.csv", points_csv(rep));
    write("runs.csv", runs_csv(rep));
    write("fits.json", fit_report_json(rep.fits).dump(1) + "\n");

    const PlotSet plots = draw_plots(*store, rep, out, term);
    {
        const std::string log = out.out + "/plots/gnuplot.log";
        struct stat st {};
        if (::stat(log.c_str(), &st) == 0) {
            if (st.st_size == 0) ::unlink(log.c_str());  // gnuplot said nothing: no empty file in a report
            else out.written.push_back("plots/gnuplot.log");
        }
    }

    write("report.md", make_markdown(rep, out, plots));
    std::string manifest = "# Files written by `" + out.command + "` at " + out.generated_at +
                           "; the next report into this directory removes them first.\n";
    for (const std::string& w : out.written) manifest += w + "\n";
    manifest += "report-files.txt\n";
    write_file(out.out + "/report-files.txt", manifest);

    int pngs = 0;
    for (const std::string& w : out.written) pngs += w.size() > 4 && w.compare(w.size() - 4, 4, ".png") == 0;
    std::printf("%s\n", json{{"report", out.out + "/report.md"},
                             {"studies", args.ids},
                             {"points", rep.points.size()},
                             {"runs", rep.runs.size()},
                             {"plots", pngs},
                             {"plot_errors", out.plot_errors}}
                            .dump()
                            .c_str());
    for (const std::string& e : out.plot_errors) std::fprintf(stderr, "error: %s\n", e.c_str());
    return out.plot_errors.empty() ? 0 : 1;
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
