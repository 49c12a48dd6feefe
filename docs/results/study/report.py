#!/usr/bin/env python3
"""Markdown tables of the study's runs (docs/results/study/README.md), from run directories.

    python3 docs/results/study/report.py passages DIR...    # one row per passage
    python3 docs/results/study/report.py steady DIR...      # straight channel and duct holds
    python3 docs/results/study/report.py lagged BASE DIR... # global_every against every = 1
    python3 docs/results/study/report.py fidelity REF DIR...  # each run against a reference run

Each DIR is a run directory or a sweep directory (its run directories are found below it). The
numbers come from each run's summary.json and scene.toml; the CPU time from the line that
`/usr/bin/time -f "%e s wall %U s user ..."` appended to a log named `task-*.log` beside the
sweep directories, when there is one. Standard library only.
"""

import glob
import json
import os
import re
import sys


def run_dirs(paths):
    out = []
    for p in paths:
        if os.path.exists(os.path.join(p, "summary.json")):
            out.append(p)
        else:
            out += sorted(os.path.dirname(s) for s in glob.glob(os.path.join(p, "*", "summary.json")))
    return out


def scene_value(d, section, key):
    """A value of the resolved scene.toml (flat parse: `[section]` then `key = value`)."""
    cur = None
    with open(os.path.join(d, "scene.toml")) as f:
        for line in f:
            line = line.strip()
            m = re.match(r"^\[(.+)\]$", line)
            if m:
                cur = m.group(1)
                continue
            if cur == section and line.startswith(key + " "):
                v = line.split("=", 1)[1].strip().strip('"')
                try:
                    return float(v)
                except ValueError:
                    return v
    return None


def cpu_seconds(d):
    """User CPU seconds of the sweep task that ran `d`, from /work-style task logs."""
    sweep = os.path.dirname(os.path.abspath(d))
    name = os.path.basename(sweep).replace("study-", "")
    idx = int(os.path.basename(d).split("-")[0])
    log = os.path.join(os.path.dirname(sweep), f"task-{name}-{idx}.log")
    if os.path.exists(log):
        for line in open(log):
            m = re.search(r"([\d.]+) s wall ([\d.]+) s user ([\d.]+) s sys", line)
            if m:
                return float(m.group(1)), float(m.group(2)) + float(m.group(3))
    return None, None


def fmt(v, digits=4):
    if v is None:
        return ""
    if isinstance(v, str):
        return v
    if v != v:
        return "nan"
    if abs(v) >= 1e4 or (abs(v) < 1e-3 and v != 0):
        return f"{v:.2e}"
    return f"{v:.{digits}g}"


def summary(d):
    return json.load(open(os.path.join(d, "summary.json")))


def at_x0(d, col):
    """Value of a timeseries column at x_c = 0 after release (linear interpolation)."""
    rows = [l for l in open(os.path.join(d, "timeseries.csv")) if not l.startswith("#")]
    head = rows[0].strip().split(",")
    ix, ic, ip = head.index("x_c"), head.index(col), head.index("phase")
    prev = None
    for l in rows[1:]:
        r = l.strip().split(",")
        if r[ip] == "hold":
            continue
        x, v = float(r[ix]), float(r[ic])
        if prev and prev[0] <= 0.0 <= x and x > prev[0]:
            t = (0.0 - prev[0]) / (x - prev[0])
            return prev[1] + t * (v - prev[1])
        prev = (x, v)
    return None


def peak(s, key):
    p = s.get(key)
    return (p["value"], p["x"]) if p else (None, None)


def headline(d):
    s = summary(d)
    a1, xa1 = peak(s, "area_peak1")
    a2, xa2 = peak(s, "area_peak2")
    p1, xp1 = peak(s, "perimeter_peak1")
    rel = s.get("relaxation") or {}
    return {
        "V(0)": at_x0(d, "v_cap"),
        "eps(0)": at_x0(d, "eps_wall"),
        "P(0)": at_x0(d, "perimeter_xy"),
        "A1": a1,
        "xA1": xa1,
        "A2": a2,
        "xA2": xa2,
        "P1": p1,
        "xP1": xp1,
        "ret": s.get("retention_time"),
        "x99": rel.get("x_99"),
        "drift": s.get("volume_drift_max"),
        "steps": s["cost"]["steps"],
        "finished": s["finished"],
    }


