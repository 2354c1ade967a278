/*
 * Numerical stability on the hard cases (issue #3): sweeps over three and a
 * half decades of load with the exact identities of formulation.md section 4
 * checked at every load, agreement of single and multiple shooting and
 * independence of the node count, loads just around each critical load, the
 * limit N_cr -> 0-, tangential contact of N_theta with N_cr, and the
 * critical loads themselves (canopy_critical, canopy_wrinkle_margin).
 */
#include "canopy.h"
#include "canopy_impl.h" /* the tangent the solver holds */
#include "check_util.h"

#include <check.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *PARABOLIC[][2] = {PAPER_PARABOLIC, {NULL, NULL}};
static const char *ELLIPTIC[][2] = {PAPER_ELLIPTIC, {NULL, NULL}};

/* The sweep of the hard cases: log-spaced over [SWEEP_FROM, SWEEP_TO]. */
#define SWEEP_FROM 0.001
#define SWEEP_TO 5.0
#define SWEEP_LOADS 25
/* Tolerances of the identities, relative to P (identity 1, reaction) or
   absolute (ring stretch, identity 2). The profile is a fresh integration
   from the converged start, so its lambda_theta(E) carries the ODE error
   amplified by the conditioning of shooting (formulation.md section 3:
   d lambda_theta(E) / d lambda_theta0 up to 2e4, times rtol = 1e-8 by
   default), not the Newton residual of the solve. */
#define TOL_AXIAL 1e-6
#define TOL_RING 2e-5
#define TOL_NATURAL 1e-7

static canopy_solver *solver_of(canopy_scene *sc)
{
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_msg(s != NULL, "%s", canopy_scene_errmsg(sc));
    return s;
}

/* A solver for base with up to two key = value overrides (NULL: none). */
static canopy_solver *make_solver(const char *base[][2], const char *k1, const char *v1,
                                  const char *k2, const char *v2)
{
    canopy_scene *sc = scene_of(base);
    if (k1) set(sc, k1, v1);
    if (k2) set(sc, k2, v2);
    canopy_solver *s = solver_of(sc);
    canopy_scene_free(sc);
    return s;
}

static void solve(canopy_solver *s, double P, canopy_result *r)
{
    int st = canopy_solve(s, P, r);
    ck_assert_msg(st == CANOPY_SUCCESS, "P = %.17g: %s", P, canopy_solver_errmsg(s));
}

static double zone_length(const canopy_result *r)
{
    double l = 0.0;
    for (int k = 0; k < r->nzones; k++)
        l += r->zones[k][1] - r->zones[k][0];
    return l;
}

/* Appends a printf-style line to a report of bounded size. */
static void note(char *buf, size_t cap, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void note(char *buf, size_t cap, const char *fmt, ...)
{
    size_t n = strlen(buf);
    if (n + 1 >= cap) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf + n, cap - n, fmt, ap);
    va_end(ap);
}

/* ---- sweeps with identities ------------------------------------------------------- */

/* Checks the identities of formulation.md section 4 on the solution the
   solver holds at load P; appends every violation to the report. */
static void check_identities(canopy_solver *s, const canopy_result *r, int ideal, char *rep,
                             size_t cap)
{
    const double P = r->load;
    canopy_profile *pr = canopy_solver_profile(s, 400);
    if (!pr) {
        note(rep, cap, "P=%.6g: no profile: %s\n", P, canopy_solver_errmsg(s));
        return;
    }
    /* identity 1: 2 pi F sin(phb) = P - pi p (rb0^2 - rb^2), F = r N_s */
    double rb0 = pr->rbar[0], worst = 0.0, s_worst = 0.0;
    for (size_t i = 0; i < pr->count; i++) {
        double F = pr->r[i] * pr->Ns[i];
        double lhs = 2.0 * M_PI * F * sin(pr->phibar[i]);
        double rhs = P - M_PI * r->pressure * (rb0 * rb0 - pr->rbar[i] * pr->rbar[i]);
        if (fabs(lhs - rhs) / P > worst) worst = fabs(lhs - rhs) / P, s_worst = pr->s[i];
    }
    if (!(worst < TOL_AXIAL))
        note(rep, cap, "P=%.6g: identity 1 violated by %.3g P at s=%.4g\n", P, worst, s_worst);
    /* ring: lambda_theta(E) = 1 and R / P = 0 */
    double ltE = pr->lambda_theta[pr->count - 1];
    if (!(fabs(ltE - 1.0) < TOL_RING))
        note(rep, cap, "P=%.6g: lambda_theta(E) - 1 = %.3g\n", P, ltE - 1.0);
    if (!(fabs(r->reaction / P) < TOL_AXIAL))
        note(rep, cap, "P=%.6g: R/P = %.3g\n", P, r->reaction / P);
    /* identity 2 on ideal zones: F constant, sin(phb) - p rb^2 / (2F) constant */
    if (ideal) {
        int first = 1;
        double F0 = 0.0, c0 = 0.0, dF = 0.0, dc = 0.0;
        for (size_t i = 0; i < pr->count; i++) {
            if (!pr->wrinkled[i]) {
                first = 1; /* each zone has its own constants */
                continue;
            }
            double F = pr->r[i] * pr->Ns[i];
            double c = sin(pr->phibar[i]) - r->pressure * pr->rbar[i] * pr->rbar[i] / (2.0 * F);
            if (first) F0 = F, c0 = c, first = 0;
            dF = fmax(dF, fabs(F - F0) / fabs(F0));
            dc = fmax(dc, fabs(c - c0));
        }
        if (!(dF < TOL_NATURAL && dc < TOL_NATURAL))
            note(rep, cap, "P=%.6g: identity 2: F varies by %.3g (rel), c by %.3g\n", P, dF, dc);
    }
    canopy_profile_free(pr);
}

