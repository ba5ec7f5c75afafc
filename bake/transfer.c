/* Direct light, bounce transfer and the Neumann series: see transfer.h.
 * Decisions on what to simulate (recorded in info->reasons):
 *  - channels: 1 when every surface reflectance and every luminaire colour is grey, else 3;
 *  - bounces: none when every surface is black; otherwise auto or the requested count;
 *  - visibility: occlusion rays are skipped when nothing can occlude -- the model is a
 *    convex shell (every triangle has all vertices on one side of its plane) and every
 *    luminaire point lies on that inner side of every plane; otherwise every sample of
 *    every luminaire at every cache gets a ray. */
#include "transfer.h"

#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../core/interp.h"
#include "geom.h"
#include "par.h"
#include "rng.h"

#define AUTO_STOP 1e-3
#define BOUNCE_CAP LUX_BOUNCES_MAX

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU seconds of the process, all threads: beside the wall clock, what a phase costs on a
 * machine others share. */
static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- bake/par.c's parallel for, with the transfer's progress callback ---- */

typedef bake_work_fn work_fn;

static void par_for(int nthreads, uint32_t n, uint32_t chunk, work_fn fn, void *ctx,
                    const xfer_opts *o, const char *stage)
{
    bake_par_for(nthreads, n, chunk, fn, ctx, o->progress, o->progress_ctx, stage);
}

/* ---- shared state ---- */

typedef struct tctx {
    const bake_mesh *m;
    const lux_rt *rt;
    const cache_set *cs;
    const lum_model *lm;
    uint32_t nlum, nch, nc;
    uint32_t nlp;       /* nlum padded to a multiple of 8: the row stride below */
    int vis, rays, area_samples;
    uint32_t seed;
    float eps;
    const lux_luminaire *desc;
    float *S0;          /* [ch][i][j]: (size nch*nc*nlp) */
    int32_t *cellc;     /* (size 3*nc) grid cell of each cache */
    double *unocc;      /* [tid][j] unoccluded direct sums */
    double *seen;       /* [tid][j] visible direct sums */
    atomic_ullong occl_rays, gather_rays, lost;
    /* gather */
    float *tri_n;       /* (size 3*ntris) unit geometric normals */
    cache_hash grid;
    float **acc;        /* [tid] (size nch*nc) row accumulator */
    uint32_t **touched; /* [tid] (size nc) */
    uint8_t **mark;     /* [tid] (size nc) */
    uint32_t *row_n;    /* (size nc) entries per T row */
    uint32_t **row_c;   /* (size nc) cache indices of each row */
    float **row_v;      /* (size nc) nch values per entry */
    atomic_int oom;
    /* bounce */
    const float *cur;
    float *nxt;
    /* low-rank form (issue 17) */
    int scalar;         /* 1: S0 is [i][j] (size nc*nlp), the sum before colour */
    int nt;             /* threads */
    uint32_t *tr_n;     /* (size nc) entries per row of T^T */
    uint32_t **tr_c;    /* (size nc) into tr_cblk */
    float **tr_v;       /* (size nc) into tr_vblk, nch values per entry */
    uint32_t *tr_cblk;
    float *tr_vblk;
    /* the low-rank form's T and T^T with the caches in a spatial order (sp_perm: position
       -> cache), so the rows one row of T reads lie near each other in memory */
    uint32_t *sp_perm;
    uint32_t *sp_n[2], **sp_c[2], *sp_cblk[2];
    float **sp_v[2];
    float *sp_in, *sp_out; /* scratch blocks, m x stride for strides up to sp_cap */
    uint32_t sp_cap;
    const float *sp_src;   /* copy_rows: from */
    float *sp_dst;         /* to */
    int sp_dir;            /* 1: dst row p = src row perm[p]; 0: dst row perm[p] = src row p */
} tctx;

static void direct_work(void *vctx, int tid, uint32_t b, uint32_t e)
{
    tctx *x = vctx;
    const uint32_t nc = x->nc, nl = x->nlum;
    double *unocc = &x->unocc[(size_t)tid * nl], *seen = &x->seen[(size_t)tid * nl];
    uint64_t rays = 0;
    for (uint32_t i = b; i < e; i++) {
        const lux_cache *c = &x->cs->c[i];
        double p[3] = {c->p[0], c->p[1], c->p[2]}, n[3] = {c->n[0], c->n[1], c->n[2]};
        float org[3] = {c->p[0] + x->eps * c->n[0], c->p[1] + x->eps * c->n[1],
                        c->p[2] + x->eps * c->n[2]};
        for (uint32_t j = 0; j < nl; j++) {
            int cnt = lum_sample_count(&x->lm[j], x->area_samples);
            double sum = 0, all = 0;
            for (int k = 0; k < cnt; k++) {
                double from[3], lux = 0;
                lum_sample(&x->lm[j], k, cnt, p, n, from, &lux);
                if (!(lux > 0))
                    continue;
                all += lux;
                if (x->vis) {
                    float to[3] = {(float)from[0], (float)from[1], (float)from[2]};
                    rays++;
                    if (rt_occluded(x->rt, org, to))
                        continue;
                }
                sum += lux;
            }
            unocc[j] += all;
            seen[j] += sum;
            if (x->scalar) {
                x->S0[(size_t)i * x->nlp + j] = (float)sum;
                continue;
            }
            for (uint32_t ch = 0; ch < x->nch; ch++)
                x->S0[((size_t)ch * nc + i) * x->nlp + j] =
                    (float)(sum * (x->nch == 1 ? 1.0 : (double)x->desc[j].color[ch]));
        }
    }
    atomic_fetch_add(&x->occl_rays, rays);
}

/* The caches whose kernels reach hit point hx (normal hn, facing the ray) and their
 * weights into wi, wv (*nw of them, at most 256); only caches of part `key` unless it is
 * UINT32_MAX. *near: the nearest facing cache out of reach (the fallback), -1 when none.
 * Returns the weight sum. */
