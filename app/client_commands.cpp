// Terminal clients of the store: submit, status, cancel, priority, export, import. They open the database
// directly (the daemon picks a new study up at its next pass), so they work whether or not
// the daemon is running; reads never block it (WAL).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <signal.h>
#include <unistd.h>

#include "app/commands.hpp"
#include "app/study_id.hpp"
#include "app/usage.hpp"
#include "orchestrator/daemon/retention.hpp"
#include "orchestrator/store/archive.hpp"
#include "orchestrator/util/files.hpp"
#include "orchestrator/spec/spec.hpp"
#include "orchestrator/store/store.hpp"
#include "orchestrator/views/ceiling_view.hpp"
#include "orchestrator/views/json_views.hpp"

namespace wetsweep::app {

using nlohmann::json;

namespace {
struct ClientArgs {
    std::string db = "wetsweep.db";
    std::vector<std::string> positional;
    bool json_out = false, csv = false, if_absent = false, watch = false;
    double interval_s = 2;  // status --watch
    std::string kind = "points";
    std::string archive;             // export --archive FILE
    std::vector<std::string> after;  // export --archive FILE --after BASE (repeatable)
    std::string checkpoints_from;    // import --checkpoints-from DIR
    SpecLimits limits;
};

// Parses the clients' options, of which the command takes those in `takes`; throws UsageError
// naming the problem.
ClientArgs parse_client(int argc, char** argv, std::initializer_list<std::string> takes) {
    ClientArgs c;
    for (int a = 1; a < argc; ++a) {
        const std::string arg = argv[a];
        if (!arg.empty() && arg[0] == '-' && std::find(takes.begin(), takes.end(), arg) == takes.end())
            throw UsageError("unknown option " + arg);
        if (arg == "--db") {
            if (a + 1 >= argc) throw UsageError("--db needs a value");
            c.db = argv[++a];
        } else if (arg == "--max-points") {
            if (a + 1 >= argc) throw UsageError("--max-points needs a value");
            const std::string v = argv[++a];
            std::size_t used = 0;
            long n = 0;
            try {
                n = std::stol(v, &used);
            } catch (const std::exception&) {
                used = 0;
            }
            if (used != v.size() || n < 1 || n > 1000000)
                throw UsageError("--max-points must be an integer in [1, 1000000], got '" + v + "'");
            c.limits.max_points = static_cast<std::size_t>(n);
        } else if (arg == "--archive") {
            if (a + 1 >= argc) throw UsageError("--archive needs a file name");
            c.archive = argv[++a];
        } else if (arg == "--checkpoints-from") {
            if (a + 1 >= argc) throw UsageError("--checkpoints-from needs a directory");
            c.checkpoints_from = argv[++a];
        } else if (arg == "--after") {
            if (a + 1 >= argc) throw UsageError("--after needs the file name of an archive");
            c.after.push_back(argv[++a]);
        } else if (arg == "--interval") {
            if (a + 1 >= argc) throw UsageError("--interval needs a number of seconds");
            const std::string v = argv[++a];
            std::size_t used = 0;
            double x = 0;
            try {
                x = std::stod(v, &used);
            } catch (const std::exception&) {
                used = 0;
            }
            if (used != v.size() || !(x >= 0.1) || x > 86400)
                throw UsageError("--interval must be a number of seconds in [0.1, 86400], got '" + v + "'");
            c.interval_s = x;
        } else if (arg == "--watch") c.watch = true;
        else if (arg == "--json") c.json_out = true;
        else if (arg == "--csv") c.csv = true;
        else if (arg == "--runs") c.kind = "runs";
        else if (arg == "--points") c.kind = "points";
        else if (arg == "--if-absent") c.if_absent = true;
        else c.positional.push_back(arg);
    }
    return c;
}

std::string num(double x, int prec = 6) {
    if (!std::isfinite(x)) return "";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", prec, x);
    return buf;
}

// Runs a client's body: bad usage (UsageError) is exit code 2 with the command's usage, other
// bad input (std::invalid_argument) 2, any other failure (a refused database, an unknown study)
// 1, each with one line on stderr.
template <class Body>
int guarded(const char* cmd, Body body) {
    try {
        return body();
    } catch (const UsageError& e) {
        return usage_error(cmd, e.what());
    } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
}
}  // namespace

int submit_command(int argc, char** argv) {
    return guarded("submit", [&] {
        const ClientArgs c = parse_client(argc, argv, {"--db", "--max-points", "--if-absent"});
        if (c.positional.size() != 1)
            throw UsageError(c.positional.empty() ? "no SPEC.json given" : "one SPEC.json at a time");
        std::ifstream in(c.positional[0], std::ios::binary);
        if (!in) throw std::invalid_argument("cannot read spec file " + c.positional[0]);
        std::stringstream ss;
        ss << in.rdbuf();
        const SpecParse sp = parse_spec_text(ss.str(), c.limits);
        if (!sp.errors.empty()) {
            for (const auto& e : sp.errors)
                std::fprintf(stderr, "error: spec field '%s': %s\n", e.field.c_str(), e.reason.c_str());
            return 2;
        }
        Store store(c.db);
        // The check and the insert in one write transaction: two `--if-absent` at once submit once.
        std::optional<StudyRow> found;
        std::int64_t id = 0;
        store.transaction([&] {
            if (c.if_absent) found = store.study_named(sp.spec.name);
            if (!found) id = store.insert_study(sp.spec, ss.str());
        });
        if (found) {
            std::fprintf(stderr, "submit: study '%s' is already stored as study %lld (%s, %d/%d points); nothing submitted\n",
                         found->name.c_str(), static_cast<long long>(found->id), to_string(found->status),
                         found->progress.points_done, found->progress.points_total);
            std::printf("%s\n", json{{"id", found->id}, {"name", found->name}, {"points", found->progress.points_total},
                                     {"status", to_string(found->status)}, {"submitted", false}}.dump().c_str());
            return 0;
        }
        std::printf("%s\n", json{{"id", id}, {"name", sp.spec.name}, {"points", sp.spec.points.size()},
                                 {"status", "queued"}, {"submitted", true}}.dump().c_str());
        return 0;
    });
}

namespace {
volatile sig_atomic_t g_watch_stop = 0;
void on_watch_signal(int) { g_watch_stop = 1; }

std::string duration_text(double s) {
    char buf[64];
    if (s < 90) std::snprintf(buf, sizeof buf, "%.0f s", s);
    else if (s < 5400) std::snprintf(buf, sizeof buf, "%.0f min", s / 60);
    else if (s < 172800) std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
    else std::snprintf(buf, sizeof buf, "%.1f d", s / 86400);
    return buf;
}

// One line of progress over some studies: points, runs finished of those expected, CPU to go.
std::string progress_line(const std::vector<StudyRow>& studies, const std::string& what) {
    int pts = 0, pts_done = 0, runs_done = 0, running = 0, queued = 0, to_go = 0;
    bool known = true;
    double cpu = 0, remaining = 0;
    for (const StudyRow& s : studies) {
        const Progress& p = s.progress;
        pts += p.points_total;
        pts_done += p.points_done;
        runs_done += p.runs_done + p.runs_failed;
        running += p.runs_running;
        queued += p.runs_queued;
        cpu += p.cpu_s;
        if (p.runs_to_go < 0 || p.remaining_s < 0) known = false;
        else to_go += p.runs_to_go, remaining += p.remaining_s;
    }
    char buf[512];
    const std::string runs = known ? std::to_string(runs_done) + "/~" + std::to_string(runs_done + to_go) + " runs"
                                   : std::to_string(runs_done) + " runs";
    const std::string rest = known ? "~" + std::to_string(to_go) + " runs, " + duration_text(remaining) + " CPU to go"
                                   : "no estimate yet";
    std::snprintf(buf, sizeof buf, "%s: %d/%d points, %s (%d running, %d queued), %s CPU; %s", what.c_str(), pts_done,
                  pts, runs.c_str(), running, queued, duration_text(cpu).c_str(), rest.c_str());
    return buf;
}


// status --watch: the line again every interval, in place on a terminal, until the studies are
// finished or Ctrl-C.
int watch_status(const ClientArgs& c) {
    struct sigaction sa {};
    sa.sa_handler = on_watch_signal;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    const bool tty = isatty(STDOUT_FILENO) != 0;
    Store store(c.db, true);
    const std::int64_t id = c.positional.empty() ? 0 : parse_study_id(c.positional[0]);
    std::size_t last_len = 0;
    for (;;) {
        std::vector<StudyRow> shown;
        std::string what;
        if (id > 0) {
            auto s = store.study(id);
            if (!s) throw std::runtime_error("no study " + std::to_string(id));
            what = "study " + std::to_string(id) + " " + s->name + " (" + to_string(s->status) + ")";
            shown.push_back(*s);
        } else {
            for (StudyRow& s : store.studies())
                if (!is_terminal(s.status)) shown.push_back(std::move(s));
            what = std::to_string(shown.size()) + (shown.size() == 1 ? " active study" : " active studies");
        }
        const std::string line = progress_line(shown, what);
        if (tty) {
            std::printf("\r%s%s", line.c_str(), std::string(last_len > line.size() ? last_len - line.size() : 0, ' ').c_str());
            last_len = line.size();
        } else {
            std::printf("%s\n", line.c_str());
        }
        std::fflush(stdout);
        const bool done = id > 0 ? is_terminal(shown[0].status) : shown.empty();
        for (double waited = 0; !done && !g_watch_stop && waited < c.interval_s; waited += 0.05) usleep(50000);
        if (done || g_watch_stop) break;
    }
    if (tty) std::printf("\n");
    return 0;
}
}  // namespace

int status_command(int argc, char** argv) {
    return guarded("status", [&] {
        const ClientArgs c = parse_client(argc, argv, {"--db", "--json", "--watch", "--interval"});
        if (c.positional.size() > 1) throw UsageError("at most one study ID");
        if (c.watch && c.json_out) throw UsageError("--watch prints lines of text, not --json");
        if (c.watch) return watch_status(c);
        Store store(c.db, true);
        // --json prints what the API answers (server/API.md): GET /api/studies, and
        // GET /api/studies/{id} with its points.
        if (c.positional.empty()) {
            const std::vector<StudyRow> all = store.studies();
            if (c.json_out) {
                json list = json::array();
                for (const StudyRow& s : all) list.push_back(api_detail::study_summary(s));
                std::printf("%s\n", json{{"studies", list}}.dump(1).c_str());
                return 0;
            }
            std::printf("%5s  %-24s %-9s %11s %9s %10s\n", "id", "name", "status", "points", "runs", "CPU s");
            for (const StudyRow& s : all)
                std::printf("%5lld  %-24s %-9s %5d/%-5d %9d %10.0f\n", static_cast<long long>(s.id), s.name.c_str(),
                            to_string(s.status), s.progress.points_done, s.progress.points_total, s.progress.runs_done,
                            s.progress.cpu_s);
            return 0;
        }
        const std::int64_t id = parse_study_id(c.positional[0]);
        const auto s = store.study(id);
        if (!s) throw std::runtime_error("no study " + std::to_string(id));
        const std::vector<PointRow> points = store.points(id);
        if (c.json_out) {
            json out = api_detail::study_detail(*s);
            json pts = json::array();
            for (const PointRow& p : points) {
                pts.push_back(api_detail::point_view(p));
                pts.back()["ceiling"] = api_detail::point_ceiling_view(p, store.point_runs(p.id));
            }
            out["points"] = pts;
            std::printf("%s\n", out.dump(1).c_str());
            return 0;
        }
        std::printf("study %lld %s: %s, %d/%d points, %d runs, %.0f CPU s%s\n", static_cast<long long>(s->id),
                    s->name.c_str(), to_string(s->status), s->progress.points_done, s->progress.points_total,
                    s->progress.runs_done, s->progress.cpu_s, s->message.empty() ? "" : (" (" + s->message + ")").c_str());
        std::printf("%6s %8s %6s %7s %8s  %-9s %10s %10s %10s %9s %5s\n", "point", "L", "h", "E_cb", "s_cb", "status",
                    "F_ex", "lo", "hi", "F_ex L", "runs");
        for (const PointRow& p : points)
            std::printf("%6lld %8g %6g %7g %8g  %-9s %10s %10s %10s %9s %5d\n", static_cast<long long>(p.id), p.L, p.h,
                        p.E_cb, p.s_cb, to_string(p.status), num(p.F_ex, 5).c_str(), num(p.lo, 5).c_str(),
                        num(p.hi, 5).c_str(), num(p.F_ex * p.L, 5).c_str(), p.runs);
        for (const PointRow& p : points) {  // the ceiling warnings (orchestrator/views/ceiling_view.hpp)
            const PointCeiling c = point_ceiling(store.point_runs(p.id), p.F_ex, p.lo, p.hi);
            const std::string note = point_ceiling_note(c);
            if (!note.empty())
                std::printf("%s: point %lld: %s\n", ceiling_warns(c) ? "warning" : "note", static_cast<long long>(p.id),
                            note.c_str());
        }
        return 0;
    });
}

int cancel_command(int argc, char** argv) {
    return guarded("cancel", [&] {
        const ClientArgs c = parse_client(argc, argv, {"--db"});
        if (c.positional.size() != 1) throw UsageError(c.positional.empty() ? "no study ID given" : "one study ID at a time");
        const std::int64_t id = parse_study_id(c.positional[0]);
        Store store(c.db);
        if (!store.cancel_study(id, "canceled by wetsweep cancel")) throw std::runtime_error("no study " + c.positional[0]);
        const auto s = store.study(id);
        std::printf("%s\n", json{{"id", id}, {"status", to_string(s->status)}}.dump().c_str());
        return 0;
    });
}

// wetsweep priority ID N: the study's share of the workers from the daemon's next pick, as
// PATCH /api/studies/{id} changes it; a finished study has nothing left to schedule.
int priority_command(int argc, char** argv) {
    return guarded("priority", [&] {
        const ClientArgs c = parse_client(argc, argv, {"--db"});
        if (c.positional.size() != 2)
            throw UsageError(c.positional.size() < 2 ? "give a study ID and its new priority" : "one study ID and one priority");
        const std::int64_t id = parse_study_id(c.positional[0]);
        const std::string& text = c.positional[1];
        const json value = json::parse(text, nullptr, false);
        std::vector<FieldError> errors;
        int priority = 0;
        if (!read_priority(value.is_discarded() ? json(text) : value, priority, errors))
            throw std::invalid_argument("priority " + errors.at(0).reason);
        Store store(c.db);
        const PriorityChange r = store.set_study_priority(id, priority);
        if (!r.found) throw std::runtime_error("no study " + c.positional[0]);
        if (r.refused)
            throw std::runtime_error("study " + c.positional[0] + " is " + to_string(r.status) +
                                     ": it has no run left to schedule, so its priority cannot change");
        std::printf("%s\n", json{{"id", id}, {"status", to_string(r.status)}, {"priority", priority}, {"was", r.was}}.dump().c_str());
        return 0;
    });
}

// wetsweep retry ID: what POST /api/studies/{id}/retry does, from the terminal.
int retry_command(int argc, char** argv) {
    return guarded("retry", [&] {
        const ClientArgs c = parse_client(argc, argv, {"--db"});
        if (c.positional.size() != 1) throw UsageError(c.positional.empty() ? "no study ID given" : "one study ID at a time");
        const std::int64_t id = parse_study_id(c.positional[0]);
        Store store(c.db);
        const RetryCounts r = store.retry_failed(id);
        if (!r.found) throw std::runtime_error("no study " + c.positional[0]);
        if (r.was == WorkStatus::Canceled)
            throw std::runtime_error("study " + c.positional[0] +
                                     " is canceled, which is final: submit its spec again (its finished runs are reused)");
        std::printf("%s\n", json{{"id", id},
                                 {"was", to_string(r.was)},
                                 {"status", to_string(r.status)},
                                 {"runs_requeued", r.runs_requeued},
                                 {"points_reopened", r.points_reopened}}
                                .dump()
                                .c_str());
        return 0;
    });
}

namespace {

// wetsweep export --archive FILE [--after BASE]... [ID...]: every study when no id is given; a
// continuation of the BASE archives when any is given.
int export_archive(const ClientArgs& c) {
    if (c.csv) throw UsageError("--archive and --csv are two kinds of export: give one");
    std::vector<std::int64_t> ids;
    for (const std::string& p : c.positional) ids.push_back(parse_study_id(p));
    std::vector<ArchiveBase> bases;
    for (const std::string& f : c.after) {
        ArchiveBase b;
        // The name as given, without its folders: the base is named in messages wherever the
        // continuation is imported, where its folder means nothing.
        b.name = f.substr(f.find_last_of('/') + 1);
        if (!read_file(f, b.bytes)) throw std::invalid_argument("cannot read base archive " + f);
        bases.push_back(std::move(b));
    }
    Store store(c.db, true);
    ArchiveSummary sum;
    std::string bytes;
    try {
        bytes = write_archive(store, ids, &sum, bases);
    } catch (const ArchiveError& e) {
        throw std::invalid_argument(std::string(e.what()) + "; nothing was written");
    }
    // Written beside the target and renamed over it: an export that fails leaves no half file.
    if (!write_atomically(c.archive, bytes)) throw std::runtime_error("cannot write " + c.archive);
    std::printf("%s\n", json{{"archive", c.archive}, {"bytes", bytes.size()}, {"studies", sum.studies},
                             {"points", sum.points}, {"runs_done", sum.runs_done}, {"runs_pending", sum.runs_pending},
                             {"runs_in_base", sum.runs_in_base}}
                             .dump()
                             .c_str());
    return 0;
}
}  // namespace

int export_command(int argc, char** argv) {
    return guarded("export", [&] {
        const ClientArgs c = parse_client(argc, argv, {"--db", "--csv", "--points", "--runs", "--archive", "--after"});
        if (!c.archive.empty()) return export_archive(c);
        if (!c.after.empty()) throw UsageError("--after BASE makes a continuation archive: give --archive FILE too");
        if (c.positional.size() != 1)
            throw UsageError(c.positional.empty() ? "no study ID given" : "one study ID at a time");
        if (!c.csv) throw UsageError("--csv or --archive FILE is required");
        const std::int64_t id = parse_study_id(c.positional[0]);
        Store store(c.db, true);
        if (!store.study(id)) throw std::runtime_error("no study " + c.positional[0]);
        // The same CSV as GET /api/studies/{id}/export.csv?kind=points|runs.
        const std::vector<PointRow> points = store.points(id);
        if (c.kind == "runs") {
            std::vector<std::pair<std::int64_t, std::vector<RunRow>>> runs;
            for (const PointRow& p : points) runs.emplace_back(p.id, store.point_runs(p.id));
            std::fputs(api_detail::runs_csv(runs).c_str(), stdout);
        } else {
            std::vector<std::pair<PointRow, std::vector<RunRow>>> with_runs;
            for (const PointRow& p : points) with_runs.emplace_back(p, store.point_runs(p.id));
            std::fputs(api_detail::points_csv(with_runs).c_str(), stdout);
        }
        return 0;
    });
}

int import_command(int argc, char** argv) {
    return guarded("import", [&] {
        const ClientArgs c = parse_client(argc, argv, {"--db", "--checkpoints-from"});
        if (c.positional.empty()) throw UsageError("no FILE given");
        // Every file is read and checked before the store is opened, so a refused file (any of
        // a chain) does not even create one; they are then imported in the order given, as
        // separate calls would (a continuation after its base).
        std::vector<CheckedArchive> archives;
        for (const std::string& file : c.positional) {
            std::string bytes;
            if (!read_file(file, bytes)) throw std::invalid_argument("cannot read archive file " + file);
            try {
                archives.push_back(check_archive(bytes));
            } catch (const ArchiveError& e) {
                throw std::invalid_argument("archive " + file + " refused: " + e.what() + "; the store is unchanged");
            }
        }
        Store store(c.db);
        for (std::size_t k = 0; k < archives.size(); ++k) {
            const std::string& file = c.positional[k];
            ImportCounts n;
            try {
                n = import_archive(store, archives[k]);
            } catch (const ArchiveError& e) {
                std::string kept = "the store is unchanged";
                if (k > 0) {
                    kept = "the store keeps the archive(s) imported before it:";
                    for (std::size_t j = 0; j < k; ++j) kept += " " + c.positional[j];
                }
                throw std::invalid_argument("archive " + file + " refused: " + e.what() + "; " + kept);
            }
            json out{{"archive", file},
                     {"studies_added", n.studies_added}, {"studies_matched", n.studies_matched},
                     {"studies_updated", n.studies_updated},
                     {"points_added", n.points_added}, {"points_matched", n.points_matched},
                     {"points_updated", n.points_updated}, {"runs_added", n.runs_added},
                     {"runs_completed", n.runs_completed}, {"runs_skipped", n.runs_skipped},
                     {"runs_continued", n.runs_continued}, {"runs_from_base", n.runs_from_base},
                     {"links_added", n.links_added}};
            // After the last import (each one committed): a directory that cannot be read
            // leaves the imported store as it is, and says so.
            if (k + 1 == archives.size() && !c.checkpoints_from.empty()) {
                int adopted = 0;
                std::uintmax_t adopted_bytes = 0;
                try {
                    for (const Adopted& a : adopt_checkpoints(store, c.checkpoints_from)) {
                        ++adopted;
                        adopted_bytes += a.bytes;
                    }
                } catch (const std::exception& e) {
                    throw std::runtime_error(std::string(e.what()) + (archives.size() == 1
                                                                          ? " (the archive itself was imported)"
                                                                          : " (the archives themselves were imported)"));
                }
                out["checkpoints_adopted"] = adopted;
                out["checkpoints_adopted_bytes"] = adopted_bytes;
            }
            std::printf("%s\n", out.dump().c_str());
        }
        return 0;
    });
}

}  // namespace wetsweep::app
