/*
 * Single shooting from the skirt C to the top E, solved by KINSOL, and the
 * incremental loading around it (Section 3.1).
 *
 * Unknowns (lambda_theta0, p0). The start state follows from (17)-(21) and
 * (6): rb0 = r0 lambda_theta0, beta = asin(rb0 / L), phb0 = beta + pi/2,
 * F0 = P / (2 pi cos beta). The residuals are the ring condition (22),
 * lambda_theta(E) - 1, and the reaction (25) relative to the load,
 * R / P = 2 pi F_E sin(phb_E) / P (global equilibrium (24)). Their exact
 * Jacobian comes from the sensitivities integrated with the meridian.
 *
 * Continuation in P: a solve starts from the solver's previous solution with
 * the tangent predictor u + (du/dP) dP (du/dP = -J^-1 dF/dP, also from the
 * sensitivities) plus the curvature of the parabola through the solution
 * before; steps in log P are at most MAX_LOG_STEP, quartered after a failure
 * and doubled after a success.
 */
#include "canopy_impl.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Load from which a cold start is retried when the target itself fails:
   single shooting is best conditioned at moderate loads. */
#define ANCHOR_LOAD 1.0
/* Continuation: smallest and largest step in log P, most steps, and most
   Newton iterations of one step (a step that needs more is better halved). */
#define MIN_STEP 1e-4
#define MAX_LOG_STEP 1.0
#define MAX_STEPS 60
#define STEP_ITERATIONS 10
/* Sensitivity of single shooting (see sensitivity) above which multiple
   shooting takes over (solver.method = auto), and below which single
   shooting takes back. */
#define COND_MULTIPLE 1e5
/* Largest residual of the end conditions accepted in a result. */
#define RESULT_RESIDUAL 1e-5
#define COND_SINGLE 2e4
/* Growth int kappa ds of the multiple-shooting layout (ms_growth) above
   which the hand-back is not even tried: on parabolic_hole a growth of 39
   goes with a sensitivity of 2e4, 50 with 1e5. */
#define HANDBACK_GROWTH 50.0
/* Cold start: bracket of lambda_theta0 and the ring residual at which the
   bisection hands over to Newton. */
#define COLD_LT_MIN 0.5
#define COLD_FIRST_STEP 0.01
#define COLD_RESIDUAL 1e-2
/* Most Newton iterations of a cold start (it converges in 2-7 where it
   converges at all). */
#define COLD_ITERATIONS 15

int skirt_state(const canopy_solver *S, double P, double lt0, double *y0, double *dy0)
{
    double L = S->scene->L, rb0 = S->r0 * lt0;
    if (!(rb0 > 0.0) || !(rb0 < L)) return -1;
    double beta = asin(rb0 / L), cb = cos(beta);
    y0[Y_RB] = rb0;
    y0[Y_ZB] = 0.0;
    y0[Y_PHB] = beta + M_PI / 2.0;
    y0[Y_F] = P / (2.0 * M_PI * cb);
    if (dy0) {
        double dbeta = S->r0 / (L * cb);
        dy0[0] = S->r0;
        dy0[1] = dbeta;
        dy0[2] = P / (2.0 * M_PI) * sin(beta) / (cb * cb) * dbeta;
    }
    return 0;
}

/* One shot: residuals f (2) and, if jac, their Jacobian (column-major) with
   respect to (lambda_theta0, p0); dP receives d f / d P. */
