/*
 * Critical loads: the loads at which a wrinkle zone appears or vanishes.
 *
 * The indicator is the minimum over the meridian of the wrinkle margin
 * g(s) = N_theta,taut - N_cr (formulation.md section 2): it is negative
 * exactly when some part of the meridian is wrinkled, and, unlike the zone
 * length (which grows like a square root from a birth), it varies smoothly
 * and about linearly in P through a critical load. Inside a zone the margin
 * is evaluated with the actual (non-physical, wrinkled) hoop stretch, which
 * keeps it continuous there.
 *
 * The minimum is the result's own (min_wrinkle_margin): it is taken at the
 * extrema of the margin that CVODE's root finding locates (SEG_EXTREMA,
 * meridian.h), exact to the integration's tolerance.
 *
 * Driver: a geometric scan of the range by incremental loading; a sign
 * change of the indicator between two scan loads is located by a safeguarded
 * Illinois (regula falsi) iteration in log P; a change in the number of zones
 * while the canopy stays wrinkled (a second zone born or one of several dying)
 * is located by bisection on the zone count.
 */
#include "results.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Width in log P below which a bracket counts as located (relative accuracy
   of the loads, well inside the documented 1e-6). */
#define ROOT_XTOL 1e-8
/* Iterations allowed to one root (Illinois or bisection). */
#define ROOT_MAX_ITERS 200
/* Zone count changes searched for between two neighbouring loads. */
#define MAX_COUNT_CHANGES 16

/* ---- indicator ------------------------------------------------------------------ */

/* The state of the canopy at one load. */
typedef struct {
    double P, x; /* load and its logarithm */
    double g, s; /* minimum margin and where */
    double held; /* the load the solver holds afterwards (scaled) */
    int count;   /* zones: at least 1 when g < 0, 0 when g >= 0 */
    int nzones;
    double zones[CANOPY_MAX_ZONES][2];
} probe;

static int probe_at(canopy_solver *S, double P, probe *pb)
{
    canopy_result r;
    int st = canopy_solve(S, P, &r);
    if (st != CANOPY_SUCCESS) return st;
    pb->g = r.min_wrinkle_margin, pb->s = r.s_min_margin;
    pb->P = P;
    pb->held = S->held.sol.P;
    pb->x = log(P);
    pb->nzones = r.nzones;
    memcpy(pb->zones, r.zones, sizeof r.zones);
    pb->count = pb->g < 0.0 ? (r.nzones > 1 ? r.nzones : 1) : 0;
    return CANOPY_SUCCESS;
}

/* ---- event list ----------------------------------------------------------------- */

typedef struct {
    canopy_critical_load *v;
    size_t n, cap;
} event_list;

static int push_event(canopy_solver *S, event_list *ev, double P, double s, int event)
{
    if (ev->n == ev->cap) {
        size_t cap = ev->cap ? 2 * ev->cap : 16;
        canopy_critical_load *v = realloc(ev->v, cap * sizeof *v);
        if (!v) return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
        ev->v = v, ev->cap = cap;
    }
    ev->v[ev->n].load = P;
    ev->v[ev->n].s = s;
    ev->v[ev->n].event = event;
    ev->n++;
    return CANOPY_SUCCESS;
}

static int by_load(const void *a, const void *b)
{
    double x = ((const canopy_critical_load *)a)->load, y = ((const canopy_critical_load *)b)->load;
    return (x > y) - (x < y);
}

/* ---- root location -------------------------------------------------------------- */

/* Where the zone count differs between two neighbouring probes: the
   smallest zone of the probe with more zones (the one being born or dying),
   or the smallest taut gap between its zones (a zone splitting or two
   merging), whichever is smaller. */
