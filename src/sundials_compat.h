/*
 * The few places where SUNDIALS 6.x (Debian 12) and 7.x differ for canopy:
 * context creation and the silencing of SUNDIALS' own error printing (the
 * library must never print); and canopy's own vector kernels (vector.c).
 */
#ifndef CANOPY_SUNDIALS_COMPAT_H
#define CANOPY_SUNDIALS_COMPAT_H

#include <sundials/sundials_config.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_nvector.h>

/* A serial vector of length n whose hot operations are canopy's own
   compiled loops (vector.c). */
N_Vector vector_new(sunindextype n, SUNContext ctx);

#if SUNDIALS_VERSION_MAJOR >= 7
#include <sundials/sundials_errors.h>
static inline int compat_context_create(SUNContext *ctx)
{
    int st = SUNContext_Create(SUN_COMM_NULL, ctx);
    if (st == 0) SUNContext_ClearErrHandlers(*ctx);
    return st;
}
#define COMPAT_SILENCE_CVODE(mem) ((void)(mem))
#define COMPAT_SILENCE_KINSOL(mem) ((void)(mem))
#else
static inline int compat_context_create(SUNContext *ctx)
{
    return SUNContext_Create(NULL, ctx);
}
static inline void compat_quiet_handler(int code, const char *module, const char *fn, char *msg,
                                        void *data)
{
    (void)code, (void)module, (void)fn, (void)msg, (void)data;
}
#define COMPAT_SILENCE_CVODE(mem) CVodeSetErrHandlerFn((mem), compat_quiet_handler, NULL)
#define COMPAT_SILENCE_KINSOL(mem) KINSetErrHandlerFn((mem), compat_quiet_handler, NULL)
#endif

#endif
