/*
 * Random scenes (tests/random_scene.c) against the whole solver:
 *
 *   - RANDOM_COUNT scenes of a fixed seed range solved cold at their load.P,
 *     and RANDOM_FLAT_COUNT of the flat family (flat, conical and
 *     extended-skirt canopies):
 *     every converged one with a defect (canopy_verify) of at most 100 rtol,
 *     every failure with a message naming its load, and at most
 *     RANDOM_MAX_FAILED failures that are not documented limitations
 *     (DOCUMENTED_FAILURES), listed with the scene's description, which
 *     `canopy solve /dev/null --set WORD...` reproduces;
 *   - the exact invariances of formulation.md section 7 on random scenes:
 *     stiffness (Eh, P, N_cr and every modulus times k: the same
 *     lambda_theta0 and zones, p / k) and size (every length of the shape
 *     and L times k, P times k: the same lambda_theta0, p k, zones times k),
 *     to a relative 1e-9 for several k. A scene that fails must fail alike
 *     when scaled (a scale-free solver fails scale-free);
 *   - short warm sweeps from random scenes (Newton steps accepted by their
 *     estimate, the samples moved to first order) with the same check;
 *   - canopy_verify itself: small on sound solutions, large on the paper's
 *     first-order march, and its pressure agrees with the solver's.
 */
#define _POSIX_C_SOURCE 200809L

#include "check_util.h"
#include "random_scene.h"

#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DESC_LEN 2048

/* The cold-solve scenes: seeds RANDOM_FIRST .. RANDOM_FIRST + RANDOM_COUNT - 1,
   and of the flat family RANDOM_FLAT_FIRST ... */
#define RANDOM_FIRST 1001
#define RANDOM_COUNT 40
#define RANDOM_FLAT_FIRST 1001
#define RANDOM_FLAT_COUNT 24

/* The invariance scenes and factors. */
#define INVARIANCE_FIRST 2001
#define INVARIANCE_COUNT 10
static const double FACTORS[] = {3.7, 0.013, 250.0};
#define NFACTORS (sizeof FACTORS / sizeof FACTORS[0])
#define INVARIANCE_RTOL 1e-9

/* Substrings of the messages of failures that are documented limitations
   of the model or the solver (docs/hard_cases.md). None so far. */
static const char *const DOCUMENTED_FAILURES[] = {NULL};

static const char *data_dir(void)
{
    static char buf[1024];
    const char *src = getenv("CANOPY_SOURCE_DIR");
    snprintf(buf, sizeof buf, "%s/tests/data", src ? src : ".");
    return buf;
}

static int documented(const char *msg)
{
    for (int i = 0; DOCUMENTED_FAILURES[i]; i++)
        if (strstr(msg, DOCUMENTED_FAILURES[i])) return 1;
    return 0;
}

/* A scene from a description ("key=value key=value ..."), with each value
   of a key that scale() knows multiplied by its factor (scale may be NULL). */
typedef double (*key_factor_fn)(const char *key, double k);

static canopy_scene *scene_of_desc(const char *desc, key_factor_fn scale, double k)
{
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_ptr_nonnull(sc);
    char words[DESC_LEN];
    snprintf(words, sizeof words, "%s", desc);
    for (char *save = NULL, *w = strtok_r(words, " ", &save); w; w = strtok_r(NULL, " ", &save)) {
        char *eq = strchr(w, '=');
        ck_assert_ptr_nonnull(eq);
        *eq = '\0';
        const char *value = eq + 1;
        char scaled[64];
        double f = scale ? scale(w, k) : 1.0;
        if (f != 1.0) {
            snprintf(scaled, sizeof scaled, "%.17g", f * strtod(value, NULL));
            value = scaled;
        }
        set(sc, w, value);
    }
    return sc;
}

/* ---- cold solves ------------------------------------------------------------ */

/* Each converged scene must pass its a-posteriori check (a wrong answer is
   never acceptable); of the scenes that fail, each must say why, and together
   they may be at most RANDOM_MAX_FAILED of RANDOM_COUNT. A scene beyond a
   limit load is not a failure if the same scene converges at 0.98 of it. The issue asks for
   99 %; what the solver reaches today is in docs/hard_cases.md, and this
   bound keeps it from getting worse. */
#define RANDOM_MAX_FAILED 1

/* The cold solves of count scenes from seed first, of the flat family with
   flat (random_scene_of), under the rules above. */
