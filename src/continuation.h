/* Continuation, cold starts, limit loads (continuation.c). Private to the library. */
#ifndef CANOPY_CONTINUATION_H
#define CANOPY_CONTINUATION_H

#include "solver_impl.h"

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
/* A cold start at P from nothing (see continuation.c); without at_target
   from the anchor loads only (the start at the target failed: S->errmsg
   says why). */
int continuation_cold(canopy_solver *S, double P, int at_target);
/* The bracket of the ring residual on lambda_theta0 at pressure p0 (0: on
   the curve of zero reaction), for the reaction of Fig. 3. */
int continuation_bracket(canopy_solver *S, double P, double p0, double *lt0, double *slope);
/* d(lambda_theta0, p0)/dP of the held root (from the skirt) in the user's
   units. Returns 0, or -1 without one. */
int continuation_tangent(const canopy_solver *S, double t[2]);

#endif /* CANOPY_CONTINUATION_H */
