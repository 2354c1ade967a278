/*
 * Scenes: the description of one problem, read from an INI file (libinih) or
 * set key by key (--set section.key=value), and checked as a whole before a
 * solver is built. Every key has one entry in the table `keys` below: its
 * type, its place in struct canopy_scene and its admissible range, so that
 * the file parser and canopy_scene_set share one code path and one set of
 * messages. Data files (shape and pressure tables) are read by
 * canopy_scene_validate, not when their path is set, so that --set can
 * replace a path before a missing file matters. Validation checks the
 * interpolant a solver will use, not only the rows: the cubic spline of an
 * r(z) table must keep r > 0 between its rows too (its minimum on every
 * interval is found exactly), and the rows of a meridian file are joined by
 * straight pieces.
 */
/* The XSI strerror_r (not the GNU one): strerror is not thread-safe. */
#define _POSIX_C_SOURCE 200809L

#include "scene.h"

#include <ini.h>

#include <ctype.h>
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Values beyond this magnitude are typing accidents, not problems. */
#define ABSURD 1e12
#define ABSURD_TEXT "1e12"

/* Relative tolerance of the exact-looking comparisons (z[0] = 0, chi = 1). */
#define EXACT_TOL 1e-12

/* Points of the grid on which r(z) > 0 is checked for analytic shapes. */
#define SHAPE_GRID 2000

/* A spline minimum within this fraction of the last interval's length from a
   last row with r = 0 is the apex itself, not a dip below the axis. */
#define APEX_TOUCH 1e-9

/* Longest row of a data file. */
#define TABLE_LINE 1024

enum key_kind { K_REAL, K_INT, K_LONG, K_ENUM, K_PATH };

/* Bounds are closed unless the matching *_open flag is set. Integer keys
   always use closed bounds. */
struct key {
    const char *section, *name;
    int kind;
    size_t offset;
    double lo, hi;
    int lo_open, hi_open;
    const char *const *words; /* K_ENUM: allowed words, NULL-terminated */
    int base;                 /* K_ENUM: value of words[0] */
};

/* In the order of enum shape_type from SHAPE_PARABOLA. */
static const char *const shape_words[] = {"parabola", "ellipse", "table",          "meridian",
                                          "flat",     "cone",    "extended_skirt", NULL};
static const char *const model_words[] = {"hooke", "neo-hooke", NULL};
static const char *const dist_words[] = {"uniform", "table", NULL};
static const char *const method_words[] = {"auto", "single", "multiple", "march", NULL};
static const char *const direction_words[] = {"skirt", "ring", NULL};

static const char *const sections[] = {"shape", "cords", "material", "pressure", "load", "solver"};
#define NSECTIONS (sizeof sections / sizeof sections[0])

#define OFF(field) offsetof(struct canopy_scene, field)
#define ANY -HUGE_VAL, HUGE_VAL, 0, 0
#define POSITIVE 0.0, HUGE_VAL, 1, 0
#define OPEN(a, b) (a), (b), 1, 1
#define INTS(a, b) (a), (b), 0, 0
#define NORANGE 0.0, 0.0, 0, 0
/* [0, 90) degrees */
#define DEGREES 0.0, 90.0, 0, 1

static const struct key keys[] = {
    {"shape", "type", K_ENUM, OFF(shape_type), NORANGE, shape_words, SHAPE_PARABOLA},
    {"shape", "a", K_REAL, OFF(a), ANY, NULL, 0},
    {"shape", "b", K_REAL, OFF(b), ANY, NULL, 0},
    /* c is r(0) of the parabola and the semi-axis of the ellipse: positive
       either way. */
    {"shape", "c", K_REAL, OFF(c), POSITIVE, NULL, 0},
    {"shape", "R", K_REAL, OFF(R), POSITIVE, NULL, 0},
    {"shape", "z0", K_REAL, OFF(z0), ANY, NULL, 0},
    {"shape", "height", K_REAL, OFF(height), POSITIVE, NULL, 0},
    {"shape", "file", K_PATH, OFF(shape_file), NORANGE, NULL, 0},
    /* flat, cone and extended_skirt */
    {"shape", "radius", K_REAL, OFF(radius), POSITIVE, NULL, 0},
    {"shape", "vent", K_REAL, OFF(vent), POSITIVE, NULL, 0},
    {"shape", "angle", K_REAL, OFF(angle), DEGREES, NULL, 0},
    {"shape", "skirt_length", K_REAL, OFF(skirt_length), POSITIVE, NULL, 0},
    {"shape", "skirt_angle", K_REAL, OFF(skirt_angle), DEGREES, NULL, 0},
    {"cords", "length", K_REAL, OFF(L), POSITIVE, NULL, 0},
    {"material", "model", K_ENUM, OFF(model), NORANGE, model_words, MAT_HOOKE},
    {"material", "Eh", K_REAL, OFF(Eh), POSITIVE, NULL, 0},
    {"material", "nu", K_REAL, OFF(nu), OPEN(-1.0, 1.0), NULL, 0},
    {"material", "N_cr", K_REAL, OFF(N_cr), -HUGE_VAL, 0.0, 0, 0, NULL, 0},
    {"material", "Es_h", K_REAL, OFF(Es_h), POSITIVE, NULL, 0},
    {"material", "Etheta_h", K_REAL, OFF(Etheta_h), POSITIVE, NULL, 0},
    {"material", "nu_s", K_REAL, OFF(nu_s), OPEN(-1.0, 1.0), NULL, 0},
    {"material", "nu_theta", K_REAL, OFF(nu_theta), OPEN(-1.0, 1.0), NULL, 0},
    {"material", "C_h", K_REAL, OFF(C_h), POSITIVE, NULL, 0},
    {"pressure", "distribution", K_ENUM, OFF(distribution), NORANGE, dist_words, PRES_UNIFORM},
    {"pressure", "table", K_PATH, OFF(pressure_file), NORANGE, NULL, 0},
    {"load", "P", K_REAL, OFF(P), POSITIVE, NULL, 0},
    {"solver", "rtol", K_REAL, OFF(solver.rtol), 1e-14, 1e-2, 0, 0, NULL, 0},
    {"solver", "atol", K_REAL, OFF(solver.atol), POSITIVE, NULL, 0},
    {"solver", "method", K_ENUM, OFF(solver.method), NORANGE, method_words, METHOD_AUTO},
    {"solver", "direction", K_ENUM, OFF(solver.direction), NORANGE, direction_words, SHOOT_SKIRT},
    {"solver", "nodes", K_INT, OFF(solver.nodes), INTS(0, 1e4), NULL, 0},
    {"solver", "max_iterations", K_INT, OFF(solver.max_iterations), INTS(1, 1e6), NULL, 0},
    {"solver", "max_events", K_INT, OFF(solver.max_events), INTS(1, 1e6), NULL, 0},
    {"solver", "max_steps", K_LONG, OFF(solver.max_steps), INTS(1, ABSURD), NULL, 0},
    {"solver", "apex_eps_phi", K_REAL, OFF(solver.apex_eps_phi), 0.0, 0.5, 1, 0, NULL, 0},
    {"solver", "march_steps", K_INT, OFF(solver.march_steps), INTS(10, 1e8), NULL, 0},
    {"solver", "march_delta1", K_REAL, OFF(solver.march_delta1), OPEN(0.0, 1.0), NULL, 0},
    {"solver", "march_delta2", K_REAL, OFF(solver.march_delta2), OPEN(0.0, 1.0), NULL, 0},
    {"solver", "growth_single", K_REAL, OFF(solver.growth_single), POSITIVE, NULL, 0},
    {"solver", "growth_budget", K_REAL, OFF(solver.growth_budget), POSITIVE, NULL, 0},
    {"solver", "step", K_REAL, OFF(solver.step), OPEN(0.0, 10.0), NULL, 0},
    {"solver", "step_min", K_REAL, OFF(solver.step_min), OPEN(0.0, 10.0), NULL, 0},
    {"solver", "step_max", K_REAL, OFF(solver.step_max), OPEN(0.0, 10.0), NULL, 0},
    {"solver", "max_cont_steps", K_INT, OFF(solver.max_cont_steps), INTS(1, 1e6), NULL, 0},
    {"solver", "step_iterations", K_INT, OFF(solver.step_iterations), INTS(1, 1e6), NULL, 0},
    {"solver", "stall_ftol", K_REAL, OFF(solver.stall_ftol), OPEN(0.0, 1.0), NULL, 0},
};
#define NKEYS (sizeof keys / sizeof keys[0])

