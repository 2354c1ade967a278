/*
 * Post-processing of a converged solution (the solution object of
 * solution.c, whatever method made it): one more integration with dense
 * outputs gives the wrinkle zones (from the zone interfaces the integrator
 * reports), the maxima of N_s, N_theta, lambda_s, lambda_theta and rbar and
 * the minimum of the margin (at the rows of SEG_EXTREMA, meridian.h, where
 * root finding located them) and the meridian profile. The arrays of a
 * profile belong to it. Results are in scaled units here; solver.c converts
 * them. When Newton's last evaluation of the shooting equations was at the
 * root itself (shoot_replay), its samples stand in for that integration, for
 * results and for profiles of as many points as it recorded: the same
 * trajectory, one integration less per load step (and per a-posteriori
 * check).
 */
#include "results.h"
#include "apex.h"
#include "bc.h"
#include "march.h"
#include "shooting.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void parabola_min(const double *s, const double *g, double *gmin, double *smin)
{
    double d1 = (g[1] - g[0]) / (s[1] - s[0]), d2 = (g[2] - g[1]) / (s[2] - s[1]);
    double c = (d2 - d1) / (s[2] - s[0]); /* half the second derivative */
    *gmin = g[1], *smin = s[1];
    if (!(c > 0.0)) return;
    /* Newton form g = g0 + d1 (x - s0) + c (x - s0)(x - s1) */
    double sv = 0.5 * (s[0] + s[1]) - d1 / (2.0 * c);
    if (!(sv > fmin(s[0], s[2]) && sv < fmax(s[0], s[2]))) return;
    double gv = g[0] + d1 * (sv - s[0]) + c * (sv - s[0]) * (sv - s[1]);
    if (gv < *gmin) *gmin = gv, *smin = sv;
}

/* The quantities whose maxima a result reports (the margin negated: its
   minimum). */
enum { Q_NS, Q_NT, Q_LS, Q_LT, Q_NEG_MARGIN, Q_RB, NQ };

typedef struct {
    double s, v[NQ];
    int zone;
} sample_row;

typedef struct {
    canopy_solver *S;
    canopy_result *res;
    int zone, started, overflow, bad;
    double zbE;
    double best[NQ], s_best[NQ];
} result_acc;

/* The stretches count in taut zones only. */
static int counts(int q, int zone)
{
    return (q != Q_LS && q != Q_LT) || zone == ZONE_TAUT;
}

static void consider(result_acc *a, int q, double v, double s)
{
    if (v > a->best[q]) a->best[q] = v, a->s_best[q] = s;
}

/* Every row is a candidate for each maximum: the output points, both ends,
   the zone interfaces and the rows of SEG_EXTREMA (meridian.h), at which
   CVODE's root finding located each interior maximum and each extremum of
   the margin (and the corners, where a maximum may sit on a kink). */
static void track_maxima(result_acc *a, const sample_row *cur)
{
    for (int q = 0; q < NQ; q++)
        if (counts(q, cur->zone)) consider(a, q, cur->v[q], cur->s);
}

static int result_sample(void *user, double s, const double *y, int zone)
{
    result_acc *a = user;
    canopy_result *r = a->res;
    point_values pv;
    const int extremum = (zone & ROW_EXTREMUM) != 0;
    zone &= ~ROW_EXTREMUM;
    if (meridian_point(a->S->model.mer, s, y, zone, &pv) != 0) {
        a->bad = 1;
        return 1;
    }
    const sample_row row = {s, {pv.Ns, pv.Nt, pv.ls, pv.lt, -pv.margin, y[Y_RB]}, zone};
    track_maxima(a, &row);
    /* the SEG_EXTREMA rows may come after the others (shoot_replay) */
    if (extremum) return 0;
    if (!a->started || zone != a->zone) {
        if (zone == ZONE_WRINKLED) {
            if (r->nzones == CANOPY_MAX_ZONES) {
                a->overflow = 1;
                return 1;
            }
            r->zones[r->nzones][0] = s;
            r->zones[r->nzones][1] = s;
            r->nzones++;
        }
        a->started = 1;
        a->zone = zone;
    }
    if (zone == ZONE_WRINKLED) r->zones[r->nzones - 1][1] = s;
    a->zbE = y[Y_ZB];
    return 0;
}

/* Drops the zones shorter than CANOPY_ZONE_MIN_FRACTION S, after merging
   zones separated by taut gaps that short (zones in increasing s). */
