/* One segment of the meridian ODE (meridian.c). Private to the library. */
#ifndef CANOPY_MERIDIAN_H
#define CANOPY_MERIDIAN_H

#include "geometry.h"
#include "material.h"
#include "pressure.h"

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
   with the old and then with the new zone); with SEG_EXTREMA also at the
   extrema rows, whose zone carries ROW_EXTREMUM. Return nonzero to stop. */
typedef int (*sample_fn)(void *user, double s, const double *y, int zone);

/* meridian_segment flags. SEG_SENS: the sensitivities travel with the state.
   SEG_EXTREMA (with a sample_fn): a row, its zone or'ed with ROW_EXTREMUM, at
   every local maximum of N_s, N_theta, lambda_s, lambda_theta and rbar along
   the segment, at every extremum of the wrinkle margin and at every stop
   (corner or knot), each located by CVODE's root finding on the derivative
   along the trajectory: maxima and minima taken over the rows are then exact
   to the integration's tolerance, whatever the output points. */
enum { SEG_SENS = 1, SEG_EXTREMA = 2 };
#define ROW_EXTREMUM 0x100

/* Pointwise quantities at a state (closure of formulation.md section 1). */
typedef struct {
    double z, r, Ns, Nt, ls, lt, margin; /* margin = N_theta,taut - N_cr */
    double r_s;                          /* dr/ds of the undeformed meridian */
    double dmargin[2];                   /* d margin / d(N_s, lambda_theta) */
    double dls[2];                       /* d lambda_s / d(N_s, lambda_theta), in the zone */
    int zone;
} point_values;

typedef struct meridian meridian;

meridian *meridian_alloc(const geometry *g, const material *mat, const pressure *pr,
                         const solver_settings *set, char *err);
void meridian_free(meridian *m);

/* Integrates from sa to sb starting at y0 (NY values) with
   pressure magnitude p0, the zone taken from the state. yout receives the
   NYS values at sb with the sensitivities relative to sa when flags has
   SEG_SENS, else NY values (a cheaper integration); sb < sa integrates
   downwards. Outputs at sout[0..nout) (ordered from sa to sb) go to fn. On failure returns a
   negative status with a message in err naming s and the cause. */
int meridian_segment(meridian *m, double p0, double sa, double sb, const double *y0, double *yout,
                     int flags, const double *sout, size_t nout, sample_fn fn, void *user,
                     char *err);

/* How the last meridian_segment broke down: FAIL_NONE (it did not), FAIL_AXIS
   (the deformed meridian reached the axis) or FAIL_OTHER; with a breakdown,
   s and y (NY values) receive where and the state there. */
enum meridian_failure { FAIL_NONE = 0, FAIL_AXIS, FAIL_OTHER };
int meridian_failure(const meridian *m, double *s, double *y);

/* The zone a state belongs to and its pointwise values at arclength s. */
int meridian_point(const meridian *m, double s, const double *y, int zone, point_values *pv);
int meridian_zone_of(const meridian *m, double s, const double *y);

/* d(rb, zb, phb, F)/ds at a state (NY values of dy) in the given zone, at
   pressure magnitude p0; 0, or -1 if the state has no stretch. */
int meridian_slope(const meridian *m, double p0, double s, const double *y, int zone, double *dy);
/* d/ds of the wrinkle margin N_theta,taut - N_cr along the trajectory
   through a state; NAN if the state has no stretch. */
double meridian_margin_slope(const meridian *m, double s, const double *y, int zone);

/* The limits N_s and lambda_theta at r = 0 for meridian_point (the apex). */
void meridian_set_apex(meridian *m, double N, double lambda);

/* Counters accumulated over all segments since the last reset. */
/* New tolerances for the following segments. Returns 0 or -1. */
int meridian_set_tolerances(meridian *m, double rtol, double atol);
void meridian_stats(const meridian *m, long *nrhs, long *nsteps, long *nshots);
void meridian_reset_stats(meridian *m);
/* Adds the work of another integrator (a solver started from) to the counters. */
void meridian_add_stats(meridian *m, long nrhs, long nsteps, long nshots);

#endif /* CANOPY_MERIDIAN_H */
