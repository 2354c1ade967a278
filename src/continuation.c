/*
 * Continuation in the load and the cold start, in scaled units (solver.c).
 *
 * Steps are taken in x = log P: the step grows after a step that converged
 * in few Newton iterations and shrinks fourfold after a failure, within
 * [solver.step_min, solver.step_max] (AUTO-07p's DSMIN, DSMAX). The predictor
 * is the exact tangent du/dP = -J^-1 dF/dP of the held root with the
 * curvature from the solution before it, or the cubic Hermite through both
 * roots and both tangents for a step no longer than the last, in log |u|
 * where u keeps its sign (exact for the power laws of the small-load limit).
 * After each step the layout follows the growth of the linearised problem
 * (shooting.c): one segment while single shooting is well conditioned, more
 * where it is not.
 *
 * Limit loads: where no equilibrium exists beyond some load (a fold of the
 * curve u(P)), steps in P fail however short. The continuation then holds
 * lambda_theta0 instead of P (shoot_solve with fix) and walks on in the
 * direction in which P grows; a sign change of dP/dlambda_theta0 is the
 * fold, located by secant steps on dP/dlambda_theta0 = 0.
 *
 * Cold start, scale-free and without a fixed anchor: the ring residual
 * lambda_theta(E) - 1 on the curve of zero reaction is scanned in
 * lambda_theta0 by small steps outwards from 1 (wide steps jump over the
 * narrow windows in which it changes sign; longer ones where the secant
 * through the last two samples predicts the sign change further away) for a
 * sign change between two genuine trajectories (a sign change next to a
 * broken one is bisected until it is one, or shown to be a jump), refined by
 * Brent's method on log(rbar_E / r_E), then Newton. Where single shooting
 * cannot resolve the ring condition at the target (its sensitivity times the
 * rounding error comes within COLD_MARGIN of the stall tolerance), the
 * bracket's trajectory and a layer shot down from the ring make a guess for
 * multiple shooting at the target (cold_two_sided). Where that fails too, or
 * the root fails the a-posteriori check (solver.c), an anchor load that
 * single shooting resolves (above the target, or the two-sided start) is
 * sought just above the target (unless the target is far beyond reach,
 * NEAR_REACH), then among loads of the order of the scene's own unit E L,
 * then just below; the continuation goes from there. A pressure table that
 * defeats all of this is reached by a homotopy from uniform pressure, where
 * the curve of zero reaction is exact.
 */
#include "continuation.h"
#include "bc.h"
#include "shooting.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Cold bracket: first and largest step in lambda_theta0, smallest
   lambda_theta0, and the ring residual at which the bracket hands over to
   Newton. */
#define BRACKET_STEP 0.005
#define BRACKET_STEP_MAX 0.02
#define BRACKET_LT_MIN 0.2
#define BRACKET_RESIDUAL 1e-2
/* The bracket's shots run at this rtol (or the solver's, if looser): they
   need the ring residual to about BRACKET_RESIDUAL, not to the solution's
   tolerance. The integration error of the residual grows with its
   sensitivity, measured as the slope across the bracket: up to about that
   slope times rtol (parabolic_hole: 1.3e-3 at P = 1, slope 3.4e3; 0.87 at
   P = 0.05, slope 2.7e6). Where slope * BRACKET_RTOL exceeds
   BRACKET_RESIDUAL the bracket's ends are evaluated again at the solver's
   tolerances and the bracket goes on there. At P >= 0.4 the loose shots
   take 40 % fewer steps (a cold solve 30 % fewer). */
#define BRACKET_RTOL 1e-6
/* The scan steps at least SCAN_AHEAD of the way to where the secant through
   its last two samples predicts the sign change (see ahead), at most
   SCAN_LEAP times the step it would take otherwise. */
#define SCAN_AHEAD 0.5
#define SCAN_LEAP 4.0
/* With a sign change next to a broken trajectory in hand (a jump, or a root
   that single shooting cannot resolve), a side of the scan ends after
   SCAN_AWAY samples in a row that lie further from a sign change (see
   away) rather than at its end of the range: on random scenes such scans
   went on over the whole range of lambda_theta0 at the largest step (seed
   79: 230 of the bracket's 254 shots, the residual growing from 21 to 90).
   Seeds 1:500, 5001:5150 and the held-out 501:700, 5151:5300: the same
   outcomes, 6.8-10 % fewer ODE steps, no scene more than 1 % worse. The same
   rule on trajectories that reach the axis further and further from E made
   seed 372 3.5 times dearer: its genuine sign change lay beyond them. */
#define SCAN_AWAY 2
/* Width (relative) below which a sign change next to a broken trajectory
   counts as a jump of the ring residual. */
#define RESOLVE_WIDTH 1e-4
/* Samples by which a bracket that the solver's tolerances move off the root
   is extended (see tighten). */
#define TIGHTEN_STEPS 4
/* Anchor search: loads just above the target (whether single shooting
   resolves the ring condition varies from load to load near its limit),
   then loads of the order of the scene's own unit E L (strains of order 0.1
   to 1, where single shooting is best conditioned), then just below. Above
   the target 4 times it comes first: a load that single shooting cannot
   resolve is seldom brought within reach by doubling it (parabolic_hole:
   slope 8.9e7 at P = 0.0025, 5.2e7 at twice it, both beyond reach, 3e6 at
   4 times it), and the bracket of an anchor that fails costs as much as one
   that succeeds. Against 2 first, random seeds 1:500 and 5001:5150: ODE
   steps -0.5 to -0.7 % in all, 66 scenes 1-56 % fewer, 15 scenes 2-139 %
   more (seed 325: single shooting from the anchor at 4 times the load,
   whose first step down fails). */
static const double ANCHOR_NEAR[] = {4.0, 2.0, 0.5, 0.25};
/* Below this load (in units of E L) the pressure homotopy tries no lower
   loads (pressure_homotopy). */
#define ANCHOR_FAR_BELOW (1.0 / 64)
static const double ANCHOR_UNITS[] = {0.25, 0.5, 1.0, 0.125, 2.0, 4.0, 0.0625, 8.0};
/* The factor by which the slope of the ring residual falls from the target
   to its near anchors, at most (parabolic_hole: 8.9e7 at P = 0.0025, 3e6 at
   4 times it): a target whose bracket shows it more than this far beyond
   single shooting's reach skips them. */
#define NEAR_REACH 32.0
/* Continuations from anchors tried before the cold start gives up. */
#define ANCHOR_CONTINUATIONS 3
/* Steps of one bracketing shot: a trajectory that needs many more than a
   solution does is a failed one. At most BRACKET_MAX_STEPS, and once the
   scan has seen trajectories that reach E, at most BRACKET_STEP_FACTOR times
   the most steps one of them took at the same tolerances (those that break
   down wander, as a rule, until the limit stops them: on random scenes
   8-20 % of all steps were theirs). */
#define BRACKET_MAX_STEPS 5000L
#define BRACKET_STEP_FACTOR 8
/* Sensitivity |d(lambda_theta(E) - 1)/d log u| of single shooting above
   which the layout gets more segments, and below which many segments hand
   back to one (hysteresis: a hand-back that fails on the next step costs a
   failed Newton solve and a new layout). */
#define SENS_MULTIPLE 1e5
#define SENS_SINGLE 2e4
/* Newton iterations of a cold start (it converges in 2-7 where it does). */
#define COLD_ITERATIONS 15
/* Margin of a cold start by single shooting on the rounding bound of the
   ring residual (see cold_at). */
#define COLD_MARGIN 100.0
/* The two-sided start (see cold_two_sided): the error of the bracket's
   trajectory, about rtol exp(growth), up to which it makes the guess, and
   Newton's iterations (2-9 where it converged on random seeds 1:500; 15
   cost those seeds and 5001:5150, 501:700, 5151:5300 and 1:200 at rtol
   1e-5 0.3 % more ODE steps in a trial, seed 55 17 % more). */
#define JUNCTION_ERROR 1e-5
#define TWO_SIDED_ITERATIONS 10
/* Limit loads: steps in lambda_theta0 (relative) and their count. */
#define FOLD_STEP 1e-3
#define FOLD_STEPS 200

struct history {
    solution prev; /* the solution before the held one, on the held layout (nseg 0: none) */
    double *tangent, *prev_tangent; /* du/dP at the held solution and at prev */
    int have_tangent, have_prev_tangent;
    double budget; /* growth per segment in force */
    int merge;     /* a merge of the layout is due before the next step (settled) */
};

history *history_alloc(void)
{
    return calloc(1, sizeof(history));
}

