/*
 * canopy: the command-line tool. Reads a scene file, applies --set overrides
 * and runs one of five commands: solve (one load), sweep (incremental
 * loading over a range of loads), reaction (the ring reaction R against a
 * trial pressure, the paper's Fig. 3), critical (the loads at which a
 * wrinkle zone appears or vanishes) and batch (cold solves of many scene
 * files on several threads, one JSON line each). This is the only file of
 * the project that prints to the terminal or decides an exit status; the
 * library only returns status codes and keeps the message of its last
 * failure.
 *
 * Output files are written to FILE.tmp.XXXXXX in the same directory and
 * renamed over FILE once complete, so a reader never sees half a file (a
 * FILE that is not a regular file, such as /dev/null, is written directly).
 */
#define _POSIX_C_SOURCE 200809L

#include "canopy.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#if defined(__GNUC__)
#define PRINTF_LIKE(a, b) __attribute__((format(printf, a, b)))
#else
#define PRINTF_LIKE(a, b)
#endif

/* Exit statuses, as documented in --help. */
enum {
    EXIT_OK = 0,
    EXIT_USAGE = 1,  /* bad command line */
    EXIT_INPUT = 2,  /* invalid or unsupported scene, bad --set */
    EXIT_SOLVE = 3,  /* no convergence, integration breakdown */
    EXIT_OUTPUT = 4, /* an output could not be written */
    EXIT_OTHER = 5   /* out of memory, anything unexpected */
};

/* Points of the meridian written by solve --profile. */
#define PROFILE_POINTS 500

/* ------------------------------------------------------------------------ */
/* Help                                                                     */

static const char usage_head[] =
    "usage: canopy solve SCENE [--set SECTION.KEY=VALUE]... [--json] [--profile FILE] [--quiet]\n"
    "                          [--verify]\n"
    "       canopy sweep SCENE --loads FROM:TO:N [--log] [--out FILE] [--set ...] [--quiet]\n"
    "       canopy sweep SCENE --vary SECTION.KEY=FROM:TO:N [--log] [--out FILE] [--set ...]\n"
    "       canopy reaction SCENE --pressures FROM:TO:N [--out FILE] [--set ...]\n"
    "       canopy critical SCENE [--loads FROM:TO] [--json] [--set ...]\n"
    "       canopy batch SCENE... [--jobs N] [--out FILE] [--set ...] [--verify] [--quiet]\n"
    "       canopy --help | --version\n"
    "\n"
    "Steady shape, stress resultants and wrinkle zones of an axisymmetric parachute\n"
    "canopy described by the INI scene file SCENE (nondimensional units).\n";

static const char usage_common[] =
    "\n"
    "options of every command:\n"
    "  --set SECTION.KEY=VALUE  override one scene key after SCENE is read (repeatable;\n"
    "                           relative paths are taken from the working directory)\n"
    "  -h, --help               show this help and exit\n";

static const char usage_solve[] =
    "\n"
    "solve SCENE: solves at the scene's load (load.P) and prints a summary.\n"
    "  --json          print one JSON object instead (also on failure: status, message)\n"
    "  --profile FILE  write the meridian (500 or more points) as columns:\n"
    "                  # s z r zbar rbar phibar N_s N_theta lambda_s lambda_theta wrinkled\n"
    "  --quiet         print no summary (errors and --json output are still printed)\n"
    "  --verify        check the solution a posteriori (re-integrates the meridian between\n"
    "                  profile points at rtol/100): print its defect, and report the solve\n"
    "                  as failed (exit 3) when the defect exceeds 100 rtol\n";

static const char usage_sweep[] =
    "\n"
    "sweep SCENE: solves at N loads by incremental loading, one row per load:\n"
    "  # P p lambda_theta0 wrinkle_fraction max_Ns max_Ntheta max_lambda_s\n"
    "    max_lambda_theta top_height max_rbar zones s_B1 s_D1 s_B2 s_D2 ...\n"
    "  (missing zone endpoints are nan; a failed load is a '# failed' comment line)\n"
    "  --loads FROM:TO:N  N >= 1 loads from FROM to TO, both > 0, uniformly spaced\n"
    "  --vary SECTION.KEY=FROM:TO:N\n"
    "                     instead of loads: N >= 1 values of one numeric scene key, each\n"
    "                     solved at the scene's load.P starting from the solution at the\n"
    "                     value before; the first column is the key's value (the header\n"
    "                     names the key), then the columns above\n"
    "  --log              space the loads (values) geometrically instead (FROM, TO > 0)\n"
    "  --out FILE         write the table to FILE instead of standard output (FILE -:\n"
    "                     standard output)\n"
    "  --quiet            show no progress (shown only when standard error is a terminal)\n";

static const char usage_reaction[] =
    "\n"
    "reaction SCENE: the ring reaction R(p_trial) at the scene's load (paper Fig. 3):\n"
    "  # p_trial R lambda_theta0\n"
    "  --pressures FROM:TO:N  N >= 1 trial pressures uniformly spaced from FROM to TO\n"
    "  --out FILE             write the table to FILE instead of standard output (FILE -:\n"
    "                         standard output)\n";

static const char usage_critical[] =
    "\n"
    "critical SCENE: the loads at which a wrinkle zone appears or vanishes, one row each:\n"
    "  # P s event\n"
    "  (s: where the zone is born or dies; event: appears or vanishes as P increases)\n"
    "  --loads FROM:TO  the range searched, 0 < FROM < TO (default 0.001:5)\n"
    "  --json           print {\"critical_loads\": [{\"load\", \"s\", \"event\"}, ...]} instead\n"
    "  (a failed solve is reported on standard error and exits 3; the critical loads\n"
    "  found elsewhere in the range are still printed)\n";

static const char usage_batch[] =
    "\n"
    "batch SCENE...: solves every SCENE at its own load.P (cold, --set applied to each)\n"
    "  and writes JSON Lines: one object per SCENE, in the order given, with \"scene\"\n"
    "  (the file name) and then the fields of solve --json; a scene that cannot be read\n"
    "  or solved is a line with its status and message, and the others still run\n"
    "  --jobs N    solve on N threads (default 1; 0 or auto: one per online CPU)\n"
    "  --out FILE  write the lines to FILE instead of standard output (FILE -: standard\n"
    "              output)\n"
    "  --verify    check every solution a posteriori, as solve --verify does\n"
    "  --quiet     show no progress (shown only when standard error is a terminal and\n"
    "              the lines go elsewhere)\n"
    "  exit status: the first that applies of 4 (the output could not be written),\n"
    "  5 (out of memory), 2 (some scene was invalid input), 3 (some scene failed to\n"
    "  solve), 0\n";

static const char usage_exit[] =
    "\n"
    "Output files are written to FILE.tmp.XXXXXX and renamed over FILE when complete\n"
    "(a FILE that is not a regular file, such as /dev/null, is written directly).\n"
    "\n"
    "exit status:\n"
    "  0  success\n"
    "  1  usage error: unknown command or option, missing or malformed argument\n"
    "  2  invalid input: scene file missing, unreadable or invalid, bad --set, or a\n"
    "     scene this version does not support\n"
    "  3  solve failure: no convergence, or the meridian integration broke down (sweep,\n"
    "     reaction, critical, batch: at least one point or scene failed; the other rows\n"
    "     are still written)\n"
    "  4  an output file or standard output could not be written\n"
    "  5  anything else (out of memory, unexpected failure)\n";

