/*
 * canopy: steady shape, stress resultants and wrinkle zones of an axisymmetric
 * parachute canopy (Ofir, Givoli, Libai, "An axisymmetric parachute model with
 * wrinkling").
 *
 * Usage in three steps:
 *
 *   canopy_scene *sc = canopy_scene_alloc();
 *   canopy_scene_set(sc, "shape.type", "parabola");  ... or canopy_scene_load()
 *   canopy_solver *s = canopy_solver_alloc(sc);       NULL: see canopy_scene_errmsg
 *   canopy_result res;
 *   int st = canopy_solve(s, 0.4, &res);              st < 0: see canopy_solver_errmsg
 *   canopy_solver_free(s); canopy_scene_free(sc);
 *
 * Conventions: every function that can fail returns a canopy_status; negative
 * values are failures. Each object keeps the text of its own last error. The
 * library keeps no global state, never prints, exits or aborts; distinct
 * objects may be used from distinct threads at the same time. All quantities
 * are in the paper's nondimensional units; N_s and N_theta are per unit
 * undeformed length; s is the undeformed arclength measured from the skirt C.
 */
#ifndef CANOPY_H
#define CANOPY_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CANOPY_VERSION "0.1.0"

/* Status codes. Zero is success; negative values are failures. */
typedef enum {
    CANOPY_SUCCESS = 0,
    CANOPY_EINVAL = -1,       /* invalid input (key, value, argument) */
    CANOPY_ENOMEM = -2,       /* out of memory */
    CANOPY_EIO = -3,          /* file missing, unreadable or not writable */
    CANOPY_ENOCONV = -4,      /* the nonlinear (shooting) solve did not converge */
    CANOPY_EINTEGRATE = -5,   /* the meridian integration broke down */
    CANOPY_EUNSUPPORTED = -6, /* valid input that this version cannot solve */
    CANOPY_ESUNDIALS = -7,    /* an unexpected SUNDIALS failure */
    CANOPY_ELIMIT = -8        /* the load exceeds the limit load of the canopy (no equilibrium) */
} canopy_status;

/* A static English description of a status code. */
const char *canopy_strerror(int status);

/* A short lower-case word for a status ("converged", "invalid", ...), for JSON. */
const char *canopy_status_word(int status);

/* ------------------------------------------------------------------------ */
/* Scenes: the description of one problem (shape, cords, material, pressure, */
/* load, solver settings), as in a scene file.                                */

typedef struct canopy_scene canopy_scene;

/* A scene with every default set and no shape or cord length; NULL if out of
   memory. Free with canopy_scene_free. */
canopy_scene *canopy_scene_alloc(void);

/* Frees a scene; NULL is accepted. */
void canopy_scene_free(canopy_scene *scene);

/* A deep copy; NULL if out of memory. */
canopy_scene *canopy_scene_clone(const canopy_scene *scene);

/* Reads an INI scene file into the scene (keys given in the file replace the
   current values). Paths inside the file are relative to the file.
   Returns CANOPY_EIO (missing/unreadable file) or CANOPY_EINVAL (unknown
   section or key, bad value) with a message naming file, line and key. */
int canopy_scene_load(canopy_scene *scene, const char *path);

/* Sets one key, "section.key", from its text value, as --set does. Relative
   paths are taken relative to base_dir (NULL: the working directory).
   Returns CANOPY_EINVAL with a message naming the key. */
int canopy_scene_set(canopy_scene *scene, const char *key, const char *value, const char *base_dir);

/* Checks the whole scene for consistency (required keys present, L larger
   than the skirt radius, tables valid, ...) and loads referenced data files.
   canopy_solver_alloc calls it. */
int canopy_scene_validate(canopy_scene *scene);

/* The message of the last failure on this scene ("" if none). */
const char *canopy_scene_errmsg(const canopy_scene *scene);

/* The load P of the scene's [load] section. */
double canopy_scene_load_P(const canopy_scene *scene);

/* ---- user-supplied models: the built-in shapes, pressures and material laws
   are implemented through these same callbacks. A callback returns 0 on
   success and nonzero when it cannot evaluate (the solver then treats the
   state as inadmissible). The library never frees user data; it must outlive
   every solver made from the scene. */

/* An undeformed meridian as a regular curve x(t) = (z(t), r(t)), t in
   [t0, t1], t0 at the skirt C: fills x, dx = x'(t) and ddx = x''(t). r must
   be positive on [t0, t1] (a canopy with a hole). */
typedef int (*canopy_shape_fn)(double t, double x[2], double dx[2], double ddx[2], void *user);

/* Replaces [shape] with a user curve. Returns CANOPY_EINVAL if t1 <= t0 or fn
   is NULL. */