void history_clear(history *h)
{
    solution_free(&h->prev);
    free(h->tangent), free(h->prev_tangent);
    h->tangent = h->prev_tangent = NULL;
    h->have_tangent = h->have_prev_tangent = 0;
    h->merge = 0;
}

void history_free(history *h)
{
    if (!h) return;
    history_clear(h);
    free(h);
}

/* Newton iterations of a continuation step: solver.step_iterations, at most
   solver.max_iterations. */
static int step_iterations(const canopy_solver *S)
{
    return S->model.set.step_iterations < S->model.set.max_iterations ? S->model.set.step_iterations
                                                                      : S->model.set.max_iterations;
}

/* ---- the held solution ------------------------------------------------------- */

static int tangent_room(history *h, int N)
{
    double *t = realloc(h->tangent, (size_t)N * sizeof *t);
    if (!t) return -1;
    h->tangent = t;
    t = realloc(h->prev_tangent, (size_t)N * sizeof *t);
    if (!t) return -1;
    h->prev_tangent = t;
    return 0;
}

/* One Newton solve of the held layout's system at sol (its P, its guess):
   on success sol becomes the held solution, the one held before the
   previous one of the predictor. */
static int solve_and_hold_if(canopy_solver *S, solution *sol, int max_iters, double max_sens)
{
    history *h = S->held.hist;
    int N = solution_unknowns(sol->nseg), iters = 0;
    double *t = malloc((size_t)N * sizeof *t);
    if (!t) return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    int st = shoot_solve(S, S->held.sh, sol, -1, max_iters, t, &iters, S->errmsg);
    S->held.newton_iterations += iters;
    if (st == CANOPY_SUCCESS && shoot_sensitivity(S->held.sh) > max_sens) {
        free(t);
        return set_error(S->errmsg, CANOPY_ENOCONV, "single shooting too ill-conditioned");
    }
    /* the tangent's room only for a root that is held (it must match the
       held layout) */
    if (st == CANOPY_SUCCESS && tangent_room(h, N) != 0) {
        free(t);
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    }
    if (st == CANOPY_SUCCESS) {
        if (S->held.have_solution && S->held.sol.nseg == sol->nseg && S->held.sol.P != sol->P) {
            solution tmp = h->prev;
            h->prev = S->held.sol;
            S->held.sol = tmp;
            memcpy(h->prev_tangent, h->tangent, (size_t)N * sizeof *t);
            h->have_prev_tangent = h->have_tangent;
        }
        if (solution_copy(&S->held.sol, sol) != 0) {
            free(t);
            return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
        }
        if (h->prev.nseg != sol->nseg) solution_free(&h->prev), h->have_prev_tangent = 0;
        memcpy(h->tangent, t, (size_t)N * sizeof *t);
        h->have_tangent = 1;
        for (int i = 0; i < N; i++)
            if (!isfinite(t[i])) h->have_tangent = 0;
        S->held.have_solution = 1;
    }
    free(t);
    return st < 0 ? st : iters;
}

static int solve_and_hold(canopy_solver *S, solution *sol, int max_iters)
{
    return solve_and_hold_if(S, sol, max_iters, INFINITY);
}

/* The guess at load P from the held solution (see the head of the file). */
static void predict(const canopy_solver *S, double P, solution *out)
{
    const history *hh = S->held.hist;
    const solution *sol = &S->held.sol, *pv = &hh->prev;
    const int N = solution_unknowns(sol->nseg);
    double x = log(P), x0 = log(sol->P), h = x - x0;
    int have_prev = pv->nseg == sol->nseg && pv->P > 0.0;
    double d = have_prev ? log(pv->P) - x0 : 0.0;
    int curved = have_prev && fabs(h) <= 2.0 * fabs(d),
        cubic = curved && hh->have_prev_tangent && fabs(h) <= fabs(d);
    out->P = P;
    for (int i = 0; i < N; i++) {
        double v = sol->u[i];
        if (!hh->have_tangent) {
            out->u[i] = v;
            continue;
        }
        double vp = have_prev ? pv->u[i] : v, dv = hh->tangent[i] * sol->P; /* du/dx */
        double dvp = cubic ? hh->prev_tangent[i] * pv->P : 0.0;
        int logs = v != 0.0 && (!curved || vp * v > 0.0);
        /* in w = log |u| or u: w, dw/dx here and, with the solution before,
           the quadratic through it or the cubic (Hermite) with its slope too;
           the cubic only as far out as the last step (a kink of u(P) between
           the two roots, where a zone appears, makes its h^3 term large) */
        double w = logs ? log(fabs(v)) : v, dw = logs ? dv / v : dv, a = 0.0, b = 0.0;
        if (curved) {
            double wp = logs ? log(fabs(vp)) : vp, A = (wp - w - dw * d) / (d * d);
            a = A;
            if (cubic) {
                double B = ((logs ? dvp / vp : dvp) - dw) / d;
                b = (B - 2.0 * A) / d, a = 3.0 * A - B;
            }
        }
        double wn = w + (dw + (a + b * h) * h) * h;
        out->u[i] = logs ? copysign(exp(wn), v) : wn;
    }
}

/* The layout for the held solution: more segments where single shooting is
   ill conditioned or a segment outgrows the budget, fewer (down to one)
   where the growth allows. */
static int adapt(canopy_solver *S, int may_merge, int split)
{
    history *h = S->held.hist;
    solution *sol = &S->held.sol;
    if (may_merge) h->merge = 0;
    if (S->model.set.method == METHOD_SINGLE) return CANOPY_SUCCESS;
    double worst, total = shoot_growth(S, sol, &worst);
    int want = shoot_segments_for(S, total, h->budget);
    if (split && S->model.set.nodes == 0) {
        /* a step failed on this layout: at least twice the segments, up to
           MAX_SEGMENTS (each failed step doubles them) */
        if (want < 2 * sol->nseg) want = sol->nseg == 1 ? 4 : 2 * sol->nseg;
        if (want > MAX_SEGMENTS) want = MAX_SEGMENTS;
    } else if (S->model.set.nodes > 0) {
        if (sol->nseg == S->model.set.nodes) return CANOPY_SUCCESS;
    } else if (sol->nseg == 1) {
        if (S->model.set.method != METHOD_MULTIPLE &&
            shoot_sensitivity(S->held.sh) <= SENS_MULTIPLE)
            return CANOPY_SUCCESS;
        if (want < 4) want = 4;
    } else {
        int keep = worst <= 1.5 * h->budget && (2 * want >= sol->nseg || !may_merge);
        if (keep) return CANOPY_SUCCESS;
        if (want == 1 && !may_merge) return CANOPY_SUCCESS;
    }
    solution t = {0}, tp = {0};
    int st = shoot_relayout(S, sol, want, h->budget, &t, S->errmsg);
    if (st != CANOPY_SUCCESS) return st;
    /* the previous solution on the new nodes keeps the predictor curved */
    if (h->prev.nseg > 0 && solution_copy(&tp, &t) == 0 &&
        shoot_resample(S, &h->prev, &tp, S->shot_err) != CANOPY_SUCCESS)
        solution_free(&tp);
    if (want == 1) {
        /* back to one segment only if it reproduces the root well conditioned */
        const int had = h->have_prev_tangent && h->prev.nseg > 0;
        const double dl = had ? h->prev_tangent[0] : 0.0, dp = had ? h->prev_tangent[1] : 0.0;
        int r = solve_and_hold_if(S, &t, step_iterations(S), SENS_SINGLE);
        if (r >= 0 && tp.nseg == 1) {
            /* the previous root on one segment keeps the predictor curved,
               and cubic with its tangent: one segment's unknowns
               (lambda_theta0, p) lead every layout's */
            solution_free(&h->prev);
            h->prev = tp;
            h->prev_tangent[0] = dl, h->prev_tangent[1] = dp;
            h->have_prev_tangent = had;
            tp.s = tp.u = NULL;
        }
        solution_free(&tp);
        solution_free(&t);
        return CANOPY_SUCCESS; /* else the segments held before stay */
    }
    solution_free(&h->prev);
    h->prev = tp;
    solution_free(&S->held.sol);
    S->held.sol = t;
    h->have_tangent = h->have_prev_tangent = 0;
    /* a root on the new layout, with its tangent */
    solution g = {0};
    if (solution_copy(&g, &S->held.sol) != 0)
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    int r = solve_and_hold(S, &g, S->model.set.max_iterations);
    solution_free(&g);
    return r < 0 ? r : CANOPY_SUCCESS;
}

