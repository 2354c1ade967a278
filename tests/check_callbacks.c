/*
 * User-supplied models through the embedding API: a user curve, pressure
 * shape and material law that restate built-ins reproduce them, and a new
 * curve obeys the axial equilibrium identity; bad callbacks are rejected.
 */
#include "canopy.h"
#include "check_util.h"

#include <check.h>
#include <math.h>
#include <string.h>

static const char *PARABOLIC[][2] = {PAPER_PARABOLIC, {NULL, NULL}};

/* the parabola (55) as a user curve, coefficients in user data */
static int parabola(double t, double x[2], double dx[2], double ddx[2], void *user)
{
    const double *c = user;
    x[0] = t, x[1] = (c[0] * t + c[1]) * t + c[2];
    dx[0] = 1.0, dx[1] = 2.0 * c[0] * t + c[1];
    ddx[0] = 0.0, ddx[1] = 2.0 * c[0];
    return 0;
}

/* a cosine bulge: r = 2 + 0.8 sin(pi z / 2) - 0.9 z, z in [0, 2] */
static int bulge(double t, double x[2], double dx[2], double ddx[2], void *user)
{
    (void)user;
    double k = M_PI / 2.0;
    x[0] = t, x[1] = 2.0 + 0.8 * sin(k * t) - 0.9 * t;
    dx[0] = 1.0, dx[1] = 0.8 * k * cos(k * t) - 0.9;
    ddx[0] = 0.0, ddx[1] = -0.8 * k * k * sin(k * t);
    return 0;
}

static double constant(double chi, void *user)
{
    (void)chi;
    return *(const double *)user;
}

/* the isotropic Hookean law (14)-(16) with Eh, nu in user data */
static int hooke_taut(double Ns, double lt, double *ls, double *Nt, double d[4], void *user)
{
    const double *m = user, Eh = m[0], nu = m[1];
    *ls = (1.0 - nu * nu) * Ns / Eh - nu * lt + 1.0 + nu;
    *Nt = Eh * (lt - 1.0) + nu * Ns;
    d[0] = (1.0 - nu * nu) / Eh, d[1] = -nu, d[2] = nu, d[3] = Eh;
    return *ls > 0.0 ? 0 : 1;
}

static int hooke_wrinkled(double Ns, double Ncr, double *ls, double *dls, void *user)
{
    const double *m = user, Eh = m[0], nu = m[1];
    *ls = 1.0 + (Ns - nu * Ncr) / Eh;
    *dls = 1.0 / Eh;
    return *ls > 0.0 ? 0 : 1;
}

static void assert_same(const canopy_result *a, const canopy_result *b, double tol)
{
    ck_assert_close(a->pressure, b->pressure, tol, 0);
    ck_assert_close(a->lambda_theta0, b->lambda_theta0, tol, 0);
    ck_assert_close(a->max_Ns, b->max_Ns, tol, 0);
    ck_assert_int_eq(a->nzones, b->nzones);
    for (int i = 0; i < a->nzones; i++)
        ck_assert_close(a->zones[i][0], b->zones[i][0], tol, 1e-12);
}