int canopy_scene_set_shape(canopy_scene *scene, canopy_shape_fn fn, double t0, double t1,
                           void *user);

/* The shape f(chi) of the pressure p(s) = p0 f(s/S), chi in [0, 1], eq. (44);
   f >= 0, not identically 0. The integrator stops at the knots of a pressure
   table, where its PCHIP is only C^1, but knows nothing of the kinks of a
   user's f: a smooth f keeps results to the tolerance, a table of rows is
   the way to give a piecewise one. */
typedef double (*canopy_pressure_fn)(double chi, void *user);

/* Replaces [pressure] with a user distribution. */
int canopy_scene_set_pressure(canopy_scene *scene, canopy_pressure_fn fn, void *user);

/* A membrane law in the form the meridian equations use (paper (12)-(16)):
   taut: lambda_s and N_theta at given (N_s, lambda_theta), with
   d[0] = dls/dNs, d[1] = dls/dlt, d[2] = dNt/dNs, d[3] = dNt/dlt;
   wrinkled: lambda_s and dls/dNs at given N_s when N_theta = N_cr. N_theta
   must increase with lambda_theta at fixed N_s (the wrinkle test relies on
   it). modulus is the small-strain stiffness E h, for node placement. */
typedef struct {
    int (*taut)(double Ns, double lt, double *ls, double *Nt, double d[4], void *user);
    int (*wrinkled)(double Ns, double N_cr, double *ls, double *dls, void *user);
    double modulus;
    void *user;
} canopy_material_law;

/* Replaces the [material] law (N_cr stays the scene's material.N_cr); the
   struct is copied. Returns CANOPY_EINVAL for a NULL callback or modulus <= 0. */
int canopy_scene_set_material(canopy_scene *scene, const canopy_material_law *law);

/* ------------------------------------------------------------------------ */
/* Solver                                                                    */

typedef struct canopy_solver canopy_solver;

/* Maximum number of wrinkle zones reported in a result. */
#define CANOPY_MAX_ZONES 16

/* Wrinkle zones (and taut gaps between them) shorter than this fraction of
   the meridian length S are not reported: at large stiffness the wrinkle
   margin grazes zero near a zone end, and the integrator's root finding can
   report zero-length zones there. */
#define CANOPY_ZONE_MIN_FRACTION 1e-9

/* The outcome of one solve at one load. Plain data: copy it freely. */
typedef struct {
    double load;                           /* P */
    double pressure;                       /* p (p0 for non-uniform pressure) */
    double lambda_theta0;                  /* hoop stretch at the skirt C */
    double reaction;                       /* ring reaction R = 2 pi F_E sin(phibar_E) */
    int nzones;                            /* number of wrinkle zones */
    double zones[CANOPY_MAX_ZONES][2];     /* [s_begin, s_end] of each zone */
    double wrinkle_fraction;               /* wrinkled undeformed length / meridian_length */
    double max_Ns, max_Ntheta;             /* over the whole meridian */
    double max_lambda_s, max_lambda_theta; /* over taut zones only */
    double min_wrinkle_margin;             /* min over s of N_theta,taut - N_cr (< 0: wrinkled) */
    double s_min_margin;                   /* where that minimum is attained */
    double top_height;                     /* zbar(E) - zbar(C) */
    double meridian_length;                /* S, undeformed */
    double apex_stretch;                   /* apex scenes only, else 0 */
    double apex_curvature;                 /* deformed curvature at the apex, else 0 */
    int newton_iterations;                 /* nonlinear iterations (all continuation steps) */
    long rhs_evaluations;                  /* ODE right-hand-side evaluations */
    long ode_steps;                        /* CVODE steps */
    long shots;                            /* meridian integrations */
    double residual_norm;                  /* final max-norm of the shooting residuals (README) */
    double cpu_seconds;                    /* CPU time of this solve (the calling thread's) */
    double max_rbar;   /* the largest deformed radius (the inflated radius; max_rbar / r(C)
                          is the inflated-to-constructed ratio) */
    double s_max_rbar; /* where it is attained */
} canopy_result;

/* A solver for the given (validated) scene; the scene is copied, so it may be
   freed or changed afterwards. NULL on failure: then canopy_scene_errmsg(scene)
   says why. Free with canopy_solver_free. */
canopy_solver *canopy_solver_alloc(canopy_scene *scene);

/* Frees a solver; NULL is accepted. */
void canopy_solver_free(canopy_solver *solver);

/* The message of the last failure on this solver ("" if none). */
const char *canopy_solver_errmsg(const canopy_solver *solver);

/* Solves at load P. The previous converged solution of this solver, if any,
   is the starting guess (incremental loading); a cold start that fails is
   retried by continuation in P. On success fills *res and returns
   CANOPY_SUCCESS. */