/* ---- small helpers ----------------------------------------------------------- */

/* The text of errno value e in buf (of ERRMSG_LEN), thread-safely. */
static const char *errno_text(int e, char *buf)
{
    if (strerror_r(e, buf, ERRMSG_LEN) != 0) snprintf(buf, ERRMSG_LEN, "error %d", e);
    return buf;
}

static char *dup_string(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

static int is_blank(int ch)
{
    return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n' || ch == '\v' || ch == '\f';
}

/* A copy of s[0..n) without leading and trailing blanks; NULL if out of memory. */
static char *trimmed_copy(const char *s, size_t n)
{
    while (n > 0 && is_blank((unsigned char)*s)) {
        s++;
        n--;
    }
    while (n > 0 && is_blank((unsigned char)s[n - 1]))
        n--;
    char *d = malloc(n + 1);
    if (!d) return NULL;
    memcpy(d, s, n);
    d[n] = '\0';
    return d;
}

/* dir (of length dirlen, a prefix that ends in '/' or is empty) joined with
   a relative path; absolute paths are kept as they are. */
static char *join_path(const char *dir, size_t dirlen, const char *path)
{
    if (path[0] == '/' || dirlen == 0) return dup_string(path);
    int slash = dir[dirlen - 1] != '/';
    size_t n = strlen(path);
    char *d = malloc(dirlen + (size_t)slash + n + 1);
    if (!d) return NULL;
    memcpy(d, dir, dirlen);
    if (slash) d[dirlen] = '/';
    memcpy(d + dirlen + (size_t)slash, path, n + 1);
    return d;
}

static void table_free(table *t)
{
    free(t->x);
    free(t->y);
    t->x = t->y = NULL;
    t->n = 0;
}

static int table_copy(table *dst, const table *src)
{
    dst->n = 0;
    dst->x = dst->y = NULL;
    if (src->n == 0) return 0;
    dst->x = malloc(src->n * sizeof *dst->x);
    dst->y = malloc(src->n * sizeof *dst->y);
    if (!dst->x || !dst->y) {
        table_free(dst);
        return -1;
    }
    memcpy(dst->x, src->x, src->n * sizeof *dst->x);
    memcpy(dst->y, src->y, src->n * sizeof *dst->y);
    dst->n = src->n;
    return 0;
}

/* The contents of a scene, without the struct itself. */
static void scene_clear(canopy_scene *sc)
{
    free(sc->shape_file);
    free(sc->pressure_file);
    sc->shape_file = sc->pressure_file = NULL;
    table_free(&sc->shape_table);
    table_free(&sc->pressure_table);
}

static const char *word_of(const char *const *words, int base, int value)
{
    for (int i = 0; words[i]; i++)
        if (i + base == value) return words[i];
    return "?";
}

/* "a, b, c" into buf. */
static void list_words(char *buf, size_t size, const char *const *words, size_t n)
{
    size_t used = 0;
    buf[0] = '\0';
    for (size_t i = 0; i < n && words[i] && used < size; i++) {
        int k = snprintf(buf + used, size - used, "%s%s", i ? ", " : "", words[i]);
        if (k < 0) break;
        used += (size_t)k;
    }
}

/* ---- values ------------------------------------------------------------------ */

/* A finite number of sensible magnitude spelling the whole of v. */
static int parse_number(const char *v, double *x, char *why)
{
    char *end;
    *x = strtod(v, &end);
    if (end == v) return set_error(why, CANOPY_EINVAL, "not a number");
    while (is_blank((unsigned char)*end))
        end++;
    if (*end) return set_error(why, CANOPY_EINVAL, "not a number (trailing '%s')", end);
    if (!isfinite(*x)) return set_error(why, CANOPY_EINVAL, "must be a finite number");
    if (fabs(*x) > ABSURD)
        return set_error(why, CANOPY_EINVAL,
                         "magnitude above " ABSURD_TEXT " is not a sensible value");
    return CANOPY_SUCCESS;
}

static int in_range(const struct key *k, double x)
{
    if (k->lo_open ? !(x > k->lo) : !(x >= k->lo)) return 0;
    if (k->hi_open ? !(x < k->hi) : !(x <= k->hi)) return 0;
    return 1;
}

static int range_error(const struct key *k, char *why)
{
    if (k->kind == K_INT || k->kind == K_LONG)
        return set_error(why, CANOPY_EINVAL, "must be an integer in [%.0f, %.0f]", k->lo, k->hi);
    if (k->lo == 0.0 && k->lo_open && isinf(k->hi))
        return set_error(why, CANOPY_EINVAL, "must be positive");
    if (isinf(k->lo))
        return set_error(why, CANOPY_EINVAL, "must be %s %g", k->hi_open ? "<" : "<=", k->hi);
    if (isinf(k->hi))
        return set_error(why, CANOPY_EINVAL, "must be %s %g", k->lo_open ? ">" : ">=", k->lo);
    return set_error(why, CANOPY_EINVAL, "must lie in %c%g, %g%c", k->lo_open ? '(' : '[', k->lo,
                     k->hi, k->hi_open ? ')' : ']');
}

static const struct key *find_key(const char *section, const char *name, char *why)
{
    int known_section = 0;
    for (size_t i = 0; i < NKEYS; i++) {
        if (strcmp(keys[i].section, section) != 0) continue;
        known_section = 1;
        if (strcmp(keys[i].name, name) == 0) return &keys[i];
    }
    char list[256];
    if (!known_section) {
        list_words(list, sizeof list, sections, NSECTIONS);
        if (section[0] == '\0')
            set_error(why, CANOPY_EINVAL, "key outside any section (sections: %s)", list);
        else
            set_error(why, CANOPY_EINVAL, "unknown section [%s] (sections: %s)", section, list);
        return NULL;
    }
    const char *names[NKEYS];
    size_t n = 0;
    for (size_t i = 0; i < NKEYS; i++)
        if (strcmp(keys[i].section, section) == 0) names[n++] = keys[i].name;
    list_words(list, sizeof list, names, n);
    set_error(why, CANOPY_EINVAL, "unknown key '%s' in [%s] (keys: %s)", name, section, list);
    return NULL;
}

/* Parses value for [section] name and stores it. Relative paths are joined
   to dir (of length dirlen). On failure writes the reason alone into why;
   the caller adds where it came from. */
static int apply(canopy_scene *sc, const char *section, const char *name, const char *value,
                 const char *dir, size_t dirlen, char *why)
{
    const struct key *k = find_key(section, name, why);
    if (!k) return CANOPY_EINVAL;
    if (value[0] == '\0') return set_error(why, CANOPY_EINVAL, "empty value");

    char *field = (char *)sc + k->offset;
    double x;
    int status;
    switch (k->kind) {
    case K_REAL:
        if ((status = parse_number(value, &x, why))) return status;
        if (!in_range(k, x)) return range_error(k, why);
        memcpy(field, &x, sizeof x);
        return CANOPY_SUCCESS;
    case K_INT:
    case K_LONG:
        if ((status = parse_number(value, &x, why))) return status;
        if (x != floor(x) || !in_range(k, x)) return range_error(k, why);
        if (k->kind == K_INT) {
            int i = (int)x;
            memcpy(field, &i, sizeof i);
        } else {
            long l = (long)x;
            memcpy(field, &l, sizeof l);
        }
        return CANOPY_SUCCESS;
    case K_ENUM:
        for (int i = 0; k->words[i]; i++) {
            if (strcmp(k->words[i], value) == 0) {
                int e = i + k->base;
                memcpy(field, &e, sizeof e);
                return CANOPY_SUCCESS;
            }
        }
        {
            char list[128];
            list_words(list, sizeof list, k->words, (size_t)-1);
            return set_error(why, CANOPY_EINVAL, "must be one of %s", list);
        }
    case K_PATH: {
        char *p = join_path(dir, dirlen, value);
        if (!p) return set_error(why, CANOPY_ENOMEM, "out of memory");
        char *old;
        memcpy(&old, field, sizeof old);
        free(old);
        memcpy(field, &p, sizeof p);
        return CANOPY_SUCCESS;
    }
    default:
        return set_error(why, CANOPY_EINVAL, "internal error: bad key kind");
    }
}

/* ---- public: life cycle ------------------------------------------------------ */

canopy_scene *canopy_scene_alloc(void)
{
    canopy_scene *sc = calloc(1, sizeof *sc);
    if (!sc) return NULL;
    sc->shape_type = SHAPE_NONE;
    sc->a = sc->b = sc->c = sc->R = sc->z0 = NAN;
    sc->height = NAN;
    sc->radius = sc->vent = sc->angle = sc->skirt_length = sc->skirt_angle = NAN;
    sc->L = NAN;
    sc->model = MAT_HOOKE;
    sc->Eh = 1.0;
    sc->nu = 0.5;
    sc->N_cr = 0.0;
    sc->Es_h = sc->Etheta_h = sc->nu_s = sc->nu_theta = NAN;
    sc->C_h = 1.0 / 6.0;
    sc->distribution = PRES_UNIFORM;
    sc->P = 0.4;
    sc->solver.rtol = 1e-8;
    sc->solver.atol = 1e-10;
    sc->solver.method = METHOD_AUTO;
    sc->solver.direction = SHOOT_SKIRT;
    sc->solver.nodes = 0;
    sc->solver.max_iterations = 50;
    sc->solver.max_events = 200;
    sc->solver.max_steps = 100000;
    sc->solver.apex_eps_phi = 1e-4;
    sc->solver.march_steps = 10000;
    sc->solver.march_delta1 = 1e-2;
    sc->solver.march_delta2 = 1e-3;
    sc->solver.growth_single = 28.0;
    sc->solver.growth_budget = 6.0;
    sc->solver.step = 0.5;
    sc->solver.step_min = 1e-4;
    sc->solver.step_max = 1.0;
    sc->solver.max_cont_steps = 200;
    sc->solver.step_iterations = 10;
    sc->solver.stall_ftol = 1e-6;
    return sc;
}

void canopy_scene_free(canopy_scene *sc)
{
    if (!sc) return;
    scene_clear(sc);
    free(sc);
}

canopy_scene *canopy_scene_clone(const canopy_scene *sc)
{
    if (!sc) return NULL;
    canopy_scene *d = malloc(sizeof *d);
    if (!d) return NULL;
    *d = *sc;
    d->shape_file = d->pressure_file = NULL;
    d->shape_table = d->pressure_table = (table){0, NULL, NULL};
    if ((sc->shape_file && !(d->shape_file = dup_string(sc->shape_file))) ||
        (sc->pressure_file && !(d->pressure_file = dup_string(sc->pressure_file))) ||
        table_copy(&d->shape_table, &sc->shape_table) ||
        table_copy(&d->pressure_table, &sc->pressure_table)) {
        canopy_scene_free(d);
        return NULL;
    }
    return d;
}

const char *canopy_scene_errmsg(const canopy_scene *sc)
{
    return sc ? sc->errmsg : "";
}

double canopy_scene_load_P(const canopy_scene *sc)
{
    return sc ? sc->P : NAN;
}

/* ---- public: setting keys ----------------------------------------------------- */

int canopy_scene_set(canopy_scene *sc, const char *key, const char *value, const char *base_dir)
{
    if (!sc) return CANOPY_EINVAL;
    if (!key || !value) return set_error(sc->errmsg, CANOPY_EINVAL, "--set: missing key or value");
    const char *dot = strchr(key, '.');
    if (!dot)
        return set_error(sc->errmsg, CANOPY_EINVAL, "--set %s=%s: expected section.key", key,
                         value);
    char *section = trimmed_copy(key, (size_t)(dot - key));
    char *name = trimmed_copy(dot + 1, strlen(dot + 1));
    char *val = trimmed_copy(value, strlen(value));
    int status;
    char why[ERRMSG_LEN];
    if (!section || !name || !val) {
        status = set_error(why, CANOPY_ENOMEM, "out of memory");
    } else {
        const char *dir = base_dir ? base_dir : "";
        status = apply(sc, section, name, val, dir, strlen(dir), why);
    }
    if (status) set_error(sc->errmsg, status, "--set %s=%s: %s", key, value, why);
    free(section);
    free(name);
    free(val);
    return status;
}

/* ---- public: scene files ----------------------------------------------------- */

/* State shared by the line reader and the key handler while parsing. */
struct parse {
    FILE *f;
    const char *path;
    size_t dirlen;    /* path[0..dirlen) is the directory, with its '/' */
    canopy_scene *sc; /* receives the keys */
    char *errmsg;     /* the caller's scene message buffer */
    int lineno;       /* line most recently handed to inih */
    int status;       /* first failure of ours */
    int err_line;
};

static int known_section(const char *s)
{
    for (size_t i = 0; i < NSECTIONS; i++)
        if (strcmp(sections[i], s) == 0) return 1;
    return 0;
}

/* fgets for inih that counts lines, since Debian's inih is built without
   INI_HANDLER_LINENO. It also strips leading blanks: inih, built with
   multi-line values, would otherwise take an indented "key = value" after
   another key for a continuation of that key's value. Lines too long for
   inih's buffer, and section headers naming no known section (which inih
   reports to no handler when the section is empty), stop the parse. */
static char *read_line(char *str, int num, void *stream)
{
    struct parse *st = stream;
    if (st->status || !fgets(str, num, st->f)) return NULL;
    st->lineno++;
    size_t len = strlen(str);
    if (len == 0 || str[len - 1] != '\n') {
        int ch = getc(st->f);
        if (ch != EOF && ch != '\n') {
            st->status =
                set_error(st->errmsg, CANOPY_EINVAL, "%s:%d: line too long (at most %d characters)",
                          st->path, st->lineno, num - 2);
            st->err_line = st->lineno;
            return NULL;
        }
    }
    size_t lead = 0;
    while (lead < len && is_blank((unsigned char)str[lead]) && str[lead] != '\n')
        lead++;
    memmove(str, str + lead, len - lead + 1);

    if (str[0] == '[') {
        char *close = strchr(str, ']');
        if (close) {
            char *name = trimmed_copy(str + 1, (size_t)(close - str - 1));
            if (!name) {
                st->status = set_error(st->errmsg, CANOPY_ENOMEM, "%s:%d: out of memory", st->path,
                                       st->lineno);
            } else if (!known_section(name)) {
                char list[128];
                list_words(list, sizeof list, sections, NSECTIONS);
                st->status = set_error(st->errmsg, CANOPY_EINVAL,
                                       "%s:%d: unknown section [%s] (sections: %s)", st->path,
                                       st->lineno, name, list);
            }
            free(name);
            if (st->status) {
                st->err_line = st->lineno;
                return NULL;
            }
        }
    }
    return str;
}

static int handle_key(void *user, const char *section, const char *name, const char *value)
{
    struct parse *st = user;
    if (st->status) return 0;
    char *sec = trimmed_copy(section, strlen(section));
    char why[ERRMSG_LEN];
    int status = sec ? apply(st->sc, sec, name, value, st->path, st->dirlen, why)
                     : set_error(why, CANOPY_ENOMEM, "out of memory");
    if (status) {
        if (sec && sec[0])
            set_error(st->errmsg, status, "%s:%d: [%s] %s = %s: %s", st->path, st->lineno, sec,
                      name, value, why);
        else
            set_error(st->errmsg, status, "%s:%d: %s = %s: %s", st->path, st->lineno, name, value,
                      why);
        st->status = status;
        st->err_line = st->lineno;
    }
    free(sec);
    return status == CANOPY_SUCCESS;
}

/* The text of line n of a file, for the message about a line inih rejected. */
static void line_text(const char *path, int n, char *buf, size_t size)
{
    buf[0] = '\0';
    FILE *f = fopen(path, "r");
    if (!f) return;
    int line = 1, ch;
    size_t used = 0;
    while ((ch = getc(f)) != EOF && line <= n) {
        if (ch == '\n') {
            line++;
        } else if (line == n && used + 1 < size) {
            buf[used++] = (char)ch;
        }
    }
    buf[used] = '\0';
    fclose(f);
    size_t len = strlen(buf);
    while (len > 0 && is_blank((unsigned char)buf[len - 1]))
        buf[--len] = '\0';
}

int canopy_scene_load(canopy_scene *sc, const char *path)
{
    if (!sc) return CANOPY_EINVAL;
    if (!path || !path[0]) return set_error(sc->errmsg, CANOPY_EINVAL, "no scene file given");
    FILE *f = fopen(path, "r");
    char why[ERRMSG_LEN];
    if (!f)
        return set_error(sc->errmsg, CANOPY_EIO, "cannot open scene file '%s': %s", path,
                         errno_text(errno, why));

    /* Keys go into a copy, so that a file that fails half way leaves the
       scene as it was. */
    canopy_scene *tmp = canopy_scene_clone(sc);
    if (!tmp) {
        fclose(f);
        return set_error(sc->errmsg, CANOPY_ENOMEM, "out of memory reading '%s'", path);
    }
    const char *slash = strrchr(path, '/');
    struct parse st = {f, path, slash ? (size_t)(slash - path + 1) : 0, tmp, sc->errmsg, 0, 0, 0};
    int ret = ini_parse_stream(read_line, &st, handle_key, &st);
    int read_failed = ferror(f);
    fclose(f);

    int status = CANOPY_SUCCESS;
    if (ret > 0 && (!st.status || ret < st.err_line)) {
        /* A line inih could not parse, before any failure of ours. */
        char text[64];
        line_text(path, ret, text, sizeof text);
        status =
            set_error(sc->errmsg, CANOPY_EINVAL,
                      "%s:%d: expected '[section]' or 'key = value', got '%s'", path, ret, text);
    } else if (st.status) {
        status = st.status;
    } else if (ret == -2) {
        status = set_error(sc->errmsg, CANOPY_ENOMEM, "out of memory reading '%s'", path);
    } else if (ret != 0 || read_failed) {
        status = set_error(sc->errmsg, CANOPY_EIO, "error reading scene file '%s'", path);
    }
    if (status) {
        canopy_scene_free(tmp);
        return status;
    }
    /* Adopt the copy's contents; the caller's message buffer is kept. */
    char errmsg[ERRMSG_LEN];
    memcpy(errmsg, sc->errmsg, sizeof errmsg);
    scene_clear(sc);
    *sc = *tmp;
    memcpy(sc->errmsg, errmsg, sizeof errmsg);
    free(tmp);
    return CANOPY_SUCCESS;
}

/* ---- data files ---------------------------------------------------------------- */

/* A data file of two whitespace columns with '#' comments. lines[i] (malloc'd,
   freed by the caller) is the line number of row i, for later messages.
   label names the key ("[shape] file"), cols the columns ("z r"). */
static int read_table(const char *path, const char *label, const char *cols, table *t, int **lines,
                      char *err)
{
    t->n = 0;
    t->x = t->y = NULL;
    *lines = NULL;
    FILE *f = fopen(path, "r");
    char why[ERRMSG_LEN];
    if (!f)
        return set_error(err, CANOPY_EIO, "%s = '%s': cannot open: %s", label, path,
                         errno_text(errno, why));

    size_t cap = 0;
    int lineno = 0, status = CANOPY_SUCCESS;
    char buf[TABLE_LINE];
    while (fgets(buf, sizeof buf, f)) {
        lineno++;
        size_t len = strlen(buf);
        if (len > 0 && buf[len - 1] != '\n' && !feof(f)) {
            status = set_error(err, CANOPY_EINVAL, "%s:%d: %s: line too long", path, lineno, label);
            break;
        }
        char *hash = strchr(buf, '#');
        if (hash) *hash = '\0';
        char *p = buf;
        while (is_blank((unsigned char)*p))
            p++;
        if (*p == '\0') continue;

        double v[2];
        char *q = p, *end;
        int ok = 1;
        for (int j = 0; j < 2 && ok; j++) {
            v[j] = strtod(q, &end);
            ok = end != q && (*end == '\0' || is_blank((unsigned char)*end));
            q = end;
        }
        while (ok && is_blank((unsigned char)*q))
            q++;
        len = strlen(p);
        while (len > 0 && is_blank((unsigned char)p[len - 1]))
            p[--len] = '\0';
        if (!ok || *q) {
            status =
                set_error(err, CANOPY_EINVAL, "%s:%d: %s: expected two numbers '%s', got '%.60s'",
                          path, lineno, label, cols, p);
            break;
        }
        if (!isfinite(v[0]) || !isfinite(v[1]) || fabs(v[0]) > ABSURD || fabs(v[1]) > ABSURD) {
            status = set_error(err, CANOPY_EINVAL,
                               "%s:%d: %s: numbers must be finite and of magnitude <= " ABSURD_TEXT
                               ", got '%.60s'",
                               path, lineno, label, p);
            break;
        }
        if (t->n == cap) {
            size_t ncap = cap ? 2 * cap : 64;
            double *nx = realloc(t->x, ncap * sizeof *nx);
            if (nx) t->x = nx;
            double *ny = realloc(t->y, ncap * sizeof *ny);
            if (ny) t->y = ny;
            int *nl = realloc(*lines, ncap * sizeof *nl);
            if (nl) *lines = nl;
            if (!nx || !ny || !nl) {
                status = set_error(err, CANOPY_ENOMEM, "%s = '%s': out of memory", label, path);
                break;
            }
            cap = ncap;
        }
        t->x[t->n] = v[0];
        t->y[t->n] = v[1];
        (*lines)[t->n] = lineno;
        t->n++;
    }
    if (!status && ferror(f))
        status = set_error(err, CANOPY_EIO, "%s = '%s': read error", label, path);
    fclose(f);
    if (status) {
        table_free(t);
        free(*lines);
        *lines = NULL;
    }
    return status;
}

static int check_shape_table(const canopy_scene *sc, const int *lines, char *err)
{
    const table *t = &sc->shape_table;
    const char *path = sc->shape_file, *label = "[shape] file";
    if (t->n < 4)
        return set_error(err, CANOPY_EINVAL, "%s = '%s': needs at least 4 rows 'z r', found %zu",
                         label, path, t->n);
    if (fabs(t->x[0]) > EXACT_TOL)
        return set_error(err, CANOPY_EINVAL, "%s:%d: %s: the first z must be 0 (the skirt), got %g",
                         path, lines[0], label, t->x[0]);
    for (size_t i = 0; i < t->n; i++) {
        if (i > 0 && !(t->x[i] > t->x[i - 1]))
            return set_error(err, CANOPY_EINVAL,
                             "%s:%d: %s: z = %g does not exceed the previous z = %g "
                             "(z must increase strictly)",
                             path, lines[i], label, t->x[i], t->x[i - 1]);
        if (i + 1 < t->n && !(t->y[i] > 0))
            return set_error(err, CANOPY_EINVAL,
                             "%s:%d: %s: r = %g at z = %g: r must be positive "
                             "(only the last row, an apex, may have r = 0)",
                             path, lines[i], label, t->y[i], t->x[i]);
        if (i + 1 == t->n && t->y[i] < 0)
            return set_error(err, CANOPY_EINVAL, "%s:%d: %s: r = %g at the last row must be >= 0",
                             path, lines[i], label, t->y[i]);
    }
    /* The interpolant, not only the rows: where the rows turn sharply (a
       corner written as rows) the spline overshoots and can cross the axis
       between two rows. Its minimum on each interval is found exactly. */
    double *m = malloc(t->n * sizeof *m);
    if (!m || spline_not_a_knot(t->n, t->x, t->y, m) != CANOPY_SUCCESS) {
        free(m);
        return set_error(err, CANOPY_ENOMEM, "%s = '%s': out of memory", label, path);
    }
    int status = CANOPY_SUCCESS;
    for (size_t i = 0; i + 1 < t->n && !status; i++) {
        double zmin, rmin = spline_interval_min(t->x, t->y, m, i, &zmin);
        /* an apex: r = 0 at the last row itself, where the minimum is */
        int apex = i + 2 == t->n && t->y[i + 1] == 0.0 &&
                   zmin >= t->x[i + 1] - APEX_TOUCH * (t->x[i + 1] - t->x[i]);
        if (!(rmin > 0) && !apex)
            status = set_error(err, CANOPY_EINVAL,
                               "%s:%d: %s: the cubic spline through the rows reaches r = %.6g at "
                               "z = %.6g, between this row (z = %g) and the next (z = %g): r "
                               "must stay positive between rows (add rows there, or give the "
                               "rows as type = meridian, linear between rows)",
                               path, lines[i], label, rmin, zmin, t->x[i], t->x[i + 1]);
    }
    free(m);
    return status;
}

/* Rows (r, z) of a meridian file, from the skirt to the vent. */
static int check_meridian_rows(const canopy_scene *sc, const int *lines, char *err)
{
    const table *t = &sc->shape_table;
    const char *path = sc->shape_file, *label = "[shape] file";
    if (t->n == 0)
        return set_error(err, CANOPY_EINVAL,
                         "%s = '%s': needs at least 2 rows 'r z' (skirt to vent), found none",
                         label, path);
    if (t->n == 1)
        return set_error(err, CANOPY_EINVAL,
                         "%s:%d: %s: needs at least 2 rows 'r z' (skirt to vent), found 1", path,
                         lines[0], label);
    for (size_t i = 0; i < t->n; i++) {
        double r = t->x[i], z = t->y[i];
        if (i > 0 && r == t->x[i - 1] && z == t->y[i - 1])
            return set_error(err, CANOPY_EINVAL,
                             "%s:%d: %s: the row r = %g, z = %g repeats the previous row "
                             "(consecutive rows must differ)",
                             path, lines[i], label, r, z);
        if (i + 1 < t->n && !(r > 0))
            return set_error(err, CANOPY_EINVAL,
                             "%s:%d: %s: r = %g at z = %g: r must be positive "
                             "(only the last row, a canopy without a vent, may have r = 0)",
                             path, lines[i], label, r, z);
        if (i + 1 == t->n && r < 0)
            return set_error(err, CANOPY_EINVAL, "%s:%d: %s: r = %g at the last row must be >= 0",
                             path, lines[i], label, r);
    }
    return CANOPY_SUCCESS;
}

static int check_pressure_table(const canopy_scene *sc, const int *lines, char *err)
{
    const table *t = &sc->pressure_table;
    const char *path = sc->pressure_file, *label = "[pressure] table";
    if (t->n < 2)
        return set_error(err, CANOPY_EINVAL, "%s = '%s': needs at least 2 rows 'chi f', found %zu",
                         label, path, t->n);
    if (fabs(t->x[0]) > EXACT_TOL)
        return set_error(err, CANOPY_EINVAL,
                         "%s:%d: %s: the first chi must be 0 (the table must cover [0, 1]), "
                         "got %g",
                         path, lines[0], label, t->x[0]);
    int nonzero = 0;
    for (size_t i = 0; i < t->n; i++) {
        if (i > 0 && !(t->x[i] > t->x[i - 1]))
            return set_error(err, CANOPY_EINVAL,
                             "%s:%d: %s: chi = %g does not exceed the previous chi = %g "
                             "(chi must increase strictly)",
                             path, lines[i], label, t->x[i], t->x[i - 1]);
        if (t->y[i] < 0)
            return set_error(err, CANOPY_EINVAL, "%s:%d: %s: f = %g at chi = %g must be >= 0", path,
                             lines[i], label, t->y[i], t->x[i]);
        nonzero |= t->y[i] > 0;
    }
    if (fabs(t->x[t->n - 1] - 1.0) > EXACT_TOL)
        return set_error(err, CANOPY_EINVAL,
                         "%s:%d: %s: the last chi must be 1 (the table must cover [0, 1]), "
                         "got %g",
                         path, lines[t->n - 1], label, t->x[t->n - 1]);
    if (!nonzero)
        return set_error(err, CANOPY_EINVAL, "%s = '%s': f is zero everywhere", label, path);
    return CANOPY_SUCCESS;
}

/* ---- the spline of type = table (geometry.c interpolates with it) ---------- */

/* The not-a-knot conditions eliminate m[0] and m[n-1] from the first and
   last interior equations; the rest is a tridiagonal solve. */
int spline_not_a_knot(size_t n, const double *x, const double *y, double *km)
{
    size_t m = n - 2;
    double *h = malloc((n - 1) * sizeof *h);
    double *lo = malloc(m * sizeof *lo), *di = malloc(m * sizeof *di);
    double *up = malloc(m * sizeof *up), *rhs = malloc(m * sizeof *rhs);
    if (!h || !lo || !di || !up || !rhs) {
        free(h), free(lo), free(di), free(up), free(rhs);
        return CANOPY_ENOMEM;
    }
    for (size_t i = 0; i + 1 < n; i++)
        h[i] = x[i + 1] - x[i];
    for (size_t k = 0; k < m; k++) {
        size_t i = k + 1;
        lo[k] = h[i - 1];
        di[k] = 2.0 * (h[i - 1] + h[i]);
        up[k] = h[i];
        rhs[k] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1]);
    }
    /* km[0] = (1 + h0/h1) km[1] - (h0/h1) km[2], and mirrored at the end */
    double q0 = h[0] / h[1], q1 = h[n - 2] / h[n - 3];
    di[0] += h[0] * (1.0 + q0);
    up[0] -= h[0] * q0;
    di[m - 1] += h[n - 2] * (1.0 + q1);
    lo[m - 1] -= h[n - 2] * q1;
    for (size_t k = 1; k < m; k++) { /* Thomas algorithm */
        double w = lo[k] / di[k - 1];
        di[k] -= w * up[k - 1];
        rhs[k] -= w * rhs[k - 1];
    }
    km[m] = rhs[m - 1] / di[m - 1];
    for (size_t k = m - 1; k-- > 0;)
        km[k + 1] = (rhs[k] - up[k] * km[k + 2]) / di[k];
    km[0] = (1.0 + q0) * km[1] - q0 * km[2];
    km[n - 1] = (1.0 + q1) * km[n - 2] - q1 * km[n - 3];
    free(h), free(lo), free(di), free(up), free(rhs);
    return CANOPY_SUCCESS;
}

