#!/usr/bin/python3
"""Peer of canopy for issue #13: scipy.integrate.solve_bvp on the same physics.

The problem is canopy's, in the regular form of the project's formulation
notes (section 1): states r̄, φ̄ and F = r N_s as functions of the undeformed
arclength s from the skirt C (s = 0) to the ring E (s = S),

    d r̄/ds = -λs cos φ̄
    d φ̄/ds = (N_θ sin φ̄ - p λs r̄) / F
    d F/ds  = -N_θ cos φ̄

with N_s = F / r(s), λθ = r̄ / r(s), and the Hookean closure of src/material.c
(isotropic or orthotropic): with the wrinkle margin

    g = N_θ,taut - N_cr = E_θ (λθ - 1) + ν_θ (E_θ/E_s) N_s - N_cr

a taut point has N_θ = N_cr + g, λs = λs,wr - (ν_s/E_θ) g, and a wrinkled one
(g < 0) N_θ = N_cr, λs = λs,wr = 1 + (N_s - (E_s/E_θ) ν_s N_cr)/E_s: both are
N_θ = N_cr + max(g, 0), λs = λs,wr - (ν_s/E_θ) max(g, 0), the state-based
wrinkle test of formulation.md section 2. z̄ enters no other equation and is
left out (canopy integrates it for the profile only).

Unknown parameters: λθ0 and p (solve_bvp's `p`). Boundary conditions, the
same as src/bc.c: at C r̄ = r0 λθ0, φ̄ = β + π/2, F = P / (2π cos β) with
β = asin(r̄0 / L); at E r̄ = r_E and sin φ̄ = 0. Three states, two
parameters, five conditions.

How solve_bvp is used (as well as we can):
  * analytic Jacobians: fun_jac (d f/d y and d f/d p) and bc_jac;
  * scaled unknowns so that every component is O(1) at every load, because
    solve_bvp's residual test is relative to 1 + |f|: q = F / P and p̂ = p / P;
  * the initial guess is the undeformed shape (r̄ = r, φ̄ the undeformed normal
    angle), λθ0 = 1, p̂ from the small-load limit p = P / (π (r0² - r_E²))
    (formulation.md section 4.4), and q from the axial equilibrium
    2π F sin φ̄ = P - π p (r0² - r̄²) with that p, floored at 5 % of q(C);
  * a cold start is tried from that guess (giving up at COLD_TRY_NODES
    nodes); where it fails, continuation in log P from the nearest load of
    P_ANCHOR that converges cold, at the loose CONT_TOL, each step from the
    previous solution, the step halved after a failure (each step gives up at
    STEP_GROWTH times the previous mesh); the solution at P is then tightened
    to the requested tol by factors of 100. The time counted includes every
    failed attempt and the whole continuation;
  * warm starts (sweep and continuation) use the previous solution's
    interpolant on a uniform mesh of a quarter of its nodes: solve_bvp never
    removes nodes, and the old mesh made the 20-load sweep 25 times slower
    at tol 1e-8;
  * the wrinkle switch max(g, 0) makes solve_bvp struggle: with the exact
    switch (`--smooth 0`; its derivative the Heaviside step, as canopy's
    zone test) it converged at P = 0.1 and 1 up to tol 1e-8 and at P = 0.01 up
    to tol 1e-6 (to err p 5e-11 at P = 1, tol 1e-8), but at tol 1e-8 and
    P = 0.01 it
    refines without end at the zone start s_B (mesh spacing 1e-12 there,
    mesh caps of 1e4 and 4e4 nodes both exceeded). By default (`--smooth
    auto`) the switch is the smooth maximum (g + sqrt(g² + δ²)) / 2 with
    δ = W E_θ h, W = SMOOTH_C sqrt(tol) = 3e-3 sqrt(tol): its bias in p and
    λθ0, measured as about C W² with C <= 500 (P = 0.01; 30 at P = 1), is
    about 5e-3 tol, below the collocation error. `--smooth W` fixes W.

The undeformed meridian: the parabola r = a z² + b z + c (scene shape
`parabola`) with closed-form arclength s(z); z(s) is tabulated at 4097
uniform s (Newton on the closed form, to round-off) and interpolated by cubic
Hermite with dz/ds = 1/sqrt(1 + r'(z)²), like src/geometry.c (4096 nodes):
the interpolation error is about 1e-15.

Output: one whitespace row per solve (header names the columns):
    case P tol nodes cpu_seconds p lambda_theta0 max_Ns status niter
case is `cold` or `sweepN`; cpu_seconds is process CPU time of the solve
(median of repeats for cold solves; for a sweep, the time of that load's
step, the first including its cold start); status 0 = converged. max_Ns is
the maximum of F / r over the collocation solution's C¹ interpolant (every
mesh node, refined by a bounded scalar search around the largest).

usage: solve_bvp.py SCENE [--set SECTION.KEY=VALUE]... [--cold P,P,...]
                          [--sweep FROM:TO:N] [--tols T,T,...] [--smooth auto|W]
                          [--staged] [--repeat-seconds X] [--verbose]
"""
import argparse
import configparser
import math
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # canopy is single-threaded too
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.integrate import solve_bvp  # noqa: E402
from scipy.optimize import minimize_scalar  # noqa: E402

