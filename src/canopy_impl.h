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
} pressure;

int pressure_init(pressure *pr, const canopy_scene *sc, char *err);
void pressure_free(pressure *pr);

/* f(chi), chi = s / S in [0, 1]: the shape of p(s) = p0 f(s/S), eq. (44). */
double pressure_shape(const pressure *pr, double chi);

#endif /* CANOPY_IMPL_H */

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

/* Largest residual (scaled max-norm) accepted from a stalled iteration. */
#define STALL_FTOL 1e-6

newton *newton_alloc(int n, int mu, int ml, char *err);
void newton_free(newton *nw);

/* Solves f(u) = 0 from the guess in u (overwritten with the root). uscale are
   typical magnitudes of the unknowns. fn fills f and, when jac is not NULL,
   the Jacobian (dense: column-major n x n; band: see newton.c). Returns 0 or a
   negative status with err set; *iters and *fnorm report the work. The solve
   has converged when the max-norm of f is below ftol or the scaled Newton
   step below steptol. */
int newton_solve(newton *nw, system_fn fn, void *user, double *u, const double *uscale,
                 const double *fscale, double ftol, double steptol, int max_iters, int *iters,
                 double *fnorm, char *err);

/* Band Jacobian entry (i, j) in the storage newton_solve passes to fn. */
#define BAND_AT(jac, mu, ml, i, j) ((jac)[(size_t)(j) * ((mu) + (ml) + 1) + ((i) - (j) + (mu))])

/* The Jacobian of the last successful evaluation if it was made at u (the
   root just found, as a rule), else NULL. */
const double *newton_last_jacobian(const newton *nw, const double *u);

/* Solves J x = b with the Jacobian at u of the system last solved: that of
   the last evaluation if it was made at u (as a rule), else of a new one.
   Returns 0, or -1 if the evaluation fails or J is singular. */
int newton_tangent(newton *nw, const double *u, const double *b, double *x);

/* ---- multiple shooting (multiple.c) ------------------------------------------- */

/* Nodes s[0] = 0 < ... < s[nseg] = S. Unknowns u: lambda_theta0, p, then
   (rb, phb, F, p) at each interior node, so that the Jacobian is banded. */
typedef struct {
    int nseg;
    int apex; /* from the apex down: s[0] = s_Q > ... > s[nseg] = 0, block 0 (lambda_a, p) */
    double *s, *store;            /* the nodes; the block the arrays below live in */
    double *u, *u_prev, *u_prev2; /* the solution and the two before it */
    double P, P_prev, P_prev2;
    int have_prev; /* how many of those two exist */
    double F_end;  /* F at the end of the last segment, last evaluation */
    double *dfdP;  /* d residuals / d P at the last evaluation with a Jacobian */
    double *dudP;  /* tangent of the current solution, if have_tangent */
    int have_tangent;
    newton *nw;
} multishoot;

/* Starts multiple shooting from the solution the solver holds. */
int ms_start(canopy_solver *S);
/* Newton (at most max_iters iterations) on the multiple-shooting equations
   at load P from a secant or zero-order prediction; on success the solver
   holds the new solution. */
int ms_solve_at(canopy_solver *S, double P, int max_iters);
/* Places the nodes anew from the held solution when the growth of the
   solutions between nodes calls for it. */
int ms_adapt(canopy_solver *S);
/* Places the nodes anew when the layout has more than 1.5 times the
   segments the budget asks for (after a long continuation). */
int ms_refit(canopy_solver *S);
/* The growth int kappa ds of the held layout by the trapezoidal rule on the
   node values of F (no integration): the total, and in *worst the largest
   over one segment. */
double ms_growth(const canopy_solver *S, double *worst);
int ms_sample(canopy_solver *S, const double *sout, size_t nout, sample_fn fn, void *user,
              double *yend);
void ms_free(multishoot *ms);
int ms_apex_init(canopy_solver *S, const canopy_profile *hole, double P, double la, double p);

/* ---- canopy without a hole (apex.c) --------------------------------------------- */

/* The state at arclength s near the apex for apex stretch la and pressure
   p0 (the spherical cap of the Laplace law), with d(rb, phb, F)/d la and
   d/d p0 (either may be NULL). Returns -1 if no such state exists. */
int apex_state(const canopy_solver *S, double la, double p0, double s, double *y, double *dla,
               double *dp);
