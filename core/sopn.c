/* S as the solver's operator: see sopn.h. */
#include "sopn.h"

#include <math.h>
#include <string.h>

#include "simd.h"
#include "sop.h"

static void op_apply(const void *ctx, const double *x, double *y)
{
    sop_light(ctx, SOP_ALL, x, y);
}

static void op_apply_t(const void *ctx, const double *r, double *g)
{
    sop_light_t(ctx, SOP_ALL, r, g);
}

static void op_column(const void *ctx, int j, double *col)
{
    sop_column(ctx, SOP_ALL, (uint32_t)j, col);
}

/* js[s0 .. s0 + 64) (or to c) as the unsigned indices sop.h takes; returns how many. */
static uint32_t chunk_u32(const int *js, int s0, int c, uint32_t u[64])
{
    int cnt = c - s0 < 64 ? c - s0 : 64;
    for (int s = 0; s < cnt; s++)
        u[s] = (uint32_t)js[s0 + s];
    return (uint32_t)cnt;
}

static void op_columns(const void *ctx, const int *js, int c, double *cols, size_t ld)
{
    uint32_t u[64];
    for (int s0 = 0; s0 < c; s0 += 64)
        sop_columns(ctx, SOP_ALL, u, chunk_u32(js, s0, c, u), cols + (size_t)s0 * ld, ld);
}

static void op_rows(const void *ctx, const int *is, int c, double *rows, size_t ld)
{
    uint32_t u[64];
    for (int s0 = 0; s0 < c; s0 += 64)
        sop_rows(ctx, u, chunk_u32(is, s0, c, u), rows + (size_t)s0 * ld, ld);
}

static int op_colnorms(const void *ctx, const double *w, double *c, double *scratch,
                       size_t len)
{
    return sopn_colnorms(ctx, w, c, scratch, len);
}

void sopn_operator(const lux_venue *v, nnls_operator *op)
{
    op->ctx = v;
    op->apply = op_apply;
    op->apply_t = op_apply_t;
    op->column = op_column;
    op->colnorms = op_colnorms;
    op->columns = op_columns;
    op->rows = op_rows;
    op->gram_cols = NULL; /* no Uᵀ U kept: K would cost m k² each time */
    op->gradient = NULL;
}

/* The same operator over a sopn_ctx: the products of its venue, the norms with its gu. */
static const lux_venue *ctx_v(const void *ctx) { return ((const sopn_ctx *)ctx)->v; }
static void gop_apply(const void *ctx, const double *x, double *y)
{
    op_apply(ctx_v(ctx), x, y);
}
static void gop_apply_t(const void *ctx, const double *r, double *g)
{
    op_apply_t(ctx_v(ctx), r, g);
}
static void gop_column(const void *ctx, int j, double *col) { op_column(ctx_v(ctx), j, col); }
static void gop_columns(const void *ctx, const int *js, int c, double *cols, size_t ld)
{
    op_columns(ctx_v(ctx), js, c, cols, ld);
}
static void gop_rows(const void *ctx, const int *is, int c, double *rows, size_t ld)
{
    op_rows(ctx_v(ctx), is, c, rows, ld);
}
static int gop_colnorms(const void *ctx, const double *w, double *c, double *scratch,
                        size_t len)
{
    const sopn_ctx *g = ctx;
    return sopn_colnorms_gram(g->v, g->gu, w, c, scratch, len);
}

static int gop_gram_cols(const void *ctx, const double *w, const int *js, int nf, int c,
                         double *G, size_t ldg, double *scratch, size_t len, int fresh)
{
    const sopn_ctx *g = ctx;
    return sopn_gram_border(g->v, g->gu, w, js, nf, c, G, ldg, scratch, len, fresh);
}

void sopn_operator_gram(sopn_ctx *ctx, const lux_venue *v, const double *gu,
                        nnls_operator *op)
{
    ctx->v = v;
    ctx->gu = gu;
    ctx->st = NULL;
    op->ctx = ctx;
    op->apply = gop_apply;
    op->apply_t = gop_apply_t;
    op->column = gop_column;
    op->colnorms = gop_colnorms;
    op->columns = gop_columns;
    op->rows = gop_rows;
    op->gram_cols = gop_gram_cols;
    op->gradient = NULL; /* not yet */
}

/* The weight most rows share (w NULL: 1), from a few probes: K is then w0² G plus the
 * rows that differ. */
static double common_weight(const double *w, size_t m)
{
    if (w == NULL)
        return 1.0;
    double best = w[0];
    size_t most = 0;
    for (int t = 0; t < 5; t++) {
        double c = w[(m - 1) * (size_t)t / 4];
        size_t cnt = 0;
        for (size_t i = 0; i < m; i++)
            cnt += w[i] == c;
        if (cnt > most)
            most = cnt, best = c;
    }
    return best;
}

/* K (lower triangle, row p at K + p k) += sum_r d[r] b_r b_rᵀ for the nr rows b_r = B + r k
 * (cloned itself: called once per block of rows). */