/* ------------------------------------------------------------------------ */
/* Messages                                                                 */

/* Prints one line "canopy: ..." on stderr; line breaks in the text (a
   library message, a file name) become spaces so that it stays one line. */
static void PRINTF_LIKE(1, 2) errorf(const char *fmt, ...)
{
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    for (char *c = buf; *c; c++)
        if (*c == '\n' || *c == '\r') *c = ' ';
    fprintf(stderr, "canopy: %s\n", buf);
}

/* The exit status for a library status code. Unsupported scenes are input
   this version rejects, so they share status 2 with invalid input. */
static int exit_status(int status)
{
    switch (status) {
    case CANOPY_SUCCESS:
        return EXIT_OK;
    case CANOPY_EINVAL:
    case CANOPY_EIO:
    case CANOPY_EUNSUPPORTED:
        return EXIT_INPUT;
    case CANOPY_ENOCONV:
    case CANOPY_EINTEGRATE:
    case CANOPY_ESUNDIALS:
    case CANOPY_ELIMIT:
        return EXIT_SOLVE;
    default:
        return EXIT_OTHER;
    }
}

/* The word of a critical event. */
static const char *event_word(int event)
{
    return event == CANOPY_EVENT_LIMIT ? "limit" : event > 0 ? "appears" : "vanishes";
}

/* A library message, or the generic text of the status when it is empty. */
static const char *message_or(const char *msg, int status)
{
    return msg && *msg ? msg : canopy_strerror(status);
}

/* ------------------------------------------------------------------------ */
/* Command line                                                             */

enum {
    OPT_SET = 1 << 0,
    OPT_JSON = 1 << 1,
    OPT_PROFILE = 1 << 2,
    OPT_QUIET = 1 << 3,
    OPT_LOADS = 1 << 4,
    OPT_LOG = 1 << 5,
    OPT_OUT = 1 << 6,
    OPT_PRESSURES = 1 << 7,
    OPT_VERIFY = 1 << 8,
    OPT_VARY = 1 << 9,
    OPT_JOBS = 1 << 10,
    OPT_SCENES = 1 << 11 /* not an option: the command takes several SCENEs */
};

static const struct {
    const char *name;
    unsigned flag;
    int has_arg;
} option_table[] = {
    {"--set", OPT_SET, 1},     {"--json", OPT_JSON, 0},           {"--profile", OPT_PROFILE, 1},
    {"--quiet", OPT_QUIET, 0}, {"--loads", OPT_LOADS, 1},         {"--log", OPT_LOG, 0},
    {"--out", OPT_OUT, 1},     {"--pressures", OPT_PRESSURES, 1}, {"--verify", OPT_VERIFY, 0},
    {"--vary", OPT_VARY, 1},   {"--jobs", OPT_JOBS, 1},
};

/* The parsed command line of one command. Strings point into argv. */
typedef struct {
    const char *command;
    const char *scene;   /* the first of scenes */
    const char **scenes; /* batch: all of them */
    size_t nscenes;
    const char **sets; /* "section.key=value" */
    size_t nsets;
    int json, quiet, log, verify;
    const char *profile, *out, *loads, *pressures, *vary, *jobs;
} options;

/* Stores one option; value is NULL for flags. */
static void store_option(options *o, unsigned flag, const char *value)
{
    switch (flag) {
    case OPT_SET:
        o->sets[o->nsets++] = value;
        break;
    case OPT_JSON:
        o->json = 1;
        break;
    case OPT_PROFILE:
        o->profile = value;
        break;
    case OPT_QUIET:
        o->quiet = 1;
        break;
    case OPT_LOADS:
        o->loads = value;
        break;
    case OPT_LOG:
        o->log = 1;
        break;
    case OPT_OUT:
        o->out = strcmp(value, "-") == 0 ? NULL : value; /* -: standard output */
        break;
    case OPT_PRESSURES:
        o->pressures = value;
        break;
    case OPT_VERIFY:
        o->verify = 1;
        break;
    case OPT_VARY:
        o->vary = value;
        break;
    case OPT_JOBS:
        o->jobs = value;
        break;
    default:
        break;
    }
}

#define HELP_ASKED (-1)

/* Parses argv[first..argc-1] for a command accepting the options in
   `allowed`. Accepts "--opt VALUE" and "--opt=VALUE"; "--" ends the options.
   Returns 0, HELP_ASKED, or EXIT_USAGE after printing why.
   o->sets and o->scenes must have room for argc entries. */
static int parse_options(options *o, int argc, char **argv, int first, unsigned allowed)
{
    int no_more_options = 0;
    for (int i = first; i < argc; i++) {
        const char *arg = argv[i];
        if (no_more_options || arg[0] != '-' || strcmp(arg, "-") == 0) {
            if (o->scene && !(allowed & OPT_SCENES)) {
                errorf("unexpected argument '%s' (%s takes one SCENE)", arg, o->command);
                return EXIT_USAGE;
            }
            if (!o->scene) o->scene = arg;
            o->scenes[o->nscenes++] = arg;
            continue;
        }
        if (strcmp(arg, "--") == 0) {
            no_more_options = 1;
            continue;
        }
        if (strcmp(arg, "-h") == 0 || strcmp(arg, "--help") == 0) return HELP_ASKED;
        const char *eq = strchr(arg, '=');
        size_t len = eq ? (size_t)(eq - arg) : strlen(arg);
        size_t k = 0, n = sizeof option_table / sizeof option_table[0];
        while (k < n && !(strlen(option_table[k].name) == len &&
                          strncmp(option_table[k].name, arg, len) == 0))
            k++;
        if (k == n || !(option_table[k].flag & allowed & ~(unsigned)OPT_SCENES)) {
            errorf("unknown option '%.*s' for %s (see canopy %s --help)", (int)len, arg, o->command,
                   o->command);
            return EXIT_USAGE;
        }
        const char *value = NULL;
        if (option_table[k].has_arg) {
            if (eq) {
                value = eq + 1;
            } else if (i + 1 < argc) {
                value = argv[++i];
            } else {
                errorf("option %s needs an argument", option_table[k].name);
                return EXIT_USAGE;
            }
        } else if (eq) {
            errorf("option %s takes no argument", option_table[k].name);
            return EXIT_USAGE;
        }
        if (option_table[k].flag == OPT_SET && (!strchr(value, '=') || value[0] == '=')) {
            errorf("--set '%s' must be SECTION.KEY=VALUE", value);
            return EXIT_USAGE;
        }
        store_option(o, option_table[k].flag, value);
    }
    if (!o->scene) {
        errorf("%s needs %s SCENE file (see canopy %s --help)", o->command,
               allowed & OPT_SCENES ? "at least one" : "a", o->command);
        return EXIT_USAGE;
    }
    return 0;
}