/* The cubic of interval i at z, with its first and second derivatives. */
void spline_cubic(const double *x, const double *y, const double *m, size_t i, double z, double *r,
                  double *rz, double *rzz)
{
    double h = x[i + 1] - x[i];
    double A = (x[i + 1] - z) / h, B = (z - x[i]) / h;
    double m0 = m[i], m1 = m[i + 1];
    if (r)
        *r = A * y[i] + B * y[i + 1] + ((A * A * A - A) * m0 + (B * B * B - B) * m1) * h * h / 6.0;
    if (rz)
        *rz = (y[i + 1] - y[i]) / h - (3.0 * A * A - 1.0) * h * m0 / 6.0 +
              (3.0 * B * B - 1.0) * h * m1 / 6.0;
    if (rzz) *rzz = A * m0 + B * m1;
}

double spline_interval_min(const double *x, const double *y, const double *m, size_t i,
                           double *xmin)
{
    /* dr/dB, B = (z - x_i) / h in [0, 1], is the quadratic qa B^2 + qb B + qc */
    double h = x[i + 1] - x[i], h2 = h * h;
    double qa = 0.5 * h2 * (m[i + 1] - m[i]), qb = h2 * m[i];
    double qc = (y[i + 1] - y[i]) - h2 * (2.0 * m[i] + m[i + 1]) / 6.0;
    double cand[4] = {0.0, 1.0, -1.0, -1.0};
    if (qa != 0.0) {
        double disc = qb * qb - 4.0 * qa * qc;
        if (disc >= 0.0) {
            /* the cancellation-free pair of roots */
            double q = -0.5 * (qb + copysign(sqrt(disc), qb));
            cand[2] = q / qa;
            if (q != 0.0) cand[3] = qc / q;
        }
    } else if (qb != 0.0) {
        cand[2] = -qc / qb;
    }
    double best = HUGE_VAL, where = x[i];
    for (int k = 0; k < 4; k++) {
        if (!(cand[k] >= 0.0 && cand[k] <= 1.0)) continue;
        double z = x[i] + cand[k] * h, r = k == 0 ? y[i] : k == 1 ? y[i + 1] : NAN;
        if (k >= 2) spline_cubic(x, y, m, i, z, &r, NULL, NULL);
        if (r < best) best = r, where = k == 1 ? x[i + 1] : z;
    }
    if (xmin) *xmin = where;
    return best;
}

