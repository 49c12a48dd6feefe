#!/usr/bin/env python3
"""How many Ca nodes a shell table needs: interpolation along Ca against left-out runs.

    python3 docs/results/lut/ca_line.py TABLE_DIR

TABLE_DIR is a table built from scenes/lut-rtdc-20um-ca-line.toml (13 log-spaced Ca per a/W).
For each a/W the deformation is interpolated along ln Ca with the table's own rule (local cubic
Lagrange on four nodes, docs/lut.md) from every 4th point (4 nodes, the Ca axis of
scenes/lut-rtdc-20um-small.toml) and from every 2nd point (7 nodes), in deform itself and in
ln(deform), and compared with the runs left out. At fixed a/W and area the relative error of
the inverted Ca (and of Gs) is the relative error of deform divided by the local slope
n = d ln(deform) / d ln(Ca) (central differences of the 13 runs). Prints a Markdown table.
"""
import csv
import math
import os
import sys


def lagrange(nodes, vals, x):
    """Local cubic Lagrange on the four nodes around x (shifted inwards at the ends)."""
    n = len(nodes)
    i = max(0, min(n - 2, sum(1 for v in nodes if v <= x) - 1))
    lo = max(0, min(n - 4, i - 1))
    idx = range(lo, lo + min(4, n))
    s = 0.0
    for j in idx:
        w = 1.0
        for k in idx:
            if k != j:
                w *= (x - nodes[k]) / (nodes[j] - nodes[k])
        s += w * vals[j]
    return s


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    rows = list(csv.DictReader(open(os.path.join(sys.argv[1], "table.csv"))))
    by_aw = {}
    for r in rows:
        by_aw.setdefault(float(r["a_over_w"]), []).append((float(r["ca"]), float(r["deform"])))
    print("| a/W | Ca | deform | slope n | Ca error, 4 nodes | Ca error, 7 nodes | "
          "4 nodes, ln deform | 7 nodes, ln deform |")
    print("|---|---|---|---|---|---|---|---|")
    worst = {k: 0.0 for k in ("4", "7", "4l", "7l")}
    for aw, pts in sorted(by_aw.items()):
        pts.sort()
        l = [math.log(c) for c, _ in pts]
        d = [v for _, v in pts]
        ld = [math.log(v) for v in d]
        for i in range(1, len(pts) - 1):
            n = (ld[i + 1] - ld[i - 1]) / (l[i + 1] - l[i - 1])
            out = []
            for step in (4, 2):
                if i % step == 0:
                    out += ["", ""]
                    continue
                keep = list(range(0, len(pts), step))
                nodes = [l[k] for k in keep]
                e_lin = lagrange(nodes, [d[k] for k in keep], l[i]) / d[i] - 1.0
                e_log = math.exp(lagrange(nodes, [ld[k] for k in keep], l[i])) / d[i] - 1.0
                out += [e_lin / n, e_log / n]
            cells = [out[0], out[2], out[1], out[3]]
            for key, v in zip(("4", "7", "4l", "7l"), cells):
                if v != "":
                    worst[key] = max(worst[key], abs(v))
            fmt = lambda v: "" if v == "" else f"{v:+.2%}"
            print(f"| {aw:.3g} | {pts[i][0]:.4g} | {d[i]:.4g} | {n:.2f} | "
                  + " | ".join(fmt(v) for v in cells) + " |")
    print()
    print(f"largest |Ca error|: 4 nodes {worst['4']:.2%} (ln deform {worst['4l']:.2%}), "
          f"7 nodes {worst['7']:.2%} (ln deform {worst['7l']:.2%})")


if __name__ == "__main__":
    main()
