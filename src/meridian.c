/*
 * The meridian ODE in undeformed arclength s (formulation.md section 1):
 *
 *   d rb /ds = -lambda_s cos(phb)                          (2), (11)
 *   d zb /ds =  lambda_s sin(phb)
 *   d phb/ds = (N_theta sin(phb) - p(s) lambda_s rb) / F   (7), (8), (1)
 *   d F  /ds = -N_theta cos(phb)                           d(r N_s)/ds, from (4)-(5)
 *
 * with r = r(t(s)) from the tabulated undeformed meridian, N_s = F / r,
 * lambda_theta = rb / r (3) and the material closure of
 * material.c: taut where N_theta,taut - N_cr >= 0, wrinkled (N_theta = N_cr)
 * elsewhere (formulation.md section 2). The form never divides by P - I, so it
 * stays regular at the ring, where the converged solution has P - I = 0.
 *
 * CVODE integrates each segment adaptively (Adams, fixed-point iteration:
 * the problem is not stiff at the tolerances that resolve it). Zone
 * interfaces are CVODE roots of N_theta,taut - N_cr; at each one the zone
 * flips and CVODE restarts cleanly from the interface. The right-hand side
 * is continuous across an interface, so the sensitivities carried along
 * (the variational equations for d/d(rb, phb, F)(s_a) and d/dp0) need no
 * jump there. Crossing the axis (rb = 0), a slack meridian (F = 0) and a
 * vanishing stretch are roots too: they end the shot with a diagnosis, as
 * does a stall of the steps (STALL_STEPS).
 *
 * At a corner of a polyline meridian r(s) has a kink: the state and its
 * first derivative are continuous (the right-hand side uses r, not dr/ds)
 * but the second derivative jumps, so no step may straddle one. At a knot of
 * a pressure table (PCHIP, only C^1) the third derivative jumps. Steps of
 * the high-order Adams method across either lose accuracy that the local
 * error control does not catch: on elliptic_hole_nonuniform (5 interior
 * knots) max N_s was off by up to 370 rtol, p by 16 rtol, at rtol 1e-8, when
 * the integrator went straight through the knots. CVODE stops at each corner and
 * knot (its stop time) and restarts there, as at an interface; a stop is not
 * a zone event. A restart costs about ten steps.
 */
#include "meridian.h"
#include "sundials_compat.h"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ROOT_CURL: phibar leaves (-pi/2, 3 pi/2), a meridian that curls back on
   itself (formulation.md section 8): a failed trajectory, never a solution. */
/* ROOT_MAX_*: the maxima of SEG_EXTREMA (meridian.h), not watched without
   it (set_roots). */
enum {
    ROOT_ZONE = 0,
    ROOT_AXIS,
    ROOT_SLACK,
    ROOT_STRETCH,
    ROOT_EXTREMUM,
    ROOT_CURL,
    ROOT_MAX_NS,
    ROOT_MAX_NT,
    ROOT_MAX_LS,
    ROOT_MAX_LT,
    ROOT_MAX_RB,
    NROOTS
};

struct meridian {
    const geometry *geo;
    const material *mat;
    const pressure *pr;
    const solver_settings *set;
    SUNContext ctx;
    struct integrator {
        void *cvode;
        N_Vector y, ytmp;
        SUNNonlinearSolver nls;
        int nroots;      /* NROOTS with SEG_EXTREMA, else ROOT_MAX_NS (see set_roots) */
    } full, plain, *cur; /* with and without the sensitivities */
    double p0;
    int zone;
    double apex_N, apex_lambda; /* limits at r = 0 */
    size_t nstops;              /* corners and pressure knots strictly inside (0, S), */
    double *stops;              /* increasing (see the head of the file) */
    int hidden;                 /* hidden_zone found a zone inside the last step */
    int extrema;                /* SEG_EXTREMA in the current segment */
    double dir;                 /* its direction of integration, +-1 */
    int fail;                   /* how the last segment broke down (enum meridian_failure) */
    double fail_s, fail_y[NY];  /* where, and the state there */
    long nrhs, nsteps, nshots;
};