/* ---- validation ---------------------------------------------------------------- */

/* r(z) of an analytic shape; the ellipse is clamped to r = 0 just outside its
   ends, where rounding puts a top that lies exactly on the tip. */
static double shape_r(const canopy_scene *sc, double z)
{
    if (sc->shape_type == SHAPE_PARABOLA) return (sc->a * z + sc->b) * z + sc->c;
    double q = (z - sc->z0) / sc->c;
    double u = 1.0 - q * q;
    return sc->R * sqrt(u > 0 ? u : 0.0);
}

static int check_analytic_shape(const canopy_scene *sc, char *err)
{
    const char *type = word_of(shape_words, SHAPE_PARABOLA, sc->shape_type);
    const char *need = sc->shape_type == SHAPE_PARABOLA ? "a" : "R";
    double vals[3] = {sc->shape_type == SHAPE_PARABOLA ? sc->a : sc->R,
                      sc->shape_type == SHAPE_PARABOLA ? sc->b : sc->z0, sc->c};
    const char *names[3] = {need, sc->shape_type == SHAPE_PARABOLA ? "b" : "z0", "c"};
    for (int i = 0; i < 3; i++)
        if (isnan(vals[i]))
            return set_error(err, CANOPY_EINVAL, "[shape] %s is required for type = %s", names[i],
                             type);
    if (isnan(sc->height))
        return set_error(err, CANOPY_EINVAL, "[shape] height is required for type = %s", type);
    double Z = sc->height;
    if (sc->shape_type == SHAPE_ELLIPSE) {
        double tol = EXACT_TOL * fmax(1.0, sc->c);
        if (!(sc->R > 0) || !(sc->c > 0))
            return set_error(err, CANOPY_EINVAL, "[shape] R = %g and c = %g must be positive",
                             sc->R, sc->c);
        if (sc->z0 > sc->c + tol)
            return set_error(err, CANOPY_EINVAL,
                             "[shape] z0 = %g must not exceed c = %g "
                             "(the skirt z = 0 must lie on the ellipse)",
                             sc->z0, sc->c);
        if (Z - sc->z0 > sc->c + tol)
            return set_error(err, CANOPY_EINVAL,
                             "[shape] height = %g must not exceed z0 + c = %g "
                             "(the top must lie on the ellipse)",
                             Z, sc->z0 + sc->c);
    }
    for (int i = 0; i < SHAPE_GRID; i++) {
        double z = Z * i / SHAPE_GRID, r = shape_r(sc, z);
        if (!(r > 0))
            return set_error(err, CANOPY_EINVAL,
                             "[shape] type = %s: r(%g) = %g, but r must be positive on "
                             "[0, height)",
                             type, z, r);
    }
    if (sc->shape_type == SHAPE_PARABOLA && sc->a != 0) {
        /* A dip between grid points can only be at the vertex. */
        double zv = -sc->b / (2 * sc->a);
        if (zv > 0 && zv < Z * (1 - 1e-9) && !(shape_r(sc, zv) > 0))
            return set_error(err, CANOPY_EINVAL,
                             "[shape] type = parabola: r(%g) = %g, but r must be positive on "
                             "[0, height)",
                             zv, shape_r(sc, zv));
    }
    double rZ = shape_r(sc, Z);
    if (rZ < -EXACT_TOL * fmax(1.0, shape_r(sc, 0)))
        return set_error(err, CANOPY_EINVAL,
                         "[shape] height = %g: r(height) = %g < 0 (the top may be an apex, "
                         "r = 0, but not beyond)",
                         Z, rZ);
    return CANOPY_SUCCESS;
}