static int shot(canopy_solver *S, double P, double lt0, double p0, double *f, double *jac,
                double *dP)
{
    double y0[NY], dy0[3], yE[NYS];
    if (skirt_state(S, P, lt0, y0, dy0) != 0)
        return set_error(S->shot_err, CANOPY_EINTEGRATE,
                         "lambda_theta0 = %.6g puts the skirt outside the cords (rbar0 >= L)", lt0);
    int st =
        meridian_segment(S->mer, p0, 0.0, S->geo.S, y0, yE, 1, NULL, 0, NULL, NULL, S->shot_err);
    if (st != CANOPY_SUCCESS) return st;
    double rE = S->geo.rE, rb = yE[Y_RB], phb = yE[Y_PHB], F = yE[Y_F];
    double k = 2.0 * M_PI / P, sn = sin(phb), cs = cos(phb);
    f[0] = rb / rE - 1.0;
    f[1] = k * F * sn;
    if (!jac) return CANOPY_SUCCESS;
    const double *Phi = yE + Y_PHI, *psi = yE + Y_PSI;
    double d_lt[3], d_P[3];
    for (int i = 0; i < 3; i++) {
        d_lt[i] = Phi[3 * i] * dy0[0] + Phi[3 * i + 1] * dy0[1] + Phi[3 * i + 2] * dy0[2];
        d_P[i] = Phi[3 * i + 2] * y0[Y_F] / P;
    }
    jac[0] = d_lt[0] / rE;
    jac[1] = k * (d_lt[2] * sn + F * cs * d_lt[1]);
    jac[2] = psi[0] / rE;
    jac[3] = k * (psi[2] * sn + F * cs * psi[1]);
    if (dP) {
        dP[0] = d_P[0] / rE;
        dP[1] = k * (d_P[2] * sn + F * cs * d_P[1]) - f[1] / P;
    }
    return CANOPY_SUCCESS;
}

/* Residual tolerance of the shooting equations: a tenth of the integration
   tolerance, below which the residuals are integration noise (a tighter
   tolerance costs one more Newton iteration per load and changes nothing
   beyond rtol). Below about 1e-11 the residuals are round-off amplified by
   the conditioning of shooting (formulation.md section 3), so no Newton
   iteration could reach less. */
double newton_ftol(const canopy_solver *S)
{
    return fmax(1e-1 * S->set.rtol, 1e-11);
}

/* Relative change of the unknowns below which Newton has converged. */
double newton_steptol(const canopy_solver *S)
{
    return 1e-2 * S->set.rtol;
}

/* The independent route: shooting from the ring down to the skirt. At E,
   rb = r_E (22) and, since R = 2 pi F_E sin(phb_E) = 0 with F_E > 0,
   phb_E = 0; the unknowns are (F_E, p0). At C the cords must be tangent,
   (17)-(18): rb0 + L cos(phb0) = 0, and carry the load, (6) with I = 0:
   2 pi F0 sin(phb0) / P - 1 = 0. */
void cord_residuals(const canopy_solver *S, double P, const double *yC, const double *dy, int ncol,
                    double *f, double *jac)
{
    double L = S->scene->L, rb = yC[Y_RB], phb = yC[Y_PHB], F = yC[Y_F], k = 2.0 * M_PI / P;
    f[0] = (rb + L * cos(phb)) / L;
    f[1] = k * F * sin(phb) - 1.0;
    for (int j = 0; jac && j < ncol; j++) {
        const double *d = dy + 3 * j; /* d(rb, phb, F) */
        jac[2 * j] = (d[0] - L * sin(phb) * d[1]) / L;
        jac[2 * j + 1] = k * (d[2] * sin(phb) + F * cos(phb) * d[1]);
    }
}

static int shot_down(canopy_solver *S, double P, double FE, double p0, double *f, double *jac,
                     double *yC)
{
    double yE[NY] = {S->geo.rE, 0.0, 0.0, FE}, y[NYS];
    int st =
        meridian_segment(S->mer, p0, S->geo.S, 0.0, yE, y, 1, NULL, 0, NULL, NULL, S->shot_err);
    if (st != CANOPY_SUCCESS) return st;
    if (yC) memcpy(yC, y, NY * sizeof *y);
    const double *Phi = y + Y_PHI, *psi = y + Y_PSI;
    /* d(rb, phb, F)(C) / dF_E and / dp0 */
    const double dy[6] = {Phi[2], Phi[5], Phi[8], psi[0], psi[1], psi[2]};
    cord_residuals(S, P, y, dy, 2, f, jac);
    return CANOPY_SUCCESS;
}

static int system_down(void *user, const double *u, double *f, double *jac)
{
    canopy_solver *S = user;
    return shot_down(S, S->cur_P, u[0], u[1], f, jac, NULL);
}

/* Re-solves the held solution by ring-down shooting, started from F_E and p0
   of the skirt-up solution, and replaces (lambda_theta0, p0) with its root. */
