/*
 * The paper's own solution scheme (Section 3), kept as a baseline for the
 * CVODE + KINSOL route (solver.method = march).
 *
 * Inner loop (Section 3.2): for a trial pressure p~ and a guessed hoop
 * stretch lambda_theta0 at the skirt C, march over M uniform steps in z:
 * N_s from axial equilibrium (6), lambda_s and N_theta from the taut law
 * (14)-(15) or, in a wrinkle zone, N_theta = N_cr and (16); phibar from the
 * integrated normal equilibrium (10) (step 1(j)), rbar from compatibility
 * (11), the pressure force I from (5). Bisection on lambda_theta0 until
 * |1 - lambda_theta(M)| < delta_2. The zone test is step 1(g) (taut ->
 * wrinkled when N_theta <= N_cr) and step 2(k) (wrinkled -> taut when the
 * non-physical N_theta^NP >= N_cr, tested through the equivalent
 * N_theta,taut - N_cr >= 0 of formulation.md section 2); unlike the paper,
 * which allows C-B-D-E only, the test runs at every step, so any number of
 * zones can occur.
 *
 * Outer loop (Section 3.1): the reaction R = P - I_M (25) is nearly linear
 * in p~ (29)-(33); the next p~ comes from that line (one point: the model
 * (29) through the origin, two points: the secant), until |R| <= delta_1 P
 * (26).
 *
 * Guards (formulation.md section 1). Step (j) divides by P - I, which is 0
 * at the converged ring. For p~ above the root, I reaches P before E; that
 * breakdown, an undefined cot, lambda_s <= 0 and rbar <= 0 end the march and
 * become a search direction: a meridian that curls in (rbar <= 0, I >= P,
 * cot -> +inf) counts as lambda_theta(M) too small, one that flares out
 * (lambda_s <= 0 from a large lambda_theta, rbar0 >= L, cot -> -inf) as too
 * large. An inner loop whose bracket collapses onto such a breakdown means
 * p~ is too high, so the outer loop approaches the root from below and aims
 * at R = delta_1 P / 2, the middle of the acceptance band.
 *
 * No hole (Section 4.4): march until phibar < eps_phi (point Q, with eps_phi
 * = solver.apex_eps_phi), fit the parabola (46) through the last three
 * (rbar, zbar), and continue with (50)-(54) to the apex. The inner loop
 * bisects on lambda_theta0 until |1/2 + (rbar_Q / phibar_Q) a| < delta_2,
 * the second condition (49). The first condition, |b| < eps_1, measures the
 * same thing (both say that the vertex of the parabola is on the axis:
 * 1/2 + a rbar/phibar = -b / (2 phibar) for an exact fit), so it cannot fix
 * p~; the outer loop instead asks that the state at Q be the isotropic state
 * the patch assumes, (50)-(51): |lambda_s(Q) / lambda_theta(Q) - 1| <=
 * delta_1. |b| is reported in residual_norm.
 *
 * Arclength: the paper's chords Delta s_m; reported positions are scaled by
 * S / sum(Delta s_m), an O(Delta z^2) correction, so that s(E) = S.
 */
#include "march.h"
#include "bc.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Outer iterations on p~ and bisection steps on lambda_theta0, at most. */
#define MAX_OUTER 200
#define MAX_BISECT 200
/* First step of the bracket search for lambda_theta0, cold and warm, and the
   smallest lambda_theta0 tried. */
#define LT_STEP_COLD 1e-2
#define LT_STEP_WARM 1e-4
#define LT_MIN 0.05
/* Relative width at which a lambda_theta0 bracket has collapsed. */
#define LT_COLLAPSE 1e-15
/* Relative step below a breakdown pressure when no trial has succeeded yet
   (it doubles with each further breakdown). */
#define P_BACKOFF 0.02

enum outcome { SHOT_OK = 0, SHOT_LOW, SHOT_HIGH, SHOT_LATE };

