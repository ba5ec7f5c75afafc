/* Start-up helpers for the render, paint and measure commands; see lp_rt.h. */
#include "lp_rt.h"
#include "lp_util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../config/look.h"
#include "../core/photo.h"
#include "../core/sop.h"
#include "../render/direct.h"
#include "../render/rnd.h"

int lprt_fail(const char *file, const lux_diag *d, lux_status s)
{
    return lp_report_diag(file, d, s);
}

static int over_budget(const lprt *r, size_t need)
{
    if (r->budget == 0 || need <= r->budget)
        return 0;
    fprintf(stderr, "%s: needs %.1f MiB, budget is %.1f MiB\n", r->path,
            (double)need / 1048576.0, (double)r->budget / 1048576.0);
    return 1;
}

int lprt_open(lprt *r, const char *path, size_t (*extra)(const lpv_info *info, void *u),
              void *u)
{
    memset(r, 0, sizeof *r);
    r->path = path;
    lux_diag d = {0};
    lux_status s = lpv_probe(path, &r->info, &d);
    if (s != LUX_OK)
        return lprt_fail(path, &d, s);
    r->budget = (size_t)r->info.memory_budget;
    size_t need = (size_t)r->info.load_bytes + (extra ? extra(&r->info, u) : 0) + 4096;
    if (over_budget(r, need))
        return LUX_EXIT_BUDGET;
    r->block = malloc(need);
    if (r->block == NULL) {
        fprintf(stderr, "%s: cannot allocate %zu bytes\n", path, need);
        return LUX_EXIT_BUDGET;
    }
    arena_init(&r->a, r->block, need, 0);
    s = lpv_load(path, &r->a, &r->v, &d);
    if (s != LUX_OK) {
        lprt_close(r);
        return lprt_fail(path, &d, s);
    }
    return 0;
}

int lprt_block(lprt *r, size_t n, void **out)
{
    *out = NULL;
    if (arena_alloc(&r->a, n ? n : 1, 16, out) != LUX_OK) {
        fprintf(stderr, "%s: the start-up arena has no room for %zu more bytes\n", r->path, n);
        return LUX_EXIT_BUDGET;
    }
    return 0;
}

void lprt_close(lprt *r)
{
    free(r->block);
    r->block = NULL;
}

int lprt_vec3(const char *s, float out[3])
{
    const char *p = s;
    for (int k = 0; k < 3; k++) {
        char *end;
        double x = strtod(p, &end);
        if (end == p || !isfinite(x))
            return -1;
        out[k] = (float)x;
        p = end;
        while (*p == ' ')
            p++;
        if (k < 2) {
            if (*p != ',')
                return -1;
            p++;
        }
    }
    return *p == '\0' ? 0 : -1;
}

int lprt_levels(const lprt *r, const char *look, double fallback, double *levels)
{
    for (uint32_t j = 0; j < r->v.nlum; j++)
        levels[j] = fallback;
    if (look == NULL)
        return 0;
    lux_diag d = {0};
    lux_status s = look_read(look, &r->v, levels, &d);
    return s == LUX_OK ? 0 : lprt_fail(look, &d, s);
}

void lprt_light(const lux_venue *v, const double *levels, float *E)
{
    sop_light_f(v, SOP_ALL, levels, E);
}

void lprt_light_bounced(const lux_venue *v, const double *levels, float *E)
{
    size_t m = (size_t)v->nchannels * v->ncaches;
    sop_light_f(v, lprt_has_split(v) ? SOP_BOUNCED : SOP_ALL, levels, E);
    for (size_t i = 0; i < m; i++)
        E[i] = E[i] > 0 ? E[i] : 0.0f;
}

int lprt_has_split(const lux_venue *v)
{
    return v->s_form == LUX_S_LOWRANK || v->S_direct != NULL;
}

size_t lprt_direct_bytes(const lpv_info *in, uint32_t w, uint32_t h, size_t used)
{
    size_t fixed = rdir_fixed_bytes(in->nlum, w, h) + 64, b = (size_t)in->memory_budget;
    if (b == 0)
        return fixed + rdir_maps_bytes(in->nlum, 0);
    size_t top = used + (size_t)in->load_bytes + fixed + 8192;
    return b > top ? fixed + rdir_maps_bytes(in->nlum, b - top) : fixed;
}

int lprt_direct_open(lprt *r, struct rnd_ctx *R, const double *levels, size_t bytes,
                     struct rdir_ctx *D)
{
    if (!lprt_has_split(&r->v)) {
        fprintf(stderr, "%s: no direct part in this venue: light shown from the caches\n",
                r->path);
        return 1;
    }
    void *mem;
    if (lprt_block(r, bytes, &mem) != 0)
        return 1;
    lux_diag d = {0};
    lux_status s = rdir_open(D, R, levels, mem, bytes, &d);
    if (s != LUX_OK) {
        fprintf(stderr, "%s: per-pixel direct light off (%s): light shown from the caches\n",
                r->path, d.msg);
        return 1;
    }
    return 0;
}

void lprt_photometric(const lux_venue *v, const float *E, float *Ey)
{
    uint32_t n = v->ncaches;
    for (uint32_t i = 0; i < n; i++)
        Ey[i] = v->nchannels == 3
                    ? (float)(LUX_LUMA_R * E[i] + LUX_LUMA_G * E[n + i] + LUX_LUMA_B * E[2 * (size_t)n + i])
                    : E[i];
}
