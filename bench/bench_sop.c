/* Solve on a low-rank S (issue 17): a synthetic venue of the size, cold solve and
 * a warm re-solve after one stroke, through the engine (engine_start_venue), against the
 * dense path where it fits. Prints one Markdown table row per case.
 * Usage: bench_sop CACHES LUMINAIRES RANK FORM [BUDGET_MIB]
 *   FORM lowrank | dense (dense: the same factors expanded to float S, then the engine's
 *   double copy: 12 bytes an entry). make_venue says what the venue is; targets: a planted look of 40 luminaires, 20 % of the
 *   caches painted with its light, the rest at the default importance 0.05 keeping it
 *   (engine_solve's use_base, as `luxpaint paint` solves); the stroke
 *   repaints 30 painted caches 20 % brighter (their rows' targets change, not their
 *   weights). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/engine.h"
#include "../core/sop.h"
#include "clock.h"

static uint64_t rng = 0x853c49e6748fea9bull;
static double u01(void)
{
    rng = rng * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(rng >> 11) * (1.0 / 9007199254740992.0);
}

/* The factored venue (heap: bench set-up, before the engine starts): caches on a
 * GX x GY floor grid (GX = 180), luminaire j over a random point lighting the disc of
 * 2 % of the floor around it (a bell, so neighbours overlap as a candidate grid's do),
 * the bounce a smooth positive 2-D cosine basis of rank k. */
static void make_venue(lux_venue *v, uint32_t nc, uint32_t n, uint32_t k)
{
    memset(v, 0, sizeof *v);
    const uint32_t gx = 180, gy = nc / gx;
    nc = gx * gy;
    size_t m = (size_t)nc * 3;
    double rad = sqrt(0.02 * nc / 3.14159265358979);
    size_t cap = (size_t)(4 * (rad + 1) * (rad + 1)) + 1;
    v->ncaches = nc, v->nchannels = 3, v->nlum = n;
    v->lum = calloc(n, sizeof *v->lum);
    v->caches = calloc(nc, sizeof *v->caches);
    v->s_form = LUX_S_LOWRANK;
    v->sd_ptr = calloc((size_t)n + 1, sizeof *v->sd_ptr);
    v->sd_idx = malloc(cap * n * sizeof *v->sd_idx);
    v->sd_val = malloc(cap * n * sizeof *v->sd_val);
    uint32_t nz = 0;
    for (uint32_t j = 0; j < n; j++) {
        snprintf(v->lum[j].name, LUX_NAME_MAX, "SET.%04u", j);
        for (int c = 0; c < 3; c++)
            v->lum[j].color[c] = (float)(0.8 + 0.4 * u01());
        double px = u01() * gx, py = u01() * gy;
        v->sd_ptr[j] = nz;
        for (uint32_t y = 0; y < gy; y++)
            for (uint32_t x = 0; x < gx; x++) {
                double dx = x + 0.5 - px, dy = y + 0.5 - py, d2 = dx * dx + dy * dy;
                if (d2 > rad * rad)
                    continue;
                v->sd_idx[nz] = y * gx + x;
                v->sd_val[nz++] = (float)(400.0 * exp(-d2 / (0.5 * rad * rad)) + 1.0);
            }
    }
    v->sd_ptr[n] = nz;
    v->s_rank = k;
    v->sb_U = malloc(m * k * sizeof(float));
    v->sb_C = malloc((size_t)k * n * sizeof(float));
    for (uint32_t p = 0; p < k; p++) {
        uint32_t a = p % 8, b = p / 8;
        for (size_t i = 0; i < m; i++) {
            double tx = (double)(i % nc % gx) / gx, ty = (double)(i % nc / gx) / gy;
            v->sb_U[(size_t)p * m + i] =
                (float)((1.2 + cos(3.14159265358979 * a * tx) * cos(3.14159265358979 * b * ty)) /
                        (1.0 + a + b));
        }
    }
    for (size_t i = 0; i < (size_t)k * n; i++)
        v->sb_C[i] = (float)(2.0 * u01());
}

/* The same S expanded, float, m x n (NULL when it does not fit in memory). */
static float *expand(const lux_venue *v)
{
    size_t m = (size_t)v->nchannels * v->ncaches;
    float *S = malloc(m * v->nlum * sizeof *S);
    double *col = malloc(m * sizeof *col);
    if (!S || !col) {
        free(S), free(col);
        return NULL;
    }
    for (uint32_t j = 0; j < v->nlum; j++) {
        sop_column(v, SOP_ALL, j, col);
        for (size_t i = 0; i < m; i++)
            S[(size_t)j * m + i] = (float)col[i];
    }
    free(col);
    return S;
}

