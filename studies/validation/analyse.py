#!/usr/bin/env python3
"""The validation table of the arrest criterion's early calls (issue 15, item 6).

For each run directory made by run.sh: the protocol's call (short.json: t_max = 300, early
stop, exactly as the daemon judges a run) against the run's fate at t = 2000 (long.json, the
same trajectory continued). The fate is read from the last 200 time units of the long run's
series by two plain physical measures, not by the criterion:
  nu    ruptures per particle per unit time: a frozen network (F = 0 beds measure 3e-4,
        arrested beds under forcing 3e-4 to 1e-3) against a flow that keeps exchanging
        neighbours;
  c1    the cosine amplitude of v_y(x) about the centre of mass: a flow profile or none.
A run is FLOWING at t = 2000 when nu > 0.01 (ten times the most an arrested bed was measured
to rupture) and ARRESTED when nu < 0.003; anything between is reported as "creeping" and
counts as a mismatch for either call (the criterion must not call such a bed arrested).

  studies/validation/analyse.py [--write-summaries] [--w-rel W] DIR...   (Markdown tables; exit 1 on a wrong call)

--write-summaries writes each finished run's summary.json (what the tables read, a few kB)
beside its short.json and long.json; a directory holding only summary.json is read from it.
"""
import glob
import json
import math
import os
import sys
from collections import namedtuple

T_PROTOCOL = 300.0
# One run: its scene, the protocol's call (and when), the long run's call and fate at 2000.
Row = namedtuple("Row", "L F seed call t_call long_call fate nu c1 eys t_end ceiling right long_tc")
# The step's relative width for the F_arr(T) fit (default of --w-rel): 0.03 is about what section (a)'s
# L = 40 points measured (0.023 and 0.032, studies/results/L60-section-a).
W_REL = 0.03
WINDOW = 200.0


def fate(long):
    s = long["series"]
    n = long["scene"]["N"]
    t = s["t"]
    t_end = t[-1]
    i0 = next(i for i, x in enumerate(t) if x >= t_end - WINDOW)
    nu = (s["ruptures"][-1] - s["ruptures"][i0]) / (n * (t[-1] - t[i0]))
    c1 = sum(s["c1"][i0:]) / len(s["c1"][i0:])
    eys = sum(s["E_y_star"][i0:]) / len(s["E_y_star"][i0:]) / (n * long["scene"]["E_cb"])
    if nu > 0.01:
        f = "flowing"
    elif nu < 0.003:
        f = "arrested"
    else:
        f = "creeping"
    return f, nu, c1, eys, t_end


def summary_of(short, long):
    """What the tables read of one run: the scene, both verdicts, the ceiling hits and the long
    run's series over its last WINDOW time units (summary.json keeps just this, a few kB, so a
    finished run can be committed and skipped by run.sh on another machine)."""
    s = long["series"]
    t = s["t"]
    i0 = next(i for i, x in enumerate(t) if x >= t[-1] - WINDOW)
    return {"scene": short["scene"], "verdict": short["verdict"],
            "long": {"scene": long["scene"], "verdict": long["verdict"], "ceiling": long["ceiling"],
                     "series": {k: s[k][i0:] for k in ("t", "ruptures", "c1", "E_y_star")}}}


def load(d, write):
    sp, lp, sm = (os.path.join(d, f) for f in ("short.json", "long.json", "summary.json"))
    if os.path.exists(sp) and os.path.exists(lp):
        summ = summary_of(json.load(open(sp)), json.load(open(lp)))
        if write:
            json.dump(summ, open(sm, "w"), separators=(",", ":"))
        return summ
    if os.path.exists(sm):
        return json.load(open(sm))
    return None


