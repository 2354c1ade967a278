/*
 * Physics tests of the paper's Section 4 extensions on full solves: the
 * orthotropic Hookean canopy (37)-(39), the neo-Hookean canopy (40)-(43) and
 * the non-uniform pressure p(s) = p0 f(s/S) of (44). The checks are exact
 * identities (the constitutive laws and the zone test on solved profiles,
 * axial equilibrium), reductions to the basic model (equal moduli, constant
 * pressure tables, small strain) and scaling laws, not stored numbers.
 */
#include "canopy_impl.h"
#include "check_util.h"

#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *PARABOLIC[][2] = {PAPER_PARABOLIC, {NULL, NULL}};
/* The invariances checked here are exact; at rtol 1e-10 each solve is
   accurate to about 1e-9, well below the 1e-7 of the comparisons (at the
   default 1e-8 single shooting is accurate to about 1e-7, see
   docs/performance.md). */
static const char *ELLIPTIC[][2] = {PAPER_ELLIPTIC, {"solver.rtol", "1e-10"}, {NULL, NULL}};
static const char *ORTHOTROPIC[][2] = {{"material.Es_h", "2"},
                                       {"material.Etheta_h", "1"},
                                       {"material.nu_s", "0.5"},
                                       {"material.nu_theta", "0.5"},
                                       {NULL, NULL}};

/* A scene from base pairs with extra pairs on top. */
static canopy_scene *scene_with(const char *base[][2], const char *extra[][2])
{
    canopy_scene *sc = scene_of(base);
    for (int i = 0; extra && extra[i][0]; i++)
        set(sc, extra[i][0], extra[i][1]);
    return sc;
}

/* A solve at load P; the solver is returned for profiles (free it). */
static canopy_solver *solved(canopy_scene *sc, double P, canopy_result *r)
{
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_msg(s != NULL, "%s", canopy_scene_errmsg(sc));
    int st = canopy_solve(s, P, r);
    ck_assert_msg(st == CANOPY_SUCCESS, "P = %g: %s", P, canopy_solver_errmsg(s));
    return s;
}

static canopy_result solve_scene(const char *base[][2], const char *extra[][2], double P)
{
    canopy_scene *sc = scene_with(base, extra);
    canopy_result r;
    canopy_solver_free(solved(sc, P, &r));
    canopy_scene_free(sc);
    return r;
}

/* Same shape: skirt stretch, zones, maxima (the load and pressure may differ). */
static void check_same_shape(const canopy_result *a, const canopy_result *b, double tol)
{
    ck_assert_close(a->lambda_theta0, b->lambda_theta0, tol, 0);
    ck_assert_int_eq(a->nzones, b->nzones);
    for (int i = 0; i < a->nzones; i++) {
        ck_assert_close(a->zones[i][0], b->zones[i][0], 0, 10 * tol);
        ck_assert_close(a->zones[i][1], b->zones[i][1], 0, 10 * tol);
    }
    ck_assert_close(a->max_Ns, b->max_Ns, tol, 0);
    ck_assert_close(a->max_Ntheta, b->max_Ntheta, tol, 0);
    ck_assert_close(a->max_lambda_s, b->max_lambda_s, tol, 0);
    ck_assert_close(a->max_lambda_theta, b->max_lambda_theta, tol, 0);
    ck_assert_close(a->top_height, b->top_height, tol, 0);
}

/* Axial equilibrium of the part below s, with the pressure force integrated
   over the deformed profile (trapezoid rule):
   2 pi F sin(phb) = P - 2 pi p0 int_0^s f(s/S) rb (-d rb) . */
