// The E_y* rule. Quantities per block of samples (blocks close every block_collisions = 100
// core collisions per particle, 4-7 time units, as the rho rule's), per particle in units of E_cb:
//   e_perp  = (E_x + E_z) / (2 N E_cb): the kinetic energy of one direction across the force;
//   e_y*    = E_y* / (N E_cb), E_y* = E_y - P_y^2 / (2N): along the force, in the centre-of-mass
//             frame, so that a rigid slide of an arrested network (lab-frame E_y ~ t^2 on the
//             frictionless floor) contributes nothing;
//   c1      = block mean of (2/N) sum (v_y - P_y/N) cos(k x); with thermal velocities alone one
//             sample of it scatters by 2 sqrt(E_y*) / N, the block mean by that / sqrt(samples)
//             (velocities decorrelate within a sample interval: 7-15 collisions per particle);
//   nu      = ruptures per particle per unit time;
//   W*, D   = centre-of-mass-frame work of the forcing (work - change of P_y^2 / 2N) and E_cb x
//             ruptures; the ledger makes W* - D the change of the CM-frame kinetic + potential
//             energy, so they balance in any steady state.
//
// RATTLING block: e_y* <= rattle_ratio e_perp, rattle_ratio = 2, and 2 e_perp <= theta_bond =
//   0.4. In a frozen network the particles rattle in their bridge wells alike in every
//   direction (equipartition: e_y* = e_perp, measured to 3% at L = 10); a flow adds its profile
//   energy along y alone (flows at L = 10: E_y / (E_x+E_z)/2 ~ 4). 2 sits between the two, a
//   factor 2 from each. And the rattling must be colder than the bonds: at temperature theta
//   E_cb a fraction erfc(sqrt(1/theta)) of the stretches of a bridge breaks it, 2.5% at 0.4
//   (arrested beds: 2 e_perp = 0.12-0.15); a hotter bed is a gas, whatever its anisotropy.
// FROZEN window: the ruptures over it dissipate at most frozen_budget = 1 times the rattling
//   kinetic energy the bed holds (2 e_perp + e_y* per particle): nu <= (2 e_perp + e_y*) E_cb /
//   (E_cb T_window). A network under a static load does no work; left to itself its rattling
//   can pay for a few ruptures and then cools. Ruptures beyond what the rattling holds were
//   fed by the forcing working on rearrangements: creep, never arrest, however cold the bed.
//   (At T_window ~ 20 and e ~ 0.2 that is nu <~ 0.01; a bed at F = 0 measures 3e-4.)
// ARRESTED, at the end of a block, when the last arrest_collisions = 400 collisions per particle
//   (>= 4 blocks, ~20 time units: every particle has rattled hundreds of times) are all
//   rattling, e_y* has not risen over them by more than trend_tolerance = 15% (least-squares
//   slope times span, over the mean), and the window is frozen.
// FLOWING block: sign(F) c1 >= c1_sigmas = 5 thermal standard deviations of the block mean: a
//   velocity profile along the force that thermal motion cannot make (arrested beds at L = 10:
//   |c1| <= 2 single-sample deviations). Whether it is a steady flow is the window's question.
// FLOWING window: the last flow_ruptures = 150 ruptures per particle (>= 4 blocks; the flow's
//   own clock of neighbour exchanges, as in the rho rule) all flowing, e_y* and c1 over its
//   second half within trend_tolerance of its first half (neither declining to arrest nor
//   still rising), and |W* - D| <= balance_tolerance D, 10% (steady flows measured:
//   work/dissipated = 1.000 +- 0.003 at L = 10, 0.92-0.98 over an oscillating L = 20 flow; a
//   window holding the hot start fails).
// FLOWING before t_max: a flowing window with mean 2E_x/(N E_cb) >= theta_safe = 1.1 (the
//   margin from the fold of the flowing branch measured for the rho rule, see outcome.cpp) in
//   a bed flowing in every block since the first. At t_max: a flowing window at the end of a
//   flowing stretch of >= 300 ruptures per particle (a weak one counts if
//   weak_flow_is_flowing), else UNDECIDED (never counted as arrested). A call is final.
#include "orchestrator/measure/ey_star_criterion.hpp"
#include "orchestrator/measure/block_window.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace wetsweep {

namespace {
std::string fmt(const char* f, double a) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, a);
    return buf;
}
}  // namespace

EyStarCriterion::EyStarCriterion(const Scene& scene, const EyStarParams& params, bool early_stop)
    : p_(params), early_stop_(early_stop) {
    Scene s = scene;
    if (s.N <= 0) complete_and_validate(s);
    n_ = s.N > 0 ? static_cast<double>(s.N) : 1.0;
    ecb_ = s.E_cb > 0 ? s.E_cb : 1.0;
    sign_ = s.F < 0 ? -1.0 : 1.0;
    verdict_.reason = "no block yet";
}

