/* The light transport operator S (issue 17): E = S x in every form the venue holds it.
 *
 * S (m x n, m = nchannels * ncaches rows, n = nlum columns, lux per unit level) is
 * S = Sd + Sb, the direct part Sd and the bounced part Sb. A venue holds it in one of two
 * forms (lux_venue.s_form):
 *
 * LUX_S_DENSE: v->S (the total) and v->S_direct (NULL when the venue has no split) as
 *   before, float, column-major, m x n.
 *
 * LUX_S_LOWRANK: v->S and v->S_direct are NULL and
 *   - Sd is sparse by column and single-channel: luminaire j lights the caches
 *     v->sd_idx[v->sd_ptr[j] .. v->sd_ptr[j+1]) (ascending) with v->sd_val (lux at
 *     level 1, before colour); row c*ncaches + i of column j is
 *     color_j[c] * val (nchannels == 1: val). Direct light carries the luminaire's
 *     colour only (the bake's S0 = sum * color[ch]), so this is exact, not a model.
 *   - Sb = U C: v->sb_U (m x k, column-major) and v->sb_C (k x n, column-major),
 *     k = v->s_rank, float. v->s_rank_error is the relative error the bake recorded for
 *     the bounced part (max over checked columns of ||Sb_j - U C_j|| / ||Sb_j||).
 *
 * Every E = S x in the runtime goes through these functions; none of them allocates.
 * The rank-k products read U once per product, a block of rows at a time.
 * Outputs are double; callers that upload float convert. */
#ifndef LUX_SOP_H
#define LUX_SOP_H
#include <stddef.h>
#include "venue.h"

typedef enum sop_part {
    SOP_ALL = 0,       /* S = Sd + Sb */
    SOP_DIRECT = 1,    /* Sd (all of S when the venue has no split... see sop_light) */
    SOP_BOUNCED = 2    /* Sb */
} sop_part;

/* E (size m) = part of S times x (size n). x_j == 0 columns are skipped. With a dense
 * venue without a split, SOP_DIRECT gives 0 and SOP_BOUNCED gives S x. */
void sop_light(const lux_venue *v, sop_part part, const double *x, double *E);
/* The same into float E (each entry summed in double, rounded once; no scratch beyond a
 * fixed stack chunk): for callers that hold the light as float. Appended to the
 * contract by lowsolve (the runtime's float E buffers have no double twin). */
void sop_light_f(const lux_venue *v, sop_part part, const double *x, float *E);
/* g (size n) = part of S transposed times r (size m). */
void sop_light_t(const lux_venue *v, sop_part part, const double *r, double *g);
/* col (size m) = column j of the part of S. */
void sop_column(const lux_venue *v, sop_part part, uint32_t j, double *col);
/* cols + s * ld (size m each, ld >= m) = column js[s] of the part of S, s < cnt: the same
 * as cnt sop_column calls, the low-rank form reading each block of U once for several
 * columns (the solver forms its entering columns a panel at a time). */
void sop_columns(const lux_venue *v, sop_part part, const uint32_t *js, uint32_t cnt,
                 double *cols, size_t ld);
/* A low-rank venue's first entry of column j's direct part at cache >= c0 (its indices
 * ascend): sd_ptr[j + 1] when there is none. */
uint32_t sop_direct_from(const lux_venue *v, uint32_t j, size_t c0);
/* R + s * ld (size n each, ld >= n) = row is[s] of S (all parts), s < cnt: the direct
 * entry found in each column's sorted indices, the bounced one as u_iᵀ c_j. For the
 * solver's column norms after a few rows' weights change. */
void sop_rows(const lux_venue *v, const uint32_t *is, uint32_t cnt, double *R, size_t ld);
/* Bytes the venue's S occupies in memory (all arrays of its form). */
size_t sop_bytes(const lux_venue *v);

#endif
