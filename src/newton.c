/*
 * A thin wrapper around KINSOL: Newton's method with a line search and an
 * exact Jacobian supplied by the caller (assembled from the sensitivities the
 * meridian integrator carries), refreshed at every iteration. A failed
 * meridian integration inside the line search is a recoverable error for
 * KINSOL, which then shortens the step.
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
    double *jac;     /* Jacobian at the last evaluation, column-major or band */
    double *cache_u; /* where it was evaluated */
    double *cache_f; /* and the residuals there */
    int cache_valid;
    int primed; /* newton_prime evaluated at cache_u for the next solve */
    /* an evaluation set aside (newton_keep): u, then f, and its Jacobian */
    double *keep_u, *keep_jac;
    int keep_valid, keep_fresh; /* fresh: no newton_prime since */
    int last_fail;              /* status of the last failed evaluation */
};

/* Exchanges the last evaluation and the one set aside. */
static void swap_kept(newton *nw)
{
    double *t = nw->cache_u;
    nw->cache_u = nw->keep_u, nw->keep_u = t;
    nw->cache_f = nw->cache_u + nw->n;
    t = nw->jac, nw->jac = nw->keep_jac, nw->keep_jac = t;
    int v = nw->cache_valid;
    nw->cache_valid = nw->keep_valid, nw->keep_valid = v;
}

static int kin_func(N_Vector uv, N_Vector fv, void *data)
{
    newton *nw = data;
    const double *u = N_VGetArrayPointer(uv);
    const size_t n = (size_t)nw->n;
    if (nw->keep_valid && !(nw->cache_valid && memcmp(u, nw->cache_u, n * sizeof(double)) == 0) &&
        memcmp(u, nw->keep_u, n * sizeof(double)) == 0)
        swap_kept(nw);
    if (nw->cache_valid && memcmp(u, nw->cache_u, n * sizeof(double)) == 0) {
        memcpy(N_VGetArrayPointer(fv), nw->cache_f, n * sizeof(double));
        return 0;
    }
    int st = nw->fn(nw->user, u, N_VGetArrayPointer(fv), nw->jac);
    if (st != 0) {
        nw->cache_valid = 0;
        nw->last_fail = st;
        return st == CANOPY_EINTEGRATE ? 1 : -1;
    }
    memcpy(nw->cache_u, u, n * sizeof(double));
    memcpy(nw->cache_f, N_VGetArrayPointer(fv), n * sizeof(double));
    nw->cache_valid = 1;
    return 0;
}

static void load_jacobian(const newton *nw, SUNMatrix J);

