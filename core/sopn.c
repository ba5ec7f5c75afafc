/* S as the solver's operator: see sopn.h. */
#include "sopn.h"

#include <math.h>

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

static void op_columns(const void *ctx, const int *js, int c, double *cols, size_t ld)
{
    uint32_t u[64];
    for (int s0 = 0; s0 < c; s0 += 64) {
        int cnt = c - s0 < 64 ? c - s0 : 64;
        for (int s = 0; s < cnt; s++)
            u[s] = (uint32_t)js[s0 + s];
        sop_columns(ctx, SOP_ALL, u, (uint32_t)cnt, cols + (size_t)s0 * ld, ld);
    }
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
}

/* K = Uᵀ W² U (k x k, both triangles). */
static void gram(const lux_venue *v, const double *w, double *K)
{
    size_t m = (size_t)v->nchannels * v->ncaches;
    uint32_t k = v->s_rank;
    for (uint32_t p = 0; p < k; p++)
        for (uint32_t q = 0; q <= p; q++) {
            const float *up = v->sb_U + (size_t)p * m, *uq = v->sb_U + (size_t)q * m;
            double s = 0;
            if (w)
                for (size_t i = 0; i < m; i++)
                    s += w[i] * w[i] * (double)up[i] * (double)uq[i];
            else
                for (size_t i = 0; i < m; i++)
                    s += (double)up[i] * (double)uq[i];
            K[(size_t)p * k + q] = K[(size_t)q * k + p] = s;
        }
}

/* ||W Sd_j||², and c_jᵀ Uᵀ W² Sd_j in *cross, for column j. */
static double direct_terms(const lux_venue *v, const double *w, uint32_t j, double *cross)
{
    size_t m = (size_t)v->nchannels * v->ncaches;
    uint32_t k = v->s_rank, nc = v->ncaches;
    const float *cj = v->sb_C + (size_t)j * k;
    double dd = 0, cr = 0;
    for (uint32_t ch = 0; ch < v->nchannels; ch++) {
        double t = v->nchannels == 1 ? 1.0 : (double)v->lum[j].color[ch];
        for (uint32_t p = v->sd_ptr[j]; p < v->sd_ptr[j + 1]; p++) {
            size_t i = (size_t)ch * nc + v->sd_idx[p];
            double wi = w ? w[i] : 1.0, a = wi * wi * t * (double)v->sd_val[p];
            dd += a * t * (double)v->sd_val[p];
            double uc = 0;
            for (uint32_t q = 0; q < k; q++)
                uc += (double)v->sb_U[(size_t)q * m + i] * (double)cj[q];
            cr += a * uc;
        }
    }
    *cross = cr;
    return dd;
}

int sopn_colnorms(const lux_venue *v, const double *w, double *c, double *scratch,
                  size_t len)
{
    uint32_t k = v->s_rank;
    if (v->s_form != LUX_S_LOWRANK || (size_t)k * k > len)
        return 0;
    gram(v, w, scratch);
    for (uint32_t j = 0; j < v->nlum; j++) {
        const float *cj = v->sb_C + (size_t)j * k;
        double cross, dd = direct_terms(v, w, j, &cross), bb = 0;
        for (uint32_t p = 0; p < k; p++) {
            double s = 0;
            for (uint32_t q = 0; q < k; q++)
                s += scratch[(size_t)p * k + q] * (double)cj[q];
            bb += (double)cj[p] * s;
        }
        double t = dd + 2 * cross + bb;
        c[j] = t > 0 ? sqrt(t) : 0.0;
    }
    return 1;
}
