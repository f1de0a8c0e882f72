#include "orchestrator/views/store_csv.hpp"

#include <cmath>

namespace wetsweep {

const std::vector<std::string>& point_csv_columns() {
    static const std::vector<std::string> c{
        "point_id", "idx", "L",  "h",      "E_cb", "s_cb",  "N",    "seed",      "status", "round",      "bracketed",
        "F_ex",     "lo",  "hi", "F_ex_L", "w",    "w_rel", "runs", "undecided", "cpu_s",  "stop_reason"};
    return c;
}

void point_csv_fields(CsvWriter& w, const PointRow& p) {
    const bool known = std::isfinite(p.F_ex);
    const double nan = std::nan("");
    w.integer(p.id).integer(p.idx).number(p.L).number(p.h).number(p.E_cb).number(p.s_cb).integer(p.N);
    w.unsigned_integer(p.seed).text(p.status).integer(p.round).boolean(p.bracketed).number(p.F_ex);
    w.number(known ? p.lo : nan).number(known ? p.hi : nan).number(known ? p.F_ex * p.L : nan);
    w.number(p.w).number(p.w_rel).integer(p.runs).integer(p.undecided).number(p.cpu_s).text(p.stop_reason);
}

const std::vector<std::string>& run_csv_columns() {
    static const std::vector<std::string> c{"point_id", "round",   "run_id",      "F",         "seed",
                                            "status",   "outcome", "stop_reason", "t_decided", "t_end",
                                            "events",   "cpu_s",   "wall_s",      "attempts",  "host"};
    return c;
}

void run_csv_fields(CsvWriter& w, std::int64_t point_id, const RunRow& r) {
    const bool done = r.status == "done";
    const bool decided = done && r.outcome != "undecided";
    w.integer(point_id).integer(r.round).integer(r.id).number(r.F).unsigned_integer(r.seed).text(r.status);
    if (done)
        w.text(r.outcome);
    else
        w.empty();
    w.text(r.stop_reason);
    if (decided)
        w.number(r.t_decided);
    else
        w.empty();
    if (done)
        w.number(r.t_end);
    else
        w.empty();
    w.unsigned_integer(r.events).number(r.cpu_s).number(r.wall_s).integer(r.attempts).text(r.host);
}

std::vector<std::string> with_columns(const std::vector<std::string>& first, const std::vector<std::string>& more) {
    std::vector<std::string> all = first;
    all.insert(all.end(), more.begin(), more.end());
    return all;
}

}  // namespace wetsweep