static double around_hit(const tctx *x, const float hx[3], const float hn[3], uint32_t key,
                         uint32_t *wi, double *wv, int *nw_out, int32_t *near_out)
{
    const cache_hash *g = &x->grid;
    const lux_cache *caches = x->cs->c;
    int32_t cc[3];
    cache_hash_cell(g, hx, cc);
    /* cells are 2 r_max wide, so the ball of reach around hx meets at most two
     * cells per axis: this one and the neighbour on the nearer side */
    int32_t lo3[3];
    for (int k = 0; k < 3; k++) {
        float f = hx[k] / g->cell - (float)cc[k];
        lo3[k] = f < 0.5f ? cc[k] - 1 : cc[k];
    }
    double wsum = 0, near_d = INFINITY;
    int32_t near = -1;
    int nw = 0;
    for (int dz = 0; dz <= 1; dz++)
        for (int dy = 0; dy <= 1; dy++)
            for (int dx = 0; dx <= 1; dx++) {
                int32_t q[3] = {lo3[0] + dx, lo3[1] + dy, lo3[2] + dz};
                for (int32_t j = cache_hash_first(g, q); j >= 0; j = g->next[j]) {
                    const int32_t *qc = &x->cellc[3 * (size_t)j];
                    if (qc[0] != q[0] || qc[1] != q[1] || qc[2] != q[2])
                        continue;
                    const lux_cache *cj = &caches[j];
                    if (key != UINT32_MAX && x->cs->part[j] != key)
                        continue;
                    /* cheap rejections first: dist >= |x - c| and the normal term;
                     * interp_weight is the reference for what passes */
                    float ex = hx[0] - cj->p[0], ey = hx[1] - cj->p[1], ez = hx[2] - cj->p[2];
                    float nd = cj->n[0] * hn[0] + cj->n[1] * hn[1] + cj->n[2] * hn[2];
                    if (!(nd > 0))
                        continue;
                    const uint8_t *rj = x->cs->reach ? x->cs->reach + (size_t)j * LUX_REACH_DIRS : NULL;
                    double w = !(ex * ex + ey * ey + ez * ez < cj->r * cj->r)
                                   ? 0.0
                                   : interp_weight_reach(cj, rj, key == UINT32_MAX ? 0 : x->cs->part[j],
                                                         key, hx, hn);
                    if (w > 0 && nw < 256) {
                        wi[nw] = (uint32_t)j;
                        wv[nw++] = w;
                        wsum += w;
                    } else if (w <= 0) { /* facing, out of reach: the fallback */
                        double dd = (double)ex * ex + (double)ey * ey + (double)ez * ez;
                        if (dd < near_d) {
                            near_d = dd;
                            near = j;
                        }
                    }
                }
            }
    *nw_out = nw;
    if (near >= 0 && (*near_out < 0 || key != UINT32_MAX))
        *near_out = near;
    return wsum;
}

static void gather_work(void *vctx, int tid, uint32_t b, uint32_t e)
{
    tctx *x = vctx;
    const uint32_t nc = x->nc, nch = x->nch;
    const lux_cache *caches = x->cs->c;
    float *acc = x->acc[tid];
    uint32_t *touched = x->touched[tid];
    uint8_t *mark = x->mark[tid];
    uint64_t lost = 0;
    const double invn = 1.0 / x->rays;
    for (uint32_t i = b; i < e; i++) {
        const lux_cache *ci = &caches[i];
        double n[3] = {ci->n[0], ci->n[1], ci->n[2]}, t[3], bt[3];
        geom_basis(n, t, bt);
        float org[3];
        for (int k = 0; k < 3; k++)
            org[k] = ci->p[k] + x->eps * ci->n[k];
        bake_rng rng = rng_stream(x->seed, i);
        double off1 = rng_uniform(&rng), off2 = rng_uniform(&rng);
        uint32_t ntouched = 0;
        for (int r = 0; r < x->rays; r++) {
            /* a randomly shifted Fibonacci lattice: stratified and deterministic */
            double u1 = (r + 0.5) * invn + off1, u2 = r * 0.6180339887498949 + off2;
            u1 -= floor(u1);
            u2 -= floor(u2);
            float dir[3];
            geom_cosine_dir(n, t, bt, u1, u2, dir);
            float th;
            uint32_t tri;
            if (!rt_intersect(x->rt, org, dir, INFINITY, &th, &tri))
                continue;
            const float *rho = x->m->surfaces[x->m->tri_surface[tri]].rho;
            if (rho[0] <= 0 && rho[1] <= 0 && rho[2] <= 0)
                continue; /* a black surface reflects nothing */
            float hx[3], hn[3];
            const float *tn = &x->tri_n[3 * (size_t)tri];
            float side = tn[0] * dir[0] + tn[1] * dir[1] + tn[2] * dir[2] > 0 ? -1.0f : 1.0f;
            for (int k = 0; k < 3; k++) {
                hx[k] = org[k] + th * dir[k];
                hn[k] = side * tn[k];
            }
            /* the caches around the hit, with their interpolation weights: those of the
             * hit part on the side the ray meets (interp_weight_on), else any */
            enum { MAXW = 256 };
            uint32_t wi[MAXW];
            double wv[MAXW];
            int nw = 0;
            int32_t near = -1;
            double wsum = around_hit(x, hx, hn, x->m->tri_part[tri], wi, wv, &nw, &near);
            if (!(wsum > 0))
                wsum = around_hit(x, hx, hn, UINT32_MAX, wi, wv, &nw, &near);
            if (!(wsum > 0)) {
                if (near < 0) {
                    lost++;
                    continue;
                }
                wi[0] = (uint32_t)near; /* outside every kernel: the nearest facing cache */
                wv[0] = 1;
                wsum = 1;
                nw = 1;
            }
            for (int q = 0; q < nw; q++) {
                uint32_t c = wi[q];
                if (!mark[c]) {
                    mark[c] = 1;
                    touched[ntouched++] = c;
                }
                double f = wv[q] / wsum * invn;
                for (uint32_t ch = 0; ch < nch; ch++)
                    acc[(size_t)c * nch + ch] += (float)(f * rho[ch]);
            }
        }
        uint32_t *rc = malloc((size_t)(ntouched ? ntouched : 1) * sizeof *rc);
        float *rv = malloc((size_t)(ntouched ? ntouched : 1) * nch * sizeof *rv);
        if (rc == NULL || rv == NULL) {
            free(rc);
            free(rv);
            atomic_store(&x->oom, 1);
            ntouched = 0;
        }
        for (uint32_t q = 0; q < ntouched; q++) {
            uint32_t c = touched[q];
            rc[q] = c;
            for (uint32_t ch = 0; ch < nch; ch++)
                rv[(size_t)q * nch + ch] = acc[(size_t)c * nch + ch];
        }
        for (uint32_t q = 0; q < ntouched; q++) { /* leave the scratch clean */
            uint32_t c = touched[q];
            mark[c] = 0;
            for (uint32_t ch = 0; ch < nch; ch++)
                acc[(size_t)c * nch + ch] = 0;
        }
        x->row_c[i] = rc;
        x->row_v[i] = rv;
        x->row_n[i] = ntouched;
    }
    (void)nc;
    atomic_fetch_add(&x->gather_rays, (unsigned long long)(e - b) * (unsigned)x->rays);
    atomic_fetch_add(&x->lost, lost);
}