static void prune_zones(canopy_result *r, double S)
{
    const double min_len = CANOPY_ZONE_MIN_FRACTION * S;
    int n = 0;
    for (int i = 0; i < r->nzones; i++) {
        if (n > 0 && r->zones[i][0] - r->zones[n - 1][1] < min_len) {
            r->zones[n - 1][1] = fmax(r->zones[n - 1][1], r->zones[i][1]);
            continue;
        }
        r->zones[n][0] = r->zones[i][0], r->zones[n][1] = r->zones[i][1];
        n++;
    }
    int m = 0;
    for (int i = 0; i < n; i++)
        if (r->zones[i][1] - r->zones[i][0] >= min_len) {
            r->zones[m][0] = r->zones[i][0], r->zones[m][1] = r->zones[i][1];
            m++;
        }
    r->nzones = m;
}

const solution *result_solution(const canopy_solver *S)
{
    return S->held.ring.nseg > 0 ? &S->held.ring : &S->held.sol;
}

/* Under uniform pressure with a hole the axial balance is exact in closed
   form (formulation.md section 4, identity 1): at the solution
   p = P / (pi (rbar0^2 - r_E^2)). Its relative error is A = 2 rbar0^2 /
   (rbar0^2 - r_E^2) times that of lambda_theta0. The solved p carries the
   integration error of the end conditions through J^-1; where that error
   is the larger one (shoot_pressure_gain above A: 3 to 40 times that of
   lambda_theta0 on the parabolic and elliptic canopies, about as large on
   the flat ones) p comes from the identity instead (README, "Pressure from
   the axial balance"). The profile stays the trajectory of the solved p,
   which differs by about the integration error. */
static void identity_pressure(const canopy_solver *S, const solution *sol, canopy_result *res)
{
    if (S->model.pr.dist != PRES_UNIFORM || sol->start != BC_SKIRT) return;
    double rb0 = S->model.r0 * sol->u[0], rE = S->model.geo.rE;
    double a = rb0 * rb0 - rE * rE;
    if (a > 0.0 && 2.0 * rb0 * rb0 / a < shoot_pressure_gain(S, sol))
        res->pressure = res->load / (M_PI * a);
}

int solution_results(canopy_solver *S, canopy_result *res)
{
    const solution *sol = result_solution(S);
    if (!S->held.have_solution) return set_error(S->errmsg, CANOPY_EINVAL, "no converged solution");
    double yend[NY];
    result_acc a = {.S = S, .res = res};
    for (int q = 0; q < NQ; q++)
        a.best[q] = -INFINITY;
    /* the root's own evaluation sampled it already, as a rule */
    if (!shoot_replay(S, S->held.sh, sol, 1, result_sample, &a, yend)) {
        double *s = solution_points(S, RESULT_POINTS);
        if (!s) return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
        int st = solution_sample(S, sol, s, RESULT_POINTS, 1, result_sample, &a, yend, S->errmsg);
        free(s);
        if (st != CANOPY_SUCCESS) return st;
    }
    res->max_Ns = a.best[Q_NS];
    res->max_Ntheta = a.best[Q_NT];
    res->max_lambda_s = a.best[Q_LS];
    res->max_lambda_theta = a.best[Q_LT];
    res->min_wrinkle_margin = -a.best[Q_NEG_MARGIN];
    res->s_min_margin = a.s_best[Q_NEG_MARGIN];
    res->max_rbar = a.best[Q_RB];
    res->s_max_rbar = a.s_best[Q_RB];
    if (a.overflow)
        return set_error(S->errmsg, CANOPY_EUNSUPPORTED, "more than %d wrinkle zones",
                         CANOPY_MAX_ZONES);
    if (a.bad) return set_error(S->errmsg, CANOPY_EINTEGRATE, "no stretch at a profile point");
    int down = solution_descending(sol);
    double wl = 0.0;
    for (int i = 0; i < res->nzones; i++) {
        double *z = res->zones[i];
        if (z[0] > z[1]) {
            double t = z[0];
            z[0] = z[1], z[1] = t;
        }
    }
    for (int i = 0; down && i < res->nzones / 2; i++) {
        double b = res->zones[i][0], e = res->zones[i][1];
        int j = res->nzones - 1 - i;
        res->zones[i][0] = res->zones[j][0], res->zones[i][1] = res->zones[j][1];
        res->zones[j][0] = b, res->zones[j][1] = e;
    }
    prune_zones(res, S->model.geo.S);
    for (int i = 0; i < res->nzones; i++)
        wl += res->zones[i][1] - res->zones[i][0];
    res->load = sol->P;
    res->lambda_theta0 = sol->u[0];
    res->pressure = sol->u[1];
    res->meridian_length = S->model.geo.S;
    res->wrinkle_fraction = wl / S->model.geo.S;
    if (!isfinite(res->max_lambda_s)) res->max_lambda_s = res->max_lambda_theta = NAN;
    double f[2];
    bc_end_residuals(S, sol, sol->P, yend, NULL, 0, f, NULL, NULL);
    res->residual_norm =
        fmax(fmax(fabs(f[0]), fabs(f[1])), shoot_replay_residual(S, S->held.sh, sol));
    if (down) {
        res->top_height = -yend[Y_ZB];
        res->reaction = -sol->P * f[1]; /* the cord condition at C, bc.c */
        res->lambda_theta0 = yend[Y_RB] / S->model.r0;
        if (sol->start == BC_APEX) {
            double N;
            res->top_height += apex_cap_height(S, sol->u[0], sol->u[1], sol->s[0]);
            res->apex_stretch = sol->u[0];
            apex_values(S, sol->u[0], sol->u[1], &N, &res->apex_curvature);
        }
    } else {
        res->top_height = yend[Y_ZB];
        res->reaction = 2.0 * M_PI * yend[Y_F] * sin(yend[Y_PHB]);
    }
    identity_pressure(S, sol, res);
    return CANOPY_SUCCESS;
}

