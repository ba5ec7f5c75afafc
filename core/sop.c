/* E = S x in both forms of S (core/sop.h). No allocation: every product is formed in
 * the caller's output, scratch-free (the rank-k products go one factor column at a
 * time: E += U_p (C_p . x), g += C_p^T (U_p . r)). */
#include "sop.h"

#include <string.h>

static size_t sop_m(const lux_venue *v) { return (size_t)v->nchannels * v->ncaches; }

/* Colour weight of luminaire j on channel c for the single-channel direct part. */
static double sop_tint(const lux_venue *v, uint32_t j, uint32_t c)
{
    return v->nchannels == 1 ? 1.0 : (double)v->lum[j].color[c];
}

/* ---- dense form ---- */

/* Rows [i0, i1) of E (+)= sign * A x for a dense float column-major A (E indexed from
 * i0). */
static void dense_light(const float *A, size_t m, uint32_t n, double sign, const double *x,
                        size_t i0, size_t i1, double *E)
{
    for (uint32_t j = 0; j < n; j++) {
        if (x[j] == 0)
            continue;
        const float *col = A + (size_t)j * m + i0;
        double a = sign * x[j];
        for (size_t i = 0; i < i1 - i0; i++)
            E[i] += a * (double)col[i];
    }
}

/* g (+)= sign * A^T r. */
static void dense_light_t(const float *A, size_t m, uint32_t n, double sign, const double *r,
                          double *g)
{
    for (uint32_t j = 0; j < n; j++) {
        const float *col = A + (size_t)j * m;
        double s = 0;
        for (size_t i = 0; i < m; i++)
            s += (double)col[i] * r[i];
        g[j] += sign * s;
    }
}

/* ---- low-rank form ---- */

