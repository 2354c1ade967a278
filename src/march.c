/*
 * The paper's marching scheme (Section 3.2): placeholder until the baseline
 * lands.
 */
#include "canopy_impl.h"

int march_solve(canopy_solver *S, double P, canopy_result *res)
{
    (void)P, (void)res;
    return set_error(S->errmsg, CANOPY_EUNSUPPORTED, "[solver] method = march is not supported yet");
}
