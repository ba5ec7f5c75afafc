/* Stroke relighting (thesis 3.3.3) on the caches under painted pixels; see paint.h.
 * phi is kept sparse (CSR over samples); the normal equations are never formed. */
#include "paint.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arena.h"
#include "tonemap.h"
#include "view.h"
#include "photo.h"

#define PAINT_ROUNDS 20 /* active-set rounds */

paint_opts paint_default_opts(void)
{
    paint_opts o = {.lambda = 1.0, .base_importance = TGT_V_DEFAULT,
                    .history = TGT_DELTA_DEFAULT, .max_samples = 0};
    return o;
}

size_t paint_workspace_bytes(uint32_t ncaches, uint32_t max_samples)
{
    size_t n = ncaches, s = max_samples;
    return arena_need(n * 4, 16) + arena_need(n * 4, 16) + arena_need(s * 4, 16) * 3 +
           arena_need((s + 1) * 4, 16) + arena_need(s * PAINT_MAX_REACH * 4, 16) * 2 +
           arena_need((10 * n + s) * sizeof(double), 16) + arena_need(n, 16);
}

lux_status paint_work_init(paint_work *wk, uint32_t ncaches, uint32_t max_samples, void *mem,
                           size_t bytes)
{
    memset(wk, 0, sizeof *wk);
    lux_arena a;
    arena_init(&a, mem, bytes, 0);
    size_t n = ncaches, s = max_samples;
    void *p[10];
    size_t sz[10] = {n * 4, n * 4, s * 4, s * 4, s * 4, (s + 1) * 4, s * PAINT_MAX_REACH * 4,
                     s * PAINT_MAX_REACH * 4, (10 * n + s) * sizeof(double), n};
    for (int i = 0; i < 10; i++)
        if (arena_alloc(&a, sz[i] ? sz[i] : 1, 16, &p[i]) != LUX_OK)
            return LUX_ENOMEM;
    wk->ncaches = ncaches;
    wk->max_samples = max_samples;
    wk->local = p[0];
    wk->cols = p[1];
    wk->spix = p[2];
    wk->st = p[3];
    wk->srho = p[4];
    wk->rowp = p[5];
    wk->ci = p[6];
    wk->cv = p[7];
    wk->vec = p[8];
    wk->fixed = p[9];
    for (uint32_t i = 0; i < ncaches; i++)
        wk->local[i] = -1;
    return LUX_OK;
}

static double rho_lum(const float rgb[3])
{
    return lux_luma_f(rgb);
}

/* Which pixels a stroke or an image paints, and with what target. */
typedef struct painter {
    const paint_stroke *s;      /* a stroke, or */
    const uint8_t *rgba;        /* an image */
    double ev;
    uint32_t x0, y0, x1, y1;    /* pixel box to scan, [x0, x1) x [y0, y1) */
} painter;

static uint32_t first_row(const paint_gbuf *gb)
{
    return gb->rows ? gb->y0 : 0;
}

static uint32_t end_row(const paint_gbuf *gb)
{
    return gb->rows ? gb->y0 + gb->rows : gb->h;
}

/* Index of pixel (x, y) in the held rows (y must be held). */
static size_t held(const paint_gbuf *gb, uint32_t x, uint32_t y)
{
    return (size_t)(y - first_row(gb)) * gb->w + x;
}

static int painted_at(const painter *p, const paint_gbuf *gb, uint32_t x, uint32_t y,
                      float *t)
{
    size_t i = (size_t)y * gb->w + x, j = held(gb, x, y);
    if (p->s != NULL) {
        double dx = x + 0.5 - p->s->x, dy = y + 0.5 - p->s->y;
        if (dx * dx + dy * dy > (double)p->s->r * p->s->r)
            return 0;
        *t = p->s->L;
    } else {
        const uint8_t *c = p->rgba + 4 * i;
        if (c[3] < 128)
            return 0;
        double g = LUX_LUMA_R * c[0] + LUX_LUMA_G * c[1] + LUX_LUMA_B * c[2];
        *t = (float)tm_grey_to_luminance(p->ev, (unsigned)(g + 0.5));
    }
    return gb->pos[4 * j + 3] == 1.0f && rho_lum(gb->rho + 4 * j) > 0;
}