static int refine_ring_down(canopy_solver *S)
{
    double y0[NY], yE[NYS], yC[NY], f[2], fnorm;
    int iters;
    skirt_state(S, S->P, S->u[0], y0, NULL);
    int st = meridian_segment(S->mer, S->u[1], 0.0, S->geo.S, y0, yE, 0, NULL, 0, NULL, NULL,
                              S->shot_err);
    if (st != CANOPY_SUCCESS) return set_error(S->errmsg, st, "%s", S->shot_err);
    double u[2] = {yE[Y_F], S->u[1]}, scale[2] = {yE[Y_F], S->u[1]};
    S->cur_P = S->P;
    st = newton_solve(S->nw2, system_down, S, u, scale, NULL, newton_ftol(S), newton_steptol(S),
                      S->set.max_iterations, &iters, &fnorm, S->errmsg);
    S->newton_iterations += iters;
    if (st == CANOPY_SUCCESS) st = shot_down(S, S->P, u[0], u[1], f, NULL, yC);
    if (st != CANOPY_SUCCESS) return st;
    S->u[0] = yC[Y_RB] / S->r0;
    S->u[1] = u[1];
    S->FE = u[0];
    return CANOPY_SUCCESS;
}

static int system_full(void *user, const double *u, double *f, double *jac)
{
    canopy_solver *S = user;
    return shot(S, S->cur_P, u[0], u[1], f, jac, S->cache_dP);
}

static int system_reaction(void *user, const double *u, double *f, double *jac)
{
    canopy_solver *S = user;
    double f2[2], j2[4];
    int st = shot(S, S->cur_P, u[0], S->cur_p, f2, jac ? j2 : NULL, NULL);
    if (st != CANOPY_SUCCESS) return st;
    f[0] = f2[0];
    if (jac) jac[0] = j2[0];
    return CANOPY_SUCCESS;
}

/* Typical magnitudes of the unknowns at load P: the small-load limit of
   formulation.md section 4, identity 4. */
double pressure_scale(const canopy_solver *S, double P)
{
    double r0 = S->r0, rE = S->geo.rE;
    return P / (M_PI * (r0 * r0 - rE * rE) * S->fmean);
}

/* The largest sensitivity of the residuals to a relative change of an
   unknown, |dF_i/du_j| |u_j| (J column-major): the measure of how badly
   single shooting is conditioned. */
static double sensitivity(const double *J, double p)
{
    return fmax(fmax(fabs(J[0]), fabs(J[1])), p * fmax(fabs(J[2]), fabs(J[3])));
}

/* The conditioning and the tangent du/dP = -J^-1 dF/dP of single shooting
   at a root with pressure p0. */
static void set_tangent(canopy_solver *S, const double *J, const double *dP, double p0)
{
    double det = J[0] * J[3] - J[2] * J[1];
    S->cond = sensitivity(J, p0);
    S->dudP[0] = det != 0.0 ? -(J[3] * dP[0] - J[2] * dP[1]) / det : 0.0;
    S->dudP[1] = det != 0.0 ? -(-J[1] * dP[0] + J[0] * dP[1]) / det : 0.0;
}

/* Newton at load P from guess u; on success stores the solution and its
   tangent in the solver. */
static int solve_at(canopy_solver *S, double P, double *u, int max_iters)
{
    double scale[2] = {1.0, pressure_scale(S, P)}, fnorm;
    int iters = 0;
    S->cur_P = P;
    int st = newton_solve(S->nw2, system_full, S, u, scale, NULL, newton_ftol(S), newton_steptol(S),
                          max_iters, &iters, &fnorm, S->errmsg);
    S->newton_iterations += iters;
    if (st != CANOPY_SUCCESS) {
        if (S->shot_err[0])
            snprintf(S->errmsg + strlen(S->errmsg), ERRMSG_LEN - strlen(S->errmsg),
                     "; last failed shot: %s", S->shot_err);
        return st;
    }
    /* tangent du/dP = -J^-1 dF/dP, from the last evaluation if it was at the
       root, else from a fresh shot */
    double f[2], Jf[4], *dP = S->cache_dP;
    const double *J = newton_last_jacobian(S->nw2, u);
    if (!J) {
        st = shot(S, P, u[0], u[1], f, Jf, dP);
        if (st != CANOPY_SUCCESS) return set_error(S->errmsg, st, "%s", S->shot_err);
        J = Jf;
    }
    set_tangent(S, J, dP, u[1]);
    hold_solution(S, P, u);
    return CANOPY_SUCCESS;
}

