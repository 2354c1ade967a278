/* Shared by every source file: messages, printf checking, pi. Private to the library. */
#ifndef CANOPY_COMMON_H
#define CANOPY_COMMON_H

#include "canopy.h"

#include <stdarg.h>

#define ERRMSG_LEN 512

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#if defined(__GNUC__)
#define PRINTF_LIKE(a, b) __attribute__((format(printf, a, b)))
#else
#define PRINTF_LIKE(a, b)
#endif

/* CPU time of the calling thread in seconds (a solve's own time, also when
   other threads solve at once). */
double cpu_seconds_now(void);

/* Writes a printf-style message into buf (of ERRMSG_LEN) and returns status. */
int set_error(char *buf, int status, const char *fmt, ...) PRINTF_LIKE(3, 4);

#endif /* CANOPY_COMMON_H */
