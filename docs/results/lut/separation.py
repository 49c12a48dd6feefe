#!/usr/bin/env python3
"""How well each pair of observables separates Ca: the measurement noise carried into Gs.

    python3 docs/results/lut/separation.py TABLE_DIR [TABLE_DIR ...] [--binary BINARY]
        [--within A_MIN A_MAX CA_MIN CA_MAX]

For every table and both pairs of observables (the projected area and deformation, the
perimeter and velocity), an event is placed at each node of the table (its own observables, in
the physical units of a 20 um channel at 0.04 uL/s and 15 mPa s: `U = Q / W^2 = 0.1 m/s`) and
inverted with `capsule-constriction invert` three times:

1. with a standard deviation of 1 % of the event's value in the first observable only,
2. the same in the second observable only,
3. with an example noise model of an RT-DC camera: area 1 um^2, deformation 0.002,
   perimeter 0.5 um, velocity 1 % of U (0.001 m/s), independent.

`invert` propagates the noise through the exact inverse Jacobian of the table's interpolant, so
its `gs_rel_noise` column is the standard deviation of ln Ca (= the relative one of Gs) that the
noise causes. A noise in events' units that is the same for every event cannot be given as 1 %
of each event's value, so runs 1 and 2 use a noise of 1 unit and scale the linear result by
1 % of the event's value.

A second table is the sensitivity of each observable alone to Ca at a known size: the slope
`d ln(o) / d ln(Ca)` at fixed `a/W` along the table's nodes (central differences, one-sided at
the ends), and the error of Gs that 1 % noise in `o` causes when the size is known
(`0.01 / |slope|`). `--within` keeps the nodes inside a range of `a/W` and `Ca` (to
compare tables over their common range). Prints one Markdown table (median and range over the
nodes).
"""
import argparse
import csv
import math
import os
import statistics
import subprocess
import tempfile

WIDTH, FLOW, VISC = 20.0, 0.04, 15.0
U = FLOW * 1e-9 / (WIDTH * 1e-6) ** 2  # m/s

PAIRS = {
    "area-deform": (("area_um", "area_over_w2", WIDTH**2, "--noise-area", 1.0),
                    ("deform", "deform", 1.0, "--noise-deform", 0.002)),
    "perimeter-velocity": (("perimeter_um", "perimeter_over_w", WIDTH, "--noise-perimeter", 0.5),
                           ("velocity_m_s", "v_cap_over_u", U, "--noise-velocity", 0.01 * U)),
}


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def select(events, within):
    if not within:
        return events
    lo_a, hi_a, lo_c, hi_c = within
    return [r for r in events if lo_a - 1e-9 <= float(r["a_over_w"]) <= hi_a + 1e-9
            and lo_c * (1 - 1e-9) <= float(r["ca"]) <= hi_c * (1 + 1e-9)]


def invert(binary, table, pair, events, noise, tmp):
    ev = os.path.join(tmp, "events.csv")
    (c1, k1, s1, o1, _), (c2, k2, s2, o2, _) = PAIRS[pair]
    with open(ev, "w") as f:
        f.write(f"{c1},{c2}\n")
        for r in events:
            f.write(f"{float(r[k1]) * s1!r},{float(r[k2]) * s2!r}\n")
    out = os.path.join(tmp, "events.gs.csv")
    cmd = [binary, "invert", ev, "--table", table, "--observables", pair, "--width", str(WIDTH),
           "--flow-rate", str(FLOW), "--viscosity", str(VISC), o1, repr(noise[0]), o2,
           repr(noise[1]), "-o", out]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return [float(r["gs_rel_noise"]) if r["in_table"] == "true" else None for r in rows(out)]


def summary(values):
    v = [x for x in values if x is not None]
    if not v:
        return "(no event inside)"
    return f"{100 * statistics.median(v):.3g} % ({100 * min(v):.3g}-{100 * max(v):.3g})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tables", nargs="+", metavar="TABLE_DIR")
    ap.add_argument("--binary", default="capsule-constriction")
    ap.add_argument("--within", nargs=4, type=float,
                    metavar=("A_MIN", "A_MAX", "CA_MIN", "CA_MAX"))
    a = ap.parse_args()
    binary, within, args = a.binary, a.within, a.tables
    print("| table | pair | nodes inside | 1 % in the first | 1 % in the second | example noise |")
    print("|---|---|---|---|---|---|")
    for table in args:
        events = select(rows(os.path.join(table, "table.csv")), within)
        name = os.path.basename(os.path.normpath(table))
        for pair, ((_, k1, s1, _, n1), (_, k2, s2, _, n2)) in PAIRS.items():
            with tempfile.TemporaryDirectory() as tmp:
                unit1 = invert(binary, table, pair, events, (1.0, 0.0), tmp)
                unit2 = invert(binary, table, pair, events, (0.0, 1.0), tmp)
                example = invert(binary, table, pair, events, (n1, n2), tmp)
            rel1 = [None if u is None else u * 0.01 * float(r[k1]) * s1
                    for u, r in zip(unit1, events)]
            rel2 = [None if u is None else u * 0.01 * float(r[k2]) * s2
                    for u, r in zip(unit2, events)]
            inside = sum(x is not None for x in example)
            print(f"| {name} | {pair} | {inside}/{len(events)} | {summary(rel1)} | "
                  f"{summary(rel2)} | {summary(example)} |")
    sensitivity(args, within)


def slopes(events, key):
    """d ln(o) / d ln(Ca) at every node, along Ca at fixed a/W."""
    by_size = {}
    for r in events:
        by_size.setdefault(float(r["a_over_w"]), []).append(
            (math.log(float(r["ca"])), math.log(float(r[key]))))
    out = []
    for line in by_size.values():
        line.sort()
        for i in range(len(line)):
            j, k = max(i - 1, 0), min(i + 1, len(line) - 1)
            out.append((line[k][1] - line[j][1]) / (line[k][0] - line[j][0]))
    return out


def sensitivity(tables, within):
    print()
    print("| table | observable | median slope d ln o / d ln Ca (range) | "
          "Gs error for 1 % in o, size known (median) |")
    print("|---|---|---|---|")
    for table in tables:
        events = select(rows(os.path.join(table, "table.csv")), within)
        name = os.path.basename(os.path.normpath(table))
        for label, key in (("area", "area_over_w2"), ("deform", "deform"),
                           ("perimeter", "perimeter_over_w"), ("velocity", "v_cap_over_u")):
            sl = slopes(events, key)
            med = statistics.median(sl)
            print(f"| {name} | {label} | {med:.3g} ({min(sl):.3g} to {max(sl):.3g}) | "
                  f"{0.01 / abs(statistics.median(abs(x) for x in sl)):.1%} |")


if __name__ == "__main__":
    main()
