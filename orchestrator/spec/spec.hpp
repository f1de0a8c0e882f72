// Study specs: the JSON a user submits, validated into the list of grid points the daemon
// estimates F_ex at. The format is documented in studies/SPEC.md and in
// studies/study.schema.json; every error names its field (a JSON path such as
// "grid.h.steps", "points[3].h", or "grid (L=10, h=0.5, E_cb=0.375, s_cb=0.0625).h" for a
// grid point) and the reason. Uses the JSON library's forward header only.
#pragma once

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "engine/scene.hpp"
#include "orchestrator/measure/estimator.hpp"
#include "orchestrator/measure/horizons.hpp"
#include "orchestrator/measure/outcome.hpp"

namespace wetsweep {

// The default of protocol.max_undecided_share, and the share a stored point written before the
// key existed is held to: a point's F_ex should rest on runs it judged, and an undecided run
// near F_ex is the one that says most once it is decided.
constexpr double kDefaultMaxUndecidedShare = 0.1;
// The allowed range of protocol.w_rel_min, the floor of the prior over the step's relative
// width (estimator.hpp; studies/coverage/README.md measures what a floor does to coverage).
constexpr double kWRelMinLow = 1e-4, kWRelMinHigh = 0.1;

// What a point measures: Observable (orchestrator/measure/horizons.hpp).

// A point's part in its study's location prior (PointSpec::location_prior).
enum class LocationPriorRole { Off, Pilot, FromPilots };

// One grid point: the scene of its runs without F (scene.F = 0; scene.seed is the point's
// seed, from which the estimator derives each run's seed), how to estimate F_ex there, and
// how to judge each run.
struct PointSpec {
    Scene scene;                 // complete and valid (N, H filled in), F = 0
    EstimatorSettings settings;  // tolerance, budget, method, F_guess, max_runs
    CriterionParams criterion;
    int batch = 2;               // runs proposed together per round (the estimator's k)
    double t_max_long = 0;       // undecided runs may be continued up to this horizon (>= scene.t_max;
                                 // equal to it: never continued)
    // A point whose interval meets its tolerance while more than this share of its runs are
    // undecided continues them before it stops (the daemon; issue 15's "at most 10% undecided").
    double max_undecided_share = kDefaultMaxUndecidedShare;
    // protocol.w_prior = "study": the prior over the step's width is learned from the study's
    // other points (estimator.hpp, fit_width_prior) and frozen into the point once they are all
    // pilots (the daemon); until then settings.w_prior is flat. Frozen: settings.w_prior is it.
    bool w_prior_study = false;
    bool w_prior_frozen = false;
    // protocol.location_prior = "study": where the step is expected is learned from the study's
    // finished points (estimator.hpp, LocationPrior; fits.hpp, predict_F_ex). The study's cheapest
    // points are its pilots (Pilot: measured from F_guess as without the key); every other point
    // (FromPilots) waits, with no run, until the pilots have finished, then starts from the
    // prediction frozen into its settings (settings.location; not given when none could be made,
    // location_model then says why).
    LocationPriorRole location_prior = LocationPriorRole::Off;
    bool location_frozen = false;
    std::string location_model;  // frozen: the fit it came from, or why there was none
    // A point built by hand (or read from a row without the key) measures the verdicts; a spec's
    // protocol sets it (PointSettings::observable, default ArrestByHorizon).
    Observable observable = Observable::Verdict;
    // Set when the point started from the runs of a finished point of another study that
    // measures the same thing (point.hpp, same_measurement): which one, for the point's message
    // ("the same point of study NAME": a name survives an import, ids may not).
    std::string runs_from;
    // How the point is measured, as measure/ takes it (horizons.hpp).
    PointProtocol protocol() const { return {settings, scene.seed, observable, scene.t_max, t_max_long, batch}; }
};

// The settings of a point besides its scene: how F_ex is estimated there, how each run is
// judged, how many runs a round has. One schema, read by the same code with the same errors,
// for a study spec's protocol and a `wetsweep threshold` point file (studies/SPEC.md, Protocol).
struct PointSettings {
    EstimatorSettings estimator;  // its F_guess is set per point by apply_to
    CriterionParams criterion;
    int batch = 2;
    bool F_guess_given = false, F_guess_L_given = false;
    double F_guess = 0;           // F_guess: the same first amplitude at every point
    double F_guess_L = 10;        // else F_guess = F_guess_L / L (1 at L = 10, the estimator's own default)
    double t_max_long = 0;        // 0: 4 t_max
    double max_undecided_share = kDefaultMaxUndecidedShare;
    bool w_prior_study = false;   // w_prior: "flat" (false) or "study"
    bool location_prior_study = false;  // location_prior: "flat" (false) or "study" (roles: parse_spec)
    Observable observable = Observable::ArrestByHorizon;
    // Fills p.settings, p.criterion, p.batch and p.t_max_long for the point's L (p.scene must be set).
    void apply_to(PointSpec& p) const {
        p.settings = estimator;
        p.settings.F_guess = F_guess_given ? F_guess : F_guess_L / p.scene.L;
        p.criterion = criterion;
        p.batch = batch;
        p.t_max_long = t_max_long > 0 ? t_max_long : 4 * p.scene.t_max;
        p.max_undecided_share = max_undecided_share;
        p.w_prior_study = w_prior_study;
        p.observable = observable;
    }
};

struct StudySpec {
    std::string name;
    std::string description;        // free text, "" when not given
    int priority = 1;               // share of the workers relative to other studies (>= 1)
    std::uint64_t seed = 1;         // the study's base seed (protocol.seed)
    std::vector<PointSpec> points;  // in a canonical order (the grid's, or the list's)
};

struct SpecLimits {
    std::size_t max_points = 1000;      // a grid (or list) above this is refused
    std::size_t max_bytes = 1u << 20;   // parse_spec_text: longer text is refused
    int max_depth = 64;                 // parse_spec_text: deeper nesting is refused before parsing
    std::size_t max_errors = 100;       // errors listed; beyond, one last error counts the rest
};

struct SpecParse {
    StudySpec spec;
    std::vector<FieldError> errors;  // empty: spec usable (spec.points is empty otherwise)
};

SpecParse parse_spec(const nlohmann::json& j, const SpecLimits& limits = {});
SpecParse parse_spec_text(const std::string& text, const SpecLimits& limits = {});
// Text to JSON as a spec (and any JSON body of the API) is read: the size (max_bytes) and the
// nesting (max_depth) checked before parsing, duplicate keys refused (the library would keep
// the last one silently), the library's messages made ASCII. Errors of the JSON itself have the
// field "(json)" (then `out` is unset); a duplicate key's names its path (then `out` holds the
// parsed text, its last value kept).
std::vector<FieldError> parse_json_text(const std::string& text, const SpecLimits& limits, nlohmann::json& out);

// "" when no array or object of the text is nested deeper than max_depth, else the reason
// (naming the limit and the byte). One pass, no parsing: run before any parser sees the text.
std::string json_depth_error(const std::string& text, int max_depth);

// The bounds of every JSON value the store holds (a study's spec, a point's settings, a run's
// scene, summary, series and continuations) wherever it comes from (a submission, the daemon,
// an archive, an older store), checked where it is written and where it is read: the copy,
// comparison and dump of the JSON library recurse, so a value nested a million levels deep
// overflows the stack of whoever reads it. The real ones are far below: specs and point
// settings nest 4 levels, series 2; the longest series of the committed results is 288 KB.
// The depth is a submission's (SpecLimits::max_depth), so every spec accepted can be read.
constexpr std::size_t kStoredJsonMaxBytes = 16u << 20;
constexpr int kStoredJsonMaxDepth = 64;
// "" when text is within those bounds, else the reason naming the limit. Does not parse.
std::string stored_json_error(const std::string& text);
// A stored value parsed within those bounds; discarded (is_discarded()) when it is outside them
// or is not JSON, with the reason in *why.
nlohmann::json parse_stored_json(const std::string& text, std::string* why = nullptr);

// The seed of the point (L, h, E_cb, s_cb) in a study of base seed `base`, from the IEEE 754
// bit patterns b(x) of the values:
//     z = splitmix64(base); z = splitmix64(z ^ b(L)); z = splitmix64(z ^ b(h));
//     z = splitmix64(z ^ b(E_cb)); seed = splitmix64(z ^ b(s_cb))
// The same point and base seed give the same seed in every study (so the store can share its
// runs); each step is a bijection, so points that differ in one parameter never collide.
std::uint64_t point_seed(std::uint64_t base, double L, double h, double E_cb, double s_cb);

// "L=10, h=5, E_cb=0.375, s_cb=0.0625" (shortest round-trip decimals).
std::string point_label(const PointSpec& p);

// The point's parameters for the store and the API:
// {"L", "h", "E_cb", "s_cb", "aspect", "H", "N", "seed"}.
nlohmann::json spec_point_json(const PointSpec& p);

// A study's priority (its share of the workers): the spec's "priority", and the body of
// PATCH /api/studies/{id}. read_priority checks v as the spec does; false with an error for
// field "priority" appended to errors otherwise.
constexpr int kMinPriority = 1, kMaxPriority = 100;
bool read_priority(const nlohmann::json& v, int& out, std::vector<FieldError>& errors);

// One line per error: "error: spec field 'grid.h.steps': must be ...".
std::string format_spec_errors(const std::vector<FieldError>& errors);

// The point file of `wetsweep threshold`: one object holding the scene keys of `wetsweep run`
// except F, and the point settings under the protocol's names (`budget`, the old name of
// cpu_budget_s, is still read). Its `seed` is a base seed like protocol.seed, mixed with the
// point's values by point_seed, so a point file and a one-point study with the same seed make
// the same runs. Errors name the key ("tolerance", "L", ...).
struct PointFileParse {
    PointSpec point;                 // point.scene.seed is the mixed seed
    std::uint64_t base_seed = 1;     // the seed as written
    std::vector<FieldError> errors;  // empty: point usable
};
PointFileParse parse_point_file(const std::string& text);

}  // namespace wetsweep