typedef float v8f __attribute__((vector_size(32), aligned(4)));

/* out[0..8 n8) = sum_q t[q] src_q[0..8 n8): one row of T times the current bounce. Built
 * for AVX2 and for the baseline, picked at load time. */
__attribute__((target_clones("avx2", "default")))
static void row_gather(float *out, const float *base, const uint32_t *rc, const float *rv,
                       uint32_t nent, uint32_t nch, uint32_t ch, size_t stride, uint32_t n8)
{
    v8f *o = (v8f *)out;
    for (uint32_t k = 0; k < n8; k++)
        o[k] = (v8f){0, 0, 0, 0, 0, 0, 0, 0};
    for (uint32_t q = 0; q < nent; q++) {
        const float tv = rv[(size_t)q * nch + ch];
        const v8f *src = (const v8f *)(base + rc[q] * stride);
        for (uint32_t k = 0; k < n8; k++)
            o[k] += tv * src[k];
    }
}

static void bounce_work(void *vctx, int tid, uint32_t b, uint32_t e)
{
    (void)tid;
    tctx *x = vctx;
    const uint32_t nc = x->nc, nlp = x->nlp, nch = x->nch;
    for (uint32_t i = b; i < e; i++)
        for (uint32_t ch = 0; ch < nch; ch++)
            row_gather(&x->nxt[((size_t)ch * nc + i) * nlp], &x->cur[(size_t)ch * nc * nlp],
                       x->row_c[i], x->row_v[i], x->row_n[i], nch, ch, nlp, nlp / 8);
}

/* Can anything occlude a luminaire point from a cache? Not when the model is a convex
 * shell and every luminaire point lies on the inner side of every triangle plane. */
static int needs_visibility(const bake_mesh *m, const lum_model *lm, uint32_t nlum, double eps)
{
    if ((double)m->ntris * m->nverts > 5e7)
        return 1; /* too big to check cheaply: trace */
    for (uint32_t t = 0; t < m->ntris; t++) {
        const float *a = &m->verts[3 * (size_t)m->tris[3 * (size_t)t]];
        const float *b = &m->verts[3 * (size_t)m->tris[3 * (size_t)t + 1]];
        const float *c = &m->verts[3 * (size_t)m->tris[3 * (size_t)t + 2]];
        double n[3];
        if (!(geom_tri_normal(a, b, c, n) > 0))
            continue;
        double lo = 0, hi = 0;
        for (uint32_t v = 0; v < m->nverts; v++) {
            const float *p = &m->verts[3 * (size_t)v];
            double dd = ((p[0] - a[0]) * n[0] + (p[1] - a[1]) * n[1] + (p[2] - a[2]) * n[2]);
            lo = fmin(lo, dd);
            hi = fmax(hi, dd);
        }
        if (lo < -eps && hi > eps)
            return 1; /* not convex */
        double side = hi > eps ? 1.0 : lo < -eps ? -1.0 : 0.0;
        if (side == 0.0)
            continue; /* everything lies in this plane: it cannot come between */
        for (uint32_t j = 0; j < nlum; j++) {
            const lum_model *l = &lm[j];
            int np = l->type == LUX_LUM_AREA ? 4 : 1;
            for (int q = 0; q < np; q++) {
                double p[3];
                double sw = (q & 1) ? 0.5 : -0.5, sh = (q & 2) ? 0.5 : -0.5;
                for (int k = 0; k < 3; k++)
                    p[k] = l->pos[k] + (np == 4 ? sw * l->width * l->c0[k] +
                                                      sh * l->height * l->c90[k]
                                                : 0.0);
                double dd = ((p[0] - a[0]) * n[0] + (p[1] - a[1]) * n[1] + (p[2] - a[2]) * n[2]);
                if (side * dd < -eps)
                    return 1; /* a luminaire outside the shell */
            }
        }
    }
    return 0;
}

/* The bounce operator T by gathering, into x->row_n/row_c/row_v (free_rows frees them).
 * Returns 1 on success, 0 when out of memory. */
static int gather_T(tctx *x, int nt, const xfer_opts *o, xfer_stats *st)
{
    const bake_mesh *m = x->m;
    const cache_set *cs = x->cs;
    const uint32_t nc = x->nc, nch = x->nch;
    /* T by gathering */
    x->tri_n = malloc((size_t)m->ntris * 3 * sizeof *x->tri_n);
    x->row_n = calloc(nc, sizeof *x->row_n);
    x->row_c = calloc(nc, sizeof *x->row_c);
    x->row_v = calloc(nc, sizeof *x->row_v);
    x->acc = calloc((size_t)nt, sizeof *x->acc);
    x->touched = calloc((size_t)nt, sizeof *x->touched);
    x->mark = calloc((size_t)nt, sizeof *x->mark);
    float rmax = 0;
    for (uint32_t i = 0; i < nc; i++)
        rmax = fmaxf(rmax, cs->c[i].r);
    int ok = x->tri_n && x->row_n && x->row_c && x->row_v && x->acc && x->touched && x->mark &&
             cache_hash_init(&x->grid, 2 * rmax, nc) == LUX_OK;
    for (int t = 0; ok && t < nt; t++) {
        x->acc[t] = calloc((size_t)nc * nch, sizeof(float));
        x->touched[t] = malloc((size_t)nc * sizeof(uint32_t));
        x->mark[t] = calloc(nc, 1);
        ok = x->acc[t] && x->touched[t] && x->mark[t];
    }
    if (ok) {
        for (uint32_t t = 0; t < m->ntris; t++) {
            const float *a = &m->verts[3 * (size_t)m->tris[3 * (size_t)t]];
            const float *b = &m->verts[3 * (size_t)m->tris[3 * (size_t)t + 1]];
            const float *c = &m->verts[3 * (size_t)m->tris[3 * (size_t)t + 2]];
            double n[3];
            geom_tri_normal(a, b, c, n);
            for (int k = 0; k < 3; k++)
                x->tri_n[3 * (size_t)t + (size_t)k] = (float)n[k];
        }
        x->cellc = malloc((size_t)nc * 3 * sizeof *x->cellc);
        ok = x->cellc != NULL;
        for (uint32_t i = 0; ok && i < nc; i++) {
            cache_hash_insert(&x->grid, i, cs->c[i].p);
            cache_hash_cell(&x->grid, cs->c[i].p, &x->cellc[3 * (size_t)i]);
        }
        double t0 = now_s(), c0 = cpu_s();
        if (ok)
            par_for(nt, nc, 8, gather_work, x, o, "gather");
        st->gather_s = now_s() - t0;
        st->gather_cpu = cpu_s() - c0;
        st->gather_rays = atomic_load(&x->gather_rays);
        st->lost_hits = atomic_load(&x->lost);
        ok = ok && !atomic_load(&x->oom);
    }
    free(x->cellc);
    for (int t = 0; x->acc && t < nt; t++) {
        free(x->acc[t]);
        free(x->touched[t]);
        free(x->mark[t]);
    }
    free(x->acc);
    free(x->touched);
    free(x->mark);
    free(x->tri_n);
    cache_hash_free(&x->grid);
    return ok;
}

