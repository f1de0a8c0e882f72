// The rho rule (RhoCriterion, the second opinion since the E_y* rule became primary) and the
// pair of both (ArrestCriterion, at the end).
//
// WHAT IT MEASURES. Per block of samples, all scene-relative:
//   rho     = ruptures / core collisions: the fraction of contacts that end in a rupture,
//             counted on the run's own collision clock. Dimensionless, local, blind to any
//             bulk or large-scale motion. Every bed measured obeys rho ~ erfc(sqrt(1/theta)):
//             a collision is an attempt whose normal relative kinetic energy (1/2)(1/2) v_n^2,
//             v_n ~ Normal(0, 2T), exceeds E_cb (arrested theta = 0.17: 7e-4 predicted, 1e-3
//             measured; flowing theta = 1.04: 0.165 vs 0.18; theta = 4.3: 0.50 vs 0.505). So
//             rho is the bed's thermometer in units of the bond energy: each rho threshold
//             below is quoted with the theta it stands for.
//   theta_a = 2 E_a / (N E_cb), a = x, z: kinetic energy per particle along a in units of
//             E_cb (a granular temperature when the motion is thermal).
//   the energy budget: work of the forcing and dissipated = E_cb x ruptures over the block.
//             The ledger makes work - dissipated the change of kinetic + potential energy: in
//             a steady state they balance; while the hot start cools (the first ~4 time
//             units, 60 ruptures per particle) the dissipation is ~20 times the work.
// Why not E_y. The forcing averages to zero only over a bed uniform in x. An arrested network
//   whose density is not uniform in x feels a net force along y and slides as a rigid body on
//   the frictionless floor: its E_y grows like t^2 with no ruptures (L = 10, h = 4, F = 0.6:
//   v_y(x) flat at -1.69, E_y / (N E_cb) = 6.7 at t = 300, more than a flowing bed's 3.2 at
//   F = 1.5). E_y (per particle, in E_cb) is reported in every reason but decides nothing.
//   theta_x is free of bulk motion (the x momentum is zero for ever) but not of large-scale
//   flow: at L = 20 the sheared bed meanders in the x-y plane (theta_x = 1.7-4.8 while
//   theta_z = 0.74-0.90). rho is therefore what classifies a block, theta_x only measures the
//   margin of a flow, and theta_x, theta_z together check that an arrested bed is cold.
// Blocks close every block_collisions = 100 core collisions per particle: 4-7 time units
//   (14-28 collisions per particle per unit time at L = 8..20, h = 3..5), ~10 samples.
//
// THE RULE
// Cold block: rho < rho_arrest = 0.025 (theta 0.4) and theta_x, theta_z < theta_arrest = 0.4.
//   Arrested beds measured: rho = 1e-5..3e-3 and theta = 0.10..0.21 once settled (the energy
//   trapped in bound pairs plus the slight heating by the forcing impulses; it grows with F);
//   the coldest flowing block measured had rho = 0.06, theta_z = 0.56. The thresholds sit a
//   factor 2 above the residual and below the coldest flow.
// Hot block: rho > rho_flow = 0.05 (theta 0.55). Steady flows measured: blocks with rho >=
//   0.061 (L = 20, F = 0.7, which oscillates), >= 0.13 at L = 8..10.
// Unfed window: the forcing's work over it, in the centre-of-mass frame (work minus the change
//   of P_y^2 / 2N: a rigid slide is no shear), is at most unfed_budget = 1 times the rattling
//   energy the bed holds, 3 (theta_x + theta_z) / 4 E_cb per particle (equipartition, without
//   E_y). A static load does no work: an arrested bed's only income is the slight heating by the
//   forcing impulses. Cold is not enough at large L: the flows near F_ex at L = 40 to 60 are
//   plug-like (the bulk moves, shear is concentrated, ruptures per collision 0.01 and theta_x
//   0.27-0.32 are close to thermal), and without this test the rule called every one of them
//   arrested at t = 29.5. Measured on 56 recorded runs at L = 10 to 60 (`wetsweep judge`,
//   docs/journal.md): the 30 beds the primary called arrested at most 0.79 of the budget over
//   their last 16 time units; the 18 that flowed or crept at least 6.9 times it in every window
//   (t >= 20) that was cold by the tests above. The threshold sits 1.3 times above the one and 7
//   times below the other.
// ARRESTED, called at the end of a block, when the last arrest_collisions = 400 collisions per
//   particle (at least arrest_blocks = 4 blocks, ~20 time units) are all cold, the window is
//   unfed, and its temperature (theta_x + theta_z)/2 has not risen by more than
//   trend_tolerance = 15% (least-squares slope times the span). Arrest is absorbing: in 96 runs no bed that had
//   turned cold ever flowed again. 400 collisions per particle: every particle has rattled
//   in its wells hundreds of times without the network yielding.
// Flowing window: the last flow_ruptures = 150 ruptures per particle (at least flow_blocks =
//   4 blocks) all hot, the energy budget over them closed within balance_tolerance = 10%
//   (steady flows: work/dissipated = 1.000 +- 0.003 at L = 10, 0.92..0.98 over an oscillating
//   L = 20 flow; any window holding the hot start fails), and rho over the second half of the
//   window (by ruptures) within 15% of rho over the first half (a flow on its way to arrest
//   declines over 60-100 time units; a stick-slip burst rises). The window is counted in
//   ruptures, the flow's own clock of neighbour exchanges, so a weak flow is watched longer
//   (150 ruptures per particle: ~16 time units at theta = 4.3, ~60 at theta = 1.1, ~80 at
//   L = 20, F = 0.7).
// FLOWING before t_max: a flowing window whose mean theta_x >= theta_safe = 1.1, in a bed
//   hot in every block since the start. theta_safe is the margin from the fold of the flowing
//   branch, where a flow is metastable. Measured at L = 10, h = 4 (t_max = 600): F = 1.2 flows
//   at theta_x = 0.85-0.90 and 2 of 4 seeds arrested at t = 250 and 500 after looking steady;
//   F = 1.25 (theta_x 1.02-1.06, 6 seeds), F = 1.3 (1.14, 4 seeds) never arrested; F <= 1.15
//   arrested at once. The same fold temperature shows at h = 3 (F = 1.2: 1.02), h = 5
//   (F = 1.3: 0.99), L = 8, h = 3 (F = 1.5: 0.95). 1.1 keeps even the F = 1.25 flows from an
//   early call. The bed must never have faltered: a bed that crept or stuck and slipped
//   (L = 20, F = 0.65: creep at rho 0.045 for ~50 time units, then a burst, period ~110) is
//   near its threshold whatever its temperature in a burst.
// AT t_max (finish), a run not yet called is ARRESTED if the arrested window holds, FLOWING if
//   a flowing window ends a hot stretch of at least finish_streak_ruptures = 300 ruptures per
//   particle (two windows: longer than one stick-slip burst, ~190) -- a weak flow counts when
//   weak_flow_is_flowing (default: it is flowing at t_max, the protocol's definition) -- and
//   otherwise UNDECIDED: a flow in decline, a creeping or stick-slipping bed, a run too short
//   for a full window. Undecided is never counted as arrested.
// A call is final: with early_stop = false the run goes on to t_max and the verdict, its time
// and its reason stay those of the first call.
//
// Decision times measured (t_max = 300..600): far below F_ex ~30-40, within 10% below ~45-85
// (slower settling), far above ~25-50, 1.1..1.3 F_ex ~50-65 at L = 8..10 and ~75-100 at L = 20;
// flows within ~5% above F_ex run to t_max.
#include "orchestrator/measure/outcome.hpp"
#include "orchestrator/measure/block_window.hpp"

