/*
 * Tests of the paper's marching scheme (solver.method = march, march.c):
 * convergence to the CVODE + KINSOL solution as the number of steps M grows,
 * at the first order an explicit one-step march should have; the paper's own
 * settings within a few percent; every result field filled; the no-hole
 * variant of Section 4.4 and its failure mode; the stored profile.
 */
#include "canopy.h"
#include "check_util.h"
#include "canopy_impl.h"

#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *PARABOLIC[][2] = {PAPER_PARABOLIC, {NULL, NULL}};
static const char *ELLIPTIC[][2] = {PAPER_ELLIPTIC, {NULL, NULL}};
static const char *ELLIPTIC_APEX[][2] = {
    {"shape.type", "ellipse"}, {"shape.R", "3.3"},    {"shape.z0", "1"},           {"shape.c", "2"},
    {"shape.height", "3"},     {"cords.length", "6"}, {"material.N_cr", "-0.002"}, {NULL, NULL}};

/* A march solver with M steps and both tolerances delta (0: the defaults). */
static canopy_solver *march_solver(const char *base[][2], int M, double delta)
{
    canopy_scene *sc = scene_of(base);
    char buf[64];
    set(sc, "solver.method", "march");
    set(sc, "solver.apex_eps_phi", "0.07"); /* the paper's epsilon_phi (Section 5) */
    if (M > 0) {
        snprintf(buf, sizeof buf, "%d", M);
        set(sc, "solver.march_steps", buf);
    }
    if (delta > 0.0) {
        snprintf(buf, sizeof buf, "%.17g", delta);
        set(sc, "solver.march_delta1", buf);
        set(sc, "solver.march_delta2", buf);
    }
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_msg(s != NULL, "%s", canopy_scene_errmsg(sc));
    canopy_scene_free(sc);
    return s;
}

/* canopy_solver_free has no march hook yet: free the march state first. */
static void free_solver(canopy_solver *s)
{
    march_free(s);
    canopy_solver_free(s);
}

static canopy_result cvode_solution(const char *base[][2], double P)
{
    canopy_scene *sc = scene_of(base);
    set(sc, "solver.rtol", "1e-11");
    set(sc, "solver.atol", "1e-13");
    canopy_result r = solve_once(sc, P);
    canopy_scene_free(sc);
    return r;
}

static canopy_result march_solution(const char *base[][2], double P, int M, double delta)
{
    canopy_solver *s = march_solver(base, M, delta);
    canopy_result r;
    ck_assert_msg(canopy_solve(s, P, &r) == CANOPY_SUCCESS, "M = %d: %s", M,
                  canopy_solver_errmsg(s));
    free_solver(s);
    return r;
}

/* The march is an explicit one-step scheme (Euler-like in phibar, rbar and
   I), so its error should fall like 1/M once delta_1, delta_2 are small
   against it; measured: order 1.00 to 1.02 on this case. */
START_TEST(march_error_in_p_should_fall_at_first_order_as_M_grows)
{
    const double P = 0.3;
    canopy_result ref = cvode_solution(PARABOLIC, P);
    const int M[3] = {1000, 4000, 16000};
    double e[3];
    for (int i = 0; i < 3; i++) {
        canopy_result r = march_solution(PARABOLIC, P, M[i], 0.1 / M[i]);
        e[i] = fabs(r.pressure - ref.pressure) / ref.pressure;
    }
    double q1 = log(e[0] / e[1]) / log(4.0), q2 = log(e[1] / e[2]) / log(4.0);
    ck_assert_msg(q1 > 0.7 && q1 < 2.5 && q2 > 0.7 && q2 < 2.5,
                  "observed orders %.3f, %.3f (errors %.3g, %.3g, %.3g)", q1, q2, e[0], e[1], e[2]);
    ck_assert_msg(e[2] < 1e-3, "relative error %.3g at M = 16000", e[2]);
}
END_TEST

