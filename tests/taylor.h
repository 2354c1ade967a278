/*
 * Taylor's limit of a flat canopy with a vent (G. I. Taylor, "On the shapes
 * of parachutes", 1963; formulation.md section 8), solved on its own, with
 * none of canopy's code: the reference that the flat canopy approaches as
 * E h grows at fixed load.
 *
 * With zero hoop force and an inextensible meridian (lambda_s = 1) the
 * meridional force per radian F is constant and, in the undeformed
 * arclength s from the skirt (s = 0) to the vent (s = S = R - r_vent),
 *
 *     d rbar/ds = -cos phibar,  d zbar/ds = sin phibar,  d phibar/ds = -(p/F) rbar,
 *
 * with F = P / (2 pi cos beta), rbar(0) = L sin beta, phibar(0) = beta + pi/2,
 * zbar(0) = 0, and at the vent rbar(S) = r_vent, phibar(S) = 0. Constant F
 * gives the first integral 2 pi F sin phibar = P - pi p (rbar(0)^2 - rbar^2),
 * so with p = P / (pi (rbar(0)^2 - r_vent^2)) the condition rbar(S) = r_vent
 * implies phibar(S) = 0: one equation in beta, bracketed by a scan and
 * solved by bisection; classical RK4 on a uniform grid integrates it.
 *
 * Header-only (static functions): used by tests/check_taylor.c and by the
 * figure helper plots/taylor.c.
 */
#ifndef CANOPY_TAYLOR_H
#define CANOPY_TAYLOR_H

#include <math.h>
#include <stddef.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* RK4 steps over [0, S]: the error of the values below is of order
   (S / TAYLOR_STEPS)^4, about 1e-14 for S of order 1. */
#define TAYLOR_STEPS 4000

typedef struct {
    /* inputs */
    double P, L, R, r_vent; /* load, cord length, disk radius, vent radius */
    int steps;              /* RK4 steps over [0, S] (0: TAYLOR_STEPS) */
    /* the solution */
    double beta, p, F; /* cord angle to the axis, pressure, meridional force per radian */
    double rbar0;      /* deformed skirt radius L sin beta */
    double max_rbar;   /* the largest rbar (where phibar = pi/2) */
    double s_max_rbar; /* where */
    double top_height; /* zbar(S) */
    double phibar_end; /* phibar(S): 0 up to the bisection's resolution */
} taylor_shape;

static void taylor_rhs(const double y[3], double k, double dy[3])
{
    dy[0] = -cos(y[2]);
    dy[1] = sin(y[2]);
    dy[2] = -k * y[0];
}

static void taylor_step(double y[3], double k, double h)
{
    double k1[3], k2[3], k3[3], k4[3], t[3];
    taylor_rhs(y, k, k1);
    for (int i = 0; i < 3; i++)
        t[i] = y[i] + 0.5 * h * k1[i];
    taylor_rhs(t, k, k2);
    for (int i = 0; i < 3; i++)
        t[i] = y[i] + 0.5 * h * k2[i];
    taylor_rhs(t, k, k3);
    for (int i = 0; i < 3; i++)
        t[i] = y[i] + h * k3[i];
    taylor_rhs(t, k, k4);
    for (int i = 0; i < 3; i++)
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* p and F for the cord angle beta (the first integral). */
static void taylor_loads(const taylor_shape *t, double beta, double *p, double *F)
{
    double rb0 = t->L * sin(beta);
    *p = t->P / (M_PI * (rb0 * rb0 - t->r_vent * t->r_vent));
    *F = t->P / (2.0 * M_PI * cos(beta));
}

/* The meridian for cord angle beta: the end state y = (rbar, zbar, phibar)
   at S, and, if out is not NULL, the maximum of rbar (at phibar = pi/2,
   located inside its step by bisection on a single RK4 step). Returns -1
   when the trajectory curls back (phibar < -pi/2) or reaches the axis. */
static int taylor_shoot(const taylor_shape *t, double beta, double y[3], taylor_shape *out)
{
    const int n = t->steps > 0 ? t->steps : TAYLOR_STEPS;
    double p, F, S = t->R - t->r_vent, h = S / n;
    taylor_loads(t, beta, &p, &F);
    double k = p / F;
    y[0] = t->L * sin(beta), y[1] = 0.0, y[2] = beta + 0.5 * M_PI;
    if (out) out->max_rbar = y[0], out->s_max_rbar = 0.0;
    for (int i = 0; i < n; i++) {
        double y0[3] = {y[0], y[1], y[2]};
        taylor_step(y, k, h);
        if (y[2] < -0.5 * M_PI || y[0] <= 0.0) return -1;
        if (out && y0[2] >= 0.5 * M_PI && y[2] < 0.5 * M_PI) {
            double a = 0.0, b = h;
            for (int it = 0; it < 200 && b - a > 1e-16 * h; it++) {
                double m = 0.5 * (a + b), ym[3] = {y0[0], y0[1], y0[2]};
                taylor_step(ym, k, m);
                if (ym[2] >= 0.5 * M_PI)
                    a = m;
                else
                    b = m;
            }
            double ym[3] = {y0[0], y0[1], y0[2]};
            taylor_step(ym, k, 0.5 * (a + b));
            out->max_rbar = ym[0];
            out->s_max_rbar = i * h + 0.5 * (a + b);
        }
    }
    return 0;
}

/* rbar(S) - r_vent, with failed trajectories counted as collapsed (-1). */
static double taylor_residual(const taylor_shape *t, double beta)
{
    double y[3];
    return taylor_shoot(t, beta, y, NULL) == 0 ? y[0] - t->r_vent : -1.0;
}

/* Solves for beta (t->P, L, R, r_vent set) and fills the solution. Returns
   0, or -1 when the scan finds no sign change. */
static int taylor_solve(taylor_shape *t)
{
    /* beta with rbar(0) = L sin beta between r_vent and min(R, L) */
    double lo = asin(fmin(t->r_vent / t->L, 1.0)) + 1e-6;
    double hi = asin(fmin(t->R / t->L, 1.0 - 1e-12));
    const int nscan = 400;
    double a = lo, fa = taylor_residual(t, a), b = NAN;
    for (int i = 1; i <= nscan; i++) {
        double x = lo + (hi - lo) * i / nscan, fx = taylor_residual(t, x);
        if ((fa < 0.0) != (fx < 0.0)) {
            b = x;
            break;
        }
        a = x, fa = fx;
    }
    if (isnan(b)) return -1;
    for (int it = 0; it < 200 && b - a > 4e-16 * b; it++) {
        double m = 0.5 * (a + b);
        if ((taylor_residual(t, m) < 0.0) == (fa < 0.0))
            a = m;
        else
            b = m;
    }
    double y[3];
    t->beta = 0.5 * (a + b);
    taylor_loads(t, t->beta, &t->p, &t->F);
    t->rbar0 = t->L * sin(t->beta);
    if (taylor_shoot(t, t->beta, y, t) != 0) return -1;
    t->top_height = y[1];
    t->phibar_end = y[2];
    return 0;
}

#endif /* CANOPY_TAYLOR_H */