/* Collect at most max samples, thinning the pixel grid evenly by a stride when more. */
static uint32_t gather(paint_work *wk, const painter *p, const paint_gbuf *gb, uint32_t max)
{
    size_t count = 0;
    float t;
    for (uint32_t y = p->y0; y < p->y1; y++)
        for (uint32_t x = p->x0; x < p->x1; x++)
            count += (size_t)painted_at(p, gb, x, y, &t);
    uint32_t stride = 1;
    while ((count + (size_t)stride * stride - 1) / ((size_t)stride * stride) > max / 2 &&
           count > max)
        stride++;
    uint32_t n = 0;
    for (;;) {
        n = 0;
        for (uint32_t y = p->y0; y < p->y1; y += stride)
            for (uint32_t x = p->x0; x < p->x1 && n < max; x += stride) {
                if (!painted_at(p, gb, x, y, &t))
                    continue;
                size_t i = held(gb, x, y);
                wk->spix[n] = (uint32_t)i;
                wk->st[n] = t;
                wk->srho[n] = (float)(rho_lum(gb->rho + 4 * i) / LUX_PI);
                n++;
            }
        if (n < max || stride > 4096)
            break;
        stride++; /* filled up: thin further so the stroke is sampled evenly */
    }
    return n;
}

/* The caches reaching x (weight > 0): indices and weights; returns their count, or
 * PAINT_MAX_REACH + 1 when there are more. Walks the grid's 3x3x3 cells around x. */
static uint32_t reach_on(const interp_grid *g, uint32_t surface, const float x[3],
                         const float nx[3], uint32_t *idx, double *w)
{
    if (g->ncaches == 0)
        return 0;
    uint32_t lo[3], hi[3];
    for (int k = 0; k < 3; k++) {
        double f = floor(((double)x[k] - (double)g->lo[k]) / (double)g->cell);
        if (!isfinite(f))
            return 0;
        double a = f - 1.0, b = f + 1.0, top = (double)(g->dim[k] - 1);
        a = a < 0.0 ? 0.0 : a;
        b = b > top ? top : b;
        if (a > b)
            return 0;
        lo[k] = (uint32_t)a;
        hi[k] = (uint32_t)b;
    }
    uint32_t n = 0;
    for (uint32_t iz = lo[2]; iz <= hi[2]; iz++)
        for (uint32_t iy = lo[1]; iy <= hi[1]; iy++) {
            uint32_t row = (iz * g->dim[1] + iy) * g->dim[0];
            for (uint32_t j = g->start[row + lo[0]]; j < g->start[row + hi[0] + 1]; j++) {
                uint32_t c = g->items[j];
                double wc = interp_weight_reach(&g->caches[c], interp_cache_reach(g, c),
                                                interp_cache_key(g, c), surface, x, nx);
                if (wc <= 0.0)
                    continue;
                if (n == PAINT_MAX_REACH)
                    return PAINT_MAX_REACH + 1;
                idx[n] = c;
                w[n] = wc;
                n++;
            }
        }
    return n;
}

/* The caches of the pixel's own part (interp_weight_on, the renderer's rule), or of any
 * surface where none of its own reaches, or (seen from eye, when given) those in reach
 * facing the eye: interp_at_seen's three steps. The G-buffer normal faces the eye and its
 * w holds the part key (core/parts.h: parts_tri_key). */
static uint32_t reach(const interp_grid *g, const float x[3], const float nx[4],
                      const float *eye, uint32_t *idx, double *w)
{
    uint32_t n = reach_on(g, (uint32_t)nx[3], x, nx, idx, w);
    if (n == 0)
        n = reach_on(g, UINT32_MAX, x, nx, idx, w);
    if (n > 0 || eye == NULL)
        return n;
    float ve[3];
    double l = 0;
    for (int k = 0; k < 3; k++)
        l += ((double)eye[k] - x[k]) * ((double)eye[k] - x[k]);
    l = sqrt(l);
    if (!(l > 0))
        return 0;
    for (int k = 0; k < 3; k++)
        ve[k] = (float)(((double)eye[k] - x[k]) / l);
    return reach_on(g, UINT32_MAX, x, ve, idx, w);
}

