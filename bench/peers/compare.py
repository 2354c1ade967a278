#!/usr/bin/env python3
"""canopy against scipy's solve_bvp at equal error (issue #13), from the
tables of `work_precision --cases` (canopy) and `bench/peers/solve_bvp.py`.

usage: compare.py CANOPY_CASES PEER_TABLE --md OUT.md --data OUT.dat
                  [--second CASES --second-label LABEL]

With --second (canopy's cases from another build, e.g. against an optimised
SUNDIALS), the summary also gives the ratios of that build, read off its own
front in the same way (errors against the first table's reference).

Both tables have one row per solve: `case P tol cpu_seconds-or-nodes ...`
(see the headers). For each case (a cold solve at one P, or the 20-load
sweep, whose time is the sum of its load steps and whose error is the
largest over its loads), the error of a run is

    err = max(|p - p_ref| / p_ref, |λθ0 - λθ0_ref| / λθ0_ref)

against canopy at rtol 1e-12. canopy's time at the error e of a peer run is
read off canopy's work-precision front: the runs that no other run beats in
both time and error, sorted by error, with log(time) interpolated linearly
in log(error) between neighbours; above the largest error of the front it is
the time of canopy's cheapest run (which is more accurate: this favours the
peer), and below the front's smallest error there is no comparison. The
ratio is peer time / canopy time there. Needs only the standard library.
"""
import argparse
import math
import sys
from collections import defaultdict

REF_RTOL = 1e-12


def read(path, peer):
    """{case: {setting: [(P, cpu, p, lt0, maxNs, ok, extra)]}} in file order."""
    out = defaultdict(lambda: defaultdict(list))
    for line in open(path):
        line = line.split("#", 1)[0].split()
        if not line:
            continue
        if peer:  # case P tol nodes cpu p lt0 maxNs status niter
            case, P, tol, nodes, cpu, p, lt, ns, st = line[:9]
            extra = int(nodes)
        else:  # case P rtol cpu p lt0 maxNs status shots
            case, P, tol, cpu, p, lt, ns, st, shots = line[:9]
            extra = int(shots)
        key = case if case.startswith("sweep") else "cold P=%g" % float(P)
        out[key][float(tol)].append((float(P), float(cpu), float(p), float(lt), float(ns),
                                     st == "0", extra))
    return out


def rel(a, b):
    return abs(a - b) / abs(b)


def measure(rows, ref):
    """(cpu, err, err_p, err_lt, err_Ns, extra) of one case at one setting;
    None if a load failed."""
    if len(rows) != len(ref) or not all(r[5] for r in rows):
        return None
    cpu = sum(r[1] for r in rows)
    ep = max(rel(r[2], q[2]) for r, q in zip(rows, ref))
    el = max(rel(r[3], q[3]) for r, q in zip(rows, ref))
    en = max(rel(r[4], q[4]) for r, q in zip(rows, ref))
    extra = max(r[6] for r in rows)
    return cpu, max(ep, el), ep, el, en, extra


def front(points):
    """canopy's work-precision front: (err, cpu) sorted by err, cpu falling."""
    pts = sorted((e, t) for t, e in points if e > 0)
    out, best = [], math.inf
    for e, t in pts:
        if t < best:
            out.append((e, t))
            best = t
    return out


def time_at(fr, e):
    if not fr or e < fr[0][0]:
        return None
    for (e0, t0), (e1, t1) in zip(fr, fr[1:]):
        if e0 <= e <= e1:
            w = math.log(e / e0) / math.log(e1 / e0) if e1 > e0 else 0.0
            return math.exp((1 - w) * math.log(t0) + w * math.log(t1))
    return fr[-1][1]


def canopy_runs(rows, ref):
    """[(rtol, measure or None)] of canopy's runs of one case, loosest first,
    and their front."""
    runs = [(tol, measure(rows[tol], ref)) for tol in sorted(rows, reverse=True)
            if tol != REF_RTOL]
    return runs, front([(m[0], m[1]) for _, m in runs if m is not None])


def peer_runs(peer_rows, ref, fr):
    """[(tol, measure or None, canopy's time at its error or None)]."""
    out = []
    for tol in sorted(peer_rows, reverse=True):
        m = measure(peer_rows[tol], ref)
        out.append((tol, m, time_at(fr, m[1]) if m is not None else None))
    return out