#include "orchestrator/measure/ey_star_criterion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace wetsweep {

const char* to_string(Outcome o) {
    switch (o) {
        case Outcome::Flowing: return "flowing";
        case Outcome::Arrested: return "arrested";
        case Outcome::Undecided: return "undecided";
    }
    return "undecided";
}

bool outcome_from_string(const std::string& s, Outcome& o) {
    if (s == "flowing") o = Outcome::Flowing;
    else if (s == "arrested") o = Outcome::Arrested;
    else if (s == "undecided") o = Outcome::Undecided;
    else return false;
    return true;
}

namespace {
std::string fmt(const char* f, double a) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, a);
    return buf;
}

// Relative change of theta over a window of blocks: least-squares slope times the span of
// the block mid-times, divided by the mean.
template <class It>
double relative_trend(It first, It last) {
    double n = 0, st = 0, sy = 0;
    for (It b = first; b != last; ++b) {
        const double tm = 0.5 * (b->t0 + b->t1);
        n += 1;
        st += tm;
        sy += 0.5 * (b->theta_x + b->theta_z);
    }
    if (n < 2) return 0;
    const double tbar = st / n, ybar = sy / n;
    double sxy = 0, sxx = 0;
    for (It b = first; b != last; ++b) {
        const double dt = 0.5 * (b->t0 + b->t1) - tbar;
        sxy += dt * (0.5 * (b->theta_x + b->theta_z) - ybar);
        sxx += dt * dt;
    }
    if (sxx <= 0 || ybar <= 0) return 0;
    const double span = 0.5 * ((last - 1)->t0 + (last - 1)->t1) - 0.5 * (first->t0 + first->t1);
    return sxy / sxx * span / ybar;
}
}  // namespace

