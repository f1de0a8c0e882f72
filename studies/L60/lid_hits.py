#!/usr/bin/env python3
"""The lid, run by run, for some points of the committed L = 60 report (no store needed):
F L, the outcome, the ceiling hits after the hot start and their rate per particle per unit
time (runs.csv's lid_hits and lid_hit_rate), sorted by F. The ceiling flag (server/API.md)
calls a point's runs near F_ex a bed against the lid from 0.02 on, stray particles below.

    python3 studies/L60/lid_hits.py 19 24          # from the repository's root
    python3 studies/L60/lid_hits.py 19 24 --report studies/results/L60
"""
import argparse
import csv
import os

here = os.path.dirname(os.path.abspath(__file__))
ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument('points', nargs='+', help='point ids')
ap.add_argument('--report', default=os.path.join(here, '..', 'results', 'L60'), help='a report folder')
args = ap.parse_args()

points = {r['point_id']: r for r in csv.DictReader(open(os.path.join(args.report, 'points.csv'), newline=''))}
runs = list(csv.DictReader(open(os.path.join(args.report, 'runs.csv'), newline='')))
for pid in args.points:
    p = points.get(pid)
    if p is None:
        raise SystemExit(f'no point {pid} in {args.report}/points.csv')
    L = float(p['L'])
    print(f"point {pid}: L = {p['L']}, h = {p['h']}, E_cb = {p['E_cb']}, s_cb = {p['s_cb']}, H = {p['H']}: "
          f"F_ex L = {float(p['F_ex_L']):.3f} [{float(p['F_ex_L_lo']):.3f}, {float(p['F_ex_L_hi']):.3f}]")
    print(f"  {'F L':>7}  {'outcome':<9} {'t_end':>6} {'lid hits':>9} {'per particle and time':>22}")
    seen = set()
    for r in sorted((r for r in runs if r['point_id'] == pid), key=lambda r: float(r['F'])):
        if r['run_id'] in seen:
            continue
        seen.add(r['run_id'])
        rate = f"{float(r['lid_hit_rate']):.2e}" if r['lid_hit_rate'] else '-'
        # A run still queued or in flight at the snapshot has no outcome or end time yet.
        t_end = f"{float(r['t_end']):6.1f}" if r['t_end'] else f"{'-':>6}"
        print(f"  {float(r['F']) * L:7.3f}  {r['outcome'] or r['status']:<9} {t_end} {r['lid_hits'] or '-':>9} {rate:>22}")