void hold_solution(canopy_solver *S, double P, const double *u)
{
    if (S->have_solution && P != S->P) {
        S->P_prev = S->P;
        S->u_prev[0] = S->u[0], S->u_prev[1] = S->u[1];
    }
    S->have_solution = 1;
    S->P = P;
    S->u[0] = u[0], S->u[1] = u[1];
}

void drop_solution(canopy_solver *S)
{
    S->have_solution = S->ms_active = 0;
    S->P_prev = 0.0;
}

/* The pressure that makes the reaction vanish for a meridian that meets the
   ring with lambda_theta(E) = 1: exact for uniform pressure (formulation.md
   section 4, identity 1), a first guess otherwise. */
static double ring_pressure(const canopy_solver *S, double P, double lt0)
{
    double rb0 = S->r0 * lt0, rE = S->geo.rE;
    return P / (M_PI * (rb0 * rb0 - rE * rE) * S->fmean);
}

/* The mean of the pressure shape f weighted by the projected area of the
   undeformed meridian, int f d(r^2) / (r0^2 - rE^2): with it ring_pressure
   is the small-strain limit of the load balance for any pressure table. */
static double mean_pressure_shape(const canopy_solver *S)
{
    if (S->pr.dist == PRES_UNIFORM) return 1.0;
    const int n = 2000;
    double acc = 0.0, rprev = S->r0;
    for (int i = 1; i <= n; i++) {
        double r;
        geometry_eval(&S->geo, geometry_t_at(&S->geo, S->geo.S * i / n), NULL, &r, NULL, NULL, NULL,
                      NULL);
        acc += pressure_shape(&S->pr, (i - 0.5) / n) * (rprev * rprev - r * r);
        rprev = r;
    }
    return acc / (S->r0 * S->r0 - S->geo.rE * S->geo.rE);
}

/* Ring residual lambda_theta(E) - 1 at pressure p0, or along the curve
   p0 = ring_pressure(lt0) when p0 is 0. Single shooting is so sensitive
   (formulation.md section 3) that most trajectories cross the axis or flare
   out; crossing the axis counts as lambda_theta(E) = 0, which keeps the
   residual increasing in lt0 (the monotonicity of Section 3.2) and makes
   bisection safe. */
static double ring_residual(canopy_solver *S, double P, double p0, double lt0)
{
    double y0[NY], yE[NY];
    if (skirt_state(S, P, lt0, y0, NULL) != 0) return -1.0;
    /* without sensitivities: only the sign and size of the residual count */
    int st = meridian_segment(S->mer, p0 > 0.0 ? p0 : ring_pressure(S, P, lt0), 0.0, S->geo.S, y0,
                              yE, 0, NULL, 0, NULL, NULL, S->shot_err);
    return st == CANOPY_SUCCESS ? yE[Y_RB] / S->geo.rE - 1.0 : -1.0;
}

/* A starting lambda_theta0 for Newton: an expanding search from 1 for a sign
   change of the ring residual, then Illinois or bisection steps until it is
   small. The search expands slowly because beyond the band of the root
   trajectories fail in ways that break the monotonicity. *slope (may be
   NULL) receives d residual / d log lambda_theta0 across the final bracket. */
