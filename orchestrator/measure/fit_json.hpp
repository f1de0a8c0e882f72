// The collapse fits as JSON: what GET /api/studies/{id}/fit returns. Every number that does
// not exist (a constant not identified, an error without a degree of freedom, an open bound)
// is null, never NaN or a string; every flag that says why is next to it.
//
// {
//   "points_given": 31, "points_used": 29,
//   "excluded": ["point 7: hi = inf (unbracketed: only a lower bound)", ...],
//   "models":   [FIT, FIT],           // "naive", then "master"
//   "sections": [FIT + SECTION, ...], // one per detected section, by axis (L, h, E_cb, s_cb)
//   "consistency": {"compared": true, "naive_rejected": true,
//                   "verdict": "naive model rejected: chi2/dof 14.2 vs 1.1 ...",
//                   "chi2_red_naive", "chi2_red_master", "F", "p_F", "delta_chi2",
//                   "p_delta_chi2", "p_fit_naive", "p_fit_master"},
//   "collapse": [{"id", "L", "h", "E_cb", "s_cb",
//                 "y", "y_lo", "y_hi",               // F_ex L and its 95% interval
//                 "prediction", "prediction_error"}, ...],  // the master model's
//   "interpretation": {"available", "message", "C_f": 0.5,
//                      "nu": CONST, "C_U_dh": CONST,           // from the stated C_f
//                      "measured": {"n": 12, "C_f": CONST, "nu": CONST, "C_U_dh": CONST}},
//   "finite_size": [FS, ...]          // one per section of L, in the order of those sections
// }
// FS      = {"fixed": {"h", "E_cb", "s_cb"}, "L_min", "L_max", "n_L_values",
//            "models": [FIT, FIT],            // "finite_size:1/L" (c0, c1), "finite_size:1/L^2"
//                                             // (c0, c1, c2); residual x = 1/L, "varied": "1/L"
//            "chosen": "finite_size:1/L", "chosen_order": 1 or 2,
//            "f_test": {"tested", "F", "p", "level"},  // c2 = 0 against F(1, dof of the 1/L^2 fit)
//            "choice": "1/L model: F-test of c2 = 0: ...", "c0": CONST (F_ex L at L = infinity),
//            "depends_on_L": {"tested", "depends"}, "verdict": "F_ex L depends on L: ...",
//            "band": [{"inv_L", "y", "lo95", "hi95"}, ...]}  // chosen curve, 1/L from 0 to 1/L_min
// FIT     = {"model": "master", "formula": "F_ex L = (1 + chi h / s_cb) a~ E_cb + b~ h",
//            "ok", "solved", "message", "n_used", "used_ids": [...], "excluded": [...],
//            "rank", "dof", "chi2", "chi2_red", "p_fit", "r2", "error_scale",
//            "constants": [CONST, ...],       // naive: a, b; master: a~, chi, b~, a~chi;
//                                             // sections: intercept, slope
//            "residuals": [{"id", "x", "y", "sigma", "prediction", "prediction_error",
//                           "residual", "normalized"}, ...]}
//            (x: the varied parameter in a section, the prediction in a model)
// SECTION = "varied": "h", "fixed": {"L": 20, "E_cb": 0.375, "s_cb": 0.0625}
//            (an s_cb section: {"L", "h", "E_cb/s_cb"}),
//            "line": {"x": [x_min, x_max], "y": [y(x_min), y(x_max)]}  (null if not fitted),
//            and for "varied": "L" only: "mean": CONST (weighted mean of F_ex L),
//            "slope_zero": {"tested", "consistent", "p", "verdict"}
// CONST   = {"name", "value", "stderr", "stderr_plain", "lo95", "hi95", "identified", "has_error"}
//            stderr: the covariance error scaled by error_scale = max(1, sqrt(chi2/dof)) (never
//            below the stated intervals' error); stderr_plain: the covariance error from the
//            stated intervals alone; lo95/hi95: the wider of the two 95% intervals (fits.hpp).
// With jq: .models[] | select(.model == "master") | .constants[] | "\(.name) = \(.value) +- \(.stderr)"
#pragma once

#include <nlohmann/json_fwd.hpp>

#include "orchestrator/measure/fits.hpp"

namespace wetsweep {

nlohmann::json fit_report_json(const FitReport& report);

}  // namespace wetsweep
