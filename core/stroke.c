/* The [paint] sections' arrays: see stroke.h. */
#include "stroke.h"

#include <string.h>

#include "arena.h"

size_t paint_list_bytes(uint32_t ncaches)
{
    return arena_need(PAINT_SECTIONS_MAX * sizeof(paint_section), 16) +
           arena_need(PAINT_STROKES_MAX * sizeof(paint_stroke), 16) +
           arena_need(ncaches ? ncaches : 1, 16);
}

lux_status paint_list_init(paint_list *l, uint32_t ncaches, void *mem, size_t bytes)
{
    memset(l, 0, sizeof *l);
    lux_arena a;
    arena_init(&a, mem, bytes, 0);
    void *s, *k, *c;
    if (arena_alloc(&a, PAINT_SECTIONS_MAX * sizeof(paint_section), 16, &s) != LUX_OK ||
        arena_alloc(&a, PAINT_STROKES_MAX * sizeof(paint_stroke), 16, &k) != LUX_OK ||
        arena_alloc(&a, ncaches ? ncaches : 1, 16, &c) != LUX_OK)
        return LUX_ENOMEM;
    l->sec = s;
    l->sec_cap = PAINT_SECTIONS_MAX;
    l->strokes = k;
    l->stroke_cap = PAINT_STROKES_MAX;
    l->ncaches = ncaches;
    l->later = c;
    paint_list_clear(l);
    return LUX_OK;
}

void paint_list_clear(paint_list *l)
{
    l->nsec = 0;
    l->nstrokes = 0;
    l->max_radius = 0;
    l->nimages = 0;
    if (l->later != NULL)
        memset(l->later, 0, l->ncaches);
}