static int bracket_lt0(canopy_solver *S, double P, double p0, double *lt0, double *slope)
{
    double lt_max = (1.0 - 1e-9) * S->scene->L / S->r0;
    double lo = 1.0, flo = ring_residual(S, P, p0, lo), hi = lo, fhi = flo, d = COLD_FIRST_STEP;
    while (!(flo < 0.0 && fhi > 0.0)) {
        double x = (flo < 0.0 ? hi + d : lo - d);
        if (x >= lt_max || x <= COLD_LT_MIN)
            return set_error(S->errmsg, CANOPY_ENOCONV,
                             "no start: the ring residual keeps its sign for lambda_theta0 in "
                             "[%g, %g]",
                             fmin(lo, x), fmax(hi, x));
        double fx = ring_residual(S, P, p0, x);
        if (flo < 0.0)
            lo = hi, flo = fhi, hi = x, fhi = fx;
        else
            hi = lo, fhi = flo, lo = x, flo = fx;
        d *= 2.0;
    }
    /* Illinois steps while both ends are genuine trajectories (a failed one
       counts as -1, see ring_residual), else bisection */
    double mid = lo, wlo = 1.0, whi = 1.0;
    int side = 0;
    for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; it++) {
        mid = flo > -1.0 ? (lo * whi * fhi - hi * wlo * flo) / (whi * fhi - wlo * flo)
                         : 0.5 * (lo + hi);
        if (!(mid > lo && mid < hi)) mid = 0.5 * (lo + hi);
        double fm = ring_residual(S, P, p0, mid);
        if (fabs(fm) < COLD_RESIDUAL) break;
        /* the end that stays twice in a row gets half the weight */
        if (fm < 0.0) {
            lo = mid, flo = fm, wlo = 1.0;
            if (side < 0) whi *= 0.5;
            side = -1;
        } else {
            hi = mid, fhi = fm, whi = 1.0;
            if (side > 0) wlo *= 0.5;
            side = 1;
        }
    }
    *lt0 = mid;
    if (slope) *slope = (fhi - flo) / (hi - lo) * mid;
    return CANOPY_SUCCESS;
}

/* A cold start: a bracketed lambda_theta0 on the curve of zero reaction,
   then Newton on both unknowns. */
static int solve_cold(canopy_solver *S, double P)
{
    double u[2];
    double slope;
    int st = bracket_lt0(S, P, 0.0, &u[0], &slope);
    if (st != CANOPY_SUCCESS) return st;
    /* neighbouring doubles of lambda_theta0 change the ring residual by
       slope * DBL_EPSILON: above the stall tolerance no Newton iteration
       can converge, and the cold start goes by continuation at once */
    if (slope * DBL_EPSILON > STALL_FTOL)
        return set_error(S->errmsg, CANOPY_ENOCONV,
                         "single shooting cannot resolve the ring condition at P = %g (d "
                         "residual / d log lambda_theta0 = %.2g)%s%s",
                         P, slope, S->shot_err[0] ? "; last failed shot: " : "", S->shot_err);
    u[1] = ring_pressure(S, P, u[0]);
    int iters = S->set.max_iterations < COLD_ITERATIONS ? S->set.max_iterations : COLD_ITERATIONS;
    return solve_at(S, P, u, iters);
}

/* One continuation step to load Pn from the held solution, by multiple
   shooting when it is active, else by single shooting with the tangent
   predictor. */
static int step_to(canopy_solver *S, double Pn)
{
    int iters = S->set.max_iterations < STEP_ITERATIONS ? S->set.max_iterations : STEP_ITERATIONS;
    if (S->ms_active) return ms_solve_at(S, Pn, iters);
    /* the tangent, with the curvature of the parabola through the previous
       solution when that is no further away than twice the step */
    double h = Pn - S->P, d = S->P_prev - S->P, u[2];
    int curved = S->P_prev > 0.0 && fabs(h) <= 2.0 * fabs(d);
    for (int i = 0; i < 2; i++) {
        double c = curved ? (S->u_prev[i] - S->u[i] - S->dudP[i] * d) / (d * d) : 0.0;
        u[i] = S->u[i] + (S->dudP[i] + c * h) * h;
    }
    return solve_at(S, Pn, u, iters);
}

/* With solver.method = auto, multiple shooting takes over where single
   shooting is too ill-conditioned to converge reliably, and (if hand_back)
   hands back where it is well conditioned again: the check costs one shot,
   tried only when the growth of the layout is small. */