int meridian_point(const meridian *m, double s, const double *y, int zone, point_values *pv)
{
    double d[4], ls_t, Nt_t, zt, rt;
    geometry_eval(m->geo, geometry_t_at(m->geo, s), &pv->z, &pv->r, &zt, &rt, NULL, NULL);
    pv->r_s = rt / sqrt(zt * zt + rt * rt); /* |x'| of a regular curve: no overflow */
    if (pv->r > 0.0) {
        pv->Ns = y[Y_F] / pv->r;
        pv->lt = y[Y_RB] / pv->r;
    } else { /* the apex itself: the equibiaxial limits */
        pv->Ns = m->apex_N;
        pv->lt = m->apex_lambda;
    }
    if (material_taut(m->mat, pv->Ns, pv->lt, &ls_t, &Nt_t, d) != 0) return -1;
    pv->margin = Nt_t - m->mat->Ncr;
    pv->dmargin[0] = d[2], pv->dmargin[1] = d[3];
    pv->zone = zone;
    if (zone == ZONE_TAUT) {
        pv->ls = ls_t;
        pv->Nt = Nt_t;
        pv->dls[0] = d[0], pv->dls[1] = d[1];
        return 0;
    }
    pv->Nt = m->mat->Ncr;
    pv->dls[1] = 0.0;
    return material_wrinkled(m->mat, pv->Ns, &pv->ls, &pv->dls[0]);
}

int meridian_zone_of(const meridian *m, double s, const double *y)
{
    point_values pv;
    if (meridian_point(m, s, y, ZONE_TAUT, &pv) != 0) return ZONE_TAUT;
    return pv.margin >= 0.0 ? ZONE_TAUT : ZONE_WRINKLED;
}

/* The state's own equations (the head of the file); returns d phb / ds. */
static inline double state_slope(const double *y, double ls, double Nt, double p, double c,
                                 double sn, double *f)
{
    f[Y_RB] = -ls * c;
    f[Y_ZB] = ls * sn;
    f[Y_PHB] = (Nt * sn - p * ls * y[Y_RB]) / y[Y_F];
    f[Y_F] = -Nt * c;
    return f[Y_PHB];
}

int meridian_slope(const meridian *m, double p0, double s, const double *y, int zone, double *dy)
{
    point_values pv;
    if (!(y[Y_F] > 0.0) || meridian_point(m, s, y, zone, &pv) != 0) return -1;
    state_slope(y, pv.ls, pv.Nt, p0 * pressure_shape(m->pr, s / m->geo->S), cos(y[Y_PHB]),
                sin(y[Y_PHB]), dy);
    return 0;
}

static int rhs(sunrealtype s, N_Vector yv, N_Vector ydot, void *user)
{
    meridian *m = user;
    /* the vectors are serial (vector_new): their data directly, not through
       the (unoptimised, in Debian) N_VGetArrayPointer */
    const double *y = NV_DATA_S(yv);
    double *f = NV_DATA_S(ydot);
    double r = geometry_r(m->geo, geometry_t_at(m->geo, s));
    double rb = y[Y_RB], phb = y[Y_PHB], F = y[Y_F];
    if (!(r > 0.0) || !(F > 0.0)) return 1; /* recoverable: CVODE cuts the step */
    double Ns = F / r, lt = rb / r, ls, Nt, d[4];
    if (m->zone == ZONE_TAUT) {
        if (material_taut(m->mat, Ns, lt, &ls, &Nt, d) != 0) return 1;
    } else {
        if (material_wrinkled(m->mat, Ns, &ls, &d[0]) != 0) return 1;
        Nt = m->mat->Ncr;
        d[1] = d[2] = d[3] = 0.0;
    }
    double fp = pressure_shape(m->pr, s / m->geo->S), p = m->p0 * fp;
    double c = cos(phb), sn = sin(phb);
    double fphb = state_slope(y, ls, Nt, p, c, sn, f);

    if (m->cur != &m->full) {
        m->nrhs++;
        return 0;
    }
    /* Jacobian A of (f_rb, f_phb, f_F) with respect to (rb, phb, F):
       N_s depends on F, lambda_theta on rb, both through 1/r. */
    double ls_rb = d[1] / r, ls_F = d[0] / r, Nt_rb = d[3] / r, Nt_F = d[2] / r;
    double A[3][3] = {
        {-c * ls_rb, ls * sn, -c * ls_F},
        {(sn * Nt_rb - p * (ls_rb * rb + ls)) / F, Nt * c / F,
         (sn * Nt_F - p * rb * ls_F) / F - fphb / F},
        {-c * Nt_rb, Nt * sn, -c * Nt_F},
    };
    const double *Phi = y + Y_PHI, *psi = y + Y_PSI;
    double *dPhi = f + Y_PHI, *dpsi = f + Y_PSI;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            dPhi[3 * i + j] = A[i][0] * Phi[j] + A[i][1] * Phi[3 + j] + A[i][2] * Phi[6 + j];
        dpsi[i] = A[i][0] * psi[0] + A[i][1] * psi[1] + A[i][2] * psi[2];
    }
    dpsi[1] += -ls * rb * fp / F; /* explicit d f_phb / d p0 */
    m->nrhs++;
    return 0;
}

