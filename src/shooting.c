/*
 * The shooting equations on a layout of any number of segments (single
 * shooting is one segment), solved by KINSOL with the exact Jacobian from
 * the sensitivities the meridian integrator carries.
 *
 * At small loads the upper taut zone carries a tiny N_s and the linearised
 * meridian equations grow like exp(int kappa ds), kappa ~ sqrt(E / (F r0))
 * (formulation.md section 3): nodes s_0 < ... < s_n split the meridian so
 * that no segment grows by more than exp(solver.growth_budget). The unknowns
 * are block 0 (see bc.c) and (rb, phb, F, p) at each interior node: p is a
 * state with dp/ds = 0, so that every residual couples two neighbouring
 * blocks only and the Jacobian is banded (mu = ml = 5). The residuals are
 * the continuity of (rb, phb, F, p) at the interior nodes and the two end
 * conditions of bc.c.
 *
 * Near a limit load the curve u(P) turns back and the Jacobian becomes
 * singular; with fix = j the unknown u[j] is held instead and P takes its
 * column: j = 0 (lambda_theta0) from the skirt, where only the skirt state
 * depends on P, and from the apex the radius at the last interior node,
 * whose column reaches the cord conditions, the only residuals that depend
 * on P there; so the column stays inside the band.
 */
#include "shooting.h"
#include "bc.h"
#include "newton.h"
#include "results.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define BAND 5
/* Points at which a solution is sampled to place nodes. */
#define PLACE_POINTS 2001

/* Residual tolerance of the shooting equations: a tenth of the integration
   tolerance, below which the residuals are integration noise; below about
   1e-11 they are round-off amplified by the conditioning of shooting
   (formulation.md section 3). */
double newton_ftol(const canopy_solver *S)
{
    const double ftol = fmax(1e-1 * S->model.set.rtol, 1e-11), stall = S->model.set.stall_ftol;
    if (!S->held.waypoint) return ftol;
    return fmax(ftol, S->held.waypoint == WAYPOINT_DIRECT ? fmin(stall, 1e-1 * S->held.direct_rtol)
                                                          : stall);
}

double newton_steptol(const canopy_solver *S)
{
    return 1e-2 * S->model.set.rtol;
}

/* The mean of the pressure shape that the small-strain balance uses: where
   the undeformed meridian widens, pressure pushes towards the load, so a
   shape that is large there can make the mean small or negative; the
   deformed canopy is balanced all the same (its skirt is pulled in), and
   the mean is kept at least MEAN_SHAPE_MIN for the guesses and scales. */
#define MEAN_SHAPE_MIN 0.1

double shoot_mean_shape(const canopy_solver *S)
{
    return fmax(S->model.fmean, MEAN_SHAPE_MIN);
}

/* For a scale, the projected area r0^2 - rE^2 is kept at least a tenth of
   r0^2: a vent wider than the skirt gives no positive small-strain pressure
   (the skirt must flare out past the vent's radius first). */
double pressure_scale(const canopy_solver *S, double P)
{
    double r0 = S->model.r0, rE = S->model.geo.rE;
    return P / (M_PI * fmax(r0 * r0 - rE * rE, 0.1 * r0 * r0) * shoot_mean_shape(S));
}

/* A sample of an evaluation of the shooting equations (shoot_replay). */
typedef struct {
    double s, y[NY];
    int zone, seg;
    double sens[NYS - NY]; /* Phi and psi of the segment (meridian.h) */
} shot_row;

struct shooter {
    newton *nw;
    int N, mu; /* size of nw; mu < 0: dense */
    double *dfdP, *col0, *u, *us, *fs, *rhs;
    /* the system being solved */
    canopy_solver *S;
    const solution *sol;
    int fix;     /* the unknown held (its slot carries P), or -1 */
    int evals;   /* evaluations of this solve so far */
    double u0;   /* its value */
    double sens; /* sensitivity of the ring condition at the last root (one segment) */
    /* this evaluation: the segment being integrated, d(rb, phb, F)(s_0) /
       d(lambda_theta0, p); the max-norms of the scaled residuals of the first
       evaluation of the solve that succeeded, of the last and the least
       (STAGNANT_EVALS), and the evaluation that found the least */
    int seg, evals_min;
    double d0[2][3], fn_first, fn_last, fn_min;
    /* quick_newton: the estimate of ||f(u + du)|| / ||f(u)||^2 from the
       last step checked by an evaluation at its end, for its number of
       segments and rtol (quad 0: none), the first steps accepted by it
       since, and whether the next evaluation is recorded even if first */
    double quad, quad_rtol;
    int quad_nseg, since_verify, record_first;
    /* the samples of the last evaluation at the result points and its zone
       interfaces (rows), its SEG_EXTREMA rows apart (xrows: the moves of
       move_record leave their zbar as it was, which no result reads; see
       shoot_replay), and what they are of */
    shot_row *rows, *xrows;
    size_t nrows, cap, nx, xcap;
    double *sout, sout_S, zb;
    size_t nsout;       /* the record's output points: RESULT_POINTS, or warm_points */
    size_t warm_points; /* those of a warm solve (0: WARM_POINTS; see move_record) */
    double *ends;       /* the end state of each segment (NYS values) */
    int ends_cap;
    int rec_ok, rec_valid;
    solution rec;
    double rec_rtol, rec_atol, rec_tau, rec_yend[NY];
    double rec_resid; /* the residual predicted for a record moved by quick_newton, else 0 */
};

shooter *shooter_alloc(void)
{
    return calloc(1, sizeof(shooter));
}

static void shooter_release(shooter *sh)
{
    newton_free(sh->nw);
    free(sh->dfdP);
    sh->nw = NULL;
    sh->dfdP = sh->col0 = sh->u = sh->us = sh->fs = sh->rhs = NULL;
    sh->N = 0;
}

static void shooter_forget(shooter *sh)
{
    free(sh->rows), free(sh->xrows), free(sh->sout), free(sh->ends);
    sh->rows = sh->xrows = NULL, sh->sout = NULL, sh->ends = NULL, sh->ends_cap = 0;
    sh->nrows = sh->cap = sh->nx = sh->xcap = 0, sh->rec_valid = 0;
    solution_free(&sh->rec);
}

void shooter_free(shooter *sh)
{
    if (!sh) return;
    shooter_release(sh);
    shooter_forget(sh);
    free(sh);
}

static int shooter_size(shooter *sh, int N, char *err)
{
    if (sh->N == N && sh->nw) return CANOPY_SUCCESS;
    shooter_release(sh);
    sh->mu = N > BAND + 1 ? BAND : -1;
    sh->dfdP = calloc(6 * (size_t)N, sizeof(double));
    if (!sh->dfdP) return set_error(err, CANOPY_ENOMEM, "out of memory");
    sh->col0 = sh->dfdP + N, sh->u = sh->col0 + N, sh->us = sh->u + N, sh->fs = sh->us + N;
    sh->rhs = sh->fs + N;
    if (!(sh->nw = newton_alloc(N, sh->mu, sh->mu, err))) {
        free(sh->dfdP);
        sh->dfdP = NULL;
        return CANOPY_ESUNDIALS;
    }
    sh->N = N;
    return CANOPY_SUCCESS;
}