static void free_rows(tctx *x)
{
    if (x->row_c)
        for (uint32_t i = 0; i < x->nc; i++) {
            free(x->row_c[i]);
            free(x->row_v[i]);
        }
    free(x->row_c);
    free(x->row_v);
    free(x->row_n);
}

static void cat_reason(lux_bake_info *info, const char *s)
{
    size_t n = strlen(info->reasons);
    if (n > 0 && n + 2 < sizeof info->reasons) {
        info->reasons[n++] = ';';
        info->reasons[n++] = ' ';
        info->reasons[n] = '\0';
    }
    size_t k = strlen(s);
    if (n + k >= sizeof info->reasons)
        k = sizeof info->reasons - 1 - n;
    memcpy(info->reasons + n, s, k);
    info->reasons[n + k] = '\0';
}

/* Warn about luminaires whose light reaches no cache; frees the direct sums. */
static void warn_unlit(tctx *x, int nt, const xfer_opts *o)
{
    const uint32_t nlum = x->nlum;
    for (uint32_t j = 0; j < nlum; j++) {
        double all = 0, seen = 0;
        for (int t = 0; t < nt; t++) {
            all += x->unocc[(size_t)t * nlum + j];
            seen += x->seen[(size_t)t * nlum + j];
        }
        if (!(all > 0))
            bake_warn(o->log, "luminaire %s: its light reaches no cache (aimed away from "
                              "every surface?)", x->desc[j].name);
        else if (!(seen > 0))
            bake_warn(o->log, "luminaire %s: its light is blocked at every cache",
                      x->desc[j].name);
    }
    free(x->unocc);
    free(x->seen);
    x->unocc = x->seen = NULL;
}

/* The bounces line of info->reasons (and the cap's warning). */
static void bounce_reason(lux_bake_info *info, const xfer_opts *o, int bounces, double last,
                          int capped, double qmax)
{
    char why[192];
    if (capped) {
        bake_warn(o->log, "bounces: the cap of %d was reached with the last bounce still "
                          "adding %.2g %% of the total; the rest of the series is "
                          "extrapolated (ratio per bounce up to %.4f)",
                  BOUNCE_CAP, 100 * last, qmax);
        snprintf(why, sizeof why, "%d bounces: auto, stopped at the cap (last added %.2g %%), "
                 "tail extrapolated with ratio %.4f", bounces, 100 * last, qmax);
    } else if (o->bounces < 0) {
        snprintf(why, sizeof why, "%d bounces: auto, the last added %.2g %% < 0.1 %%",
                 bounces, 100 * last);
    } else {
        snprintf(why, sizeof why, "%d bounces: as requested (the last added %.2g %%)",
                 bounces, 100 * last);
    }
    cat_reason(info, why);
}

/* ---- the low-rank form (issue 17, lowrank.h) ---- */

/* T^T in the row form of T (tr_n, tr_c, tr_v): row c lists (i, T_ic per channel). */
static int build_transpose(tctx *x)
{
    const uint32_t nc = x->nc, nch = x->nch;
    size_t nnz = 0;
    x->tr_n = calloc(nc, sizeof *x->tr_n);
    x->tr_c = malloc(nc * sizeof *x->tr_c);
    x->tr_v = malloc(nc * sizeof *x->tr_v);
    size_t *off = calloc((size_t)nc + 1, sizeof *off);
    if (!x->tr_n || !x->tr_c || !x->tr_v || !off) {
        free(off);
        return 0;
    }
    for (uint32_t i = 0; i < nc; i++)
        for (uint32_t q = 0; q < x->row_n[i]; q++)
            off[x->row_c[i][q] + 1]++;
    for (uint32_t c = 0; c < nc; c++)
        off[c + 1] += off[c];
    nnz = off[nc];
    x->tr_cblk = malloc((nnz + 1) * sizeof *x->tr_cblk);
    x->tr_vblk = malloc((nnz * nch + 1) * sizeof *x->tr_vblk);
    if (!x->tr_cblk || !x->tr_vblk) {
        free(off);
        return 0;
    }
    for (uint32_t c = 0; c < nc; c++) {
        x->tr_c[c] = x->tr_cblk + off[c];
        x->tr_v[c] = x->tr_vblk + off[c] * nch;
    }
    for (uint32_t i = 0; i < nc; i++)
        for (uint32_t q = 0; q < x->row_n[i]; q++) {
            const uint32_t c = x->row_c[i][q], t = x->tr_n[c]++;
            x->tr_c[c][t] = i;
            for (uint32_t ch = 0; ch < nch; ch++)
                x->tr_v[c][(size_t)t * nch + ch] = x->row_v[i][(size_t)q * nch + ch];
        }
    free(off);
    return 1;
}

static void free_transpose(tctx *x)
{
    free(x->tr_n);
    free(x->tr_c);
    free(x->tr_v);
    free(x->tr_cblk);
    free(x->tr_vblk);
    x->tr_n = NULL;
    x->tr_c = NULL;
    x->tr_v = NULL;
    x->tr_cblk = NULL;
    x->tr_vblk = NULL;
}

/* ---- the bounce in a spatial order ----
 * The caches are numbered in the order placement accepted them, which is random in space,
 * so a row of T reads rows of the block (stride floats each) from all over it. In the
 * order of a Morton curve through the caches' positions the rows a row of T reads lie near
 * each other and near those of the rows before it. lr_apply copies the block into that
 * order, bounces it there and copies it back: each entry is the same sum of the same terms
 * in the same order, so the result is bit for bit the one in the caches' own order. */

typedef struct sp_key {
    uint32_t code, cache;
} sp_key;

static int sp_cmp(const void *a, const void *b)
{
    const sp_key *p = a, *q = b;
    if (p->code != q->code)
        return p->code < q->code ? -1 : 1;
    return p->cache < q->cache ? -1 : p->cache > q->cache;
}

static uint32_t spread10(uint32_t v) /* bits 0..9 of v to every third bit */
{
    v &= 0x3ffu;
    v = (v | (v << 16)) & 0x030000ffu;
    v = (v | (v << 8)) & 0x0300f00fu;
    v = (v | (v << 4)) & 0x030c30c3u;
    v = (v | (v << 2)) & 0x09249249u;
    return v;
}