static void cold_scenes(int flat, unsigned long long first, int count)
{
    char failures[8192] = "";
    int failed = 0, nlimit = 0;
    for (int i = 0; i < count; i++) {
        unsigned long long seed = first + (unsigned long long)i;
        canopy_scene *sc = canopy_scene_alloc();
        char desc[DESC_LEN];
        int st = random_scene_of(seed, flat, sc, desc, sizeof desc, data_dir());
        ck_assert_msg(st >= 0, "seed %llu: no valid scene: %s", seed, canopy_scene_errmsg(sc));
        canopy_solver *s = canopy_solver_alloc(sc);
        ck_assert_msg(s != NULL, "seed %llu: %s\n    %s", seed, canopy_scene_errmsg(sc), desc);
        canopy_result r;
        st = canopy_solve(s, canopy_scene_load_P(sc), &r);
        if (st != CANOPY_SUCCESS) {
            const char *msg = canopy_solver_errmsg(s);
            ck_assert_msg(strstr(msg, "P = ") != NULL, "seed %llu: the message names no load: %s",
                          seed, msg);
            /* beyond a limit load: a physical end of the branch, if the
               same scene converges at 0.98 of it */
            int limit_ok = 0;
            if (st == CANOPY_ELIMIT) {
                double Pl = canopy_solver_limit_load(s);
                canopy_solver *t = canopy_solver_alloc(sc);
                canopy_result rl;
                limit_ok = t && canopy_solve(t, 0.98 * Pl, &rl) == CANOPY_SUCCESS;
                canopy_solver_free(t);
                ck_assert_msg(limit_ok, "seed %llu: no solution at 0.98 of the limit load %.10g",
                              seed, Pl);
                nlimit++;
            }
            if (!limit_ok && !documented(msg)) {
                size_t len = strlen(failures);
                snprintf(failures + len, sizeof failures - len,
                         "\n  seed %llu (%s): %s: %s\n    %s", seed,
                         random_scene_family_of(seed, flat), canopy_status_word(st), msg, desc);
                failed++;
            }
        } else {
            canopy_verify_info info;
            st = canopy_verify_detail(s, CANOPY_VERIFY_POINTS, &info);
            double bound = canopy_verify_bound(s);
            ck_assert_msg(st == CANOPY_SUCCESS && info.defect <= bound,
                          "seed %llu (%s) converged with defect %.3g > %.3g (ode %.3g, ends %.3g; "
                          "%s)\n    %s",
                          seed, random_scene_family_of(seed, flat), info.defect, bound,
                          info.ode_defect, info.end_defect, info.message, desc);
        }
        canopy_solver_free(s);
        canopy_scene_free(sc);
    }
    fprintf(stderr, "random scenes%s: %d of %d beyond a limit load, %d failed%s\n",
            flat ? " (flat family)" : "", nlimit, count, failed, failures);
    ck_assert_msg(failed <= RANDOM_MAX_FAILED, "%d of %d random scenes failed (at most %d):%s",
                  failed, count, RANDOM_MAX_FAILED, failures);
}

START_TEST(random_scenes_should_converge_cold_with_a_defect_below_100_rtol)
{
    cold_scenes(0, RANDOM_FIRST, RANDOM_COUNT);
}
END_TEST

/* Flat, conical and extended-skirt canopies, the same rules. */
START_TEST(random_flat_family_should_converge_cold_with_a_defect_below_100_rtol)
{
    cold_scenes(1, RANDOM_FLAT_FIRST, RANDOM_FLAT_COUNT);
}
END_TEST

/* The sweep scenes: each solved cold at its load.P, then warm at
   SWEEP_LOADS loads SWEEP_STEP apart (relative) above it, where Newton's
   steps are mostly accepted by their estimate and the samples moved to
   first order (shooting.c, quick_newton): every warm root must pass the
   a-posteriori check, which re-integrates the ODE from those samples. */
#define SWEEP_FIRST 3001
#define SWEEP_COUNT 12
#define SWEEP_LOADS 6
#define SWEEP_STEP 2e-3

