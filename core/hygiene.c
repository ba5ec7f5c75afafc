/* Import hygiene text: see hygiene.h. */
#include "hygiene.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

double lux_extent(const float *verts, uint32_t n, double side[3])
{
    double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0}, e = 0;
    for (uint32_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) {
            double v = verts[3 * (size_t)i + (size_t)k];
            if (i == 0 || v < lo[k])
                lo[k] = v;
            if (i == 0 || v > hi[k])
                hi[k] = v;
        }
    for (int k = 0; k < 3; k++) {
        if (side != NULL)
            side[k] = hi[k] - lo[k];
        if (hi[k] - lo[k] > e)
            e = hi[k] - lo[k];
    }
    return e;
}

typedef struct text {
    char *buf;
    size_t cap, len;
} text;

static void add(text *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void add(text *t, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(t->len < t->cap ? t->buf + t->len : NULL,
                      t->len < t->cap ? t->cap - t->len : 0, fmt, ap);
    va_end(ap);
    if (n > 0)
        t->len += (size_t)n;
}

size_t lux_hygiene_text(const lux_venue *v, int comments, char *buf, size_t cap)
{
    text t = {buf, cap, 0};
    if (cap > 0)
        buf[0] = '\0';
    const lux_bake_info *b = &v->bake;
    add(&t, "degenerate_dropped %u\nduplicates_dropped %u\ncoplanar_overlaps %u\n",
        b->degenerate, b->duplicates, b->coplanar);
    add(&t, "covered_dropped %u\nfaces_flipped %u\nfaces_two_sided %u\n", b->covered,
        b->flipped, b->two_sided);
    double side[3], e = lux_extent(v->verts, v->nverts, side);
    add(&t, "extent_m %.4g\n", e);
    for (uint32_t q = 0; q < v->nsurfaces; q++) { /* area per material, first use order */
        int seen = 0;
        double a = 0;
        for (uint32_t k = 0; k < v->nsurfaces; k++)
            if (strcmp(v->surfaces[k].material, v->surfaces[q].material) == 0) {
                seen |= k < q;
                a += v->surfaces[k].area;
            }
        if (!seen)
            add(&t, "area_m2 %s %.4g\n", v->surfaces[q].material, a);
    }
    if (comments && v->nverts > 0 && (e < LUX_EXTENT_MIN || e > LUX_EXTENT_MAX))
        add(&t, "# warning: the model is %.4g m across (%.4g x %.4g x %.4g m), %s for a "
                "venue: check unit = in [venue] and bake again\n",
            e, side[0], side[1], side[2], e < LUX_EXTENT_MIN ? "too small" : "too large");
    if (comments && b->flipped > 0)
        add(&t, "# %u faces are lit on the back of their winding (their normals point away "
                "from the room); bake, preview and measure use the side open to the room\n",
            b->flipped);
    if (cap > 0 && t.len >= cap)
        buf[cap - 1] = '\0';
    return t.len;
}