def ratios(runs):
    return [m[0] / tc for _, m, tc in runs if tc]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("canopy")
    ap.add_argument("peer")
    ap.add_argument("--md", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--second")
    ap.add_argument("--second-label", default="second build")
    a = ap.parse_args()
    can, peer = read(a.canopy, False), read(a.peer, True)
    second = read(a.second, False) if a.second else None
    cases = [c for c in can if c in peer]
    cases.sort(key=lambda c: (c.startswith("sweep"), float(c.split("=")[1]) if "=" in c else 0))
    md = open(a.md, "w")
    dat = open(a.data, "w")
    dat.write("# canopy against solve_bvp (bench/peers/compare.py); err = max(err p, err "
              "lambda_theta0) against canopy at rtol 1e-12\n# case: %s\n"
              "# method: 0 canopy, 1 solve_bvp\n"
              "# case method setting cpu_seconds err err_p err_lambda_theta0 err_max_Ns\n"
              % ", ".join("%d %s" % (i, c) for i, c in enumerate(cases)))
    w = md.write
    w("## canopy against scipy solve_bvp\n\n")
    w("Generated by `bench/run.sh` (`bench/peers/solve_bvp.py`, `work_precision --cases`, "
      "`bench/peers/compare.py`). The peer solves the same equations (the regular form, "
      "formulation.md section 1) with `scipy.integrate.solve_bvp` (4th-order collocation "
      "with residual control, analytic `fun_jac` and `bc_jac`, the undeformed shape as first "
      "guess, continuation in log P where a cold start fails, warm starts in the sweep); see "
      "the head of `bench/peers/solve_bvp.py` for how. Scene `parabolic_hole`; the 20-load "
      "sweep is 0.05 ... 2.5 uniform, each load from the one before (canopy: `canopy_sweep`).\n\n")
    w("Error: err = max(err p, err lambda_theta0), relative, against canopy at rtol 1e-12 "
      "(atol 1e-14); for the sweep the largest over its loads, and its time the whole sweep. "
      "Times are CPU seconds of the solve alone (no set-up, no Python start), medians of "
      "repeated cold solves; the peer's are `time.process_time()`. canopy runs at rtol "
      "1e-3 ... 1e-11 (atol = rtol/100), the peer at `tol` 1e-3 ... 1e-8 (its `bc_tol` = tol). "
      "**Equal error**: canopy's time at the peer's error is interpolated log-log along "
      "canopy's front (the runs no other run beats in both time and error); where the peer is "
      "less accurate than every canopy run, canopy's cheapest run is taken (favouring the "
      "peer); where it is more accurate than every canopy run, there is no ratio (—).\n\n")
    summary = []
    for ci, case in enumerate(cases):
        ref = can[case].get(REF_RTOL)
        if not ref or not all(r[5] for r in ref):
            w("### %s\n\nThe reference solve failed.\n\n" % case)
            continue
        w("### %s\n\n" % case)
        w("| method | setting | CPU s | err | err p | err lambda_theta0 | err max N_s | "
          "%s | canopy CPU s at equal err | ratio |\n|---|---|---|---|---|---|---|---|---|---|\n"
          % ("shots / nodes"))
        runs, fr = canopy_runs(can[case], ref)
        for tol, m in runs:
            if m is None:
                w("| canopy | rtol %g | failed |||||||\n" % tol)
                continue
            w("| canopy | rtol %g | %.3g | %.1e | %.1e | %.1e | %.1e | %d | | |\n"
              % ((tol,) + m))
            dat.write("%d 0 %g %.6e %.6e %.6e %.6e %.6e\n" % ((ci, tol) + m[:5]))
        prs = peer_runs(peer[case], ref, fr)
        for tol, m, tc in prs:
            if m is None:
                w("| solve_bvp | tol %g | failed |||||||\n" % tol)
                continue
            w("| solve_bvp | tol %g | %.3g | %.1e | %.1e | %.1e | %.1e | %d | %s | %s |\n"
              % ((tol,) + m + ("%.3g" % tc if tc else "—",
                               "%.1f" % (m[0] / tc) if tc else "—")))
            dat.write("%d 1 %g %.6e %.6e %.6e %.6e %.6e\n" % ((ci, tol) + m[:5]))
        dat.write("\n")
        w("\n")
        r2 = (ratios(peer_runs(peer[case], ref, canopy_runs(second[case], ref)[1]))
              if second and case in second else None)
        summary.append((case, ratios(prs), r2))
    w("Summary: solve_bvp time / canopy time at equal error, over the peer's tolerances "
      "(issue #13 goal 3: at least 10 on every case)%s.\n\n"
      % (", and the same for canopy built against %s (its own runs, the same peer runs)"
         % a.second_label if second else ""))
    cols = ["min ratio", "max ratio", "points", "goal >= 10 met"]
    if second:
        cols += ["%s: %s" % (a.second_label, c) for c in ("min ratio", "max ratio", "met")]
    w("| case | %s |\n|%s\n" % (" | ".join(cols), "---|" * (len(cols) + 1)))

    def cells(r, points):
        if not r:
            return ["—", "—"] + (["0"] if points else []) + ["no comparable point"]
        return (["%.1f" % min(r), "%.1f" % max(r)] + (["%d" % len(r)] if points else []) +
                ["yes" if min(r) >= 10 else "no"])

    for case, r, r2 in summary:
        row = cells(r, True) + (cells(r2, False) if second else [])
        w("| %s | %s |\n" % (case, " | ".join(row)))
    w("\n")
    md.close()
    dat.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