/* What one march reports. */
typedef struct {
    int outcome;
    const char *why; /* cause of a breakdown */
    int m;           /* step where it ended */
    double f;        /* inner residual, increasing in lambda_theta0 */
    double ltM, R;   /* hole: lambda_theta(M) and R = P - I_M */
    double a, b, c;  /* apex: the parabola (46) */
    double h49, iso; /* apex: 1/2 + a rbar_Q / phibar_Q and lambda_s/lambda_theta - 1 at Q */
    double lam, N;   /* apex: stretch and stress resultant of the patch (51), (54) */
} shot_out;

struct march_state {
    int M;
    double Sc;                                         /* sum of the chords */
    double *r, *ds;                                    /* r_m and the chord from m to m+1 */
    double *s, *rb, *zb, *phb, *Ns, *Nt, *ls, *lt, *g; /* the recorded march */
    char *wr;
    long steps, shots;
    int have; /* a converged march is recorded */
    double P, lt0, p;
};

void march_free(canopy_solver *S)
{
    struct march_state *ms = S->march;
    if (!ms) return;
    free(ms->r), free(ms->ds), free(ms->s), free(ms->rb), free(ms->zb), free(ms->phb);
    free(ms->Ns), free(ms->Nt), free(ms->ls), free(ms->lt), free(ms->g), free(ms->wr);
    free(ms);
    S->march = NULL;
}

static double t_of_z(const geometry *g, double z)
{
    if (g->type != SHAPE_ELLIPSE) return fmin(fmax(z, g->t0), g->t1);
    double x = fmin(fmax((z - g->z0) / g->c, -1.0), 1.0);
    return fmin(fmax(asin(x), g->t0), g->t1);
}

/* The undeformed grid: M uniform steps in z (Section 3.2), chords as in
   step 1(h). Allocates the state on first use or when M changes. */
static int march_setup(canopy_solver *S)
{
    int M = S->model.set.march_steps;
    struct march_state *ms = S->march;
    if (ms && ms->M == M) return CANOPY_SUCCESS;
    march_free(S);
    ms = calloc(1, sizeof *ms);
    if (!ms) return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    S->march = ms;
    size_t n = (size_t)M + 1;
    double **cols[] = {&ms->r,  &ms->ds, &ms->s,  &ms->rb, &ms->zb, &ms->phb,
                       &ms->Ns, &ms->Nt, &ms->ls, &ms->lt, &ms->g};
    for (size_t i = 0; i < sizeof cols / sizeof cols[0]; i++)
        if (!(*cols[i] = malloc(n * sizeof(double)))) goto nomem;
    if (!(ms->wr = malloc(n))) goto nomem;
    ms->M = M;
    const geometry *g = &S->model.geo;
    double zC, zE;
    geometry_eval(g, g->t0, &zC, NULL, NULL, NULL, NULL, NULL);
    geometry_eval(g, g->t1, &zE, NULL, NULL, NULL, NULL, NULL);
    double dz = (zE - zC) / M;
    for (int m = 0; m <= M; m++) {
        double t = m == M ? g->t1 : m == 0 ? g->t0 : t_of_z(g, zC + m * dz);
        geometry_eval(g, t, NULL, &ms->r[m], NULL, NULL, NULL, NULL);
    }
    ms->r[M] = g->rE;
    ms->Sc = 0.0;
    for (int m = 0; m < M; m++) {
        ms->ds[m] = hypot(ms->r[m + 1] - ms->r[m], dz);
        ms->Sc += ms->ds[m];
    }
    ms->ds[M] = 0.0;
    return CANOPY_SUCCESS;
nomem:
    march_free(S);
    return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory for M = %d march steps", M);
}

static void store(struct march_state *ms, int m, double s, double rb, double zb, double phb,
                  double Ns, double Nt, double ls, double lt, double g, int zone)
{
    ms->s[m] = s, ms->rb[m] = rb, ms->zb[m] = zb, ms->phb[m] = phb;
    ms->Ns[m] = Ns, ms->Nt[m] = Nt, ms->ls[m] = ls, ms->lt[m] = lt, ms->g[m] = g;
    ms->wr[m] = (char)(zone == ZONE_WRINKLED);
}

