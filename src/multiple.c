/*
 * Multiple shooting for the loads where single shooting is hopelessly
 * ill-conditioned (formulation.md section 3): at small P the upper taut zone
 * carries a tiny N_s, and the linearised meridian equations grow like
 * exp(int kappa ds) with kappa ~ sqrt(E h / (r N_s)) = sqrt(E h / F).
 *
 * Nodes s_0 = 0 < s_1 < ... < s_n = S split the meridian so that no segment
 * grows by more than exp(BUDGET). The unknowns are (lambda_theta0, p) at C,
 * as in single shooting, and (rb, phb, F, p) at each interior node: p is a
 * state with dp/ds = 0, so that every residual couples two neighbouring
 * blocks only and the Jacobian is banded (mu = ml = 5). The residuals are the
 * continuity of (rb, phb, F, p) at the interior nodes and the ring
 * conditions (22), (24) at E. Each segment is integrated from its node state
 * by the same CVODE integrator, and its sensitivities give its block of the
 * Jacobian directly.
 */
#include "canopy_impl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MU 5
#define ML 5
/* Growth exponent int kappa ds allowed per segment, and the limits of the
   automatic node count. Growth e^8 (about 3000) per segment is the
   conditioning single shooting has at P = 1. Every segment restarts the
   Adams method at order 1, so fewer segments cost less: on parabolic_hole a
   warm step near P = 0.002 takes 7000 CVODE steps with a budget of 8 against
   12400 with 4 and 23300 with 2, at the same 2 Newton iterations, and the
   error in p of a log sweep 0.001 ... 5 stays below 8e-8 (3e-8 with 4);
   with 10, Newton needs more iterations. */
#define BUDGET 8.0
/* The budget of a long continuation (a cold start far from the anchor load),
   whose steps of a factor e in P converge more reliably on more segments:
   the cold solve at P = 0.001 takes 0.14 s with 4, 0.36 s with 8. */
#define BUDGET_LONG 4.0
#define MIN_SEGMENTS 4
#define MAX_SEGMENTS 4000
/* Longest step in log P over which the prediction extrapolates (longer
   steps of the continuation start from the held solution itself, from
   which Newton converges more reliably: measured on parabolic_hole). */
#define PREDICT_STEP 0.5
/* Points at which the held solution is sampled to place nodes. */
#define PLACE_POINTS 2001

static int nunknowns(int nseg)
{
    return 2 + 4 * (nseg - 1);
}

/* Offset of the block of interior node k (1 <= k < nseg) in u. */
static int block(int k)
{
    return 2 + 4 * (k - 1);
}

/* Start state of segment k, its pressure, and for k = 0 the derivatives of
   the start state (rb, phb, F) with respect to the two unknowns of block 0;
   zbar starts at zb (it enters no equation). Returns -1 when block 0 admits
   no start state (skirt outside the cords, no apex stress). */
static int segment_start(const canopy_solver *S, const double *u, int k, double P, double zb,
                         double *y0, double d0[2][3], double *p)
{
    if (k == 0) {
        *p = u[1];
        if (S->ms.apex) return apex_state(S, u[0], u[1], S->ms.s[0], y0, d0[0], d0[1]);
        memset(d0[1], 0, sizeof d0[1]);
        return skirt_state(S, P, u[0], y0, d0[0]);
    }
    const double *b = u + block(k);
    y0[Y_RB] = b[0], y0[Y_ZB] = zb, y0[Y_PHB] = b[1], y0[Y_F] = b[2];
    *p = b[3];
    return 0;
}

