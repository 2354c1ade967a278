/*
 * Tests of the material laws (material.c) on their own: the Hookean laws
 * (14)-(16) and their orthotropic form (37)-(39), the neo-Hookean laws
 * (40)-(43) and their inversion, the wrinkle test of formulation.md
 * section 2, and the partial derivatives the meridian ODE's Jacobian uses.
 * Every expected value is computed here independently of material.c.
 */
#include "canopy_impl.h"
#include "check_util.h"

#include <check.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>

/* A deterministic uniform number in [lo, hi) (64-bit LCG, Knuth's MMIX). */
static double uniform(unsigned long long *state, double lo, double hi)
{
    *state = *state * 6364136223846793005ULL + 1442695040888963407ULL;
    return lo + (hi - lo) * (double)(*state >> 11) / 9007199254740992.0;
}

static material hooke(double Es, double Et, double nus, double nut, double Ncr)
{
    material m = {.model = MAT_HOOKE,
                  .Es = Es,
                  .Et = Et,
                  .nus = nus,
                  .nut = nut,
                  .Ch = 1.0 / 6.0,
                  .Ncr = Ncr};
    return m;
}

static material neo_hooke(double Ch, double Ncr)
{
    material m = {
        .model = MAT_NEO_HOOKE, .Es = 1.0, .Et = 1.0, .nus = 0.5, .nut = 0.5, .Ch = Ch, .Ncr = Ncr};
    return m;
}

/* The material a scene builds, from key/value pairs. */
static material material_of(const char *kv[][2])
{
    canopy_scene *sc = canopy_scene_alloc();
    ck_assert_ptr_nonnull(sc);
    for (int i = 0; kv[i][0]; i++)
        ck_assert_msg(canopy_scene_set(sc, kv[i][0], kv[i][1], NULL) == CANOPY_SUCCESS, "%s",
                      canopy_scene_errmsg(sc));
    material m;
    material_init(&m, sc);
    canopy_scene_free(sc);
    return m;
}

/* ---- Hookean ------------------------------------------------------------- */

START_TEST(orthotropic_keys_with_equal_moduli_should_give_the_isotropic_law_bit_for_bit)
{
    const char *iso[][2] = {{"material.Eh", "1.7"}, {"material.nu", "0.35"}, {NULL, NULL}};
    const char *orth[][2] = {{"material.Eh", "5"},
                             {"material.nu", "0.1"},
                             {"material.Es_h", "1.7"},
                             {"material.Etheta_h", "1.7"},
                             {"material.nu_s", "0.35"},
                             {"material.nu_theta", "0.35"},
                             {NULL, NULL}};
    material a = material_of(iso), b = material_of(orth);
    unsigned long long st = 1;
    for (int k = 0; k < 1000; k++) {
        double Ns = uniform(&st, -0.2, 2.0), lt = uniform(&st, 0.5, 1.5);
        double lsa, Nta, da[4], lsb, Ntb, db[4];
        int ra = material_taut(&a, Ns, lt, &lsa, &Nta, da);
        int rb = material_taut(&b, Ns, lt, &lsb, &Ntb, db);
        ck_assert_int_eq(ra, rb);
        ck_assert_double_eq(lsa, lsb);
        ck_assert_double_eq(Nta, Ntb);
        for (int i = 0; i < 4; i++)
            ck_assert_double_eq(da[i], db[i]);
        ra = material_wrinkled(&a, Ns, &lsa, &da[0]);
        rb = material_wrinkled(&b, Ns, &lsb, &db[0]);
        ck_assert_int_eq(ra, rb);
        ck_assert_double_eq(lsa, lsb);
        ck_assert_double_eq(da[0], db[0]);
    }
}
END_TEST

/* The taut outputs put back into (37) and (38) return the inputs. */
START_TEST(hookean_taut_law_should_satisfy_eqs_37_and_38)
{
    const material ms[] = {hooke(1, 1, 0.5, 0.5, 0), hooke(2, 1, 0.5, 0.5, -0.01),
                           hooke(3.5, 0.8, 0.2, 0.6, -0.2), hooke(0.5, 4, -0.3, 0.9, 0)};
    unsigned long long st = 2;
    for (size_t j = 0; j < sizeof ms / sizeof ms[0]; j++) {
        const material *m = &ms[j];
        double w = 1.0 - m->nus * m->nut;
        for (int k = 0; k < 200; k++) {
            double Ns = uniform(&st, -0.5, 3.0), lt = uniform(&st, 0.5, 1.5), ls, Nt, d[4];
            if (material_taut(m, Ns, lt, &ls, &Nt, d) != 0) {
                ck_assert_double_le(w * Ns / m->Es - m->nus * lt + 1.0 + m->nus, 0.0);
                continue;
            }
            double Ns37 = m->Es / w * (ls + m->nus * lt) - m->Es / w * (1.0 + m->nus);
            double Nt38 = m->Et / w * (lt + m->nut * ls) - m->Et / w * (1.0 + m->nut);
            ck_assert_close(Ns37, Ns, 0, 1e-14 * (m->Es / w) * (ls + fabs(m->nus) * lt + 2));
            ck_assert_close(Nt, Nt38, 0, 1e-14 * (m->Et / w) * (lt + fabs(m->nut) * ls + 2));
        }
    }
}
END_TEST