/* d/ds of N_s = F / r and lambda_theta = rb / r along the solution, from the
   equations (d rb/ds = -lambda_s cos phibar, d F/ds = -N_theta cos phibar);
   -1 at the axis (r = 0). */
static int trajectory_slopes(const point_values *pv, const double *y, double *dNs, double *dlt)
{
    if (!(pv->r > 0.0)) return -1;
    double c = cos(y[Y_PHB]);
    *dNs = (-pv->Nt * c - pv->Ns * pv->r_s) / pv->r;
    *dlt = (-pv->ls * c - pv->lt * pv->r_s) / pv->r;
    return 0;
}

/* d/ds of the wrinkle margin g = N_theta,taut(N_s, lambda_theta) - N_cr along
   the solution. */
static double margin_slope(const point_values *pv, const double *y)
{
    double dNs, dlt;
    if (trajectory_slopes(pv, y, &dNs, &dlt) != 0) return 0.0;
    return pv->dmargin[0] * dNs + pv->dmargin[1] * dlt;
}

/* The roots ROOT_MAX_*: the derivatives of the maximised quantities along the
   direction of integration, which fall through zero at a maximum (N_theta is
   N_cr, a constant, in a wrinkled zone); 1 without the pointwise values pv.
   Only with SEG_EXTREMA (set_roots). */
static void maxima_roots(const meridian *m, const point_values *pv, const double *y, double *g)
{
    double dNs, dlt;
    if (!pv || trajectory_slopes(pv, y, &dNs, &dlt) != 0) {
        for (int i = ROOT_MAX_NS; i <= ROOT_MAX_RB; i++)
            g[i] = 1.0;
        return;
    }
    const double d = m->dir;
    g[ROOT_MAX_NS] = d * dNs;
    g[ROOT_MAX_NT] =
        pv->zone == ZONE_TAUT ? d * (pv->dmargin[0] * dNs + pv->dmargin[1] * dlt) : 1.0;
    g[ROOT_MAX_LS] = d * (pv->dls[0] * dNs + pv->dls[1] * dlt);
    g[ROOT_MAX_LT] = d * dlt;
    g[ROOT_MAX_RB] = -d * pv->ls * cos(y[Y_PHB]);
}

double meridian_margin_slope(const meridian *m, double s, const double *y, int zone)
{
    point_values pv;
    return meridian_point(m, s, y, zone, &pv) == 0 ? margin_slope(&pv, y) : NAN;
}

/* The roots: the margin (zone interfaces), its extrema (where a zone thinner
   than a step could hide, see meridian_segment), the breakdowns and the
   maxima of SEG_EXTREMA. */