# Loads at which a cold start is tried first when the requested one fails.
P_ANCHOR = (1.0, 0.4)
# Mesh caps: a cold attempt gives up at COLD_NODES nodes (several times the
# finest converged mesh of the cases at tol 1e-8), and a continuation step
# at STEP_GROWTH times its starting mesh, so that a failing attempt costs
# little; the step is then halved.
COLD_NODES = 10000
# The first cold attempt from the undeformed guess gives up sooner: 3 times
# the finest mesh of a converged cold solve at tol 1e-8 (about 1000 nodes).
COLD_TRY_NODES = 3000
STEP_GROWTH = 4
# Continuation steps run at this tolerance (or the requested one if looser);
# only the last load is then solved at the requested tolerance, from the
# continuation's solution: tight tolerances at intermediate loads of small P
# cost meshes of 1e5 nodes for nothing.
CONT_TOL = 1e-3
TIGHTEN_FACTOR = 100.0
# The smooth maximum's width W (relative to E_theta h) at tolerance tol when
# --smooth auto (the default): W = SMOOTH_C sqrt(tol). Measured on
# parabolic_hole, its bias in p and lambda_theta0 is about C W^2 with C <= 500
# (P = 0.01; 30 at P = 1), so about 5e-3 tol, below the collocation error.
# With the exact switch (W = 0) solve_bvp refines without end at the zone
# start at tight tolerances (spacing 1e-12 at s_B, P = 0.01, tol 1e-8).
SMOOTH_C = 3e-3
GUESS_NODES = 101
STAGED = False