static int system_ms(void *user, const double *u, double *f, double *jac)
{
    canopy_solver *S = user;
    multishoot *ms = &S->ms;
    const int n = ms->nseg, N = nunknowns(n);
    const double P = S->cur_P, rE = S->geo.rE;
    double y0[NY], d0[2][3], y[NYS], p;
    if (jac) memset(jac, 0, (size_t)N * (MU + ML + 1) * sizeof *jac);
    for (int k = 0; k < n; k++) {
        if (segment_start(S, u, k, P, 0.0, y0, d0, &p) != 0)
            return set_error(S->shot_err, CANOPY_EINTEGRATE, "no start state for %s = %.6g",
                             ms->apex ? "lambda_a" : "lambda_theta0", u[0]);
        int st = meridian_segment(S->mer, p, ms->s[k], ms->s[k + 1], y0, y, 1, NULL, 0, NULL, NULL,
                                  S->shot_err);
        if (st != CANOPY_SUCCESS) return st;
        const double *Phi = y + Y_PHI, *psi = y + Y_PSI;
        const double e[3] = {y[Y_RB], y[Y_PHB], y[Y_F]};
        /* d e / d (this segment's start unknowns) */
        int c0 = k == 0 ? 0 : block(k), nc = k == 0 ? 2 : 4;
        double de[3][4];
        for (int i = 0; i < 3; i++) {
            const double *row = Phi + 3 * i;
            if (k == 0) {
                for (int j = 0; j < 2; j++)
                    de[i][j] = row[0] * d0[j][0] + row[1] * d0[j][1] + row[2] * d0[j][2];
                de[i][1] += psi[i];
            } else {
                de[i][0] = row[0], de[i][1] = row[1], de[i][2] = row[2], de[i][3] = psi[i];
            }
        }
        /* d e / d P: only the skirt state depends on P, through F0 (6) */
        double dPe[3] = {0.0, 0.0, 0.0};
        for (int i = 0; k == 0 && !ms->apex && i < 3; i++)
            dPe[i] = Phi[3 * i + 2] * y0[Y_F] / P;
        int pcol = k == 0 ? 1 : c0 + 3; /* column of this segment's p */
        if (k < n - 1) {
            int r = 4 * k, nb = block(k + 1);
            for (int i = 0; i < 3; i++)
                f[r + i] = e[i] - u[nb + i];
            f[r + 3] = p - u[nb + 3];
            if (!jac) continue;
            for (int i = 0; i < 4; i++)
                ms->dfdP[r + i] = i < 3 ? dPe[i] : 0.0;
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < nc; j++)
                    BAND_AT(jac, MU, ML, r + i, c0 + j) = de[i][j];
            BAND_AT(jac, MU, ML, r + 3, pcol) = 1.0;
            for (int i = 0; i < 4; i++)
                BAND_AT(jac, MU, ML, r + i, nb + i) = -1.0;
            continue;
        }
        /* the end conditions: at C for the apex (cord_residuals), else at
           the ring as in single shooting */
        ms->F_end = y[Y_F];
        int r = 4 * (n - 1);
        double J[2 * 4];
        const double *cols = &de[0][0];
        double dcol[4][3];
        for (int j = 0; j < nc; j++)
            for (int i = 0; i < 3; i++)
                dcol[j][i] = cols[4 * i + j];
        if (ms->apex) {
            cord_residuals(S, P, y, &dcol[0][0], nc, f + r, jac ? J : NULL);
            if (jac) ms->dfdP[r] = 0.0, ms->dfdP[r + 1] = -(f[r + 1] + 1.0) / P;
        } else {
            double kk = 2.0 * M_PI / P, sn = sin(e[1]), cs = cos(e[1]);
            f[r] = e[0] / rE - 1.0;
            f[r + 1] = kk * e[2] * sn;
            for (int j = 0; j < nc; j++) {
                J[2 * j] = dcol[j][0] / rE;
                J[2 * j + 1] = kk * (dcol[j][2] * sn + e[2] * cs * dcol[j][1]);
            }
            if (jac) {
                ms->dfdP[r] = dPe[0] / rE;
                ms->dfdP[r + 1] = kk * (dPe[2] * sn + e[2] * cs * dPe[1]) - f[r + 1] / P;
            }
        }
        if (!jac) continue;
        for (int j = 0; j < nc; j++) {
            BAND_AT(jac, MU, ML, r, c0 + j) = J[2 * j];
            BAND_AT(jac, MU, ML, r + 1, c0 + j) = J[2 * j + 1];
        }
    }
    return CANOPY_SUCCESS;
}

/* ---- node placement ---------------------------------------------------------- */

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

/* Small-strain stiffness that sets the growth rate kappa = sqrt(E / F). */
static double stiffness(const material *m)
{
    return m->law.modulus;
}

static double budget(const canopy_solver *S)
{
    return S->long_continuation ? BUDGET_LONG : BUDGET;
}

