// The arrest criterion: is a run flowing, arrested, or not yet decided? It watches the
// samples of one engine run as they come (Engine::run's on_sample callback) and says when
// the outcome is plain enough to stop the run early. Thresholds are scene-relative (energies
// per particle in units of E_cb, times in units of the run's own time scales), never
// absolute numbers. The full rule and its reasons are documented in outcome.cpp and the
// README.
#pragma once

#include <string>

#include "engine/engine.hpp"
#include "engine/scene.hpp"

namespace wetsweep {

enum class Outcome { Flowing, Arrested, Undecided };
const char* to_string(Outcome o);            // "flowing", "arrested", "undecided"
bool outcome_from_string(const std::string& s, Outcome& o);

struct CriterionParams {
    bool early_stop = true;  // false: never stop before t_max (the verdict is still given at the end)
    // further knobs (thresholds, windows) are added here by the criterion's author, each
    // with its unit and the reason for its value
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
    Scene scene_;
    CriterionParams params_;
    Verdict verdict_;
    // state of the rule (windows, running statistics) goes here
};

}  // namespace wetsweep