LUX_CLONES static void lower_update(double *K, size_t k, const double *B, const double *d,
                                    size_t nr)
{
    for (size_t r = 0; r < nr; r++) {
        const double *b = B + r * k;
        for (size_t p = 0; p < k; p++) {
            double a = d[r] * b[p];
            double *Kp = K + p * k;
            lux_v4d va = lux_set4(a);
            size_t q = 0;
            for (; q + 4 <= p + 1; q += 4)
                lux_st4(Kp + q, lux_ld4(Kp + q) + va * lux_ld4(b + q));
            for (; q <= p; q++)
                Kp[q] += a * b[q];
        }
    }
}

/* K (lower triangle, row p at K + p k) += sum over rows i with d_i != 0 of d_i u_i u_iᵀ,
 * d_i = w_i² - w0² (w NULL: 1 - w0²), the rows gathered rows_per at a time into B
 * (row-major, rows_per x k) so that each column of U is read once per gather. */
LUX_CLONES static void gram_rows(const lux_venue *v, const double *w, double w0, double *K,
                                 double *B, size_t rows_per)
{
    size_t m = (size_t)v->nchannels * v->ncaches, k = v->s_rank;
    size_t i = 0;
    double d[64];
    uint32_t rows[64];
    if (rows_per > 64)
        rows_per = 64;
    if (rows_per == 0) /* no scratch beyond K: B is the caller's one row of k */
        rows_per = 1;
    while (i < m) {
        size_t nr = 0;
        for (; i < m && nr < rows_per; i++) {
            double wi = w ? w[i] : 1.0, di = wi * wi - w0 * w0;
            if (di != 0)
                d[nr] = di, rows[nr++] = (uint32_t)i;
        }
        for (size_t q = 0; q < k; q++) {
            const float *uq = v->sb_U + q * m;
            for (size_t r = 0; r < nr; r++)
                B[r * k + q] = (double)uq[rows[r]];
        }
        lower_update(K, k, B, d, nr);
    }
}

/* cᵀ K c from K's lower triangle. */
LUX_CLONES static double quad_lower(const double *K, size_t k, const float *c)
{
    double s = 0;
    for (size_t p = 0; p < k; p++) {
        const double *Kp = K + p * k;
        double t = lux_dot_fd(c, Kp, p);
        s += (double)c[p] * (2.0 * t + Kp[p] * (double)c[p]);
    }
    return s;
}

void sopn_gram(const lux_venue *v, double *gu, double *scratch, size_t len)
{
    size_t k = v->s_rank;
    memset(gu, 0, k * k * sizeof *gu);
    if (k > 0 && len >= k)
        gram_rows(v, NULL, 0.0, gu, scratch, len / k);
}

/* ||W Sd_j||² (dd) and the cross term 2 c_jᵀ Uᵀ W² Sd_j for columns [j0, j1), whose
 * direct entries (times channels) fit acc: the bounced part at each direct entry,
 * (U c_j)_i, summed one column of U at a time (the column stays in cache while every
 * entry of the chunk reads it). */
static void direct_chunk(const lux_venue *v, const double *w, uint32_t j0, uint32_t j1,
                         double *acc, double *c2)
{
    size_t m = (size_t)v->nchannels * v->ncaches, nc = v->ncaches, k = v->s_rank;
    uint32_t nch = v->nchannels, e0 = v->sd_ptr[j0], ne = v->sd_ptr[j1] - e0;
    memset(acc, 0, (size_t)ne * nch * sizeof *acc);
    for (size_t q = 0; q < k; q++) {
        const float *uq = v->sb_U + q * m;
        for (uint32_t j = j0; j < j1; j++) {
            double cq = (double)v->sb_C[(size_t)j * k + q];
            for (uint32_t e = v->sd_ptr[j]; e < v->sd_ptr[j + 1]; e++)
                for (uint32_t ch = 0; ch < nch; ch++)
                    acc[(size_t)(e - e0) * nch + ch] +=
                        (double)uq[(size_t)ch * nc + v->sd_idx[e]] * cq;
        }
    }
    for (uint32_t j = j0; j < j1; j++) {
        double dd = 0, cr = 0;
        for (uint32_t ch = 0; ch < nch; ch++) {
            double t = nch == 1 ? 1.0 : (double)v->lum[j].color[ch];
            for (uint32_t e = v->sd_ptr[j]; e < v->sd_ptr[j + 1]; e++) {
                size_t i = (size_t)ch * nc + v->sd_idx[e];
                double wi = w ? w[i] : 1.0, a = wi * wi * t * (double)v->sd_val[e];
                dd += a * t * (double)v->sd_val[e];
                cr += a * acc[(size_t)(e - e0) * nch + ch];
            }
        }
        c2[j] += dd + 2 * cr;
    }
}

