#!/usr/bin/env python3
"""Coverage of the 95% intervals of F_ex over independent seeds of one point.

   python3 studies/coverage/analyse.py OUT_DIR

For each L found in OUT_DIR (files L<L>_res_<seed>.json written by run.sh): every seed's
F_ex L with its interval, the seeds' mean and standard deviation, and how many intervals
hold the mean. With ten seeds the mean itself is uncertain by sd/sqrt(10), so an interval
that misses it by less than that is counted apart ("near")."""
import glob, json, math, os, re, statistics, sys

def main(d):
    by_L = {}
    for f in sorted(glob.glob(os.path.join(d, "L*_res_*.json"))):
        m = re.search(r"L([0-9.]+)_res_(\d+)\.json$", f)
        r = json.load(open(f))
        L = float(m.group(1))
        by_L.setdefault(L, []).append((int(m.group(2)), r))
    for L, rows in sorted(by_L.items()):
        fl = [r["F_ex_L"] for _, r in rows]
        mean = statistics.fmean(fl)
        sd = statistics.stdev(fl) if len(fl) > 1 else float("nan")
        print(f"## L = {L:g}: {len(rows)} seeds\n")
        print("| seed | F_ex L | 95% interval x L | half-width | runs | undecided | CPU s | holds the mean |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- |")
        held = near = 0
        hw = []
        for s, r in rows:
            lo, hi = (x * L for x in r["interval"])
            h = 0.5 * (hi - lo) / r["F_ex_L"]
            hw.append(h)
            inside = lo <= mean <= hi
            close = not inside and min(abs(lo - mean), abs(hi - mean)) < sd / math.sqrt(len(fl))
            held += inside
            near += close
            print(f"| {s} | {r['F_ex_L']:.3f} | [{lo:.3f}, {hi:.3f}] | {100*h:.1f}% | {len(r['runs'])} | "
                  f"{r['undecided']} | {r['cpu_s']:.0f} | {'yes' if inside else ('near' if close else 'no')} |")
        cpu = sum(r["cpu_s"] for _, r in rows)
        print(f"\nmean F_ex L = {mean:.3f}, sd between seeds = {sd:.3f} ({100*sd/mean:.2f}%), "
              f"mean claimed half-width {100*statistics.fmean(hw):.1f}% (a 95% interval of a normal "
              f"estimate would be 1.96 sd = {196*sd/mean:.1f}%); {held} of {len(rows)} intervals hold the mean"
              f"{f' ({near} more miss it by less than its own error)' if near else ''}; {cpu:.0f} CPU s in all.\n")

if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else ".")