/* Jacobian entry (i, j), dense (column-major) or band. */
static double *jac_at(const shooter *sh, double *jac, int i, int j)
{
    return sh->mu < 0 ? jac + i + (size_t)j * sh->N : &BAND_AT(jac, sh->mu, sh->mu, i, j);
}

/* Appends a row to rows (n of cap: first, then doubled); NULL if out of
   memory. */
static shot_row *new_row(shot_row **rows, size_t *n, size_t *cap, size_t first)
{
    if (*n == *cap) {
        size_t c = *cap ? 2 * *cap : first;
        shot_row *r = realloc(*rows, c * sizeof *r);
        if (!r) return NULL;
        *rows = r, *cap = c;
    }
    return &(*rows)[(*n)++];
}

/* Records a sample of the evaluation (zbar continued across segments). */
static int record_row(void *user, double s, const double *y, int zone)
{
    shooter *sh = user;
    shot_row *r = zone & ROW_EXTREMUM ? new_row(&sh->xrows, &sh->nx, &sh->xcap, 16)
                                      : new_row(&sh->rows, &sh->nrows, &sh->cap, 2 * RESULT_POINTS);
    if (!r) return sh->rec_ok = 0; /* no record, the evaluation goes on */
    r->s = s, r->zone = zone & ~ROW_EXTREMUM, r->seg = sh->seg;
    memcpy(r->y, y, sizeof r->y);
    memcpy(r->sens, y + NY, sizeof r->sens);
    r->y[Y_ZB] += sh->zb;
    return 0;
}

/* Starts the record of an evaluation; whether it records: from the skirt
   only, where the result points come in the order of integration, and not
   at the guess (want = 0), which is the root only when the predictor
   already meets the tolerances (the results then integrate once more). */
static int recording(shooter *sh, const canopy_solver *S, const solution *sol, int want)
{
    sh->rec_valid = 0, sh->nrows = sh->nx = 0, sh->zb = 0.0;
    if (sol->start != BC_SKIRT || !want) return sh->rec_ok = 0;
    const size_t np = !S->held.warm     ? RESULT_POINTS
                      : sh->warm_points ? sh->warm_points
                                        : WARM_POINTS;
    if (!sh->sout || sh->sout_S != S->model.geo.S || sh->nsout != np) {
        free(sh->sout);
        sh->sout = solution_points(S, np);
        sh->sout_S = S->model.geo.S, sh->nsout = sh->sout ? np : 0;
    }
    if (sh->ends_cap < sol->nseg) {
        double *e = realloc(sh->ends, (size_t)sol->nseg * NYS * sizeof *e);
        if (!e) return sh->rec_ok = 0;
        sh->ends = e, sh->ends_cap = sol->nseg;
    }
    return sh->rec_ok = sh->sout != NULL;
}

/* The key of a complete record: the unknowns and load it was made at, the
   layout and the settings that shape the trajectory. */
static void recorded(shooter *sh, const canopy_solver *S, const solution *sol, double P,
                     const double *y)
{
    if (!sh->rec_ok) return;
    if (sh->rec.nseg != sol->nseg) {
        solution_free(&sh->rec);
        if (solution_alloc(&sh->rec, sol->start, sol->nseg) != 0) return;
    }
    sh->rec.start = sol->start, sh->rec.P = P;
    memcpy(sh->rec.s, sol->s, ((size_t)sol->nseg + 1) * sizeof *sol->s);
    memcpy(sh->rec.u, sh->u, (size_t)sh->N * sizeof *sh->u);
    sh->rec_rtol = S->model.set.rtol, sh->rec_atol = S->model.set.atol;
    sh->rec_tau = S->model.pr.tau;
    sh->rec_resid = 0.0;
    memcpy(sh->rec_yend, y, sizeof sh->rec_yend);
    sh->rec_yend[Y_ZB] += sh->zb;
    sh->rec_valid = 1;
}

static const shot_row *recorded_rows(const canopy_solver *S, const shooter *sh, const solution *sol,
                                     size_t *n, double *yend)
{
    if (!sh || !sh->rec_valid || sol->start != sh->rec.start || sol->nseg != sh->rec.nseg ||
        sol->P != sh->rec.P || S->model.set.rtol != sh->rec_rtol ||
        S->model.set.atol != sh->rec_atol || S->model.pr.tau != sh->rec_tau ||
        memcmp(sol->s, sh->rec.s, ((size_t)sol->nseg + 1) * sizeof *sol->s) != 0 ||
        memcmp(sol->u, sh->rec.u, (size_t)solution_unknowns(sol->nseg) * sizeof *sol->u) != 0)
        return NULL;
    *n = sh->nrows;
    memcpy(yend, sh->rec_yend, sizeof sh->rec_yend);
    return sh->rows;
}

int shoot_replay(const canopy_solver *S, const shooter *sh, const solution *sol, int extrema,
                 sample_fn fn, void *user, double *yend)
{
    size_t n;
    double y[NY];
    const shot_row *rows = recorded_rows(S, sh, sol, &n, y);
    if (!rows) return 0;
    size_t i = 0;
    while (i < n && !fn(user, rows[i].s, rows[i].y, rows[i].zone))
        i++;
    for (size_t j = 0; extrema && i == n && j < sh->nx; j++)
        if (fn(user, sh->xrows[j].s, sh->xrows[j].y, sh->xrows[j].zone | ROW_EXTREMUM)) break;
    if (yend) memcpy(yend, y, sizeof y);
    return 1;
}

/* A continuation step's solve (held.step) whose residual has not fallen
   STAGNANT_DROP times below the first after STAGNANT_EVALS evaluations
   (failed shots among them) gives up: a predictor that far from the root is
   cheaper to replace with a shorter step or more segments (continue_to)
   than KINSOL's line search is to follow to step_iterations (a failed step
   on parabolic_hole at P = 0.003 took 41 evaluations of 8 segments, 25 k
   ODE steps, its residual between 0.24 and 1.3 throughout). Random seeds
   1:150, 5001:5150, 151:500: the same outcomes, ODE steps -2.5 %, -9.5 %,
   -4.8 %. It also gives up when STALL_EVALS evaluations in a row find no
   residual below the least so far: random seed 325 took 73 evaluations of
   one segment (25 k steps) on a step whose residual fell from 18 to 0.04 in
   29, then cycled between 0.05 and 15 (KINSOL's line search restarting from
   the same iterate); 41 with the rule. Seeds 1:500, 5001:5150: no scene
   worse, 8 scenes 1-33 % fewer steps. (Asking for a tenfold fall in every
   STAGNANT_EVALS evaluations instead made seeds 1:150 take 22 % more
   steps: seed 45 1.8 times as many.) */