static int roots(sunrealtype s, N_Vector yv, sunrealtype *g, void *user)
{
    meridian *m = user;
    const double *y = NV_DATA_S(yv);
    point_values pv;
    g[ROOT_AXIS] = y[Y_RB];
    g[ROOT_SLACK] = y[Y_F];
    g[ROOT_CURL] = (y[Y_PHB] + 0.5 * M_PI) * (1.5 * M_PI - y[Y_PHB]);
    if (meridian_point(m, s, y, m->zone, &pv) != 0) {
        /* no stretch exists for this state: signal it through ROOT_STRETCH */
        g[ROOT_ZONE] = m->zone == ZONE_TAUT ? 1.0 : -1.0;
        g[ROOT_STRETCH] = -1.0;
        g[ROOT_EXTREMUM] = 1.0;
        if (m->extrema) maxima_roots(m, NULL, y, g);
        return 0;
    }
    g[ROOT_ZONE] = pv.margin;
    g[ROOT_STRETCH] = pv.ls;
    g[ROOT_EXTREMUM] = margin_slope(&pv, y);
    if (m->extrema) maxima_roots(m, &pv, y, g);
    return 0;
}

/* One CVODE instance for n states: NYS with the sensitivities, which then
   take part in the error control (a sensitivity integrated on steps chosen
   for the state alone is not accurate enough for Newton at small loads), or
   NY without them, for the cheap shots of bracketing. */
static int integrator_init(meridian *m, struct integrator *it, int n)
{
    const solver_settings *set = m->set;
    it->y = vector_new(n, m->ctx);
    it->ytmp = vector_new(n, m->ctx);
    if (!it->y || !it->ytmp) return -1;
    N_VConst(0.0, it->y);
    it->cvode = CVodeCreate(CV_ADAMS, m->ctx);
    if (!it->cvode) return -1;
    COMPAT_SILENCE_CVODE(it->cvode);
    if (CVodeInit(it->cvode, rhs, 0.0, it->y) != CV_SUCCESS) return -1;
    if (CVodeSStolerances(it->cvode, set->rtol, set->atol) != CV_SUCCESS) return -1;
    if (CVodeSetUserData(it->cvode, m) != CV_SUCCESS) return -1;
    if (CVodeSetMaxNumSteps(it->cvode, set->max_steps) != CV_SUCCESS) return -1;
    it->nls = SUNNonlinSol_FixedPoint(it->y, 0, m->ctx);
    if (!it->nls || CVodeSetNonlinearSolver(it->cvode, it->nls) != CV_SUCCESS) return -1;
    return 0;
}

/* The roots CVODE watches: the maxima of SEG_EXTREMA only in a segment that
   records them. CVODE's root search runs on every step at a cost that grows
   with the number of roots (Debian's unoptimised build: 20 % of the
   instructions of a cold solve at P = 1 with all eleven, 17 % with six). */
static int set_roots(struct integrator *it, int extrema)
{
    const int n = extrema ? NROOTS : ROOT_MAX_NS;
    if (it->nroots == n) return 0;
    if (CVodeRootInit(it->cvode, n, roots) != CV_SUCCESS) return -1;
    int dirs[NROOTS] = {0};
    for (int i = ROOT_MAX_NS; i < n; i++)
        dirs[i] = -1;
    if (CVodeSetRootDirection(it->cvode, dirs) != CV_SUCCESS) return -1;
    it->nroots = n;
    return 0;
}

/* Stops closer than this (relative to S) to the current point, to the end of
   the segment or to each other are not stopped at: the kink is within
   round-off of a restart anyway, and a stop time that close makes CVODE
   fail. */
#define STOP_GAP 1e-12

/* Steps in a row that advance s by at most STALL_ULPS units of its rounding
   end the shot: CVODE then integrates the state at a standing s, which is no
   trajectory of the ODE. It happens where every larger step fails its error
   test or the equations (a state where the material law has no taut
   solution ahead; the initial layer of a trial state far from equilibrium
   at the apex cap, whose sensitivities grow like 1 / F). Before, such shots
   took up to solver.max_steps each (most broke down in the end, the few
   that got through had integrated at a standing s on the way): 35-52 % of
   all steps on random scenes. */
#define STALL_STEPS 20
#define STALL_ULPS 8.0
/* A stall where F = r N_s has fallen below this fraction of its natural
   scale p rbar S (the meridional force that pressure over the meridian
   makes) is named as what it is: the meridian going slack, towards a point
   where the equations are singular (random cones with much hoop compression
   reach the ring so, docs/hard_cases.md). Only the message depends on it. */