/* formulation.md section 2 in orthotropic form: N_theta_NP, which is (38) at
   the wrinkled lambda_s of (39) and the hoop stretch, satisfies
   N_theta_NP - N_cr = (N_theta_taut - N_cr) / (1 - nu_s nu_theta), so the
   sign of the margin N_theta_taut - N_cr decides the zone either way. */
START_TEST(orthotropic_wrinkle_test_should_match_step_2j_of_section_3_2)
{
    const material ms[] = {hooke(2, 1, 0.5, 0.5, 0), hooke(2, 1, 0.5, 0.5, -0.01),
                           hooke(3.5, 0.8, 0.2, 0.6, -0.2), hooke(0.5, 4, -0.3, 0.9, -0.05),
                           hooke(1, 1, 0.5, 0.5, -0.002)};
    unsigned long long st = 3;
    int signs[2] = {0, 0};
    for (size_t j = 0; j < sizeof ms / sizeof ms[0]; j++) {
        const material *m = &ms[j];
        double w = 1.0 - m->nus * m->nut;
        for (int k = 0; k < 400; k++) {
            double Ns = uniform(&st, 0.0, 0.5), lt = uniform(&st, 0.9, 1.1);
            double ls, Nt, d[4], lsw, dlsw;
            if (material_taut(m, Ns, lt, &ls, &Nt, d) != 0) continue;
            ck_assert_int_eq(material_wrinkled(m, Ns, &lsw, &dlsw), 0);
            /* (39) directly */
            ck_assert_close(m->Es * (lsw - 1.0) + m->Es / m->Et * m->nus * m->Ncr, Ns, 0, 1e-14);
            double Nnp = m->Et / w * (lt + m->nut * lsw) - m->Et / w * (1.0 + m->nut);
            double scale = m->Et / w * (lt + fabs(m->nut) * lsw + 2.0);
            ck_assert_close(Nnp - m->Ncr, (Nt - m->Ncr) / w, 0, 4e-15 * scale);
            double margin = Nt - m->Ncr;
            if (fabs(margin) > 1e-12) {
                ck_assert_int_eq(margin > 0, Nnp - m->Ncr > 0);
                signs[margin > 0]++;
            }
        }
    }
    ck_assert_int_gt(signs[0], 100); /* both zones were visited */
    ck_assert_int_gt(signs[1], 100);
}
END_TEST

/* Where the margin vanishes the two laws give the same lambda_s, so the
   zone the sign selects never makes lambda_s jump (continuity at an
   interface, as the paper notes after (16)). */
static void check_continuity_at_zero_margin(const material *m, double Ns)
{
    /* N_theta_taut(lt) - N_cr is increasing in lt: bisect its root (a
       Hookean lambda_s turns negative at large lt: treat that as above) */
    double lo = 0.05, hi = 2.5, ls, Nt, d[4];
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        if (material_taut(m, Ns, mid, &ls, &Nt, d) == 0 && Nt < m->Ncr)
            lo = mid;
        else
            hi = mid;
    }
    ck_assert_msg(hi < 2.4 && lo > 0.06, "no zero margin for N_s = %g", Ns);
    double lsw, dlsw;
    ck_assert_int_eq(material_taut(m, Ns, hi, &ls, &Nt, d), 0);
    ck_assert_int_eq(material_wrinkled(m, Ns, &lsw, &dlsw), 0);
    ck_assert_close(ls, lsw, 1e-13, 0);
}

START_TEST(both_laws_should_give_the_same_stretch_where_the_margin_vanishes)
{
    const material ms[] = {
        hooke(1, 1, 0.5, 0.5, 0), hooke(2, 1, 0.5, 0.5, -0.01), hooke(3.5, 0.8, 0.2, 0.6, -0.2),
        neo_hooke(1.0 / 6.0, 0),  neo_hooke(1.0 / 6.0, -0.002), neo_hooke(1.0 / 6.0, -0.05),
        neo_hooke(2.0, -1.0)};
    const double Ns[] = {0.0, 1e-4, 0.03, 0.4, 1.0};
    for (size_t j = 0; j < sizeof ms / sizeof ms[0]; j++)
        for (size_t k = 0; k < sizeof Ns / sizeof Ns[0]; k++)
            check_continuity_at_zero_margin(&ms[j], Ns[k]);
}
END_TEST

