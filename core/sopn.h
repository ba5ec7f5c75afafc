/* S as the solver's operator (core/nnls.h nnls_operator): A = S (all channels stacked),
 * every product through core/sop.h, so a low-rank venue is solved without a dense A.
 * Column norms of W S for the low-rank form come from the factors: with K = Uᵀ W² U
 * (k x k, in the solver's scratch),
 *     ||W s_j||² = ||W Sd_j||² + 2 c_jᵀ Uᵀ W² Sd_j + c_jᵀ K c_j,
 * O(m k² + nnz(Sd) k) for all columns instead of O(m k n) forming them. */
#ifndef LUX_SOPN_H
#define LUX_SOPN_H
#include "nnls.h"
#include "venue.h"

/* Fill op for venue v (op->ctx = v; v must outlive op). Never allocates. */
void sopn_operator(const lux_venue *v, nnls_operator *op);

/* c (size n) = ||W s_j|| for every column (w NULL: all 1), scratch of len doubles (k²
 * needed for the low-rank form). Returns 0 (nothing written) when the venue is dense or
 * scratch is too small. */
int sopn_colnorms(const lux_venue *v, const double *w, double *c, double *scratch,
                  size_t len);

#endif
