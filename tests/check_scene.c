/*
 * Tests of scene parsing and validation (src/scene.c): defaults, scene files,
 * --set, whole-scene checks, data tables and copies. Every invalid input is
 * provoked on purpose, and each message is checked for the key (and, for
 * files, the line) that it must name. Input files are written into a fresh
 * temporary directory per test.
 */
#define _POSIX_C_SOURCE 200809L

#include "canopy.h"
#include "check_util.h"
#include "canopy_impl.h"

#include <check.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- fixture: a temporary directory ------------------------------------------ */

#define MAX_MADE 32
static char tmpdir[512];
static char made[MAX_MADE][1024]; /* files and directories, in creation order */
static int nmade;

static void make_tmpdir(void)
{
    const char *base = getenv("TMPDIR");
    snprintf(tmpdir, sizeof tmpdir, "%s/check_scene_XXXXXX", base && base[0] ? base : "/tmp");
    ck_assert_ptr_nonnull(mkdtemp(tmpdir));
    nmade = 0;
}

static void remove_tmpdir(void)
{
    while (nmade > 0)
        remove(made[--nmade]);
    rmdir(tmpdir);
}

/* The full name of name inside the temporary directory (recorded for removal). */
static const char *record(const char *name)
{
    ck_assert_int_lt(nmade, MAX_MADE);
    snprintf(made[nmade], sizeof made[nmade], "%s/%s", tmpdir, name);
    return made[nmade++];
}

static const char *write_file(const char *name, const char *text)
{
    const char *path = record(name);
    FILE *f = fopen(path, "w");
    ck_assert_ptr_nonnull(f);
    fputs(text, f);
    ck_assert_int_eq(fclose(f), 0);
    return path;
}

static void make_dir(const char *name)
{
    ck_assert_int_eq(mkdir(record(name), 0700), 0);
}

/* A new scene loaded from text written to scene.ini; *status gets the result. */
static canopy_scene *load_text(const char *text, int *status)
{
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_ptr_nonnull(sc);
    *status = canopy_scene_load(sc, write_file("scene.ini", text));
    return sc;
}

#define ck_assert_errmsg_has(sc, frag)                                                             \
    ck_assert_msg(strstr(canopy_scene_errmsg(sc), (frag)) != NULL,                                 \
                  "message \"%s\" does not contain \"%s\"", canopy_scene_errmsg(sc), (frag))

/* r = 1 - z^2 on [0, 1]: a parabola closing in an apex. */
static const char *const VALID = "# a parabolic canopy with an apex\n"
                                 "[shape]\n"
                                 "type = parabola\n"
                                 "a = -1\n"
                                 "b = 0\n"
                                 "c = 1\n"
                                 "height = 1\n"
                                 "[cords]\n"
                                 "length = 2\n";

/* VALID's shape as a table */
static const char *const SHAPE_ROWS = "# z r\n"
                                      "0 1\n"
                                      "0.25 0.9375\n"
                                      "0.5 0.75\n"
                                      "0.75 0.4375\n"
                                      "1 0\n";

static const char *const TABLE_SCENE = "[shape]\n"
                                       "type = table\n"
                                       "file = shape.dat\n"
                                       "[cords]\n"
                                       "length = 2\n";

/* ---- defaults ------------------------------------------------------------------ */

START_TEST(alloc_should_set_the_documented_defaults)
{
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_ptr_nonnull(sc);
    ck_assert_int_eq(sc->shape_type, SHAPE_NONE);
    ck_assert(isnan(sc->height) && isnan(sc->L));
    ck_assert_ptr_null(sc->shape_file);
    ck_assert_ptr_null(sc->pressure_file);
    ck_assert_int_eq(sc->model, MAT_HOOKE);
    ck_assert_close(sc->Eh, 1.0, 1e-12, 1e-14);
    ck_assert_close(sc->nu, 0.5, 1e-12, 1e-14);
    ck_assert_close(sc->N_cr, 0.0, 1e-12, 1e-14);
    ck_assert(isnan(sc->Es_h) && isnan(sc->Etheta_h) && isnan(sc->nu_s) && isnan(sc->nu_theta));
    ck_assert_close(sc->C_h, 1.0 / 6.0, 1e-12, 1e-14);
    ck_assert_int_eq(sc->distribution, PRES_UNIFORM);
    ck_assert_close(sc->P, 0.4, 1e-12, 1e-14);
    ck_assert_close(canopy_scene_load_P(sc), 0.4, 1e-12, 1e-14);
    ck_assert_close(sc->solver.rtol, 1e-8, 1e-12, 1e-14);
    ck_assert_close(sc->solver.atol, 1e-10, 1e-12, 1e-14);
    ck_assert_int_eq(sc->solver.method, METHOD_AUTO);
    ck_assert_int_eq(sc->solver.nodes, 0);
    ck_assert_int_eq(sc->solver.max_iterations, 50);
    ck_assert_int_eq(sc->solver.max_events, 200);
    ck_assert_int_eq(sc->solver.max_steps, 100000);
    ck_assert_close(sc->solver.apex_eps_phi, 1e-4, 1e-12, 1e-14);
    ck_assert_int_eq(sc->solver.march_steps, 10000);
    ck_assert_close(sc->solver.march_delta1, 1e-2, 1e-12, 1e-14);
    ck_assert_close(sc->solver.march_delta2, 1e-3, 1e-12, 1e-14);
    ck_assert_str_eq(canopy_scene_errmsg(sc), "");
    canopy_scene_free(sc);
}
END_TEST

START_TEST(null_scenes_should_be_accepted_where_documented)
{
    canopy_scene_free(NULL);
    ck_assert_ptr_null(canopy_scene_clone(NULL));
    ck_assert_str_eq(canopy_scene_errmsg(NULL), "");
    ck_assert_int_eq(canopy_scene_validate(NULL), CANOPY_EINVAL);
    ck_assert_int_eq(canopy_scene_load(NULL, "x.ini"), CANOPY_EINVAL);
    ck_assert_int_eq(canopy_scene_set(NULL, "load.P", "1", NULL), CANOPY_EINVAL);
}
END_TEST

/* ---- scene files ---------------------------------------------------------------- */

