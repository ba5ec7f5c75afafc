/* S as the solver's operator (core/nnls.h nnls_operator): A = S (all channels stacked),
 * every product through core/sop.h, so a low-rank venue is solved without a dense A.
 * Column norms of W S for the low-rank form come from the factors: with K = Uᵀ W² U
 * (k x k, in the solver's scratch),
 *     ||W s_j||² = ||W Sd_j||² + 2 c_jᵀ Uᵀ W² Sd_j + c_jᵀ K c_j,
 * O(m k² + nnz(Sd) k) for all columns instead of O(m k n) forming them, and with Uᵀ U
 * kept (sopn_gram) O(p k² + n k² + nnz(Sd) k) for p rows off the common weight. */
#ifndef LUX_SOPN_H
#define LUX_SOPN_H
#include "nnls.h"
#include "venue.h"

/* Fill op for venue v (op->ctx = v; v must outlive op). Never allocates. */
void sopn_operator(const lux_venue *v, nnls_operator *op);

/* c (size n) = ||W s_j|| for every column (w NULL: all 1), scratch of len doubles (k²
 * needed for the low-rank form, and k more when k > 512; more scratch gathers more rows of
 * U at a time and sums the direct part's cross term one column of U at a time). Returns 0
 * (nothing written) when the venue is dense or scratch is too small. */
int sopn_colnorms(const lux_venue *v, const double *w, double *c, double *scratch,
                  size_t len);

/* The same with gu = Uᵀ U (k x k, lower triangle used; NULL: none) kept by the caller:
 * K = Uᵀ W² U is then w0² gu plus only the rows whose weight is not the common one w0
 * (painted caches), O(rows k² / 2) instead of O(m k² / 2). */
int sopn_colnorms_gram(const lux_venue *v, const double *gu, const double *w, double *c,
                       double *scratch, size_t len);

/* gu (k x k, lower triangle) = Uᵀ U, using scratch of len >= k doubles (else gu = 0): the
 * O(m k² / 2) part of every column norm, done once (engine start-up). */
void sopn_gram(const lux_venue *v, double *gu, double *scratch, size_t len);

/* An operator whose column norms use gu (as sopn_colnorms_gram): ctx holds v and gu and
 * must outlive op. */
typedef struct sopn_ctx {
    const lux_venue *v;
    const double *gu;      /* (k*k) Uᵀ U, or NULL */
} sopn_ctx;
void sopn_operator_gram(sopn_ctx *ctx, const lux_venue *v, const double *gu,
                        nnls_operator *op);

#endif
