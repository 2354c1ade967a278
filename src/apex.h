/* The apex cap (apex.c). Private to the library. */
#ifndef CANOPY_APEX_H
#define CANOPY_APEX_H

#include "solver_impl.h"

/* ---- the canopy without a hole (apex.c) ---------------------------------------- */

int apex_state(const canopy_solver *S, double la, double p0, double s, double *y, double *dla,
               double *dp);
int apex_values(const canopy_solver *S, double la, double p0, double *N, double *kappa);
double apex_handover(const canopy_solver *S, double la, double p0);
/* The apex stretch lambda_a of the Laplace law 2 kappa N_a / lambda_a = p0
   f(1) on the undeformed apex curvature kappa_0 stretched (kappa =
   kappa_0 / lambda_a): the limit of small loads. NAN where the undeformed
   apex is flat or the law has no such stretch. */
double apex_small_load_stretch(const canopy_solver *S, double p0);
int apex_sample_cap(const canopy_solver *S, double la, double p0, double sQ, const double *sout,
                    size_t n, sample_fn fn, void *user);
double apex_cap_height(const canopy_solver *S, double la, double p0, double sQ);

#endif /* CANOPY_APEX_H */
