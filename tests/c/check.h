/* The check bookkeeping of the C ABI checks: one line "PASS: ..." or "FAIL: ..." per check,
 * counted in g_passed and g_failed for the final "N passed, M failed". */
#ifndef CHECK_H
#define CHECK_H

#include <stdarg.h>
#include <stdio.h>

static int g_passed = 0;
static int g_failed = 0;

/* Records one check and prints "PASS: ..." or "FAIL: ...". Returns cond. */
static int check(int cond, const char *fmt, ...)
{
    va_list args;

    printf("%s: ", cond ? "PASS" : "FAIL");
    va_start(args, fmt);
    vprintf(fmt, args);
    va_end(args);
    printf("\n");
    fflush(stdout);
    if (cond) {
        g_passed++;
    } else {
        g_failed++;
    }
    return cond;
}

#endif