uint32_t paint_reach(const interp_grid *g, const paint_gbuf *gb, uint32_t x, uint32_t y,
                     uint32_t *idx, double *w)
{
    if (gb->reach != NULL)
        return gb->reach->at(gb->reach->ctx, x, y, idx, w);
    size_t i = held(gb, x, y);
    return reach(g, gb->pos + 4 * i, gb->nrm + 4 * i, gb->has_eye ? gb->eye : NULL, idx, w);
}

/* y = M v = phi^T (phi v) + diag(reg) v over free columns (fixed ones give 0). */
static void apply_M(const paint_work *wk, uint32_t ns, uint32_t nc, const double *reg,
                    const double *v, double *y, double *tmp)
{
    for (uint32_t s = 0; s < ns; s++) {
        double a = 0;
        for (uint32_t k = wk->rowp[s]; k < wk->rowp[s + 1]; k++)
            a += (double)wk->cv[k] * v[wk->ci[k]];
        tmp[s] = a;
    }
    for (uint32_t c = 0; c < nc; c++)
        y[c] = reg[c] * v[c];
    for (uint32_t s = 0; s < ns; s++)
        for (uint32_t k = wk->rowp[s]; k < wk->rowp[s + 1]; k++)
            y[wk->ci[k]] += (double)wk->cv[k] * tmp[s];
    for (uint32_t c = 0; c < nc; c++)
        if (wk->fixed[c])
            y[c] = 0;
}

static double rms_miss(const paint_work *wk, uint32_t ns, const double *p)
{
    double s2 = 0;
    for (uint32_t s = 0; s < ns; s++) {
        double a = 0;
        for (uint32_t k = wk->rowp[s]; k < wk->rowp[s + 1]; k++)
            a += (double)wk->cv[k] * p[wk->ci[k]];
        s2 += (a - wk->st[s]) * (a - wk->st[s]);
    }
    return ns ? sqrt(s2 / ns) : 0;
}