/* The automatic segment count for a total growth int kappa ds. */
static int segments_for(const canopy_solver *S, double total)
{
    int n = (int)ceil(total / budget(S));
    return n < MIN_SEGMENTS ? MIN_SEGMENTS : n > MAX_SEGMENTS ? MAX_SEGMENTS : n;
}

/* Nodes at equal increments of int kappa ds over the held solution; nseg is
   solver.nodes when set, else the budget decides. */
static int place_nodes(canopy_solver *S, double **nodes, int *nseg)
{
    /* the outputs plus a row at each zone interface */
    size_t cap = PLACE_POINTS + (size_t)S->set.max_events + 1;
    double *pts = malloc(PLACE_POINTS * sizeof *pts);
    F_samples a = {malloc(cap * sizeof(double)), malloc(cap * sizeof(double)), 0, cap};
    double *cum = malloc(cap * sizeof *cum);
    int st = CANOPY_SUCCESS;
    if (!pts || !a.s || !a.F || !cum) {
        st = set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
        goto done;
    }
    /* the growth is integrated where the ODE is: up to Q for an apex */
    double end = S->ms.apex ? S->ms.s[0] : S->geo.S;
    for (int i = 0; i < PLACE_POINTS; i++)
        pts[i] = end * i / (PLACE_POINTS - 1.0);
    st = solution_sample(S, pts, PLACE_POINTS, collect_F, &a, NULL);
    if (st != CANOPY_SUCCESS) goto done;
    if (a.n > 1 && a.s[0] > a.s[a.n - 1]) { /* sampled downwards */
        for (size_t i = 0; i < a.n / 2; i++) {
            double t = a.s[i];
            a.s[i] = a.s[a.n - 1 - i], a.s[a.n - 1 - i] = t;
            t = a.F[i], a.F[i] = a.F[a.n - 1 - i], a.F[a.n - 1 - i] = t;
        }
    }
    double E = stiffness(&S->mat);
    cum[0] = 0.0;
    for (size_t i = 1; i < a.n; i++) {
        double k0 = sqrt(E / fmax(a.F[i - 1], 1e-300)), k1 = sqrt(E / fmax(a.F[i], 1e-300));
        cum[i] = cum[i - 1] + 0.5 * (k0 + k1) * (a.s[i] - a.s[i - 1]);
    }
    double total = cum[a.n - 1];
    int n = S->set.nodes > 0 ? S->set.nodes : segments_for(S, total);
    double *s = malloc((size_t)(n + 1) * sizeof *s);
    if (!s) {
        st = set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
        goto done;
    }
    s[0] = 0.0, s[n] = end;
    size_t i = 0;
    for (int k = 1; k < n; k++) {
        double target = total * k / n;
        while (i + 2 < a.n && cum[i + 1] < target)
            i++;
        double w = (target - cum[i]) / fmax(cum[i + 1] - cum[i], 1e-300);
        s[k] = a.s[i] + fmin(fmax(w, 0.0), 1.0) * (a.s[i + 1] - a.s[i]);
    }
    if (S->ms.apex) /* from the apex down */
        for (int k = 0; k < (n + 1) / 2; k++) {
            double t = s[k];
            s[k] = s[n - k], s[n - k] = t;
        }
    *nodes = s;
    *nseg = n;
done:
    free(pts), free(a.s), free(a.F), free(cum);
    return st;
}

/* ---- set-up from the held solution ------------------------------------------- */

typedef struct {
    double *u;
    const double *nodes;
    int k, nseg;
} node_acc;

/* Keeps the states at the nodes; interface rows come through here too. */
static int collect_nodes(void *user, double s, const double *y, int zone)
{
    (void)zone;
    node_acc *a = user;
    if (a->k >= a->nseg || s != a->nodes[a->k]) return 0;
    double *b = a->u + block(a->k);
    b[0] = y[Y_RB], b[1] = y[Y_PHB], b[2] = y[Y_F];
    a->k++;
    return 0;
}

/* Fills u with the held solution at the nodes (interior node states from
   solution_sample, which takes points in increasing s and reports them in
   the order of integration, the order of the nodes). */
