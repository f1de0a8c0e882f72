// The arrest criteria: is a run flowing, arrested, or not yet decided? They watch the samples
// of one engine run as they come (Engine::run's on_sample callback) and say when the outcome
// is plain enough to stop the run early. Two rules judge every run:
//   - the primary, EyStarCriterion (orchestrator/ey_star_criterion.*), decides on the
//     literature's order parameter in the bed's centre-of-mass frame, E_y*, with the cosine
//     amplitude c1 of v_y(x), the rupture rate and the energy budget;
//   - the second opinion, RhoCriterion (the rule landed first), decides on the rupture
//     fraction rho and the transverse temperatures (every value explained in outcome.cpp).
// ArrestCriterion runs both: its verdict is the primary's, second_opinion() the other's.
// Thresholds are scene-relative (energies per particle in units of E_cb, rates per
// collision, windows counted in the bed's own collisions and ruptures per particle).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "engine/scene.hpp"

namespace wetsweep {

enum class Outcome { Flowing, Arrested, Undecided };
const char* to_string(Outcome o);            // "flowing", "arrested", "undecided"
bool outcome_from_string(const std::string& s, Outcome& o);

// What both rules share: how samples are grouped into blocks and blocks into the windows that
// decide, and when a flowing call may come before t_max. Each rule's file explains the values
// for its own tests (ey_star_criterion.cpp, outcome.cpp); the defaults are the same for both.
struct WindowParams {
    // Blocks: the samples are grouped into blocks of at least this many core collisions per
    // particle (4-7 time units at L = 8..20, h = 3..5); every test is made on blocks.
    double block_collisions = 100;
    // Arrested: the last arrest_collisions collisions per particle (at least arrest_blocks
    // blocks) all pass the rule's arrest test, their trend within trend_tolerance.
    double arrest_collisions = 400;
    int arrest_blocks = 4;
    // Flowing window: the last flow_ruptures ruptures per particle (at least flow_blocks
    // blocks) all pass the rule's flow test, the energy budget closed within balance_tolerance
    // (|work - dissipated| <= balance_tolerance * dissipated), its two halves within
    // trend_tolerance of each other.
    double flow_ruptures = 150;
    int flow_blocks = 4;
    double balance_tolerance = 0.1;
    // Relative change allowed: rise of an arrest window's level (least-squares slope times its
    // span), and difference between a flowing window's two halves.
    double trend_tolerance = 0.15;
    // Flowing before t_max only with a margin from the fold of the flowing branch (2E_x/(N E_cb)
    // >= theta_safe) in a bed flowing since the start; at t_max after a flowing stretch of
    // finish_streak_ruptures per particle; a weak flow there (below theta_safe) counts only if
    // weak_flow_is_flowing (otherwise it is undecided).
    double theta_safe = 1.1;
    double finish_streak_ruptures = 300;
    bool weak_flow_is_flowing = true;
};

// The primary rule (E_y*); ey_star_criterion.cpp explains each value and orchestrator/README.md
// the reasoning. Energies per particle in units of E_cb: e_perp = (E_x + E_z) / (2 N E_cb), the
// rattling energy of one direction; e_y* = E_y* / (N E_cb).
struct EyStarParams : WindowParams {
    // Rattling block: e_y* <= rattle_ratio * e_perp (equipartition gives 1) and the rattling
    // colder than the bonds, 2 e_perp <= theta_bond (a hot gas is no network).
    double rattle_ratio = 2;
    double theta_bond = 0.4;
    // Arrested also needs the network frozen: the ruptures over the window have dissipated no
    // more than frozen_budget times the rattling kinetic energy the bed holds (2 e_perp + e_y*
    // per particle), i.e. nothing had to feed them.
    double frozen_budget = 1.0;
    // Flowing block: sign(F) c1 at least c1_sigmas standard deviations of its thermal noise
    // (2 sqrt(E_y*) / N per sample, over the block's samples) above zero.
    double c1_sigmas = 5;
};

// Every threshold of the rho rule; outcome.cpp explains each value. Per block of samples:
//   rho     = ruptures / core collisions, the fraction of contacts that end in a rupture;
//   theta_a = 2 E_a / (N E_cb) for a = x, z: kinetic energy per particle along a in units of
//             E_cb (a granular temperature; E_y is not used for the call, see outcome.cpp).
struct CriterionParams : WindowParams {
    bool early_stop = true;  // false: never stop before t_max (the verdict is still given at the end)
    // Cold block: rho < rho_arrest and theta_x, theta_z < theta_arrest.
    double rho_arrest = 0.025;
    double theta_arrest = 0.4;
    // Arrested also needs the window unfed: the forcing's centre-of-mass-frame work over it is
    // at most unfed_budget times the rattling energy the bed holds (3 (E_x + E_z) / (2N) per
    // particle). A static load does no work; a cold bed the forcing keeps working on is a
    // plug-like flow or a creep (the large beds, outcome.cpp).
    double unfed_budget = 1.0;
    // Hot block: rho > rho_flow (the flowing window's halves compare rho).
    double rho_flow = 0.05;