static void free_spatial(tctx *x)
{
    for (int t = 0; t < 2; t++) {
        free(x->sp_n[t]);
        free(x->sp_c[t]);
        free(x->sp_v[t]);
        free(x->sp_cblk[t]);
        x->sp_n[t] = x->sp_cblk[t] = NULL;
        x->sp_c[t] = NULL;
        x->sp_v[t] = NULL;
    }
    free(x->sp_perm);
    free(x->sp_in);
    free(x->sp_out);
    x->sp_perm = NULL;
    x->sp_in = x->sp_out = NULL;
    x->sp_cap = 0;
}

/* sp_* from the rows of T and T^T; on failure (memory) none, and lr_apply bounces in the
 * caches' own order. */
static void build_spatial(tctx *x)
{
    const uint32_t nc = x->nc;
    const lux_cache *c = x->cs->c;
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t i = 0; i < nc; i++)
        for (int k = 0; k < 3; k++) {
            lo[k] = fminf(lo[k], c[i].p[k]);
            hi[k] = fmaxf(hi[k], c[i].p[k]);
        }
    sp_key *key = malloc((size_t)nc * sizeof *key);
    uint32_t *inv = malloc((size_t)nc * sizeof *inv);
    x->sp_perm = malloc((size_t)nc * sizeof *x->sp_perm);
    int ok = key && inv && x->sp_perm;
    for (uint32_t i = 0; ok && i < nc; i++) {
        uint32_t q[3];
        for (int k = 0; k < 3; k++) {
            const float ext = hi[k] - lo[k];
            const double f = ext > 0 ? (double)(c[i].p[k] - lo[k]) / ext : 0.0;
            q[k] = (uint32_t)fmin(1023.0, fmax(0.0, f * 1024.0));
        }
        key[i].code = spread10(q[0]) | spread10(q[1]) << 1 | spread10(q[2]) << 2;
        key[i].cache = i;
    }
    if (ok) {
        qsort(key, nc, sizeof *key, sp_cmp);
        for (uint32_t p = 0; p < nc; p++) {
            x->sp_perm[p] = key[p].cache;
            inv[key[p].cache] = p;
        }
    }
    for (int t = 0; ok && t < 2; t++) {
        const uint32_t *rn = t ? x->tr_n : x->row_n;
        uint32_t *const *rc = t ? x->tr_c : x->row_c;
        float *const *rv = t ? x->tr_v : x->row_v;
        size_t nnz = 0;
        for (uint32_t i = 0; i < nc; i++)
            nnz += rn[i];
        x->sp_n[t] = malloc((size_t)nc * sizeof *x->sp_n[t]);
        x->sp_c[t] = malloc((size_t)nc * sizeof *x->sp_c[t]);
        x->sp_v[t] = malloc((size_t)nc * sizeof *x->sp_v[t]);
        x->sp_cblk[t] = malloc((nnz + 1) * sizeof *x->sp_cblk[t]);
        ok = x->sp_n[t] && x->sp_c[t] && x->sp_v[t] && x->sp_cblk[t];
        size_t at = 0;
        for (uint32_t p = 0; ok && p < nc; p++) {
            const uint32_t i = x->sp_perm[p];
            x->sp_n[t][p] = rn[i];
            x->sp_v[t][p] = rv[i];
            x->sp_c[t][p] = x->sp_cblk[t] + at;
            for (uint32_t e = 0; e < rn[i]; e++)
                x->sp_cblk[t][at++] = inv[rc[i][e]];
        }
    }
    free(key);
    free(inv);
    if (!ok)
        free_spatial(x);
}

static void copy_rows(void *vctx, int tid, uint32_t b, uint32_t e)
{
    (void)tid;
    tctx *x = vctx;
    const size_t nc = x->nc, st = x->nlp;
    for (uint32_t r = b; r < e; r++) { /* r = ch * nc + position */
        const size_t ch = r / nc, p = r % nc, i = ch * nc + x->sp_perm[p];
        const size_t from = x->sp_dir ? i : r, to = x->sp_dir ? r : i;
        memcpy(&x->sp_dst[to * st], &x->sp_src[from * st], st * sizeof *x->sp_dst);
    }
}

/* lr_ops.apply: out = T in or T^T in, m x stride blocks, by the threads of the bounces (in
 * the spatial order when there is one). */
static void lr_apply(void *ctx, const float *in, float *out, uint32_t stride, int transpose)
{
    tctx *x = ctx;
    const uint32_t save = x->nlp, *rn = x->row_n;
    uint32_t **rc = x->row_c;
    float **rv = x->row_v;
    const size_t m = (size_t)x->nch * x->nc;
    xfer_opts quiet;
    memset(&quiet, 0, sizeof quiet);
    if (x->sp_perm != NULL && stride > x->sp_cap) {
        free(x->sp_in);
        free(x->sp_out);
        x->sp_in = malloc(m * stride * sizeof *x->sp_in);
        x->sp_out = malloc(m * stride * sizeof *x->sp_out);
        x->sp_cap = stride;
        if (x->sp_in == NULL || x->sp_out == NULL)
            free_spatial(x);
    }
    const int sp = x->sp_perm != NULL;
    x->nlp = stride;
    if (sp) {
        x->row_n = x->sp_n[transpose ? 1 : 0];
        x->row_c = x->sp_c[transpose ? 1 : 0];
        x->row_v = x->sp_v[transpose ? 1 : 0];
        x->sp_src = in;
        x->sp_dst = x->sp_in;
        x->sp_dir = 1;
        par_for(x->nt, (uint32_t)m, 256, copy_rows, x, &quiet, "bounces");
    } else if (transpose) {
        x->row_n = x->tr_n;
        x->row_c = x->tr_c;
        x->row_v = x->tr_v;
    }
    x->cur = sp ? x->sp_in : in;
    x->nxt = sp ? x->sp_out : out;
    par_for(x->nt, x->nc, 32, bounce_work, x, &quiet, "bounces");
    if (sp) {
        x->sp_src = x->sp_out;
        x->sp_dst = out;
        x->sp_dir = 0;
        par_for(x->nt, (uint32_t)m, 256, copy_rows, x, &quiet, "bounces");
    }
    x->nlp = save;
    x->row_n = (uint32_t *)rn;
    x->row_c = rc;
    x->row_v = rv;
}

/* lr_ops.par: the pool of the bounces, no progress. */
static void lr_par(void *ctx, uint32_t n, void (*fn)(void *arg, int tid, uint32_t b, uint32_t e),
                   void *arg)
{
    tctx *x = ctx;
    xfer_opts quiet;
    memset(&quiet, 0, sizeof quiet);
    uint32_t chunk = n / (16u * (uint32_t)x->nt);
    par_for(x->nt, n, chunk < 1 ? 1 : chunk > 256 ? 256 : chunk, fn, arg, &quiet, "rank");
}

