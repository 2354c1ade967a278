/*
 * The solver API: set-up, the scaling, solves, sweeps and the ring reaction.
 *
 * Scaling. Inside the solver every length is in units of the cord length L
 * and every stiffness (E h, N_cr, the moduli, N_s, N_theta) in units of the
 * law's small-strain modulus E, so loads and F are in units of E L and the
 * pressure in units of E / L. Both exact invariances of formulation.md
 * section 7 (stiffness times k with P times k; lengths times k with P times k)
 * then give the same scaled problem, up to the rounding of the division, and
 * no tolerance, threshold or step bound means different things at different
 * scales. User callbacks are seen through the same scaling.
 *
 * A solve brings the held root to the load by continuation (continuation.c)
 * and checks it: the end conditions of the sampled solution must hold to
 * 1000 rtol (the acceptance scales with the tolerance).
 */
#include "solver_impl.h"
#include "apex.h"
#include "bc.h"
#include "continuation.h"
#include "march.h"
#include "newton.h"
#include "results.h"
#include "shooting.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Acceptance of the end conditions of a result, in units of rtol. */
#define RESULT_RESIDUAL_RTOL 1e3
/* Cold start of a canopy without a hole: the same canopy with a small hole
   (the top moved down by HOLE_FRACTION of the semi-axis c). */
#define HOLE_FRACTION 0.005
/* Anchors of a failed apex start above the load: P 4^k, k <= this; below
   it, halvings. */
#define APEX_ANCHORS_UP 8
#define APEX_ANCHORS_DOWN 2

/* ---- scaling ------------------------------------------------------------------- */

static int scaled_taut(double Ns, double lt, double *ls, double *Nt, double d[4], void *user)
{
    const canopy_solver *S = user;
    double E = S->units.stiff;
    int st = S->units.user_law.taut(Ns * E, lt, ls, Nt, d, S->units.user_law.user);
    *Nt /= E;
    d[0] *= E, d[3] /= E;
    return st;
}

static int scaled_wrinkled(double Ns, double N_cr, double *ls, double *dls, void *user)
{
    const canopy_solver *S = user;
    int st = S->units.user_law.wrinkled(Ns * S->units.stiff, N_cr * S->units.stiff, ls, dls,
                                        S->units.user_law.user);
    *dls *= S->units.stiff;
    return st;
}

static int scaled_shape(double t, double x[2], double dx[2], double ddx[2], void *user)
{
    const canopy_solver *S = user;
    int st = S->units.user_shape(t, x, dx, ddx, S->units.user_shape_data);
    for (int i = 0; i < 2; i++)
        x[i] /= S->units.len, dx[i] /= S->units.len, ddx[i] /= S->units.len;
    return st;
}

/* A scaled input rounded to QUANT_BITS significant bits: the same scene
   scaled by k and scaled back differs from the original in the last bits of
   its inputs, which CVODE's step and root decisions could amplify to the
   size of rtol; rounded, the two internal problems are identical (but for
   inputs within an ulp of a rounding boundary) and differ from the scene by
   at most 2^-QUANT_BITS relative. */
#define QUANT_BITS 44

static double quantize(double x)
{
    if (!isfinite(x) || x == 0.0) return x;
    int e;
    double m = frexp(x, &e);
    return ldexp(nearbyint(ldexp(m, QUANT_BITS)), e - QUANT_BITS);
}

/* x / u, rounded (see quantize). */
static double in_units(double x, double u)
{
    return quantize(x / u);
}

/* The scene in scaled units (see the head of the file). */
static void scale_scene(canopy_solver *S, canopy_scene *sc)
{
    const double l = S->units.len, E = S->units.stiff;
    /* an ellipse whose top is its pole (geometry.c: within 1e-14) stays one */
    int pole = sc->shape_type == SHAPE_ELLIPSE && (sc->height - sc->z0) / sc->c >= 1.0 - 1e-14;
    /* parabola r = a z^2 + b z + c (b is a slope); ellipse semi-axis c */
    sc->a = in_units(sc->a, 1.0 / l), sc->b = quantize(sc->b), sc->c = in_units(sc->c, l);
    sc->R = in_units(sc->R, l), sc->z0 = in_units(sc->z0, l), sc->height = in_units(sc->height, l);
    if (pole) sc->height = sc->z0 + sc->c;
    sc->L = in_units(sc->L, l);
    sc->radius = in_units(sc->radius, l), sc->vent = in_units(sc->vent, l);
    sc->skirt_length = in_units(sc->skirt_length, l); /* the angles stay */
    for (size_t i = 0; i < sc->shape_table.n; i++) {
        sc->shape_table.x[i] = in_units(sc->shape_table.x[i], l);
        sc->shape_table.y[i] = in_units(sc->shape_table.y[i], l);
    }
    if (sc->shape_type == SHAPE_USER) {
        S->units.user_shape = sc->shape_fn, S->units.user_shape_data = sc->shape_user;
        sc->shape_fn = scaled_shape, sc->shape_user = S;
    }
    sc->Eh = in_units(sc->Eh, E), sc->N_cr = in_units(sc->N_cr, E);
    sc->Es_h = in_units(sc->Es_h, E), sc->Etheta_h = in_units(sc->Etheta_h, E);
    sc->C_h = in_units(sc->C_h, E);
    sc->P = in_units(sc->P, E * l);
    if (sc->model == MAT_USER) {
        S->units.user_law = sc->law;
        sc->law.taut = scaled_taut, sc->law.wrinkled = scaled_wrinkled;
        sc->law.modulus = sc->law.modulus / E, sc->law.user = S;
    }
}

/* ---- set-up ---------------------------------------------------------------------- */

/* The mean of the pressure shape f weighted by the projected area of the
   undeformed meridian, int f d(r^2) / (r0^2 - rE^2): with it the small-strain
   pressure is right for any pressure table. */
static double mean_pressure_shape(const canopy_solver *S)
{
    if (S->model.pr.dist == PRES_UNIFORM) return 1.0;
    const int n = 2000;
    double acc = 0.0, rprev = S->model.r0;
    for (int i = 1; i <= n; i++) {
        double r;
        geometry_eval(&S->model.geo, geometry_t_at(&S->model.geo, S->model.geo.S * i / n), NULL, &r,
                      NULL, NULL, NULL, NULL);
        acc += pressure_shape(&S->model.pr, (i - 0.5) / n) * (rprev * rprev - r * r);
        rprev = r;
    }
    return acc / (S->model.r0 * S->model.r0 - S->model.geo.rE * S->model.geo.rE);
}

