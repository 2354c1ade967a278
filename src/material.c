/*
 * Material laws of the membrane, in the form the meridian ODE needs them:
 * lambda_s and N_theta at given (N_s, lambda_theta) in a taut zone, and
 * lambda_s at given N_s in a wrinkle zone (N_theta = N_cr).
 *
 *   Hookean, isotropic (14)-(16) and orthotropic (37)-(39): closed form.
 *   Neo-Hookean (40)-(43): (41) and (43) are inverted to full precision by a
 *   safeguarded Newton iteration on a bracket (both are strictly increasing
 *   in lambda_s); for N_cr < 0 the pseudo hoop stretch solving (42) = N_cr is
 *   found the same way.
 */
#include "material.h"

#include <math.h>

/* Root of an increasing function f(x) = target on (0, inf): the bracket is
   grown geometrically from x = 1 (the step squares each time, so even
   |target| = 1e100 is bracketed in a few dozen evaluations), then Newton's
   method runs inside it, falling back to bisection (geometric while the
   bracket spans more than a factor 4) whenever a step leaves the bracket.
   Returns 0 with the root to within an ulp or two, or -1 when the target is
   not finite, no bracket exists in [X_MIN, X_MAX], or the iteration does not
   settle in MAX_ITERS steps. The functions here satisfy
   f(x) -> -inf as x -> 0 and f(x) ~ x as x -> inf, so -1 means overflow. */
typedef double (*increasing_fn)(double x, const void *ctx, double *dfdx);

#define X_MIN 1e-100
#define X_MAX 1e100
#define MAX_ITERS 400

static int solve_increasing(increasing_fn f, const void *ctx, double target, double *x)
{
    if (!isfinite(target)) return -1;
    double lo = 1.0, hi = 1.0, d, step = 2.0;
    while (!(f(lo, ctx, &d) <= target)) {
        hi = lo;
        lo /= step;
        step = fmin(step * step, 1e10);
        if (lo < X_MIN) return -1;
    }
    step = 2.0;
    if (target > hi) hi = target; /* f(x) < x: the root lies above target */
    while (!(f(hi, ctx, &d) >= target)) {
        lo = hi;
        hi *= step;
        step = fmin(step * step, 1e10);
        if (hi > X_MAX) return -1;
    }
    double xv = fmin(fmax(*x, lo), hi);
    if (!(xv > 0.0)) xv = sqrt(lo * hi);
    for (int it = 0; it < MAX_ITERS; it++) {
        double fx = f(xv, ctx, &d) - target;
        if (isnan(fx)) return -1;
        if (fx == 0.0) {
            *x = xv;
            return 0;
        }
        if (fx < 0.0)
            lo = xv;
        else
            hi = xv;
        double xn = xv - fx / d;
        if (!(xn > lo && xn < hi)) xn = hi > 4.0 * lo ? sqrt(lo * hi) : 0.5 * (lo + hi);
        /* converged: a Newton step of an ulp or two, or a bracket of adjacent
           doubles (bisection then returns one of its ends) */
        if (fabs(xn - xv) <= 4.5e-16 * xv || !(xn > lo && xn < hi)) {
            *x = xn;
            return 0;
        }
        xv = xn;
    }
    return -1;
}

/* (41): N_s(lambda_s) at fixed lambda_theta, per unit 2Ch. */
static double nh_Ns(double ls, const void *ctx, double *d)
{
    double lt = *(const double *)ctx;
    double q = 1.0 / (ls * ls * ls * lt * lt);
    *d = 1.0 + 3.0 * q / ls;
    return ls - q;
}

/* (43): N_s(lambda_s) in an ideal wrinkle zone, per unit 2Ch. */
static double nh_Ns_wrinkled(double ls, const void *ctx, double *d)
{
    (void)ctx;
    *d = 1.0 + 2.0 / (ls * ls * ls);
    return ls - 1.0 / (ls * ls);
}

/* (42): N_theta(lambda_theta) at fixed lambda_s, per unit 2Ch. */
static double nh_Nt(double lt, const void *ctx, double *d)
{
    double ls = *(const double *)ctx;
    double q = 1.0 / (ls * ls * lt * lt * lt);
    *d = 1.0 + 3.0 * q / lt;
    return lt - q;
}

/* Nearly ideal neo-Hookean wrinkle zone: N_s along the curve N_theta = N_cr,
   as a function of lambda_s (the pseudo hoop stretch solves (42) = N_cr). */
typedef struct {
    double Ncr2; /* N_cr / 2Ch */
} nh_wrinkle_ctx;

static double nh_Ns_on_Ncr(double ls, const void *vctx, double *d)
{
    const nh_wrinkle_ctx *c = vctx;
    double lt = 1.0, dummy;
    if (solve_increasing(nh_Nt, &ls, c->Ncr2, &lt) != 0) {
        *d = NAN; /* makes the outer iteration bisect and, if it persists, fail */
        return NAN;
    }
    /* implicit derivative of lt along N_theta = N_cr */
    double q = 1.0 / (ls * ls * lt * lt * lt);
    double dNt_dlt = 1.0 + 3.0 * q / lt, dNt_dls = 2.0 * q / ls;
    double dlt_dls = -dNt_dls / dNt_dlt;
    double Ns = nh_Ns(ls, &lt, &dummy);
    double qs = 1.0 / (ls * ls * ls * lt * lt);
    *d = 1.0 + 3.0 * qs / ls + 2.0 * qs / lt * dlt_dls;
    return Ns;
}

