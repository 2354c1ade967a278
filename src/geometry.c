/*
 * The undeformed meridian r(z) of the paper's Section 2.1 as a regular curve
 * (z(t), r(t)): the parabola (55) with t = z, the ellipse (56) with its
 * eccentric angle t (so that its vertical tangent at an apex is harmless), and
 * a tabulated meridian interpolated by a not-a-knot cubic spline (C^2, so that
 * the curvature is continuous). The arclength s(t) is computed by composite
 * Gauss-Legendre quadrature to round-off; s(t) is inverted by Newton.
 *
 * The knot shapes (a meridian file of rows (r, z), the flat disk, the cone and
 * the extended skirt) are one polyline, linear between knots and
 * parametrised by arclength exactly (t = s), so S, t(s) and r(s) are exact.
 * The equations use only r(s) (formulation.md section 8): at a corner r is
 * continuous and only dr/ds jumps, so the corners are listed for the
 * integrator to stop at.
 */
#include "geometry.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Panels of the composite quadrature for analytic shapes; for tables every
   spline interval is split into TABLE_SPLIT panels. */
#define NPANELS 64
#define TABLE_SPLIT 2
/* Nodes of the Hermite interpolant of t(s): quintic where the curve gives
   its second derivative, else cubic on four times as many. */
#define T_NODES 1024
#define T_NODES_CUBIC 4096
/* A polyline knot is a corner when the direction turns by more than this
   (radians): a smaller kink is below any integration tolerance, and rows
   that are collinear to round-off are not corners. */
#define CORNER_TURN 1e-12

/* 10-point Gauss-Legendre nodes and weights on [-1, 1]. */
static const double gl_x[5] = {0.1488743389816312, 0.4333953941292472, 0.6794095682990244,
                               0.8650633666889845, 0.9739065285171717};
static const double gl_w[5] = {0.2955242247147529, 0.2692667193099963, 0.2190863625159820,
                               0.1494513491505806, 0.0666713443086881};

/* Index of the knot interval [x[i], x[i+1]] of n knots containing v (clamped). */
static size_t knot_interval(const double *x, size_t n, double v)
{
    size_t lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (v < x[mid])
            hi = mid;
        else
            lo = mid;
    }
    return lo;
}

static void spline_eval(const geometry *g, double z, double *r, double *rz, double *rzz)
{
    spline_cubic(g->kz, g->kr, g->km, knot_interval(g->kz, g->n, z), z, r, rz, rzz);
}

/* The polyline piece i (ks[i] <= t <= ks[i+1]) at t, clamped to [0, S]:
   position by interpolation exact at both knots, constant unit tangent. */
static void polyline_eval(const geometry *g, double t, double x[2], double dx[2])
{
    if (t < 0.0) t = 0.0;
    if (t > g->S) t = g->S;
    size_t i = knot_interval(g->ks, g->n, t);
    double len = g->ks[i + 1] - g->ks[i], w = (t - g->ks[i]) / len;
    x[0] = (1.0 - w) * g->kz[i] + w * g->kz[i + 1];
    x[1] = (1.0 - w) * g->kr[i] + w * g->kr[i + 1];
    dx[0] = (g->kz[i + 1] - g->kz[i]) / len;
    dx[1] = (g->kr[i + 1] - g->kr[i]) / len;
}

/* The built-in curves, with the contract of canopy_shape_fn and the
   geometry record as their data. */
static int builtin_shape(double t, double x[2], double dx[2], double ddx[2], const void *user)
{
    const geometry *g = user;
    switch (g->type) {
    case SHAPE_PARABOLA:
        x[0] = t, x[1] = (g->a * t + g->b) * t + g->c;
        dx[0] = 1.0, dx[1] = 2.0 * g->a * t + g->b;
        ddx[0] = 0.0, ddx[1] = 2.0 * g->a;
        break;
    case SHAPE_ELLIPSE:
        x[0] = g->z0 + g->c * sin(t);
        x[1] = t >= M_PI / 2.0 ? 0.0 : g->R * cos(t); /* the pole exactly */
        dx[0] = g->c * cos(t), dx[1] = -g->R * sin(t);
        ddx[0] = -g->c * sin(t), ddx[1] = -g->R * cos(t);
        break;
    case SHAPE_POLYLINE:
        polyline_eval(g, t, x, dx);
        ddx[0] = ddx[1] = 0.0;
        break;
    default: /* SHAPE_TABLE */
        x[0] = t, dx[0] = 1.0, ddx[0] = 0.0;
        spline_eval(g, t, &x[1], &dx[1], &ddx[1]);
        break;
    }
    return 0;
}