void sopn_weighted_gram(const lux_venue *v, const double *gu, const double *w, double *K,
                        double *scratch, size_t len)
{
    enum { ROW_STACK = 512 };
    size_t k = v->s_rank, m = (size_t)v->nchannels * v->ncaches;
    double row[ROW_STACK];
    /* from the kept G = Uᵀ U and the rows whose weight is not the common one, or from
     * every row */
    double w0 = gu ? common_weight(w, m) : 0.0;
    if (gu)
        for (size_t i = 0; i < k * k; i++)
            K[i] = w0 * w0 * gu[i];
    else
        memset(K, 0, k * k * sizeof *K);
    gram_rows(v, w, w0, K, len >= k ? scratch : row, len / k);
}

int sopn_colnorms(const lux_venue *v, const double *w, double *c, double *scratch,
                  size_t len)
{
    return sopn_colnorms_gram(v, NULL, w, c, scratch, len);
}

int sopn_colnorms_gram(const lux_venue *v, const double *gu, const double *w, double *c,
                       double *scratch, size_t len)
{
    size_t k = v->s_rank, m = (size_t)v->nchannels * v->ncaches;
    enum { ROW_STACK = 512 };
    if (v->s_form != LUX_S_LOWRANK || k * k > len || (len - k * k < k && k > ROW_STACK))
        return 0;
    double *K = scratch, *rest = scratch + k * k;
    size_t nrest = len - k * k;
    sopn_weighted_gram(v, gu, w, K, rest, nrest);
    for (uint32_t j = 0; j < v->nlum; j++)
        c[j] = quad_lower(K, k, v->sb_C + (size_t)j * k);
    /* the direct part and its cross term, as many columns at a time as rest holds */
    uint32_t nch = v->nchannels;
    for (uint32_t j0 = 0; j0 < v->nlum;) {
        uint32_t j1 = j0;
        while (j1 < v->nlum && (size_t)(v->sd_ptr[j1 + 1] - v->sd_ptr[j0]) * nch <= nrest)
            j1++;
        if (j1 == j0) { /* one column's entries do not fit: one entry's acc at a time */
            double cr = 0, dd = 0;
            const float *cj = v->sb_C + (size_t)j0 * k;
            for (uint32_t ch = 0; ch < nch; ch++) {
                double t = nch == 1 ? 1.0 : (double)v->lum[j0].color[ch];
                for (uint32_t e = v->sd_ptr[j0]; e < v->sd_ptr[j0 + 1]; e++) {
                    size_t i = (size_t)ch * v->ncaches + v->sd_idx[e];
                    double wi = w ? w[i] : 1.0, a = wi * wi * t * (double)v->sd_val[e], uc = 0;
                    dd += a * t * (double)v->sd_val[e];
                    for (size_t q = 0; q < k; q++)
                        uc += (double)v->sb_U[q * m + i] * (double)cj[q];
                    cr += a * uc;
                }
            }
            c[j0] += dd + 2 * cr;
            j1 = j0 + 1;
        } else {
            direct_chunk(v, w, j0, j1, rest, c);
        }
        j0 = j1;
    }
    for (uint32_t j = 0; j < v->nlum; j++)
        c[j] = c[j] > 0 ? sqrt(c[j]) : 0.0;
    return 1;
}

/* Dot of the direct parts of columns a and b weighted by W² (their sorted entries merged). */
static double direct_dot(const lux_venue *v, const double *w, uint32_t a, uint32_t b)
{
    uint32_t nch = v->nchannels, nc = v->ncaches;
    double s = 0;
    for (uint32_t ch = 0; ch < nch; ch++) {
        double ta = nch == 1 ? 1.0 : (double)v->lum[a].color[ch];
        double tb = nch == 1 ? 1.0 : (double)v->lum[b].color[ch], sc = 0;
        uint32_t p = v->sd_ptr[a], q = v->sd_ptr[b];
        while (p < v->sd_ptr[a + 1] && q < v->sd_ptr[b + 1]) {
            uint32_t ip = v->sd_idx[p], iq = v->sd_idx[q];
            if (ip < iq) {
                p++;
            } else if (iq < ip) {
                q++;
            } else {
                double wi = w ? w[(size_t)ch * nc + ip] : 1.0;
                sc += wi * wi * (double)v->sd_val[p] * (double)v->sd_val[q];
                p++, q++;
            }
        }
        s += ta * tb * sc;
    }
    return s;
}

/* H + b k (k each) = Uᵀ W² Sd_{js[b]} for b in [b0, b1), one column of U at a time. */
static void direct_uh(const lux_venue *v, const double *w, const int *js, size_t b0,
                      size_t b1, double *H)
{
    size_t k = v->s_rank, m = (size_t)v->nchannels * v->ncaches, nc = v->ncaches;
    uint32_t nch = v->nchannels;
    for (size_t q = 0; q < k; q++) {
        const float *uq = v->sb_U + q * m;
        for (size_t b = b0; b < b1; b++) {
            uint32_t j = (uint32_t)js[b];
            double h = 0;
            for (uint32_t ch = 0; ch < nch; ch++) {
                double t = nch == 1 ? 1.0 : (double)v->lum[j].color[ch], hc = 0;
                for (uint32_t e = v->sd_ptr[j]; e < v->sd_ptr[j + 1]; e++) {
                    size_t i = (size_t)ch * nc + v->sd_idx[e];
                    double wi = w ? w[i] : 1.0;
                    hc += wi * wi * (double)v->sd_val[e] * (double)uq[i];
                }
                h += t * hc;
            }
            H[b * k + q] = h;
        }
    }
}