RhoCriterion::RhoCriterion(const Scene& scene, const CriterionParams& params)
    : scene_(scene), params_(params) {
    if (scene_.N <= 0) complete_and_validate(scene_);
    n_ = scene_.N > 0 ? static_cast<double>(scene_.N) : 1.0;
    ecb_ = scene_.E_cb > 0 ? scene_.E_cb : 1.0;
    verdict_.reason = "no block yet";
}

bool RhoCriterion::observe(const Sample& s) {
    if (decided_) return params_.early_stop;
    verdict_.t_decided = s.t;
    if (!have_prev_) {
        have_prev_ = true;
        prev_ = s;
        block_start_ = s;
        return false;
    }
    prev_ = s;
    thx_sum_ += 2.0 * s.E_x / (n_ * ecb_);
    thz_sum_ += 2.0 * s.E_z / (n_ * ecb_);
    ey_sum_ += s.E_y / (n_ * ecb_);
    ++block_samples_;
    const double coll = static_cast<double>(s.collisions - block_start_.collisions) / n_;
    if (coll >= params_.block_collisions) {
        close_block(s);
        decide(s);
    }
    return decided_ && params_.early_stop;
}

void RhoCriterion::close_block(const Sample& s) {
    Block b;
    b.t0 = block_start_.t;
    b.t1 = s.t;
    b.theta_x = thx_sum_ / block_samples_;
    b.theta_z = thz_sum_ / block_samples_;
    b.ey = ey_sum_ / block_samples_;
    const double dr = static_cast<double>(s.ruptures - block_start_.ruptures);
    const double dc = static_cast<double>(s.collisions - block_start_.collisions);
    b.rho = dc > 0 ? dr / dc : 0.0;
    b.ruptures = dr / n_;
    b.collisions = dc / n_;
    b.work = (s.work - block_start_.work) / (n_ * ecb_);
    b.dissipated = (s.dissipated - block_start_.dissipated) / (n_ * ecb_);
    b.work_cm = centre_of_mass_work(block_start_, s, n_) / (n_ * ecb_);
    b.bridges = static_cast<double>(s.bridges) / n_;
    b.cold = b.rho < params_.rho_arrest && b.theta_x < params_.theta_arrest && b.theta_z < params_.theta_arrest;
    b.hot = b.rho > params_.rho_flow;
    blocks_.push_back(b);
    block_start_ = s;
    thx_sum_ = thz_sum_ = ey_sum_ = 0;
    block_samples_ = 0;
}

