// Ceiling hits after the hot start, per run and per point, from stored rows (the run's summary
// record `ceiling` and, when loaded, its series). The literature's flows never touch the
// ceiling: a run whose bed does while the criterion judges it is not measuring the model's
// F_ex, and a point whose runs near F_ex do says so (API, report, page).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "orchestrator/store/store.hpp"

namespace wetsweep {

// The hits of one run after the hot start: t_settled is its end (the first sample at which the
// ruptures have dissipated the start's kinetic energy, orchestrator/measure/ceiling_watch.hpp),
// t_judged the end of the criterion's judgement (t_decided; t_end for an undecided run). A
// sample at t holds the hits of (t - sample_dt, t].
struct CeilingCount {
    std::uint64_t hits_after_settling = 0;  // samples with t > t_settled
    double t_first_hit = std::numeric_limits<double>::quiet_NaN();  // the first such sample with a hit
    std::uint64_t hits_while_judged = 0;    // samples with t_settled < t <= t_judged
};
CeilingCount count_ceiling_hits(const std::vector<double>& t, const std::vector<std::uint64_t>& hits,
                                double t_settled, double t_judged);

struct RunCeiling {
    bool known = false;  // a done run whose summary holds the ceiling record (runs since engine 2's E_y* rule)
    double t_settled = std::numeric_limits<double>::quiet_NaN();  // NaN: the hot start never ended
    double t_judged = std::numeric_limits<double>::quiet_NaN();
    std::uint64_t hits_after_settling = 0;
    double t_first_hit = std::numeric_limits<double>::quiet_NaN();
    // t_first_hit <= t_judged: exact from the summary alone (both are sample times)
    bool touched_while_judged = false;
    long long hits_while_judged = -1;  // from the series; -1 when it is not loaded
    // hits_after_settling per particle per unit time over (t_settled, t_end]: a few stray
    // particles of a gas above the bed give ~0.01, a bed pressed against the ceiling ~0.1
    // (studies/results/box_height/README.md); NaN when unknown
    double hit_rate = std::numeric_limits<double>::quiet_NaN();
};
RunCeiling run_ceiling(const RunRow& r);

// What a point's runs say about the ceiling. Unknown: no run has a ceiling record; None: no run
// touched it while judged; Touched: some did, none near F_ex; Stray: runs near F_ex touched it at
// a mean hit rate below kBedHitRate (stray particles above the bed); NearFEx: at or above it, or
// at a rate not known (the bed against the ceiling).
enum class CeilingFlag { Unknown, None, Touched, Stray, NearFEx };
// The API's word for it (server/API.md): unknown, none, touched, stray, near_F_ex.
const char* ceiling_flag_word(CeilingFlag f);

struct PointCeiling {
    int runs_known = 0;            // done runs with a ceiling record
    int runs_touched = 0;          // of them, touched the ceiling while judged
    int runs_near = 0;             // done, decided runs near F_ex (see point_ceiling)
    int runs_near_touched = 0;
    double near_hit_rate = std::numeric_limits<double>::quiet_NaN();  // mean hit_rate of the runs near F_ex
    CeilingFlag flag = CeilingFlag::Unknown;
};
// Hits per particle per unit time that tell a bed against the ceiling from stray particles: at
// L = 10, h = 3 the runs near F_ex hit at 0.08 - 0.10 in H = 4.5 (F_ex L shifted by +20%) and at
// 0.005 - 0.007 in H = 7.5 and 10.5 (F_ex L the same in both): studies/results/box_height.
inline constexpr double kBedHitRate = 0.02;
// Near F_ex: the decided runs with F inside the point's interval [lo, hi], and the closest
// arrested run below F_ex and the closest flowing run above it (the pair F_ex comes from).
PointCeiling point_ceiling(const std::vector<RunRow>& runs, double F_ex, double lo, double hi);
// The flag in words, for the report and the page ("" when nothing is to be said).
std::string point_ceiling_note(const PointCeiling& c);
// A bed pressed against the lid near F_ex (flag near_F_ex): the point is not measuring the
// model's F_ex, which the report, the API and `wetsweep status` call a warning (the other
// flags' notes are notes).
inline bool ceiling_warns(const PointCeiling& c) { return c.flag == CeilingFlag::NearFEx; }

}  // namespace wetsweep