class Scene:
    """The parts of a canopy scene file this peer supports."""

    def __init__(self, path, overrides=()):
        cp = configparser.ConfigParser(inline_comment_prefixes=(";", "#"))
        cp.read_string(open(path).read())
        for kv in overrides:
            key, val = kv.split("=", 1)
            sec, k = key.split(".", 1)
            if not cp.has_section(sec):
                cp.add_section(sec)
            cp.set(sec, k, val)

        def get(sec, key, default=None):
            if cp.has_option(sec, key):
                return cp.get(sec, key)
            if default is None:
                raise SystemExit("solve_bvp.py: %s: missing %s.%s" % (path, sec, key))
            return default

        if get("shape", "type") != "parabola":
            raise SystemExit("solve_bvp.py: only shape.type = parabola is supported")
        if get("material", "model", "hooke") != "hooke":
            raise SystemExit("solve_bvp.py: only material.model = hooke is supported")
        if get("pressure", "distribution", "uniform") != "uniform":
            raise SystemExit("solve_bvp.py: only uniform pressure is supported")
        self.a = float(get("shape", "a", "0"))
        self.b = float(get("shape", "b", "0"))
        self.c = float(get("shape", "c", "0"))
        self.Z = float(get("shape", "height"))
        self.L = float(get("cords", "length"))
        Eh, nu = float(get("material", "Eh", "1")), float(get("material", "nu", "0.5"))
        if cp.has_option("material", "Es_h"):
            self.Es = float(get("material", "Es_h"))
            self.Et = float(get("material", "Etheta_h"))
            self.nus = float(get("material", "nu_s"))
            self.nut = float(get("material", "nu_theta"))
        else:
            self.Es = self.Et = Eh
            self.nus = self.nut = nu
        self.Ncr = float(get("material", "N_cr", "0"))
        self.P = float(get("load", "P", "0.4"))
        self._tabulate()

    # --- the undeformed meridian -------------------------------------------
    def _s_of_z(self, z):
        u = 2.0 * self.a * z + self.b
        if self.a == 0.0:
            return z * math.sqrt(1.0 + self.b * self.b)
        prim = lambda v: (v * np.sqrt(1.0 + v * v) + np.arcsinh(v)) / (4.0 * self.a)
        return prim(u) - prim(self.b)

    def _tabulate(self, n=4097):
        self.S = float(self._s_of_z(self.Z))
        s = np.linspace(0.0, self.S, n)
        z = s * self.Z / self.S
        for _ in range(60):
            dz = (self._s_of_z(z) - s) * self._dzds(z)
            z = np.clip(z - dz, 0.0, self.Z)
            if np.max(np.abs(dz)) < 1e-16:
                break
        z[0], z[-1] = 0.0, self.Z
        self.tab_h = self.S / (n - 1)
        self.tab_z = z
        self.tab_dz = self._dzds(z) * self.tab_h
        self.r0 = self.c
        self.rE = (self.a * self.Z + self.b) * self.Z + self.c

    def _dzds(self, z):
        u = 2.0 * self.a * z + self.b
        return 1.0 / np.sqrt(1.0 + u * u)

    def z_of_s(self, s):
        x = np.clip(s / self.tab_h, 0.0, len(self.tab_z) - 1.0)
        i = np.minimum(x.astype(np.intp), len(self.tab_z) - 2)
        u = x - i
        u2 = u * u
        u3 = u2 * u
        return ((2 * u3 - 3 * u2 + 1) * self.tab_z[i] + (u3 - 2 * u2 + u) * self.tab_dz[i]
                + (-2 * u3 + 3 * u2) * self.tab_z[i + 1] + (u3 - u2) * self.tab_dz[i + 1])

    def r_of_s(self, s):
        z = self.z_of_s(s)
        return (self.a * z + self.b) * z + self.c