/* flat, cone and extended_skirt: the keys of the type, the vent inside the
   skirt and, for the extended skirt, a skirt radius r(0) > 0. */
static int check_knot_shape(const canopy_scene *sc, char *err)
{
    const char *type = word_of(shape_words, SHAPE_PARABOLA, sc->shape_type);
    const char *names[4] = {"radius", "vent", "angle", "skirt_length"};
    double vals[4] = {sc->radius, sc->vent, sc->angle, sc->skirt_length};
    int nreq = 2;
    if (sc->shape_type == SHAPE_CONE) nreq = 3;
    if (sc->shape_type == SHAPE_EXTENDED_SKIRT) {
        names[2] = "skirt_length", vals[2] = sc->skirt_length;
        names[3] = "skirt_angle", vals[3] = sc->skirt_angle;
        nreq = 4;
    }
    for (int i = 0; i < nreq; i++)
        if (isnan(vals[i]))
            return set_error(err, CANOPY_EINVAL, "[shape] %s is required for type = %s", names[i],
                             type);
    if (!(sc->vent < sc->radius))
        return set_error(err, CANOPY_EINVAL,
                         "[shape] vent = %g must be smaller than radius = %g (type = %s)", sc->vent,
                         sc->radius, type);
    if (sc->shape_type == SHAPE_EXTENDED_SKIRT) {
        double r0 = sc->radius - sc->skirt_length * sin(sc->skirt_angle * M_PI / 180.0);
        if (!(r0 > 0))
            return set_error(err, CANOPY_EINVAL,
                             "[shape] skirt_length = %g at skirt_angle = %g puts the skirt at r = "
                             "%g: radius - skirt_length sin(skirt_angle) must be positive",
                             sc->skirt_length, sc->skirt_angle, r0);
    }
    return CANOPY_SUCCESS;
}