int sopn_gram_border(const lux_venue *v, const double *gu, const double *w, const int *js,
                     int nf, int c, double *G, size_t ldg, double *scratch, size_t len,
                     int fresh)
{
    size_t k = v->s_rank, nn = (size_t)nf + (size_t)c;
    if (v->s_form != LUX_S_LOWRANK || nf < 0 || c < 1 || k * k + k * (nn + 1) > len ||
        ldg < nn)
        return 0;
    double *K = scratch, *H = K + k * k, *KC = H + k * nn;
    /* K's rows gathered in the room after KC (or on the stack: len / k rows at a time) */
    if (fresh) {
        sopn_weighted_gram(v, gu, w, K, KC + k, len - (k * k + k * (nn + 1)));
        sopn_mirror(K, k);
    }
    direct_uh(v, w, js, 0, nn, H);
    for (size_t s = 0; s < (size_t)c; s++) {
        size_t b = (size_t)nf + s;
        const float *cb = v->sb_C + (size_t)js[b] * k;
        for (size_t p = 0; p < k; p++)
            KC[p] = lux_dot_fd(cb, K + p * k, k) + H[b * k + p];
        double *Gs = G + s * ldg;
        for (size_t a = 0; a <= b; a++) {
            const float *ca = v->sb_C + (size_t)js[a] * k;
            Gs[a] = lux_dot_fd(ca, KC, k) + lux_dot_fd(cb, H + a * k, k) +
                    direct_dot(v, w, (uint32_t)js[a], (uint32_t)js[b]);
        }
    }
    return 1;
}

void sopn_mirror(double *K, size_t k)
{
    for (size_t p = 0; p < k; p++)
        for (size_t q = 0; q < p; q++)
            K[q * k + p] = K[p * k + q];
}

int sopn_gram_cols(const lux_venue *v, const double *K, const double *w, const int *js,
                   int ns, int nold, double *G, size_t ldg, double *scratch, size_t len)
{
    return sopn_gram_cols_h(v, K, NULL, w, js, ns, nold, G, ldg, scratch, len);
}

LUX_CLONES int sopn_gram_cols_h(const lux_venue *v, const double *K, const double *Hw,
                                const double *w, const int *js, int ns, int nold, double *G,
                                size_t ldg, double *scratch, size_t len)
{
    size_t k = v->s_rank;
    size_t nn = (size_t)ns, n0 = nold > 0 ? (size_t)nold : 0;
    if (v->s_form != LUX_S_LOWRANK || ns < 1 || n0 > nn || 2 * k * nn > len || ldg < nn)
        return 0;
    double *KC = scratch, *H = scratch + len / 2; /* K c_b and Uᵀ W² Sd_b, k each */
    if (Hw != NULL) /* the kept factored Gram's */
        for (size_t b = n0; b < nn; b++)
            memcpy(H + b * k, Hw + (size_t)js[b] * k, k * sizeof *H);
    else
        direct_uh(v, w, js, n0, nn, H);
    for (size_t b = n0; b < nn; b++) { /* K c_b, K whole (sopn_mirror) */
        const float *cb = v->sb_C + (size_t)js[b] * k;
        for (size_t p = 0; p < k; p++)
            KC[b * k + p] = lux_dot_fd(cb, K + p * k, k);
    }
    for (size_t b = n0; b < nn; b++)
        for (size_t a = 0; a <= b; a++) {
            const float *ca = v->sb_C + (size_t)js[a] * k, *cb = v->sb_C + (size_t)js[b] * k;
            double g = lux_dot_fd(ca, KC + b * k, k) + lux_dot_fd(ca, H + b * k, k) +
                       lux_dot_fd(cb, H + a * k, k) +
                       direct_dot(v, w, (uint32_t)js[a], (uint32_t)js[b]);
            G[b * ldg + a] = G[a * ldg + b] = g;
        }
    return 1;
}

/* Column j's direct entry in row i (channel ch of cache c), 0 if none (indices ascend). */
static double direct_at(const lux_venue *v, uint32_t j, uint32_t c, uint32_t ch)
{
    uint32_t lo = sop_direct_from(v, j, c);
    if (lo == v->sd_ptr[j + 1] || v->sd_idx[lo] != c)
        return 0.0;
    return (v->nchannels == 1 ? 1.0 : (double)v->lum[j].color[ch]) * (double)v->sd_val[lo];
}

