/*
 * Private declarations shared by the library's source files: the scene
 * record, the undeformed geometry, the material laws, the pressure
 * distribution and the meridian integrator. Nothing here is exported.
 */
#ifndef CANOPY_IMPL_H
#define CANOPY_IMPL_H

#include "canopy.h"

#include <stdarg.h>

#define ERRMSG_LEN 512

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#if defined(__GNUC__)
#define PRINTF_LIKE(a, b) __attribute__((format(printf, a, b)))
#else
#define PRINTF_LIKE(a, b)
#endif

/* Writes a printf-style message into buf (of ERRMSG_LEN) and returns status. */
int set_error(char *buf, int status, const char *fmt, ...) PRINTF_LIKE(3, 4);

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

/* ---- undeformed geometry (geometry.c) --------------------------------------- */

/* The undeformed meridian as a regular curve (z(t), r(t)), t in [t0, t1], with
   t0 at the skirt C. Each shape picks t so that |x'(t)| stays bounded away from
   0 and infinity (the ellipse uses its eccentric angle). A polyline
   (type SHAPE_POLYLINE) has t = s exactly: t0 = 0, t1 = S. */
typedef struct {
    int type;           /* the scene's shape type, or SHAPE_POLYLINE */
    canopy_shape_fn fn; /* the curve: a built-in or the user's */
    void *user;
    double a, b, c, R, z0, Z;
    double t0, t1;
    /* cubic spline for tables: knots z, values r, second derivatives m;
       polylines: the n knots (kz, kr) from C to E and their arclengths ks
       (ks[0] = 0, ks[n - 1] = S), linear in s between knots */
    size_t n;
    double *kz, *kr, *km, *ks;
    /* corners of a polyline: the arclengths of the knots where the direction
       turns (dr/ds jumps), increasing, strictly inside (0, S); the
       integrator stops at each one. 0 and NULL for every other shape. */
    size_t ncorners;
    double *corner_s;
    double S; /* total undeformed arclength */
    /* t(s) as a piecewise cubic Hermite interpolant on ns uniform s-nodes */
    size_t ns;
    double *ts, *dts;
    double rE; /* r at the top E (0 for an apex) */
} geometry;

/* Builds the geometry from the scene (validated) and computes S. */
int geometry_init(geometry *g, const canopy_scene *sc, char *err);
void geometry_free(geometry *g);

/* Position and first/second derivatives in t. Any pointer may be NULL. */
void geometry_eval(const geometry *g, double t, double *z, double *r, double *zt, double *rt,
                   double *ztt, double *rtt);

/* Arclength from t0 to t. */
double geometry_arclength(const geometry *g, double t);

/* The parameter t at arclength s (Newton on geometry_arclength). */
double geometry_t_of_s(const geometry *g, double s);

/* The same from the interpolant built by geometry_init: fast, and exact to
   about 1e-13 (t(S) = t1 exactly); exactly s for a polyline. */
double geometry_t_at(const geometry *g, double s);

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

/* ---- pressure (pressure.c) -------------------------------------------------- */

typedef struct {
    int dist;
    size_t n;
    double *x, *f, *d;     /* PCHIP knots, values, slopes */
    canopy_pressure_fn fn; /* the shape: a built-in or the user's */
    void *user;
    double tau; /* 1; below 1 the shape is 1 + tau (f - 1) (a cold start's homotopy) */
} pressure;

int pressure_init(pressure *pr, const canopy_scene *sc, char *err);
void pressure_free(pressure *pr);

/* f(chi), chi = s / S in [0, 1]: the shape of p(s) = p0 f(s/S), eq. (44). */
double pressure_shape(const pressure *pr, double chi);

/* ---- meridian integrator (meridian.c) ---------------------------------------- */

/* State of the meridian ODE (formulation.md section 1): rbar, zbar, phibar
   and F = r N_s. The undeformed meridian is a known function of s
   (geometry_t_at), so it is not integrated: r(S) = r_E holds exactly. */
enum { Y_RB = 0, Y_ZB, Y_PHB, Y_F, NY };
/* The sensitivities travel with the state: Phi = d(rb, phb, F)(s) /
   d(rb, phb, F)(s_a), 3x3 row-major, and psi = d(rb, phb, F)(s) / d p0. */