/* Strict number parsing: the whole string, no leading blanks, finite. */
static int parse_double(const char *text, double *x)
{
    char *end;
    if (*text == '\0' || isspace((unsigned char)*text)) return -1;
    errno = 0;
    *x = strtod(text, &end);
    return *end == '\0' && errno != ERANGE && isfinite(*x) ? 0 : -1;
}

static int parse_long(const char *text, long *x)
{
    char *end;
    if (*text == '\0' || isspace((unsigned char)*text)) return -1;
    errno = 0;
    *x = strtol(text, &end, 10);
    return *end == '\0' && errno != ERANGE ? 0 : -1;
}

/* Parses FROM:TO:N (option names the option in messages) into an allocated
   array of N values, uniform or geometric. positive requires FROM, TO > 0.
   Returns 0, EXIT_USAGE or EXIT_OTHER after printing why. */
static int parse_range(const char *option, const char *text, int positive, int geometric,
                       double **values, size_t *count)
{
    char buf[256];
    double from, to;
    long n;
    char *c1, *c2;
    if (strlen(text) >= sizeof buf || !(c1 = strchr(strcpy(buf, text), ':')) ||
        !(c2 = strchr(c1 + 1, ':')) || strchr(c2 + 1, ':')) {
        errorf("%s '%s' must be FROM:TO:N", option, text);
        return EXIT_USAGE;
    }
    *c1 = *c2 = '\0';
    if (parse_double(buf, &from) || parse_double(c1 + 1, &to)) {
        errorf("%s '%s': FROM and TO must be finite numbers", option, text);
        return EXIT_USAGE;
    }
    if (parse_long(c2 + 1, &n) || n < 1) {
        errorf("%s '%s': N must be an integer >= 1", option, text);
        return EXIT_USAGE;
    }
    if (positive && !(from > 0 && to > 0)) {
        errorf("%s '%s': FROM and TO must be positive", option, text);
        return EXIT_USAGE;
    }
    double *v = (size_t)n <= (size_t)-1 / sizeof *v ? malloc((size_t)n * sizeof *v) : NULL;
    if (!v) {
        errorf("%s '%s': out of memory for %ld points", option, text, n);
        return EXIT_OTHER;
    }
    for (long i = 0; i < n; i++) {
        double t = n > 1 ? (double)i / (double)(n - 1) : 0.0;
        v[i] = geometric ? from * pow(to / from, t) : from + (to - from) * t;
    }
    if (n > 1) v[n - 1] = to; /* exact end point despite rounding */
    *values = v;
    *count = (size_t)n;
    return 0;
}

/* ------------------------------------------------------------------------ */
/* Output files                                                             */

/* An output being written: standard output (path NULL), a temporary file
   that output_commit renames over path, or (tmp NULL) a path that is not a
   regular file, such as /dev/null or a named pipe, written directly: a
   rename would replace it. */
typedef struct {
    const char *path;
    char *tmp;
    FILE *fp;
} output;

/* Opens path for writing through a temporary in the same directory, or
   standard output when path is NULL. Returns 0 or an exit status. */
static int output_open(output *out, const char *path)
{
    static const char suffix[] = ".tmp.XXXXXX";
    out->path = path;
    out->tmp = NULL;
    out->fp = stdout;
    if (!path) return 0;
    struct stat st;
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
        if (!(out->fp = fopen(path, "w"))) {
            errorf("cannot write '%s': %s", path, strerror(errno));
            out->fp = stdout;
            return EXIT_OUTPUT;
        }
        return 0;
    }
    out->tmp = malloc(strlen(path) + sizeof suffix);
    if (!out->tmp) {
        errorf("cannot write '%s': out of memory", path);
        return EXIT_OTHER;
    }
    strcat(strcpy(out->tmp, path), suffix);
    int fd = mkstemp(out->tmp);
    if (fd < 0) {
        errorf("cannot write '%s': %s", path, strerror(errno));
        free(out->tmp);
        out->tmp = NULL;
        return EXIT_OUTPUT;
    }
    /* mkstemp creates mode 0600; give the file the usual 0666 & ~umask. */
    mode_t mask = umask(0);
    umask(mask);
    if (fchmod(fd, 0666 & ~mask) != 0 || !(out->fp = fdopen(fd, "w"))) {
        errorf("cannot write '%s': %s", path, strerror(errno));
        close(fd);
        remove(out->tmp);
        free(out->tmp);
        out->tmp = NULL;
        return EXIT_OUTPUT;
    }
    return 0;
}

/* Returns 0, or EXIT_OUTPUT after printing why standard output failed. */
static int flush_stdout(void)
{
    if (fflush(stdout) != 0 || ferror(stdout)) {
        errorf("cannot write standard output: %s", strerror(errno));
        return EXIT_OUTPUT;
    }
    return 0;
}

/* Finishes an output: flushes it to disk and renames it over its path.
   Returns 0 or EXIT_OUTPUT after printing why (the temporary is removed). */
static int output_commit(output *out)
{
    if (!out->tmp && out->fp == stdout) return flush_stdout();
    if (!out->tmp) {
        int failed = fflush(out->fp) != 0 || ferror(out->fp), err = errno;
        if (fclose(out->fp) != 0 && !failed) failed = 1, err = errno;
        if (failed) errorf("cannot write '%s': %s", out->path, strerror(err));
        return failed ? EXIT_OUTPUT : 0;
    }
    int failed = fflush(out->fp) != 0 || ferror(out->fp) || fsync(fileno(out->fp)) != 0;
    int err = errno;
    if (fclose(out->fp) != 0 && !failed) {
        failed = 1;
        err = errno;
    }
    if (!failed && rename(out->tmp, out->path) != 0) {
        failed = 1;
        err = errno;
    }
    if (failed) {
        errorf("cannot write '%s': %s", out->path, strerror(err));
        remove(out->tmp);
    }
    free(out->tmp);
    out->tmp = NULL;
    return failed ? EXIT_OUTPUT : 0;
}

/* Text in a data file comment: line breaks become spaces. */
static void put_text(FILE *fp, const char *s)
{
    for (; *s; s++)
        fputc(*s == '\n' || *s == '\r' ? ' ' : *s, fp);
}

/* A number in a data column: %.17g, with every NaN written as "nan". */
static void put_number(FILE *fp, double x)
{
    if (isnan(x))
        fputs("nan", fp);
    else
        fprintf(fp, "%.17g", x);
}

/* ------------------------------------------------------------------------ */
/* JSON                                                                     */

static void json_string(FILE *fp, const char *s)
{
    fputc('"', fp);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(fp, "\\%c", c);
        else if (c == '\n')
            fputs("\\n", fp);
        else if (c == '\t')
            fputs("\\t", fp);
        else if (c < 0x20)
            fprintf(fp, "\\u%04x", c);
        else
            fputc(c, fp);
    }
    fputc('"', fp);
}

/* A JSON object being written: one field a line (solve --json), or the
   whole object on one line (JSON Lines, batch). */
typedef struct {
    FILE *fp;
    int one_line;
    int fields; /* written so far */
} json_object;