static int sample_layout(canopy_solver *S, const double *nodes, int nseg, double *u)
{
    u[0] = S->u[0], u[1] = S->u[1];
    for (int k = 1; k < nseg; k++)
        u[block(k) + 3] = S->u[1];
    if (nseg < 2) return CANOPY_SUCCESS;
    double *asc = malloc((size_t)(nseg - 1) * sizeof *asc);
    if (!asc) return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    for (int k = 0; k < nseg - 1; k++)
        asc[k] = S->ms.apex ? nodes[nseg - 1 - k] : nodes[k + 1];
    node_acc a = {u, nodes, 1, nseg};
    int st = solution_sample(S, asc, (size_t)(nseg - 1), collect_nodes, &a, NULL);
    free(asc);
    return st;
}

/* Samples the solution held before the current one at the nodes into up,
   so that the new layout starts with a secant predictor; returns its load,
   or 0 if there is none (or it cannot be sampled). */
static double sample_previous(canopy_solver *S, const double *nodes, int nseg, double *up)
{
    double P = S->P, u0 = S->u[0], u1 = S->u[1], Pp = 0.0, *held = S->ms.u;
    if (S->ms_active && S->ms.have_prev) {
        Pp = S->ms.P_prev;
        S->ms.u = S->ms.u_prev;
        S->u[0] = S->ms.u_prev[0], S->u[1] = S->ms.u_prev[1];
    } else if (!S->ms_active && S->P_prev > 0.0 && !solution_descending(S)) {
        Pp = S->P_prev;
        S->u[0] = S->u_prev[0], S->u[1] = S->u_prev[1];
    }
    if (Pp > 0.0) {
        S->P = Pp;
        if (sample_layout(S, nodes, nseg, up) != CANOPY_SUCCESS) Pp = 0.0;
    }
    S->P = P, S->u[0] = u0, S->u[1] = u1, S->ms.u = held;
    return Pp;
}

/* A layout of nseg segments on the given nodes (taken over, also on
   failure): its arrays in one zeroed block, and the Newton instance of the
   held layout when it has the same size, else a new one. */
static int layout_new(canopy_solver *S, multishoot *t, double *nodes, int nseg)
{
    int N = nunknowns(nseg);
    memset(t, 0, sizeof *t);
    t->apex = S->ms.apex;
    t->nseg = nseg;
    t->s = nodes;
    t->F_end = NAN;
    t->store = calloc(5 * (size_t)N, sizeof(double));
    if (!t->store) {
        free(nodes);
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    }
    t->u = t->store, t->u_prev = t->u + N, t->u_prev2 = t->u_prev + N;
    t->dfdP = t->u_prev2 + N, t->dudP = t->dfdP + N;
    if (S->ms.nw && S->ms.nseg == nseg) {
        t->nw = S->ms.nw;
        S->ms.nw = NULL;
    } else if (!(t->nw = newton_alloc(N, MU, ML, S->errmsg))) {
        ms_free(t);
        return CANOPY_ESUNDIALS;
    }
    return CANOPY_SUCCESS;
}

/* Makes t the solver's layout. */
static void layout_install(canopy_solver *S, multishoot *t)
{
    ms_free(&S->ms);
    S->ms = *t;
    S->ms_active = 1;
}

/* Builds the layout for the given nodes and fills u by sampling the held
   solution (single or multiple shooting) at them. */
static int build(canopy_solver *S, double *nodes, int nseg)
{
    multishoot t;
    int st = layout_new(S, &t, nodes, nseg);
    if (st != CANOPY_SUCCESS) return st;
    st = sample_layout(S, nodes, nseg, t.u);
    if (st != CANOPY_SUCCESS) {
        ms_free(&t);
        return st;
    }
    t.P_prev = sample_previous(S, nodes, nseg, t.u_prev);
    t.have_prev = t.P_prev > 0.0;
    t.P = S->P;
    layout_install(S, &t);
    return CANOPY_SUCCESS;
}

/* Places nodes from the held solution and builds the layout on them. */
static int replace_layout(canopy_solver *S)
{
    double *nodes = NULL;
    int nseg = 0;
    int st = place_nodes(S, &nodes, &nseg);
    return st == CANOPY_SUCCESS ? build(S, nodes, nseg) : st;
}

int ms_start(canopy_solver *S)
{
    S->ms_active = 0;
    return replace_layout(S);
}