/* Paint caches [c0, c0 + cnt) at lux, importance 1. */
static void paint(lux_engine *e, uint32_t c0, uint32_t cnt, double lux)
{
    tgt_set *t = &e->targets;
    for (uint32_t c = c0; c < c0 + cnt; c++) {
        t->npainted += !t->painted[c];
        t->painted[c] = 1;
        t->importance[c] = 1.0;
        for (uint32_t ch = 0; ch < 3; ch++) {
            size_t r = (size_t)ch * t->ncaches + c;
            t->lux[r] = lux;
        }
    }
}

int main(int argc, char **argv)
{
    if (argc < 5) {
        fprintf(stderr, "usage: bench_sop CACHES LUMINAIRES RANK lowrank|dense [BUDGET_MIB]\n");
        return 2;
    }
    uint32_t nc = (uint32_t)atoi(argv[1]), n = (uint32_t)atoi(argv[2]), k = (uint32_t)atoi(argv[3]);
    int dense = strcmp(argv[4], "dense") == 0;
    uint64_t budget = (argc > 5 ? (uint64_t)atoi(argv[5]) : 256u) << 20;
    lux_venue v;
    make_venue(&v, nc, n, k);
    uint64_t s_bytes = sop_bytes(&v);
    float *S = NULL;
    if (dense) {
        if ((S = expand(&v)) == NULL) {
            printf("| dense | %u | %u | - | does not fit in this machine's memory |\n", nc, n);
            return 0;
        }
        v.s_form = LUX_S_DENSE;
        v.S = S;
        s_bytes = sop_bytes(&v);
    }
    lux_engine e;
    lux_diag d = {0};
    engine_opts o = {.budget = budget};
    double t0 = now();
    lux_status st = engine_start_venue(&e, &v, &o, &d);
    double t_start = now() - t0;
    if (st != LUX_OK) {
        printf("| %s | %u | %u | %u | start: %s |\n", argv[4], nc, n, k, d.msg);
        return 0;
    }
    size_t m = (size_t)e.m;
    /* the planted look: 40 luminaires at levels in (0.2, 0.9) */
    for (uint32_t j = 0; j < n; j++)
        e.x0[j] = 0;
    for (int t = 0; t < 40; t++)
        e.x0[(size_t)(u01() * n)] = 0.2 + 0.7 * u01();
    double *look = malloc(m * sizeof *look);
    engine_light(&e, e.x0, look);
    memcpy(e.base, look, m * sizeof *look); /* unpainted caches keep the starting look */
    double mean = 0;
    for (size_t i = 0; i < m; i++)
        mean += look[i] / (double)m;
    paint(&e, e.venue.ncaches / 5, e.venue.ncaches / 5, 1.5 * mean);
    engine_result r;
    double c0 = cpu_seconds();
    t0 = now();
    st = engine_solve(&e, 1e-6, 0, 1, 0, &r);
    double t_cold = now() - t0, c_cold = cpu_seconds() - c0;
    int it_cold = r.nn.iterations, nf = r.nn.nfree;
    memcpy(e.x0, e.x, (size_t)n * sizeof(double));
    paint(&e, e.venue.ncaches / 5 + 100, 30, 2.0 * mean);
    c0 = cpu_seconds();
    t0 = now();
    lux_status st2 = engine_solve(&e, 1e-6, 0, 1, 1, &r);
    double t_warm = now() - t0, c_warm = cpu_seconds() - c0;
    double per = (double)(s_bytes + e.need.solver + e.need.problem) / ((double)m * n);
    printf("| %s | %u x 3 | %u | %u | %.1f | %.1f | %.1f | %u | %.2f | %.2f | %.0f (%.0f) "
           "| %d / %d / %d | %.0f (%.0f) | %d | %s %s |\n",
           argv[4], nc, n, dense ? 0 : k, (double)s_bytes / 1048576.0,
           (double)e.need.solver / 1048576.0, (double)e.need.total / 1048576.0,
           e.need.nfree_max, per, t_start, 1e3 * t_cold, 1e3 * c_cold, it_cold, nf,
           r.nn.nfree, 1e3 * t_warm, 1e3 * c_warm, r.nn.iterations, lux_strerror(st),
           lux_strerror(st2));
    engine_stop(&e);
    free(look);
    free(S);
    return 0;
}