/* M = 10000, delta_1 = 1e-2, delta_2 = 1e-3 (Section 5). */
START_TEST(march_with_the_paper_settings_should_give_p_within_two_percent_of_cvode)
{
    const char *(*scenes[2])[2] = {PARABOLIC, ELLIPTIC};
    for (int k = 0; k < 2; k++) {
        canopy_result ref = cvode_solution(scenes[k], 0.3);
        canopy_result r = march_solution(scenes[k], 0.3, 0, 0.0);
        ck_assert_close(r.pressure, ref.pressure, 2e-2, 0.0);
        ck_assert_close(r.lambda_theta0, ref.lambda_theta0, 1e-2, 0.0);
        ck_assert_int_eq(r.nzones, ref.nzones);
        ck_assert_close(r.zones[0][0], ref.zones[0][0], 2e-2, 0.0);
        ck_assert_close(r.zones[0][1], ref.zones[0][1], 2e-2, 0.0);
    }
}
END_TEST

START_TEST(march_should_fill_every_result_field_as_the_cvode_route_does)
{
    canopy_result ref = cvode_solution(PARABOLIC, 0.3);
    canopy_result r = march_solution(PARABOLIC, 0.3, 4000, 1e-4);
    ck_assert_close(r.load, 0.3, 0.0, 0.0);
    ck_assert_close(r.pressure, ref.pressure, 1e-3, 0.0);
    ck_assert_close(r.lambda_theta0, ref.lambda_theta0, 1e-4, 0.0);
    ck_assert(fabs(r.reaction) <= 1e-4 * r.load);
    ck_assert_int_eq(r.nzones, 1);
    ck_assert(r.zones[0][0] > 0.0 && r.zones[0][0] < r.zones[0][1] &&
              r.zones[0][1] < r.meridian_length);
    ck_assert_close(r.wrinkle_fraction, (r.zones[0][1] - r.zones[0][0]) / r.meridian_length, 1e-12,
                    0.0);
    ck_assert_close(r.wrinkle_fraction, ref.wrinkle_fraction, 1e-2, 0.0);
    ck_assert_close(r.max_Ns, ref.max_Ns, 1e-2, 0.0);
    ck_assert_close(r.max_Ntheta, ref.max_Ntheta, 1e-2, 0.0);
    ck_assert_close(r.max_lambda_s, ref.max_lambda_s, 1e-3, 0.0);
    ck_assert_close(r.max_lambda_theta, ref.max_lambda_theta, 1e-3, 0.0);
    ck_assert_close(r.min_wrinkle_margin, ref.min_wrinkle_margin, 1e-2, 0.0);
    ck_assert(r.s_min_margin > r.zones[0][0] && r.s_min_margin < r.zones[0][1]);
    ck_assert_close(r.top_height, ref.top_height, 1e-2, 0.0);
    ck_assert_close(r.meridian_length, ref.meridian_length, 1e-14, 0.0);
    ck_assert(r.apex_stretch == 0.0 && r.apex_curvature == 0.0);
    ck_assert(r.newton_iterations >= 1);
    ck_assert(r.shots >= 2 && r.rhs_evaluations >= 4000 && r.rhs_evaluations <= 4000L * r.shots);
    ck_assert(r.residual_norm <= 1e-4);
    ck_assert(r.cpu_seconds >= 0.0);
}
END_TEST

START_TEST(march_should_start_each_load_of_a_sweep_from_the_previous_one)
{
    canopy_solver *s = march_solver(PARABOLIC, 2000, 1e-4);
    const double loads[3] = {0.3, 0.35, 0.4};
    canopy_result res[3];
    int status[3];
    ck_assert_int_eq(canopy_sweep(s, loads, 3, res, status, NULL, NULL), CANOPY_SUCCESS);
    ck_assert(res[2].pressure > res[1].pressure && res[1].pressure > res[0].pressure);
    for (int i = 0; i < 3; i++)
        ck_assert(fabs(res[i].reaction) <= 1e-4 * loads[i]);
    free_solver(s);
}
END_TEST

/* The profile of the recorded march, through march_profile (the hook in
   canopy_solver_profile is the lead's). */
