/* Calculation-grid points and their rows of S: see grids.h.
 * Points sit at the centres of equal cells (so a grid's plain mean is the midpoint rule
 * for the area mean); threads split the points in fixed chunks and write disjoint rows,
 * so results do not depend on the thread count. */
#include "grids.h"

#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../core/interp.h"
#include "geom.h"
#include "rng.h"

#define GRID_STREAM 0x47524944u /* "GRID": gather streams apart from the caches' */

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void grids_free(grid_points *g)
{
    free(g->grids);
    free(g->pos);
    free(g->nrm);
    memset(g, 0, sizeof *g);
}

/* ---- layout ---------------------------------------------------------------------- */

typedef struct builder {
    grid_points *g;
    uint32_t cap;
    int oom;
} builder;

static int add_point(builder *b, const double p[3], const double n[3])
{
    if (b->g->n >= b->cap) {
        uint32_t nc = b->cap ? 2 * b->cap : 256;
        float *np = realloc(b->g->pos, (size_t)nc * 3 * sizeof *np);
        if (np != NULL)
            b->g->pos = np;
        float *nn = np ? realloc(b->g->nrm, (size_t)nc * 3 * sizeof *nn) : NULL;
        if (nn == NULL) {
            b->oom = 1;
            return -1;
        }
        b->g->nrm = nn;
        b->cap = nc;
    }
    for (int k = 0; k < 3; k++) {
        b->g->pos[3 * (size_t)b->g->n + (size_t)k] = (float)p[k];
        b->g->nrm[3 * (size_t)b->g->n + (size_t)k] = (float)n[k];
    }
    b->g->n++;
    return 0;
}

/* EN 12464-1 / CIE: grid spacing p = 0.2 * 5^log10(d) for a longest side d (m). */
static double default_spacing(double d)
{
    return d > 0 ? 0.2 * pow(5.0, log10(d)) : 1.0;
}

/* Cells of a side of length len at spacing s. */
static uint32_t cells(double len, double s)
{
    double n = ceil(len / s - 1e-9);
    return n < 1 ? 1u : n > 1e6 ? 1000000u : (uint32_t)n;
}

static void grid_plane(builder *b, const vcfg_grid *c, double floor, const unsigned ax[2],
                       unsigned up, double s)
{
    double lo0 = fmin(c->a[0], c->b[0]), lo1 = fmin(c->a[1], c->b[1]);
    double l0 = fabs(c->b[0] - c->a[0]), l1 = fabs(c->b[1] - c->a[1]);
    uint32_t n0 = cells(l0, s), n1 = cells(l1, s);
    double n[3] = {0, 0, 0}, p[3];
    n[up] = 1;
    p[up] = (c->absolute ? 0 : floor) + c->h0;
    for (uint32_t j = 0; j < n1; j++)
        for (uint32_t i = 0; i < n0; i++) {
            p[ax[0]] = lo0 + (i + 0.5) * l0 / n0;
            p[ax[1]] = lo1 + (j + 0.5) * l1 / n1;
            if (add_point(b, p, n) != 0)
                return;
        }
}

static lux_status grid_vertical(builder *b, const vcfg_grid *c, double floor,
                                const unsigned ax[2], unsigned up, double s, lux_diag *d)
{
    double dx = c->b[0] - c->a[0], dy = c->b[1] - c->a[1];
    double len = sqrt(dx * dx + dy * dy), h = c->h1 - c->h0;
    uint32_t nl = cells(len, s), nh = cells(h, s);
    double base = (c->absolute ? 0 : floor) + c->h0;
    /* normal rule: up x (P1 - P0), horizontal */
    double dir[3] = {0, 0, 0}, upv[3] = {0, 0, 0}, side[3];
    dir[ax[0]] = dx / len;
    dir[ax[1]] = dy / len;
    upv[up] = 1;
    cross3(upv, dir, side);
    for (uint32_t q = 0; q < nh; q++)
        for (uint32_t k = 0; k < nl; k++) {
            double p[3], n[3];
            p[ax[0]] = c->a[0] + (k + 0.5) / nl * dx;
            p[ax[1]] = c->a[1] + (k + 0.5) / nl * dy;
            p[up] = base + (q + 0.5) * h / nh;
            if (c->facing == 1) { /* turn horizontally towards the point */
                for (int a = 0; a < 3; a++)
                    n[a] = c->facing_pt[a] - p[a];
                n[up] = 0;
                if (!(unit3(n) > 1e-9))
                    return lux_diag_set(d, LUX_EINVAL, c->line, NULL,
                                        "grid %s: the facing point is straight above or "
                                        "below a grid point", c->name);
            } else {
                memcpy(n, side, sizeof n);
            }
            if (add_point(b, p, n) != 0)
                return LUX_ENOMEM;
        }
    return LUX_OK;
}