/* The layout at the end of a cold start (settled): more segments where the
   root needs them, fewer only before the next step (the merge is a new
   layout and a Newton solve on it, of no use to a single solve: on random
   scenes it took up to 182 segments back to 60 after the continuation from
   an anchor). */
static int settle_layout(canopy_solver *S)
{
    int st = adapt(S, 0, 0);
    S->held.hist->merge = st == CANOPY_SUCCESS;
    return st;
}

/* The merge settle_layout left for the next step. */
static int merge_if_due(canopy_solver *S)
{
    return S->held.hist->merge ? adapt(S, 1, 0) : CANOPY_SUCCESS;
}

int continuation_hold(canopy_solver *S, solution *guess)
{
    S->held.hist->budget = S->model.set.growth_budget;
    int r = solve_and_hold(S, guess, S->model.set.max_iterations);
    return r < 0 ? r : adapt(S, 1, 0);
}

/* ---- cold start ---------------------------------------------------------------- */

static double ring_pressure(const canopy_solver *S, double P, double lt0)
{
    double rb0 = S->model.r0 * lt0, rE = S->model.geo.rE;
    return P / (M_PI * (rb0 * rb0 - rE * rE) * shoot_mean_shape(S));
}

/* A sample of the ring residual on the scan of bracket (reach: see
   ring_residual). */
typedef struct {
    double x, f;
    int broken;
    double reach;
} sample;

/* What the scans of one cold start at one load remember: samples of the
   ring residual with the tolerance each was taken at (see evaluate), and
   the last sign change found (see bracket). */
#define MEMO 64
typedef struct {
    sample s[MEMO];
    double rtol[MEMO];
    int n;
    sample sign[2];
    int have_sign;
} memo;

/* A scan of the ring residual at load P and pressure p0 (0: on the curve of
   zero reaction): the steps allowed to one shot (see BRACKET_MAX_STEPS) and
   the most a trajectory that reached E took. */
typedef struct {
    canopy_solver *S;
    double P, p0;
    long limit, most;
    double depth; /* how far beyond unresolvable a bracket with a broken end is followed */
    double rl;    /* the loose tolerance (see BRACKET_RTOL) */
    int direct;   /* a direct cold start (see cold_at): loose while well conditioned */
    double rtol;  /* the tolerance of the shots now */
    memo *mem;
} scan;

/* The scan's shots at rtol r (atol in proportion). 0, or -1. */
static int scan_tolerance(scan *sc, double r)
{
    const canopy_solver *S = sc->S;
    const double rtol = S->model.set.rtol, atol = S->model.set.atol;
    sc->rtol = r;
    return meridian_set_tolerances(S->model.mer, r, r == rtol ? atol : atol * r / rtol);
}

/* The ring residual lambda_theta(E) - 1 at lt0 on the scan. Most
   trajectories away from the root break down before E (formulation.md
   section 3): one that collapses (reaches the axis, or ends with
   lambda_theta < 1 where it breaks down) counts as -1, one that flares out
   (lambda_theta > 1 there) as +1, which keeps the residual increasing in lt0
   (the monotonicity of Section 3.2). *reach is where one that reached the
   axis did so (s / S - 1 < 0, nearer 0 the nearer lt0 is to the
   trajectories that reach E), else NAN. */
static double ring_residual(scan *sc, double lt0, int *broken, double *reach)
{
    canopy_solver *S = sc->S;
    double y0[NY], yE[NY], sf, r;
    long nrhs, before, after, nshots;
    *broken = 1, *reach = NAN;
    if (skirt_state(S, sc->P, lt0, y0, NULL) != 0) return -1.0;
    S->model.set.max_steps = sc->most > 0 && BRACKET_STEP_FACTOR * sc->most < sc->limit
                                 ? BRACKET_STEP_FACTOR * sc->most
                                 : sc->limit;
    meridian_stats(S->model.mer, &nrhs, &before, &nshots);
    int st = meridian_segment(S->model.mer, sc->p0 > 0.0 ? sc->p0 : ring_pressure(S, sc->P, lt0),
                              0.0, S->model.geo.S, y0, yE, 0, NULL, 0, NULL, NULL, S->shot_err);
    *broken = st != CANOPY_SUCCESS;
    if (st == CANOPY_SUCCESS) {
        meridian_stats(S->model.mer, &nrhs, &after, &nshots);
        if (after - before > sc->most) sc->most = after - before;
        return yE[Y_RB] / S->model.geo.rE - 1.0;
    }
    int kind = meridian_failure(S->model.mer, &sf, yE);
    if (kind == FAIL_AXIS) *reach = sf / S->model.geo.S - 1.0;
    if (kind != FAIL_OTHER) return -1.0;
    geometry_eval(&S->model.geo, geometry_t_at(&S->model.geo, sf), NULL, &r, NULL, NULL, NULL,
                  NULL);
    return yE[Y_RB] > r ? 1.0 : -1.0;
}

/* bracket's request to start again at the solver's tolerances */
#define BRACKET_AGAIN 1

static int bracket(scan *sc, int loose, double *lt0, double *slope);

/* The bracket of the ring residual at P, remembering in mem. With direct,
   the loose tolerance is the direct one (held.direct_rtol, if looser) and
   is kept while single shooting is well conditioned; beyond that the
   bracket goes on from where it is, at BRACKET_RTOL as without it (before,
   the scan's sign change was refined anew there: parabolic_hole P = 0.1 at
   rtol 1e-4, 4519 ODE steps, then 3177; see cold_at for now). */
static int bracket_at(canopy_solver *S, double P, double p0, double depth, memo *mem, double *lt0,
                      double *slope, int direct)
{
    const long steps = S->model.set.max_steps;
    const double rtol = S->model.set.rtol, atol = S->model.set.atol;
    scan sc = {.S = S,
               .P = P,
               .p0 = p0,
               .limit = steps < BRACKET_MAX_STEPS ? steps : BRACKET_MAX_STEPS,
               .depth = depth,
               .rl = direct ? fmax(BRACKET_RTOL, S->held.direct_rtol) : BRACKET_RTOL,
               .direct = direct,
               .rtol = rtol,
               .mem = mem};
    int st;
    const int loose = rtol < sc.rl && scan_tolerance(&sc, sc.rl) == 0;
    if (!loose && sc.rtol != rtol && scan_tolerance(&sc, rtol) != 0)
        st = set_error(S->errmsg, CANOPY_ESUNDIALS, "could not set the CVODE tolerances");
    else
        st = bracket(&sc, loose, lt0, slope);
    if (st == BRACKET_AGAIN) {
        /* (a refinement beyond unresolvable first from the scan's sign
           change at these tolerances, if it still is one) */
        sc.most = 0, mem->have_sign = mem->have_sign && !isfinite(depth);
        st = scan_tolerance(&sc, rtol) == 0
                 ? bracket(&sc, 0, lt0, slope)
                 : set_error(S->errmsg, CANOPY_ESUNDIALS, "could not set the CVODE tolerances");
    }
    if (meridian_set_tolerances(S->model.mer, rtol, atol) != 0)
        st = set_error(S->errmsg, CANOPY_ESUNDIALS, "could not set the CVODE tolerances");
    S->model.set.max_steps = steps;
    return st;
}

int continuation_bracket(canopy_solver *S, double P, double p0, double *lt0, double *slope)
{
    memo mem = {.n = 0};
    return bracket_at(S, P, p0, 1.0, &mem, lt0, slope, 0);
}

/* Whether single shooting with d residual / d log lambda_theta0 = slope is
   hopeless: neighbouring doubles of lambda_theta0 change the ring residual
   by slope * DBL_EPSILON, and near the stall tolerance Newton cannot
   converge (within COLD_MARGIN of it, it mostly fails, on long trajectories
   that wander before they break down). */
static int unresolvable(const canopy_solver *S, double slope)
{
    return fabs(slope) * DBL_EPSILON * COLD_MARGIN > S->model.set.stall_ftol;
}

/* Whether neighbouring doubles of lambda_theta0 change the ring residual
   by less than BRACKET_RESIDUAL at d residual / d log lambda_theta0 = slope:
   beyond that no trajectory resolves the ring condition (see
   cold_two_sided). */
static int resolved(double slope)
{
    return fabs(slope) * DBL_EPSILON <= BRACKET_RESIDUAL;
}

/* The ring residual at a->x; a sample taken before at the same tolerance
   is taken from memory (a direct start that goes on without it repeats its
   samples, and a bracket whose end is broken bisects again what resolve
   bisected: seeds 1:250 at the default tolerances, the same roots with 0-9
   shots fewer in 96 scenes). */
