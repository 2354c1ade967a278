/*
 * The canopy without a hole (Section 4.4). At the apex E the membrane is flat
 * and equibiaxial, (45) and (50): lambda_s = lambda_theta = lambda_a and
 * N_s = N_theta = N_a, with the Laplace law 2 kappa N_a / lambda_a = p
 * (formulation.md section 4, identity 3) for the deformed apex curvature
 * kappa. Near the apex the deformed meridian is the spherical cap of that
 * curvature; the parabola (46)-(48) is its second-order form, with
 * a = -kappa/2, b = 0, and (53)-(54) are the Laplace law.
 *
 * The cap is used from E down to the point Q where phibar = apex_eps_phi;
 * there it hands over to the meridian ODE, integrated down to the skirt C
 * where the cord conditions (17)-(21) close the problem. The unknowns are
 * (lambda_a, p0). Integrating away from the apex keeps the singular
 * solutions of the apex decaying; multiple shooting handles the growing modes
 * of the upper taut zone (formulation.md section 5). The cap's error is of
 * relative order phibar_Q^2 and vanishes with apex_eps_phi. The cold start
 * (from the same canopy with a small hole) is in continuation.c.
 */
#include "apex.h"

#include <math.h>

/* The equibiaxial stress resultant N_a at stretch la (taut law with
   lambda_s = lambda_theta), and dN_a/dla, by Newton on lambda_s(N, la) = la. */
static int apex_stress(const material *m, double la, double *N, double *dN)
{
    double x = (la - 1.0) * (m->model == MAT_HOOKE ? m->Et / (1.0 - m->nut) : 2.0 * m->law.modulus);
    for (int it = 0; it < 100; it++) {
        double ls, Nt, d[4];
        if (material_taut(m, x, la, &ls, &Nt, d) != 0 || !(d[0] > 0.0)) return -1;
        double dx = (ls - la) / d[0];
        x -= dx;
        *dN = (1.0 - d[1]) / d[0];
        if (fabs(dx) <= 1e-15 * fabs(x) + 1e-300) break;
    }
    *N = x;
    return isfinite(x) ? 0 : -1;
}

int apex_state(const canopy_solver *S, double la, double p0, double s, double *y, double *dla,
               double *dp)
{
    double N, dN, r, fE = pressure_shape(&S->model.pr, 1.0);
    if (!(la > 0.0) || apex_stress(&S->model.mat, la, &N, &dN) != 0 || !(N > 0.0) || !(p0 > 0.0))
        return -1;
    geometry_eval(&S->model.geo, geometry_t_at(&S->model.geo, s), NULL, &r, NULL, NULL, NULL, NULL);
    double pa = p0 * fE, kappa = pa * la / (2.0 * N), rb = la * r, x = kappa * rb;
    if (!(x < 1.0)) return -1;
    y[Y_RB] = rb;
    y[Y_ZB] = 0.0;
    y[Y_PHB] = asin(x);
    y[Y_F] = N * r;
    if (dla) {
        double dk = pa / (2.0 * N) - pa * la * dN / (2.0 * N * N);
        dla[0] = r;
        dla[1] = (dk * rb + kappa * r) / sqrt(1.0 - x * x);
        dla[2] = r * dN;
    }
    if (dp) {
        double dk = fE * la / (2.0 * N);
        dp[0] = 0.0;
        dp[1] = dk * rb / sqrt(1.0 - x * x);
        dp[2] = 0.0;
    }
    return 0;
}

int apex_values(const canopy_solver *S, double la, double p0, double *N, double *kappa)
{
    double dN;
    if (apex_stress(&S->model.mat, la, N, &dN) != 0 || !(*N > 0.0)) return -1;
    *kappa = p0 * pressure_shape(&S->model.pr, 1.0) * la / (2.0 * *N);
    return 0;
}

double apex_small_load_stretch(const canopy_solver *S, double p0)
{
    const geometry *g = &S->model.geo;
    double zt, rt, ztt, rtt, N, dN;
    geometry_eval(g, g->t1, NULL, NULL, &zt, &rt, &ztt, &rtt);
    const double k0 = fabs(zt * rtt - rt * ztt) / pow(zt * zt + rt * rt, 1.5);
    const double pa = p0 * pressure_shape(&S->model.pr, 1.0);
    if (!(k0 > 0.0) || !isfinite(k0) || !(pa > 0.0)) return NAN;
    /* Newton on N(la) = pa la^2 / (2 k0) from la = 1 + that N in units of
       the modulus */
    double la = 1.0 + pa / (2.0 * k0);
    for (int it = 0; it < 50; it++) {
        if (apex_stress(&S->model.mat, la, &N, &dN) != 0) return NAN;
        double f = N - pa * la * la / (2.0 * k0), df = dN - pa * la / k0;
        if (!(df > 0.0)) return NAN;
        double d = f / df;
        la -= d;
        if (!(la > 1.0)) return NAN;
        if (fabs(d) <= 1e-14 * la) return la;
    }
    return NAN;
}

double apex_handover(const canopy_solver *S, double la, double p0)
{
    double N, kappa, eta;
    if (apex_values(S, la, p0, &N, &kappa) != 0) return 0.5 * S->model.geo.S;
    /* phibar = asin(kappa la r(S - eta)) = eps: fixed point on eta */
    double target = sin(S->model.set.apex_eps_phi) / (kappa * la);
    eta = target;
    for (int it = 0; it < 20; it++) {
        double r;
        if (eta > 0.5 * S->model.geo.S) eta = 0.5 * S->model.geo.S;
        geometry_eval(&S->model.geo, geometry_t_at(&S->model.geo, S->model.geo.S - eta), NULL, &r,
                      NULL, NULL, NULL, NULL);
        eta *= target / r;
    }
    return S->model.geo.S - fmin(eta, 0.5 * S->model.geo.S);
}

/* The cap between E and Q of the solution (la, p0) handing over at sQ, as
   states with zbar measured from Q, in the order of s given (descending from
   E). */
int apex_sample_cap(const canopy_solver *S, double la, double p0, double sQ, const double *sout,
                    size_t n, sample_fn fn, void *user)
{
    double N, kappa, yQ[NY], y[NY];
    if (apex_values(S, la, p0, &N, &kappa) != 0 || apex_state(S, la, p0, sQ, yQ, NULL, NULL) != 0)
        return CANOPY_EINTEGRATE;
    meridian_set_apex(S->model.mer, N, la);
    for (size_t i = 0; i < n; i++) {
        double r;
        geometry_eval(&S->model.geo, geometry_t_at(&S->model.geo, sout[i]), NULL, &r, NULL, NULL,
                      NULL, NULL);
        y[Y_RB] = la * r;
        y[Y_PHB] = asin(fmin(kappa * y[Y_RB], 1.0));
        y[Y_F] = N * r;
        y[Y_ZB] = (cos(y[Y_PHB]) - cos(yQ[Y_PHB])) / kappa;
        if (fn(user, sout[i], y, ZONE_TAUT)) return CANOPY_SUCCESS;
    }
    return CANOPY_SUCCESS;
}

double apex_cap_height(const canopy_solver *S, double la, double p0, double sQ)
{
    double N, kappa, yQ[NY];
    if (apex_values(S, la, p0, &N, &kappa) != 0 || apex_state(S, la, p0, sQ, yQ, NULL, NULL) != 0)
        return NAN;
    return (1.0 - cos(yQ[Y_PHB])) / kappa;
}