START_TEST(user_callbacks_restating_the_built_ins_should_reproduce_them)
{
    canopy_scene *sc = scene_of(PARABOLIC);
    /* Newton stops at a tenth of rtol; at the round-off floor of its
       tolerance (rtol 1e-10) both solves converge to the same digits */
    set(sc, "solver.rtol", "1e-10");
    canopy_result ref = solve_once(sc, 0.4);
    double coef[3] = {-1.9, 2.9, 2.0}, one = 1.0, law_data[2] = {1.0, 0.5};
    ck_assert_int_eq(canopy_scene_set_shape(sc, parabola, 0.0, 2.0, coef), CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_scene_set_pressure(sc, constant, &one), CANOPY_SUCCESS);
    canopy_material_law law = {hooke_taut, hooke_wrinkled, 1.0, law_data};
    ck_assert_int_eq(canopy_scene_set_material(sc, &law), CANOPY_SUCCESS);
    canopy_result r = solve_once(sc, 0.4);
    /* the same formulas through other code paths: round-off apart */
    assert_same(&r, &ref, 1e-9);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(a_doubled_user_pressure_should_halve_p0_and_keep_the_shape)
{
    canopy_scene *sc = scene_of(PARABOLIC);
    double one = 1.0, two = 2.0;
    ck_assert_int_eq(canopy_scene_set_pressure(sc, constant, &one), CANOPY_SUCCESS);
    canopy_result a = solve_once(sc, 0.6);
    ck_assert_int_eq(canopy_scene_set_pressure(sc, constant, &two), CANOPY_SUCCESS);
    canopy_result b = solve_once(sc, 0.6);
    ck_assert_close(b.pressure, 0.5 * a.pressure, 1e-7, 0);
    ck_assert_close(b.lambda_theta0, a.lambda_theta0, 1e-7, 0);
    ck_assert_close(b.wrinkle_fraction, a.wrinkle_fraction, 1e-6, 1e-9);
    canopy_scene_free(sc);
}
END_TEST

/* A shape no built-in has: identity 1 (uniform pressure, a hole) holds at
   every profile point, and the results are plain data. */
START_TEST(a_new_user_shape_should_obey_axial_equilibrium)
{
    canopy_scene *sc = scene_of(PARABOLIC);
    ck_assert_int_eq(canopy_scene_set_shape(sc, bulge, 0.0, 2.0, NULL), CANOPY_SUCCESS);
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_msg(s != NULL, "%s", canopy_scene_errmsg(sc));
    const double P = 0.5;
    canopy_result r;
    ck_assert_msg(canopy_solve(s, P, &r) == CANOPY_SUCCESS, "%s", canopy_solver_errmsg(s));
    canopy_profile *pr = canopy_solver_profile(s, 500);
    ck_assert_ptr_nonnull(pr);
    ck_assert_close(pr->r[0], 2.0, 1e-14, 0);
    ck_assert_close(pr->r[pr->count - 1], 0.2, 1e-12, 1e-14); /* sin(pi) = 0 */
    double rb0 = pr->rbar[0], worst = 0.0;
    for (size_t i = 0; i < pr->count; i++) {
        double lhs = 2.0 * M_PI * pr->r[i] * pr->Ns[i] * sin(pr->phibar[i]);
        double rhs = P - M_PI * r.pressure * (rb0 * rb0 - pr->rbar[i] * pr->rbar[i]);
        worst = fmax(worst, fabs(lhs - rhs) / P);
    }
    ck_assert_msg(worst < 1e-6, "identity 1 violated by %.3g", worst);
    canopy_profile_free(pr);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

static int shrinking(double t, double x[2], double dx[2], double ddx[2], void *user)
{
    (void)user;
    x[0] = t, x[1] = 1.0 - t; /* reaches r = 0 at t = 1 */
    dx[0] = 1.0, dx[1] = -1.0, ddx[0] = ddx[1] = 0.0;
    return 0;
}

static double negative(double chi, void *user)
{
    (void)user;
    return chi - 0.5;
}

START_TEST(bad_user_callbacks_should_be_rejected_with_a_message)
{
    canopy_scene *sc = scene_of(PARABOLIC);
    ck_assert_int_eq(canopy_scene_set_shape(sc, NULL, 0.0, 1.0, NULL), CANOPY_EINVAL);
    ck_assert_int_eq(canopy_scene_set_shape(sc, bulge, 1.0, 1.0, NULL), CANOPY_EINVAL);
    ck_assert_int_eq(canopy_scene_set_pressure(sc, negative, NULL), CANOPY_EINVAL);
    ck_assert_ptr_nonnull(strstr(canopy_scene_errmsg(sc), "user pressure"));
    canopy_material_law bad = {hooke_taut, NULL, 1.0, NULL};
    ck_assert_int_eq(canopy_scene_set_material(sc, &bad), CANOPY_EINVAL);
    ck_assert_int_eq(canopy_scene_set_shape(sc, shrinking, 0.0, 1.0, NULL), CANOPY_SUCCESS);
    ck_assert_ptr_null(canopy_solver_alloc(sc));
    ck_assert_ptr_nonnull(strstr(canopy_scene_errmsg(sc), "user shape"));
    canopy_scene_free(sc);
}
END_TEST

static Suite *callbacks_suite(void)
{
    Suite *s = suite_create("callbacks");
    TCase *tc = tcase_create("callbacks");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, user_callbacks_restating_the_built_ins_should_reproduce_them);
    tcase_add_test(tc, a_doubled_user_pressure_should_halve_p0_and_keep_the_shape);
    tcase_add_test(tc, a_new_user_shape_should_obey_axial_equilibrium);
    tcase_add_test(tc, bad_user_callbacks_should_be_rejected_with_a_message);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return run_suite(callbacks_suite());
}