/* 2D point-in-triangle (inclusive of the edges). */
static int in_tri(const double p[2], const double a[2], const double b[2], const double c[2])
{
    double d1 = (p[0] - b[0]) * (a[1] - b[1]) - (a[0] - b[0]) * (p[1] - b[1]);
    double d2 = (p[0] - c[0]) * (b[1] - c[1]) - (b[0] - c[0]) * (p[1] - c[1]);
    double d3 = (p[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (p[1] - a[1]);
    int neg = d1 < 0 || d2 < 0 || d3 < 0, pos = d1 > 0 || d2 > 0 || d3 > 0;
    return !(neg && pos);
}

/* Points on the selected triangles, one lattice per plane: triangles in one plane share
 * a lattice of cell centres in its frame, so a wall of many triangles gets an even grid;
 * a plane too small for any cell centre gets the centroid of its largest triangle. */
static lux_status grid_surface(builder *b, const bake_mesh *m, const venue_cfg *cfg,
                               const uint8_t *sel, double s, double diag)
{
    uint8_t *done = calloc(m->ntris ? m->ntris : 1, 1);
    uint32_t *grp = malloc((m->ntris ? m->ntris : 1) * sizeof *grp);
    double (*uv)[6] = malloc((m->ntris ? m->ntris : 1) * sizeof *uv);
    if (done == NULL || grp == NULL || uv == NULL) {
        free(done); free(grp); free(uv);
        return LUX_ENOMEM;
    }
    for (uint32_t t0 = 0; t0 < m->ntris && !b->oom; t0++) {
        if (done[t0] || !sel[m->tri_surface[t0]])
            continue;
        const float *v0 = &m->verts[3 * (size_t)m->tris[3 * (size_t)t0]];
        double n[3];
        if (!(geom_tri_normal(v0, &m->verts[3 * (size_t)m->tris[3 * (size_t)t0 + 1]],
                              &m->verts[3 * (size_t)m->tris[3 * (size_t)t0 + 2]], n) > 0)) {
            done[t0] = 1;
            continue;
        }
        double off = n[0] * v0[0] + n[1] * v0[1] + n[2] * v0[2], tb[3], bb[3];
        geom_basis(n, tb, bb);
        uint32_t ng = 0, big = t0;
        double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY}, bigA = 0;
        for (uint32_t t = t0; t < m->ntris; t++) { /* the triangles of this plane */
            if (done[t] || !sel[m->tri_surface[t]])
                continue;
            const float *p[3];
            for (int k = 0; k < 3; k++)
                p[k] = &m->verts[3 * (size_t)m->tris[3 * (size_t)t + (size_t)k]];
            double tn[3];
            double A = geom_tri_normal(p[0], p[1], p[2], tn);
            double to = tn[0] * p[0][0] + tn[1] * p[0][1] + tn[2] * p[0][2];
            if (t != t0 && (dot3(tn, n) < 0.9999 || fabs(to - off) > 1e-5 * diag + 1e-6))
                continue;
            done[t] = 1;
            grp[ng++] = t;
            if (A > bigA) {
                bigA = A;
                big = t;
            }
            for (int k = 0; k < 3; k++) {
                double q[3] = {p[k][0], p[k][1], p[k][2]};
                double u = dot3(q, tb), w = dot3(q, bb);
                uv[t][2 * k] = u;
                uv[t][2 * k + 1] = w;
                lo[0] = fmin(lo[0], u); hi[0] = fmax(hi[0], u);
                lo[1] = fmin(lo[1], w); hi[1] = fmax(hi[1], w);
            }
        }
        uint32_t n0 = (uint32_t)floor((hi[0] - lo[0]) / s + 0.5),
                 n1 = (uint32_t)floor((hi[1] - lo[1]) / s + 0.5);
        /* centre the lattice on the plane's extent */
        double o0 = lo[0] + 0.5 * ((hi[0] - lo[0]) - (n0 ? n0 - 1 : 0) * s),
               o1 = lo[1] + 0.5 * ((hi[1] - lo[1]) - (n1 ? n1 - 1 : 0) * s);
        /* triangles are two-sided: the receivers face the side most luminaires are on */
        int vote = 0;
        for (int l = 0; l < cfg->nlums; l++) {
            const float *lp = cfg->lums[l].l.pos;
            double e = (lp[0] - v0[0]) * n[0] + (lp[1] - v0[1]) * n[1] + (lp[2] - v0[2]) * n[2];
            vote += e > 0 ? 1 : e < 0 ? -1 : 0;
        }
        double nout[3] = {n[0], n[1], n[2]};
        if (vote < 0)
            nout[0] = -n[0], nout[1] = -n[1], nout[2] = -n[2];
        uint32_t before = b->g->n;
        for (uint32_t j = 0; j < n1 && !b->oom; j++)
            for (uint32_t i = 0; i < n0 && !b->oom; i++) {
                double q[2] = {o0 + i * s, o1 + j * s};
                for (uint32_t k = 0; k < ng; k++) {
                    const double *u = uv[grp[k]];
                    if (!in_tri(q, u, u + 2, u + 4))
                        continue;
                    double p[3];
                    for (int a = 0; a < 3; a++)
                        p[a] = q[0] * tb[a] + q[1] * bb[a] + off * n[a];
                    add_point(b, p, nout);
                    break;
                }
                if (b->g->n > GRID_MAX_POINTS)
                    b->oom = 2;
            }
        if (b->g->n == before && !b->oom) { /* too small for a cell: its centroid */
            double p[3] = {0, 0, 0};
            for (int k = 0; k < 3; k++)
                for (int a = 0; a < 3; a++)
                    p[a] += m->verts[3 * (size_t)m->tris[3 * (size_t)big + (size_t)k] +
                                     (size_t)a] / 3.0;
            add_point(b, p, nout);
        }
    }
    free(done);
    free(grp);
    free(uv);
    return b->oom == 1 ? LUX_ENOMEM : LUX_OK;
}

/* Surfaces named in a comma-separated list (materials or groups) into sel; the longest
 * extent of their triangles into *extent. Returns the number of names that matched
 * nothing (and the first of them in bad). */
static int select_surfaces(const bake_mesh *m, const char *list, uint8_t *sel, double *extent,
                           char *bad, size_t cap)
{
    int missing = 0;
    const char *p = list;
    while (*p) {
        while (*p == ' ' || *p == ',')
            p++;
        size_t k = strcspn(p, ",");
        size_t e = k;
        while (e > 0 && p[e - 1] == ' ')
            e--;
        if (e == 0)
            break;
        char one[LUX_NAME_MAX];
        snprintf(one, sizeof one, "%.*s", (int)(e < 63 ? e : 63), p);
        int hit = 0;
        for (uint32_t s = 0; s < m->nsurfaces; s++)
            if (strcmp(m->surfaces[s].material, one) == 0 ||
                strcmp(m->surfaces[s].group, one) == 0)
                sel[s] = 1, hit = 1;
        if (!hit && missing++ == 0)
            snprintf(bad, cap, "%s", one);
        p += k;
    }
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t t = 0; t < m->ntris; t++)
        if (sel[m->tri_surface[t]])
            for (int k = 0; k < 3; k++)
                for (int a = 0; a < 3; a++) {
                    float v = m->verts[3 * (size_t)m->tris[3 * (size_t)t + (size_t)k] + (size_t)a];
                    lo[a] = fmin(lo[a], v);
                    hi[a] = fmax(hi[a], v);
                }
    *extent = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
    return missing;
}

