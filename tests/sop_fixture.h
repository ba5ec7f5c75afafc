/* A random venue with S in the low-rank form (core/sop.h) and its dense expansion, built
 * here from the contract's definition (row c*ncaches + i of column j = color_j[c] * val
 * for the direct part, (U C)_ij for the bounced part), entry by entry, independently of
 * core/sop.c. Used by test_sop.c, test_nnls_sop.c, test_engine_sop.c. Heap only
 * (test set-up); sopf_free releases it. */
#ifndef LUX_SOP_FIXTURE_H
#define LUX_SOP_FIXTURE_H
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "../core/venue.h"

typedef struct sopf {
    lux_venue lo;      /* LUX_S_LOWRANK */
    lux_venue de;      /* LUX_S_DENSE, S = Sd + Sb, S_direct = Sd (float, rounded) */
    double *xd, *xb;   /* the exact expansion, double, m x n column-major: Sd and Sb */
    uint64_t rng;
} sopf;

static double sopf_u01(uint64_t *s)
{
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(*s >> 11) * (1.0 / 9007199254740992.0);
}

/* (Re)build the dense expansion f->de (float) and f->xd / f->xb (double) from f->lo. */
static void sopf_expand(sopf *f)
{
    lux_venue *v = &f->lo;
    size_t nc = v->ncaches, nch = v->nchannels, m = nc * nch, n = v->nlum, k = v->s_rank;
    free(f->de.S), free(f->de.S_direct), free(f->xd), free(f->xb);
    f->de = *v;
    f->de.s_form = LUX_S_DENSE;
    f->de.sd_ptr = NULL, f->de.sd_idx = NULL, f->de.sd_val = NULL;
    f->de.sb_U = NULL, f->de.sb_C = NULL, f->de.s_rank = 0;
    float *S = calloc(m * n + 1, sizeof(float)), *Sd = calloc(m * n + 1, sizeof(float));
    f->xd = calloc(m * n + 1, sizeof(double));
    f->xb = calloc(m * n + 1, sizeof(double));
    for (uint32_t j = 0; j < n; j++) {
        for (uint32_t p = v->sd_ptr[j]; p < v->sd_ptr[j + 1]; p++)
            for (uint32_t c = 0; c < nch; c++)
                f->xd[(size_t)j * m + (size_t)c * nc + v->sd_idx[p]] =
                    (nch == 1 ? 1.0 : (double)v->lum[j].color[c]) * (double)v->sd_val[p];
        for (size_t i = 0; i < m; i++) {
            size_t q = (size_t)j * m + i;
            double b = 0;
            for (uint32_t t = 0; t < k; t++)
                b += (double)v->sb_U[(size_t)t * m + i] * (double)v->sb_C[(size_t)j * k + t];
            f->xb[q] = b;
            Sd[q] = (float)f->xd[q];
            S[q] = (float)(f->xd[q] + b);
        }
    }
    f->de.S = S;
    f->de.S_direct = Sd;
}

/* nc caches, nch channels (1 or 3), n luminaires, rank k, each luminaire lighting about
 * `fill` of the caches directly. The bounced part is nonnegative (U, C >= 0). */
static void sopf_make(sopf *f, uint32_t nc, uint32_t nch, uint32_t n, uint32_t k,
                      double fill, uint64_t seed)
{
    memset(f, 0, sizeof *f);
    f->rng = seed;
    lux_venue *v = &f->lo;
    size_t m = (size_t)nc * nch;
    v->ncaches = nc;
    v->nchannels = nch;
    v->nlum = n;
    v->lum = calloc(n ? n : 1, sizeof *v->lum);
    for (uint32_t j = 0; j < n; j++)
        for (int c = 0; c < 3; c++)
            v->lum[j].color[c] = (float)(0.5 + sopf_u01(&f->rng));
    v->s_form = LUX_S_LOWRANK;
    v->sd_ptr = calloc((size_t)n + 1, sizeof *v->sd_ptr);
    v->sd_idx = calloc((size_t)nc * n + 1, sizeof *v->sd_idx);
    v->sd_val = calloc((size_t)nc * n + 1, sizeof *v->sd_val);
    uint32_t nz = 0;
    for (uint32_t j = 0; j < n; j++) {
        v->sd_ptr[j] = nz;
        for (uint32_t i = 0; i < nc; i++)
            if (sopf_u01(&f->rng) < fill) {
                v->sd_idx[nz] = i;
                v->sd_val[nz++] = (float)(10.0 + 200.0 * sopf_u01(&f->rng));
            }
    }
    v->sd_ptr[n] = nz;
    v->s_rank = k;
    v->sb_U = calloc(m * k + 1, sizeof(float));
    v->sb_C = calloc((size_t)k * n + 1, sizeof(float));
    for (size_t i = 0; i < m * k; i++)
        v->sb_U[i] = (float)sopf_u01(&f->rng);
    for (size_t i = 0; i < (size_t)k * n; i++)
        v->sb_C[i] = (float)(5.0 * sopf_u01(&f->rng) / (k ? k : 1));
    sopf_expand(f);
}

static void sopf_free(sopf *f)
{
    free(f->lo.lum);
    free(f->lo.sd_ptr);
    free(f->lo.sd_idx);
    free(f->lo.sd_val);
    free(f->lo.sb_U);
    free(f->lo.sb_C);
    free(f->de.S);
    free(f->de.S_direct);
    free(f->xd);
    free(f->xb);
    memset(f, 0, sizeof *f);
}
#endif
