#include "orchestrator/measure/ceiling_watch.hpp"

namespace wetsweep {

CeilingWatch watch_ceiling(const std::vector<Sample>& series) {
    CeilingWatch w;
    if (series.empty()) return w;
    const double k0 = series.front().kinetic;
    bool settled = false;
    for (const Sample& s : series) {
        if (settled) {
            w.hits += s.ceiling_hits;
            if (s.ceiling_hits > 0 && w.t_first_hit < 0) w.t_first_hit = s.t;
            continue;
        }
        w.hits_hot_start += s.ceiling_hits;
        if (s.dissipated >= k0 && s.t > series.front().t) {
            settled = true;
            w.t_settled = s.t;
        }
    }
    return w;
}

}  // namespace wetsweep