int canopy_solve(canopy_solver *solver, double P, canopy_result *res);

/* After a solve that returned CANOPY_ELIMIT: the limit load (the largest
   load of the branch of equilibria, located to 1e-6 relative or better);
   else NAN. */
double canopy_solver_limit_load(const canopy_solver *solver);

/* CPU seconds that canopy_solver_alloc took (the models' tables: the
   arclength of a parametric meridian, the pressure table, the integrator);
   not part of any solve's cpu_seconds. */
double canopy_solver_setup_seconds(const canopy_solver *solver);

/* Forgets the previous solution, so that the next solve starts cold. */
void canopy_solver_reset(canopy_solver *solver);

/* Called after each load of a sweep: index, count, the load, its status and
   result; return nonzero to stop the sweep. */
typedef int (*canopy_progress_fn)(size_t i, size_t n, double P, int status,
                                  const canopy_result *res, void *user);

/* Incremental loading over n loads (in the given order), each solve starting
   from its predecessor with a secant predictor. res[i] and status[i] (either
   may be NULL) receive each load's outcome; a failed load does not stop the
   sweep. Returns CANOPY_SUCCESS if every load converged, else the first
   failure's status. */
int canopy_sweep(canopy_solver *solver, const double *loads, size_t n, canopy_result *res,
                 int *status, canopy_progress_fn progress, void *user);

/* For a trial pressure p_trial at load P, solves lambda_theta(E) = 1 for
   lambda_theta0 only and returns the ring reaction R(p_trial) (paper Fig. 3,
   eqs. (25), (29)). */
int canopy_reaction(canopy_solver *solver, double P, double p_trial, double *lambda_theta0,
                    double *reaction);

/* The meridian of the last converged solution, sampled at n >= 2 points
   uniform in s plus every zone interface (so count >= n). All arrays are
   owned by the profile; free it with canopy_profile_free. */
typedef struct {
    size_t count;
    double *s, *z, *r; /* undeformed arclength, axial, radial */
    double *zbar, *rbar, *phibar;
    double *Ns, *Ntheta, *lambda_s, *lambda_theta;
    int *wrinkled; /* 1 inside a wrinkle zone */
} canopy_profile;

/* NULL on failure (no solution yet, out of memory): see canopy_solver_errmsg. */
canopy_profile *canopy_solver_profile(canopy_solver *solver, size_t n);

/* Frees a profile; NULL is accepted. */
void canopy_profile_free(canopy_profile *profile);

/* ------------------------------------------------------------------------ */
/* Critical loads (issue #3)                                                 */

/* A load at which a wrinkle zone appears or vanishes. */
typedef struct {
    double load; /* P, to a relative accuracy of 1e-6 or better */
    double s;    /* undeformed arclength at which the zone is born or dies */
    int event;   /* +1: the zone appears as P increases; -1: it vanishes;
                    CANOPY_EVENT_LIMIT: a limit load (s is NAN), beyond which no
                    equilibrium exists */
} canopy_critical_load;

#define CANOPY_EVENT_LIMIT 2

/* Loads at which canopy_critical scans its range (geometrically spaced);
   events closer together than one scan interval may be missed. */
#define CANOPY_CRITICAL_SCAN 60

/* Finds every load in [P_from, P_to] (0 < P_from < P_to) at which a wrinkle
   zone appears or vanishes, in increasing order of load. The indicator is the
   minimum over the meridian of N_theta,taut - N_cr (see canopy_wrinkle_margin):
   its sign changes are located by a safeguarded secant iteration in log P; a
   change of the zone count while the canopy stays wrinkled (a second zone, a
   split or a merger; event = sign of the change) by bisection. Every trial
   load is a canopy_solve, so the solver ends up holding one of them. Writes
   min(*count, cap) events to out (may be NULL when cap is 0); *count is the
   number found. Returns CANOPY_SUCCESS, CANOPY_EINVAL for a bad range, or the
   status of the first failed solve (the message names its load; the events of
   the rest of the range are still reported). */
int canopy_critical(canopy_solver *solver, double P_from, double P_to, canopy_critical_load *out,
                    size_t cap, size_t *count);

/* The minimum over the meridian of the wrinkle margin N_theta,taut - N_cr of
   the solution the solver holds, and the arclength s where it is attained
   (neither may be NULL): res.min_wrinkle_margin and res.s_min_margin of the
   held solution, located by root finding on the margin's derivative, so
   accurate to the integration's tolerance and smooth in P: negative when part
   of the meridian is wrinkled, about linear in P near a critical load.
   CANOPY_EINVAL without a solution; CANOPY_EUNSUPPORTED with
   solver.method = march. */