lux_status grids_layout(const bake_mesh *m, const venue_cfg *cfg, grid_points *out,
                        lux_diag *d)
{
    memset(out, 0, sizeof *out);
    if (cfg->ngrids == 0)
        return LUX_OK;
    out->grids = calloc((size_t)cfg->ngrids, sizeof *out->grids);
    uint8_t *sel = calloc(m->nsurfaces ? m->nsurfaces : 1, 1);
    if (out->grids == NULL || sel == NULL) {
        free(sel);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory for the grids");
    }
    builder b = {out, 0, 0};
    unsigned ax[2];
    grid_plan_axes(cfg->up, ax);
    double diag = 0;
    for (int k = 0; k < 3; k++)
        diag += ((double)m->hi[k] - m->lo[k]) * ((double)m->hi[k] - m->lo[k]);
    diag = sqrt(diag);
    lux_status s = LUX_OK;
    for (int gi = 0; gi < cfg->ngrids && s == LUX_OK; gi++) {
        const vcfg_grid *c = &cfg->grids[gi];
        lux_grid *g = &out->grids[gi];
        snprintf(g->name, sizeof g->name, "%s", c->name);
        g->kind = (uint32_t)c->kind;
        g->first = out->n;
        double sp = c->spacing;
        if (c->kind == LUX_GRID_SURFACE) {
            char bad[LUX_NAME_MAX] = "";
            double ext = 0;
            memset(sel, 0, m->nsurfaces ? m->nsurfaces : 1);
            if (select_surfaces(m, c->surfaces, sel, &ext, bad, sizeof bad) > 0)
                s = lux_diag_set(d, LUX_EINVAL, c->line, NULL, "grid %s: surface %s is "
                                 "neither a material nor a group of the model", c->name, bad);
            if (s == LUX_OK) {
                g->spacing = (float)(sp > 0 ? sp : default_spacing(ext));
                s = grid_surface(&b, m, cfg, sel, g->spacing, diag);
            }
        } else if (c->kind == LUX_GRID_PLANE) {
            double ext = fmax(fabs(c->b[0] - c->a[0]), fabs(c->b[1] - c->a[1]));
            g->spacing = (float)(sp > 0 ? sp : default_spacing(ext));
            grid_plane(&b, c, m->lo[cfg->up], ax, cfg->up, g->spacing);
        } else {
            double dx = c->b[0] - c->a[0], dy = c->b[1] - c->a[1];
            double ext = fmax(sqrt(dx * dx + dy * dy), c->h1 - c->h0);
            g->spacing = (float)(sp > 0 ? sp : default_spacing(ext));
            s = grid_vertical(&b, c, m->lo[cfg->up], ax, cfg->up, g->spacing, d);
        }
        if (s == LUX_OK && b.oom == 1)
            s = LUX_ENOMEM;
        if (s == LUX_OK && (b.oom == 2 || out->n > GRID_MAX_POINTS))
            s = lux_diag_set(d, LUX_EINVAL, c->line, NULL, "grid %s: more than %u grid points "
                             "in the venue (raise spacing =)", c->name, GRID_MAX_POINTS);
        if (s == LUX_ENOMEM)
            lux_diag_set(d, s, 0, NULL, "out of memory for the grid points");
        g->npoints = out->n - g->first;
    }
    out->ngrids = (uint32_t)cfg->ngrids;
    free(sel);
    return s;
}