/* The hard-case sweep on base (+ N_cr): every load converges with default
   settings and satisfies the identities. */
static void check_sweep(const char *base[][2], const char *ncr)
{
    canopy_solver *s = make_solver(base, "material.N_cr", ncr, NULL, NULL);
    int ideal = atof(ncr) == 0.0;
    char rep[4096] = "";
    int failed = 0;
    for (int i = 0; i < SWEEP_LOADS; i++) {
        double P = SWEEP_FROM * pow(SWEEP_TO / SWEEP_FROM, (double)i / (SWEEP_LOADS - 1));
        canopy_result r;
        int st = canopy_solve(s, P, &r);
        if (st != CANOPY_SUCCESS) {
            failed++;
            note(rep, sizeof rep, "P=%.6g failed: %s\n", P, canopy_solver_errmsg(s));
            continue;
        }
        check_identities(s, &r, ideal, rep, sizeof rep);
    }
    canopy_solver_free(s);
    ck_assert_msg(rep[0] == '\0', "N_cr = %s, %d of %d loads failed:\n%s", ncr, failed, SWEEP_LOADS,
                  rep);
}

START_TEST(ideal_parabolic_sweep_should_converge_and_satisfy_the_identities)
{
    check_sweep(PARABOLIC, "0");
}
END_TEST

START_TEST(parabolic_sweep_with_n_cr_minus_0_01_should_converge_and_satisfy_the_identities)
{
    check_sweep(PARABOLIC, "-0.01");
}
END_TEST

START_TEST(parabolic_sweep_with_n_cr_minus_0_05_should_converge_and_satisfy_the_identities)
{
    check_sweep(PARABOLIC, "-0.05");
}
END_TEST

START_TEST(elliptic_sweep_should_converge_and_satisfy_the_identities)
{
    check_sweep(ELLIPTIC, "0");
}
END_TEST

/* ---- methods and nodes ------------------------------------------------------------ */

START_TEST(single_and_multiple_shooting_should_agree)
{
    const double loads[] = {0.3, 1.0, 2.5};
    for (size_t k = 0; k < sizeof loads / sizeof loads[0]; k++) {
        canopy_solver *a = make_solver(PARABOLIC, "solver.method", "single", NULL, NULL);
        canopy_solver *b = make_solver(PARABOLIC, "solver.method", "multiple", NULL, NULL);
        canopy_result ra, rb;
        solve(a, loads[k], &ra);
        solve(b, loads[k], &rb);
        ck_assert_close(ra.pressure, rb.pressure, 1e-6, 0);
        ck_assert_close(ra.lambda_theta0, rb.lambda_theta0, 1e-6, 0);
        ck_assert_int_eq(ra.nzones, rb.nzones);
        canopy_solver_free(a);
        canopy_solver_free(b);
    }
}
END_TEST

