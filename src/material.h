/* The membrane laws (material.c). Private to the library. */
#ifndef CANOPY_MATERIAL_H
#define CANOPY_MATERIAL_H

#include "scene.h"

/* ---- material laws (material.c) --------------------------------------------- */

typedef struct {
    int model;
    double Es, Et, nus, nut; /* orthotropic Hookean moduli (isotropic: Es = Et) */
    double Ch;
    double Ncr;
    canopy_material_law law; /* the law: a built-in or the user's */
} material;

void material_init(material *m, const canopy_scene *sc);

/* Taut zone: lambda_s and N_theta from (N_s, lambda_theta), eqs. (14)-(15),
   (37)-(38), (41)-(42), with partial derivatives d[0] = dls/dNs,
   d[1] = dls/dlt, d[2] = dNt/dNs, d[3] = dNt/dlt. Returns 0, or -1 when no
   stretch exists for these values. */
int material_taut(const material *m, double Ns, double lt, double *ls, double *Nt, double d[4]);

/* Wrinkle zone: lambda_s from N_s with N_theta = N_cr, eqs. (16), (39), (43);
 *dls = dls/dNs. Returns 0 or -1. */
int material_wrinkled(const material *m, double Ns, double *ls, double *dls);

#endif /* CANOPY_MATERIAL_H */