static void evaluate(scan *sc, sample *a)
{
    memo *m = sc->mem;
    for (int i = 0; i < m->n; i++)
        if (m->s[i].x == a->x && m->rtol[i] == sc->rtol) {
            *a = m->s[i];
            return;
        }
    a->f = ring_residual(sc, a->x, &a->broken, &a->reach);
    if (m->n < MEMO) m->s[m->n] = *a, m->rtol[m->n++] = sc->rtol;
}

/* Whether a and b (a.x < b.x) bracket a root; 2 if both are genuine
   trajectories, 1 if one broke down (the sign change may be a jump). */
static int brackets(const sample *a, const sample *b)
{
    if (!((a->f < 0.0 && b->f > 0.0) || (a->f > 0.0 && b->f < 0.0))) return 0;
    return a->broken || b->broken ? 1 : 2;
}

/* A sign change a, b with a broken end is either a jump of the residual
   (where the trajectories stop breaking down) or contains a sign change
   between genuine ones: bisection until both ends are genuine (2), or the
   bracket is RESOLVE_WIDTH narrow with an end still broken (1: a jump). */
static int resolve(scan *sc, sample *a, sample *b)
{
    while (b->x - a->x > RESOLVE_WIDTH * b->x) {
        sample m = {0.5 * (a->x + b->x), 0.0, 0, NAN};
        evaluate(sc, &m);
        if (brackets(a, &m))
            *b = m;
        else
            *a = m;
        if (!a->broken && !b->broken) return 2;
    }
    return 1;
}

static void swap_samples(sample *a, sample *b)
{
    sample t = *a;
    *a = *b, *b = t;
}

/* The residual of a genuine trajectory as log(rbar_E / r_E), nearer linear
   in lambda_theta0 near the root (the trajectories grow exponentially at
   small loads); a broken one's sign. */
static double linear(const sample *a)
{
    return a->broken ? a->f : log1p(a->f);
}

/* How far the scan may be from a sign change, from its last two samples a
   and b on one side: where the secant through them reaches zero, of
   linear() while both are genuine trajectories (the root), of reach while
   both reached the axis (where the trajectories begin to reach E); 0 if
   they are of different kinds or the secant leads away. */
static double ahead(const sample *a, const sample *b)
{
    double ga, gb;
    if (!a->broken && !b->broken)
        ga = linear(a), gb = linear(b);
    else if (!isnan(a->reach) && !isnan(b->reach))
        ga = a->reach, gb = b->reach;
    else
        return 0.0;
    double dist = gb * (b->x - a->x) / (ga - gb);
    return isfinite(dist) && gb * (gb - ga) < 0.0 ? fabs(dist) : 0.0;
}

/* The bracket [lo, hi] (f(lo) < 0 < f(hi) after flip, slope sl across it)
   at the tighter rtol r (see BRACKET_RTOL): an end whose residual may be
   off by its sign is evaluated again, and where both ends then lie on one
   side of the root the bracket is extended beyond the nearer one (the
   tighter trajectories move the root by up to about sl times the loose
   tolerance: parabolic_hole P = 0.1 from rtol 1e-3 to 1e-8, by 1.5 times
   the bracket's width; before, such a bracket was scanned and refined anew
   at r, 14 shots instead of 2). 0 if it brackets the root. */
static int tighten(scan *sc, int flip, double sl, double r, sample *lo, sample *hi)
{
    if (scan_tolerance(sc, r) != 0) return -1;
    sc->most = 0; /* the steps at the new tolerances are learnt anew */
    for (int k = 0; k < 2; k++) {
        sample *a = k == 0 ? lo : hi;
        if (fabs(a->f) > 2.0 * fabs(sl) * sc->rl) continue;
        evaluate(sc, a);
        a->f = flip ? -linear(a) : linear(a);
    }
    /* both ends on one side of the root now: steps beyond the nearer one,
       to where the secant through the two puts the root and as far again,
       doubling while the sign stays */
    for (int k = 0; k < TIGHTEN_STEPS && !(lo->f < 0.0 && hi->f > 0.0); k++) {
        const int up = hi->f < 0.0;
        if (lo->broken || hi->broken || (lo->f > 0.0) != (hi->f > 0.0) || !(hi->f > lo->f))
            return -1;
        sample n = {0.0, 0.0, 0, NAN}, *near = up ? hi : lo;
        n.x = near->x - (double)(2 << k) * near->f * (hi->x - lo->x) / (hi->f - lo->f);
        if (!(n.x > 0.0)) return -1;
        evaluate(sc, &n);
        n.f = flip ? -linear(&n) : linear(&n);
        if (up)
            *lo = *hi, *hi = n;
        else
            *hi = *lo, *lo = n;
    }
    return lo->f < 0.0 && hi->f > 0.0 ? 0 : -1;
}

/* Whether b, the sample after a on a side of the scan, lies further from a
   sign change: both genuine trajectories, with the residual of one sign and
   larger at b. */
static int away(const sample *a, const sample *b)
{
    return !a->broken && !b->broken && a->f * b->f > 0.0 && fabs(b->f) > fabs(a->f);
}

/* A sign change of the ring residual, in out[0] < out[1]. */
static int scan_sign_change(scan *sc, sample out[2])
{
    canopy_solver *S = sc->S;
    /* the scan: outwards from lambda_theta0 = 1, first on the side the sign
       there points to, by steps growing to BRACKET_STEP_MAX (or further, see
       SCAN_AHEAD), until a sign change between two genuine trajectories;
       failing that, the first sign change that involves a broken one */
    /* on the curve of zero reaction rb0 > r_E (identity 1 with p > 0) */
    const double lt_max = (1.0 - 1e-9) * S->model.L / S->model.r0;
    const double lt_min = fmax(BRACKET_LT_MIN, (1.0 + 1e-6) * S->model.geo.rE / S->model.r0);
    if (!(lt_min < lt_max))
        return set_error(S->errmsg, CANOPY_ENOCONV,
                         "the cords are too short: the skirt cannot open wider than the vent "
                         "(L = %g, vent radius %g)",
                         S->model.L * S->units.len, S->model.geo.rE * S->units.len);
    const double x0 = fmin(fmax(1.0, 1.01 * lt_min), 0.99 * lt_max);
    sample c = {x0, 0.0, 0, NAN}, up, down, best[2] = {{0}}, fallback[2] = {{0}};
    evaluate(sc, &c);
    up = down = c;
    int found = 0, have_fallback = 0, up_done = 0, down_done = 0;
    /* the side the sign at x0 points to first (the residual increases with
       lambda_theta0), then the other */
    int first_up = c.f < 0.0;
    for (int pass = 0; pass < 2 && !found; pass++) {
        int go_up = pass == 0 ? first_up : !first_up;
        sample before = {NAN, 0.0, 1, NAN}; /* the sample before last on this side */
        int moving = 0; /* samples in a row further from a sign change (see SCAN_AWAY) */
        for (double d = BRACKET_STEP; !found && !(go_up ? up_done : down_done);
             d = fmin(1.5 * d, BRACKET_STEP_MAX)) {
            sample *last = go_up ? &up : &down, n = {0.0, 0.0, 0, NAN};
            const double step = fmin(fmax(d, SCAN_AHEAD * ahead(&before, last)), SCAN_LEAP * d);
            n.x = go_up ? fmin(last->x + step, lt_max) : fmax(last->x - step, lt_min);
            if (go_up && n.x >= lt_max) up_done = 1;
            if (!go_up && n.x <= lt_min) down_done = 1;
            evaluate(sc, &n);
            const sample *lo = go_up ? last : &n, *hi = go_up ? &n : last;
            int kind = brackets(lo, hi);
            sample a = *lo, b = *hi;
            if (kind == 1) kind = resolve(sc, &a, &b);
            if (kind == 2) {
                best[0] = a, best[1] = b, found = 1;
            } else if (kind == 1 && !have_fallback) {
                fallback[0] = *lo, fallback[1] = *hi, have_fallback = 1;
            }
            moving = have_fallback && away(last, &n) ? moving + 1 : 0;
            if (moving == SCAN_AWAY) *(go_up ? &up_done : &down_done) = 1;
            before = *last, *last = n;
        }
    }
    if (!found && !have_fallback)
        return set_error(S->errmsg, CANOPY_ENOCONV,
                         "no start: the ring residual keeps its sign for lambda_theta0 in "
                         "[%g, %g]",
                         down.x, up.x);
    out[0] = found ? best[0] : fallback[0], out[1] = found ? best[1] : fallback[1];
    return CANOPY_SUCCESS;
}

