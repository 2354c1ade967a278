/*
 * Physics tests of the core solver: the exact identities of formulation.md
 * section 4 on solved profiles, the boundary conditions at C and E,
 * convergence as the tolerance tightens, agreement of skirt-up and ring-down
 * shooting, the small-load limit, and the wrinkling thresholds the paper and
 * the formulation notes report.
 */
#include "canopy.h"
#include "check_util.h"

#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *PARABOLIC[][2] = {PAPER_PARABOLIC, {NULL, NULL}};
static const char *ELLIPTIC[][2] = {PAPER_ELLIPTIC, {NULL, NULL}};

static canopy_solver *solver_of(canopy_scene *sc)
{
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_msg(s != NULL, "%s", canopy_scene_errmsg(sc));
    return s;
}

static void solve(canopy_solver *s, double P, canopy_result *r)
{
    int st = canopy_solve(s, P, r);
    ck_assert_msg(st == CANOPY_SUCCESS, "P = %g: %s", P, canopy_solver_errmsg(s));
}

/* Solves one scene at one load, cold. */
static canopy_result solve_scene(const char *base[][2], double P, const char *key,
                                 const char *value)
{
    canopy_scene *sc = scene_of(base);
    if (key) set(sc, key, value);
    canopy_result r = solve_once(sc, P);
    canopy_scene_free(sc);
    return r;
}

/* Identity 1: with uniform pressure and a hole, axial equilibrium of the part
   below s gives 2 pi F sin(phb) = P - pi p (rb0^2 - rb^2) at every point. */
static void check_identity_1(const char *base[][2], double P)
{
    canopy_scene *sc = scene_of(base);
    canopy_solver *s = solver_of(sc);
    canopy_result r;
    solve(s, P, &r);
    canopy_profile *pr = canopy_solver_profile(s, 500);
    ck_assert_ptr_nonnull(pr);
    ck_assert_uint_ge(pr->count, 500);
    double rb0 = pr->rbar[0], worst = 0.0;
    for (size_t i = 0; i < pr->count; i++) {
        double F = pr->r[i] * pr->Ns[i];
        double lhs = 2.0 * M_PI * F * sin(pr->phibar[i]);
        double rhs = P - M_PI * r.pressure * (rb0 * rb0 - pr->rbar[i] * pr->rbar[i]);
        worst = fmax(worst, fabs(lhs - rhs) / P);
    }
    ck_assert_msg(worst < 1e-6, "identity 1 violated by %.3g P", worst);
    canopy_profile_free(pr);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}

START_TEST(axial_equilibrium_should_hold_at_every_point_of_the_parabolic_canopy)
{
    check_identity_1(PARABOLIC, 0.1);
    check_identity_1(PARABOLIC, 0.4);
    check_identity_1(PARABOLIC, 2.5);
}
END_TEST

START_TEST(axial_equilibrium_should_hold_at_every_point_of_the_elliptic_canopy)
{
    check_identity_1(ELLIPTIC, 0.1);
    check_identity_1(ELLIPTIC, 0.3);
}
END_TEST

/* Identity 2: in an ideal wrinkle zone N_theta = 0, so F is constant and
   sin(phb) - p rb^2 / (2F) is constant (a natural-shape curve). */
START_TEST(ideal_wrinkle_zones_should_be_natural_shape_curves)
{
    const double loads[] = {0.1, 0.4, 1.0, 1.8};
    for (size_t k = 0; k < sizeof loads / sizeof loads[0]; k++) {
        canopy_scene *sc = scene_of(PARABOLIC);
        canopy_solver *s = solver_of(sc);
        canopy_result r;
        solve(s, loads[k], &r);
        ck_assert_int_ge(r.nzones, 1);
        canopy_profile *pr = canopy_solver_profile(s, 800);
        ck_assert_ptr_nonnull(pr);
        int first = 1, rows = 0;
        double F0 = 0, c0 = 0;
        for (size_t i = 0; i < pr->count; i++) {
            if (!pr->wrinkled[i]) continue;
            double F = pr->r[i] * pr->Ns[i];
            double c = sin(pr->phibar[i]) - r.pressure * pr->rbar[i] * pr->rbar[i] / (2.0 * F);
            ck_assert_double_eq(pr->Ntheta[i], 0.0);
            if (first) F0 = F, c0 = c, first = 0;
            ck_assert_close(F, F0, 1e-7, 1e-12);
            /* c is a small difference of O(1) terms: absolute tolerance */
            ck_assert_close(c, c0, 0, 1e-7);
            rows++;
        }
        ck_assert_int_gt(rows, 10);
        canopy_profile_free(pr);
        canopy_solver_free(s);
        canopy_scene_free(sc);
    }
}
END_TEST

