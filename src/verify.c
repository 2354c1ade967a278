/*
 * A-posteriori check of a solution (canopy_verify): is the profile the
 * solver reports a solution of the boundary-value problem of
 * formulation.md section 1?
 *
 * The check uses nothing of the method that found the solution, only its
 * profile (canopy_solver_profile) and the user's scene (S->scene), from which
 * it builds its own geometry, material, pressure and meridian integrator.
 * With the state (rbar, zbar, phibar, F = r N_s) of the profile at s_i it
 * integrates (2), (7), (8), (11) and d F/ds = -N_theta cos(phibar) to
 * s_{i+1}, with a tolerance a hundred times tighter than the solver's, and
 * compares the end with the profile's state at s_{i+1}. An interval that
 * does not agree is checked again on a profile a hundred times finer: in a
 * boundary layer of small N_s one coarse interval can amplify the profile's
 * own rounding beyond any bound. Where the linearised equations grow little
 * (formulation.md section 3), neighbouring intervals are integrated as one
 * span (pass): at moderate loads a few spans check most of the profile. A
 * profile whose intervals all agree is a trajectory of the ODE; the end conditions
 * (17)-(18) at C and lambda_theta(E) = 1, R = 0 at E (or a regular apex)
 * then make it a solution.
 *
 * The pressure magnitude p0 is not part of the profile. It follows from the
 * axial balance d(2 pi F sin phibar)/ds = -2 pi p0 f(s/S) rbar (-d rbar/ds),
 * integrated over the meridian:
 *
 *   P - R = 2 pi p0 J,  J = int_0^S f(s/S) rbar lambda_s cos(phibar) ds,
 *
 * which for uniform pressure is J = (rbar_C^2 - rbar_E^2) / 2 exactly
 * (formulation.md section 4, identity 1) and otherwise is evaluated by
 * piecewise quadratic quadrature on the profile, zone by zone, then on the
 * re-integrated intervals. Where that p0 still leaves the check failing
 * (the load a small difference of pressure forces), p0 is fitted: the one
 * for which the profile is nearest to a trajectory, by Gauss-Newton on the
 * intervals' mismatches and their derivatives in p0.
 */
