/*
 * A thin wrapper around KINSOL: Newton's method with a line search and an
 * exact Jacobian supplied by the caller (assembled from the sensitivities the
 * meridian integrator carries), refreshed at every iteration. A failed
 * meridian integration inside the line search is a recoverable error for
 * KINSOL, which then shortens the step.
 *
 * Before KINSOL, one full Newton step from the guess u0 is judged by the
 * simplified Newton correction of error-oriented Newton codes (Deuflhard,
 * Newton Methods for Nonlinear Problems, Springer 2011, section 3.3,
 * NLEQ-ERR): with the Jacobian J0 at u0, the step
 * d0 = -J0^-1 f(u0) gives u1, and dbar = -J0^-1 f(u1) estimates the error
 * of u1 (|u1 - u*| ~ |dbar| while the iteration contracts). u1 is the root
 * when f(u1) is below ftol, or when dbar is at most half of d0 and below
 * QUICK_STEPS times steptol with f(u1) below the stall tolerance: KINSOL
 * tests f and the step just taken, so it would evaluate once more to see
 * that step. After the second-order predictor of a continuation step this
 * saves the third of three evaluations. Otherwise KINSOL goes on from u1
 * (from u0 if the step did not reduce f), and both evaluations serve it
 * again.
 */
#include "newton.h"
#include "sundials_compat.h"

#include <kinsol/kinsol.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <math.h>

#include <stdlib.h>
#include <string.h>

struct newton {
    int n, mu, ml;
    SUNContext ctx;
    void *kin;
    N_Vector u, uscale, fscale;
    SUNMatrix J;
    SUNLinearSolver LS;
    N_Vector b, x; /* for newton_tangent */
    /* the system being solved */
    system_fn fn;
    void *user;
    /* the last two evaluations (the first step's two points, for KINSOL
       after it): where, f and the Jacobian there (column-major or band) */
    struct evaluation {
        double *u, *f, *jac;
        int valid;
    } ev[2];
    double *jac;   /* the Jacobian at the point last asked for (one of ev[].jac) */
    int last;      /* the slot of the last call of fn, whose side effects (the
                      caller's dfdP, its record) are those of that point */
    int last_fail; /* status of the last failed evaluation */
};

/* A new evaluation of f and the Jacobian at u, in the older slot. */
static int evaluate_afresh(newton *nw, const double *u, double *f)
{
    const size_t bytes = (size_t)nw->n * sizeof(double);
    struct evaluation *e = &nw->ev[1 - nw->last];
    e->valid = 0;
    int st = nw->fn(nw->user, u, f, e->jac);
    if (st != 0) {
        nw->last_fail = st;
        return st;
    }
    memcpy(e->u, u, bytes);
    memcpy(e->f, f, bytes);
    e->valid = 1;
    nw->last = 1 - nw->last, nw->jac = e->jac;
    return 0;
}

/* f and the Jacobian at u: one of the last two evaluations if it was made at
   u, else a new one. */
static int evaluate(newton *nw, const double *u, double *f)
{
    const size_t bytes = (size_t)nw->n * sizeof(double);
    for (int i = 0; i < 2; i++) {
        const struct evaluation *e = &nw->ev[i];
        if (e->valid && memcmp(u, e->u, bytes) == 0) {
            memcpy(f, e->f, bytes);
            nw->jac = e->jac;
            return 0;
        }
    }
    return evaluate_afresh(nw, u, f);
}

static int kin_func(N_Vector uv, N_Vector fv, void *data)
{
    int st = evaluate(data, N_VGetArrayPointer(uv), N_VGetArrayPointer(fv));
    return st == 0 ? 0 : st == CANOPY_EINTEGRATE ? 1 : -1;
}

static void load_jacobian(const newton *nw, SUNMatrix J);

static int kin_jac(N_Vector uv, N_Vector fv, SUNMatrix J, void *data, N_Vector t1, N_Vector t2)
{
    (void)t1, (void)t2;
    newton *nw = data;
    const double *u = N_VGetArrayPointer(uv);
    int st = evaluate(nw, u, N_VGetArrayPointer(fv));
    if (st != 0) return st == CANOPY_EINTEGRATE ? 1 : -1;
    load_jacobian(nw, J);
    return 0;
}