bool RhoCriterion::arrested_window(std::string* why) const {
    const BlockWindow win = trailing_window(
        blocks_, [](const Block& b) { return b.cold; }, [](const Block& b) { return b.collisions; },
        params_.arrest_collisions, static_cast<std::size_t>(std::max(1, params_.arrest_blocks)));
    if (win.blocks == 0) return false;
    const std::size_t k = win.blocks;
    const auto first = blocks_.end() - static_cast<std::ptrdiff_t>(k);
    const double trend = relative_trend(first, blocks_.end());
    if (trend > params_.trend_tolerance) return false;
    // Unfed: the forcing's work over the window (centre-of-mass frame, per particle, in E_cb)
    // against the rattling energy 3 (theta_x + theta_z) / 4 (time-weighted over the window).
    double work = 0, rattle = 0, span = 0;
    for (auto b = first; b != blocks_.end(); ++b) {
        work += b->work_cm;
        rattle += 0.75 * (b->theta_x + b->theta_z) * (b->t1 - b->t0);
        span += b->t1 - b->t0;
    }
    if (!(span > 0)) return false;
    rattle /= span;
    const double budget = params_.unfed_budget * rattle;
    if (std::fabs(work) > budget) return false;
    if (why) {
        double th = 0, dr = 0, dc = 0;
        for (auto b = first; b != blocks_.end(); ++b) {
            th = std::max({th, b->theta_x, b->theta_z});
            dr += b->ruptures;
            dc += b->collisions;
        }
        const Block& last = blocks_.back();
        *why = "arrested: ruptures per collision " + fmt("%.2g", dr / dc) + " < " + fmt("%.3g", params_.rho_arrest) +
               " and 2E_x/(N E_cb), 2E_z/(N E_cb) <= " + fmt("%.2g", th) + " < " + fmt("%.3g", params_.theta_arrest) +
               " over " + fmt("%.0f", dc) + " collisions per particle since t = " + fmt("%g", first->t0) +
               ", unfed: the forcing's work " + fmt("%.2g", work) + " E_cb per particle <= the rattling energy " +
               fmt("%.2g", budget) + " (temperature trend " + fmt("%+.0f", 100 * trend) +
               "%; bridges/N = " + fmt("%.2f", last.bridges) + ", E_y/(N E_cb) = " + fmt("%.3g", last.ey) + ")";
    }
    return true;
}

bool RhoCriterion::flowing_window(bool early, bool* weak, std::string* why) const {
    if (weak) *weak = false;
    // The hot stretch at the end of the run, and whether it reaches back to the start (the
    // first block, the hot start itself, may be anything).
    auto hot = [](const Block& b) { return b.hot; };
    const Streak st = trailing_streak(blocks_, hot);
    const double streak = st.ruptures;
    const bool since_start = st.since_start;
    const BlockWindow win = trailing_window(
        blocks_, hot, [](const Block& b) { return b.ruptures; }, params_.flow_ruptures,
        static_cast<std::size_t>(std::max(2, params_.flow_blocks)));
    if (win.blocks == 0) return false;
    const double rup = win.amount;
    const std::size_t k = win.blocks;
    const auto first = blocks_.end() - static_cast<std::ptrdiff_t>(k);
    double thx = 0, ey = 0, w = 0, d = 0, dc = 0, dr = 0;
    double r1 = 0, c1 = 0, r2 = 0, c2 = 0;  // ruptures and collisions in the two halves (by ruptures)
    for (auto b = first; b != blocks_.end(); ++b) {
        thx += b->theta_x * (b->t1 - b->t0);
        ey += b->ey * (b->t1 - b->t0);
        w += b->work;
        d += b->dissipated;
        if (dr + 0.5 * b->ruptures < 0.5 * rup) {
            r1 += b->ruptures;
            c1 += b->collisions;
        } else {
            r2 += b->ruptures;
            c2 += b->collisions;
        }
        dr += b->ruptures;
        dc += b->collisions;
    }
    const double span = blocks_.back().t1 - first->t0;
    thx /= span;
    ey /= span;
    if (!(d > 0) || std::fabs(w - d) > params_.balance_tolerance * d) return false;
    if (c1 <= 0 || c2 <= 0) return false;
    const double rho1 = r1 / c1, rho2 = r2 / c2;
    if (rho2 < (1.0 - params_.trend_tolerance) * rho1 || rho1 < (1.0 - params_.trend_tolerance) * rho2) return false;
    const bool safe = thx >= params_.theta_safe;
    if (!safe && weak) *weak = true;
    if (early && (!safe || !since_start)) return false;
    if (!early && streak < params_.finish_streak_ruptures) return false;
    if (why) {
        const Block& last = blocks_.back();
        *why = std::string(safe ? "flowing" : "flowing (weak: 2E_x/(N E_cb) below " + fmt("%.3g", params_.theta_safe) +
                                                  ", still steady at t_max)") +
               ": ruptures per collision " + fmt("%.2g", dr / dc) + " (second half / first half " +
               fmt("%.2f", rho2 / rho1) + "), 2E_x/(N E_cb) = " + fmt("%.3g", thx) + ", work/dissipated = " +
               fmt("%.3f", w / d) + " over " + fmt("%.0f", dr) + " ruptures per particle since t = " +
               fmt("%g", first->t0) + (since_start ? ", hot since the start" : ", hot for the last " + fmt("%.0f", streak) + " ruptures per particle") + " (E_y/(N E_cb) = " + fmt("%.3g", ey) + ", bridges/N = " +
               fmt("%.2f", last.bridges) + ")";
    }
    return true;
}