/* The direct part as sparse single-channel columns: S0 entries of [i][j] layout, those
 * below 1e-9 of their column's peak dropped (float noise, as the dense path drops). */
static lux_status sparse_direct(tctx *x, const float *S0, xfer_lowrank *lr)
{
    const uint32_t nc = x->nc, nlum = x->nlum, nlp = x->nlp;
    float *mx = calloc(nlum, sizeof *mx);
    lr->sd_ptr = malloc(((size_t)nlum + 1) * sizeof *lr->sd_ptr);
    if (!mx || !lr->sd_ptr) {
        free(mx);
        return LUX_ENOMEM;
    }
    for (uint32_t i = 0; i < nc; i++)
        for (uint32_t j = 0; j < nlum; j++)
            mx[j] = fmaxf(mx[j], S0[(size_t)i * nlp + j]);
    size_t nnz = 0;
    for (uint32_t i = 0; i < nc; i++)
        for (uint32_t j = 0; j < nlum; j++) {
            float v = S0[(size_t)i * nlp + j];
            nnz += v > 0 && !(v < 1e-9f * mx[j]);
        }
    if (nnz >= UINT32_MAX) {
        free(mx);
        return LUX_ERANGE;
    }
    lr->sd_idx = malloc((nnz + 1) * sizeof *lr->sd_idx);
    lr->sd_val = malloc((nnz + 1) * sizeof *lr->sd_val);
    if (!lr->sd_idx || !lr->sd_val) {
        free(mx);
        return LUX_ENOMEM;
    }
    uint32_t e = 0;
    for (uint32_t j = 0; j < nlum; j++) {
        lr->sd_ptr[j] = e;
        for (uint32_t i = 0; i < nc; i++) {
            float v = S0[(size_t)i * nlp + j];
            if (v > 0 && !(v < 1e-9f * mx[j])) {
                lr->sd_idx[e] = i;
                lr->sd_val[e++] = v;
            }
        }
    }
    lr->sd_ptr[nlum] = e;
    free(mx);
    return LUX_OK;
}

static void lowrank_free(xfer_lowrank *lr)
{
    free(lr->sd_ptr);
    free(lr->sd_idx);
    free(lr->sd_val);
    free(lr->r.U);
    free(lr->r.C);
    lr->sd_ptr = lr->sd_idx = NULL;
    lr->sd_val = lr->r.U = lr->r.C = NULL;
}

/* transfer_bake for the low-rank form: S0 single-channel and sparse, T gathered as for the
 * dense form, the bounced part by lowrank_bounced. */
static lux_status transfer_lowrank(tctx *x, int black, const xfer_opts *o,
                                   lux_bake_info *info, xfer_stats *st, lux_diag *d)
{
    const uint32_t nc = x->nc, nlum = x->nlum, nch = x->nch;
    const int nt = x->nt;
    xfer_lowrank *lr = o->lowrank;
    memset(&lr->r, 0, sizeof lr->r);
    lr->sd_ptr = lr->sd_idx = NULL;
    lr->sd_val = NULL;
    x->scalar = 1;
    float *S0 = calloc((size_t)nc * x->nlp, sizeof *S0);
    x->unocc = calloc((size_t)nt * nlum, sizeof *x->unocc);
    x->seen = calloc((size_t)nt * nlum, sizeof *x->seen);
    if (S0 == NULL || x->unocc == NULL || x->seen == NULL) {
        free(S0); free(x->unocc); free(x->seen);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory for S");
    }
    x->S0 = S0;
    double t0 = now_s(), c0 = cpu_s();
    par_for(nt, nc, 16, direct_work, x, o, "direct");
    st->direct_s = now_s() - t0;
    st->direct_cpu = cpu_s() - c0;
    st->occlusion_rays = atomic_load(&x->occl_rays);
    warn_unlit(x, nt, o);
    lux_status s = sparse_direct(x, S0, lr);
    free(S0);
    x->S0 = NULL;
    if (s != LUX_OK) {
        lowrank_free(lr);
        return lux_diag_set(d, s, 0, NULL, "out of memory for the direct part");
    }
    lr_ops ops;
    memset(&ops, 0, sizeof ops);
    for (uint32_t j = 0; j < nlum; j++)
        for (uint32_t e = lr->sd_ptr[j]; e < lr->sd_ptr[j + 1]; e++)
            for (uint32_t ch = 0; ch < nch; ch++)
                ops.total[ch] += (double)x->cs->area[lr->sd_idx[e]] * lr->sd_val[e] *
                                 (nch == 1 ? 1.0 : (double)x->desc[j].color[ch]);
    info->bounces = 0;
    info->last_bounce_energy = 0;
    if (black || o->bounces == 0) {
        cat_reason(info, black ? "0 bounces: every surface is black" : "0 bounces: as requested");
        cat_reason(info, "S low-rank: no bounced part (rank 0)");
        return LUX_OK;
    }
    int ok = gather_T(x, nt, o, st) && build_transpose(x);
    if (ok)
        build_spatial(x);
    for (uint32_t i = 0; ok && i < nc; i++)
        st->t_nnz += x->row_n[i];
    ops.ctx = x;
    ops.apply = lr_apply;
    ops.nc = nc;
    ops.nch = nch;
    ops.nlum = nlum;
    ops.area = x->cs->area;
    ops.caches = x->cs->c;
    ops.threads = nt;
    ops.par = lr_par;
    ops.progress = o->progress;
    ops.progress_ctx = o->progress_ctx;
    ops.desc = x->desc;
    ops.seed = x->seed;
    ops.bounces = o->bounces;
    ops.target = lr->target > 0 ? lr->target : 0.05;
    t0 = now_s();
    c0 = cpu_s();
    s = ok ? lowrank_bounced(&ops, lr->sd_ptr, lr->sd_idx, lr->sd_val, &lr->r, d)
           : lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory for the transfer");
    st->bounce_s = now_s() - t0;
    st->bounce_cpu = cpu_s() - c0;
    free_rows(x);
    free_transpose(x);
    free_spatial(x);
    if (s != LUX_OK) {
        lowrank_free(lr);
        return s;
    }
    bounce_reason(info, o, lr->r.bounces, lr->r.last, lr->r.capped, lr->r.qmax);
    char why[192];
    snprintf(why, sizeof why, "S low-rank: rank %u, bounced part within %.2g %% (%.2g %% "
             "measured on %u of %u columns bounced explicitly; target %.2g %%)", lr->r.k,
             100.0 * lr->r.err, 100.0 * lr->r.measured, lr->r.checked, nlum,
             100.0 * ops.target);
    cat_reason(info, why);
    info->bounces = (uint32_t)lr->r.bounces;
    info->last_bounce_energy = (float)lr->r.last;
    return LUX_OK;
}