START_TEST(march_profile_should_run_from_the_skirt_to_the_ring_with_both_sides_of_each_interface)
{
    canopy_solver *s = march_solver(PARABOLIC, 4000, 1e-4);
    canopy_result r;
    ck_assert_int_eq(canopy_solve(s, 0.3, &r), CANOPY_SUCCESS);
    canopy_profile *p = canopy_solver_profile(s, 101);
    ck_assert_ptr_nonnull(p);
    ck_assert_uint_eq(p->count, 101 + 2 * 2);
    ck_assert_close(p->s[0], 0.0, 0.0, 0.0);
    ck_assert_close(p->s[p->count - 1], r.meridian_length, 1e-14, 0.0);
    ck_assert_close(p->rbar[p->count - 1], p->r[p->count - 1], 1e-4, 0.0);
    ck_assert_close(p->rbar[0], 2.0 * r.lambda_theta0, 1e-12, 0.0);
    int changes = 0;
    for (size_t i = 1; i < p->count; i++) {
        ck_assert(p->s[i] >= p->s[i - 1]);
        if (p->wrinkled[i] != p->wrinkled[i - 1]) {
            ck_assert(p->s[i] == p->s[i - 1]);
            changes++;
        }
        if (p->wrinkled[i]) ck_assert(p->Ntheta[i] == 0.0);
    }
    ck_assert_int_eq(changes, 2);
    canopy_profile_free(p);
    free_solver(s);
}
END_TEST

/* Section 4.4 with the paper's eps_phi = 0.07, eps_1 = 1e-4, eps_2 = 5e-3.
   Conditions (49) are met, but they do not determine p (both say that the
   parabola's vertex is on the axis), so the state at Q is far from the
   isotropic state (50) that the patch assumes: residual_norm reports it. */
START_TEST(march_without_a_hole_should_meet_conditions_49_and_report_the_isotropy_defect)
{
    canopy_scene *sc = scene_of(ELLIPTIC_APEX);
    set(sc, "solver.method", "march");
    set(sc, "solver.apex_eps_phi", "0.07");
    set(sc, "solver.march_delta1", "1e-4");
    set(sc, "solver.march_delta2", "5e-3");
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_msg(s != NULL, "%s", canopy_scene_errmsg(sc));
    canopy_result r;
    ck_assert_msg(canopy_solve(s, 0.3, &r) == CANOPY_SUCCESS, "%s", canopy_solver_errmsg(s));
    ck_assert(r.apex_stretch > 0.0 && r.apex_curvature > 0.0);
    ck_assert(r.top_height > 0.0 && r.top_height < 6.0);
    /* formulation.md section 4, identity 4: p = P / (pi rbar0^2) */
    double rb0 = 3.3 * cos(asin(-0.5)) * r.lambda_theta0;
    ck_assert_close(r.pressure, 0.3 / (M_PI * rb0 * rb0), 5e-2, 0.0);
    ck_assert(r.residual_norm > 0.1);
    free_solver(s);
    canopy_scene_free(sc);
}
END_TEST

/* The degeneracy of (49) in its plainest form: the first guess (36),
   p~ = P / (pi r0^2), already passes, whatever eps_phi. */
START_TEST(march_without_a_hole_should_accept_its_first_guess_since_conditions_49_do_not_fix_p)
{
    canopy_solver *s = march_solver(ELLIPTIC_APEX, 2000, 0.0);
    canopy_result r;
    ck_assert_int_eq(canopy_solve(s, 0.3, &r), CANOPY_SUCCESS);
    double r0 = 3.3 * cos(asin(-0.5));
    ck_assert_close(r.pressure, 0.3 / (M_PI * r0 * r0), 1e-12, 0.0);
    ck_assert(r.residual_norm > 1.0);
    free_solver(s);
}
END_TEST

static Suite *march_suite(void)
{
    Suite *s = suite_create("march");
    TCase *tc = tcase_create("march");
    tcase_set_timeout(tc, 30);
    tcase_add_test(tc, march_error_in_p_should_fall_at_first_order_as_M_grows);
    tcase_add_test(tc, march_with_the_paper_settings_should_give_p_within_two_percent_of_cvode);
    tcase_add_test(tc, march_should_fill_every_result_field_as_the_cvode_route_does);
    tcase_add_test(tc, march_should_start_each_load_of_a_sweep_from_the_previous_one);
    tcase_add_test(
        tc, march_profile_should_run_from_the_skirt_to_the_ring_with_both_sides_of_each_interface);
    tcase_add_test(tc,
                   march_without_a_hole_should_meet_conditions_49_and_report_the_isotropy_defect);
    tcase_add_test(
        tc, march_without_a_hole_should_accept_its_first_guess_since_conditions_49_do_not_fix_p);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return run_suite(march_suite());
}
