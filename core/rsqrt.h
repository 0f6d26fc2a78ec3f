/* Reciprocal square roots for the FABRIK passes.
 *
 * A pass moves each joint to its bone's length from the next one: one
 * square root and one division per joint, and each joint waits for the
 * one before, so a chain costs the sum of their latencies. CPUs with
 * AVX-512 have an estimate of 1/sqrt(x) good to 2^-14 (VRSQRT14SD); one
 * Newton step takes it to a relative error below 1e-8, at about half the
 * latency of sqrt and a division (measured with bench_fabrik: a 10-bone chain 2.06 -> 1.65 us
 * a solve). FABRIK corrects lengths in every pass, so the error does not
 * build up: solved bone lengths keep their 1e-8, and the output pose, made
 * of rotations, keeps every bone length exact.
 *
 * A machine gives the same results run after run. Results on a CPU
 * without AVX-512 (and with ab_fabrik_job.exact_math) come from sqrt and
 * division and differ from the fast path's in about the eighth
 * significant digit, as may those of another CPU model. */
#ifndef AB_RSQRT_H
#define AB_RSQRT_H

#include <math.h>
#include <stdbool.h>

/* Whether this CPU (and its operating system) runs VRSQRT14SD; false on
 * anything but x86-64. The solver asks once a run. */
bool ab_rsqrt_fast_available(void);

/* l / sqrt(x) for x > 0: with `fast` (only where ab_rsqrt_fast_available),
 * from the refined estimate; otherwise, and for x of 1e300 and above (where
 * the Newton step would overflow), by sqrt and division. */
static inline __attribute__((always_inline)) double ab_div_sqrt(double l, double x, bool fast)
{
#if defined(__x86_64__)
    if (__builtin_expect(fast && x < 1e300, 1)) {
        double y;
        /* inline assembly, not the intrinsic: the rest of the program is
         * built for the baseline CPU, and the caller decides at run time.
         * volatile, so that the compiler never runs it ahead of the test
         * (it may otherwise compute both arms of a branch and pick one,
         * and a CPU without AVX-512 stops on the instruction) */
        __asm__ volatile("vrsqrt14sd %1, %1, %0" : "=x"(y) : "x"(x));
        /* Newton: y (1.5 - x y^2 / 2), with l taken in beside the estimate */
        return (l * y) * (1.5 - ((0.5 * x) * y) * y);
    }
#else
    (void)fast;
#endif
    return l / sqrt(x);
}

#endif