canopy_solver *canopy_solver_alloc(canopy_scene *scene)
{
    if (canopy_scene_validate(scene) != CANOPY_SUCCESS) return NULL;
    double t0 = cpu_seconds_now();
    canopy_solver *S = calloc(1, sizeof *S);
    if (!S || !(S->scene = canopy_scene_clone(scene)) ||
        !(S->units.scaled = canopy_scene_clone(scene)) || !(S->held.sh = shooter_alloc()) ||
        !(S->held.hist = history_alloc())) {
        canopy_solver_free(S);
        set_error(scene->errmsg, CANOPY_ENOMEM, "out of memory");
        return NULL;
    }
    material m;
    material_init(&m, scene);
    S->units.len = scene->L, S->units.stiff = m.law.modulus;
    scale_scene(S, S->units.scaled);
    S->model.set = scene->solver;
    S->model.L = S->units.scaled->L;
    S->held.limit_load = NAN;
    int st = geometry_init(&S->model.geo, S->units.scaled, scene->errmsg);
    if (st != CANOPY_SUCCESS) goto fail;
    geometry_eval(&S->model.geo, S->model.geo.t0, NULL, &S->model.r0, NULL, NULL, NULL, NULL);
    S->model.apex = S->model.geo.rE == 0.0;
    if (S->model.apex && S->model.set.method != METHOD_MARCH) {
        /* the equibiaxial apex needs a smooth pole and an isotropic law */
        const char *why = NULL;
        if (scene->shape_type != SHAPE_ELLIPSE)
            why = "[shape] r(Z) = 0: a canopy without a hole needs type = ellipse with height = "
                  "z0 + c (a smooth apex)";
        else if (!isnan(scene->Es_h) &&
                 (scene->Es_h != scene->Etheta_h || scene->nu_s != scene->nu_theta))
            why = "[material] an orthotropic canopy without a hole is not supported (the apex "
                  "stress is singular)";
        if (why) {
            set_error(scene->errmsg, CANOPY_EUNSUPPORTED, "%s", why);
            goto fail;
        }
    }
    material_init(&S->model.mat, S->units.scaled);
    if (pressure_init(&S->model.pr, S->units.scaled, scene->errmsg) != CANOPY_SUCCESS) goto fail;
    S->model.fmean = mean_pressure_shape(S);
    if (!(S->model.mer = meridian_alloc(&S->model.geo, &S->model.mat, &S->model.pr, &S->model.set,
                                        scene->errmsg)))
        goto fail;
    S->setup_seconds = cpu_seconds_now() - t0;
    return S;
fail:
    canopy_solver_free(S);
    return NULL;
}

void canopy_solver_free(canopy_solver *S)
{
    if (!S) return;
    solution_free(&S->held.sol);
    solution_free(&S->held.ring);
    shooter_free(S->held.sh);
    history_free(S->held.hist);
    march_free(S);
    meridian_free(S->model.mer);
    pressure_free(&S->model.pr);
    geometry_free(&S->model.geo);
    canopy_scene_free(S->scene);
    canopy_scene_free(S->units.scaled);
    free(S);
}

const char *canopy_solver_errmsg(const canopy_solver *S)
{
    return S ? S->errmsg : "";
}

double canopy_solver_setup_seconds(const canopy_solver *S)
{
    return S->setup_seconds;
}

double canopy_solver_limit_load(const canopy_solver *S)
{
    return S && isfinite(S->held.limit_load) ? S->held.limit_load * S->units.stiff * S->units.len
                                             : NAN;
}

/* Forgets the held solution; the next solve starts cold, at the scene's
   tolerances (check_cold may have tightened them). */
static void drop_solution(canopy_solver *S)
{
    S->held.have_solution = 0;
    solution_free(&S->held.sol);
    solution_free(&S->held.ring);
    history_clear(S->held.hist);
    const solver_settings *set = &S->scene->solver;
    if (S->model.set.rtol != set->rtol || S->model.set.atol != set->atol)
        shoot_set_tolerances(S, set->rtol, set->atol);
}

void canopy_solver_reset(canopy_solver *S)
{
    drop_solution(S);
    march_free(S);
}

/* ---- the canopy without a hole ---------------------------------------------------- */

/* The guess at s from the profile hp (its s, r, rbar, phibar and N_s),
   beyond its end towards the apex the apex cap of stretch la (NAN: none). */
static void profile_guess(const canopy_solver *S, const canopy_profile *hp, double la, double p,
                          double s, double *y)
{
    size_t m = hp->count, i = 0;
    if (isfinite(la) && s >= hp->s[m - 1] && apex_state(S, la, p, s, y, NULL, NULL) == 0) return;
    while (i + 2 < m && hp->s[i + 1] < s)
        i++;
    double w = fmin(fmax((s - hp->s[i]) / fmax(hp->s[i + 1] - hp->s[i], 1e-300), 0.0), 1.0);
#define LERP(col) (hp->col[i] + w * (hp->col[i + 1] - hp->col[i]))
    y[Y_RB] = LERP(rbar);
    y[Y_ZB] = 0.0;
    y[Y_PHB] = LERP(phibar);
    y[Y_F] = LERP(r) * LERP(Ns);
#undef LERP
}

/* A layout through a guess (profile_guess of hp, la): from sa to sb, one
   segment per half a growth budget of the guess (at least 4), node states
   from the guess, the start unknowns u0 (u0[1] = p). */
static int guess_layout(canopy_solver *S, const canopy_profile *hp, int start, double P, double sa,
                        double sb, double la, const double u0[2], solution *sol)
{
    enum { M = 2001 };
    const double lo = fmin(sa, sb), hi = fmax(sa, sb), p = u0[1];
    double *cum = malloc(M * sizeof *cum), *sg = malloc(M * sizeof *sg), kprev = 0.0, y[NY];
    if (!cum || !sg) {
        free(cum), free(sg);
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    }
    for (size_t i = 0; i < M; i++) {
        sg[i] = lo + (hi - lo) * (double)i / (M - 1);
        profile_guess(S, hp, la, p, sg[i], y);
        double k = shoot_kappa(S, y[Y_F]);
        cum[i] = i == 0 ? 0.0 : cum[i - 1] + 0.5 * (kprev + k) * (sg[i] - sg[i - 1]);
        kprev = k;
    }
    int n = shoot_segments_for(S, cum[M - 1], 0.5 * S->model.set.growth_budget);
    if (n < 4) n = 4;
    if (solution_alloc(sol, start, n) != 0) {
        free(cum), free(sg);
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    }
    sol->P = P;
    sol->s[0] = sa, sol->s[n] = sb;
    sol->u[0] = u0[0], sol->u[1] = p;
    size_t i = 0;
    for (int j = 1; j < n; j++) { /* increasing s */
        const int k = sa < sb ? j : n - j;
        double target = cum[M - 1] * j / n;
        while (i + 2 < M && cum[i + 1] < target)
            i++;
        double w = fmin(fmax((target - cum[i]) / fmax(cum[i + 1] - cum[i], 1e-300), 0.0), 1.0);
        sol->s[k] = sg[i] + w * (sg[i + 1] - sg[i]);
        profile_guess(S, hp, la, p, sol->s[k], y);
        double *b = sol->u + solution_block(k);
        b[0] = y[Y_RB], b[1] = y[Y_PHB], b[2] = y[Y_F], b[3] = p;
    }
    free(cum), free(sg);
    return CANOPY_SUCCESS;
}

/* The apex layout from the meridian of the same canopy with a small hole:
   nodes from Q down to C at equal growth of the guess, node states from the
   guess (the hole canopy up to its ring, the apex cap above). */
static int apex_layout(canopy_solver *S, const canopy_profile *hp, double P, double la, double p,
                       solution *sol)
{
    const double u0[2] = {la, p};
    return guess_layout(S, hp, BC_APEX, P, apex_handover(S, la, p), 0.0, la, u0, sol);
}

/* The held root of the canopy without a hole from the guess hp (apex_layout
   on it, then Newton). */
static int apex_hold_guess(canopy_solver *S, const canopy_profile *hp, double P, double la,
                           double p)
{
    solution g = {0};
    int st = apex_layout(S, hp, P, la, p, &g);
    if (st == CANOPY_SUCCESS) {
        drop_solution(S);
        st = continuation_hold(S, &g);
    }
    solution_free(&g);
    return st;
}

/* The same canopy with a small hole, and its solver, which apex_start keeps
   from one load to the next. */
typedef struct {
    canopy_scene *hs;
    canopy_solver *H;
} hole_canopy;

