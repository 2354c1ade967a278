/*
 * Serial N_Vectors whose hot operations are canopy's own loops.
 *
 * The meridian state has 4 or 16 components, so CVODE's cost is the cost of
 * its vector operations, about thirty per step (the Adams predictor alone
 * adds q(q+1)/2 linear sums). Debian 12 builds SUNDIALS 6.4 without
 * optimisation (its nvector_serial kernels run at -O0, several times slower
 * than the same loops compiled here; see docs/performance.md). A vector made
 * here is a standard serial vector (N_VGetArrayPointer, N_VClone and the
 * integrators treat it as one) whose operations table points the
 * operations CVODE uses on every step at the loops below, including the
 * fused linear combination and scale-add of the interpolation and the
 * corrector update. Clones inherit the table, so every vector CVODE
 * allocates from it gets the same loops.
 */
#include "sundials_compat.h"

#include <math.h>
#include <nvector/nvector_serial.h>

/* The loops of the Adams steps, each also compiled for AVX2 and chosen by
   the CPU when the program loads (GNU ifunc): twice the doubles per
   instruction on the 16 components of a shot with sensitivities (100-load
   sweep on parabolic_hole: 555 -> 500 M instructions, 46.5 -> 41.3 ms).
   AVX2 brings no FMA and no loop here is a reduction, so either clone gives
   the same results to the bit (AVX-512 would contract products into FMAs:
   other results, and no faster). */
#if defined(__GNUC__) && defined(__x86_64__) && defined(__GLIBC__)
#define KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define KERNEL
#endif
#define LEN(v) ((size_t)NV_LENGTH_S(v))
#define DATA(v) NV_DATA_S(v)

KERNEL static void linear_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z)
{
    const sunrealtype *xd = DATA(x), *yd = DATA(y);
    sunrealtype *zd = DATA(z);
    for (size_t i = 0, n = LEN(x); i < n; i++)
        zd[i] = a * xd[i] + b * yd[i];
}

static void set_const(sunrealtype c, N_Vector z)
{
    sunrealtype *zd = DATA(z);
    for (size_t i = 0, n = LEN(z); i < n; i++)
        zd[i] = c;
}

KERNEL static void prod(N_Vector x, N_Vector y, N_Vector z)
{
    const sunrealtype *xd = DATA(x), *yd = DATA(y);
    sunrealtype *zd = DATA(z);
    for (size_t i = 0, n = LEN(x); i < n; i++)
        zd[i] = xd[i] * yd[i];
}

KERNEL static void scale(sunrealtype c, N_Vector x, N_Vector z)
{
    const sunrealtype *xd = DATA(x);
    sunrealtype *zd = DATA(z);
    for (size_t i = 0, n = LEN(x); i < n; i++)
        zd[i] = c * xd[i];
}

static void vabs(N_Vector x, N_Vector z)
{
    const sunrealtype *xd = DATA(x);
    sunrealtype *zd = DATA(z);
    for (size_t i = 0, n = LEN(x); i < n; i++)
        zd[i] = fabs(xd[i]);
}

static void inv(N_Vector x, N_Vector z)
{
    const sunrealtype *xd = DATA(x);
    sunrealtype *zd = DATA(z);
    for (size_t i = 0, n = LEN(x); i < n; i++)
        zd[i] = 1.0 / xd[i];
}

static void add_const(N_Vector x, sunrealtype b, N_Vector z)
{
    const sunrealtype *xd = DATA(x);
    sunrealtype *zd = DATA(z);
    for (size_t i = 0, n = LEN(x); i < n; i++)
        zd[i] = xd[i] + b;
}

static sunrealtype wsqr_sum(N_Vector x, N_Vector w)
{
    const sunrealtype *xd = DATA(x), *wd = DATA(w);
    sunrealtype sum = 0.0;
    for (size_t i = 0, n = LEN(x); i < n; i++) {
        sunrealtype t = xd[i] * wd[i];
        sum += t * t;
    }
    return sum;
}

static sunrealtype wrms_norm(N_Vector x, N_Vector w)
{
    return sqrt(wsqr_sum(x, w) / (sunrealtype)LEN(x));
}

static sunrealtype max_norm(N_Vector x)
{
    const sunrealtype *xd = DATA(x);
    sunrealtype m = 0.0;
    for (size_t i = 0, n = LEN(x); i < n; i++)
        m = fmax(m, fabs(xd[i]));
    return m;
}

static sunrealtype vmin(N_Vector x)
{
    const sunrealtype *xd = DATA(x);
    sunrealtype m = xd[0];
    for (size_t i = 1, n = LEN(x); i < n; i++)
        m = fmin(m, xd[i]);
    return m;
}

/* z = sum_k c[k] X[k], column by column; z may be X[0] (it is scaled
   first). Should z be another X[k], each component is formed in full before
   it is written instead. */
KERNEL static int linear_combination(int nv, sunrealtype *c, N_Vector *X, N_Vector z)
{
    sunrealtype *zd = DATA(z);
    size_t n = LEN(z);
    for (int k = 1; k < nv; k++)
        if (X[k] == z) {
            for (size_t i = 0; i < n; i++) {
                sunrealtype sum = 0.0;
                for (int j = 0; j < nv; j++)
                    sum += c[j] * DATA(X[j])[i];
                zd[i] = sum;
            }
            return 0;
        }
    const sunrealtype *x0 = DATA(X[0]);
    for (size_t i = 0; i < n; i++)
        zd[i] = c[0] * x0[i];
    for (int k = 1; k < nv; k++) {
        const sunrealtype *xk = DATA(X[k]);
        const sunrealtype ck = c[k];
        for (size_t i = 0; i < n; i++)
            zd[i] += ck * xk[i];
    }
    return 0;
}

/* Z[k] = a[k] x + Y[k]. */
KERNEL static int scale_add_multi(int nv, sunrealtype *a, N_Vector x, N_Vector *Y, N_Vector *Z)
{
    const sunrealtype *xd = DATA(x);
    for (int k = 0; k < nv; k++) {
        const sunrealtype *yd = DATA(Y[k]);
        sunrealtype *zd = DATA(Z[k]);
        for (size_t i = 0, n = LEN(x); i < n; i++)
            zd[i] = a[k] * xd[i] + yd[i];
    }
    return 0;
}

N_Vector vector_new(sunindextype n, SUNContext ctx)
{
    N_Vector v = N_VNew_Serial(n, ctx);
    if (!v) return NULL;
    N_Vector_Ops o = v->ops;
    o->nvlinearsum = linear_sum;
    o->nvconst = set_const;
    o->nvprod = prod;
    o->nvscale = scale;
    o->nvabs = vabs;
    o->nvinv = inv;
    o->nvaddconst = add_const;
    o->nvwrmsnorm = wrms_norm;
    o->nvwsqrsumlocal = wsqr_sum;
    o->nvmaxnorm = max_norm;
    o->nvmaxnormlocal = max_norm;
    o->nvmin = vmin;
    o->nvminlocal = vmin;
    o->nvlinearcombination = linear_combination;
    o->nvscaleaddmulti = scale_add_multi;
    return v;
}