/* What the scene calls for: one channel when every material and luminaire is grey,
 * visibility rays unless the geometry cannot occlude; the reasons go to info. Returns 1
 * when every surface is black (no bounce to gather). */
static int scene_needs(tctx *x, double diag, lux_bake_info *info, xfer_stats *st)
{
    const bake_mesh *m = x->m;
    int grey = 1, black = 1;
    for (uint32_t s = 0; s < m->nsurfaces; s++) {
        const float *r = m->surfaces[s].rho;
        if (r[0] != r[1] || r[1] != r[2])
            grey = 0;
        if (r[0] > 0 || r[1] > 0 || r[2] > 0)
            black = 0;
    }
    int grey_lum = 1;
    for (uint32_t j = 0; j < x->nlum; j++) {
        const float *c = x->desc[j].color;
        if (c[0] != c[1] || c[1] != c[2])
            grey_lum = 0;
    }
    x->nch = grey && grey_lum ? 1 : 3;
    cat_reason(info, x->nch == 1 ? "1 channel: all materials and luminaires grey"
                     : !grey ? "3 channels: coloured materials"
                             : "3 channels: coloured luminaires");
    x->vis = needs_visibility(m, x->lm, x->nlum, 1e-6 * diag + 1e-7);
    cat_reason(info, x->vis ? "visibility traced: geometry can occlude"
                            : "no visibility rays: convex shell with every luminaire inside");
    st->visibility = x->vis;
    return black;
}

/* One bounce nxt added to Sacc and to total[] (area-weighted, per channel); ecol gets the
 * bounce's energy per (channel, luminaire), eprev the one before. *last: the largest
 * share of its channel's total the bounce added. Returns 1 when that is below AUTO_STOP
 * in every channel. */
static int add_bounce(const tctx *x, const float *nxt, float *Sacc, double total[3],
                      double *ecol, double *eprev, double *last)
{
    const uint32_t nc = x->nc, nch = x->nch, nlum = x->nlum, nlp = x->nlp;
    const float *area = x->cs->area;
    double add[3] = {0, 0, 0};
    memcpy(eprev, ecol, (size_t)nch * nlum * sizeof *ecol);
    memset(ecol, 0, (size_t)nch * nlum * sizeof *ecol);
    for (uint32_t ch = 0; ch < nch; ch++)
        for (uint32_t i = 0; i < nc; i++) {
            const float *row = &nxt[((size_t)ch * nc + i) * nlp];
            float *acc = &Sacc[((size_t)ch * nc + i) * nlp];
            double s = 0;
            for (uint32_t j = 0; j < nlum; j++) {
                s += row[j];
                acc[j] += row[j];
                ecol[(size_t)ch * nlum + j] += (double)area[i] * row[j];
            }
            add[ch] += (double)area[i] * s;
        }
    int small = 1;
    *last = 0;
    for (uint32_t ch = 0; ch < nch; ch++) {
        total[ch] += add[ch];
        double f = total[ch] > 0 ? add[ch] / total[ch] : 0;
        *last = fmax(*last, f);
        if (f >= AUTO_STOP)
            small = 0;
    }
    return small;
}

/* At the cap (very bright closed rooms: rho 0.99 needs ~230 bounces) the series is a
 * power iteration that has settled: each further bounce is the last one (cur) scaled by
 * q = e_K / e_(K-1), so the rest of the series is that bounce times q / (1 - q), added to
 * Sacc. Returns the largest q. */
static double add_tail(const tctx *x, const float *cur, float *Sacc, const double *ecol,
                       const double *eprev)
{
    const uint32_t nc = x->nc, nch = x->nch, nlum = x->nlum, nlp = x->nlp;
    double qmax = 0;
    for (uint32_t ch = 0; ch < nch; ch++)
        for (uint32_t j = 0; j < nlum; j++) {
            double e1 = ecol[(size_t)ch * nlum + j], e0 = eprev[(size_t)ch * nlum + j];
            if (!(e0 > 0) || !(e1 > 0) || !(e1 < e0))
                continue;
            double q = e1 / e0, f = q / (1 - q);
            qmax = fmax(qmax, q);
            for (uint32_t i = 0; i < nc; i++) {
                size_t at = ((size_t)ch * nc + i) * nlp + j;
                Sacc[at] += (float)(f * cur[at]);
            }
        }
    return qmax;
}

/* The Neumann series in [ch][i][j] layout: T gathered, then bounces of S0 added to Sacc
 * (which starts as S0; total[] its area-weighted energy) until o->bounces or, for auto,
 * until a bounce adds under AUTO_STOP, with the tail estimated at the cap. */
static lux_status neumann_series(tctx *x, const xfer_opts *o, const float *S0, float *Sacc,
                                 double total[3], int *bounces, double *last,
                                 lux_bake_info *info, xfer_stats *st, lux_diag *d)
{
    const int nt = x->nt;
    const uint32_t nc = x->nc, nch = x->nch, nlum = x->nlum;
    const size_t mS = (size_t)nch * nc * x->nlp;
    int ok = gather_T(x, nt, o, st);
    float *cur = ok ? malloc(mS * sizeof *cur) : NULL;
    float *nxt = ok ? malloc(mS * sizeof *nxt) : NULL;
    if (!ok || cur == NULL || nxt == NULL) {
        free(cur); free(nxt); free_rows(x);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory for the transfer");
    }
    for (uint32_t i = 0; i < nc; i++)
        st->t_nnz += x->row_n[i];
    memcpy(cur, S0, mS * sizeof *cur);
    const int cap = o->bounces < 0 ? BOUNCE_CAP : o->bounces;
    /* area-weighted energy of the last two bounces per (channel, luminaire), for the
     * tail estimate when auto reaches the cap */
    double *ecol = calloc((size_t)2 * nch * nlum, sizeof *ecol);
    if (ecol == NULL) {
        free(cur); free(nxt); free_rows(x);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory for the transfer");
    }
    double *eprev = ecol + (size_t)nch * nlum;
    double t0 = now_s(), c0 = cpu_s();
    for (int k = 0; k < cap; k++) {
        x->cur = cur;
        x->nxt = nxt;
        xfer_opts quiet = *o;
        quiet.progress = NULL;
        par_for(nt, nc, 32, bounce_work, x, &quiet, "bounces");
        const int small = add_bounce(x, nxt, Sacc, total, ecol, eprev, last);
        (*bounces)++;
        float *tmp = cur;
        cur = nxt;
        nxt = tmp;
        if (o->progress) /* total 0: a count, the end is not known in advance */
            o->progress(o->progress_ctx, "bounce", (uint64_t)*bounces, 0);
        if (o->bounces < 0 && small)
            break;
    }
    const int capped = o->bounces < 0 && *last >= AUTO_STOP;
    const double qmax = capped ? add_tail(x, cur, Sacc, ecol, eprev) : 0;
    free(ecol);
    st->bounce_s = now_s() - t0;
    st->bounce_cpu = cpu_s() - c0;
    free(cur);
    free(nxt);
    free_rows(x);
    bounce_reason(info, o, *bounces, *last, capped, qmax);
    return LUX_OK;
}

