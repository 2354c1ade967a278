/*
 * Taylor's limit of a flat canopy with a vent (formulation.md section 8),
 * for the figures: the shape the flat canopy tends to as E h grows at fixed
 * load, solved by tests/taylor.h (RK4 + bisection, none of canopy's code).
 *
 *   canopy_taylor P R VENT L...
 *
 * prints one row per cord length L:
 *   # L L_over_2R R beta p max_rbar s_max_rbar top_height rbar0
 * Exit status 0, 1 on a usage error, 3 when a shape was not found (its row
 * is then a '# failed' comment).
 */
#include "taylor.h"

#include <stdio.h>
#include <stdlib.h>

static int number(const char *text, double *x)
{
    char *end;
    *x = strtod(text, &end);
    return *text && !*end && isfinite(*x) && *x > 0.0 ? 0 : -1;
}

int main(int argc, char **argv)
{
    double P, R, vent;
    if (argc < 5 || number(argv[1], &P) || number(argv[2], &R) || number(argv[3], &vent) ||
        !(vent < R)) {
        fputs("usage: canopy_taylor P R VENT L... (all positive, VENT < R)\n", stderr);
        return 1;
    }
    int rc = 0;
    puts("# L L_over_2R R beta p max_rbar s_max_rbar top_height rbar0");
    for (int i = 4; i < argc; i++) {
        taylor_shape t = {.P = P, .R = R, .r_vent = vent};
        if (number(argv[i], &t.L)) {
            fprintf(stderr, "canopy_taylor: L = '%s' is not a positive number\n", argv[i]);
            return 1;
        }
        if (taylor_solve(&t) != 0) {
            printf("# failed L=%.17g\n", t.L);
            rc = 3;
            continue;
        }
        printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", t.L, t.L / (2.0 * R), R,
               t.beta, t.p, t.max_rbar, t.s_max_rbar, t.top_height, t.rbar0);
    }
    return fflush(stdout) == 0 ? rc : 4;
}