/* Cold start without a hole (formulation.md section 5): the canopy with a
   small hole at the same load is the guess for multiple shooting from the
   apex down. It is solved cold at the first load, and at the next ones of
   apex_start from its root at the last (a continuation, not another cold
   start from its anchor loads: random apex scenes took 5 cold starts of
   the hole canopy each from the same anchor). */
static int apex_cold(canopy_solver *S, hole_canopy *hc, double P)
{
    if (!hc->hs) {
        if (!(hc->hs = canopy_scene_clone(S->units.scaled)))
            return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
        hc->hs->height = hc->hs->z0 + hc->hs->c * (1.0 - HOLE_FRACTION);
        hc->hs->P = P;
        hc->hs->solver.method = METHOD_AUTO;
        hc->hs->solver.direction = SHOOT_SKIRT;
        hc->H = canopy_solver_alloc(hc->hs);
    }
    canopy_solver *H = hc->H;
    canopy_result hr;
    canopy_profile *hp = NULL;
    int st;
    if (!H) {
        st = set_error(S->errmsg, CANOPY_ENOCONV, "apex start: %s", canopy_scene_errmsg(hc->hs));
        goto done;
    }
    st = canopy_solve(H, P, &hr);
    if (st == CANOPY_ELIMIT) {
        /* apex_start starts below it (H's units are this solver's scaled ones) */
        S->held.limit_load = canopy_solver_limit_load(H);
        st = set_error(S->errmsg, st,
                       "apex start: P = %g exceeds the limit load %.10g of the canopy with a "
                       "small hole that starts the one without",
                       P * S->units.stiff * S->units.len, canopy_solver_limit_load(S));
        goto done;
    }
    if (st == CANOPY_SUCCESS) hp = canopy_solver_profile(H, 2001);
    if (st != CANOPY_SUCCESS || !hp) {
        st = set_error(S->errmsg, st != CANOPY_SUCCESS ? st : CANOPY_ENOMEM,
                       "apex start: the canopy with a small hole failed: %s",
                       canopy_solver_errmsg(H));
        goto done;
    }
    /* the small-load balance P = pi p (rb0^2 - rE^2) without the hole gives
       p; the stretch at the ring approximates lambda_a, but at small loads,
       where N_s at the ring of the hole falls far below the apex stress
       (formulation.md section 3), that of the Laplace law on the undeformed
       apex does better: with lambda_s(E) = 1 + 3e-7 of the hole, a random
       scene's cap (seed 10, P = 1.5e-5 E L) was curled and its hand-over
       point 1e-6 from the apex, and every shot from it stalled there.
       Random apex scenes (111 of seeds 1:500, 5001:5150): the same
       outcomes, 38.8 M -> 17.5 M ODE steps, 3 scenes 2-12 % more. */
    double rb0 = hp->rbar[0], rEh = hp->rbar[hp->count - 1];
    double la = hp->lambda_s[hp->count - 1];
    double p = hr.pressure * (rb0 * rb0 - rEh * rEh) / (rb0 * rb0);
    double la0 = apex_small_load_stretch(S, p);
    if (la0 > la) la = la0;
    st = apex_hold_guess(S, hp, P, la, p);
done:
    if (H) {
        /* the work of the canopy with a hole counts as this solve's */
        long nrhs, nsteps, nshots;
        meridian_stats(H->model.mer, &nrhs, &nsteps, &nshots);
        meridian_add_stats(S->model.mer, nrhs, nsteps, nshots);
        S->held.newton_iterations += H->held.newton_iterations;
    }
    canopy_profile_free(hp);
    return st;
}

/* A cold start without a hole at P, else from the nearest load above (in
   factors of 4) where it succeeds, by continuation. */
static int apex_start_with(canopy_solver *S, hole_canopy *hc, double P)
{
    int st = apex_cold(S, hc, P);
    if (st == CANOPY_SUCCESS || st == CANOPY_ENOMEM) return st;
    char first[ERRMSG_LEN];
    snprintf(first, sizeof first, "%s", S->errmsg);
    /* below the load first (beyond a limit load of the small-hole canopy:
       below that; P may also lie beyond this canopy's own, which the
       continuation up from there finds), then above (small loads) */
    double below = st == CANOPY_ELIMIT ? 0.9 * S->held.limit_load : 0.5 * P;
    for (int k = -APEX_ANCHORS_DOWN; k <= APEX_ANCHORS_UP; k++) {
        /* k <= 0: below (halving: the canopy without a hole may have a
           lower limit load of its own); k > 0: above */
        double Pa = k <= 0 ? below * pow(0.5, k + APEX_ANCHORS_DOWN) : P * pow(4.0, k);
        S->held.limit_load = NAN;
        if (apex_cold(S, hc, Pa) != CANOPY_SUCCESS) continue;
        st = continuation_reach(S, P);
        if (st == CANOPY_SUCCESS || st == CANOPY_ELIMIT || st == CANOPY_ENOMEM) return st;
        if (k > 0) break;
    }
    S->held.limit_load = NAN;
    drop_solution(S);
    return set_error(S->errmsg, CANOPY_ENOCONV, "%s", first);
}

/* A guess profile of M points: s, r, rbar, phibar and N_s allocated (the
   columns profile_guess reads), or NULL without memory. */
static canopy_profile *guess_profile(size_t M)
{
    canopy_profile *hp = calloc(1, sizeof *hp);
    if (!hp) return NULL;
    hp->count = M;
    hp->s = malloc(M * sizeof(double)), hp->r = malloc(M * sizeof(double));
    hp->rbar = malloc(M * sizeof(double)), hp->phibar = malloc(M * sizeof(double));
    hp->Ns = malloc(M * sizeof(double));
    if (hp->s && hp->r && hp->rbar && hp->phibar && hp->Ns) return hp;
    canopy_profile_free(hp);
    return NULL;
}

/* The undeformed meridian on hp: s at equal steps from C to the end, r, and
   in phibar its angle. */
static void undeformed_meridian(const canopy_solver *S, canopy_profile *hp)
{
    const geometry *geo = &S->model.geo;
    for (size_t i = 0; i < hp->count; i++) {
        double s = geo->S * (double)i / (hp->count - 1), r, zt, rt;
        geometry_eval(geo, geometry_t_at(geo, s), NULL, &r, &zt, &rt, NULL, NULL);
        hp->s[i] = s, hp->r[i] = r, hp->phibar[i] = atan2(zt, -rt);
    }
}

/* J[i] = int f r |dr| from s_i to the end of hp (trapezoids): the axial
   resultant of the pressure on the band beyond s_i over 2 pi p. */
static void band_resultant(const canopy_solver *S, const canopy_profile *hp, double *J)
{
    const size_t M = hp->count;
    double gprev = 0.0;
    for (size_t i = M; i-- > 0;) {
        double g = pressure_shape(&S->model.pr, hp->s[i] / S->model.geo.S) * hp->r[i];
        J[i] = i + 1 < M ? J[i + 1] + 0.5 * (g + gprev) * (hp->r[i] - hp->r[i + 1]) : 0.0;
        gprev = g;
    }
}