static int broke(shot_out *o, int outcome, int m, const char *why)
{
    o->outcome = outcome, o->m = m, o->why = why;
    o->f = outcome == SHOT_HIGH ? INFINITY : -INFINITY;
    return outcome;
}

/* The apex patch of Section 4.4 from Q = m: parabola (46) through the last
   three points, the checks (49) and (50)-(51), and (e) up to the apex. */
static int apex_patch(canopy_solver *S, double p, int mQ, const double *hr, const double *hz,
                      double phbQ, double lsQ, double ltQ, int record, shot_out *o)
{
    struct march_state *ms = S->march;
    double d01 = (hz[1] - hz[0]) / (hr[1] - hr[0]), d12 = (hz[2] - hz[1]) / (hr[2] - hr[1]);
    double a = (d12 - d01) / (hr[2] - hr[0]);
    double b = d01 - a * (hr[0] + hr[1]);
    double c = hz[0] - (a * hr[0] + b) * hr[0];
    if (!isfinite(a) || !(a < 0.0))
        return broke(o, SHOT_HIGH, mQ, "the apex parabola opens upwards");
    o->a = a, o->b = b, o->c = c;
    o->h49 = 0.5 + hr[2] / phbQ * a;
    o->iso = lsQ / ltQ - 1.0;
    o->f = -o->h49;
    double lam = hr[2] / ms->r[mQ], N = -p / (4.0 * a) * lam;
    o->lam = lam, o->N = N;
    o->outcome = SHOT_OK;
    o->m = mQ;
    if (!record) return SHOT_OK;
    double lsd, Ntt, d[4], g = 0.0;
    if (material_taut(&S->model.mat, N, lam, &lsd, &Ntt, d) == 0) g = Ntt - S->model.mat.Ncr;
    double s0 = ms->s[mQ];
    for (int m = mQ; m <= ms->M; m++) {
        double rb = lam * ms->r[m];
        store(ms, m, s0, rb, a * rb * rb + c, -2.0 * a * rb, N, N, lam, lam, g, ZONE_TAUT);
        s0 += ms->ds[m];
    }
    return SHOT_OK;
}

/* One march of Section 3.2 from C at (lambda_theta0, p~). With record, the
   pointwise values go to the state's arrays. */