/* ---- rows of S for the points ------------------------------------------------------ */

typedef struct gctx {
    const bake_mesh *m;
    const lux_rt *rt;
    const lum_model *lm;
    const lux_luminaire *desc;
    const grid_points *gp;
    const float *tri_n;       /* (size 3*ntris) unit geometric normals */
    const interp_grid *ig;
    const float *S;           /* the caches' final light, venue layout */
    uint32_t nlum, nch, np, nc;
    int rays, area_samples;
    uint32_t seed;
    float eps;
    float *Gd, *Gb;
    atomic_uint next;
    atomic_ullong occl, gath, lost;
    atomic_int oom;
} gctx;

static void point_direct(gctx *x, uint32_t i, uint64_t *rays)
{
    const float *pf = &x->gp->pos[3 * (size_t)i], *nf = &x->gp->nrm[3 * (size_t)i];
    double p[3] = {pf[0], pf[1], pf[2]}, n[3] = {nf[0], nf[1], nf[2]};
    float org[3] = {pf[0] + x->eps * nf[0], pf[1] + x->eps * nf[1], pf[2] + x->eps * nf[2]};
    const size_t mg = (size_t)x->nch * x->np;
    for (uint32_t j = 0; j < x->nlum; j++) {
        int cnt = lum_sample_count(&x->lm[j], x->area_samples);
        double sum = 0;
        for (int k = 0; k < cnt; k++) {
            double from[3], lux = 0;
            lum_sample(&x->lm[j], k, cnt, p, n, from, &lux);
            if (!(lux > 0))
                continue;
            float to[3] = {(float)from[0], (float)from[1], (float)from[2]};
            (*rays)++;
            if (!rt_occluded(x->rt, org, to))
                sum += lux;
        }
        for (uint32_t c = 0; c < x->nch; c++)
            x->Gd[j * mg + (size_t)c * x->np + i] =
                (float)(sum * (x->nch == 1 ? 1.0 : (double)x->desc[j].color[c]));
    }
}

