/* Shared by every source file: messages, printf checking, pi. Private to the library. */
#ifndef CANOPY_COMMON_H
#define CANOPY_COMMON_H

#include "canopy.h"

#include <stdarg.h>
#include <time.h>

#define ERRMSG_LEN 512

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#if defined(__GNUC__)
#define PRINTF_LIKE(a, b) __attribute__((format(printf, a, b)))
#else
#define PRINTF_LIKE(a, b)
#endif

/* Writes a printf-style message into buf (of ERRMSG_LEN) and returns status. */
int set_error(char *buf, int status, const char *fmt, ...) PRINTF_LIKE(3, 4);

/* CPU seconds of the calling thread (cpu_seconds of a result): clock()
   counts the whole process, so solves running in other threads would
   inflate it. */
static inline double thread_cpu_seconds(void)
{
#ifdef CLOCK_THREAD_CPUTIME_ID
    struct timespec t;
    if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t) == 0)
        return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
#endif
    return (double)clock() / CLOCKS_PER_SEC;
}

#endif /* CANOPY_COMMON_H */