static int shot(canopy_solver *S, double P, double lt0, double p, int record, shot_out *o)
{
    struct march_state *ms = S->march;
    const material *mat = &S->model.mat;
    const int M = ms->M, apex = S->model.geo.rE == 0.0;
    const double L = S->model.L, Ncr = mat->Ncr, eps = S->model.set.apex_eps_phi;
    const double twopi = 2.0 * M_PI;
    memset(o, 0, sizeof *o);
    ms->shots++;
    double rb = ms->r[0] * lt0;
    if (!(rb > 0.0) || !(rb < L)) return broke(o, SHOT_HIGH, 0, "rbar0 >= L");
    double phb = asin(rb / L) + M_PI / 2.0, zb = 0.0, I = 0.0, s = 0.0;
    double hr[3] = {0}, hz[3] = {0}; /* the last three (rbar, zbar), for (46) */
    int zone = ZONE_TAUT;
    for (int m = 0;; m++) {
        double rm = ms->r[m], sn = sin(phb), cs = cos(phb), lt = rb / rm, PmI = P - I;
        if (m == M) { /* the ring E (with a hole) */
            double Ns = PmI / (twopi * rm * sn), ls, Nt, d[4];
            if (material_taut(mat, Ns, lt, &ls, &Nt, d) != 0) ls = NAN;
            if (record) store(ms, m, s, rb, zb, phb, Ns, Nt, ls, lt, Nt - Ncr, ZONE_TAUT);
            ms->steps += M;
            o->outcome = SHOT_OK, o->m = M, o->ltM = lt, o->R = PmI, o->f = lt - 1.0;
            return SHOT_OK;
        }
        if (!(PmI > 0.0)) {
            ms->steps += m;
            return apex ? broke(o, SHOT_HIGH, m, "phibar turns before the axis (I >= P)")
                        : broke(o, SHOT_LOW, m, "the pressure force I reaches P before E");
        }
        double Ns = PmI / (twopi * rm * sn), ls_t, Nt_t, d[4], ls, Nt;
        if (material_taut(mat, Ns, lt, &ls_t, &Nt_t, d) != 0) {
            ms->steps += m;
            return broke(o, SHOT_HIGH, m, "lambda_s <= 0");
        }
        double g = Nt_t - Ncr;
        if (zone == ZONE_TAUT) {
            if (g <= 0.0) zone = ZONE_WRINKLED; /* B: step 1(g); step 2 starts from (lambda_s)_m */
            ls = ls_t;
            Nt = zone == ZONE_TAUT ? Nt_t : Ncr;
        } else if (g >= 0.0) { /* D: step 2(k) */
            zone = ZONE_TAUT;
            ls = ls_t, Nt = Nt_t;
        } else { /* step 2(f)-(g) */
            Nt = Ncr;
            if (material_wrinkled(mat, Ns, &ls, &d[0]) != 0) {
                ms->steps += m;
                return broke(o, SHOT_HIGH, m, "lambda_s <= 0");
            }
        }
        if (record) store(ms, m, s, rb, zb, phb, Ns, Nt, ls, lt, g, zone);
        hr[0] = hr[1], hr[1] = hr[2], hr[2] = rb;
        hz[0] = hz[1], hz[1] = hz[2], hz[2] = zb;
        if (apex) {
            if (m >= 2 && phb < eps) {
                ms->steps += m;
                o->R = PmI - M_PI * p * rb * rb; /* I_E = I_Q + pi p rbar_Q^2 */
                return apex_patch(S, p, m, hr, hz, phb, ls, lt, record, o);
            }
            if (m == M - 1) {
                ms->steps += m;
                return broke(o, SHOT_LATE, m, "phibar stays above apex_eps_phi up to the apex");
            }
        }
        /* steps 1(h)-(n) and 2(a)-(e) */
        double dsm = ms->ds[m], dsb = dsm * ls;
        double pm = p * pressure_shape(&S->model.pr, s / ms->Sc);
        double cot = cs / sn - twopi / PmI * (dsm * Nt - pm * rb * dsb / sn);
        if (!isfinite(cot)) {
            ms->steps += m;
            return cot > 0.0 ? broke(o, SHOT_LOW, m, "cot(phibar) overflows")
                             : broke(o, SHOT_HIGH, m, "cot(phibar) overflows");
        }
        double phn = atan2(1.0, cot), drb = -dsb * cos(phn);
        I += twopi * pm * cs * rb * dsb;
        rb += drb;
        zb += sqrt(fmax(dsb * dsb - drb * drb, 0.0));
        phb = phn;
        s += dsm;
        if (!(rb > 0.0)) {
            ms->steps += m + 1;
            return broke(o, SHOT_LOW, m + 1, "the deformed meridian reaches the axis");
        }
    }
}

/* The inner loop at fixed p~: bracket and bisect lambda_theta0 until
   |f| < delta_2. Returns 1 on success (*lt0, *o at the root); 0 otherwise,
   with *why_lo saying what ended the lower side of the collapsed or missing
   bracket (-1: the residual is positive everywhere). */