/* Copies the Jacobian of the last evaluation into J. */
static void load_jacobian(const newton *nw, SUNMatrix J)
{
    int n = nw->n;
    if (nw->mu < 0) {
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++)
                SM_ELEMENT_D(J, i, j) = nw->jac[i + (size_t)j * n];
    } else {
        SUNMatZero(J);
        int w = nw->mu + nw->ml + 1;
        for (int j = 0; j < n; j++)
            for (int i = j - nw->mu; i <= j + nw->ml; i++)
                if (i >= 0 && i < n)
                    SM_ELEMENT_B(J, i, j) = nw->jac[(size_t)j * w + (i - j + nw->mu)];
    }
}

newton *newton_alloc(int n, int mu, int ml, char *err)
{
    newton *nw = calloc(1, sizeof *nw);
    if (!nw) {
        set_error(err, CANOPY_ENOMEM, "out of memory");
        return NULL;
    }
    nw->n = n, nw->mu = mu, nw->ml = ml;
    size_t jsize = mu < 0 ? (size_t)n * n : (size_t)n * (mu + ml + 1);
    for (int i = 0; i < 2; i++) {
        struct evaluation *e = &nw->ev[i];
        if (!(e->jac = calloc(jsize + 2 * (size_t)n, sizeof(double)))) goto fail;
        e->u = e->jac + jsize, e->f = e->u + n;
    }
    nw->jac = nw->ev[0].jac;
    if (compat_context_create(&nw->ctx) != 0) goto fail;
    nw->u = N_VNew_Serial(n, nw->ctx);
    nw->uscale = N_VNew_Serial(n, nw->ctx);
    nw->fscale = N_VNew_Serial(n, nw->ctx);
    nw->b = N_VNew_Serial(n, nw->ctx);
    nw->x = N_VNew_Serial(n, nw->ctx);
    if (!nw->u || !nw->uscale || !nw->fscale || !nw->b || !nw->x) goto fail;
    N_VConst(1.0, nw->u);
    N_VConst(1.0, nw->fscale);
    nw->kin = KINCreate(nw->ctx);
    if (!nw->kin) goto fail;
    COMPAT_SILENCE_KINSOL(nw->kin);
    if (KINInit(nw->kin, kin_func, nw->u) != KIN_SUCCESS) goto fail;
    if (mu < 0) {
        nw->J = SUNDenseMatrix(n, n, nw->ctx);
        nw->LS = nw->J ? SUNLinSol_Dense(nw->u, nw->J, nw->ctx) : NULL;
    } else {
        nw->J = SUNBandMatrix(n, mu, ml, nw->ctx);
        nw->LS = nw->J ? SUNLinSol_Band(nw->u, nw->J, nw->ctx) : NULL;
    }
    if (!nw->LS) goto fail;
    if (KINSetLinearSolver(nw->kin, nw->LS, nw->J) != KIN_SUCCESS) goto fail;
    if (KINSetJacFn(nw->kin, kin_jac) != KIN_SUCCESS) goto fail;
    if (KINSetUserData(nw->kin, nw) != KIN_SUCCESS) goto fail;
    KINSetMaxSetupCalls(nw->kin, 1); /* exact Newton: fresh Jacobian every iteration */
    KINSetMaxBetaFails(nw->kin, 20);
    return nw;
fail:
    set_error(err, CANOPY_ESUNDIALS, "could not set up KINSOL for %d unknowns", n);
    newton_free(nw);
    return NULL;
}

void newton_free(newton *nw)
{
    if (!nw) return;
    if (nw->kin) KINFree(&nw->kin);
    if (nw->LS) SUNLinSolFree(nw->LS);
    if (nw->J) SUNMatDestroy(nw->J);
    if (nw->u) N_VDestroy(nw->u);
    if (nw->uscale) N_VDestroy(nw->uscale);
    if (nw->fscale) N_VDestroy(nw->fscale);
    if (nw->b) N_VDestroy(nw->b);
    if (nw->x) N_VDestroy(nw->x);
    if (nw->ctx) SUNContext_Free(&nw->ctx);
    free(nw->ev[0].jac), free(nw->ev[1].jac);
    free(nw);
}

static const char *kin_flag_text(int flag)
{
    switch (flag) {
    case KIN_LINESEARCH_NONCONV:
        return "KIN_LINESEARCH_NONCONV (line search failed)";
    case KIN_MAXITER_REACHED:
        return "KIN_MAXITER_REACHED";
    case KIN_MXNEWT_5X_EXCEEDED:
        return "KIN_MXNEWT_5X_EXCEEDED (diverging steps)";
    case KIN_LINESEARCH_BCFAIL:
        return "KIN_LINESEARCH_BCFAIL (stalled)";
    case KIN_LINSOLV_NO_RECOVERY:
        return "KIN_LINSOLV_NO_RECOVERY";
    case KIN_LSETUP_FAIL:
        return "KIN_LSETUP_FAIL (singular Jacobian)";
    case KIN_LSOLVE_FAIL:
        return "KIN_LSOLVE_FAIL";
    case KIN_SYSFUNC_FAIL:
        return "KIN_SYSFUNC_FAIL";
    case KIN_FIRST_SYSFUNC_ERR:
        return "KIN_FIRST_SYSFUNC_ERR (the first shot failed)";
    case KIN_REPTD_SYSFUNC_ERR:
        return "KIN_REPTD_SYSFUNC_ERR (repeated failed shots)";
    default:
        return "KINSOL failure";
    }
}

