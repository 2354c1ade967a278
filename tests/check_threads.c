/*
 * Thread safety of the library: distinct scenes and solvers used from
 * distinct threads at the same time must not interfere. Eight jobs (the
 * parabolic and elliptic canopies with holes, different loads, N_cr,
 * material laws and shooting directions, all built with canopy_scene_set)
 * run one after another and then all at once, released together by a
 * barrier; every field of every result except cpu_seconds must be
 * bit-identical. Failures on the scene (bad values, missing files) raised
 * concurrently must each keep their own message.
 */
#define _POSIX_C_SOURCE 200809L

#include "canopy.h"

#include <check.h>
#include <pthread.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NTHREADS 8
#define MAXLOADS 2

static const char *const PARABOLIC[][2] = {
    {"shape.type", "parabola"}, {"shape.a", "-1.9"},   {"shape.b", "2.9"}, {"shape.c", "2"},
    {"shape.height", "2"},      {"cords.length", "4"}, {NULL, NULL}};
static const char *const ELLIPTIC[][2] = {
    {"shape.type", "ellipse"}, {"shape.R", "3.3"},    {"shape.z0", "1"}, {"shape.c", "2"},
    {"shape.height", "2.99"},  {"cords.length", "6"}, {NULL, NULL}};

/* One job: a base scene, up to two extra keys, and the loads. sweep != 0
   solves the loads by canopy_sweep (incremental loading), else each load
   cold with canopy_solve after canopy_solver_reset. */
typedef struct {
    const char *const (*base)[2];
    const char *extra[2][2];
    double loads[MAXLOADS];
    int nloads;
    int sweep;
} job;

static const job JOBS[NTHREADS] = {
    {PARABOLIC, {{"material.N_cr", "0"}, {NULL, NULL}}, {0.2, 0.4}, 2, 0},
    {PARABOLIC, {{"material.N_cr", "-0.005"}, {NULL, NULL}}, {0.3}, 1, 0},
    {PARABOLIC, {{"solver.direction", "ring"}, {NULL, NULL}}, {0.5}, 1, 0},
    {PARABOLIC, {{"material.model", "neo-hooke"}, {"cords.length", "4.5"}}, {0.25}, 1, 0},
    {ELLIPTIC, {{"material.N_cr", "0"}, {NULL, NULL}}, {0.3, 0.5}, 2, 0},
    {ELLIPTIC, {{"material.N_cr", "-0.002"}, {NULL, NULL}}, {0.2}, 1, 0},
    {ELLIPTIC, {{"material.nu", "0.3"}, {"material.Eh", "2"}}, {0.4}, 1, 0},
    {PARABOLIC, {{"solver.rtol", "1e-6"}, {NULL, NULL}}, {0.2, 0.25}, 2, 1},
};

typedef struct {
    const job *job;
    pthread_barrier_t *start; /* NULL when run alone */
    int setup_status;
    char message[600];
    int status[MAXLOADS];
    canopy_result res[MAXLOADS];
} outcome;

static int run_job(const job *j, outcome *o)
{
    canopy_scene *sc = canopy_scene_alloc();
    if (!sc) return snprintf(o->message, sizeof o->message, "out of memory"), CANOPY_ENOMEM;
    int st = CANOPY_SUCCESS;
    for (int i = 0; j->base[i][0] && !st; i++)
        st = canopy_scene_set(sc, j->base[i][0], j->base[i][1], NULL);
    for (int i = 0; i < 2 && j->extra[i][0] && !st; i++)
        st = canopy_scene_set(sc, j->extra[i][0], j->extra[i][1], NULL);
    canopy_solver *s = st ? NULL : canopy_solver_alloc(sc);
    if (!s) {
        snprintf(o->message, sizeof o->message, "scene: %s", canopy_scene_errmsg(sc));
        canopy_scene_free(sc);
        return st ? st : CANOPY_EINVAL;
    }
    canopy_scene_free(sc); /* the solver holds its own copy */
    if (j->sweep) {
        canopy_sweep(s, j->loads, (size_t)j->nloads, o->res, o->status, NULL, NULL);
    } else {
        for (int i = 0; i < j->nloads; i++) {
            canopy_solver_reset(s);
            o->status[i] = canopy_solve(s, j->loads[i], &o->res[i]);
        }
    }
    snprintf(o->message, sizeof o->message, "%s", canopy_solver_errmsg(s));
    canopy_solver_free(s);
    return CANOPY_SUCCESS;
}

static void *thread_main(void *arg)
{
    outcome *o = arg;
    if (o->start) pthread_barrier_wait(o->start);
    o->setup_status = run_job(o->job, o);
    return NULL;
}

/* Every field of canopy_result but cpu_seconds, compared as bytes (padding
   excluded, NaN equal to itself). (clang-format 14 does not settle on a
   layout for this list.) */
// clang-format off
#define RESULT_FIELDS(X) \
    X(load) \
    X(pressure) \
    X(lambda_theta0) \
    X(reaction) \
    X(nzones) \
    X(zones) \
    X(wrinkle_fraction) \
    X(max_Ns) \
    X(max_Ntheta) \
    X(max_lambda_s) \
    X(max_lambda_theta) \
    X(min_wrinkle_margin) \
    X(s_min_margin) \
    X(top_height) \
    X(meridian_length) \
    X(apex_stretch) \
    X(apex_curvature) \
    X(newton_iterations) \
    X(rhs_evaluations) \
    X(ode_steps) \
    X(shots) \
    X(residual_norm)