/* Per-thread scratch of the gather: a sparse row over the caches. */
typedef struct gscratch {
    float *acc;        /* (size nc*nch) weight of each cache, per channel */
    uint32_t *touched; /* (size nc) caches with a weight */
    uint8_t *mark;     /* (size nc) */
    uint32_t ntouched;
} gscratch;

enum { GRID_MAXW = 256 }; /* caches one hit may interpolate */

/* The row of the gather at point i: acc[c*nch + ch] = mean over rays of rho_hit[ch] *
 * w_norm(hit, c), the same operator as a row of the caches' T; then Gb = row * S. */
static void point_bounced(gctx *x, uint32_t i, gscratch *g, uint64_t *lost)
{
    const float *pf = &x->gp->pos[3 * (size_t)i], *nf = &x->gp->nrm[3 * (size_t)i];
    const uint32_t nch = x->nch;
    double n[3] = {nf[0], nf[1], nf[2]}, t[3], bt[3];
    geom_basis(n, t, bt);
    float org[3] = {pf[0] + x->eps * nf[0], pf[1] + x->eps * nf[1], pf[2] + x->eps * nf[2]};
    bake_rng rng = rng_stream(x->seed ^ GRID_STREAM, i);
    double off1 = rng_uniform(&rng), off2 = rng_uniform(&rng), invn = 1.0 / x->rays;
    g->ntouched = 0;
    for (int r = 0; r < x->rays; r++) {
        /* the caches' stratification: a randomly shifted Fibonacci lattice */
        double u1 = (r + 0.5) * invn + off1, u2 = r * 0.6180339887498949 + off2;
        u1 -= floor(u1);
        u2 -= floor(u2);
        float dir[3], th, hx[3], hn[3];
        uint32_t tri;
        geom_cosine_dir(n, t, bt, u1, u2, dir);
        if (!rt_intersect(x->rt, org, dir, INFINITY, &th, &tri))
            continue;
        const float *rho = x->m->surfaces[x->m->tri_surface[tri]].rho;
        if (rho[0] <= 0 && rho[1] <= 0 && rho[2] <= 0)
            continue;
        const float *tn = &x->tri_n[3 * (size_t)tri];
        float side = tn[0] * dir[0] + tn[1] * dir[1] + tn[2] * dir[2] > 0 ? -1.0f : 1.0f;
        for (int k = 0; k < 3; k++) {
            hx[k] = org[k] + th * dir[k];
            hn[k] = side * tn[k];
        }
        uint32_t wi[GRID_MAXW];
        double wv[GRID_MAXW], wsum = 0;
        uint32_t nw = interp_weights(x->ig, hx, hn, wi, wv, GRID_MAXW, &wsum);
        if (nw > GRID_MAXW)
            nw = GRID_MAXW;
        if (!(wsum > 0)) {
            double dist;
            wi[0] = interp_nearest(x->ig, hx, &dist); /* outside every kernel */
            if (wi[0] == UINT32_MAX) {
                (*lost)++;
                continue;
            }
            wv[0] = wsum = 1;
            nw = 1;
        }
        for (uint32_t q = 0; q < nw; q++) {
            uint32_t c = wi[q];
            if (!g->mark[c]) {
                g->mark[c] = 1;
                g->touched[g->ntouched++] = c;
            }
            double f = wv[q] / wsum * invn;
            for (uint32_t ch = 0; ch < nch; ch++)
                g->acc[(size_t)c * nch + ch] += (float)(f * (nch == 1 ? rho[0] : rho[ch]));
        }
    }
    /* Gb(ch, i, j) = sum over touched caches of the row times S(ch, c, j) */
    const size_t mg = (size_t)nch * x->np, m = (size_t)nch * x->nc;
    for (uint32_t j = 0; j < x->nlum; j++)
        for (uint32_t ch = 0; ch < nch; ch++) {
            const float *col = &x->S[j * m + (size_t)ch * x->nc];
            double sum = 0;
            for (uint32_t q = 0; q < g->ntouched; q++) {
                uint32_t c = g->touched[q];
                sum += (double)g->acc[(size_t)c * nch + ch] * col[c];
            }
            x->Gb[j * mg + (size_t)ch * x->np + i] = (float)sum;
        }
    for (uint32_t q = 0; q < g->ntouched; q++) { /* leave the scratch clean */
        uint32_t c = g->touched[q];
        g->mark[c] = 0;
        for (uint32_t ch = 0; ch < nch; ch++)
            g->acc[(size_t)c * nch + ch] = 0;
    }
}