#define STAGNANT_EVALS 6
#define STALL_EVALS 12
#define STAGNANT_DROP 0.1

static int shooting_system(void *user, const double *v, double *f, double *jac)
{
    shooter *sh = user;
    canopy_solver *S = sh->S;
    const solution *sol = sh->sol;
    const int n = sol->nseg, N = sh->N;
    double *u = sh->u, P = sh->fix >= 0 ? v[sh->fix] : sol->P;
    memcpy(u, v, (size_t)N * sizeof *u);
    if (sh->fix >= 0) u[sh->fix] = sh->u0;
    if (!(P > 0.0)) return set_error(S->shot_err, CANOPY_EINTEGRATE, "load %g <= 0", P);
    if (jac) memset(jac, 0, (size_t)N * (sh->mu < 0 ? N : 2 * sh->mu + 1) * sizeof *jac);
    double y0[NY], y[NYS], d0[2][3], dP0[3], p;
    int rec = recording(sh, S, sol, sh->evals++ > 0 || sh->record_first);
    size_t io = 0;
    for (int k = 0; k < n; k++) {
        const int c0 = k == 0 ? 0 : solution_block(k), nc = k == 0 ? 2 : 4;
        if (k == 0) {
            p = u[1];
            if (bc_start_state(S, sol->start, P, u, sol->s[0], y0, d0, dP0) != 0)
                return set_error(S->shot_err, CANOPY_EINTEGRATE, "no start state for u0 = %.6g",
                                 u[0]);
            memcpy(sh->d0, d0, sizeof d0);
        } else {
            const double *b = u + c0;
            y0[Y_RB] = b[0], y0[Y_ZB] = 0.0, y0[Y_PHB] = b[1], y0[Y_F] = b[2];
            p = b[3];
        }
        size_t jo = io;
        sh->seg = k;
        while (rec && jo < sh->nsout &&
               (sh->sout[jo] < sol->s[k + 1] || (k == n - 1 && sh->sout[jo] <= sol->s[k + 1])))
            jo++;
        int st = meridian_segment(S->model.mer, p, sol->s[k], sol->s[k + 1], y0, y,
                                  SEG_SENS | (rec ? SEG_EXTREMA : 0), rec ? sh->sout + io : NULL,
                                  jo - io, rec ? record_row : NULL, sh, S->shot_err);
        if (st != CANOPY_SUCCESS) return st;
        if (rec) memcpy(sh->ends + (size_t)k * NYS, y, sizeof y);
        io = jo;
        if (k < n - 1) sh->zb += y[Y_ZB];
        const double *Phi = y + Y_PHI, *psi = y + Y_PSI;
        /* d e / d (this segment's start unknowns), directions as columns,
           and as the last one d e / d P */
        double dcol[5][3];
        for (int i = 0; i < 3; i++) {
            const double *row = Phi + 3 * i;
            if (k == 0) {
                for (int j = 0; j < 2; j++)
                    dcol[j][i] = row[0] * d0[j][0] + row[1] * d0[j][1] + row[2] * d0[j][2];
                dcol[1][i] += psi[i];
                dcol[2][i] = row[0] * dP0[0] + row[1] * dP0[1] + row[2] * dP0[2];
            } else {
                dcol[0][i] = row[0], dcol[1][i] = row[1], dcol[2][i] = row[2], dcol[3][i] = psi[i];
                dcol[4][i] = 0.0;
            }
        }
        const double *dPe = k == 0 ? dcol[2] : dcol[4];
        const int pcol = k == 0 ? 1 : c0 + 3;
        if (k < n - 1) {
            int r = 4 * k, nb = solution_block(k + 1);
            f[r] = y[Y_RB] - u[nb];
            f[r + 1] = y[Y_PHB] - u[nb + 1];
            f[r + 2] = y[Y_F] - u[nb + 2];
            f[r + 3] = p - u[nb + 3];
            if (!jac) continue;
            for (int i = 0; i < 4; i++)
                sh->dfdP[r + i] = i < 3 ? dPe[i] : 0.0;
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < nc; j++)
                    *jac_at(sh, jac, r + i, c0 + j) = dcol[j][i];
            *jac_at(sh, jac, r + 3, pcol) = 1.0;
            for (int i = 0; i < 4; i++)
                *jac_at(sh, jac, r + i, nb + i) = -1.0;
            continue;
        }
        int r = 4 * (n - 1);
        double J[2 * 5], dfe[2];
        /* k == 0: columns (u0, p, P); else (rb, phb, F, p, P) */
        double dirs[5][3];
        for (int j = 0; j < nc; j++)
            memcpy(dirs[j], dcol[j], sizeof dirs[j]);
        memcpy(dirs[nc], dPe, sizeof dirs[nc]);
        bc_end_residuals(S, sol, P, y, &dirs[0][0], nc + 1, f + r, jac ? J : NULL, dfe);
        if (!jac) continue;
        for (int j = 0; j < nc; j++) {
            *jac_at(sh, jac, r, c0 + j) = J[2 * j];
            *jac_at(sh, jac, r + 1, c0 + j) = J[2 * j + 1];
        }
        sh->dfdP[r] = J[2 * nc] + dfe[0];
        sh->dfdP[r + 1] = J[2 * nc + 1] + dfe[1];
    }
    if (rec) recorded(sh, S, sol, P, y);
    double fn = 0.0;
    for (int i = 0; i < N; i++)
        fn = fmax(fn, fabs(f[i]) / sh->fs[i]);
    if (!(sh->fn_first > 0.0)) sh->fn_first = sh->fn_min = fn, sh->evals_min = sh->evals;
    sh->fn_last = fn;
    if (fn < sh->fn_min) sh->fn_min = fn, sh->evals_min = sh->evals;
    if (S->held.step && sh->evals >= STAGNANT_EVALS &&
        (!(sh->fn_min <= STAGNANT_DROP * sh->fn_first) || sh->evals - sh->evals_min >= STALL_EVALS))
        return set_error(S->shot_err, CANOPY_ENOCONV,
                         "the continuation step's Newton iteration stagnates (least residual %.3g "
                         "after %d evaluations, %.3g at the first)",
                         sh->fn_min, sh->evals, sh->fn_first);
    if (jac && sh->fix >= 0) {
        /* the held unknown's column, d f / d u_fix, replaced by d f / d P:
           both lie inside the band (see the head of this file) */
        const int j = sh->fix, lo = sh->mu < 0 || j < sh->mu ? 0 : j - sh->mu;
        const int hi = sh->mu < 0 || j + sh->mu >= N ? N - 1 : j + sh->mu;
        for (int i = 0; i < N; i++)
            sh->col0[i] = 0.0;
        for (int i = lo; i <= hi; i++) {
            sh->col0[i] = *jac_at(sh, jac, i, j);
            *jac_at(sh, jac, i, j) = sh->dfdP[i];
        }
    }
    return CANOPY_SUCCESS;
}

