/*
 * The canopy without a hole (Section 4.4): the exact identities of
 * formulation.md section 4 (identity 3 at the apex, identity 4 pointwise),
 * convergence of the apex cap as apex_eps_phi -> 0, agreement with the canopy
 * with a shrinking hole, and smoothness in P over the range of Figures 11-12.
 */
#include "canopy.h"
#include "check_util.h"

#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The elliptic canopy (56) of Figures 11-12, with height z0 + c = 3. */
static canopy_scene *apex_scene(const char *height)
{
    const char *kv[][2] = {{"shape.type", "ellipse"},  {"shape.R", "3.3"},
                           {"shape.z0", "1"},          {"shape.c", "2"},
                           {"shape.height", height},   {"cords.length", "6"},
                           {"material.N_cr", "-0.002"}};
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_ptr_nonnull(sc);
    for (size_t i = 0; i < sizeof kv / sizeof kv[0]; i++)
        ck_assert_msg(canopy_scene_set(sc, kv[i][0], kv[i][1], NULL) == 0, "%s",
                      canopy_scene_errmsg(sc));
    return sc;
}

static canopy_result solve_apex(double P, const char *key, const char *value, const char *rtol)
{
    canopy_scene *sc = apex_scene("3");
    if (key) ck_assert_int_eq(canopy_scene_set(sc, key, value, NULL), 0);
    if (rtol) ck_assert_int_eq(canopy_scene_set(sc, "solver.rtol", rtol, NULL), 0);
    canopy_result r = solve_once(sc, P);
    canopy_scene_free(sc);
    return r;
}

/* Identity 4 without a hole: with uniform pressure, axial equilibrium of the
   cap above any circle gives 2 pi F sin(phb) = pi p rb^2 at every point, and
   at C (F sin(phb) = P / 2 pi) p = P / (pi rb0^2). */
static void check_cap_equilibrium(canopy_solver *s, double P)
{
    canopy_result r;
    ck_assert_msg(canopy_solve(s, P, &r) == 0, "%s", canopy_solver_errmsg(s));
    canopy_profile *pr = canopy_solver_profile(s, 600);
    ck_assert_ptr_nonnull(pr);
    double worst = 0.0;
    for (size_t i = 0; i < pr->count; i++) {
        double F = pr->r[i] * pr->Ns[i];
        double lhs = 2.0 * sin(pr->phibar[i]) * F, rhs = r.pressure * pr->rbar[i] * pr->rbar[i];
        worst = fmax(worst, fabs(lhs - rhs) / (P / M_PI));
    }
    ck_assert_msg(worst < 1e-6, "identity violated by %.3g at P = %g", worst, P);
    ck_assert_close(r.pressure, P / (M_PI * pr->rbar[0] * pr->rbar[0]), 1e-7, 0);
    /* the apex itself: r = rbar = 0, flat */
    size_t e = pr->count - 1;
    ck_assert_double_eq(pr->r[e], 0.0);
    ck_assert_double_eq(pr->rbar[e], 0.0);
    ck_assert_double_eq(pr->phibar[e], 0.0);
    canopy_profile_free(pr);
}