static void *grid_worker(void *arg)
{
    gctx *x = arg;
    gscratch g = {NULL, NULL, NULL, 0};
    if (x->ig != NULL) {
        g.acc = calloc((size_t)x->nc * x->nch + 1, sizeof *g.acc);
        g.touched = malloc(((size_t)x->nc + 1) * sizeof *g.touched);
        g.mark = calloc((size_t)x->nc + 1, 1);
        if (g.acc == NULL || g.touched == NULL || g.mark == NULL) {
            free(g.acc); free(g.touched); free(g.mark);
            atomic_store(&x->oom, 1);
            return NULL;
        }
    }
    uint64_t rays = 0, lost = 0;
    for (;;) {
        uint32_t b = atomic_fetch_add(&x->next, 16);
        if (b >= x->np)
            break;
        uint32_t e = b + 16 < x->np ? b + 16 : x->np;
        for (uint32_t i = b; i < e; i++) {
            point_direct(x, i, &rays);
            if (x->ig != NULL)
                point_bounced(x, i, &g, &lost);
        }
    }
    free(g.acc);
    free(g.touched);
    free(g.mark);
    atomic_fetch_add(&x->occl, rays);
    atomic_fetch_add(&x->lost, lost);
    return NULL;
}

lux_status grids_bake(const bake_mesh *m, const lux_rt *rt, const cache_set *cs,
                      const float *S, uint32_t nch, const lum_model *lm,
                      const lux_luminaire *desc, uint32_t nlum, const grid_points *gp,
                      const grid_opts *o, float **Gd, float **Gb, grid_stats *st,
                      lux_diag *d)
{
    memset(st, 0, sizeof *st);
    *Gd = *Gb = NULL;
    if (gp->n == 0)
        return LUX_OK;
    if (o->rays < 1 || nlum == 0 || (nch != 1 && nch != 3))
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "grids: bad rays, luminaires or channels");
    double t0 = now_s();
    const size_t ng = (size_t)nch * gp->n * nlum;
    gctx x;
    memset(&x, 0, sizeof x);
    x.m = m; x.rt = rt; x.lm = lm; x.desc = desc; x.gp = gp;
    x.nlum = nlum; x.nch = nch; x.np = gp->n;
    x.rays = o->rays;
    x.area_samples = o->area_samples > 0 ? o->area_samples : 256;
    x.seed = o->seed;
    double diag = 0;
    for (int k = 0; k < 3; k++)
        diag += ((double)m->hi[k] - m->lo[k]) * ((double)m->hi[k] - m->lo[k]);
    x.eps = (float)fmax(1e-5, 1e-4 * sqrt(diag)); /* as the cache bake's ray offset */
    *Gd = calloc(ng, sizeof **Gd);
    *Gb = calloc(ng, sizeof **Gb);
    float *tri_n = malloc((size_t)m->ntris * 3 * sizeof *tri_n + 1);
    size_t gb = cs->n ? interp_grid_bytes(cs->c, cs->n) : 0;
    void *gmem = gb ? malloc(gb) : NULL;
    interp_grid ig;
    int black = 1;
    for (uint32_t s = 0; s < m->nsurfaces; s++)
        for (int k = 0; k < 3; k++)
            black &= !(m->surfaces[s].rho[k] > 0);
    lux_status s = LUX_OK;
    if (*Gd == NULL || *Gb == NULL || tri_n == NULL || (cs->n && gmem == NULL))
        s = lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory for the grid rows");
    if (s == LUX_OK && gmem && interp_grid_build(&ig, cs->c, cs->n, gmem, gb) != LUX_OK)
        s = lux_diag_set(d, LUX_EINVAL, 0, NULL, "grids: cannot index the caches");
    ig.reach = cs->reach; /* a grid point's gather hits blend caches by their reach too */
    if (s == LUX_OK) {
        for (uint32_t t = 0; t < m->ntris; t++) {
            double n[3];
            geom_tri_normal(&m->verts[3 * (size_t)m->tris[3 * (size_t)t]],
                            &m->verts[3 * (size_t)m->tris[3 * (size_t)t + 1]],
                            &m->verts[3 * (size_t)m->tris[3 * (size_t)t + 2]], n);
            for (int k = 0; k < 3; k++)
                tri_n[3 * (size_t)t + (size_t)k] = (float)n[k];
        }
        x.tri_n = tri_n;
        x.S = S;
        x.nc = cs->n;
        x.ig = gmem && !black ? &ig : NULL; /* black room: nothing bounces */
        x.Gd = *Gd;
        x.Gb = *Gb;
        atomic_init(&x.next, 0);
        enum { MAXT = 64 };
        pthread_t th[MAXT];
        int nt = o->threads < 1 ? 1 : o->threads > MAXT ? MAXT : o->threads, started = 0;
        for (int t = 0; t < nt; t++, started++)
            if (pthread_create(&th[t], NULL, grid_worker, &x) != 0)
                break;
        if (started == 0)
            grid_worker(&x);
        for (int t = 0; t < started; t++)
            pthread_join(th[t], NULL);
        if (atomic_load(&x.oom))
            s = lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory for the grid gather");
    }
    free(tri_n);
    free(gmem);
    st->occlusion_rays = atomic_load(&x.occl);
    st->gather_rays = x.ig ? (uint64_t)gp->n * (uint64_t)o->rays : 0;
    st->lost_hits = atomic_load(&x.lost);
    st->seconds = now_s() - t0;
    if (s != LUX_OK) {
        free(*Gd);
        free(*Gb);
        *Gd = *Gb = NULL;
    }
    return s;
}
