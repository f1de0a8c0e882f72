// The primary arrest criterion: decides on E_y*, the kinetic energy along the force in the
// bed's centre-of-mass frame, with the cosine amplitude c1 of v_y(x), the rupture rate and the
// energy budget (the rule and every value: ey_star_criterion.cpp; the reasoning:
// orchestrator/README.md). Used through ArrestCriterion (outcome.hpp).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "engine/scene.hpp"
#include "orchestrator/measure/outcome.hpp"

namespace wetsweep {

class EyStarCriterion {
public:
    EyStarCriterion(const Scene& scene, const EyStarParams& params = {}, bool early_stop = true);
    // Feeds the next sample (in time order); true when the outcome is decided and early_stop is on.
    bool observe(const Sample& s);
    const Verdict& verdict() const { return verdict_; }
    // Closes the run at t_end (idempotent): a run still undecided stays undecided.
    Verdict finish(double t_end);

private:
    // One block of samples, per particle in units of E_cb (c1 in units of velocity).
    struct Block {
        double t0 = 0, t1 = 0;
        double e_perp = 0;     // mean (E_x + E_z) / (2 N E_cb)
        double theta_x = 0;    // mean 2 E_x / (N E_cb)
        double e_ystar = 0;    // mean E_y* / (N E_cb)
        double c1 = 0;         // mean c1, signed along the force
        double c1_noise = 0;   // thermal standard deviation of that mean
        double ruptures = 0, collisions = 0;  // per particle
        double work = 0, dissipated = 0;      // centre-of-mass-frame work and E_cb x ruptures, per N E_cb
        double bridges = 0;    // per particle, at its end
        bool rattling = false, flowing = false;
    };
    template <class Rule>
    friend std::optional<Verdict> early_call(const Rule&, double, std::string&);
    template <class Rule>
    friend Verdict final_call(const Rule&, double, bool);
    void close_block(const Sample& s);
    void decide(const Sample& s);
    bool arrested_window(std::string* why) const;
    bool flowing_window(bool early, bool* weak, std::string* why) const;
    std::string state_summary() const;

    EyStarParams p_;
    bool early_stop_ = true;
    double n_ = 1, ecb_ = 1, sign_ = 1;
    Verdict verdict_;
    bool decided_ = false;
    bool have_prev_ = false;
    Sample prev_{}, block_start_{};
    double perp_sum_ = 0, thx_sum_ = 0, ey_sum_ = 0, c1_sum_ = 0;
    int block_samples_ = 0;
    std::vector<Block> blocks_;
};

}  // namespace wetsweep
