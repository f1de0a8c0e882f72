#!/usr/bin/env python3
"""Section (a), old and new side by side: F_ex L with its 95% interval, runs and CPU per point,
from the committed reports' points.csv (no store needed).

    python3 studies/L60/side_by_side.py            # from the repository's root

Columns: the verdicts under engine 2 (round10-snapshot, studies 5 and 9: section_a_L.json and
section_a_L50.json), F_arr(300) under engine 2 (horizon-section-a, study 1), and F_arr(300) under
engine 3 with the study's location and width priors and kick_dt 0.1 (L60-section-a, studies 1 and
2: section_a.json with seeds 2026 and 2027)."""
import csv
import os
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'results')
COLUMNS = [
    ('verdicts, engine 2', 'round10-snapshot', {'5', '9'}),
    ('F_arr(300), engine 2', 'horizon-section-a', {'1'}),
    ('F_arr(300), engine 3, seed 2026', 'L60-section-a', {'1'}),
    ('F_arr(300), engine 3, seed 2027', 'L60-section-a', {'2'}),
]


def section_a(folder, studies):
    """{L: row} for the points of section (a) (h = 5, E_cb = 3/8, s_cb = 1/16) of those studies."""
    path = os.path.join(ROOT, folder, 'points.csv')
    if not os.path.exists(path):
        return {}
    out = {}
    for r in csv.DictReader(open(path, newline='')):
        if r['study_id'] in studies and float(r['h']) == 5 and float(r['E_cb']) == 0.375 and float(r['s_cb']) == 0.0625:
            out[float(r['L'])] = r
    return out


def cell(r):
    if r is None:
        return ''
    if r['status'] != 'complete' or r['bracketed'] != 'true':
        return f"{r['status']}, {r['runs']} runs, {float(r['cpu_s']):.0f} s"
    return (f"{float(r['F_ex_L']):.2f} [{float(r['F_ex_L_lo']):.2f}, {float(r['F_ex_L_hi']):.2f}], "
            f"{r['runs']} runs, {float(r['cpu_s']):.0f} s")


def main():
    cols = [(name, section_a(folder, ids)) for name, folder, ids in COLUMNS]
    Ls = sorted({L for _, rows in cols for L in rows})
    print('| L | ' + ' | '.join(name for name, _ in cols) + ' |')
    print('| ---: | ' + ' | '.join('---' for _ in cols) + ' |')
    for L in Ls:
        print(f'| {L:g} | ' + ' | '.join(cell(rows.get(L)) for _, rows in cols) + ' |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
