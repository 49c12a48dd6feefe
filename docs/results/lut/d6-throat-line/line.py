"""The throat velocity and perimeter along one Ca line (D6 throat table at a/W = 0.2) from three
sets of runs: the fine table's draft runs (rtol 1e-4), the same points at rtol 1e-5, and four of
them at the standard preset; writes line.csv (docs/results/lut/README.md, "The throat velocity
along one Ca line").

    python3 line.py FINE_TABLE_RUNS DRAFT_RTOL_1E-5_SWEEP STANDARD_SWEEP > line.csv

V is the row's capsule velocity at the crossing of x_c = 0 (summary.json's at_sections), and
dxdt the actual motion's velocity there: 1 / slope at x_c = 0 of a quadratic fit of the rows'
t(x_c) over |x_c| <= 0.15 (rows every 0.05).
"""
import csv, glob, json, os, sys
import numpy as np

def line(root):
    out = {}
    for d in sorted(glob.glob(os.path.join(root, '0*'))):
        if not os.path.exists(os.path.join(d, 'summary.json')):
            continue
        sc = open(os.path.join(d, 'scene.toml')).read()
        if 'depth = 5.0' not in sc:  # a/W = 0.2 only
            continue
        s = json.load(open(os.path.join(d, 'summary.json')))
        rows = [r for r in csv.DictReader(open(os.path.join(d, 'timeseries.csv'))) if r['phase'] == 'release']
        t = np.array([float(r['t']) for r in rows])
        xc = np.array([float(r['x_c']) for r in rows])
        m = np.abs(xc) <= 0.151
        c = np.polyfit(xc[m], t[m], 2)
        a = [a for a in s['at_sections'] if a['x'] == 0.0][0]['row']
        ca = float([l for l in sc.splitlines() if l.startswith('ca =')][0].split('=')[1])
        out[round(ca, 6)] = (a['v_cap'], 1.0 / c[1], a['perimeter_xy'], s['cost']['steps'], s['cost']['wall_seconds'])
    return out

sets = [('draft', line(sys.argv[1])), ('draft_rtol1e-5', line(sys.argv[2])), ('standard', line(sys.argv[3]))]
w = csv.writer(sys.stdout)
w.writerow(['ca'] + [f'{n}_{q}' for n, _ in sets for q in ('v_cap', 'dxdt', 'perimeter', 'steps', 'wall_s')])
for ca in sorted(sets[0][1]):
    row = [ca]
    for _, x in sets:
        row += [f'{v:.6g}' for v in x[ca]] if ca in x else [''] * 5
    w.writerow(row)
