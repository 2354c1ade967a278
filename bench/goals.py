#!/usr/bin/env python3
"""The numbers behind the goals of issue #13, appended to docs/performance.md
by bench/run.sh.

usage: goals.py CANOPY_BINARY CASES_TABLE [--report MD] [--peer PEER_MD] >> MD

It measures with the command-line program (processes, as a user runs it):
the 100-load sweep 0.05 ... 2.5 on parabolic_hole and a whole `canopy solve`
process at P = 1 (CPU time of the child process, median of repeated runs,
next to that of a process that only starts and exits, as the machine's speed),
the cold solves at P = 0.01 and P = 1 (cpu_seconds + setup_seconds from
--json), and reads the tolerance proportionality off CASES_TABLE (the
output of `work_precision --cases`: cold solves at P = 0.01, 0.1, 0.4, 1 and
the 20-load sweep at rtol 1e-3 ... 1e-11 against rtol 1e-12). The small-load
step ratio comes from the report's table "Small loads" (--report, the
docs/performance.md that work_precision wrote), the ratios against solve_bvp
from bench/peers/compare.py's table (--peer). Needs only the standard
library.
"""
import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
from collections import defaultdict

SCENE = "examples/scenes/parabolic_hole.ini"
RTOLS = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10]


def child_cpu(cmd):
    """CPU seconds (user + system) of one run of cmd."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def median_cpu(cmd, runs):
    return statistics.median(child_cpu(cmd) for _ in range(runs))


def solve_json(canopy, P):
    out = subprocess.run([canopy, "solve", SCENE, "--set", f"load.P={P}", "--json"],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def cold_seconds(canopy, P, runs=5):
    """Median of cpu_seconds + setup_seconds, and the last result."""
    rs = [solve_json(canopy, P) for _ in range(runs)]
    return statistics.median(r["cpu_seconds"] + r["setup_seconds"] for r in rs), rs[-1]


def read_cases(path):
    """{case: {rtol: [(P, p, lt0, maxNs)]}}."""
    out = defaultdict(lambda: defaultdict(list))
    for line in open(path):
        f = line.split("#", 1)[0].split()
        if not f:
            continue
        case, P, rtol, _cpu, p, lt, ns, status = f[:8]
        if int(status) != 0:
            continue
        name = case if case != "cold" else f"cold P={float(P):g}"
        out[name][float(rtol)].append((float(P), float(p), float(lt), float(ns)))
    return out


def proportionality(cases):
    """Rows (case, [max err / rtol per rtol], monotone)."""
    rows = []
    for name, by in cases.items():
        ref = {P: v for P, *v in by.get(1e-12, [])}
        ratios, errs = [], []
        for rt in RTOLS:
            runs = [r for r in by.get(rt, []) if r[0] in ref]
            if not runs:
                ratios.append(None)
                errs.append(None)
                continue
            e = max(abs(v - w) / abs(w) for P, *vs in runs for v, w in zip(vs, ref[P]))
            errs.append(e)
            ratios.append(e / rt)
        known = [e for e in errs if e is not None]
        monotone = all(b <= a for a, b in zip(known, known[1:]))
        rows.append((name, ratios, errs, monotone))
    return rows


def table_rows(path, first_cell):
    """The cells of the markdown table rows of path whose first cell is first_cell."""
    rows = []
    for line in open(path):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0] == first_cell:
            rows.append(cells)
    return rows


def peer_ratios(path):
    """{case: smallest ratio solve_bvp time / canopy time at equal error}."""
    out, case = {}, None
    for line in open(path):
        if line.startswith("### "):
            case = line[4:].strip()
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if case and line.startswith("| solve_bvp") and cells[-1] not in ("", "—"):
            out[case] = min(out.get(case, math.inf), float(cells[-1]))
    return out


def linkage(canopy):
    """How the program was linked (CANOPY_STATIC_CLI in CMakeLists.txt)."""
    out = subprocess.run(["ldd", canopy], capture_output=True, text=True)
    text = out.stdout + out.stderr
    if "not a dynamic executable" in text:
        return "a wholly static program"
    shared = [l.split()[0] for l in out.stdout.splitlines() if "=>" in l]
    return "shared: " + ", ".join(shared) if shared else "linkage unknown"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("canopy")
    ap.add_argument("cases")
    ap.add_argument("--report")
    ap.add_argument("--peer")
    args = ap.parse_args()
    canopy = args.canopy
    sweep = median_cpu([canopy, "sweep", SCENE, "--loads", "0.05:2.5:100", "--quiet"], 5)
    proc = median_cpu([canopy, "solve", SCENE, "--set", "load.P=1", "--quiet"], 21)
    # the machine's speed in this run: a process that only starts and exits
    idle = median_cpu([canopy, "--help"], 21)
    c1, r1 = cold_seconds(canopy, 1)
    c001, r001 = cold_seconds(canopy, 0.01)
    print("## Issue #13: the goals and where they stand")
    print()
    print("Generated by `bench/goals.py` (called by `bench/run.sh`), with Debian's SUNDIALS. "
          "Process CPU times are user + system of the child process (`getrusage`), medians "
          "of repeated runs; solve times are `cpu_seconds + setup_seconds` of `--json`.")
    print()
    print("| goal | target | measured | met |")
    print("|---|---|---|---|")
    print(f"| 100-load sweep 0.05...2.5, `canopy sweep` process | <= 0.05 s | {sweep:.3g} s | "
          f"{'yes' if sweep <= 0.05 else 'no'} |")
    print(f"| `canopy solve` process at P = 1 | <= 5 ms | {1e3 * proc:.3g} ms "
          f"(solve {1e3 * r1['cpu_seconds']:.3g} ms, set-up {1e3 * r1['setup_seconds']:.3g} ms, "
          f"{r1['shots']} shots) | {'yes' if proc <= 0.005 else 'no'} |")
    ratio = c001 / c1
    print(f"| cold P = 0.01 against cold P = 1 | <= 5 | {ratio:.3g} ({c001:.3g} s / {c1:.3g} s; "
          f"{r001['shots']} and {r1['shots']} shots, {r001['ode_steps']} and {r1['ode_steps']} "
          f"ODE steps) | {'yes' if ratio <= 5 else 'no'} |")
    small = table_rows(args.report, "parabolic_hole") if args.report else []
    if small:
        r = float(small[0][-1])
        print(f"| log sweep 0.001:5:60, step at P <= 0.003 against 0.5 <= P <= 2 | <= 3 | "
              f"{r:.3g} (\"Small loads\" above) | {'yes' if r <= 3 else 'no'} |")
    peer = peer_ratios(args.peer) if args.peer and os.path.exists(args.peer) else {}
    if peer:
        worst = min(peer.values())
        cells = ", ".join(f"{k} {v:.2g}" for k, v in peer.items())
        print(f"| >= 10x faster than solve_bvp at equal error | every case | smallest ratio per "
              f"case: {cells} | {'yes' if worst >= 10 else 'no'} |")
    else:
        print("| >= 10x faster than solve_bvp at equal error | every case | not measured in "
              "this run (no scipy) | — |")
    print()
    print(f"The machine's speed in this run: a `canopy --help` process (it only starts and "
          f"exits) took {1e3 * idle:.3g} ms CPU ({linkage(canopy)}). On this virtual machine "
          f"that time has varied by up to 50 % within an hour, and the solves' times with it: "
          f"compare runs by their counts (shots, ODE steps), or by times relative to this one.")
    print()
    print("Tolerance proportionality (goal 4): the largest relative error of p, lambda_theta0 "
          "and max N_s (over the loads of the sweep) divided by rtol, against rtol 1e-12, from "
          "`work_precision --cases` (zone ends: see the work-precision tables above). "
          "The goal is <= 10 at every rtol and errors that fall monotonically.")
    print()
    print("| case | " + " | ".join(f"rtol {rt:g}" for rt in RTOLS) + " | <= 10 rtol | monotone |")
    print("|---|" + "---|" * (len(RTOLS) + 2))
    for name, ratios, errs, monotone in proportionality(read_cases(args.cases)):
        cells = ["—" if r is None else f"{r:.2g}" for r in ratios]
        ok = all(r is not None and r <= 10 for r in ratios)
        print(f"| {name} | " + " | ".join(cells) + f" | {'yes' if ok else 'no'} | "
              f"{'yes' if monotone else 'no'} |")
    print()


if __name__ == "__main__":
    main()