/* The curve at t: the user's (NAN where it leaves a value unset) or a built-in one. */
static void shape_at(const geometry *g, double t, double x[2], double dx[2], double ddx[2])
{
    if (g->type == SHAPE_USER) {
        x[0] = x[1] = dx[0] = dx[1] = ddx[0] = ddx[1] = NAN;
        g->fn(t, x, dx, ddx, g->user);
    } else {
        builtin_shape(t, x, dx, ddx, g);
    }
}

void geometry_eval(const geometry *g, double t, double *z, double *r, double *zt, double *rt,
                   double *ztt, double *rtt)
{
    double x[2], dx[2], ddx[2];
    shape_at(g, t, x, dx, ddx);
    if (z) *z = x[0];
    if (r) *r = x[1];
    if (zt) *zt = dx[0];
    if (rt) *rt = dx[1];
    if (ztt) *ztt = ddx[0];
    if (rtt) *rtt = ddx[1];
}

double geometry_r(const geometry *g, double t)
{
    double x[2], dx[2], ddx[2];
    shape_at(g, t, x, dx, ddx);
    return x[1];
}

static double speed(const geometry *g, double t)
{
    double x[2], dx[2], ddx[2];
    shape_at(g, t, x, dx, ddx);
    double zt = dx[0], rt = dx[1];
    return sqrt(zt * zt + rt * rt); /* a regular curve: |x'| neither overflows nor vanishes */
}

/* dt/ds = 1/|x'| at t, and d2t/ds2 = -(x'.x'')/|x'|^4 (NAN where the curve
   leaves x'' unset). */
static double t_slopes(const geometry *g, double t, double *d2)
{
    double x[2], dx[2], ddx[2];
    shape_at(g, t, x, dx, ddx);
    double v2 = dx[0] * dx[0] + dx[1] * dx[1];
    *d2 = -(dx[0] * ddx[0] + dx[1] * ddx[1]) / (v2 * v2);
    return 1.0 / sqrt(v2);
}

static double gauss(const geometry *g, double a, double b)
{
    double m = 0.5 * (a + b), h = 0.5 * (b - a), sum = 0.0;
    for (int k = 0; k < 5; k++)
        sum += gl_w[k] * (speed(g, m - h * gl_x[k]) + speed(g, m + h * gl_x[k]));
    return sum * h;
}

/* Panel boundaries: uniform in t for analytic shapes, spline knots split for
   tables, so that the integrand is smooth on every panel. */
static size_t npanels(const geometry *g)
{
    return g->type == SHAPE_TABLE ? (g->n - 1) * TABLE_SPLIT : NPANELS;
}

static double panel_start(const geometry *g, size_t k)
{
    if (g->type == SHAPE_TABLE) {
        size_t i = k / TABLE_SPLIT, j = k % TABLE_SPLIT;
        if (i >= g->n - 1) return g->t1;
        return g->kz[i] + (g->kz[i + 1] - g->kz[i]) * (double)j / TABLE_SPLIT;
    }
    return k >= NPANELS ? g->t1 : g->t0 + (g->t1 - g->t0) * (double)k / NPANELS;
}

double geometry_arclength(const geometry *g, double t)
{
    if (g->type == SHAPE_POLYLINE) return fmin(fmax(t, 0.0), g->S);
    double s = 0.0;
    size_t np = npanels(g);
    for (size_t k = 0; k < np; k++) {
        double a = panel_start(g, k), b = panel_start(g, k + 1);
        if (t >= b) {
            s += gauss(g, a, b);
        } else {
            if (t > a) s += gauss(g, a, t);
            break;
        }
    }
    return s;
}

double geometry_t_of_s(const geometry *g, double s)
{
    if (g->type == SHAPE_POLYLINE) return fmin(fmax(s, 0.0), g->S);
    if (s <= 0.0) return g->t0;
    if (s >= g->S) return g->t1;
    double t = g->t0 + (g->t1 - g->t0) * s / g->S;
    for (int it = 0; it < 50; it++) {
        double dt = (geometry_arclength(g, t) - s) / speed(g, t);
        t -= dt;
        if (t < g->t0) t = g->t0;
        if (t > g->t1) t = g->t1;
        if (fabs(dt) < 1e-15 * (1.0 + fabs(t))) break;
    }
    return t;
}