START_TEST(valid_scene_file_should_load_and_validate)
{
    int st;
    canopy_scene *sc = load_text(VALID, &st);
    ck_assert_int_eq(st, CANOPY_SUCCESS);
    ck_assert_int_eq(sc->shape_type, SHAPE_PARABOLA);
    ck_assert_close(sc->a, -1.0, 1e-12, 1e-14);
    ck_assert_close(sc->b, 0.0, 1e-12, 1e-14);
    ck_assert_close(sc->c, 1.0, 1e-12, 1e-14);
    ck_assert_close(sc->height, 1.0, 1e-12, 1e-14);
    ck_assert_close(sc->L, 2.0, 1e-12, 1e-14);
    ck_assert_int_eq(canopy_scene_validate(sc), CANOPY_SUCCESS);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(every_key_should_be_read_from_a_full_scene_file)
{
    write_file("p.dat", "0 1\n1 1\n");
    int st;
    canopy_scene *sc = load_text("[shape]\ntype = ellipse\nR = 2\nz0 = -0.5\nc = 1.5\n"
                                 "height = 1\n"
                                 "[cords]\nlength = 3\n"
                                 "[material]\nmodel = neo-hooke\nEh = 2\nnu = 0.3\nN_cr = -0.01\n"
                                 "Es_h = 3\nEtheta_h = 4\nnu_s = 0.2\nnu_theta = 0.1\nC_h = 0.5\n"
                                 "[pressure]\ndistribution = table\ntable = p.dat\n"
                                 "[load]\nP = 0.25\n"
                                 "[solver]\nrtol = 1e-6\natol = 1e-9\nmethod = multiple\n"
                                 "nodes = 12\nmax_iterations = 30\nmax_events = 100\n"
                                 "max_steps = 5000\napex_eps_phi = 0.01\nmarch_steps = 500\n"
                                 "march_delta1 = 0.05\nmarch_delta2 = 0.002\n",
                                 &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    ck_assert_int_eq(sc->shape_type, SHAPE_ELLIPSE);
    ck_assert_close(sc->R, 2.0, 1e-12, 1e-14);
    ck_assert_close(sc->z0, -0.5, 1e-12, 1e-14);
    ck_assert_close(sc->c, 1.5, 1e-12, 1e-14);
    ck_assert_close(sc->height, 1.0, 1e-12, 1e-14);
    ck_assert_close(sc->L, 3.0, 1e-12, 1e-14);
    ck_assert_int_eq(sc->model, MAT_NEO_HOOKE);
    ck_assert_close(sc->Eh, 2.0, 1e-12, 1e-14);
    ck_assert_close(sc->nu, 0.3, 1e-12, 1e-14);
    ck_assert_close(sc->N_cr, -0.01, 1e-12, 1e-14);
    ck_assert_close(sc->Es_h, 3.0, 1e-12, 1e-14);
    ck_assert_close(sc->Etheta_h, 4.0, 1e-12, 1e-14);
    ck_assert_close(sc->nu_s, 0.2, 1e-12, 1e-14);
    ck_assert_close(sc->nu_theta, 0.1, 1e-12, 1e-14);
    ck_assert_close(sc->C_h, 0.5, 1e-12, 1e-14);
    ck_assert_int_eq(sc->distribution, PRES_TABLE);
    ck_assert_str_eq(sc->pressure_file, made[0]);
    ck_assert_close(sc->P, 0.25, 1e-12, 1e-14);
    ck_assert_close(sc->solver.rtol, 1e-6, 1e-12, 1e-14);
    ck_assert_close(sc->solver.atol, 1e-9, 1e-12, 1e-14);
    ck_assert_int_eq(sc->solver.method, METHOD_MULTIPLE);
    ck_assert_int_eq(sc->solver.nodes, 12);
    ck_assert_int_eq(sc->solver.max_iterations, 30);
    ck_assert_int_eq(sc->solver.max_events, 100);
    ck_assert_int_eq(sc->solver.max_steps, 5000);
    ck_assert_close(sc->solver.apex_eps_phi, 0.01, 1e-12, 1e-14);
    ck_assert_int_eq(sc->solver.march_steps, 500);
    ck_assert_close(sc->solver.march_delta1, 0.05, 1e-12, 1e-14);
    ck_assert_close(sc->solver.march_delta2, 0.002, 1e-12, 1e-14);
    ck_assert_msg(canopy_scene_validate(sc) == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    ck_assert_uint_eq(sc->pressure_table.n, 2);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(missing_scene_file_should_be_an_io_error_naming_it)
{
    canopy_scene *sc = canopy_scene_alloc();
    const char *path = record("nowhere.ini");
    ck_assert_int_eq(canopy_scene_load(sc, path), CANOPY_EIO);
    char want[1200];
    snprintf(want, sizeof want, "cannot open scene file '%s': ", path);
    ck_assert_errmsg_has(sc, want);
    ck_assert_int_eq(canopy_scene_load(sc, ""), CANOPY_EINVAL);
    ck_assert_int_eq(canopy_scene_load(sc, NULL), CANOPY_EINVAL);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(error_message_should_name_file_line_and_key)
{
    int st;
    canopy_scene *sc = load_text("[shape]\ntype = parabola\na = -1\nc = 1\n"
                                 "[material]\nEh = 2\nnu = 1.5\n",
                                 &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    char want[1200];
    snprintf(want, sizeof want, "%s:7: [material] nu = 1.5: must lie in (-1, 1)", made[0]);
    ck_assert_str_eq(canopy_scene_errmsg(sc), want);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(unknown_section_should_be_rejected_with_its_name_and_line)
{
    int st;
    canopy_scene *sc = load_text("[shape]\ntype = parabola\n[sovler]\nrtol = 1e-6\n", &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "scene.ini:3: unknown section [sovler]");
    canopy_scene_free(sc);
}
END_TEST

START_TEST(empty_unknown_section_should_be_rejected)
{
    int st;
    canopy_scene *sc = load_text("[cords]\nlength = 2\n[extra]\n", &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "scene.ini:3: unknown section [extra]");
    canopy_scene_free(sc);
}
END_TEST

START_TEST(unknown_key_should_be_rejected_with_its_name)
{
    int st;
    canopy_scene *sc = load_text("[material]\nEh = 1\nnuu = 0.3\n", &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "scene.ini:3: [material] nuu = 0.3: unknown key 'nuu' in [material]");
    ck_assert_errmsg_has(sc, "nu_theta"); /* the list of known keys */
    canopy_scene_free(sc);
}
END_TEST

START_TEST(key_outside_any_section_should_be_rejected)
{
    int st;
    canopy_scene *sc = load_text("P = 0.4\n[load]\n", &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "scene.ini:1: P = 0.4: key outside any section");
    canopy_scene_free(sc);
}
END_TEST

START_TEST(malformed_line_should_be_rejected_with_its_line_number)
{
    int st;
    canopy_scene *sc = load_text("[shape]\ntype = parabola\nthis is not a key\nc = 1\n", &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "scene.ini:3: expected '[section]' or 'key = value', got 'this is "
                             "not a key'");
    canopy_scene_free(sc);

    sc = load_text("[load]\nP = 0.3\n[shape\n", &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "scene.ini:3: expected");
    canopy_scene_free(sc);
}
END_TEST

START_TEST(first_error_in_a_file_should_be_reported)
{
    int st;
    canopy_scene *sc = load_text("[load]\nno equals sign\nP = -1\n", &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "scene.ini:2: expected");
    canopy_scene_free(sc);

    sc = load_text("[load]\nP = -1\nno equals sign\n", &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "scene.ini:2: [load] P = -1: must be positive");
    canopy_scene_free(sc);
}
END_TEST

START_TEST(too_long_line_should_be_rejected)
{
    char text[600];
    snprintf(text, sizeof text, "[shape]\nfile = %0400d\n", 7);
    int st;
    canopy_scene *sc = load_text(text, &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "scene.ini:2: line too long");
    canopy_scene_free(sc);
}
END_TEST

START_TEST(indented_keys_should_not_be_taken_for_continuation_lines)
{
    int st;
    canopy_scene *sc = load_text("[material]\n  Eh = 2\n\tnu = 0.3\n  [load]\n   P = 0.2\n", &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    ck_assert_close(sc->Eh, 2.0, 1e-12, 1e-14);
    ck_assert_close(sc->nu, 0.3, 1e-12, 1e-14);
    ck_assert_close(sc->P, 0.2, 1e-12, 1e-14);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(comments_blank_lines_and_crlf_should_be_accepted)
{
    int st;
    canopy_scene *sc = load_text("; a comment\r\n# another\r\n\r\n[load]\r\nP = 0.3 ; the load\r\n"
                                 "[ material ]\r\nnu = 0.25\r\n",
                                 &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    ck_assert_close(sc->P, 0.3, 1e-12, 1e-14);
    ck_assert_close(sc->nu, 0.25, 1e-12, 1e-14);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(duplicate_key_should_take_the_last_value)
{
    int st;
    canopy_scene *sc = load_text("[load]\nP = 0.3\nP = 0.7\n", &st);
    ck_assert_int_eq(st, CANOPY_SUCCESS);
    ck_assert_close(sc->P, 0.7, 1e-12, 1e-14);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(failed_load_should_leave_the_scene_unchanged)
{
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_int_eq(canopy_scene_set(sc, "load.P", "0.3", NULL), CANOPY_SUCCESS);
    const char *path = write_file("bad.ini", "[load]\nP = 0.2\n[shape]\nfile = x.dat\n"
                                             "[material]\nnu = 7\n");
    ck_assert_int_eq(canopy_scene_load(sc, path), CANOPY_EINVAL);
    ck_assert_close(sc->P, 0.3, 1e-12, 1e-14);
    ck_assert_ptr_null(sc->shape_file);
    ck_assert_errmsg_has(sc, "bad.ini:6: [material] nu = 7");
    canopy_scene_free(sc);
}
END_TEST

START_TEST(loading_a_second_file_should_replace_only_its_keys)
{
    int st;
    canopy_scene *sc = load_text(VALID, &st);
    ck_assert_int_eq(st, CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_scene_load(sc, write_file("more.ini", "[load]\nP = 0.6\n")),
                     CANOPY_SUCCESS);
    ck_assert_close(sc->P, 0.6, 1e-12, 1e-14);
    ck_assert_close(sc->L, 2.0, 1e-12, 1e-14);
    ck_assert_int_eq(sc->shape_type, SHAPE_PARABOLA);
    canopy_scene_free(sc);
}
END_TEST

/* Bad values in a file: each message names line, key and value. */
static const struct {
    const char *text, *want;
} bad_lines[] = {
    {"[load]\nP = abc\n", "scene.ini:2: [load] P = abc: not a number"},
    {"[load]\nP = 0.4x\n", "scene.ini:2: [load] P = 0.4x: not a number"},
    {"[load]\nP = nan\n", "scene.ini:2: [load] P = nan: must be a finite number"},
    {"[load]\nP = inf\n", "scene.ini:2: [load] P = inf: must be a finite number"},
    {"[load]\nP = 1e999\n", "scene.ini:2: [load] P = 1e999: must be a finite number"},
    {"[load]\nP =\n", "scene.ini:2: [load] P = : empty value"},
    {"[shape]\ntype = cylinder\n", "scene.ini:2: [shape] type = cylinder: must be one of "
                                   "parabola, ellipse, table, meridian, flat, cone, "
                                   "extended_skirt"},
    {"[shape]\nangle = 90\n", "scene.ini:2: [shape] angle = 90: must lie in [0, 90)"},
    {"[shape]\nskirt_angle = -1\n", "scene.ini:2: [shape] skirt_angle = -1: must lie in [0, 90)"},
    {"[shape]\nvent = 0\n", "scene.ini:2: [shape] vent = 0: must be positive"},
    {"[material]\nmodel = mooney\n", "[material] model = mooney: must be one of hooke, neo-hooke"},
    {"[pressure]\ndistribution = linear\n",
     "[pressure] distribution = linear: must be one of uniform, table"},
    {"[solver]\nmethod = newton\n",
     "[solver] method = newton: must be one of auto, single, multiple, march"},
    {"[shape]\nfile =\n", "scene.ini:2: [shape] file = : empty value"},
    {"\n\n[cords]\nlength = -1\n", "scene.ini:4: [cords] length = -1: must be positive"},
    {"[solver]\nnodes = 2.5\n", "scene.ini:2: [solver] nodes = 2.5: must be an integer"},
};

START_TEST(bad_value_in_a_file_should_be_rejected_with_line_and_key)
{
    int st;
    canopy_scene *sc = load_text(bad_lines[_i].text, &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, bad_lines[_i].want);
    canopy_scene_free(sc);
}
END_TEST

/* ---- --set ------------------------------------------------------------------------ */

/* Out-of-range and malformed values for every numeric key. */
static const struct {
    const char *key, *value, *want;
} bad_sets[] = {
    {"shape.a", "x", "not a number"},
    {"shape.a", "-2e12", "not a sensible value"},
    {"shape.b", "inf", "must be a finite number"},
    {"shape.c", "0", "must be positive"},
    {"shape.R", "-1", "must be positive"},
    {"shape.z0", "nan", "must be a finite number"},
    {"shape.height", "0", "must be positive"},
    {"cords.length", "-2", "must be positive"},
    {"cords.length", "1e13", "magnitude above 1e12 is not a sensible value"},
    {"cords.length", "", "empty value"},
    {"material.Eh", "0", "must be positive"},
    {"material.nu", "1", "must lie in (-1, 1)"},
    {"material.nu", "-1", "must lie in (-1, 1)"},
    {"material.N_cr", "0.1", "must be <= 0"},
    {"material.Es_h", "0", "must be positive"},
    {"material.Etheta_h", "-3", "must be positive"},
    {"material.nu_s", "1", "must lie in (-1, 1)"},
    {"material.nu_theta", "-1.5", "must lie in (-1, 1)"},
    {"material.C_h", "0", "must be positive"},
    {"load.P", "0", "must be positive"},
    {"load.P", "-inf", "must be a finite number"},
    {"solver.rtol", "1e-15", "must lie in [1e-14, 0.01]"},
    {"solver.rtol", "0.1", "must lie in [1e-14, 0.01]"},
    {"solver.atol", "0", "must be positive"},
    {"solver.nodes", "-1", "must be an integer in [0, 10000]"},
    {"solver.nodes", "2.5", "must be an integer in [0, 10000]"},
    {"solver.max_iterations", "0", "must be an integer in [1, 1000000]"},
    {"solver.max_events", "-5", "must be an integer in [1, 1000000]"},
    {"solver.max_steps", "0", "must be an integer in [1, 1000000000000]"},
    {"solver.apex_eps_phi", "0", "must lie in (0, 0.5]"},
    {"solver.apex_eps_phi", "0.6", "must lie in (0, 0.5]"},
    {"solver.march_steps", "9", "must be an integer in [10, 100000000]"},
    {"solver.march_steps", "1e9", "must be an integer in [10, 100000000]"},
    {"solver.march_delta1", "1", "must lie in (0, 1)"},
    {"solver.march_delta1", "0", "must lie in (0, 1)"},
    {"solver.march_delta2", "1.5", "must lie in (0, 1)"},
    {"shape.type", "Parabola",
     "must be one of parabola, ellipse, table, meridian, flat, cone, "
     "extended_skirt"},
    {"shape.type", "extended-skirt", "must be one of"},
    {"shape.radius", "0", "must be positive"},
    {"shape.radius", "nan", "must be a finite number"},
    {"shape.vent", "-0.1", "must be positive"},
    {"shape.angle", "90", "must lie in [0, 90)"},
    {"shape.angle", "-1e-9", "must lie in [0, 90)"},
    {"shape.skirt_length", "0", "must be positive"},
    {"shape.skirt_angle", "90", "must lie in [0, 90)"},
    {"shape.skirt_angle", "x", "not a number"},
    {"shape.file", "  ", "empty value"},
};

START_TEST(bad_set_value_should_be_rejected_naming_the_key)
{
    canopy_scene *sc = canopy_scene_alloc();
    canopy_scene *before = canopy_scene_clone(sc);
    ck_assert_int_eq(canopy_scene_set(sc, bad_sets[_i].key, bad_sets[_i].value, NULL),
                     CANOPY_EINVAL);
    char prefix[256];
    snprintf(prefix, sizeof prefix, "--set %s=%s: ", bad_sets[_i].key, bad_sets[_i].value);
    ck_assert_msg(strncmp(canopy_scene_errmsg(sc), prefix, strlen(prefix)) == 0,
                  "message \"%s\" does not start with \"%s\"", canopy_scene_errmsg(sc), prefix);
    ck_assert_errmsg_has(sc, bad_sets[_i].want);
    /* nothing changed */
    ck_assert_mem_eq(sc, before, offsetof(struct canopy_scene, errmsg));
    canopy_scene_free(before);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(set_error_should_start_with_key_and_value)
{
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_int_eq(canopy_scene_set(sc, "material.nu", "1.5", NULL), CANOPY_EINVAL);
    ck_assert_str_eq(canopy_scene_errmsg(sc), "--set material.nu=1.5: must lie in (-1, 1)");
    canopy_scene_free(sc);
}
END_TEST

START_TEST(set_should_override_a_file_value)
{
    int st;
    canopy_scene *sc = load_text("[load]\nP = 0.3\n[material]\nnu = 0.2\n", &st);
    ck_assert_int_eq(st, CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_scene_set(sc, "load.P", "0.5", NULL), CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_scene_set(sc, "material.nu", " 0.45 ", NULL), CANOPY_SUCCESS);
    ck_assert_close(canopy_scene_load_P(sc), 0.5, 1e-12, 1e-14);
    ck_assert_close(sc->nu, 0.45, 1e-12, 1e-14);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(set_should_reject_unknown_keys_and_sections)
{
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_int_eq(canopy_scene_set(sc, "material.nuu", "0.3", NULL), CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "--set material.nuu=0.3: unknown key 'nuu' in [material]");
    ck_assert_int_eq(canopy_scene_set(sc, "solve.rtol", "1e-6", NULL), CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "--set solve.rtol=1e-6: unknown section [solve]");
    ck_assert_int_eq(canopy_scene_set(sc, "P", "0.3", NULL), CANOPY_EINVAL);
    ck_assert_str_eq(canopy_scene_errmsg(sc), "--set P=0.3: expected section.key");
    ck_assert_int_eq(canopy_scene_set(sc, "load.p", "0.3", NULL), CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "unknown key 'p'");
    ck_assert_int_eq(canopy_scene_set(sc, NULL, "0.3", NULL), CANOPY_EINVAL);
    ck_assert_int_eq(canopy_scene_set(sc, "load.P", NULL, NULL), CANOPY_EINVAL);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(integer_keys_should_accept_exponent_notation)
{
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_int_eq(canopy_scene_set(sc, "solver.max_steps", "1e5", NULL), CANOPY_SUCCESS);
    ck_assert_int_eq(sc->solver.max_steps, 100000);
    ck_assert_int_eq(canopy_scene_set(sc, "solver.nodes", "0", NULL), CANOPY_SUCCESS);
    ck_assert_int_eq(sc->solver.nodes, 0);
    ck_assert_int_eq(canopy_scene_set(sc, "solver.march_steps", "1e8", NULL), CANOPY_SUCCESS);
    ck_assert_int_eq(sc->solver.march_steps, 100000000);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(set_path_should_be_relative_to_base_dir)
{
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_int_eq(canopy_scene_set(sc, "shape.file", "shape.dat", "/some/dir"), CANOPY_SUCCESS);
    ck_assert_str_eq(sc->shape_file, "/some/dir/shape.dat");
    ck_assert_int_eq(canopy_scene_set(sc, "shape.file", "d/shape.dat", "/some/dir/"),
                     CANOPY_SUCCESS);
    ck_assert_str_eq(sc->shape_file, "/some/dir/d/shape.dat");
    ck_assert_int_eq(canopy_scene_set(sc, "shape.file", "/abs/shape.dat", "/some/dir"),
                     CANOPY_SUCCESS);
    ck_assert_str_eq(sc->shape_file, "/abs/shape.dat");
    ck_assert_int_eq(canopy_scene_set(sc, "pressure.table", "p.dat", NULL), CANOPY_SUCCESS);
    ck_assert_str_eq(sc->pressure_file, "p.dat");
    canopy_scene_free(sc);
}
END_TEST

/* ---- whole-scene checks -------------------------------------------------------------- */

/* Loads text and validates; returns the status of the first step that failed. */
static canopy_scene *validate_text(const char *text, int *status)
{
    canopy_scene *sc = load_text(text, status);
    ck_assert_msg(*status == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    *status = canopy_scene_validate(sc);
    return sc;
}

static const struct {
    const char *text, *want;
} bad_scenes[] = {
    {"[cords]\nlength = 2\n", "[shape] type is required (one of parabola, ellipse, table, "
                              "meridian, flat, cone, extended_skirt)"},
    {"[shape]\ntype = meridian\n[cords]\nlength = 2\n",
     "[shape] file is required for type = meridian"},
    {"[shape]\ntype = flat\nvent = 0.1\n[cords]\nlength = 2\n",
     "[shape] radius is required for type = flat"},
    {"[shape]\ntype = flat\nradius = 1\n[cords]\nlength = 2\n",
     "[shape] vent is required for type = flat"},
    {"[shape]\ntype = flat\nradius = 1\nvent = 1\n[cords]\nlength = 2\n",
     "[shape] vent = 1 must be smaller than radius = 1 (type = flat)"},
    {"[shape]\ntype = cone\nradius = 1\nvent = 0.1\n[cords]\nlength = 2\n",
     "[shape] angle is required for type = cone"},
    {"[shape]\ntype = cone\nradius = 1\nvent = 2\nangle = 10\n[cords]\nlength = 2\n",
     "[shape] vent = 2 must be smaller than radius = 1 (type = cone)"},
    {"[shape]\ntype = extended_skirt\nradius = 1\nvent = 0.1\nskirt_angle = 10\n"
     "[cords]\nlength = 2\n",
     "[shape] skirt_length is required for type = extended_skirt"},
    {"[shape]\ntype = extended_skirt\nradius = 1\nvent = 0.1\nskirt_length = 0.1\n"
     "[cords]\nlength = 2\n",
     "[shape] skirt_angle is required for type = extended_skirt"},
    {"[shape]\ntype = extended_skirt\nvent = 0.1\nskirt_length = 0.1\nskirt_angle = 1\n"
     "[cords]\nlength = 2\n",
     "[shape] radius is required for type = extended_skirt"},
    /* the band leans inward past the axis: r(0) = 1 - 2 sin 60 < 0 */
    {"[shape]\ntype = extended_skirt\nradius = 1\nvent = 0.1\nskirt_length = 2\n"
     "skirt_angle = 60\n[cords]\nlength = 2\n",
     "[shape] skirt_length = 2 at skirt_angle = 60 puts the skirt at r = -0.732051"},
    {"[shape]\ntype = flat\nradius = 1\nvent = 0.1\n", "[cords] length is required"},
    {"[shape]\ntype = parabola\na = -1\nb = 0\nc = 1\nheight = 1\n", "[cords] length is required"},
    {"[shape]\ntype = parabola\nb = 0\nc = 1\nheight = 1\n[cords]\nlength = 2\n",
     "[shape] a is required for type = parabola"},
    {"[shape]\ntype = parabola\na = 0\nc = 1\nheight = 1\n[cords]\nlength = 2\n",
     "[shape] b is required for type = parabola"},
    {"[shape]\ntype = parabola\na = 0\nb = 0\nheight = 1\n[cords]\nlength = 2\n",
     "[shape] c is required for type = parabola"},
    {"[shape]\ntype = parabola\na = 0\nb = 0\nc = 1\n[cords]\nlength = 2\n",
     "[shape] height is required for type = parabola"},
    {"[shape]\ntype = ellipse\nz0 = 0\nc = 1\nheight = 1\n[cords]\nlength = 2\n",
     "[shape] R is required for type = ellipse"},
    {"[shape]\ntype = ellipse\nR = 1\nc = 1\nheight = 1\n[cords]\nlength = 2\n",
     "[shape] z0 is required for type = ellipse"},
    {"[shape]\ntype = ellipse\nR = 1\nz0 = 0\nheight = 1\n[cords]\nlength = 2\n",
     "[shape] c is required for type = ellipse"},
    {"[shape]\ntype = ellipse\nR = 1\nz0 = 0\nc = 1\n[cords]\nlength = 2\n",
     "[shape] height is required for type = ellipse"},
    {"[shape]\ntype = table\n[cords]\nlength = 2\n", "[shape] file is required for type = table"},
    /* r = 2 - z^2 / 2 */
    {"[shape]\ntype = parabola\na = -0.5\nb = 0\nc = 2\nheight = 2\n[cords]\nlength = 1.5\n",
     "[cords] length = 1.5 must exceed the skirt radius r(0) = 2"},
    {"[shape]\ntype = parabola\na = -1\nb = 0\nc = 1\nheight = 1\n[cords]\nlength = 1\n",
     "[cords] length = 1 must exceed the skirt radius r(0) = 1"},
    /* r = z^2 - 2 z + 0.5 < 0 around z = 1 */
    {"[shape]\ntype = parabola\na = 1\nb = -2\nc = 0.5\nheight = 1.5\n[cords]\nlength = 2\n",
     "but r must be positive on [0, height)"},
    /* r = 1e6 (z - 0.50025)^2 - 0.01 dips below 0 between two grid points only */
    {"[shape]\ntype = parabola\na = 1e6\nb = -1000500\nc = 250250.0525\nheight = 1\n"
     "[cords]\nlength = 3e5\n",
     "[shape] type = parabola: r(0.50025) = -0.01"},
    /* r = 1 - z crosses 0 just before the top, between the last two grid points */
    {"[shape]\ntype = parabola\na = 0\nb = -1\nc = 1\nheight = 1.0001\n[cords]\nlength = 2\n",
     "[shape] height = 1.0001: r(height) = -0.0001 < 0"},
    {"[shape]\ntype = ellipse\nR = 1\nz0 = 1.5\nc = 1\nheight = 1\n[cords]\nlength = 2\n",
     "[shape] z0 = 1.5 must not exceed c = 1"},
    {"[shape]\ntype = ellipse\nR = 1\nz0 = 0\nc = 1\nheight = 1.5\n[cords]\nlength = 2\n",
     "[shape] height = 1.5 must not exceed z0 + c = 1"},
    /* the skirt at the ellipse's tip: r(0) = 0 */
    {"[shape]\ntype = ellipse\nR = 1\nz0 = 1\nc = 1\nheight = 1\n[cords]\nlength = 2\n",
     "r(0) = 0, but r must be positive"},
    {"[shape]\ntype = parabola\na = -1\nb = 0\nc = 1\nheight = 1\n[cords]\nlength = 2\n"
     "[material]\nEs_h = 1\nEtheta_h = 2\nnu_s = 0.3\n",
     "[material] nu_theta is missing"},
    {"[shape]\ntype = parabola\na = -1\nb = 0\nc = 1\nheight = 1\n[cords]\nlength = 2\n"
     "[material]\nnu_s = 0.3\n",
     "[material] Es_h is missing"},
    {"[shape]\ntype = parabola\na = -1\nb = 0\nc = 1\nheight = 1\n[cords]\nlength = 2\n"
     "[pressure]\ndistribution = table\n",
     "[pressure] table is required for distribution = table"},
};

START_TEST(inconsistent_scene_should_fail_validation_naming_the_key)
{
    int st;
    canopy_scene *sc = validate_text(bad_scenes[_i].text, &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, bad_scenes[_i].want);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(ellipse_closing_in_an_apex_should_validate)
{
    int st;
    canopy_scene *sc = validate_text("[shape]\ntype = ellipse\nR = 1\nz0 = 0\nc = 1\nheight = 1\n"
                                     "[cords]\nlength = 2\n",
                                     &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    canopy_scene_free(sc);
}
END_TEST

START_TEST(parabola_with_a_hole_at_the_top_should_validate)
{
    int st;
    canopy_scene *sc = validate_text("[shape]\ntype = parabola\na = -1\nb = 0.5\nc = 1\n"
                                     "height = 1.2\n[cords]\nlength = 1.01\n",
                                     &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    canopy_scene_free(sc);
}
END_TEST

START_TEST(complete_orthotropic_set_should_validate)
{
    int st;
    canopy_scene *sc = validate_text("[shape]\ntype = parabola\na = -1\nb = 0\nc = 1\nheight = 1\n"
                                     "[cords]\nlength = 2\n[material]\nEs_h = 1\nEtheta_h = 2\n"
                                     "nu_s = 0.3\nnu_theta = 0.6\n",
                                     &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    canopy_scene_free(sc);
}
END_TEST

START_TEST(validation_should_be_repeatable)
{
    int st;
    canopy_scene *sc = validate_text(VALID, &st);
    ck_assert_int_eq(st, CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_scene_validate(sc), CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_scene_set(sc, "cords.length", "0.5", NULL), CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_scene_validate(sc), CANOPY_EINVAL);
    ck_assert_int_eq(canopy_scene_set(sc, "cords.length", "3", NULL), CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_scene_validate(sc), CANOPY_SUCCESS);
    canopy_scene_free(sc);
}
END_TEST

/* ---- data tables ---------------------------------------------------------------------- */

START_TEST(shape_table_should_be_read_and_give_the_default_height)
{
    write_file("shape.dat", SHAPE_ROWS);
    int st;
    canopy_scene *sc = validate_text(TABLE_SCENE, &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    ck_assert_uint_eq(sc->shape_table.n, 5);
    ck_assert_close(sc->shape_table.x[1], 0.25, 1e-12, 1e-14);
    ck_assert_close(sc->shape_table.y[1], 0.9375, 1e-12, 1e-14);
    ck_assert_close(sc->shape_table.y[4], 0.0, 1e-12, 1e-14);
    ck_assert_close(sc->height, 1.0, 1e-12, 1e-14);
    /* again: same table, not appended */
    ck_assert_int_eq(canopy_scene_validate(sc), CANOPY_SUCCESS);
    ck_assert_uint_eq(sc->shape_table.n, 5);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(revalidation_should_reread_a_changed_table)
{
    write_file("shape.dat", SHAPE_ROWS);
    int st;
    canopy_scene *sc = validate_text(TABLE_SCENE, &st);
    ck_assert_int_eq(st, CANOPY_SUCCESS);
    FILE *f = fopen(made[0], "w");
    ck_assert_ptr_nonnull(f);
    fputs("0 1\n1 0.9\n1.5 0.5\n2 0\n", f);
    fclose(f);
    ck_assert_msg(canopy_scene_validate(sc) == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    ck_assert_uint_eq(sc->shape_table.n, 4);
    ck_assert_close(sc->height, 2.0, 1e-12, 1e-14);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(table_paths_should_be_relative_to_the_scene_file)
{
    make_dir("sub");
    make_dir("sub/data");
    const char *tpath = write_file("sub/data/shape.dat", SHAPE_ROWS);
    const char *scene = write_file("sub/scene.ini", "[shape]\ntype = table\nfile = data/shape.dat\n"
                                                    "[cords]\nlength = 2\n");
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_int_eq(canopy_scene_load(sc, scene), CANOPY_SUCCESS);
    ck_assert_str_eq(sc->shape_file, tpath);
    ck_assert_msg(canopy_scene_validate(sc) == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));

    /* a scene file named relative to the working directory */
    char cwd[1024];
    ck_assert_ptr_nonnull(getcwd(cwd, sizeof cwd));
    ck_assert_int_eq(chdir(tmpdir), 0);
    int status = canopy_scene_load(sc, "sub/scene.ini");
    int valid = canopy_scene_validate(sc);
    char *file = strdup(sc->shape_file);
    ck_assert_int_eq(chdir(cwd), 0);
    ck_assert_int_eq(status, CANOPY_SUCCESS);
    ck_assert_int_eq(valid, CANOPY_SUCCESS);
    ck_assert_str_eq(file, "sub/data/shape.dat");
    free(file);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(absolute_table_path_in_a_scene_file_should_be_kept)
{
    const char *tpath = write_file("shape.dat", SHAPE_ROWS);
    make_dir("sub");
    char text[1400];
    snprintf(text, sizeof text, "[shape]\ntype = table\nfile = %s\n[cords]\nlength = 2\n", tpath);
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_int_eq(canopy_scene_load(sc, write_file("sub/scene.ini", text)), CANOPY_SUCCESS);
    ck_assert_str_eq(sc->shape_file, tpath);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(missing_table_file_should_be_an_io_error_naming_key_and_path)
{
    int st;
    canopy_scene *sc = validate_text(TABLE_SCENE, &st);
    ck_assert_int_eq(st, CANOPY_EIO);
    char want[1200];
    snprintf(want, sizeof want, "[shape] file = '%s/shape.dat': cannot open: ", tmpdir);
    ck_assert_errmsg_has(sc, want);
    ck_assert_uint_eq(sc->shape_table.n, 0);
    canopy_scene_free(sc);

    sc = validate_text("[shape]\ntype = parabola\na = -1\nb = 0\nc = 1\nheight = 1\n"
                       "[cords]\nlength = 2\n[pressure]\ndistribution = table\ntable = p.dat\n",
                       &st);
    ck_assert_int_eq(st, CANOPY_EIO);
    ck_assert_errmsg_has(sc, "[pressure] table = '");
    ck_assert_errmsg_has(sc, "p.dat': cannot open: ");
    canopy_scene_free(sc);
}
END_TEST

START_TEST(failed_validation_should_drop_the_old_table)
{
    write_file("shape.dat", SHAPE_ROWS);
    int st;
    canopy_scene *sc = validate_text(TABLE_SCENE, &st);
    ck_assert_int_eq(st, CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_scene_set(sc, "shape.file", "gone.dat", tmpdir), CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_scene_validate(sc), CANOPY_EIO);
    ck_assert_uint_eq(sc->shape_table.n, 0);
    ck_assert_ptr_null(sc->shape_table.x);
    canopy_scene_free(sc);
}
END_TEST

static const struct {
    const char *rows, *want;
} bad_shape_tables[] = {
    {"# z r\n0 1\n0.5 abc\n1 0\n", "shape.dat:3: [shape] file: expected two numbers 'z r', "
                                   "got '0.5 abc'"},
    {"0 1\n0.5 0.7 1\n0.7 0.5\n1 0\n", "shape.dat:2: [shape] file: expected two numbers"},
    {"0 1\n0.5\n0.7 0.5\n1 0\n", "shape.dat:2: [shape] file: expected two numbers"},
    {"0 1\n0.5 nan\n0.7 0.5\n1 0\n", "shape.dat:2: [shape] file: numbers must be finite"},
    {"# z r\n0 1\n0.5 0.9\n0.5 0.8\n1 0\n",
     "shape.dat:4: [shape] file: z = 0.5 does not exceed the previous z = 0.5"},
    {"0 1\n0.6 0.9\n0.5 0.8\n1 0\n", "shape.dat:3: [shape] file: z = 0.5 does not exceed"},
    {"0 1\n0.3 0\n0.6 0.5\n1 0\n", "shape.dat:2: [shape] file: r = 0 at z = 0.3: r must be "
                                   "positive"},
    {"0 1\n0.3 -0.2\n0.6 0.5\n1 0\n", "shape.dat:2: [shape] file: r = -0.2 at z = 0.3"},
    {"0 1\n0.3 0.9\n0.6 0.5\n1 -0.1\n", "shape.dat:4: [shape] file: r = -0.1 at the last row"},
    {"\n0.1 1\n0.3 0.9\n0.6 0.5\n1 0\n", "shape.dat:2: [shape] file: the first z must be 0"},
    {"0 1\n0.5 0.5\n1 0\n", "[shape] file = '"},
    {"0 1\n0.5 0.5\n1 0\n", "shape.dat': needs at least 4 rows 'z r', found 3"},
    {"# nothing\n", "needs at least 4 rows 'z r', found 0"},
};

START_TEST(bad_shape_table_should_be_rejected_naming_file_and_line)
{
    write_file("shape.dat", bad_shape_tables[_i].rows);
    int st;
    canopy_scene *sc = validate_text(TABLE_SCENE, &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, bad_shape_tables[_i].want);
    ck_assert_uint_eq(sc->shape_table.n, 0);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(table_height_should_match_the_last_z)
{
    write_file("shape.dat", SHAPE_ROWS);
    int st;
    canopy_scene *sc = validate_text("[shape]\ntype = table\nfile = shape.dat\nheight = 2\n"
                                     "[cords]\nlength = 2\n",
                                     &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "[shape] height = 2 does not match the last z = 1 of '");
    ck_assert_int_eq(canopy_scene_set(sc, "shape.height", "1", NULL), CANOPY_SUCCESS);
    ck_assert_msg(canopy_scene_validate(sc) == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    canopy_scene_free(sc);
}
END_TEST

START_TEST(cord_length_should_exceed_the_table_skirt_radius)
{
    write_file("shape.dat", SHAPE_ROWS);
    int st;
    canopy_scene *sc = load_text(TABLE_SCENE, &st);
    ck_assert_int_eq(canopy_scene_set(sc, "cords.length", "0.9", NULL), CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_scene_validate(sc), CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "[cords] length = 0.9 must exceed the skirt radius r(0) = 1");
    canopy_scene_free(sc);
}
END_TEST

/* ---- knot shapes: meridian files, flat, cone, extended skirt ----------------- */

START_TEST(knot_shape_keys_should_be_read_from_a_scene_file)
{
    int st;
    canopy_scene *sc = load_text("[shape]\ntype = extended_skirt\nradius = 2\nvent = 0.25\n"
                                 "angle = 15\nskirt_length = 0.3\nskirt_angle = 12.5\n"
                                 "[cords]\nlength = 3\n",
                                 &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    ck_assert_int_eq(sc->shape_type, SHAPE_EXTENDED_SKIRT);
    ck_assert_close(sc->radius, 2.0, 1e-12, 1e-14);
    ck_assert_close(sc->vent, 0.25, 1e-12, 1e-14);
    ck_assert_close(sc->angle, 15.0, 1e-12, 1e-14);
    ck_assert_close(sc->skirt_length, 0.3, 1e-12, 1e-14);
    ck_assert_close(sc->skirt_angle, 12.5, 1e-12, 1e-14);
    ck_assert_msg(canopy_scene_validate(sc) == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    set(sc, "shape.type", "flat");
    ck_assert_int_eq(sc->shape_type, SHAPE_FLAT);
    set(sc, "shape.type", "cone");
    ck_assert_int_eq(sc->shape_type, SHAPE_CONE);
    set(sc, "shape.type", "meridian");
    ck_assert_int_eq(sc->shape_type, SHAPE_MERIDIAN);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(alloc_should_leave_the_knot_shape_keys_unset)
{
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert(isnan(sc->radius) && isnan(sc->vent) && isnan(sc->angle));
    ck_assert(isnan(sc->skirt_length) && isnan(sc->skirt_angle));
    canopy_scene_free(sc);
}
END_TEST

/* Valid knot shapes, with cords no longer than the skirt radius: only L > 0
   is checked for them (a wrinkled skirt has lambda_theta0 < 1). */
static const char *const good_knot_scenes[] = {
    "[shape]\ntype = flat\nradius = 1\nvent = 0.1\n[cords]\nlength = 1\n",
    "[shape]\ntype = flat\nradius = 1\nvent = 0.999\n[cords]\nlength = 0.5\n",
    "[shape]\ntype = cone\nradius = 1\nvent = 0.1\nangle = 0\n[cords]\nlength = 2\n",
    "[shape]\ntype = cone\nradius = 1\nvent = 0.1\nangle = 89.9\n[cords]\nlength = 1\n",
    "[shape]\ntype = extended_skirt\nradius = 1\nvent = 0.1\nskirt_length = 0.1\n"
    "skirt_angle = 12.5\n[cords]\nlength = 0.9\n",
    "[shape]\ntype = extended_skirt\nradius = 1\nvent = 0.1\nskirt_length = 5\n"
    "skirt_angle = 0\n[cords]\nlength = 2\n",
    /* keys of the other types are ignored, as they are for parabola and ellipse */
    "[shape]\ntype = flat\nradius = 1\nvent = 0.1\nangle = 30\na = 1\n[cords]\nlength = 2\n",
};

START_TEST(knot_shapes_should_validate_with_cords_as_short_as_the_skirt)
{
    int st;
    canopy_scene *sc = validate_text(good_knot_scenes[_i], &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    canopy_scene_free(sc);
}
END_TEST

static const char *const MERIDIAN_SCENE = "[shape]\ntype = meridian\nfile = m.dat\n"
                                          "[cords]\nlength = 1\n";

START_TEST(meridian_file_should_be_read_as_rows_r_z)
{
    write_file("m.dat", "# r z\n1 0\n\n1.1 0.2 # the corner\n0.1 0.2\n");
    int st;
    canopy_scene *sc = validate_text(MERIDIAN_SCENE, &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    ck_assert_uint_eq(sc->shape_table.n, 3);
    ck_assert_close(sc->shape_table.x[1], 1.1, 1e-12, 1e-14); /* r */
    ck_assert_close(sc->shape_table.y[1], 0.2, 1e-12, 1e-14); /* z */
    ck_assert(isnan(sc->height));
    canopy_scene_free(sc);
}
END_TEST

START_TEST(meridian_file_ending_on_the_axis_should_validate)
{
    /* a canopy without a vent: valid as a scene, the solver says whether it
       supports it */
    write_file("m.dat", "1 0\n0.5 0.5\n0 0.6\n");
    int st;
    canopy_scene *sc = validate_text(MERIDIAN_SCENE, &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    canopy_scene_free(sc);
}
END_TEST

static const struct {
    const char *rows, *want;
} bad_meridians[] = {
    {"# nothing\n", "m.dat': needs at least 2 rows 'r z' (skirt to vent), found none"},
    {"# r z\n1 0\n", "m.dat:2: [shape] file: needs at least 2 rows 'r z' (skirt to vent), found 1"},
    {"0 0\n0.5 0.5\n", "m.dat:1: [shape] file: r = 0 at z = 0: r must be positive"},
    {"1 0\n0 0.5\n0.1 0.6\n", "m.dat:2: [shape] file: r = 0 at z = 0.5: r must be positive"},
    {"1 0\n-0.5 0.5\n0.1 0.6\n", "m.dat:2: [shape] file: r = -0.5 at z = 0.5"},
    {"1 0\n0.5 0.5\n-0.1 0.6\n", "m.dat:3: [shape] file: r = -0.1 at the last row must be >= 0"},
    {"1 0\nnan 0.5\n0.1 0.6\n", "m.dat:2: [shape] file: numbers must be finite"},
    {"1 0\n0.5 -inf\n", "m.dat:2: [shape] file: numbers must be finite"},
    {"1 0\n# comment\n1 0\n0.1 0\n",
     "m.dat:3: [shape] file: the row r = 1, z = 0 repeats the previous row"},
    {"1 0\n0.5 0.5\n0.5 0.5\n", "m.dat:3: [shape] file: the row r = 0.5, z = 0.5 repeats"},
    {"1 0\n0.5 x\n", "m.dat:2: [shape] file: expected two numbers 'r z', got '0.5 x'"},
    {"1 0 0\n0.5 0\n", "m.dat:1: [shape] file: expected two numbers 'r z'"},
};

START_TEST(bad_meridian_file_should_be_rejected_naming_file_line_and_reason)
{
    write_file("m.dat", bad_meridians[_i].rows);
    int st;
    canopy_scene *sc = validate_text(MERIDIAN_SCENE, &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, bad_meridians[_i].want);
    ck_assert_uint_eq(sc->shape_table.n, 0);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(missing_meridian_file_should_be_an_io_error_naming_key_and_path)
{
    int st;
    canopy_scene *sc = validate_text(MERIDIAN_SCENE, &st);
    ck_assert_int_eq(st, CANOPY_EIO);
    ck_assert_errmsg_has(sc, "[shape] file = '");
    ck_assert_errmsg_has(sc, "m.dat': cannot open: ");
    canopy_scene_free(sc);
}
END_TEST

START_TEST(table_whose_spline_crosses_the_axis_should_be_rejected_naming_the_interval)
{
    /* an extended skirt written as r(z): every row has r > 0, but the
       spline dips to r = -0.65 between the first two rows */
    write_file("shape.dat", "# z r\n0 0.978\n0.05 0.989\n0.0976 1\n0.1 0.6\n0.15 0.3\n0.2 0.1\n");
    int st;
    canopy_scene *sc = validate_text(TABLE_SCENE, &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, "shape.dat:2: [shape] file: the cubic spline through the rows "
                             "reaches r = -0.649");
    ck_assert_errmsg_has(sc, "between this row (z = 0) and the next (z = 0.05)");
    ck_assert_uint_eq(sc->shape_table.n, 0);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(table_whose_spline_stays_off_the_axis_should_validate)
{
    /* the spline through these rows of r = 1 - z^2 is the parabola itself,
       down to its apex at the last row */
    write_file("shape.dat", SHAPE_ROWS);
    int st;
    canopy_scene *sc = validate_text(TABLE_SCENE, &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    double m[5], zmin;
    ck_assert_int_eq(spline_not_a_knot(5, sc->shape_table.x, sc->shape_table.y, m), 0);
    ck_assert_close(m[2], -2.0, 1e-12, 1e-12);
    ck_assert_close(spline_interval_min(sc->shape_table.x, sc->shape_table.y, m, 3, &zmin), 0.0,
                    0.0, 1e-15);
    ck_assert_close(zmin, 1.0, 0.0, 1e-15);
    ck_assert_close(spline_interval_min(sc->shape_table.x, sc->shape_table.y, m, 1, &zmin), 0.75,
                    0.0, 1e-15);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(spline_minimum_should_be_found_inside_an_interval)
{
    /* y = (x - 1.3)^2 - 0.01 on knots 0..4 (a not-a-knot spline reproduces
       a quadratic): the minimum -0.01 lies at 1.3, inside [1, 2] */
    double x[5] = {0, 1, 2, 3, 4}, y[5], m[5], xmin;
    for (int i = 0; i < 5; i++)
        y[i] = (x[i] - 1.3) * (x[i] - 1.3) - 0.01;
    ck_assert_int_eq(spline_not_a_knot(5, x, y, m), 0);
    ck_assert_close(spline_interval_min(x, y, m, 1, &xmin), -0.01, 0.0, 1e-14);
    ck_assert_close(xmin, 1.3, 0.0, 1e-12);
    ck_assert_close(spline_interval_min(x, y, m, 2, &xmin), y[2], 0.0, 1e-15);
    ck_assert_close(xmin, 2.0, 0.0, 0.0);
}
END_TEST

static const char *const PRESSURE_SCENE = "[shape]\ntype = parabola\na = -1\nb = 0\nc = 1\n"
                                          "height = 1\n[cords]\nlength = 2\n"
                                          "[pressure]\ndistribution = table\ntable = p.dat\n";

START_TEST(pressure_table_should_be_read)
{
    write_file("p.dat", "# chi f\n0 1\n0.5 2 # peak\n1 0.5\n");
    int st;
    canopy_scene *sc = validate_text(PRESSURE_SCENE, &st);
    ck_assert_msg(st == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    ck_assert_uint_eq(sc->pressure_table.n, 3);
    ck_assert_close(sc->pressure_table.x[1], 0.5, 1e-12, 1e-14);
    ck_assert_close(sc->pressure_table.y[1], 2.0, 1e-12, 1e-14);
    canopy_scene_free(sc);
}
END_TEST

START_TEST(uniform_pressure_should_ignore_a_table_path)
{
    int st;
    canopy_scene *sc = load_text(PRESSURE_SCENE, &st);
    ck_assert_int_eq(canopy_scene_set(sc, "pressure.distribution", "uniform", NULL),
                     CANOPY_SUCCESS);
    ck_assert_msg(canopy_scene_validate(sc) == CANOPY_SUCCESS, "%s", canopy_scene_errmsg(sc));
    ck_assert_uint_eq(sc->pressure_table.n, 0);
    canopy_scene_free(sc);
}
END_TEST

static const struct {
    const char *rows, *want;
} bad_pressure_tables[] = {
    {"0.1 1\n1 1\n", "p.dat:1: [pressure] table: the first chi must be 0"},
    {"0 1\n0.9 1\n", "p.dat:2: [pressure] table: the last chi must be 1"},
    {"0 1\n0.5 1\n0.5 1\n1 1\n", "p.dat:3: [pressure] table: chi = 0.5 does not exceed"},
    {"0 1\n# dip\n0.5 -1\n1 1\n", "p.dat:3: [pressure] table: f = -1 at chi = 0.5 must be >= 0"},
    {"0 0\n1 0\n", "[pressure] table = '"},
    {"0 0\n1 0\n", "p.dat': f is zero everywhere"},
    {"0 1\n", "p.dat': needs at least 2 rows 'chi f', found 1"},
    {"0 1\n1 x\n", "p.dat:2: [pressure] table: expected two numbers 'chi f', got '1 x'"},
};

START_TEST(bad_pressure_table_should_be_rejected_naming_file_and_line)
{
    write_file("p.dat", bad_pressure_tables[_i].rows);
    int st;
    canopy_scene *sc = validate_text(PRESSURE_SCENE, &st);
    ck_assert_int_eq(st, CANOPY_EINVAL);
    ck_assert_errmsg_has(sc, bad_pressure_tables[_i].want);
    ck_assert_uint_eq(sc->pressure_table.n, 0);
    canopy_scene_free(sc);
}
END_TEST

/* ---- copies ---------------------------------------------------------------------------- */

START_TEST(clone_should_be_independent_of_the_original)
{
    write_file("shape.dat", SHAPE_ROWS);
    int st;
    canopy_scene *sc = validate_text(TABLE_SCENE, &st);
    ck_assert_int_eq(st, CANOPY_SUCCESS);
    canopy_scene *copy = canopy_scene_clone(sc);
    ck_assert_ptr_nonnull(copy);
    ck_assert_ptr_ne(copy->shape_file, sc->shape_file);
    ck_assert_ptr_ne(copy->shape_table.x, sc->shape_table.x);
    ck_assert_str_eq(copy->shape_file, sc->shape_file);

    ck_assert_int_eq(canopy_scene_set(sc, "shape.file", "other.dat", "/x"), CANOPY_SUCCESS);
    ck_assert_int_eq(canopy_scene_set(sc, "load.P", "0.9", NULL), CANOPY_SUCCESS);
    sc->shape_table.y[0] = 42;
    canopy_scene_free(sc);

    ck_assert_str_eq(copy->shape_file, made[0]);
    ck_assert_close(copy->P, 0.4, 1e-12, 1e-14);
    ck_assert_uint_eq(copy->shape_table.n, 5);
    ck_assert_close(copy->shape_table.y[0], 1.0, 1e-12, 1e-14);
    ck_assert_int_eq(canopy_scene_validate(copy), CANOPY_SUCCESS);
    canopy_scene_free(copy);
}
END_TEST

START_TEST(clone_of_a_fresh_scene_should_have_no_strings_or_tables)
{
    canopy_scene *sc = canopy_scene_alloc();
    canopy_scene *copy = canopy_scene_clone(sc);
    ck_assert_ptr_nonnull(copy);
    ck_assert_ptr_null(copy->shape_file);
    ck_assert_ptr_null(copy->shape_table.x);
    ck_assert_uint_eq(copy->pressure_table.n, 0);
    canopy_scene_free(sc);
    canopy_scene_free(copy);
}
END_TEST

/* ---- suite ------------------------------------------------------------------------------- */

#define NELEM(a) ((int)(sizeof(a) / sizeof((a)[0])))

static Suite *scene_suite(void)
{
    Suite *s = suite_create("scene");

    TCase *tc = tcase_create("defaults");
    tcase_add_test(tc, alloc_should_set_the_documented_defaults);
    tcase_add_test(tc, null_scenes_should_be_accepted_where_documented);
    suite_add_tcase(s, tc);

    tc = tcase_create("files");
    tcase_add_checked_fixture(tc, make_tmpdir, remove_tmpdir);
    tcase_add_test(tc, valid_scene_file_should_load_and_validate);
    tcase_add_test(tc, every_key_should_be_read_from_a_full_scene_file);
    tcase_add_test(tc, missing_scene_file_should_be_an_io_error_naming_it);
    tcase_add_test(tc, error_message_should_name_file_line_and_key);
    tcase_add_test(tc, unknown_section_should_be_rejected_with_its_name_and_line);
    tcase_add_test(tc, empty_unknown_section_should_be_rejected);
    tcase_add_test(tc, unknown_key_should_be_rejected_with_its_name);
    tcase_add_test(tc, key_outside_any_section_should_be_rejected);
    tcase_add_test(tc, malformed_line_should_be_rejected_with_its_line_number);
    tcase_add_test(tc, first_error_in_a_file_should_be_reported);
    tcase_add_test(tc, too_long_line_should_be_rejected);
    tcase_add_test(tc, indented_keys_should_not_be_taken_for_continuation_lines);
    tcase_add_test(tc, comments_blank_lines_and_crlf_should_be_accepted);
    tcase_add_test(tc, duplicate_key_should_take_the_last_value);
    tcase_add_test(tc, failed_load_should_leave_the_scene_unchanged);
    tcase_add_test(tc, loading_a_second_file_should_replace_only_its_keys);
    tcase_add_loop_test(tc, bad_value_in_a_file_should_be_rejected_with_line_and_key, 0,
                        NELEM(bad_lines));
    suite_add_tcase(s, tc);

    tc = tcase_create("set");
    tcase_add_checked_fixture(tc, make_tmpdir, remove_tmpdir);
    tcase_add_loop_test(tc, bad_set_value_should_be_rejected_naming_the_key, 0, NELEM(bad_sets));
    tcase_add_test(tc, set_error_should_start_with_key_and_value);
    tcase_add_test(tc, set_should_override_a_file_value);
    tcase_add_test(tc, set_should_reject_unknown_keys_and_sections);
    tcase_add_test(tc, integer_keys_should_accept_exponent_notation);
    tcase_add_test(tc, set_path_should_be_relative_to_base_dir);
    suite_add_tcase(s, tc);

    tc = tcase_create("validate");
    tcase_add_checked_fixture(tc, make_tmpdir, remove_tmpdir);
    tcase_add_loop_test(tc, inconsistent_scene_should_fail_validation_naming_the_key, 0,
                        NELEM(bad_scenes));
    tcase_add_test(tc, ellipse_closing_in_an_apex_should_validate);
    tcase_add_test(tc, parabola_with_a_hole_at_the_top_should_validate);
    tcase_add_test(tc, complete_orthotropic_set_should_validate);
    tcase_add_test(tc, validation_should_be_repeatable);
    suite_add_tcase(s, tc);

    tc = tcase_create("tables");
    tcase_add_checked_fixture(tc, make_tmpdir, remove_tmpdir);
    tcase_add_test(tc, shape_table_should_be_read_and_give_the_default_height);
    tcase_add_test(tc, revalidation_should_reread_a_changed_table);
    tcase_add_test(tc, table_paths_should_be_relative_to_the_scene_file);
    tcase_add_test(tc, absolute_table_path_in_a_scene_file_should_be_kept);
    tcase_add_test(tc, missing_table_file_should_be_an_io_error_naming_key_and_path);
    tcase_add_test(tc, failed_validation_should_drop_the_old_table);
    tcase_add_loop_test(tc, bad_shape_table_should_be_rejected_naming_file_and_line, 0,
                        NELEM(bad_shape_tables));
    tcase_add_test(tc, table_height_should_match_the_last_z);
    tcase_add_test(tc, cord_length_should_exceed_the_table_skirt_radius);
    tcase_add_test(tc, knot_shape_keys_should_be_read_from_a_scene_file);
    tcase_add_test(tc, alloc_should_leave_the_knot_shape_keys_unset);
    tcase_add_loop_test(tc, knot_shapes_should_validate_with_cords_as_short_as_the_skirt, 0,
                        NELEM(good_knot_scenes));
    tcase_add_test(tc, meridian_file_should_be_read_as_rows_r_z);
    tcase_add_test(tc, meridian_file_ending_on_the_axis_should_validate);
    tcase_add_loop_test(tc, bad_meridian_file_should_be_rejected_naming_file_line_and_reason, 0,
                        NELEM(bad_meridians));
    tcase_add_test(tc, missing_meridian_file_should_be_an_io_error_naming_key_and_path);
    tcase_add_test(tc, table_whose_spline_crosses_the_axis_should_be_rejected_naming_the_interval);
    tcase_add_test(tc, table_whose_spline_stays_off_the_axis_should_validate);
    tcase_add_test(tc, spline_minimum_should_be_found_inside_an_interval);
    tcase_add_test(tc, pressure_table_should_be_read);
    tcase_add_test(tc, uniform_pressure_should_ignore_a_table_path);
    tcase_add_loop_test(tc, bad_pressure_table_should_be_rejected_naming_file_and_line, 0,
                        NELEM(bad_pressure_tables));
    suite_add_tcase(s, tc);

    tc = tcase_create("clone");
    tcase_add_checked_fixture(tc, make_tmpdir, remove_tmpdir);
    tcase_add_test(tc, clone_should_be_independent_of_the_original);
    tcase_add_test(tc, clone_of_a_fresh_scene_should_have_no_strings_or_tables);
    suite_add_tcase(s, tc);
    return s;
}

int main(void)
{
    return run_suite(scene_suite());
}