    EyStarParams ey_star;  // the primary rule's (early_stop above applies to both)
    // An early arrest call waits until the second opinion has decided too (or t_max), so that
    // every arrested run carries two real verdicts; false: stop on the primary's call alone. A
    // flowing call stops the run at once whatever this says: it never changes the answer at the
    // horizon, and waiting for the rho rule after it cost 8-12% of the CPU at L = 30 and 40
    // (flows called at t = 150-290 run on to t_max with the rho rule undecided). The second
    // opinion of such a run is what it said by the stop.
    bool stop_waits_for_second = true;
};

struct Verdict {
    Outcome outcome = Outcome::Undecided;
    double t_decided = 0;  // time of the sample at which it was decided (t_end if undecided)
    std::string reason;    // one line a physicist can read, e.g. "E_y/(N E_cb) below 1e-3 since t = 40"
};

// The rule landed first: the rupture fraction rho and the transverse temperatures.
class RhoCriterion {
public:
    RhoCriterion(const Scene& scene, const CriterionParams& params = {});
    // Feeds the next sample (in time order). Returns true when the run may stop now: the
    // outcome is decided and early stopping is on.
    bool observe(const Sample& s);
    // The verdict so far; call finish() at the end of a run that reached t_max.
    const Verdict& verdict() const { return verdict_; }
    // Closes the run at t_end: a run still undecided stays undecided (never counted as arrested).
    Verdict finish(double t_end);

private:
    // One block of samples: means and increments over it, in scene units.
    struct Block {
        double t0 = 0, t1 = 0;        // times of the samples that open and close it
        double theta_x = 0, theta_z = 0;  // means of 2 E_x / (N E_cb), 2 E_z / (N E_cb)
        double ey = 0;                // mean of E_y / (N E_cb) (reported only)
        double rho = 0;               // ruptures / collisions
        double ruptures = 0, collisions = 0;  // per particle
        double work = 0, dissipated = 0;      // in units of N E_cb
        double work_cm = 0;           // work - change of P_y^2 / 2N (the rigid slide's share out), N E_cb
        double bridges = 0;           // per particle, at its end
        bool cold = false, hot = false;
    };
    template <class Rule>
    friend std::optional<Verdict> early_call(const Rule&, double, std::string&);
    template <class Rule>
    friend Verdict final_call(const Rule&, double, bool);
    void close_block(const Sample& s);
    void decide(const Sample& s);
    bool arrested_window(std::string* why) const;
    // early: the test for a call before t_max, else the one at t_max. weak: set when the
    // window qualifies but its mean theta_x is below theta_safe.
    bool flowing_window(bool early, bool* weak, std::string* why) const;
    std::string state_summary() const;

    Scene scene_;
    CriterionParams params_;
    Verdict verdict_;
    bool decided_ = false;

    double n_ = 1, ecb_ = 1;  // N and E_cb of the scene
    bool have_prev_ = false;
    Sample prev_{};            // last sample seen
    Sample block_start_{};     // sample that opened the current block
    double thx_sum_ = 0, thz_sum_ = 0, ey_sum_ = 0;
    int block_samples_ = 0;
    std::vector<Block> blocks_;
};

class EyStarCriterion;

// Both rules on one run: the primary (E_y*) decides, the rho rule gives a second opinion.
class ArrestCriterion {
public:
    ArrestCriterion(const Scene& scene, const CriterionParams& params = {});
    ~ArrestCriterion();
    ArrestCriterion(ArrestCriterion&&) noexcept;
    ArrestCriterion& operator=(ArrestCriterion&&) noexcept;
    // Feeds both. True when the run may stop: the primary has decided and early stopping is
    // on (and, after an arrest call, the second has decided too, if stop_waits_for_second).
    bool observe(const Sample& s);
    const Verdict& verdict() const;  // the primary's
    Verdict finish(double t_end);    // closes both (idempotent); returns the primary's
    // The rho rule's verdict, closed at t_end if it has not decided by then (idempotent).
    Verdict second_opinion(double t_end);

private:
    std::unique_ptr<EyStarCriterion> primary_;
    std::unique_ptr<RhoCriterion> second_;
    bool early_stop_ = true, wait_ = true;
};

// A recorded run judged again by today's rules (`wetsweep judge`): its samples fed in order to
// both, stopped where the run loop would have stopped (early_stop), else closed at the last
// sample. A series that ended before a rule decides leaves that rule undecided: a replay sees
// no further than the run went.
struct Rejudgement {
    Verdict primary, second;
    double t_stop = -1;  // the sample at which the run would have stopped; < 0: not before its end
};
Rejudgement judge_samples(const Scene& scene, const std::vector<Sample>& samples, const CriterionParams& params = {});

}  // namespace wetsweep