#include "solver_impl.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The re-integration is this much tighter than solver.rtol, but no tighter
   than RTOL_FLOOR (CVODE's own limit in double precision). */
#define RTOL_FACTOR 1e-2
#define RTOL_FLOOR 1e-13
/* Absolute tolerance per unit of the smallest state scale. */
#define ATOL_FACTOR 1e-1
/* Points with r below this fraction of the largest radius are the apex
   (the built-in ellipse puts r = 1e-16 R there, not 0). */
#define APEX_R 1e-9
/* An interval whose mismatch exceeds REFINE_ABOVE times the bound of
   canopy_verify_bound is checked again on a profile REFINE times finer. */
#define REFINE_ABOVE 0.1
#define REFINE 100
/* Gauss-Newton passes on p0 when the check fails with p0 from the axial
   balance (non-uniform pressure, see check). */
#define FIT_PASSES 2
/* The largest growth of the linearised equations over a span of intervals
   re-integrated at once (pass). */
#define SPAN_GROWTH 1.0

static const char *const component_names[NY] = {"rbar", "zbar", "phibar", "F"};

/* The integral over [s_{hi-1}, s_hi] of the parabola through the samples at
   s_{hi-2}, s_{hi-1}, s_hi. */
static double last_interval(const double *s, const double *g, size_t hi)
{
    double ha = s[hi - 1] - s[hi - 2], hb = s[hi] - s[hi - 1];
    double wa = -hb * hb * hb / (6.0 * ha * (ha + hb));
    double wb = hb * (3.0 * ha + hb) / (6.0 * ha);
    double wc = hb * (3.0 * ha + 2.0 * hb) / (6.0 * (ha + hb));
    return wa * g[hi - 2] + wb * g[hi - 1] + wc * g[hi];
}

/* The integral of the samples g at the points s[lo..hi] (increasing, hi > lo)
   by quadratic interpolation through consecutive triples, the last interval
   of an even number of them from the last triple. */
static double quadrature(const double *s, const double *g, size_t lo, size_t hi)
{
    if (hi == lo + 1) return 0.5 * (s[hi] - s[lo]) * (g[lo] + g[hi]);
    double sum = 0.0;
    size_t i = lo;
    for (; i + 2 <= hi; i += 2) {
        /* int over [s0, s2] of the parabola through the three points */
        double h0 = s[i + 1] - s[i], h1 = s[i + 2] - s[i + 1], H = h0 + h1;
        sum += H / 6.0 *
               ((2.0 - h1 / h0) * g[i] + H * H / (h0 * h1) * g[i + 1] + (2.0 - h0 / h1) * g[i + 2]);
    }
    if (i < hi) sum += last_interval(s, g, hi);
    return sum;
}

/* J of the header comment from the profile: each zone (runs of distinct s
   between the doubled interface points) separately, where the integrand is
   smooth. */
static double pressure_integral(const canopy_profile *p, const pressure *pr, double S, double *g)
{
    size_t n = p->count;
    for (size_t i = 0; i < n; i++)
        g[i] = pressure_shape(pr, p->s[i] / S) * p->rbar[i] * p->lambda_s[i] * cos(p->phibar[i]);
    double J = 0.0;
    size_t lo = 0;
    for (size_t i = 1; i <= n; i++) {
        if (i < n && p->s[i] > p->s[i - 1]) continue;
        if (i - 1 > lo) J += quadrature(p->s, g, lo, i - 1);
        lo = i;
    }
    return J;
}

/* The profile's state at point i. */
static void state_at(const canopy_profile *p, size_t i, double *y)
{
    y[Y_RB] = p->rbar[i];
    y[Y_ZB] = p->zbar[i];
    y[Y_PHB] = p->phibar[i];
    y[Y_F] = p->r[i] * p->Ns[i];
}

/* The end conditions of the profile, each relative to its scale. */
static double end_residual(const canopy_profile *p, const geometry *geo, double L, double rscale)
{
    size_t e = p->count - 1;
    /* the cords (17)-(18): rbar_C = L sin beta, phibar_C = beta + pi/2, as
       rbar_C + L cos phibar_C = 0 (bc.c), which stays well conditioned as
       the cords become horizontal (beta -> pi/2) */
    double res = fabs(p->rbar[0] + L * cos(p->phibar[0])) / L;
    if (geo->rE == 0.0) { /* a regular apex on the axis */
        res = fmax(res, fabs(p->rbar[e]) / rscale);
        res = fmax(res, fabs(p->phibar[e]));
    } else {
        double P = 2.0 * M_PI * p->r[0] * p->Ns[0] * sin(p->phibar[0]);
        double R = 2.0 * M_PI * p->r[e] * p->Ns[e] * sin(p->phibar[e]);
        res = fmax(res, fabs(p->rbar[e] - geo->rE) / rscale);
        /* the reaction relative to the larger of the forces that meet at
           the ring: the load, or the meridional force 2 pi F_E, which the
           pressure makes far larger than P on a strongly inflated canopy
           (there R / (2 pi F_E) = sin phibar_E, the condition itself) */
        res = fmax(res, fabs(R) / fmax(P, 2.0 * M_PI * fabs(p->r[e] * p->Ns[e])));
    }
    return res;
}

/* What the passes share. */
typedef struct {
    canopy_solver *S;
    meridian *mer;
    const double *scale;
    double apex_r;        /* radius below which a point is the apex */
    double modulus;       /* of the material law, for the growth rate */
    double refine_above;  /* mismatch above which an interval is refined */
    size_t n_fine;        /* points of the finer profile */
    canopy_profile *fine; /* made when first needed */
    const double *g;      /* quadrature samples of J on the coarse profile */
    int fit;              /* accumulate the least-squares correction of p0 */
    double rr, rpsi;      /* sum psi^2 and sum mismatch * psi (scaled) */
    char why[ERRMSG_LEN]; /* check_span's (not on its stack: it recurses) */
} vctx;

/* Integrates the span [s_i, s_j] of profile p from its state at s_i with
   pressure p0: *d the largest scaled mismatch at s_j, *comp its component,
   *Jpart the pressure force -Delta(F sin phibar) / p0. */
static int interval(vctx *c, const canopy_profile *p, size_t i, size_t j, double p0, double *d,
                    int *comp, double *Jpart, char *why)
{
    double y0[NY], y1[NY], yout[NYS];
    state_at(p, i, y0);
    state_at(p, j, y1);
    int st =
        meridian_segment(c->mer, p0, p->s[i], p->s[j], y0, yout, c->fit, NULL, 0, NULL, NULL, why);
    if (st != CANOPY_SUCCESS) return st;
    if (c->fit) {
        /* d yout / d p0 of (rbar, phibar, F), against the mismatch */
        static const int comps[3] = {Y_RB, Y_PHB, Y_F};
        for (int k = 0; k < 3; k++) {
            double psi = yout[Y_PSI + k] / c->scale[comps[k]];
            c->rr += psi * psi;
            c->rpsi += (yout[comps[k]] - y1[comps[k]]) / c->scale[comps[k]] * psi;
        }
    }
    *Jpart = -(yout[Y_F] * sin(yout[Y_PHB]) - y0[Y_F] * sin(y0[Y_PHB])) / p0;
    *d = 0.0;
    *comp = 0;
    for (int k = 0; k < NY; k++) {
        double dk = fabs(yout[k] - y1[k]) / c->scale[k];
        if (!(dk <= *d)) *d = isnan(dk) ? HUGE_VAL : dk, *comp = k;
    }
    return CANOPY_SUCCESS;
}

/* The interval [a, b] of the coarse profile checked on the intervals of the
   finer profile inside it (their largest mismatch, the sum of their J).
   Boundary layers narrower than the coarse spacing (at small N_s the
   solutions grow like exp(sqrt(E h / (r N_s)) s), formulation.md section 3)
   amplify the profile's own rounding over one coarse interval beyond any
   bound; over a fine one they do not. */
static int refined(vctx *c, double a, double b, double p0, double *d, int *comp, double *s_at,
                   double *Jpart, char *why)
{
    if (!c->fine && !(c->fine = canopy_solver_profile(c->S, c->n_fine)))
        return set_error(why, CANOPY_ENOMEM, "cannot sample the finer profile");
    const canopy_profile *f = c->fine;
    double tol = 1e-12 * f->s[f->count - 1];
    *d = 0.0, *Jpart = 0.0, *comp = 0, *s_at = a;
    for (size_t j = 0; j + 1 < f->count; j++) {
        if (f->s[j] < a - tol || f->s[j + 1] > b + tol || !(f->s[j + 1] > f->s[j])) continue;
        if (!(f->r[j] > c->apex_r) || !(f->r[j + 1] > c->apex_r)) continue;
        double dj, Jj;
        int cj, st = interval(c, f, j, j + 1, p0, &dj, &cj, &Jj, why);
        if (st != CANOPY_SUCCESS) return st;
        *Jpart += Jj;
        if (!(dj <= *d)) *d = dj, *comp = cj, *s_at = f->s[j];
    }
    return CANOPY_SUCCESS;
}

/* The growth of the linearised meridian equations over the profile
   interval [s_i, s_{i+1}]: the rate (E / (F r))^(1/2), F = r N_s, of
   formulation.md section 3 (shoot_kappa), the larger of its ends, times the
   length. */
static double growth(const vctx *c, const canopy_profile *p, size_t i)
{
    double k = 0.0;
    for (size_t j = i; j <= i + 1; j++)
        k = fmax(k, sqrt(c->modulus / fmax(fabs(p->r[j] * p->Ns[j]) * p->r[j], DBL_MIN)));
    return k * (p->s[i + 1] - p->s[i]);
}

/* Checks the profile interval [s_i, s_{i+1}] into info and the sum of J: an
   interval whose mismatch exceeds c->refine_above, or whose integration
   breaks down, is checked again on the finer profile (refined). */
static int check_interval(vctx *c, const canopy_profile *p, size_t i, canopy_verify_info *info,
                          double *sum)
{
    char why[ERRMSG_LEN];
    double d = HUGE_VAL, Jpart = 0.0, s_at = p->s[i];
    int comp = 0;
    info->intervals++;
    int st = interval(c, p, i, i + 1, info->pressure, &d, &comp, &Jpart, why);
    if (st != CANOPY_SUCCESS && st != CANOPY_ENOMEM && st != CANOPY_ESUNDIALS) d = HUGE_VAL;
    if (st == CANOPY_SUCCESS ? !(d <= c->refine_above) : d == HUGE_VAL)
        st = refined(c, p->s[i], p->s[i + 1], info->pressure, &d, &comp, &s_at, &Jpart, why);
    if (st == CANOPY_ENOMEM || st == CANOPY_ESUNDIALS) {
        snprintf(info->message, sizeof info->message, "%.250s", why);
        return st;
    }
    if (st != CANOPY_SUCCESS) {
        if (info->failed++ == 0)
            snprintf(info->message, sizeof info->message, "interval [%.9g, %.9g]: %.200s", p->s[i],
                     p->s[i + 1], why);
        d = HUGE_VAL;
    }
    *sum += Jpart;
    if (!(d <= info->ode_defect) && isfinite(info->ode_defect)) {
        info->ode_defect = d;
        info->s = s_at;
        info->component = comp;
    }
    return CANOPY_SUCCESS;
}

/* Checks the span [s_i, s_j] of growth G into info and the sum of J. A
   mismatch made inside the span reaches its end damped by at most exp(-G),
   so a span within c->refine_above exp(-G) holds all of its intervals within
   c->refine_above; a span that is not is checked as its two halves (by
   growth), each in the same way, down to single intervals
   (check_interval). */
static int check_span(vctx *c, const canopy_profile *p, size_t i, size_t j, double G,
                      canopy_verify_info *info, double *sum)
{
    if (j == i + 1) return check_interval(c, p, i, info, sum);
    double d, Jpart, rr = c->rr, rpsi = c->rpsi;
    int comp, st = interval(c, p, i, j, info->pressure, &d, &comp, &Jpart, c->why);
    if (st == CANOPY_ENOMEM || st == CANOPY_ESUNDIALS) {
        snprintf(info->message, sizeof info->message, "%.250s", c->why);
        return st;
    }
    info->intervals++;
    if (st == CANOPY_SUCCESS && d <= c->refine_above * exp(-G)) {
        *sum += Jpart;
        if (!(d <= info->ode_defect))
            info->ode_defect = d, info->s = p->s[i], info->component = comp;
        return CANOPY_SUCCESS;
    }
    c->rr = rr, c->rpsi = rpsi; /* the fit takes the halves instead */
    size_t m = i + 1;
    double Ga = growth(c, p, i);
    while (m + 1 < j && Ga + growth(c, p, m) <= 0.5 * G)
        Ga += growth(c, p, m++);
    st = check_span(c, p, i, m, Ga, info, sum);
    return st == CANOPY_SUCCESS ? check_span(c, p, m, j, fmax(G - Ga, 0.0), info, sum) : st;
}

/* Re-integrates the profile with pressure info->pressure and records the
   largest mismatch in info. Consecutive intervals are taken together as
   one span while the growth over it stays below SPAN_GROWTH (check_span).
   With J (not NULL), also integrates the pressure force: J receives the sum
   of the spans' J, the intervals not integrated (the apex) contributing
   their share of the quadrature. */
static int pass(vctx *c, const canopy_profile *p, canopy_verify_info *info, double *J)
{
    size_t n = p->count;
    const double *g = c->g;
    double sum = 0.0;
    info->intervals = info->failed = 0;
    info->ode_defect = 0.0;
    info->message[0] = '\0';
    for (size_t i = 0; i + 1 < n;) {
        if (!(p->s[i + 1] > p->s[i])) { /* an interface, written twice */
            i++;
            continue;
        }
        if (!(p->r[i] > c->apex_r) || !(p->r[i + 1] > c->apex_r)) { /* the apex */
            sum += i >= 1 && p->s[i] > p->s[i - 1]
                       ? last_interval(p->s, g, i + 1)
                       : 0.5 * (p->s[i + 1] - p->s[i]) * (g[i] + g[i + 1]);
            i++;
            continue;
        }
        size_t j = i + 1;
        double G = growth(c, p, i);
        while (j + 1 < n && p->s[j + 1] > p->s[j] && p->r[j + 1] > c->apex_r) {
            double gj = growth(c, p, j);
            if (!(G + gj <= SPAN_GROWTH)) break;
            G += gj, j++;
        }
        int st = check_span(c, p, i, j, G, info, &sum);
        if (st != CANOPY_SUCCESS) return st;
        i = j;
    }
    if (J) *J = sum;
    return CANOPY_SUCCESS;
}

static int check(canopy_solver *S, const canopy_profile *p, size_t n_req, canopy_verify_info *info,
                 geometry *geo, material *mat, pressure *pr, meridian **mer, double *g,
                 canopy_profile **fine, char *err)
{
    const canopy_scene *sc = S->scene;
    int st = geometry_init(geo, sc, err);
    if (st != CANOPY_SUCCESS) return st;
    material_init(mat, sc);
    if ((st = pressure_init(pr, sc, err)) != CANOPY_SUCCESS) return st;

    size_t n = p->count;
    double rscale = 0.0, Fscale = 0.0;
    for (size_t i = 0; i < n; i++) {
        double r;
        geometry_eval(geo, geometry_t_at(geo, p->s[i]), NULL, &r, NULL, NULL, NULL, NULL);
        rscale = fmax(rscale, fabs(r));
        Fscale = fmax(Fscale, fabs(p->r[i] * p->Ns[i]));
    }
    if (!(rscale > 0.0) || !(Fscale > 0.0) || !isfinite(Fscale)) {
        info->defect = info->ode_defect = info->end_defect = HUGE_VAL;
        snprintf(info->message, sizeof info->message, "the profile has no meridional force");
        return CANOPY_SUCCESS;
    }
    const double scale[NY] = {rscale, rscale, 1.0, Fscale};

    solver_settings set = sc->solver;
    set.rtol = fmax(RTOL_FACTOR * sc->solver.rtol, RTOL_FLOOR);
    set.atol = ATOL_FACTOR * set.rtol * fmin(fmin(rscale, Fscale), 1.0);
    if (!(*mer = meridian_alloc(geo, mat, pr, &set, err))) return CANOPY_ESUNDIALS;

    /* P and p0 from the profile (header comment) */
    size_t e = n - 1;
    info->load = 2.0 * M_PI * p->r[0] * p->Ns[0] * sin(p->phibar[0]);
    double R = geo->rE == 0.0 ? 0.0 : 2.0 * M_PI * p->r[e] * p->Ns[e] * sin(p->phibar[e]);
    info->end_defect = end_residual(p, geo, sc->L, rscale);
    double J = pressure_integral(p, pr, geo->S, g);
    vctx c = {S,
              *mer,
              scale,
              APEX_R * rscale,
              mat->law.modulus,
              REFINE_ABOVE * CANOPY_VERIFY_FACTOR * sc->solver.rtol,
              REFINE * (n_req - 1) + 1,
              NULL,
              g,
              0,
              0.0,
              0.0,
              ""};
    if (pr->dist == PRES_UNIFORM) {
        J = 0.5 * (p->rbar[0] * p->rbar[0] - p->rbar[e] * p->rbar[e]);
        info->pressure = (info->load - R) / (2.0 * M_PI * J);
        st = pass(&c, p, info, NULL);
    } else {
        /* the quadrature misses boundary layers narrower than the profile's
           spacing; the re-integrated intervals do not, so a first pass
           measures J on them and a second one checks with its p0 */
        info->pressure = (info->load - R) / (2.0 * M_PI * J);
        st = pass(&c, p, info, &J);
        if (st == CANOPY_SUCCESS && info->failed == 0) {
            info->pressure = (info->load - R) / (2.0 * M_PI * J);
            st = pass(&c, p, info, NULL);
        }
        /* each interval starts from the profile, and where the load is a
           small difference of pressure forces (a table that pushes part of
           the canopy towards the load) the mismatches that add up in J
           leave p0 off by more than the bound allows: then p0 is the one
           for which the profile is nearest to a trajectory, by least
           squares on the intervals' mismatches and d/dp0 (FIT_PASSES Gauss-
           Newton passes), and a last pass checks with it */
        for (int k = 0; k < FIT_PASSES && st == CANOPY_SUCCESS && info->failed == 0 &&
                        !(info->ode_defect <= CANOPY_VERIFY_FACTOR * sc->solver.rtol);
             k++) {
            c.fit = 1, c.rr = c.rpsi = 0.0;
            st = pass(&c, p, info, NULL);
            c.fit = 0;
            if (st != CANOPY_SUCCESS || info->failed > 0 || !(c.rr > 0.0)) break;
            info->pressure -= c.rpsi / c.rr;
            st = pass(&c, p, info, NULL);
        }
    }
    *fine = c.fine;
    if (st != CANOPY_SUCCESS) return set_error(err, st, "%s", info->message);
    info->defect = fmax(info->ode_defect, info->end_defect);
    return CANOPY_SUCCESS;
}

int canopy_verify_detail(canopy_solver *S, size_t n, canopy_verify_info *info)
{
    if (!S || !info) return CANOPY_EINVAL;
    memset(info, 0, sizeof *info);
    info->defect = info->ode_defect = info->end_defect = HUGE_VAL;
    canopy_profile *p = canopy_solver_profile(S, n);
    if (!p) return CANOPY_EINVAL;
    info->defect = info->ode_defect = info->end_defect = 0.0;

    geometry geo;
    material mat;
    pressure pr;
    meridian *mer = NULL;
    memset(&geo, 0, sizeof geo);
    memset(&pr, 0, sizeof pr);
    double *g = malloc(p->count * sizeof *g);
    char err[ERRMSG_LEN] = "";
    canopy_profile *fine = NULL;
    int st = g ? check(S, p, n, info, &geo, &mat, &pr, &mer, g, &fine, err) : CANOPY_ENOMEM;
    if (st != CANOPY_SUCCESS) {
        info->defect = info->ode_defect = info->end_defect = HUGE_VAL;
        snprintf(info->message, sizeof info->message, "%s", err[0] ? err : "out of memory");
    } else if (info->failed == 0 && info->intervals > 0) {
        snprintf(info->message, sizeof info->message, "largest mismatch in %s at s = %.9g",
                 component_names[info->component], info->s);
    }
    meridian_free(mer);
    pressure_free(&pr);
    geometry_free(&geo);
    free(g);
    canopy_profile_free(fine);
    canopy_profile_free(p);
    return st;
}

int canopy_verify(canopy_solver *S, double *defect)
{
    if (!defect) return CANOPY_EINVAL;
    canopy_verify_info info;
    int st = canopy_verify_detail(S, CANOPY_VERIFY_POINTS, &info);
    *defect = info.defect;
    return st;
}

double canopy_verify_bound(const canopy_solver *S)
{
    return S ? CANOPY_VERIFY_FACTOR * S->scene->solver.rtol : NAN;
}