/* KINSOL's norm of f: Euclidean, scaled by fscale. */
static double l2_scaled(const newton *nw, const double *f)
{
    const double *fs = N_VGetArrayPointer(nw->fscale);
    double s = 0.0;
    for (int i = 0; i < nw->n; i++)
        s += f[i] * fs[i] * f[i] * fs[i];
    return sqrt(s);
}

/* The scaled norm of the residual at the iterate nw->u (after a failed line
   search KINSOL reports the norm at its last trial point, not at the
   iterate it returns); -1 if the evaluation fails. */
static double residual_norm_at(newton *nw)
{
    double *f = N_VGetArrayPointer(nw->b);
    return evaluate(nw, N_VGetArrayPointer(nw->u), f) != 0 ? -1.0 : l2_scaled(nw, f);
}

/* The error estimate dbar of u1 (relative, as KINSOL's scaled step) at
   which u1 is the root, in units of steptol: callers pass steptol =
   rtol / 100 (shooting.c), so that u1 is then within a tenth of rtol of the
   root, the accuracy the residual test ftol = rtol / 10 asks of f. */
#define QUICK_STEPS 10.0

/* x = J0^-1 b with the factors of the first step's Jacobian in nw->J. */
static int solve_first(newton *nw, const double *b, double *x)
{
    memcpy(N_VGetArrayPointer(nw->b), b, (size_t)nw->n * sizeof(double));
    if (SUNLinSolSolve(nw->LS, nw->J, nw->x, nw->b, 0.0) != 0) return -1;
    memcpy(x, N_VGetArrayPointer(nw->x), (size_t)nw->n * sizeof(double));
    return 0;
}

/* The scaled max-norm of a step d at u, as KINSOL measures steps. */
static double scaled_step(const double *d, const double *u, const double *uscale, int n)
{
    double m = 0.0;
    for (int i = 0; i < n; i++)
        m = fmax(m, fabs(d[i]) / (uscale[i] + fabs(u[i])));
    return m;
}

/* The first step (see the head of this file) from the guess u0 in nw->u:
   1 with the root there, 0 with nw->u where KINSOL is to start, -1 if the
   evaluation at u0 failed. */
static int first_step(newton *nw, const double *uscale, double ftol, double steptol,
                      double stall_ftol, double *fnorm)
{
    const int n = nw->n;
    double *u = N_VGetArrayPointer(nw->u), *w = malloc(4 * (size_t)n * sizeof *w);
    if (!w) return 0;
    double *u0 = w, *f = w + n, *d = w + 2 * n, *db = w + 3 * n;
    memcpy(u0, u, (size_t)n * sizeof *u);
    int ok = -1;
    if (evaluate(nw, u0, f) != 0) goto done;
    ok = 0;
    const double f0 = l2_scaled(nw, f);
    load_jacobian(nw, nw->J);
    if (SUNLinSolSetup(nw->LS, nw->J) != 0 || solve_first(nw, f, d) != 0) goto done;
    for (int i = 0; i < n; i++)
        u[i] = u0[i] - d[i];
    if (evaluate(nw, u, f) != 0) {
        memcpy(u, u0, (size_t)n * sizeof *u);
        goto done;
    }
    *fnorm = l2_scaled(nw, f);
    const double *fs = N_VGetArrayPointer(nw->fscale);
    double fm = 0.0;
    for (int i = 0; i < n; i++)
        fm = fmax(fm, fabs(f[i] * fs[i]));
    if (fm <= ftol) {
        ok = 1;
    } else if (solve_first(nw, f, db) == 0) {
        double e = scaled_step(db, u, uscale, n);
        ok = e <= 0.5 * scaled_step(d, u, uscale, n) && e <= QUICK_STEPS * steptol &&
             *fnorm <= stall_ftol;
    }
    /* KINSOL from u0 if the full step made f no smaller (its line search
       then has work to do) */
    if (!ok && !(*fnorm < f0)) memcpy(u, u0, (size_t)n * sizeof *u);
done:
    free(w);
    return ok;
}