static double worst_axial_equilibrium(const canopy_profile *pr, double P, double p0,
                                      const pressure *f)
{
    double I = 0.0, worst = 0.0, S = pr->s[pr->count - 1];
    for (size_t i = 0; i < pr->count; i++) {
        if (i > 0) {
            double g0 = pressure_shape(f, pr->s[i - 1] / S) * pr->rbar[i - 1];
            double g1 = pressure_shape(f, pr->s[i] / S) * pr->rbar[i];
            I += M_PI * p0 * (g0 + g1) * (pr->rbar[i - 1] - pr->rbar[i]);
        }
        double lhs = 2.0 * M_PI * pr->r[i] * pr->Ns[i] * sin(pr->phibar[i]);
        worst = fmax(worst, fabs(lhs - (P - I)) / P);
    }
    return worst;
}

static const pressure UNIFORM = {.dist = PRES_UNIFORM};

/* ---- orthotropic -------------------------------------------------------------- */

START_TEST(a_partial_set_of_orthotropic_moduli_should_name_the_missing_key)
{
    const char *names[4] = {"Es_h", "Etheta_h", "nu_s", "nu_theta"};
    for (int miss = 0; miss < 4; miss++) {
        canopy_scene *sc = scene_with(ELLIPTIC, NULL);
        for (int i = 0; i < 4; i++) {
            char key[32];
            snprintf(key, sizeof key, "material.%s", names[i]);
            if (i != miss) set(sc, key, i < 2 ? "1.5" : "0.3");
        }
        ck_assert_int_eq(canopy_scene_validate(sc), CANOPY_EINVAL);
        char want[64];
        snprintf(want, sizeof want, "[material] %s is missing", names[miss]);
        ck_assert_msg(strstr(canopy_scene_errmsg(sc), want) != NULL, "'%s' lacks '%s'",
                      canopy_scene_errmsg(sc), want);
        ck_assert_ptr_null(canopy_solver_alloc(sc));
        canopy_scene_free(sc);
    }
}
END_TEST

/* Equal moduli and ratios fill the same material record as Eh and nu, so the
   solve runs the identical arithmetic: the results are equal bit for bit. */
START_TEST(orthotropic_canopy_with_equal_moduli_should_solve_exactly_like_the_isotropic_one)
{
    const char *iso[][2] = {{"material.Eh", "1.3"}, {"material.nu", "0.4"}, {NULL, NULL}};
    const char *orth[][2] = {{"material.Es_h", "1.3"},
                             {"material.Etheta_h", "1.3"},
                             {"material.nu_s", "0.4"},
                             {"material.nu_theta", "0.4"},
                             {NULL, NULL}};
    canopy_result a = solve_scene(ELLIPTIC, iso, 0.3), b = solve_scene(ELLIPTIC, orth, 0.3);
    ck_assert_double_eq(a.pressure, b.pressure);
    ck_assert_double_eq(a.reaction, b.reaction);
    check_same_shape(&a, &b, 0.0);
    ck_assert_int_ge(a.nzones, 1);
}
END_TEST

/* Figure 14: the solved orthotropic profile obeys (37) in taut zones and
   (39) in wrinkle zones, the zone of every point is the sign of
   N_theta_taut - N_cr evaluated with (38), and axial equilibrium holds. */
