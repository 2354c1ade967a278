/*
 * Work-precision benchmark (issue #6): CPU time against error for the
 * CVODE + KINSOL route (rtol = 1e-3 ... 1e-11) and for the paper's marching
 * scheme (M = 100 ... 1e6, delta_1 = delta_2 = 0.1 / M, and once with the
 * paper's M = 10000, delta_1 = 1e-2, delta_2 = 1e-3), on the example scenes.
 * Errors are relative, against the CVODE solve at rtol = 1e-12 (cross-checked
 * with ring-down shooting at the same tolerance). Every time is the median
 * CPU time (CLOCK_PROCESS_CPUTIME_ID) of repeated cold solves.
 *
 * usage: work_precision [--out docs/performance.md] [--data out/data/work_precision.dat]
 *                       [--scenes DIR] [--max-steps M] [--quick]
 *        work_precision --profile-loop N [--scenes DIR]
 *        work_precision --cases FILE [--scenes DIR]
 *        work_precision --build-times [--scenes DIR]
 *
 * --profile-loop makes N cold CVODE solves of parabolic_hole at P = 0.3 and
 * nothing else, for perf record (bench/run.sh appends the profile).
 * --cases writes canopy's side of the comparison with scipy's solve_bvp
 * (bench/peers/solve_bvp.py) and --build-times the timings that compare two
 * SUNDIALS builds; see write_cases and build_times.
 *
 * The markdown report goes to --out (stdout if absent), the data file (one row
 * per run, columns named in its header) to --data.
 */
#include "canopy.h"
#include "canopy_impl.h" /* march_free: canopy_solver_free has no march hook yet */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Repeat a run until this much CPU time is spent (at least MIN_RUNS, at most
   MAX_RUNS runs; runs longer than LONG_RUN seconds are done once). */
#define TARGET_SECONDS 0.3
#define MIN_RUNS 3
#define MAX_RUNS 21
#define LONG_RUN 3.0
#define NRTOL 9
#define MAX_M 13

typedef struct {
    const char *file, *name;
    double P;
} scene_case;

static const scene_case CASES[] = {
    {"parabolic_hole.ini", "parabolic_hole", 0.3},
    {"parabolic_hole.ini", "parabolic_hole", 1.9},
    {"elliptic_hole.ini", "elliptic_hole", 0.3},
    {"elliptic_apex.ini", "elliptic_apex", 0.3},
};
#define NCASES (sizeof CASES / sizeof CASES[0])

enum { METHOD_CVODE = 0, METHOD_MARCH_TIGHT = 1, METHOD_MARCH_PAPER = 2 };

typedef struct {
    int ok;
    double setting; /* rtol or M */
    double seconds;
    int runs;
    double ep, elt, eNs, eif; /* relative errors; eif: max |interface - ref| / S */
    canopy_result r;
} run_row;

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* A scene from file plus key=value overrides (NULL-terminated pairs). */
static canopy_scene *load_scene(const char *dir, const char *file, const char *const *kv, char *err,
                                size_t errlen)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, file);
    canopy_scene *sc = canopy_scene_alloc();
    if (!sc) return NULL;
    if (canopy_scene_load(sc, path) != CANOPY_SUCCESS) goto fail;
    for (int i = 0; kv && kv[i]; i += 2)
        if (canopy_scene_set(sc, kv[i], kv[i + 1], NULL) != CANOPY_SUCCESS) goto fail;
    return sc;
fail:
    snprintf(err, errlen, "%s", canopy_scene_errmsg(sc));
    canopy_scene_free(sc);
    return NULL;
}

static void free_solver(canopy_solver *s)
{
    if (s) march_free(s);
    canopy_solver_free(s);
}

/* Median CPU time of cold solves at P: a fresh solver per run, so that
   neither route starts from a previous solution. */
static int timed_solve(canopy_scene *sc, double P, run_row *row, char *err, size_t errlen)
{
    double t[MAX_RUNS], total = 0.0;
    int n = 0;
    while (n < MAX_RUNS) {
        canopy_solver *s = canopy_solver_alloc(sc);
        if (!s) {
            snprintf(err, errlen, "%s", canopy_scene_errmsg(sc));
            return -1;
        }
        double t0 = cpu_now();
        int st = canopy_solve(s, P, &row->r);
        t[n] = cpu_now() - t0;
        if (st != CANOPY_SUCCESS) {
            snprintf(err, errlen, "%s", canopy_solver_errmsg(s));
            free_solver(s);
            return -1;
        }
        free_solver(s);
        total += t[n++];
        if (t[0] > LONG_RUN) break;
        if (n >= MIN_RUNS && total >= TARGET_SECONDS) break;
    }
    qsort(t, (size_t)n, sizeof t[0], cmp_double);
    row->seconds = n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
    row->runs = n;
    return 0;
}

static double rel(double a, double b)
{
    return fabs(a - b) / fmax(fabs(b), 1e-300);
}

