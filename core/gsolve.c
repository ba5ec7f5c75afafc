/* Grid targets into the constrained solve: see gsolve.h. Rows are rebuilt from the
 * targets at every solve (cheap next to the reduction), so the arrays hold no state
 * between solves except the copied grid rows. */
#include "gsolve.h"

#include <math.h>
#include <string.h>

#define NC_PER_POINT 3 /* min, max, uniformity */

size_t gsolve_bytes(uint32_t nch, uint32_t ngp, uint32_t n)
{
    if (ngp == 0 || n == 0)
        return 0;
    size_t d = sizeof(double), np = ngp, nn = n, mg = (size_t)nch * np, ncmax = 3 * np;
    size_t b = arena_need(mg * nn * d, 64) + 2 * arena_need(mg * d, 16) +
               arena_need(ncmax * nn * d, 64) + 2 * arena_need(ncmax * d, 16) +
               arena_need(ncmax * sizeof(uint32_t), 16) + 2 * arena_need(ncmax, 16) +
               arena_need(np * d, 16);
    if (nch != 1)
        b += arena_need(np * nn * d, 64);
    size_t lw = ncmax > 0x3ffffff || nn > 0xffff ? 0 : lsi_workspace_bytes((int)n, (int)ncmax);
    return lw == 0 ? 0 : b + lw;
}

lux_status gsolve_init(gsolve *g, lux_arena *a, const lux_venue *v)
{
    memset(g, 0, sizeof *g);
    if (v->ngpoints == 0 || v->G_direct == NULL || v->nlum == 0 ||
        gsolve_bytes(v->nchannels, v->ngpoints, v->nlum) == 0)
        return LUX_EINVAL;
    g->nch = v->nchannels;
    g->ngp = v->ngpoints;
    g->n = (int)v->nlum;
    g->mg = (int)(g->nch * g->ngp);
    size_t mg = (size_t)g->mg, n = (size_t)g->n, ncmax = NC_PER_POINT * (size_t)g->ngp;
    void *p[12];
    lux_status s;
    if ((s = arena_alloc(a, mg * n * sizeof(double), 64, &p[0])) != LUX_OK ||
        (s = arena_array(a, mg, sizeof(double), &p[1])) != LUX_OK ||
        (s = arena_array(a, mg, sizeof(double), &p[2])) != LUX_OK ||
        (s = arena_alloc(a, ncmax * n * sizeof(double), 64, &p[3])) != LUX_OK ||
        (s = arena_array(a, ncmax, sizeof(double), &p[4])) != LUX_OK ||
        (s = arena_array(a, ncmax, sizeof(double), &p[5])) != LUX_OK ||
        (s = arena_array(a, ncmax, sizeof(uint32_t), &p[6])) != LUX_OK ||
        (s = arena_array(a, ncmax, 1, &p[7])) != LUX_OK ||
        (s = arena_array(a, ncmax, 1, &p[8])) != LUX_OK ||
        (s = arena_array(a, g->ngp, sizeof(double), &p[9])) != LUX_OK)
        return s;
    p[10] = p[0];
    if (g->nch != 1 &&
        (s = arena_alloc(a, (size_t)g->ngp * n * sizeof(double), 64, &p[10])) != LUX_OK)
        return s;
    if ((s = lsi_workspace_init(&g->ws, a, g->n, (int)ncmax)) != LUX_OK)
        return s;
    g->Ag = p[0], g->bg = p[1], g->wg = p[2], g->C = p[3], g->d = p[4], g->c_bound = p[5];
    g->c_point = p[6], g->c_kind = p[7], g->c_req = p[8], g->E = p[9], g->Gp = p[10];
    for (size_t i = 0; i < mg * n; i++)
        g->Ag[i] = (double)v->G_direct[i] + (v->G_bounced != NULL ? (double)v->G_bounced[i] : 0);
    if (g->nch != 1)
        for (size_t j = 0; j < n; j++)
            for (uint32_t i = 0; i < g->ngp; i++) {
                double rgb[3];
                for (uint32_t k = 0; k < 3; k++)
                    rgb[k] = g->Ag[j * mg + (size_t)k * g->ngp + i];
                g->Gp[j * g->ngp + i] = tgt_luminance(rgb); /* Rec. 709, as measure */
            }
    return LUX_OK;
}

