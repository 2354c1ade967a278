/* The solver record (solver.c owns it; every layer reads the models in it). Private to the library.
 */
#ifndef CANOPY_SOLVER_IMPL_H
#define CANOPY_SOLVER_IMPL_H

#include "meridian.h"
#include "solution.h"

/* ---- solver --------------------------------------------------------------------- */

/* The user's scene and the units of the scaled one (formulation.md section 7):
   lengths in units of L, stiffness in units of the law's modulus E. */
typedef struct {
    canopy_scene *scaled; /* the user's scene in scaled units */
    double len, stiff;    /* the units: L and E of the user's scene */
    /* user callbacks seen through the scaling */
    canopy_material_law user_law;
    canopy_shape_fn user_shape;
    void *user_shape_data;
} units;

/* The problem in scaled units: the models every layer reads. */
typedef struct {
    geometry geo;
    material mat;
    pressure pr;
    solver_settings set;
    meridian *mer; /* the integrator of one segment */
    double r0;     /* skirt radius */
    double L;      /* cord length (1) */
    double fmean;  /* area-weighted mean of the pressure shape */
    int apex;      /* a canopy without a hole */
} model;

/* held.waypoint of a direct start's root at the solver's tolerances */
#define WAYPOINT_DIRECT 2

/* What the solver holds between solves (incremental loading). */
typedef struct {
    int have_solution;
    solution sol;  /* the held root (from the skirt, or from the apex) */
    solution ring; /* solver.direction = ring: the same root shot from the ring down */
    struct shooter *sh;
    struct history *hist;
    double limit_load; /* NAN unless the last solve ended at a limit load */
    double limit_lt;   /* lambda_theta0 there */
    int newton_iterations;
    int warm;  /* a solve from the root of the last one (shooting.c: quick_newton);
                  2: by quick_newton alone (a guess that fails it is dropped) */
    int quick; /* quick_newton in a cold start's last solve (continuation.c: cold_at) */
    int step;  /* a continuation step's solve: one that stagnates gives up (shooting.c) */
    /* a step of a cold start's continuation short of its target: Newton to
       solver.stall_ftol (continuation.c: continue_to); WAYPOINT_DIRECT: the
       root at the solver's tolerances from which a direct start's solve at
       its own follows (cold_at), to no more than that solve's residual */
    int waypoint;
    /* a cold start at tolerances looser than its own (solver.c: cold_start):
       the scene's, at which single shooting at the target may solve
       directly (continuation.c: cold_at); 0 otherwise */
    double direct_rtol, direct_atol;
} held;

struct canopy_solver {
    canopy_scene *scene; /* the user's scene (user units) */
    units units;
    model model;
    held held;
    struct march_state *march; /* march.c */
    double setup_seconds;      /* CPU time of canopy_solver_alloc */
    char errmsg[ERRMSG_LEN];
    char shot_err[ERRMSG_LEN];
};

#endif /* CANOPY_SOLVER_IMPL_H */
