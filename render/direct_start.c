/* Per-pixel direct light at start-up; see direct_start.h. */
#include "direct_start.h"

#include <stdio.h>

#include "../core/engine.h"
#include "../core/looks.h"

size_t rdir_start_bytes(const lpv_info *in, uint32_t w, uint32_t h, size_t used)
{
    size_t fixed = rdir_fixed_bytes(in->nlum, w, h) + 64, b = (size_t)engine_budget_of(in);
    size_t top = used + (size_t)in->load_bytes + fixed + 8192;
    return b > top ? fixed + rdir_maps_bytes(in->nlum, b - top) : fixed;
}

int rdir_start(rdir_ctx *D, struct rnd_ctx *R, const lux_venue *v, const char *path,
               const double *levels, void *mem, size_t bytes)
{
    if (!looks_has_split(v)) {
        fprintf(stderr, "%s: no direct part in this venue: light shown from the caches\n",
                path);
        return 1;
    }
    lux_diag d = {0};
    lux_status s = rdir_open(D, R, levels, mem, bytes, &d);
    if (s != LUX_OK) {
        fprintf(stderr, "%s: per-pixel direct light off (%s): light shown from the caches\n",
                path, d.msg);
        return 1;
    }
    return 0;
}