static int inner(canopy_solver *S, double P, double p, double guess, double step, double *lt0,
                 shot_out *o, int *why_lo)
{
    const double tol = S->model.set.march_delta2, lt_max = S->model.L / S->march->r[0];
    double x = fmin(fmax(guess, LT_MIN), lt_max * (1.0 - 1e-12));
    shot_out ox, olo, ohi;
    shot(S, P, x, p, 0, &ox);
    if (fabs(ox.f) < tol) {
        *lt0 = x, *o = ox;
        return 1;
    }
    double lo, hi;
    if (ox.f < 0.0) {
        lo = x, olo = ox;
        for (;;) {
            x = lo + step;
            if (x >= lt_max) {
                *why_lo = olo.outcome;
                *lt0 = lo, *o = olo;
                return 0;
            }
            shot(S, P, x, p, 0, &ox);
            if (fabs(ox.f) < tol) {
                *lt0 = x, *o = ox;
                return 1;
            }
            if (ox.f > 0.0) break;
            lo = x, olo = ox;
            step *= 2.0;
        }
        hi = x, ohi = ox;
    } else {
        hi = x, ohi = ox;
        for (;;) {
            x = hi - step;
            if (x <= LT_MIN) {
                *why_lo = -1;
                *lt0 = hi, *o = ohi;
                return 0;
            }
            shot(S, P, x, p, 0, &ox);
            if (fabs(ox.f) < tol) {
                *lt0 = x, *o = ox;
                return 1;
            }
            if (ox.f < 0.0) break;
            hi = x, ohi = ox;
            step *= 2.0;
        }
        lo = x, olo = ox;
    }
    for (int it = 0; it < MAX_BISECT && hi - lo > LT_COLLAPSE * hi; it++) {
        x = 0.5 * (lo + hi);
        shot(S, P, x, p, 0, &ox);
        if (fabs(ox.f) < tol) {
            *lt0 = x, *o = ox;
            return 1;
        }
        if (ox.f < 0.0)
            lo = x, olo = ox;
        else
            hi = x, ohi = ox;
    }
    (void)ohi;
    *why_lo = olo.outcome;
    *lt0 = hi, *o = olo;
    return 0;
}

/* Outer loop with a hole: p~ such that 0 <= R <= delta_1 P, approached from
   below along the near-linear R(p~) of (29)-(33). */
static int outer_hole(canopy_solver *S, double P, double p, double lt, double step, double *lt0,
                      double *p_out, shot_out *o, int *iters)
{
    struct march_state *ms = S->march;
    const double d1 = S->model.set.march_delta1, target = 0.5 * d1 * P, r0 = ms->r[0],
                 rE = S->model.geo.rE;
    double p_lo = 0.0, p_hi = INFINITY, pa = 0.0, Ra = 0.0, pb = 0.0, Rb = 0.0;
    int nok = 0, nfail = 0;
    for (int k = 0; k < MAX_OUTER; k++) {
        *iters = k + 1;
        int why_lo;
        double x;
        int ok = inner(S, P, p, lt, step, &x, o, &why_lo);
        if (ok && fabs(o->R) <= d1 * P) {
            *lt0 = x, *p_out = p;
            return CANOPY_SUCCESS;
        }
        if (ok) lt = x, step = fmin(step, LT_STEP_WARM);
        if (ok && o->R > 0.0) {
            p_lo = fmax(p_lo, p);
            pa = pb, Ra = Rb, pb = p, Rb = o->R;
            nok++;
        } else if (!ok && why_lo == -1) { /* flares out everywhere: p~ too low */
            p_lo = fmax(p_lo, p);
        } else {
            p_hi = fmin(p_hi, p);
            if (!ok)
                nfail++;
            else
                pa = pb, Ra = Rb, pb = p, Rb = o->R, nok++;
        }
        double pn;
        if (nok >= 2 && Rb != Ra)
            pn = pb + (target - Rb) * (pb - pa) / (Rb - Ra);
        else if (nok == 1)
            pn = pb * (P - target) / (P - Rb); /* (29), (35): R = P - 2 pi p~ I^_E */
        else if (p_hi < INFINITY)              /* (36) with the last lambda_theta0 */
            pn = fmin(P / (M_PI * (r0 * r0 * x * x - rE * rE)), p_hi) *
                 (1.0 - P_BACKOFF * pow(2.0, nfail - 1));
        else
            pn = 2.0 * p;
        if (!(pn > p_lo && pn < p_hi) || !isfinite(pn))
            pn = p_hi < INFINITY ? (p_lo > 0.0 ? 0.5 * (p_lo + p_hi) : 0.5 * p_hi) : 2.0 * p_lo;
        if (p_hi < INFINITY && p_lo > 0.0 && p_hi - p_lo <= 1e-15 * p_hi) break;
        p = pn;
    }
    return set_error(S->errmsg, CANOPY_ENOCONV,
                     "march: no trial pressure meets |R| <= %g P within %d outer iterations "
                     "(bracket [%.10g, %.10g])",
                     d1, MAX_OUTER, p_lo, p_hi);
}