#define SLACK_STALL 1e-3

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The corners of the meridian and the knots of a pressure table, in s. */
static int stops_init(meridian *m)
{
    const geometry *g = m->geo;
    const pressure *pr = m->pr;
    size_t nk = pr->dist == PRES_TABLE ? pr->n : 0, n = 0;
    if (g->ncorners + nk == 0) return 0;
    if (!(m->stops = malloc((g->ncorners + nk) * sizeof *m->stops))) return -1;
    for (size_t k = 0; k < g->ncorners; k++)
        m->stops[n++] = g->corner_s[k];
    for (size_t k = 0; k < nk; k++)
        if (pr->x[k] > STOP_GAP && pr->x[k] < 1.0 - STOP_GAP) m->stops[n++] = pr->x[k] * g->S;
    qsort(m->stops, n, sizeof *m->stops, by_value);
    m->nstops = 0;
    for (size_t k = 0; k < n; k++)
        if (m->nstops == 0 || m->stops[k] - m->stops[m->nstops - 1] > STOP_GAP * g->S)
            m->stops[m->nstops++] = m->stops[k];
    return 0;
}

static void integrator_free(struct integrator *it)
{
    if (it->cvode) CVodeFree(&it->cvode);
    if (it->nls) SUNNonlinSolFree(it->nls);
    if (it->y) N_VDestroy(it->y);
    if (it->ytmp) N_VDestroy(it->ytmp);
}

meridian *meridian_alloc(const geometry *g, const material *mat, const pressure *pr,
                         const solver_settings *set, char *err)
{
    meridian *m = calloc(1, sizeof *m);
    if (!m) {
        set_error(err, CANOPY_ENOMEM, "out of memory");
        return NULL;
    }
    m->geo = g, m->mat = mat, m->pr = pr, m->set = set;
    if (stops_init(m) != 0) {
        set_error(err, CANOPY_ENOMEM, "out of memory");
        meridian_free(m);
        return NULL;
    }
    if (compat_context_create(&m->ctx) != 0) goto fail;
    if (integrator_init(m, &m->full, NYS) != 0 || integrator_init(m, &m->plain, NY) != 0) goto fail;
    m->cur = &m->full;
    return m;
fail:
    set_error(err, CANOPY_ESUNDIALS, "could not set up CVODE");
    meridian_free(m);
    return NULL;
}

void meridian_free(meridian *m)
{
    if (!m) return;
    integrator_free(&m->full);
    integrator_free(&m->plain);
    if (m->ctx) SUNContext_Free(&m->ctx);
    free(m->stops);
    free(m);
}

static void accumulate(meridian *m)
{
    long nst = 0;
    CVodeGetNumSteps(m->cur->cvode, &nst);
    m->nsteps += nst;
}

static const char *cvode_flag_text(int flag)
{
    switch (flag) {
    case CV_TOO_MUCH_WORK:
        return "CV_TOO_MUCH_WORK (step limit reached)";
    case CV_TOO_MUCH_ACC:
        return "CV_TOO_MUCH_ACC (tolerance too tight)";
    case CV_ERR_FAILURE:
        return "CV_ERR_FAILURE (step size underflow)";
    case CV_CONV_FAILURE:
        return "CV_CONV_FAILURE (step size underflow)";
    case CV_REPTD_RHSFUNC_ERR:
        return "CV_REPTD_RHSFUNC_ERR (state left the admissible range)";
    case CV_RHSFUNC_FAIL:
        return "CV_RHSFUNC_FAIL";
    case CV_UNREC_RHSFUNC_ERR:
        return "CV_UNREC_RHSFUNC_ERR";
    case CV_RTFUNC_FAIL:
        return "CV_RTFUNC_FAIL";
    case CV_TOO_CLOSE:
        return "CV_TOO_CLOSE";
    default:
        return "CVODE failure";
    }
}

/* Emits the requested outputs in (sprev, s] from CVODE's interpolant, so that
   outputs never change the steps or the root locations. */