// clang-format on

static const char *first_difference(const canopy_result *a, const canopy_result *b)
{
#define CMP(f)                                                                                     \
    if (memcmp(&a->f, &b->f, sizeof a->f) != 0) return #f;
    RESULT_FIELDS(CMP)
#undef CMP
    return NULL;
}

static void run_all(outcome *out, int concurrently)
{
    pthread_barrier_t start;
    pthread_t tid[NTHREADS];
    memset(out, 0, NTHREADS * sizeof *out);
    if (concurrently) ck_assert_int_eq(pthread_barrier_init(&start, NULL, NTHREADS), 0);
    for (int k = 0; k < NTHREADS; k++) {
        out[k].job = &JOBS[k];
        out[k].start = concurrently ? &start : NULL;
        if (concurrently)
            ck_assert_int_eq(pthread_create(&tid[k], NULL, thread_main, &out[k]), 0);
        else
            thread_main(&out[k]);
    }
    if (concurrently) {
        for (int k = 0; k < NTHREADS; k++)
            ck_assert_int_eq(pthread_join(tid[k], NULL), 0);
        pthread_barrier_destroy(&start);
    }
}

START_TEST(concurrent_solves_should_match_sequential_solves_bit_for_bit)
{
    static outcome seq[NTHREADS], par[NTHREADS];
    run_all(seq, 0);
    for (int k = 0; k < NTHREADS; k++) {
        ck_assert_msg(seq[k].setup_status == CANOPY_SUCCESS, "job %d: %s", k, seq[k].message);
        for (int i = 0; i < JOBS[k].nloads; i++)
            ck_assert_msg(seq[k].status[i] == CANOPY_SUCCESS, "job %d, P = %g: %s", k,
                          JOBS[k].loads[i], seq[k].message);
    }
    run_all(par, 1);
    for (int k = 0; k < NTHREADS; k++) {
        ck_assert_msg(par[k].setup_status == CANOPY_SUCCESS, "job %d: %s", k, par[k].message);
        ck_assert_str_eq(par[k].message, seq[k].message);
        for (int i = 0; i < JOBS[k].nloads; i++) {
            ck_assert_int_eq(par[k].status[i], seq[k].status[i]);
            const char *f = first_difference(&par[k].res[i], &seq[k].res[i]);
            ck_assert_msg(f == NULL,
                          "job %d, P = %g: field %s differs between the threaded "
                          "and the sequential run",
                          k, JOBS[k].loads[i], f);
        }
    }
}
END_TEST

/* ---- failures ------------------------------------------------------------------ */

#define ROUNDS 200

typedef struct {
    int id;
    pthread_barrier_t *start;
    char wrong[200]; /* the first message that did not name this thread's input */
} failer;

static void *fail_main(void *arg)
{
    failer *f = arg;
    char value[32], path[64];
    snprintf(value, sizeof value, "%d.5x", f->id);
    snprintf(path, sizeof path, "/nonexistent/canopy_thread_%d.ini", f->id);
    pthread_barrier_wait(f->start);
    for (int r = 0; r < ROUNDS && !f->wrong[0]; r++) {
        canopy_scene *sc = canopy_scene_alloc();
        if (!sc) {
            snprintf(f->wrong, sizeof f->wrong, "out of memory");
            break;
        }
        const char *m;
        if (canopy_scene_set(sc, "load.P", value, NULL) != CANOPY_EINVAL ||
            !strstr(m = canopy_scene_errmsg(sc), value))
            snprintf(f->wrong, sizeof f->wrong, "set: %s", canopy_scene_errmsg(sc));
        else if (canopy_scene_load(sc, path) != CANOPY_EIO ||
                 !strstr(m = canopy_scene_errmsg(sc), path) ||
                 !strstr(m, "No such file or directory"))
            snprintf(f->wrong, sizeof f->wrong, "load: %s", canopy_scene_errmsg(sc));
        else if (canopy_scene_validate(sc) != CANOPY_EINVAL)
            snprintf(f->wrong, sizeof f->wrong, "validate of an empty scene succeeded");
        canopy_scene_free(sc);
    }
    return NULL;
}

START_TEST(concurrent_failures_should_keep_their_own_messages)
{
    pthread_barrier_t start;
    pthread_t tid[NTHREADS];
    failer f[NTHREADS];
    ck_assert_int_eq(pthread_barrier_init(&start, NULL, NTHREADS), 0);
    for (int k = 0; k < NTHREADS; k++) {
        f[k] = (failer){k, &start, ""};
        ck_assert_int_eq(pthread_create(&tid[k], NULL, fail_main, &f[k]), 0);
    }
    for (int k = 0; k < NTHREADS; k++)
        ck_assert_int_eq(pthread_join(tid[k], NULL), 0);
    pthread_barrier_destroy(&start);
    for (int k = 0; k < NTHREADS; k++)
        ck_assert_msg(f[k].wrong[0] == '\0', "thread %d: %s", k, f[k].wrong);
}
END_TEST

static Suite *threads_suite(void)
{
    Suite *s = suite_create("threads");
    TCase *tc = tcase_create("concurrency");
    /* Generous: the solves take seconds, and several times that under ASan. */
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, concurrent_solves_should_match_sequential_solves_bit_for_bit);
    tcase_add_test(tc, concurrent_failures_should_keep_their_own_messages);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(threads_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