/* At small strains the canopy without a hole starts from its small-load
   limit instead of the canopy with a small hole: the undeformed meridian
   stretched by lambda_a of the Laplace law on the undeformed apex
   (apex_small_load_stretch), F from the axial balance of the cap above each
   circle, 2 pi F sin(phibar) = pi p rb^2 (formulation.md section 4, identity
   4), p its small-load value. The hole canopy is the hard part there: its
   own cold start at such loads lies beyond single shooting's reach and goes
   the long way from an anchor load (random seed 10: 287 k of the 388 k ODE
   steps). Random apex scenes (111 of seeds 1:500, 5001:5150): with strains
   lambda_a - 1 <= SMALL_STRAIN, 17.5 M -> 4.4 M steps, 68 scenes fewer (by
   up to 50 times), 10 more (by 1-44 %, seed 370 3.9 times: it converges
   slowly from this guess); above 1 % the guess did worse than the hole's
   in 14 of 21 scenes (any threshold from 1e-3 to 3e-2 gave -67 to -76 %).
   The same roots (p within 1e-10). With a pressure table the balance
   taken as if the pressure were uniform is tried first, then the one with
   its shape: 4 of the 111 scenes fail the first and start from the second
   (5148: 796 k -> 136 k steps, 5057: 200 k -> 15 k), 2 fail both (1.2
   times the steps); apex scenes 4.4 M -> 3.2 M steps. The shaped balance
   first gave 3.0 M there, but on the held-out seeds 501:650 and 5151:5300
   it made 10 scenes dearer and 6 cheaper (599: 99 k -> 287 k); this order
   changes one of them, 620: 61 k -> 20 k. */
#define SMALL_STRAIN 1e-2

static int apex_small_load_start(canopy_solver *S, double P)
{
    enum { M = 2001 };
    const double p = pressure_scale(S, P), la = apex_small_load_stretch(S, p);
    double Na, ka;
    if (!(la - 1.0 <= SMALL_STRAIN) || apex_values(S, la, p, &Na, &ka) != 0) return CANOPY_ENOCONV;
    canopy_profile *hp = guess_profile(M);
    double *I = malloc(M * sizeof *I);
    if (!hp || !I) {
        canopy_profile_free(hp), free(I);
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    }
    /* the guess as a profile from C up to the apex */
    undeformed_meridian(S, hp);
    for (size_t i = 0; i < M; i++)
        hp->rbar[i] = la * hp->r[i];
    band_resultant(S, hp, I);
    /* F sin(phibar) = I / (2 pi): I the axial resultant of the pressure on
       the cap above, first as if the pressure were uniform, pi p rb^2, then
       (a pressure shape) with its shape; at the apex itself (and within
       rounding of it) N_s = N_a */
    int st = CANOPY_ENOCONV;
    for (int shaped = 0; shaped <= (S->model.pr.dist != PRES_UNIFORM); shaped++) {
        for (size_t i = 0; i < M; i++) {
            double sn = sin(hp->phibar[i]), rb = hp->rbar[i], r = hp->r[i];
            double F2r = shaped ? 2.0 * p * la * la * I[i] : p * rb * rb;
            hp->Ns[i] = sn > 1e-9 && r > 0.0 ? F2r / (2.0 * sn * r) : Na;
        }
        st = apex_hold_guess(S, hp, P, la, p);
        if (st == CANOPY_SUCCESS || st == CANOPY_ENOMEM) break;
    }
    canopy_profile_free(hp), free(I);
    return st;
}

/* ---- the canopy with a hole at small loads ------------------------------------- */

/* At small strains a canopy with a hole whose cloth stays taut starts from
   its small-load limit instead of from an anchor load of the order of E L:
   random scenes of stiff cloth at small loads went the long way down from
   there, over decades of load, on hundreds of segments (seed 153: 747 000
   ODE steps, 155 000 now; seeds 1:500, 5001:5150, 501:700, 5151:5300: the
   same outcomes, 39-56 % fewer steps in all, the worst scene 3.5 times
   dearer, 6600 -> 23 000; seed 45 5.7 million -> 653 000 with the
   acceptance of newton.c below stall_ftol). The limit is the undeformed
   meridian, with F from the axial balance of the band between each circle
   and the ring, F sin(phibar) = p J, J = int f r |dr| from there to E
   (identity 1 of formulation.md section 4 on the undeformed meridian, J(0)
   gives p), and lambda_theta from the taut law at the hoop stress that
   keeps that meridian in equilibrium, N_theta = (F phi' + p f r) / sin(phi)
   (the phibar equation with phibar' = phi'). It misses two boundary layers: at the skirt the
   cords set phibar, at the ring phibar = 0; both are shot (shoot_layers).
   Not where that hoop stress falls to N_cr outside the skirt's layer
   (wrinkles: the small-load limit is then a tension field, not the
   undeformed shape) or a strain exceeds SMALL_STRAIN; Newton gets at most
   SMALL_LOAD_ITERATIONS. */
#define SMALL_LOAD_ITERATIONS 15
/* The factor of the skirt's decaying mode at the end of its layer. */
#define LAYER_END 1e-2

/* The decaying mode at the skirt: the most negative real eigenvalue of
   A = d(rb', phb', F')/d(rb, phb, F) at the state y (by differences of
   meridian_slope) in *lambda, its eigenvector in v. 0, or -1. */
static int skirt_mode(const canopy_solver *S, double p, const double *y, double *lambda,
                      double v[3])
{
    static const int ix[3] = {Y_RB, Y_PHB, Y_F};
    double A[3][3], d0[NY], d1[NY], yy[NY];
    if (meridian_slope(S->model.mer, p, 0.0, y, ZONE_TAUT, d0) != 0) return -1;
    for (int j = 0; j < 3; j++) {
        memcpy(yy, y, sizeof yy);
        const double h = 1e-7 * fmax(fabs(y[ix[j]]), j == 1 ? 1.0 : 1e-12);
        yy[ix[j]] += h;
        if (meridian_slope(S->model.mer, p, 0.0, yy, ZONE_TAUT, d1) != 0) return -1;
        for (int i = 0; i < 3; i++)
            A[i][j] = (d1[ix[i]] - d0[ix[i]]) / h;
    }
    /* det(l I - A) = l^3 - t l^2 + m l - d, its leftmost real root by Newton
       from the left of every eigenvalue */
    const double t = A[0][0] + A[1][1] + A[2][2];
    const double m = A[0][0] * A[1][1] - A[0][1] * A[1][0] + A[0][0] * A[2][2] - A[0][2] * A[2][0] +
                     A[1][1] * A[2][2] - A[1][2] * A[2][1];
    const double d = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
                     A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                     A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    double l = -1.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            l -= fabs(A[i][j]);
    for (int k = 0; k < 200; k++) {
        const double dl = (((l - t) * l + m) * l - d) / ((3.0 * l - 2.0 * t) * l + m);
        l -= dl;
        if (!(fabs(dl) > 1e-14 * fabs(l))) break;
    }
    if (!(l < 0.0)) return -1;
    /* the eigenvector: the largest cross product of two rows of A - l I */
    double best = 0.0;
    for (int i = 0; i < 3; i++)
        A[i][i] -= l;
    for (int i = 0; i < 3; i++) {
        const double *a = A[i], *b = A[(i + 1) % 3];
        const double x[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                             a[0] * b[1] - a[1] * b[0]};
        const double n = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
        if (n > best) best = n, memcpy(v, x, sizeof x);
    }
    *lambda = l;
    return best > 0.0 && fabs(v[1]) > 0.0 ? 0 : -1;
}

/* The boundary layers of the guess g, shot: from the skirt state of
   lambda_theta0 to node K, where the skirt's mode (lambda) has decayed to
   LAYER_END, with lambda_theta0 by bisection such that phibar meets the
   guess's there (an error of lambda_theta0 excites the growing mode, which
   shows there); the ring's layer from E (shoot_ring_layer). The nodes in
   between take the shots. 0, or -1. */