static int choose_method(canopy_solver *S, int hand_back)
{
    if (S->apex) return ms_adapt(S); /* always multiple shooting from the apex */
    if (S->set.method == METHOD_SINGLE) return CANOPY_SUCCESS;
    if (S->set.method == METHOD_MULTIPLE) return S->ms_active ? ms_adapt(S) : ms_start(S);
    if (!S->ms_active) return S->cond > COND_MULTIPLE ? ms_start(S) : CANOPY_SUCCESS;
    if (!hand_back) return ms_adapt(S);
    double f[2], J[4], dP[2];
    /* hand back only if single shooting reproduces the solution (its end
       residual is accepted in a result) */
    double worst;
    if (ms_growth(S, &worst) < HANDBACK_GROWTH &&
        shot(S, S->P, S->u[0], S->u[1], f, J, dP) == CANOPY_SUCCESS &&
        sensitivity(J, S->u[1]) < COND_SINGLE && fmax(fabs(f[0]), fabs(f[1])) < RESULT_RESIDUAL) {
        set_tangent(S, J, dP, S->u[1]);
        S->ms_active = 0;
        return CANOPY_SUCCESS;
    }
    return ms_adapt(S);
}

/* Continuation from the held solution to P, stepping in log P: the step
   doubles after a success and shrinks fourfold after a failure. A failed
   single-shooting step is retried at once by multiple shooting (unless
   solver.method = single), which then keeps the rest of the way; so does
   multiple shooting towards smaller loads, where the conditioning of single
   shooting only gets worse. */
static int continue_to(canopy_solver *S, double P)
{
    double x = log(S->P), xt = log(P), h = fmax(fmin(xt - x, MAX_LOG_STEP), -MAX_LOG_STEP);
    int hand_back = xt > x;
    S->long_continuation = fabs(xt - x) > MAX_LOG_STEP;
    int st = choose_method(S, hand_back);
    for (int n = 0; st == CANOPY_SUCCESS && n < MAX_STEPS && x != xt; n++) {
        double xn = fabs(xt - x) <= fabs(h) ? xt : x + h, Pn = xn == xt ? P : exp(xn);
        int s1 = step_to(S, Pn);
        if (s1 != CANOPY_SUCCESS && !S->ms_active && S->set.method != METHOD_SINGLE) {
            st = ms_start(S);
            if (st != CANOPY_SUCCESS) break;
            s1 = step_to(S, Pn);
            hand_back = 0;
        }
        if (s1 == CANOPY_SUCCESS) {
            x = xn;
            h = fmax(fmin(2.0 * h, MAX_LOG_STEP), -MAX_LOG_STEP);
            st = choose_method(S, hand_back);
        } else {
            h *= 0.25;
            if (fabs(h) < MIN_STEP) {
                char msg[ERRMSG_LEN];
                snprintf(msg, sizeof msg, "%s", S->errmsg);
                return set_error(S->errmsg, s1,
                                 "continuation to P = %g stalled at P = %.6g (%s shooting, "
                                 "last step %.2g in log P): %s",
                                 P, exp(x), S->ms_active ? "multiple" : "single", 4.0 * h, msg);
            }
        }
    }
    if (st != CANOPY_SUCCESS) return st;
    if (x == xt) {
        /* the denser layout of a long way is more than the next loads need */
        if (!S->long_continuation || !S->ms_active) return CANOPY_SUCCESS;
        S->long_continuation = 0;
        return ms_refit(S);
    }
    return set_error(S->errmsg, CANOPY_ENOCONV,
                     "continuation did not reach P = %g in %d steps (last load reached %.6g)", P,
                     MAX_STEPS, exp(x));
}

static double cpu_now(void)
{
    return (double)clock() / CLOCKS_PER_SEC;
}

/* Brings the held solution to load P: by continuation from the held one,
   else by a cold start at P, else by a cold start at ANCHOR_LOAD and
   continuation (cold = 1 skips straight to the anchor). */