void gsolve_light(const gsolve *g, const double *x, double *out)
{
    for (uint32_t i = 0; i < g->ngp; i++)
        out[i] = 0;
    for (int j = 0; j < g->n; j++) {
        const double *col = g->Gp + (size_t)j * g->ngp;
        if (x[j] != 0)
            for (uint32_t i = 0; i < g->ngp; i++)
                out[i] += col[i] * x[j];
    }
}

/* The tightest range over the targets on grid gi, and which target gave each part. */
typedef struct range {
    int req[3];      /* target of min, max, uniformity; -1 when none */
    double val[3];
} range;

static void grid_range(const tgt_set *t, uint32_t gi, range *r)
{
    for (int k = 0; k < 3; k++)
        r->req[k] = -1, r->val[k] = 0;
    for (uint32_t q = 0; q < t->ngrid; q++) {
        const tgt_grid_req *g = &t->grid[q];
        if (g->grid != gi)
            continue;
        if (g->has_min && (r->req[GS_MIN] < 0 || g->min > r->val[GS_MIN]))
            r->req[GS_MIN] = (int)q, r->val[GS_MIN] = g->min;
        if (g->has_max && (r->req[GS_MAX] < 0 || g->max < r->val[GS_MAX]))
            r->req[GS_MAX] = (int)q, r->val[GS_MAX] = g->max;
        if (g->has_uniformity &&
            (r->req[GS_UNIFORMITY] < 0 || g->uniformity > r->val[GS_UNIFORMITY]))
            r->req[GS_UNIFORMITY] = (int)q, r->val[GS_UNIFORMITY] = g->uniformity;
    }
}

/* The rows of one range over a whole grid: coef * Gp_i - ucoef * mean(Gp) >= rhs. */
static void add_rows(gsolve *g, const lux_grid *gr, int kind, int req, double bound)
{
    int r0 = g->nc, ld = NC_PER_POINT * (int)g->ngp;
    for (int j = 0; j < g->n; j++) {
        const double *col = g->Gp + (size_t)j * g->ngp + gr->first;
        double *cj = g->C + (size_t)j * (size_t)ld + r0;
        double mean = 0;
        if (kind == GS_UNIFORMITY) {
            for (uint32_t k = 0; k < gr->npoints; k++)
                mean += col[k];
            mean /= gr->npoints;
        }
        for (uint32_t i = 0; i < gr->npoints; i++)
            cj[i] = kind == GS_MIN ? col[i] : kind == GS_MAX ? -col[i] : col[i] - bound * mean;
    }
    for (uint32_t i = 0; i < gr->npoints; i++) {
        int r = r0 + (int)i;
        g->d[r] = kind == GS_MIN ? bound : kind == GS_MAX ? -bound : 0;
        g->c_point[r] = gr->first + i;
        g->c_kind[r] = (uint8_t)kind;
        g->c_req[r] = (uint8_t)req;
        g->c_bound[r] = bound;
    }
    g->nc += (int)gr->npoints;
}

/* Level rows and constraint rows for t's grid targets (later targets override earlier
 * ones' levels on a shared grid, as cache targets do). */
