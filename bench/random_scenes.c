/*
 * Random-scene benchmark: for seeds FROM..TO (default 1..500) builds the
 * random scene of tests/random_scene.c, solves it cold at its load.P with a
 * fresh solver and default settings, checks the solution a posteriori with
 * canopy_verify, and classifies each scene:
 *
 *   converged      canopy_solve succeeded and defect <= canopy_verify_bound
 *   defect         canopy_solve succeeded but the defect is larger
 *   failed         canopy_solve failed (status word and message)
 *
 * It prints a summary (counts, percentages per family, failure categories,
 * CPU time per scene) and one line per scene that did not converge, with
 * its description: `canopy solve /dev/null --set WORD...` with the words of
 * the description reproduces it. --markdown FILE writes the same as a
 * markdown section (docs/hard_cases.md, "Random scenes"); --table FILE one
 * line per scene (seed, family, outcome, shots, CPU seconds, defect, ODE
 * steps), to compare two builds seed by seed (the counts are exact, CPU
 * times on a shared machine are not). --rtol R solves every scene at
 * solver.rtol = R, solver.atol = R / 100 instead of the defaults (the cold
 * start at loose tolerances, solver.c: cold_start). --flat draws the scenes
 * of the flat family instead (flat, conical and extended-skirt canopies,
 * random_scene_of).
 *
 * usage: random_scenes [N | --seeds FROM:TO] [--data DIR] [--markdown FILE] [--table FILE]
 *                      [--rtol R] [--flat] [--quiet]
 */
#define _POSIX_C_SOURCE 200809L

#include "canopy.h"
#include "random_scene.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define DESC_LEN 2048
#define MSG_LEN 512
#define CATEGORY_LEN 240
#define MAX_CATEGORIES 64

/* LIMIT: the load exceeds the canopy's limit load, and a cold solve at
   LIMIT_CHECK times that load converges with a small defect. */
enum outcome { OK = 0, DEFECT, FAILED, LIMIT };
#define LIMIT_CHECK 0.98

typedef struct {
    unsigned long long seed;
    int family, outcome, status;
    double defect, cpu;
    long shots; /* of the solve at load.P (-1: it did not converge) */
    long steps; /* its ODE steps (-1 likewise) */
    char desc[DESC_LEN], msg[MSG_LEN];
} scene_run;

typedef struct {
    char text[CATEGORY_LEN];
    int count;
    unsigned long long example; /* the first seed */
} category;

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int family_index(const char *name)
{
    for (int i = 0; i < RS_FAMILIES; i++)
        if (strcmp(name, random_scene_families[i]) == 0) return i;
    return 0;
}

/* The message without its "no solution at P = ...: ", with every number
   replaced by '#' and cut at the first ';' (what follows is the last
   failed shot, a detail), for grouping. */
static void category_of(const scene_run *r, char *out, size_t size)
{
    size_t k = (size_t)snprintf(out, size, "%s: ", canopy_status_word(r->status));
    const char *m = r->msg, *prefix = "no solution at P = ";
    if (strncmp(m, prefix, strlen(prefix)) == 0 && strstr(m, ": ")) m = strstr(m, ": ") + 2;
    const char *m0 = m;
    while (*m && *m != ';' && k + 2 < size) {
        int num_start = isdigit((unsigned char)m[0]) ||
                        ((m[0] == '-' || m[0] == '.') && isdigit((unsigned char)m[1]));
        if (num_start && (m == m0 || !isalpha((unsigned char)m[-1]))) {
            char *end;
            strtod(m, &end);
            if (end > m) {
                out[k++] = '#';
                m = end;
                continue;
            }
        }
        out[k++] = *m++;
    }
    out[k] = '\0';
}

/* The scene's tolerances: solver.rtol = R and solver.atol = R / 100, added
   to its description. */
static int set_rtol(canopy_scene *sc, double R, char *desc, size_t size)
{
    char words[2][64];
    snprintf(words[0], sizeof words[0], "solver.rtol=%.17g", R);
    snprintf(words[1], sizeof words[1], "solver.atol=%.17g", R / 100.0);
    for (int i = 0; i < 2; i++) {
        char *eq = strchr(words[i], '=');
        *eq = '\0';
        int st = canopy_scene_set(sc, words[i], eq + 1, ".");
        *eq = '=';
        if (st != CANOPY_SUCCESS) return st;
        size_t k = strlen(desc);
        snprintf(desc + k, size - k, " %s", words[i]);
    }
    return CANOPY_SUCCESS;
}

