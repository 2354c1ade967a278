/*
 * The KINSOL wrapper (newton.c) on a small system with a known root: its
 * solve converges there, and an evaluation set aside by newton_keep is not
 * made again by the solve that newton_restore hands it to (what spares a
 * shot when quick_newton's first full step finds no decrease, shooting.c),
 * while one that is no longer the evaluation just before is dropped.
 */
#include "check_util.h"
#include "newton.h"

#include <check.h>
#include <math.h>
#include <string.h>

/* f(u) = (u0^2 - 2, u0 u1 - 3): root (sqrt 2, 3 / sqrt 2). The points it
   was evaluated at are counted against at[0] and at[1]. */
typedef struct {
    int calls, hits[2];
    double at[2][2];
} counter;

static int toy_system(void *user, const double *u, double *f, double *jac)
{
    counter *c = user;
    c->calls++;
    for (int k = 0; k < 2; k++)
        if (memcmp(u, c->at[k], sizeof c->at[k]) == 0) c->hits[k]++;
    f[0] = u[0] * u[0] - 2.0;
    f[1] = u[0] * u[1] - 3.0;
    if (jac) { /* column-major */
        jac[0] = 2.0 * u[0], jac[1] = u[1];
        jac[2] = 0.0, jac[3] = u[0];
    }
    return 0;
}

static const double scale[2] = {1.0, 1.0};

/* Evaluates at u0, sets it aside, evaluates at the full Newton step u1 from
   u0 (as quick_newton does); returns the solver. */
static newton *two_evaluations(counter *c, const double *u0, double *u1)
{
    char err[256];
    newton *nw = newton_alloc(2, -1, -1, err);
    ck_assert_ptr_nonnull(nw);
    double f[2], du[2];
    ck_assert_int_eq(newton_prime(nw, toy_system, c, u0, f), 0);
    f[0] = -f[0], f[1] = -f[1];
    ck_assert_int_eq(newton_tangent(nw, u0, 1, f, du), 0);
    u1[0] = u0[0] + du[0], u1[1] = u0[1] + du[1];
    memcpy(c->at[0], u0, sizeof c->at[0]);
    memcpy(c->at[1], u1, sizeof c->at[1]);
    newton_keep(nw);
    ck_assert_int_eq(newton_prime(nw, toy_system, c, u1, f), 0);
    return nw;
}

static void solve_from(newton *nw, counter *c, double *u)
{
    char err[256];
    int iters;
    double fnorm;
    ck_assert_int_eq(newton_solve(nw, toy_system, c, u, scale, NULL, 1e-13, 1e-15, 1e-13, 50,
                                  &iters, &fnorm, err),
                     0);
    ck_assert_close(u[0], sqrt(2.0), 1e-12, 0.0);
    ck_assert_close(u[1], 3.0 / sqrt(2.0), 1e-12, 0.0);
}

START_TEST(solve_should_find_the_root)
{
    char err[256];
    newton *nw = newton_alloc(2, -1, -1, err);
    ck_assert_ptr_nonnull(nw);
    counter c = {0};
    double u[2] = {1.0, 1.0};
    solve_from(nw, &c, u);
    ck_assert_int_gt(c.calls, 2);
    newton_free(nw);
}
END_TEST

START_TEST(restored_evaluations_should_not_be_made_again)
{
    /* far from the root, where the full step from u0 increases the
       residual and KINSOL's line search begins with that step */
    counter c = {0};
    double u0[2] = {0.2, 9.0}, u1[2], f0[2], f1[2];
    toy_system(&(counter){0}, u0, f0, NULL);
    newton *nw = two_evaluations(&c, u0, u1);
    toy_system(&(counter){0}, u1, f1, NULL);
    ck_assert(fmax(fabs(f1[0]), fabs(f1[1])) > fmax(fabs(f0[0]), fabs(f0[1])));
    newton_restore(nw);
    c.hits[0] = c.hits[1] = 0;
    double u[2] = {u0[0], u0[1]};
    solve_from(nw, &c, u);
    ck_assert_int_eq(c.hits[0], 0);
    ck_assert_int_eq(c.hits[1], 0);
    newton_free(nw);
}
END_TEST

START_TEST(only_the_evaluation_just_before_should_be_kept)
{
    counter c = {0};
    double u0[2] = {0.2, 9.0}, u1[2], u2[2] = {1.3, 2.0}, f[2];
    newton *nw = two_evaluations(&c, u0, u1);
    ck_assert_int_eq(newton_prime(nw, toy_system, &c, u2, f), 0); /* drops the kept u0 */
    newton_restore(nw);
    c.hits[0] = c.hits[1] = 0;
    double u[2] = {u0[0], u0[1]};
    solve_from(nw, &c, u);
    ck_assert_int_eq(c.hits[0], 1);
    newton_free(nw);
}
END_TEST

static Suite *newton_suite(void)
{
    Suite *s = suite_create("newton");
    TCase *tc = tcase_create("keep");
    tcase_add_test(tc, solve_should_find_the_root);
    tcase_add_test(tc, restored_evaluations_should_not_be_made_again);
    tcase_add_test(tc, only_the_evaluation_just_before_should_be_kept);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return run_suite(newton_suite());
}
