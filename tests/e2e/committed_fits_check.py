#!/usr/bin/env python3
"""The committed reports' model fits, computed again from their points.csv by an independent
weighted least squares (plain Python, modified Gram-Schmidt QR; nothing of
orchestrator/measure/fits.cpp is used): every report of studies/results/archives/manifest.tsv.

- fits.json's naive and master models (value, error from the stated intervals alone, chi2,
  degrees of freedom) against the same fit of points.csv's rows given to the fits, to 1e-6;
- report.md's "Master fit at the largest L alone" rows (L = X alone, and L = X, H = Y alone for
  each box) against the master fit of the rows at that L (and in that box), to the digits
  printed.

The models are MODEL.md's: naive F_ex L = a E_cb + b h; master (1 + chi h / s_cb) a~ E_cb + b~ h,
linear in (a~, a~ chi, b~). Weights: sigma = (F_ex_L_hi - F_ex_L_lo) / (2 x 1.96), the 95%
interval's half-width (docs/fits.md). Printed errors: the stated intervals' error times
max(1, sqrt(chi2/dof)).

usage: committed_fits_check.py SOURCE_DIR
"""
import csv
import json
import math
import re
import sys
from pathlib import Path

failures = 0
checks = 0


def check(ok, what):
    global failures, checks
    checks += 1
    if ok:
        print(f"ok   {what}")
    else:
        failures += 1
        print(f"FAIL {what}")


def wls(rows, regressors):
    """Weighted least squares by modified Gram-Schmidt on the sqrt-weighted design.
    Returns (coefficients, plain standard errors, chi2, dof, covariance) or None when rank
    deficient or without a degree of freedom."""
    n, k = len(rows), len(regressors)
    if n <= k:
        return None
    cols = []
    for f in regressors:
        cols.append([f(r) / r["sigma"] for r in rows])
    y = [r["y"] / r["sigma"] for r in rows]
    q = [c[:] for c in cols]
    R = [[0.0] * k for _ in range(k)]
    for j in range(k):
        for i in range(j):
            R[i][j] = sum(q[i][m] * q[j][m] for m in range(n))
            q[j] = [q[j][m] - R[i][j] * q[i][m] for m in range(n)]
        norm = math.sqrt(sum(v * v for v in q[j]))
        scale = math.sqrt(sum(v * v for v in cols[j]))
        if norm <= 1e-10 * scale:
            return None
        R[j][j] = norm
        q[j] = [v / norm for v in q[j]]
    qty = [sum(q[j][m] * y[m] for m in range(n)) for j in range(k)]
    beta = [0.0] * k
    for j in reversed(range(k)):
        beta[j] = (qty[j] - sum(R[j][i] * beta[i] for i in range(j + 1, k))) / R[j][j]
    # R^-1 (upper triangular), covariance = R^-1 R^-T.
    Rinv = [[0.0] * k for _ in range(k)]
    for j in range(k):
        Rinv[j][j] = 1 / R[j][j]
        for i in reversed(range(j)):
            Rinv[i][j] = -sum(R[i][m] * Rinv[m][j] for m in range(i + 1, j + 1)) / R[i][i]
    cov = [[sum(Rinv[i][m] * Rinv[j][m] for m in range(k)) for j in range(k)] for i in range(k)]
    chi2 = sum((y[m] - sum(cols[j][m] * beta[j] for j in range(k))) ** 2 for m in range(n))
    return beta, [math.sqrt(cov[j][j]) for j in range(k)], chi2, n - k, cov


NAIVE = [lambda r: r["E_cb"], lambda r: r["h"]]
MASTER = [lambda r: r["E_cb"], lambda r: r["E_cb"] * r["h"] / r["s_cb"], lambda r: r["h"]]


def master_constants(fit):
    """a~, chi, b~ and their plain errors (chi = (a~ chi) / a~, its error by the delta method)."""
    (a, achi, b), err, chi2, dof, cov = fit
    chi = achi / a
    var_chi = (cov[1][1] - 2 * chi * cov[0][1] + chi * chi * cov[0][0]) / (a * a)
    return {"a~": (a, err[0]), "chi": (chi, math.sqrt(var_chi)), "b~": (b, err[2])}, chi2, dof


def close(x, want, rel=1e-6):
    return abs(x - want) <= rel * max(abs(want), 1e-300)