static void errors(run_row *row, const canopy_result *ref)
{
    const canopy_result *r = &row->r;
    row->ep = rel(r->pressure, ref->pressure);
    row->elt = rel(r->lambda_theta0, ref->lambda_theta0);
    row->eNs = rel(r->max_Ns, ref->max_Ns);
    if (r->nzones != ref->nzones) {
        row->eif = NAN;
    } else {
        double e = 0.0;
        for (int i = 0; i < r->nzones; i++)
            for (int j = 0; j < 2; j++)
                e = fmax(e, fabs(r->zones[i][j] - ref->zones[i][j]) / ref->meridian_length);
        row->eif = r->nzones ? e : 0.0;
    }
}

/* Least-squares slope of y on x. */
static double slope(const double *x, const double *y, int n)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int i = 0; i < n; i++)
        sx += x[i], sy += y[i], sxx += x[i] * x[i], sxy += x[i] * y[i];
    return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

/* CVODE time at error e, interpolated log-log on the CVODE rows (sorted by
   decreasing error); NAN outside their range. */
static double cvode_time_at(const run_row *cv, int n, double e)
{
    for (int i = 0; i + 1 < n; i++) {
        double e0 = cv[i].ep, e1 = cv[i + 1].ep;
        if (!cv[i].ok || !cv[i + 1].ok) continue;
        if ((e <= e0 && e >= e1) || (e >= e0 && e <= e1)) {
            if (e0 == e1) return cv[i].seconds;
            double w = log(e / e0) / log(e1 / e0);
            return exp((1 - w) * log(cv[i].seconds) + w * log(cv[i + 1].seconds));
        }
    }
    /* outside the CVODE range: the cheapest CVODE run is already more
       accurate (or the march is more accurate than every CVODE run) */
    return NAN;
}

/* Per-load CPU time of a sweep, from the progress callback. */
/* Every load's CPU time of a sweep (t[i]: from the previous load, or from the
   start for load 0). */
typedef struct {
    double last;
    double *t;
} sweep_times;

static int sweep_record(size_t i, size_t n, double P, int status, const canopy_result *res,
                        void *user)
{
    (void)n, (void)P, (void)status, (void)res;
    sweep_times *c = user;
    double now = cpu_now();
    c->t[i] = now - c->last;
    c->last = now;
    return 0;
}

/* One sweep of n loads with a fresh solver; t (may be NULL) receives each
   load's CPU time, res and status each load's outcome. Returns the total CPU
   time, or -1 if the scene cannot be set up. */
static double timed_sweep(const char *dir, const char *file, const char *const *kv,
                          const double *loads, int n, canopy_result *res, int *status, double *t)
{
    char err[ERRMSG_LEN];
    canopy_scene *sc = load_scene(dir, file, kv, err, sizeof err);
    canopy_solver *s = sc ? canopy_solver_alloc(sc) : NULL;
    double total = -1.0;
    if (s) {
        double t0 = cpu_now();
        sweep_times rec = {t0, t};
        canopy_sweep(s, loads, (size_t)n, res, status, t ? sweep_record : NULL, &rec);
        total = cpu_now() - t0;
    }
    free_solver(s);
    canopy_scene_free(sc);
    return total;
}