/* N_a and the deformed apex curvature for (la, p0). */
int apex_values(const canopy_solver *S, double la, double p0, double *N, double *kappa);
/* The hand-over point s_Q where phibar = solver.apex_eps_phi. */
double apex_handover(const canopy_solver *S, double la, double p0);
/* Samples the cap of the held solution at sout (descending, all > s_Q). */
int apex_sample_cap(canopy_solver *S, const double *sout, size_t n, sample_fn fn, void *user);
/* Height of the cap above Q. */
double apex_cap_height(const canopy_solver *S);
/* Cold start at load P from the same canopy with a small hole. */
int apex_cold(canopy_solver *S, double P);

/* ---- solver (shoot.c) ---------------------------------------------------------- */

struct canopy_solver {
    canopy_scene *scene;
    geometry geo;
    material mat;
    pressure pr;
    solver_settings set;
    meridian *mer;
    newton *nw2, *nw1;
    double r0;             /* skirt radius */
    double fmean;          /* area-weighted mean of the pressure shape */
    double cond;           /* sensitivity of the last single-shooting root (shoot.c) */
    int long_continuation; /* continue_to is on a long way: more segments */
    int ms_active;
    int apex; /* a canopy without a hole */
    multishoot ms;
    /* the converged solution this solver holds (incremental loading) */
    int have_solution;
    double P, u[2];           /* load, (lambda_theta0, p0) */
    double FE;                /* F at the ring, for ring-down shooting */
    double dudP[2];           /* tangent at the solution */
    double P_prev, u_prev[2]; /* the solution before it, for the predictor (P_prev = 0: none) */
    int newton_iterations;    /* accumulated over the current solve */
    /* data of the system being solved */
    double cur_P, cur_p;
    double cache_dP[2];
    char shot_err[ERRMSG_LEN];
    char errmsg[ERRMSG_LEN];
    /* march.c (solver.method = march): the last converged march; NULL until
       then, freed by march_free */
    struct march_state *march;
};

/* The state at the skirt C for load P and hoop stretch lt0: (6), (17)-(21).
   dy0 (may be NULL) receives d(rb, phb, F)/d lt0. Returns -1 if rb0 >= L. */
int skirt_state(const canopy_solver *S, double P, double lt0, double *y0, double *dy0);

/* Makes (P, u) the held solution; the one held before becomes the previous
   one of the predictor. */
void hold_solution(canopy_solver *S, double P, const double *u);
/* Forgets the held solution. */
void drop_solution(canopy_solver *S);

/* Residual tolerances of Newton (shoot.c). */
double newton_ftol(const canopy_solver *S);
double newton_steptol(const canopy_solver *S);
double pressure_scale(const canopy_solver *S, double P);

/* The cord conditions at C, (17)-(18) and (6) with I = 0, as residuals f (2)
   of the state yC, and, if jac, their derivatives (2 x ncol, column-major)
   along the ncol directions dy (3 values each). */
void cord_residuals(const canopy_solver *S, double P, const double *yC, const double *dy, int ncol,
                    double *f, double *jac);

/* Whether the held solution is sampled from E down to C. */
int solution_descending(const canopy_solver *S);

/* Integrates the converged solution with outputs at sout (increasing s),
   reported in the order of integration (from C up, or from E down, see
   solution_descending); yend (may be NULL) receives the state at the end of
   the pass. */
int solution_sample(canopy_solver *S, const double *sout, size_t nout, sample_fn fn, void *user,
                    double *yend);

/* The paper's own marching scheme (Section 3.2, march.c): solves at load P
   with solver.method = march and fills res completely. */
int march_solve(canopy_solver *S, double P, canopy_result *res);

/* Uniform output points of the pass that fills a result: its maxima and the
   minimum of the wrinkle margin are refined by parabolas (profile.c). */
#define RESULT_POINTS 501

/* Fills the meridian-derived fields of res from the converged solution. */
int solution_results(canopy_solver *S, canopy_result *res);

/* The minimum of the parabola through three points (s distinct, in either
   order), when it lies between the outer two; else the middle value. */
void parabola_min(const double *s, const double *g, double *gmin, double *smin);

/* ---- marching scheme (march.c) ---------------------------------------------------- */
/* Added with issue #6. march_solve is declared above. */

/* The meridian of the last converged march, resampled by linear interpolation
   at n >= 2 points uniform in s plus both sides of every zone interface. NULL
   on failure, with S->errmsg set. */
canopy_profile *march_profile(canopy_solver *S, size_t n);

/* Frees what march_solve keeps in S (S->march); safe to call more than once. */
void march_free(canopy_solver *S);