enum { Y_PHI = NY, Y_PSI = NY + 9, NYS = NY + 12 };

enum zone { ZONE_TAUT = 0, ZONE_WRINKLED = 1 };

/* Called at every requested output point and at every zone interface (twice:
   with the old and then with the new zone). Return nonzero to stop. */
typedef int (*sample_fn)(void *user, double s, const double *y, int zone);

/* Pointwise quantities at a state (closure of formulation.md section 1). */
typedef struct {
    double z, r, Ns, Nt, ls, lt, margin; /* margin = N_theta,taut - N_cr */
    double r_s;                          /* dr/ds of the undeformed meridian */
    double dmargin[2];                   /* d margin / d(N_s, lambda_theta) */
    int zone;
} point_values;

typedef struct meridian meridian;

meridian *meridian_alloc(const geometry *g, const material *mat, const pressure *pr,
                         const solver_settings *set, char *err);
void meridian_free(meridian *m);

/* Integrates from sa to sb starting at y0 (NY values) with
   pressure magnitude p0, the zone taken from the state. yout receives the
   NYS values at sb with the sensitivities relative to sa when sens is set,
   else NY values (a cheaper integration); sb < sa integrates
   downwards. Outputs at sout[0..nout) (ordered from sa to sb) go to fn. On failure returns a
   negative status with a message in err naming s and the cause. */
int meridian_segment(meridian *m, double p0, double sa, double sb, const double *y0, double *yout,
                     int sens, const double *sout, size_t nout, sample_fn fn, void *user,
                     char *err);

/* How the last meridian_segment broke down: FAIL_NONE (it did not), FAIL_AXIS
   (the deformed meridian reached the axis) or FAIL_OTHER; with a breakdown,
   s and y (NY values) receive where and the state there. */
enum meridian_failure { FAIL_NONE = 0, FAIL_AXIS, FAIL_OTHER };
int meridian_failure(const meridian *m, double *s, double *y);

/* The zone a state belongs to and its pointwise values at arclength s. */
int meridian_point(const meridian *m, double s, const double *y, int zone, point_values *pv);
int meridian_zone_of(const meridian *m, double s, const double *y);

/* The limits N_s and lambda_theta at r = 0 for meridian_point (the apex). */
void meridian_set_apex(meridian *m, double N, double lambda);

/* Counters accumulated over all segments since the last reset. */
void meridian_stats(const meridian *m, long *nrhs, long *nsteps, long *nshots);
void meridian_reset_stats(meridian *m);

/* ---- nonlinear solves (newton.c) ---------------------------------------------- */

/* A KINSOL instance for n unknowns with a dense (mu = ml = -1) or band
   Jacobian supplied by the caller's callback. */
typedef int (*system_fn)(void *user, const double *u, double *f, double *jac);

typedef struct newton newton;

newton *newton_alloc(int n, int mu, int ml, char *err);
void newton_free(newton *nw);

/* Solves f(u) = 0 from the guess in u (overwritten with the root). uscale are
   typical magnitudes of the unknowns. fn fills f and, when jac is not NULL,
   the Jacobian (dense: column-major n x n; band: see newton.c). Returns 0 or a
   negative status with err set; *iters and *fnorm report the work. The solve
   has converged when the max-norm of f is below ftol or the scaled Newton
   step below steptol, or when a stalled iteration ends below stall. */
int newton_solve(newton *nw, system_fn fn, void *user, double *u, const double *uscale,
                 const double *fscale, double ftol, double steptol, double stall, int max_iters,
                 int *iters, double *fnorm, char *err);

/* Band Jacobian entry (i, j) in the storage newton_solve passes to fn. */
#define BAND_AT(jac, mu, ml, i, j) ((jac)[(size_t)(j) * ((mu) + (ml) + 1) + ((i) - (j) + (mu))])

/* The Jacobian of the last successful evaluation if it was made at u (the
   root just found, as a rule), else NULL. */
const double *newton_last_jacobian(const newton *nw, const double *u);

/* Solves J x = b with the Jacobian at u of the system last solved: that of
   the last evaluation if it was made at u (as a rule), else of a new one.
   Returns 0, or -1 if the evaluation fails or J is singular. */