static int shoot_layers(canopy_solver *S, solution *g, double lambda)
{
    const int n = g->nseg;
    int K = 1;
    while (K + 2 < n && exp(lambda * g->s[K]) > LAYER_END)
        K++;
    double y0[NY], y[NY], lo = g->u[0] * (1.0 - SMALL_STRAIN), hi = g->u[0] * (1.0 + SMALL_STRAIN);
#define SKIRT(lt)                                                                                  \
    (skirt_state(S, g->P, (lt), y0, NULL) == 0 ? shoot_sweep(S, g, 0, K, y0, 0, y) : NAN)
    const double flo = SKIRT(lo), fhi = SKIRT(hi);
    if (!(flo * fhi < 0.0)) return -1;
    for (int it = 0; it < 60 && hi - lo > 1e-14 * hi; it++) {
        const double mid = 0.5 * (lo + hi), fm = SKIRT(mid);
        if (isnan(fm)) return -1;
        if ((fm < 0.0) == (flo < 0.0))
            lo = mid;
        else
            hi = mid;
    }
    g->u[0] = 0.5 * (lo + hi);
    if (isnan(SKIRT(g->u[0]))) return -1;
#undef SKIRT
    return shoot_ring_layer(S, g, K, 0, NULL);
}

/* The guess of the small-load limit (see SMALL_LOAD_ITERATIONS) in hp
   (J: room for M values) and its lambda_theta0, p and skirt mode. 0, or
   CANOPY_ENOCONV where it does not apply. */
static int small_load_guess(canopy_solver *S, double P, canopy_profile *hp, double *J, double u0[2],
                            double *lambda)
{
    const geometry *geo = &S->model.geo;
    const size_t M = hp->count;
    undeformed_meridian(S, hp);
    for (size_t i = 0; i < M; i++)
        if (!(hp->r[i] > 0.0) || !(sin(hp->phibar[i]) > 0.0)) return CANOPY_ENOCONV;
    band_resultant(S, hp, J);
    /* (at E, where F vanishes, J of a quarter of the last interval: the
       layout at equal growth needs F > 0; the ring's layer is shot) */
    J[M - 1] = 0.25 * J[M - 2];
    const double p = P / (2.0 * M_PI * J[0]);
    if (!(p > 0.0)) return CANOPY_ENOCONV;
    const double *phi = hp->phibar; /* the undeformed angle, until the skirt's layer */
    for (size_t i = 0; i < M; i++) {
        const size_t a = i == 0 ? 0 : i - 1, b = i + 1 == M ? i : i + 1;
        const double r = hp->r[i], f = pressure_shape(&S->model.pr, hp->s[i] / geo->S);
        const double sn = sin(phi[i]), F = p * J[i] / sn;
        const double dphi = (phi[b] - phi[a]) / (hp->s[b] - hp->s[a]);
        const double Nt = (F * dphi + p * f * r) / sn, h = 1e-6;
        /* lambda_theta of that N_theta, to first order from lambda_theta = 1 */
        point_values pv, pw;
        double y[NY] = {r, 0.0, phi[i], F};
        if (meridian_point(S->model.mer, hp->s[i], y, ZONE_TAUT, &pv) != 0) return CANOPY_ENOCONV;
        y[Y_RB] = r * (1.0 + h);
        if (meridian_point(S->model.mer, hp->s[i], y, ZONE_TAUT, &pw) != 0) return CANOPY_ENOCONV;
        const double eps = (Nt - pv.Nt) * h / (pw.Nt - pv.Nt);
        if (!(fabs(eps) <= SMALL_STRAIN) || !(fabs(pv.ls - 1.0) <= SMALL_STRAIN))
            return CANOPY_ENOCONV;
        hp->rbar[i] = r * (1.0 + eps), hp->Ns[i] = F / r;
        J[i] = Nt; /* (J has served: the hoop stress, for the check below) */
    }
    /* the skirt's layer, to first order: its mode in phibar and rbar, its
       amplitude from the skirt state of lambda_theta0 (a fixed point: the
       cords' angle depends on it), F by the axial balance through it */
    double y0[NY], yo[NY] = {hp->rbar[0], 0.0, phi[0], hp->r[0] * hp->Ns[0]}, v[3] = {0}, c = 0.0;
    double lt0 = yo[Y_RB] / hp->r[0];
    if (skirt_mode(S, p, yo, lambda, v) != 0) return CANOPY_ENOCONV;
    for (int k = 0; k < 4; k++) {
        if (skirt_state(S, P, lt0, y0, NULL) != 0) return CANOPY_ENOCONV;
        c = (y0[Y_PHB] - yo[Y_PHB]) / v[1];
        lt0 = (yo[Y_RB] + c * v[0]) / hp->r[0];
    }
    for (size_t i = 0; i < M; i++) {
        const double e = exp(*lambda * hp->s[i]), sn = sin(hp->phibar[i]);
        if (e < LAYER_END && !(J[i] > S->model.mat.Ncr)) return CANOPY_ENOCONV; /* wrinkles */
        hp->rbar[i] += c * v[0] * e;
        hp->phibar[i] += c * v[1] * e;
        hp->Ns[i] *= sn / sin(hp->phibar[i]);
        if (!(hp->Ns[i] > 0.0)) return CANOPY_ENOCONV;
    }
    u0[0] = lt0, u0[1] = p;
    return CANOPY_SUCCESS;
}

/* Whether the meridional strain at the skirt, where the axial balance gives
   F = P / (2 pi sin(phi)) without a guess, already exceeds SMALL_STRAIN: a
   cold start at larger loads is spared the guess's 2001 samples (4 % of one
   at P = 1 on parabolic_hole). */
static int skirt_strained(const canopy_solver *S, double P)
{
    const geometry *geo = &S->model.geo;
    double r, zt, rt;
    geometry_eval(geo, geometry_t_at(geo, 0.0), NULL, &r, &zt, &rt, NULL, NULL);
    const double phi = atan2(zt, -rt), y[NY] = {r, 0.0, phi, P / (2.0 * M_PI * sin(phi))};
    point_values pv;
    return meridian_point(S->model.mer, 0.0, y, ZONE_TAUT, &pv) != 0 ||
           !(fabs(pv.ls - 1.0) <= SMALL_STRAIN);
}

static int hole_small_load_start(canopy_solver *S, double P)
{
    enum { M = 2001 };
    if (S->model.set.method == METHOD_SINGLE || S->model.fmean < shoot_mean_shape(S) ||
        skirt_strained(S, P))
        return CANOPY_ENOCONV;
    canopy_profile *hp = guess_profile(M);
    double *J = malloc(M * sizeof *J), u0[2], lambda = 0.0;
    int st = !hp || !J ? set_error(S->errmsg, CANOPY_ENOMEM, "out of memory")
                       : small_load_guess(S, P, hp, J, u0, &lambda);
    solution g = {0};
    if (st == CANOPY_SUCCESS)
        st = guess_layout(S, hp, BC_SKIRT, P, 0.0, S->model.geo.S, NAN, u0, &g);
    if (st == CANOPY_SUCCESS && shoot_layers(S, &g, lambda) != 0) st = CANOPY_ENOCONV;
    if (st == CANOPY_SUCCESS) {
        const int iters = S->model.set.max_iterations;
        if (iters > SMALL_LOAD_ITERATIONS) S->model.set.max_iterations = SMALL_LOAD_ITERATIONS;
        drop_solution(S);
        st = continuation_hold(S, &g);
        S->model.set.max_iterations = iters;
    }
    solution_free(&g);
    canopy_profile_free(hp), free(J);
    return st;
}