/* Outer loop without a hole, as in Section 4.4: change p~ until |b| <
   delta_1 (49). b is nearly zero along every inner root (see the head of
   this file), so this accepts a p~ close to the first guess; the isotropy
   defect at Q, lambda_s/lambda_theta - 1, goes into residual_norm so that
   the caller can see how far the patch is from its own assumption (50).
   A trial without a point Q (phibar never below eps_phi) means p~ is too low;
   otherwise secant steps on b(p~). */
static int outer_apex(canopy_solver *S, double P, double p, double lt, double step, double *lt0,
                      double *p_out, shot_out *o, int *iters)
{
    const double d1 = S->model.set.march_delta1;
    double pa = NAN, ba = NAN;
    for (int k = 0; k < MAX_OUTER; k++) {
        *iters = k + 1;
        int why_lo;
        double x;
        int ok = inner(S, P, p, lt, step, &x, o, &why_lo);
        if (ok && fabs(o->b) < d1) {
            *lt0 = x, *p_out = p;
            return CANOPY_SUCCESS;
        }
        double pn;
        if (!ok) {
            pn = why_lo == SHOT_LATE ? 1.1 * p : 0.9 * p;
        } else {
            lt = x, step = fmin(step, LT_STEP_WARM);
            pn = !isnan(pa) && o->b != ba ? p - o->b * (p - pa) / (o->b - ba) : 1.01 * p;
            pa = p, ba = o->b;
        }
        if (!(pn > 0.0) || !isfinite(pn)) break;
        p = pn;
    }
    return set_error(S->errmsg, CANOPY_ENOCONV,
                     "march: no trial pressure gives |b| < %g (49) within %d outer iterations; "
                     "with M uniform steps in z the point Q needs apex_eps_phi of the order of "
                     "the paper's 0.07 (now %g)",
                     d1, MAX_OUTER, S->model.set.apex_eps_phi);
}

