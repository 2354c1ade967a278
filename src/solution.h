/* The solution object (solution.c) and the layering of src/. Private to the library. */
#ifndef CANOPY_SOLUTION_H
#define CANOPY_SOLUTION_H

#include "meridian.h"

/* ---- the problem the solver works on ----------------------------------------

   Layering (file-level calls go down only):
     models       geometry.c material.c pressure.c apex.c (the cap's closed form)
     one segment  meridian.c (CVODE)
     boundaries   bc.c (start states and end residuals, with derivatives)
     solutions    solution.c (layout + unknowns; sampling: the one object that
                  results, profiles and critical loads read)
     shooting     shooting.c (the shooting equations on any number of segments,
                  KINSOL via newton.c, node placement)
     continuation continuation.c (cold start, steps in log P, limit loads)
     API          solver.c (scaling, canopy_solve and friends), results.c,
                  critical.c, march.c (the paper's scheme), verify.c
   Everything below solver.c works in scaled variables: lengths in units of
   the cord length L, stiffness in units of the law's modulus E, so that
   L = 1 and E = 1 inside and both invariances of formulation.md section 7
   hold to rounding. */

/* Boundary kinds: how the first segment starts (the unknowns of block 0)
   and which conditions close the last one. */
enum bc_start {
    BC_SKIRT = 0, /* at C: (lambda_theta0, p0); ends at E with lambda_theta = 1, phibar = 0 */
    BC_RING, /* at E: (F_E, p0), rb = r_E, phibar = 0; ends at C with the cords (17)-(18), (6) */
    BC_APEX  /* at Q near the apex: (lambda_a, p0), the cap; ends at C with the cords */
};

/* A solution: nodes s[0..nseg] in the order of integration, the unknowns u
   (block 0 as above, then (rb, phb, F, p0) at each interior node) and the
   load. Single shooting is nseg = 1. */
typedef struct {
    int start;
    int nseg;
    double P;
    double *s; /* nseg + 1 */
    double *u; /* solution_unknowns(nseg) */
} solution;

int solution_unknowns(int nseg);
/* Offset of interior node k (1 <= k < nseg) in u. */
int solution_block(int k);
/* Allocates s and u for nseg segments (contents zero). Returns 0 or -1. */
int solution_alloc(solution *sol, int start, int nseg);
void solution_free(solution *sol);
/* A deep copy into dst (freed first). Returns 0 or -1. */
int solution_copy(solution *dst, const solution *src);
/* Whether the first node is the top (ring or apex): sampled from E down. */
int solution_descending(const solution *sol);

/* canopy_solver is defined in solver_impl.h; solution_sample reads its models. */
/* ---- sampling a solution (solution.c) ------------------------------------------- */

/* Points at which results sample a solution, and profiles of as many points
   replay the record of the root's own evaluation (shoot_replay), as
   canopy_verify's do after a cold start. A warm solve (a sweep's load
   steps) records WARM_POINTS: its results need none (their maxima and the
   margin's minimum are rows of their own, SEG_EXTREMA in meridian.h), only
   the first-order move of a record (shooting.c, move_record) a grid, which
   doubles it while its quadrature needs more: the 100-load sweep 0.05 ...
   2.5 took as many integrations on 200 intervals as on 500 (204, when this
   was measured). */
#define RESULT_POINTS 501
#define WARM_POINTS 201
/* n >= 2 uniform points on [0, S] (malloc'd), or NULL. */
double *solution_points(const canopy_solver *S, size_t n);

/* Integrates sol with outputs at sout (increasing s), reported in the order
   of integration, and with extrema set the rows of SEG_EXTREMA (meridian.h);
   yend (may be NULL) receives the state at the end. */
int solution_sample(const canopy_solver *S, const solution *sol, const double *sout, size_t nout,
                    int extrema, sample_fn fn, void *user, double *yend, char *err);

#endif /* CANOPY_SOLUTION_H */