int sopn_gram_reweight(const lux_venue *v, const double *w, const double *w_old,
                       const int *is, int nis, const int *js, int ns, double *G, size_t ldg,
                       double *scratch, size_t len)
{
    enum { GS_MAX = 1024 };
    size_t k = v->s_rank, m = (size_t)v->nchannels * v->ncaches, nn = (size_t)ns;
    if (v->s_form != LUX_S_LOWRANK || ns < 0 || nn > GS_MAX || 2 * k * nn > len || ldg < nn ||
        k > 512)
        return 0;
    double *H = scratch + len / 2, u[512], sd[GS_MAX], sa[GS_MAX];
    for (int r = 0; r < nis; r++) {
        size_t i = (size_t)is[r];
        uint32_t c = (uint32_t)(i % v->ncaches), ch = (uint32_t)(i / v->ncaches);
        double wn = w ? w[i] : 1.0, wo = w_old ? w_old[i] : 1.0, d = (wn - wo) * (wn + wo);
        if (d == 0)
            continue;
        for (size_t q = 0; q < k; q++)
            u[q] = (double)v->sb_U[q * m + i];
        for (size_t b = 0; b < nn; b++) {
            uint32_t j = (uint32_t)js[b];
            sd[b] = direct_at(v, j, c, ch);
            sa[b] = sd[b] + lux_dot_fd(v->sb_C + (size_t)j * k, u, k);
            if (sd[b] != 0)
                for (size_t q = 0; q < k; q++)
                    H[b * k + q] += d * sd[b] * u[q];
        }
        for (size_t b = 0; b < nn; b++)
            for (size_t a = 0; a < nn; a++)
                G[b * ldg + a] += d * sa[a] * sa[b];
    }
    return 1;
}

void sopn_gram_cols_keep(const int *from, int keep, size_t k, double *G, size_t ldg,
                         double *scratch, size_t len)
{
    for (int b = 0; b < keep; b++) {
        size_t fb = (size_t)from[b], nb = (size_t)b; /* from[] ascends: fb >= nb */
        for (int a = 0; a < keep; a++)
            G[nb * ldg + (size_t)a] = G[fb * ldg + (size_t)from[a]];
        memmove(scratch + nb * k, scratch + fb * k, k * sizeof *scratch);
        memmove(scratch + len / 2 + nb * k, scratch + len / 2 + fb * k, k * sizeof *scratch);
    }
}

/* ---- the factored Gram kept for the current weights (sopn_state) ---- */

enum { ST_ALIGN = 64, ST_ROWS = 64, ST_UPDATE_ROWS = 1024, ST_UPDATES_MAX = 32 };

static size_t st_need(size_t bytes) { return (bytes + ST_ALIGN - 1) / ST_ALIGN * ST_ALIGN; }

size_t sopn_state_bytes(size_t m, size_t n, size_t k)
{
    size_t d = sizeof(double);
    return st_need(k * k * d) + 2 * st_need(k * n * d) + 4 * st_need(m * d) +
           3 * st_need(n * d) + st_need(3 * k * d) + st_need(k * d) +
           st_need(ST_ROWS * k * d);
}

void sopn_state_init(sopn_state *st, const lux_venue *v, void *mem)
{
    size_t m = (size_t)v->nchannels * v->ncaches, n = v->nlum, k = v->s_rank, d = sizeof(double);
    unsigned char *p = mem;
    memset(st, 0, sizeof *st);
    st->K = (double *)p, p += st_need(k * k * d);
    st->H = (double *)p, p += st_need(k * n * d);
    st->P = (double *)p, p += st_need(k * n * d);
    st->wg = (double *)p, p += st_need(m * d);
    st->ym = (double *)p, p += st_need(m * d);
    st->wb = (double *)p, p += st_need(m * d);
    st->atb = (double *)p, p += st_need(n * d);
    st->yk = (double *)p, p += st_need(3 * k * d);
    st->B = (double *)p, p += st_need(ST_ROWS * k * d);
    st->ax = (double *)p, p += st_need(n * d);
    st->ay = (double *)p, p += st_need(m * d);
    st->atd = (double *)p, p += st_need(n * d);
    st->yb = (double *)p;
    if (v->s_form != LUX_S_LOWRANK || k == 0)
        return;
    /* P_j = Uᵀ Sd_j: direct_uh with all weights 1, every column */
    for (uint32_t j0 = 0; j0 < n; j0 += 256) {
        int js[256];
        uint32_t cnt = n - j0 < 256 ? (uint32_t)n - j0 : 256;
        for (uint32_t s = 0; s < cnt; s++)
            js[s] = (int)(j0 + s);
        direct_uh(v, NULL, js, 0, cnt, st->P + (size_t)j0 * k);
    }
}

/* K (lower triangle) += d_r B_r B_rᵀ and H_j += d_r Sd_{i_r j} B_r for the nr rows rows[]
 * of one channel ch with ascending caches, B (row-major nr x k) their rows of U: each
 * column's direct entries are merged with the rows' caches from a binary search on.
 * K and B NULL: H (n) += Sdᵀ of d at those rows. */
