/* The scene record (scene.c) and the r(z) spline it validates. Private to the library. */
#ifndef CANOPY_SCENE_H
#define CANOPY_SCENE_H

#include "common.h"

/* ---- scene ---------------------------------------------------------------- */

/* The [shape] types in the order of their words in scene.c, then the user
   curve; SHAPE_POLYLINE is the geometry of the four knot shapes (meridian,
   flat, cone, extended_skirt), never a scene's type. */
enum shape_type {
    SHAPE_NONE = 0,
    SHAPE_PARABOLA,
    SHAPE_ELLIPSE,
    SHAPE_TABLE,
    SHAPE_MERIDIAN,
    SHAPE_FLAT,
    SHAPE_CONE,
    SHAPE_EXTENDED_SKIRT,
    SHAPE_USER,
    SHAPE_POLYLINE
};
enum material_model { MAT_HOOKE = 0, MAT_NEO_HOOKE, MAT_USER };
enum pressure_dist { PRES_UNIFORM = 0, PRES_TABLE, PRES_USER };
enum solve_method { METHOD_AUTO = 0, METHOD_SINGLE, METHOD_MULTIPLE, METHOD_MARCH };
enum shoot_direction { SHOOT_SKIRT = 0, SHOOT_RING };

/* A table of (x, y) rows read from a data file. */
typedef struct {
    size_t n;
    double *x, *y;
} table;

/* Solver settings: [solver] section. 0 means "default" nowhere here: the
   defaults are set by canopy_scene_alloc and listed in the README. */
typedef struct {
    double rtol;         /* relative tolerance of the ODE and Newton */
    double atol;         /* absolute tolerance of the ODE (scaled states) */
    int method;          /* enum solve_method */
    int direction;       /* enum shoot_direction */
    int nodes;           /* multiple shooting node count (0: automatic) */
    int max_iterations;  /* Newton iterations per load step */
    int max_events;      /* zone interfaces per shot before "chattering" */
    long max_steps;      /* CVODE steps per shot */
    double apex_eps_phi; /* apex patch threshold on phibar (Section 4.4) */
    int march_steps;     /* M of the paper's marching scheme */
    double march_delta1; /* delta_1 of (26) */
    double march_delta2; /* delta_2 of Section 3.2 step 3(b) */
    /* shooting layout and continuation (README "Numerics"; AUTO's DS,
       DSMIN, DSMAX are step, step_min, step_max) */
    double growth_single; /* one segment while the growth int kappa ds is below this */
    double growth_budget; /* growth per segment of multiple shooting */
    double step;          /* first continuation step in log P */
    double step_min;      /* smallest step before the continuation gives up */
    double step_max;      /* largest step in log P */
    int max_cont_steps;   /* steps of one continuation */
    int step_iterations;  /* Newton iterations of one continuation step */
    double stall_ftol;    /* largest scaled residual accepted from a stalled Newton */
} solver_settings;

struct canopy_scene {
    /* [shape] */
    int shape_type;
    double a, b, c; /* parabola r = a z^2 + b z + c; ellipse uses c as semi-axis */
    double R, z0;   /* ellipse r = R sqrt(1 - (z - z0)^2 / c^2) */
    double height;  /* Z; NAN when not given */
    /* flat, cone, extended_skirt (NAN when not given): the skirt radius (for
       extended_skirt the outer radius of the flat part) and the vent radius;
       the cone's angle above the horizontal and the skirt band's slant
       length and angle from the axis, angles in degrees */
    double radius, vent, angle, skirt_length, skirt_angle;
    char *shape_file;  /* table or meridian file (absolute or relative to the cwd) */
    table shape_table; /* table: x = z, y = r; meridian: x = r, y = z (the file's columns) */
    /* [cords] */
    double L; /* NAN when not given */
    /* [material] */
    int model;
    double Eh, nu, N_cr;
    double Es_h, Etheta_h, nu_s, nu_theta; /* NAN unless given */
    double C_h;
    /* [pressure] */
    int distribution;
    char *pressure_file;
    table pressure_table;
    /* [load] */
    double P;
    /* [solver] */
    solver_settings solver;
    /* user-supplied models (canopy_scene_set_shape and friends) */
    canopy_shape_fn shape_fn;
    double shape_t0, shape_t1;
    void *shape_user;
    canopy_pressure_fn pressure_fn;
    void *pressure_user;
    canopy_material_law law;
    char errmsg[ERRMSG_LEN];
};

/* The interpolant of type = table (scene.c, shared with the geometry):
   second derivatives m (n values) of the not-a-knot cubic spline through
   (x[i], y[i]), n >= 4, x increasing.
   Returns 0, or CANOPY_ENOMEM. */
int spline_not_a_knot(size_t n, const double *x, const double *y, double *m);

/* The cubic of that spline on [x[i], x[i + 1]] at z, with its first and
   second derivatives (any pointer may be NULL). */
void spline_cubic(const double *x, const double *y, const double *m, size_t i, double z, double *r,
                  double *rz, double *rzz);

/* The smallest value of that spline on [x[i], x[i + 1]]; *xmin (may be NULL)
   receives where it is attained. */
double spline_interval_min(const double *x, const double *y, const double *m, size_t i,
                           double *xmin);

#endif /* CANOPY_SCENE_H */