static json_object json_begin(FILE *fp, int one_line)
{
    json_object j = {fp, one_line, 0};
    fputc('{', fp);
    return j;
}

/* Starts the next field: separator, key and colon. */
static void json_key(json_object *j, const char *key)
{
    fputs(j->fields++ ? "," : "", j->fp);
    fputs(j->one_line ? (j->fields > 1 ? " " : "") : "\n  ", j->fp);
    json_string(j->fp, key);
    fputs(": ", j->fp);
}

static void json_end(json_object *j)
{
    fputs(j->one_line ? "}\n" : "\n}\n", j->fp);
}

static void json_text(json_object *j, const char *key, const char *text)
{
    json_key(j, key);
    json_string(j->fp, text);
}

/* A finite number as %.17g, anything else as null. */
static void json_value(FILE *fp, double x)
{
    if (isfinite(x))
        fprintf(fp, "%.17g", x);
    else
        fputs("null", fp);
}

static void json_number(json_object *j, const char *key, double x)
{
    json_key(j, key);
    json_value(j->fp, x);
}

static void json_integer(json_object *j, const char *key, long x)
{
    json_key(j, key);
    fprintf(j->fp, "%ld", x);
}

/* The fields of a result (solve --json); defect: canopy_verify's, or NULL
   when not asked for. */
static void json_result(json_object *j, int status, const canopy_result *r, const double *defect)
{
    json_text(j, "status", canopy_status_word(status));
    json_number(j, "load", r->load);
    json_number(j, "pressure", r->pressure);
    json_number(j, "lambda_theta0", r->lambda_theta0);
    json_number(j, "reaction", r->reaction);
    json_key(j, "wrinkle_zones");
    fputc('[', j->fp);
    for (int k = 0; k < r->nzones && k < CANOPY_MAX_ZONES; k++) {
        fputs(k ? ", [" : "[", j->fp);
        json_value(j->fp, r->zones[k][0]);
        fputs(", ", j->fp);
        json_value(j->fp, r->zones[k][1]);
        fputc(']', j->fp);
    }
    fputc(']', j->fp);
    json_number(j, "wrinkle_fraction", r->wrinkle_fraction);
    json_number(j, "max_Ns", r->max_Ns);
    json_number(j, "max_Ntheta", r->max_Ntheta);
    json_number(j, "max_lambda_s", r->max_lambda_s);
    json_number(j, "max_lambda_theta", r->max_lambda_theta);
    json_number(j, "top_height", r->top_height);
    json_number(j, "max_rbar", r->max_rbar);
    json_number(j, "s_max_rbar", r->s_max_rbar);
    json_number(j, "meridian_length", r->meridian_length);
    json_integer(j, "newton_iterations", r->newton_iterations);
    json_integer(j, "rhs_evaluations", r->rhs_evaluations);
    json_integer(j, "ode_steps", r->ode_steps);
    json_integer(j, "shots", r->shots);
    json_number(j, "residual_norm", r->residual_norm);
    json_number(j, "cpu_seconds", r->cpu_seconds);
    json_number(j, "min_wrinkle_margin", r->min_wrinkle_margin);
    if (defect) json_number(j, "defect", *defect);
    if (r->apex_stretch != 0) {
        json_number(j, "apex_stretch", r->apex_stretch);
        json_number(j, "apex_curvature", r->apex_curvature);
    }
}

/* The fields of a failure: status, message and, for a limit load (finite
   limit), limit_load. */
static void json_failure(json_object *j, int status, const char *msg, double limit)
{
    json_text(j, "status", canopy_status_word(status));
    json_text(j, "message", message_or(msg, status));
    if (isfinite(limit)) json_number(j, "limit_load", limit);
}

/* Reports a library failure: one stderr line, and with --json the object
   {"status", "message"} on stdout. Returns the exit status. */
static int fail_limit(const options *o, int status, const char *msg, double limit)
{
    errorf("%s", message_or(msg, status));
    if (o->json) {
        json_object j = json_begin(stdout, 0);
        json_failure(&j, status, msg, limit);
        json_end(&j);
        fflush(stdout);
    }
    return exit_status(status);
}

static int fail(const options *o, int status, const char *msg)
{
    return fail_limit(o, status, msg, NAN);
}

/* ------------------------------------------------------------------------ */
/* Scene and solver                                                         */

/* Reads the scene file path, applies --set and validates. Returns a library
   status; on failure *msg is the scene's message (or "" for out of memory)
   and *scene may still need freeing. Prints nothing (batch calls it from
   several threads). */
static int load_scene(const options *o, const char *path, canopy_scene **scene, const char **msg)
{
    *msg = "";
    if (!(*scene = canopy_scene_alloc())) return CANOPY_ENOMEM;
    *msg = canopy_scene_errmsg(*scene);
    int st = canopy_scene_load(*scene, path);
    for (size_t i = 0; st >= 0 && i < o->nsets; i++) {
        const char *eq = strchr(o->sets[i], '='); /* checked by parse_options */
        char *key = malloc((size_t)(eq - o->sets[i]) + 1);
        if (!key) {
            *msg = "";
            return CANOPY_ENOMEM;
        }
        memcpy(key, o->sets[i], (size_t)(eq - o->sets[i]));
        key[eq - o->sets[i]] = '\0';
        st = canopy_scene_set(*scene, key, eq + 1, NULL);
        free(key);
    }
    /* canopy_solver_alloc validates too, but returns no status; validating
       first tells invalid input from other failures. */
    if (st >= 0) st = canopy_scene_validate(*scene);
    return st;
}

/* Reads the scene and applies --set. Returns 0 or an exit status after
   reporting why; on failure *scene may still need freeing. */
static int setup_scene(const options *o, canopy_scene **scene)
{
    const char *msg;
    int st = load_scene(o, o->scene, scene, &msg);
    return st < 0 ? fail(o, st, msg) : 0;
}

/* Reads the scene, applies --set and builds the solver. Returns 0 or an exit
   status after reporting why; on failure *scene may still need freeing. */
static int setup(const options *o, canopy_scene **scene, canopy_solver **solver)
{
    *solver = NULL;
    int rc = setup_scene(o, scene);
    if (rc != 0) return rc;
    if (!(*solver = canopy_solver_alloc(*scene)))
        return fail(o, CANOPY_EINVAL, canopy_scene_errmsg(*scene));
    return 0;
}

/* ------------------------------------------------------------------------ */
/* solve                                                                    */

static int write_profile(canopy_solver *solver, const char *path)
{
    canopy_profile *p = canopy_solver_profile(solver, PROFILE_POINTS);
    if (!p) {
        errorf("cannot sample the profile: %s",
               message_or(canopy_solver_errmsg(solver), CANOPY_ENOMEM));
        return EXIT_OTHER;
    }
    output out;
    int rc = output_open(&out, path);
    if (rc == 0) {
        fputs("# s z r zbar rbar phibar N_s N_theta lambda_s lambda_theta wrinkled\n", out.fp);
        for (size_t i = 0; i < p->count; i++) {
            const double col[] = {p->s[i],        p->z[i],           p->r[i],  p->zbar[i],
                                  p->rbar[i],     p->phibar[i],      p->Ns[i], p->Ntheta[i],
                                  p->lambda_s[i], p->lambda_theta[i]};
            for (size_t j = 0; j < sizeof col / sizeof col[0]; j++) {
                put_number(out.fp, col[j]);
                fputc(' ', out.fp);
            }
            fprintf(out.fp, "%d\n", p->wrinkled[i]);
        }
        rc = output_commit(&out);
    }
    canopy_profile_free(p);
    return rc;
}

