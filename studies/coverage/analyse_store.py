#!/usr/bin/env python3
"""Coverage of the 95% intervals of points measured through the daemon: one study per seed,
each of one point (studies/coverage/README.md, "L = 20, arrested by the horizon").

    python3 studies/coverage/analyse_store.py DB ID...     (binary: $WETSWEEP, default build/wetsweep)

Prints one table row per study (its point's F_ex L, interval, half-width, runs, CPU) and the
summary: the seeds' mean and standard deviation, the mean claimed half-width, how many intervals
hold the mean, and the ratio of the mean half-width to 1.96 sd (1 for intervals that say what
they mean)."""
import csv
import io
import os
import statistics
import subprocess
import sys


def point_of(binary, db, study):
    out = subprocess.run([binary, "export", str(study), "--csv", "--db", db], check=True,
                         capture_output=True, text=True).stdout
    rows = list(csv.DictReader(io.StringIO(out)))
    if len(rows) != 1:
        sys.exit(f"study {study}: {len(rows)} points, expected one")
    return rows[0]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    binary = os.environ.get("WETSWEEP", "build/wetsweep")
    db, ids = sys.argv[1], sys.argv[2:]
    pts = [(i, point_of(binary, db, i)) for i in ids]
    done = [(i, p) for i, p in pts if p["status"] == "complete" and p["bracketed"] == "true"]
    if len(done) < 2:
        sys.exit(f"only {len(done)} complete, bracketed points")
    L = float(done[0][1]["L"])
    fl = [float(p["F_ex"]) * L for _, p in done]
    mean, sd = statistics.mean(fl), statistics.stdev(fl)
    print("| study | F_arr L | 95% interval x L | half-width | runs | CPU s | holds the mean |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    held, halves = 0, []
    for i, p in pts:
        if (i, p) not in done:
            print(f"| {i} | {p['status']} | | | {p['runs']} | {float(p['cpu_s']):.0f} | |")
            continue
        lo, hi = float(p["lo"]) * L, float(p["hi"]) * L
        half = (hi - lo) / 2 / (float(p["F_ex"]) * L)
        halves.append(half)
        holds = lo <= mean <= hi
        held += holds
        print(f"| {i} | {float(p['F_ex']) * L:.3f} | [{lo:.3f}, {hi:.3f}] | {100 * half:.1f}% | "
              f"{p['runs']} | {float(p['cpu_s']):.0f} | {'yes' if holds else 'NO'} |")
    cpu = sum(float(p["cpu_s"]) for _, p in pts)
    mh = statistics.mean(halves)
    print()
    print(f"mean F_arr L = {mean:.3f}, sd between seeds = {sd:.3f} ({100 * sd / mean:.2f}%), "
          f"mean claimed half-width {100 * mh:.1f}% (1.96 sd = {100 * 1.96 * sd / mean:.2f}%, "
          f"ratio {mh / (1.96 * sd / mean):.1f}); {held} of {len(done)} intervals hold the mean; "
          f"{cpu:.0f} CPU s in all")


if __name__ == "__main__":
    main()
