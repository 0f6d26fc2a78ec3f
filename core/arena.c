/* madvise(MADV_HUGEPAGE) is a Linux extension. */
#define _DEFAULT_SOURCE
#include "core/arena.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

struct ab_arena_block {
    ab_arena_block *next; /* the older block */
    size_t size;          /* usable bytes after the header */
    size_t used;
};

#define AB_ARENA_ALIGN 16
#define AB_ARENA_HEADER ((sizeof(ab_arena_block) + AB_ARENA_ALIGN - 1) & ~(size_t)(AB_ARENA_ALIGN - 1))
#define AB_ARENA_DEFAULT_BLOCK (64u * 1024u)

static long fail_after = -1;
static long alloc_count;

void ab_mem_fail_after(long k)
{
    fail_after = k;
    alloc_count = 0;
}

long ab_mem_count(void) { return alloc_count; }

bool ab_mem_should_fail(void)
{
    long n = alloc_count++;
    return fail_after >= 0 && n >= fail_after;
}

void *ab_mem_alloc(size_t size)
{
    if (ab_mem_should_fail())
        return NULL;
    return malloc(size ? size : 1);
}

void *ab_mem_realloc(void *p, size_t size)
{
    if (ab_mem_should_fail())
        return NULL;
    return realloc(p, size ? size : 1);
}

void ab_mem_free(void *p) { free(p); }

void ab_arena_init(ab_arena *a)
{
    a->head = NULL;
    a->block_size = 0;
    a->allocated = 0;
}

void ab_arena_free(ab_arena *a)
{
    ab_arena_block *b = a->head;
    while (b) {
        ab_arena_block *next = b->next;
        free(b);
        b = next;
    }
    a->head = NULL;
    a->allocated = 0;
}

void ab_arena_reset(ab_arena *a)
{
    ab_arena_block *b = a->head;
    if (!b)
        return;
    /* Keep the oldest block: it is the one a steady per-frame load reuses. */
    while (b->next) {
        ab_arena_block *next = b->next;
        a->allocated -= AB_ARENA_HEADER + b->size;
        free(b);
        b = next;
    }
    b->used = 0;
    a->head = b;
}

/* Large blocks (a big clip's frames) are touched page by page as they are
 * zeroed and filled; with 4 KiB pages the faults alone cost about a second
 * per 200 MB on the test machine. Transparent huge pages cut that thirtyfold;
 * asking is harmless where they are not available. */
static void advise_huge(void *p, size_t size)
{
#ifdef MADV_HUGEPAGE
    const uintptr_t huge = (uintptr_t)2 << 20;
    if (size < 2 * huge)
        return;
    uintptr_t start = ((uintptr_t)p + huge - 1) & ~(huge - 1);
    uintptr_t end = ((uintptr_t)p + size) & ~(huge - 1);
    if (end > start)
        madvise((void *)start, end - start, MADV_HUGEPAGE);
#else
    (void)p;
    (void)size;
#endif
}

static ab_arena_block *new_block(ab_arena *a, size_t need)
{
    size_t size = a->block_size ? a->block_size : AB_ARENA_DEFAULT_BLOCK;
    if (need > size)
        size = need;
    if (size > SIZE_MAX - AB_ARENA_HEADER)
        return NULL;
    if (ab_mem_should_fail())
        return NULL;
    ab_arena_block *b = malloc(AB_ARENA_HEADER + size);
    if (!b)
        return NULL;
    advise_huge(b, AB_ARENA_HEADER + size);
    b->size = size;
    b->used = 0;
    a->allocated += AB_ARENA_HEADER + size;
    return b;
}

void *ab_arena_alloc(ab_arena *a, size_t size)
{
    if (size > SIZE_MAX - AB_ARENA_ALIGN)
        return NULL;
    size_t rounded = (size + AB_ARENA_ALIGN - 1) & ~(size_t)(AB_ARENA_ALIGN - 1);
    if (rounded == 0)
        rounded = AB_ARENA_ALIGN;
    ab_arena_block *b = a->head;
    if (!b || b->size - b->used < rounded) {
        ab_arena_block *nb = new_block(a, rounded);
        if (!nb)
            return NULL;
        if (b && rounded > (a->block_size ? a->block_size : AB_ARENA_DEFAULT_BLOCK) / 2) {
            /* A big request gets a block of its own, placed under the current
             * one, so the space left in the current block stays usable. */
            nb->next = b->next;
            b->next = nb;
        } else {
            nb->next = b;
            a->head = nb;
        }
        b = nb;
    }
    char *p = (char *)b + AB_ARENA_HEADER + b->used;
    b->used += rounded;
    memset(p, 0, size);
    return p;
}

void *ab_arena_array(ab_arena *a, size_t count, size_t size)
{
    size_t total;
    if (!ab_mul_size(count, size, &total))
        return NULL;
    return ab_arena_alloc(a, total);
}

char *ab_arena_strndup(ab_arena *a, const char *s, size_t n)
{
    char *p = ab_arena_alloc(a, n + 1);
    if (p) {
        memcpy(p, s, n);
        p[n] = '\0';
    }
    return p;
}

char *ab_arena_strdup(ab_arena *a, const char *s) { return ab_arena_strndup(a, s, strlen(s)); }

ab_arena_mark ab_arena_save(const ab_arena *a)
{
    ab_arena_mark m = {a->head, a->head ? a->head->used : 0};
    return m;
}

void ab_arena_restore(ab_arena *a, ab_arena_mark m)
{
    while (a->head && a->head != m.block) {
        ab_arena_block *next = a->head->next;
        a->allocated -= AB_ARENA_HEADER + a->head->size;
        free(a->head);
        a->head = next;
    }
    if (a->head)
        a->head->used = m.used;
}
