/* The one allocator of the runtime: a bump arena over a block the caller hands in.
 * Invariants: used <= cap <= block size; every pointer returned is aligned to at least
 * 16 bytes (or the requested power of two) and lies inside the block; after arena_seal()
 * every allocation fails with LUX_ESEALED, so allocation after start-up is caught.
 * Test mode: arena_fail_at(a, k) makes the k-th allocation (0-based, counted from the
 * call) fail with LUX_ENOMEM, so every caller's out-of-memory path can be swept. */
#ifndef LUX_ARENA_H
#define LUX_ARENA_H

#include <stddef.h>
#include "status.h"

typedef struct lux_arena {
    unsigned char *base; /* start of the block (not owned) */
    size_t cap;          /* usable bytes: min(block size, budget) */
    size_t used;         /* bytes handed out, including alignment padding */
    size_t high;         /* high-water mark of used (survives arena_reset_to) */
    size_t count;        /* allocations made so far */
    long fail_at;        /* test mode: index of the allocation to fail, or -1 */
    int sealed;          /* non-zero after arena_seal() */
} lux_arena;

/* Initialise over block[0..size), limited to budget bytes (0 = no limit beyond size). */
void arena_init(lux_arena *a, void *block, size_t size, size_t budget);

/* Allocate n bytes aligned to align (a power of two; 0 means 16). Zero-filled.
 * Errors: LUX_ENOMEM (does not fit, or test mode), LUX_ESEALED, LUX_EINVAL (bad align). */
lux_status arena_alloc(lux_arena *a, size_t n, size_t align, void **out);

/* Typed convenience: count elements of size each, with overflow check. */
lux_status arena_array(lux_arena *a, size_t count, size_t size, void **out);

/* Seal: start-up is over; every later allocation fails with LUX_ESEALED. */
void arena_seal(lux_arena *a);

/* A position to rewind to (scratch use during start-up only). */
size_t arena_mark(const lux_arena *a);
void arena_reset_to(lux_arena *a, size_t mark);

/* Test mode: fail the k-th allocation from now (k >= 0), or disable with k < 0. */
void arena_fail_at(lux_arena *a, long k);

/* Bytes needed to hold n bytes at the given alignment in the worst case (for sizing). */
size_t arena_need(size_t n, size_t align);

/* A workspace laid out as a table of blocks: sz[0..count) bytes each, every one at
 * align. arena_table_bytes: what arena_table_take needs (the sum of arena_need).
 * arena_table_take: p[i] gets block i (zero-filled). Errors as arena_alloc. */
size_t arena_table_bytes(const size_t *sz, int count, size_t align);
lux_status arena_table_take(lux_arena *a, const size_t *sz, int count, size_t align,
                            void **p);

#endif