/* Sacc (and S0 as the direct part when o->S_direct asks for it) to the venue layout:
 * column-major, row = ch * nc + i. Entries below 1e-9 of their column's peak are float
 * noise of the series (light leaking through a crack at 1e-12 lux); they are zeroed so no
 * cache's row consists only of values the .lpv cannot represent, which would make its
 * recorded error meaningless. */
static lux_status to_venue_layout(const tctx *x, const xfer_opts *o, const float *S0,
                                  const float *Sacc, float **S_out, lux_diag *d)
{
    const uint32_t nlum = x->nlum, nlp = x->nlp;
    const size_t m_rows = (size_t)x->nch * x->nc;
    float *S = malloc(m_rows * nlum * sizeof *S);
    float *Sd = o->S_direct ? malloc(m_rows * nlum * sizeof *Sd) : NULL;
    if (S == NULL || (o->S_direct && Sd == NULL)) {
        free(S); free(Sd);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory for S");
    }
    for (size_t r = 0; r < m_rows; r++)
        for (uint32_t j = 0; j < nlum; j++) {
            S[(size_t)j * m_rows + r] = Sacc[r * nlp + j];
            if (Sd)
                Sd[(size_t)j * m_rows + r] = S0[r * nlp + j];
        }
    for (uint32_t j = 0; j < nlum; j++) {
        float *col = &S[(size_t)j * m_rows], mx = 0;
        for (size_t r = 0; r < m_rows; r++)
            mx = fmaxf(mx, col[r]);
        for (size_t r = 0; r < m_rows; r++)
            if (col[r] < 1e-9f * mx) {
                col[r] = 0;
                if (Sd)
                    Sd[(size_t)j * m_rows + r] = 0;
            }
    }
    if (Sd)
        *o->S_direct = Sd;
    *S_out = S;
    return LUX_OK;
}

lux_status transfer_bake(const bake_mesh *m, const lux_rt *rt, const cache_set *cs,
                         const lum_model *lm, const lux_luminaire *desc, uint32_t nlum,
                         const xfer_opts *o, float **S_out, uint32_t *nch_out,
                         lux_bake_info *info, xfer_stats *st, lux_diag *d)
{
    memset(st, 0, sizeof *st);
    *S_out = NULL;
    if (cs->n == 0 || nlum == 0)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, cs->n ? "no luminaires" : "no caches");
    if (o->rays < 1 || o->threads < 1)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "rays and threads must be at least 1");
    const int nt = o->threads;
    tctx x;
    memset(&x, 0, sizeof x);
    x.m = m;
    x.rt = rt;
    x.cs = cs;
    x.lm = lm;
    x.desc = desc;
    x.nlum = nlum;
    x.nc = cs->n;
    x.rays = o->rays;
    x.seed = o->seed;
    x.area_samples = o->area_samples > 0 ? o->area_samples : 256;
    double diag = 0;
    for (int k = 0; k < 3; k++)
        diag += ((double)m->hi[k] - m->lo[k]) * ((double)m->hi[k] - m->lo[k]);
    diag = sqrt(diag);
    x.eps = (float)fmax(1e-5, 1e-4 * diag);
    info->reasons[0] = '\0';
    const int black = scene_needs(&x, diag, info, st);

    const uint32_t nc = x.nc, nch = x.nch;
    x.nlp = (nlum + 7) / 8 * 8;
    x.nt = nt;
    if (o->lowrank != NULL) {
        lux_status ls = transfer_lowrank(&x, black, o, info, st, d);
        info->channels = x.nch;
        info->rays = (uint32_t)o->rays;
        info->seed = o->seed;
        *nch_out = x.nch;
        return ls;
    }
    const uint32_t nlp = x.nlp;
    const size_t mS = (size_t)nch * nc * nlp; /* padded working layout */
    float *S0 = calloc(mS, sizeof *S0);
    x.unocc = calloc((size_t)nt * nlum, sizeof *x.unocc);
    x.seen = calloc((size_t)nt * nlum, sizeof *x.seen);
    if (S0 == NULL || x.unocc == NULL || x.seen == NULL) {
        free(S0); free(x.unocc); free(x.seen);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory for S");
    }
    x.S0 = S0;
    double t0 = now_s(), c0 = cpu_s();
    par_for(nt, nc, 16, direct_work, &x, o, "direct");
    st->direct_s = now_s() - t0;
    st->direct_cpu = cpu_s() - c0;
    st->occlusion_rays = atomic_load(&x.occl_rays);
    warn_unlit(&x, nt, o);

    float *Sacc = malloc(mS * sizeof *Sacc);
    if (Sacc == NULL) {
        free(S0);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory for S");
    }
    memcpy(Sacc, S0, mS * sizeof *Sacc);
    double total[3] = {0, 0, 0};
    for (uint32_t ch = 0; ch < nch; ch++)
        for (uint32_t i = 0; i < nc; i++)
            for (uint32_t j = 0; j < nlum; j++)
                total[ch] += (double)cs->area[i] * Sacc[((size_t)ch * nc + i) * nlp + j];
    int bounces = 0;
    double last = 0;
    lux_status rc = LUX_OK;
    if (black)
        cat_reason(info, "0 bounces: every surface is black");
    else if (o->bounces == 0)
        cat_reason(info, "0 bounces: as requested");
    else
        rc = neumann_series(&x, o, S0, Sacc, total, &bounces, &last, info, st, d);
    if (rc == LUX_OK)
        rc = to_venue_layout(&x, o, S0, Sacc, S_out, d);
    free(S0);
    free(Sacc);
    if (rc != LUX_OK)
        return rc;
    info->channels = nch;
    info->bounces = (uint32_t)bounces;
    info->last_bounce_energy = (float)last;
    info->rays = (uint32_t)o->rays;
    info->seed = o->seed;
    *nch_out = nch;
    return LUX_OK;
}