/* First entry of column j's direct part at cache >= c0 (the indices ascend). */
static uint32_t sd_from(const lux_venue *v, uint32_t j, size_t c0)
{
    uint32_t lo = v->sd_ptr[j], hi = v->sd_ptr[j + 1];
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (v->sd_idx[mid] < c0)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* Rows [i0, i1) of E += Sd x (E indexed from i0). */
static void sd_light(const lux_venue *v, const double *x, size_t i0, size_t i1, double *E)
{
    size_t nc = v->ncaches;
    for (uint32_t c = 0; c < v->nchannels; c++) {
        size_t r0 = (size_t)c * nc, lo = i0 > r0 ? i0 - r0 : 0, hi = i1 - r0;
        if (i1 <= r0 || i0 >= r0 + nc)
            continue;
        hi = hi < nc ? hi : nc;
        size_t off = r0 - i0 + lo; /* E[off + cache - lo] is row r0 + cache */
        int whole = lo == 0 && hi == nc;
        for (uint32_t j = 0; j < v->nlum; j++) {
            double a = x[j] * sop_tint(v, j, c);
            if (a == 0)
                continue;
            for (uint32_t p = whole ? v->sd_ptr[j] : sd_from(v, j, lo);
                 p < v->sd_ptr[j + 1] && v->sd_idx[p] < hi; p++)
                E[off + (v->sd_idx[p] - lo)] += a * (double)v->sd_val[p];
        }
    }
}

static void sd_light_t(const lux_venue *v, const double *r, double *g)
{
    uint32_t nc = v->ncaches;
    for (uint32_t j = 0; j < v->nlum; j++) {
        double s = 0;
        for (uint32_t c = 0; c < v->nchannels; c++) {
            double t = sop_tint(v, j, c), sc = 0;
            if (t == 0)
                continue;
            const double *rc = r + (size_t)c * nc;
            for (uint32_t p = v->sd_ptr[j]; p < v->sd_ptr[j + 1]; p++)
                sc += (double)v->sd_val[p] * rc[v->sd_idx[p]];
            s += t * sc;
        }
        g[j] += s;
    }
}

/* Rows [i0, i1) of E += U (C x) (E indexed from i0). */
static void sb_light(const lux_venue *v, const double *x, size_t i0, size_t i1, double *E)
{
    size_t m = sop_m(v);
    uint32_t k = v->s_rank;
    for (uint32_t p = 0; p < k; p++) {
        double t = 0;
        for (uint32_t j = 0; j < v->nlum; j++)
            t += (double)v->sb_C[(size_t)j * k + p] * x[j];
        if (t == 0)
            continue;
        const float *u = v->sb_U + (size_t)p * m + i0;
        for (size_t i = 0; i < i1 - i0; i++)
            E[i] += t * (double)u[i];
    }
}

static void sb_light_t(const lux_venue *v, const double *r, double *g)
{
    size_t m = sop_m(v);
    uint32_t k = v->s_rank;
    for (uint32_t p = 0; p < k; p++) {
        const float *u = v->sb_U + (size_t)p * m;
        double w = 0;
        for (size_t i = 0; i < m; i++)
            w += (double)u[i] * r[i];
        for (uint32_t j = 0; j < v->nlum; j++)
            g[j] += (double)v->sb_C[(size_t)j * k + p] * w;
    }
}

/* ---- the contract ---- */

/* Rows [i0, i1) of the part of S times x into E (indexed from i0). */
static void light_rows(const lux_venue *v, sop_part part, const double *x, size_t i0,
                       size_t i1, double *E)
{
    size_t m = sop_m(v);
    memset(E, 0, (i1 - i0) * sizeof *E);
    if (v->s_form == LUX_S_LOWRANK) {
        if (part != SOP_BOUNCED)
            sd_light(v, x, i0, i1, E);
        if (part != SOP_DIRECT)
            sb_light(v, x, i0, i1, E);
        return;
    }
    if (part == SOP_DIRECT) {
        if (v->S_direct)
            dense_light(v->S_direct, m, v->nlum, 1.0, x, i0, i1, E);
        return;
    }
    dense_light(v->S, m, v->nlum, 1.0, x, i0, i1, E);
    if (part == SOP_BOUNCED && v->S_direct)
        dense_light(v->S_direct, m, v->nlum, -1.0, x, i0, i1, E);
}

void sop_light(const lux_venue *v, sop_part part, const double *x, double *E)
{
    light_rows(v, part, x, 0, sop_m(v), E);
}

void sop_light_f(const lux_venue *v, sop_part part, const double *x, float *E)
{
    enum { CHUNK = 2048 };
    double buf[CHUNK];
    size_t m = sop_m(v);
    for (size_t i0 = 0; i0 < m; i0 += CHUNK) {
        size_t i1 = m - i0 < CHUNK ? m : i0 + CHUNK;
        light_rows(v, part, x, i0, i1, buf);
        for (size_t i = i0; i < i1; i++)
            E[i] = (float)buf[i - i0];
    }
}

void sop_light_t(const lux_venue *v, sop_part part, const double *r, double *g)
{
    size_t m = sop_m(v);
    memset(g, 0, (size_t)v->nlum * sizeof *g);
    if (v->s_form == LUX_S_LOWRANK) {
        if (part != SOP_BOUNCED)
            sd_light_t(v, r, g);
        if (part != SOP_DIRECT)
            sb_light_t(v, r, g);
        return;
    }
    if (part == SOP_DIRECT) {
        if (v->S_direct)
            dense_light_t(v->S_direct, m, v->nlum, 1.0, r, g);
        return;
    }
    dense_light_t(v->S, m, v->nlum, 1.0, r, g);
    if (part == SOP_BOUNCED && v->S_direct)
        dense_light_t(v->S_direct, m, v->nlum, -1.0, r, g);
}

void sop_column(const lux_venue *v, sop_part part, uint32_t j, double *col)
{
    size_t m = sop_m(v);
    memset(col, 0, m * sizeof *col);
    if (v->s_form == LUX_S_LOWRANK) {
        if (part != SOP_BOUNCED)
            for (uint32_t c = 0; c < v->nchannels; c++) {
                double t = sop_tint(v, j, c);
                double *cc = col + (size_t)c * v->ncaches;
                for (uint32_t p = v->sd_ptr[j]; p < v->sd_ptr[j + 1]; p++)
                    cc[v->sd_idx[p]] += t * (double)v->sd_val[p];
            }
        if (part != SOP_DIRECT) {
            uint32_t k = v->s_rank;
            for (uint32_t p = 0; p < k; p++) {
                double t = (double)v->sb_C[(size_t)j * k + p];
                const float *u = v->sb_U + (size_t)p * m;
                if (t != 0)
                    for (size_t i = 0; i < m; i++)
                        col[i] += t * (double)u[i];
            }
        }
        return;
    }
    const float *S = part == SOP_DIRECT ? v->S_direct : v->S;
    if (S == NULL)
        return;
    const float *s = S + (size_t)j * m;
    const float *d = part == SOP_BOUNCED && v->S_direct ? v->S_direct + (size_t)j * m : NULL;
    for (size_t i = 0; i < m; i++)
        col[i] = (double)s[i] - (d ? (double)d[i] : 0.0);
}

size_t sop_bytes(const lux_venue *v)
{
    size_t m = sop_m(v), n = v->nlum;
    if (v->s_form == LUX_S_LOWRANK) {
        size_t nnz = v->sd_ptr ? v->sd_ptr[n] : 0, k = v->s_rank;
        return (n + 1) * sizeof(uint32_t) + nnz * (sizeof(uint32_t) + sizeof(float)) +
               (m * k + k * n) * sizeof(float);
    }
    return m * n * sizeof(float) * ((v->S ? 1u : 0u) + (v->S_direct ? 1u : 0u));
}