/* Solve min |phi p - t|^2 + sum reg_c (p_c - pold_c)^2, p >= 0 into x. */
static uint32_t solve(paint_work *wk, uint32_t ns, uint32_t nc, const double *reg,
                      const double *pold, double *x)
{
    /* vec layout: b r z q Aq dg grad (7 nc) | reg pold x (3 nc, the caller's) | tmp (ns) */
    double *b = wk->vec, *r = b + nc, *z = r + nc, *q = z + nc, *Aq = q + nc, *dg = Aq + nc,
           *grad = dg + nc, *tmp = wk->vec + 10 * (size_t)nc;
    for (uint32_t c = 0; c < nc; c++) {
        b[c] = reg[c] * pold[c];
        dg[c] = reg[c];
        wk->fixed[c] = 0;
        x[c] = pold[c] > 0 ? pold[c] : 0;
    }
    for (uint32_t s = 0; s < ns; s++)
        for (uint32_t k = wk->rowp[s]; k < wk->rowp[s + 1]; k++) {
            b[wk->ci[k]] += (double)wk->cv[k] * wk->st[s];
            dg[wk->ci[k]] += (double)wk->cv[k] * wk->cv[k];
        }
    double bnorm = 0;
    for (uint32_t c = 0; c < nc; c++)
        bnorm += b[c] * b[c];
    bnorm = sqrt(bnorm);
    uint32_t iters = 0;
    for (int round = 0; round < PAINT_ROUNDS; round++) {
        /* PCG on the free columns, warm-started at x */
        apply_M(wk, ns, nc, reg, x, Aq, tmp);
        double rz = 0;
        for (uint32_t c = 0; c < nc; c++) {
            r[c] = wk->fixed[c] ? 0 : b[c] - Aq[c];
            z[c] = r[c] / dg[c];
            q[c] = z[c];
            rz += r[c] * z[c];
        }
        uint32_t cap = 2 * nc + 50;
        for (uint32_t it = 0; it < cap; it++) {
            double rn = 0;
            for (uint32_t c = 0; c < nc; c++)
                rn += r[c] * r[c];
            if (sqrt(rn) <= 1e-12 * bnorm || rz <= 0)
                break;
            apply_M(wk, ns, nc, reg, q, Aq, tmp);
            double qAq = 0;
            for (uint32_t c = 0; c < nc; c++)
                qAq += q[c] * Aq[c];
            if (!(qAq > 0))
                break;
            double alpha = rz / qAq, rz2 = 0;
            for (uint32_t c = 0; c < nc; c++) {
                x[c] += alpha * q[c];
                r[c] -= alpha * Aq[c];
                z[c] = r[c] / dg[c];
                rz2 += r[c] * z[c];
            }
            double beta = rz2 / rz;
            rz = rz2;
            for (uint32_t c = 0; c < nc; c++)
                q[c] = z[c] + beta * q[c];
            iters++;
        }
        /* active set: hold negatives at 0, release held ones the gradient wants up */
        int changed = 0;
        for (uint32_t c = 0; c < nc; c++) {
            if (!wk->fixed[c] && x[c] < 0) {
                x[c] = 0;
                wk->fixed[c] = 1;
                changed = 1;
            }
        }
        if (!changed) {
            uint8_t *was = wk->fixed;
            int any = 0;
            for (uint32_t c = 0; c < nc; c++)
                any |= was[c];
            if (!any)
                break;
            /* gradient of the objective (up to 2): M x - b with all columns free */
            for (uint32_t c = 0; c < nc; c++)
                grad[c] = was[c];
            for (uint32_t c = 0; c < nc; c++)
                was[c] = 0;
            apply_M(wk, ns, nc, reg, x, Aq, tmp);
            for (uint32_t c = 0; c < nc; c++) {
                double gr = Aq[c] - b[c];
                was[c] = grad[c] != 0 && !(gr < -1e-9 * (bnorm + 1));
                changed |= grad[c] != 0 && !was[c];
            }
            if (!changed)
                break;
        }
    }
    for (uint32_t c = 0; c < nc; c++)
        if (x[c] < 0)
            x[c] = 0;
    return iters;
}

