/* The solver record (solver.c owns it; every layer reads the models in it). Private to the library.
 */
#ifndef CANOPY_SOLVER_IMPL_H
#define CANOPY_SOLVER_IMPL_H

#include "meridian.h"
#include "solution.h"

/* ---- solver --------------------------------------------------------------------- */

struct canopy_solver {
    canopy_scene *scene;  /* the user's scene (user units) */
    canopy_scene *scaled; /* the same in scaled units (see above) */
    double len, stiff;    /* the units: L and E of the user's scene */
    geometry geo;         /* scaled */
    material mat;
    pressure pr;
    solver_settings set;
    meridian *mer;
    double r0;    /* skirt radius (scaled) */
    double L;     /* cord length (scaled: 1) */
    double fmean; /* area-weighted mean of the pressure shape */
    int apex;     /* a canopy without a hole */
    /* the solution held (incremental loading) and the shooting state */
    int have_solution;
    solution sol;  /* the held root (from the skirt, or from the apex) */
    solution ring; /* solver.direction = ring: the same root shot from the ring down */
    /* user callbacks seen through the scaling */
    canopy_material_law user_law;
    canopy_shape_fn user_shape;
    void *user_shape_data;
    struct shooter *sh;
    struct history *hist;
    double limit_load; /* scaled; NAN unless the last solve ended at a limit load */
    double limit_lt;   /* lambda_theta0 there */
    int newton_iterations;
    double setup_seconds; /* CPU time of canopy_solver_alloc */
    char errmsg[ERRMSG_LEN];
    char shot_err[ERRMSG_LEN];
    struct march_state *march; /* march.c */
};

#endif /* CANOPY_SOLVER_IMPL_H */