/* 5-point Gauss-Legendre nodes and weights on [-1, 1], enough for the short
   intervals between the nodes of t(s) (exact for degree 9 in t). */
static const double g5_x[3] = {0.0, 0.5384693101056831, 0.9061798459386640};
static const double g5_w[3] = {0.5688888888888889, 0.4786286704993665, 0.2369268850561891};

static double gauss5(const geometry *g, double a, double b)
{
    double m = 0.5 * (a + b), h = 0.5 * (b - a), sum = g5_w[0] * speed(g, m);
    for (int k = 1; k < 3; k++)
        sum += g5_w[k] * (speed(g, m - h * g5_x[k]) + speed(g, m + h * g5_x[k]));
    return sum * h;
}

/* Tabulates t(s), dt/ds = 1/|x'(t)| and d2t/ds2 at uniform s: marching node
   to node, each t found by Newton on the local arclength integral, from the
   guess of the cubic Hermite interpolant of the two previous nodes
   extrapolated one interval (error O(h^4)). Newton converges quadratically,
   and the speed varies little over an interval: once a correction is below
   NEWTON_DONE of the interval, the next one would be below round-off, so that
   correction is the last (one, as a rule). The quintic Hermite interpolant
   (error O(h^6)) needs a quarter of the cubic's nodes for the same accuracy:
   a quarter of the set-up; it keeps only its coefficients (tpoly). A curve
   without a consistent x'' (a user's that leaves it unset) gets the cubic:
   returns 1 then. */
#define NEWTON_DONE 1e-6
static int t_table(geometry *g, size_t ns, int quintic)
{
    g->ns = ns;
    double *ts = g->ts = malloc(ns * sizeof(double));
    double *dts = g->dts = malloc(ns * sizeof(double));
    double *d2 = quintic ? malloc(ns * sizeof(double)) : NULL;
    int st = CANOPY_SUCCESS;
    if (!ts || !dts || (quintic && !d2)) {
        st = CANOPY_ENOMEM;
        goto done;
    }
    double h = g->hs = g->S / (double)(ns - 1), dd;
    g->inv_hs = 1.0 / h;
    ts[0] = g->t0;
    dts[0] = t_slopes(g, g->t0, &dd);
    if (d2) d2[0] = dd;
    for (size_t i = 1; i < ns; i++) {
        double ta = ts[i - 1], t = g->t1;
        if (i + 1 < ns) {
            t = ta + h * dts[i - 1];
            if (i >= 2) t = 5.0 * ts[i - 2] - 4.0 * ta + 2.0 * h * (dts[i - 2] + 2.0 * dts[i - 1]);
            for (int it = 0; it < 30; it++) {
                double dt = (gauss5(g, ta, t) - h) / speed(g, t);
                t -= dt;
                if (fabs(dt) <= NEWTON_DONE * (t - ta)) break;
            }
        }
        ts[i] = t;
        dts[i] = t_slopes(g, t, &dd);
        if (!d2) continue;
        if (!isfinite(dd)) {
            st = 1;
            goto done;
        }
        d2[i] = dd;
    }
    /* x'' must be the curve's: against the fourth-order central differences
       of dt/ds (below 1e-6 of the scale on the paper's and the random shapes) */
    double scale = 0.0;
    for (size_t i = 2; d2 && i + 2 < ns; i++)
        scale = fmax(scale, fmax(fabs(d2[i]), dts[i] / g->S));
    for (size_t i = 2; d2 && i + 2 < ns; i++) {
        double fd = (8.0 * (dts[i + 1] - dts[i - 1]) - (dts[i + 2] - dts[i - 2])) / (12.0 * h);
        if (!(fabs(d2[i] - fd) <= 1e-3 * scale)) {
            st = 1;
            goto done;
        }
    }
    /* the quintic of each interval in powers of u = s / h - i: the value,
       slope and half the second derivative at u = 0, then what is left of
       each at u = 1 fixes the u^3, u^4, u^5 terms */
    double *c = g->tpoly = d2 ? malloc(6 * (ns - 1) * sizeof(double)) : NULL;
    if (d2 && !c) {
        st = CANOPY_ENOMEM;
        goto done;
    }
    for (size_t i = 0; d2 && i + 1 < ns; i++, c += 6) {
        double a = h * dts[i], b = h * dts[i + 1], c0 = 0.5 * h * h * d2[i];
        double v = ts[i + 1] - ts[i] - a - c0, w = b - a - 2.0 * c0,
               q = 0.5 * h * h * d2[i + 1] - c0;
        c[0] = ts[i], c[1] = a, c[2] = c0;
        c[3] = 10.0 * v - 4.0 * w + q, c[4] = -15.0 * v + 7.0 * w - 2.0 * q;
        c[5] = 6.0 * v - 3.0 * w + q;
    }
done:
    free(d2);
    return st;
}