static int builtin_taut(double Ns, double lt, double *ls, double *Nt, double d[4], const void *user)
{
    const material *m = user;
    if (m->model == MAT_NEO_HOOKE) {
        if (!(lt > 0.0)) return -1;
        double c2 = 2.0 * m->Ch, x = 1.0, dummy;
        if (solve_increasing(nh_Ns, &lt, Ns / c2, &x) != 0) return -1;
        double q = 1.0 / (x * x * x * lt * lt);   /* lambda_s^-3 lambda_theta^-2 */
        double qt = 1.0 / (x * x * lt * lt * lt); /* lambda_s^-2 lambda_theta^-3 */
        double fs = c2 * (1.0 + 3.0 * q / x), fl = c2 * 2.0 * q / lt;
        double Nt_ls = c2 * 2.0 * qt / x, Nt_lt = c2 * (1.0 + 3.0 * qt / lt);
        *ls = x;
        *Nt = c2 * nh_Nt(lt, &x, &dummy);
        d[0] = 1.0 / fs;
        d[1] = -fl / fs;
        d[2] = Nt_ls * d[0];
        d[3] = Nt_lt + Nt_ls * d[1];
        return 0;
    }
    double w = 1.0 - m->nus * m->nut;
    /* (37) solved for lambda_s; (38) with it, reduced to the form of
       formulation.md section 2: N_theta = E_t (lt - 1) + nu_t (E_t/E_s) N_s */
    *ls = w * Ns / m->Es - m->nus * lt + 1.0 + m->nus;
    *Nt = m->Et * (lt - 1.0) + m->nut * m->Et / m->Es * Ns;
    d[0] = w / m->Es;
    d[1] = -m->nus;
    d[2] = m->nut * m->Et / m->Es;
    d[3] = m->Et;
    return *ls > 0.0 ? 0 : -1;
}

static int builtin_wrinkled(double Ns, double Ncr, double *ls, double *dls, const void *user)
{
    const material *m = user;
    (void)Ncr; /* m->Ncr, the same value */
    if (m->model == MAT_NEO_HOOKE) {
        double c2 = 2.0 * m->Ch, x = 1.0, d;
        int st;
        if (m->Ncr == 0.0) {
            st = solve_increasing(nh_Ns_wrinkled, NULL, Ns / c2, &x);
            if (st == 0) nh_Ns_wrinkled(x, NULL, &d);
        } else {
            nh_wrinkle_ctx ctx = {m->Ncr / c2};
            st = solve_increasing(nh_Ns_on_Ncr, &ctx, Ns / c2, &x);
            if (st == 0) nh_Ns_on_Ncr(x, &ctx, &d);
        }
        if (st != 0) return -1;
        *ls = x;
        *dls = 1.0 / (c2 * d);
        return 0;
    }
    /* (16), (39) */
    *ls = 1.0 + (Ns - m->Es / m->Et * m->nus * m->Ncr) / m->Es;
    *dls = 1.0 / m->Es;
    return *ls > 0.0 ? 0 : -1;
}

void material_init(material *m, const canopy_scene *sc)
{
    m->model = sc->model;
    if (!isnan(sc->Es_h)) {
        m->Es = sc->Es_h, m->Et = sc->Etheta_h, m->nus = sc->nu_s, m->nut = sc->nu_theta;
    } else {
        m->Es = m->Et = sc->Eh;
        m->nus = m->nut = sc->nu;
    }
    m->Ch = sc->C_h;
    m->Ncr = sc->N_cr;
    if (sc->model == MAT_USER) {
        m->law = sc->law;
        return;
    }
    m->law.taut = NULL, m->law.wrinkled = NULL; /* the built-ins, see material_taut */
    m->law.modulus = m->model == MAT_NEO_HOOKE ? 6.0 * m->Ch : fmax(m->Es, m->Et);
    m->law.user = NULL;
}

/* A user's law, or the built-in one, which keeps the same contract (the
   callbacks of canopy_material_law) with the material record as its data. */
int material_taut(const material *m, double Ns, double lt, double *ls, double *Nt, double d[4])
{
    if (m->model == MAT_USER) return m->law.taut(Ns, lt, ls, Nt, d, m->law.user) == 0 ? 0 : -1;
    return builtin_taut(Ns, lt, ls, Nt, d, m);
}

int material_wrinkled(const material *m, double Ns, double *ls, double *dls)
{
    if (m->model == MAT_USER)
        return m->law.wrinkled(Ns, m->Ncr, ls, dls, m->law.user) == 0 ? 0 : -1;
    return builtin_wrinkled(Ns, m->Ncr, ls, dls, m);
}