static int reach(canopy_solver *S, double P, int anchor)
{
    if (S->have_solution && !anchor) return continue_to(S, P);
    if (S->apex) {
        int st = anchor ? CANOPY_ENOCONV : apex_cold(S, P);
        if (st != CANOPY_SUCCESS && P != ANCHOR_LOAD) {
            drop_solution(S);
            st = apex_cold(S, ANCHOR_LOAD);
            if (st == CANOPY_SUCCESS) st = continue_to(S, P);
        }
        return st;
    }
    int st = anchor ? CANOPY_ENOCONV : solve_cold(S, P);
    if (st == CANOPY_SUCCESS && S->set.method == METHOD_MULTIPLE) {
        /* the cold start was single shooting: solve by the method asked for */
        st = ms_start(S);
        if (st == CANOPY_SUCCESS) st = ms_solve_at(S, P, S->set.max_iterations);
        return st;
    }
    if (st != CANOPY_SUCCESS && P != ANCHOR_LOAD) {
        drop_solution(S);
        st = solve_cold(S, ANCHOR_LOAD);
        S->long_continuation = fabs(log(P / ANCHOR_LOAD)) > MAX_LOG_STEP;
        /* single shooting failed at P: below the anchor it would only fail
           again on the way down */
        if (st == CANOPY_SUCCESS && P < ANCHOR_LOAD && S->set.method == METHOD_AUTO)
            st = ms_start(S);
        if (st == CANOPY_SUCCESS) st = continue_to(S, P);
    }
    return st;
}

/* The held solution at P, post-processed into res and checked: the end
   conditions of its profile must hold (RESULT_RESIDUAL). */
static int settle(canopy_solver *S, canopy_result *res)
{
    if (S->set.direction == SHOOT_RING && !S->apex) {
        int st = refine_ring_down(S);
        if (st != CANOPY_SUCCESS) return st;
    }
    memset(res, 0, sizeof *res);
    int st = solution_results(S, res);
    if (st == CANOPY_SUCCESS && !(res->residual_norm <= RESULT_RESIDUAL))
        st = set_error(S->errmsg, CANOPY_ENOCONV,
                       "the converged unknowns leave a residual of %.3g at the end of the "
                       "meridian",
                       res->residual_norm);
    return st;
}

int canopy_solve(canopy_solver *S, double P, canopy_result *res)
{
    if (!(P > 0.0) || !isfinite(P))
        return set_error(S->errmsg, CANOPY_EINVAL, "load P = %g must be positive and finite", P);
    if (S->set.method == METHOD_MARCH) return march_solve(S, P, res);
    double t0 = cpu_now();
    meridian_reset_stats(S->mer);
    S->newton_iterations = 0;
    S->long_continuation = 0;
    S->errmsg[0] = S->shot_err[0] = 0;
    int st = reach(S, P, 0);
    if (st == CANOPY_SUCCESS) st = settle(S, res);
    /* a single-shooting solve at the edge of its conditioning can converge
       to unknowns whose profile misses the end conditions: redo it by
       multiple shooting, from the held solution or from the anchor load */
    if (st == CANOPY_ENOCONV && S->have_solution && !S->ms_active && !S->apex &&
        S->set.method != METHOD_SINGLE) {
        st = ms_start(S);
        if (st == CANOPY_SUCCESS) st = ms_solve_at(S, P, S->set.max_iterations);
        if (st == CANOPY_SUCCESS) st = settle(S, res);
        if (st != CANOPY_SUCCESS) {
            st = reach(S, P, 1);
            if (st == CANOPY_SUCCESS) st = settle(S, res);
        }
    }
    if (st != CANOPY_SUCCESS) {
        char msg[ERRMSG_LEN];
        snprintf(msg, sizeof msg, "%s", S->errmsg);
        drop_solution(S);
        return set_error(S->errmsg, st, "no solution at P = %g: %s", P, msg);
    }
    meridian_stats(S->mer, &res->rhs_evaluations, &res->ode_steps, &res->shots);
    res->newton_iterations = S->newton_iterations;
    res->cpu_seconds = cpu_now() - t0;
    return CANOPY_SUCCESS;
}

void canopy_solver_reset(canopy_solver *S)
{
    drop_solution(S);
    march_free(S);
}

int canopy_sweep(canopy_solver *S, const double *loads, size_t n, canopy_result *res, int *status,
                 canopy_progress_fn progress, void *user)
{
    int first = CANOPY_SUCCESS;
    for (size_t i = 0; i < n; i++) {
        canopy_result r;
        int st = canopy_solve(S, loads[i], &r);
        if (st != CANOPY_SUCCESS) {
            memset(&r, 0, sizeof r);
            r.load = loads[i];
            if (first == CANOPY_SUCCESS) first = st;
        }
        if (res) res[i] = r;
        if (status) status[i] = st;
        if (progress && progress(i, n, loads[i], st, &r, user)) break;
    }
    return first;
}

