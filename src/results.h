/* Results and profiles from the solution object (results.c). Private to the library. */
#ifndef CANOPY_RESULTS_H
#define CANOPY_RESULTS_H

#include "solver_impl.h"

/* ---- results (results.c) --------------------------------------------------------- */

/* The solution results, profiles and critical loads read: the held root, or
   its ring-down form with solver.direction = ring. */
const solution *result_solution(const canopy_solver *S);
/* Fills the meridian-derived fields of res (scaled units) from the held
   solution. */
int solution_results(canopy_solver *S, canopy_result *res);
void parabola_min(const double *s, const double *g, double *gmin, double *smin);
/* Converts a result, profile from scaled to the user's units. */
void unscale_result(const canopy_solver *S, canopy_result *res);
void unscale_profile(const canopy_solver *S, canopy_profile *p);

#endif /* CANOPY_RESULTS_H */