static int kin_jac(N_Vector uv, N_Vector fv, SUNMatrix J, void *data, N_Vector t1, N_Vector t2)
{
    (void)t1, (void)t2;
    newton *nw = data;
    const double *u = N_VGetArrayPointer(uv);
    if (!nw->cache_valid || memcmp(u, nw->cache_u, (size_t)nw->n * sizeof(double)) != 0) {
        int st = nw->fn(nw->user, u, N_VGetArrayPointer(fv), nw->jac);
        if (st != 0) return st == CANOPY_EINTEGRATE ? 1 : -1;
    }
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
    nw->jac = calloc(jsize, sizeof(double));
    nw->keep_jac = calloc(jsize, sizeof(double));
    nw->cache_u = calloc(2 * (size_t)n, sizeof(double));
    nw->keep_u = calloc(2 * (size_t)n, sizeof(double));
    if (!nw->jac || !nw->cache_u || !nw->keep_jac || !nw->keep_u) goto fail;
    nw->cache_f = nw->cache_u + n;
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
    free(nw->jac), free(nw->cache_u), free(nw->keep_jac), free(nw->keep_u);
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

/* The scaled norm of the residual at u, evaluated afresh (after a failed
   line search KINSOL reports the norm at its last trial point, not at the
   iterate it returns); -1 if the evaluation fails. */
static double residual_norm_at(newton *nw)
{
    const double *u = N_VGetArrayPointer(nw->u), *fs = N_VGetArrayPointer(nw->fscale);
    double *f = N_VGetArrayPointer(nw->b), s = 0.0;
    nw->cache_valid = 0;
    if (nw->fn(nw->user, u, f, nw->jac) != 0) return -1.0;
    memcpy(nw->cache_u, u, (size_t)nw->n * sizeof(double));
    memcpy(nw->cache_f, f, (size_t)nw->n * sizeof(double));
    nw->cache_valid = 1;
    for (int i = 0; i < nw->n; i++)
        s += f[i] * fs[i] * f[i] * fs[i];
    return sqrt(s);
}

int newton_solve(newton *nw, system_fn fn, void *user, double *u, const double *uscale,
                 const double *fscale, double ftol, double steptol, double stall, int max_iters,
                 int *iters, double *fnorm, char *err)
{
    int n = nw->n;
    /* the evaluation of newton_prime, if it was made at u, is the first */
    nw->cache_valid = nw->primed && memcmp(u, nw->cache_u, (size_t)n * sizeof(double)) == 0;
    nw->keep_valid = nw->keep_valid && nw->primed;
    nw->fn = fn, nw->user = user, nw->primed = 0, nw->last_fail = 0;
    double *uv = N_VGetArrayPointer(nw->u), *us = N_VGetArrayPointer(nw->uscale);
    double *fs = N_VGetArrayPointer(nw->fscale);
    for (int i = 0; i < n; i++) {
        uv[i] = u[i];
        us[i] = 1.0 / uscale[i];
        fs[i] = fscale ? 1.0 / fscale[i] : 1.0;
    }
    KINSetFuncNormTol(nw->kin, ftol);
    KINSetScaledStepTol(nw->kin, steptol);
    KINSetNumMaxIters(nw->kin, max_iters);
    int flag = KINSol(nw->kin, nw->u, KIN_LINESEARCH, nw->uscale, nw->fscale);
    nw->keep_valid = 0;
    long nni = 0;
    KINGetNumNonlinSolvIters(nw->kin, &nni);
    *iters = (int)nni;
    KINGetFuncNorm(nw->kin, fnorm);
    const double stall_ftol = fmax(100.0 * ftol, stall);
    /* a line search that finds no decrease where the residual is near the
       noise of the integrations (their adaptive steps make it rough on that
       scale) may have stopped at a root: judge the iterate, not the trial */
    if (flag == KIN_LINESEARCH_NONCONV) {
        double at_u = residual_norm_at(nw);
        if (at_u >= 0.0) *fnorm = at_u;
    }
    /* so may a line search whose trial shot failed, from an iterate already
       that small (random seed 45: 8.6e-8 near the ring, above ftol, after 5
       iterations from the small-load guess): the iterate evaluated again */
    int at_root = 0;
    if ((flag == KIN_SYSFUNC_FAIL || flag == KIN_REPTD_SYSFUNC_ERR) && *fnorm <= stall_ftol) {
        double at_u = residual_norm_at(nw);
        if (at_u >= 0.0) *fnorm = at_u, at_root = 1;
    }
    /* The residuals cannot fall below round-off amplified by the conditioning
       of shooting, which grows like 1e7 at small loads (formulation.md
       section 3): a step below steptol, or a line search that finds no
       decrease, at a residual that is small in absolute terms
       (solver.stall_ftol) is a converged solve. (A huge Jacobian also makes
       tiny steps far from the root, hence the bound; the result is checked
       once more against its end conditions, see settle in solver.c.) */
    if ((flag == KIN_STEP_LT_STPTOL || flag == KIN_LINESEARCH_NONCONV || at_root) &&
        *fnorm <= stall_ftol)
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
    if (!nw->cache_valid || memcmp(u, nw->cache_u, (size_t)nw->n * sizeof(double)) != 0)
        return NULL;
    return nw->jac;
}

int newton_jacobian_at(newton *nw, const double *u)
{
    if (newton_last_jacobian(nw, u)) return 0;
    /* the solve ended on a stalled line search: evaluate at u */
    if (nw->fn(nw->user, u, nw->cache_f, nw->jac) != 0) return -1;
    memcpy(nw->cache_u, u, (size_t)nw->n * sizeof(double));
    nw->cache_valid = 1;
    return 0;
}

int newton_prime(newton *nw, system_fn fn, void *user, const double *u, double *f)
{
    const size_t n = (size_t)nw->n;
    nw->fn = fn, nw->user = user, nw->cache_valid = nw->primed = 0;
    if (!nw->keep_fresh) nw->keep_valid = 0; /* only the evaluation just before is kept */
    nw->keep_fresh = 0;
    int st = fn(user, u, nw->cache_f, nw->jac);
    if (st != 0) return st;
    memcpy(nw->cache_u, u, n * sizeof(double));
    memcpy(f, nw->cache_f, n * sizeof(double));
    nw->cache_valid = nw->primed = 1;
    return 0;
}

void newton_keep(newton *nw)
{
    nw->keep_valid = 0;
    if (nw->cache_valid) swap_kept(nw), nw->keep_fresh = 1;
}

void newton_restore(newton *nw)
{
    if (nw->keep_valid) swap_kept(nw), nw->primed = 1;
}

void newton_forget(newton *nw)
{
    nw->cache_valid = nw->primed = nw->keep_valid = nw->keep_fresh = 0;
}

void newton_move_jacobian(newton *nw, const double *u)
{
    memcpy(nw->cache_u, u, (size_t)nw->n * sizeof(double));
    nw->primed = 0; /* the residuals are not those at u */
}

int newton_tangent(newton *nw, const double *u, int nrhs, const double *b, double *x)
{
    const size_t n = (size_t)nw->n;
    if (newton_jacobian_at(nw, u) != 0) return -1;
    load_jacobian(nw, nw->J);
    if (SUNLinSolSetup(nw->LS, nw->J) != 0) return -1;
    for (int k = 0; k < nrhs; k++) {
        memcpy(N_VGetArrayPointer(nw->b), b + k * n, n * sizeof(double));
        if (SUNLinSolSolve(nw->LS, nw->J, nw->x, nw->b, 0.0) != 0) return -1;
        memcpy(x + k * n, N_VGetArrayPointer(nw->x), n * sizeof(double));
    }
    return 0;
}