START_TEST(doubling_the_nodes_should_not_change_the_solution)
{
    const double loads[] = {0.01, 0.3, 2.5};
    for (size_t k = 0; k < sizeof loads / sizeof loads[0]; k++) {
        canopy_solver *a =
            make_solver(PARABOLIC, "solver.method", "multiple", "solver.nodes", "60");
        canopy_solver *b =
            make_solver(PARABOLIC, "solver.method", "multiple", "solver.nodes", "120");
        canopy_result ra, rb;
        solve(a, loads[k], &ra);
        solve(b, loads[k], &rb);
        ck_assert_close(ra.pressure, rb.pressure, 1e-6, 0);
        ck_assert_close(ra.lambda_theta0, rb.lambda_theta0, 1e-6, 0);
        ck_assert_close(ra.wrinkle_fraction, rb.wrinkle_fraction, 1e-5, 1e-7);
        canopy_solver_free(a);
        canopy_solver_free(b);
    }
}
END_TEST

/* The exact tangent of multiple shooting, du/dP = -J^-1 dF/dP at the root
   (it drives the predictor of the continuation), against central
   differences of solutions at P (1 +- 1e-4); at rtol 1e-11 the differences
   are accurate to about 1e-7. */
START_TEST(the_multiple_shooting_tangent_should_match_central_differences)
{
    const double loads[] = {0.01, 0.3};
    for (size_t k = 0; k < sizeof loads / sizeof loads[0]; k++) {
        double P = loads[k], h = 1e-4 * P;
        canopy_result r[3];
        double t[2] = {0.0, 0.0};
        for (int j = 0; j < 3; j++) {
            canopy_solver *s =
                make_solver(PARABOLIC, "solver.method", "multiple", "solver.rtol", "1e-11");
            solve(s, P + (j - 1) * h, &r[j]);
            if (j == 1) ck_assert_int_eq(continuation_tangent(s, t), 0);
            canopy_solver_free(s);
        }
        ck_assert_close(t[0], (r[2].lambda_theta0 - r[0].lambda_theta0) / (2.0 * h), 1e-5, 0);
        ck_assert_close(t[1], (r[2].pressure - r[0].pressure) / (2.0 * h), 1e-5, 0);
    }
}
END_TEST

/* ---- critical loads ------------------------------------------------------------------ */

/* The single critical load of a scene in [from, to]. */
static canopy_critical_load one_critical(const char *base[][2], const char *ncr, double from,
                                         double to, int event)
{
    canopy_solver *s = make_solver(base, "material.N_cr", ncr, NULL, NULL);
    canopy_critical_load ev[4];
    size_t n = 0;
    int st = canopy_critical(s, from, to, ev, 4, &n);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_solver_errmsg(s));
    ck_assert_msg(n == 1, "N_cr = %s: %zu critical loads in [%g, %g]", ncr, n, from, to);
    ck_assert_int_eq(ev[0].event, event);
    canopy_solver_free(s);
    return ev[0];
}

/* The refined margin at load P, from a solver that already holds a nearby
   solution. */
static double margin_at(canopy_solver *s, double P, canopy_result *r)
{
    double g, sm;
    solve(s, P, r);
    ck_assert_int_eq(canopy_wrinkle_margin(s, &g, &sm), CANOPY_SUCCESS);
    return g;
}

START_TEST(the_ideal_parabolic_canopy_should_lose_its_last_zone_once_between_1_5_and_2_2)
{
    canopy_critical_load c = one_critical(PARABOLIC, "0", 1.5, 2.2, -1);
    ck_assert(c.load > 1.80 && c.load < 1.85); /* formulation.md section 6 */
    /* located to 1e-6: wrinkled just below, taut just above */
    canopy_solver *s = make_solver(PARABOLIC, NULL, NULL, NULL, NULL);
    canopy_result r;
    ck_assert(margin_at(s, c.load * (1.0 - 1e-6), &r) < 0.0);
    ck_assert(margin_at(s, c.load * (1.0 + 1e-6), &r) > 0.0);
    ck_assert_int_eq(r.nzones, 0);
    canopy_solver_free(s);
}
END_TEST

START_TEST(a_zone_should_be_born_inside_the_meridian_of_the_nearly_ideal_canopy)
{
    canopy_critical_load c = one_critical(PARABOLIC, "-0.01", 0.005, 0.02, +1);
    canopy_solver *s = make_solver(PARABOLIC, "material.N_cr", "-0.01", NULL, NULL);
    canopy_result r;
    double len;
    canopy_solve(s, 1.0, &r);
    len = r.meridian_length;
    ck_assert(c.s > 0.1 * len && c.s < 0.9 * len); /* an interior birth */
    ck_assert(margin_at(s, c.load * (1.0 - 1e-6), &r) > 0.0);
    ck_assert(margin_at(s, c.load * (1.0 + 1e-6), &r) < 0.0);
    canopy_solver_free(s);
}
END_TEST

