/*
 * Tests of the pressure shape f(chi) of eq. (44) (pressure.c): PCHIP slopes
 * against values derived by hand from the rules of Fritsch and Carlson and
 * of SciPy's PchipInterpolator (the weighted harmonic mean at interior
 * knots, zero at a turn, the three-point end rule with its two limiters),
 * interpolation of the knots, the Hermite form between them, monotonicity,
 * the table files read through a scene, and solutions under a table that
 * keep to the tolerance.
 */
#include "canopy_impl.h"
#include "check_util.h"

#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* A table pressure built from n rows, as pressure_init sees it after a
   scene has been validated. */
static pressure pchip_of(size_t n, const double *x, const double *f)
{
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_ptr_nonnull(sc);
    sc->distribution = PRES_TABLE;
    sc->pressure_table.n = n;
    sc->pressure_table.x = malloc(n * sizeof(double));
    sc->pressure_table.y = malloc(n * sizeof(double));
    ck_assert_ptr_nonnull(sc->pressure_table.x);
    ck_assert_ptr_nonnull(sc->pressure_table.y);
    memcpy(sc->pressure_table.x, x, n * sizeof(double));
    memcpy(sc->pressure_table.y, f, n * sizeof(double));
    pressure pr;
    char err[ERRMSG_LEN] = "";
    ck_assert_msg(pressure_init(&pr, sc, err) == CANOPY_SUCCESS, "%s", err);
    canopy_scene_free(sc);
    return pr;
}

/* Checks the slopes, the knots, and the midpoints of every interval, where
   the cubic Hermite interpolant equals (f0 + f1)/2 + h (d0 - d1)/8. */
static void check_pchip(size_t n, const double *x, const double *f, const double *slopes)
{
    pressure pr = pchip_of(n, x, f);
    ck_assert_uint_eq(pr.n, n);
    for (size_t i = 0; i < n; i++) {
        ck_assert_close(pr.d[i], slopes[i], 1e-15, 1e-15);
        ck_assert_double_eq(pressure_shape(&pr, x[i]), f[i]);
    }
    for (size_t i = 0; i + 1 < n; i++) {
        double h = x[i + 1] - x[i];
        double mid = 0.5 * (f[i] + f[i + 1]) + h * (slopes[i] - slopes[i + 1]) / 8.0;
        ck_assert_close(pressure_shape(&pr, x[i] + 0.5 * h), mid, 1e-15, 1e-15);
    }
    /* the interpolant's derivative from either side of a knot is the slope (C1) */
    for (size_t i = 0; i < n; i++) {
        double e = 1e-8, v = pressure_shape(&pr, x[i]);
        if (i > 0)
            ck_assert_close((v - pressure_shape(&pr, x[i] - e)) / e, slopes[i], 0,
                            1e-5 * (1 + fabs(slopes[i])));
        if (i + 1 < n)
            ck_assert_close((pressure_shape(&pr, x[i] + e) - v) / e, slopes[i], 0,
                            1e-5 * (1 + fabs(slopes[i])));
    }
    pressure_free(&pr);
}

START_TEST(pchip_slopes_should_be_the_harmonic_mean_rule_for_monotone_data)
{
    /* secants 4, 8, 2 on h = 1/4, 1/4, 1/2:
       knot 1: equal h, plain harmonic mean 2 / (1/4 + 1/8) = 16/3;
       knot 2: w1 = 2 h1 + h0 = 5/4, w2 = h1 + 2 h0 = 1, (w1 + w2) / (w1/8 + w2/2) = 24/7;
       end 0: ((2h0 + h1) 4 - h0 8) / (h0 + h1) = 2, same sign as 4: kept;
       end 3: ((2 (1/2) + 1/4) 2 - (1/2) 8) / (3/4) = -2, sign differs from 2: zero. */
    const double x[] = {0.0, 0.25, 0.5, 1.0}, f[] = {0.0, 1.0, 3.0, 4.0};
    const double d[] = {2.0, 16.0 / 3.0, 24.0 / 7.0, 0.0};
    check_pchip(4, x, f, d);
}
END_TEST

START_TEST(pchip_end_slopes_should_be_limited_to_three_secants_where_the_data_turn)
{
    /* secants 2, -10, 1 on h = 1/2, 1/10, 4/10: interior knots are turns (0);
       end 0: (1.1 * 2 + 0.5 * 10) / 0.6 = 12 > 3 * 2 with a sign change: 6;
       end 3: (0.9 * 1 + 0.4 * 10) / 0.5 = 9.8 > 3 * 1: 3. */
    const double x[] = {0.0, 0.5, 0.6, 1.0}, f[] = {0.0, 1.0, 0.0, 0.4};
    const double d[] = {6.0, 0.0, 0.0, 3.0};
    check_pchip(4, x, f, d);
}
END_TEST

