#!/usr/bin/env python3
"""How steady the flows of a point are: E_y*(t) of each run that did not arrest, after the
hot start, as a fraction of N E_cb (min, mean, max, coefficient of variation) and the period
of its strongest oscillation (the lag of the highest autocorrelation after its first zero).

Reads a store (a live one, or a fresh one into which the committed archives were imported);
standard library only.

    python3 studies/validation/flow_bursts.py --db wetsweep.db --point 21 [--after 60]

Why: near F_ex at L >= 30 the flows do not settle to a steady state; they surge and nearly
stop in turn, and the E_y* rule (which calls a flow only when two halves of its window agree)
leaves them undecided. This prints the figures behind that statement (docs/journal.md, round 9).
"""
import argparse
import json
import math
import sqlite3
import sys


def period(values, dt):
    """The lag of the highest autocorrelation after its first zero crossing, and the correlation
    there (None when it never crosses zero)."""
    n = len(values)
    m = sum(values) / n
    v = [x - m for x in values]
    var = sum(x * x for x in v) / n
    if var <= 0:
        return None, None
    ac = []
    for lag in range(1, n // 2):
        ac.append(sum(v[i] * v[i + lag] for i in range(n - lag)) / (n - lag) / var)
    zero = next((k for k, c in enumerate(ac) if c < 0), None)
    if zero is None:
        return None, None
    k = max(range(zero, len(ac)), key=lambda j: ac[j])
    return (k + 1) * dt, ac[k]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--db", required=True, help="the store (opened read-only)")
    ap.add_argument("--point", type=int, required=True, help="the point's id")
    ap.add_argument("--after", type=float, default=60.0, help="skip the hot start before this time (default 60)")
    a = ap.parse_args()
    db = sqlite3.connect(f"file:{a.db}?mode=ro", uri=True)
    row = db.execute("SELECT L, h, E_cb, N, F_ex FROM points WHERE id = ?", (a.point,)).fetchone()
    if row is None:
        sys.exit(f"error: no point {a.point} in {a.db}")
    L, h, E_cb, N, F_ex = row
    if F_ex is None or not F_ex > 0 or not E_cb or not E_cb > 0:
        sys.exit(f"error: point {a.point} has no F_ex yet, or E_cb = 0 (nothing to scale by)")
    print(f"# point {a.point}: L = {L:g}, h = {h:g}, E_cb = {E_cb:g}, N = {N}, F_ex = {F_ex:.5g}; after t = {a.after:g}")
    print("run\tF/F_ex\toutcome\tt_end\tmin\tmean\tmax\tcv\tperiod\tcorrelation")
    q = ("SELECT r.id, r.F, r.outcome, r.t_end, r.series_json FROM runs r JOIN point_runs pr ON pr.run_id = r.id "
         "WHERE pr.point_id = ? AND r.status = 'done' AND r.outcome != 'arrested' ORDER BY r.F, r.id")
    for rid, F, outcome, t_end, series in db.execute(q, (a.point,)):
        if not series:
            continue
        s = json.loads(series)
        pairs = [(t, e) for t, e in zip(s.get("t", []), s.get("E_y_star", [])) if t >= a.after and e is not None]
        if len(pairs) < 8:
            continue
        t = [p[0] for p in pairs]
        e = [p[1] / (N * E_cb) for p in pairs]
        mean = sum(e) / len(e)
        cv = math.sqrt(sum((x - mean) ** 2 for x in e) / len(e)) / mean if mean > 0 else float("nan")
        per, corr = period(e, t[1] - t[0])
        print(f"{rid}\t{F / F_ex:.3f}\t{outcome}\t{t_end:g}\t{min(e):.3g}\t{mean:.3g}\t{max(e):.3g}\t{cv:.2f}\t"
              f"{'' if per is None else f'{per:g}'}\t{'' if corr is None else f'{corr:.2f}'}")


if __name__ == "__main__":
    main()