/* The margin is smooth through zero: about linear in P near a critical load
   (equal slopes from both sides and at two scales). */
START_TEST(the_wrinkle_margin_should_vary_linearly_through_a_critical_load)
{
    canopy_critical_load c = one_critical(PARABOLIC, "0", 1.5, 2.2, -1);
    canopy_solver *s = make_solver(PARABOLIC, NULL, NULL, NULL, NULL);
    canopy_result r;
    const double d[] = {-1e-3, -1e-5, 1e-5, 1e-3};
    double slope[4];
    for (int i = 0; i < 4; i++)
        slope[i] = margin_at(s, c.load * (1.0 + d[i]), &r) / d[i];
    for (int i = 1; i < 4; i++)
        ck_assert_close(slope[i], slope[0], 2e-2, 0);
    canopy_solver_free(s);
}
END_TEST

/* Just below and above each critical load the solve converges and the zone
   shrinks to nothing like the square root of the distance (a quadratic
   minimum of the margin crossing zero linearly). The zone must also be
   reported wherever the margin is negative. */
static void check_near_critical(const char *ncr, double from, double to, int event)
{
    canopy_critical_load c = one_critical(PARABOLIC, ncr, from, to, event);
    canopy_solver *s = make_solver(PARABOLIC, "material.N_cr", ncr, NULL, NULL);
    const double off[] = {1e-3, 1e-5};
    double len[2];
    for (int i = 0; i < 2; i++) {
        for (int side = -1; side <= 1; side += 2) {
            canopy_result r;
            double P = c.load * (1.0 + side * off[i]), g = margin_at(s, P, &r);
            int wrinkled = (side > 0) == (event > 0);
            ck_assert_msg(wrinkled ? g < 0.0 : g > 0.0, "P = %.17g: margin %.3g", P, g);
            if (!wrinkled) {
                ck_assert_int_eq(r.nzones, 0);
                continue;
            }
            ck_assert_msg(r.nzones >= 1,
                          "N_cr = %s, P = Pc (1 %+g): margin %.3g < 0 but no wrinkle zone "
                          "reported",
                          ncr, side * off[i], g);
            len[i] = zone_length(&r);
        }
    }
    double ratio = len[0] / len[1]; /* offset ratio 100: sqrt gives 10 */
    ck_assert_msg(ratio > 5.0 && ratio < 20.0, "zone length %.3g at 1e-3, %.3g at 1e-5", len[0],
                  len[1]);
    canopy_solver_free(s);
}

START_TEST(zones_should_shrink_continuously_at_the_end_of_wrinkling)
{
    check_near_critical("0", 1.5, 2.2, -1);
}
END_TEST

START_TEST(zones_should_grow_continuously_from_an_interior_birth)
{
    check_near_critical("-0.01", 0.005, 0.02, +1);
}
END_TEST

/* Exactly at a critical load N_theta touches N_cr without crossing: no
   chattering, no failure, warm or cold. */
START_TEST(a_tangential_contact_should_neither_chatter_nor_fail)
{
    canopy_critical_load c = one_critical(PARABOLIC, "0", 1.5, 2.2, -1);
    const double d[] = {0.0, -1e-9, 1e-9, 0.0};
    canopy_solver *s = make_solver(PARABOLIC, NULL, NULL, NULL, NULL);
    for (int i = 0; i < 4; i++) {
        canopy_result r;
        double g = margin_at(s, c.load * (1.0 + d[i]), &r);
        ck_assert_msg(fabs(g) < 1e-8, "margin %.3g at Pc (1 %+g)", g, d[i]);
        ck_assert_int_le(r.nzones, 1);
    }
    canopy_solver_free(s);
    const char *methods[] = {"auto", "single", "multiple"};
    for (int m = 0; m < 3; m++) {
        canopy_solver *cold = make_solver(PARABOLIC, "solver.method", methods[m], NULL, NULL);
        canopy_result r;
        solve(cold, c.load, &r);
        ck_assert_int_le(r.nzones, 1);
        canopy_solver_free(cold);
    }
}
END_TEST

