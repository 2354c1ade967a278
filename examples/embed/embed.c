/*
 * Embedding canopy: the parabolic canopy with a central hole of the paper's
 * eq. (55), r(z) = -1.9 z^2 + 2.9 z + 2 on 0 <= z <= 2, with cords of length
 * L = 4, Hookean cloth (Eh = 1, nu = 0.5) that wrinkles at N_cr = 0, under
 * uniform pressure. The scene is built in code, key by key, exactly as a
 * scene file or --set would; then the load P is raised from 0.2 to 0.4 by
 * incremental loading and, for each load, the pressure p, the hoop stretch
 * at the skirt and the wrinkled fraction of the meridian are printed.
 *
 * Every return value is checked; everything allocated is freed. Exit status
 * 0 when every load converged, 1 otherwise.
 */
#include <canopy.h>

#include <stdio.h>

#define NLOADS 3

int main(void)
{
    static const char *const keys[][2] = {
        {"shape.type", "parabola"}, {"shape.a", "-1.9"},    {"shape.b", "2.9"},
        {"shape.c", "2"},           {"shape.height", "2"},  {"cords.length", "4"},
        {"material.Eh", "1"},       {"material.nu", "0.5"}, {"material.N_cr", "0"},
    };
    double loads[NLOADS];
    canopy_result res[NLOADS];
    int status[NLOADS];
    int rc = 1;

    canopy_scene *scene = canopy_scene_alloc();
    if (!scene) {
        fprintf(stderr, "embed: out of memory\n");
        return 1;
    }
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++) {
        if (canopy_scene_set(scene, keys[i][0], keys[i][1], NULL) != CANOPY_SUCCESS) {
            fprintf(stderr, "embed: %s\n", canopy_scene_errmsg(scene));
            canopy_scene_free(scene);
            return 1;
        }
    }
    /* The solver copies the scene, so the scene could be freed right here. */
    canopy_solver *solver = canopy_solver_alloc(scene);
    if (!solver) {
        fprintf(stderr, "embed: %s\n", canopy_scene_errmsg(scene));
        canopy_scene_free(scene);
        return 1;
    }

    for (int i = 0; i < NLOADS; i++)
        loads[i] = 0.2 + 0.1 * i;
    int st = canopy_sweep(solver, loads, NLOADS, res, status, NULL, NULL);
    if (st != CANOPY_SUCCESS)
        fprintf(stderr, "embed: sweep: %s: %s\n", canopy_strerror(st),
                canopy_solver_errmsg(solver));

    printf("# P p lambda_theta0 wrinkle_fraction zones\n");
    for (int i = 0; i < NLOADS; i++) {
        if (status[i] != CANOPY_SUCCESS) {
            printf("# failed P=%g: %s\n", loads[i], canopy_strerror(status[i]));
            continue;
        }
        printf("%.6g %.10g %.10g %.6g %d\n", res[i].load, res[i].pressure, res[i].lambda_theta0,
               res[i].wrinkle_fraction, res[i].nzones);
    }
    if (st == CANOPY_SUCCESS) rc = 0;

    canopy_solver_free(solver);
    canopy_scene_free(scene);
    return rc;
}
