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

/* K (k x k, lower triangle) = Uᵀ W² U from gu as sopn_colnorms_gram does (gu NULL: from
 * every row), scratch of len doubles gathering rows of U. */
void sopn_weighted_gram(const lux_venue *v, const double *gu, const double *w, double *K,
                        double *scratch, size_t len);

/* K's upper triangle from its lower one (k x k). */
void sopn_mirror(double *K, size_t k);

/* G (ns x ns, full, column-major, leading dimension ldg >= ns) = S_Jᵀ W² S_J for the
 * columns js[0..ns) of S, given K from sopn_weighted_gram for the same w, both triangles
 * (sopn_mirror); scratch of len >= 2 k ns doubles keeps K c_b at scratch + b k and
 * Uᵀ W² Sd_b at scratch + len / 2 + b k. The first nold columns are the last call's (same
 * w, K, G and scratch): only the new ones are computed. The normal equations of a subset,
 * O(ns² k + ns k² + nnz_J k): the solver's start guess (engine.c), never its answer.
 * Returns 0 (nothing written) when dense or the sizes do not fit. */
int sopn_gram_cols(const lux_venue *v, const double *K, const double *w, const int *js,
                   int ns, int nold, double *G, size_t ldg, double *scratch, size_t len);
/* The same with Hw (k x n, column j at Hw + j k: Uᵀ W² Sd_j for w, e.g. sopn_state's H;
 * NULL: computed as sopn_gram_cols does) copied instead of computed. */
int sopn_gram_cols_h(const lux_venue *v, const double *K, const double *Hw, const double *w,
                     const int *js, int ns, int nold, double *G, size_t ldg, double *scratch,
                     size_t len);
/* Keep the columns at positions from[0..keep) (ascending) of the last sopn_gram_cols as
 * positions 0..keep: G's block and the scratch's columns move with them. */
void sopn_gram_cols_keep(const int *from, int keep, size_t k, double *G, size_t ldg,
                         double *scratch, size_t len);

/* After the weights w_old became w in rows is[0..nis) (the last sopn_gram_cols' G and
 * scratch for columns js[0..ns)): G_ab += sum d_i s_ia s_ib and Uᵀ W² Sd_b += sum d_i Sd_ib
 * u_i, d_i = w_i² - w_old_i², so that with K of the new weights sopn_gram_cols may go on
 * with nold = ns. O(nis ns (k + ns)). Returns 0 (nothing written) when dense or the sizes
 * do not fit (ns <= 1024, k <= 512). */
int sopn_gram_reweight(const lux_venue *v, const double *w, const double *w_old,
                       const int *is, int nis, const int *js, int ns, double *G, size_t ldg,
                       double *scratch, size_t len);

/* The operator's gram_cols hook (nnls.h) on the factors, nothing formed: with K = Uᵀ W² U
 * (from gu as sopn_weighted_gram, in scratch) and H_b = Uᵀ W² Sd_b for every listed column,
 *     s_aᵀ W² s_b = Sd_aᵀ W² Sd_b + c_aᵀ H_b + c_bᵀ H_a + c_aᵀ K c_b,
 * O(rows k² + (nf + c) nnz k + c (k² + (nf + c) k)) instead of forming c columns (m k each).
 * scratch needs k² + k (nf + c + 1) doubles; K stays at its start, so with fresh 0 (the
 * last call's w and scratch) it is not computed again. 0 (nothing written) when dense or
 * too small. */
int sopn_gram_border(const lux_venue *v, const double *gu, const double *w, const int *js,
                     int nf, int c, double *G, size_t ldg, double *scratch, size_t len,
                     int fresh);

/* gu (k x k, lower triangle) = Uᵀ U, using scratch of len >= k doubles (else gu = 0): the
 * O(m k² / 2) part of every column norm, done once (engine start-up). */
void sopn_gram(const lux_venue *v, double *gu, double *scratch, size_t len);

/* The factored Gram kept for the current weights wg (issue 17, the warm re-solve), in
 * memory the caller reserves (sopn_state_bytes, at start-up):
 *     K = Uᵀ W² U (k x k, both triangles), H = Uᵀ W² Sd (k x n, column j at H + j k),
 * and P = Uᵀ Sd (k x n, unweighted, sopn_state_init once), so that a fresh H is
 * w0² P plus the rows off the common weight w0, and a fresh K is w0² Uᵀ U plus the same
 * rows. sopn_state_update brings K and H to new weights by the rows whose weight changed
 * (K += d_i u_i u_iᵀ, H_j += d_i Sd_ij u_i, d_i = w_i² - wg_i²) when they are few, else
 * afresh. With it the Gram entries of any columns and the gradient of all of them cost
 * O(k² + k n + nnz) instead of a pass over U's m x k. */