static void print_summary(const canopy_result *r, const double *defect, double bound, double setup)
{
    printf("load P              %.6g\n", r->load);
    printf("pressure p          %.6g\n", r->pressure);
    printf("lambda_theta0       %.6g\n", r->lambda_theta0);
    printf("reaction R          %.6g\n", r->reaction);
    printf("wrinkle zones       %d", r->nzones);
    for (int k = 0; k < r->nzones && k < CANOPY_MAX_ZONES; k++)
        printf("%s[%.6g, %.6g]", k ? " " : "  ", r->zones[k][0], r->zones[k][1]);
    printf("\nwrinkle fraction    %.6g\n", r->wrinkle_fraction);
    printf("max N_s, N_theta    %.6g, %.6g\n", r->max_Ns, r->max_Ntheta);
    printf("max lambda_s, _th   %.6g, %.6g (taut zones)\n", r->max_lambda_s, r->max_lambda_theta);
    printf("top height          %.6g\n", r->top_height);
    printf("max rbar (at s)     %.6g (%.6g)\n", r->max_rbar, r->s_max_rbar);
    printf("meridian length S   %.6g\n", r->meridian_length);
    printf("min wrinkle margin  %.6g\n", r->min_wrinkle_margin);
    if (r->apex_stretch != 0)
        printf("apex stretch, curv. %.6g, %.6g\n", r->apex_stretch, r->apex_curvature);
    printf("Newton iterations   %d (residual %.3g; %ld shots, %ld ODE steps, %ld rhs)\n",
           r->newton_iterations, r->residual_norm, r->shots, r->ode_steps, r->rhs_evaluations);
    printf("cpu time            %.3g s (solver set-up %.3g s)\n", r->cpu_seconds, setup);
    if (defect) printf("defect              %.3g (at most %.3g)\n", *defect, bound);
}

/* What a cold solve of one scene came to (solve, and each scene of batch). */
typedef struct {
    int status;           /* CANOPY_SUCCESS or the failure */
    char message[1024];   /* on failure: why (the library's message) */
    double limit;         /* CANOPY_ELIMIT: the limit load, else NAN */
    canopy_result res;    /* on success */
    double defect, bound; /* --verify: canopy_verify's defect and its bound */
    double setup;         /* canopy_solver_setup_seconds */
} outcome;

/* Reads the scene file path, applies --set, solves at its load.P and, with
   --verify, checks the solution. Fills *oc and returns oc->status. The
   scene and solver are left for the caller to free (both may be NULL).
   Prints nothing: batch calls it from several threads. */
static int solve_scene(const options *o, const char *path, outcome *oc, canopy_scene **scene,
                       canopy_solver **solver)
{
    const char *msg = "";
    oc->limit = oc->defect = oc->bound = NAN;
    oc->setup = 0.0;
    oc->message[0] = '\0';
    *solver = NULL;
    int st = load_scene(o, path, scene, &msg);
    if (st >= 0 && !(*solver = canopy_solver_alloc(*scene))) {
        st = CANOPY_EINVAL;
        msg = canopy_scene_errmsg(*scene);
    }
    if (st >= 0) {
        oc->setup = canopy_solver_setup_seconds(*solver);
        st = canopy_solve(*solver, canopy_scene_load_P(*scene), &oc->res);
        msg = canopy_solver_errmsg(*solver);
        if (st < 0) oc->limit = canopy_solver_limit_load(*solver);
    }
    if (st >= 0 && o->verify) {
        /* a solution that fails its a-posteriori check is no solution */
        oc->bound = canopy_verify_bound(*solver);
        st = canopy_verify(*solver, &oc->defect);
        msg = canopy_solver_errmsg(*solver);
        if (st >= 0 && !(oc->defect <= oc->bound)) {
            st = CANOPY_ENOCONV;
            msg = oc->message;
            snprintf(oc->message, sizeof oc->message,
                     "the solution at P = %g fails its a-posteriori check: defect %.3g exceeds "
                     "100 rtol = %.3g",
                     oc->res.load, oc->defect, oc->bound);
        }
    }
    oc->status = st < 0 ? st : CANOPY_SUCCESS;
    if (st < 0 && msg != oc->message)
        snprintf(oc->message, sizeof oc->message, "%s", message_or(msg, st));
    return oc->status;
}

/* The JSON fields of an outcome. */
static void json_outcome(json_object *j, const options *o, const outcome *oc)
{
    if (oc->status < 0)
        json_failure(j, oc->status, oc->message, oc->limit);
    else {
        json_result(j, oc->status, &oc->res, o->verify ? &oc->defect : NULL);
        json_number(j, "setup_seconds", oc->setup);
    }
}

static int run_solve(const options *o)
{
    canopy_scene *scene = NULL;
    canopy_solver *solver = NULL;
    outcome oc;
    int st = solve_scene(o, o->scene, &oc, &scene, &solver);
    int rc = st < 0 ? fail_limit(o, st, oc.message, oc.limit) : 0;
    if (rc == 0 && o->profile) rc = write_profile(solver, o->profile);
    if (rc == 0) {
        if (o->json) {
            json_object j = json_begin(stdout, 0);
            json_outcome(&j, o, &oc);
            json_end(&j);
        } else if (!o->quiet) {
            print_summary(&oc.res, o->verify ? &oc.defect : NULL, oc.bound, oc.setup);
        }
        rc = flush_stdout();
    }
    canopy_solver_free(solver);
    canopy_scene_free(scene);
    return rc;
}

/* ------------------------------------------------------------------------ */
/* sweep                                                                    */

/* State of the sweep progress callbacks. */
typedef struct {
    canopy_solver *solver;
    char **messages; /* the solver's message after each failed load */
    int show;        /* draw progress on stderr */
    const char *key; /* --vary: the key */
} sweep_ctx;

static char *copy_string(const char *s)
{
    char *c = malloc(strlen(s) + 1);
    return c ? strcpy(c, s) : NULL;
}

static int sweep_progress(size_t i, size_t n, double P, int status, const canopy_result *res,
                          void *user)
{
    sweep_ctx *ctx = user;
    (void)res;
    /* Only now is the failure's message the solver's last one. */
    if (status < 0) ctx->messages[i] = copy_string(canopy_solver_errmsg(ctx->solver));
    if (ctx->show) fprintf(stderr, "\rsweep %zu/%zu  P=%-14.6g", i + 1, n, P);
    return 0;
}