static int emit(meridian *m, double dir, double s, const double *sout, size_t nout, size_t *k,
                sample_fn fn, void *user, int *stop)
{
    while (*k < nout && dir * (s - sout[*k]) >= 0.0) {
        if (CVodeGetDky(m->cur->cvode, sout[*k], 0, m->cur->ytmp) != CV_SUCCESS) return -1;
        if (fn(user, sout[*k], N_VGetArrayPointer(m->cur->ytmp), m->zone)) {
            *stop = 1;
            return 0;
        }
        (*k)++;
    }
    return 0;
}

/* At an extremum of the margin: if the margin there has the sign of the other
   zone, a zone narrower than the last step lies between the step start and
   here, without a sign change at any step end. Its entry is found by
   bisection on CVODE's interpolant; *s and y are moved there and m->hidden
   is set, so that the caller treats the entry as an interface. */
static int hidden_zone(meridian *m, double *s, double *y)
{
    point_values pv;
    m->hidden = 0;
    if (meridian_point(m, *s, y, m->zone, &pv) != 0) return 0;
    double want = m->zone == ZONE_TAUT ? 1.0 : -1.0; /* the sign of the current zone */
    if (want * pv.margin >= 0.0) return 0;
    double tn, hu;
    void *cv = m->cur->cvode;
    if (CVodeGetCurrentTime(cv, &tn) != CV_SUCCESS || CVodeGetLastStep(cv, &hu) != CV_SUCCESS)
        return -1;
    double lo = tn - hu, hi = *s, *yt = N_VGetArrayPointer(m->cur->ytmp);
    for (int it = 0; it < 100 && fabs(hi - lo) > 1e-15 * (1.0 + fabs(hi)); it++) {
        double mid = 0.5 * (lo + hi);
        if (CVodeGetDky(cv, mid, 0, m->cur->ytmp) != CV_SUCCESS) return -1;
        if (meridian_point(m, mid, yt, m->zone, &pv) != 0 || want * pv.margin < 0.0)
            hi = mid;
        else
            lo = mid;
    }
    if (CVodeGetDky(cv, hi, 0, m->cur->ytmp) != CV_SUCCESS) return -1;
    memcpy(y, yt, (size_t)N_VGetLength(m->cur->y) * sizeof *y);
    *s = hi;
    m->hidden = 1;
    return 0;
}

/* Where CVODE stops next going from s towards sb (direction dir): the first
   stop strictly in between, else sb. */
static double next_stop(const meridian *m, double s, double sb, double dir)
{
    double gap = STOP_GAP * m->geo->S;
    for (size_t k = 0; k < m->nstops; k++) {
        double c = m->stops[dir > 0.0 ? k : m->nstops - 1 - k];
        if (dir * (c - s) > gap && dir * (sb - c) > gap) return c;
    }
    return sb;
}

/* Records a breakdown of the segment (see meridian_failure). */
static void broke(meridian *m, int kind, double s, const double *y)
{
    accumulate(m);
    m->fail = kind;
    m->fail_s = s;
    memcpy(m->fail_y, y, sizeof m->fail_y);
}

int meridian_failure(const meridian *m, double *s, double *y)
{
    if (m->fail != FAIL_NONE) {
        *s = m->fail_s;
        memcpy(y, m->fail_y, sizeof m->fail_y);
    }
    return m->fail;
}

