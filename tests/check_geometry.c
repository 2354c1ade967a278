/*
 * Tests of the undeformed meridian's arclength and its inverse
 * (src/geometry.c): the composite Gauss quadrature of s(t) and the cubic
 * Hermite table of t(s) that the right-hand side uses at every call, against
 * closed forms. The parabola r = a z^2 + b z + c has
 *   s(z) = (F(2 a z + b) - F(b)) / (2 a),  F(u) = (u sqrt(1 + u^2) + asinh u) / 2,
 * and an ellipse with R = c is a circle, s = c (t - t0) in its angle t.
 */
#include "canopy_impl.h"
#include "check_util.h"

#include <check.h>
#include <math.h>

static const double A = -1.9, B = 2.9, Z = 2.0; /* examples/scenes/parabolic_hole.ini, c = 2 */

static long double F(long double u)
{
    return 0.5L * (u * sqrtl(1.0L + u * u) + asinhl(u));
}

static long double parabola_s(long double z)
{
    return (F(2.0L * A * z + B) - F(B)) / (2.0L * A);
}

/* The z at arclength s, by Newton on the closed form in long double. */
static long double parabola_z(long double s)
{
    long double z = Z * s / parabola_s(Z);
    for (int it = 0; it < 40; it++) {
        long double u = 2.0L * A * z + B;
        z -= (parabola_s(z) - s) / sqrtl(1.0L + u * u);
    }
    return z;
}

static void geometry_of(const char *kv[][2], geometry *g)
{
    canopy_scene *sc = scene_of(kv);
    ck_assert_msg(canopy_scene_validate(sc) == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    char err[ERRMSG_LEN];
    ck_assert_msg(geometry_init(g, sc, err) == CANOPY_SUCCESS, "%s", err);
    canopy_scene_free(sc);
}

static const char *PARABOLA[][2] = {PAPER_PARABOLIC, {NULL, NULL}};

/* R = c: a circle of radius 2 centred at z0 = 1, cut at z = 2.5 */
static const char *CIRCLE[][2] = {
    {"shape.type", "ellipse"}, {"shape.R", "2"},      {"shape.z0", "1"}, {"shape.c", "2"},
    {"shape.height", "2.5"},   {"cords.length", "4"}, {NULL, NULL}};

START_TEST(parabola_arclength_should_match_the_closed_form_to_round_off)
{
    geometry g;
    geometry_of(PARABOLA, &g);
    ck_assert_close(g.S, (double)parabola_s(Z), 1e-15, 0);
    for (int k = 0; k <= 100; k++) {
        double z = Z * k / 100.0;
        ck_assert_close(geometry_arclength(&g, z), (double)parabola_s(z), 0, 1e-14);
    }
    geometry_free(&g);
}
END_TEST

/* The table of t(s) of g against the closed form: at the nodes the march of
   Newton solves keeps round-off; in between the error is the interpolant's,
   below between_max. */
static void check_t_table(geometry *g, double between_max)
{
    double h = g->S / (double)(g->ns - 1), node = 0.0, between = 0.0;
    for (size_t i = 0; i < g->ns; i++)
        node = fmax(node, fabs(g->ts[i] - (double)parabola_z((long double)h * i)));
    for (int k = 0; k <= 20000; k++) {
        double s = g->S * k / 20000.0;
        between = fmax(between, fabs(geometry_t_at(g, s) - (double)parabola_z(s)));
    }
    ck_assert_msg(node <= 1e-14, "node error %.3g", node);
    ck_assert_msg(between <= between_max, "interpolation error %.3g", between);
    ck_assert(geometry_t_at(g, 0.0) == g->t0);
    ck_assert(geometry_t_at(g, g->S) == g->t1);
}

/* The quintic Hermite interpolant is O(h^6): about 1e-14 with its 1024
   nodes (the cubic on 4096 was 5e-13). */
START_TEST(parabola_t_table_should_invert_the_closed_form_far_below_any_rtol)
{
    geometry g;
    geometry_of(PARABOLA, &g);
    ck_assert_ptr_nonnull(g.tpoly);
    check_t_table(&g, 1e-13);
    geometry_free(&g);
}
END_TEST

/* The parabola of PARABOLA as a user curve whose x'' is unset (NAN) or
   wrong (zero): the table falls back to the cubic interpolant on 4096
   nodes, O(h^4). */
static int user_parabola(double t, double x[2], double dx[2], double ddx[2], void *user)
{
    x[0] = t, x[1] = (A * t + B) * t + 2.0;
    dx[0] = 1.0, dx[1] = 2.0 * A * t + B;
    if (user) ddx[0] = ddx[1] = 0.0;
    return 0;
}

START_TEST(t_table_without_the_curve_s_second_derivative_should_fall_back_to_the_cubic)
{
    for (int wrong = 0; wrong < 2; wrong++) {
        canopy_scene *sc = canopy_scene_alloc();
        set(sc, "cords.length", "4");
        ck_assert_int_eq(canopy_scene_set_shape(sc, user_parabola, 0.0, Z, wrong ? sc : NULL),
                         CANOPY_SUCCESS);
        ck_assert_msg(canopy_scene_validate(sc) == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
        geometry g;
        char err[ERRMSG_LEN];
        ck_assert_msg(geometry_init(&g, sc, err) == CANOPY_SUCCESS, "%s", err);
        ck_assert_ptr_null(g.tpoly);
        ck_assert_uint_eq(g.ns, 4096);
        check_t_table(&g, 1e-12);
        geometry_free(&g);
        canopy_scene_free(sc);
    }
}
END_TEST

START_TEST(circle_should_have_arclength_radius_times_angle)
{
    geometry g;
    geometry_of(CIRCLE, &g);
    ck_assert_close(g.S, 2.0 * (g.t1 - g.t0), 1e-15, 0);
    /* t(s) is linear, which the interpolant reproduces: what is left is the
       round-off drift of the node-to-node march */
    for (int k = 0; k <= 1000; k++) {
        double s = g.S * k / 1000.0;
        ck_assert_close(geometry_t_at(&g, s), g.t0 + 0.5 * s, 0, 1e-13);
        ck_assert_close(geometry_t_of_s(&g, s), g.t0 + 0.5 * s, 0, 1e-14);
    }
    geometry_free(&g);
}
END_TEST

static Suite *geometry_suite(void)
{
    Suite *s = suite_create("geometry");
    TCase *tc = tcase_create("arclength");
    tcase_add_test(tc, parabola_arclength_should_match_the_closed_form_to_round_off);
    tcase_add_test(tc, parabola_t_table_should_invert_the_closed_form_far_below_any_rtol);
    tcase_add_test(tc, t_table_without_the_curve_s_second_derivative_should_fall_back_to_the_cubic);
    tcase_add_test(tc, circle_should_have_arclength_radius_times_angle);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return run_suite(geometry_suite());
}
