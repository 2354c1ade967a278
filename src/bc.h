/* Boundary conditions (bc.c). Private to the library. */
#ifndef CANOPY_BC_H
#define CANOPY_BC_H

#include "solver_impl.h"

/* ---- boundary conditions (bc.c) ------------------------------------------------ */

/* The state at the start of segment 0 for block-0 unknowns u0[2] at load P
   (zbar = 0), at arclength s0 (the apex hand-over point; else C or E). d
   receives d(rb, phb, F)/du0[j] in d[j][0..2] and dP d(rb, phb, F)/dP (either
   may be NULL). Returns -1 when no start state exists (the skirt outside the
   cords, no apex stress). */
int bc_start_state(const canopy_solver *S, int start, double P, const double *u0, double s0,
                   double *y0, double d[2][3], double *dP);
/* The two end residuals at the end state y of the last segment, and, if jac,
   their derivatives (2 x ncol, column-major) along ncol directions dy (3 each:
   d(rb, phb, F)), and, if dfdP, their explicit derivative in P. */
void bc_end_residuals(const canopy_solver *S, const solution *sol, double P, const double *y,
                      const double *dy, int ncol, double *f, double *jac, double *dfdP);
/* The skirt state (6), (17)-(21) for hoop stretch lt0, for the march and the
   reaction; -1 if rb0 >= L. */
int skirt_state(const canopy_solver *S, double P, double lt0, double *y0, double *dy0);

#endif /* CANOPY_BC_H */
