/* The failure bookkeeping of the C memory drivers: EXPECT(cond, printf format, ...) counts a
 * failed expectation in g_failures and reports it with its place on stderr; silent otherwise
 * (the drivers run thousands of calls under valgrind). And their allocation, checked_malloc. */
#ifndef EXPECT_H
#define EXPECT_H

#include <stdio.h>
#include <stdlib.h>

static int g_failures = 0;

#define EXPECT(cond, ...)                                                      \
    do {                                                                       \
        if (!(cond)) {                                                         \
            g_failures++;                                                      \
            fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__);               \
            fprintf(stderr, __VA_ARGS__);                                      \
            fprintf(stderr, "\n");                                             \
        }                                                                      \
    } while (0)

/* malloc, or the end of the driver (exit status 2, "out of memory" on stderr). */
static void *checked_malloc(size_t size)
{
    void *p = malloc(size);
    if (p == NULL) {
        fprintf(stderr, "out of memory\n");
        exit(2);
    }
    return p;
}

#endif