/* A user curve must evaluate and keep r > 0 on [t0, t1] (a hole at the top:
   an apex needs the built-in ellipse). */
static int check_user_shape(const canopy_scene *sc, double *r0, char *err)
{
    const int n = 2000;
    for (int i = 0; i <= n; i++) {
        double t = sc->shape_t0 + (sc->shape_t1 - sc->shape_t0) * i / n, x[2], dx[2], ddx[2];
        if (sc->shape_fn(t, x, dx, ddx, sc->shape_user) != 0 || !isfinite(x[0]) ||
            !isfinite(x[1]) || !isfinite(dx[0]) || !isfinite(dx[1]))
            return set_error(err, CANOPY_EINVAL, "user shape: cannot evaluate at t = %g", t);
        if (!(x[1] > 0.0))
            return set_error(err, CANOPY_EINVAL,
                             "user shape: r(t = %g) = %g, but r must be positive on [t0, t1]", t,
                             x[1]);
        if (!(hypot(dx[0], dx[1]) > 0.0))
            return set_error(err, CANOPY_EINVAL, "user shape: x'(t = %g) = 0 (not regular)", t);
        if (i == 0) *r0 = x[1];
    }
    return CANOPY_SUCCESS;
}

static int check_material(const canopy_scene *sc, char *err)
{
    const char *names[4] = {"Es_h", "Etheta_h", "nu_s", "nu_theta"};
    double v[4] = {sc->Es_h, sc->Etheta_h, sc->nu_s, sc->nu_theta};
    int given = 0;
    for (int i = 0; i < 4; i++)
        given += !isnan(v[i]);
    if (given == 0) return CANOPY_SUCCESS;
    for (int i = 0; i < 4; i++)
        if (isnan(v[i]))
            return set_error(err, CANOPY_EINVAL,
                             "[material] %s is missing: the orthotropic moduli Es_h, Etheta_h, "
                             "nu_s, nu_theta must be given all together or not at all",
                             names[i]);
    if (!(sc->nu_s * sc->nu_theta < 1))
        return set_error(err, CANOPY_EINVAL, "[material] nu_s * nu_theta = %g must be < 1",
                         sc->nu_s * sc->nu_theta);
    return CANOPY_SUCCESS;
}

