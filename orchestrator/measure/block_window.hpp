// The windows both arrest criteria judge, chosen one way: the last blocks of a run, all in one
// state, that together hold at least `needed` of an amount (collisions or ruptures per
// particle) and number at least `min_blocks`.
#pragma once

#include <cstddef>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "orchestrator/measure/outcome.hpp"

namespace wetsweep {

struct BlockWindow {
    std::size_t blocks = 0;  // 0: the state broke first, or the run is too short yet
    double amount = 0;       // the amount the window holds
};

template <class Block, class InState, class Amount>
BlockWindow trailing_window(const std::vector<Block>& all, InState in_state, Amount amount, double needed,
                            std::size_t min_blocks) {
    BlockWindow w;
    for (auto b = all.rbegin(); b != all.rend(); ++b) {
        if (!in_state(*b)) return {};
        w.amount += amount(*b);
        ++w.blocks;
        if (w.amount >= needed && w.blocks >= min_blocks) return w;
    }
    return {};
}

// The forcing's work between two samples in the bed's centre-of-mass frame (both rules' budget):
// the work less the change of the rigid slide's energy P_y^2 / 2N, which a finite-N density
// fluctuation drives on the frictionless floor and which shears nothing. In the units of the
// samples (divide by N E_cb for per particle in E_cb).
inline double centre_of_mass_work(const Sample& from, const Sample& to, double n) {
    auto slide = [n](const Sample& x) { return x.P_y * x.P_y / (2.0 * n); };
    return to.work - from.work - (slide(to) - slide(from));
}

// The ruptures of the stretch of blocks in one state at the end of a run, and whether it
// reaches back to the start (the first block, the hot start itself, may be anything).
struct Streak {
    double ruptures = 0;
    bool since_start = false;
};

template <class Block, class InState>
Streak trailing_streak(const std::vector<Block>& all, InState in_state) {
    Streak s;
    std::size_t k = 0;
    for (auto b = all.rbegin(); b != all.rend() && in_state(*b); ++b) {
        s.ruptures += b->ruptures;
        ++k;
    }
    s.since_start = k + 1 >= all.size();
    return s;
}

// The calls both rules make from their windows, arrested first (a frozen network is plain),
// then flowing. Before t_max: a verdict, or nothing yet with the reason of the wait in `waiting`.
template <class Rule>
std::optional<Verdict> early_call(const Rule& rule, double t, std::string& waiting) {
    std::string why;
    if (rule.arrested_window(&why)) return Verdict{Outcome::Arrested, t, why};
    bool weak = false;
    if (rule.flowing_window(true, &weak, &why)) return Verdict{Outcome::Flowing, t, why};
    waiting = (weak ? "steady flow below the margin for an early call; " : "") + rule.state_summary();
    return std::nullopt;
}

// At t_max: arrested, flowing (a weak flow only if weak_flow_is_flowing), else undecided, never
// arrested.
template <class Rule>
Verdict final_call(const Rule& rule, double t_end, bool weak_flow_is_flowing) {
    std::string why;
    bool weak = false;
    if (rule.arrested_window(&why)) return {Outcome::Arrested, t_end, why + " [at t_max]"};
    if (rule.flowing_window(false, &weak, &why) && (!weak || weak_flow_is_flowing))
        return {Outcome::Flowing, t_end, why + " [at t_max]"};
    char t[32];
    std::snprintf(t, sizeof t, "%g", t_end);
    return {Outcome::Undecided, t_end,
            std::string("undecided at t = ") + t + ": " + (weak ? "steady weak flow; " : "") + rule.state_summary()};
}

}  // namespace wetsweep
