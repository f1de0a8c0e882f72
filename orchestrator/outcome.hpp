// The arrest criterion: is a run flowing, arrested, or not yet decided? It watches the
// samples of one engine run as they come (Engine::run's on_sample callback) and says when
// the outcome is plain enough to stop the run early. Thresholds are scene-relative (energies
// per particle in units of E_cb, rates per collision, windows counted in the bed's own
// collisions and ruptures per particle), never absolute numbers. The full rule and the
// reasons for every value are documented at the top of outcome.cpp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "engine/scene.hpp"

namespace wetsweep {

enum class Outcome { Flowing, Arrested, Undecided };
const char* to_string(Outcome o);            // "flowing", "arrested", "undecided"
bool outcome_from_string(const std::string& s, Outcome& o);

// Every threshold of the rule; outcome.cpp explains each value. Per block of samples:
//   rho     = ruptures / core collisions, the fraction of contacts that end in a rupture;
//   theta_a = 2 E_a / (N E_cb) for a = x, z: kinetic energy per particle along a in units of
//             E_cb (a granular temperature; E_y is not used for the call, see outcome.cpp).
struct CriterionParams {
    bool early_stop = true;  // false: never stop before t_max (the verdict is still given at the end)

    // Blocks: the samples are grouped into blocks of at least this many core collisions per
    // particle (4-7 time units at L = 8..20, h = 3..5); every test below is made on blocks.
    double block_collisions = 100;

    // Cold block: rho < rho_arrest and theta_x, theta_z < theta_arrest.
    double rho_arrest = 0.025;
    double theta_arrest = 0.4;
    // Arrested: the last arrest_collisions collisions per particle (at least arrest_blocks
    // blocks) all cold, and their temperature not rising by more than trend_tolerance.
    double arrest_collisions = 400;
    int arrest_blocks = 4;

    // Hot block: rho > rho_flow.
    double rho_flow = 0.05;
    // Flowing window: the last flow_ruptures ruptures per particle (at least flow_blocks
    // blocks) all hot, their energy budget closed (|work - dissipated| <= balance_tolerance *
    // dissipated), and rho over their second half within a factor (1 - trend_tolerance) of rho
    // over their first half (neither declining nor still rising).
    double flow_ruptures = 150;
    int flow_blocks = 4;
    double balance_tolerance = 0.1;
    // Flowing before t_max: a flowing window whose mean theta_x >= theta_safe, in a bed that
    // has been hot in every block since the start. A steady flow below theta_safe (near the
    // fold of the flowing branch, where it may still arrest) and a bed that has faltered
    // (crept, stuck and slipped, started late) are never called early.
    double theta_safe = 1.1;
    // Flowing at t_max: a flowing window at the end of a hot stretch of at least
    // finish_streak_ruptures ruptures per particle; a weak one (below theta_safe) counts only
    // if weak_flow_is_flowing (otherwise it is undecided).
    double finish_streak_ruptures = 300;
    bool weak_flow_is_flowing = true;

    // Relative change allowed: rise of a cold window's temperature (least-squares slope times
    // its span), and difference between the rho of a flowing window's two halves.
    double trend_tolerance = 0.15;
};

struct Verdict {
    Outcome outcome = Outcome::Undecided;
    double t_decided = 0;  // time of the sample at which it was decided (t_end if undecided)
    std::string reason;    // one line a physicist can read, e.g. "E_y/(N E_cb) below 1e-3 since t = 40"
};

class ArrestCriterion {
public:
    ArrestCriterion(const Scene& scene, const CriterionParams& params = {});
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
        double bridges = 0;           // per particle, at its end
        bool cold = false, hot = false;
    };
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

}  // namespace wetsweep