int canopy_scene_validate(canopy_scene *sc)
{
    if (!sc) return CANOPY_EINVAL;
    char *err = sc->errmsg;

    /* A height equal to the last z of the table read last time was our own
       default (or agreed with it): let it follow a changed file rather than
       fail, so that validating again after --set shape.file works. */
    double prev_top = sc->shape_table.n ? sc->shape_table.x[sc->shape_table.n - 1] : NAN;
    table_free(&sc->shape_table);
    table_free(&sc->pressure_table);

    if (sc->shape_type == SHAPE_NONE) {
        char list[256];
        list_words(list, sizeof list, shape_words, SIZE_MAX);
        return set_error(err, CANOPY_EINVAL, "[shape] type is required (one of %s)", list);
    }
    if (isnan(sc->L)) return set_error(err, CANOPY_EINVAL, "[cords] length is required");

    int status;
    double r0 = NAN;
    if (sc->shape_type == SHAPE_USER) {
        if ((status = check_user_shape(sc, &r0, err))) return status;
    } else if (sc->shape_type == SHAPE_TABLE) {
        if (!sc->shape_file)
            return set_error(err, CANOPY_EINVAL, "[shape] file is required for type = table");
        int *lines;
        status = read_table(sc->shape_file, "[shape] file", "z r", &sc->shape_table, &lines, err);
        if (!status) status = check_shape_table(sc, lines, err);
        free(lines);
        if (status) {
            table_free(&sc->shape_table);
            return status;
        }
        double top = sc->shape_table.x[sc->shape_table.n - 1];
        if (isnan(sc->height) || sc->height == prev_top) {
            sc->height = top;
        } else if (fabs(sc->height - top) > EXACT_TOL * fmax(1.0, fabs(top))) {
            set_error(err, CANOPY_EINVAL,
                      "[shape] height = %g does not match the last z = %g of '%s' "
                      "(leave height out to use the table's)",
                      sc->height, top, sc->shape_file);
            table_free(&sc->shape_table);
            return CANOPY_EINVAL;
        }
        r0 = sc->shape_table.y[0];
    } else if (sc->shape_type == SHAPE_MERIDIAN) {
        if (!sc->shape_file)
            return set_error(err, CANOPY_EINVAL, "[shape] file is required for type = meridian");
        int *lines;
        status = read_table(sc->shape_file, "[shape] file", "r z", &sc->shape_table, &lines, err);
        if (!status) status = check_meridian_rows(sc, lines, err);
        free(lines);
        if (status) {
            table_free(&sc->shape_table);
            return status;
        }
    } else if (sc->shape_type == SHAPE_FLAT || sc->shape_type == SHAPE_CONE ||
               sc->shape_type == SHAPE_EXTENDED_SKIRT) {
        if ((status = check_knot_shape(sc, err))) return status;
    } else {
        if ((status = check_analytic_shape(sc, err))) return status;
        r0 = shape_r(sc, 0);
    }

    /* The knot shapes (r0 left NAN) need only L > 0: a wrinkled skirt has
       lambda_theta0 < 1, so cords as long as the skirt radius, or shorter,
       can hold a flat canopy; whether they do is the solver's to find. */
    if (!isnan(r0) && !(sc->L > r0))
        status = set_error(err, CANOPY_EINVAL,
                           "[cords] length = %g must exceed the skirt radius r(0) = %g", sc->L, r0);
    if (!status) status = check_material(sc, err);
    if (!status && sc->distribution == PRES_TABLE) {
        if (!sc->pressure_file) {
            status = set_error(err, CANOPY_EINVAL,
                               "[pressure] table is required for distribution = table");
        } else {
            int *lines;
            status = read_table(sc->pressure_file, "[pressure] table", "chi f", &sc->pressure_table,
                                &lines, err);
            if (!status) status = check_pressure_table(sc, lines, err);
            free(lines);
        }
    }
    if (status) {
        table_free(&sc->shape_table);
        table_free(&sc->pressure_table);
    }
    return status;
}