static void run_one(unsigned long long seed, int flat, const char *data_dir, double rtol,
                    scene_run *r)
{
    memset(r, 0, sizeof *r);
    r->seed = seed;
    r->family = family_index(random_scene_family_of(seed, flat));
    r->defect = NAN;
    canopy_scene *sc = canopy_scene_alloc();
    if (!sc) {
        r->outcome = FAILED, r->status = CANOPY_ENOMEM;
        snprintf(r->msg, sizeof r->msg, "out of memory");
        return;
    }
    int st = random_scene_of(seed, flat, sc, r->desc, sizeof r->desc, data_dir);
    if (st >= 0 && isfinite(rtol)) st = set_rtol(sc, rtol, r->desc, sizeof r->desc);
    canopy_solver *s = st >= 0 ? canopy_solver_alloc(sc) : NULL;
    if (!s) {
        r->outcome = FAILED, r->status = st < 0 ? st : CANOPY_EINVAL;
        snprintf(r->msg, sizeof r->msg, "scene: %s", canopy_scene_errmsg(sc));
        canopy_scene_free(sc);
        return;
    }
    canopy_result res;
    double t0 = cpu_now();
    st = canopy_solve(s, canopy_scene_load_P(sc), &res);
    r->cpu = cpu_now() - t0;
    r->status = st;
    r->shots = st == CANOPY_SUCCESS ? (long)res.shots : -1;
    r->steps = st == CANOPY_SUCCESS ? (long)res.ode_steps : -1;
    if (st == CANOPY_ELIMIT) {
        /* the same scene just below the limit load must solve */
        double limit = canopy_solver_limit_load(s), Pl = LIMIT_CHECK * limit;
        canopy_solver_reset(s);
        canopy_verify_info info;
        int ls = canopy_solve(s, Pl, &res);
        if (ls == CANOPY_SUCCESS) ls = canopy_verify_detail(s, CANOPY_VERIFY_POINTS, &info);
        if (ls == CANOPY_SUCCESS && info.defect <= canopy_verify_bound(s)) {
            r->outcome = LIMIT;
            snprintf(r->msg, sizeof r->msg, "limit load %.10g (%.2f of it converges)", limit,
                     LIMIT_CHECK);
        } else {
            r->outcome = FAILED;
            snprintf(r->msg, sizeof r->msg, "limit load %.10g, but %.2f of it fails: %s", limit,
                     LIMIT_CHECK,
                     ls == CANOPY_SUCCESS ? "defect too large" : canopy_solver_errmsg(s));
        }
    } else if (st != CANOPY_SUCCESS) {
        r->outcome = FAILED;
        snprintf(r->msg, sizeof r->msg, "%s", canopy_solver_errmsg(s));
    } else {
        canopy_verify_info info;
        int vs = canopy_verify_detail(s, CANOPY_VERIFY_POINTS, &info);
        r->defect = info.defect;
        double bound = canopy_verify_bound(s);
        if (vs != CANOPY_SUCCESS || !(info.defect <= bound)) {
            r->outcome = DEFECT;
            snprintf(r->msg, sizeof r->msg, "defect %.3g > %.3g (ode %.3g, ends %.3g; %s)",
                     info.defect, bound, info.ode_defect, info.end_defect, info.message);
        }
    }
    canopy_solver_free(s);
    canopy_scene_free(sc);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double percent(int k, int n)
{
    return n ? 100.0 * k / n : 0.0;
}

/* x as 1e-6 where it is a power of ten, else as %g. */
static void tenth_power(double x, char *out, size_t size)
{
    const double e = round(log10(x));
    if (fabs(x / pow(10.0, e) - 1.0) < 1e-12)
        snprintf(out, size, "1e%d", (int)e);
    else
        snprintf(out, size, "%g", x);
}

/* The report, in plain text or markdown. */
static void report(FILE *f, int md, int flat, double rtol, const scene_run *runs, int n,
                   const category *cats, int ncat)
{
    int count[4] = {0}, fam_n[RS_FAMILIES] = {0}, fam_ok[RS_FAMILIES] = {0};
    double *t = malloc((size_t)n * sizeof *t), tsum = 0.0, dmax = 0.0;
    int slow[3] = {-1, -1, -1};
    for (int i = 0; i < n; i++) {
        count[runs[i].outcome]++;
        fam_n[runs[i].family]++;
        fam_ok[runs[i].family] += runs[i].outcome == OK;
        t[i] = runs[i].cpu;
        tsum += runs[i].cpu;
        if (runs[i].outcome == OK) dmax = fmax(dmax, runs[i].defect);
    }
    qsort(t, (size_t)n, sizeof *t, cmp_double);
    double med = n ? (n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2])) : 0.0;
    double tmax = n ? t[n - 1] : 0.0;
    free(t);
    unsigned long long s0 = n ? runs[0].seed : 0, s1 = n ? runs[n - 1].seed : 0;

    if (md) {
        char opt[64] = "", how[96] = "default settings", r[3][24];
        tenth_power(isfinite(rtol) ? 100.0 * rtol : 1e-6, r[0], sizeof r[0]);
        if (isfinite(rtol)) {
            tenth_power(rtol, r[1], sizeof r[1]), tenth_power(rtol / 100.0, r[2], sizeof r[2]);
            snprintf(opt, sizeof opt, " --rtol %s", r[1]);
            snprintf(how, sizeof how, "solver.rtol = %s, solver.atol = %s", r[1], r[2]);
        }
        if (flat) snprintf(opt + strlen(opt), sizeof opt - strlen(opt), " --flat");
        fprintf(f,
                "Seeds %llu … %llu (`bench/random_scenes --seeds %llu:%llu%s`), each solved cold "
                "at its `load.P` with %s and checked with `canopy_verify` "
                "(bound 100 rtol = %s):\n\n",
                s0, s1, s0, s1, opt, how, r[0]);
        fprintf(f, "| outcome | scenes | share |\n|---|---|---|\n");
        fprintf(f, "| converged, defect <= 100 rtol | %d | %.1f %% |\n", count[OK],
                percent(count[OK], n));
        fprintf(f, "| converged, defect too large | %d | %.1f %% |\n", count[DEFECT],
                percent(count[DEFECT], n));
        fprintf(f, "| beyond a limit load (0.98 of it converges) | %d | %.1f %% |\n", count[LIMIT],
                percent(count[LIMIT], n));
        fprintf(f, "| failed | %d | %.1f %% |\n\n", count[FAILED], percent(count[FAILED], n));
        fprintf(f, "| family | scenes | converged |\n|---|---|---|\n");
        for (int k = 0; k < RS_FAMILIES; k++)
            if (fam_n[k])
                fprintf(f, "| %s | %d | %d (%.1f %%) |\n", random_scene_families[k], fam_n[k],
                        fam_ok[k], percent(fam_ok[k], fam_n[k]));
        fprintf(f,
                "\nCPU time per scene: median %.3g s, max %.3g s, total %.3g s. Largest "
                "defect of a converged scene: %.3g.\n\n",
                med, tmax, tsum, dmax);
        if (ncat) {
            fprintf(f, "| failure (numbers as #) | scenes | first seed |\n|---|---|---|\n");
            for (int k = 0; k < ncat; k++)
                fprintf(f, "| %s | %d | %llu |\n", cats[k].text, cats[k].count, cats[k].example);
            fprintf(f, "\nSeeds that did not converge (`bench/random_scenes --seeds K:K` prints "
                       "the scene and the message):");
            for (int i = 0, first = 1; i < n; i++) {
                if (runs[i].outcome == OK) continue;
                fprintf(f, "%s%llu", first ? " " : ", ", runs[i].seed);
                first = 0;
            }
            fprintf(f, ".\n\n");
        }
        return;
    }
    fprintf(f, "random scenes: seeds %llu..%llu, %d scenes\n", s0, s1, n);
    fprintf(f, "  converged (defect <= 100 rtol)  %4d  %5.1f %%\n", count[OK],
            percent(count[OK], n));
    fprintf(f, "  converged, defect too large     %4d  %5.1f %%\n", count[DEFECT],
            percent(count[DEFECT], n));
    fprintf(f, "  beyond a limit load (0.98 ok)   %4d  %5.1f %%\n", count[LIMIT],
            percent(count[LIMIT], n));
    fprintf(f, "  failed                          %4d  %5.1f %%\n", count[FAILED],
            percent(count[FAILED], n));
    /* the slowest scenes */
    for (int k = 0; k < 3 && k < n; k++) {
        int w = -1;
        for (int i = 0; i < n; i++) {
            int taken = 0;
            for (int j = 0; j < k; j++)
                taken = taken || slow[j] == i;
            if (!taken && (w < 0 || runs[i].cpu > runs[w].cpu)) w = i;
        }
        slow[k] = w;
        fprintf(f, "  slowest %d: seed %llu, %.3g s (%s)\n", k + 1, runs[w].seed, runs[w].cpu,
                runs[w].outcome == OK ? "converged" : canopy_status_word(runs[w].status));
    }
    for (int k = 0; k < RS_FAMILIES; k++)
        if (fam_n[k])
            fprintf(f, "  family %-9s %4d scenes, %4d converged (%.1f %%)\n",
                    random_scene_families[k], fam_n[k], fam_ok[k], percent(fam_ok[k], fam_n[k]));
    fprintf(f, "  cpu time per scene: median %.3g s, max %.3g s, total %.3g s\n", med, tmax, tsum);
    fprintf(f, "  largest defect of a converged scene: %.3g\n", dmax);
    if (ncat) fprintf(f, "failure categories (numbers as #):\n");
    for (int k = 0; k < ncat; k++)
        fprintf(f, "  %4d  %s  (first: seed %llu)\n", cats[k].count, cats[k].text, cats[k].example);
}