double ms_growth(const canopy_solver *S, double *worst)
{
    const multishoot *ms = &S->ms;
    double E = stiffness(&S->mat), total = 0.0, kprev = 0.0, F = NAN;
    *worst = 0.0;
    for (int k = 0; k <= ms->nseg; k++) {
        double y0[NY], d0[2][3], p;
        if (k < ms->nseg && segment_start(S, ms->u, k, S->P, 0.0, y0, d0, &p) != 0) break;
        if (k < ms->nseg || isfinite(ms->F_end)) F = k < ms->nseg ? y0[Y_F] : ms->F_end;
        double kappa = sqrt(E / fmax(F, 1e-300));
        if (k > 0) {
            double g = 0.5 * (kprev + kappa) * fabs(ms->s[k] - ms->s[k - 1]);
            total += g;
            *worst = fmax(*worst, g);
        }
        kprev = kappa;
        if (k == ms->nseg) return total;
    }
    return *worst = INFINITY; /* no start state: the layout must go */
}

int ms_refit(canopy_solver *S)
{
    double worst, total = ms_growth(S, &worst);
    if (S->set.nodes > 0 || 3 * segments_for(S, total) >= 2 * S->ms.nseg) return CANOPY_SUCCESS;
    return replace_layout(S);
}

int ms_adapt(canopy_solver *S)
{
    /* solver.nodes fixes the layout; else keep it (and the secant
       predictor) while no segment outgrows the budget by half and the
       count would not halve */
    if (S->set.nodes > 0) return CANOPY_SUCCESS;
    double worst, total = ms_growth(S, &worst);
    if (worst <= 1.5 * budget(S) && 2 * segments_for(S, total) >= S->ms.nseg) return CANOPY_SUCCESS;
    return replace_layout(S);
}

/* ---- solving ------------------------------------------------------------------- */

/* The starting guess at load P. Over steps longer than PREDICT_STEP in log
   P, the held solution itself: a consistent trajectory, from which Newton
   converges most reliably. Else an extrapolation in x = log P of log |u|
   where u keeps its sign (exact for the power laws of the small-load limit,
   and F, p stay positive), of u elsewhere: by the Taylor polynomial with the
   exact tangent and the curvature from the previous solution, or without a
   tangent (just after a re-placement of the nodes) by the polynomial
   through the last two or three solutions. */
static void predict(const multishoot *ms, double P, double *u)
{
    const int N = nunknowns(ms->nseg);
    double x = log(P), x0 = log(ms->P), x1 = log(ms->P_prev), x2 = log(ms->P_prev2), h = x - x0;
    int m = ms->have_prev;
    if (fabs(h) > PREDICT_STEP || (m == 0 && !ms->have_tangent)) {
        memcpy(u, ms->u, (size_t)N * sizeof *u);
        return;
    }
    if (ms->have_tangent) {
        double d = x1 - x0;
        int curved = m >= 1 && fabs(h) <= 2.0 * fabs(d);
        for (int i = 0; i < N; i++) {
            double v = ms->u[i], vp = ms->u_prev[i], dv = ms->dudP[i] * ms->P; /* du/dx */
            if (v != 0.0 && (!curved || vp * v > 0.0)) {
                double w = log(fabs(v)), dw = dv / v;
                double c = curved ? (log(fabs(vp)) - w - dw * d) / (d * d) : 0.0;
                u[i] = copysign(exp(w + (dw + c * h) * h), v);
            } else {
                double c = curved ? (vp - v - dv * d) / (d * d) : 0.0;
                u[i] = v + (dv + c * h) * h;
            }
        }
        return;
    }
    double L[3] = {1.0, 0.0, 0.0};
    if (m >= 2 && fabs(h) <= 2.0 * fabs(x0 - x2)) {
        L[0] = (x - x1) * (x - x2) / ((x0 - x1) * (x0 - x2));
        L[1] = (x - x0) * (x - x2) / ((x1 - x0) * (x1 - x2));
        L[2] = (x - x0) * (x - x1) / ((x2 - x0) * (x2 - x1));
    } else if (m >= 1) {
        m = 1;
        L[1] = h / (x1 - x0);
        L[0] = 1.0 - L[1];
    }
    for (int i = 0; i < N; i++) {
        const double v[3] = {ms->u[i], ms->u_prev[i], ms->u_prev2[i]};
        int same_sign = 1;
        for (int j = 1; j <= m; j++)
            same_sign = same_sign && v[j] * v[0] > 0.0;
        if (same_sign) {
            double lg = 0.0;
            for (int j = 0; j <= m; j++)
                lg += L[j] * log(fabs(v[j]));
            u[i] = copysign(exp(lg), v[0]);
        } else {
            u[i] = L[0] * v[0] + L[1] * v[1] + L[2] * v[2];
        }
    }
}

