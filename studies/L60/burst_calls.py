#!/usr/bin/env python3
"""Would a burst or a growing E_y* be a safe early "not arrested by T" call? Replays the stored
series of every run in a store and counts, for each candidate rule, the runs it would call that
arrested afterwards (by their horizon T or later), per L, and the CPU it would have saved.

    python3 studies/L60/burst_calls.py --db STORE.db            # the default candidate grid
    python3 studies/L60/burst_calls.py --db STORE.db --growth 3 --level 0.2 --list

The rules, on 5-time-unit means of E_y*/(N E_cb) (E_y when a run has no E_y* column) from
t = --after on (40: past the hot start at every L):
  growth G, level B: the first mean that is at least G times the smallest mean since --after
                     and at least B (a bed whose E_y* grows is heading for a burst);
  level B alone (--growth 1): the first mean at least B (the burst itself);
  streak R (--streak R): the first end of a block (100 collisions per particle, as the
                     criteria's) at which the blocks flowing without a break (c1 at least 5
                     thermal deviations of its block mean, the E_y* rule's FLOWING block) hold
                     R ruptures per particle: a flow that never stops, however unsteady.
A rule is safe for the horizon observable only if no run it calls arrests later: a call that
ends a run early must never change its answer at T (docs/journal.md, "No early flowing call").
Reads the store only (sqlite3 module of the standard library); the store can be an archive
chain imported into a fresh file (studies/results/archives/manifest.tsv)."""
import argparse
import json
import math
import sqlite3
import sys
from collections import defaultdict

BLOCK = 5.0


def block_means(t, e):
    """[(t_end, mean)] over consecutive windows of BLOCK time units."""
    out, i = [], 0
    while i < len(t):
        j = i
        while j < len(t) and t[j] < t[i] + BLOCK:
            j += 1
        if j >= len(t):
            break
        out.append((t[i], t[j - 1], sum(e[i:j]) / (j - i)))
        i = j
    return out


def call_time(blocks, after, growth, level):
    lowest = math.inf
    for t0, t1, m in blocks:
        if t0 < after:
            continue
        lowest = min(lowest, m)
        if m >= growth * lowest and m >= level:
            return t1
    return None


def flowing_streak_call(d, N, E_cb, after, need):
    """The streak rule's call time, or None (see the module's doc)."""
    t, col, rup, c1, eys = d['t'], d['collisions'], d['ruptures'], d['c1'], d['E_y_star']
    start, streak = 0, 0.0
    n, c1s, eyss = 0, 0.0, 0.0
    for i in range(1, len(t)):
        n += 1
        c1s += c1[i]
        eyss += eys[i]
        if (col[i] - col[start]) / N < 100:
            continue
        c1m, eym = c1s / n, eyss / n
        noise = 2.0 * math.sqrt(max(0.0, eym)) / N / math.sqrt(n)
        flowing = c1m > 0 and c1m >= 5 * noise
        streak = streak + (rup[i] - rup[start]) / N if flowing else 0.0
        if flowing and t[i] >= after and streak >= need:
            return t[i]
        start, n, c1s, eyss = i, 0, 0.0, 0.0
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--db', required=True)
    ap.add_argument('--after', type=float, default=40.0)
    ap.add_argument('--growth', type=float, action='append')
    ap.add_argument('--level', type=float, action='append')
    ap.add_argument('--streak', type=float, action='append', help='ruptures per particle of unbroken flow')
    ap.add_argument('--horizon', type=float, default=300.0,
                    help='the protocol\'s first horizon T: a wrong call is counted by T or after it')
    ap.add_argument('--list', action='store_true', help='list the runs each rule calls wrongly')
    a = ap.parse_args()
    default = not (a.growth or a.level or a.streak)  # no rule named: the whole grid
    rules = []
    if default or a.growth or a.level:
        rules += [(g, b) for g in (a.growth or [1.5, 2, 3]) for b in (a.level or [0.2])]
    if default:
        rules += [(1, b) for b in (2, 4, 8)]
    rules += [('streak', r) for r in (a.streak or ([150, 300, 600] if default else []))]
    db = sqlite3.connect(f'file:{a.db}?mode=ro', uri=True)
    rows = db.execute(
        "SELECT r.id, r.F, r.outcome, r.t_decided, r.t_end, r.cpu_s, r.series_json, p.N, p.E_cb, p.L, "
        "p.F_ex, r.horizon FROM runs r JOIN point_runs pr ON pr.run_id = r.id JOIN points p ON p.id = pr.point_id "
        "WHERE r.series_json IS NOT NULL AND r.status = 'done' GROUP BY r.id ORDER BY p.L, r.F").fetchall()
    runs = []
    for rid, F, outcome, t_dec, t_end, cpu, series, N, E_cb, L, F_ex, horizon in rows:
        d = json.loads(series)
        key = 'E_y_star' if 'E_y_star' in d else 'E_y'
        if 't' not in d or key not in d:
            continue
        e = [v / (N * E_cb) for v in d[key]]
        streak_ok = all(k in d for k in ('collisions', 'ruptures', 'c1', 'E_y_star'))
        runs.append(dict(series=d if streak_ok else None, N=N, E_cb=E_cb, id=rid, F=F, outcome=outcome,
                         t_arrest=t_dec if outcome == 'arrested' else None, t_end=t_end or 0, cpu=cpu or 0, L=L, F_rel=F / F_ex if F_ex else float('nan'),
                         horizon=horizon or t_end or 0, blocks=block_means(d['t'], e)))
    if not runs:
        sys.exit(f'{a.db}: no finished run with a stored series')
    print(f'{len(runs)} runs with series, L = {sorted({r["L"] for r in runs})}, '
          f'{sum(r["cpu"] for r in runs):.0f} CPU s')
    print(f'rule | called | arrested later: by T = {a.horizon:g} / after it | per L (arrested later of called) | CPU saved')
    for g, b in rules:
        called, by_t, after_t, saved = 0, [], [], 0.0
        per_l = defaultdict(lambda: [0, 0])
        for r in runs:
            if g == 'streak':
                tc = flowing_streak_call(r['series'], r['N'], r['E_cb'], a.after, b) if r['series'] else None
            else:
                tc = call_time(r['blocks'], a.after, g, b)
            if tc is None:
                continue
            called += 1
            per_l[r['L']][0] += 1
            if r['t_arrest'] is not None and r['t_arrest'] > tc:
                per_l[r['L']][1] += 1
                (by_t if r['t_arrest'] <= a.horizon else after_t).append((r, tc))
            if r['t_end'] > tc:
                saved += r['cpu'] * (r['t_end'] - tc) / r['t_end']
        name = (f'streak {b:g}' if g == 'streak' else f'growth {g:g}, level {b:g}' if g > 1 else f'level {b:g}')
        pl = ', '.join(f'L{L:g} {w}/{c}' for L, (c, w) in sorted(per_l.items()))
        print(f'{name} | {called} | {len(by_t)} / {len(after_t)} | {pl} | {saved:.0f} s')
        if a.list:
            for r, tc in by_t + after_t:
                print(f'    run {r["id"]} L {r["L"]:g} F/F_ex {r["F_rel"]:.3f}: called at t = {tc:g}, '
                      f'arrested at {r["t_arrest"]:g} (horizon {r["horizon"]:g})')


if __name__ == '__main__':
    main()