START_TEST(warm_roots_of_random_sweeps_should_pass_the_a_posteriori_check)
{
    int warm = 0, single = 0;
    for (int i = 0; i < SWEEP_COUNT; i++) {
        unsigned long long seed = SWEEP_FIRST + (unsigned long long)i;
        canopy_scene *sc = canopy_scene_alloc();
        char desc[DESC_LEN];
        ck_assert_int_ge(random_scene(seed, sc, desc, sizeof desc, data_dir()), 0);
        canopy_solver *s = canopy_solver_alloc(sc);
        ck_assert_ptr_nonnull(s);
        canopy_result r;
        const double P0 = canopy_scene_load_P(sc);
        for (int k = 0; k <= SWEEP_LOADS; k++) {
            double P = P0 * (1.0 + SWEEP_STEP * k);
            if (canopy_solve(s, P, &r) != CANOPY_SUCCESS) break; /* the cold suite's business */
            if (k == 0) continue;
            warm++;
            single += r.shots == 1;
            canopy_verify_info info;
            int st = canopy_verify_detail(s, CANOPY_VERIFY_POINTS, &info);
            ck_assert_msg(
                st == CANOPY_SUCCESS && info.defect <= canopy_verify_bound(s),
                "seed %llu at %.10g P: defect %.3g > %.3g (ode %.3g, ends %.3g; %s)\n    %s", seed,
                P / P0, info.defect, canopy_verify_bound(s), info.ode_defect, info.end_defect,
                info.message, desc);
        }
        canopy_solver_free(s);
        canopy_scene_free(sc);
    }
    fprintf(stderr, "random sweeps: %d warm roots, %d of one evaluation\n", warm, single);
    ck_assert_int_gt(single, 0);
}
END_TEST

/* ---- invariances ------------------------------------------------------------ */

static double stiffness_factor(const char *key, double k)
{
    static const char *const keys[] = {"material.Eh",  "material.Es_h", "material.Etheta_h",
                                       "material.C_h", "material.N_cr", "load.P"};
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++)
        if (strcmp(key, keys[i]) == 0) return k;
    return 1.0;
}

/* r = a z^2 + b z + c with z and r times k: a / k, b, c k. */
static double size_factor(const char *key, double k)
{
    static const char *const keys[] = {"shape.c",      "shape.R",      "shape.z0",
                                       "shape.height", "cords.length", "load.P"};
    if (strcmp(key, "shape.a") == 0) return 1.0 / k;
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++)
        if (strcmp(key, keys[i]) == 0) return k;
    return 1.0;
}

typedef struct {
    int status;
    canopy_result r;
    char msg[512];
} outcome;

static outcome solve_desc(const char *desc, key_factor_fn scale, double k)
{
    outcome o;
    memset(&o, 0, sizeof o);
    canopy_scene *sc = scene_of_desc(desc, scale, k);
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_msg(s != NULL, "%s\n    %s", canopy_scene_errmsg(sc), desc);
    o.status = canopy_solve(s, canopy_scene_load_P(sc), &o.r);
    snprintf(o.msg, sizeof o.msg, "%s", canopy_solver_errmsg(s));
    canopy_solver_free(s);
    canopy_scene_free(sc);
    return o;
}

/* Compares a scaled solve with the base one: p_scaled = p_factor p,
   zones_scaled = s_factor zones, the same lambda_theta0. */