int ms_solve_at(canopy_solver *S, double P, int max_iters)
{
    multishoot *ms = &S->ms;
    int n = ms->nseg, N = nunknowns(n), iters = 0;
    double *u = malloc((size_t)N * sizeof *u), *us = malloc((size_t)N * sizeof *us);
    double *fs = malloc((size_t)N * sizeof *fs), fnorm;
    if (!u || !us || !fs) {
        free(u), free(us), free(fs);
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    }
    predict(ms, P, u);
    double ps = pressure_scale(S, P), Fs = P / (2.0 * M_PI);
    us[0] = 1.0, us[1] = ps;
    for (int k = 1; k < n; k++) {
        double *b = us + block(k);
        b[0] = S->r0, b[1] = 1.0, b[2] = Fs, b[3] = ps;
    }
    for (int k = 0; k + 1 < n; k++) {
        double *b = fs + 4 * k;
        b[0] = S->r0, b[1] = 1.0, b[2] = Fs, b[3] = ps;
    }
    fs[N - 2] = fs[N - 1] = 1.0;
    S->cur_P = P;
    S->shot_err[0] = 0;
    int st = newton_solve(ms->nw, system_ms, S, u, us, fs, newton_ftol(S), newton_steptol(S),
                          max_iters, &iters, &fnorm, S->errmsg);
    S->newton_iterations += iters;
    if (st == CANOPY_SUCCESS) {
        if (P != ms->P) { /* else a solve again at the same load replaces the last */
            double *t = ms->u_prev2;
            ms->u_prev2 = ms->u_prev, ms->u_prev = ms->u, ms->u = t;
            ms->P_prev2 = ms->P_prev;
            ms->P_prev = ms->P;
            ms->have_prev = ms->have_prev < 2 ? ms->have_prev + 1 : 2;
        }
        memcpy(ms->u, u, (size_t)N * sizeof *u);
        ms->P = P;
        /* the tangent du/dP = -J^-1 dF/dP at the root (fs is free now) */
        for (int i = 0; i < N; i++)
            fs[i] = -ms->dfdP[i];
        ms->have_tangent = newton_tangent(ms->nw, u, fs, ms->dudP) == 0;
        for (int i = 0; i < 2; i++)
            S->dudP[i] = ms->have_tangent ? ms->dudP[i]
                         : ms->have_prev  ? (ms->u[i] - ms->u_prev[i]) / (P - ms->P_prev)
                                          : 0.0;
        if (!isfinite(S->dudP[0]) || !isfinite(S->dudP[1])) S->dudP[0] = S->dudP[1] = 0.0;
        hold_solution(S, P, u);
    } else if (S->shot_err[0]) {
        size_t len = strlen(S->errmsg);
        snprintf(S->errmsg + len, ERRMSG_LEN - len, "; last failed segment: %s", S->shot_err);
    }
    free(u), free(us), free(fs);
    return st;
}

int ms_sample(canopy_solver *S, const double *sout, size_t nout, sample_fn fn, void *user,
              double *yend)
{
    const multishoot *ms = &S->ms;
    double y0[NY], d0[2][3], y[NYS], p;
    size_t i = 0;
    for (int k = 0; k < ms->nseg; k++) {
        /* the outputs (in the order of integration) inside this segment */
        double dir = ms->s[k + 1] >= ms->s[k] ? 1.0 : -1.0, end = ms->s[k + 1];
        size_t j = i;
        int last = k == ms->nseg - 1;
        while (j < nout && (dir * (sout[j] - end) < 0.0 || (last && dir * (sout[j] - end) <= 0.0)))
            j++;
        segment_start(S, ms->u, k, S->P, k == 0 ? 0.0 : y[Y_ZB], y0, d0, &p);
        int st = meridian_segment(S->mer, p, ms->s[k], end, y0, y, 1, sout + i, j - i, fn, user,
                                  S->shot_err);
        if (st != CANOPY_SUCCESS) return set_error(S->errmsg, st, "%s", S->shot_err);
        i = j;
    }
    if (yend) memcpy(yend, y, NY * sizeof *y);
    return CANOPY_SUCCESS;
}