static double change_location(const probe *a, const probe *b)
{
    const probe *m = a->nzones >= b->nzones ? a : b;
    if (m->nzones == 0) return a->s;
    double best = INFINITY, s = m->s;
    for (int i = 0; i < m->nzones && i < CANOPY_MAX_ZONES; i++) {
        double len = m->zones[i][1] - m->zones[i][0];
        if (len < best) best = len, s = 0.5 * (m->zones[i][0] + m->zones[i][1]);
        if (i + 1 < m->nzones && i + 1 < CANOPY_MAX_ZONES) {
            double gap = m->zones[i + 1][0] - m->zones[i][1];
            if (gap < best) best = gap, s = 0.5 * (m->zones[i][1] + m->zones[i + 1][0]);
        }
    }
    return s;
}

/* Bisection in log P on the zone count between a and b (a.P < b.P, both
   wrinkled, different counts): every change found is an event. */
static int locate_count_changes(canopy_solver *S, probe a, const probe *b, event_list *ev)
{
    for (int k = 0; k < MAX_COUNT_CHANGES && a.count != b->count; k++) {
        probe lo = a, hi = *b, m;
        for (int it = 0; it < ROOT_MAX_ITERS && hi.x - lo.x > ROOT_XTOL; it++) {
            int st = probe_at(S, exp(0.5 * (lo.x + hi.x)), &m);
            if (st != CANOPY_SUCCESS) return st;
            if (m.count == lo.count)
                lo = m;
            else
                hi = m;
        }
        int st = push_event(S, ev, sqrt(lo.P * hi.P), change_location(&lo, &hi),
                            hi.count > lo.count ? +1 : -1);
        if (st != CANOPY_SUCCESS) return st;
        a = hi;
    }
    return CANOPY_SUCCESS;
}

/* The root of the indicator between a and b (a.P < b.P, g of opposite
   signs): Illinois steps in log P, kept at least ROOT_XTOL / 2 inside the
   bracket, with a bisection whenever two steps did not halve it. On return
   *lo and *hi are the final bracket (lo on the side of a). */
static int locate_margin_root(canopy_solver *S, const probe *a, const probe *b, probe *lo,
                              probe *hi)
{
    *lo = *a, *hi = *b;
    double glo = lo->g, ghi = hi->g, width_before = INFINITY;
    int side = 0, bisect = 0;
    for (int it = 0; it < ROOT_MAX_ITERS && hi->x - lo->x > ROOT_XTOL; it++) {
        double w = hi->x - lo->x, x;
        if (bisect) {
            x = 0.5 * (lo->x + hi->x);
        } else {
            x = lo->x - glo * w / (ghi - glo);
            x = fmax(lo->x + 0.5 * ROOT_XTOL, fmin(hi->x - 0.5 * ROOT_XTOL, x));
            if (!isfinite(x)) x = 0.5 * (lo->x + hi->x);
        }
        probe m;
        int st = probe_at(S, exp(x), &m);
        if (st != CANOPY_SUCCESS) return st;
        if ((m.g < 0.0) == (lo->g < 0.0)) {
            *lo = m, glo = m.g;
            if (side == -1) ghi *= 0.5; /* Illinois: the stale end loses weight */
            side = -1;
        } else {
            *hi = m, ghi = m.g;
            if (side == +1) glo *= 0.5;
            side = +1;
        }
        if (m.g == 0.0) {
            *lo = *hi = m;
            break;
        }
        /* every other step must halve the bracket, else bisect next */
        if (it % 2 == 1) {
            bisect = hi->x - lo->x > 0.5 * width_before;
            width_before = hi->x - lo->x;
        } else if (it == 0) {
            width_before = w;
        }
    }
    return CANOPY_SUCCESS;
}

/* All events between two neighbouring scan probes. */
static int events_between(canopy_solver *S, const probe *a, const probe *b, event_list *ev)
{
    int wa = a->g < 0.0, wb = b->g < 0.0;
    if (!wa && !wb) return CANOPY_SUCCESS;
    if (wa && wb) return a->count != b->count ? locate_count_changes(S, *a, b, ev) : 0;
    probe lo, hi;
    int st = locate_margin_root(S, a, b, &lo, &hi);
    if (st != CANOPY_SUCCESS) return st;
    const probe *best = fabs(lo.g) <= fabs(hi.g) ? &lo : &hi;
    st = push_event(S, ev, exp(0.5 * (lo.x + hi.x)), best->s, wb ? +1 : -1);
    if (st != CANOPY_SUCCESS) return st;
    /* more zones on the wrinkled side than the one born at the root */
    if (wa && lo.count != a->count) return locate_count_changes(S, *a, &lo, ev);
    if (wb && hi.count != b->count) return locate_count_changes(S, hi, b, ev);
    return CANOPY_SUCCESS;
}

