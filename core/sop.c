/* E = S x in both forms of S (core/sop.h). No allocation: every product is formed in
 * the caller's output, scratch-free (the rank-k products go one factor column at a
 * time: E += U_p (C_p . x), g += C_p^T (U_p . r)). */
#include "sop.h"

#include <string.h>

#include "simd.h"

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

uint32_t sop_direct_from(const lux_venue *v, uint32_t j, size_t c0)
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
            for (uint32_t p = whole ? v->sd_ptr[j] : sop_direct_from(v, j, lo);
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

/* The rank-k products stream U once, in blocks of SOP_ROWS rows, with the k-vector they
 * need (C x, or U^T r so far) in a stack chunk of SOP_KCH basis columns: each entry of U
 * is read once per product, from cache, and C row by row (its columns are contiguous). */
enum { SOP_ROWS = 512, SOP_KCH = 128, SOP_BATCH = 32, SOP_BLOCKED = 16, SOP_RGROUP = 32,
       SOP_RKCH = 64 };

static size_t min_z(size_t a, size_t b) { return a < b ? a : b; }

/* e[0..rn) += sum_q t[q] u_q[0..rn) for the pc basis columns u_q = u0 + q * m. */
LUX_CLONES static void sb_axpy_block(const float *u0, size_t m, const double *t, uint32_t pc,
                                     size_t rn, double *e)
{
    uint32_t q = 0;
    for (; q + 4 <= pc; q += 4) {
        const float *a = u0 + (size_t)q * m, *b = a + m, *c = b + m, *d = c + m;
        double ta = t[q], tb = t[q + 1], tc = t[q + 2], td = t[q + 3];
        lux_v4d va = lux_set4(ta), vb = lux_set4(tb), vc = lux_set4(tc), vd = lux_set4(td);
        size_t i = 0;
        for (; i + 4 <= rn; i += 4)
            lux_st4(e + i, lux_ld4(e + i) + ((va * lux_ld4f(a + i) + vb * lux_ld4f(b + i)) +
                                             (vc * lux_ld4f(c + i) + vd * lux_ld4f(d + i))));
        for (; i < rn; i++)
            e[i] += (ta * (double)a[i] + tb * (double)b[i]) +
                    (tc * (double)c[i] + td * (double)d[i]);
    }
    for (; q < pc; q++) {
        const float *a = u0 + (size_t)q * m;
        double ta = t[q];
        lux_v4d va = lux_set4(ta);
        size_t i = 0;
        for (; i + 4 <= rn; i += 4)
            lux_st4(e + i, lux_ld4(e + i) + va * lux_ld4f(a + i));
        for (; i < rn; i++)
            e[i] += ta * (double)a[i];
    }
}

/* w[0..pc) += u_q[0..rn) . r for the pc basis columns u_q = u0 + q * m. */
LUX_CLONES static void sb_dot_block(const float *u0, size_t m, const double *r, uint32_t pc,
                                    size_t rn, double *w)
{
    uint32_t q = 0;
    for (; q + 4 <= pc; q += 4) {
        const float *a = u0 + (size_t)q * m, *b = a + m, *c = b + m, *d = c + m;
        lux_v4d sa = lux_set4(0), sb = sa, sc = sa, sd = sa;
        size_t i = 0;
        for (; i + 4 <= rn; i += 4) {
            lux_v4d ri = lux_ld4(r + i);
            sa += lux_ld4f(a + i) * ri;
            sb += lux_ld4f(b + i) * ri;
            sc += lux_ld4f(c + i) * ri;
            sd += lux_ld4f(d + i) * ri;
        }
        double ta = lux_hsum4(sa), tb = lux_hsum4(sb), tc = lux_hsum4(sc), td = lux_hsum4(sd);
        for (; i < rn; i++) {
            ta += (double)a[i] * r[i];
            tb += (double)b[i] * r[i];
            tc += (double)c[i] * r[i];
            td += (double)d[i] * r[i];
        }
        w[q] += ta, w[q + 1] += tb, w[q + 2] += tc, w[q + 3] += td;
    }
    for (; q < pc; q++)
        w[q] += lux_dot_fd(u0 + (size_t)q * m, r, rn);
}

/* Rows [i0, i1) of E += U (C x) (E indexed from i0). */
static void sb_light(const lux_venue *v, const double *x, size_t i0, size_t i1, double *E)
{
    size_t m = sop_m(v);
    uint32_t k = v->s_rank;
    double t[SOP_KCH];
    for (uint32_t p0 = 0; p0 < k; p0 += SOP_KCH) {
        uint32_t pc = k - p0 < SOP_KCH ? k - p0 : SOP_KCH;
        memset(t, 0, pc * sizeof *t);
        for (uint32_t j = 0; j < v->nlum; j++) {
            if (x[j] == 0)
                continue;
            const float *c = v->sb_C + (size_t)j * k + p0;
            double xj = x[j];
            for (uint32_t q = 0; q < pc; q++)
                t[q] += (double)c[q] * xj;
        }
        for (size_t r0 = i0; r0 < i1; r0 += SOP_ROWS)
            sb_axpy_block(v->sb_U + (size_t)p0 * m + r0, m, t, pc, min_z(SOP_ROWS, i1 - r0),
                          E + (r0 - i0));
    }
}

static void sb_light_t(const lux_venue *v, const double *r, double *g)
{
    size_t m = sop_m(v);
    uint32_t k = v->s_rank;
    double w[SOP_KCH];
    for (uint32_t p0 = 0; p0 < k; p0 += SOP_KCH) {
        uint32_t pc = k - p0 < SOP_KCH ? k - p0 : SOP_KCH;
        memset(w, 0, pc * sizeof *w);
        for (size_t r0 = 0; r0 < m; r0 += SOP_ROWS) /* w = U^T r, a block of rows at a time */
            sb_dot_block(v->sb_U + (size_t)p0 * m + r0, m, r + r0, pc, min_z(SOP_ROWS, m - r0),
                         w);
        for (uint32_t j = 0; j < v->nlum; j++) { /* g += C^T w */
            const float *c = v->sb_C + (size_t)j * k + p0;
            double s = 0;
            for (uint32_t q = 0; q < pc; q++)
                s += (double)c[q] * w[q];
            g[j] += s;
        }
    }
}

/* cols[s] += U c_{js[s]} for s < cnt (<= SOP_BATCH), a block of rows at a time so that the
 * block of U is read from cache by every column of the batch. A batch of at least
 * SOP_BLOCKED columns goes four at a time against eight rows (a register block of 2 x 4
 * accumulators over the chunk of basis columns: each float of U converts once per four
 * columns, each output entry is loaded and stored once per chunk); a smaller one column
 * by column, which streams U's columns in order (faster for few columns: Sibenik 2,000,
 * 8 columns 24 ms that way, 33 ms blocked; 64 columns 195 ms that way, 130 ms blocked). */
LUX_CLONES static void sb_columns(const lux_venue *v, const uint32_t *js, uint32_t cnt,
                                  double *cols, size_t ld)
{
    size_t m = sop_m(v);
    uint32_t k = v->s_rank;
    double t[SOP_BATCH][SOP_KCH];
    for (size_t r0 = 0; r0 < m; r0 += SOP_ROWS) {
        size_t rn = min_z(SOP_ROWS, m - r0);
        for (uint32_t p0 = 0; p0 < k; p0 += SOP_KCH) {
            uint32_t pc = k - p0 < SOP_KCH ? k - p0 : SOP_KCH;
            for (uint32_t s = 0; s < cnt; s++) {
                const float *c = v->sb_C + (size_t)js[s] * k + p0;
                for (uint32_t q = 0; q < pc; q++)
                    t[s][q] = c[q];
            }
            const float *u0 = v->sb_U + (size_t)p0 * m + r0;
            uint32_t s = 0;
            for (; cnt >= SOP_BLOCKED && s + 4 <= cnt; s += 4) {
                double *e0 = cols + s * ld + r0, *e1 = e0 + ld, *e2 = e1 + ld, *e3 = e2 + ld;
                const double *t0 = t[s], *t1 = t[s + 1], *t2 = t[s + 2], *t3 = t[s + 3];
                size_t i = 0;
                for (; i + 8 <= rn; i += 8) {
                    lux_v4d a0 = lux_set4(0), b0 = a0, a1 = a0, b1 = a0, a2 = a0, b2 = a0,
                            a3 = a0, b3 = a0;
                    for (uint32_t q = 0; q < pc; q++) {
                        const float *uq = u0 + (size_t)q * m + i;
                        lux_v4d ua = lux_ld4f(uq), ub = lux_ld4f(uq + 4), x;
                        x = lux_set4(t0[q]), a0 += x * ua, b0 += x * ub;
                        x = lux_set4(t1[q]), a1 += x * ua, b1 += x * ub;
                        x = lux_set4(t2[q]), a2 += x * ua, b2 += x * ub;
                        x = lux_set4(t3[q]), a3 += x * ua, b3 += x * ub;
                    }
                    lux_st4(e0 + i, lux_ld4(e0 + i) + a0), lux_st4(e0 + i + 4, lux_ld4(e0 + i + 4) + b0);
                    lux_st4(e1 + i, lux_ld4(e1 + i) + a1), lux_st4(e1 + i + 4, lux_ld4(e1 + i + 4) + b1);
                    lux_st4(e2 + i, lux_ld4(e2 + i) + a2), lux_st4(e2 + i + 4, lux_ld4(e2 + i + 4) + b2);
                    lux_st4(e3 + i, lux_ld4(e3 + i) + a3), lux_st4(e3 + i + 4, lux_ld4(e3 + i + 4) + b3);
                }
                for (; i < rn; i++) { /* the block's last rows */
                    double x0 = 0, x1 = 0, x2 = 0, x3 = 0;
                    for (uint32_t q = 0; q < pc; q++) {
                        double u = (double)u0[(size_t)q * m + i];
                        x0 += t0[q] * u, x1 += t1[q] * u, x2 += t2[q] * u, x3 += t3[q] * u;
                    }
                    e0[i] += x0, e1[i] += x1, e2[i] += x2, e3[i] += x3;
                }
            }
            for (; s < cnt; s++) /* the batch's last columns, one at a time */
                sb_axpy_block(u0, m, t[s], pc, rn, cols + s * ld + r0);
        }
    }
}

/* The direct part of column j into col (+=). */
static void sd_column(const lux_venue *v, uint32_t j, double *col)
{
    for (uint32_t c = 0; c < v->nchannels; c++) {
        double t = sop_tint(v, j, c);
        double *cc = col + (size_t)c * v->ncaches;
        for (uint32_t p = v->sd_ptr[j]; p < v->sd_ptr[j + 1]; p++)
            cc[v->sd_idx[p]] += t * (double)v->sd_val[p];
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
    sop_columns(v, part, &j, 1, col, sop_m(v));
}

void sop_columns(const lux_venue *v, sop_part part, const uint32_t *js, uint32_t cnt,
                 double *cols, size_t ld)
{
    size_t m = sop_m(v);
    for (uint32_t s = 0; s < cnt; s++)
        memset(cols + s * ld, 0, m * sizeof *cols);
    if (v->s_form == LUX_S_LOWRANK) {
        for (uint32_t s = 0; s < cnt && part != SOP_BOUNCED; s++)
            sd_column(v, js[s], cols + s * ld);
        for (uint32_t s0 = 0; s0 < cnt && part != SOP_DIRECT && v->s_rank > 0; s0 += SOP_BATCH)
            sb_columns(v, js + s0, cnt - s0 < SOP_BATCH ? cnt - s0 : SOP_BATCH,
                       cols + s0 * ld, ld);
        return;
    }
    const float *S = part == SOP_DIRECT ? v->S_direct : v->S;
    if (S == NULL)
        return;
    for (uint32_t t = 0; t < cnt; t++) {
        const float *s = S + (size_t)js[t] * m;
        const float *d =
            part == SOP_BOUNCED && v->S_direct ? v->S_direct + (size_t)js[t] * m : NULL;
        double *col = cols + t * ld;
        for (size_t i = 0; i < m; i++)
            col[i] = (double)s[i] - (d ? (double)d[i] : 0.0);
    }
}

/* R's rows s0 .. s0 + nr (nr <= SOP_RGROUP) += their bounced part U_rows C, the rows of U
 * gathered SOP_RKCH basis columns at a time (zero-padded to whole quads), then every pair
 * of columns of C (in L1 while the group's row quads read it) times each quad of rows:
 * C streams from memory once per group of rows. */
LUX_CLONES static void rows_bounced(const lux_venue *v, const uint32_t *is, uint32_t nr,
                                    double *R, size_t ld)
{
    size_t m = sop_m(v), k = v->s_rank, n = v->nlum;
    double ub[SOP_RGROUP * SOP_RKCH];
    for (size_t p0 = 0; p0 < k; p0 += SOP_RKCH) {
        size_t pc = min_z(SOP_RKCH, k - p0), nq = (nr + 3) / 4;
        memset(ub, 0, sizeof ub);
        for (size_t q = 0; q < pc; q++) {
            const float *uq = v->sb_U + (p0 + q) * m;
            for (uint32_t r = 0; r < nr; r++)
                ub[r * SOP_RKCH + q] = (double)uq[is[r]];
        }
        for (size_t j = 0; j < n; j += 2) {
            size_t j1 = j + 1 < n ? j + 1 : j;
            const float *c0 = v->sb_C + j * k + p0, *c1 = v->sb_C + j1 * k + p0;
            for (size_t g = 0; g < nq; g++) {
                /* a 4 x 2 register block over the chunk: each float of C read converts
                   once for four rows (written out here, so it is compiled for the clone) */
                const double *u0 = ub + g * 4 * SOP_RKCH, *u1 = u0 + SOP_RKCH,
                             *u2 = u1 + SOP_RKCH, *u3 = u2 + SOP_RKCH;
                lux_v4d a00 = lux_set4(0), a01 = a00, a10 = a00, a11 = a00, a20 = a00,
                        a21 = a00, a30 = a00, a31 = a00;
                size_t q = 0;
                for (; q + 4 <= pc; q += 4) {
                    lux_v4d x0 = lux_ld4f(c0 + q), x1 = lux_ld4f(c1 + q), u;
                    u = lux_ld4(u0 + q), a00 += u * x0, a01 += u * x1;
                    u = lux_ld4(u1 + q), a10 += u * x0, a11 += u * x1;
                    u = lux_ld4(u2 + q), a20 += u * x0, a21 += u * x1;
                    u = lux_ld4(u3 + q), a30 += u * x0, a31 += u * x1;
                }
                double out[4][2] = {{lux_hsum4(a00), lux_hsum4(a01)},
                                    {lux_hsum4(a10), lux_hsum4(a11)},
                                    {lux_hsum4(a20), lux_hsum4(a21)},
                                    {lux_hsum4(a30), lux_hsum4(a31)}};
                for (; q < pc; q++)
                    for (size_t r = 0; r < 4; r++) {
                        out[r][0] += u0[r * SOP_RKCH + q] * (double)c0[q];
                        out[r][1] += u0[r * SOP_RKCH + q] * (double)c1[q];
                    }
                for (size_t r = g * 4; r < g * 4 + 4 && r < nr; r++) {
                    R[r * ld + j] += out[r - g * 4][0];
                    if (j1 != j)
                        R[r * ld + j1] += out[r - g * 4][1];
                }
            }
        }
    }
}

/* The direct part of rows is[0..cnt) (ascending) of a low-rank S into R: per column one
 * binary search per run of rows in one channel, then its entries merged with the rows'
 * caches (not a search per row and column). */
static void rows_direct_merged(const lux_venue *v, const uint32_t *is, uint32_t cnt,
                               double *R, size_t ld)
{
    size_t nc = v->ncaches;
    for (uint32_t s = 0; s < cnt; s++)
        memset(R + s * ld, 0, v->nlum * sizeof *R);
    for (uint32_t s0 = 0, s1; s0 < cnt; s0 = s1) {
        uint32_t ch = (uint32_t)(is[s0] / nc);
        for (s1 = s0 + 1; s1 < cnt && is[s1] / nc == ch; s1++)
            ;
        uint32_t c_lo = (uint32_t)(is[s0] % nc), c_hi = (uint32_t)(is[s1 - 1] % nc);
        for (uint32_t j = 0; j < v->nlum; j++) {
            uint32_t e = sop_direct_from(v, j, c_lo), end = v->sd_ptr[j + 1], s = s0;
            while (e < end && v->sd_idx[e] <= c_hi && s < s1) {
                uint32_t ce = v->sd_idx[e], cr = (uint32_t)(is[s] % nc);
                if (ce < cr) {
                    e++;
                } else if (cr < ce) {
                    s++;
                } else {
                    R[s * ld + j] = sop_tint(v, j, ch) * (double)v->sd_val[e];
                    e++, s++;
                }
            }
        }
    }
}

void sop_rows(const lux_venue *v, const uint32_t *is, uint32_t cnt, double *R, size_t ld)
{
    size_t m = sop_m(v), nc = v->ncaches;
    int ascending = v->s_form == LUX_S_LOWRANK;
    for (uint32_t s = 1; ascending && s < cnt; s++)
        ascending = is[s] > is[s - 1];
    if (ascending)
        rows_direct_merged(v, is, cnt, R, ld);
    for (uint32_t s = 0; !ascending && s < cnt; s++) {
        size_t i = is[s], c = i % nc;
        uint32_t ch = (uint32_t)(i / nc);
        double *row = R + s * ld;
        if (v->s_form != LUX_S_LOWRANK) {
            for (uint32_t j = 0; j < v->nlum; j++)
                row[j] = v->S ? (double)v->S[(size_t)j * m + i] : 0.0;
            continue;
        }
        for (uint32_t j = 0; j < v->nlum; j++) {
            uint32_t e = sop_direct_from(v, j, c);
            row[j] = e < v->sd_ptr[j + 1] && v->sd_idx[e] == c
                         ? sop_tint(v, j, ch) * (double)v->sd_val[e]
                         : 0.0;
        }
    }
    if (v->s_form != LUX_S_LOWRANK || v->s_rank == 0)
        return;
    for (uint32_t s0 = 0; s0 < cnt; s0 += SOP_RGROUP) {
        uint32_t nr = cnt - s0 < SOP_RGROUP ? cnt - s0 : SOP_RGROUP;
        rows_bounced(v, is + s0, nr, R + s0 * ld, ld);
    }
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