/* ---- neo-Hookean ---------------------------------------------------------- */

/* The positive root of x^3 - a x^2 - 1 = 0, which is (43) multiplied by
   x^2 / 2Ch with a = N_s / 2Ch, by Cardano's formula arranged so that no
   step cancels: for a >= 0 in x itself, for a < 0 in w = 1/x, which solves
   the depressed cubic w^3 + a w - 1 = 0 (trigonometric form when it has three
   real roots). */
static double cubic_43(double a)
{
    if (a >= 0.0) {
        double D = a * a * a / 27.0 + 0.25; /* q^2/4 + p^3/27 */
        double u = cbrt(a * a * a / 27.0 + 0.5 + sqrt(D));
        double v = a * a / (9.0 * u); /* u v = -p/3 */
        return u + v + a / 3.0;
    }
    double D = 0.25 + a * a * a / 27.0, w;
    if (D >= 0.0) {
        double u = cbrt(0.5 + sqrt(D));
        w = u - a / (3.0 * u);
    } else {
        double t = sqrt(-a / 3.0), theta = acos(1.5 / (-a) * sqrt(3.0 / (-a)));
        w = 2.0 * t * cos(theta / 3.0);
    }
    return 1.0 / w;
}

START_TEST(wrinkled_neo_hookean_stretch_should_match_the_closed_form_root_of_eq_43)
{
    const double Ch[] = {1.0 / 6.0, 0.01, 3.0};
    const double N[] = {-1e6, -300, -10, -1.9, -1.0, -0.3, -1e-3, -1e-9, 0.0, 1e-9,
                        1e-3, 0.05, 0.3, 1.0,  4.0,  17.0, 1e3,   1e8,   1e15};
    for (size_t i = 0; i < sizeof Ch / sizeof Ch[0]; i++) {
        material m = neo_hooke(Ch[i], 0.0);
        for (size_t k = 0; k < sizeof N / sizeof N[0]; k++) {
            double ls, dls, a = N[k] / (2.0 * Ch[i]);
            ck_assert_msg(material_wrinkled(&m, N[k], &ls, &dls) == 0, "N_s = %g", N[k]);
            ck_assert_close(ls, cubic_43(a), 1e-14, 0);
            /* the closed form itself solves the cubic */
            double x = cubic_43(a);
            ck_assert_close(x * x * x - a * x * x, 1.0, 0, 8 * DBL_EPSILON * (1 + fabs(a) * x * x));
        }
    }
}
END_TEST

START_TEST(taut_neo_hookean_stretch_should_solve_eq_41_to_round_off)
{
    const double Ch[] = {1.0 / 6.0, 0.02, 5.0};
    const double N[] = {-1e8, -1e3, -10, -1.0, -0.1, -1e-6, 0.0,  1e-6,
                        0.01, 0.2,  1.0, 7.0,  1e3,  1e9,   1e20, 1e40};
    const double lt[] = {1e-3, 0.2, 0.7, 0.99, 1.0, 1.01, 1.5, 4.0, 1e3};
    for (size_t i = 0; i < sizeof Ch / sizeof Ch[0]; i++) {
        material m = neo_hooke(Ch[i], 0.0);
        double c2 = 2.0 * Ch[i];
        for (size_t k = 0; k < sizeof N / sizeof N[0]; k++)
            for (size_t j = 0; j < sizeof lt / sizeof lt[0]; j++) {
                double ls, Nt, d[4];
                int st = material_taut(&m, N[k], lt[j], &ls, &Nt, d);
                ck_assert_msg(st == 0, "no root for N_s = %g, lambda_theta = %g", N[k], lt[j]);
                ck_assert_double_gt(ls, 0.0);
                double t = 1.0 / (ls * ls * ls * lt[j] * lt[j]);
                /* residual of (41) relative to the size of its terms */
                ck_assert_close(c2 * (ls - t), N[k], 0, 1e-14 * c2 * (ls + t));
                /* (42) at the same stretches */
                double t2 = 1.0 / (ls * ls * lt[j] * lt[j] * lt[j]);
                ck_assert_close(Nt, c2 * (lt[j] - t2), 0, 1e-14 * c2 * (lt[j] + t2));
            }
    }
}
END_TEST

