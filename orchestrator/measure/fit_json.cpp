// FitReport -> JSON; the shape is documented in fit_json.hpp.
#include "orchestrator/measure/fit_json.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

namespace wetsweep {

namespace {

using nlohmann::json;

// JSON has no NaN or infinity; a number that does not exist is null.
json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json constant_json(const FitConstant& c) {
    return {{"name", c.name},
            {"value", number(c.value)},
            {"stderr", number(c.std_error)},
            {"stderr_plain", number(c.std_error_plain)},
            {"lo95", number(c.lo95)},
            {"hi95", number(c.hi95)},
            {"identified", c.identified},
            {"has_error", c.has_error}};
}

json fit_json(const Fit& f) {
    json constants = json::array();
    for (const FitConstant& c : f.constants) constants.push_back(constant_json(c));
    json residuals = json::array();
    for (const FitResidual& r : f.residuals)
        residuals.push_back({{"id", r.id},
                             {"x", number(r.x)},
                             {"y", number(r.y)},
                             {"sigma", number(r.sigma)},
                             {"prediction", number(r.prediction)},
                             {"prediction_error", number(r.prediction_error)},
                             {"residual", number(r.residual)},
                             {"normalized", number(r.normalized)}});
    json j = {{"model", f.model},
              {"formula", f.formula},
              {"ok", f.ok},
              {"solved", f.solved},
              {"message", f.message},
              {"n_used", f.n_used},
              {"used_ids", f.used_ids},
              {"excluded", f.excluded},
              {"rank", f.rank},
              {"dof", f.dof},
              {"chi2", number(f.chi2)},
              {"chi2_red", number(f.chi2_red)},
              {"p_fit", number(f.p_fit)},
              {"r2", number(f.r2)},
              {"error_scale", number(f.error_scale)},
              {"constants", constants},
              {"residuals", residuals}};
    if (f.section.varied.empty()) return j;

    const SectionInfo& s = f.section;
    j["varied"] = s.varied;
    json fixed = json::object();
    for (const auto& [name, value] : s.fixed) fixed[name] = number(value);
    j["fixed"] = fixed;
    const FitConstant* intercept = f.constant("intercept");
    const FitConstant* slope = f.constant("slope");
    if (intercept && slope && intercept->identified && slope->identified && std::isfinite(s.x_min)) {
        j["line"] = {{"x", {s.x_min, s.x_max}},
                     {"y", {number(intercept->value + slope->value * s.x_min),
                            number(intercept->value + slope->value * s.x_max)}}};
    } else {
        j["line"] = nullptr;
    }
    if (s.varied == "L") {
        j["mean"] = constant_json(s.mean);
        j["slope_zero"] = {{"tested", s.slope_tested},
                           {"consistent", s.slope_consistent_with_zero},
                           {"p", number(s.slope_p)},
                           {"verdict", s.slope_verdict}};
    }
    return j;
}

json finite_size_json(const FiniteSizeFit& fs) {
    const SectionInfo& s = fs.linear.section;
    json fixed = json::object();
    for (const auto& [name, value] : s.fixed) fixed[name] = number(value);
    json band = json::array();
    for (const FiniteSizeBandPoint& b : fs.band)
        band.push_back({{"inv_L", number(b.inv_L)}, {"y", number(b.y)}, {"lo95", number(b.lo95)},
                        {"hi95", number(b.hi95)}});
    return {{"fixed", fixed},
            {"L_min", number(fs.L_min)},
            {"L_max", number(fs.L_max)},
            {"n_L_values", fs.n_L_values},
            {"models", {fit_json(fs.linear), fit_json(fs.quadratic)}},
            {"chosen", fs.chosen().model},
            {"chosen_order", fs.chosen_order},
            {"f_test",
             {{"tested", fs.f_tested}, {"F", number(fs.F)}, {"p", number(fs.p_F)}, {"level", number(fs.test_level)}}},
            {"choice", fs.choice},
            {"c0", constant_json(fs.c0())},
            {"depends_on_L", {{"tested", fs.depends_on_L_tested}, {"depends", fs.depends_on_L}}},
            {"verdict", fs.verdict},
            {"band", band}};
}

}  // namespace

nlohmann::json fit_report_json(const FitReport& report) {
    json models = json::array(), sections = json::array();
    for (const Fit& f : report.fits) (f.section.varied.empty() ? models : sections).push_back(fit_json(f));

    const Consistency& c = report.consistency;
    json consistency = {{"compared", c.compared},
                        {"naive_rejected", c.naive_rejected},
                        {"verdict", c.verdict},
                        {"chi2_red_naive", number(c.chi2_red_naive)},
                        {"chi2_red_master", number(c.chi2_red_master)},
                        {"F", number(c.F)},
                        {"p_F", number(c.p_F)},
                        {"delta_chi2", number(c.delta_chi2)},
                        {"p_delta_chi2", number(c.p_delta_chi2)},
                        {"p_fit_naive", number(c.p_fit_naive)},
                        {"p_fit_master", number(c.p_fit_master)}};

    json collapse = json::array();
    for (const CollapsePoint& p : report.collapse)
        collapse.push_back({{"id", p.id},
                            {"L", number(p.L)},
                            {"h", number(p.h)},
                            {"E_cb", number(p.E_cb)},
                            {"s_cb", number(p.s_cb)},
                            {"y", number(p.y)},
                            {"y_lo", number(p.y_lo)},
                            {"y_hi", number(p.y_hi)},
                            {"prediction", number(p.prediction)},
                            {"prediction_error", number(p.prediction_error)}});

    const Interpretation& in = report.interpretation;
    json interpretation = {{"available", in.available},
                           {"message", in.message},
                           {"C_f", number(in.C_f)},
                           {"nu", constant_json(in.nu)},
                           {"C_U_dh", constant_json(in.CU_dh)},
                           {"measured",
                            {{"n", in.n_C_f_measured},
                             {"C_f", constant_json(in.C_f_measured)},
                             {"nu", constant_json(in.nu_measured)},
                             {"C_U_dh", constant_json(in.CU_dh_measured)}}}};

    json finite_size = json::array();
    for (const FiniteSizeFit& fs : report.finite_size) finite_size.push_back(finite_size_json(fs));

    return {{"points_given", report.points_given},
            {"points_used", report.points_used},
            {"excluded", report.excluded},
            {"models", models},
            {"sections", sections},
            {"consistency", consistency},
            {"collapse", collapse},
            {"interpretation", interpretation},
            {"finite_size", finite_size}};
}

}  // namespace wetsweep
