/*
 * The flat canopy against Taylor's limit (formulation.md section 8), the
 * ring-down shooting against the default route on the flat family, the
 * continuation in a scene parameter (canopy_sweep_param) and the shortest
 * wrinkle zone reported.
 *
 * Taylor's shape is solved by tests/taylor.h, a small RK4 + bisection
 * shooting of its own that shares nothing with the library. The flat canopy
 * (radius 1, vent 0.1, L = 2, ideal membrane, P = 1) tends to it as E h grows
 * at fixed load, with differences of order P / E h: each decade of E h cuts
 * them about tenfold.
 */
#include "canopy.h"
#include "check_util.h"
#include "taylor.h"

#include <check.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *flat_scene[][2] = {
    {"shape.type", "flat"}, {"shape.radius", "1"},  {"shape.vent", "0.1"},
    {"cords.length", "2"},  {"material.Eh", "100"}, {"material.nu", "0.5"},
    {"material.N_cr", "0"}, {"load.P", "1"},        {NULL, NULL}};

static taylor_shape flat_taylor(int steps)
{
    taylor_shape t = {.P = 1.0, .L = 2.0, .R = 1.0, .r_vent = 0.1, .steps = steps};
    ck_assert_int_eq(taylor_solve(&t), 0);
    return t;
}

/* ---- the reference itself -------------------------------------------------------- */

START_TEST(taylor_shape_should_meet_its_end_conditions_and_be_resolved)
{
    taylor_shape t = flat_taylor(0), h = flat_taylor(TAYLOR_STEPS / 2);
    ck_assert_double_lt(fabs(t.phibar_end), 1e-12);
    /* the first integral at phibar = pi/2: 2 pi F = P - pi p (rbar0^2 - max_rbar^2) */
    double rmax = sqrt(t.rbar0 * t.rbar0 + (2.0 * M_PI * t.F - t.P) / (M_PI * t.p));
    ck_assert_close(t.max_rbar, rmax, 1e-12, 0.0);
    /* RK4 on half the steps: 16 times the error, still below 1e-11 */
    ck_assert_close(h.beta, t.beta, 1e-11, 0.0);
    ck_assert_close(h.p, t.p, 1e-11, 0.0);
    ck_assert_close(h.top_height, t.top_height, 1e-11, 0.0);
    ck_assert_close(h.max_rbar, t.max_rbar, 1e-11, 0.0);
    /* a flat disk never stretches in hoop in the limit: rbar <= r everywhere */
    ck_assert_double_lt(t.max_rbar, t.R - t.s_max_rbar);
}
END_TEST

/* ---- the flat canopy tends to it --------------------------------------------------- */

START_TEST(flat_canopy_should_approach_taylor_limit_tenfold_per_decade)
{
    taylor_shape t = flat_taylor(0);
    canopy_scene *sc = scene_of(flat_scene);
    enum { N = 5 };
    const double Eh[N] = {10, 100, 1000, 10000, 100000};
    canopy_result r[N];
    int status[N];
    ck_assert_msg(canopy_sweep_param(sc, "material.Eh", Eh, N, r, status, NULL, NULL) ==
                      CANOPY_SUCCESS,
                  "%s", canopy_scene_errmsg(sc));
    double d[N][3];
    printf(
        "# Eh  max_rbar - Taylor  top_height - Taylor  p - Taylor  (Taylor: %.12g %.12g %.12g)\n",
        t.max_rbar, t.top_height, t.p);
    for (int i = 0; i < N; i++) {
        d[i][0] = r[i].max_rbar - t.max_rbar;
        d[i][1] = r[i].top_height - t.top_height;
        d[i][2] = r[i].pressure - t.p;
        printf("%g %.3e %.3e %.3e\n", Eh[i], d[i][0], d[i][1], d[i][2]);
    }
    fflush(stdout);
    for (int q = 0; q < 3; q++) {
        for (int i = 0; i < N; i++)
            ck_assert_msg(fabs(d[i][q]) < 1.0 / Eh[i], "quantity %d at Eh = %g: %.3g", q, Eh[i],
                          d[i][q]);
        for (int i = 0; i + 1 < N; i++) {
            /* the ratio tends to 10: 6 to 8 over the first decades, 9 to 11 at the last */
            double ratio = fabs(d[i][q] / d[i + 1][q]), lo = i + 2 < N ? 5.0 : 9.0;
            ck_assert_msg(ratio > lo && ratio < 11.0, "quantity %d, Eh = %g -> %g: ratio %.3g", q,
                          Eh[i], Eh[i + 1], ratio);
        }
    }
    /* at Eh = 1e4: max rbar within 3e-5, p and the top height within 1e-4 */
    ck_assert_double_lt(fabs(d[3][0]), 3e-5);
    ck_assert_double_lt(fabs(d[3][1]), 1e-4);
    ck_assert_double_lt(fabs(d[3][2]), 1e-4);
    canopy_scene_free(sc);
}
END_TEST