static int apex_start(canopy_solver *S, double P)
{
    int st = apex_small_load_start(S, P);
    if (st == CANOPY_SUCCESS || st == CANOPY_ENOMEM) return st;
    hole_canopy hc = {0};
    st = apex_start_with(S, &hc, P);
    canopy_solver_free(hc.H);
    canopy_scene_free(hc.hs);
    return st;
}

/* ---- solving -------------------------------------------------------------------- */

/* solver.direction = ring: the held root shot again from the ring down, on
   the same nodes in reverse, from F_E and p0 of the held root. */
static int shoot_ring_down(canopy_solver *S)
{
    const solution *sol = &S->held.sol;
    solution_free(&S->held.ring);
    if (shoot_reverse(sol, BC_RING, sol->u, &S->held.ring) != 0)
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    double yE[NY];
    int st = solution_sample(S, sol, NULL, 0, 0, NULL, NULL, yE, S->errmsg);
    if (st == CANOPY_SUCCESS) st = shoot_resample(S, sol, &S->held.ring, S->errmsg);
    if (st == CANOPY_SUCCESS) {
        int iters;
        S->held.ring.u[0] = yE[Y_F];
        st = shoot_solve(S, S->held.sh, &S->held.ring, -1, S->model.set.max_iterations, NULL,
                         &iters, S->errmsg);
        S->held.newton_iterations += iters;
    }
    if (st != CANOPY_SUCCESS) solution_free(&S->held.ring);
    return st;
}

/* The held root at P, post-processed into res and checked. */
static int settle(canopy_solver *S, canopy_result *res)
{
    solution_free(&S->held.ring);
    if (S->model.set.direction == SHOOT_RING && !S->model.apex) {
        int st = shoot_ring_down(S);
        if (st != CANOPY_SUCCESS) return st;
    }
    memset(res, 0, sizeof *res);
    int st = solution_results(S, res);
    double tol = fmax(RESULT_RESIDUAL_RTOL * S->model.set.rtol, 1e-9);
    if (st == CANOPY_SUCCESS && !(res->residual_norm <= tol))
        st = set_error(S->errmsg, CANOPY_ENOCONV,
                       "the converged unknowns leave a residual of %.3g at the end of the "
                       "meridian (accepted: %.3g)",
                       res->residual_norm, tol);
    return st;
}

/* The held root solved again (at changed tolerances). */
static int hold_again(canopy_solver *S)
{
    solution g = {0};
    if (solution_copy(&g, &S->held.sol) != 0)
        return set_error(S->errmsg, CANOPY_ENOMEM, "out of memory");
    int st = continuation_hold(S, &g);
    solution_free(&g);
    return st;
}

/* A cold start, at tolerances no looser than COLD_RTOL: at loose ones the
   integration error of single shooting's long trajectories defeats Newton
   and the start goes a long way round (a 20-load sweep from P = 0.05 took
   twice the shots at rtol 1e-4 as at 1e-8); the root found is then solved
   again at the scene's tolerances. Where that fails (the shots' integration
   error defeats Newton near the root: P = 0.1 on parabolic_hole at rtol
   1e-3), the root is kept with the tighter tolerances, which the solver
   then keeps until its next cold start (as check_cold does). Single
   shooting at the target, well conditioned, solves at the scene's
   tolerances directly (continuation.c: cold_at). */
#define COLD_RTOL 1e-8

static int cold_start(canopy_solver *S, double Ps)
{
    const double rtol = S->model.set.rtol, atol = S->model.set.atol;
    if (!S->model.apex) {
        int st = hole_small_load_start(S, Ps);
        if (st == CANOPY_SUCCESS || st == CANOPY_ENOMEM) return st;
    }
    if (!(rtol > COLD_RTOL)) return S->model.apex ? apex_start(S, Ps) : continuation_reach(S, Ps);
    int st = shoot_set_tolerances(S, COLD_RTOL, atol * COLD_RTOL / rtol);
    if (st == CANOPY_SUCCESS && S->model.apex) {
        st = apex_start(S, Ps);
    } else if (st == CANOPY_SUCCESS) {
        S->held.direct_rtol = rtol, S->held.direct_atol = atol;
        st = continuation_reach(S, Ps);
        S->held.direct_rtol = S->held.direct_atol = 0.0;
        if (st == CANOPY_SUCCESS && S->model.set.rtol == rtol) return st; /* directly */
    }
    int back = shoot_set_tolerances(S, rtol, atol);
    if (st == CANOPY_SUCCESS) st = back;
    if (st != CANOPY_SUCCESS) return st;
    st = hold_again(S);
    if (st == CANOPY_ENOCONV) st = shoot_set_tolerances(S, COLD_RTOL, atol * COLD_RTOL / rtol);
    return st;
}

/* A cold start can end on
   a root of the shooting equations whose meridian does not satisfy the ODE
   between the nodes to the tolerance (boundary layers, spurious branches):
   its profile is checked a posteriori (canopy_verify, a few ms) and
   rejected above canopy_verify_bound. A defect not far above the bound is
   the integration's own error where the trajectories are sensitive: the
   root is solved again at tolerances REFINE_RTOL times tighter (at most
   REFINE_TIMES times) and checked again; the solver then keeps them until
   its next cold start. Not without a hole: the apex cap is not a solution
   of the ODE (its error is of order apex_eps_phi^2). */
#define REFINE_RTOL 0.1
#define REFINE_TIMES 2
#define REFINE_DEFECT 1e3

static int check_cold(canopy_solver *S, canopy_result *res)
{
    const double rtol = S->model.set.rtol, atol = S->model.set.atol, bound = canopy_verify_bound(S);
    canopy_verify_info info;
    int st;
    for (int k = 0;; k++) {
        st = canopy_verify_detail(S, CANOPY_VERIFY_POINTS, &info);
        /* a re-integration that breaks down (an infinite defect: very stiff
           cloth) proves nothing either way */
        if (st != CANOPY_SUCCESS || info.defect <= bound || info.failed > 0) break;
        if (k == REFINE_TIMES || !(info.defect <= REFINE_DEFECT * bound)) {
            st = set_error(S->errmsg, CANOPY_ENOCONV,
                           "the cold start ended on a root whose meridian fails the a-posteriori "
                           "check (defect %.3g > 100 rtol = %.3g at s = %.6g)",
                           info.defect, bound, info.s);
            break;
        }
        st = shoot_set_tolerances(S, S->model.set.rtol * REFINE_RTOL,
                                  S->model.set.atol * REFINE_RTOL);
        if (st == CANOPY_SUCCESS) st = hold_again(S);
        if (st == CANOPY_SUCCESS) st = settle(S, res);
        if (st != CANOPY_SUCCESS) break;
    }
    /* a root accepted at tighter tolerances keeps them: its profile (and
       the solves that follow from it) are sampled with them */
    if (S->model.set.rtol != rtol && st != CANOPY_SUCCESS) shoot_set_tolerances(S, rtol, atol);
    return st;
}

/* A solve from nothing at Ps, settled into res and, with a hole, checked
   a posteriori; a spurious root at the target sends it to the branch from
   the anchor loads. */
static int solve_cold(canopy_solver *S, double Ps, canopy_result *res)
{
    drop_solution(S);
    int st = cold_start(S, Ps);
    if (st == CANOPY_SUCCESS) st = settle(S, res);
    if (st != CANOPY_SUCCESS || S->model.apex) return st;
    st = check_cold(S, res);
    if (st != CANOPY_ENOCONV) return st;
    drop_solution(S);
    st = continuation_cold(S, Ps, 0);
    if (st == CANOPY_SUCCESS) st = settle(S, res);
    return st == CANOPY_SUCCESS ? check_cold(S, res) : st;
}