static int build_t_of_s(geometry *g)
{
    int st = t_table(g, T_NODES, 1);
    if (st != 1) return st;
    free(g->ts), free(g->dts), free(g->tpoly);
    g->ts = g->dts = g->tpoly = NULL;
    return t_table(g, T_NODES_CUBIC, 0);
}

double geometry_t_at(const geometry *g, double s)
{
    if (g->type == SHAPE_POLYLINE) return fmin(fmax(s, 0.0), g->S);
    double x = s * g->inv_hs;
    if (x <= 0.0) return g->t0;
    if (x >= (double)(g->ns - 1)) return g->t1;
    size_t i = (size_t)x;
    if (i >= g->ns - 1) i = g->ns - 2;
    /* the Hermite interpolant in powers of u, evaluated by Horner */
    double u = x - (double)i;
    if (g->tpoly) {
        const double *c = g->tpoly + 6 * i;
        return c[0] + u * (c[1] + u * (c[2] + u * (c[3] + u * (c[4] + u * c[5]))));
    }
    double t0 = g->ts[i], dt = g->ts[i + 1] - t0;
    double a = g->hs * g->dts[i], b = g->hs * g->dts[i + 1];
    return t0 + u * (a + u * ((3.0 * dt - 2.0 * a - b) + u * (a + b - 2.0 * dt)));
}

static int is_knot_shape(int type)
{
    return type == SHAPE_MERIDIAN || type == SHAPE_FLAT || type == SHAPE_CONE ||
           type == SHAPE_EXTENDED_SKIRT;
}

/* The knots (kz, kr) of a knot shape of the (validated) scene, from C to E. */
static int polyline_knots(geometry *g, const canopy_scene *sc)
{
    const double deg = M_PI / 180.0;
    double r[3], z[3];
    size_t n;
    switch (sc->shape_type) {
    case SHAPE_MERIDIAN:
        n = sc->shape_table.n;
        break;
    case SHAPE_FLAT:
    case SHAPE_CONE: {
        double rise =
            sc->shape_type == SHAPE_CONE ? (sc->radius - sc->vent) * tan(sc->angle * deg) : 0.0;
        r[0] = sc->radius, z[0] = 0.0;
        r[1] = sc->vent, z[1] = rise;
        n = 2;
        break;
    }
    default: { /* SHAPE_EXTENDED_SKIRT: the band leans inward by skirt_angle */
        double a = sc->skirt_angle * deg, h = sc->skirt_length * cos(a);
        r[0] = sc->radius - sc->skirt_length * sin(a), z[0] = 0.0;
        r[1] = sc->radius, z[1] = h;
        r[2] = sc->vent, z[2] = h;
        n = 3;
        break;
    }
    }
    g->n = n;
    g->kz = malloc(n * sizeof(double));
    g->kr = malloc(n * sizeof(double));
    g->ks = malloc(n * sizeof(double));
    g->corner_s = malloc(n * sizeof(double));
    if (!g->kz || !g->kr || !g->ks || !g->corner_s) return CANOPY_ENOMEM;
    if (sc->shape_type == SHAPE_MERIDIAN) {
        memcpy(g->kr, sc->shape_table.x, n * sizeof(double));
        memcpy(g->kz, sc->shape_table.y, n * sizeof(double));
    } else {
        memcpy(g->kr, r, n * sizeof(double));
        memcpy(g->kz, z, n * sizeof(double));
    }
    g->ks[0] = 0.0;
    for (size_t i = 1; i < n; i++)
        g->ks[i] = g->ks[i - 1] + hypot(g->kz[i] - g->kz[i - 1], g->kr[i] - g->kr[i - 1]);
    /* a corner where the unit tangents of the two pieces differ: they turn
       (cross product) or reverse (dot product) */
    g->ncorners = 0;
    for (size_t i = 1; i + 1 < n; i++) {
        double l0 = g->ks[i] - g->ks[i - 1], l1 = g->ks[i + 1] - g->ks[i];
        double z0 = (g->kz[i] - g->kz[i - 1]) / l0, r0 = (g->kr[i] - g->kr[i - 1]) / l0;
        double z1 = (g->kz[i + 1] - g->kz[i]) / l1, r1 = (g->kr[i + 1] - g->kr[i]) / l1;
        if (fabs(z0 * r1 - r0 * z1) > CORNER_TURN || z0 * z1 + r0 * r1 < 0.0)
            g->corner_s[g->ncorners++] = g->ks[i];
    }
    g->S = g->ks[n - 1];
    g->t0 = 0.0, g->t1 = g->S;
    g->type = SHAPE_POLYLINE;
    return CANOPY_SUCCESS;
}

