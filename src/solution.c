/*
 * The solution object: a layout of nodes in the order of integration and the
 * shooting unknowns on it, whatever made it (one segment or many, from the
 * skirt, the ring or the apex). Sampling integrates each segment from its
 * node state (and, without a hole, evaluates the apex cap above Q), so
 * results, profiles and critical loads read a solution through
 * solution_sample alone.
 */
#include "solution.h"
#include "apex.h"
#include "bc.h"
#include "solver_impl.h"

#include <stdlib.h>
#include <string.h>

int solution_unknowns(int nseg)
{
    return 2 + 4 * (nseg - 1);
}

int solution_block(int k)
{
    return 2 + 4 * (k - 1);
}

int solution_alloc(solution *sol, int start, int nseg)
{
    sol->start = start;
    sol->nseg = nseg;
    sol->P = 0.0;
    sol->s = calloc((size_t)nseg + 1, sizeof *sol->s);
    sol->u = calloc((size_t)solution_unknowns(nseg), sizeof *sol->u);
    if (sol->s && sol->u) return 0;
    solution_free(sol);
    return -1;
}

void solution_free(solution *sol)
{
    free(sol->s), free(sol->u);
    sol->s = sol->u = NULL;
    sol->nseg = 0;
}

int solution_copy(solution *dst, const solution *src)
{
    if (dst == src) return 0;
    solution t;
    if (solution_alloc(&t, src->start, src->nseg) != 0) return -1;
    memcpy(t.s, src->s, ((size_t)src->nseg + 1) * sizeof *t.s);
    memcpy(t.u, src->u, (size_t)solution_unknowns(src->nseg) * sizeof *t.u);
    t.P = src->P;
    solution_free(dst);
    *dst = t;
    return 0;
}

int solution_descending(const solution *sol)
{
    return sol->start != BC_SKIRT;
}

/* The state at the start of segment k (zbar = zb) and its pressure. */
static int segment_start(const canopy_solver *S, const solution *sol, int k, double zb, double *y0,
                         double *p)
{
    if (k == 0) {
        *p = sol->u[1];
        return bc_start_state(S, sol->start, sol->P, sol->u, sol->s[0], y0, NULL, NULL);
    }
    const double *b = sol->u + solution_block(k);
    y0[Y_RB] = b[0], y0[Y_ZB] = zb, y0[Y_PHB] = b[1], y0[Y_F] = b[2];
    *p = b[3];
    return 0;
}

/* The outputs sout (in the order of integration) segment by segment. */
static int sample_segments(const canopy_solver *S, const solution *sol, const double *sout,
                           size_t nout, int extrema, sample_fn fn, void *user, double *yend,
                           char *err)
{
    double y0[NY], y[NYS], p;
    y[Y_ZB] = 0.0;
    size_t i = 0;
    for (int k = 0; k < sol->nseg; k++) {
        double dir = sol->s[k + 1] >= sol->s[k] ? 1.0 : -1.0, end = sol->s[k + 1];
        size_t j = i;
        int last = k == sol->nseg - 1;
        while (j < nout && (dir * (sout[j] - end) < 0.0 || (last && dir * (sout[j] - end) <= 0.0)))
            j++;
        if (segment_start(S, sol, k, y[Y_ZB], y0, &p) != 0)
            return set_error(err, CANOPY_EINTEGRATE, "no start state for segment %d", k);
        int st = meridian_segment(S->model.mer, p, sol->s[k], end, y0, y,
                                  SEG_SENS | (extrema ? SEG_EXTREMA : 0), sout + i, j - i, fn, user,
                                  err);
        if (st != CANOPY_SUCCESS) return st;
        i = j;
    }
    if (yend) memcpy(yend, y, NY * sizeof *y);
    return CANOPY_SUCCESS;
}

double *solution_points(const canopy_solver *S, size_t n)
{
    double *s = malloc(n * sizeof *s);
    if (!s) return NULL;
    for (size_t i = 0; i < n; i++)
        s[i] = S->model.geo.S * (double)i / (double)(n - 1);
    s[0] = 0.0, s[n - 1] = S->model.geo.S;
    return s;
}

int solution_sample(const canopy_solver *S, const solution *sol, const double *sout, size_t nout,
                    int extrema, sample_fn fn, void *user, double *yend, char *err)
{
    double *rev = NULL;
    if (solution_descending(sol) && nout > 0) {
        if (!(rev = malloc(nout * sizeof *rev)))
            return set_error(err, CANOPY_ENOMEM, "out of memory");
        for (size_t i = 0; i < nout; i++)
            rev[i] = sout[nout - 1 - i];
        sout = rev;
    }
    size_t ncap = 0;
    int st = CANOPY_SUCCESS;
    if (sol->start == BC_APEX) {
        /* the cap above Q first, then the meridian from Q down */
        while (ncap < nout && sout[ncap] > sol->s[0])
            ncap++;
        st = apex_sample_cap(S, sol->u[0], sol->u[1], sol->s[0], sout, ncap, fn, user);
        if (st != CANOPY_SUCCESS)
            st = set_error(err, st, "no apex state at lambda_a = %g", sol->u[0]);
    }
    if (st == CANOPY_SUCCESS)
        st = sample_segments(S, sol, sout + ncap, nout - ncap, extrema, fn, user, yend, err);
    free(rev);
    return st;
}

void canopy_profile_free(canopy_profile *p)
{
    if (!p) return;
    free(p->s), free(p->z), free(p->r), free(p->zbar), free(p->rbar), free(p->phibar);
    free(p->Ns), free(p->Ntheta), free(p->lambda_s), free(p->lambda_theta), free(p->wrinkled);
    free(p);
}