static lux_status relight(paint_work *wk, const interp_grid *g, const paint_gbuf *gb,
                          const painter *pt, const paint_opts *o0, paint_state *st,
                          paint_result *res, lux_diag *d)
{
    paint_opts o = o0 ? *o0 : paint_default_opts();
    if (!(o.lambda >= 0) || !(o.history >= 0 && o.history <= 1) || !(o.base_importance >= 0))
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "paint options out of range");
    if (st->ncaches != g->ncaches || wk->ncaches < g->ncaches)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "paint state sized for %u caches, venue "
                            "has %u", st->ncaches, g->ncaches);
    uint32_t max = o.max_samples ? o.max_samples : PAINT_MAX_SAMPLES;
    if (max > wk->max_samples)
        max = wk->max_samples;
    paint_result rr = {0};
    uint32_t ns0 = gather(wk, pt, gb, max);
    /* rows of phi; drop samples no cache reaches */
    uint32_t idx[PAINT_MAX_REACH];
    double w[PAINT_MAX_REACH];
    uint32_t ns = 0, nnz = 0, nc = 0;
    lux_status status = LUX_OK;
    wk->rowp[0] = 0;
    for (uint32_t s = 0; s < ns0; s++) {
        size_t i = wk->spix[s];
        uint32_t n = paint_reach(g, gb, (uint32_t)(i % gb->w),
                                 (uint32_t)(i / gb->w) + first_row(gb), idx, w);
        if (n > PAINT_MAX_REACH) {
            status = lux_diag_set(d, LUX_ERANGE, 0, NULL,
                                  "more than %u caches reach the point painted at pixel "
                                  "(%u, %u)", PAINT_MAX_REACH, (unsigned)(i % gb->w),
                                  (unsigned)(i / gb->w + first_row(gb)));
            break;
        }
        double ws = 0;
        for (uint32_t k = 0; k < n; k++)
            ws += w[k];
        if (n == 0 || !(ws > 0))
            continue;
        for (uint32_t k = 0; k < n; k++) {
            if (wk->local[idx[k]] < 0) {
                wk->local[idx[k]] = (int32_t)nc;
                wk->cols[nc++] = idx[k];
            }
            wk->ci[nnz] = (uint32_t)wk->local[idx[k]];
            wk->cv[nnz] = (float)(wk->srho[s] * w[k] / ws);
            nnz++;
        }
        wk->spix[ns] = wk->spix[s];
        wk->st[ns] = wk->st[s];
        ns++;
        wk->rowp[ns] = nnz;
    }
    if (status == LUX_OK && ns == 0)
        status = lux_diag_set(d, LUX_EINVAL, 0, NULL,
                              "the stroke paints no surface that caches can light");
    if (status == LUX_OK) {
        double *reg = wk->vec + 7 * (size_t)nc, *pold = reg + nc, *x = pold + nc;
        for (uint32_t c = 0; c < nc; c++) {
            const lux_cache *cc = &g->caches[wk->cols[c]];
            double dc = rho_lum(cc->rho) / LUX_PI;
            reg[c] = o.lambda * dc * dc + 1e-12;
            pold[c] = st->E[wk->cols[c]];
        }
        rr.samples = ns;
        rr.caches = nc;
        rr.rms_before = rms_miss(wk, ns, pold);
        rr.iterations = solve(wk, ns, nc, reg, pold, x);
        rr.rms_after = rms_miss(wk, ns, x);
        double v = o.base_importance, delta = o.history;
        for (uint32_t i = 0; i < st->ncaches; i++)
            st->importance[i] = (float)((1 - delta) * v + delta * st->importance[i]);
        for (uint32_t c = 0; c < nc; c++) {
            uint32_t i = wk->cols[c];
            st->E[i] = (float)x[c];
            st->importance[i] = 1.0f;
            st->painted[i] = 1;
        }
    }
    for (uint32_t c = 0; c < nc; c++)
        wk->local[wk->cols[c]] = -1;
    if (status == LUX_OK && res != NULL)
        *res = rr;
    return status;
}

static lux_status check_gbuf(const paint_gbuf *gb, lux_diag *d)
{
    if (gb == NULL || gb->w == 0 || gb->h == 0 || gb->pos == NULL || gb->nrm == NULL ||
        gb->rho == NULL || end_row(gb) > gb->h)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "no G-buffer for the view");
    return LUX_OK;
}

lux_status paint_stroke_apply(paint_work *wk, const interp_grid *g, const paint_gbuf *gb,
                              const paint_stroke *s, const paint_opts *o, paint_state *st,
                              paint_result *res, lux_diag *d)
{
    lux_status e = check_gbuf(gb, d);
    if (e != LUX_OK)
        return e;
    if (!isfinite(s->x) || !isfinite(s->y) || !(s->r > 0) || !isfinite(s->r) ||
        !(s->L >= 0) || !isfinite(s->L))
        return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                            "stroke %g,%g,%g,%g: radius must be > 0 and luminance >= 0",
                            (double)s->x, (double)s->y, (double)s->r, (double)s->L);
    double x0 = floor(s->x - s->r), x1 = ceil(s->x + s->r), y0 = floor(s->y - s->r),
           y1 = ceil(s->y + s->r);
    if (x1 <= 0 || y1 <= 0 || x0 >= gb->w || y0 >= gb->h)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "stroke at %g,%g is outside the %ux%u view",
                            (double)s->x, (double)s->y, gb->w, gb->h);
    painter p = {.s = s};
    p.x0 = x0 < 0 ? 0 : (uint32_t)x0;
    p.y0 = y0 < first_row(gb) ? first_row(gb) : (uint32_t)y0;
    p.x1 = x1 > gb->w ? gb->w : (uint32_t)x1;
    p.y1 = y1 > end_row(gb) ? end_row(gb) : (uint32_t)y1;
    if (p.y0 >= p.y1)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "the G-buffer holds no row of the stroke");
    return relight(wk, g, gb, &p, o, st, res, d);
}