/* ---- ring-down shooting against the default route ---------------------------------- */

static canopy_scene *example_scene(const char *name)
{
    const char *src = getenv("CANOPY_SOURCE_DIR");
    char path[1024];
    snprintf(path, sizeof path, "%s/examples/scenes/%s.ini", src ? src : ".", name);
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_ptr_nonnull(sc);
    ck_assert_msg(canopy_scene_load(sc, path) == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    return sc;
}

START_TEST(ring_down_should_agree_with_the_default_route_on_the_flat_family)
{
    static const char *names[] = {"flat", "cone", "extended_skirt"};
    static const char *stiff[] = {"100", "1000"};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 2; j++) {
            canopy_scene *sc = example_scene(names[i]);
            set(sc, "material.Eh", stiff[j]);
            canopy_result a = solve_once(sc, 1.0);
            set(sc, "solver.direction", "ring");
            canopy_result b = solve_once(sc, 1.0);
            double worst = 0.0;
#define AGREE(field)                                                                               \
    do {                                                                                           \
        ck_assert_close(b.field, a.field, 1e-8, 1e-10);                                            \
        worst = fmax(worst, fabs(b.field - a.field) / fabs(a.field));                              \
    } while (0)
            AGREE(pressure);
            AGREE(lambda_theta0);
            AGREE(top_height);
            AGREE(max_rbar);
            AGREE(max_Ns);
#undef AGREE
            ck_assert_int_eq(b.nzones, a.nzones);
            for (int k = 0; k < a.nzones; k++) {
                ck_assert_close(b.zones[k][0], a.zones[k][0], 0.0, 1e-8);
                ck_assert_close(b.zones[k][1], a.zones[k][1], 0.0, 1e-8);
            }
            printf("%s Eh = %s: ring-down vs default, largest relative difference %.2e\n", names[i],
                   stiff[j], worst);
            canopy_scene_free(sc);
        }
}
END_TEST

/* ---- continuation in a scene parameter ------------------------------------------ */

typedef struct {
    size_t calls;
    double last;
} progress_log;

static int log_progress(size_t i, size_t n, double value, int status, const canopy_result *res,
                        const char *message, void *user)
{
    progress_log *l = user;
    (void)n, (void)res;
    ck_assert_uint_eq(i, l->calls);
    if (status == CANOPY_SUCCESS) ck_assert_str_eq(message, "");
    l->calls++;
    l->last = value;
    return 0;
}

/* A cold solve at load P of sc with key set to value. */
static canopy_result cold_at_value(const canopy_scene *sc, const char *key, double value, double P)
{
    char v[32];
    snprintf(v, sizeof v, "%.17g", value);
    canopy_scene *c = canopy_scene_clone(sc);
    set(c, key, v);
    canopy_result r = solve_once(c, P);
    canopy_scene_free(c);
    return r;
}

