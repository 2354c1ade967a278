/*
 * Tests of the knot shapes (issue: parametric meridians): the meridian file
 * of rows (r, z), the flat disk, the cone and the extended skirt, all one
 * polyline parametrised by arclength (src/geometry.c), and the integrator
 * stopping at its corners (src/meridian.c). Geometry: exact S, t(s) = s,
 * the corners listed. Solutions, through the public API: the flat disk
 * written three ways agrees to round-off, a shallow cone tends to the flat
 * disk as angle^2, and phibar and dphibar/ds are continuous at the corner
 * of the extended skirt while d2phibar/ds2 is not (formulation.md section
 * 8). The scenes are soft (Eh = 1, P = 1, L = 2), where a cold start of the
 * current solver converges.
 */
#define _POSIX_C_SOURCE 200809L

#include "canopy.h"
#include "check_util.h"
#include "canopy_impl.h"

#include <check.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ---- fixture: a temporary directory for meridian files ------------------------- */

static char tmpdir[512];
static char made[8][1024];
static int nmade;

static void make_tmpdir(void)
{
    const char *base = getenv("TMPDIR");
    snprintf(tmpdir, sizeof tmpdir, "%s/check_shapes_XXXXXX", base && base[0] ? base : "/tmp");
    ck_assert_ptr_nonnull(mkdtemp(tmpdir));
    nmade = 0;
}

static void remove_tmpdir(void)
{
    while (nmade > 0)
        remove(made[--nmade]);
    rmdir(tmpdir);
}

/* Writes text to name in the temporary directory; its full path. */
static const char *write_file(const char *name, const char *text)
{
    ck_assert_int_lt(nmade, 8);
    char *path = made[nmade++];
    snprintf(path, sizeof made[0], "%s/%s", tmpdir, name);
    FILE *f = fopen(path, "w");
    ck_assert_ptr_nonnull(f);
    fputs(text, f);
    ck_assert_int_eq(fclose(f), 0);
    return path;
}

/* ---- scenes -------------------------------------------------------------------- */

/* A soft flat canopy: radius 1, vent 0.1, L = 2, Eh = 1, ideal, P = 1. */
static const char *SOFT[][2] = {
    {"cords.length", "2"},  {"material.Eh", "1"},     {"material.nu", "0.5"},
    {"material.N_cr", "0"}, {"solver.rtol", "1e-10"}, {NULL, NULL},
};

static canopy_scene *soft_scene(const char *type)
{
    canopy_scene *sc = scene_of(SOFT);
    set(sc, "shape.type", type);
    return sc;
}

static canopy_scene *flat_scene(void)
{
    canopy_scene *sc = soft_scene("flat");
    set(sc, "shape.radius", "1");
    set(sc, "shape.vent", "0.1");
    return sc;
}

static canopy_scene *cone_scene(double degrees)
{
    canopy_scene *sc = soft_scene("cone");
    char v[64];
    snprintf(v, sizeof v, "%.17g", degrees);
    set(sc, "shape.radius", "1");
    set(sc, "shape.vent", "0.1");
    set(sc, "shape.angle", v);
    return sc;
}

static canopy_scene *skirt_scene(void)
{
    canopy_scene *sc = soft_scene("extended_skirt");
    set(sc, "shape.radius", "1");
    set(sc, "shape.vent", "0.1");
    set(sc, "shape.skirt_length", "0.1");
    set(sc, "shape.skirt_angle", "12.5");
    return sc;
}

static canopy_scene *meridian_scene(const char *rows)
{
    canopy_scene *sc = soft_scene("meridian");
    set(sc, "shape.file", write_file("meridian.dat", rows));
    return sc;
}

