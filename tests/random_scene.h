/*
 * Random scenes for tests and benchmarks: random_scene(seed, ...) fills a
 * fresh scene with a valid random problem and describes it in one line of
 * key=value words (each one a `--set` argument of the CLI), so that any scene
 * can be reproduced as
 *
 *   canopy solve /dev/null --set shape.type=parabola --set shape.a=... ...
 *
 * The same seed gives the same scene on every machine: the generator has its
 * own PRNG (splitmix64 seeding xoshiro256**), and every value is rounded to 7
 * significant digits and set from its text, so the description is the scene.
 *
 * The documented ranges (the RS_* constants below; "U" uniform, "log-U"
 * log-uniform):
 *
 *   shape families   parabola with a hole (RS_P_PARABOLA), ellipse with a
 *                    hole (RS_P_ELLIPSE_HOLE), else ellipse without a hole
 *                    (apex: height = z0 + c, isotropic material only, the
 *                    only apex case the library supports)
 *   parabola         r = a z^2 + b z + c: a in U[RS_PARABOLA_A_MIN, _MAX],
 *                    b in U[RS_PARABOLA_B_*], c = r(0) in U[RS_PARABOLA_C_*];
 *                    a < 0 < b, so r rises to its vertex and falls; height
 *                    is where r falls to rE = q r_max past the vertex, q in
 *                    U[RS_HOLE_MIN, RS_HOLE_MAX]
 *   ellipse          r = R sqrt(1 - (z - z0)^2 / c^2): R in U[RS_ELLIPSE_R_*],
 *                    c in U[RS_ELLIPSE_C_*], z0 = c U[RS_ELLIPSE_Z0_*] (skirt
 *                    below the equator); with a hole, height = z0 + c
 *                    sqrt(1 - q^2) (r(height) = q R, q as above)
 *   flat family      (random_scene_of with flat = 1, seeds of its own)
 *                    flat, cone or extended skirt, a third each: radius R in
 *                    U[RS_FLAT_RADIUS_*], vent q R (q as above); cone angle
 *                    in U[0, RS_CONE_ANGLE_MAX] degrees; skirt band of slant
 *                    length R U[RS_SKIRT_LENGTH_*] at U[0, RS_SKIRT_ANGLE_MAX]
 *                    degrees from the axis, leaning inward
 *   cords            L = r(0) U[RS_L_MIN, RS_L_MAX]
 *   material         hooke isotropic, hooke orthotropic (RS_P_ORTHO) or
 *                    neo-hooke (RS_P_NEO); modulus "Eh" in log-U[RS_EH_MIN,
 *                    RS_EH_MAX]: isotropic Eh; orthotropic max(Es_h,
 *                    Etheta_h) = Eh, the other one Eh 10^U[RS_ORTHO_RATIO_LOG,
 *                    0]; neo-hooke C_h = Eh / 6
 *   Poisson ratios   nu, nu_s, nu_theta each in U[RS_NU_MIN, RS_NU_MAX] (the
 *                    format accepts (-1, 1); nu_s nu_theta < 1 always holds)
 *   N_cr             0 with probability RS_P_IDEAL (the ideal membrane), else
 *                    Eh U[RS_NCR_MIN, 0]
 *   pressure         uniform, or (RS_P_TABLE) one of the RS_NTABLES tables
 *                    RS_TABLES in data_dir (smooth, positive, PCHIP)
 *   load             P in log-U[RS_P_MIN, RS_P_MAX]
 *   solver           defaults (nothing is set)
 */
#ifndef CANOPY_RANDOM_SCENE_H
#define CANOPY_RANDOM_SCENE_H

#include "canopy.h"

#include <stddef.h>

#define RS_P_PARABOLA 0.4
#define RS_P_ELLIPSE_HOLE 0.4 /* the rest, 0.2, is the ellipse without a hole */

#define RS_PARABOLA_A_MIN -2.0
#define RS_PARABOLA_A_MAX -0.4
#define RS_PARABOLA_B_MIN 0.9
#define RS_PARABOLA_B_MAX 3.0
#define RS_PARABOLA_C_MIN 1.0
#define RS_PARABOLA_C_MAX 2.3

#define RS_ELLIPSE_R_MIN 1.5
#define RS_ELLIPSE_R_MAX 4.0
#define RS_ELLIPSE_C_MIN 1.0
#define RS_ELLIPSE_C_MAX 3.0
#define RS_ELLIPSE_Z0_MIN 0.0 /* z0 / c */
#define RS_ELLIPSE_Z0_MAX 0.8

#define RS_HOLE_MIN 0.05 /* hole radius / largest radius */
#define RS_HOLE_MAX 0.5

#define RS_FLAT_RADIUS_MIN 0.5
#define RS_FLAT_RADIUS_MAX 3.0
#define RS_CONE_ANGLE_MAX 60.0   /* degrees above the horizontal */
#define RS_SKIRT_LENGTH_MIN 0.02 /* slant length / radius */
#define RS_SKIRT_LENGTH_MAX 0.3
#define RS_SKIRT_ANGLE_MAX 30.0 /* degrees from the axis, leaning inward */

#define RS_L_MIN 1.2 /* L / r(0) */
#define RS_L_MAX 5.0

#define RS_P_ORTHO 0.3
#define RS_P_NEO 0.2
#define RS_EH_MIN 0.1
#define RS_EH_MAX 100.0
#define RS_ORTHO_RATIO_LOG -1.0 /* log10 of the smallest E_min / E_max */
#define RS_NU_MIN -0.9
#define RS_NU_MAX 0.99

#define RS_P_IDEAL 0.25
#define RS_NCR_MIN -0.05 /* N_cr / Eh */

#define RS_P_TABLE 0.3
#define RS_NTABLES 3
#define RS_TABLES                                                                                  \
    {                                                                                              \
        "pressure_skirt_peak.dat", "pressure_mid_peak.dat", "pressure_top_peak.dat"                \
    }

#define RS_P_MIN 0.001
#define RS_P_MAX 10.0

/* Draws before giving up on a seed (invalid draws are rare). */
#define RS_MAX_DRAWS 100

/* Fills sc, a fresh scene from canopy_scene_alloc, with the valid random
   scene of this seed, and writes its one-line description ("shape.type=...
   load.P=...", every key set, space-separated) to desc (may be NULL).
   data_dir holds the pressure tables (tests/data). Returns the number of
   draws rejected by canopy_scene_validate before the valid one (>= 0), or a
   negative canopy_status: CANOPY_EINVAL when desc_len is too small or no
   valid draw was found, the status of canopy_scene_set otherwise (a missing
   table shows up as CANOPY_EIO). */
int random_scene(unsigned long long seed, canopy_scene *sc, char *desc, size_t desc_len,
                 const char *data_dir);

/* The shape family of the scene of this seed: "parabola", "ellipse" (with a
   hole) or "apex", for tables and messages. */
const char *random_scene_family(unsigned long long seed);

/* The names random_scene_family_of gives, the three of flat = 0 first,
   then the three of flat = 1. */
#define RS_FAMILIES 6
extern const char *const random_scene_families[RS_FAMILIES];

/* With flat = 0 the same as random_scene and random_scene_family; with
   flat = 1 the scene of this seed in the flat family instead (its own
   seeds: the families above keep theirs), "flat", "cone" or "skirt". */
int random_scene_of(unsigned long long seed, int flat, canopy_scene *sc, char *desc,
                    size_t desc_len, const char *data_dir);
const char *random_scene_family_of(unsigned long long seed, int flat);

#endif