typedef struct sopn_state {
    double *K, *H, *P;   /* (k*k), (k*n), (k*n) */
    double *wg;          /* (m) the weights K and H are for */
    double *atb;         /* (n) Aᵀ W² b for wg and the last gradient call's b */
    double *ym;          /* (m) scratch: W² Sd x */
    double *wb;          /* (m) W² b of the kept Sᵀ W² b (a fresh call with the same keeps it) */
    double *yk;          /* (3 k) scratch: C x, H x, K C x */
    double *B;           /* (64 k) scratch: rows of U gathered for an update */
    double *ax, *ay;     /* (n), (m) the last apply's x and its light S x (sopn_state_light) */
    double *atd, *yb;    /* (n), (k) Sdᵀ wb and Uᵀ wb (wb = W² b kept), atb = atd + Cᵀ yb */
    int yb_valid;        /* atd and yb are for wb (kept across weight updates: Sᵀ wb) */
    int yb_updates;      /* updates of atd and yb by rows since they were computed afresh */
    unsigned long atb_fresh_count, atb_update_count; /* how Sᵀ W² b was brought up to date */
    int ay_valid;        /* ax and ay hold a pair */
    int valid;           /* K and H are for wg */
    int updates;         /* updates by rows since the last fresh K and H */
    int atb_valid;       /* atb is Sᵀ wb (0 after the weights changed: W² b compared again) */
    int wb_kept;         /* wb holds a W² b that atb was computed for */
    unsigned long fresh_count, update_count; /* how K and H were brought up to date */
} sopn_state;

/* Bytes sopn_state_take carves (alignment to 64 bytes included) for venue sizes m, n, k. */
size_t sopn_state_bytes(size_t m, size_t n, size_t k);
/* Lay the state's arrays out in mem (sopn_state_bytes(m, n, k) bytes, 64-byte aligned),
 * and compute P = Uᵀ Sd (O(nnz(Sd) k)); the state starts invalid. */
void sopn_state_init(sopn_state *st, const lux_venue *v, void *mem);
/* Bring K and H to the weights w (NULL: all 1; a dense venue or k = 0: nothing, 0), with gu = Uᵀ U (lower triangle) for a
 * fresh K: returns 1 when they were already for w, 2 when updated by rows, 3 afresh. */
int sopn_state_update(sopn_state *st, const lux_venue *v, const double *gu, const double *w);

/* The light S x of the state operator's last apply (sopn_operator_state) when x is
 * bit-identical to that call's x (n compares): copied into y (m) and 1; else 0, y untouched.
 * The same sop_light produced it, so it equals sop_light(v, SOP_ALL, x, y) exactly: the
 * engine's post-solve light of the solver's answer costs no pass over U. */
int sopn_state_light(const sopn_state *st, const lux_venue *v, const double *x, double *y);

/* sopn_gram_border's contract from the state (brought to w when fresh, as the last call
 * left it otherwise): scratch needs k doubles. O(c (k² + (nf + c) k) + direct dots). */
int sopn_state_gram_cols(sopn_state *st, const lux_venue *v, const double *gu,
                         const double *w, const int *js, int nf, int c, double *G, size_t ldg,
                         double *scratch, size_t len, int fresh);
/* g (n) = Sᵀ W² (b - S x) from the state (when fresh: brought to w, and Sᵀ W² b brought to
 * W² b: kept when it equals the kept one's in every row, m compares; when few rows differ,
 * Sdᵀ W² b and Uᵀ W² b updated from those rows (their rows of U, the luminaires lighting
 * them directly) and Sᵀ W² b = Sdᵀ W² b + Cᵀ (Uᵀ W² b), O(rows k + n k); else afresh):
 * Sᵀ W² S x = Sdᵀ W² Sd x + Hᵀ C x + Cᵀ H x + Cᵀ K C x, O(k n + k² + nnz). */
int sopn_state_gradient(sopn_state *st, const lux_venue *v, const double *gu,
                        const double *w, const double *b, const double *x, double *g,
                        int fresh);

/* c (n) = ||W s_j|| for every column from the state (brought to w):
 * ||W Sd_j||² + 2 c_jᵀ H_j + c_jᵀ K c_j, O(n k² / 2 + nnz), no K computed again. Returns 0
 * (nothing written) when dense or k = 0. */
int sopn_state_colnorms(sopn_state *st, const lux_venue *v, const double *gu, const double *w,
                        double *c);

/* An operator whose column norms use gu (as sopn_colnorms_gram): ctx holds v and gu and
 * must outlive op. With st (may be NULL) its colnorms, gram_cols and gradient hooks come
 * from the state (sopn_state_colnorms, sopn_state_gram_cols, sopn_state_gradient). */
typedef struct sopn_ctx {
    const lux_venue *v;
    const double *gu;      /* (k*k) Uᵀ U, or NULL */
    sopn_state *st;        /* the factored Gram kept across solves, or NULL */
} sopn_ctx;
void sopn_operator_gram(sopn_ctx *ctx, const lux_venue *v, const double *gu,
                        nnls_operator *op);
/* The same with the state st (sopn_state_init'ed; must outlive op). */
void sopn_operator_state(sopn_ctx *ctx, const lux_venue *v, const double *gu,
                         sopn_state *st, nnls_operator *op);

#endif