int geometry_init(geometry *g, const canopy_scene *sc, char *err)
{
    memset(g, 0, sizeof *g);
    if (is_knot_shape(sc->shape_type)) {
        if (polyline_knots(g, sc) != CANOPY_SUCCESS) {
            geometry_free(g);
            return set_error(err, CANOPY_ENOMEM, "out of memory for the meridian knots");
        }
        double rE = g->kr[g->n - 1];
        g->rE = fabs(rE) < 1e-13 ? 0.0 : rE;
        return CANOPY_SUCCESS;
    }
    g->type = sc->shape_type;
    g->a = sc->a, g->b = sc->b, g->c = sc->c, g->R = sc->R, g->z0 = sc->z0, g->Z = sc->height;
    switch (g->type) {
    case SHAPE_PARABOLA:
        g->t0 = 0.0, g->t1 = g->Z;
        break;
    case SHAPE_ELLIPSE: {
        double top = (g->Z - g->z0) / g->c;
        g->t0 = asin(fmax(-1.0, -g->z0 / g->c));
        /* a top within round-off of the pole is the apex itself */
        g->t1 = top >= 1.0 - 1e-14 ? M_PI / 2.0 : asin(top);
        break;
    }
    case SHAPE_TABLE: {
        const table *tb = &sc->shape_table;
        g->n = tb->n;
        g->kz = malloc(g->n * sizeof(double));
        g->kr = malloc(g->n * sizeof(double));
        g->km = malloc(g->n * sizeof(double));
        if (!g->kz || !g->kr || !g->km) {
            geometry_free(g);
            return set_error(err, CANOPY_ENOMEM, "out of memory for the shape table");
        }
        memcpy(g->kz, tb->x, g->n * sizeof(double));
        memcpy(g->kr, tb->y, g->n * sizeof(double));
        if (spline_not_a_knot(g->n, g->kz, g->kr, g->km) != CANOPY_SUCCESS) {
            geometry_free(g);
            return set_error(err, CANOPY_ENOMEM, "out of memory for the shape spline");
        }
        g->t0 = g->kz[0], g->t1 = g->kz[g->n - 1];
        break;
    }
    case SHAPE_USER:
        g->fn = sc->shape_fn, g->user = sc->shape_user;
        g->t0 = sc->shape_t0, g->t1 = sc->shape_t1;
        break;
    default:
        return set_error(err, CANOPY_EINVAL, "[shape] type is missing");
    }
    double rE;
    geometry_eval(g, g->t1, NULL, &rE, NULL, NULL, NULL, NULL);
    g->rE = fabs(rE) < 1e-13 ? 0.0 : rE;
    g->S = geometry_arclength(g, g->t1);
    if (build_t_of_s(g) != CANOPY_SUCCESS) {
        geometry_free(g);
        return set_error(err, CANOPY_ENOMEM, "out of memory for the meridian table");
    }
    return CANOPY_SUCCESS;
}

void geometry_free(geometry *g)
{
    free(g->kz), free(g->kr), free(g->km), free(g->ks), free(g->corner_s);
    free(g->ts), free(g->dts), free(g->tpoly);
    g->kz = g->kr = g->km = g->ks = g->corner_s = g->ts = g->dts = g->tpoly = NULL;
    g->ncorners = 0;
}