class Problem:
    """fun, fun_jac, bc, bc_jac of solve_bvp at one load P, scaled unknowns:
    y = (r̄, φ̄, q = F / P), parameters (λθ0, p̂ = p / P)."""

    def __init__(self, sc, P, smooth=0.0):
        self.sc, self.P = sc, P
        self.delta = smooth * sc.Et
        self.w = 1.0 - sc.nus * sc.nut

    def _closure(self, x, y):
        sc, P = self.sc, self.P
        r = sc.r_of_s(x)
        rb, q = y[0], y[2]
        Ns, lt = P * q / r, rb / r
        g = sc.Et * (lt - 1.0) + sc.nut * sc.Et / sc.Es * Ns - sc.Ncr
        if self.delta > 0.0:
            root = np.sqrt(g * g + self.delta * self.delta)
            m, dm = 0.5 * (g + root), 0.5 * (1.0 + g / root)
        else:
            m, dm = np.maximum(g, 0.0), (g >= 0.0).astype(float)
        k = sc.nus / sc.Et
        ls = 1.0 + (Ns - sc.Es / sc.Et * sc.nus * sc.Ncr) / sc.Es - k * m
        Nt = sc.Ncr + m
        return r, ls, Nt, m, dm, k

    def fun(self, x, y, par):
        r, ls, Nt, _, _, _ = self._closure(x, y)
        phb, q = y[1], y[2]
        c, sn = np.cos(phb), np.sin(phb)
        P, pp = self.P, par[1]
        return np.vstack((-ls * c, (Nt / P * sn - pp * ls * y[0]) / q, -Nt / P * c))

    def fun_jac(self, x, y, par):
        sc, P, pp = self.sc, self.P, par[1]
        r, ls, Nt, m, dm, k = self._closure(x, y)
        rb, phb, q = y
        c, sn = np.cos(phb), np.sin(phb)
        # g depends on rb through λθ = rb / r and on q through N_s = P q / r
        g_rb, g_q = sc.Et / r, sc.nut * sc.Et / sc.Es * P / r
        Nt_rb, Nt_q = dm * g_rb, dm * g_q
        ls_rb, ls_q = -k * dm * g_rb, P / (sc.Es * r) - k * dm * g_q
        fphb = (Nt / P * sn - pp * ls * rb) / q
        n = len(x)
        J = np.empty((3, 3, n))
        J[0, 0] = -c * ls_rb
        J[0, 1] = ls * sn
        J[0, 2] = -c * ls_q
        J[1, 0] = (Nt_rb / P * sn - pp * (ls_rb * rb + ls)) / q
        J[1, 1] = Nt / P * c / q
        J[1, 2] = (Nt_q / P * sn - pp * ls_q * rb) / q - fphb / q
        J[2, 0] = -c * Nt_rb / P
        J[2, 1] = Nt / P * sn
        J[2, 2] = -c * Nt_q / P
        Jp = np.zeros((3, 2, n))
        Jp[1, 1] = -ls * rb / q
        return J, Jp

    def _skirt(self, lt0):
        sc = self.sc
        rb0 = sc.r0 * lt0
        sb = min(max(rb0 / sc.L, -1.0 + 1e-15), 1.0 - 1e-15)
        beta = math.asin(sb)
        return rb0, beta, math.cos(beta)

    def bc(self, ya, yb, par):
        rb0, beta, cb = self._skirt(par[0])
        return np.array([ya[0] - rb0, ya[1] - beta - 0.5 * math.pi,
                         ya[2] - 1.0 / (2.0 * math.pi * cb),
                         yb[0] / self.sc.rE - 1.0, math.sin(yb[1])])

    def bc_jac(self, ya, yb, par):
        sc = self.sc
        _, beta, cb = self._skirt(par[0])
        dbeta = sc.r0 / (sc.L * cb)
        A, B, C = np.zeros((5, 3)), np.zeros((5, 3)), np.zeros((5, 2))
        A[0, 0] = A[1, 1] = A[2, 2] = 1.0
        C[0, 0] = -sc.r0
        C[1, 0] = -dbeta
        C[2, 0] = -math.sin(beta) / (2.0 * math.pi * cb * cb) * dbeta
        B[3, 0] = 1.0 / sc.rE
        B[4, 1] = math.cos(yb[1])
        return A, B, C


def undeformed_guess(sc, P, n=GUESS_NODES):
    x = np.linspace(0.0, sc.S, n)
    z = sc.z_of_s(x)
    r = (sc.a * z + sc.b) * z + sc.c
    u = 2.0 * sc.a * z + sc.b
    dzds = 1.0 / np.sqrt(1.0 + u * u)
    phb = np.arctan2(dzds, -u * dzds)  # d r/ds = -cos φ̄, d z/ds = sin φ̄
    ph = 1.0 / (math.pi * (sc.r0 ** 2 - sc.rE ** 2))  # p̂ of the small-load limit
    q = (1.0 - math.pi * ph * (sc.r0 ** 2 - r ** 2)) / (2.0 * math.pi * np.sin(phb))
    q0 = q[0]
    q = np.maximum(q, 0.05 * q0)
    return x, np.vstack((r, phb, q)), np.array([1.0, ph])


class Solved:
    def __init__(self, res, P):
        self.res, self.P = res, P
        self.ok = res.status == 0 and np.all(res.y[2] > 0.0)


def smooth_width(smooth, tol):
    """W of the smooth maximum: SMOOTH_C sqrt(tol) for 'auto' (smooth < 0)."""
    return SMOOTH_C * math.sqrt(tol) if smooth < 0 else smooth