int meridian_segment(meridian *m, double p0, double sa, double sb, const double *y0, double *yout,
                     int flags, const double *sout, size_t nout, sample_fn fn, void *user,
                     char *err)
{
    const int sens = flags & SEG_SENS;
    m->cur = sens ? &m->full : &m->plain;
    void *cv = m->cur->cvode;
    N_Vector yv = m->cur->y;
    double *y = N_VGetArrayPointer(yv);
    int ny = sens ? NYS : NY;
    memset(y, 0, (size_t)ny * sizeof *y);
    memcpy(y, y0, NY * sizeof *y);
    for (int i = 0; sens && i < 3; i++)
        y[Y_PHI + 4 * i] = 1.0;
    m->p0 = p0;
    m->zone = meridian_zone_of(m, sa, y);
    m->nshots++;
    m->fail = FAIL_NONE;
    int nevents = 0, stop = 0;
    double s_root = NAN, y_root[NYS]; /* the last root returned without a restart */
    size_t k = 0;
    double s = sa, dir = sb >= sa ? 1.0 : -1.0; /* CVODE integrates either way */
    m->extrema = (flags & SEG_EXTREMA) && fn, m->dir = dir;
    double tstop = next_stop(m, sa, sb, dir); /* sb or the next stop */
    if (!fn) nout = 0;
    if (set_roots(m->cur, m->extrema) != 0)
        return set_error(err, CANOPY_ESUNDIALS, "CVodeRootInit failed");
    if (CVodeReInit(cv, sa, yv) != CV_SUCCESS || CVodeSetStopTime(cv, tstop) != CV_SUCCESS)
        return set_error(err, CANOPY_ESUNDIALS, "CVodeReInit failed at s = %g", sa);
    while (k < nout && dir * (sout[k] - sa) <= 0.0) {
        if (fn(user, sout[k], y, m->zone)) return CANOPY_SUCCESS;
        k++;
    }
    const double ulps = STALL_ULPS * DBL_EPSILON * fmax(fabs(sa), fabs(sb));
    double s_last = s;
    for (long nsteps = 0, stalled = 0;; nsteps++) {
        if (nsteps >= m->set->max_steps) {
            broke(m, FAIL_OTHER, s, y);
            return set_error(err, CANOPY_EINTEGRATE,
                             "more than solver.max_steps = %ld steps by s = %.6g",
                             m->set->max_steps, s);
        }
        int flag = CVode(cv, sb, yv, &s, CV_ONE_STEP);
        y = N_VGetArrayPointer(yv);
        if (flag == CV_ILL_INPUT && !isnan(s_root)) {
            /* CVODE rejects a root function that is exactly zero at the root
               it returned and a rounding step past it ("root found at and
               very near t"), as a difference of nearly equal terms can be at
               an extremum (of the margin, or a maximum of SEG_EXTREMA): the
               integration restarts at the root */
            memcpy(y, y_root, (size_t)ny * sizeof *y);
            s = s_root, s_root = NAN;
            accumulate(m);
            if (CVodeReInit(cv, s, yv) != CV_SUCCESS || CVodeSetStopTime(cv, tstop) != CV_SUCCESS)
                return set_error(err, CANOPY_ESUNDIALS, "CVodeReInit failed at s = %g", s);
            continue;
        }
        s_root = NAN;
        if (flag < 0) {
            broke(m, FAIL_OTHER, s, y);
            return set_error(err, CANOPY_EINTEGRATE, "CVODE failed at s = %.6g: %s (flag %d)", s,
                             cvode_flag_text(flag), flag);
        }
        stalled = fabs(s - s_last) <= ulps ? stalled + 1 : 0, s_last = s;
        if (stalled == STALL_STEPS) {
            broke(m, FAIL_OTHER, s, y);
            const double Fscale = fabs(m->p0 * y[Y_RB]) * m->geo->S; /* p rbar S */
            if (Fscale > 0.0 && fabs(y[Y_F]) <= SLACK_STALL * Fscale)
                return set_error(err, CANOPY_EINTEGRATE,
                                 "the integration stalls at s = %.6g of S = %.6g, where the "
                                 "meridian goes slack: F = r N_s = %.3g is %.2g of p rbar S, and "
                                 "d phibar/ds has F in its denominator",
                                 s, m->geo->S, y[Y_F], y[Y_F] / Fscale);
            return set_error(err, CANOPY_EINTEGRATE,
                             "the integration stalls at s = %.6g of S = %.6g (%d steps within "
                             "the rounding of s)",
                             s, m->geo->S, STALL_STEPS);
        }
        int info[NROOTS] = {0}, interface = 0;
        if (flag == CV_ROOT_RETURN) {
            CVodeGetRootInfo(cv, info);
            interface = info[ROOT_ZONE] != 0;
            m->hidden = 0;
            if (!interface && info[ROOT_EXTREMUM] && hidden_zone(m, &s, y) != 0) {
                accumulate(m);
                return set_error(err, CANOPY_ESUNDIALS, "CVodeGetDky failed at s = %g", s);
            }
            interface = interface || m->hidden;
        }
        if (emit(m, dir, s, sout, nout, &k, fn, user, &stop) != 0) {
            accumulate(m);
            return set_error(err, CANOPY_ESUNDIALS, "CVodeGetDky failed at s = %g", s);
        }
        if (stop) break;
        if (info[ROOT_AXIS] || info[ROOT_SLACK] || info[ROOT_STRETCH] || info[ROOT_CURL]) {
            broke(m, info[ROOT_AXIS] ? FAIL_AXIS : FAIL_OTHER, s, y);
            return set_error(err, CANOPY_EINTEGRATE, "%s at s = %.6g",
                             info[ROOT_AXIS]    ? "the deformed meridian reaches the axis"
                             : info[ROOT_SLACK] ? "the meridian goes slack (N_s = 0)"
                             : info[ROOT_CURL]  ? "the meridian curls back (phibar < -pi/2)"
                                                : "the meridional stretch vanishes",
                             s);
        }
        /* a maximum or an extremum of the margin (SEG_EXTREMA) */
        if (m->extrema && flag == CV_ROOT_RETURN && !interface &&
            fn(user, s, y, m->zone | ROW_EXTREMUM))
            break;
        if (flag == CV_ROOT_RETURN && !interface)
            s_root = s, memcpy(y_root, y, (size_t)ny * sizeof *y);
        if (interface) {
            if (++nevents > m->set->max_events) {
                broke(m, FAIL_OTHER, s, y);
                return set_error(err, CANOPY_EINTEGRATE,
                                 "event chattering: more than %d zone interfaces by s = %.6g",
                                 m->set->max_events, s);
            }
            /* an interface row on each side, then the other zone begins:
               g = N_theta,taut - N_cr changed sign */
            if (fn && fn(user, s, y, m->zone)) break;
            m->zone = m->zone == ZONE_TAUT ? ZONE_WRINKLED : ZONE_TAUT;
            if (fn && fn(user, s, y, m->zone)) break;
            accumulate(m);
            tstop = next_stop(m, s, sb, dir);
            if (CVodeReInit(cv, s, yv) != CV_SUCCESS || CVodeSetStopTime(cv, tstop) != CV_SUCCESS)
                return set_error(err, CANOPY_ESUNDIALS, "CVodeReInit failed at s = %g", s);
            continue;
        }
        if (flag != CV_ROOT_RETURN && dir * (s - sb) >= 0.0) break;
        if (flag == CV_TSTOP_RETURN && tstop != sb) {
            /* at a corner or a knot (a kink: a row with SEG_EXTREMA): restart
               past it, with the next stop */
            if (m->extrema && fn(user, s, y, m->zone | ROW_EXTREMUM)) break;
            accumulate(m);
            tstop = next_stop(m, s, sb, dir);
            if (CVodeReInit(cv, s, yv) != CV_SUCCESS || CVodeSetStopTime(cv, tstop) != CV_SUCCESS)
                return set_error(err, CANOPY_ESUNDIALS, "CVodeReInit failed at the stop s = %g", s);
        }
    }
    accumulate(m);
    if (yout) memcpy(yout, y, (size_t)ny * sizeof *y);
    return CANOPY_SUCCESS;
}

void meridian_stats(const meridian *m, long *nrhs, long *nsteps, long *nshots)
{
    *nrhs = m->nrhs, *nsteps = m->nsteps, *nshots = m->nshots;
}

void meridian_set_apex(meridian *m, double N, double lambda)
{
    m->apex_N = N;
    m->apex_lambda = lambda;
}

void meridian_add_stats(meridian *m, long nrhs, long nsteps, long nshots)
{
    m->nrhs += nrhs, m->nsteps += nsteps, m->nshots += nshots;
}

void meridian_reset_stats(meridian *m)
{
    m->nrhs = m->nsteps = m->nshots = 0;
}

int meridian_set_tolerances(meridian *m, double rtol, double atol)
{
    for (int i = 0; i < 2; i++) {
        struct integrator *it = i == 0 ? &m->full : &m->plain;
        if (it->cvode && CVodeSStolerances(it->cvode, rtol, atol) != CV_SUCCESS) return -1;
    }
    return 0;
}