/* ---- Newton steps accepted by their estimate -------------------------------- */

/* Near a root one Newton step du from u leaves a residual of about
   quad ||f(u)||^2 (quadratic convergence; quad = ||f(u + du)|| / ||f(u)||^2
   measured on the step before, over-estimated where that residual is the
   integration's noise). Where that estimate is below ftol, the evaluation
   at u + du would only confirm the root: quick_newton accepts u + du
   without it and moves the record of the evaluation at u (its samples at
   the result points, which carry their sensitivities) to u + du to first
   order, so that results and profiles are those of u + du. In a warm
   solve (a sweep) the predictor is, as a rule, that close: the first step
   is then accepted by the quad of the last solve, at most REVERIFY times in
   a row before a step is checked again. */
#define REVERIFY 10
/* The first order is not trusted where a sample would change zone, a local
   minimum of the margin inside its zone would cross zero (a zone born
   between samples), or an interface would move by more than this fraction
   of the distance to its neighbouring samples. */
#define MOVE_FRACTION 0.1
/* Evaluations of quick_newton before KINSOL takes over, and the largest
   predicted ratio quad ||f|| of the next residual to this one at which it
   takes a full step (else KINSOL's line search does, from this evaluation). */
#define QUICK_EVALS 3
#define CONTRACTION 0.5

/* The wrinkle margin counted positive inside the sample's own zone. */
static double inside(const point_values *pv)
{
    return pv->zone == ZONE_TAUT ? pv->margin : -pv->margin;
}

/* A state of segment seg of the record (NY values, with its sensitivities
   sens) moved by du, into y1. */
static void moved_state(const shooter *sh, const double *du, int seg, const double *y,
                        const double *sens, double *y1)
{
    static const int comp[3] = {Y_RB, Y_PHB, Y_F};
    const double *Phi = sens, *psi = sens + 9, *b = du + solution_block(seg);
    double e[3], dp = seg == 0 ? du[1] : b[3];
    for (int j = 0; j < 3; j++)
        e[j] = seg == 0 ? sh->d0[0][j] * du[0] + sh->d0[1][j] * du[1] : b[j];
    memcpy(y1, y, NY * sizeof *y);
    for (int k = 0; k < 3; k++)
        y1[comp[k]] +=
            Phi[3 * k] * e[0] + Phi[3 * k + 1] * e[1] + Phi[3 * k + 2] * e[2] + psi[k] * dp;
}

/* The change of the slope of zbar, lambda_s sin phibar, from y to y1 at s
   (and both states' pointwise values). */
static int slope_change(const meridian *m, double s, const double *y, const double *y1, int zone,
                        point_values *a, point_values *c, double *dz)
{
    if (meridian_point(m, s, y, zone, a) != 0 || meridian_point(m, s, y1, zone, c) != 0) return -1;
    *dz = c->ls * sin(y1[Y_PHB]) - a->ls * sin(y[Y_PHB]);
    return 0;
}

/* The change of zbar's slope at node s_k, the end of segment k - 1 (end 1)
   or the start of segment k (end 0): the trajectory of the record is
   continuous there only to the residual of the evaluation. */
static int node_change(const shooter *sh, const canopy_solver *S, const solution *sol,
                       const double *du, int k, int end, int zone, double *dz)
{
    static const double start_sens[NYS - NY] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    const double *b = sh->rec.u + solution_block(k);
    double y0[NY] = {b[0], 0.0, b[1], b[2]}, y1[NY];
    const double *y = end ? sh->ends + (size_t)(k - 1) * NYS : y0;
    point_values a, c;
    moved_state(sh, du, end ? k - 1 : k, y, end ? y + NY : start_sens, y1);
    return slope_change(S->model.mer, sol->s[k], y, y1, zone, &a, &c, dz);
}

/* A point of the quadrature of the change of zbar's slope: a run of
   points on which it is smooth starts at a point with brk set (a node, where
   the record's trajectory jumps by the residual, or the far side of an
   interface, where the material law switches). */
typedef struct {
    double s, f;
    int brk;
} qpoint;

/* The integral over [lo, hi] of the parabola through q[0..2] (distinct s),
   in Newton's form f0 + d1 u + c u (u - h1), u = s - s0. */
static double parabola_integral(const qpoint *q, double lo, double hi)
{
    const double h1 = q[1].s - q[0].s, d1 = (q[1].f - q[0].f) / h1;
    const double c = ((q[2].f - q[1].f) / (q[2].s - q[1].s) - d1) / (q[2].s - q[0].s);
    double v = 0.0;
    for (int k = 0; k < 2; k++) {
        const double u = (k ? hi : lo) - q[0].s;
        v += (k ? 1.0 : -1.0) * u * (q[0].f + u * (0.5 * d1 + c * (u / 3.0 - 0.5 * h1)));
    }
    return v;
}

static int distinct(const qpoint *q)
{
    return q[0].s < q[1].s && q[1].s < q[2].s;
}

/* The running integral z of the points' f, run by run: on each interval the
   mean of the parabolas through it and its left and its right neighbour
   (one of them at the ends of a run, the trapezoid on a run of two), and in
   *err the sum over the intervals of the difference of the two parabolas
   (of the parabola and the trapezoid, of the trapezoid and the rectangle):
   an estimate of the error. */
static void quadrature(const qpoint *q, size_t n, double *z, double *err)
{
    *err = 0.0;
    z[0] = 0.0;
    for (size_t a = 0, b; a < n; a = b) {
        for (b = a + 1; b < n && !q[b].brk; b++)
            ;
        for (size_t j = a; j + 1 < b; j++) {
            const double h = q[j + 1].s - q[j].s, t = 0.5 * (q[j].f + q[j + 1].f) * h;
            int left = j > a && distinct(q + j - 1), right = j + 2 < b && distinct(q + j);
            double l = left ? parabola_integral(q + j - 1, q[j].s, q[j + 1].s) : t;
            double r = right ? parabola_integral(q + j, q[j].s, q[j + 1].s) : t;
            double v = left && right ? 0.5 * (l + r) : left ? l : r;
            *err += left && right   ? 0.5 * fabs(l - r)
                    : left || right ? fabs(v - t)
                                    : 0.5 * fabs(q[j + 1].f - q[j].f) * h;
            z[j + 1] = z[j] + v;
        }
        if (b < n) z[b] = z[b - 1];
    }
}

/* Moves the record by du (from the sensitivities of each sample) into the
   record of u1 = u + du: zbar by the quadrature of the change of its slope
   lambda_s sin phibar, an interface along the trajectory to where the moved
   margin vanishes. Returns 0, or -1 (the record is then invalid) where the
   first order is not trusted (see MOVE_FRACTION) or the quadrature is not
   accurate to a tenth of the tolerance of zbar. */
