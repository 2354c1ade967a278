/* The paper's marching scheme (march.c). Private to the library. */
#ifndef CANOPY_MARCH_H
#define CANOPY_MARCH_H

#include "solver_impl.h"

/* ---- marching scheme (march.c) ---------------------------------------------------- */

int march_solve(canopy_solver *S, double P, canopy_result *res);
canopy_profile *march_profile(canopy_solver *S, size_t n);
void march_free(canopy_solver *S);

#endif /* CANOPY_MARCH_H */