/* Result fields from the recorded march. */
static int fill_result(canopy_solver *S, double P, double lt0, double p, const shot_out *o,
                       canopy_result *res)
{
    struct march_state *ms = S->march;
    const int M = ms->M, apex = S->model.geo.rE == 0.0;
    const double scale = S->model.geo.S / ms->Sc;
    memset(res, 0, sizeof *res);
    res->load = P;
    res->pressure = p;
    res->lambda_theta0 = lt0;
    res->max_Ns = res->max_Ntheta = res->max_lambda_s = res->max_lambda_theta = -INFINITY;
    res->min_wrinkle_margin = INFINITY;
    if (ms->wr[0]) { /* wrinkled from the skirt on */
        res->zones[0][0] = res->zones[0][1] = 0.0;
        res->nzones = 1;
    }
    for (int m = 0; m <= M; m++) {
        if (m > 0 && ms->wr[m] != ms->wr[m - 1]) {
            double g0 = ms->g[m - 1], g1 = ms->g[m], w = g0 != g1 ? g0 / (g0 - g1) : 0.0;
            double si =
                (ms->s[m - 1] + fmin(fmax(w, 0.0), 1.0) * (ms->s[m] - ms->s[m - 1])) * scale;
            if (ms->wr[m]) {
                if (res->nzones == CANOPY_MAX_ZONES)
                    return set_error(S->errmsg, CANOPY_EUNSUPPORTED, "more than %d wrinkle zones",
                                     CANOPY_MAX_ZONES);
                res->zones[res->nzones][0] = res->zones[res->nzones][1] = si;
                res->nzones++;
            } else {
                res->zones[res->nzones - 1][1] = si;
            }
        }
        if (isfinite(ms->Ns[m])) res->max_Ns = fmax(res->max_Ns, ms->Ns[m]);
        if (isfinite(ms->Nt[m])) res->max_Ntheta = fmax(res->max_Ntheta, ms->Nt[m]);
        if (!ms->wr[m]) {
            if (isfinite(ms->ls[m])) res->max_lambda_s = fmax(res->max_lambda_s, ms->ls[m]);
            res->max_lambda_theta = fmax(res->max_lambda_theta, ms->lt[m]);
        }
        if (ms->g[m] < res->min_wrinkle_margin) {
            res->min_wrinkle_margin = ms->g[m];
            res->s_min_margin = ms->s[m] * scale;
        }
    }
    if (res->nzones > 0 && ms->wr[M]) res->zones[res->nzones - 1][1] = S->model.geo.S;
    double wl = 0.0;
    for (int i = 0; i < res->nzones; i++)
        wl += res->zones[i][1] - res->zones[i][0];
    res->meridian_length = S->model.geo.S;
    res->wrinkle_fraction = wl / S->model.geo.S;
    if (!isfinite(res->max_lambda_s)) res->max_lambda_s = res->max_lambda_theta = NAN;
    res->top_height = ms->zb[M];
    if (apex) {
        res->reaction = o->R;
        res->apex_stretch = o->lam;
        res->apex_curvature = -2.0 * o->a;
        res->residual_norm = fmax(fmax(fabs(o->h49), fabs(o->iso)), fabs(o->b));
    } else {
        res->reaction = o->R;
        res->residual_norm = fmax(fabs(o->ltM - 1.0), fabs(o->R) / P);
    }
    return CANOPY_SUCCESS;
}

int march_solve(canopy_solver *S, double P, canopy_result *res)
{
    double c0 = cpu_seconds_now();
    S->errmsg[0] = 0;
    /* the grid is uniform in z (Section 3.2): a flat part has no extent in z */
    if (S->model.geo.type == SHAPE_POLYLINE) {
        static const char *const knot_words[] = {"meridian", "flat", "cone", "extended_skirt"};
        int k = S->scene->shape_type - SHAPE_MERIDIAN;
        return set_error(S->errmsg, CANOPY_EUNSUPPORTED,
                         "solver.method = march: [shape] type = %s is unsupported (the march's "
                         "grid is uniform in z); use solver.method = auto, single or multiple",
                         k >= 0 && k < 4 ? knot_words[k] : "?");
    }
    int st = march_setup(S);
    if (st != CANOPY_SUCCESS) return st;
    struct march_state *ms = S->march;
    ms->steps = ms->shots = 0;
    double r0 = ms->r[0], rE = S->model.geo.rE, p, lt, step;
    if (ms->have) { /* incremental loading: start from the previous load */
        p = ms->p * P / ms->P;
        lt = ms->lt0;
        step = LT_STEP_WARM;
    } else { /* (36) without the O(epsilon) term */
        p = P / (M_PI * (r0 * r0 - rE * rE));
        lt = 1.0;
        step = LT_STEP_COLD;
    }
    double lt0 = lt, p0 = p;
    int iters = 0;
    shot_out o;
    st = rE == 0.0 ? outer_apex(S, P, p, lt, step, &lt0, &p0, &o, &iters)
                   : outer_hole(S, P, p, lt, step, &lt0, &p0, &o, &iters);
    if (st != CANOPY_SUCCESS) return st; /* canopy_solve names the load */
    ms->have = 0;
    shot(S, P, lt0, p0, 1, &o);
    if (o.outcome != SHOT_OK)
        return set_error(S->errmsg, CANOPY_EINTEGRATE, "march: the recording pass broke down: %s",
                         o.why);
    ms->have = 1;
    ms->P = P, ms->lt0 = lt0, ms->p = p0;
    st = fill_result(S, P, lt0, p0, &o, res);
    if (st != CANOPY_SUCCESS) return st;
    res->newton_iterations = iters;
    res->rhs_evaluations = ms->steps;
    res->ode_steps = 0;
    res->shots = ms->shots;
    res->cpu_seconds = cpu_seconds_now() - c0;
    return CANOPY_SUCCESS;
}