START_TEST(pchip_end_slopes_should_keep_the_three_point_value_within_the_limit)
{
    /* secants 2, -1 on h = 1/2, 1/2: end 0: (1.5 * 2 + 0.5) / 1 = 3.5 <= 6: kept;
       end 2: (1.5 * (-1) - 0.5 * 2) / 1 = -2.5, |-2.5| <= 3: kept; knot 1 a turn. */
    const double x[] = {0.0, 0.5, 1.0}, f[] = {0.0, 1.0, 0.5};
    const double d[] = {3.5, 0.0, -2.5};
    check_pchip(3, x, f, d);
}
END_TEST

START_TEST(pchip_of_two_rows_should_be_the_straight_line)
{
    const double x[] = {0.0, 1.0}, f[] = {0.3, 0.7}, d[] = {0.4, 0.4};
    check_pchip(2, x, f, d);
    pressure pr = pchip_of(2, x, f);
    for (int k = 0; k <= 10; k++)
        ck_assert_close(pressure_shape(&pr, 0.1 * k), 0.3 + 0.04 * k, 1e-15, 1e-15);
    pressure_free(&pr);
}
END_TEST

/* Monotone data give a monotone interpolant, and a flat stretch stays flat
   (zero slopes on both sides of it, including the end rule). */
START_TEST(pchip_should_keep_monotone_data_monotone_and_flat_data_flat)
{
    const double x[] = {0.0, 0.1, 0.3, 0.35, 0.7, 1.0}, f[] = {1.0, 1.0, 2.0, 2.0, 3.5, 8.0};
    pressure pr = pchip_of(6, x, f);
    ck_assert_double_eq(pr.d[0], 0.0);
    ck_assert_double_eq(pr.d[1], 0.0);
    ck_assert_double_eq(pr.d[2], 0.0);
    ck_assert_double_eq(pr.d[3], 0.0);
    double prev = -INFINITY;
    for (int k = 0; k <= 10000; k++) {
        double chi = k / 10000.0, v = pressure_shape(&pr, chi);
        ck_assert_msg(v >= prev, "f decreases at chi = %g", chi);
        if (chi <= 0.1) ck_assert_double_eq(v, 1.0);
        if (chi >= 0.3 && chi <= 0.35) ck_assert_double_eq(v, 2.0);
        prev = v;
    }
    pressure_free(&pr);
}
END_TEST

static void write_file(const char *path, const char *text)
{
    FILE *fp = fopen(path, "w");
    ck_assert_ptr_nonnull(fp);
    fputs(text, fp);
    fclose(fp);
}

/* The parabolic canopy (55) with distribution = table and, unless path is
   NULL, the table at path. */
static canopy_scene *table_scene(const char *path)
{
    const char *kv[][2] = {{"shape.type", "parabola"},
                           {"shape.a", "-1.9"},
                           {"shape.b", "2.9"},
                           {"shape.c", "2"},
                           {"shape.height", "2"},
                           {"cords.length", "4"},
                           {"pressure.distribution", "table"},
                           {path ? "pressure.table" : NULL, path},
                           {NULL, NULL}};
    return scene_of(kv);
}

/* The shipped illustrative table, read through a scene: the knots come
   back, and between them f stays between the neighbouring values (PCHIP
   neither overshoots a maximum nor undershoots toward zero). */
