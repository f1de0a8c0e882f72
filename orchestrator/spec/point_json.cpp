#include "orchestrator/spec/point_json.hpp"

#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "orchestrator/spec/scene_json.hpp"

namespace wetsweep {

using nlohmann::json;

std::string point_spec_json(const PointSpec& p) {
    const EstimatorSettings& s = p.settings;
    json j = {{"scene", scene_to_input_json(p.scene)},
              {"estimator",
               {{"method", s.method == EstimatorMethod::Adaptive ? "adaptive" : "bisection"},
                {"F_guess", s.F_guess},
                {"tolerance", s.tolerance},
                {"cpu_budget_s", s.cpu_budget_s},
                {"max_runs", s.max_runs},
                {"cost_aware", s.cost_aware}}},
              {"early_stop", p.criterion.early_stop},
              {"batch", p.batch},
              {"t_max_long", p.t_max_long},
              {"max_undecided_share", p.max_undecided_share}};
    // The seed is a uint64: kept exact as an unsigned JSON integer.
    j["scene"]["seed"] = p.scene.seed;
    // Written when not the verdicts: a row without the key is a point stored before it.
    if (p.observable == Observable::ArrestByHorizon) j["observable"] = "arrest_by_horizon";
    // Written only when not the default, so a default point's row is what it always was.
    if (s.w_rel_min != EstimatorSettings{}.w_rel_min) j["estimator"]["w_rel_min"] = s.w_rel_min;
    // Written only when not flat, so a flat point's row is what it always was.
    if (p.w_prior_study) {
        json& e = j["estimator"];
        e["w_prior"] = "study";
        if (p.w_prior_frozen) {
            const WidthPrior& w = s.w_prior;
            e["w_prior_frozen"] = w.flat ? json{{"points", w.points}}
                                         : json{{"points", w.points},
                                                {"ln_mean", w.ln_mean},
                                                {"ln_sd", w.ln_sd},
                                                {"flat_weight", w.flat_weight}};
        }
    }
    // Written only for a study with a location prior, likewise.
    if (p.location_prior != LocationPriorRole::Off) {
        json& e = j["estimator"];
        e["location_prior"] = p.location_prior == LocationPriorRole::Pilot ? "pilot" : "study";
        if (p.location_frozen) {
            const LocationPrior& l = s.location;
            e["location_prior_frozen"] = l.given ? json{{"points", l.points},
                                                        {"model", p.location_model},
                                                        {"F", l.F},
                                                        {"ln_sd", l.ln_sd},
                                                        {"w_rel", l.w_rel}}
                                                 : json{{"points", l.points}, {"none", p.location_model}};
        }
    }
    // Written only for a point that started from a twin's runs, likewise.
    if (!p.runs_from.empty()) j["runs_from"] = p.runs_from;
    return j.dump();
}

PointSpec point_spec_from_json(const std::string& text) {
    PointSpec p;
    try {
        std::string why;
        const json j = parse_stored_json(text, &why);
        if (j.is_discarded()) throw std::runtime_error("stored point is damaged: " + why);
        json scene = j.at("scene");
        scene["F"] = 0.0;
        SceneParse sp = parse_scene(scene);
        if (!sp.errors.empty()) throw std::runtime_error("stored point has a bad scene: " + format_errors(sp.errors));
        p.scene = sp.scene;
        const json& e = j.at("estimator");
        p.settings.method = e.at("method") == "bisection" ? EstimatorMethod::Bisection : EstimatorMethod::Adaptive;
        p.settings.F_guess = e.at("F_guess").get<double>();
        p.settings.tolerance = e.at("tolerance").get<double>();
        p.settings.cpu_budget_s = e.at("cpu_budget_s").get<double>();
        p.settings.max_runs = e.at("max_runs").get<int>();
        // Rows written before cost_aware was a setting ran with the estimator's default.
        p.settings.cost_aware = e.value("cost_aware", EstimatorSettings{}.cost_aware);
        // Rows without the key ran with the estimator's floor (it is stored only when not that).
        p.settings.w_rel_min = e.value("w_rel_min", EstimatorSettings{}.w_rel_min);
        p.w_prior_study = e.value("w_prior", std::string("flat")) == "study";
        if (p.w_prior_study && e.contains("w_prior_frozen")) {
            const json& f = e.at("w_prior_frozen");
            p.w_prior_frozen = true;
            WidthPrior& w = p.settings.w_prior;
            w.points = f.at("points").get<int>();
            w.flat = !f.contains("ln_mean");
            if (!w.flat) {
                w.ln_mean = f.at("ln_mean").get<double>();
                w.ln_sd = f.at("ln_sd").get<double>();
                w.flat_weight = f.at("flat_weight").get<double>();
            }
        }
        const std::string role = e.value("location_prior", std::string("flat"));
        if (role == "pilot") p.location_prior = LocationPriorRole::Pilot;
        else if (role == "study") p.location_prior = LocationPriorRole::FromPilots;
        else if (role != "flat")
            throw std::runtime_error("stored point has location_prior '" + role + "', not pilot, study or flat");
        if (p.location_prior != LocationPriorRole::Off && e.contains("location_prior_frozen")) {
            const json& f = e.at("location_prior_frozen");
            p.location_frozen = true;
            LocationPrior& l = p.settings.location;
            l.points = f.at("points").get<int>();
            l.given = f.contains("F");
            if (l.given) {
                l.F = f.at("F").get<double>();
                l.ln_sd = f.at("ln_sd").get<double>();
                l.w_rel = f.at("w_rel").get<double>();
                p.location_model = f.at("model").get<std::string>();
            } else {
                p.location_model = f.value("none", std::string());
            }
        }
        p.criterion.early_stop = j.at("early_stop").get<bool>();
        p.batch = j.at("batch").get<int>();
        // Points stored before the key are read with its default, 4 t_max, the protocol of
        // every point since (until round 7 they never continued a run: a point of section (a)
        // at L = 30 stopped with 4 of its 20 runs undecided although they could have gone on).
        p.t_max_long = std::max(p.scene.t_max, j.value("t_max_long", 4 * p.scene.t_max));
        // Rows written before the key are held to the default share (the rule is the stop
        // rule of every point now; the daemon reopens a finished one it would not have stopped).
        p.max_undecided_share = j.value("max_undecided_share", kDefaultMaxUndecidedShare);
        // Rows written before the key measured F_ex from the verdicts.
        const std::string obs = j.value("observable", std::string("verdict"));
        if (obs == "arrest_by_horizon") p.observable = Observable::ArrestByHorizon;
        else if (obs == "verdict") p.observable = Observable::Verdict;
        else throw std::runtime_error("stored point has observable '" + obs + "', not arrest_by_horizon or verdict");
        p.runs_from = j.value("runs_from", std::string());
    } catch (const json::exception& ex) {
        throw std::runtime_error(std::string("stored point is damaged: ") + ex.what());
    }
    return p;
}

double stored_box_height(const std::string& text) {
    const json j = parse_stored_json(text);
    if (j.is_object() && j.contains("scene") && j["scene"].is_object()) {
        const json& s = j["scene"];
        if (s.contains("H") && s["H"].is_number()) return s["H"].get<double>();
    }
    return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace wetsweep
