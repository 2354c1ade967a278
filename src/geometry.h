/* The undeformed meridian (geometry.c). Private to the library. */
#ifndef CANOPY_GEOMETRY_H
#define CANOPY_GEOMETRY_H

#include "scene.h"

/* ---- undeformed geometry (geometry.c) --------------------------------------- */

/* The undeformed meridian as a regular curve (z(t), r(t)), t in [t0, t1], with
   t0 at the skirt C. Each shape picks t so that |x'(t)| stays bounded away from
   0 and infinity (the ellipse uses its eccentric angle). A polyline
   (type SHAPE_POLYLINE) has t = s exactly: t0 = 0, t1 = S. */
typedef struct {
    int type;           /* the scene's shape type, or SHAPE_POLYLINE */
    canopy_shape_fn fn; /* the curve: a built-in or the user's */
    void *user;
    double a, b, c, R, z0, Z;
    double t0, t1;
    /* cubic spline for tables: knots z, values r, second derivatives m;
       polylines: the n knots (kz, kr) from C to E and their arclengths ks
       (ks[0] = 0, ks[n - 1] = S), linear in s between knots */
    size_t n;
    double *kz, *kr, *km, *ks;
    /* corners of a polyline: the arclengths of the knots where the direction
       turns (dr/ds jumps), increasing, strictly inside (0, S); the
       integrator stops at each one. 0 and NULL for every other shape. */
    size_t ncorners;
    double *corner_s;
    double S; /* total undeformed arclength */
    /* t(s) as a piecewise quintic (tpoly set: its six coefficients of each
       interval) or cubic (tpoly NULL) Hermite interpolant on ns uniform
       s-nodes hs apart, with the values ts and the slopes dts = dt/ds */
    size_t ns;
    double hs, inv_hs;
    double *ts, *dts, *tpoly;
    double rE; /* r at the top E (0 for an apex) */
} geometry;

/* Builds the geometry from the scene (validated) and computes S. */
int geometry_init(geometry *g, const canopy_scene *sc, char *err);
void geometry_free(geometry *g);

/* Position and first/second derivatives in t. Any pointer may be NULL. */
void geometry_eval(const geometry *g, double t, double *z, double *r, double *zt, double *rt,
                   double *ztt, double *rtt);

/* r(t) alone (the right-hand side's one use of the meridian): the same value
   as geometry_eval's, cheaper. */
double geometry_r(const geometry *g, double t);

/* Arclength from t0 to t. */
double geometry_arclength(const geometry *g, double t);

/* The parameter t at arclength s (Newton on geometry_arclength). */
double geometry_t_of_s(const geometry *g, double s);

/* The same from the interpolant built by geometry_init: fast, and exact to
   about 1e-13 (t(S) = t1 exactly); exactly s for a polyline. */
double geometry_t_at(const geometry *g, double s);

#endif /* CANOPY_GEOMETRY_H */