/* The march records no maximum of rbar: it comes from the march's profile
   (scaled units). */
static void march_max_rbar(canopy_solver *S, canopy_result *res)
{
    canopy_profile *p = march_profile(S, RESULT_POINTS);
    res->max_rbar = res->s_max_rbar = NAN;
    for (size_t i = 0; p && i < p->count; i++)
        if (isnan(res->max_rbar) || p->rbar[i] > res->max_rbar)
            res->max_rbar = p->rbar[i], res->s_max_rbar = p->s[i];
    canopy_profile_free(p);
}

int canopy_solve(canopy_solver *S, double P, canopy_result *res)
{
    if (!(P > 0.0) || !isfinite(P))
        return set_error(S->errmsg, CANOPY_EINVAL, "load P = %g must be positive and finite", P);
    double t0 = cpu_seconds_now(), Ps = in_units(P, S->units.stiff * S->units.len);
    meridian_reset_stats(S->model.mer);
    S->held.newton_iterations = 0;
    S->errmsg[0] = S->shot_err[0] = 0;
    int st;
    if (S->model.set.method == METHOD_MARCH) {
        st = march_solve(S, Ps, res);
        if (st != CANOPY_SUCCESS) {
            char msg[ERRMSG_LEN];
            snprintf(msg, sizeof msg, "%s", S->errmsg);
            set_error(S->errmsg, st, "no solution at P = %g: %s", P, msg);
        } else {
            march_max_rbar(S, res);
            unscale_result(S, res);
            res->load = P;
        }
        return st;
    }
    if (!S->held.have_solution) {
        st = solve_cold(S, Ps, res);
    } else {
        S->held.warm = 1;
        st = continuation_reach(S, Ps);
        S->held.warm = 0;
        if (st == CANOPY_SUCCESS) st = settle(S, res);
        /* a warm start that fails may still succeed cold */
        if (st != CANOPY_SUCCESS && st != CANOPY_ELIMIT && st != CANOPY_ENOMEM) {
            char msg[ERRMSG_LEN];
            snprintf(msg, sizeof msg, "%s", S->errmsg);
            st = solve_cold(S, Ps, res);
            if (st != CANOPY_SUCCESS && st != CANOPY_ELIMIT) set_error(S->errmsg, st, "%s", msg);
        }
    }
    if (st != CANOPY_SUCCESS) {
        char msg[ERRMSG_LEN];
        snprintf(msg, sizeof msg, "%s", S->errmsg);
        if (st == CANOPY_ELIMIT && isnan(S->held.limit_lt)) {
            set_error(S->errmsg, st, "P = %g exceeds the limit load %.10g of this canopy", P,
                      canopy_solver_limit_load(S));
        } else if (st == CANOPY_ELIMIT) {
            double beta =
                asin(fmin(S->model.r0 * S->held.limit_lt / S->model.L, 1.0)) * 180.0 / M_PI;
            set_error(S->errmsg, st,
                      "P = %g exceeds the limit load %.10g of this canopy (there lambda_theta0 = "
                      "%.6g, the cords at %.3g degrees from the axis)",
                      P, canopy_solver_limit_load(S), S->held.limit_lt, beta);
        } else if (S->model.pr.dist != PRES_UNIFORM && S->model.fmean <= 0.0) {
            drop_solution(S);
            set_error(S->errmsg, st,
                      "no solution at P = %g: the pressure table pushes the undeformed canopy "
                      "towards the load (its axial resultant on the undeformed meridian is %.3g "
                      "times that of uniform pressure): near the undeformed shape an equilibrium "
                      "would need p < 0, and none was found away from it: %s",
                      P, S->model.fmean, msg);
        } else {
            drop_solution(S);
            set_error(S->errmsg, st, "no solution at P = %g: %s", P, msg);
        }
        return st;
    }
    unscale_result(S, res);
    res->load = P; /* exactly the load asked for */
    meridian_stats(S->model.mer, &res->rhs_evaluations, &res->ode_steps, &res->shots);
    res->newton_iterations = S->held.newton_iterations;
    res->cpu_seconds = cpu_seconds_now() - t0;
    return CANOPY_SUCCESS;
}

int canopy_sweep(canopy_solver *S, const double *loads, size_t n, canopy_result *res, int *status,
                 canopy_progress_fn progress, void *user)
{
    int first = CANOPY_SUCCESS;
    for (size_t i = 0; i < n; i++) {
        canopy_result r;
        int st = canopy_solve(S, loads[i], &r);
        if (st != CANOPY_SUCCESS) {
            memset(&r, 0, sizeof r);
            r.load = loads[i];
            if (first == CANOPY_SUCCESS) first = st;
        }
        if (res) res[i] = r;
        if (status) status[i] = st;
        if (progress && progress(i, n, loads[i], st, &r, user)) break;
    }
    return first;
}

/* ---- continuation in a scene parameter --------------------------------------------- */

/* The root held by F in the units of the solver T of the same scene with
   one key changed (solver scaling), the nodes stretched to T's meridian
   length, at T's scaled load P, into g. Returns 0, or -1 if F holds no root
   that carries over. */
static int carried_over(const canopy_solver *T, const canopy_solver *F, double P, solution *g)
{
    if (!F->held.have_solution || F->model.apex != T->model.apex || F->held.sol.start == BC_RING)
        return -1;
    if (solution_copy(g, &F->held.sol) != 0) return -1;
    /* lengths in units of L, stiffnesses in units of E (see the head of the file) */
    const double kl = F->units.len / T->units.len, kE = F->units.stiff / T->units.stiff,
                 ks = T->model.geo.S / F->model.geo.S;
    g->P = P;
    g->u[1] *= kE / kl; /* p0; u[0] (lambda_theta0 or lambda_a) has no unit */
    for (int k = 1; k < g->nseg; k++) {
        double *b = g->u + solution_block(k);
        b[0] *= kl, b[2] *= kE * kl, b[3] *= kE / kl; /* rbar, F, p0 */
    }
    for (int k = 0; k <= g->nseg; k++)
        g->s[k] *= ks;
    if (g->start == BC_SKIRT) g->s[0] = 0.0, g->s[g->nseg] = T->model.geo.S;
    return 0;
}

/* The root of F carried over to T (carried_over) and made T's held root by
   Newton: first from the secant through the root of E (may be NULL; t is
   (v_T - v_F) / (v_F - v_E) for the parameter values v) where both have one
   layout, by full Newton steps alone (quick_newton: a secant guess outside
   Newton's quadratic range costs at most a few evaluations), then from F's
   root itself. Returns CANOPY_SUCCESS or a failure (then T holds nothing). */
static int transplant(canopy_solver *T, const canopy_solver *F, const canopy_solver *E, double t,
                      double P)
{
    solution g = {0}, e = {0}, h = {0};
    if (carried_over(T, F, P, &g) != 0) return CANOPY_EINVAL;
    int st = CANOPY_ENOCONV;
    if (E && isfinite(t) && carried_over(T, E, P, &e) == 0 && e.nseg == g.nseg &&
        e.start == g.start && solution_copy(&h, &g) == 0) {
        for (int i = 0; i < solution_unknowns(h.nseg); i++)
            h.u[i] += t * (g.u[i] - e.u[i]);
        drop_solution(T);
        T->held.warm = 2;
        st = continuation_hold(T, &h);
        T->held.warm = 0;
    }
    if (st != CANOPY_SUCCESS && st != CANOPY_ENOMEM) {
        drop_solution(T);
        st = continuation_hold(T, &g);
    }
    solution_free(&g), solution_free(&e), solution_free(&h);
    if (st != CANOPY_SUCCESS) drop_solution(T);
    return st;
}

