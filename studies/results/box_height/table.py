#!/usr/bin/env python3
# The table of README.md from the threshold results here (python3 table.py).
import json, os
here = os.path.dirname(os.path.abspath(__file__))
names = {'H4.5': 'H = 4.5 (= 1.5 h)', 'H7.5': 'H = 7.5', 'H7.5low': 'H = 7.5, start_height 4.5', 'H10.5': 'H = 10.5'}
print('| box | seed | F_ex L | 95% interval | runs | CPU s | runs touched while judged | near F_ex touched | hit rate near F_ex |')
print('|---|---:|---:|---|---:|---:|---:|---:|---:|')
for cfg in ['H4.5', 'H7.5', 'H7.5low', 'H10.5']:
    for seed in [77, 78, 79]:
        f = os.path.join(here, '%s_s%d.json' % (cfg, seed))
        if not os.path.exists(f): continue
        j = json.load(open(f)); c = j['ceiling']; L = j['point']['L']; N = j['point']['N']
        F_ex, (lo, hi) = j['F_ex'], j['interval']
        dec = [r for r in j['runs'] if r['outcome'] in ('flowing', 'arrested')]
        below = max([r['F'] for r in dec if r['outcome'] == 'arrested' and r['F'] <= F_ex], default=None)
        above = min([r['F'] for r in dec if r['outcome'] == 'flowing' and r['F'] >= F_ex], default=None)
        near = [r for r in dec if lo <= r['F'] <= hi or r['F'] in (below, above)]
        rates = [r['ceiling']['hits_after_settling'] / (N * (r['t_end'] - r['ceiling']['t_settled'])) for r in near]
        print('| %s | %d | %.2f | [%.2f, %.2f] | %d | %.0f | %d of %d | %d of %d | %.3f |' % (
            names[cfg], seed, F_ex * L, lo * L, hi * L, len(j['runs']), j['cpu_s'], c['runs_touched'], c['runs_known'],
            c['runs_near_F_ex_touched'], c['runs_near_F_ex'], sum(rates) / len(rates)))