def main(args):
    write = "--write-summaries" in args
    w_rel = W_REL
    if "--w-rel" in args:
        i = args.index("--w-rel")
        w_rel = float(args[i + 1])
        args = args[:i] + args[i + 2:]
    dirs = [a for a in args if a != "--write-summaries"] or ["."]
    rows, wrong = [], 0
    for top in dirs:
        for d in sorted(glob.glob(os.path.join(top, "L*_F*_s*"))):
            summ = load(d, write)
            if summ is None:
                continue
            long = summ["long"]
            sc = summ["scene"]
            v = summ["verdict"]
            call = v["outcome"]
            f, nu, c1, eys, t_end = fate(long)
            ok = call == "undecided" or call == f
            wrong += not ok
            ceil = long["ceiling"]["hits_after_settling"]
            lv = long["verdict"]
            rows.append(Row(sc["L"], sc["F"], sc["seed"], call, v["t_decided"] if call != "undecided" else math.nan,
                            lv["outcome"], f, nu, c1, eys, t_end, ceil, ok, lv.get("t_decided")))
    print("| L | F | F L | seed | call at t_max 300 | t_call | long run's call | fate at 2000 | nu (last 200) | c1 | E_y*/(N E_cb) | ceiling hits after settling | right |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for (L, F, seed, call, tc, lcall, f, nu, c1, eys, t_end, ceil, ok, _) in rows:
        tcs = "-" if math.isnan(tc) else "%.1f" % tc
        print("| %g | %.5f | %.3f | %d | %s | %s | %s | %s%s | %.2g | %.3f | %.3f | %d | %s |" % (
            L, F, F * L, seed, call, tcs, lcall, f, "" if t_end >= 2000 else " (t = %g)" % t_end,
            nu, c1, eys, ceil, "yes" if ok else "**no**"))
    print("\n%d runs, %d wrong early calls (an undecided call is never wrong: it is continued)." % (len(rows), wrong))
    horizons(rows, w_rel)
    return 1 if wrong else 0


def arrest_time(r):
    """When the criterion first called the run arrested (the protocol's run, else its
    continuation), or None."""
    if r.call == "arrested":
        return r.t_call
    if r.long_call == "arrested":
        return r.long_tc
    return None


def phi(x):
    return 0.5 * math.erfc(-x / math.sqrt(2.0))


def step_fit(points, w_rel):
    """F_arr from (F, arrested) pairs: the maximum-likelihood step of P(arrested | F) =
    Phi((F_arr - F) / (w_rel F_arr)) with its width held at w_rel (a dozen runs cannot also
    learn it), and the likelihood-ratio 95% interval (2 Delta ln L <= 3.84); a bound the grid
    reaches is open (None). Written here, apart from the project's estimator, as a check of it."""
    fs = [f for f, _ in points]
    lo_g, hi_g = 0.8 * min(fs), 1.25 * max(fs)
    grid = [lo_g * (hi_g / lo_g) ** (i / 4000.0) for i in range(4001)]

    def loglik(fa):
        ll = 0.0
        for f, arrested in points:
            p = min(max(phi((fa - f) / (w_rel * fa)), 1e-300), 1 - 1e-16)
            ll += math.log(p if arrested else 1 - p)
        return ll

    lls = [loglik(g) for g in grid]
    best = max(range(len(grid)), key=lambda i: lls[i])
    inside = [i for i, ll in enumerate(lls) if 2 * (lls[best] - ll) <= 3.84]
    lo = grid[inside[0]] if inside[0] > 0 else None
    hi = grid[inside[-1]] if inside[-1] < len(grid) - 1 else None
    return grid[best], lo, hi


def horizons(rows, w_rel):
    """The horizon observable on the same runs: per amplitude, how many runs are arrested by
    T = 300, 600, 1200 and 2000, and how many of those not arrested by 300 arrest later."""
    by_f = {}
    for r in rows:
        by_f.setdefault((r.L, r.F), []).append(r)
    ts = (300.0, 600.0, 1200.0, 2000.0)
    print("\nArrested by the horizon T (the criterion's first arrest call, in the protocol's run or its continuation):\n")
    print("| L | F | runs | " + " | ".join("by %g" % t for t in ts) + " | not arrested by 300, arrested later |")
    print("| --- | --- | --- | " + " | ".join("---" for _ in ts) + " | --- |")
    for (L, F), rs in sorted(by_f.items()):
        times = [arrest_time(r) for r in rs]
        counts = [sum(1 for t in times if t is not None and t <= T) for T in ts]
        later = sum(1 for t in times if t is not None and t > ts[0])
        print("| %g | %.5f | %d | %s | %d |" % (L, F, len(rs), " | ".join(str(c) for c in counts), later))
    print("\nF_arr(T) from the same runs (probit step, width held at w/F = %.3g; likelihood-ratio 95%%"
          " interval; open: none on that side):\n" % w_rel)
    print("| L | runs | " + " | ".join("F_arr(%g)" % t for t in ts) + " |")
    print("| --- | --- | " + " | ".join("---" for _ in ts) + " |")
    by_l = {}
    for r in rows:
        by_l.setdefault(r.L, []).append(r)
    for L, rs in sorted(by_l.items()):
        cells = []
        for T in ts:
            pts = []
            for r in rs:
                t = arrest_time(r)
                pts.append((r.F, t is not None and t <= T))
            if all(a for _, a in pts) or not any(a for _, a in pts):
                cells.append("no step")
                continue
            fa, lo, hi = step_fit(pts, w_rel)
            cells.append("%.5g [%s, %s]" % (fa, "open" if lo is None else "%.5g" % lo, "open" if hi is None else "%.5g" % hi))
        print("| %g | %d | %s |" % (L, len(rs), " | ".join(cells)))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