START_TEST(parameter_sweep_should_match_cold_solves_at_each_value)
{
    canopy_scene *sc = scene_of(flat_scene);
    set(sc, "material.Eh", "1000");
    enum { N = 6 };
    const double L[N] = {1.0, 1.4, 1.8, 2.6, 3.8, 5.0};
    canopy_result r[N];
    int status[N];
    progress_log log = {0, 0.0};
    ck_assert_int_eq(canopy_sweep_param(sc, "cords.length", L, N, r, status, log_progress, &log),
                     CANOPY_SUCCESS);
    ck_assert_uint_eq(log.calls, N);
    ck_assert_double_eq(log.last, L[N - 1]);
    for (int i = 0; i < N; i++) {
        canopy_result cold = cold_at_value(sc, "cords.length", L[i], 1.0);
        ck_assert_int_eq(status[i], CANOPY_SUCCESS);
        ck_assert_double_eq(r[i].load, 1.0);
        ck_assert_close(r[i].pressure, cold.pressure, 1e-7, 0.0);
        ck_assert_close(r[i].lambda_theta0, cold.lambda_theta0, 1e-7, 0.0);
        ck_assert_close(r[i].max_rbar, cold.max_rbar, 1e-7, 0.0);
    }
    /* the inflated radius grows with the cord length */
    for (int i = 0; i + 1 < N; i++)
        ck_assert_double_lt(r[i].max_rbar, r[i + 1].max_rbar);
    canopy_scene_free(sc);
}
END_TEST

/* From the third value on, the guess is the secant through the last two
   roots, taken by full Newton steps whose last is accepted by its estimate
   (solver.c, transplant): the results must still be those of cold solves. */