/* The initial guess for the apex layout at arclength s: the canopy with a
   small hole is the same meridian up to its ring at s = S'; above it, the
   apex cap of (la, p) stands in. */
static void apex_guess(const canopy_solver *S, const canopy_profile *hp, double la, double p,
                       double s, double *y)
{
    size_t m = hp->count, i = 0;
    if (s >= hp->s[m - 1] && apex_state(S, la, p, s, y, NULL, NULL) == 0) return;
    while (i + 2 < m && hp->s[i + 1] < s)
        i++;
    double w = fmin(fmax((s - hp->s[i]) / fmax(hp->s[i + 1] - hp->s[i], 1e-300), 0.0), 1.0);
#define LERP(col) (hp->col[i] + w * (hp->col[i + 1] - hp->col[i]))
    y[Y_RB] = LERP(rbar);
    y[Y_ZB] = 0.0;
    y[Y_PHB] = LERP(phibar);
    y[Y_F] = LERP(r) * LERP(Ns);
#undef LERP
}

/* The apex layout from the meridian of the same canopy with a small hole:
   nodes from Q down to C at equal growth of the guessed solution, node
   states from the guess. */
int ms_apex_init(canopy_solver *S, const canopy_profile *hp, double P, double la, double p)
{
    const size_t m = PLACE_POINTS;
    double E = stiffness(&S->mat), sQ = apex_handover(S, la, p), y[NY];
    double *cum = malloc(m * sizeof *cum), *sg = malloc(m * sizeof *sg);
    if (!cum || !sg) {
        free(cum), free(sg);
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    }
    /* the growth int kappa ds of the guess, by the trapezoidal rule */
    double kprev = 0.0;
    for (size_t i = 0; i < m; i++) {
        sg[i] = sQ * (double)i / (double)(m - 1);
        apex_guess(S, hp, la, p, sg[i], y);
        double k = sqrt(E / fmax(y[Y_F], 1e-300));
        cum[i] = i == 0 ? 0.0 : cum[i - 1] + 0.5 * (kprev + k) * (sg[i] - sg[i - 1]);
        kprev = k;
    }
    int n = S->set.nodes > 0 ? S->set.nodes : segments_for(S, cum[m - 1]);
    double *nodes = malloc((size_t)(n + 1) * sizeof *nodes);
    multishoot t;
    int st =
        nodes ? layout_new(S, &t, nodes, n) : set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    if (st != CANOPY_SUCCESS) {
        free(cum), free(sg);
        return st;
    }
    double *u = t.u;
    /* nodes from Q (k = 0) down to C (k = n) */
    size_t i = 0;
    double total = cum[m - 1];
    nodes[0] = sQ, nodes[n] = 0.0;
    u[0] = la, u[1] = p;
    for (int k = n - 1; k >= 1; k--) { /* increasing s */
        double target = total * (n - k) / n;
        while (i + 2 < m && cum[i + 1] < target)
            i++;
        double w = fmin(fmax((target - cum[i]) / fmax(cum[i + 1] - cum[i], 1e-300), 0.0), 1.0);
        nodes[k] = sg[i] + w * (sg[i + 1] - sg[i]);
        apex_guess(S, hp, la, p, nodes[k], y);
        double *b = u + block(k);
        b[0] = y[Y_RB], b[1] = y[Y_PHB], b[2] = y[Y_F], b[3] = p;
    }
    free(cum), free(sg);
    t.apex = 1;
    t.P = P;
    layout_install(S, &t);
    S->P = P;
    S->u[0] = la, S->u[1] = p;
    return CANOPY_SUCCESS;
}

void ms_free(multishoot *ms)
{
    free(ms->s), free(ms->store);
    newton_free(ms->nw);
    memset(ms, 0, sizeof *ms);
}