/* The sign change b refined down to a ring residual below BRACKET_RESIDUAL. */
static int refine(scan *sc, int loose, const sample b[2], double *lt0, double *slope)
{
    canopy_solver *S = sc->S;
    /* orient so that f(lo) < 0 < f(hi) */
    int flip = b[0].f > 0.0;
    double lo = b[0].x, hi = b[1].x, flo = linear(&b[0]), fhi = linear(&b[1]);
    if (flip) flo = -flo, fhi = -fhi;
    int blo = b[0].broken, bhi = b[1].broken, bx;
    /* Brent's method on linear(): inverse quadratic interpolation or a
       secant step while both ends are genuine trajectories, bisection
       whenever that would not shrink the bracket fast enough (near the root
       the residual can have a knee, steep on one side, that interpolation
       creeps along) and while an end is broken. nb is the best point, na the
       other end of the bracket, nc and nd the previous nb's (Brent 1973). */
    sample nb = {hi, fhi, bhi, NAN}, na = {lo, flo, blo, NAN}, nc, nd = {0};
    if (fabs(na.f) < fabs(nb.f)) swap_samples(&nb, &na);
    nc = na;
    double mid = lo;
    int bisected = 1;
    for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; it++) {
        const double xa = na.x, fa = na.f, xb = nb.x, fb = nb.f, xc = nc.x, fc = nc.f;
        mid = xb - fb * (xb - xa) / (fb - fa);
        if (fa != fc && fb != fc)
            mid = xa * fb * fc / ((fa - fb) * (fa - fc)) + xb * fa * fc / ((fb - fa) * (fb - fc)) +
                  xc * fa * fb / ((fc - fa) * (fc - fb));
        double q = 0.25 * (3.0 * xa + xb), last = bisected ? fabs(xb - xc) : fabs(xc - nd.x);
        if (blo || bhi || !((mid > q && mid < xb) || (mid < q && mid > xb)) ||
            fabs(mid - xb) >= 0.5 * last || !(mid > lo && mid < hi))
            mid = 0.5 * (lo + hi), bisected = 1;
        else
            bisected = 0;
        sample m = {mid, 0.0, 0, NAN};
        evaluate(sc, &m);
        double fm = flip ? -linear(&m) : linear(&m);
        bx = m.broken;
        /* the loose tolerance is trusted while the slope across the bracket
           is below BRACKET_RESIDUAL / BRACKET_RTOL (see there), in a direct
           start while it is below SENS_MULTIPLE (see cold_at) */
        const double steep = (fhi - flo) / (hi - lo) * mid, sl = !blo && !bhi ? steep : INFINITY;
        const int undirect = sc->direct && !blo && !bhi && fabs(steep) > SENS_MULTIPLE;
        const int untrusted = loose && !sc->direct && !(fabs(sl) * sc->rl <= BRACKET_RESIDUAL);
        if (!bx && fabs(fm) < BRACKET_RESIDUAL && !untrusted && !undirect) break;
        /* a cold start that single shooting cannot resolve (cold_at): the
           slope across the bracket is already too steep. With a broken end
           (its residual +-1) it is the slope of a window of trajectories
           that reach E narrower than the bracket, from collapse to flare:
           steeper still (before, such brackets were bisected down to 1e-15,
           200-300 shots, for the same verdict); at a target followed depth
           times further (see NEAR_REACH) */
        if (!undirect && sc->p0 == 0.0 &&
            (isfinite(sc->depth) ? unresolvable(S, blo || bhi ? steep / sc->depth : steep)
                                 : !resolved(steep)))
            break;
        if (fm < 0.0)
            lo = mid, flo = fm, blo = bx;
        else
            hi = mid, fhi = fm, bhi = bx;
        nd = nc, nc = nb;
        m.f = fm;
        if ((fa < 0.0) != (fm < 0.0))
            nb = m;
        else
            na = m;
        if (fabs(na.f) < fabs(nb.f)) swap_samples(&nb, &na);
        if ((untrusted || undirect) && !blo && !bhi) {
            /* on at the solver's tolerances, from this bracket or anew; a
               direct start first at BRACKET_RTOL, as without it */
            sample a = {lo, flo, 0, NAN}, e = {hi, fhi, 0, NAN};
            const double r = undirect ? fmax(BRACKET_RTOL, S->model.set.rtol) : S->model.set.rtol;
            loose = r != S->model.set.rtol, sc->direct = 0;
            if (tighten(sc, flip, (fhi - flo) / (hi - lo) * hi, r, &a, &e) != 0)
                return BRACKET_AGAIN;
            sc->rl = r;
            /* (the scan's sign change at BRACKET_RTOL for a later bracket
               at this load: it retraces this one, from memory) */
            if (undirect) sc->mem->sign[0] = a, sc->mem->sign[1] = e;
            lo = a.x, hi = e.x, flo = a.f, fhi = e.f, blo = a.broken, bhi = e.broken;
            na = a, nb = e, nd = (sample){0};
            if (fabs(na.f) < fabs(nb.f)) swap_samples(&nb, &na);
            nc = na;
            bisected = 1;
        }
    }
    *lt0 = mid;
    if (slope) *slope = (fhi - flo) / (hi - lo) * mid;
    return CANOPY_SUCCESS;
}

static int bracket(scan *sc, int loose, double *lt0, double *slope)
{
    /* the last scan's sign change, evaluated at these tolerances, if it still
       is one; else a scan */
    memo *m = sc->mem;
    sample b[2];
    int found = 0;
    if (m->have_sign) {
        b[0] = m->sign[0], b[1] = m->sign[1];
        evaluate(sc, &b[0]), evaluate(sc, &b[1]);
        found = brackets(&b[0], &b[1]) != 0;
    }
    if (!found) {
        int st = scan_sign_change(sc, b);
        if (st != CANOPY_SUCCESS) return st;
        m->sign[0] = b[0], m->sign[1] = b[1], m->have_sign = 1;
    }
    return refine(sc, loose, b, lt0, slope);
}

/* The two-sided start at a target that single shooting cannot resolve
   (wrinkled canopies at small loads: the upper taut zone grows like
   exp(30) and more, formulation.md section 3). The bracket is refined on at
   the solver's tolerances while neighbouring doubles resolve the ring
   residual (resolved); its trajectory is right up to where its error,
   about rtol exp(growth), reaches JUNCTION_ERROR (or half the growth the
   steepest slope of the bracket shows): the junction, found from the
   growth sin(phibar) (E / (F r))^(1/2) of the taut zones (a wrinkle zone
   does not grow, shoot_junction). Above it the ring's layer is shot down
   from E to meet it (shoot_ring_layer). On nodes placed anew for that
   guess Newton runs from the ring down (BC_RING: the steep layer at E is
   where each shot starts, and Newton converges from guesses for which it
   fails from the skirt up, parabolic_hole P <= 0.005), and the root is
   held from the skirt (one more iteration). parabolic_hole P = 0.01:
   22 400 ODE steps instead of 43 700 by way of an anchor at 4 P. Where it
   fails, the anchors follow, and those above the target start the same
   way where single shooting cannot resolve them (P = 0.002 and 0.003 from
   an anchor at 4 P: 80 000 steps instead of 121 000 from the scene's
   unit). Random seeds 1:500, 5001:5150, 501:700, 5151:5300 and 1:200 at
   rtol 1e-5: the same outcomes, 4-20 % fewer ODE steps per set, a tenth of
   the scenes half as many or fewer, the worst 1.8 times as many (seed 55:
   a start at 4 P whose Newton fails). */