LUX_CLONES static void st_rows_apply(const lux_venue *v, const uint32_t *rows,
                                     const double *d, size_t nr, uint32_t ch, const double *B,
                                     double *K, double *H)
{
    size_t k = v->s_rank, nc = v->ncaches;
    if (K != NULL)
        lower_update(K, k, B, d, nr);
    uint32_t c_lo = (uint32_t)(rows[0] % nc), c_hi = (uint32_t)(rows[nr - 1] % nc);
    for (uint32_t j = 0; j < v->nlum; j++) {
        uint32_t e = sop_direct_from(v, j, c_lo), end = v->sd_ptr[j + 1];
        size_t r = 0;
        double t = v->nchannels == 1 ? 1.0 : (double)v->lum[j].color[ch];
        double *Hj = B == NULL ? H : H + (size_t)j * k;
        while (e < end && v->sd_idx[e] <= c_hi && r < nr) {
            uint32_t ce = v->sd_idx[e], cr = (uint32_t)(rows[r] % nc);
            if (ce < cr) {
                e++;
            } else if (cr < ce) {
                r++;
            } else {
                double a = d[r] * t * (double)v->sd_val[e];
                if (B == NULL) {
                    H[j] += a;
                } else {
                    const double *b = B + r * k;
                    for (size_t q = 0; q < k; q++)
                        Hj[q] += a * b[q];
                }
                e++, r++;
            }
        }
    }
}

/* K and H += the rows with w_i² != ref_i² (ref NULL: w0 for every row), d = their
 * difference, in blocks of ST_ROWS rows of one channel gathered from U once. Returns how
 * many rows. */
static size_t st_rows(const lux_venue *v, const double *w, const double *ref, double w0,
                      double *K, double *H, double *Bp)
{
    size_t m = (size_t)v->nchannels * v->ncaches, k = v->s_rank, nc = v->ncaches, total = 0;
    double d[ST_ROWS];
    uint32_t rows[ST_ROWS];
    size_t per = ST_ROWS;
    size_t i = 0;
    while (i < m) {
        size_t nr = 0;
        uint32_t ch = (uint32_t)(i / nc);
        for (; i < m && nr < per && (uint32_t)(i / nc) == ch; i++) {
            double wi = w ? w[i] : 1.0, ri = ref ? ref[i] : w0, di = wi * wi - ri * ri;
            if (di != 0)
                d[nr] = di, rows[nr++] = (uint32_t)i;
        }
        if (nr == 0)
            continue;
        for (size_t q = 0; q < k; q++) {
            const float *uq = v->sb_U + q * m;
            for (size_t r = 0; r < nr; r++)
                Bp[r * k + q] = (double)uq[rows[r]];
        }
        st_rows_apply(v, rows, d, nr, ch, Bp, K, H);
        total += nr;
    }
    return total;
}

int sopn_state_update(sopn_state *st, const lux_venue *v, const double *gu, const double *w)
{
    size_t m = (size_t)v->nchannels * v->ncaches, n = v->nlum, k = v->s_rank;
    if (v->s_form != LUX_S_LOWRANK || k == 0)
        return 0;
    if (st->valid) {
        size_t nd = 0;
        for (size_t i = 0; i < m; i++)
            nd += (w ? w[i] : 1.0) != st->wg[i];
        if (nd == 0)
            return 1;
        if (nd <= ST_UPDATE_ROWS && st->updates < ST_UPDATES_MAX) {
            for (size_t p = 0; p < k; p++) /* the lower triangle takes the rows */
                for (size_t q = p + 1; q < k; q++)
                    st->K[p * k + q] = 0;
            st_rows(v, w, st->wg, 0.0, st->K, st->H, st->B);
            sopn_mirror(st->K, k);
            for (size_t i = 0; i < m; i++)
                st->wg[i] = w ? w[i] : 1.0;
            st->updates++, st->update_count++, st->atb_valid = 0;
            return 2;
        }
    }
    double w0 = gu ? common_weight(w, m) : 0.0;
    for (size_t i = 0; i < k * k; i++)
        st->K[i] = gu ? w0 * w0 * gu[i] : 0.0;
    for (size_t i = 0; i < k * n; i++)
        st->H[i] = w0 * w0 * st->P[i];
    st_rows(v, w, NULL, w0, st->K, st->H, st->B); /* no gu: w0 = 0, every row */
    sopn_mirror(st->K, k);
    for (size_t i = 0; i < m; i++)
        st->wg[i] = w ? w[i] : 1.0;
    st->valid = 1, st->updates = 0, st->fresh_count++, st->atb_valid = 0;
    return 3;
}

LUX_CLONES int sopn_state_gram_cols(sopn_state *st, const lux_venue *v, const double *gu,
                                    const double *w, const int *js, int nf, int c, double *G,
                                    size_t ldg, double *scratch, size_t len, int fresh)
{
    size_t k = v->s_rank, nn = (size_t)nf + (size_t)c;
    if (v->s_form != LUX_S_LOWRANK || k == 0 || nf < 0 || c < 1 || len < k ||
        ldg < nn)
        return 0;
    if (fresh || !st->valid)
        sopn_state_update(st, v, gu, w);
    double *KC = scratch;
    for (size_t s = 0; s < (size_t)c; s++) {
        size_t b = (size_t)nf + s;
        const float *cb = v->sb_C + (size_t)js[b] * k;
        const double *Hb = st->H + (size_t)js[b] * k;
        for (size_t p = 0; p < k; p++)
            KC[p] = lux_dot_fd(cb, st->K + p * k, k) + Hb[p];
        double *Gs = G + s * ldg;
        for (size_t a = 0; a <= b; a++) {
            const float *ca = v->sb_C + (size_t)js[a] * k;
            Gs[a] = lux_dot_fd(ca, KC, k) + lux_dot_fd(cb, st->H + (size_t)js[a] * k, k) +
                    direct_dot(v, w, (uint32_t)js[a], (uint32_t)js[b]);
        }
    }
    return 1;
}