def printed_matches(cell, value, error):
    """'15.02 ± 0.49' against value and error, to the digits printed."""
    m = re.fullmatch(r"\s*(-?[0-9.]+(?:e-?[0-9]+)?) ± ([0-9.]+(?:e-?[0-9]+)?)\s*", cell)
    if not m:
        return False
    for text, x in ((m.group(1), value), (m.group(2), error)):
        mant = text.split("e")[0]
        decimals = len(mant.split(".")[1]) if "." in mant else 0
        exp = int(text.split("e")[1]) if "e" in text else 0
        tol = 0.5 * 10 ** (exp - decimals) * 1.001 + 1e-12 * abs(x)
        if abs(float(text) - x) > tol:
            return False
    return True


def check_report(folder, name):
    rows = []
    with open(folder / "points.csv", newline="") as f:
        for r in csv.DictReader(f):
            if r["in_fits"] != "true":
                continue
            lo, hi = float(r["F_ex_L_lo"]), float(r["F_ex_L_hi"])
            rows.append({"id": int(r["point_id"]), "L": float(r["L"]), "h": float(r["h"]),
                         "E_cb": float(r["E_cb"]), "s_cb": float(r["s_cb"]),
                         "H": float(r["H"]) if r.get("H") else math.nan,
                         "y": float(r["F_ex_L"]), "sigma": (hi - lo) / (2 * 1.96)})
    fits = json.loads((folder / "fits.json").read_text())
    for model in fits["models"]:
        regressors = NAIVE if model["model"] == "naive" else MASTER
        if not model["ok"] or model["rank"] != len(regressors):
            continue
        fit = wls(rows, regressors)
        check(fit is not None and model["n_used"] == len(rows), f"{name}: {model['model']} fit of {len(rows)} rows")
        if fit is None:
            continue
        beta, err, chi2, dof, _ = fit
        const = {c["name"]: c for c in model["constants"]}
        names = ["a", "b"] if model["model"] == "naive" else ["a~", "a~chi", "b~"]
        for j, c in enumerate(names):
            check(close(beta[j], const[c]["value"]) and close(err[j], const[c]["stderr_plain"]),
                  f"{name}: {model['model']} {c} = {beta[j]:.8g} +- {err[j]:.4g} (fits.json "
                  f"{const[c]['value']:.8g} +- {const[c]['stderr_plain']:.4g})")
        check(close(chi2, model["chi2"]) and dof == model["dof"],
              f"{name}: {model['model']} chi2 {chi2:.8g} over {dof} dof (fits.json {model['chi2']:.8g}, {model['dof']})")
    # report.md's rows of the master fit at the largest L (every box, and each box alone).
    text = (folder / "report.md").read_text()
    section = text.split("### Master fit at the largest L alone and on all points", 1)
    if len(section) < 2:
        return
    table = section[1].split("The interpretation of each", 1)[0]
    for line in table.splitlines():
        m = re.match(r"\| L = ([0-9.]+)(?:, H = ([0-9.]+))? alone(?:, every box)? \| (\d+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \|", line)
        if not m:
            continue
        L = float(m.group(1))
        H = float(m.group(2)) if m.group(2) else None
        sel = [r for r in rows if r["L"] == L and (H is None or r["H"] == H)]
        what = f"{name}: master fit at L = {m.group(1)}" + (f", H = {m.group(2)}" if H is not None else "")
        fit = wls(sel, MASTER)
        check(int(m.group(3)) == len(sel), f"{what}: {len(sel)} rows (report {m.group(3)})")
        if fit is None:
            # Some combination is not fixed by these points: the report must not state all three.
            check(any(m.group(g).strip() == "not identified" for g in (4, 5, 6)),
                  f"{what}: rank deficient here, not all identified in the report")
            continue
        consts, chi2, dof = master_constants(fit)
        scale = max(1.0, math.sqrt(chi2 / dof))
        for c, cell in (("a~", m.group(4)), ("chi", m.group(5)), ("b~", m.group(6))):
            v, e = consts[c]
            check(printed_matches(cell, v, e * scale), f"{what}: {c} = {v:.6g} +- {e * scale:.3g} (report {cell.strip()})")
        red = float(m.group(7))
        check(abs(red - chi2 / dof) <= 0.005 * chi2 / dof + 1e-9, f"{what}: chi2/dof {chi2 / dof:.4g} (report {red})")


def main():
    src = Path(sys.argv[1])
    manifest = src / "studies/results/archives/manifest.tsv"
    for line in manifest.read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        folder = line.split("\t")[1]
        d = src / "studies/results" / folder
        if (d / "fits.json").exists() and (d / "points.csv").exists():
            check_report(d, folder)
    print(f"{checks - failures} of {checks} checks passed")
    check(checks > 0, "some report was checked")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