static int move_record(shooter *sh, const canopy_solver *S, const solution *sol, const double *du,
                       const double *u1)
{
    const meridian *m = S->model.mer;
    const size_t n = sh->nrows, nq = n + 2 * (size_t)sol->nseg;
    double *h = malloc((2 * n + nq) * sizeof *h), *h1 = h + n, *z = h1 + n, zmax = 0.0, err;
    qpoint *q = malloc(nq * sizeof *q);
    long *at = malloc(n * sizeof *at); /* the point of each row */
    int ok = h && q && at && n >= 3 && sh->rows[n - 1].s == sol->s[sol->nseg];
    size_t k = 0;
    for (size_t i = 0; ok && i < n; i++) {
        shot_row *r = &sh->rows[i];
        double y[NY];
        /* the nodes since the last sample: the end of one segment, the start
           of the next */
        for (int g = i > 0 ? r[-1].seg + 1 : r->seg + 1; ok && g <= r->seg; g++)
            for (int end = 1; ok && end >= 0; end--) {
                q[k] = (qpoint){sol->s[g], 0.0, !end};
                ok = node_change(sh, S, sol, du, g, end, r[-1].zone, &q[k++].f) == 0;
            }
        point_values a, c;
        moved_state(sh, du, r->seg, r->y, r->sens, y);
        if (!ok || slope_change(m, r->s, r->y, y, r->zone, &a, &c, &q[k].f) != 0) {
            ok = 0;
            break;
        }
        q[k].s = r->s;
        q[k].brk = i > 0 && r[-1].s == r->s && r[-1].zone != r->zone;
        at[i] = (long)k++;
        memcpy(r->y, y, sizeof y);
        zmax = fmax(zmax, fabs(y[Y_ZB]));
        h[i] = inside(&a), h1[i] = inside(&c);
    }
    if (ok) {
        quadrature(q, k, z, &err);
        ok = err <= 0.1 * (S->model.set.rtol * zmax + S->model.set.atol);
        /* the grid is too coarse for these tolerances: warm records from now
           on on twice the intervals (the quadrature is O(h^4)), up to
           RESULT_POINTS */
        if (!ok && S->held.warm && sh->nsout < RESULT_POINTS)
            sh->warm_points = 2 * sh->nsout - 1 < RESULT_POINTS ? 2 * sh->nsout - 1 : RESULT_POINTS;
    }
    for (size_t i = 0; ok && i < n; i++)
        sh->rows[i].y[Y_ZB] += z[at[i]];
    free(q), free(at);
    for (size_t i = 0; ok && i < n; i++) {
        const shot_row *r = sh->rows;
        int pair = i + 1 < n && r[i + 1].s == r[i].s && r[i + 1].zone != r[i].zone;
        if (!pair) {
            if (h[i] != 0.0 && !(h[i] * h1[i] > 0.0)) ok = 0;
            /* a local minimum of the margin inside the zone, three samples
               of one zone apart */
            if (ok && i > 0 && i + 1 < n && h[i] < h[i - 1] && h[i] <= h[i + 1] &&
                r[i - 1].zone == r[i].zone && r[i + 1].zone == r[i].zone && r[i - 1].s < r[i].s &&
                r[i].s < r[i + 1].s) {
                const double ss[3] = {r[i - 1].s, r[i].s, r[i + 1].s};
                double gmin, smin;
                parabola_min(ss, h + i - 1, &gmin, &smin);
                double g1min;
                parabola_min(ss, h1 + i - 1, &g1min, &smin);
                if (!(gmin > 0.0 && g1min > 0.0)) ok = 0;
            }
            continue;
        }
        /* an interface: the samples on either side of it */
        size_t lo = i, hi = i + 1;
        while (lo > 0 && r[lo].s == r[i].s)
            lo--;
        while (hi + 1 < n && r[hi].s == r[i].s)
            hi++;
        double gap = fmin(r[i].s - r[lo].s, r[hi].s - r[i].s);
        double margin = r[i].zone == ZONE_TAUT ? h1[i] : -h1[i];
        double slope = meridian_margin_slope(m, r[i].s, r[i].y, r[i].zone), ds = -margin / slope;
        const double *b = u1 + solution_block(r[i].seg);
        double dy[NY];
        if (!(gap > 0.0) || !(fabs(ds) <= MOVE_FRACTION * gap) ||
            meridian_slope(m, r[i].seg == 0 ? u1[1] : b[3], r[i].s, r[i].y, r[i].zone, dy) != 0) {
            ok = 0;
            break;
        }
        for (size_t j = i; j < i + 2; j++) {
            shot_row *w = &sh->rows[j];
            w->s += ds;
            for (int c = 0; c < NY; c++)
                w->y[c] += dy[c] * ds;
        }
        i++;
    }
    free(h);
    if (!ok) return sh->rec_valid = 0, -1;
    for (size_t i = 0; i < sh->nx; i++) {
        shot_row *r = &sh->xrows[i];
        double y[NY];
        moved_state(sh, du, r->seg, r->y, r->sens, y);
        memcpy(r->y, y, sizeof y);
    }
    memcpy(sh->rec.u, u1, (size_t)sh->N * sizeof *u1);
    memcpy(sh->rec_yend, sh->rows[n - 1].y, sizeof sh->rec_yend);
    return 0;
}

/* Newton's first iterations in a warm solve (from the root of the last
   one: a sweep), full steps from the guess in v while the quad of this
   solve predicts CONTRACTION (KINSOL's line search would take them too;
   the first step from the predictor is always full), each step u + du
   accepted without evaluating there when quad ||f(u)||^2 meets ftol: quad
   measured on this solve's previous step, or at the first iterate taken
   from the last solve (see REVERIFY). Cold starts keep KINSOL alone (their
   continuations take many steps along paths that small changes of the
   roots can alter) but for their last solve, at the target from its
   bracket (held.quick): there the step that quad accepts saves the
   confirming shot (P = 1 on parabolic_hole: 17 -> 16 shots, 1946 -> 1734
   ODE steps), and check_cold verifies the root a posteriori in any case.
   Returns 1 if v now holds the root, else 0: v is then
   where Newton goes on (its evaluation, if any, is the next solve's
   first). *iters counts the steps taken. */