static void build(gsolve *g, const lux_venue *v, const tgt_set *t, gsolve_result *res)
{
    for (int i = 0; i < g->mg; i++)
        g->bg[i] = 0, g->wg[i] = 0;
    res->ngrid_rows = 0;
    for (uint32_t q = 0; q < t->ngrid; q++) {
        const tgt_grid_req *rq = &t->grid[q];
        if (!rq->has_level)
            continue;
        const lux_grid *gr = &v->grids[rq->grid];
        for (uint32_t k = 0; k < g->nch; k++)
            for (uint32_t i = 0; i < gr->npoints; i++) {
                size_t row = (size_t)k * g->ngp + gr->first + i;
                g->bg[row] = rq->level;
                g->wg[row] = rq->importance;
            }
    }
    for (int i = 0; i < g->mg; i++)
        res->ngrid_rows += g->wg[i] > 0;
    g->nc = 0;
    for (uint32_t gi = 0; gi < v->ngrids; gi++) {
        range rg;
        grid_range(t, gi, &rg);
        const lux_grid *gr = &v->grids[gi];
        for (int kind = 0; kind < 3; kind++)
            if (rg.req[kind] >= 0)
                add_rows(g, gr, kind, rg.req[kind], rg.val[kind]);
    }
    res->nconstraints = g->nc;
}

lux_status gsolve_run(gsolve *g, const lux_venue *v, const tgt_set *t, const double *A, int m,
                      const double *b, const double *w, const double *u, double mu,
                      double *x, gsolve_result *r)
{
    memset(r, 0, sizeof *r);
    if (g->ws == NULL || v->ngpoints != g->ngp || (int)v->nlum != g->n)
        return LUX_EINVAL;
    for (uint32_t q = 0; q < t->ngrid; q++)
        if (t->grid[q].grid >= v->ngrids)
            return LUX_ERANGE;
    build(g, v, t, r);
    lsi_block blocks[2] = {{m, A, m, b, w}, {g->mg, g->Ag, g->mg, g->bg, g->wg}};
    lsi_problem p = {g->n, 2, blocks, mu, u, g->nc, g->C, NC_PER_POINT * (int)g->ngp, g->d};
    return lsi_solve(g->ws, &p, NULL, x, &r->lsi);
}

int gsolve_misses(const gsolve *g, const lux_venue *v, const double *x, double tol_lux,
                  gsolve_miss *out, int cap, double *worst)
{
    gsolve_light(g, x, g->E);
    int count = 0;
    double wmax = 0;
    for (int c = 0; c < g->nc; c++) {
        uint32_t pt = g->c_point[c];
        const lux_grid *gr = NULL;
        for (uint32_t gi = 0; gi < v->ngrids && gr == NULL; gi++)
            if (pt >= v->grids[gi].first && pt - v->grids[gi].first < v->grids[gi].npoints)
                gr = &v->grids[gi];
        if (gr == NULL)
            continue;
        double e = g->E[pt], bound = g->c_bound[c], got = e, miss;
        if (g->c_kind[c] == GS_MIN) {
            miss = bound - e;
        } else if (g->c_kind[c] == GS_MAX) {
            miss = e - bound;
        } else {
            double mean = 0;
            for (uint32_t k = 0; k < gr->npoints; k++)
                mean += g->E[gr->first + k];
            mean /= gr->npoints;
            miss = bound * mean - e;
            got = mean > 0 ? e / mean : 1;
        }
        if (miss > wmax)
            wmax = miss;
        if (!(miss > tol_lux))
            continue;
        if (count < cap && out != NULL)
            out[count] = (gsolve_miss){g->c_req[c], pt - gr->first, g->c_kind[c], bound, got,
                                       miss};
        count++;
    }
    if (worst != NULL)
        *worst = wmax;
    return count;
}

lux_status gsolve_build(gsolve *g, const lux_venue *v, const tgt_set *t, gsolve_result *r)
{
    memset(r, 0, sizeof *r);
    if (g->C == NULL || v->ngpoints != g->ngp || (int)v->nlum != g->n)
        return LUX_EINVAL;
    for (uint32_t q = 0; q < t->ngrid; q++)
        if (t->grid[q].grid >= v->ngrids)
            return LUX_ERANGE;
    build(g, v, t, r);
    return LUX_OK;
}