START_TEST(neo_hookean_inversion_should_report_inputs_without_a_stretch)
{
    material m0 = neo_hooke(1.0 / 6.0, 0.0), m1 = neo_hooke(1.0 / 6.0, -0.01);
    double ls = 7.0, Nt = 7.0, d[4], dls;
    const double bad[] = {NAN, INFINITY, -INFINITY};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        ck_assert_int_eq(material_taut(&m0, bad[k], 1.0, &ls, &Nt, d), -1);
        ck_assert_int_eq(material_wrinkled(&m0, bad[k], &ls, &dls), -1);
        ck_assert_int_eq(material_wrinkled(&m1, bad[k], &ls, &dls), -1);
    }
    ck_assert_int_eq(material_taut(&m0, 0.1, 0.0, &ls, &Nt, d), -1);
    ck_assert_int_eq(material_taut(&m0, 0.1, -1.0, &ls, &Nt, d), -1);
    ck_assert_int_eq(material_taut(&m0, 0.1, NAN, &ls, &Nt, d), -1);
    /* huge but finite loads still have a stretch: lambda_s ~ N_s / 2Ch */
    ck_assert_int_eq(material_taut(&m0, 1e300, 1.0, &ls, &Nt, d), 0);
    ck_assert_close(ls, 3e300, 1e-15, 0);
    ck_assert_int_eq(material_wrinkled(&m0, 1e300, &ls, &dls), 0);
    ck_assert_close(ls, 3e300, 1e-15, 0);
}
END_TEST

/* ---- derivatives ------------------------------------------------------------ */

static void check_taut_derivatives(const material *m, double Ns, double lt)
{
    double ls, Nt, d[4], lp, lm, Np, Nm, dd[4];
    ck_assert_int_eq(material_taut(m, Ns, lt, &ls, &Nt, d), 0);
    double h = 1e-5 * fmax(1.0, fabs(Ns));
    ck_assert_int_eq(material_taut(m, Ns + h, lt, &lp, &Np, dd), 0);
    ck_assert_int_eq(material_taut(m, Ns - h, lt, &lm, &Nm, dd), 0);
    double fd0 = (lp - lm) / (2 * h), fd2 = (Np - Nm) / (2 * h);
    double k = 1e-5 * lt;
    ck_assert_int_eq(material_taut(m, Ns, lt + k, &lp, &Np, dd), 0);
    ck_assert_int_eq(material_taut(m, Ns, lt - k, &lm, &Nm, dd), 0);
    double fd1 = (lp - lm) / (2 * k), fd3 = (Np - Nm) / (2 * k);
    ck_assert_close(d[0], fd0, 1e-6, 1e-10);
    ck_assert_close(d[1], fd1, 1e-6, 1e-10);
    ck_assert_close(d[2], fd2, 1e-6, 1e-10);
    ck_assert_close(d[3], fd3, 1e-6, 1e-10);
}

static void check_wrinkled_derivative(const material *m, double Ns)
{
    double ls, dls, lp, lm, dd;
    ck_assert_int_eq(material_wrinkled(m, Ns, &ls, &dls), 0);
    double h = 1e-5 * fmax(0.1, fabs(Ns));
    ck_assert_int_eq(material_wrinkled(m, Ns + h, &lp, &dd), 0);
    ck_assert_int_eq(material_wrinkled(m, Ns - h, &lm, &dd), 0);
    ck_assert_close(dls, (lp - lm) / (2 * h), 1e-6, 1e-10);
    ck_assert_double_gt(dls, 0.0);
}

START_TEST(taut_derivatives_should_match_central_differences)
{
    const material ms[] = {hooke(1, 1, 0.5, 0.5, 0), hooke(1.3, 1.3, 0.3, 0.3, -0.01),
                           hooke(2, 1, 0.5, 0.5, 0), hooke(3.5, 0.8, 0.2, 0.6, -0.2),
                           neo_hooke(1.0 / 6.0, 0),  neo_hooke(0.7, -0.05)};
    unsigned long long st = 5;
    for (size_t j = 0; j < sizeof ms / sizeof ms[0]; j++)
        for (int k = 0; k < 100; k++)
            check_taut_derivatives(&ms[j], uniform(&st, -0.05, 1.5), uniform(&st, 0.8, 1.3));
}
END_TEST

/* For N_cr < 0 the neo-Hookean wrinkled law goes through the pseudo hoop
   stretch solving (42) = N_cr; its implicit derivative must be right. */