static int cold_two_sided(canopy_solver *S, double P, memo *mem)
{
    const int iters = S->model.set.max_iterations < TWO_SIDED_ITERATIONS
                          ? S->model.set.max_iterations
                          : TWO_SIDED_ITERATIONS;
    const double budget = 0.5 * S->model.set.growth_budget;
    double lt0, knee = NAN, FE = NAN, y[NY];
    int n = 0, it = 0;
    int st = bracket_at(S, P, 0.0, INFINITY, mem, &lt0, &knee, 0);
    if (st != CANOPY_SUCCESS) return st;
    if (!resolved(knee))
        return set_error(S->errmsg, CANOPY_ENOCONV,
                         "the bracket's trajectory does not resolve the ring condition");
    solution one = {0}, g = {0}, t = {0}, ring = {0};
    if (solution_alloc(&one, BC_SKIRT, 1) != 0)
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    one.s[0] = 0.0, one.s[1] = S->model.geo.S;
    one.P = P, one.u[0] = lt0, one.u[1] = ring_pressure(S, P, lt0);
    /* the trajectory of the bracket up to the junction, the ring's layer
       above it, on nodes placed anew for the two */
    st = shoot_relayout(S, &one, 0, budget, &g, S->errmsg);
    if (st == CANOPY_SUCCESS && g.nseg < 2)
        st = set_error(S->errmsg, CANOPY_ENOCONV, "one segment, by its growth");
    if (st == CANOPY_SUCCESS) {
        const double G = fmin(log(JUNCTION_ERROR / S->model.set.rtol), 0.5 * log(fabs(knee)));
        if (shoot_ring_layer(S, &g, 0, shoot_junction(S, &g, G), &FE) != 0)
            st = set_error(S->errmsg, CANOPY_ENOCONV, "the ring's layer could not be shot");
    }
    if (st == CANOPY_SUCCESS) st = shoot_relayout(S, &g, -2, budget, &t, S->errmsg);
    /* Newton from the ring down, then the root from the skirt */
    const double u0[2] = {FE, one.u[1]};
    if (st == CANOPY_SUCCESS && shoot_reverse(&t, BC_RING, u0, &ring) != 0)
        st = set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    if (st == CANOPY_SUCCESS) {
        st = shoot_solve(S, S->held.sh, &ring, -1, iters, NULL, &it, S->errmsg);
        S->held.newton_iterations += it;
        shoot_forget(S->held.sh);
    }
    if (st == CANOPY_SUCCESS) {
        n = ring.nseg;
        const double *b = ring.u + solution_block(n - 1), y0[NY] = {b[0], 0.0, b[1], b[2]};
        st = meridian_segment(S->model.mer, ring.u[1], ring.s[n - 1], 0.0, y0, y, 0, NULL, 0, NULL,
                              NULL, S->errmsg);
        const double u1[2] = {y[Y_RB] / S->model.r0, ring.u[1]};
        solution_free(&t);
        if (st == CANOPY_SUCCESS && shoot_reverse(&ring, BC_SKIRT, u1, &t) != 0)
            st = set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    }
    int r = st;
    if (st == CANOPY_SUCCESS) {
        history_clear(S->held.hist);
        S->held.have_solution = 0;
        r = solve_and_hold(S, &t, iters);
    }
    solution_free(&one), solution_free(&g), solution_free(&t), solution_free(&ring);
    return r < 0 ? r : CANOPY_SUCCESS;
}

/* Single shooting from a bracketed lambda_theta0 at load P, the target or
   an anchor; *slope the bracket's (NAN without one), at the target its
   broken ends followed NEAR_REACH times beyond unresolvable. With
   two_sided, where single shooting cannot resolve the ring condition, the
   two-sided start.

   A direct start: the target of a cold start at tolerances looser than the
   solver's (held.direct_rtol, solver.c: cold_start), where no continuation
   follows. Its bracket runs at those tolerances while the slope across it
   leaves single shooting well conditioned (below SENS_MULTIPLE, the
   layout's own bound for one segment), and then on at the solver's; Newton
   runs at the direct tolerances from either: the root is that of the
   scene's tolerances, found with their cheaper shots (parabolic_hole at
   rtol 1e-4: P = 1 885 ODE steps instead of 1880, P = 0.4 961 instead of
   2380). Where the slope is large, the integration error of the loose shots
   can defeat Newton (on parabolic_hole at P = 0.03 at rtol 1e-6 ... 1e-3,
   at P <= 0.1 at 1e-3; P = 0.05 ... 0.1 converge at 1e-6 ... 1e-4, with
   slopes up to 3e6), and a direct Newton that stagnates gives up early
   (shooting.c): the start is then made again without the direct
   tolerances, from the same bracket, and its root is only the start of
   the solve at the direct tolerances that follows (a waypoint, see
   WAYPOINTS). Before, Newton ran at the direct tolerances only below
   SENS_MULTIPLE: P = 0.1 at rtol 1e-4, 3177 ODE steps, now 2361. */
static int cold_at(canopy_solver *S, double P, int target, int two_sided, double *slope_out)
{
    const double rtol = S->model.set.rtol, atol = S->model.set.atol;
    int direct = target && S->model.pr.tau == 1.0 && S->held.direct_rtol > rtol, r;
    memo mem = {.n = 0};
    for (;;) {
        double lt0, slope = NAN;
        int st = bracket_at(S, P, 0.0, target ? NEAR_REACH : 1.0, &mem, &lt0, &slope, direct);
        *slope_out = slope;
        if (st != CANOPY_SUCCESS) return st;
        if (unresolvable(S, slope)) {
            if (two_sided && S->model.set.method != METHOD_SINGLE &&
                ((r = cold_two_sided(S, P, &mem)) == CANOPY_SUCCESS || r == CANOPY_ENOMEM))
                return r;
            return set_error(S->errmsg, CANOPY_ENOCONV,
                             "single shooting cannot resolve the ring condition (d residual / d "
                             "log lambda_theta0 = %.2g)",
                             slope);
        }
        if (direct && (st = shoot_set_tolerances(S, S->held.direct_rtol, S->held.direct_atol)) != 0)
            return st;
        solution g = {0};
        if (solution_alloc(&g, BC_SKIRT, 1) != 0)
            return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
        g.s[0] = 0.0, g.s[1] = S->model.geo.S;
        g.P = P, g.u[0] = lt0, g.u[1] = ring_pressure(S, P, lt0);
        history_clear(S->held.hist);
        S->held.have_solution = 0;
        int iters = S->model.set.max_iterations < COLD_ITERATIONS ? S->model.set.max_iterations
                                                                  : COLD_ITERATIONS;
        /* the root itself, unless a continuation follows (from an anchor, or
           the homotopy from uniform pressure): see quick_newton */
        S->held.quick = target && S->model.pr.tau == 1.0;
        S->held.step = direct;
        S->held.waypoint =
            S->held.quick && !direct && S->held.direct_rtol > rtol ? WAYPOINT_DIRECT : 0;
        r = solve_and_hold(S, &g, iters);
        S->held.quick = S->held.step = S->held.waypoint = 0;
        solution_free(&g);
        if (!direct || r >= 0 || r == CANOPY_ENOMEM) break;
        /* the start again without the direct tolerances, from the same
           bracket (its samples remembered) */
        direct = 0;
        if ((r = shoot_set_tolerances(S, rtol, atol)) != CANOPY_SUCCESS) return r;
    }
    return r < 0 ? r : CANOPY_SUCCESS;
}

static int continue_to(canopy_solver *S, double P, int *folded);

/* Homotopy in the pressure shape at load P: f_tau = 1 + tau (f - 1), from a
   cold start at tau = 0 (uniform) to tau = 1 in steps that double after a
   success and are quartered after a failure. */
#define TAU_STEP 0.25
#define TAU_STEP_MIN (1.0 / 64)
#define TAU_STEPS 24

/* The homotopy at load Ph from a cold start there with uniform pressure. */
static int homotopy_at(canopy_solver *S, double Ph, double f1)
{
    S->model.pr.tau = 0.0, S->model.fmean = 1.0;
    int st = continuation_cold(S, Ph, 1);
    if (st == CANOPY_SUCCESS) st = merge_if_due(S);
    double tau = 0.0, h = TAU_STEP;
    int split_tried = 0;
    solution g = {0};
    for (int n = 0; st == CANOPY_SUCCESS && tau < 1.0; n++) {
        if (n == TAU_STEPS) {
            st = set_error(S->errmsg, CANOPY_ENOCONV,
                           "the homotopy from uniform pressure took more than %d steps (tau = %g)",
                           TAU_STEPS, tau);
            break;
        }
        double t = fmin(1.0, tau + h);
        S->model.pr.tau = t, S->model.fmean = 1.0 + t * (f1 - 1.0);
        if (solution_copy(&g, &S->held.sol) != 0) {
            st = set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
            break;
        }
        int r = solve_and_hold(S, &g, step_iterations(S));
        if (r >= 0) {
            tau = t;
            h = fmin(2.0 * h, 1.0);
            split_tried = 0;
            st = adapt(S, 1, 0);
            continue;
        }
        S->model.pr.tau = tau, S->model.fmean = 1.0 + tau * (f1 - 1.0);
        if (!split_tried && S->model.set.method != METHOD_SINGLE && S->model.set.nodes == 0) {
            /* first more segments, then shorter steps */
            int old = S->held.sol.nseg;
            split_tried = 1;
            if (adapt(S, 0, 1) == CANOPY_SUCCESS && S->held.sol.nseg != old) continue;
        }
        if ((h *= 0.25) < TAU_STEP_MIN) {
            char why[ERRMSG_LEN];
            snprintf(why, sizeof why, "%s", S->errmsg);
            st = set_error(
                S->errmsg, CANOPY_ENOCONV,
                "the homotopy from uniform pressure stalled at tau = %g (%d segments): %s", tau,
                S->held.sol.nseg, why);
        }
    }
    solution_free(&g);
    S->model.pr.tau = 1.0, S->model.fmean = f1;
    solution_free(&S->held.hist->prev); /* a root of another pressure shape */
    S->held.hist->have_prev_tangent = 0;
    return st;
}

