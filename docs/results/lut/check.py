#!/usr/bin/env python3
"""Interpolation error of a lookup table against direct runs at off-grid points.

    python3 docs/results/lut/check.py CHECK_DIR TABLE_DIR [BINARY] [--observables perimeter-velocity]

CHECK_DIR is a table built by `capsule-constriction lut` at off-grid points (for example
scenes/lut-rtdc-20um-check.toml: the cell centres of scenes/lut-rtdc-20um-small.toml), TABLE_DIR
the table under test. Each check run's steady observables (projected area and deformation, in
the physical units of TABLE_DIR's dclab block) are inverted through TABLE_DIR with
`capsule-constriction invert` (no measurement noise); the inverted Ca and a/W are compared with
the run's own. At a fixed channel, flow rate and viscosity Gs = eta U / Ca, so the relative
error of Gs is Ca_true / Ca_inverted - 1. With `--observables perimeter-velocity` the pair
inverted is the perimeter and the capsule velocity instead (a throat table's: U = Q / W^2).
Prints a Markdown table and a summary.
"""
import argparse
import csv
import json
import os
import subprocess
import tempfile


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("check", metavar="CHECK_DIR")
    ap.add_argument("table", metavar="TABLE_DIR")
    ap.add_argument("binary", nargs="?", default="capsule-constriction")
    ap.add_argument("--observables", default="area-deform",
                    choices=["area-deform", "perimeter-velocity"])
    a = ap.parse_args()
    check, table, binary, obs = a.check, a.table, a.binary, a.observables
    meta = json.load(open(os.path.join(table, "table.json")))
    d = meta.get("dclab") or {}
    width = d.get("channel_width_um", 20.0)
    flow = d.get("flow_rate_uls", 0.04)
    visc = d.get("viscosity_mpas", 15.0)
    u = flow * 1e-9 / (width * 1e-6) ** 2  # m/s
    if obs == "perimeter-velocity":
        cols = (("perimeter_um", "perimeter_over_w", width), ("velocity_m_s", "v_cap_over_u", u))
        head = "perimeter [um] | velocity [m/s]"
    else:
        cols = (("area_um", "area_over_w2", width * width), ("deform", "deform", 1.0))
        head = "area [um^2] | deform"
    pts = rows(os.path.join(check, "table.csv"))
    with tempfile.TemporaryDirectory() as tmp:
        ev = os.path.join(tmp, "events.csv")
        with open(ev, "w") as f:
            f.write(f"{cols[0][0]},{cols[1][0]}\n")
            for p in pts:
                f.write(",".join(repr(float(p[k]) * s) for _, k, s in cols) + "\n")
        out = os.path.join(tmp, "events.gs.csv")
        subprocess.run([binary, "invert", ev, "--table", table, "--observables", obs,
                        "--width", str(width), "--flow-rate", str(flow), "--viscosity", str(visc),
                        "-o", out], check=True, stdout=subprocess.DEVNULL)
        res = rows(out)
    print(f"| a/W | Ca | {head} | a/W inverted | Ca inverted | error Gs | error a | "
          "stated interpolation uncertainty of Gs | error within it |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    errs = []
    for p, r in zip(pts, res):
        aw, ca = float(p["a_over_w"]), float(p["ca"])
        o1, o2 = (float(p[k]) * s for _, k, s in cols)
        if r["in_table"] != "true":
            print(f"| {aw:.4g} | {ca:.4g} | {o1:.4g} | {o2:.4g} | outside | | | | | |")
            continue
        aw_i, ca_i = float(r["a_over_w"]), float(r["ca"])
        e_gs = ca / ca_i - 1.0
        e_a = aw_i / aw - 1.0
        u = float(r["gs_rel_interpolation"]) if r["gs_rel_interpolation"] else float("nan")
        errs.append((abs(e_gs), abs(e_a), abs(e_gs) <= u))
        print(f"| {aw:.4g} | {ca:.4g} | {o1:.4g} | {o2:.4g} | {aw_i:.4g} | "
              f"{ca_i:.4g} | {e_gs:+.2%} | {e_a:+.2%} | {u:.2%} | {'yes' if abs(e_gs) <= u else 'no'} |")
    if errs:
        g = sorted(e[0] for e in errs)
        a = sorted(e[1] for e in errs)
        print()
        print(f"{len(errs)} of {len(pts)} points inside; |error Gs|: median {g[len(g) // 2]:.2%}, "
              f"largest {g[-1]:.2%}; |error a|: median {a[len(a) // 2]:.2%}, largest {a[-1]:.2%}; "
              f"error within the stated uncertainty at {sum(e[2] for e in errs)} of {len(errs)}")


if __name__ == "__main__":
    main()