static int quick_newton(canopy_solver *S, shooter *sh, solution *sol, double *v, int max_iters,
                        int *iters)
{
    const int N = sh->N;
    const double ftol = newton_ftol(S), rtol = S->model.set.rtol;
    *iters = 0;
    if (sh->fix >= 0 || sol->start != BC_SKIRT || !(S->held.warm || S->held.quick)) return 0;
    double *du = malloc(3 * (size_t)N * sizeof *du), *u1 = du + N, *v0 = u1 + N;
    if (!du) return 0;
    memcpy(v0, v, (size_t)N * sizeof *v);
    double q = sh->quad_nseg == sol->nseg && sh->quad_rtol == rtol && sh->since_verify < REVERIFY
                   ? sh->quad
                   : 0.0,
           rprev = 0.0;
    int done = 0;
    for (int k = 0; k < QUICK_EVALS; k++) {
        if (k == 1) newton_keep(sh->nw); /* the evaluation at the guess */
        sh->record_first = 1;
        int st = newton_prime(sh->nw, shooting_system, sh, v, sh->rhs);
        sh->record_first = 0;
        const double r = sh->fn_last;
        if (st != 0 || (k > 0 && !(r < rprev))) {
            /* no decrease: KINSOL's line search from the guess, which
               begins with the step just taken (after the first step
               neither evaluation is made again) */
            memcpy(v, v0, (size_t)N * sizeof *v);
            *iters = 0, sh->quad = 0.0;
            if (k == 1) newton_restore(sh->nw);
            break;
        }
        if (k > 0) {
            q = r / (rprev * rprev);
            sh->quad = q, sh->quad_nseg = sol->nseg, sh->quad_rtol = rtol, sh->since_verify = 0;
        }
        /* KINSOL's own tests: the residual at the guess, at an iterate */
        if (r <= (k == 0 ? 0.01 : 1.0) * ftol) {
            done = 1;
            break;
        }
        for (int i = 0; i < N; i++)
            sh->rhs[i] = -sh->rhs[i];
        if (*iters + 1 >= max_iters || newton_tangent(sh->nw, v, 1, sh->rhs, du) != 0) break;
        for (int i = 0; i < N; i++)
            u1[i] = v[i] + du[i];
        ++*iters;
        if (q > 0.0 && q * r * r <= ftol && sh->rec_valid && move_record(sh, S, sol, du, u1) == 0) {
            sh->rec_resid = q * r * r;
            newton_move_jacobian(sh->nw, u1);
            memcpy(v, u1, (size_t)N * sizeof *v);
            if (k == 0) sh->since_verify++;
            done = 1;
            break;
        }
        if (k + 1 == QUICK_EVALS || (k > 0 && !(q * r <= CONTRACTION))) {
            --*iters; /* KINSOL takes the step from the evaluation at v */
            break;
        }
        memcpy(v, u1, (size_t)N * sizeof *v);
        rprev = r;
    }
    free(du);
    return done;
}

void shoot_forget(shooter *sh)
{
    if (sh && sh->nw) newton_forget(sh->nw);
}

int shoot_set_tolerances(canopy_solver *S, double rtol, double atol)
{
    S->model.set.rtol = rtol, S->model.set.atol = atol;
    shoot_forget(S->held.sh);
    if (meridian_set_tolerances(S->model.mer, rtol, atol) != 0)
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    return CANOPY_SUCCESS;
}

size_t shoot_record_points(const shooter *sh)
{
    return sh ? sh->nsout : 0;
}

double shoot_replay_residual(const canopy_solver *S, const shooter *sh, const solution *sol)
{
    size_t n;
    double y[NY];
    return recorded_rows(S, sh, sol, &n, y) ? sh->rec_resid : 0.0;
}

int shoot_solve(canopy_solver *S, shooter *sh, solution *sol, int fix, int max_iters,
                double *tangent, int *iters, char *err)
{
    const int n = sol->nseg, N = solution_unknowns(n);
    int st = shooter_size(sh, N, err);
    *iters = 0;
    if (st != CANOPY_SUCCESS) return st;
    sh->S = S, sh->sol = sol, sh->fix = fix, sh->u0 = fix >= 0 ? sol->u[fix] : 0.0, sh->evals = 0;
    sh->fn_first = 0.0;
    const double P = sol->P, ps = pressure_scale(S, P), Fs = P / (2.0 * M_PI);
    double *v = malloc((size_t)N * sizeof *v), fnorm;
    if (!v) return set_error(err, CANOPY_ENOMEM, "out of memory");
    memcpy(v, sol->u, (size_t)N * sizeof *v);
    sh->us[0] = sol->start == BC_RING ? Fs : 1.0;
    sh->us[1] = ps;
    for (int k = 1; k < n; k++) {
        double *b = sh->us + solution_block(k), *c = sh->fs + 4 * (k - 1);
        b[0] = c[0] = S->model.r0, b[1] = c[1] = 1.0, b[2] = c[2] = Fs, b[3] = c[3] = ps;
    }
    if (fix >= 0) v[fix] = P, sh->us[fix] = P;
    sh->fs[N - 2] = sh->fs[N - 1] = 1.0;
    S->shot_err[0] = 0;
    int quick = 0;
    if (quick_newton(S, sh, sol, v, max_iters, &quick)) {
        *iters = quick, st = CANOPY_SUCCESS;
    } else if (S->held.warm == 2) {
        st = set_error(err, CANOPY_ENOCONV, "no quadratic convergence from the guess");
    } else {
        st = newton_solve(sh->nw, shooting_system, sh, v, sh->us, sh->fs, newton_ftol(S),
                          newton_steptol(S), S->model.set.stall_ftol, max_iters - quick, iters,
                          &fnorm, err);
        *iters += quick;
        /* a solve of one step checked at its end measures quad too */
        if (st == CANOPY_SUCCESS && fix < 0 && *iters == 1 && sh->evals == 2 &&
            sh->fn_first > 0.0) {
            sh->quad = sh->fn_last / (sh->fn_first * sh->fn_first);
            sh->quad_nseg = n, sh->quad_rtol = S->model.set.rtol, sh->since_verify = 0;
        }
    }
    if (st != CANOPY_SUCCESS) {
        if (S->shot_err[0]) {
            size_t len = strlen(err);
            snprintf(err + len, ERRMSG_LEN - len, "; last failed shot: %s", S->shot_err);
        }
        free(v);
        return st;
    }
    /* the tangent: J t = -d f / d P (or, with fix, -d f / d u0) at the root */
    if (tangent) {
        if (newton_jacobian_at(sh->nw, v) == 0) {
            const double *b = sh->fix >= 0 ? sh->col0 : sh->dfdP;
            for (int i = 0; i < N; i++)
                sh->rhs[i] = -b[i];
            if (newton_tangent(sh->nw, v, 1, sh->rhs, tangent) != 0)
                for (int i = 0; i < N; i++)
                    tangent[i] = NAN;
        } else {
            for (int i = 0; i < N; i++)
                tangent[i] = NAN;
        }
    }
    /* how strongly the ring condition reacts to a relative change of the
       unknowns of one segment: the conditioning of single shooting */
    const double *J = n == 1 ? newton_last_jacobian(sh->nw, v) : NULL;
    sh->sens = J ? fmax(fabs(J[0]) * fabs(v[0]), fabs(J[2]) * ps) : 0.0;
    if (fix >= 0) {
        sol->P = v[fix];
        v[fix] = sh->u0;
    }
    memcpy(sol->u, v, (size_t)N * sizeof *v);
    free(v);
    return CANOPY_SUCCESS;
}