/* ---- driver --------------------------------------------------------------------- */

int canopy_critical(canopy_solver *S, double P_from, double P_to, canopy_critical_load *out,
                    size_t cap, size_t *count)
{
    if (count) *count = 0;
    if (!count || (cap > 0 && !out))
        return set_error(S->errmsg, CANOPY_EINVAL, "canopy_critical: count and out must be given");
    if (!(P_from > 0.0) || !isfinite(P_from) || !(P_to > P_from) || !isfinite(P_to))
        return set_error(S->errmsg, CANOPY_EINVAL,
                         "critical loads: the range [%g, %g] must satisfy 0 < P_from < P_to < inf",
                         P_from, P_to);
    event_list ev = {NULL, 0, 0};
    int first = CANOPY_SUCCESS;
    char first_msg[ERRMSG_LEN] = "";
    probe prev;
    int have_prev = 0;
    for (int i = 0; i < CANOPY_CRITICAL_SCAN; i++) {
        double t = (double)i / (CANOPY_CRITICAL_SCAN - 1);
        double P = i == CANOPY_CRITICAL_SCAN - 1 ? P_to : P_from * pow(P_to / P_from, t);
        probe cur;
        int st = probe_at(S, P, &cur);
        if (st == CANOPY_SUCCESS && have_prev) {
            st = events_between(S, &prev, &cur, &ev);
            /* the root search leaves the solver elsewhere: back to the scan */
            if (st == CANOPY_SUCCESS && S->held.sol.P != cur.held) st = probe_at(S, P, &cur);
        }
        if (st == CANOPY_ENOMEM) {
            free(ev.v);
            return st;
        }
        if (st == CANOPY_ELIMIT) {
            /* no equilibrium beyond: the limit load is the last event */
            st = push_event(S, &ev, canopy_solver_limit_load(S), NAN, CANOPY_EVENT_LIMIT);
            if (st != CANOPY_SUCCESS) {
                free(ev.v);
                return st;
            }
            break;
        }
        if (st != CANOPY_SUCCESS) {
            if (first == CANOPY_SUCCESS) {
                first = st;
                snprintf(first_msg, sizeof first_msg, "%s", S->errmsg);
            }
            continue; /* the neighbours of a failed load bracket across it */
        }
        prev = cur;
        have_prev = 1;
    }
    if (ev.n > 1) qsort(ev.v, ev.n, sizeof *ev.v, by_load);
    for (size_t i = 0; i < ev.n && i < cap; i++)
        out[i] = ev.v[i];
    *count = ev.n;
    free(ev.v);
    if (first != CANOPY_SUCCESS)
        return set_error(S->errmsg, first, "critical loads: %s (events near it may be missing)",
                         first_msg);
    return CANOPY_SUCCESS;
}

int canopy_wrinkle_margin(canopy_solver *S, double *margin, double *s)
{
    if (S->model.set.method == METHOD_MARCH)
        return set_error(S->errmsg, CANOPY_EUNSUPPORTED,
                         "the wrinkle margin needs solver.method = auto, single or multiple");
    if (!S->held.have_solution) return set_error(S->errmsg, CANOPY_EINVAL, "no converged solution");
    canopy_result r;
    memset(&r, 0, sizeof r);
    int st = solution_results(S, &r);
    if (st != CANOPY_SUCCESS) return st;
    unscale_result(S, &r);
    *margin = r.min_wrinkle_margin, *s = r.s_min_margin;
    return CANOPY_SUCCESS;
}