static int vary_progress(size_t i, size_t n, double value, int status, const canopy_result *res,
                         const char *message, void *user)
{
    sweep_ctx *ctx = user;
    (void)res;
    if (status < 0) ctx->messages[i] = copy_string(message);
    if (ctx->show) fprintf(stderr, "\rsweep %zu/%zu  %s=%-14.6g", i + 1, n, ctx->key, value);
    return 0;
}

/* status[] holds NOT_RUN for loads the sweep never reached. */
#define NOT_RUN 1

/* The sweep table; with key (--vary), a first column of its values. */
static void write_sweep(FILE *fp, const char *key, const double *values, size_t n,
                        const canopy_result *res, const int *status, char *const *messages,
                        int sweep_status)
{
    int maxz = 0;
    for (size_t i = 0; i < n; i++)
        if (status[i] == CANOPY_SUCCESS && res[i].nzones > maxz) maxz = res[i].nzones;
    if (maxz > CANOPY_MAX_ZONES) maxz = CANOPY_MAX_ZONES;
    fputs("# ", fp);
    if (key) fprintf(fp, "%s ", key);
    fputs("P p lambda_theta0 wrinkle_fraction max_Ns max_Ntheta max_lambda_s "
          "max_lambda_theta top_height max_rbar zones",
          fp);
    for (int k = 1; k <= maxz; k++)
        fprintf(fp, " s_B%d s_D%d", k, k);
    fputc('\n', fp);
    for (size_t i = 0; i < n; i++) {
        if (status[i] != CANOPY_SUCCESS) {
            int st = status[i] == NOT_RUN ? sweep_status : status[i];
            fprintf(fp, "# failed %s=%.17g : ", key ? key : "P", values[i]);
            put_text(fp, message_or(messages[i], st));
            fputc('\n', fp);
            continue;
        }
        const canopy_result *r = &res[i];
        if (key) {
            put_number(fp, values[i]);
            fputc(' ', fp);
        }
        const double col[] = {r->load,       r->pressure,   r->lambda_theta0, r->wrinkle_fraction,
                              r->max_Ns,     r->max_Ntheta, r->max_lambda_s,  r->max_lambda_theta,
                              r->top_height, r->max_rbar};
        for (size_t j = 0; j < sizeof col / sizeof col[0]; j++) {
            put_number(fp, col[j]);
            fputc(' ', fp);
        }
        fprintf(fp, "%d", r->nzones);
        for (int k = 0; k < maxz; k++)
            for (int j = 0; j < 2; j++) {
                fputc(' ', fp);
                if (k < r->nzones)
                    put_number(fp, r->zones[k][j]);
                else
                    fputs("nan", fp);
            }
        fputc('\n', fp);
    }
}

/* Splits --vary KEY=FROM:TO:N into the key (allocated) and the values.
   Returns 0, EXIT_USAGE or EXIT_OTHER after printing why. */
static int parse_vary(const options *o, char **key, double **values, size_t *n)
{
    const char *eq = strchr(o->vary, '=');
    if (!eq || eq == o->vary || !memchr(o->vary, '.', (size_t)(eq - o->vary))) {
        errorf("--vary '%s' must be SECTION.KEY=FROM:TO:N", o->vary);
        return EXIT_USAGE;
    }
    int rc = parse_range("--vary", eq + 1, o->log, o->log, values, n);
    if (rc != 0) return rc;
    if (!(*key = malloc((size_t)(eq - o->vary) + 1))) {
        free(*values);
        *values = NULL;
        errorf("out of memory");
        return EXIT_OTHER;
    }
    memcpy(*key, o->vary, (size_t)(eq - o->vary));
    (*key)[eq - o->vary] = '\0';
    return 0;
}

/* --vary: a key that takes no number, or a first value the scene rejects,
   is invalid input, reported before any solving. Returns 0 or EXIT_INPUT. */
static int check_key(const options *o, const canopy_scene *scene, const char *key, double value)
{
    char text[40];
    snprintf(text, sizeof text, "%.17g", value);
    canopy_scene *sc = canopy_scene_clone(scene);
    if (!sc) return fail(o, CANOPY_ENOMEM, NULL);
    int st = canopy_scene_set(sc, key, text, NULL);
    if (st == CANOPY_SUCCESS) st = canopy_scene_validate(sc);
    int rc = st < 0 ? fail(o, st, canopy_scene_errmsg(sc)) : 0;
    canopy_scene_free(sc);
    return rc;
}

static int run_sweep(const options *o)
{
    canopy_scene *scene = NULL;
    canopy_solver *solver = NULL;
    double *loads = NULL;
    char *key = NULL;
    canopy_result *res = NULL;
    int *status = NULL;
    sweep_ctx ctx = {NULL, NULL, 0, NULL};
    size_t n = 0;
    if (!o->loads == !o->vary) {
        errorf(o->loads ? "sweep takes --loads or --vary, not both (see canopy sweep --help)"
                        : "sweep needs --loads FROM:TO:N or --vary SECTION.KEY=FROM:TO:N (see "
                          "canopy sweep --help)");
        return EXIT_USAGE;
    }
    int rc = o->vary ? parse_vary(o, &key, &loads, &n)
                     : parse_range("--loads", o->loads, 1, o->log, &loads, &n);
    if (rc == 0) rc = key ? setup_scene(o, &scene) : setup(o, &scene, &solver);
    if (rc == 0 && key) rc = check_key(o, scene, key, loads[0]);
    if (rc == 0) {
        res = calloc(n, sizeof *res);
        status = malloc(n * sizeof *status);
        ctx.messages = calloc(n, sizeof *ctx.messages);
        if (!res || !status || !ctx.messages) rc = fail(o, CANOPY_ENOMEM, NULL);
    }
    if (rc == 0) {
        for (size_t i = 0; i < n; i++)
            status[i] = NOT_RUN;
        ctx.solver = solver;
        ctx.key = key;
        ctx.show = !o->quiet && isatty(2);
        int st = key ? canopy_sweep_param(scene, key, loads, n, res, status, vary_progress, &ctx)
                     : canopy_sweep(solver, loads, n, res, status, sweep_progress, &ctx);
        if (ctx.show) fputc('\n', stderr);
        int first_failure = CANOPY_SUCCESS;
        for (size_t i = 0; i < n; i++) {
            if (status[i] == CANOPY_SUCCESS) continue;
            int sti = status[i] == NOT_RUN ? st : status[i];
            if (first_failure == CANOPY_SUCCESS) first_failure = sti;
            errorf("%s=%.17g failed: %s", key ? key : "load P", loads[i],
                   message_or(ctx.messages[i], sti));
        }
        if (first_failure == CANOPY_SUCCESS) first_failure = st;
        output out;
        rc = output_open(&out, o->out);
        if (rc == 0) {
            write_sweep(out.fp, key, loads, n, res, status, ctx.messages, st);
            rc = output_commit(&out);
        }
        if (rc == 0) rc = exit_status(first_failure);
    }
    for (size_t i = 0; ctx.messages && i < n; i++)
        free(ctx.messages[i]);
    free(ctx.messages);
    free(status);
    free(res);
    free(loads);
    free(key);
    canopy_solver_free(solver);
    canopy_scene_free(scene);
    return rc;
}

/* ------------------------------------------------------------------------ */
/* reaction                                                                 */

