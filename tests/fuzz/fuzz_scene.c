/*
 * libFuzzer target for the scene parser and for --set values: the input is
 * a scene file, optionally followed by a NUL byte and "section.key=value"
 * lines applied with canopy_scene_set (as --set does), then the scene is
 * validated. Only parsing and validation run, never the solver.
 *
 * The scene is written to DIR/scene.ini in a private temporary directory
 * that also holds a valid shape table (shape.dat) and pressure table
 * (pressure.dat), so relative paths in fuzzed scenes can reach the table
 * checks. Referenced files that are not regular files (/dev/stdin, FIFOs,
 * /proc) are not validated: reading them could block.
 *
 * Build: cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DCANOPY_FUZZ=ON
 * Run:   build-fuzz/tests/fuzz/fuzz_scene -max_total_time=60 -timeout=5 NEWDIR tests/fuzz/corpus
 */
#define _POSIX_C_SOURCE 200809L

#include "canopy_impl.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static char dir_path[64], scene_path[256];

static void write_file(const char *dir, const char *name, const char *text)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    if (!f || fputs(text, f) < 0 || fclose(f) != 0) abort();
}

/* Removes the directory at exit (libFuzzer exits normally after its runs). */
static void cleanup(void)
{
    static const char *const names[] = {"scene.ini", "shape.dat", "pressure.dat"};
    char path[256];
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        snprintf(path, sizeof path, "%s/%s", dir_path, names[i]);
        remove(path);
    }
    remove(dir_path);
}

static void setup(void)
{
    snprintf(dir_path, sizeof dir_path, "%s", "/tmp/canopy_fuzz.XXXXXX");
    const char *dir = mkdtemp(dir_path);
    if (!dir) abort();
    atexit(cleanup);
    snprintf(scene_path, sizeof scene_path, "%s/scene.ini", dir);
    write_file(dir, "shape.dat", "# z r\n0 2\n0.5 2.6\n1 2.9\n1.5 2.4\n2 1\n");
    write_file(dir, "pressure.dat", "# chi f\n0 1\n0.5 1.2\n1 0.8\n");
}

/* A file validate may read without blocking: absent, or a regular file. */
static int safe_to_read(const char *path)
{
    struct stat st;
    if (!path) return 1;
    if (strncmp(path, "/proc/", 6) == 0 || strncmp(path, "/sys/", 5) == 0) return 0;
    if (stat(path, &st) != 0) return 1;
    return S_ISREG(st.st_mode) && st.st_size < (1 << 20);
}

/* Status codes the scene functions may return. */
static void check_status(int st, const canopy_scene *sc)
{
    if (st != CANOPY_SUCCESS && st != CANOPY_EINVAL && st != CANOPY_EIO && st != CANOPY_ENOMEM &&
        st != CANOPY_EUNSUPPORTED)
        abort();
    if (strlen(canopy_scene_errmsg(sc)) >= ERRMSG_LEN) abort();
    if (st != CANOPY_SUCCESS && canopy_scene_errmsg(sc)[0] == '\0') abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!scene_path[0]) setup();
    const uint8_t *nul = memchr(data, '\0', size);
    size_t scene_len = nul ? (size_t)(nul - data) : size;

    FILE *f = fopen(scene_path, "w");
    if (!f) abort();
    if (scene_len && fwrite(data, 1, scene_len, f) != scene_len) abort();
    if (fclose(f) != 0) abort();

    canopy_scene *sc = canopy_scene_alloc();
    if (!sc) return 0;
    check_status(canopy_scene_load(sc, scene_path), sc);

    if (nul) {
        /* The rest: "key=value" lines for canopy_scene_set. */
        size_t n = size - scene_len - 1;
        char *sets = malloc(n + 1);
        if (!sets) abort();
        memcpy(sets, nul + 1, n);
        sets[n] = '\0';
        for (char *line = sets, *next; line; line = next) {
            next = strchr(line, '\n');
            if (next) *next++ = '\0';
            char *eq = strchr(line, '=');
            if (eq) *eq = '\0';
            check_status(canopy_scene_set(sc, line, eq ? eq + 1 : "", NULL), sc);
        }
        free(sets);
    }

    canopy_scene *copy = canopy_scene_clone(sc);
    if (safe_to_read(sc->shape_file) && safe_to_read(sc->pressure_file)) {
        check_status(canopy_scene_validate(sc), sc);
        /* Validating twice (as --set after a load does) must agree. */
        if (copy) {
            int a = canopy_scene_validate(copy), b = canopy_scene_validate(copy);
            if (a != b) abort();
        }
    }
    canopy_scene_free(copy);
    canopy_scene_free(sc);
    return 0;
}