START_TEST(the_cap_above_every_circle_should_be_in_axial_equilibrium)
{
    canopy_scene *sc = apex_scene("3");
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_ptr_nonnull(s);
    const double loads[] = {0.1, 0.3, 0.4};
    for (int k = 0; k < 3; k++)
        check_cap_equilibrium(s, loads[k]);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

/* Small loads, each from a cold start (which fails at P = 0.001 itself and
   goes by continuation from the anchor load). */
START_TEST(cold_apex_solves_at_small_loads_should_balance_every_cap)
{
    canopy_scene *sc = apex_scene("3");
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_ptr_nonnull(s);
    const double loads[] = {0.001, 0.01};
    for (int k = 0; k < 2; k++) {
        canopy_solver_reset(s);
        check_cap_equilibrium(s, loads[k]);
    }
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

/* Identity 3: lambda_s = lambda_theta and N_s = N_theta at the apex, and the
   Laplace law 2 kappa N_bar = p with N_bar = N_s / lambda; kappa measured
   from the integrated meridian just below the cap, dphibar/dsbar. */
START_TEST(the_apex_should_be_isotropic_and_obey_the_laplace_law)
{
    canopy_scene *sc = apex_scene("3");
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_ptr_nonnull(s);
    canopy_result r;
    ck_assert_int_eq(canopy_solve(s, 0.3, &r), 0);
    canopy_profile *pr = canopy_solver_profile(s, 4000);
    ck_assert_ptr_nonnull(pr);
    size_t e = pr->count - 1;
    ck_assert_close(pr->lambda_s[e], pr->lambda_theta[e], 1e-12, 0);
    ck_assert_close(pr->Ns[e], pr->Ntheta[e], 1e-12, 0);
    ck_assert_close(pr->lambda_s[e], r.apex_stretch, 1e-12, 0);
    ck_assert_close(2.0 * r.apex_curvature * pr->Ns[e] / pr->lambda_s[e], r.pressure, 1e-12, 0);
    /* curvature from the ODE part: phibar / arc length from the apex, at a
       few points below the cap where phibar is still small */
    int checked = 0;
    for (size_t i = e; i-- > 0;) {
        if (pr->phibar[i] < 2e-3) continue;
        if (pr->phibar[i] > 2e-2) break;
        /* deformed arclength from E ~ rbar (1 + phibar^2 / 6) on the cap */
        double kappa = sin(pr->phibar[i]) / pr->rbar[i];
        ck_assert_close(kappa, r.apex_curvature, 2e-3, 0);
        checked++;
    }
    ck_assert_int_gt(checked, 3);
    canopy_profile_free(pr);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

/* The small-load limit of the apex: the deformed cap is the undeformed one
   stretched, kappa_a lambda_a -> kappa_0 = c / R^2 (the ellipse's apex), with
   a difference of the order of the strain (the Laplace law on kappa_0 is
   the cold start's guess of lambda_a at small loads, solver.c). */
START_TEST(the_apex_curvature_should_tend_to_the_undeformed_one_at_small_loads)
{
    const double k0 = 2.0 / (3.3 * 3.3);
    double prev = INFINITY;
    for (double P = 0.01; P > 5e-4; P *= 0.1) {
        canopy_result r = solve_apex(P, NULL, NULL, NULL);
        double e = fabs(r.apex_curvature * r.apex_stretch / k0 - 1.0);
        ck_assert_msg(e < 20.0 * (r.apex_stretch - 1.0),
                      "P = %g: kappa_a lambda_a / kappa_0 - 1 = %.3g", P, e);
        ck_assert_msg(e < prev / 8.0, "P = %g: %.3g after %.3g", P, e, prev);
        prev = e;
    }
}
END_TEST

/* The cap is exact in the limit apex_eps_phi -> 0: the changes in p and
   lambda_a shrink at least quadratically as apex_eps_phi falls (measured at
   rtol = 1e-11, so that the integration does not mask them), and the default
   is within the default tolerance of the limit. */
START_TEST(the_apex_cap_error_should_vanish_as_eps_phi_tends_to_zero)
{
    const char *eps[] = {"0.1", "0.03", "0.01", "0.003"};
    /* (below about 1e-4 the cap is so small that the relative precision of
       r(s) near the pole, about 1e-13 / r, becomes the floor) */
    canopy_result ref = solve_apex(0.3, "solver.apex_eps_phi", "1e-4", "1e-11");
    double prev_p = INFINITY, prev_l = INFINITY;
    for (int k = 0; k < 4; k++) {
        canopy_result r = solve_apex(0.3, "solver.apex_eps_phi", eps[k], "1e-11");
        double ep = fabs(r.pressure / ref.pressure - 1.0);
        double el = fabs(r.apex_stretch / ref.apex_stretch - 1.0);
        if (k > 0) {
            /* eps falls by 10/3: a quadratic error by a factor of 11 */
            ck_assert_msg(ep < prev_p / 8.0 || ep < 1e-10, "p error %.3g after %.3g", ep, prev_p);
            ck_assert_msg(el < prev_l / 8.0 || el < 1e-10, "la error %.3g after %.3g", el, prev_l);
        }
        prev_p = ep, prev_l = el;
    }
    canopy_result def = solve_apex(0.3, NULL, NULL, NULL);
    ck_assert_close(def.pressure, ref.pressure, 1e-8, 0);
    ck_assert_close(def.apex_stretch, ref.apex_stretch, 1e-8, 0);
}
END_TEST

/* A small hole is a small perturbation: as the hole shrinks, the solution
   tends to the one without a hole. */
START_TEST(a_shrinking_hole_should_tend_to_the_apex_solution)
{
    const char *heights[] = {"2.99", "2.999", "2.9999"};
    canopy_result apex = solve_apex(0.3, NULL, NULL, NULL);
    double prev = INFINITY;
    for (int k = 0; k < 3; k++) {
        canopy_scene *sc = apex_scene(heights[k]);
        canopy_solver *s = canopy_solver_alloc(sc);
        ck_assert_ptr_nonnull(s);
        canopy_result r;
        ck_assert_msg(canopy_solve(s, 0.3, &r) == 0, "%s", canopy_solver_errmsg(s));
        double d = fabs(r.pressure / apex.pressure - 1.0);
        ck_assert_msg(d < prev, "difference %.3g at height %s does not shrink", d, heights[k]);
        prev = d;
        canopy_solver_free(s);
        canopy_scene_free(sc);
    }
    ck_assert_double_lt(prev, 1e-3);
}
END_TEST

/* Smooth in P across the figure's range: second differences of p and
   lambda_a on a uniform grid are small against first differences. */
START_TEST(the_apex_solution_should_be_smooth_in_the_load)
{
    canopy_scene *sc = apex_scene("3");
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_ptr_nonnull(s);
    double p[13], la[13];
    for (int k = 0; k < 13; k++) {
        canopy_result r;
        double P = 0.1 + 0.025 * k;
        ck_assert_msg(canopy_solve(s, P, &r) == 0, "P = %g: %s", P, canopy_solver_errmsg(s));
        p[k] = r.pressure, la[k] = r.apex_stretch;
    }
    for (int k = 1; k < 12; k++) {
        double d1p = p[k + 1] - p[k - 1], d2p = p[k + 1] - 2 * p[k] + p[k - 1];
        double d1l = la[k + 1] - la[k - 1], d2l = la[k + 1] - 2 * la[k] + la[k - 1];
        ck_assert_msg(fabs(d2p) < 0.1 * fabs(d1p), "p not smooth at k = %d", k);
        ck_assert_msg(fabs(d2l) < 0.2 * fabs(d1l), "lambda_a not smooth at k = %d", k);
        ck_assert_double_gt(d1p, 0.0);
        ck_assert_double_gt(d1l, 0.0);
    }
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(an_apex_on_a_non_elliptic_shape_should_be_rejected)
{
    canopy_scene *sc = canopy_scene_alloc();
    const char *kv[][2] = {{"shape.type", "parabola"}, {"shape.a", "-0.5"},
                           {"shape.b", "0"},           {"shape.c", "2"},
                           {"shape.height", "2"},      {"cords.length", "4"}};
    for (size_t i = 0; i < sizeof kv / sizeof kv[0]; i++)
        ck_assert_int_eq(canopy_scene_set(sc, kv[i][0], kv[i][1], NULL), 0);
    ck_assert_ptr_null(canopy_solver_alloc(sc));
    ck_assert_ptr_nonnull(strstr(canopy_scene_errmsg(sc), "ellipse"));
    canopy_scene_free(sc);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("apex");
    TCase *tc = tcase_create("apex");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, the_cap_above_every_circle_should_be_in_axial_equilibrium);
    tcase_add_test(tc, cold_apex_solves_at_small_loads_should_balance_every_cap);
    tcase_add_test(tc, the_apex_should_be_isotropic_and_obey_the_laplace_law);
    tcase_add_test(tc, the_apex_cap_error_should_vanish_as_eps_phi_tends_to_zero);
    tcase_add_test(tc, the_apex_curvature_should_tend_to_the_undeformed_one_at_small_loads);
    tcase_add_test(tc, a_shrinking_hole_should_tend_to_the_apex_solution);
    tcase_add_test(tc, the_apex_solution_should_be_smooth_in_the_load);
    tcase_add_test(tc, an_apex_on_a_non_elliptic_shape_should_be_rejected);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