/* y (k) = Uᵀ r over the rows with r_i != 0 only (a target's few painted rows), ST_ROWS
 * rows at a time, each column of U read at those rows once per block. */
LUX_CLONES static void ut_rows(const lux_venue *v, const double *r, double *y)
{
    size_t m = (size_t)v->nchannels * v->ncaches, k = v->s_rank, i = 0;
    uint32_t rows[ST_ROWS];
    memset(y, 0, k * sizeof *y);
    while (i < m) {
        size_t nr = 0;
        for (; i < m && nr < ST_ROWS; i++)
            if (r[i] != 0)
                rows[nr++] = (uint32_t)i;
        for (size_t q = 0; q < k && nr > 0; q++) {
            const float *uq = v->sb_U + q * m;
            double s = 0;
            for (size_t t = 0; t < nr; t++)
                s += (double)uq[rows[t]] * r[rows[t]];
            y[q] += s;
        }
    }
}

/* atd (n) and yb (k) from the kept wb to W² b by the rows that differ, in blocks of ST_ROWS
 * rows of one channel: yb += d_i u_i, atd_j += d_i Sd_ij (the luminaires lighting cache i
 * directly), d_i = w_i² b_i - wb_i; wb then holds W² b. */
static void atb_rows(sopn_state *st, const lux_venue *v, const double *w, const double *b)
{
    size_t m = (size_t)v->nchannels * v->ncaches, k = v->s_rank, nc = v->ncaches, i = 0;
    double d[ST_ROWS];
    uint32_t rows[ST_ROWS];
    while (i < m) {
        size_t nr = 0;
        uint32_t ch = (uint32_t)(i / nc);
        for (; i < m && nr < ST_ROWS && (uint32_t)(i / nc) == ch; i++) {
            double wbi = (w ? w[i] * w[i] : 1.0) * b[i];
            if (wbi != st->wb[i])
                d[nr] = wbi - st->wb[i], rows[nr++] = (uint32_t)i, st->wb[i] = wbi;
        }
        if (nr == 0)
            continue;
        for (size_t q = 0; q < k; q++) {
            const float *uq = v->sb_U + q * m;
            double s = 0;
            for (size_t r = 0; r < nr; r++)
                s += (double)uq[rows[r]] * d[r];
            st->yb[q] += s;
        }
        st_rows_apply(v, rows, d, nr, ch, NULL, NULL, st->atd);
    }
}

LUX_CLONES int sopn_state_gradient(sopn_state *st, const lux_venue *v, const double *gu,
                                   const double *w, const double *b, const double *x,
                                   double *g, int fresh)
{
    size_t m = (size_t)v->nchannels * v->ncaches, n = v->nlum, k = v->s_rank;
    if (v->s_form != LUX_S_LOWRANK || k == 0)
        return 0;
    if (fresh || !st->valid)
        sopn_state_update(st, v, gu, w);
    double *cx = st->yk, *hx = cx + k, *kcx = hx + k;
    int same = st->atb_valid; /* fresh: W² b as the kept Sᵀ W² b's, row by row? */
    size_t nd = 0, nz = 0;
    for (size_t i = 0; fresh && same && i < m; i++)
        same = (w ? w[i] * w[i] : 1.0) * b[i] == st->wb[i];
    for (size_t i = 0; !same && i < m; i++) {
        double wbi = (w ? w[i] * w[i] : 1.0) * b[i];
        nd += wbi != st->wb[i], nz += wbi != 0;
    }
    if (!same && nd == 0 && st->wb_kept) {
        same = 1; /* new weights, but W² b as kept (the weights changed where b is 0) */
    } else if (!same && st->yb_valid && nd <= ST_UPDATE_ROWS && nd <= m / 8 &&
        st->yb_updates < ST_UPDATES_MAX) { /* a few rows of W² b changed: by those rows */
        atb_rows(st, v, w, b);
        st->yb_updates++, st->atb_update_count++;
    } else if (!same) { /* Sᵀ W² b = Sdᵀ W² b + Cᵀ (Uᵀ W² b) */
        for (size_t i = 0; i < m; i++)
            st->wb[i] = st->ym[i] = (w ? w[i] * w[i] : 1.0) * b[i];
        st->yb_valid = nz <= m / 8, st->yb_updates = 0, st->atb_fresh_count++;
        st->wb_kept = 1;
        if (!st->yb_valid) { /* most rows: one streaming pass over U */
            sop_light_t(v, SOP_ALL, st->ym, st->atb);
        } else {            /* a few painted rows: U read at those rows only */
            sop_light_t(v, SOP_DIRECT, st->ym, st->atd);
            ut_rows(v, st->ym, st->yb);
        }
    }
    if (!same && st->yb_valid)
        for (size_t j = 0; j < n; j++)
            st->atb[j] = st->atd[j] + lux_dot_fd(v->sb_C + j * k, st->yb, k);
    st->atb_valid = 1;
    memset(cx, 0, 2 * k * sizeof *cx);
    for (size_t j = 0; j < n; j++) {
        if (x[j] == 0)
            continue;
        const float *cj = v->sb_C + j * k;
        const double *Hj = st->H + j * k;
        for (size_t q = 0; q < k; q++) {
            cx[q] += x[j] * (double)cj[q];
            hx[q] += x[j] * Hj[q];
        }
    }
    for (size_t p = 0; p < k; p++) {
        double s = 0;
        const double *Kp = st->K + p * k;
        for (size_t q = 0; q < k; q++)
            s += Kp[q] * cx[q];
        kcx[p] = s + hx[p]; /* K C x + H x: what every c_j meets */
    }
    /* the direct part: Sdᵀ W² Sd x */
    sop_light(v, SOP_DIRECT, x, st->ym);
    for (size_t i = 0; i < m; i++)
        st->ym[i] *= w ? w[i] * w[i] : 1.0;
    sop_light_t(v, SOP_DIRECT, st->ym, g);
    for (size_t j = 0; j < n; j++) {
        const float *cj = v->sb_C + j * k;
        const double *Hj = st->H + j * k;
        double s = lux_dot_fd(cj, kcx, k);
        for (size_t q = 0; q < k; q++)
            s += Hj[q] * cx[q];
        g[j] = st->atb[j] - g[j] - s;
    }
    return 1;
}