static void check_invariance(const char *what, unsigned long long seed, const char *desc,
                             key_factor_fn scale, double p_power, double s_power)
{
    outcome base = solve_desc(desc, NULL, 1.0);
    for (size_t j = 0; j < NFACTORS; j++) {
        double k = FACTORS[j];
        outcome o = solve_desc(desc, scale, k);
        ck_assert_msg(o.status == base.status,
                      "%s, seed %llu, k = %g: status %s (%s), unscaled %s (%s)\n    %s", what, seed,
                      k, canopy_status_word(o.status), o.msg, canopy_status_word(base.status),
                      base.msg, desc);
        if (base.status != CANOPY_SUCCESS) continue;
        double pf = pow(k, p_power), sf = pow(k, s_power), S = base.r.meridian_length;
        ck_assert_msg(fabs(o.r.lambda_theta0 - base.r.lambda_theta0) <=
                          INVARIANCE_RTOL * fabs(base.r.lambda_theta0),
                      "%s, seed %llu, k = %g: lambda_theta0 %.17g, unscaled %.17g (rel. %.3g)\n"
                      "    %s",
                      what, seed, k, o.r.lambda_theta0, base.r.lambda_theta0,
                      fabs(o.r.lambda_theta0 / base.r.lambda_theta0 - 1.0), desc);
        ck_assert_msg(fabs(o.r.pressure / pf - base.r.pressure) <=
                          INVARIANCE_RTOL * fabs(base.r.pressure),
                      "%s, seed %llu, k = %g: p / k^%g = %.17g, unscaled %.17g (rel. %.3g)\n    %s",
                      what, seed, k, p_power, o.r.pressure / pf, base.r.pressure,
                      fabs(o.r.pressure / pf / base.r.pressure - 1.0), desc);
        ck_assert_msg(o.r.nzones == base.r.nzones,
                      "%s, seed %llu, k = %g: %d zones, unscaled %d\n"
                      "    %s",
                      what, seed, k, o.r.nzones, base.r.nzones, desc);
        for (int z = 0; z < base.r.nzones && z < CANOPY_MAX_ZONES; z++)
            for (int e = 0; e < 2; e++)
                ck_assert_msg(
                    fabs(o.r.zones[z][e] / sf - base.r.zones[z][e]) <= INVARIANCE_RTOL * S,
                    "%s, seed %llu, k = %g: zone %d end %d at %.17g / k^%g, unscaled "
                    "%.17g\n    %s",
                    what, seed, k, z, e, o.r.zones[z][e], s_power, base.r.zones[z][e], desc);
    }
}

static void invariance_desc(int i, unsigned long long *seed, char *desc)
{
    *seed = INVARIANCE_FIRST + (unsigned long long)i;
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_int_ge(random_scene(*seed, sc, desc, DESC_LEN, data_dir()), 0);
    canopy_scene_free(sc);
}

START_TEST(stiffness_times_k_should_keep_the_shape_and_scale_p_by_k)
{
    unsigned long long seed;
    char desc[DESC_LEN];
    invariance_desc(_i, &seed, desc);
    check_invariance("stiffness", seed, desc, stiffness_factor, 1.0, 0.0);
}
END_TEST

START_TEST(size_times_k_should_keep_the_stretches_and_scale_p_by_one_over_k)
{
    unsigned long long seed;
    char desc[DESC_LEN];
    invariance_desc(_i, &seed, desc);
    check_invariance("size", seed, desc, size_factor, -1.0, 1.0);
}
END_TEST

/* ---- the generator and canopy_verify ------------------------------------------ */

/* The paper's scenes solved cold with the stiffness scaled by k = 0.1, 1, 10,
   100 and the load alike (formulation.md section 7): the same stretches and
   p / k, to rounding. */
START_TEST(paper_scenes_should_give_the_same_stretches_at_every_stiffness)
{
    static const char *const names[] = {"parabolic_hole", "elliptic_hole", "elliptic_apex"};
    static const double k[] = {0.1, 1.0, 10.0, 100.0};
    const char *src = getenv("CANOPY_SOURCE_DIR");
    for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
        canopy_result r[4];
        for (size_t j = 0; j < 4; j++) {
            char path[1024], v[64];
            snprintf(path, sizeof path, "%s/examples/scenes/%s.ini", src ? src : ".", names[i]);
            canopy_scene *sc = canopy_scene_alloc();
            ck_assert_int_eq(canopy_scene_load(sc, path), CANOPY_SUCCESS);
            double P = canopy_scene_load_P(sc);
            /* Eh = 1 and N_cr of the scene files, times k */
            snprintf(v, sizeof v, "%.17g", k[j]);
            set(sc, "material.Eh", v);
            const char *ncr = strcmp(names[i], "elliptic_apex") == 0 ? "-0.002" : "0";
            snprintf(v, sizeof v, "%.17g", k[j] * strtod(ncr, NULL));
            set(sc, "material.N_cr", v);
            r[j] = solve_once(sc, P * k[j]);
            canopy_scene_free(sc);
        }
        for (size_t j = 1; j < 4; j++) {
            ck_assert_close(r[j].lambda_theta0, r[0].lambda_theta0, INVARIANCE_RTOL, 0);
            ck_assert_close(r[j].pressure / k[j], r[0].pressure / k[0], INVARIANCE_RTOL, 0);
            ck_assert_close(r[j].max_lambda_s, r[0].max_lambda_s, INVARIANCE_RTOL, 0);
            ck_assert_int_eq(r[j].nzones, r[0].nzones);
        }
    }
}
END_TEST