def solve_at(sc, P, tol, guess, smooth, max_nodes=COLD_NODES):
    x, y, par = guess
    pr = Problem(sc, P, smooth_width(smooth, tol))
    res = solve_bvp(pr.fun, pr.bc, x, y, p=par, fun_jac=pr.fun_jac, bc_jac=pr.bc_jac,
                    tol=tol, max_nodes=max_nodes)
    return Solved(res, P)


def as_guess(sol):
    return sol.res.x, sol.res.y, sol.res.p


def resampled(sol):
    """A warm start: the solution's interpolant on a uniform mesh of a quarter
    of its nodes (at least GUESS_NODES). solve_bvp only ever adds nodes, so
    starting from the old mesh carries every node a previous load needed
    (measured on the 20-load sweep at tol 1e-8: 17 s from the old meshes,
    0.7 s resampled)."""
    x = np.linspace(0.0, SCENE.S, max(GUESS_NODES, len(sol.res.x) // 4))
    return x, sol.res.sol(x), sol.res.p


def continuation(sc, P_from, sol, P_to, tol, smooth, verbose=False):
    """Log-P continuation from a converged solution at P_from to P_to, at
    CONT_TOL; the result at P_to is solved again at tol."""
    final_tol, tol = tol, max(tol, CONT_TOL)
    lp, lt = math.log(P_from), math.log(P_to)
    step = (lt - lp) / 4.0 if abs(lt - lp) > 0 else 0.0
    while abs(lt - lp) > 1e-14:
        if abs(step) > abs(lt - lp):
            step = lt - lp
        Pn = math.exp(lp + step)
        new = solve_at(sc, Pn, tol, resampled(sol), smooth,
                       max(STEP_GROWTH * len(sol.res.x), 1000))
        if verbose:
            print("#   continuation P=%.4g ok=%d nodes=%d" % (Pn, new.ok, len(new.res.x)),
                  file=sys.stderr)
        if new.ok:
            sol, lp = new, lp + step
            step *= 1.5
        else:
            step *= 0.5
            if abs(step) < 1e-4:
                return None
    return tighten(sc, sol, tol, final_tol, smooth, verbose)


def tighten(sc, sol, tol, final_tol, smooth, verbose=False):
    """From a solution at tol to final_tol, tightening by TIGHTEN_FACTOR at a
    time, each stage from the previous stage's solution and mesh (a coarse
    solution at small P is no good start for a tolerance 1e5 times tighter)."""
    while sol is not None and sol.ok and tol > final_tol:
        tol = max(tol / TIGHTEN_FACTOR, final_tol)
        sol = solve_at(sc, sol.P, tol, as_guess(sol), smooth)
        if verbose:
            print("#   tighten P=%.4g tol=%g ok=%d nodes=%d"
                  % (sol.P, tol, sol.ok, len(sol.res.x)), file=sys.stderr)
    return sol if sol is not None and sol.ok else None


def cold(sc, P, tol, smooth, verbose=False):
    """Cold solve at P: from the undeformed guess, else by continuation from
    an anchor load that converges cold."""
    if STAGED:
        sol = tighten(sc, solve_at(sc, P, max(tol, CONT_TOL), undeformed_guess(sc, P), smooth),
                      max(tol, CONT_TOL), tol, smooth, verbose)
    else:
        sol = solve_at(sc, P, tol, undeformed_guess(sc, P), smooth, COLD_TRY_NODES)
    if sol is not None and sol.ok:
        return sol, "cold"
    for Pa in sorted(P_ANCHOR, key=lambda v: abs(math.log(v / P))):
        if Pa == P:
            continue
        anchor = solve_at(sc, Pa, max(tol, CONT_TOL), undeformed_guess(sc, Pa), smooth)
        if verbose:
            print("#   anchor P=%g ok=%d" % (Pa, anchor.ok), file=sys.stderr)
        if anchor.ok:
            sol = continuation(sc, Pa, anchor, P, tol, smooth, verbose)
            if sol is not None:
                return sol, "continuation from P=%g" % Pa
    return None, "failed"


def max_Ns(sc, sol):
    res, P = sol.res, sol.P
    x = res.x
    Ns = P * res.y[2] / sc.r_of_s(x)
    i = int(np.argmax(Ns))
    best = Ns[i]
    f = lambda s: -P * res.sol(np.array([s]))[2, 0] / sc.r_of_s(np.array([s]))[0]
    lo, hi = x[max(i - 1, 0)], x[min(i + 1, len(x) - 1)]
    if hi > lo:
        m = minimize_scalar(f, bounds=(lo, hi), method="bounded",
                            options={"xatol": 1e-12 * sc.S})
        best = max(best, -m.fun)
    return best


def row(case, P, tol, sol, t):
    sc = SCENE
    if sol is None or not sol.ok:
        return "%s %.17g %g 0 %.6e nan nan nan 1 0" % (case, P, tol, t)
    r = sol.res
    return "%s %.17g %g %d %.6e %.17g %.17g %.17g 0 %d" % (
        case, P, tol, len(r.x), t, r.p[1] * P, r.p[0], max_Ns(sc, sol), r.niter)


def timed(fn, min_seconds):
    """fn() repeated until min_seconds of CPU time (at least 1, at most 7
    runs): the median time and the last result."""
    ts = []
    while True:
        t0 = time.process_time()
        out = fn()
        ts.append(time.process_time() - t0)
        if len(ts) >= 7 or sum(ts) >= min_seconds or ts[0] > 3.0:
            break
    ts.sort()
    n = len(ts)
    med = ts[n // 2] if n % 2 else 0.5 * (ts[n // 2 - 1] + ts[n // 2])
    return med, out


def main():
    global SCENE, STAGED
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--set", action="append", default=[], help="SECTION.KEY=VALUE")
    ap.add_argument("--cold", default="0.01,0.1,0.4,1")
    ap.add_argument("--sweep", default="0.05:2.5:20", help="FROM:TO:N, or '' for none")
    ap.add_argument("--tols", default="1e-3,1e-4,1e-5,1e-6,1e-7,1e-8")
    ap.add_argument("--smooth", default="auto",
                    help="width W of the smooth max, relative to E_theta h (0: exact switch; "
                    "auto: W = %g sqrt(tol))" % SMOOTH_C)
    ap.add_argument("--staged", action="store_true",
                    help="cold solves at tol 1e-3 first, then tightened by 100 per stage")
    ap.add_argument("--repeat-seconds", type=float, default=0.5)
    ap.add_argument("--verbose", action="store_true")
    a = ap.parse_args()
    SCENE = sc = Scene(a.scene, a.set)
    STAGED = a.staged
    a.smooth = -1.0 if a.smooth == "auto" else float(a.smooth)
    tols = [float(t) for t in a.tols.split(",") if t]
    print("# solve_bvp peer (scipy %s), scene %s, smooth %s" %
          (__import__("scipy").__version__, a.scene,
           "auto (W = %g sqrt(tol))" % SMOOTH_C if a.smooth < 0 else "%g" % a.smooth))
    print("# case P tol nodes cpu_seconds p lambda_theta0 max_Ns status niter")
    for P in [float(v) for v in a.cold.split(",") if v]:
        for tol in tols:
            t, (sol, how) = timed(lambda: cold(sc, P, tol, a.smooth, a.verbose),
                                  a.repeat_seconds)
            print(row("cold", P, tol, sol, t), "#", how, flush=True)
    if a.sweep:
        f, t_, n = a.sweep.split(":")
        loads = np.linspace(float(f), float(t_), int(n))
        for tol in tols:
            sol, how = None, ""
            for P in loads:
                t0 = time.process_time()
                if sol is not None and sol.ok:
                    nxt = solve_at(sc, P, tol, resampled(sol), a.smooth,
                                   max(STEP_GROWTH * len(sol.res.x), 1000))
                    if not nxt.ok:  # a smaller step: continuation from the last load
                        nxt = continuation(sc, sol.P, sol, P, tol, a.smooth, a.verbose)
                    how = "warm"
                else:
                    nxt, how = cold(sc, P, tol, a.smooth, a.verbose)
                sol = nxt
                print(row("sweep%d" % len(loads), P, tol, sol, time.process_time() - t0),
                      "#", how, flush=True)


if __name__ == "__main__":
    main()