int sopn_state_colnorms(sopn_state *st, const lux_venue *v, const double *gu, const double *w,
                        double *c)
{
    size_t k = v->s_rank, nc = v->ncaches;
    uint32_t nch = v->nchannels;
    if (sopn_state_update(st, v, gu, w) == 0)
        return 0;
    for (uint32_t j = 0; j < v->nlum; j++) {
        const float *cj = v->sb_C + (size_t)j * k;
        double dd = 0;
        for (uint32_t ch = 0; ch < nch; ch++) {
            double t = nch == 1 ? 1.0 : (double)v->lum[j].color[ch], s = 0;
            for (uint32_t e = v->sd_ptr[j]; e < v->sd_ptr[j + 1]; e++) {
                double wi = w ? w[(size_t)ch * nc + v->sd_idx[e]] : 1.0,
                       a = wi * (double)v->sd_val[e];
                s += a * a;
            }
            dd += t * t * s;
        }
        double q = quad_lower(st->K, k, cj) + 2.0 * lux_dot_fd(cj, st->H + (size_t)j * k, k);
        c[j] = dd + q > 0 ? sqrt(dd + q) : 0.0;
    }
    return 1;
}

static int sop_colnorms(const void *ctx, const double *w, double *c, double *scratch,
                        size_t len)
{
    const sopn_ctx *g = ctx;
    (void)scratch, (void)len;
    return sopn_state_colnorms(g->st, g->v, g->gu, w, c);
}

static int sop_gram_cols(const void *ctx, const double *w, const int *js, int nf, int c,
                         double *G, size_t ldg, double *scratch, size_t len, int fresh)
{
    const sopn_ctx *g = ctx;
    return sopn_state_gram_cols(g->st, g->v, g->gu, w, js, nf, c, G, ldg, scratch, len, fresh);
}

static int sop_gradient(const void *ctx, const double *w, const double *b, const double *x,
                        double *gr, int fresh)
{
    const sopn_ctx *g = ctx;
    return sopn_state_gradient(g->st, g->v, g->gu, w, b, x, gr, fresh);
}

/* apply through the state: the pair (x, S x) is kept for sopn_state_light */
static void sop_apply(const void *ctx, const double *x, double *y)
{
    const sopn_ctx *g = ctx;
    sopn_state *st = g->st;
    size_t m = (size_t)g->v->nchannels * g->v->ncaches, n = g->v->nlum;
    op_apply(g->v, x, y);
    memcpy(st->ax, x, n * sizeof *x);
    memcpy(st->ay, y, m * sizeof *y);
    st->ay_valid = 1;
}

int sopn_state_light(const sopn_state *st, const lux_venue *v, const double *x, double *y)
{
    size_t m = (size_t)v->nchannels * v->ncaches, n = v->nlum;
    if (!st->ay_valid || memcmp(st->ax, x, n * sizeof *x) != 0)
        return 0;
    memcpy(y, st->ay, m * sizeof *y);
    return 1;
}

void sopn_operator_state(sopn_ctx *ctx, const lux_venue *v, const double *gu,
                         sopn_state *st, nnls_operator *op)
{
    sopn_operator_gram(ctx, v, gu, op);
    ctx->st = st;
    op->apply = sop_apply;
    op->colnorms = sop_colnorms;
    op->gram_cols = sop_gram_cols;
    op->gradient = sop_gradient;
}