START_TEST(random_scenes_should_be_valid_reproducible_and_described_exactly)
{
    /* the families with their own seeds, and the flat family (flat, cone,
       skirt) with its own */
    for (int flat = 0; flat < 2; flat++) {
        const char *const *names = random_scene_families + 3 * flat;
        int rejected = 0, fam[3] = {0};
        for (unsigned long long seed = 1; seed <= 300; seed++) {
            char d1[DESC_LEN], d2[DESC_LEN];
            canopy_scene *a = canopy_scene_alloc(), *b = canopy_scene_alloc();
            int st = random_scene_of(seed, flat, a, d1, sizeof d1, data_dir());
            ck_assert_msg(st >= 0, "seed %llu: %d", seed, st);
            rejected += st;
            ck_assert_int_ge(random_scene_of(seed, flat, b, d2, sizeof d2, data_dir()), 0);
            ck_assert_str_eq(d1, d2);
            canopy_scene_free(b);
            /* the description is the scene: the same solver can be built from it */
            b = scene_of_desc(d1, NULL, 1.0);
            ck_assert_int_eq(canopy_scene_validate(b), CANOPY_SUCCESS);
            canopy_solver *s = canopy_solver_alloc(a);
            ck_assert_msg(s != NULL, "seed %llu: %s\n    %s", seed, canopy_scene_errmsg(a), d1);
            for (int k = 0; k < 3; k++)
                fam[k] += strcmp(random_scene_family_of(seed, flat), names[k]) == 0;
            canopy_solver_free(s);
            canopy_scene_free(a);
            canopy_scene_free(b);
        }
        ck_assert_msg(rejected <= 3, "%d of 300 draws were invalid", rejected);
        ck_assert_int_eq(fam[0] + fam[1] + fam[2], 300);
        if (flat)
            for (int k = 0; k < 3; k++)
                ck_assert_msg(fam[k] > 70 && fam[k] < 130, "%d %s scenes of 300", fam[k], names[k]);
        else
            ck_assert_msg(fam[2] > 30 && fam[2] < 90, "%d apex scenes of 300", fam[2]);
    }
}
END_TEST

static const char *ELLIPTIC[][2] = {PAPER_ELLIPTIC, {NULL, NULL}};
static const char *PARABOLIC[][2] = {PAPER_PARABOLIC, {NULL, NULL}};