START_TEST(critical_should_reject_bad_ranges)
{
    canopy_solver *s = make_solver(PARABOLIC, NULL, NULL, NULL, NULL);
    canopy_critical_load ev[2];
    size_t n = 7;
    ck_assert_int_eq(canopy_critical(s, 2.0, 1.0, ev, 2, &n), CANOPY_EINVAL);
    ck_assert_uint_eq(n, 0);
    ck_assert(strstr(canopy_solver_errmsg(s), "P_from") != NULL);
    ck_assert_int_eq(canopy_critical(s, 0.0, 1.0, ev, 2, &n), CANOPY_EINVAL);
    ck_assert_int_eq(canopy_critical(s, 0.1, INFINITY, ev, 2, &n), CANOPY_EINVAL);
    ck_assert_int_eq(canopy_critical(s, 0.1, 1.0, NULL, 2, &n), CANOPY_EINVAL);
    double g, sm;
    ck_assert_int_eq(canopy_wrinkle_margin(s, &g, &sm), CANOPY_EINVAL);
    canopy_solver_free(s);
}
END_TEST

/* ---- N_cr -> 0- ------------------------------------------------------------------------ */

START_TEST(a_vanishing_critical_stress_should_tend_to_the_ideal_solution)
{
    const double loads[] = {0.1, 1.0};
    const char *ncr[] = {"-1e-3", "-1e-5", "-1e-7"};
    for (size_t k = 0; k < sizeof loads / sizeof loads[0]; k++) {
        canopy_result ideal, r;
        canopy_solver *s0 = make_solver(PARABOLIC, NULL, NULL, NULL, NULL);
        solve(s0, loads[k], &ideal);
        canopy_solver_free(s0);
        double prev[3] = {INFINITY, INFINITY, INFINITY};
        for (int j = 0; j < 3; j++) {
            canopy_solver *s = make_solver(PARABOLIC, "material.N_cr", ncr[j], NULL, NULL);
            solve(s, loads[k], &r);
            canopy_solver_free(s);
            const double diff[3] = {fabs(r.pressure / ideal.pressure - 1.0),
                                    fabs(r.lambda_theta0 / ideal.lambda_theta0 - 1.0),
                                    fabs(r.wrinkle_fraction - ideal.wrinkle_fraction)};
            for (int q = 0; q < 3; q++) {
                /* shrinking, down to the solver tolerance */
                ck_assert_msg(diff[q] < prev[q] || diff[q] < 1e-8,
                              "P = %g, N_cr = %s: difference %d is %.3g, was %.3g", loads[k],
                              ncr[j], q, diff[q], prev[q]);
                prev[q] = diff[q];
            }
        }
        ck_assert(prev[0] < 1e-6 && prev[1] < 1e-6 && prev[2] < 1e-5);
    }
}
END_TEST

static Suite *hard_suite(void)
{
    Suite *s = suite_create("hard");
    TCase *sw = tcase_create("sweeps");
    tcase_set_timeout(sw, 120);
    tcase_add_test(sw, ideal_parabolic_sweep_should_converge_and_satisfy_the_identities);
    tcase_add_test(sw,
                   parabolic_sweep_with_n_cr_minus_0_01_should_converge_and_satisfy_the_identities);
    tcase_add_test(sw,
                   parabolic_sweep_with_n_cr_minus_0_05_should_converge_and_satisfy_the_identities);
    tcase_add_test(sw, elliptic_sweep_should_converge_and_satisfy_the_identities);
    suite_add_tcase(s, sw);
    TCase *me = tcase_create("methods");
    tcase_set_timeout(me, 120);
    tcase_add_test(me, single_and_multiple_shooting_should_agree);
    tcase_add_test(me, doubling_the_nodes_should_not_change_the_solution);
    tcase_add_test(me, the_multiple_shooting_tangent_should_match_central_differences);
    tcase_add_test(me, a_vanishing_critical_stress_should_tend_to_the_ideal_solution);
    suite_add_tcase(s, me);
    TCase *cr = tcase_create("critical");
    tcase_set_timeout(cr, 120);
    tcase_add_test(cr,
                   the_ideal_parabolic_canopy_should_lose_its_last_zone_once_between_1_5_and_2_2);
    tcase_add_test(cr, a_zone_should_be_born_inside_the_meridian_of_the_nearly_ideal_canopy);
    tcase_add_test(cr, the_wrinkle_margin_should_vary_linearly_through_a_critical_load);
    tcase_add_test(cr, zones_should_shrink_continuously_at_the_end_of_wrinkling);
    tcase_add_test(cr, zones_should_grow_continuously_from_an_interior_birth);
    tcase_add_test(cr, a_tangential_contact_should_neither_chatter_nor_fail);
    tcase_add_test(cr, critical_should_reject_bad_ranges);
    suite_add_tcase(s, cr);
    return s;
}

int main(void)
{
    return run_suite(hard_suite());
}