def passages(dirs):
    print("| geometry | Ca | V_cap(0) | eps(0) | P(0) | A/A_0 peak 1 (x) | A/A_0 peak 2 (x) "
          "| P peak 1 (x) | retention | x_99 | volume drift | steps | wall [s] | CPU [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for d in run_dirs(dirs):
        s = summary(d)
        g = s["scene"] if isinstance(s["scene"], str) else s["scene"].get("name", "?")
        rows.append((g, scene_value(d, "flow", "ca"), d))
    order = {g: i for i, g in enumerate(["S4", "S6", "S8", "A6", "R6", "D6"])}
    rows.sort(key=lambda r: (order.get(r[0], 9), r[1]))
    for g, ca, d in rows:
        h = headline(d)
        wall, cpu = cpu_seconds(d)
        mark = "" if h["finished"] else " (unfinished)"
        print(f"| {g}{mark} | {fmt(ca)} | {fmt(h['V(0)'])} | {fmt(h['eps(0)'])} | {fmt(h['P(0)'])} "
              f"| {fmt(h['A1'], 5)} ({fmt(h['xA1'], 2)}) | {fmt(h['A2'], 5)} ({fmt(h['xA2'], 3)}) "
              f"| {fmt(h['P1'])} ({fmt(h['xP1'], 2)}) | {fmt(h['ret'])} | {fmt(h['x99'], 3)} "
              f"| {fmt(h['drift'])} | {h['steps']} | {fmt(wall, 3)} | {fmt(cpu, 3)} |")


def steady(dirs):
    print("| geometry | Ca | time to steady state | A_0/A_R | V_0 | P_0 (z = 0) | tau_iso,0 | "
          "converged | CPU [s] |")
    print("|---|---|---|---|---|---|---|---|---|")
    rows = []
    for d in run_dirs(dirs):
        s = summary(d)
        g = s["scene"] if isinstance(s["scene"], str) else s["scene"].get("name", "?")
        rows.append((g, scene_value(d, "flow", "ca"), d, s))
    rows.sort(key=lambda r: (r[0], r[1]))
    for g, ca, d, s in rows:
        st = s.get("steady") or {}
        _, cpu = cpu_seconds(d)
        print(f"| {g} | {fmt(ca)} | {fmt(st.get('t_steady'))} | {fmt(st.get('area_ratio_ref'), 5)} "
              f"| {fmt(st.get('v_cap'), 5)} | {fmt(st.get('perimeter_xy'), 5)} | {fmt(st.get('tau_iso'))} "
              f"| {st.get('converged')} | {fmt(cpu, 3)} |")


def lagged(base, dirs):
    """Runs of the lagged sweep against the passages at the same Ca with global_every = 1."""
    ref = {}
    for d in run_dirs([base]):
        lag = scene_value(d, "resolution", "global_lag") or "hold"
        if scene_value(d, "resolution", "global_every") in (1, 1.0) and lag == "hold":
            g = summary(d)["scene"]
            if g == "S4":
                ref[scene_value(d, "flow", "ca")] = d
    keys = ["V(0)", "eps(0)", "P(0)", "A1", "A2", "ret"]
    print("| Ca | global_every | global_lag | V_cap(0) | eps(0) | P(0) | A/A_0 peak 1 | A/A_0 peak 2 "
          "| retention | largest relative difference | steps | global solves | CPU [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    runs = []
    for ca, d in ref.items():
        runs.append((ca, 1, "hold", d))
    for d in run_dirs(dirs):
        # Runs from before `resolution.global_lag` existed held the global part.
        lag = scene_value(d, "resolution", "global_lag") or "hold"
        runs.append((scene_value(d, "flow", "ca"), int(scene_value(d, "resolution", "global_every")),
                     lag, d))
    runs.sort(key=lambda r: (r[0], r[1], r[2]))
    for ca, every, lag, d in runs:
        h = headline(d)
        _, cpu = cpu_seconds(d)
        diff = ""
        if ca in ref and (every, lag) != (1, "hold"):
            r = headline(ref[ca])
            worst = max(abs(h[k] / r[k] - 1.0) for k in keys if h[k] and r[k])
            diff = fmt(worst, 2)
        print(f"| {fmt(ca)} | {every} | {lag} | " + " | ".join(fmt(h[k], 5) for k in keys)
              + f" | {diff} | {h['steps']} | {summary(d)['cost']['global_solves']} | {fmt(cpu, 3)} |")


def fidelity(ref, dirs):
    """Each run's headline observables and their difference from the reference run REF
    (relative, positions in capsule radii)."""
    keys = [("V(0)", "V_cap(0)"), ("eps(0)", "eps(0)"), ("P(0)", "P(0)"), ("A1", "A/A_0 peak 1"),
            ("xA1", "x of A peak 1"), ("A2", "A/A_0 peak 2"), ("xA2", "x of A peak 2"),
            ("P1", "P peak 1"), ("xP1", "x of P peak 1"), ("ret", "retention"),
            ("x99", "x_99")]
    r = headline(ref)
    runs = run_dirs(dirs)
    print("| observable | " + os.path.basename(os.path.normpath(ref)) + " | "
          + " | ".join(os.path.basename(os.path.normpath(d)) for d in runs) + " |")
    print("|---" * (len(runs) + 2) + "|")
    hs = [headline(d) for d in runs]
    for k, label in keys:
        cells = []
        for h in hs:
            if h[k] is None or r[k] is None:
                cells.append("")
            elif k.startswith("x"):
                cells.append(f"{fmt(h[k], 5)} ({h[k] - r[k]:+.2g})")
            else:
                cells.append(f"{fmt(h[k], 5)} ({h[k] / r[k] - 1.0:+.2%})")
        print(f"| {label} | {fmt(r[k], 5)} | " + " | ".join(cells) + " |")
    print(f"| steps | {r['steps']} | " + " | ".join(str(h["steps"]) for h in hs) + " |")


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        sys.exit(2)
    what, args = sys.argv[1], sys.argv[2:]
    if what == "passages":
        passages(args)
    elif what == "steady":
        steady(args)
    elif what == "lagged":
        lagged(args[0], args[1:])
    elif what == "fidelity":
        fidelity(args[0], args[1:])
    else:
        print(__doc__)
        sys.exit(2)


if __name__ == "__main__":
    main()