/* ---- the user's units (solver.c) ---- */

void unscale_result(const canopy_solver *S, canopy_result *r)
{
    const double l = S->units.len, E = S->units.stiff;
    r->load *= E * l, r->reaction *= E * l;
    r->pressure *= E / l;
    for (int i = 0; i < r->nzones; i++)
        r->zones[i][0] *= l, r->zones[i][1] *= l;
    r->max_Ns *= E, r->max_Ntheta *= E, r->min_wrinkle_margin *= E;
    r->s_min_margin *= l, r->top_height *= l, r->meridian_length *= l;
    r->apex_curvature /= l;
    r->max_rbar *= l, r->s_max_rbar *= l;
}

void unscale_profile(const canopy_solver *S, canopy_profile *p)
{
    const double l = S->units.len, E = S->units.stiff;
    for (size_t i = 0; i < p->count; i++) {
        /* the apex itself, and N_theta = N_cr in wrinkle zones, exactly */
        if (S->model.apex && p->s[i] == S->model.geo.S) p->r[i] = p->rbar[i] = p->phibar[i] = 0.0;
        p->s[i] *= l, p->z[i] *= l, p->r[i] *= l, p->zbar[i] *= l, p->rbar[i] *= l;
        p->Ns[i] *= E;
        p->Ntheta[i] = p->wrinkled[i] ? S->scene->N_cr : p->Ntheta[i] * E;
    }
}

/* ---- profiles ---------------------------------------------------------------- */

typedef struct {
    canopy_solver *S;
    canopy_profile *p;
    size_t cap;
    int fail;
} profile_acc;

static int grow(canopy_profile *p, size_t cap)
{
    double **cols[] = {&p->s,      &p->z,  &p->r,      &p->zbar,     &p->rbar,
                       &p->phibar, &p->Ns, &p->Ntheta, &p->lambda_s, &p->lambda_theta};
    for (size_t i = 0; i < sizeof cols / sizeof cols[0]; i++) {
        double *n = realloc(*cols[i], cap * sizeof(double));
        if (!n) return -1;
        *cols[i] = n;
    }
    int *w = realloc(p->wrinkled, cap * sizeof(int));
    if (!w) return -1;
    p->wrinkled = w;
    return 0;
}

static int profile_sample(void *user, double s, const double *y, int zone)
{
    profile_acc *a = user;
    canopy_profile *p = a->p;
    point_values pv;
    if (p->count == a->cap) {
        a->cap *= 2;
        if (grow(p, a->cap) != 0) {
            a->fail = CANOPY_ENOMEM;
            return 1;
        }
    }
    if (meridian_point(a->S->model.mer, s, y, zone, &pv) != 0) {
        a->fail = CANOPY_EINTEGRATE;
        return 1;
    }
    size_t i = p->count++;
    p->s[i] = s;
    p->z[i] = pv.z;
    p->r[i] = pv.r;
    p->zbar[i] = y[Y_ZB];
    p->rbar[i] = y[Y_RB];
    p->phibar[i] = y[Y_PHB];
    p->Ns[i] = pv.Ns;
    p->Ntheta[i] = pv.Nt;
    p->lambda_s[i] = pv.ls;
    p->lambda_theta[i] = pv.lt;
    p->wrinkled[i] = zone == ZONE_WRINKLED;
    return 0;
}

