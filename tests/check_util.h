/*
 * Shared by the Check suites: the relative-plus-absolute tolerance
 * assertion, the scene builder from key/value pairs, and the runner that
 * makes main return failure when any test failed (so that ctest sees it).
 */
#ifndef CANOPY_CHECK_UTIL_H
#define CANOPY_CHECK_UTIL_H

#include "canopy.h"

#include <check.h>
#include <math.h>
#include <stdlib.h>

/* |a - b| <= atol + rtol |b| */
#define ck_assert_close(a, b, rtol, atol)                                                          \
    do {                                                                                           \
        double a_ = (a), b_ = (b);                                                                 \
        ck_assert_msg(fabs(a_ - b_) <= (atol) + (rtol)*fabs(b_),                                   \
                      "%s = %.17g differs from %s = %.17g by %.3g", #a, a_, #b, b_,                \
                      fabs(a_ - b_));                                                              \
    } while (0)

/* The shapes and cords of examples/scenes/parabolic_hole.ini and
   elliptic_hole.ini, as {key, value} pairs to open a table for scene_of. */
#define PAPER_PARABOLIC                                                                            \
    {"shape.type", "parabola"}, {"shape.a", "-1.9"}, {"shape.b", "2.9"}, {"shape.c", "2"},         \
        {"shape.height", "2"},                                                                     \
    {                                                                                              \
        "cords.length", "4"                                                                        \
    }
#define PAPER_ELLIPTIC                                                                             \
    {"shape.type", "ellipse"}, {"shape.R", "3.3"}, {"shape.z0", "1"}, {"shape.c", "2"},            \
        {"shape.height", "2.99"},                                                                  \
    {                                                                                              \
        "cords.length", "6"                                                                        \
    }

/* Sets one key, failing the test with the library's message. */
static inline void set(canopy_scene *sc, const char *key, const char *value)
{
    ck_assert_msg(canopy_scene_set(sc, key, value, NULL) == CANOPY_SUCCESS, "%s",
                  canopy_scene_errmsg(sc));
}

/* A scene from {key, value} pairs ending with {NULL, NULL}. */
static inline canopy_scene *scene_of(const char *base[][2])
{
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_ptr_nonnull(sc);
    for (int i = 0; base[i][0]; i++)
        set(sc, base[i][0], base[i][1]);
    return sc;
}

/* Solves the scene once at load P with a fresh solver, failing the test
   with the library's message. */
static inline canopy_result solve_once(canopy_scene *sc, double P)
{
    canopy_solver *s = canopy_solver_alloc(sc);
    ck_assert_msg(s != NULL, "%s", canopy_scene_errmsg(sc));
    canopy_result r;
    ck_assert_msg(canopy_solve(s, P, &r) == CANOPY_SUCCESS, "P = %g: %s", P,
                  canopy_solver_errmsg(s));
    canopy_solver_free(s);
    return r;
}

/* Runs a suite; the exit status of main. */
static inline int run_suite(Suite *s)
{
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}

#endif