START_TEST(parameter_sweep_by_secant_should_match_cold_solves)
{
    static const char *parabolic[][2] = {PAPER_PARABOLIC, {NULL, NULL}};
    canopy_scene *sc = scene_of(parabolic);
    set(sc, "load.P", "0.4");
    enum { N = 9 };
    double nu[N];
    canopy_result r[N];
    int status[N], by_secant = 0;
    for (int i = 0; i < N; i++)
        nu[i] = 0.3 + 0.025 * i;
    ck_assert_int_eq(canopy_sweep_param(sc, "material.nu", nu, N, r, status, NULL, NULL),
                     CANOPY_SUCCESS);
    for (int i = 0; i < N; i++) {
        canopy_result cold = cold_at_value(sc, "material.nu", nu[i], 0.4);
        ck_assert_int_eq(status[i], CANOPY_SUCCESS);
        by_secant += i >= 2 && r[i].shots <= 3; /* a cold start takes more than 10 */
        ck_assert_close(r[i].pressure, cold.pressure, 1e-7, 0.0);
        ck_assert_close(r[i].lambda_theta0, cold.lambda_theta0, 1e-7, 0.0);
        ck_assert_close(r[i].max_Ns, cold.max_Ns, 1e-7, 0.0);
        ck_assert_close(r[i].top_height, cold.top_height, 1e-7, 0.0);
        ck_assert_int_eq(r[i].nzones, cold.nzones);
        for (int z = 0; z < cold.nzones; z++)
            for (int e = 0; e < 2; e++)
                ck_assert_close(r[i].zones[z][e], cold.zones[z][e], 0.0, 1e-7);
    }
    ck_assert_int_gt(by_secant, 0);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(parameter_sweep_should_reject_a_key_that_takes_no_number)
{
    canopy_scene *sc = scene_of(flat_scene);
    const double v[2] = {1.0, 2.0};
    int status[3];
    ck_assert_int_eq(canopy_sweep_param(sc, "shape.type", v, 2, NULL, status, NULL, NULL),
                     CANOPY_EINVAL);
    ck_assert_int_eq(status[0], CANOPY_EINVAL);
    ck_assert_int_eq(status[1], CANOPY_EINVAL);
    ck_assert_ptr_nonnull(strstr(canopy_scene_errmsg(sc), "shape.type"));
    /* a value out of range fails that value only */
    const double Ls[3] = {2.0, -1.0, 2.5};
    ck_assert_int_eq(canopy_sweep_param(sc, "cords.length", Ls, 3, NULL, status, NULL, NULL),
                     CANOPY_EINVAL);
    ck_assert_int_eq(status[0], CANOPY_SUCCESS);
    ck_assert_int_eq(status[1], CANOPY_EINVAL);
    ck_assert_int_eq(status[2], CANOPY_SUCCESS);
    canopy_scene_free(sc);
}
END_TEST

/* ---- max rbar and the shortest zone -------------------------------------------------- */

START_TEST(max_rbar_should_be_the_profile_maximum)
{
    canopy_scene *sc = scene_of(flat_scene);
    canopy_solver *s = canopy_solver_alloc(sc);
    canopy_result r;
    ck_assert_int_eq(canopy_solve(s, 1.0, &r), CANOPY_SUCCESS);
    canopy_profile *p = canopy_solver_profile(s, 20001);
    ck_assert_ptr_nonnull(p);
    double m = -1.0, sm = 0.0;
    for (size_t i = 0; i < p->count; i++)
        if (p->rbar[i] > m) m = p->rbar[i], sm = p->s[i];
    /* parabolic refinement of 501 points against 20001 plain ones */
    ck_assert_close(r.max_rbar, m, 1e-9, 0.0);
    ck_assert_close(r.s_max_rbar, sm, 0.0, 2e-4);
    ck_assert_double_ge(r.max_rbar, m);
    canopy_profile_free(p);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(no_zone_should_be_shorter_than_1e_9_of_the_meridian)
{
    static const char *stiff[] = {"10000", "30000", "100000", "300000"};
    for (int j = 0; j < 4; j++) {
        canopy_scene *sc = scene_of(flat_scene);
        set(sc, "material.Eh", stiff[j]);
        canopy_solver *s = canopy_solver_alloc(sc);
        canopy_result r;
        ck_assert_int_eq(canopy_solve(s, 1.0, &r), CANOPY_SUCCESS);
        double S = r.meridian_length, min = CANOPY_ZONE_MIN_FRACTION * S;
        ck_assert_int_eq(r.nzones, 1); /* the skirt zone; the vent stays taut */
        for (int k = 0; k < r.nzones; k++) {
            ck_assert_double_ge(r.zones[k][1] - r.zones[k][0], min);
            if (k > 0) ck_assert_double_ge(r.zones[k][0] - r.zones[k - 1][1], min);
        }
        canopy_profile *p = canopy_solver_profile(s, 500);
        ck_assert_ptr_nonnull(p);
        int runs = 0;
        for (size_t i = 0; i < p->count;) {
            size_t k = i;
            while (k < p->count && p->wrinkled[k] == p->wrinkled[i])
                k++;
            if (p->wrinkled[i]) {
                runs++;
                ck_assert_double_ge(p->s[k - 1] - p->s[i], min);
            }
            i = k;
        }
        ck_assert_int_eq(runs, r.nzones);
        canopy_profile_free(p);
        canopy_solver_free(s);
        canopy_scene_free(sc);
    }
}
END_TEST

static Suite *taylor_suite(void)
{
    Suite *s = suite_create("taylor");
    TCase *tc = tcase_create("taylor");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, taylor_shape_should_meet_its_end_conditions_and_be_resolved);
    tcase_add_test(tc, flat_canopy_should_approach_taylor_limit_tenfold_per_decade);
    tcase_add_test(tc, ring_down_should_agree_with_the_default_route_on_the_flat_family);
    tcase_add_test(tc, parameter_sweep_should_match_cold_solves_at_each_value);
    tcase_add_test(tc, parameter_sweep_by_secant_should_match_cold_solves);
    tcase_add_test(tc, parameter_sweep_should_reject_a_key_that_takes_no_number);
    tcase_add_test(tc, max_rbar_should_be_the_profile_maximum);
    tcase_add_test(tc, no_zone_should_be_shorter_than_1e_9_of_the_meridian);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return run_suite(taylor_suite());
}