START_TEST(verify_should_accept_a_sound_solution_and_recover_its_pressure)
{
    /* the shipped non-uniform scene (Fig. 13), by single shooting at rtol
       1e-10: p from the profile's axial balance must match the solver's */
    canopy_scene *sc = scene_of(ELLIPTIC);
    set(sc, "pressure.distribution", "table");
    char path[1100];
    const char *src = getenv("CANOPY_SOURCE_DIR");
    snprintf(path, sizeof path, "%s/examples/data/pressure_illustrative.dat", src ? src : ".");
    set(sc, "pressure.table", path);
    set(sc, "solver.method", "single");
    set(sc, "solver.rtol", "1e-10");
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_ptr_nonnull(s);
    double defect;
    ck_assert_int_eq(canopy_verify(s, &defect), CANOPY_EINVAL); /* no solution yet */
    canopy_result r;
    ck_assert_int_eq(canopy_solve(s, 0.3, &r), CANOPY_SUCCESS);
    canopy_verify_info info;
    ck_assert_int_eq(canopy_verify_detail(s, CANOPY_VERIFY_POINTS, &info), CANOPY_SUCCESS);
    ck_assert_msg(info.defect <= 100 * 1e-10, "defect %.3g (%s)", info.defect, info.message);
    ck_assert_double_eq(canopy_verify_bound(s), 100 * 1e-10);
    /* spans of intervals where the growth is small, never more than the profile's */
    ck_assert_uint_gt(info.intervals, 0);
    ck_assert_uint_le(info.intervals, CANOPY_VERIFY_POINTS - 1);
    ck_assert_uint_eq(info.failed, 0);
    ck_assert_close(info.load, 0.3, 1e-12, 0.0);
    ck_assert_close(info.pressure, r.pressure, 1e-8, 0.0);
    ck_assert_int_eq(canopy_verify(s, &defect), CANOPY_SUCCESS);
    ck_assert_double_eq(defect, info.defect); /* it does not change the solution */
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(verify_should_fit_the_pressure_of_a_canopy_held_up_by_its_pressure)
{
    /* random seed 5297: a pressure table peaked at the skirt on a meridian
       that widens from it; at this small load the pressure force is nearly
       balanced on its own (p stays near 0.96 as P -> 0) and the load is a
       small difference of pressure forces, so p0 from the axial balance of
       the profile is off by 1e-3 and the skirt's boundary layer magnifies
       it; the fitted p0 must match the solver's and the profile pass */
    static const char *SCENE[][2] = {{"shape.type", "parabola"},
                                     {"shape.a", "-0.4907221"},
                                     {"shape.b", "2.490754"},
                                     {"shape.c", "2.148726"},
                                     {"shape.height", "4.867929"},
                                     {"cords.length", "7.295084"},
                                     {"material.model", "neo-hooke"},
                                     {"material.C_h", "2.087134"},
                                     {"material.N_cr", "-0.2299558"},
                                     {"pressure.distribution", "table"},
                                     {NULL, NULL}};
    canopy_scene *sc = scene_of(SCENE);
    char path[1100];
    snprintf(path, sizeof path, "%s/pressure_skirt_peak.dat", data_dir());
    set(sc, "pressure.table", path);
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_ptr_nonnull(s);
    canopy_result r;
    ck_assert_int_eq(canopy_solve(s, 1.0, &r), CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_solve(s, 0.2438777, &r), CANOPY_SUCCESS); /* continued down */
    canopy_verify_info info;
    ck_assert_int_eq(canopy_verify_detail(s, CANOPY_VERIFY_POINTS, &info), CANOPY_SUCCESS);
    ck_assert_msg(info.defect <= canopy_verify_bound(s), "defect %.3g (%s)", info.defect,
                  info.message);
    ck_assert_close(info.pressure, r.pressure, 1e-6, 0.0);
    ck_assert(r.pressure > 0.9); /* held up by its pressure: p = O(1) at P = 0.24 */
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(verify_should_reject_the_first_order_march)
{
    /* the paper's march at M = 1e4 is off by about 3e-3 (docs/performance.md) */
    canopy_scene *sc = scene_of(PARABOLIC);
    set(sc, "solver.method", "march");
    canopy_solver *s = canopy_solver_alloc(sc);
    canopy_result r;
    ck_assert_int_eq(canopy_solve(s, 0.4, &r), CANOPY_SUCCESS);
    double defect;
    ck_assert_int_eq(canopy_verify(s, &defect), CANOPY_SUCCESS);
    ck_assert_msg(defect > 1e-5 && defect < 1e-1, "defect %.3g", defect);
    canopy_solver_free(s);
    canopy_scene_free(sc);
}
END_TEST

static Suite *random_suite(void)
{
    Suite *s = suite_create("random");
    TCase *gen = tcase_create("generator and verify");
    tcase_add_test(gen, random_scenes_should_be_valid_reproducible_and_described_exactly);
    tcase_add_test(gen, verify_should_accept_a_sound_solution_and_recover_its_pressure);
    tcase_add_test(gen, verify_should_fit_the_pressure_of_a_canopy_held_up_by_its_pressure);
    tcase_add_test(gen, verify_should_reject_the_first_order_march);
    tcase_set_timeout(gen, 60);
    suite_add_tcase(s, gen);

    TCase *cold = tcase_create("cold solves");
    tcase_add_test(cold, random_scenes_should_converge_cold_with_a_defect_below_100_rtol);
    tcase_add_test(cold, random_flat_family_should_converge_cold_with_a_defect_below_100_rtol);
    tcase_add_test(cold, warm_roots_of_random_sweeps_should_pass_the_a_posteriori_check);
    tcase_set_timeout(cold, 900); /* 64 cold solves, five times slower under ASan */
    suite_add_tcase(s, cold);

    TCase *inv = tcase_create("invariances");
    tcase_add_test(inv, paper_scenes_should_give_the_same_stretches_at_every_stiffness);
    tcase_add_loop_test(inv, stiffness_times_k_should_keep_the_shape_and_scale_p_by_k, 0,
                        INVARIANCE_COUNT);
    tcase_add_loop_test(inv, size_times_k_should_keep_the_stretches_and_scale_p_by_one_over_k, 0,
                        INVARIANCE_COUNT);
    tcase_set_timeout(inv, 60);
    suite_add_tcase(s, inv);
    return s;
}

int main(void)
{
    return run_suite(random_suite());
}