/* Homotopies tried at loads below the target (each a quarter of the last):
   the pressure shape may have no equilibrium at the target or on the way,
   a limit load that the continuation in P then finds. */
#define HOMOTOPY_TRIES 3

static int pressure_homotopy(canopy_solver *S, double P)
{
    const double f1 = S->model.fmean;
    double Ph = P;
    int st = CANOPY_ENOCONV;
    char first[ERRMSG_LEN] = "";
    for (int k = 0; k < HOMOTOPY_TRIES; k++) {
        st = homotopy_at(S, Ph, f1);
        if (st == CANOPY_ELIMIT && k == 0) {
            /* beyond the limit load of uniform pressure: below it */
            Ph = 0.9 * S->held.limit_load;
            S->held.limit_load = NAN;
            st = homotopy_at(S, Ph, f1);
        }
        if (!first[0]) snprintf(first, sizeof first, "%s", S->errmsg);
        if (st == CANOPY_SUCCESS && Ph != P) {
            int folded;
            st = continue_to(S, P, &folded);
        }
        if (st == CANOPY_SUCCESS || st == CANOPY_ELIMIT || st == CANOPY_ENOMEM) return st;
        S->held.limit_load = NAN;
        /* lower loads only where a fold may be the cause: not far below the
           scene's unit (a small load is no nearer to uniform pressure) */
        if ((Ph *= 0.25) < ANCHOR_FAR_BELOW) break;
    }
    S->held.have_solution = 0;
    return set_error(S->errmsg, st, "from uniform pressure: %s", first);
}

int continuation_cold(canopy_solver *S, double P, int at_target)
{
    history *h = S->held.hist;
    h->budget = S->model.set.growth_budget;
    S->held.have_solution = 0;
    double slope = NAN;
    int st = at_target ? cold_at(S, P, 1, 1, &slope) : CANOPY_ENOCONV;
    if (st == CANOPY_SUCCESS) return settle_layout(S);
    /* the near anchors only where a factor of 4 in the load may bring single
       shooting within reach */
    const int near_ok = !(isfinite(slope) && unresolvable(S, slope / NEAR_REACH));
    char first[ERRMSG_LEN];
    snprintf(first, sizeof first, "%s", S->errmsg);
    /* the anchors (see the head of the file), each load once: just above the
       target, the unit's loads, then just below; after a spurious root at
       the target (at_target 0) not near it, where the same branch is likely */
    enum { NNEAR = sizeof ANCHOR_NEAR / sizeof *ANCHOR_NEAR };
    enum { NA = NNEAR + sizeof ANCHOR_UNITS / sizeof *ANCHOR_UNITS };
    double cand[NA];
    int nc = 0, tries = 0, above[NA];
    for (int pass = 0; pass < 3; pass++)
        for (int i = 0; i < (pass == 1 ? NA - NNEAR : NNEAR); i++) {
            double f = pass == 1 ? 0.0 : ANCHOR_NEAR[i];
            if (pass == 0 && (f < 1.0 || !at_target || !near_ok)) continue;
            if (pass == 2 && f > 1.0) continue;
            double Pa = pass == 1 ? ANCHOR_UNITS[i] : P * f; /* the unit loads in units of E L */
            int near = fabs(log(Pa / P)) < log(1.5);
            for (int j = 0; j < nc; j++)
                near = near || fabs(log(Pa / cand[j])) < log(1.5);
            if (!near) above[nc] = pass == 0, cand[nc++] = Pa;
        }
    double beyond = 0.0; /* the least load above the target beyond reach (0: none) */
    for (int i = 0; i < nc && tries < ANCHOR_CONTINUATIONS; i++) {
        /* a load above the target nearer to it than one that single
           shooting cannot resolve is not tried: the slope rises towards
           small loads, as a rule (parabolic_hole P = 0.003: 6.1e7 at the
           target, 6.2e7 and 7.1e7 at 4 and 2 times it). Random seeds
           1:500, 5001:5150: the same outcomes, no scene worse, 71 scenes
           1-38 % fewer ODE steps */
        if (above[i] && cand[i] < beyond) continue;
        if (cold_at(S, cand[i], 0, above[i], &slope) != CANOPY_SUCCESS) {
            if (above[i] && isfinite(slope) && unresolvable(S, slope)) beyond = cand[i];
            continue;
        }
        tries++;
        /* a long way: more segments per unit of growth */
        h->budget = 0.5 * S->model.set.growth_budget;
        int folded = 0;
        st = adapt(S, 1, 0);
        if (st == CANOPY_SUCCESS) st = continue_to(S, P, &folded);
        h->budget = S->model.set.growth_budget;
        if (st == CANOPY_SUCCESS) return settle_layout(S);
        if (st == CANOPY_ELIMIT) return st;
    }
    /* a pressure shape: from uniform pressure, where the curve of zero
       reaction is exact (formulation.md section 4, identity 1) */
    char msg[ERRMSG_LEN];
    snprintf(msg, sizeof msg, "%s", S->errmsg);
    if (S->model.pr.dist != PRES_UNIFORM && S->model.pr.tau == 1.0) {
        st = pressure_homotopy(S, P);
        if (st == CANOPY_SUCCESS || st == CANOPY_ELIMIT) return st;
        snprintf(msg, sizeof msg, "%s", S->errmsg);
    }
    S->held.have_solution = 0;
    if (!strcmp(msg, first)) return set_error(S->errmsg, CANOPY_ENOCONV, "cold start: %s", first);
    return set_error(S->errmsg, CANOPY_ENOCONV, "cold start: %s; from an anchor load: %s", first,
                     msg);
}

/* ---- limit loads ----------------------------------------------------------------- */

/* A root with lambda_theta0 held at lt (from the guess in sol): P, and
   dP/dlambda_theta0 in *dPdl. */
static int solve_fixed(canopy_solver *S, solution *sol, int j, double lt, double *dPdl)
{
    int N = solution_unknowns(sol->nseg), iters;
    double *t = malloc((size_t)N * sizeof *t);
    if (!t) return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    sol->u[j] = lt;
    int st = shoot_solve(S, S->held.sh, sol, j, step_iterations(S), t, &iters, S->errmsg);
    S->held.newton_iterations += iters;
    *dPdl = t[j];
    if (st == CANOPY_SUCCESS && !isfinite(*dPdl))
        st = set_error(S->errmsg, CANOPY_ENOCONV, "no tangent at u[%d] = %g", j, lt);
    free(t);
    return st;
}

/* From the held solution (a step towards P failed), walks on in
   lambda_theta0 in the direction in which the load grows. Returns success
   with the held solution at P if the curve gets there, CANOPY_ELIMIT with
   S->held.limit_load at a fold. */
/* The unknown held in place of P (see shooting.c): lambda_theta0 from the
   skirt, the radius at the last interior node from the apex; -1: none. */
static int fold_unknown(const solution *sol)
{
    if (sol->start == BC_SKIRT) return 0;
    return sol->start == BC_APEX && sol->nseg >= 2 ? solution_block(sol->nseg - 1) : -1;
}

