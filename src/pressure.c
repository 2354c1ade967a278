/*
 * The pressure distribution p(s) = p0 f(s/S) of eq. (44). Uniform pressure is
 * f = 1. A table of (chi, f) rows is interpolated by PCHIP: Fritsch-Carlson
 * slopes (weighted harmonic mean at interior knots, zero where the data turn)
 * and the three-point end rule of MATLAB's and SciPy's pchip, so that the
 * interpolant keeps the data's monotonicity and never undershoots below zero.
 */
#include "pressure.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static double end_slope(double h0, double h1, double d0, double d1)
{
    double s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
    if (s * d0 <= 0.0) return 0.0;
    if (d0 * d1 <= 0.0 && fabs(s) > 3.0 * fabs(d0)) return 3.0 * d0;
    return s;
}

static void pchip_slopes(size_t n, const double *x, const double *f, double *d)
{
    if (n == 2) {
        d[0] = d[1] = (f[1] - f[0]) / (x[1] - x[0]);
        return;
    }
    for (size_t i = 1; i + 1 < n; i++) {
        double h0 = x[i] - x[i - 1], h1 = x[i + 1] - x[i];
        double d0 = (f[i] - f[i - 1]) / h0, d1 = (f[i + 1] - f[i]) / h1;
        if (d0 * d1 <= 0.0) {
            d[i] = 0.0;
        } else {
            double w1 = 2.0 * h1 + h0, w2 = h1 + 2.0 * h0;
            d[i] = (w1 + w2) / (w1 / d0 + w2 / d1);
        }
    }
    d[0] = end_slope(x[1] - x[0], x[2] - x[1], (f[1] - f[0]) / (x[1] - x[0]),
                     (f[2] - f[1]) / (x[2] - x[1]));
    d[n - 1] = end_slope(x[n - 1] - x[n - 2], x[n - 2] - x[n - 3],
                         (f[n - 1] - f[n - 2]) / (x[n - 1] - x[n - 2]),
                         (f[n - 2] - f[n - 3]) / (x[n - 2] - x[n - 3]));
}

int pressure_init(pressure *pr, const canopy_scene *sc, char *err)
{
    memset(pr, 0, sizeof *pr);
    pr->tau = 1.0;
    pr->dist = sc->distribution;
    pr->fn = sc->pressure_fn;
    pr->user = sc->pressure_user;
    if (pr->dist != PRES_TABLE) return CANOPY_SUCCESS;
    const table *tb = &sc->pressure_table;
    pr->n = tb->n;
    pr->x = malloc(pr->n * sizeof(double));
    pr->f = malloc(pr->n * sizeof(double));
    pr->d = malloc(pr->n * sizeof(double));
    if (!pr->x || !pr->f || !pr->d) {
        pressure_free(pr);
        return set_error(err, CANOPY_ENOMEM, "out of memory for the pressure table");
    }
    memcpy(pr->x, tb->x, pr->n * sizeof(double));
    memcpy(pr->f, tb->y, pr->n * sizeof(double));
    pchip_slopes(pr->n, pr->x, pr->f, pr->d);
    return CANOPY_SUCCESS;
}

void pressure_free(pressure *pr)
{
    free(pr->x), free(pr->f), free(pr->d);
    pr->x = pr->f = pr->d = NULL;
}

/* PCHIP through the table's knots */
static double pchip(const pressure *pr, double chi)
{
    size_t lo = 0, hi = pr->n - 1;
    if (chi <= pr->x[0]) return pr->f[0];
    if (chi >= pr->x[hi]) return pr->f[hi];
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (chi < pr->x[mid])
            hi = mid;
        else
            lo = mid;
    }
    /* the cubic Hermite interpolant in powers of t, which reproduces a flat
       stretch (and so a constant table, i.e. uniform pressure) exactly,
       where the Hermite basis would be off by an ulp */
    double h = pr->x[hi] - pr->x[lo], t = (chi - pr->x[lo]) / h;
    double a = h * pr->d[lo], b = h * pr->d[hi], df = pr->f[hi] - pr->f[lo];
    return pr->f[lo] + t * (a + t * ((3.0 * df - 2.0 * a - b) + t * (a + b - 2.0 * df)));
}

/* A user's distribution, or a built-in one (uniform: f = 1; a table). */
double pressure_shape(const pressure *pr, double chi)
{
    double f;
    switch (pr->dist) {
    case PRES_USER:
        f = pr->fn(chi, pr->user);
        break;
    case PRES_TABLE:
        f = pchip(pr, chi);
        break;
    default:
        return 1.0;
    }
    /* the homotopy from uniform pressure (tau = 0) to the shape (tau = 1) */
    return pr->tau == 1.0 ? f : 1.0 + pr->tau * (f - 1.0);
}
