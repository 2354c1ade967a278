/*
 * The boundary conditions, in one place: how the first segment of a
 * solution starts and which two residuals close the last one.
 *
 *   Skirt start (BC_SKIRT), unknowns (lambda_theta0, p0): the cord
 *   conditions (17)-(21) and (6) with I = 0 give rb0 = r0 lambda_theta0,
 *   beta = asin(rb0 / L), phb0 = beta + pi/2, F0 = P / (2 pi cos beta).
 *   End at the ring E: lambda_theta(E) - 1 (22), and phibar(E) = 0, which is
 *   (24)-(25) R = 2 pi F_E sin(phb_E) = 0 for the F_E > 0 of every admissible
 *   trajectory. (The reaction R / P itself is no good residual: where N_s(E)
 *   is tiny it vanishes on the spurious F_E -> 0 as well, with a jump of
 *   phibar in the last interval.) The residual is sin(phb_E).
 *
 *   Ring start (BC_RING), unknowns (F_E, p0): rb = r_E, phb = 0 at E.
 *   Apex start (BC_APEX), unknowns (lambda_a, p0): the spherical cap of the
 *   Laplace law at the hand-over point Q (apex.c).
 *   Both end at the skirt C with the cords tangent to the meridian,
 *   (rb0 + L cos phb0) / L = 0 ((17)-(18)), carrying the load, 2 pi F0 sin(phb0) / P - 1 = 0 ((6),
 * I = 0).
 */
#include "bc.h"
#include "apex.h"

#include <math.h>
#include <string.h>

int skirt_state(const canopy_solver *S, double P, double lt0, double *y0, double *dy0)
{
    double L = S->model.L, rb0 = S->model.r0 * lt0;
    if (!(rb0 > 0.0) || !(rb0 < L)) return -1;
    double beta = asin(rb0 / L), cb = cos(beta);
    y0[Y_RB] = rb0;
    y0[Y_ZB] = 0.0;
    y0[Y_PHB] = beta + M_PI / 2.0;
    y0[Y_F] = P / (2.0 * M_PI * cb);
    if (dy0) {
        double dbeta = S->model.r0 / (L * cb);
        dy0[0] = S->model.r0;
        dy0[1] = dbeta;
        dy0[2] = P / (2.0 * M_PI) * sin(beta) / (cb * cb) * dbeta;
    }
    return 0;
}

int bc_start_state(const canopy_solver *S, int start, double P, const double *u0, double s0,
                   double *y0, double d[2][3], double *dP)
{
    double scratch[2][3], *dd = d ? &d[0][0] : &scratch[0][0];
    memset(dd, 0, 6 * sizeof *dd);
    if (dP) dP[0] = dP[1] = dP[2] = 0.0;
    switch (start) {
    case BC_SKIRT:
        if (skirt_state(S, P, u0[0], y0, dd) != 0) return -1;
        if (dP) dP[2] = y0[Y_F] / P;
        return 0;
    case BC_RING:
        if (!(u0[0] > 0.0)) return -1;
        y0[Y_RB] = S->model.geo.rE, y0[Y_ZB] = 0.0, y0[Y_PHB] = 0.0, y0[Y_F] = u0[0];
        dd[2] = 1.0;
        return 0;
    default:
        return apex_state(S, u0[0], u0[1], s0, y0, dd, dd + 3);
    }
}

void bc_end_residuals(const canopy_solver *S, const solution *sol, double P, const double *y,
                      const double *dy, int ncol, double *f, double *jac, double *dfdP)
{
    double rb = y[Y_RB], phb = y[Y_PHB], F = y[Y_F], sn = sin(phb), cs = cos(phb);
    if (sol->start == BC_SKIRT) {
        double rE = S->model.geo.rE;
        f[0] = rb / rE - 1.0;
        f[1] = sn;
        for (int j = 0; jac && j < ncol; j++) {
            jac[2 * j] = dy[3 * j] / rE;
            jac[2 * j + 1] = cs * dy[3 * j + 1];
        }
        if (dfdP) dfdP[0] = dfdP[1] = 0.0;
        return;
    }
    double L = S->model.L, k = 2.0 * M_PI / P;
    f[0] = (rb + L * cs) / L;
    f[1] = k * F * sn - 1.0;
    for (int j = 0; jac && j < ncol; j++) {
        const double *e = dy + 3 * j;
        jac[2 * j] = (e[0] - L * sn * e[1]) / L;
        jac[2 * j + 1] = k * (e[2] * sn + F * cs * e[1]);
    }
    if (dfdP) dfdP[0] = 0.0, dfdP[1] = -(f[1] + 1.0) / P;
}