static double median(double *x, int n)
{
    qsort(x, (size_t)n, sizeof x[0], cmp_double);
    return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

static int count_failed(const int *status, int n)
{
    int bad = 0;
    for (int i = 0; i < n; i++)
        bad += status[i] != CANOPY_SUCCESS;
    return bad;
}

#define SWEEP_REPEATS 5

/* Uniform sweeps 0.05 ... 2.5 on parabolic_hole: cost against the number of
   loads (median of SWEEP_REPEATS sweeps), the accuracy of the 100-load sweep
   against the same sweep at rtol 1e-12 for several rtol, and the march. */
static void report_sweeps(FILE *md, const char *dir)
{
    enum { NMAX = 300 };
    static double loads[NMAX], t[SWEEP_REPEATS];
    static canopy_result ref[NMAX], res[NMAX];
    static int status[NMAX];
    fprintf(md, "## Load sweeps on parabolic_hole (canopy_sweep)\n\n");
    fprintf(md,
            "Uniform loads 0.05 ... 2.5, default settings (rtol 1e-8); CPU time of the whole "
            "sweep (cold start at P = 0.05 included), median of %d sweeps.\n\n",
            SWEEP_REPEATS);
    fprintf(md, "| loads | CPU s | CPU s per load | failed loads |\n|---|---|---|---|\n");
    const int ns[] = {10, 30, 100, 300};
    double lx[4], ly[4];
    int nl = 0;
    for (int j = 0; j < 4; j++) {
        int n = ns[j], bad = 0;
        for (int i = 0; i < n; i++)
            loads[i] = 0.05 + (2.5 - 0.05) * i / (n - 1);
        for (int r = 0; r < SWEEP_REPEATS; r++) {
            t[r] = timed_sweep(dir, "parabolic_hole.ini", NULL, loads, n, NULL, status, NULL);
            bad = count_failed(status, n);
        }
        double tm = median(t, SWEEP_REPEATS);
        fprintf(md, "| %d | %.3g | %.3g | %d |\n", n, tm, tm / n, bad);
        if (tm > 0.0) lx[nl] = log((double)n), ly[nl] = log(tm), nl++;
    }
    fprintf(md, "\nFitted d log(time) / d log(number of loads): %.2f.\n\n", slope(lx, ly, nl));

    const int n = 100;
    for (int i = 0; i < n; i++)
        loads[i] = 0.05 + (2.5 - 0.05) * i / (n - 1);
    const char *kv_ref[] = {"solver.rtol", "1e-12", "solver.atol", "1e-14", NULL};
    if (timed_sweep(dir, "parabolic_hole.ini", kv_ref, loads, n, ref, status, NULL) < 0.0 ||
        count_failed(status, n)) {
        fprintf(md, "The reference sweep at rtol 1e-12 failed.\n\n");
        return;
    }
    fprintf(md,
            "Accuracy of the 100-load sweep against the same sweep at rtol 1e-12 (relative "
            "errors over all loads; CPU s: median of %d sweeps):\n\n",
            SWEEP_REPEATS);
    fprintf(md, "| rtol | CPU s | max err p | mean err p | max err lambda_theta0 | failed loads "
                "|\n|---|---|---|---|---|---|\n");
    const char *rt[] = {"1e-6", "1e-7", "1e-8", "1e-9", "1e-10"};
    for (int j = 0; j < 5; j++) {
        const char *kv[] = {"solver.rtol", rt[j], NULL};
        for (int r = 0; r < SWEEP_REPEATS; r++)
            t[r] = timed_sweep(dir, "parabolic_hole.ini", kv, loads, n, res, status, NULL);
        double emax = 0.0, esum = 0.0, elt = 0.0;
        int good = 0;
        for (int i = 0; i < n; i++) {
            if (status[i] != CANOPY_SUCCESS) continue;
            double e = rel(res[i].pressure, ref[i].pressure);
            emax = fmax(emax, e), esum += e, good++;
            elt = fmax(elt, rel(res[i].lambda_theta0, ref[i].lambda_theta0));
        }
        fprintf(md, "| %s%s | %.3g | %.1e | %.1e | %.1e | %d |\n", rt[j],
                strcmp(rt[j], "1e-8") ? "" : " (default)", median(t, SWEEP_REPEATS), emax,
                good ? esum / good : NAN, elt, n - good);
    }
    const char *kv_march[] = {"solver.method", "march", NULL};
    double tmarch = timed_sweep(dir, "parabolic_hole.ini", kv_march, loads, n, res, status, NULL);
    double emax = 0.0;
    for (int i = 0; i < n; i++)
        if (status[i] == CANOPY_SUCCESS) emax = fmax(emax, rel(res[i].pressure, ref[i].pressure));
    fprintf(md,
            "\nThe same 100-load sweep with the march at the paper's settings: %.3g s, %.3g s "
            "per load, max err p %.1e, %d failed loads.\n\n",
            tmarch, tmarch / n, emax, count_failed(status, n));
}

/* Small loads: cold solves at P = 0.001 and 1, and the per-load cost of warm
   log sweeps 0.001 ... 5 (60 loads, ascending) at P <= 0.003 against
   0.5 <= P <= 2, on the hard cases of issue #3. */
static void report_small_loads(FILE *md, const char *dir)
{
    enum { NL = 60, REP = 3 };
    typedef struct {
        const char *file, *name, *kv[3];
    } hard_case;
    static const hard_case HC[] = {
        {"parabolic_hole.ini", "parabolic_hole", {NULL}},
        {"parabolic_hole.ini", "parabolic_hole, N_cr = -0.01", {"material.N_cr", "-0.01", NULL}},
        {"parabolic_hole.ini", "parabolic_hole, N_cr = -0.05", {"material.N_cr", "-0.05", NULL}},
        {"elliptic_hole.ini", "elliptic_hole", {NULL}},
    };
    char err[ERRMSG_LEN];
    double loads[NL], t[REP][NL], tmed[NL];
    int status[NL];
    for (int i = 0; i < NL; i++)
        loads[i] = 0.001 * pow(5.0 / 0.001, (double)i / (NL - 1));
    fprintf(md, "## Small loads (default settings)\n\n");
    fprintf(md,
            "Cold solves at P = 0.001 and P = 1 (median of repeated cold solves), and warm log "
            "sweeps 0.001 ... 5 with %d loads ascending (`canopy sweep SCENE --loads "
            "0.001:5:%d --log`; one load step is a factor %.3f in P): the CPU time of each load "
            "step is the median over %d sweeps; the table gives the median step at P <= 0.003 "
            "and at 0.5 <= P <= 2 and their ratio (issue #3: at most 10).\n\n",
            NL, NL, pow(5.0 / 0.001, 1.0 / (NL - 1)), REP);
    fprintf(md, "| scene | cold P = 0.001 s | cold P = 1 s | ratio | sweep s | failed loads | "
                "step at P <= 0.003 s | step at 0.5 <= P <= 2 s | ratio |\n");
    fprintf(md, "|---|---|---|---|---|---|---|---|---|\n");
    double first[NL];
    for (size_t c = 0; c < sizeof HC / sizeof HC[0]; c++) {
        run_row cr[2];
        double Pc[2] = {0.001, 1.0};
        int okc = 1;
        for (int j = 0; j < 2; j++) {
            canopy_scene *sc = load_scene(dir, HC[c].file, HC[c].kv, err, sizeof err);
            okc = okc && sc && timed_solve(sc, Pc[j], &cr[j], err, sizeof err) == 0;
            canopy_scene_free(sc);
        }
        double total[REP];
        int bad = 0;
        for (int r = 0; r < REP; r++) {
            total[r] = timed_sweep(dir, HC[c].file, HC[c].kv, loads, NL, NULL, status, t[r]);
            bad = count_failed(status, NL);
        }
        for (int i = 0; i < NL; i++) {
            double v[REP];
            for (int r = 0; r < REP; r++)
                v[r] = t[r][i];
            tmed[i] = median(v, REP);
        }
        if (c == 0) memcpy(first, tmed, sizeof first);
        double lo[NL], hi[NL];
        int nlo = 0, nhi = 0;
        for (int i = 1; i < NL; i++) {
            if (loads[i] <= 0.003) lo[nlo++] = tmed[i];
            if (loads[i] >= 0.5 && loads[i] <= 2.0) hi[nhi++] = tmed[i];
        }
        double mlo = median(lo, nlo), mhi = median(hi, nhi);
        if (okc)
            fprintf(md, "| %s | %.3g | %.3g | %.0f |", HC[c].name, cr[0].seconds, cr[1].seconds,
                    cr[0].seconds / cr[1].seconds);
        else
            fprintf(md, "| %s | failed ||||", HC[c].name);
        fprintf(md, " %.3g | %d | %.3g | %.3g | %.1f |\n", median(total, REP), bad, mlo, mhi,
                mlo / mhi);
    }
    fprintf(md, "\nCPU time of single load steps of the parabolic_hole sweep (the first is the "
                "cold start at P = 0.001):\n\n| P | CPU s of the step to P |\n|---|---|\n");
    for (int i = 0; i < NL; i += 6)
        fprintf(md, "| %.4g | %.3g |\n", loads[i], first[i]);
    fprintf(md, "\n");
}

static void fmt_err(char *buf, size_t n, double e)
{
    if (isnan(e))
        snprintf(buf, n, "zones differ");
    else
        snprintf(buf, n, "%.1e", e);
}

/* --cases FILE: canopy's side of the comparison with scipy's solve_bvp
   (bench/peers/solve_bvp.py, issue #13) on parabolic_hole: cold solves at
   CASE_P and the 20-load uniform sweep 0.05 ... 2.5 (each load from the one
   before, canopy_sweep), at rtol 1e-12 (the reference, atol 1e-14) and at
   CASE_RTOLS (atol = rtol / 100). One row per solve:
     case P rtol cpu_seconds p lambda_theta0 max_Ns status shots
   cold rows: median CPU time of repeated cold solves (timed_solve); sweep
   rows: each load's step time, from the sweep whose total is the median of
   SWEEP_REPEATS; status 0 = converged. bench/peers/compare.py reads it. */
static const double CASE_P[] = {0.01, 0.1, 0.4, 1.0};
static const double CASE_RTOLS[] = {1e-12, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11};
#define NCASE_P (sizeof CASE_P / sizeof CASE_P[0])
#define NCASE_RTOLS (sizeof CASE_RTOLS / sizeof CASE_RTOLS[0])
#define CASE_SWEEP_N 20

static int write_cases(const char *path, const char *dir)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "work_precision: cannot open %s\n", path);
        return 1;
    }
    char err[ERRMSG_LEN];
    fprintf(f, "# canopy on parabolic_hole (bench/work_precision --cases); rtol 1e-12 is the "
               "reference\n# case P rtol cpu_seconds p lambda_theta0 max_Ns status shots\n");
    for (size_t j = 0; j < NCASE_RTOLS; j++) {
        char rt[32], at[32];
        snprintf(rt, sizeof rt, "%g", CASE_RTOLS[j]);
        snprintf(at, sizeof at, "%g", CASE_RTOLS[j] * 1e-2);
        const char *kv[] = {"solver.rtol", rt, "solver.atol", at, NULL};
        for (size_t i = 0; i < NCASE_P; i++) {
            canopy_scene *sc = load_scene(dir, "parabolic_hole.ini", kv, err, sizeof err);
            run_row row = {0};
            int ok = sc && timed_solve(sc, CASE_P[i], &row, err, sizeof err) == 0;
            canopy_scene_free(sc);
            if (ok)
                fprintf(f, "cold %.17g %g %.6e %.17g %.17g %.17g 0 %ld\n", CASE_P[i], CASE_RTOLS[j],
                        row.seconds, row.r.pressure, row.r.lambda_theta0, row.r.max_Ns,
                        row.r.shots);
            else
                fprintf(f, "cold %.17g %g nan nan nan nan 1 0\n", CASE_P[i], CASE_RTOLS[j]);
        }
        double loads[CASE_SWEEP_N], t[SWEEP_REPEATS][CASE_SWEEP_N], total[SWEEP_REPEATS];
        canopy_result res[CASE_SWEEP_N];
        int status[CASE_SWEEP_N];
        for (int i = 0; i < CASE_SWEEP_N; i++)
            loads[i] = 0.05 + (2.5 - 0.05) * i / (CASE_SWEEP_N - 1);
        for (int r = 0; r < SWEEP_REPEATS; r++)
            total[r] =
                timed_sweep(dir, "parabolic_hole.ini", kv, loads, CASE_SWEEP_N, res, status, t[r]);
        int best = 0; /* the sweep whose total is the median */
        for (int r = 0; r < SWEEP_REPEATS; r++) {
            int below = 0;
            for (int q = 0; q < SWEEP_REPEATS; q++)
                below += total[q] < total[r];
            if (below == SWEEP_REPEATS / 2) best = r;
        }
        for (int i = 0; i < CASE_SWEEP_N; i++) {
            if (status[i] == CANOPY_SUCCESS)
                fprintf(f, "sweep%d %.17g %g %.6e %.17g %.17g %.17g 0 %ld\n", CASE_SWEEP_N,
                        loads[i], CASE_RTOLS[j], t[best][i], res[i].pressure, res[i].lambda_theta0,
                        res[i].max_Ns, res[i].shots);
            else
                fprintf(f, "sweep%d %.17g %g %.6e nan nan nan 1 0\n", CASE_SWEEP_N, loads[i],
                        CASE_RTOLS[j], t[best][i]);
        }
        fflush(f);
        fprintf(stderr, "   cases: rtol %g done\n", CASE_RTOLS[j]);
    }
    fclose(f);
    return 0;
}