bool EyStarCriterion::observe(const Sample& s) {
    if (decided_) return early_stop_;
    verdict_.t_decided = s.t;
    if (!have_prev_) {
        have_prev_ = true;
        prev_ = block_start_ = s;
        return false;
    }
    prev_ = s;
    perp_sum_ += (s.E_x + s.E_z) / (2.0 * n_ * ecb_);
    thx_sum_ += 2.0 * s.E_x / (n_ * ecb_);
    ey_sum_ += s.E_y_star / (n_ * ecb_);
    c1_sum_ += sign_ * s.c1;
    ++block_samples_;
    if (static_cast<double>(s.collisions - block_start_.collisions) / n_ >= p_.block_collisions) {
        close_block(s);
        decide(s);
    }
    return decided_ && early_stop_;
}

void EyStarCriterion::close_block(const Sample& s) {
    Block b;
    b.t0 = block_start_.t;
    b.t1 = s.t;
    b.e_perp = perp_sum_ / block_samples_;
    b.theta_x = thx_sum_ / block_samples_;
    b.e_ystar = ey_sum_ / block_samples_;
    b.c1 = c1_sum_ / block_samples_;
    b.c1_noise = 2.0 * std::sqrt(std::max(0.0, b.e_ystar) * n_ * ecb_) / n_ / std::sqrt(static_cast<double>(block_samples_));
    b.ruptures = static_cast<double>(s.ruptures - block_start_.ruptures) / n_;
    b.collisions = static_cast<double>(s.collisions - block_start_.collisions) / n_;
    b.work = centre_of_mass_work(block_start_, s, n_) / (n_ * ecb_);
    b.dissipated = (s.dissipated - block_start_.dissipated) / (n_ * ecb_);
    b.bridges = static_cast<double>(s.bridges) / n_;
    b.rattling = b.e_ystar <= p_.rattle_ratio * b.e_perp && 2.0 * b.e_perp <= p_.theta_bond;
    b.flowing = b.c1 > 0 && b.c1 >= p_.c1_sigmas * b.c1_noise;
    blocks_.push_back(b);
    block_start_ = s;
    perp_sum_ = thx_sum_ = ey_sum_ = c1_sum_ = 0;
    block_samples_ = 0;
}

bool EyStarCriterion::arrested_window(std::string* why) const {
    const BlockWindow win = trailing_window(
        blocks_, [](const Block& b) { return b.rattling; }, [](const Block& b) { return b.collisions; },
        p_.arrest_collisions, static_cast<std::size_t>(std::max(2, p_.arrest_blocks)));
    if (win.blocks == 0) return false;
    const std::size_t k = win.blocks;
    const auto first = blocks_.end() - static_cast<std::ptrdiff_t>(k);
    // Time-weighted means, the rupture total and the least-squares trend of e_y* over the window.
    double span = 0, ey = 0, perp = 0, rup = 0, n = 0, st = 0, sy = 0;
    for (auto b = first; b != blocks_.end(); ++b) {
        const double dt = b->t1 - b->t0;
        span += dt;
        ey += b->e_ystar * dt;
        perp += b->e_perp * dt;
        rup += b->ruptures;
        n += 1;
        st += 0.5 * (b->t0 + b->t1);
        sy += b->e_ystar;
    }
    if (!(span > 0)) return false;
    ey /= span;
    perp /= span;
    const double tbar = st / n, ybar = sy / n;
    double sxy = 0, sxx = 0;
    for (auto b = first; b != blocks_.end(); ++b) {
        const double d = 0.5 * (b->t0 + b->t1) - tbar;
        sxy += d * (b->e_ystar - ybar);
        sxx += d * d;
    }
    const double tspan = 0.5 * (blocks_.back().t0 + blocks_.back().t1) - 0.5 * (first->t0 + first->t1);
    const double trend = sxx > 0 && ybar > 0 ? sxy / sxx * tspan / ybar : 0.0;
    if (trend > p_.trend_tolerance) return false;
    const double budget = p_.frozen_budget * (2.0 * perp + ey);  // per particle, in E_cb
    const double nu = rup / span, nu_max = budget / span;
    if (rup > budget) return false;
    if (why) {
        *why = "arrested: E_y*/(N E_cb) = " + fmt("%.3g", ey) + " <= " + fmt("%g", p_.rattle_ratio) +
               " x (E_x+E_z)/(2N E_cb) = " + fmt("%.3g", p_.rattle_ratio * perp) + " (rattling, trend " +
               fmt("%+.0f", 100 * trend) + "%) and frozen: " + fmt("%.2g", nu) +
               " ruptures per particle per unit time <= " + fmt("%.2g", nu_max) +
               " (what the rattling energy pays for) over " + fmt("%.0f", span) + " time units since t = " +
               fmt("%g", first->t0) + " (c1 = " + fmt("%.3g", blocks_.back().c1) +
               ", bridges/N = " + fmt("%.2f", blocks_.back().bridges) + ")";
    }
    return true;
}