int canopy_wrinkle_margin(canopy_solver *solver, double *margin, double *s);

/* ------------------------------------------------------------------------ */
/* A-posteriori check of a solution                                          */

/* Profile points at which canopy_verify checks a solution. */
#define CANOPY_VERIFY_POINTS 501

/* What canopy_verify_detail measured. The mismatches are relative: rbar and
   zbar to the largest undeformed radius, phibar absolute, F = r N_s to its
   largest magnitude along the profile. */
typedef struct {
    double defect;     /* max(ode_defect, end_defect) */
    double ode_defect; /* largest mismatch of a re-integrated profile interval or span */
    double s;          /* start of the interval where ode_defect is attained */
    int component;     /* there: 0 rbar, 1 zbar, 2 phibar, 3 F */
    double end_defect; /* largest end-condition residual: at C phibar = beta + pi/2
                          with sin(beta) = rbar/L; at E lambda_theta = 1 and R / P = 0
                          (with a hole) or rbar = phibar = 0 (apex) */
    double load;       /* P = 2 pi F sin(phibar) at C, from the profile */
    double pressure;   /* p (p0) from the axial balance of the profile */
    size_t intervals;  /* integrations: spans of intervals and intervals */
    size_t failed;     /* of which the integration broke down (ode_defect = inf) */
    char message[256]; /* the first such breakdown ("" if none) */
} canopy_verify_info;

/* Checks the solution the solver holds a posteriori, independently of the
   method that found it: samples it with canopy_solver_profile at
   CANOPY_VERIFY_POINTS points, re-integrates the meridian equations over
   every profile interval from the profile's state at its start, with models
   of its own built from the solver's scene and a tolerance a hundred times
   tighter than solver.rtol (at most 1e-13), and compares the end state with
   the profile's; neighbouring intervals over which the linearised equations
   grow by a factor e^G <= e are integrated as one span, and a span that does
   not agree to e^-G of a tenth of the bound is checked as its two halves,
   each in the same way, down to single intervals; an interval with a
   mismatch above a tenth of the bound is checked again on a profile 100
   times finer (boundary layers). Intervals
   ending at an apex (r = 0) are skipped. *defect
   receives the largest relative mismatch of any interval and component, or
   of the end conditions (see canopy_verify_info); a sound solution has
   defect of order rtol, and canopy solve --verify rejects defect > canopy_verify_bound.
   canopy_solve calls it after every cold start of a canopy with a hole and
   rejects a root above the bound (CANOPY_ENOCONV). Returns CANOPY_SUCCESS (a breakdown of the
   re-integration makes the defect infinite), CANOPY_EINVAL without a
   solution (canopy_solver_errmsg says why), CANOPY_ENOMEM or
   CANOPY_ESUNDIALS. Does not change the held solution. */
int canopy_verify(canopy_solver *solver, double *defect);

/* The largest defect canopy solve --verify accepts: CANOPY_VERIFY_FACTOR
   times the solver's solver.rtol. */
#define CANOPY_VERIFY_FACTOR 100.0
double canopy_verify_bound(const canopy_solver *solver);

/* canopy_verify on n >= 2 profile points, with everything it measured. */
int canopy_verify_detail(canopy_solver *solver, size_t n, canopy_verify_info *info);

/* ------------------------------------------------------------------------ */
/* Continuation in a scene parameter                                         */

/* Called after each value of a parameter sweep: index, count, the value, its
   status, result and the failure's message ("" on success; valid during the
   call only); return nonzero to stop the sweep. */
typedef int (*canopy_param_progress_fn)(size_t i, size_t n, double value, int status,
                                        const canopy_result *res, const char *message, void *user);

/* Continuation in one numeric scene key ("section.key", as canopy_scene_set
   takes it, e.g. "cords.length" or "material.Eh"): for each of the n values
   (in the given order) a solver of the scene with the key set to that value
   solves at the scene's load.P. Each solve starts from the last converged
   root of the sweep, carried over to the changed scene (Newton there, then
   the usual continuation in P if the load was the key); where that fails,
   or for the first value, the solve starts cold. The scene is not changed
   (but for its message: a key that takes no number or a value the scene
   rejects fails that value with CANOPY_EINVAL, its message naming the key).
   res[i] and status[i] (either may be NULL) receive each value's outcome; a
   failed value does not stop the sweep. Returns CANOPY_SUCCESS if every
   value converged, else the first failure's status. */
int canopy_sweep_param(canopy_scene *scene, const char *key, const double *values, size_t n,
                       canopy_result *res, int *status, canopy_param_progress_fn progress,
                       void *user);

#ifdef __cplusplus
}
#endif

#endif /* CANOPY_H */