/* --build-times: the three timings that compare two SUNDIALS builds at the
   default settings (bench/run.sh --sundials): the 100-load sweep 0.05 ... 2.5
   (median of SWEEP_REPEATS) and cold solves at P = 0.01 and 1 (timed_solve),
   on parabolic_hole. Prints "name seconds" lines. */
static int build_times(const char *dir)
{
    enum { N = 100 };
    char err[ERRMSG_LEN];
    double loads[N], t[SWEEP_REPEATS];
    int status[N];
    for (int i = 0; i < N; i++)
        loads[i] = 0.05 + (2.5 - 0.05) * i / (N - 1);
    for (int r = 0; r < SWEEP_REPEATS; r++)
        t[r] = timed_sweep(dir, "parabolic_hole.ini", NULL, loads, N, NULL, status, NULL);
    printf("sweep100 %.6e %d\n", median(t, SWEEP_REPEATS), count_failed(status, N));
    const double Ps[] = {0.01, 1.0};
    for (int i = 0; i < 2; i++) {
        canopy_scene *sc = load_scene(dir, "parabolic_hole.ini", NULL, err, sizeof err);
        run_row row = {0};
        int ok = sc && timed_solve(sc, Ps[i], &row, err, sizeof err) == 0;
        canopy_scene_free(sc);
        printf("cold%g %.6e %d\n", Ps[i], ok ? row.seconds : NAN, !ok);
    }
    return 0;
}