/* ---- user-supplied models ------------------------------------------------------ */

int canopy_scene_set_shape(canopy_scene *sc, canopy_shape_fn fn, double t0, double t1, void *user)
{
    if (!sc) return CANOPY_EINVAL;
    if (!fn || !isfinite(t0) || !isfinite(t1) || !(t1 > t0))
        return set_error(sc->errmsg, CANOPY_EINVAL,
                         "user shape: needs a function and t0 < t1 (got [%g, %g])", t0, t1);
    sc->shape_type = SHAPE_USER;
    sc->shape_fn = fn, sc->shape_t0 = t0, sc->shape_t1 = t1, sc->shape_user = user;
    return CANOPY_SUCCESS;
}

int canopy_scene_set_pressure(canopy_scene *sc, canopy_pressure_fn fn, void *user)
{
    if (!sc) return CANOPY_EINVAL;
    if (!fn) return set_error(sc->errmsg, CANOPY_EINVAL, "user pressure: needs a function");
    /* f >= 0 and not identically 0, checked on a grid */
    double fmax_ = 0.0;
    for (int i = 0; i <= 1000; i++) {
        double f = fn(i / 1000.0, user);
        if (!(f >= 0.0) || !isfinite(f))
            return set_error(sc->errmsg, CANOPY_EINVAL,
                             "user pressure: f(%g) = %g must be finite and >= 0", i / 1000.0, f);
        fmax_ = fmax(fmax_, f);
    }
    if (!(fmax_ > 0.0))
        return set_error(sc->errmsg, CANOPY_EINVAL, "user pressure: f is zero everywhere");
    sc->distribution = PRES_USER;
    sc->pressure_fn = fn, sc->pressure_user = user;
    return CANOPY_SUCCESS;
}

int canopy_scene_set_material(canopy_scene *sc, const canopy_material_law *law)
{
    if (!sc) return CANOPY_EINVAL;
    if (!law || !law->taut || !law->wrinkled || !(law->modulus > 0.0) || !isfinite(law->modulus))
        return set_error(sc->errmsg, CANOPY_EINVAL,
                         "user material: needs taut and wrinkled functions and a modulus > 0");
    sc->model = MAT_USER;
    sc->law = *law;
    return CANOPY_SUCCESS;
}
