/* Shooting on any number of segments (shooting.c). Private to the library. */
#ifndef CANOPY_SHOOTING_H
#define CANOPY_SHOOTING_H

#include "solver_impl.h"

/* ---- shooting (shooting.c) ------------------------------------------------------ */

/* Residual tolerances of Newton. */
double newton_ftol(const canopy_solver *S);
double newton_steptol(const canopy_solver *S);
/* The mean of the pressure shape in the small-strain balance (at least 0.1),
   and the small-strain pressure at load P (identity 4). */
double shoot_mean_shape(const canopy_solver *S);
double pressure_scale(const canopy_solver *S, double P);

typedef struct shooter shooter;
shooter *shooter_alloc(void);
void shooter_free(shooter *sh);

/* Newton on the shooting equations of the layout of sol at load P from the
   unknowns in sol (overwritten with the root). With fix >= 0 the unknown
   u[fix] is held at the value in sol and P becomes the unknown in its slot
   (a natural parameter for passing limit loads; shooting.c says which fix
   keeps the band); sol->P is then updated. On success the tangent du/dP (or,
   with fix, d(u with P in slot fix)/du_fix) is in tangent (may be NULL). */
int shoot_solve(canopy_solver *S, shooter *sh, solution *sol, int fix, int max_iters,
                double *tangent, int *iters, char *err);
/* Every evaluation of the shooting equations from the skirt records its
   samples at the result points (solution_points(S, n) with n =
   shoot_record_points: RESULT_POINTS, or in a warm solve WARM_POINTS, which
   move_record doubles while its quadrature needs more), the zone interfaces
   and the rows of SEG_EXTREMA (meridian.h). If the last one was at exactly
   sol (layout, unknowns, load) with the solver's present tolerances and
   pressure shape, replays them into fn (in the order of integration, until
   fn returns nonzero; then, with extrema set, the SEG_EXTREMA rows, flagged
   ROW_EXTREMUM), puts
   the end state in yend (may be NULL) and returns 1; else returns 0. The
   trajectory solution_sample integrates (but for zbar, which restarts at 0
   in each segment and enters the error control): it spares results.c one
   more integration of the root. */
int shoot_replay(const canopy_solver *S, const shooter *sh, const solution *sol, int extrema,
                 sample_fn fn, void *user, double *yend);
size_t shoot_record_points(const shooter *sh);
/* Forgets the evaluations of the shooting equations made so far: the next
   solve evaluates afresh even from the same unknowns (after a change of the
   tolerances, which changes the system; the records carry their own). */
void shoot_forget(shooter *sh);
/* New integration tolerances for the solver's shots (the evaluations made
   before are forgotten). Returns 0 or a failure with S->errmsg set. */
int shoot_set_tolerances(canopy_solver *S, double rtol, double atol);
/* The residual predicted for the record shoot_replay would replay for sol,
   when a one-step acceptance made it (shooting.c), else 0. */
double shoot_replay_residual(const canopy_solver *S, const shooter *sh, const solution *sol);
/* |d(lambda_theta(E) - 1)/d log u_j| at the last root when it had one
   segment, else 0. */
double shoot_sensitivity(const shooter *sh);
/* For the held root sol from the skirt: the relative error of p over that
   of lambda_theta0 that equal integration errors in the two end conditions
   cause, from the Jacobian of the last evaluation (J^-1 restricted to the
   end conditions); 0 when that Jacobian is not at sol. */
double shoot_pressure_gain(const canopy_solver *S, const solution *sol);
/* The growth int kappa ds of the layout from its node values (no
   integration): the total and the largest over one segment. */
double shoot_growth(const canopy_solver *S, const solution *sol, double *worst);
/* The growth rate (E / (F r0))^(1/2) of the linearised equations at F. */
double shoot_kappa(const canopy_solver *S, double F);
/* The most segments of a layout. */
#define MAX_SEGMENTS 4000
/* The number of segments the settings ask for at total growth g (at most
   MAX_SEGMENTS). */
int shoot_segments_for(const canopy_solver *S, double g, double budget);
/* A new layout of nseg segments (nseg <= 0: automatic from the growth, with
   the given budget per segment, at least -nseg) for the solution src,
   sampled at its nodes;
   nodes also at corners of the undeformed meridian. */
int shoot_relayout(const canopy_solver *S, const solution *src, int nseg, double budget,
                   solution *dst, char *err);
/* Samples src at the nodes of the layout dst (keeps dst's layout). */
int shoot_resample(const canopy_solver *S, const solution *src, solution *dst, char *err);

/* Guesses shot piecewise (the small-load start of solver.c, the two-sided
   start of continuation.c). shoot_sweep: the nodes of g from node a to node
   b (either way) shot in one integration from the state y0 at a, each node
   strictly between taking the shot's state there, the state at b in y (b's
   own unknowns too with set); returns the mismatch of phibar with g's at b,
   or NAN where the shot breaks down. */
double shoot_sweep(canopy_solver *S, solution *g, int a, int b, const double *y0, int set,
                   double *y);
/* The ring's layer of g shot: from E (rb = r_E, phibar = 0, F = F_E) down to
   node m, F_E such that phibar meets g's there, the nodes above m taking the
   shot; with m = 0 the layer ends at the last node above K whose F is at
   least VENT_F F_E. F_E in *FE (if not NULL). 0, or -1. */
int shoot_ring_layer(canopy_solver *S, solution *g, int K, int m, double *FE);
/* The first node of g (from the skirt) where the growth of the linearised
   equations, sin(phibar) (lambda_s E / (F r))^(1/2) in a taut zone and none
   in a wrinkle zone (N_theta = N_cr does not follow lambda_theta), reaches G;
   the last interior node if none does. */
int shoot_junction(const canopy_solver *S, const solution *g, double G);
/* src on the same nodes in the reverse order, started as start with the
   unknowns u0 (BC_SKIRT and BC_RING into each other). 0, or -1 (memory). */
int shoot_reverse(const solution *src, int start, const double u0[2], solution *dst);

#endif /* CANOPY_SHOOTING_H */
