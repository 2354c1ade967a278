/* KINSOL for the shooting equations (newton.c). Private to the library. */
#ifndef CANOPY_NEWTON_H
#define CANOPY_NEWTON_H

#include "common.h"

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

/* Solves J x_k = b_k (k < nrhs; b and x hold the n-vectors one after the
   other) with the Jacobian at u of the system last solved, factored once:
   that of the last evaluation if it was made at u (as a rule), else of a
   new one. Returns 0, or -1 if the evaluation fails or J is singular. */
int newton_tangent(newton *nw, const double *u, int nrhs, const double *b, double *x);
/* Makes the Jacobian of the last evaluation the one at u (evaluating there if
   needed). Returns 0 or -1. */
int newton_jacobian_at(newton *nw, const double *u);

/* Evaluates fn at u (f and the Jacobian): a newton_solve of the same system
   from exactly u that follows starts from this evaluation, and
   newton_tangent at u uses its Jacobian. Returns 0 or fn's status. */
int newton_prime(newton *nw, system_fn fn, void *user, const double *u, double *f);
/* Takes the Jacobian of the last evaluation for the one at u (within a Newton
   step of where it was made: a first-order tangent there). */
void newton_move_jacobian(newton *nw, const double *u);

/* Sets the last evaluation aside (its u, f and Jacobian); newton_restore
   makes it the last again, for the next newton_solve from its u to begin
   with, and sets aside the one it replaces: an evaluation of either u is
   not made again. */
void newton_keep(newton *nw);
void newton_restore(newton *nw);
/* Forgets every evaluation made so far (the system has changed). */
void newton_forget(newton *nw);

#endif /* CANOPY_NEWTON_H */