static void reverse(double *x, size_t n)
{
    for (size_t i = 0; i < n / 2; i++) {
        double t = x[i];
        x[i] = x[n - 1 - i], x[n - 1 - i] = t;
    }
}

/* A ring-down pass samples from E to C with zbar(E) = 0: put the rows in
   order of s and measure zbar from C, as for the skirt-up pass. */
static void reverse_profile(canopy_profile *p)
{
    double *cols[] = {p->s,      p->z,  p->r,      p->zbar,     p->rbar,
                      p->phibar, p->Ns, p->Ntheta, p->lambda_s, p->lambda_theta};
    size_t n = p->count;
    for (size_t i = 0; i < sizeof cols / sizeof cols[0]; i++)
        reverse(cols[i], n);
    for (size_t i = 0; i < n / 2; i++) {
        int t = p->wrinkled[i];
        p->wrinkled[i] = p->wrinkled[n - 1 - i], p->wrinkled[n - 1 - i] = t;
    }
    double z0 = p->zbar[0];
    for (size_t i = 0; i < n; i++)
        p->zbar[i] -= z0;
}

/* Sets the wrinkled flag of the runs of rows with flag `from` (rows in
   increasing s) that are shorter than min_len to the other flag; with
   inner, only runs with rows before and after them. */
static void flip_short_runs(canopy_profile *p, int from, int inner, double min_len)
{
    size_t n = p->count;
    for (size_t i = 0; i < n;) {
        size_t j = i;
        while (j < n && p->wrinkled[j] == p->wrinkled[i])
            j++;
        if (p->wrinkled[i] == from && p->s[j - 1] - p->s[i] < min_len &&
            (!inner || (i > 0 && j < n)))
            for (size_t k = i; k < j; k++)
                p->wrinkled[k] = !from;
        i = j;
    }
}

/* The profile's side of prune_zones: the rows of a taut gap shorter than
   CANOPY_ZONE_MIN_FRACTION S between two zones become wrinkled, those of a
   zone that short taut, and an interface row that is then written twice
   with the same flag is kept once. */
static void prune_profile(canopy_profile *p, double S)
{
    const double min_len = CANOPY_ZONE_MIN_FRACTION * S;
    flip_short_runs(p, 0, 1, min_len);
    flip_short_runs(p, 1, 0, min_len);
    double *cols[] = {p->s,      p->z,  p->r,      p->zbar,     p->rbar,
                      p->phibar, p->Ns, p->Ntheta, p->lambda_s, p->lambda_theta};
    size_t m = 0;
    for (size_t i = 0; i < p->count; i++) {
        if (m > 0 && p->s[i] == p->s[m - 1] && p->wrinkled[i] == p->wrinkled[m - 1]) continue;
        for (size_t c = 0; c < sizeof cols / sizeof cols[0]; c++)
            cols[c][m] = cols[c][i];
        p->wrinkled[m++] = p->wrinkled[i];
    }
    p->count = m;
}

canopy_profile *canopy_solver_profile(canopy_solver *S, size_t n)
{
    if (S->model.set.method == METHOD_MARCH) {
        canopy_profile *mp = march_profile(S, n);
        if (mp) unscale_profile(S, mp);
        return mp;
    }
    if (!S->held.have_solution) {
        set_error(S->errmsg, CANOPY_EINVAL, "no converged solution to sample");
        return NULL;
    }
    if (n < 2) {
        set_error(S->errmsg, CANOPY_EINVAL, "a profile needs at least 2 points, not %zu", n);
        return NULL;
    }
    canopy_profile *p = calloc(1, sizeof *p);
    double *s = solution_points(S, n);
    profile_acc a = {S, p, n + 16, 0};
    if (!p || !s || grow(p, a.cap) != 0) {
        free(s);
        canopy_profile_free(p);
        set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
        return NULL;
    }
    const solution *sol = result_solution(S);
    int st = CANOPY_SUCCESS;
    if (n != shoot_record_points(S->held.sh) ||
        !shoot_replay(S, S->held.sh, sol, 0, profile_sample, &a, NULL))
        st = solution_sample(S, sol, s, n, 0, profile_sample, &a, NULL, S->errmsg);
    free(s);
    if (st == CANOPY_SUCCESS && !a.fail && solution_descending(sol)) reverse_profile(p);
    if (st == CANOPY_SUCCESS && a.fail)
        st = set_error(S->errmsg, a.fail, "could not evaluate the profile");
    if (st != CANOPY_SUCCESS) {
        canopy_profile_free(p);
        return NULL;
    }
    prune_profile(p, S->model.geo.S);
    unscale_profile(S, p);
    return p;
}