static int pass_or_locate_fold(canopy_solver *S, double P)
{
    const int j = fold_unknown(&S->held.sol);
    if (j < 0 || !S->held.hist->have_tangent) return CANOPY_ENOCONV;
    double dl_dP = S->held.hist->tangent[j];
    if (!isfinite(dl_dP) || dl_dP == 0.0) return CANOPY_ENOCONV;
    solution a = {0}, b = {0};
    if (solution_copy(&a, &S->held.sol) != 0 || solution_copy(&b, &S->held.sol) != 0) {
        solution_free(&a);
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    }
    double dir = dl_dP > 0.0 ? 1.0 : -1.0, la = a.u[j], ga = 1.0 / dl_dP, step = FOLD_STEP * la;
    int st = CANOPY_ENOCONV;
    for (int n = 0; n < FOLD_STEPS; n++) {
        double lb = la + dir * step, gb;
        /* a secant guess along the curve */
        for (int i = 0; i < solution_unknowns(a.nseg); i++)
            b.u[i] = a.u[i];
        b.P = a.P + ga * (lb - la);
        if (!(b.P > 0.0)) b.P = a.P;
        st = solve_fixed(S, &b, j, lb, &gb);
        if (st != CANOPY_SUCCESS) {
            step *= 0.5;
            if (step < 1e-9 * la) break;
            continue;
        }
        if (b.P >= P) {
            /* past the target: solve there in P from this side */
            solution g = {0};
            if (solution_copy(&g, &b) == 0) {
                g.P = P;
                g.u[j] = lb + (la - lb) * (b.P - P) / (b.P - a.P);
                int r = solve_and_hold(S, &g, S->model.set.max_iterations);
                st = r < 0 ? r : CANOPY_SUCCESS;
            }
            solution_free(&g);
            break;
        }
        if (gb * ga < 0.0) {
            /* dP/dlambda changed sign: the fold, by secant (Illinois) steps */
            double l0 = la, g0 = ga, l1 = lb, g1 = gb, Pbest = fmax(a.P, b.P);
            solution m = {0};
            st = solution_copy(&m, &b) == 0 ? CANOPY_SUCCESS : CANOPY_ENOMEM;
            for (int it = 0; st == CANOPY_SUCCESS && it < 60; it++) {
                double lm = l1 - g1 * (l1 - l0) / (g1 - g0), gm;
                if (!(lm > fmin(l0, l1) && lm < fmax(l0, l1))) lm = 0.5 * (l0 + l1);
                st = solve_fixed(S, &m, j, lm, &gm);
                if (st != CANOPY_SUCCESS) break;
                Pbest = fmax(Pbest, m.P);
                if (gm * g1 < 0.0)
                    l0 = l1, g0 = g1;
                else
                    g0 *= 0.5;
                l1 = lm, g1 = gm;
                if (fabs(l1 - l0) < 1e-10 * fabs(l1) || gm == 0.0) break;
            }
            solution_free(&m);
            if (st == CANOPY_SUCCESS) {
                S->held.limit_load = Pbest;
                S->held.limit_lt = j == 0 ? l1 : NAN; /* lambda_theta0 there */
                st = CANOPY_ELIMIT;
            }
            break;
        }
        solution tmp = a;
        a = b, b = tmp;
        la = lb, ga = gb;
        step = fmin(2.0 * step, 0.02 * la);
    }
    solution_free(&a), solution_free(&b);
    return st;
}

/* ---- continuation --------------------------------------------------------------- */

/* A scaled load in the user's units, for messages. */
static double user_load(const canopy_solver *S, double P)
{
    return P * S->units.stiff * S->units.len;
}

static double clamp_step(const canopy_solver *S, double h)
{
    return copysign(fmin(fmax(fabs(h), S->model.set.step_min), S->model.set.step_max), h);
}

/* WAYPOINTS: the loads a cold start's continuation passes on its way from
   an anchor to the target only carry the predictor to the next step. Their
   Newton stops at solver.stall_ftol (the residual that counts as converged
   where round-off stalls Newton, shooting.c: newton_ftol) rather than at
   0.1 rtol: about one iteration of quadratic convergence earlier, which the
   step control adds back (felt), or the steps grow too long and fail. The
   target itself, and every load of a sweep, is solved in full. Random
   seeds 1:500, 5001:5150, 501:700, 5151:5300 and 1:200 at rtol 1e-5: the
   same outcomes, 1.9-14.5 % fewer ODE steps per set, no scene more than
   1.16 times its steps (without the added iteration seed 227 took 4 %
   more, its doubled steps failing). In sweeps the same rule made
   parabolic_hole's 20 loads 0.05 ... 2.5 take 166 shots instead of 157
   (their steps, one to three iterations, are accepted by quick_newton's
   estimate already). */
static int continue_to(canopy_solver *S, double P, int *folded)
{
    *folded = 0;
    int st = merge_if_due(S);
    if (st != CANOPY_SUCCESS) return st;
    double x = log(S->held.sol.P), xt = log(P),
           h = clamp_step(S, copysign(S->model.set.step, xt - x));
    int up = xt > x, split_tried = 0;
    double split_at = 0.0; /* the step that failed before the last split */
    solution g = {0};
    for (int n = 0; x != xt; n++) {
        if (n >= S->model.set.max_cont_steps) {
            st = set_error(S->errmsg, CANOPY_ENOCONV,
                           "continuation did not reach P = %g in solver.max_cont_steps = %d steps "
                           "(last load reached %.6g)",
                           user_load(S, P), S->model.set.max_cont_steps, user_load(S, exp(x)));
            break;
        }
        double xn = fabs(xt - x) <= fabs(h) ? xt : x + h, Pn = xn == xt ? P : exp(xn);
        if (g.nseg != S->held.sol.nseg) {
            solution_free(&g);
            if (solution_copy(&g, &S->held.sol) != 0) {
                st = set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
                break;
            }
        }
        memcpy(g.s, S->held.sol.s, ((size_t)g.nseg + 1) * sizeof *g.s);
        predict(S, Pn, &g);
        const int waypoint = xn != xt && !S->held.warm;
        S->held.step = 1, S->held.waypoint = waypoint;
        int r = solve_and_hold(S, &g, step_iterations(S));
        S->held.step = S->held.waypoint = 0;
        if (r >= 0) {
            /* downwards a split may be tried again once a step as long as
               the one that failed before it succeeds: near a turning point
               of the curve, where steps fail whatever the layout, short
               steps succeeding in between would otherwise double the
               segments on every failure (random scenes went up to 4000).
               Upwards the fold search below needs them. */
            if (up || fabs(xn - x) >= split_at) split_tried = 0;
            x = xn;
            const int felt = r + waypoint; /* (see WAYPOINTS) */
            double grow = felt <= 2 ? 2.0 : felt <= 3 ? 1.5 : felt <= 5 ? 1.0 : 0.5;
            h = copysign(fmin(fabs(h) * grow, S->model.set.step_max), h);
            st = adapt(S, up, 0);
            if (st != CANOPY_SUCCESS) break;
            continue;
        }
        if (r == CANOPY_ENOMEM) {
            st = r;
            break;
        }
        /* a failed step: first more segments (once), then shorter steps */
        if (!split_tried && S->model.set.method != METHOD_SINGLE && S->model.set.nodes == 0) {
            int old = S->held.sol.nseg;
            split_tried = 1, split_at = fabs(xn - x);
            if (adapt(S, 0, 1) == CANOPY_SUCCESS && S->held.sol.nseg != old) continue;
        }
        h *= 0.25;
        if (fabs(h) >= S->model.set.step_min) continue;
        /* a fold ahead? */
        char msg[ERRMSG_LEN];
        snprintf(msg, sizeof msg, "%s", S->errmsg);
        if (up) {
            st = pass_or_locate_fold(S, P);
            if (st == CANOPY_SUCCESS) {
                *folded = 1;
                x = xt;
                break;
            }
            if (st == CANOPY_ELIMIT) break;
        }
        double lt_max = S->model.L / S->model.r0;
        st = set_error(S->errmsg, CANOPY_ENOCONV,
                       "continuation to P = %g stalled at P = %.6g (%d segments, step %.2g in log "
                       "P)%s: %s",
                       user_load(S, P), user_load(S, exp(x)), S->held.sol.nseg, 4.0 * h,
                       S->held.sol.start == BC_SKIRT && S->held.sol.u[0] > 0.999 * lt_max
                           ? "; the cords become horizontal (rbar0 -> L)"
                           : "",
                       msg);
        break;
    }
    solution_free(&g);
    return st;
}

int continuation_reach(canopy_solver *S, double P)
{
    S->held.limit_load = NAN;
    if (!S->held.have_solution) return continuation_cold(S, P, 1);
    if (S->held.sol.P == P) return CANOPY_SUCCESS;
    int folded;
    return continue_to(S, P, &folded);
}

int continuation_tangent(const canopy_solver *S, double t[2])
{
    const history *h = S->held.hist;
    if (!S->held.have_solution || !h->have_tangent || S->held.sol.start != BC_SKIRT) return -1;
    double F = S->units.stiff * S->units.len; /* the unit of load */
    t[0] = h->tangent[0] / F;
    t[1] = h->tangent[1] * (S->units.stiff / S->units.len) / F;
    return 0;
}