START_TEST(orthotropic_elliptic_canopy_should_obey_eqs_37_to_39_along_the_meridian)
{
    const double Es = 2, Et = 1, nus = 0.5, nut = 0.5, w = 1 - nus * nut, P = 0.3;
    canopy_scene *sc = scene_with(ELLIPTIC, ORTHOTROPIC);
    canopy_result r;
    canopy_solver *s = solved(sc, P, &r);
    ck_assert_int_ge(r.nzones, 1);
    ck_assert_close(r.reaction / P, 0.0, 0, 1e-7);
    canopy_profile *pr = canopy_solver_profile(s, 600);
    ck_assert_ptr_nonnull(pr);
    int seen[2] = {0, 0};
    for (size_t i = 0; i < pr->count; i++) {
        double Ns = pr->Ns[i], ls = pr->lambda_s[i], lt = pr->lambda_theta[i];
        double margin = Et * (lt - 1) + nut * Et / Es * Ns; /* - N_cr, N_cr = 0 */
        if (pr->wrinkled[i]) {
            ck_assert_close(Es * (ls - 1.0), Ns, 0, 1e-12); /* (39) */
            ck_assert_double_eq(pr->Ntheta[i], 0.0);
            ck_assert_double_le(margin, 1e-9);
        } else {
            ck_assert_close(Es / w * (ls + nus * lt - 1 - nus), Ns, 0, 1e-12);            /* (37) */
            ck_assert_close(Et / w * (lt + nut * ls - 1 - nut), pr->Ntheta[i], 0, 1e-12); /* (38) */
            ck_assert_double_ge(margin, -1e-9);
        }
        seen[pr->wrinkled[i]]++;
    }
    ck_assert_int_gt(seen[0], 50);
    ck_assert_int_gt(seen[1], 50);
    ck_assert_double_lt(worst_axial_equilibrium(pr, P, r.pressure, &UNIFORM), 1e-6);
    canopy_profile_free(pr);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

/* The paper's reading of Figure 14: the stiffer meridian stretches less
   everywhere, while N_s changes little away from the hole. */
START_TEST(meridional_stiffening_should_reduce_lambda_s_but_barely_change_Ns_mid_meridian)
{
    const double P = 0.3;
    canopy_scene *a = scene_with(ELLIPTIC, NULL), *b = scene_with(ELLIPTIC, ORTHOTROPIC);
    canopy_result ra, rb;
    canopy_solver *sa = solved(a, P, &ra), *sb = solved(b, P, &rb);
    canopy_profile *pa = canopy_solver_profile(sa, 200), *pb = canopy_solver_profile(sb, 200);
    ck_assert_ptr_nonnull(pa);
    ck_assert_ptr_nonnull(pb);
    ck_assert_double_lt(rb.max_lambda_s, ra.max_lambda_s);
    /* the uniform grid points (interfaces differ between the two) */
    for (size_t i = 0, j = 0; i < pa->count && j < pb->count;) {
        if (pa->s[i] < pb->s[j]) {
            i++;
            continue;
        }
        if (pb->s[j] < pa->s[i]) {
            j++;
            continue;
        }
        double chi = pa->s[i] / ra.meridian_length;
        ck_assert_double_lt(pb->lambda_s[j] - 1.0, pa->lambda_s[i] - 1.0);
        if (chi > 0.2 && chi < 0.6) ck_assert_close(pb->Ns[j], pa->Ns[i], 0.2, 0);
        i++, j++;
    }
    canopy_profile_free(pa);
    canopy_profile_free(pb);
    canopy_solver_free(sa);
    canopy_solver_free(sb);
    canopy_scene_free(a);
    canopy_scene_free(b);
}
END_TEST

/* ---- neo-Hookean ---------------------------------------------------------------- */

static void check_neo_hookean_solve(double P, const char *Ncr)
{
    const char *nh[][2] = {{"material.model", "neo-hooke"}, {"material.N_cr", Ncr}, {NULL, NULL}};
    const double c2 = 2.0 / 6.0, ncr = atof(Ncr);
    canopy_scene *sc = scene_with(PARABOLIC, nh);
    canopy_result r;
    canopy_solver *s = solved(sc, P, &r);
    ck_assert_close(r.reaction / P, 0.0, 0, 1e-7);
    canopy_profile *pr = canopy_solver_profile(s, 400);
    ck_assert_ptr_nonnull(pr);
    for (size_t i = 0; i < pr->count; i++) {
        double Ns = pr->Ns[i], ls = pr->lambda_s[i], lt = pr->lambda_theta[i];
        double Nt42 = c2 * (lt - 1.0 / (ls * ls * lt * lt * lt));
        if (pr->wrinkled[i]) {
            ck_assert_double_eq(pr->Ntheta[i], ncr);
            if (ncr == 0.0) ck_assert_close(c2 * (ls - 1.0 / (ls * ls)), Ns, 0, 1e-13); /* (43) */
        } else {
            ck_assert_close(c2 * (ls - 1.0 / (ls * ls * ls * lt * lt)), Ns, 0, 1e-13); /* (41) */
            ck_assert_close(Nt42, pr->Ntheta[i], 0, 1e-13);                            /* (42) */
        }
    }
    ck_assert_double_lt(worst_axial_equilibrium(pr, P, r.pressure, &UNIFORM), 1e-6);
    canopy_profile_free(pr);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}

START_TEST(neo_hookean_parabolic_canopy_should_converge_for_ideal_and_nearly_ideal_membranes)
{
    check_neo_hookean_solve(0.3, "0");
    check_neo_hookean_solve(1.0, "0");
    check_neo_hookean_solve(0.3, "-0.01");
    check_neo_hookean_solve(1.0, "-0.01");
}
END_TEST

/* At small load the neo-Hookean canopy with C h = 1/6 behaves like the
   Hookean one with E h = 6 C h = 1, nu = 0.5: the relative difference in p
   and lambda_theta0 - 1 shrinks with the strain. */
START_TEST(neo_hookean_canopy_should_approach_the_hookean_one_at_small_load)
{
    const char *nh[][2] = {{"material.model", "neo-hooke"}, {NULL, NULL}};
    const double loads[] = {0.2, 0.1, 0.05};
    double prev_p = INFINITY, prev_l = INFINITY;
    for (size_t k = 0; k < sizeof loads / sizeof loads[0]; k++) {
        canopy_result a = solve_scene(PARABOLIC, nh, loads[k]);
        canopy_result b = solve_scene(PARABOLIC, NULL, loads[k]);
        double strain = b.lambda_theta0 - 1.0;
        double dp = fabs(a.pressure / b.pressure - 1.0);
        double dl = fabs((a.lambda_theta0 - 1.0) / strain - 1.0);
        ck_assert_msg(dp < prev_p && dl < prev_l, "P = %g: differences %.3g, %.3g do not shrink",
                      loads[k], dp, dl);
        ck_assert_msg(dp < 2.0 * strain && dl < 10.0 * strain,
                      "P = %g: differences %.3g, %.3g not of the order of the strain %.3g",
                      loads[k], dp, dl, strain);
        prev_p = dp, prev_l = dl;
    }
}
END_TEST

/* ---- non-uniform pressure ----------------------------------------------------------- */

static void write_table(const char *path, const double *x, const double *f, size_t n)
{
    FILE *fp = fopen(path, "w");
    ck_assert_ptr_nonnull(fp);
    fprintf(fp, "# chi f\n");
    for (size_t i = 0; i < n; i++)
        fprintf(fp, "%.17g %.17g\n", x[i], f[i]);
    fclose(fp);
}

static const double ILL_X[] = {0, 0.1, 0.25, 0.5, 0.75, 0.9, 1};
static const double ILL_F[] = {0.55, 0.8, 1.05, 1.2, 1.0, 0.7, 0.45};

static canopy_result solve_table(const char *base[][2], const double *x, const double *f, size_t n,
                                 double P)
{
    char path[64];
    snprintf(path, sizeof path, "/tmp/check_extensions_%ld.dat", (long)getpid());
    write_table(path, x, f, n);
    const char *tb[][2] = {
        {"pressure.distribution", "table"}, {"pressure.table", path}, {NULL, NULL}};
    canopy_result r = solve_scene(base, tb, P);
    remove(path);
    return r;
}

START_TEST(a_constant_pressure_table_should_reproduce_uniform_pressure)
{
    const double x[] = {0, 0.3, 1}, one[] = {1, 1, 1}, two[] = {2, 2, 2}, P = 0.3;
    canopy_result u = solve_scene(ELLIPTIC, NULL, P);
    canopy_result a = solve_table(ELLIPTIC, x, one, 3, P);
    canopy_result b = solve_table(ELLIPTIC, x, two, 3, P);
    ck_assert_close(a.pressure, u.pressure, 1e-7, 0);
    check_same_shape(&a, &u, 1e-7);
    ck_assert_close(b.pressure, 0.5 * u.pressure, 1e-7, 0);
    check_same_shape(&b, &u, 1e-7);
}
END_TEST

/* Figure 13 with the illustrative table: the solve converges, the ring
   reaction vanishes and the pressure-weighted axial equilibrium holds. */
START_TEST(non_uniform_elliptic_canopy_should_converge_and_balance_the_load)
{
    const double P = 0.3;
    const char *src = getenv("CANOPY_SOURCE_DIR");
    char path[1024];
    snprintf(path, sizeof path, "%s/examples/data/pressure_illustrative.dat", src ? src : "..");
    const char *tb[][2] = {
        {"pressure.distribution", "table"}, {"pressure.table", path}, {NULL, NULL}};
    canopy_scene *sc = scene_with(ELLIPTIC, tb);
    canopy_result r;
    canopy_solver *s = solved(sc, P, &r);
    ck_assert_close(r.reaction / P, 0.0, 0, 1e-7);
    canopy_profile *pr = canopy_solver_profile(s, 4000);
    ck_assert_ptr_nonnull(pr);
    /* f through the library's PCHIP (tested on its own in check_pressure) */
    pressure f;
    char err[ERRMSG_LEN];
    ck_assert_int_eq(pressure_init(&f, sc, err), CANOPY_SUCCESS);
    ck_assert_double_lt(worst_axial_equilibrium(pr, P, r.pressure, &f), 1e-6);
    /* and it is not the uniform balance */
    ck_assert_double_gt(worst_axial_equilibrium(pr, P, r.pressure, &UNIFORM), 1e-3);
    pressure_free(&f);
    canopy_profile_free(pr);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

/* Scaling f by a constant scales p0 inversely and leaves the shape alone. */
START_TEST(a_scaled_pressure_table_should_scale_p0_inversely_and_keep_the_shape)
{
    double f3[7];
    for (int i = 0; i < 7; i++)
        f3[i] = 3.0 * ILL_F[i];
    canopy_result a = solve_table(ELLIPTIC, ILL_X, ILL_F, 7, 0.3);
    canopy_result b = solve_table(ELLIPTIC, ILL_X, f3, 7, 0.3);
    ck_assert_close(3.0 * b.pressure, a.pressure, 1e-7, 0);
    check_same_shape(&b, &a, 1e-7);
}
END_TEST

static Suite *extensions_suite(void)
{
    Suite *s = suite_create("extensions");
    TCase *o = tcase_create("orthotropic");
    tcase_set_timeout(o, 60);
    tcase_add_test(o, a_partial_set_of_orthotropic_moduli_should_name_the_missing_key);
    tcase_add_test(
        o, orthotropic_canopy_with_equal_moduli_should_solve_exactly_like_the_isotropic_one);
    tcase_add_test(o, orthotropic_elliptic_canopy_should_obey_eqs_37_to_39_along_the_meridian);
    tcase_add_test(o,
                   meridional_stiffening_should_reduce_lambda_s_but_barely_change_Ns_mid_meridian);
    suite_add_tcase(s, o);
    TCase *n = tcase_create("neo-hooke");
    tcase_set_timeout(n, 60);
    tcase_add_test(
        n, neo_hookean_parabolic_canopy_should_converge_for_ideal_and_nearly_ideal_membranes);
    tcase_add_test(n, neo_hookean_canopy_should_approach_the_hookean_one_at_small_load);
    suite_add_tcase(s, n);
    TCase *p = tcase_create("non-uniform pressure");
    tcase_set_timeout(p, 60);
    tcase_add_test(p, a_constant_pressure_table_should_reproduce_uniform_pressure);
    tcase_add_test(p, non_uniform_elliptic_canopy_should_converge_and_balance_the_load);
    tcase_add_test(p, a_scaled_pressure_table_should_scale_p0_inversely_and_keep_the_shape);
    suite_add_tcase(s, p);
    return s;
}

int main(void)
{
    return run_suite(extensions_suite());
}