lux_status paint_image_apply(paint_work *wk, const interp_grid *g, const paint_gbuf *gb,
                             const uint8_t *rgba, double ev, const paint_opts *o,
                             paint_state *st, paint_result *res, lux_diag *d)
{
    lux_status e = check_gbuf(gb, d);
    if (e != LUX_OK)
        return e;
    if (!isfinite(ev))
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "exposure must be finite");
    painter p = {.rgba = rgba, .ev = ev, .x0 = 0, .y0 = first_row(gb), .x1 = gb->w,
                 .y1 = end_row(gb)};
    return relight(wk, g, gb, &p, o, st, res, d);
}

void paint_stroke_rows(const paint_stroke *s, uint32_t h, uint32_t *y0, uint32_t *rows)
{
    double a = floor((double)s->y - (double)s->r), b = ceil((double)s->y + (double)s->r);
    a = a < 0 ? 0 : a > h - 1 ? h - 1 : a;
    b = b > h ? h : b < a + 1 ? a + 1 : b;
    if (!isfinite(a) || !isfinite(b))
        a = 0, b = 1;
    *y0 = (uint32_t)a;
    *rows = (uint32_t)(b - a);
}

lux_status paint_apply(const paint_env *env, const lux_venue *v, const paint_section *sec,
                       paint_state *st, lux_diag *d)
{
    const lux_view *view;
    lux_status e = view_find(v, sec->view, &view, d);
    if (e != LUX_OK)
        return e;
    double ev = sec->has_exposure ? sec->exposure_ev : view->exposure_ev;
    if (sec->image[0] != '\0' && !sec->has_exposure && !view->has_exposure)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                            "a painted image needs a fixed exposure: give exposure = EV in "
                            "the section or the view '%s'",
                            view->name);
    paint_gbuf gb;
    uint32_t vw, vh;
    view_size(view, &vw, &vh);
    (void)vw;
    for (uint32_t k = 0; k < sec->nstrokes; k++) {
        const paint_stroke *s = &sec->strokes[k];
        uint32_t y0, rows;
        paint_stroke_rows(s, vh, &y0, &rows);
        e = env->gbuf(env->ctx, v, view, y0, rows, &gb, d);
        if (e != LUX_OK)
            return e;
        e = paint_stroke_apply(env->work, env->grid, &gb, s, &env->opts, st, NULL, d);
        if (e != LUX_OK)
            return e;
    }
    if (sec->image[0] != '\0') {
        const uint8_t *rgba;
        char path[AFILE_TMP_MAX + LUX_TEXT_MAX];
        if (sec->image[0] == '/' || env->dir == NULL || env->dir[0] == '\0')
            snprintf(path, sizeof path, "%s", sec->image);
        else
            snprintf(path, sizeof path, "%s/%s", env->dir, sec->image);
        e = env->gbuf(env->ctx, v, view, 0, vh, &gb, d);
        if (e == LUX_OK)
            e = env->image(env->ctx, path, gb.w, gb.h, &rgba, d);
        if (e == LUX_OK)
            e = paint_image_apply(env->work, env->grid, &gb, rgba, ev, &env->opts, st, NULL, d);
    }
    return e;
}

lux_status paint_commit(const paint_state *st, const paint_list *l, tgt_set *t, lux_diag *d)
{
    int line = l != NULL && l->sec != NULL && l->nsec > 0 ? l->sec[l->nsec - 1].line : 0;
    for (uint32_t c = 0; c < st->ncaches && c < t->ncaches; c++) {
        if (!st->painted[c] || (l != NULL && l->later != NULL && c < l->ncaches && l->later[c]))
            continue;
        lux_status s = tgt_set_cache(t, c, (double)st->E[c], NULL, (double)st->importance[c]);
        if (s != LUX_OK)
            return lux_diag_set(d, s, line, NULL, "painting gave cache %u a bad value", c);
    }
    return LUX_OK;
}