START_TEST(illustrative_table_should_load_and_stay_between_its_neighbouring_values)
{
    const char *src = getenv("CANOPY_SOURCE_DIR");
    char path[1024];
    snprintf(path, sizeof path, "%s/examples/data/pressure_illustrative.dat", src ? src : "..");
    const double x[] = {0, 0.1, 0.25, 0.5, 0.75, 0.9, 1},
                 f[] = {0.55, 0.8, 1.05, 1.2, 1.0, 0.7, 0.45};
    canopy_scene *sc = table_scene(path);
    ck_assert_msg(canopy_scene_validate(sc) == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    pressure pr;
    char err[ERRMSG_LEN];
    ck_assert_int_eq(pressure_init(&pr, sc, err), CANOPY_SUCCESS);
    ck_assert_uint_eq(pr.n, 7);
    for (size_t i = 0; i < 7; i++) {
        ck_assert_double_eq(pr.x[i], x[i]);
        ck_assert_double_eq(pressure_shape(&pr, x[i]), f[i]);
    }
    ck_assert_double_eq(pr.d[3], 0.0); /* the maximum at chi = 0.5 */
    for (size_t i = 0; i + 1 < 7; i++) {
        double lo = fmin(f[i], f[i + 1]), hi = fmax(f[i], f[i + 1]);
        for (int k = 0; k <= 100; k++) {
            double v = pressure_shape(&pr, x[i] + (x[i + 1] - x[i]) * k / 100.0);
            ck_assert_msg(v >= lo && v <= hi, "f = %g outside [%g, %g]", v, lo, hi);
        }
    }
    pressure_free(&pr);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(uniform_pressure_should_have_shape_one)
{
    canopy_scene *sc = canopy_scene_alloc();
    pressure pr;
    char err[ERRMSG_LEN];
    ck_assert_int_eq(pressure_init(&pr, sc, err), CANOPY_SUCCESS);
    for (int k = 0; k <= 10; k++)
        ck_assert_double_eq(pressure_shape(&pr, 0.1 * k), 1.0);
    pressure_free(&pr);
    pressure_free(&pr); /* twice is harmless */
    canopy_scene_free(sc);
}
END_TEST

START_TEST(bad_pressure_tables_should_be_rejected_with_a_message)
{
    const char *cases[][2] = {
        {"# chi f\n0.1 1\n1 1\n", "first chi must be 0"},
        {"# chi f\n0 1\n0.9 1\n", "last chi must be 1"},
        {"# chi f\n0 1\n0.5 1\n0.5 2\n1 1\n", "increase strictly"},
        {"# chi f\n0 1\n0.5 -1\n1 1\n", "must be >= 0"},
        {"# chi f\n0 0\n1 0\n", "zero everywhere"},
        {"# chi f\n0 1\n", "at least 2 rows"},
    };
    char path[64];
    snprintf(path, sizeof path, "/tmp/check_pressure_%ld.dat", (long)getpid());
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        write_file(path, cases[k][0]);
        canopy_scene *sc = table_scene(NULL);
        ck_assert_int_eq(canopy_scene_validate(sc), CANOPY_EINVAL);
        ck_assert_ptr_nonnull(strstr(canopy_scene_errmsg(sc), "[pressure] table"));
        ck_assert_int_eq(canopy_scene_set(sc, "pressure.table", path, NULL), 0);
        ck_assert_int_eq(canopy_scene_validate(sc), CANOPY_EINVAL);
        ck_assert_msg(strstr(canopy_scene_errmsg(sc), cases[k][1]) != NULL, "'%s' lacks '%s'",
                      canopy_scene_errmsg(sc), cases[k][1]);
        canopy_scene_free(sc);
    }
    remove(path);
}
END_TEST

/* PCHIP is only C^1 at its knots, and the integrator stops at each one as
   at a corner (meridian.c). The elliptic canopy under the illustrative table
   (examples/scenes/elliptic_hole_nonuniform.ini), at the default rtol 1e-8
   against rtol 1e-12: without the stops max N_s was off by 122 rtol at the
   first load and p by 16 rtol at the second; each result must now be within
   10 rtol (tolerance proportionality). */
START_TEST(solutions_under_a_pressure_table_should_keep_to_the_tolerance)
{
    const char *src = getenv("CANOPY_SOURCE_DIR");
    char path[1024];
    snprintf(path, sizeof path, "%s/examples/data/pressure_illustrative.dat", src ? src : "..");
    const char *kv[][2] = {
        PAPER_ELLIPTIC, {"pressure.distribution", "table"}, {"pressure.table", path}, {NULL, NULL}};
    const double loads[] = {0.8179487179487179, 0.9615384615384616}, tol = 10 * 1e-8;
    for (size_t i = 0; i < sizeof loads / sizeof *loads; i++) {
        canopy_scene *sc = scene_of(kv);
        canopy_result r = solve_once(sc, loads[i]);
        set(sc, "solver.rtol", "1e-12");
        set(sc, "solver.atol", "1e-14");
        canopy_result ref = solve_once(sc, loads[i]);
        ck_assert_close(r.pressure, ref.pressure, tol, 0.0);
        ck_assert_close(r.lambda_theta0, ref.lambda_theta0, tol, 0.0);
        ck_assert_close(r.max_Ns, ref.max_Ns, tol, 0.0);
        ck_assert_close(r.max_Ntheta, ref.max_Ntheta, tol, 0.0);
        ck_assert_close(r.top_height, ref.top_height, tol, 0.0);
        ck_assert_int_eq(r.nzones, ref.nzones);
        for (int z = 0; z < r.nzones; z++)
            for (int e = 0; e < 2; e++)
                ck_assert_close(r.zones[z][e], ref.zones[z][e], 0.0, tol * r.meridian_length);
        canopy_scene_free(sc);
    }
}
END_TEST

static Suite *pressure_suite(void)
{
    Suite *s = suite_create("pressure");
    TCase *p = tcase_create("pchip");
    tcase_add_test(p, pchip_slopes_should_be_the_harmonic_mean_rule_for_monotone_data);
    tcase_add_test(p, pchip_end_slopes_should_be_limited_to_three_secants_where_the_data_turn);
    tcase_add_test(p, pchip_end_slopes_should_keep_the_three_point_value_within_the_limit);
    tcase_add_test(p, pchip_of_two_rows_should_be_the_straight_line);
    tcase_add_test(p, pchip_should_keep_monotone_data_monotone_and_flat_data_flat);
    suite_add_tcase(s, p);
    TCase *t = tcase_create("tables");
    tcase_add_test(t, illustrative_table_should_load_and_stay_between_its_neighbouring_values);
    tcase_add_test(t, uniform_pressure_should_have_shape_one);
    tcase_add_test(t, bad_pressure_tables_should_be_rejected_with_a_message);
    tcase_add_test(t, solutions_under_a_pressure_table_should_keep_to_the_tolerance);
    tcase_set_timeout(t, 60);
    suite_add_tcase(s, t);
    return s;
}

int main(void)
{
    return run_suite(pressure_suite());
}
