/* Shared by the libFuzzer targets (tests/fuzz/fuzz_*.c) and the regression
 * replay (tests/unit/test_regress.c).
 *
 * Each target file defines its entry with FUZZ_TARGET(name); built alone
 * (make fuzz) that is also LLVMFuzzerTestOneInput. test_regress.c defines
 * FUZZ_REPLAY, includes every target file and calls each entry on the files
 * in testdata/fuzz/regress/NAME/, so `make check` replays inputs that once
 * crashed without libFuzzer. Static helpers in target files carry the
 * target's name as a prefix so that they can share one translation unit.
 *
 * FUZZ_CHECK states an invariant of the code under test: under libFuzzer a
 * violation prints the condition and aborts (a crash the fuzzer records);
 * in the replay it calls fuzz_failed, which the test defines. */
#ifndef AB_FUZZ_H
#define AB_FUZZ_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef FUZZ_REPLAY
void fuzz_failed(const char *file, int line, const char *what);
#define FUZZ_TARGET(name) int fuzz_##name##_one(const uint8_t *data, size_t size)
#else
static inline void fuzz_failed(const char *file, int line, const char *what)
{
    fprintf(stderr, "%s:%d: fuzz check failed: %s\n", file, line, what);
    abort();
}
#define FUZZ_TARGET(name)                                                                          \
    int fuzz_##name##_one(const uint8_t *data, size_t size);                                       \
    int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);                                  \
    int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)                                   \
    {                                                                                              \
        return fuzz_##name##_one(data, size);                                                      \
    }                                                                                              \
    int fuzz_##name##_one(const uint8_t *data, size_t size)
#endif

#define FUZZ_CHECK(cond)                                                                           \
    do {                                                                                           \
        if (!(cond))                                                                               \
            fuzz_failed(__FILE__, __LINE__, #cond);                                                \
    } while (0)

/* The same, printing an ab_err's message when it fails. */
#define FUZZ_CHECK_ERR(cond, e)                                                                    \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fprintf(stderr, "error %s at %d:%d: %s\n", ab_err_code_name((e).code), (e).line,       \
                    (e).col, (e).msg);                                                             \
            fuzz_failed(__FILE__, __LINE__, #cond);                                                \
        }                                                                                          \
    } while (0)

/* The same, printing the values involved when it fails. */
#define FUZZ_CHECKF(cond, ...)                                                                     \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fprintf(stderr, __VA_ARGS__);                                                          \
            fputc('\n', stderr);                                                                   \
            fuzz_failed(__FILE__, __LINE__, #cond);                                                \
        }                                                                                          \
    } while (0)

/* Reads bytes as a stream of small decisions; past the end every read is 0,
 * so any input decodes to something. */
typedef struct fuzz_stream {
    const uint8_t *p;
    size_t n, at;
} fuzz_stream;

static inline unsigned fuzz_u8(fuzz_stream *s)
{
    return s->at < s->n ? s->p[s->at++] : 0u;
}
static inline unsigned fuzz_u16(fuzz_stream *s)
{
    unsigned lo = fuzz_u8(s);
    return lo | fuzz_u8(s) << 8;
}
/* An integer in [lo, hi]. */
static inline int fuzz_range(fuzz_stream *s, int lo, int hi)
{
    unsigned span = (unsigned)(hi - lo) + 1u;
    return lo + (int)(fuzz_u16(s) % span);
}
/* A double in [lo, hi] on a grid of 65536 steps. */
static inline double fuzz_real(fuzz_stream *s, double lo, double hi)
{
    return lo + (hi - lo) * (double)fuzz_u16(s) / 65535.0;
}

/* A cleared error with no warning sink (ab_err_clear keeps the sink). */
#define FUZZ_ERR(e) memset(&(e), 0, sizeof(e))

/* Errors a reader may give for bad input: anything but FAILED and USAGE,
 * which would mean the code under test misused itself. */
#define FUZZ_INPUT_ERROR(code) ((code) != AB_E_OK && (code) != AB_E_FAILED && (code) != AB_E_USAGE)

#endif