/* Boundary conditions: at C the cords are tangent, (17)-(21); at E the ring
   holds the membrane, (22), and the reaction vanishes, (24). */
START_TEST(boundary_conditions_should_hold_at_the_skirt_and_the_ring)
{
    const double P = 0.7, L = 4.0, r0 = 2.0, rE = 0.2;
    canopy_scene *sc = scene_of(PARABOLIC);
    canopy_solver *s = solver_of(sc);
    canopy_result r;
    solve(s, P, &r);
    canopy_profile *pr = canopy_solver_profile(s, 500);
    ck_assert_ptr_nonnull(pr);
    size_t e = pr->count - 1;
    double beta = asin(pr->rbar[0] / L);
    double T = P / (M_PI * L * sin(2.0 * beta));                      /* (20) */
    ck_assert_close(pr->rbar[0], r0 * r.lambda_theta0, 1e-14, 0);     /* (3) */
    ck_assert_close(pr->phibar[0], beta + M_PI / 2.0, 1e-14, 0);      /* (17) */
    ck_assert_close(pr->Ns[0] * pr->r[0] / pr->rbar[0], T, 1e-12, 0); /* (1), (21) */
    ck_assert_close(pr->s[0], 0.0, 0, 0);
    ck_assert_close(pr->s[e], r.meridian_length, 1e-15, 0);
    /* the solver rounds its scaled inputs to 2^-44 relative (solver.c,
       quantize); r(Z) = a Z^2 + b Z + c = 0.2 cancels terms of size 7.6 */
    ck_assert_close(pr->r[e], rE, 40 * 0x1p-44 * 7.6 / 0.2, 0);
    ck_assert_close(pr->lambda_theta[e], 1.0, 0, 1e-6); /* (22) */
    ck_assert_close(r.reaction / P, 0.0, 0, 1e-7);      /* (24) */
    ck_assert_close(pr->zbar[0], 0.0, 0, 0);
    ck_assert_close(pr->zbar[e], r.top_height, 1e-12, 0);
    canopy_profile_free(pr);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

/* Convergence: as solver.rtol tightens the errors in p and lambda_theta0
   against a solve at rtol = 1e-12 fall, and the default is within 1e-6. */
START_TEST(pressure_and_skirt_stretch_should_converge_as_rtol_tightens)
{
    const char *tols[] = {"1e-5", "1e-7", "1e-9"};
    canopy_result ref = solve_scene(PARABOLIC, 0.4, "solver.rtol", "1e-12");
    canopy_result def = solve_scene(PARABOLIC, 0.4, NULL, NULL);
    double prev_p = INFINITY, prev_l = INFINITY;
    for (int k = 0; k < 3; k++) {
        canopy_result r = solve_scene(PARABOLIC, 0.4, "solver.rtol", tols[k]);
        double ep = fabs(r.pressure / ref.pressure - 1.0);
        double el = fabs(r.lambda_theta0 / ref.lambda_theta0 - 1.0);
        ck_assert_msg(ep < 0.5 * prev_p || ep < 1e-10, "p error %.3g at rtol %s", ep, tols[k]);
        ck_assert_msg(el < 0.5 * prev_l || el < 1e-10, "lt0 error %.3g at rtol %s", el, tols[k]);
        prev_p = ep, prev_l = el;
    }
    ck_assert_close(def.pressure, ref.pressure, 1e-6, 0);
    ck_assert_close(def.lambda_theta0, ref.lambda_theta0, 1e-6, 0);
}
END_TEST

/* Cold solves of parabolic_hole at load P at each of the n tolerances tols
   (rtol, atol) against one at ref_rtol, ref_atol: p and lambda_theta0 (and,
   with max_ns, max N_s) within factor rtol. */
static void check_within_rtol(double P, const char *ref_rtol, const char *ref_atol,
                              const char *tols[][2], int n, double factor, int max_ns)
{
    canopy_scene *sc = scene_of(PARABOLIC);
    set(sc, "solver.rtol", ref_rtol);
    set(sc, "solver.atol", ref_atol);
    canopy_result ref = solve_once(sc, P);
    for (int k = 0; k < n; k++) {
        set(sc, "solver.rtol", tols[k][0]);
        set(sc, "solver.atol", tols[k][1]);
        canopy_result r = solve_once(sc, P);
        double bound = factor * atof(tols[k][0]);
        double ep = fabs(r.pressure / ref.pressure - 1.0);
        double el = fabs(r.lambda_theta0 / ref.lambda_theta0 - 1.0);
        double en = max_ns ? fabs(r.max_Ns / ref.max_Ns - 1.0) : 0.0;
        ck_assert_msg(ep <= bound && el <= bound && en <= bound,
                      "P = %g, rtol %s: errors of p %.3g, lambda_theta0 %.3g, max N_s %.3g", P,
                      tols[k][0], ep, el, en);
    }
    canopy_scene_free(sc);
}

/* Tolerance proportionality of the two unknowns on parabolic_hole: within
   rtol (atol = rtol / 100) of the values at rtol 1e-12, cold, at small,
   medium and large loads. The pressure of the shooting alone was 1.1 rtol
   off at P = 0.4 and rtol 1e-8; from the axial balance (results.c) it is
   within a quarter of that. */
START_TEST(pressure_and_skirt_stretch_should_be_within_rtol)
{
    const double loads[] = {0.1, 0.4, 1.0};
    const char *tols[][2] = {{"1e-6", "1e-8"}, {"1e-8", "1e-10"}};
    for (int i = 0; i < 3; i++)
        check_within_rtol(loads[i], "1e-12", "1e-14", tols, 2, 1.0, 0);
}
END_TEST

/* Loose tolerances: every load that solves at the default rtol solves at
   rtol 1e-3 and 1e-4 too (atol = rtol / 100), within 100 rtol of it (the
   bound of the a-posteriori check). At P = 0.1 the cold root at 1e-8 could
   not be solved again at rtol 1e-3. */
START_TEST(loose_tolerances_should_solve_within_100_rtol_of_the_default)
{
    const double loads[] = {0.1, 0.4, 1.0};
    const char *tols[][2] = {{"1e-3", "1e-5"}, {"1e-4", "1e-6"}};
    for (int i = 0; i < 3; i++) {
        canopy_result ref = solve_scene(PARABOLIC, loads[i], NULL, NULL);
        for (int k = 0; k < 2; k++) {
            canopy_scene *sc = scene_of(PARABOLIC);
            set(sc, "solver.rtol", tols[k][0]);
            set(sc, "solver.atol", tols[k][1]);
            canopy_result r = solve_once(sc, loads[i]);
            canopy_scene_free(sc);
            double bound = 100.0 * atof(tols[k][0]);
            ck_assert_msg(fabs(r.pressure / ref.pressure - 1.0) <= bound,
                          "P = %g, rtol %s: p %.10g against %.10g", loads[i], tols[k][0],
                          r.pressure, ref.pressure);
            ck_assert_msg(fabs(r.lambda_theta0 / ref.lambda_theta0 - 1.0) <= bound,
                          "P = %g, rtol %s: lambda_theta0 %.10g against %.10g", loads[i],
                          tols[k][0], r.lambda_theta0, ref.lambda_theta0);
        }
    }
}
END_TEST

/* Tolerance proportionality at loose tolerances, the results along the
   meridian included: p, lambda_theta0 and max N_s of cold solves within
   10 rtol of those at rtol 1e-11 (issue #13, goal 4). A cold start at
   rtol > 1e-8 solves at 1e-8 and then again at rtol; that second solve
   once took the last evaluation at 1e-8 for one at rtol, so the results
   came from the 1e-8 root integrated at rtol, whose end conditions it
   misses (single shooting amplifies the integration error by the
   conditioning): max N_s at P = 0.3 was 290 rtol off at rtol 1e-4. At
   P = 0.3 and 1 single shooting is well conditioned and the cold start
   solves at rtol directly; at P = 0.1 (slope 1e5 to 2e5) it goes on at
   1e-8 (continuation.c: cold_at). */
START_TEST(loose_tolerances_should_keep_results_within_10_rtol)
{
    const double loads[] = {0.1, 0.3, 1.0};
    const char *tols[][2] = {{"1e-3", "1e-5"}, {"1e-4", "1e-6"}, {"1e-5", "1e-7"}};
    for (int i = 0; i < 3; i++)
        check_within_rtol(loads[i], "1e-11", "1e-13", tols, 3, 10.0, 1);
}
END_TEST

/* Two independent routes: shooting from the skirt up and from the ring down
   (unknowns F_E, p) solve different discretised problems; they agree to the
   tolerance. */
/* The maxima of a result (located by CVODE's root finding on their
   derivatives, meridian.h SEG_EXTREMA, not read off output points) against
   the maxima over a profile of 400001 points of the same solution, whose
   grid error is below 1e-10: at P = 0.3 the maxima of N_s (s = 3.6) and of
   rbar lie inside the meridian, at P = 2.5 those of the stretches do. On 501
   output points refined by parabolas max N_s was 3e-9 off at P = 0.3. */
START_TEST(result_maxima_should_match_those_of_a_dense_profile)
{
    const double loads[] = {0.3, 2.5};
    for (int k = 0; k < 2; k++) {
        canopy_scene *sc = scene_of(PARABOLIC);
        set(sc, "solver.rtol", "1e-11");
        canopy_solver *s = solver_of(sc);
        canopy_result r;
        solve(s, loads[k], &r);
        canopy_profile *pr = canopy_solver_profile(s, 400001);
        ck_assert_ptr_nonnull(pr);
        double m[5] = {-1.0, -1.0, -1.0, -1.0, -1.0};
        for (size_t i = 0; i < pr->count; i++) {
            m[0] = fmax(m[0], pr->Ns[i]), m[1] = fmax(m[1], pr->Ntheta[i]);
            m[4] = fmax(m[4], pr->rbar[i]);
            if (pr->wrinkled[i]) continue;
            m[2] = fmax(m[2], pr->lambda_s[i]), m[3] = fmax(m[3], pr->lambda_theta[i]);
        }
        ck_assert_close(r.max_Ns, m[0], 1e-10, 0);
        ck_assert_close(r.max_Ntheta, m[1], 1e-10, 0);
        ck_assert_close(r.max_lambda_s, m[2], 1e-10, 0);
        ck_assert_close(r.max_lambda_theta, m[3], 1e-10, 0);
        ck_assert_close(r.max_rbar, m[4], 1e-10, 0);
        canopy_profile_free(pr);
        canopy_solver_free(s);
        canopy_scene_free(sc);
    }
}
END_TEST

START_TEST(skirt_up_and_ring_down_shooting_should_agree)
{
    const double loads[] = {0.2, 0.4, 1.2, 2.5};
    for (size_t k = 0; k < sizeof loads / sizeof loads[0]; k++) {
        canopy_result up = solve_scene(PARABOLIC, loads[k], NULL, NULL);
        canopy_result dn = solve_scene(PARABOLIC, loads[k], "solver.direction", "ring");
        ck_assert_close(dn.pressure, up.pressure, 1e-6, 0);
        ck_assert_close(dn.lambda_theta0, up.lambda_theta0, 1e-6, 0);
        ck_assert_close(dn.max_Ns, up.max_Ns, 1e-4, 0);
        ck_assert_int_eq(dn.nzones, up.nzones);
        for (int i = 0; i < up.nzones; i++) {
            ck_assert_close(dn.zones[i][0], up.zones[i][0], 0, 1e-5);
            ck_assert_close(dn.zones[i][1], up.zones[i][1], 0, 1e-5);
        }
    }
    canopy_result up = solve_scene(ELLIPTIC, 0.3, NULL, NULL);
    canopy_result dn = solve_scene(ELLIPTIC, 0.3, "solver.direction", "ring");
    ck_assert_close(dn.pressure, up.pressure, 1e-6, 0);
    ck_assert_close(dn.lambda_theta0, up.lambda_theta0, 1e-6, 0);
}
END_TEST

/* Identity 4: as P -> 0 the stretches tend to 1 and
   p -> P / (pi (r0^2 - rE^2)); the deviation shrinks with the load. */
START_TEST(small_loads_should_approach_the_rigid_pressure_limit)
{
    const double loads[] = {1.0, 0.3, 0.1, 0.05};
    double prev = INFINITY;
    canopy_scene *sc = scene_of(PARABOLIC);
    canopy_solver *s = solver_of(sc);
    for (size_t k = 0; k < sizeof loads / sizeof loads[0]; k++) {
        canopy_result r;
        solve(s, loads[k], &r);
        double dev = fabs(r.pressure * M_PI * (4.0 - 0.04) / loads[k] - 1.0);
        ck_assert_msg(dev < prev, "deviation %.3g at P = %g does not shrink", dev, loads[k]);
        ck_assert_msg(fabs(r.lambda_theta0 - 1.0) < 0.2, "lambda_theta0 %g", r.lambda_theta0);
        prev = dev;
    }
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(ideal_parabolic_canopy_should_be_fully_taut_between_1_80_and_1_85)
{
    canopy_result a = solve_scene(PARABOLIC, 1.80, NULL, NULL);
    canopy_result b = solve_scene(PARABOLIC, 1.85, NULL, NULL);
    ck_assert_int_ge(a.nzones, 1);
    ck_assert_double_gt(a.wrinkle_fraction, 0.0);
    ck_assert_int_eq(b.nzones, 0);
    ck_assert_double_eq(b.wrinkle_fraction, 0.0);
    ck_assert_double_gt(b.min_wrinkle_margin, 0.0);
}
END_TEST

START_TEST(nearly_ideal_canopy_should_wrinkle_at_0_3_and_not_at_1_0)
{
    canopy_result a = solve_scene(PARABOLIC, 0.3, "material.N_cr", "-0.05");
    canopy_result b = solve_scene(PARABOLIC, 1.0, "material.N_cr", "-0.05");
    canopy_result ideal = solve_scene(PARABOLIC, 0.3, NULL, NULL);
    ck_assert_int_ge(a.nzones, 1);
    ck_assert_int_eq(b.nzones, 0);
    /* a membrane that carries some compression wrinkles less */
    ck_assert_double_lt(a.wrinkle_fraction, ideal.wrinkle_fraction);
}
END_TEST

/* Incremental loading reaches the same solutions as independent cold solves. */
START_TEST(a_sweep_should_agree_with_cold_solves)
{
    const double loads[] = {0.05, 0.3, 0.9, 1.7, 2.5};
    size_t n = sizeof loads / sizeof loads[0];
    canopy_result res[5];
    int status[5];
    canopy_scene *sc = scene_of(PARABOLIC);
    canopy_solver *s = solver_of(sc);
    ck_assert_int_eq(canopy_sweep(s, loads, n, res, status, NULL, NULL), CANOPY_SUCCESS);
    for (size_t k = 0; k < n; k++) {
        ck_assert_int_eq(status[k], CANOPY_SUCCESS);
        canopy_result c = solve_scene(PARABOLIC, loads[k], NULL, NULL);
        ck_assert_close(res[k].pressure, c.pressure, 1e-6, 0);
        ck_assert_close(res[k].lambda_theta0, c.lambda_theta0, 1e-6, 0);
        ck_assert_double_eq(res[k].load, loads[k]);
    }
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

/* The small-load start of a canopy with a hole (solver.c: the undeformed
   meridian with both boundary layers shot) against the continuation down
   from a load whose strains exceed its bound: on parabolic_hole with
   N_cr = -0.05, taut at small loads, the cold solve at P = 0.001 starts
   from the small-load limit (32 819 ODE steps; 243 085 by way of an anchor
   before), the sweep 0.004, 0.002, 0.001 reaches it by continuation. Two
   routes, the same root to the tolerance. */
START_TEST(small_load_start_should_agree_with_the_continuation_from_above)
{
    const double loads[] = {0.004, 0.002, 0.001};
    canopy_result res[3];
    int status[3];
    canopy_scene *sc = scene_of(PARABOLIC);
    set(sc, "material.N_cr", "-0.05");
    canopy_solver *s = solver_of(sc);
    ck_assert_int_eq(canopy_sweep(s, loads, 3, res, status, NULL, NULL), CANOPY_SUCCESS);
    canopy_result c = solve_scene(PARABOLIC, 0.001, "material.N_cr", "-0.05");
    ck_assert_close(res[2].pressure, c.pressure, 1e-7, 0);
    ck_assert_close(res[2].lambda_theta0, c.lambda_theta0, 1e-7, 0);
    ck_assert_close(res[2].max_Ns, c.max_Ns, 1e-6, 0);
    ck_assert_int_eq(c.nzones, 0);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

/* The two-sided start at a target beyond single shooting (continuation.c:
   the bracket's trajectory, the ring's layer shot down from E, Newton from
   the ring down) against the continuation down from loads single shooting
   resolves: the paper's canopy at P = 0.01, wrinkled from the skirt to
   s = 3.3 of 4.67, whose single shooting has a slope of 9e7 (22 400 ODE
   steps; 43 700 by way of an anchor at 4 P before). The sweep 0.04, 0.02,
   0.01 reaches it by continuation on a layout of its own. Two routes, the
   same root and the same wrinkle zone to the tolerance. */
START_TEST(two_sided_start_should_agree_with_the_continuation_from_above)
{
    const double loads[] = {0.04, 0.02, 0.01};
    canopy_result res[3];
    int status[3];
    canopy_scene *sc = scene_of(PARABOLIC);
    canopy_solver *s = solver_of(sc);
    ck_assert_int_eq(canopy_sweep(s, loads, 3, res, status, NULL, NULL), CANOPY_SUCCESS);
    canopy_result c = solve_scene(PARABOLIC, 0.01, NULL, NULL);
    ck_assert_close(res[2].pressure, c.pressure, 1e-7, 0);
    ck_assert_close(res[2].lambda_theta0, c.lambda_theta0, 1e-7, 0);
    ck_assert_close(res[2].max_Ns, c.max_Ns, 1e-6, 0);
    ck_assert_int_eq(c.nzones, 1);
    ck_assert_int_eq(res[2].nzones, 1);
    for (int j = 0; j < 2; j++)
        ck_assert_close(res[2].zones[0][j], c.zones[0][j], 1e-6, 1e-9);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

/* Relative difference, against the larger magnitude (at least floor). */
static double rdiff(double a, double b, double floor)
{
    return fabs(a - b) / fmax(fmax(fabs(a), fabs(b)), floor);
}

/* Where the predictor is close, a sweep accepts a Newton step without
   evaluating at its end and moves the samples of the evaluation before it
   to first order by their sensitivities (shooting.c, quick_newton). Its
   results and its profile of 501 points (the samples themselves) must be
   those of independent cold solves to the integration's error. At rtol
   1e-10 the step from the predictor (about 1e-7 at these spacings) is far
   larger than that error, so a quantity the move left out would show. */
static void check_sweep_against_cold(const char *base[][2], double P0, double P1, int n,
                                     int min_single)
{
    canopy_scene *sc = scene_of(base);
    set(sc, "solver.rtol", "1e-10");
    set(sc, "solver.atol", "1e-12");
    canopy_solver *s = solver_of(sc);
    int single = 0;
    double worst = 0.0, worst_profile = 0.0;
    for (int k = 0; k < n; k++) {
        const double P = P0 + (P1 - P0) * k / (n - 1);
        canopy_result w, c;
        solve(s, P, &w);
        if (k > 0 && w.shots == 1) single++; /* one evaluation, no check at its end */
        canopy_solver *cs = solver_of(sc);
        solve(cs, P, &c);
        const double S = c.meridian_length;
        const double d[] = {
            rdiff(w.pressure, c.pressure, 0.0),   rdiff(w.lambda_theta0, c.lambda_theta0, 0.0),
            rdiff(w.max_Ns, c.max_Ns, 0.0),       rdiff(w.max_Ntheta, c.max_Ntheta, 0.0),
            rdiff(w.top_height, c.top_height, S), rdiff(w.max_rbar, c.max_rbar, 0.0),
            fabs(w.reaction - c.reaction) / P};
        for (size_t i = 0; i < sizeof d / sizeof *d; i++)
            worst = fmax(worst, d[i]);
        ck_assert_int_eq(w.nzones, c.nzones);
        for (int z = 0; z < c.nzones; z++)
            for (int e = 0; e < 2; e++)
                worst = fmax(worst, fabs(w.zones[z][e] - c.zones[z][e]) / S);
        canopy_profile *pw = canopy_solver_profile(s, 501), *pc = canopy_solver_profile(cs, 501);
        ck_assert_ptr_nonnull(pw);
        ck_assert_ptr_nonnull(pc);
        ck_assert_uint_eq(pw->count, pc->count);
        for (size_t i = 0; i < pc->count; i++) {
            const double e[] = {
                fabs(pw->zbar[i] - pc->zbar[i]) / S, fabs(pw->rbar[i] - pc->rbar[i]) / S,
                fabs(pw->phibar[i] - pc->phibar[i]), rdiff(pw->Ns[i], pc->Ns[i], c.max_Ns)};
            for (size_t j = 0; j < sizeof e / sizeof *e; j++)
                worst_profile = fmax(worst_profile, e[j]);
        }
        canopy_profile_free(pw);
        canopy_profile_free(pc);
        canopy_solver_free(cs);
    }
    ck_assert_msg(single >= min_single, "only %d of %d loads took a single evaluation", single,
                  n - 1);
    ck_assert_msg(worst < 1e-8, "results differ from cold solves by %.3g", worst);
    ck_assert_msg(worst_profile < 1e-8, "profiles differ from cold ones by %.3g", worst_profile);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}

START_TEST(a_dense_sweep_should_agree_with_cold_solves_in_every_result)
{
    /* one segment, two wrinkle zones (parabolic) and a taut canopy
       (elliptic); a small load, where multiple shooting moves every
       segment's samples */
    check_sweep_against_cold(PARABOLIC, 0.4, 0.5, 21, 10);
    check_sweep_against_cold(ELLIPTIC, 0.4, 0.5, 21, 3);
    check_sweep_against_cold(PARABOLIC, 0.01, 0.0105, 6, 0);
}
END_TEST

/* Figure 3: for a trial pressure p~ with lambda_theta(E) = 1, (30) gives
   exactly R(p~) = P - pi p~ (r0^2 lambda_theta0(p~)^2 - rE^2) on the
   elliptic canopy (r0 and rE of ELLIPTIC). */
static double eq30_reaction(double P, double pt, double lt0)
{
    double r0 = 3.3 * sqrt(0.75), rE = 3.3 * sqrt(1.0 - 1.99 * 1.99 / 4.0);
    return P - M_PI * pt * (r0 * r0 * lt0 * lt0 - rE * rE);
}

/* canopy_reaction at the trial pressure pt converges and obeys eq. (30). */
static void reaction_obeys_eq30(canopy_solver *s, double P, double pt, double *lt, double *R)
{
    ck_assert_msg(canopy_reaction(s, P, pt, lt, R) == CANOPY_SUCCESS, "p~ = %.6g: %s", pt,
                  canopy_solver_errmsg(s));
    ck_assert_close(*R, eq30_reaction(P, pt, *lt), 0, 1e-6 * P);
}

/* R is nearly linear in p~, as (33) explains, and vanishes at the solved
   pressure. */
START_TEST(reaction_should_obey_eq_30_and_vanish_at_the_solved_pressure)
{
    const double P = 0.1;
    canopy_scene *sc = scene_of(ELLIPTIC);
    canopy_solver *s = solver_of(sc);
    canopy_result r;
    solve(s, P, &r);
    double lt[3], R[3], pt[3] = {0.8 * r.pressure, r.pressure, 1.2 * r.pressure};
    for (int k = 0; k < 3; k++)
        reaction_obeys_eq30(s, P, pt[k], &lt[k], &R[k]);
    ck_assert_close(R[1] / P, 0.0, 0, 1e-6);
    ck_assert_close(lt[1], r.lambda_theta0, 1e-7, 0);
    double slope1 = (R[1] - R[0]) / (pt[1] - pt[0]), slope2 = (R[2] - R[1]) / (pt[2] - pt[1]);
    ck_assert_close(slope1, slope2, 0.05, 0);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

/* Where the ring residual is sensitive to the integration (trial pressures
   about 1.6 times the solved one at P = 0.1, slope 1.5e5), Newton stalled
   on its noise above stall_ftol at some of them (those of Figure 3's scan
   among them) until a stalled solve was repeated at tighter tolerances:
   every point must converge and obey eq. (30). */
START_TEST(reaction_should_converge_where_the_ring_residual_is_sensitive)
{
    const double P = 0.1;
    canopy_scene *sc = scene_of(ELLIPTIC);
    canopy_solver *s = solver_of(sc);
    canopy_result r;
    solve(s, P, &r);
    /* the sixth of plots/paper.sh's 7 points from 0.8 to 1.8 (fig03), two
       more that stalled, then a scan */
    double f[14] = {0.8 + 5.0 / 6.0, 1.64205, 1.64727};
    for (int k = 3; k < 14; k++)
        f[k] = 1.62 + 0.005 * (k - 3);
    for (int k = 0; k < 14; k++) {
        double lt, R;
        reaction_obeys_eq30(s, P, f[k] * r.pressure, &lt, &R);
    }
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(invalid_solver_arguments_should_be_rejected_with_a_message)
{
    canopy_scene *sc = scene_of(PARABOLIC);
    canopy_solver *s = solver_of(sc);
    canopy_result r;
    double lt, R;
    ck_assert_int_eq(canopy_solve(s, -1.0, &r), CANOPY_EINVAL);
    ck_assert_ptr_nonnull(strstr(canopy_solver_errmsg(s), "load"));
    ck_assert_int_eq(canopy_solve(s, NAN, &r), CANOPY_EINVAL);
    ck_assert_int_eq(canopy_reaction(s, 0.1, -0.5, &lt, &R), CANOPY_EINVAL);
    ck_assert_ptr_null(canopy_solver_profile(s, 10)); /* nothing solved yet */
    solve(s, 0.4, &r);
    ck_assert_ptr_null(canopy_solver_profile(s, 1));
    ck_assert_ptr_nonnull(strstr(canopy_solver_errmsg(s), "2 points"));
    canopy_solver_free(s);
    canopy_solver_free(NULL);
    canopy_profile_free(NULL);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(status_codes_should_have_messages_and_words)
{
    for (int st = 0; st >= -7; st--) {
        ck_assert_str_ne(canopy_strerror(st), "unknown status");
        ck_assert_str_ne(canopy_status_word(st), "unknown");
    }
    ck_assert_str_eq(canopy_status_word(CANOPY_SUCCESS), "converged");
    ck_assert_str_eq(canopy_strerror(42), "unknown status");
}
END_TEST

static Suite *solver_suite(void)
{
    Suite *s = suite_create("solver");
    TCase *id = tcase_create("identities");
    tcase_set_timeout(id, 120);
    tcase_add_test(id, axial_equilibrium_should_hold_at_every_point_of_the_parabolic_canopy);
    tcase_add_test(id, axial_equilibrium_should_hold_at_every_point_of_the_elliptic_canopy);
    tcase_add_test(id, ideal_wrinkle_zones_should_be_natural_shape_curves);
    tcase_add_test(id, boundary_conditions_should_hold_at_the_skirt_and_the_ring);
    tcase_add_test(id, small_loads_should_approach_the_rigid_pressure_limit);
    tcase_add_test(id, reaction_should_obey_eq_30_and_vanish_at_the_solved_pressure);
    tcase_add_test(id, reaction_should_converge_where_the_ring_residual_is_sensitive);
    suite_add_tcase(s, id);
    TCase *num = tcase_create("numerics");
    tcase_set_timeout(num, 120);
    tcase_add_test(num, pressure_and_skirt_stretch_should_converge_as_rtol_tightens);
    tcase_add_test(num, pressure_and_skirt_stretch_should_be_within_rtol);
    tcase_add_test(num, loose_tolerances_should_solve_within_100_rtol_of_the_default);
    tcase_add_test(num, loose_tolerances_should_keep_results_within_10_rtol);
    tcase_add_test(num, skirt_up_and_ring_down_shooting_should_agree);
    tcase_add_test(num, result_maxima_should_match_those_of_a_dense_profile);
    tcase_add_test(num, a_sweep_should_agree_with_cold_solves);
    tcase_add_test(num, small_load_start_should_agree_with_the_continuation_from_above);
    tcase_add_test(num, two_sided_start_should_agree_with_the_continuation_from_above);
    tcase_add_test(num, a_dense_sweep_should_agree_with_cold_solves_in_every_result);
    suite_add_tcase(s, num);
    TCase *ph = tcase_create("wrinkling");
    tcase_set_timeout(ph, 120);
    tcase_add_test(ph, ideal_parabolic_canopy_should_be_fully_taut_between_1_80_and_1_85);
    tcase_add_test(ph, nearly_ideal_canopy_should_wrinkle_at_0_3_and_not_at_1_0);
    suite_add_tcase(s, ph);
    TCase *api = tcase_create("api");
    tcase_add_test(api, invalid_solver_arguments_should_be_rejected_with_a_message);
    tcase_add_test(api, status_codes_should_have_messages_and_words);
    suite_add_tcase(s, api);
    return s;
}

int main(void)
{
    return run_suite(solver_suite());
}
