/* Bump arena: see arena.h. No free of single blocks; memory lives as long as the block. */
#include "arena.h"

#include <stdint.h>
#include <string.h>

void arena_init(lux_arena *a, void *block, size_t size, size_t budget)
{
    a->base = block;
    a->cap = (budget != 0 && budget < size) ? budget : size;
    a->used = 0;
    a->high = 0;
    a->count = 0;
    a->fail_at = -1;
    a->sealed = 0;
}

lux_status arena_alloc(lux_arena *a, size_t n, size_t align, void **out)
{
    *out = NULL;
    if (align == 0)
        align = 16;
    if ((align & (align - 1)) != 0)
        return LUX_EINVAL;
    if (a->sealed)
        return LUX_ESEALED;
    size_t k = a->count++;
    if (a->fail_at >= 0 && k == (size_t)a->fail_at)
        return LUX_ENOMEM;
    uintptr_t start = (uintptr_t)a->base + a->used;
    size_t pad = (size_t)((align - (start & (align - 1))) & (align - 1));
    if (pad > a->cap - a->used || n > a->cap - a->used - pad)
        return LUX_ENOMEM;
    unsigned char *p = a->base + a->used + pad;
    a->used += pad + n;
    if (a->used > a->high)
        a->high = a->used;
    memset(p, 0, n);
    *out = p;
    return LUX_OK;
}

lux_status arena_array(lux_arena *a, size_t count, size_t size, void **out)
{
    *out = NULL;
    if (size != 0 && count > SIZE_MAX / size)
        return LUX_ENOMEM;
    return arena_alloc(a, count * size, 0, out);
}

void arena_seal(lux_arena *a) { a->sealed = 1; }

size_t arena_mark(const lux_arena *a) { return a->used; }

void arena_reset_to(lux_arena *a, size_t mark)
{
    if (mark <= a->used)
        a->used = mark;
}

void arena_fail_at(lux_arena *a, long k)
{
    a->fail_at = k < 0 ? -1 : (long)a->count + k;
}

size_t arena_need(size_t n, size_t align)
{
    if (align == 0)
        align = 16;
    return n + align - 1;
}

size_t arena_table_bytes(const size_t *sz, int count, size_t align)
{
    size_t total = 0;
    for (int i = 0; i < count; i++)
        total += arena_need(sz[i], align);
    return total;
}

lux_status arena_table_take(lux_arena *a, const size_t *sz, int count, size_t align,
                            void **p)
{
    for (int i = 0; i < count; i++) {
        lux_status st = arena_alloc(a, sz[i], align, &p[i]);
        if (st != LUX_OK)
            return st;
    }
    return LUX_OK;
}