/* ---- profile ------------------------------------------------------------------ */

static int profile_alloc(canopy_profile *p, size_t cap)
{
    double **cols[] = {&p->s,      &p->z,  &p->r,      &p->zbar,     &p->rbar,
                       &p->phibar, &p->Ns, &p->Ntheta, &p->lambda_s, &p->lambda_theta};
    for (size_t i = 0; i < sizeof cols / sizeof cols[0]; i++)
        if (!(*cols[i] = malloc(cap * sizeof(double)))) return -1;
    return (p->wrinkled = malloc(cap * sizeof(int))) ? 0 : -1;
}

/* Row k of the profile at grid interval [m, m+1], weight w, zone wr. */
static void profile_row(const canopy_solver *S, canopy_profile *p, int m, double w, double s,
                        int wr)
{
    const struct march_state *ms = S->march;
    int m1 = m < ms->M ? m + 1 : m;
#define LERP(x) ((1.0 - w) * (x)[m] + w * (x)[m1])
    size_t k = p->count++;
    double t = geometry_t_at(&S->model.geo, s);
    geometry_eval(&S->model.geo, t, &p->z[k], &p->r[k], NULL, NULL, NULL, NULL);
    p->s[k] = s;
    p->zbar[k] = LERP(ms->zb);
    p->rbar[k] = LERP(ms->rb);
    p->phibar[k] = LERP(ms->phb);
    p->Ns[k] = LERP(ms->Ns);
    p->Ntheta[k] = wr ? S->model.mat.Ncr : LERP(ms->Nt);
    p->lambda_s[k] = LERP(ms->ls);
    p->lambda_theta[k] = LERP(ms->lt);
    p->wrinkled[k] = wr;
#undef LERP
}

canopy_profile *march_profile(canopy_solver *S, size_t n)
{
    struct march_state *ms = S->march;
    if (!ms || !ms->have) {
        set_error(S->errmsg, CANOPY_EINVAL, "no converged march to sample");
        return NULL;
    }
    if (n < 2) {
        set_error(S->errmsg, CANOPY_EINVAL, "a profile needs at least 2 points, not %zu", n);
        return NULL;
    }
    const int M = ms->M;
    int nif = 0;
    for (int m = 1; m <= M; m++)
        nif += ms->wr[m] != ms->wr[m - 1];
    canopy_profile *p = calloc(1, sizeof *p);
    if (!p || profile_alloc(p, n + 2 * (size_t)nif) != 0) {
        canopy_profile_free(p);
        set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
        return NULL;
    }
    const double scale = S->model.geo.S / ms->Sc;
    int m = 0;
    for (size_t i = 0; i < n; i++) {
        double s = i + 1 == n ? S->model.geo.S : S->model.geo.S * (double)i / (double)(n - 1);
        /* interfaces before s: a row on each side */
        while (m < M && ms->s[m + 1] * scale <= s) {
            m++;
            if (ms->wr[m] != ms->wr[m - 1]) {
                double g0 = ms->g[m - 1], g1 = ms->g[m];
                double w = g0 != g1 ? fmin(fmax(g0 / (g0 - g1), 0.0), 1.0) : 0.0;
                double si = (ms->s[m - 1] + w * (ms->s[m] - ms->s[m - 1])) * scale;
                profile_row(S, p, m - 1, w, si, ms->wr[m - 1]);
                profile_row(S, p, m - 1, w, si, ms->wr[m]);
            }
        }
        double sm = ms->s[m] * scale, sn = m < M ? ms->s[m + 1] * scale : sm;
        double w = sn > sm ? fmin(fmax((s - sm) / (sn - sm), 0.0), 1.0) : 0.0;
        profile_row(S, p, m, w, s, ms->wr[m]);
    }
    return p;
}
