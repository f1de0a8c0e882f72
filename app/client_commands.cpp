// Terminal clients of the store: submit, status, cancel, export. They open the database
// directly (the daemon picks a new study up at its next pass), so they work whether or not
// the daemon is running; reads never block it (WAL).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "app/commands.hpp"
#include "orchestrator/spec.hpp"
#include "orchestrator/store.hpp"

namespace wetsweep::app {

using nlohmann::json;

namespace {
struct ClientArgs {
    std::string db = "wetsweep.db";
    std::vector<std::string> positional;
    bool json_out = false, csv = false;
    std::string kind = "points";
    SpecLimits limits;
};

// Parses the options every client shares; throws std::invalid_argument naming the problem.
ClientArgs parse_client(int argc, char** argv) {
    ClientArgs c;
    for (int a = 1; a < argc; ++a) {
        const std::string arg = argv[a];
        if (arg == "--db") {
            if (a + 1 >= argc) throw std::invalid_argument("--db needs a value");
            c.db = argv[++a];
        } else if (arg == "--max-points") {
            if (a + 1 >= argc) throw std::invalid_argument("--max-points needs a value");
            const std::string v = argv[++a];
            std::size_t used = 0;
            long n = 0;
            try {
                n = std::stol(v, &used);
            } catch (const std::exception&) {
                used = 0;
            }
            if (used != v.size() || n < 1 || n > 1000000)
                throw std::invalid_argument("--max-points must be an integer in [1, 1000000], got '" + v + "'");
            c.limits.max_points = static_cast<std::size_t>(n);
        } else if (arg == "--json") c.json_out = true;
        else if (arg == "--csv") c.csv = true;
        else if (arg == "--runs") c.kind = "runs";
        else if (arg == "--points") c.kind = "points";
        else if (!arg.empty() && arg[0] == '-') throw std::invalid_argument("unknown option " + arg);
        else c.positional.push_back(arg);
    }
    return c;
}

std::int64_t parse_id(const std::string& s) {
    std::size_t used = 0;
    long long v = 0;
    try {
        v = std::stoll(s, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used != s.size() || v < 1) throw std::invalid_argument("study id must be a positive integer, got '" + s + "'");
    return v;
}

std::string num(double x, int prec = 6) {
    if (!std::isfinite(x)) return "";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", prec, x);
    return buf;
}

// A CSV field: quoted when it holds a separator, a quote or a line break.
std::string csv_field(const std::string& s) {
    if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

json study_summary(const StudyRow& s) {
    const Progress& p = s.progress;
    return {{"id", s.id},
            {"name", s.name},
            {"status", s.status},
            {"priority", s.priority},
            {"points_done", p.points_done},
            {"points_total", p.points_total},
            {"points_failed", p.points_failed},
            {"runs_done", p.runs_done},
            {"runs_running", p.runs_running},
            {"cpu_s", p.cpu_s},
            {"remaining_s", p.remaining_s >= 0 ? json(p.remaining_s) : json(nullptr)},
            {"message", s.message}};
}
// Runs a client's body: bad input (std::invalid_argument) is exit code 2, any other failure
// (a refused database, an unknown study) 1, each with one line on stderr.
template <class Body>
int guarded(Body body) {
    try {
        return body();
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
    return guarded([&] {
        const ClientArgs c = parse_client(argc, argv);
        if (c.positional.size() != 1) throw std::invalid_argument("usage: wetsweep submit SPEC.json [--db PATH] [--max-points N]");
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
        const std::int64_t id = store.insert_study(sp.spec, ss.str());
        std::printf("%s\n", json{{"id", id}, {"name", sp.spec.name}, {"points", sp.spec.points.size()},
                                 {"status", "queued"}}.dump().c_str());
        return 0;
    });
}

int status_command(int argc, char** argv) {
    return guarded([&] {
        const ClientArgs c = parse_client(argc, argv);
        if (c.positional.size() > 1) throw std::invalid_argument("usage: wetsweep status [ID] [--db PATH] [--json]");
        Store store(c.db, true);
        if (c.positional.empty()) {
            json all = json::array();
            for (const StudyRow& s : store.studies()) all.push_back(study_summary(s));
            if (c.json_out) {
                std::printf("%s\n", all.dump(1).c_str());
                return 0;
            }
            std::printf("%5s  %-24s %-9s %11s %9s %10s\n", "id", "name", "status", "points", "runs", "CPU s");
            for (const auto& s : all)
                std::printf("%5lld  %-24s %-9s %5d/%-5d %9d %10.0f\n", s["id"].get<long long>(),
                            s["name"].get<std::string>().c_str(), s["status"].get<std::string>().c_str(),
                            s["points_done"].get<int>(), s["points_total"].get<int>(), s["runs_done"].get<int>(),
                            s["cpu_s"].get<double>());
            return 0;
        }
        const std::int64_t id = parse_id(c.positional[0]);
        const auto s = store.study(id);
        if (!s) throw std::runtime_error("no study " + std::to_string(id));
        json out = study_summary(*s);
        json pts = json::array();
        for (const PointRow& p : store.points(id))
            pts.push_back({{"id", p.id}, {"L", p.L}, {"h", p.h}, {"E_cb", p.E_cb}, {"s_cb", p.s_cb}, {"status", p.status},
                           {"F_ex", std::isfinite(p.F_ex) ? json(p.F_ex) : json(nullptr)},
                           {"lo", std::isfinite(p.lo) ? json(p.lo) : json(nullptr)},
                           {"hi", std::isfinite(p.hi) ? json(p.hi) : json(nullptr)},
                           {"runs", p.runs}, {"message", p.message}});
        out["points"] = pts;
        if (c.json_out) {
            std::printf("%s\n", out.dump(1).c_str());
            return 0;
        }
        std::printf("study %lld %s: %s, %d/%d points, %d runs, %.0f CPU s%s\n", static_cast<long long>(s->id),
                    s->name.c_str(), s->status.c_str(), s->progress.points_done, s->progress.points_total,
                    s->progress.runs_done, s->progress.cpu_s, s->message.empty() ? "" : (" (" + s->message + ")").c_str());
        std::printf("%6s %8s %6s %7s %8s  %-9s %10s %10s %10s %9s %5s\n", "point", "L", "h", "E_cb", "s_cb", "status",
                    "F_ex", "lo", "hi", "F_ex L", "runs");
        for (const PointRow& p : store.points(id))
            std::printf("%6lld %8g %6g %7g %8g  %-9s %10s %10s %10s %9s %5d\n", static_cast<long long>(p.id), p.L, p.h,
                        p.E_cb, p.s_cb, p.status.c_str(), num(p.F_ex, 5).c_str(), num(p.lo, 5).c_str(),
                        num(p.hi, 5).c_str(), num(p.F_ex * p.L, 5).c_str(), p.runs);
        return 0;
    });
}

int cancel_command(int argc, char** argv) {
    return guarded([&] {
        const ClientArgs c = parse_client(argc, argv);
        if (c.positional.size() != 1) throw std::invalid_argument("usage: wetsweep cancel ID [--db PATH]");
        const std::int64_t id = parse_id(c.positional[0]);
        Store store(c.db);
        if (!store.cancel_study(id, "canceled by wetsweep cancel")) throw std::runtime_error("no study " + c.positional[0]);
        const auto s = store.study(id);
        std::printf("%s\n", json{{"id", id}, {"status", s->status}}.dump().c_str());
        return 0;
    });
}

std::string export_points_csv(Store& store, std::int64_t id) {
    std::ostringstream o;
    o << "point_id,idx,L,h,E_cb,s_cb,N,status,F_ex,lo,hi,F_ex_L,w,runs,undecided,cpu_s,stop_reason,message\n";
    for (const PointRow& p : store.points(id))
        o << p.id << ',' << p.idx << ',' << num(p.L, 17) << ',' << num(p.h, 17) << ',' << num(p.E_cb, 17) << ','
          << num(p.s_cb, 17) << ',' << p.N << ',' << p.status << ',' << num(p.F_ex, 17) << ',' << num(p.lo, 17) << ','
          << num(p.hi, 17) << ',' << num(p.F_ex * p.L, 17) << ',' << num(p.w, 17) << ',' << p.runs << ','
          << p.undecided << ',' << num(p.cpu_s, 6) << ',' << csv_field(p.stop_reason) << ',' << csv_field(p.message)
          << '\n';
    return o.str();
}

std::string export_runs_csv(Store& store, std::int64_t id) {
    std::ostringstream o;
    o << "point_id,run_id,round,F,seed,status,outcome,stop_reason,t_decided,t_end,events,cpu_s,wall_s,attempts,host,"
         "verdict\n";
    for (const PointRow& p : store.points(id))
        for (const RunRow& r : store.point_runs(p.id))
            o << p.id << ',' << r.id << ',' << r.round << ',' << num(r.F, 17) << ',' << r.seed << ',' << r.status << ','
              << r.outcome << ',' << csv_field(r.stop_reason) << ',' << num(r.t_decided) << ',' << num(r.t_end) << ','
              << r.events << ',' << num(r.cpu_s) << ',' << num(r.wall_s) << ',' << r.attempts << ','
              << csv_field(r.host) << ',' << csv_field(r.verdict) << '\n';
    return o.str();
}

int export_command(int argc, char** argv) {
    return guarded([&] {
        const ClientArgs c = parse_client(argc, argv);
        if (c.positional.size() != 1 || !c.csv)
            throw std::invalid_argument("usage: wetsweep export ID --csv [--points|--runs] [--db PATH]");
        const std::int64_t id = parse_id(c.positional[0]);
        Store store(c.db, true);
        if (!store.study(id)) throw std::runtime_error("no study " + c.positional[0]);
        std::fputs((c.kind == "runs" ? export_runs_csv(store, id) : export_points_csv(store, id)).c_str(), stdout);
        return 0;
    });
}

}  // namespace wetsweep::app
