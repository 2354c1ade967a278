/* The pressure distribution (pressure.c). Private to the library. */
#ifndef CANOPY_PRESSURE_H
#define CANOPY_PRESSURE_H

#include "scene.h"

/* ---- pressure (pressure.c) -------------------------------------------------- */

typedef struct {
    int dist;
    size_t n;
    double *x, *f, *d;     /* PCHIP knots, values, slopes */
    canopy_pressure_fn fn; /* the shape: a built-in or the user's */
    void *user;
    double tau; /* 1; below 1 the shape is 1 + tau (f - 1) (a cold start's homotopy) */
} pressure;

int pressure_init(pressure *pr, const canopy_scene *sc, char *err);
void pressure_free(pressure *pr);

/* f(chi), chi = s / S in [0, 1]: the shape of p(s) = p0 f(s/S), eq. (44). */
double pressure_shape(const pressure *pr, double chi);

#endif /* CANOPY_PRESSURE_H */
