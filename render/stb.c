/* The stb_image (PNG reading) and stb_image_write implementations, in a
 * file of their own so that the sanitizer builds can exempt them from two
 * checks: when a PNG's first IDAT chunk is empty, stb_image computes
 * `NULL + 0` and then memcpy's 0 bytes to that NULL (fuzz_imgdiff found it:
 * testdata/fuzz/regress/fuzz_imgdiff/png_empty_first_idat), which UBSan's
 * pointer-overflow and nonnull-attribute checks report although no memory
 * is touched. The Makefile drops only those two checks for this file; every
 * other check, and AddressSanitizer, still covers it. */
#include "core/arena.h"

/* stb goes through the project's allocator so the failure hook reaches it. */
#define STBI_MALLOC(sz) ab_mem_alloc(sz)
#define STBI_REALLOC(p, newsz) ab_mem_realloc(p, newsz)
#define STBI_FREE(p) ab_mem_free(p)
#define STBIW_MALLOC(sz) ab_mem_alloc(sz)
#define STBIW_REALLOC(p, newsz) ab_mem_realloc(p, newsz)
#define STBIW_FREE(p) ab_mem_free(p)
#define STBI_NO_STDIO
#define STBI_ONLY_PNG
#define STBI_NO_LINEAR
#define STBI_NO_HDR
#define STBI_NO_THREAD_LOCALS
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>
#define STBI_WRITE_NO_STDIO
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>