/* canopy_solve of T at P, first from the root of F (may be NULL; and of E,
   see transplant), with the work of that start counted in the result. */
static int solve_from(canopy_solver *T, const canopy_solver *F, const canopy_solver *E, double t,
                      double P, canopy_result *res)
{
    if (F && T->model.set.method != METHOD_MARCH) {
        double t0 = cpu_seconds_now();
        meridian_reset_stats(T->model.mer);
        T->held.newton_iterations = 0;
        int st = transplant(T, F, E, t, in_units(P, T->units.stiff * T->units.len));
        long nrhs, nsteps, nshots;
        meridian_stats(T->model.mer, &nrhs, &nsteps, &nshots);
        int iters = T->held.newton_iterations;
        double cpu = cpu_seconds_now() - t0;
        if (st == CANOPY_SUCCESS && canopy_solve(T, P, res) == CANOPY_SUCCESS) {
            res->rhs_evaluations += nrhs, res->ode_steps += nsteps, res->shots += nshots;
            res->newton_iterations += iters;
            res->cpu_seconds += cpu;
            return CANOPY_SUCCESS;
        }
        canopy_solver_reset(T); /* cold */
    }
    return canopy_solve(T, P, res);
}

int canopy_sweep_param(canopy_scene *scene, const char *key, const double *values, size_t n,
                       canopy_result *res, int *status, canopy_param_progress_fn progress,
                       void *user)
{
    canopy_scene *sc = canopy_scene_clone(scene);
    if (!sc) return set_error(scene->errmsg, CANOPY_ENOMEM, "out of memory");
    /* the last two solvers that converged, and their values */
    canopy_solver *from = NULL, *before = NULL;
    double v_from = NAN, v_before = NAN;
    int first = CANOPY_SUCCESS;
    for (size_t i = 0; i < n; i++) {
        canopy_result r;
        memset(&r, 0, sizeof r);
        char text[40];
        snprintf(text, sizeof text, "%.17g", values[i]);
        canopy_solver *T = NULL;
        const char *msg = sc->errmsg;
        int st = canopy_scene_set(sc, key, text, NULL);
        if (st == CANOPY_SUCCESS) st = canopy_scene_validate(sc);
        if (st == CANOPY_SUCCESS && !(T = canopy_solver_alloc(sc))) st = CANOPY_EINVAL;
        if (T) {
            st = solve_from(T, from, before, (values[i] - v_from) / (v_from - v_before), sc->P, &r);
            msg = T->errmsg;
        }
        if (st != CANOPY_SUCCESS) {
            memset(&r, 0, sizeof r);
            r.load = sc->P;
            if (first == CANOPY_SUCCESS) {
                first = st;
                set_error(scene->errmsg, st, "%s = %s: %s", key, text, msg);
            }
        }
        if (res) res[i] = r;
        if (status) status[i] = st;
        int stop =
            progress && progress(i, n, values[i], st, &r, st == CANOPY_SUCCESS ? "" : msg, user);
        if (st == CANOPY_SUCCESS) {
            canopy_solver_free(before);
            before = from, v_before = v_from;
            from = T, v_from = values[i];
        } else {
            canopy_solver_free(T);
        }
        if (stop) break;
    }
    canopy_solver_free(from);
    canopy_solver_free(before);
    canopy_scene_free(sc);
    return first;
}

/* ---- the ring reaction (Fig. 3) ---------------------------------------------------- */

typedef struct {
    canopy_solver *S;
    double P, p;
} reaction_sys;

static int shot_end(canopy_solver *S, double P, double lt0, double p, double *yE, int sens)
{
    double y0[NY];
    if (skirt_state(S, P, lt0, y0, NULL) != 0)
        return set_error(S->shot_err, CANOPY_EINTEGRATE,
                         "lambda_theta0 = %.6g puts the skirt outside the cords (rbar0 >= L)", lt0);
    return meridian_segment(S->model.mer, p, 0.0, S->model.geo.S, y0, yE, sens, NULL, 0, NULL, NULL,
                            S->shot_err);
}

static int system_reaction(void *user, const double *u, double *f, double *jac)
{
    reaction_sys *r = user;
    canopy_solver *S = r->S;
    double yE[NYS], dy0[3], y0[NY];
    int st = shot_end(S, r->P, u[0], r->p, yE, jac != NULL);
    if (st != CANOPY_SUCCESS) return st;
    f[0] = yE[Y_RB] / S->model.geo.rE - 1.0;
    if (jac) {
        skirt_state(S, r->P, u[0], y0, dy0);
        const double *Phi = yE + Y_PHI;
        jac[0] = (Phi[0] * dy0[0] + Phi[1] * dy0[1] + Phi[2] * dy0[2]) / S->model.geo.rE;
    }
    return CANOPY_SUCCESS;
}

int canopy_reaction(canopy_solver *S, double P, double p_trial, double *lambda_theta0,
                    double *reaction)
{
    if (!(P > 0.0) || !isfinite(P) || !(p_trial > 0.0) || !isfinite(p_trial))
        return set_error(S->errmsg, CANOPY_EINVAL,
                         "load P = %g and trial pressure %g must be positive and finite", P,
                         p_trial);
    S->errmsg[0] = S->shot_err[0] = 0;
    reaction_sys r = {S, in_units(P, S->units.stiff * S->units.len),
                      in_units(p_trial, S->units.stiff / S->units.len)};
    double u, scale = 1.0, fnorm, yE[NYS];
    int iters;
    newton *nw = newton_alloc(1, -1, -1, S->errmsg);
    int st = nw ? continuation_bracket(S, r.P, r.p, &u, NULL) : CANOPY_ESUNDIALS;
    /* Newton stalls where the residual's integration error (its sensitivity
       times rtol) exceeds stall_ftol: from there again at tolerances
       REFINE_RTOL times tighter, at most REFINE_TIMES times */
    const double rtol = S->model.set.rtol, atol = S->model.set.atol;
    for (int k = 0; st == CANOPY_SUCCESS; k++) {
        st = newton_solve(nw, system_reaction, &r, &u, &scale, NULL, newton_ftol(S),
                          newton_steptol(S), S->model.set.stall_ftol, S->model.set.max_iterations,
                          &iters, &fnorm, S->errmsg);
        if (st != CANOPY_ENOCONV || k == REFINE_TIMES) break;
        st = shoot_set_tolerances(S, S->model.set.rtol * REFINE_RTOL,
                                  S->model.set.atol * REFINE_RTOL);
    }
    newton_free(nw);
    /* the trajectory Newton converged on (with sensitivities in the error
       control) */
    if (st == CANOPY_SUCCESS) st = shot_end(S, r.P, u, r.p, yE, 1);
    if (S->model.set.rtol != rtol) shoot_set_tolerances(S, rtol, atol);
    if (st != CANOPY_SUCCESS) {
        char msg[ERRMSG_LEN];
        snprintf(msg, sizeof msg, "%s", S->errmsg[0] ? S->errmsg : S->shot_err);
        return set_error(S->errmsg, st, "no lambda_theta0 at P = %g, trial pressure %g: %s", P,
                         p_trial, msg);
    }
    *lambda_theta0 = u;
    *reaction = 2.0 * M_PI * yE[Y_F] * sin(yE[Y_PHB]) * S->units.stiff * S->units.len;
    return CANOPY_SUCCESS;
}