int newton_solve(newton *nw, system_fn fn, void *user, double *u, const double *uscale,
                 const double *fscale, double ftol, double steptol, double stall, int max_iters,
                 int *iters, double *fnorm, char *err)
{
    int n = nw->n;
    nw->fn = fn, nw->user = user, nw->last_fail = 0;
    nw->ev[0].valid = nw->ev[1].valid = 0;
    double *uv = N_VGetArrayPointer(nw->u), *us = N_VGetArrayPointer(nw->uscale);
    double *fs = N_VGetArrayPointer(nw->fscale);
    for (int i = 0; i < n; i++) {
        uv[i] = u[i];
        us[i] = 1.0 / uscale[i];
        fs[i] = fscale ? 1.0 / fscale[i] : 1.0;
    }
    const double stall_ftol = fmax(100.0 * ftol, stall);
    int flag = KIN_FIRST_SYSFUNC_ERR, first = 0, stepped = 0;
    long nni = 0;
    *fnorm = 0.0;
    if (max_iters >= 2) first = first_step(nw, uscale, ftol, steptol, stall_ftol, fnorm);
    if (first == 1) {
        flag = KIN_SUCCESS, stepped = 1;
    } else if (first == 0) {
        /* from u1 the first step counts as an iteration */
        stepped = memcmp(u, uv, (size_t)n * sizeof(double)) != 0;
        KINSetFuncNormTol(nw->kin, ftol);
        KINSetScaledStepTol(nw->kin, steptol);
        KINSetNumMaxIters(nw->kin, max_iters - stepped);
        flag = KINSol(nw->kin, nw->u, KIN_LINESEARCH, nw->uscale, nw->fscale);
        KINGetNumNonlinSolvIters(nw->kin, &nni);
        KINGetFuncNorm(nw->kin, fnorm);
    }
    nni += stepped;
    *iters = (int)nni;
    /* a line search that finds no decrease where the residual is near the
       noise of the integrations (their adaptive steps make it rough on that
       scale) may have stopped at a root: judge the iterate, not the trial */
    if (flag == KIN_LINESEARCH_NONCONV) {
        double at_u = residual_norm_at(nw);
        if (at_u >= 0.0) *fnorm = at_u;
    }
    /* The residuals cannot fall below round-off amplified by the conditioning
       of shooting, which grows like 1e7 at small loads (formulation.md
       section 3): a step below steptol, or a line search that finds no
       decrease, at a residual that is small in absolute terms
       (solver.stall_ftol) is a converged solve. (A huge Jacobian also makes
       tiny steps far from the root, hence the bound; the result is checked
       once more against its end conditions, see settle in solver.c.) */
    if ((flag == KIN_STEP_LT_STPTOL || flag == KIN_LINESEARCH_NONCONV) && *fnorm <= stall_ftol)
        flag = KIN_SUCCESS;
    if (flag == KIN_SUCCESS || flag == KIN_INITIAL_GUESS_OK) {
        memcpy(u, uv, (size_t)n * sizeof(double));
        return CANOPY_SUCCESS;
    }
    return set_error(err, CANOPY_ENOCONV,
                     "KINSOL: %s (flag %d), residual norm %.3g after %ld iterations",
                     kin_flag_text(flag), flag, *fnorm, nni);
}

const double *newton_last_jacobian(const newton *nw, const double *u)
{
    const struct evaluation *e = &nw->ev[nw->last];
    if (!e->valid || memcmp(u, e->u, (size_t)nw->n * sizeof(double)) != 0) return NULL;
    return e->jac;
}

int newton_jacobian_at(newton *nw, const double *u)
{
    if (newton_last_jacobian(nw, u)) return 0;
    /* the solve ended on a stalled line search, or at a point evaluated
       before the last: evaluate at u */
    return evaluate_afresh(nw, u, N_VGetArrayPointer(nw->x)) != 0 ? -1 : 0;
}

int newton_tangent(newton *nw, const double *u, const double *b, double *x)
{
    if (newton_jacobian_at(nw, u) != 0) return -1;
    load_jacobian(nw, nw->J);
    memcpy(N_VGetArrayPointer(nw->b), b, (size_t)nw->n * sizeof(double));
    if (SUNLinSolSetup(nw->LS, nw->J) != 0 || SUNLinSolSolve(nw->LS, nw->J, nw->x, nw->b, 0.0) != 0)
        return -1;
    memcpy(x, N_VGetArrayPointer(nw->x), (size_t)nw->n * sizeof(double));
    return 0;
}