bool EyStarCriterion::flowing_window(bool early, bool* weak, std::string* why) const {
    if (weak) *weak = false;
    auto flowing = [](const Block& b) { return b.flowing; };
    const Streak st = trailing_streak(blocks_, flowing);
    const double streak = st.ruptures;
    const bool since_start = st.since_start;
    const BlockWindow win = trailing_window(
        blocks_, flowing, [](const Block& b) { return b.ruptures; }, p_.flow_ruptures,
        static_cast<std::size_t>(std::max(2, p_.flow_blocks)));
    if (win.blocks == 0) return false;
    const double rup = win.amount;
    const std::size_t k = win.blocks;
    const auto first = blocks_.end() - static_cast<std::ptrdiff_t>(k);
    double thx = 0, w = 0, d = 0, dr = 0, span = 0;
    double ey1 = 0, c11 = 0, t1 = 0, ey2 = 0, c12 = 0, t2 = 0;  // time-weighted, the two halves by ruptures
    for (auto b = first; b != blocks_.end(); ++b) {
        const double dt = b->t1 - b->t0;
        thx += b->theta_x * dt;
        span += dt;
        w += b->work;
        d += b->dissipated;
        if (dr + 0.5 * b->ruptures < 0.5 * rup) {
            ey1 += b->e_ystar * dt;
            c11 += b->c1 * dt;
            t1 += dt;
        } else {
            ey2 += b->e_ystar * dt;
            c12 += b->c1 * dt;
            t2 += dt;
        }
        dr += b->ruptures;
    }
    if (!(t1 > 0 && t2 > 0 && span > 0)) return false;
    thx /= span;
    ey1 /= t1;
    ey2 /= t2;
    c11 /= t1;
    c12 /= t2;
    if (!(d > 0) || std::fabs(w - d) > p_.balance_tolerance * d) return false;
    const double lo = 1.0 - p_.trend_tolerance;
    if (ey2 < lo * ey1 || ey1 < lo * ey2 || c12 < lo * c11 || c11 < lo * c12) return false;
    const bool safe = thx >= p_.theta_safe;
    if (!safe && weak) *weak = true;
    if (early && (!safe || !since_start)) return false;
    if (!early && streak < p_.finish_streak_ruptures) return false;
    if (why) {
        *why = std::string(safe ? "flowing" : "flowing (weak: 2E_x/(N E_cb) below " + fmt("%.3g", p_.theta_safe) +
                                                  ", still steady at t_max)") +
               ": E_y*/(N E_cb) = " + fmt("%.3g", 0.5 * (ey1 + ey2)) + " (second half / first " +
               fmt("%.2f", ey2 / ey1) + "), c1 = " + fmt("%.3g", 0.5 * (c11 + c12)) + " (" + fmt("%.2f", c12 / c11) +
               "), CM work/dissipated = " + fmt("%.3f", w / d) + ", 2E_x/(N E_cb) = " + fmt("%.3g", thx) + " over " +
               fmt("%.0f", dr) + " ruptures per particle since t = " + fmt("%g", first->t0) +
               (since_start ? ", flowing since the start" : ", flowing for the last " + fmt("%.0f", streak) +
                                                                " ruptures per particle");
    }
    return true;
}

std::string EyStarCriterion::state_summary() const {
    if (blocks_.empty()) return "no complete block of " + fmt("%g", p_.block_collisions) + " collisions per particle";
    const Block& b = blocks_.back();
    std::size_t run = 0;
    for (auto it = blocks_.rbegin(); it != blocks_.rend() && it->flowing == b.flowing && it->rattling == b.rattling;
         ++it)
        ++run;
    const std::string kind = b.flowing ? "flowing" : b.rattling ? "rattling" : "in between";
    const double dt = b.t1 - b.t0;
    return "last block (t = " + fmt("%g", b.t0) + ".." + fmt("%g", b.t1) + ") " + kind + ": E_y*/(N E_cb) = " +
           fmt("%.3g", b.e_ystar) + ", (E_x+E_z)/(2N E_cb) = " + fmt("%.3g", b.e_perp) + ", c1 = " +
           fmt("%.3g", b.c1) + ", ruptures per particle per unit time " + fmt("%.2g", dt > 0 ? b.ruptures / dt : 0.0) +
           "; " + fmt("%.0f", static_cast<double>(run)) + " such block(s) in a row";
}

void EyStarCriterion::decide(const Sample& s) {
    if (const std::optional<Verdict> v = early_call(*this, s.t, verdict_.reason)) {
        decided_ = true;
        verdict_ = *v;
    }
}

Verdict EyStarCriterion::finish(double t_end) {
    if (decided_) return verdict_;
    if (block_samples_ > 0 &&
        static_cast<double>(prev_.collisions - block_start_.collisions) / n_ >= 0.5 * p_.block_collisions)
        close_block(prev_);
    verdict_ = final_call(*this, t_end, p_.weak_flow_is_flowing);
    decided_ = true;
    return verdict_;
}

}  // namespace wetsweep