std::string RhoCriterion::state_summary() const {
    if (blocks_.empty()) return "no complete block of " + fmt("%g", params_.block_collisions) + " collisions per particle";
    const Block& b = blocks_.back();
    std::size_t run = 0;
    for (auto it = blocks_.rbegin(); it != blocks_.rend() && it->hot == b.hot && it->cold == b.cold; ++it) ++run;
    const std::string kind = b.hot ? "hot" : b.cold ? "cold" : "in between";
    return "last block (t = " + fmt("%g", b.t0) + ".." + fmt("%g", b.t1) + ") " + kind + ": ruptures per collision " +
           fmt("%.2g", b.rho) + ", 2E_x/(N E_cb) = " + fmt("%.3g", b.theta_x) + ", 2E_z/(N E_cb) = " +
           fmt("%.3g", b.theta_z) + ", E_y/(N E_cb) = " + fmt("%.3g", b.ey) + "; " +
           fmt("%.0f", static_cast<double>(run)) + " such block(s) in a row";
}

void RhoCriterion::decide(const Sample& s) {
    if (const std::optional<Verdict> v = early_call(*this, s.t, verdict_.reason)) {
        decided_ = true;
        verdict_ = *v;
    }
}

Verdict RhoCriterion::finish(double t_end) {
    if (decided_) return verdict_;
    // A partial block at the end counts when it holds at least half a block of collisions.
    if (block_samples_ > 0 &&
        static_cast<double>(prev_.collisions - block_start_.collisions) / n_ >= 0.5 * params_.block_collisions) {
        close_block(prev_);
    }
    verdict_ = final_call(*this, t_end, params_.weak_flow_is_flowing);
    decided_ = true;
    return verdict_;
}

// ---------------------------------------------------------------------------------------------
// Both rules on one run.

ArrestCriterion::ArrestCriterion(const Scene& scene, const CriterionParams& params)
    : primary_(std::make_unique<EyStarCriterion>(scene, params.ey_star, params.early_stop)),
      second_(std::make_unique<RhoCriterion>(scene, params)),
      early_stop_(params.early_stop),
      wait_(params.stop_waits_for_second) {}
ArrestCriterion::~ArrestCriterion() = default;
ArrestCriterion::ArrestCriterion(ArrestCriterion&&) noexcept = default;
ArrestCriterion& ArrestCriterion::operator=(ArrestCriterion&&) noexcept = default;

bool ArrestCriterion::observe(const Sample& s) {
    const bool p = primary_->observe(s);
    const bool q = second_->observe(s);
    return early_stop_ && p && (q || !wait_ || primary_->verdict().outcome == Outcome::Flowing);
}

const Verdict& ArrestCriterion::verdict() const { return primary_->verdict(); }

Verdict ArrestCriterion::finish(double t_end) {
    second_->finish(t_end);
    return primary_->finish(t_end);
}

Verdict ArrestCriterion::second_opinion(double t_end) { return second_->finish(t_end); }

Rejudgement judge_samples(const Scene& scene, const std::vector<Sample>& samples, const CriterionParams& params) {
    ArrestCriterion c(scene, params);
    Rejudgement r;
    double t_end = 0;
    for (const Sample& s : samples) {
        t_end = s.t;
        if (c.observe(s)) {
            r.t_stop = s.t;
            break;
        }
    }
    // As run_to_result closes a run (finish keeps a call already made).
    r.primary = c.finish(t_end);
    r.second = c.second_opinion(t_end);
    return r;
}

}  // namespace wetsweep
