/*
 * Random scenes (see random_scene.h for the families and the documented
 * ranges). Each draw builds a list of key=value words, checks them on a
 * scratch scene with canopy_scene_validate, and only then sets them on the
 * caller's scene, so that a rejected draw leaves nothing behind.
 */
#include "random_scene.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_KEYS 24
#define VALUE_LEN 1024

/* ---- PRNG: xoshiro256** seeded by splitmix64 (Blackman, Vigna) ---------- */

typedef struct {
    uint64_t s[4];
} rng;

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static uint64_t rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

static uint64_t next_u64(rng *g)
{
    uint64_t *s = g->s;
    uint64_t result = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

static void rng_seed(rng *g, unsigned long long seed)
{
    uint64_t x = (uint64_t)seed;
    for (int i = 0; i < 4; i++)
        g->s[i] = splitmix64(&x);
}

/* Uniform in [0, 1) with 53 random bits. */
static double unit(rng *g)
{
    return (double)(next_u64(g) >> 11) * 0x1.0p-53;
}

static double uniform(rng *g, double lo, double hi)
{
    return lo + (hi - lo) * unit(g);
}

static double log_uniform(rng *g, double lo, double hi)
{
    return exp(uniform(g, log(lo), log(hi)));
}

/* ---- the key list of one draw -------------------------------------------- */

typedef struct {
    int n;
    char key[MAX_KEYS][32];
    char value[MAX_KEYS][VALUE_LEN];
} draw;

/* Adds key = x rounded to 7 significant digits and returns the rounded
   value, which is what the scene will hold. */
static double put_real(draw *d, const char *key, double x)
{
    snprintf(d->key[d->n], sizeof d->key[0], "%s", key);
    snprintf(d->value[d->n], sizeof d->value[0], "%.7g", x);
    return strtod(d->value[d->n++], NULL);
}

static void put_text(draw *d, const char *key, const char *text)
{
    snprintf(d->key[d->n], sizeof d->key[0], "%s", key);
    snprintf(d->value[d->n++], sizeof d->value[0], "%s", text);
}

enum family { FAM_PARABOLA, FAM_ELLIPSE, FAM_APEX, FAM_FLAT, FAM_CONE, FAM_SKIRT };

const char *const random_scene_families[RS_FAMILIES] = {"parabola", "ellipse", "apex",
                                                        "flat",     "cone",    "skirt"};

static int family_of(rng *g, int flat)
{
    double u = unit(g);
    if (flat) return u < 1.0 / 3.0 ? FAM_FLAT : u < 2.0 / 3.0 ? FAM_CONE : FAM_SKIRT;
    return u < RS_P_PARABOLA                       ? FAM_PARABOLA
           : u < RS_P_PARABOLA + RS_P_ELLIPSE_HOLE ? FAM_ELLIPSE
                                                   : FAM_APEX;
}

/* A flat, conical or extended-skirt canopy; returns r(0). */
static double draw_flat_shape(rng *g, int fam, draw *d)
{
    put_text(d, "shape.type",
             fam == FAM_FLAT   ? "flat"
             : fam == FAM_CONE ? "cone"
                               : "extended_skirt");
    double R = put_real(d, "shape.radius", uniform(g, RS_FLAT_RADIUS_MIN, RS_FLAT_RADIUS_MAX));
    put_real(d, "shape.vent", R * uniform(g, RS_HOLE_MIN, RS_HOLE_MAX));
    if (fam == FAM_CONE) put_real(d, "shape.angle", uniform(g, 0.0, RS_CONE_ANGLE_MAX));
    if (fam != FAM_SKIRT) return R;
    double len =
        put_real(d, "shape.skirt_length", R * uniform(g, RS_SKIRT_LENGTH_MIN, RS_SKIRT_LENGTH_MAX));
    double angle = put_real(d, "shape.skirt_angle", uniform(g, 0.0, RS_SKIRT_ANGLE_MAX));
    return R - len * sin(angle * acos(-1.0) / 180.0);
}

/* The shape and the cords; returns r(0). */
static double draw_shape(rng *g, int fam, draw *d)
{
    double r0;
    if (fam >= FAM_FLAT) {
        r0 = draw_flat_shape(g, fam, d);
    } else if (fam == FAM_PARABOLA) {
        put_text(d, "shape.type", "parabola");
        double a = put_real(d, "shape.a", uniform(g, RS_PARABOLA_A_MIN, RS_PARABOLA_A_MAX));
        double b = put_real(d, "shape.b", uniform(g, RS_PARABOLA_B_MIN, RS_PARABOLA_B_MAX));
        double c = put_real(d, "shape.c", uniform(g, RS_PARABOLA_C_MIN, RS_PARABOLA_C_MAX));
        double zv = -b / (2.0 * a), rmax = c - b * b / (4.0 * a);
        double rE = uniform(g, RS_HOLE_MIN, RS_HOLE_MAX) * rmax;
        /* the root of a z^2 + b z + c = rE beyond the vertex (a < 0) */
        put_real(d, "shape.height", zv + sqrt((rmax - rE) / -a));
        r0 = c;
    } else {
        put_text(d, "shape.type", "ellipse");
        double R = put_real(d, "shape.R", uniform(g, RS_ELLIPSE_R_MIN, RS_ELLIPSE_R_MAX));
        double c = put_real(d, "shape.c", uniform(g, RS_ELLIPSE_C_MIN, RS_ELLIPSE_C_MAX));
        double z0 = put_real(d, "shape.z0", c * uniform(g, RS_ELLIPSE_Z0_MIN, RS_ELLIPSE_Z0_MAX));
        if (fam == FAM_APEX) {
            /* z0 and c have 7 digits, so 10 write their sum exactly: the top
               is the pole to round-off */
            snprintf(d->key[d->n], sizeof d->key[0], "shape.height");
            snprintf(d->value[d->n++], sizeof d->value[0], "%.10g", z0 + c);
        } else {
            double q = uniform(g, RS_HOLE_MIN, RS_HOLE_MAX);
            put_real(d, "shape.height", z0 + c * sqrt(1.0 - q * q));
        }
        r0 = R * sqrt(1.0 - (z0 / c) * (z0 / c));
    }
    put_real(d, "cords.length", r0 * uniform(g, RS_L_MIN, RS_L_MAX));
    return r0;
}

/* The material; returns its modulus "Eh". */
static double draw_material(rng *g, int fam, draw *d)
{
    double u = unit(g), Eh = log_uniform(g, RS_EH_MIN, RS_EH_MAX);
    /* the apex needs an isotropic law: orthotropic draws become isotropic */
    int neo = u < RS_P_NEO, ortho = !neo && u < RS_P_NEO + RS_P_ORTHO && fam != FAM_APEX;
    if (neo) {
        put_text(d, "material.model", "neo-hooke");
        Eh = 6.0 * put_real(d, "material.C_h", Eh / 6.0);
    } else if (ortho) {
        put_text(d, "material.model", "hooke");
        double other = Eh * pow(10.0, uniform(g, RS_ORTHO_RATIO_LOG, 0.0));
        int s_stiffer = unit(g) < 0.5;
        Eh = put_real(d, "material.Es_h", s_stiffer ? Eh : other);
        Eh = fmax(Eh, put_real(d, "material.Etheta_h", s_stiffer ? other : Eh));
        put_real(d, "material.nu_s", uniform(g, RS_NU_MIN, RS_NU_MAX));
        put_real(d, "material.nu_theta", uniform(g, RS_NU_MIN, RS_NU_MAX));
    } else {
        put_text(d, "material.model", "hooke");
        Eh = put_real(d, "material.Eh", Eh);
        put_real(d, "material.nu", uniform(g, RS_NU_MIN, RS_NU_MAX));
    }
    if (unit(g) < RS_P_IDEAL)
        put_text(d, "material.N_cr", "0");
    else
        put_real(d, "material.N_cr", Eh * uniform(g, RS_NCR_MIN, 0.0));
    return Eh;
}

static void draw_pressure(rng *g, draw *d, const char *data_dir)
{
    static const char *const tables[RS_NTABLES] = RS_TABLES;
    if (unit(g) < RS_P_TABLE) {
        int k = (int)(unit(g) * RS_NTABLES);
        put_text(d, "pressure.distribution", "table");
        snprintf(d->key[d->n], sizeof d->key[0], "pressure.table");
        snprintf(d->value[d->n++], sizeof d->value[0], "%s/%s", data_dir ? data_dir : ".",
                 tables[k]);
    } else {
        put_text(d, "pressure.distribution", "uniform");
    }
}

static int apply(canopy_scene *sc, const draw *d)
{
    for (int i = 0; i < d->n; i++) {
        int st = canopy_scene_set(sc, d->key[i], d->value[i], NULL);
        if (st != CANOPY_SUCCESS) return st;
    }
    return CANOPY_SUCCESS;
}

const char *random_scene_family_of(unsigned long long seed, int flat)
{
    rng g;
    rng_seed(&g, seed);
    return random_scene_families[family_of(&g, flat)];
}

const char *random_scene_family(unsigned long long seed)
{
    return random_scene_family_of(seed, 0);
}

int random_scene(unsigned long long seed, canopy_scene *sc, char *desc, size_t desc_len,
                 const char *data_dir)
{
    return random_scene_of(seed, 0, sc, desc, desc_len, data_dir);
}

int random_scene_of(unsigned long long seed, int flat, canopy_scene *sc, char *desc,
                    size_t desc_len, const char *data_dir)
{
    if (!sc || (desc && desc_len == 0)) return CANOPY_EINVAL;
    rng g;
    rng_seed(&g, seed);
    int fam = family_of(&g, flat); /* kept across rejected draws */
    draw d;
    for (int rejected = 0; rejected < RS_MAX_DRAWS; rejected++) {
        d.n = 0;
        draw_shape(&g, fam, &d);
        draw_material(&g, fam, &d);
        draw_pressure(&g, &d, data_dir);
        put_real(&d, "load.P", log_uniform(&g, RS_P_MIN, RS_P_MAX));

        canopy_scene *tmp = canopy_scene_alloc();
        if (!tmp) return CANOPY_ENOMEM;
        int st = apply(tmp, &d);
        if (st == CANOPY_SUCCESS) st = canopy_scene_validate(tmp);
        canopy_scene_free(tmp);
        if (st == CANOPY_EIO || st == CANOPY_ENOMEM) return st; /* no use drawing again */
        if (st != CANOPY_SUCCESS) continue;

        if ((st = apply(sc, &d)) != CANOPY_SUCCESS) return st;
        if (desc) {
            size_t used = 0;
            desc[0] = '\0';
            for (int i = 0; i < d.n; i++) {
                int k = snprintf(desc + used, desc_len - used, "%s%s=%s", i ? " " : "", d.key[i],
                                 d.value[i]);
                if (k < 0 || (size_t)k >= desc_len - used) return CANOPY_EINVAL;
                used += (size_t)k;
            }
        }
        return rejected;
    }
    return CANOPY_EINVAL;
}
