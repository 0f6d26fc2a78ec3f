/* Shared bits for unit tests (cmocka). Each test file is one binary. */
#ifndef AB_UNIT_H
#define AB_UNIT_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Path of a file in ../shared/testdata, or NULL (and the test is skipped, or
 * failed under CI=true) when the folder is missing. */
static inline const char *unit_shared(const char *rel)
{
    static char buf[4][1024];
    static int slot;
    const char *root = getenv("AB_SHARED");
    if (!root)
        root = "../shared";
    char *b = buf[slot++ & 3];
    snprintf(b, sizeof buf[0], "%s/testdata/%s", root, rel);
    FILE *f = fopen(b, "rb");
    if (f) {
        fclose(f);
        return b;
    }
    return NULL;
}

#define UNIT_SHARED_OR_SKIP(var, rel)                                   \
    const char *var = unit_shared(rel);                                 \
    do {                                                                \
        if (!var) {                                                     \
            const char *ci_ = getenv("CI");                             \
            if (ci_ && strcmp(ci_, "true") == 0)                        \
                fail_msg("missing shared test data: %s", rel);          \
            skip();                                                     \
        }                                                               \
    } while (0)

#define assert_near(a, b, tol)                                                  \
    do {                                                                        \
        double a_ = (a), b_ = (b);                                              \
        if (!(fabs(a_ - b_) <= (tol)))                                          \
            fail_msg("%s = %.12g, expected %.12g (tol %g)", #a, a_, b_, (double)(tol)); \
    } while (0)

/* Deterministic pseudo-random numbers for property tests. */
static inline uint64_t unit_rng_next(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}
static inline double unit_rng_uniform(uint64_t *s, double lo, double hi)
{
    return lo + (hi - lo) * ((double)(unit_rng_next(s) >> 11) / 9007199254740992.0);
}

#endif