int newton_tangent(newton *nw, const double *u, const double *b, double *x);
/* Makes the Jacobian of the last evaluation the one at u (evaluating there if
   needed). Returns 0 or -1. */
int newton_jacobian_at(newton *nw, const double *u);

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
    char errmsg[ERRMSG_LEN];
    char shot_err[ERRMSG_LEN];
    struct march_state *march; /* march.c */
};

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

/* ---- the canopy without a hole (apex.c) ---------------------------------------- */

int apex_state(const canopy_solver *S, double la, double p0, double s, double *y, double *dla,
               double *dp);
int apex_values(const canopy_solver *S, double la, double p0, double *N, double *kappa);
double apex_handover(const canopy_solver *S, double la, double p0);
int apex_sample_cap(const canopy_solver *S, double la, double p0, double sQ, const double *sout,
                    size_t n, sample_fn fn, void *user);
double apex_cap_height(const canopy_solver *S, double la, double p0, double sQ);

/* ---- sampling a solution (solution.c) ------------------------------------------- */

/* Integrates sol with outputs at sout (increasing s), reported in the order
   of integration; yend (may be NULL) receives the state at the end. */
int solution_sample(const canopy_solver *S, const solution *sol, const double *sout, size_t nout,
                    sample_fn fn, void *user, double *yend, char *err);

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
   u[0] is held at the value in sol and P becomes the unknown instead
   (natural parameter lambda_theta0, for passing limit loads); *P is then
   updated. On success the tangent du/dP (or d(P, u1...)/du0 with fix) is in
   tangent (may be NULL). */
int shoot_solve(canopy_solver *S, shooter *sh, solution *sol, int fix, int max_iters,
                double *tangent, int *iters, char *err);
/* |d(lambda_theta(E) - 1)/d log u_j| at the last root when it had one
   segment, else 0. */
double shoot_sensitivity(const shooter *sh);
/* The growth int kappa ds of the layout from its node values (no
   integration): the total and the largest over one segment. */
double shoot_growth(const canopy_solver *S, const solution *sol, double *worst);
/* The number of segments the settings ask for at total growth g. */
int shoot_segments_for(const canopy_solver *S, double g, double budget);
/* A new layout of nseg segments (nseg <= 0: automatic from the growth, with
   the given budget per segment) for the solution src, sampled at its nodes;
   nodes also at corners of the undeformed meridian. */
int shoot_relayout(const canopy_solver *S, const solution *src, int nseg, double budget,
                   solution *dst, char *err);
/* Samples src at the nodes of the layout dst (keeps dst's layout). */
int shoot_resample(const canopy_solver *S, const solution *src, solution *dst, char *err);

/* ---- continuation (continuation.c) ---------------------------------------------- */

typedef struct history history;
history *history_alloc(void);
void history_free(history *h);
void history_clear(history *h);

/* Brings the held solution to load P (scaled): continuation from the held
   one, else a cold start. Returns 0, or a failure with S->errmsg set;
   CANOPY_ELIMIT with S->limit_load when P lies beyond a limit load. */
int continuation_reach(canopy_solver *S, double P);
/* Newton from the guess; on success the root is held, with its tangent,
   and the layout adapted. */
int continuation_hold(canopy_solver *S, solution *guess);
/* A cold start at P from nothing (see continuation.c). */
int continuation_cold(canopy_solver *S, double P);
/* The bracket of the ring residual on lambda_theta0 at pressure p0 (0: on
   the curve of zero reaction), for the reaction of Fig. 3. */
int continuation_bracket(canopy_solver *S, double P, double p0, double *lt0, double *slope);
/* d(lambda_theta0, p0)/dP of the held root (from the skirt) in the user's
   units. Returns 0, or -1 without one. */
int continuation_tangent(const canopy_solver *S, double t[2]);

/* ---- results (results.c) --------------------------------------------------------- */

#define RESULT_POINTS 501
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

/* ---- marching scheme (march.c) ---------------------------------------------------- */

int march_solve(canopy_solver *S, double P, canopy_result *res);
canopy_profile *march_profile(canopy_solver *S, size_t n);
void march_free(canopy_solver *S);

#endif /* CANOPY_IMPL_H */
