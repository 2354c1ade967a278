/*
 * Status codes and per-object error messages. No global state: each scene
 * and solver owns its message buffer.
 */
#include "common.h"

#include <stdio.h>
#include <time.h>

int set_error(char *buf, int status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, ERRMSG_LEN, fmt, ap);
    va_end(ap);
    return status;
}

const char *canopy_strerror(int status)
{
    switch (status) {
    case CANOPY_SUCCESS:
        return "success";
    case CANOPY_EINVAL:
        return "invalid input";
    case CANOPY_ENOMEM:
        return "out of memory";
    case CANOPY_EIO:
        return "input/output error";
    case CANOPY_ENOCONV:
        return "the shooting equations did not converge";
    case CANOPY_EINTEGRATE:
        return "the meridian integration broke down";
    case CANOPY_EUNSUPPORTED:
        return "not supported";
    case CANOPY_ESUNDIALS:
        return "unexpected SUNDIALS failure";
    case CANOPY_ELIMIT:
        return "the load exceeds the limit load";
    default:
        return "unknown status";
    }
}

const char *canopy_status_word(int status)
{
    switch (status) {
    case CANOPY_SUCCESS:
        return "converged";
    case CANOPY_EINVAL:
        return "invalid";
    case CANOPY_ENOMEM:
        return "nomem";
    case CANOPY_EIO:
        return "io";
    case CANOPY_ENOCONV:
        return "noconv";
    case CANOPY_EINTEGRATE:
        return "integration";
    case CANOPY_EUNSUPPORTED:
        return "unsupported";
    case CANOPY_ESUNDIALS:
        return "sundials";
    case CANOPY_ELIMIT:
        return "limit";
    default:
        return "unknown";
    }
}

double cpu_seconds_now(void)
{
#ifdef CLOCK_THREAD_CPUTIME_ID
    struct timespec t;
    if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t) == 0)
        return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
#endif
    return (double)clock() / CLOCKS_PER_SEC;
}