double shoot_pressure_gain(const canopy_solver *S, const solution *sol)
{
    const shooter *sh = S->held.sh;
    const int N = solution_unknowns(sol->nseg);
    if (!sh || sh->fix >= 0 || sh->N != N || sol->start != BC_SKIRT ||
        !newton_last_jacobian(sh->nw, sol->u))
        return 0.0;
    /* the responses of (lambda_theta0, p) to a unit error in each end
       condition: the last two columns of J^-1 */
    double *b = calloc(4 * (size_t)N, sizeof *b), *x = b + 2 * N;
    if (!b) return 0.0;
    b[N - 2] = b[2 * N - 1] = 1.0;
    double g = 0.0;
    if (newton_tangent(sh->nw, sol->u, 2, b, x) == 0) {
        double l = hypot(x[0], x[N]) / fabs(sol->u[0]), p = hypot(x[1], x[N + 1]) / fabs(sol->u[1]);
        if (l > 0.0) g = p / l;
    }
    free(b);
    return g;
}

double shoot_sensitivity(const shooter *sh)
{
    return sh->sens;
}

/* ---- layouts --------------------------------------------------------------------- */

double shoot_kappa(const canopy_solver *S, double F)
{
    return sqrt(1.0 / (fmax(F, 1e-300) * S->model.r0)); /* E = 1 in scaled units */
}

double shoot_growth(const canopy_solver *S, const solution *sol, double *worst)
{
    double total = 0.0, kprev = 0.0;
    *worst = 0.0;
    for (int k = 0; k < sol->nseg; k++) {
        double y0[NY], F;
        if (k == 0) {
            if (bc_start_state(S, sol->start, sol->P, sol->u, sol->s[0], y0, NULL, NULL) != 0)
                return *worst = INFINITY;
            F = y0[Y_F];
        } else {
            F = sol->u[solution_block(k) + 2];
        }
        double kk = shoot_kappa(S, F);
        if (k > 0) {
            double g = 0.5 * (kprev + kk) * fabs(sol->s[k] - sol->s[k - 1]);
            total += g;
            *worst = fmax(*worst, g);
        }
        kprev = kk;
    }
    /* the last segment at its start value */
    double g = kprev * fabs(sol->s[sol->nseg] - sol->s[sol->nseg - 1]);
    *worst = fmax(*worst, g);
    return total + g;
}

int shoot_segments_for(const canopy_solver *S, double g, double budget)
{
    if (S->model.set.nodes > 0) return S->model.set.nodes;
    if (S->model.set.method == METHOD_SINGLE) return 1;
    if (g <= S->model.set.growth_single && S->model.set.method != METHOD_MULTIPLE) return 1;
    double n = ceil(g / budget);
    return n < 4 ? 4 : n > MAX_SEGMENTS ? MAX_SEGMENTS : (int)n;
}

typedef struct {
    double *s, *F;
    size_t n, cap;
} F_samples;

static int collect_F(void *user, double s, const double *y, int zone)
{
    (void)zone;
    F_samples *a = user;
    if (a->n > 0 && s == a->s[a->n - 1]) return 0; /* interface rows repeat s */
    if (a->n == a->cap) return 1;
    a->s[a->n] = s;
    a->F[a->n] = y[Y_F];
    a->n++;
    return 0;
}

static void reverse(double *x, size_t n)
{
    for (size_t i = 0; i < n / 2; i++) {
        double t = x[i];
        x[i] = x[n - 1 - i], x[n - 1 - i] = t;
    }
}

typedef struct {
    double *u;
    const double *nodes;
    int k, step, found; /* the next interior node expected, +-1, how many found */
    int end;            /* the node past the last interior one expected */
} node_acc;

/* Keeps the states at the interior nodes, reported in the order in which the
   solution is integrated: that of the nodes (step +1) or the reverse
   (step -1). Interface rows repeat s and are skipped. */
static int collect_nodes(void *user, double s, const double *y, int zone)
{
    (void)zone;
    node_acc *a = user;
    if (a->k == a->end) return 0;
    if (a->found > 0 && s == a->nodes[a->k - a->step]) return 0;
    if (s != a->nodes[a->k]) return 0;
    double *b = a->u + solution_block(a->k);
    b[0] = y[Y_RB], b[1] = y[Y_PHB], b[2] = y[Y_F];
    a->k += a->step;
    a->found++;
    return 0;
}

int shoot_resample(const canopy_solver *S, const solution *src, solution *dst, char *err)
{
    const int n = dst->nseg;
    dst->P = src->P;
    dst->u[0] = src->u[0], dst->u[1] = src->u[1];
    for (int k = 1; k < n; k++)
        dst->u[solution_block(k) + 3] = src->u[1];
    if (n < 2) return CANOPY_SUCCESS;
    double *asc = malloc((size_t)(n - 1) * sizeof *asc);
    if (!asc) return set_error(err, CANOPY_ENOMEM, "out of memory");
    int down = solution_descending(dst);
    for (int k = 0; k < n - 1; k++)
        asc[k] = down ? dst->s[n - 1 - k] : dst->s[k + 1];
    int same = solution_descending(src) == down;
    node_acc a = {dst->u, dst->s, same ? 1 : n - 1, same ? 1 : -1, 0, same ? n : 0};
    int st = solution_sample(S, src, asc, (size_t)(n - 1), 0, collect_nodes, &a, NULL, err);
    free(asc);
    if (st == CANOPY_SUCCESS && a.found != n - 1)
        st = set_error(err, CANOPY_EINTEGRATE, "could not sample the solution at its nodes");
    return st;
}

/* Moves the interior node nearest to each corner of the undeformed meridian
   onto it (nodes in increasing s, below top): a segment then never spans a
   corner, where dr/ds jumps (the integrator stops there in any case). */
static void snap_to_corners(const canopy_solver *S, solution *t, double top)
{
    const int n = t->nseg;
    for (size_t c = 0; c < S->model.geo.ncorners; c++) {
        double sc = S->model.geo.corner_s[c];
        if (!(sc > 0.0 && sc < top) || n < 2) continue;
        int k = 1;
        for (int j = 2; j < n; j++)
            if (fabs(t->s[j] - sc) < fabs(t->s[k] - sc)) k = j;
        if (t->s[k - 1] < sc && sc < t->s[k + 1]) t->s[k] = sc;
    }
}