static int run_reaction(const options *o)
{
    canopy_scene *scene = NULL;
    canopy_solver *solver = NULL;
    double *trial = NULL;
    size_t n = 0;
    if (!o->pressures) {
        errorf("reaction needs --pressures FROM:TO:N (see canopy reaction --help)");
        return EXIT_USAGE;
    }
    int rc = parse_range("--pressures", o->pressures, 0, 0, &trial, &n);
    if (rc == 0) rc = setup(o, &scene, &solver);
    output out;
    if (rc == 0) rc = output_open(&out, o->out);
    if (rc == 0) {
        double P = canopy_scene_load_P(scene);
        int first_failure = CANOPY_SUCCESS;
        fputs("# p_trial R lambda_theta0\n", out.fp);
        for (size_t i = 0; i < n; i++) {
            double lt0, R;
            int st = canopy_reaction(solver, P, trial[i], &lt0, &R);
            if (st < 0) {
                const char *msg = message_or(canopy_solver_errmsg(solver), st);
                fprintf(out.fp, "# failed p_trial=%.17g : ", trial[i]);
                put_text(out.fp, msg);
                fputc('\n', out.fp);
                errorf("p_trial=%.17g failed: %s", trial[i], msg);
                if (first_failure == CANOPY_SUCCESS) first_failure = st;
                continue;
            }
            put_number(out.fp, trial[i]);
            fputc(' ', out.fp);
            put_number(out.fp, R);
            fputc(' ', out.fp);
            put_number(out.fp, lt0);
            fputc('\n', out.fp);
        }
        rc = output_commit(&out);
        if (rc == 0) rc = exit_status(first_failure);
    }
    free(trial);
    canopy_solver_free(solver);
    canopy_scene_free(scene);
    return rc;
}

/* ------------------------------------------------------------------------ */
/* critical                                                                 */

/* Default range of canopy critical. */
#define CRITICAL_FROM 0.001
#define CRITICAL_TO 5.0
/* Critical loads stored before a second search is needed. */
#define CRITICAL_ROOM 64

/* Parses FROM:TO with 0 < FROM < TO. Returns 0 or EXIT_USAGE after printing why. */
static int parse_interval(const char *option, const char *text, double *from, double *to)
{
    char buf[256];
    char *c;
    if (strlen(text) >= sizeof buf || !(c = strchr(strcpy(buf, text), ':')) || strchr(c + 1, ':')) {
        errorf("%s '%s' must be FROM:TO", option, text);
        return EXIT_USAGE;
    }
    *c = '\0';
    if (parse_double(buf, from) || parse_double(c + 1, to)) {
        errorf("%s '%s': FROM and TO must be finite numbers", option, text);
        return EXIT_USAGE;
    }
    if (!(*from > 0 && *to > *from)) {
        errorf("%s '%s': need 0 < FROM < TO", option, text);
        return EXIT_USAGE;
    }
    return 0;
}

static int run_critical(const options *o)
{
    canopy_scene *scene = NULL;
    canopy_solver *solver = NULL;
    canopy_critical_load *ev = NULL;
    double from = CRITICAL_FROM, to = CRITICAL_TO;
    size_t n = 0;
    int rc = o->loads ? parse_interval("--loads", o->loads, &from, &to) : 0;
    if (rc == 0) rc = setup(o, &scene, &solver);
    if (rc == 0) {
        /* room for the usual handful; a second search only if there are more */
        size_t cap = CRITICAL_ROOM;
        int st = CANOPY_ENOMEM;
        for (int pass = 0; pass < 2; pass++) {
            free(ev);
            if (!(ev = malloc(cap * sizeof *ev))) break;
            st = canopy_critical(solver, from, to, ev, cap, &n);
            if (n <= cap) break;
            cap = n;
        }
        if (!ev) rc = fail(o, CANOPY_ENOMEM, NULL);
        if (n > cap) n = cap;
        if (rc == 0) {
            if (st < 0) errorf("%s", message_or(canopy_solver_errmsg(solver), st));
            if (o->json) {
                fputs("{\n  \"status\": ", stdout);
                json_string(stdout, canopy_status_word(st));
                if (st < 0) {
                    fputs(",\n  \"message\": ", stdout);
                    json_string(stdout, message_or(canopy_solver_errmsg(solver), st));
                }
                fputs(",\n  \"critical_loads\": [", stdout);
                for (size_t i = 0; i < n; i++) {
                    printf("%s\n    {\"load\": %.17g, \"s\": ", i ? "," : "", ev[i].load);
                    if (isfinite(ev[i].s))
                        printf("%.17g", ev[i].s);
                    else
                        fputs("null", stdout);
                    printf(", \"event\": \"%s\"}", event_word(ev[i].event));
                }
                fputs(n ? "\n  ]\n}\n" : "]\n}\n", stdout);
            } else {
                puts("# P s event");
                for (size_t i = 0; i < n; i++)
                    printf("%.10g %.6g %s\n", ev[i].load, ev[i].s, event_word(ev[i].event));
            }
            rc = flush_stdout();
            if (rc == 0) rc = exit_status(st);
        }
    }
    free(ev);
    canopy_solver_free(solver);
    canopy_scene_free(scene);
    return rc;
}

/* ------------------------------------------------------------------------ */
/* batch                                                                    */

/* Most threads batch starts. */
#define BATCH_MAX_JOBS 1024

/* The scenes of a batch, shared by its threads. Workers take the next scene
   under the lock and store its outcome; the main thread writes the outcomes
   in input order as they become available and frees them. */
typedef struct {
    const options *o;
    size_t n;           /* scenes */
    size_t next;        /* the next scene to take */
    size_t finished;    /* scenes solved so far */
    outcome **outcomes; /* per scene: NULL until finished (or out of memory) */
    char *done;         /* per scene: finished */
    pthread_mutex_t lock;
    pthread_cond_t changed; /* a scene finished */
} batch;

static void *batch_worker(void *arg)
{
    batch *b = arg;
    for (;;) {
        pthread_mutex_lock(&b->lock);
        size_t i = b->next < b->n ? b->next++ : b->n;
        pthread_mutex_unlock(&b->lock);
        if (i == b->n) return NULL;
        outcome *oc = malloc(sizeof *oc);
        if (oc) {
            canopy_scene *scene = NULL;
            canopy_solver *solver = NULL;
            solve_scene(b->o, b->o->scenes[i], oc, &scene, &solver);
            canopy_solver_free(solver);
            canopy_scene_free(scene);
        }
        pthread_mutex_lock(&b->lock);
        b->outcomes[i] = oc;
        b->done[i] = 1;
        b->finished++;
        pthread_cond_signal(&b->changed);
        pthread_mutex_unlock(&b->lock);
    }
}

/* Parses --jobs: 1 ... BATCH_MAX_JOBS, or 0 or auto for the online CPUs.
   Returns 0 or EXIT_USAGE after printing why. */