START_TEST(wrinkled_derivatives_should_match_central_differences)
{
    const material ms[] = {hooke(1, 1, 0.5, 0.5, -0.01), hooke(3.5, 0.8, 0.2, 0.6, -0.2),
                           neo_hooke(1.0 / 6.0, 0),      neo_hooke(1.0 / 6.0, -0.002),
                           neo_hooke(1.0 / 6.0, -0.05),  neo_hooke(0.4, -1.0)};
    unsigned long long st = 6;
    for (size_t j = 0; j < sizeof ms / sizeof ms[0]; j++)
        for (int k = 0; k < 100; k++)
            check_wrinkled_derivative(&ms[j], uniform(&st, -0.2, 2.0));
}
END_TEST

/* The wrinkle test of formulation.md section 2 needs N_theta_taut to grow
   with lambda_theta at fixed N_s; for neo-Hooke this is checked, not assumed:
   the analytic derivative is positive and so is every finite increment. */
START_TEST(neo_hookean_hoop_force_should_increase_with_hoop_stretch_at_fixed_Ns)
{
    material m = neo_hooke(1.0 / 6.0, 0.0);
    for (int i = 0; i <= 60; i++) {
        double Ns = -0.3 + 0.05 * i, prev = -INFINITY;
        for (int j = 0; j <= 200; j++) {
            double lt = 0.3 * pow(10.0, j / 200.0), ls, Nt, d[4]; /* 0.3 ... 3 */
            ck_assert_int_eq(material_taut(&m, Ns, lt, &ls, &Nt, d), 0);
            ck_assert_msg(d[3] > 0.0, "dN_theta/dlambda_theta = %g at N_s = %g, lt = %g", d[3], Ns,
                          lt);
            ck_assert_msg(Nt > prev, "N_theta not increasing at N_s = %g, lt = %g", Ns, lt);
            prev = Nt;
        }
    }
}
END_TEST

/* At small strain neo-Hooke with E h = 6 C h is the incompressible Hookean
   membrane, nu = 0.5: the laws agree to second order in the strain. */
START_TEST(neo_hookean_law_should_reduce_to_hooke_with_Eh_6Ch_at_small_strain)
{
    material nh = neo_hooke(0.25, 0.0), ho = hooke(1.5, 1.5, 0.5, 0.5, 0.0);
    double prev = INFINITY;
    for (int k = 1; k <= 5; k++) {
        double e = pow(10.0, -k), worst = 0.0;
        for (int i = 0; i < 9; i++) {
            double c = cos(0.7 * i), sn = sin(0.7 * i);
            double Ns = 1.5 * e * c, lt = 1.0 + e * sn, a[2], b[2], d[4];
            ck_assert_int_eq(material_taut(&nh, Ns, lt, &a[0], &a[1], d), 0);
            ck_assert_int_eq(material_taut(&ho, Ns, lt, &b[0], &b[1], d), 0);
            worst = fmax(worst, fmax(fabs(a[0] - b[0]), fabs(a[1] - b[1]) / 1.5));
        }
        ck_assert_msg(worst < 20.0 * e * e, "difference %.3g at strain %g", worst, e);
        if (k > 1) ck_assert_double_lt(worst, 0.03 * prev); /* second order */
        prev = worst;
    }
}
END_TEST

static Suite *material_suite(void)
{
    Suite *s = suite_create("material");
    TCase *h = tcase_create("hooke");
    tcase_add_test(h, orthotropic_keys_with_equal_moduli_should_give_the_isotropic_law_bit_for_bit);
    tcase_add_test(h, hookean_taut_law_should_satisfy_eqs_37_and_38);
    tcase_add_test(h, orthotropic_wrinkle_test_should_match_step_2j_of_section_3_2);
    tcase_add_test(h, both_laws_should_give_the_same_stretch_where_the_margin_vanishes);
    suite_add_tcase(s, h);
    TCase *n = tcase_create("neo-hooke");
    tcase_add_test(n, wrinkled_neo_hookean_stretch_should_match_the_closed_form_root_of_eq_43);
    tcase_add_test(n, taut_neo_hookean_stretch_should_solve_eq_41_to_round_off);
    tcase_add_test(n, neo_hookean_inversion_should_report_inputs_without_a_stretch);
    tcase_add_test(n, neo_hookean_hoop_force_should_increase_with_hoop_stretch_at_fixed_Ns);
    tcase_add_test(n, neo_hookean_law_should_reduce_to_hooke_with_Eh_6Ch_at_small_strain);
    suite_add_tcase(s, n);
    TCase *d = tcase_create("derivatives");
    tcase_add_test(d, taut_derivatives_should_match_central_differences);
    tcase_add_test(d, wrinkled_derivatives_should_match_central_differences);
    suite_add_tcase(s, d);
    return s;
}

int main(void)
{
    return run_suite(material_suite());
}