int main(int argc, char **argv)
{
    const char *out = NULL, *data = NULL, *dir = "examples/scenes";
    const char *cases = NULL;
    int max_M = 1000000, quick = 0, profile_loop = 0, times = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--out") && i + 1 < argc)
            out = argv[++i];
        else if (!strcmp(argv[i], "--data") && i + 1 < argc)
            data = argv[++i];
        else if (!strcmp(argv[i], "--scenes") && i + 1 < argc)
            dir = argv[++i];
        else if (!strcmp(argv[i], "--max-steps") && i + 1 < argc)
            max_M = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--profile-loop") && i + 1 < argc)
            profile_loop = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--cases") && i + 1 < argc)
            cases = argv[++i];
        else if (!strcmp(argv[i], "--build-times"))
            times = 1;
        else if (!strcmp(argv[i], "--quick"))
            quick = 1, max_M = 10000;
        else {
            fprintf(stderr,
                    "usage: %s [--out FILE.md] [--data FILE.dat] [--scenes DIR] [--max-steps M] "
                    "[--quick]\n       %s --cases FILE [--scenes DIR]\n"
                    "       %s --build-times [--scenes DIR]\n",
                    argv[0], argv[0], argv[0]);
            return 2;
        }
    }
    char err[ERRMSG_LEN], b1[32], b2[32], b3[32], b4[32];
    if (cases) return write_cases(cases, dir);
    if (times) return build_times(dir);
    if (profile_loop > 0) {
        canopy_scene *sc = load_scene(dir, "parabolic_hole.ini", NULL, err, sizeof err);
        canopy_solver *s = sc ? canopy_solver_alloc(sc) : NULL;
        if (!s) {
            fprintf(stderr, "work_precision: %s\n", sc ? canopy_scene_errmsg(sc) : err);
            return 1;
        }
        for (int i = 0; i < profile_loop; i++) {
            canopy_result r;
            canopy_solver_reset(s);
            if (canopy_solve(s, 0.3, &r) != CANOPY_SUCCESS) return 1;
        }
        canopy_solver_free(s);
        canopy_scene_free(sc);
        return 0;
    }
    FILE *md = out ? fopen(out, "w") : stdout;
    FILE *dat = data ? fopen(data, "w") : NULL;
    if (!md || (data && !dat)) {
        fprintf(stderr, "work_precision: cannot open %s\n", !md ? out : data);
        return 1;
    }
    if (dat)
        fprintf(dat, "# work-precision runs of bench/work_precision (relative errors against "
                     "CVODE at rtol 1e-12)\n"
                     "# scene: 0 parabolic_hole P=0.3, 1 parabolic_hole P=1.9, 2 elliptic_hole "
                     "P=0.3, 3 elliptic_apex P=0.3\n"
                     "# method: 0 CVODE+KINSOL, 1 march (delta = 0.1/M), 2 march (paper: "
                     "M=1e4, delta1=1e-2, delta2=1e-3)\n"
                     "# scene method setting cpu_seconds err_p err_lambda_theta0 err_max_Ns "
                     "err_interfaces runs\n");

    const double rtols[NRTOL] = {1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11};
    int Ms[MAX_M], nM = 0;
    for (double M = 100; M <= max_M * 1.0001 && nM < MAX_M; M *= quick ? 10.0 : sqrt(10.0))
        Ms[nM++] = (int)(M + 0.5);

    fprintf(md, "# Performance: CVODE + KINSOL against the paper's marching scheme\n\n");
    fprintf(md, "Generated by `bench/run.sh` (equivalently `build/bench/work_precision --out "
                "docs/performance.md --data out/data/work_precision.dat`); the figure "
                "`out/figures/work_precision.png` comes from `gnuplot plots/work_precision.gp`. "
                "Do not edit by hand.\n\n");
    fprintf(md,
            "Machine: 2 cores (the runs are single-threaded), CPU time from "
            "`CLOCK_PROCESS_CPUTIME_ID`, each time the median of %d-%d cold solves (one "
            "solve for runs above %.0f s; a fresh solver per solve, so neither route starts "
            "from a previous solution). Build type RelWithDebInfo (-O2 -g).\n\n",
            MIN_RUNS, MAX_RUNS, LONG_RUN);
    fprintf(md, "Errors are relative: p, lambda_theta0, max N_s; interfaces: max |s - s_ref| / S "
                "over all zone ends. Reference: CVODE + KINSOL at rtol = 1e-12 (atol = 1e-14), "
                "cross-checked against ring-down shooting (`solver.direction = ring`) at the same "
                "tolerance (elliptic_apex: the solve goes from the apex down, by multiple "
                "shooting). "
                "CVODE runs use atol = rtol / 100. March runs use delta_1 = delta_2 = 0.1 / M so "
                "that the tolerances stay below the O(1/M) discretisation error.\n\n");

    double speed_min_all = INFINITY;
    for (size_t k = 0; k < NCASES; k++) {
        const scene_case *c = &CASES[k];
        fprintf(md, "## %s, P = %g\n\n", c->name, c->P);
        fprintf(stderr, "== %s P=%g\n", c->name, c->P);
        const char *kref[] = {"solver.rtol", "1e-12", "solver.atol", "1e-14", NULL};
        const char *kring[] = {"solver.rtol",      "1e-12", "solver.atol", "1e-14",
                               "solver.direction", "ring",  NULL};
        canopy_scene *sc = load_scene(dir, c->file, kref, err, sizeof err);
        run_row ref = {0}, ring = {0};
        if (!sc || timed_solve(sc, c->P, &ref, err, sizeof err) != 0) {
            fprintf(md, "Skipped: the reference solve fails (%s).\n\n", err);
            canopy_scene_free(sc);
            continue;
        }
        canopy_scene_free(sc);
        sc = load_scene(dir, c->file, kring, err, sizeof err);
        int ring_ok = sc && timed_solve(sc, c->P, &ring, err, sizeof err) == 0;
        if (ring_ok && ring.r.pressure == ref.r.pressure &&
            ring.r.rhs_evaluations == ref.r.rhs_evaluations) {
            fprintf(md,
                    "Reference p = %.12g, lambda_theta0 = %.12g, max N_s = %.12g, %d zone(s). "
                    "Not cross-checked: `solver.direction = ring` gives the identical solve here "
                    "(the apex route always shoots from the apex down).\n\n",
                    ref.r.pressure, ref.r.lambda_theta0, ref.r.max_Ns, ref.r.nzones);
        } else if (ring_ok) {
            errors(&ring, &ref.r);
            fmt_err(b4, sizeof b4, ring.eif);
            fprintf(md,
                    "Reference p = %.12g, lambda_theta0 = %.12g, max N_s = %.12g, %d zone(s). "
                    "Ring-down shooting at rtol 1e-12 differs by %.1e (p), %.1e (lambda_theta0), "
                    "%.1e (max N_s), %s (interfaces).\n\n",
                    ref.r.pressure, ref.r.lambda_theta0, ref.r.max_Ns, ref.r.nzones, ring.ep,
                    ring.elt, ring.eNs, b4);
        } else {
            fprintf(md, "Reference p = %.12g; ring-down cross-check failed: %s.\n\n",
                    ref.r.pressure, err);
        }
        canopy_scene_free(sc);

        run_row cv[NRTOL], mt[MAX_M], mp;
        memset(cv, 0, sizeof cv), memset(mt, 0, sizeof mt), memset(&mp, 0, sizeof mp);
        fprintf(md, "| method | setting | CPU s | runs | err p | err lambda_theta0 | err max N_s "
                    "| err interfaces | shots | steps or rhs |\n");
        fprintf(md, "|---|---|---|---|---|---|---|---|---|---|\n");
        for (int i = 0; i < NRTOL; i++) {
            char rt[32], at[32];
            snprintf(rt, sizeof rt, "%g", rtols[i]);
            snprintf(at, sizeof at, "%g", rtols[i] * 1e-2);
            const char *kv[] = {"solver.rtol", rt, "solver.atol", at, NULL};
            sc = load_scene(dir, c->file, kv, err, sizeof err);
            cv[i].setting = rtols[i];
            cv[i].ok = sc && timed_solve(sc, c->P, &cv[i], err, sizeof err) == 0;
            canopy_scene_free(sc);
            if (!cv[i].ok) {
                fprintf(md, "| CVODE+KINSOL | rtol %g | failed: %s |||||||\n", rtols[i], err);
                continue;
            }
            errors(&cv[i], &ref.r);
            fmt_err(b4, sizeof b4, cv[i].eif);
            fprintf(
                md,
                "| CVODE+KINSOL%s | rtol %g | %.3g | %d | %.1e | %.1e | %.1e | %s | %ld | %ld |\n",
                rtols[i] == 1e-8 ? " (default)" : "", rtols[i], cv[i].seconds, cv[i].runs, cv[i].ep,
                cv[i].elt, cv[i].eNs, b4, cv[i].r.shots, cv[i].r.rhs_evaluations);
            if (dat)
                fprintf(dat, "%zu 0 %g %.6e %.6e %.6e %.6e %.6e %d\n", k, rtols[i], cv[i].seconds,
                        cv[i].ep, cv[i].elt, cv[i].eNs, cv[i].eif, cv[i].runs);
        }
        for (int i = 0; i <= nM; i++) {
            int paper = i == nM, M = paper ? 10000 : Ms[i];
            char ms[32], d1[32], d2[32];
            snprintf(ms, sizeof ms, "%d", M);
            snprintf(d1, sizeof d1, "%g", paper ? 1e-2 : 0.1 / M);
            snprintf(d2, sizeof d2, "%g", paper ? 1e-3 : 0.1 / M);
            const char *kv[] = {"solver.method",
                                "march",
                                "solver.march_steps",
                                ms,
                                "solver.march_delta1",
                                d1,
                                "solver.march_delta2",
                                d2,
                                "solver.apex_eps_phi",
                                "0.07",
                                NULL};
            run_row *row = paper ? &mp : &mt[i];
            sc = load_scene(dir, c->file, kv, err, sizeof err);
            row->setting = M;
            fprintf(stderr, "   march M=%d%s\n", M, paper ? " (paper)" : "");
            row->ok = sc && timed_solve(sc, c->P, row, err, sizeof err) == 0;
            canopy_scene_free(sc);
            if (!row->ok) {
                fprintf(md, "| march%s | M %d | failed: %s |||||||\n", paper ? " (paper)" : "", M,
                        err);
                continue;
            }
            errors(row, &ref.r);
            fmt_err(b4, sizeof b4, row->eif);
            double tc = cvode_time_at(cv, NRTOL, row->ep);
            if (!isnan(tc) && !paper && strstr(c->name, "hole"))
                speed_min_all = fmin(speed_min_all, row->seconds / tc);
            snprintf(b1, sizeof b1, "%s", paper ? "M 10000, d1 1e-2, d2 1e-3" : "");
            if (!paper) snprintf(b1, sizeof b1, "M %d, d %.0e", M, 0.1 / M);
            snprintf(b2, sizeof b2, "%.1e", row->ep);
            snprintf(b3, sizeof b3, "%s", "");
            fprintf(md, "| march%s | %s | %.3g | %d | %s | %.1e | %.1e | %s | %ld | %ld |\n",
                    paper ? " (paper)" : "", b1, row->seconds, row->runs, b2, row->elt, row->eNs,
                    b4, row->r.shots, row->r.rhs_evaluations);
            if (dat)
                fprintf(dat, "%zu %d %d %.6e %.6e %.6e %.6e %.6e %d\n", k, paper ? 2 : 1, M,
                        row->seconds, row->ep, row->elt, row->eNs, row->eif, row->runs);
        }
        if (dat) fprintf(dat, "\n");
        /* summary: speed ratios and fitted slopes */
        fprintf(md, "\n");
        double x[MAX_M + NRTOL], y[MAX_M + NRTOL];
        int n = 0;
        for (int i = 0; i < NRTOL; i++)
            if (cv[i].ok && cv[i].ep > 1e-13)
                x[n] = log(1.0 / cv[i].ep), y[n] = log(cv[i].seconds), n++;
        double s_cv_err = n >= 2 ? slope(x, y, n) : NAN;
        n = 0;
        for (int i = 0; i < NRTOL; i++)
            if (cv[i].ok) x[n] = log(1.0 / cv[i].setting), y[n] = log(cv[i].seconds), n++;
        double s_cv_tol = n >= 2 ? slope(x, y, n) : NAN;
        n = 0;
        for (int i = 0; i < nM; i++)
            if (mt[i].ok && mt[i].ep > 0)
                x[n] = log(1.0 / mt[i].ep), y[n] = log(mt[i].seconds), n++;
        double s_m_err = n >= 2 ? slope(x, y, n) : NAN;
        n = 0;
        for (int i = 0; i < nM; i++)
            if (mt[i].ok && mt[i].ep > 0) x[n] = log(mt[i].setting), y[n] = log(mt[i].ep), n++;
        double s_m_order = n >= 2 ? -slope(x, y, n) : NAN;
        fprintf(md, "| summary | value |\n|---|---|\n");
        fprintf(md, "| CVODE: d log(time) / d log(1/err p) | %.2f |\n", s_cv_err);
        fprintf(md, "| CVODE: d log(time) / d log(1/rtol) | %.2f |\n", s_cv_tol);
        fprintf(md, "| march: d log(time) / d log(1/err p) | %.2f |\n", s_m_err);
        fprintf(md, "| march: observed order in M, -d log(err p) / d log M | %.2f |\n", s_m_order);
        double rmin = INFINITY, rmax = 0;
        for (int i = 0; i < nM; i++) {
            if (!mt[i].ok) continue;
            double tc = cvode_time_at(cv, NRTOL, mt[i].ep);
            if (isnan(tc)) continue;
            rmin = fmin(rmin, mt[i].seconds / tc), rmax = fmax(rmax, mt[i].seconds / tc);
        }
        if (rmax > 0)
            fprintf(md,
                    "| march time / CVODE time at equal err p (min, max over the M whose error is "
                    "within the CVODE range) | %.0f, %.0f |\n",
                    rmin, rmax);
        else
            fprintf(md, "| march time / CVODE time at equal err p | no march run reaches the "
                        "CVODE error range |\n");
        if (mp.ok && cv[5].ok)
            fprintf(md,
                    "| paper settings against default rtol 1e-8: time ratio, err p | %.2g, %.1e "
                    "vs %.1e |\n",
                    mp.seconds / cv[5].seconds, mp.ep, cv[5].ep);
        fprintf(md, "\n");
    }
    fprintf(md,
            "Smallest march / CVODE time ratio at equal error in p over all hole scenes: "
            "%.0f.\n\n",
            speed_min_all);

    report_sweeps(md, dir);
    report_small_loads(md, dir);
    fprintf(md,
            "## Notes\n\n"
            "* The march is first order in M (an explicit one-step scheme in phibar, rbar and I); "
            "with delta_1 = delta_2 = 0.1 / M its cost grows like M times the number of shots, "
            "and the number of shots grows slowly with the tighter deltas (bisection).\n"
            "* The march's max N_s can stay wrong by percents at every M when the maximum sits at "
            "the ring E: there N_s = (P - I) / (2 pi r sin phibar) is 0/0 (formulation.md, "
            "section 1).\n"
            "* elliptic_apex: the CVODE route solves from the apex down (equibiaxial cap, "
            "multiple shooting), and its rows are measured like the others. The march's no-hole "
            "variant (Section 4.4) runs too, but conditions (49) do not determine p: both say "
            "that the vertex of the apex parabola is on the axis, and the first guess "
            "p = P / (pi r0^2) already meets them; the isotropy defect at Q is reported in "
            "residual_norm (about 1.5 at the paper's settings). So its errors in p do not "
            "shrink with M, and the apex rows are left out of the smallest speed ratio above.\n"
            "* Debian 12 builds SUNDIALS 6.4 without optimisation: its nvector_serial kernels "
            "run at -O0 (`objdump -d` of libsundials_cvode.so shows every loop variable on the "
            "stack). With states of 4 or 16 components CVODE's cost is its vector operations, so "
            "canopy gives CVODE serial vectors whose hot operations are its own loops "
            "(src/vector.c), compiled with the project's flags: at HEAD~2 this halved the "
            "instruction count of a warm solve (callgrind: 2.36e9 -> 1.25e9 instructions for 60 "
            "warm solves at 1 <= P <= 2). CVODE's integrator core stays at -O0 and is most of "
            "what remains (see the profile).\n"
            "* A single-shooting solve is accurate to about rtol times its conditioning: at the "
            "default rtol the error in p reaches 1e-7 near P = 0.22 and 1.9 (sensitivity "
            "4e3 and 2e3); multiple shooting, with its short segments, stays near 1e-8. The "
            "sweep table above gives the price of tightening rtol.\n\n");
    if (out) fclose(md);
    if (dat) fclose(dat);
    return 0;
}