static int parse_jobs(const char *text, long *jobs)
{
    *jobs = 1;
    if (!text) return 0;
    if (strcmp(text, "auto") == 0 || (parse_long(text, jobs) == 0 && *jobs == 0)) {
        long cpus = sysconf(_SC_NPROCESSORS_ONLN);
        *jobs = cpus < 1 ? 1 : cpus > BATCH_MAX_JOBS ? BATCH_MAX_JOBS : cpus;
        return 0;
    }
    if (parse_long(text, jobs) != 0 || *jobs < 1 || *jobs > BATCH_MAX_JOBS) {
        errorf("--jobs '%s' must be a number of threads from 1 to %d, or 0 or auto (one per "
               "online CPU)",
               text, BATCH_MAX_JOBS);
        return EXIT_USAGE;
    }
    return 0;
}

/* The exit status of a batch from those of its scenes (see usage_batch):
   a failure of the tool (4, 5) before one of the study's input (2) before
   one of a solve (3). */
static int batch_exit(int worst, int rc)
{
    static const int order[] = {EXIT_OK, EXIT_SOLVE, EXIT_INPUT, EXIT_OTHER, EXIT_OUTPUT};
    int a = 0, c = 0;
    for (int k = 0; k < (int)(sizeof order / sizeof order[0]); k++) {
        if (order[k] == worst) a = k;
        if (order[k] == rc) c = k;
    }
    return order[a > c ? a : c];
}

static int run_batch(const options *o)
{
    long jobs;
    int rc = parse_jobs(o->jobs, &jobs);
    if (rc != 0) return rc;
    size_t n = o->nscenes;
    if ((size_t)jobs > n) jobs = (long)n;
    batch b = {.o = o, .n = n};
    b.outcomes = calloc(n, sizeof *b.outcomes);
    b.done = calloc(n, 1);
    pthread_t *threads = malloc((size_t)jobs * sizeof *threads);
    output out;
    if (!b.outcomes || !b.done || !threads) {
        errorf("out of memory");
        rc = EXIT_OTHER;
    }
    /* the output first: an unwritable --out fails before any solving */
    if (rc == 0) rc = output_open(&out, o->out);
    if (rc != 0) {
        free(threads);
        free(b.done);
        free(b.outcomes);
        return rc;
    }
    pthread_mutex_init(&b.lock, NULL);
    pthread_cond_init(&b.changed, NULL);
    long started = 0;
    while (started < jobs && pthread_create(&threads[started], NULL, batch_worker, &b) == 0)
        started++;
    if (started == 0) batch_worker(&b); /* no thread to be had: solve them all here */
    /* progress on a terminal, unless the lines themselves go to it */
    int show = !o->quiet && isatty(2) && (o->out || !isatty(1)), worst = EXIT_OK;
    size_t shown = (size_t)-1; /* the count drawn last */
    pthread_mutex_lock(&b.lock);
    for (size_t w = 0; w < n; w++) {
        while (!b.done[w]) {
            if (show && b.finished != shown)
                fprintf(stderr, "\rbatch %zu/%zu", shown = b.finished, n);
            pthread_cond_wait(&b.changed, &b.lock);
        }
        outcome *oc = b.outcomes[w];
        b.outcomes[w] = NULL;
        if (show && b.finished != shown) fprintf(stderr, "\rbatch %zu/%zu", shown = b.finished, n);
        pthread_mutex_unlock(&b.lock);
        int st = oc ? oc->status : CANOPY_ENOMEM;
        const char *msg = oc ? oc->message : "";
        json_object j = json_begin(out.fp, 1);
        json_text(&j, "scene", o->scenes[w]);
        if (oc)
            json_outcome(&j, o, oc);
        else
            json_failure(&j, st, msg, NAN);
        json_end(&j);
        if (!out.tmp) fflush(out.fp); /* a reader of the pipe sees each line at once */
        if (st < 0) {
            if (show) fputc('\r', stderr); /* over the progress line */
            errorf("%s: %s", o->scenes[w], message_or(msg, st));
            shown = (size_t)-1;
        }
        worst = batch_exit(worst, exit_status(st));
        free(oc);
        pthread_mutex_lock(&b.lock);
    }
    pthread_mutex_unlock(&b.lock);
    if (show) fprintf(stderr, "\rbatch %zu/%zu\n", n, n);
    for (long t = 0; t < started; t++)
        pthread_join(threads[t], NULL);
    pthread_cond_destroy(&b.changed);
    pthread_mutex_destroy(&b.lock);
    rc = output_commit(&out);
    free(threads);
    free(b.done);
    free(b.outcomes);
    return batch_exit(worst, rc);
}

/* ------------------------------------------------------------------------ */

static const struct {
    const char *name;
    unsigned options;
    int (*run)(const options *o);
    const char *help;
} command_table[] = {
    {"solve", OPT_SET | OPT_JSON | OPT_PROFILE | OPT_QUIET | OPT_VERIFY, run_solve, usage_solve},
    {"sweep", OPT_SET | OPT_LOADS | OPT_VARY | OPT_LOG | OPT_OUT | OPT_QUIET, run_sweep,
     usage_sweep},
    {"reaction", OPT_SET | OPT_PRESSURES | OPT_OUT, run_reaction, usage_reaction},
    {"critical", OPT_SET | OPT_LOADS | OPT_JSON, run_critical, usage_critical},
    {"batch", OPT_SCENES | OPT_SET | OPT_JOBS | OPT_OUT | OPT_VERIFY | OPT_QUIET, run_batch,
     usage_batch},
};

static void print_help(const char *command_help)
{
    fputs(usage_head, stdout);
    if (command_help) {
        fputs(command_help, stdout);
    } else {
        for (size_t k = 0; k < sizeof command_table / sizeof command_table[0]; k++)
            fputs(command_table[k].help, stdout);
    }
    fputs(usage_common, stdout);
    fputs(usage_exit, stdout);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        errorf("missing command (see canopy --help)");
        return EXIT_USAGE;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "-h") == 0 || strcmp(cmd, "--help") == 0) {
        print_help(NULL);
        return flush_stdout();
    }
    if (strcmp(cmd, "--version") == 0) {
        puts("canopy " CANOPY_VERSION);
        return flush_stdout();
    }
    size_t k = 0, ncommands = sizeof command_table / sizeof command_table[0];
    while (k < ncommands && strcmp(command_table[k].name, cmd) != 0)
        k++;
    if (k == ncommands) {
        errorf("unknown %s '%s' (see canopy --help)", cmd[0] == '-' ? "option" : "command", cmd);
        return EXIT_USAGE;
    }
    options o = {0};
    o.command = command_table[k].name;
    o.sets = malloc((size_t)argc * sizeof *o.sets);
    o.scenes = malloc((size_t)argc * sizeof *o.scenes);
    if (!o.sets || !o.scenes) {
        free(o.sets);
        free(o.scenes);
        errorf("out of memory");
        return EXIT_OTHER;
    }
    int rc = parse_options(&o, argc, argv, 2, command_table[k].options);
    if (rc == HELP_ASKED) {
        print_help(command_table[k].help);
        rc = flush_stdout();
    } else if (rc == 0) {
        rc = command_table[k].run(&o);
    }
    free(o.sets);
    free(o.scenes);
    return rc;
}