int shoot_relayout(const canopy_solver *S, const solution *src, int nseg, double budget,
                   solution *dst, char *err)
{
    size_t cap = PLACE_POINTS + (size_t)S->model.set.max_events + 1;
    double *pts = malloc(PLACE_POINTS * sizeof *pts), *cum = malloc(cap * sizeof *cum);
    F_samples a = {malloc(cap * sizeof(double)), malloc(cap * sizeof(double)), 0, cap};
    solution t = {0};
    int st = CANOPY_SUCCESS;
    if (!pts || !a.s || !a.F || !cum) {
        st = set_error(err, CANOPY_ENOMEM, "out of memory");
        goto done;
    }
    /* the growth is integrated where the ODE is: up to Q for an apex */
    double top = src->start == BC_APEX ? src->s[0] : S->model.geo.S;
    for (int i = 0; i < PLACE_POINTS; i++)
        pts[i] = top * i / (PLACE_POINTS - 1.0);
    st = solution_sample(S, src, pts, PLACE_POINTS, 0, collect_F, &a, NULL, err);
    if (st != CANOPY_SUCCESS) goto done;
    if (a.n > 1 && a.s[0] > a.s[a.n - 1]) reverse(a.s, a.n), reverse(a.F, a.n);
    cum[0] = 0.0;
    for (size_t i = 1; i < a.n; i++)
        cum[i] = cum[i - 1] + 0.5 * (shoot_kappa(S, a.F[i - 1]) + shoot_kappa(S, a.F[i])) *
                                  (a.s[i] - a.s[i - 1]);
    double total = cum[a.n - 1];
    int n = nseg > 0 ? nseg : shoot_segments_for(S, total, budget);
    if (n < -nseg) n = -nseg;
    if (solution_alloc(&t, src->start, n) != 0) {
        st = set_error(err, CANOPY_ENOMEM, "out of memory");
        goto done;
    }
    /* nodes at equal increments of the growth, in increasing s */
    t.s[0] = 0.0, t.s[n] = top;
    size_t i = 0;
    for (int k = 1; k < n; k++) {
        double target = total * k / n;
        while (i + 2 < a.n && cum[i + 1] < target)
            i++;
        double w = (target - cum[i]) / fmax(cum[i + 1] - cum[i], 1e-300);
        t.s[k] = a.s[i] + fmin(fmax(w, 0.0), 1.0) * (a.s[i + 1] - a.s[i]);
    }
    snap_to_corners(S, &t, top);
    if (solution_descending(&t)) reverse(t.s, (size_t)n + 1);
    st = shoot_resample(S, src, &t, err);
    if (st == CANOPY_SUCCESS) {
        solution_free(dst);
        *dst = t;
        t.s = t.u = NULL;
    }
done:
    solution_free(&t);
    free(pts), free(a.s), free(a.F), free(cum);
    return st;
}

/* ---- guesses shot piecewise -------------------------------------------------------- */

double shoot_sweep(canopy_solver *S, solution *g, int a, int b, const double *y0, int set,
                   double *y)
{
    const int dir = b > a ? 1 : -1, n = abs(b - a) - 1;
    double *sout = malloc((size_t)(n > 0 ? n : 1) * sizeof *sout);
    if (!sout) return NAN;
    for (int i = 0; i < n; i++)
        sout[i] = g->s[a + dir * (i + 1)];
    node_acc acc = {g->u, g->s, a + dir, dir, 0, b};
    int st = meridian_segment(S->model.mer, g->u[1], g->s[a], g->s[b], y0, y, 0, sout, (size_t)n,
                              collect_nodes, &acc, S->shot_err);
    free(sout);
    if (st != CANOPY_SUCCESS || acc.found != n) return NAN;
    double *u = g->u + solution_block(b);
    const double d = y[Y_PHB] - u[1];
    if (set) u[0] = y[Y_RB], u[1] = y[Y_PHB], u[2] = y[Y_F];
    return d;
}

/* The ring's layer ends (m = 0) at the last node whose F is VENT_F times
   F_E; F_E is found to a mismatch of phibar below LAYER_MATCH at the node
   (or to a bracket of 1e-12 in log F_E: the mismatch has a floor of
   integration error amplified by the layer's growth, of the order of 3e-3
   for a long layer). The match within that bracket of 1e-12 cost random
   seeds 1:500 6.4 % more ODE steps, for the same outcomes. */
#define VENT_F 4.0
#define LAYER_MATCH 1e-3

/* F_E of the shot from E down to node m whose phibar meets g's there: log F_E
   within 10 of that of FE, by bisection while an end of the bracket is a
   broken shot, else by the Illinois variant of regula falsi. */
static double ring_layer_FE(canopy_solver *S, solution *g, int m, double FE)
{
    double y[NY], a = log(FE) - 10.0, b = log(FE) + 10.0, fa = NAN, fb = NAN;
    int side = 0;
    for (int it = 0; it < 100 && b - a > 1e-12; it++) {
        const double x = isnan(fa) || isnan(fb) ? 0.5 * (a + b) : (a * fb - b * fa) / (fb - fa);
        const double yE[NY] = {S->model.geo.rE, 0.0, 0.0, exp(x)};
        const double d = shoot_sweep(S, g, g->nseg, m, yE, 0, y);
        if (fabs(d) < LAYER_MATCH) return exp(x);
        if (isnan(d) || d > 0.0) { /* a broken shot: as a rule from too small an F_E */
            if (side > 0) fb *= 0.5;
            a = x, fa = d, side = 1;
        } else {
            if (side < 0) fa *= 0.5;
            b = x, fb = d, side = -1;
        }
    }
    return exp(0.5 * (a + b));
}

int shoot_ring_layer(canopy_solver *S, solution *g, int K, int m, double *FE_out)
{
    const int n = g->nseg, fixed = m > 0;
    double y[NY], FE = g->u[solution_block(n - 1) + 2];
    if (!fixed) m = n - 1;
    for (int round = 0; round < 4; round++) {
        FE = ring_layer_FE(S, g, m, FE);
        if (fixed) break;
        int mm = n - 1;
        while (mm > K + 1 && g->u[solution_block(mm) + 2] < VENT_F * FE)
            mm--;
        if (mm == m) break;
        m = mm;
    }
    const double yE[NY] = {S->model.geo.rE, 0.0, 0.0, FE};
    if (FE_out) *FE_out = FE;
    return isnan(shoot_sweep(S, g, n, m, yE, 1, y)) ? -1 : 0;
}

int shoot_junction(const canopy_solver *S, const solution *g, double G)
{
    double total = 0.0, prev = 0.0;
    for (int k = 1; k < g->nseg; k++) {
        const double *b = g->u + solution_block(k);
        const double y[NY] = {b[0], 0.0, b[1], b[2]};
        double mu = 0.0;
        point_values pv; /* taut where the margin of the taut law is >= 0 */
        if (b[2] > 0.0 && meridian_point(S->model.mer, g->s[k], y, ZONE_TAUT, &pv) == 0 &&
            pv.margin >= 0.0)
            mu = fabs(sin(b[1])) * sqrt(pv.ls / (b[2] * pv.r)); /* E = 1 */
        if (k > 1) total += 0.5 * (mu + prev) * (g->s[k] - g->s[k - 1]);
        prev = mu;
        if (total >= G) return k;
    }
    return g->nseg - 1;
}

int shoot_reverse(const solution *src, int start, const double u0[2], solution *dst)
{
    const int n = src->nseg;
    if (solution_alloc(dst, start, n) != 0) return -1;
    for (int k = 0; k <= n; k++)
        dst->s[k] = src->s[n - k];
    for (int k = 1; k < n; k++)
        memcpy(dst->u + solution_block(k), src->u + solution_block(n - k), 4 * sizeof(double));
    dst->P = src->P, dst->u[0] = u0[0], dst->u[1] = u0[1];
    return 0;
}