static int cmp_category(const void *a, const void *b)
{
    const category *x = a, *y = b;
    return y->count - x->count;
}

static int usage(void)
{
    fprintf(stderr, "usage: random_scenes [N | --seeds FROM:TO] [--data DIR] [--markdown FILE] "
                    "[--table FILE] [--rtol R] [--flat] [--quiet]\n");
    return 1;
}

int main(int argc, char **argv)
{
    unsigned long long from = 1, to = 500;
    const char *data_dir = "tests/data", *md_path = NULL, *table_path = NULL;
    int quiet = 0, flat = 0;
    double rtol = NAN;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--seeds") == 0 && i + 1 < argc) {
            if (sscanf(argv[++i], "%llu:%llu", &from, &to) != 2 || to < from) return usage();
        } else if (strcmp(argv[i], "--data") == 0 && i + 1 < argc) {
            data_dir = argv[++i];
        } else if (strcmp(argv[i], "--markdown") == 0 && i + 1 < argc) {
            md_path = argv[++i];
        } else if (strcmp(argv[i], "--table") == 0 && i + 1 < argc) {
            table_path = argv[++i];
        } else if (strcmp(argv[i], "--rtol") == 0 && i + 1 < argc) {
            char *end;
            rtol = strtod(argv[++i], &end);
            if (*end || !(rtol > 0.0 && rtol < 1.0)) return usage();
        } else if (strcmp(argv[i], "--quiet") == 0) {
            quiet = 1;
        } else if (strcmp(argv[i], "--flat") == 0) {
            flat = 1;
        } else if (isdigit((unsigned char)argv[i][0])) {
            from = 1;
            to = strtoull(argv[i], NULL, 10);
            if (to < 1) return usage();
        } else {
            return usage();
        }
    }
    int n = (int)(to - from + 1);
    scene_run *runs = calloc((size_t)n, sizeof *runs);
    category *cats = calloc(MAX_CATEGORIES, sizeof *cats);
    if (!runs || !cats) return 5;
    int ncat = 0;
    for (int i = 0; i < n; i++) {
        scene_run *r = &runs[i];
        run_one(from + (unsigned long long)i, flat, data_dir, rtol, r);
        if (!quiet && isatty(2)) fprintf(stderr, "\rseed %llu (%d/%d)", r->seed, i + 1, n);
        if (r->outcome == OK) continue;
        char c[CATEGORY_LEN];
        if (r->outcome == DEFECT)
            snprintf(c, sizeof c, "converged, defect too large");
        else
            category_of(r, c, sizeof c);
        int k = 0;
        while (k < ncat && strcmp(cats[k].text, c) != 0)
            k++;
        if (k == ncat && ncat < MAX_CATEGORIES) {
            snprintf(cats[ncat].text, sizeof cats[ncat].text, "%s", c);
            cats[ncat++].example = r->seed;
        }
        if (k < MAX_CATEGORIES) cats[k].count++;
    }
    if (!quiet && isatty(2)) fprintf(stderr, "\r%40s\r", "");
    qsort(cats, (size_t)ncat, sizeof *cats, cmp_category);

    report(stdout, 0, flat, rtol, runs, n, cats, ncat);
    if (!quiet) {
        printf("not converged (seed family status: message / scene):\n");
        for (int i = 0; i < n; i++) {
            const scene_run *r = &runs[i];
            if (r->outcome == OK) continue;
            printf("  seed %llu %s %s: %s\n      %s\n", r->seed, random_scene_families[r->family],
                   r->outcome == DEFECT ? "defect" : canopy_status_word(r->status), r->msg,
                   r->desc);
        }
    }
    if (table_path) {
        static const char *const words[] = {"converged", "defect", "failed", "limit"};
        FILE *f = fopen(table_path, "w");
        if (!f) {
            fprintf(stderr, "random_scenes: cannot write %s\n", table_path);
            return 4;
        }
        fprintf(f, "# seed family outcome shots cpu_seconds defect steps\n");
        for (int i = 0; i < n; i++)
            fprintf(f, "%llu %s %s %ld %.6f %.3g %ld\n", runs[i].seed,
                    random_scene_families[runs[i].family], words[runs[i].outcome], runs[i].shots,
                    runs[i].cpu, runs[i].defect, runs[i].steps);
        fclose(f);
    }
    if (md_path) {
        FILE *f = fopen(md_path, "w");
        if (!f) {
            fprintf(stderr, "random_scenes: cannot write %s\n", md_path);
            return 4;
        }
        report(f, 1, flat, rtol, runs, n, cats, ncat);
        fclose(f);
    }
    free(runs);
    free(cats);
    return 0;
}
