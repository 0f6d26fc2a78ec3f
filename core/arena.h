/* Region allocation with a failure-injection hook.
 *
 * Loaded data and results live in a caller-owned arena and are freed all at
 * once; per-frame work uses a scratch arena that is reset every frame. Every
 * allocation the project makes (the arena and the ab_mem_* wrappers for the
 * few growable buffers) goes through ab_mem_should_fail(), so a test can fail
 * the k-th allocation for every k and check that each failure is clean. */
#ifndef AB_ARENA_H
#define AB_ARENA_H

#include <stdbool.h>
#include <stddef.h>

typedef struct ab_arena_block ab_arena_block;

typedef struct ab_arena {
    ab_arena_block *head;
    size_t block_size; /* Default: 64 KiB; larger requests get their own block */
    size_t allocated;  /* bytes obtained from the system, for reporting */
} ab_arena;

typedef struct ab_arena_mark {
    ab_arena_block *block;
    size_t used;
} ab_arena_mark;

void ab_arena_init(ab_arena *a);
/* Releases every block. The arena can be used again afterwards. */
void ab_arena_free(ab_arena *a);
/* Keeps the first block, drops the rest: cheap per-frame reset. */
void ab_arena_reset(ab_arena *a);

/* Zeroed, 16-byte aligned memory, or NULL when out of memory. */
void *ab_arena_alloc(ab_arena *a, size_t size);
/* count * size with an overflow check; NULL on overflow or no memory. */
void *ab_arena_array(ab_arena *a, size_t count, size_t size);
char *ab_arena_strndup(ab_arena *a, const char *s, size_t n);
char *ab_arena_strdup(ab_arena *a, const char *s);

ab_arena_mark ab_arena_save(const ab_arena *a);
void ab_arena_restore(ab_arena *a, ab_arena_mark m);

/* Heap wrappers for growable buffers; they honour the failure hook. */
void *ab_mem_alloc(size_t size);
void *ab_mem_realloc(void *p, size_t size);
void ab_mem_free(void *p);

/* Failure injection: after ab_mem_fail_after(k), allocations 0..k-1 succeed
 * and allocation k and every later one fail, until ab_mem_fail_after(-1).
 * ab_mem_count() tells how many allocations were made since the last call
 * to ab_mem_fail_after (so a test can learn the total and loop over k). */
void ab_mem_fail_after(long k);
long ab_mem_count(void);
bool ab_mem_should_fail(void);

/* a * b, false on overflow. */
static inline bool ab_mul_size(size_t a, size_t b, size_t *out)
{
    if (b != 0 && a > (size_t)-1 / b)
        return false;
    *out = a * b;
    return true;
}

#endif