lux_status paint_parse_stroke(const char *s, paint_stroke *out, lux_diag *d)
{
    float v[4];
    const char *p = s;
    for (int k = 0; k < 4; k++) {
        char *end;
        double x = strtod(p, &end);
        if (end == p || !isfinite(x))
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "stroke '%s' is not X,Y,R,L", s);
        v[k] = (float)x;
        p = end;
        while (*p == ' ' || *p == '\t')
            p++;
        if (k < 3) {
            if (*p != ',')
                return lux_diag_set(d, LUX_EINVAL, 0, NULL, "stroke '%s' is not X,Y,R,L", s);
            p++;
        }
    }
    if (*p != '\0')
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "stroke '%s' is not X,Y,R,L", s);
    if (!(v[2] > 0) || !(v[3] >= 0))
        return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                            "stroke '%s': radius must be > 0 and luminance >= 0", s);
    out->x = v[0];
    out->y = v[1];
    out->r = v[2];
    out->L = v[3];
    return LUX_OK;
}

/* The grid has at most 4 n + 64 cells (core/interp.h): start (cells + 1) and items (n). */
static uint64_t grid_bound(uint32_t n) { return 4ull * (4ull * n + 65) + 4ull * n + 64; }

uint64_t painter_bytes(uint32_t ncaches)
{
    uint64_t n = ncaches;
    return arena_need(sizeof(lux_painter), 16) + arena_need((size_t)grid_bound(ncaches), 16) +
           arena_need(paint_workspace_bytes(ncaches, PAINT_MAX_SAMPLES), 16) +
           2 * arena_need((size_t)n * sizeof(float), 16) + arena_need((size_t)n, 16) +
           arena_need(paint_list_bytes(ncaches), 16);
}

lux_status painter_init(lux_painter **out, const lux_venue *v, void *mem, size_t bytes)
{
    *out = NULL;
    uint32_t n = v->ncaches;
    lux_arena a;
    arena_init(&a, mem, bytes, 0);
    void *pm, *gmem, *wmem, *lmem;
    size_t gb = interp_grid_bytes(v->caches, n), wb = paint_workspace_bytes(n, PAINT_MAX_SAMPLES);
    size_t lb = paint_list_bytes(n);
    lux_status s = arena_alloc(&a, sizeof(lux_painter), 16, &pm);
    if (s != LUX_OK)
        return s;
    lux_painter *p = pm;
    memset(p, 0, sizeof *p);
    if (gb == 0 || gb > grid_bound(n))
        return LUX_ERANGE;
    if ((s = arena_alloc(&a, gb, 16, &gmem)) != LUX_OK ||
        (s = interp_grid_build(&p->grid, v->caches, n, gmem, gb)) != LUX_OK ||
        (s = interp_grid_owners(&p->grid, v)) != LUX_OK || /* the renderer's rule */
        (s = arena_alloc(&a, wb, 16, &wmem)) != LUX_OK ||
        (s = paint_work_init(&p->work, n, PAINT_MAX_SAMPLES, wmem, wb)) != LUX_OK ||
        (s = arena_array(&a, n, sizeof(float), (void **)&p->st.E)) != LUX_OK ||
        (s = arena_array(&a, n, sizeof(float), (void **)&p->st.importance)) != LUX_OK ||
        (s = arena_array(&a, n, 1, (void **)&p->st.painted)) != LUX_OK ||
        (s = arena_alloc(&a, lb, 16, &lmem)) != LUX_OK ||
        (s = paint_list_init(&p->list, n, lmem, lb)) != LUX_OK)
        return s;
    p->st.ncaches = n;
    painter_reset(p, v, NULL);
    *out = p;
    return LUX_OK;
}

void painter_reset(lux_painter *p, const lux_venue *v, const double *rows)
{
    static const double luma[3] = {LUX_LUMA_R, LUX_LUMA_G, LUX_LUMA_B};
    uint32_t n = v->ncaches;
    for (uint32_t c = 0; c < n; c++) {
        double y = 0;
        for (uint32_t k = 0; rows != NULL && k < v->nchannels; k++)
            y += (v->nchannels == 3 ? luma[k] : 1.0) * rows[(size_t)k * n + c];
        p->st.E[c] = (float)y;
        p->st.importance[c] = (float)TGT_V_DEFAULT;
        p->st.painted[c] = 0;
    }
    paint_list_clear(&p->list);
}