int canopy_reaction(canopy_solver *S, double P, double p_trial, double *lambda_theta0,
                    double *reaction)
{
    if (!(P > 0.0) || !isfinite(P) || !(p_trial > 0.0) || !isfinite(p_trial))
        return set_error(S->errmsg, CANOPY_EINVAL,
                         "load P = %g and trial pressure %g must be positive and finite", P,
                         p_trial);
    S->errmsg[0] = S->shot_err[0] = 0;
    S->cur_P = P;
    S->cur_p = p_trial;
    double u, scale = 1.0, fnorm, f[2];
    int iters;
    int st = bracket_lt0(S, P, p_trial, &u, NULL);
    if (st == CANOPY_SUCCESS)
        st = newton_solve(S->nw1, system_reaction, S, &u, &scale, NULL, newton_ftol(S),
                          newton_steptol(S), S->set.max_iterations, &iters, &fnorm, S->errmsg);
    if (st == CANOPY_SUCCESS) st = shot(S, P, u, p_trial, f, NULL, NULL);
    if (st != CANOPY_SUCCESS) {
        char msg[ERRMSG_LEN];
        snprintf(msg, sizeof msg, "%s", S->errmsg[0] ? S->errmsg : S->shot_err);
        return set_error(S->errmsg, st, "no lambda_theta0 at P = %g, trial pressure %g: %s", P,
                         p_trial, msg);
    }
    *lambda_theta0 = u;
    *reaction = f[1] * P;
    return CANOPY_SUCCESS;
}

canopy_solver *canopy_solver_alloc(canopy_scene *scene)
{
    if (canopy_scene_validate(scene) != CANOPY_SUCCESS) return NULL;
    canopy_solver *S = calloc(1, sizeof *S);
    if (!S || !(S->scene = canopy_scene_clone(scene))) {
        free(S);
        set_error(scene->errmsg, CANOPY_ENOMEM, "out of memory");
        return NULL;
    }
    S->set = scene->solver;
    int st = geometry_init(&S->geo, scene, scene->errmsg);
    if (st != CANOPY_SUCCESS) goto fail;
    geometry_eval(&S->geo, S->geo.t0, NULL, &S->r0, NULL, NULL, NULL, NULL);
    S->apex = S->geo.rE == 0.0;
    if (S->apex && S->set.method != METHOD_MARCH) {
        /* the equibiaxial apex needs a smooth pole and an isotropic law */
        const char *why = NULL;
        if (scene->shape_type != SHAPE_ELLIPSE)
            why = "[shape] r(Z) = 0: a canopy without a hole needs type = ellipse with height = "
                  "z0 + c (a smooth apex)";
        else if (!isnan(scene->Es_h) &&
                 (scene->Es_h != scene->Etheta_h || scene->nu_s != scene->nu_theta))
            why = "[material] an orthotropic canopy without a hole is not supported (the apex "
                  "stress is singular)";
        if (why) {
            set_error(scene->errmsg, CANOPY_EUNSUPPORTED, "%s", why);
            goto fail;
        }
    }
    material_init(&S->mat, scene);
    if (pressure_init(&S->pr, scene, scene->errmsg) != CANOPY_SUCCESS) goto fail;
    S->fmean = mean_pressure_shape(S);
    if (!(S->mer = meridian_alloc(&S->geo, &S->mat, &S->pr, &S->set, scene->errmsg))) goto fail;
    if (!(S->nw2 = newton_alloc(2, -1, -1, scene->errmsg))) goto fail;
    if (!(S->nw1 = newton_alloc(1, -1, -1, scene->errmsg))) goto fail;
    return S;
fail:
    canopy_solver_free(S);
    return NULL;
}

void canopy_solver_free(canopy_solver *S)
{
    if (!S) return;
    newton_free(S->nw1);
    newton_free(S->nw2);
    ms_free(&S->ms);
    march_free(S);
    meridian_free(S->mer);
    pressure_free(&S->pr);
    geometry_free(&S->geo);
    canopy_scene_free(S->scene);
    free(S);
}

const char *canopy_solver_errmsg(const canopy_solver *S)
{
    return S ? S->errmsg : "";
}