/* The geometry a solver would build from the scene (validated here). */
static void geometry_of(canopy_scene *sc, geometry *g)
{
    ck_assert_msg(canopy_scene_validate(sc) == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    char err[ERRMSG_LEN];
    ck_assert_msg(geometry_init(g, sc, err) == CANOPY_SUCCESS, "%s", err);
}

/* ---- geometry -------------------------------------------------------------------- */

START_TEST(flat_disk_should_be_one_piece_with_t_equal_to_s)
{
    canopy_scene *sc = flat_scene();
    geometry g;
    geometry_of(sc, &g);
    ck_assert_int_eq(g.type, SHAPE_POLYLINE);
    ck_assert(g.S == 0.9);
    ck_assert_uint_eq(g.ncorners, 0);
    ck_assert(g.rE == 0.1);
    for (int i = 0; i <= 90; i++) {
        double s = 0.01 * i, z, r, zt, rt;
        ck_assert(geometry_t_at(&g, s) == s);
        ck_assert(geometry_arclength(&g, s) == s);
        geometry_eval(&g, s, &z, &r, &zt, &rt, NULL, NULL);
        ck_assert(z == 0.0 && zt == 0.0 && rt == -1.0);
        ck_assert_close(r, 1.0 - s, 1e-15, 1e-15);
    }
    double r;
    geometry_eval(&g, 0.0, NULL, &r, NULL, NULL, NULL, NULL);
    ck_assert(r == 1.0);
    geometry_eval(&g, g.S, NULL, &r, NULL, NULL, NULL, NULL);
    ck_assert(r == 0.1);
    geometry_free(&g);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(cone_should_have_the_slant_length_and_no_corner)
{
    canopy_scene *sc = cone_scene(30.0);
    geometry g;
    geometry_of(sc, &g);
    double a = M_PI / 6.0, zE, rE;
    ck_assert_close(g.S, 0.9 / cos(a), 1e-15, 0.0);
    ck_assert_uint_eq(g.ncorners, 0);
    geometry_eval(&g, g.S, &zE, &rE, NULL, NULL, NULL, NULL);
    ck_assert(rE == 0.1);
    ck_assert_close(zE, 0.9 * tan(a), 1e-15, 0.0);
    geometry_free(&g);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(cone_of_angle_zero_should_be_the_flat_disk_exactly)
{
    canopy_scene *sc = cone_scene(0.0), *fl = flat_scene();
    geometry g, f;
    geometry_of(sc, &g);
    geometry_of(fl, &f);
    ck_assert_uint_eq(g.n, f.n);
    ck_assert_mem_eq(g.kz, f.kz, g.n * sizeof(double));
    ck_assert_mem_eq(g.kr, f.kr, g.n * sizeof(double));
    geometry_free(&g);
    geometry_free(&f);
    canopy_scene_free(sc);
    canopy_scene_free(fl);
}
END_TEST

START_TEST(extended_skirt_should_list_its_corner_at_the_rim)
{
    canopy_scene *sc = skirt_scene();
    geometry g;
    geometry_of(sc, &g);
    double a = 12.5 * M_PI / 180.0, z, r, zt, rt;
    ck_assert_close(g.S, 0.1 + 0.9, 1e-15, 0.0);
    ck_assert_uint_eq(g.ncorners, 1);
    ck_assert_close(g.corner_s[0], 0.1, 1e-15, 0.0);
    geometry_eval(&g, 0.0, &z, &r, NULL, NULL, NULL, NULL);
    ck_assert(z == 0.0);
    ck_assert_close(r, 1.0 - 0.1 * sin(a), 1e-15, 0.0);
    /* at the corner the piece beyond it; r and z continuous */
    geometry_eval(&g, g.corner_s[0], &z, &r, &zt, &rt, NULL, NULL);
    ck_assert(r == 1.0);
    ck_assert_close(z, 0.1 * cos(a), 1e-15, 0.0);
    ck_assert(zt == 0.0);
    ck_assert_close(rt, -1.0, 1e-15, 0.0);
    geometry_eval(&g, 0.5 * g.corner_s[0], &z, &r, &zt, &rt, NULL, NULL);
    ck_assert_close(zt, cos(a), 1e-15, 0.0);
    ck_assert_close(rt, sin(a), 1e-15, 0.0);
    geometry_eval(&g, g.S, &z, &r, NULL, NULL, NULL, NULL);
    ck_assert(r == 0.1);
    geometry_free(&g);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(meridian_rows_should_give_exact_knots_and_their_corners)
{
    /* a 3-4-5 skirt band, a flat part, a step up (a corner turning the other
       way), then collinear rows (no corner) to the vent */
    canopy_scene *sc = meridian_scene("# r z\n0.7 0\n1 0.4\n0.8 0.4\n0.8 0.5\n0.5 0.5\n0.2 0.5\n");
    geometry g;
    geometry_of(sc, &g);
    ck_assert_uint_eq(g.n, 6);
    ck_assert_close(g.S, 0.5 + 0.2 + 0.1 + 0.6, 1e-15, 0.0);
    ck_assert_uint_eq(g.ncorners, 3);
    ck_assert_close(g.corner_s[0], 0.5, 1e-15, 0.0);
    ck_assert_close(g.corner_s[1], 0.7, 1e-15, 0.0);
    ck_assert_close(g.corner_s[2], 0.8, 1e-15, 0.0);
    for (size_t i = 0; i < g.n; i++) {
        double z, r;
        geometry_eval(&g, g.ks[i], &z, &r, NULL, NULL, NULL, NULL);
        ck_assert(r == sc->shape_table.x[i] && z == sc->shape_table.y[i]);
    }
    geometry_free(&g);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(meridian_folding_back_should_count_the_fold_as_a_corner)
{
    canopy_scene *sc = meridian_scene("1 0\n1 0.2\n1 0.1\n0.5 0.1\n");
    geometry g;
    geometry_of(sc, &g);
    ck_assert_uint_eq(g.ncorners, 2);
    ck_assert_close(g.corner_s[0], 0.2, 1e-15, 0.0);
    ck_assert_close(g.corner_s[1], 0.3, 1e-15, 0.0);
    geometry_free(&g);
    canopy_scene_free(sc);
}
END_TEST

/* ---- solutions ------------------------------------------------------------------- */

static void check_same_solution(const canopy_result *a, const canopy_result *b, double tol)
{
    ck_assert_close(a->lambda_theta0, b->lambda_theta0, tol, 0.0);
    ck_assert_close(a->pressure, b->pressure, tol, 0.0);
    ck_assert_close(a->top_height, b->top_height, tol, 0.0);
    ck_assert_close(a->meridian_length, b->meridian_length, 1e-15, 0.0);
    ck_assert_int_eq(a->nzones, b->nzones);
}

START_TEST(flat_disk_should_agree_with_two_and_ten_row_meridians)
{
    canopy_scene *fl = flat_scene();
    canopy_scene *two = meridian_scene("# r z\n1 0\n0.1 0\n");
    char rows[512] = "# r z\n";
    for (int i = 10; i >= 1; i--)
        snprintf(rows + strlen(rows), sizeof rows - strlen(rows), "%.17g 0\n", 0.1 * i);
    canopy_scene *ten = canopy_scene_clone(two);
    set(ten, "shape.file", write_file("ten.dat", rows));
    canopy_result rf = solve_once(fl, 1.0), r2 = solve_once(two, 1.0), r10 = solve_once(ten, 1.0);
    ck_assert_int_eq(rf.nzones, 1); /* the wrinkled skirt */
    ck_assert(rf.lambda_theta0 < 1.0);
    check_same_solution(&r2, &rf, 1e-10);
    check_same_solution(&r10, &rf, 1e-10);
    canopy_scene_free(fl);
    canopy_scene_free(two);
    canopy_scene_free(ten);
}
END_TEST

START_TEST(shallow_cone_should_tend_to_the_flat_disk_as_angle_squared)
{
    canopy_scene *fl = flat_scene();
    canopy_result r0 = solve_once(fl, 1.0);
    const double angles[3] = {0.5, 1.0, 2.0}; /* degrees */
    double d[3][3];
    for (int k = 0; k < 3; k++) {
        canopy_scene *sc = cone_scene(angles[k]);
        canopy_result r = solve_once(sc, 1.0);
        d[k][0] = r.lambda_theta0 - r0.lambda_theta0;
        d[k][1] = r.pressure - r0.pressure;
        d[k][2] = r.top_height - r0.top_height;
        canopy_scene_free(sc);
    }
    for (int q = 0; q < 3; q++) {
        /* the observed order between successive doublings of the angle */
        double p1 = log2(d[1][q] / d[0][q]), p2 = log2(d[2][q] / d[1][q]);
        ck_assert_msg(fabs(p1 - 2.0) < 0.01 && fabs(p2 - 2.0) < 0.01,
                      "quantity %d: orders %.6f, %.6f (differences %.3g %.3g %.3g)", q, p1, p2,
                      d[0][q], d[1][q], d[2][q]);
    }
    canopy_scene_free(fl);
}
END_TEST

/* Derivative at point k of samples f with spacing h from one side (dir = +1:
   points k..k+4, -1: k-4..k), fourth order. */
static double one_sided_slope(const double *f, size_t k, double h, int dir)
{
    static const double c[5] = {-25.0, 48.0, -36.0, 16.0, -3.0};
    double acc = 0.0;
    for (int j = 0; j < 5; j++)
        acc += c[j] * f[(long)k + dir * j];
    return dir * acc / (12.0 * h);
}

/* The same for the second derivative (points k..k+5 or k-5..k), fourth order. */
static double one_sided_curvature(const double *f, size_t k, double h, int dir)
{
    static const double c[6] = {45.0, -154.0, 214.0, -156.0, 61.0, -10.0};
    double acc = 0.0;
    for (int j = 0; j < 6; j++)
        acc += c[j] * f[(long)k + dir * j];
    return acc / (12.0 * h * h);
}

/* The value at point k extrapolated from the four points beyond it on one
   side (the point itself left out), fourth order. */
static double extrapolated(const double *f, size_t k, int dir)
{
    return 4.0 * f[(long)k + dir] - 6.0 * f[(long)k + 2 * dir] + 4.0 * f[(long)k + 3 * dir] -
           f[(long)k + 4 * dir];
}

START_TEST(phibar_and_its_slope_should_be_continuous_at_the_skirt_corner)
{
    canopy_scene *sc = skirt_scene();
    set(sc, "solver.rtol", "1e-12");
    set(sc, "solver.atol", "1e-14");
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_msg(s != NULL, "%s", canopy_scene_errmsg(sc));
    canopy_result res;
    ck_assert_msg(canopy_solve(s, 1.0, &res) == CANOPY_SUCCESS, "%s", canopy_solver_errmsg(s));
    /* 1001 uniform points: h = S / 1000 = 1e-3 and the corner s = 0.1 is one */
    canopy_profile *pf = canopy_solver_profile(s, 1001);
    ck_assert_ptr_nonnull(pf);
    size_t k = 0;
    for (size_t i = 0; i < pf->count; i++)
        if (fabs(pf->s[i] - 0.1) < fabs(pf->s[k] - 0.1)) k = i;
    ck_assert_close(pf->s[k], 0.1, 0.0, 1e-12);
    /* no zone interface within the stencils (they would repeat a point) */
    for (size_t i = k - 6; i <= k + 6; i++)
        ck_assert_close(pf->s[i + 1] - pf->s[i], 1e-3, 1e-9, 0.0);
    double h = 1e-3, *phi = pf->phibar;
    ck_assert_close(extrapolated(phi, k, -1), phi[k], 0.0, 1e-6);
    ck_assert_close(extrapolated(phi, k, +1), phi[k], 0.0, 1e-6);
    double left = one_sided_slope(phi, k, h, -1), right = one_sided_slope(phi, k, h, +1);
    ck_assert_close(left, right, 0.0, 1e-6);
    /* and both are the right-hand side of (7) at the corner's state */
    double F = pf->r[k] * pf->Ns[k];
    double rhs = (pf->Ntheta[k] * sin(phi[k]) - res.pressure * pf->lambda_s[k] * pf->rbar[k]) / F;
    ck_assert_close(left, rhs, 0.0, 1e-6);
    /* the corner is there: the curvature of the deformed meridian jumps */
    double c_left = one_sided_curvature(phi, k, h, -1),
           c_right = one_sided_curvature(phi, k, h, +1);
    ck_assert_msg(fabs(c_left - c_right) > 1e-2, "d2phibar/ds2 = %g and %g on the two sides",
                  c_left, c_right);
    canopy_profile_free(pf);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

/* Stiff cloth, cold, with the default settings: flat, conical and
   extended-skirt canopies at P = 1 for Eh = 1 ... 1e4 converge, and their
   profiles pass the a-posteriori check. */
START_TEST(stiff_flat_family_should_converge_cold_with_the_defaults)
{
    static const char *stiff[] = {"1", "10", "100", "1000", "10000"};
    for (int shape = 0; shape < 3; shape++)
        for (size_t j = 0; j < sizeof stiff / sizeof *stiff; j++) {
            canopy_scene *sc = shape == 0   ? flat_scene()
                               : shape == 1 ? cone_scene(30.0)
                                            : skirt_scene();
            set(sc, "solver.rtol", "1e-8");
            set(sc, "material.Eh", stiff[j]);
            canopy_solver *s = canopy_solver_alloc(sc);
            ck_assert_ptr_nonnull(s);
            canopy_result r;
            ck_assert_msg(canopy_solve(s, 1.0, &r) == CANOPY_SUCCESS, "shape %d, Eh = %s: %s",
                          shape, stiff[j], canopy_solver_errmsg(s));
            double defect;
            ck_assert_int_eq(canopy_verify(s, &defect), CANOPY_SUCCESS);
            ck_assert_msg(defect <= canopy_verify_bound(s), "shape %d, Eh = %s: defect %g", shape,
                          stiff[j], defect);
            /* the skirt is wrinkled: lambda_theta0 < 1 */
            ck_assert(r.lambda_theta0 < 1.0);
            canopy_solver_free(s);
            canopy_scene_free(sc);
        }
}
END_TEST

START_TEST(meridian_without_a_vent_should_be_unsupported_naming_the_reason)
{
    canopy_scene *sc = meridian_scene("1 0\n0.5 0.5\n0 0.6\n");
    ck_assert_msg(canopy_scene_validate(sc) == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    ck_assert_ptr_null(canopy_solver_alloc(sc));
    ck_assert_msg(strstr(canopy_scene_errmsg(sc), "without a hole") != NULL, "%s",
                  canopy_scene_errmsg(sc));
    canopy_scene_free(sc);
}
END_TEST

START_TEST(march_should_refuse_the_knot_shapes_as_unsupported)
{
    canopy_scene *sc = flat_scene();
    set(sc, "solver.method", "march");
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_msg(s != NULL, "%s", canopy_scene_errmsg(sc));
    canopy_result res;
    ck_assert_int_eq(canopy_solve(s, 1.0, &res), CANOPY_EUNSUPPORTED);
    ck_assert_msg(strstr(canopy_solver_errmsg(s), "solver.method = march") != NULL, "%s",
                  canopy_solver_errmsg(s));
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

/* ---- suite ------------------------------------------------------------------------ */

static Suite *shapes_suite(void)
{
    Suite *s = suite_create("shapes");
    TCase *tc = tcase_create("geometry");
    tcase_add_checked_fixture(tc, make_tmpdir, remove_tmpdir);
    tcase_add_test(tc, flat_disk_should_be_one_piece_with_t_equal_to_s);
    tcase_add_test(tc, cone_should_have_the_slant_length_and_no_corner);
    tcase_add_test(tc, cone_of_angle_zero_should_be_the_flat_disk_exactly);
    tcase_add_test(tc, extended_skirt_should_list_its_corner_at_the_rim);
    tcase_add_test(tc, meridian_rows_should_give_exact_knots_and_their_corners);
    tcase_add_test(tc, meridian_folding_back_should_count_the_fold_as_a_corner);
    suite_add_tcase(s, tc);

    tc = tcase_create("solutions");
    tcase_add_checked_fixture(tc, make_tmpdir, remove_tmpdir);
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, flat_disk_should_agree_with_two_and_ten_row_meridians);
    tcase_add_test(tc, shallow_cone_should_tend_to_the_flat_disk_as_angle_squared);
    tcase_add_test(tc, phibar_and_its_slope_should_be_continuous_at_the_skirt_corner);
    tcase_add_test(tc, stiff_flat_family_should_converge_cold_with_the_defaults);
    tcase_add_test(tc, meridian_without_a_vent_should_be_unsupported_naming_the_reason);
    tcase_add_test(tc, march_should_refuse_the_knot_shapes_as_unsupported);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return run_suite(shapes_suite());
}
