/* Internals of the NNLS solver shared by its files (core/nnls.c: workspace, kernels,
 * the active-set pass; core/nnls_qr.c: the QR; core/nnls_polish.c: the polish pass;
 * core/nnls_cond.c: the condition estimate; core/nnls_gram.c: the reweight's steps in
 * the Gram space). Not an API: only those include it. */
#ifndef LUX_NNLS_INT_H
#define LUX_NNLS_INT_H

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "nnls.h"

enum { ST_LOWER = 0, ST_FREE = 1, ST_UPPER = 2 };
enum { OP_HH = 0, OP_GV = 1 };
#define GROUP 16 /* panel columns kept hot while the whole history is applied */

typedef struct nnls_op {
    int kind;  /* OP_HH: reflection on rows [row, M); OP_GV: rotations (row+t, row+t+1) */
    int row;   /* pivot row (OP_HH) or first row of the chain (OP_GV) */
    int count; /* rotations in the chain (OP_GV) */
    int idx;   /* slot of the reflection (OP_HH) or offset into gc/gs (OP_GV) */
} nnls_op;

struct nnls_workspace {
    int mcap, ncap;        /* largest problem sizes */
    int kcap;              /* most free columns (the QR's width; ncap: no bound) */
    int blk;               /* most columns added in one panel (<= NNLS_BLOCK) */
    int slots_max;         /* bookkeeping capacity for reflections */
    int gcap, opcap;       /* rotations and history entries that fit */
    size_t vlen;           /* doubles in vbuf */
    double *vbuf;          /* (vlen) reflection vectors, slot s at vbuf + s*ld */
    double *tau;           /* (slots_max) reflection scalars */
    double *R;             /* (ncap*ncap) column-major, column p = position p */
    double *panel;         /* ((mcap+ncap)*blk) columns being added */
    double *gc, *gs;       /* (gcap) rotation cosines and sines */
    nnls_op *ops;          /* (opcap) history */
    double *r;             /* (mcap+ncap) stacked residual bt - At x */
    double *s;             /* (mcap) w_i * r_i */
    double *g;             /* (ncap) gradient Atᵀ r */
    double *z;             /* (ncap) subproblem solution, by position */
    double *cnorm;         /* (ncap) ||at_j|| */
    double *score;         /* (ncap) scaled violations of candidates */
    double *vec;           /* (mcap+ncap) scratch */
    double *xkeep;         /* (ncap) x before the polish pass */
    int *state;            /* (ncap) ST_* */
    int *perm;             /* (ncap) column at each free position */
    int *cand;             /* (ncap) candidate columns */
    int *tmpi;             /* (ncap) free columns while refactorizing */
    int *outl;             /* (ncap) columns leaving in one inner step */
    unsigned char *banned; /* (ncap) columns not to try until progress is made */
    unsigned char *isnew;  /* (ncap) columns added in this step */
    unsigned char *acc;    /* (NNLS_BLOCK) accepted flags of a batch */
    /* per solve */
    const double *A, *b, *w, *u;
    const nnls_operator *op;     /* A as an operator, or NULL */
    int free_capped;             /* a column was refused at the kcap bound */
    int m, n, lda, M, nslots, k, nops, nslot_used, ng, refacts;
    double mu, smu;
    double *x;
    int slots_limit, gcap_limit; /* test-only caps (0 = none), see nnls_debug_limit_history */
    int precise;                 /* residual() compensated (the polish pass) */
    double afro;                 /* ||At||_F of the last full solve */
    int resumable;               /* the free set and QR match x (nnls_resolve may start) */
    /* Formed columns of an operator (A e_j, m doubles, before weighting) kept in the history
     * slots the QR is not using, the top ones [ctop, nslots) while the reflections fill
     * from the bottom: a column is formed once, not again for the polish, a rebuild or (with
     * nnls_keep_columns) the next solve. A reflection claiming a slot evicts its column. */
    int *cslot;                  /* (ncap) slot holding column j, or -1 */
    int *ccol;                   /* (slots_max) column a slot holds, or -1 */
    int ctop;                    /* lowest slot holding a column (nslots: none) */
    int cM;                      /* slot stride the columns were kept with (0: none kept) */
    const nnls_operator *cop;    /* the operator they are columns of */
    const void *cctx;            /* and its context */
    int keep;                    /* nnls_keep_columns: they stay valid across solves */
    /* with keep: the column norms of the last solve and the weights they are for, so the
     * next solve updates them from the rows whose weight changed (operator's rows) */
    double *wkeep;               /* (mcap) weights of c2keep */
    double *c2keep;              /* (ncap) ||W a_j||² */
    int nvalid;                  /* wkeep and c2keep are the kept operator's (with keep) */
    int nupd;                    /* updates since they were computed afresh */
    /* nnls_reweight: R (positions [0, k)) holds a triangle T with TᵀT the Gram At_Fᵀ At_F of
     * the free set for the weights wkeep (a QR's R, or the last fast path's Cholesky factor;
     * the history then no longer matches it and resumable is 0) */
    int gram;
    int gram_upd;                /* update_norms also adds d_i a_i a_iᵀ (free part) to R */
    int use_hook;                /* nnls_gram_from_factors */
    int hook_kept;               /* the panel holds what op->gram_cols kept for these w */
    /* (ncap) 1: the column's W part is exactly zero (its norm computed as 0 before the
     * hypot with sqrt(mu)): at its lower bound the polish can pick nothing in it (nnls.h) */
    unsigned char *wzero;
    int zero_rule_off;           /* test-only: nnls_debug_zero_rule */
    /* nnls_reweight: propose with op->gradient (cleared when it cannot, or when the exact
     * test refuted what it said); hook_fresh: its next call is the first for these w, b */
    int hook_grad, hook_fresh;
    int npass, nhook;            /* exact gradient passes and hook calls since prepare */
    /* fast_refine gave up with ws->g the gradient of x (1: the hook's, 2: exact, r too):
     * nnls_gram_active's first step takes it instead of computing it again */
    int g_have;
    int early_off;               /* test-only: nnls_debug_early_exit */
};

typedef double v2d __attribute__((vector_size(16)));
static inline v2d ld2(const double *p)
{
    v2d v;
    memcpy(&v, p, sizeof v);
    return v;
}
static inline void st2(double *p, v2d v) { memcpy(p, &v, sizeof v); }
static inline double hsum(v2d v) { return v[0] + v[1]; }

static inline double *vcol(const nnls_workspace *ws, int slot)
{
    return ws->vbuf + (size_t)slot * (size_t)ws->M;
}
static inline double *rcol(const nnls_workspace *ws, int p)
{
    return ws->R + (size_t)p * (size_t)ws->kcap;
}

static inline double upper(const nnls_workspace *ws, int j) { return ws->u ? ws->u[j] : INFINITY; }

double nnls_norm2(const double *x, int len);
double nnls_dot(const double *restrict a, const double *restrict b, int len);
void nnls_hh_apply(const double *restrict v, int len, double tau, double *P, size_t ldp,
                   int nc);
void nnls_apply_history(const nnls_workspace *ws, double *P, size_t ldp, int nc);
void nnls_stacked_column(nnls_workspace *ws, int j, double *out);
void nnls_stacked_columns(nnls_workspace *ws, const int *cols, int c, double *P, size_t ldp);
/* Columns cols[0..c) of the operator (A e_j, m rows, unweighted) into P (stride ldp), from
 * the kept ones where it can, forming (and keeping, room allowing) the others. */
void nnls_op_columns(nnls_workspace *ws, const int *cols, int c, double *P, size_t ldp);
/* Forget every kept column (the slots are about to be used otherwise). */
void nnls_cols_clear(nnls_workspace *ws);
int nnls_add_columns(nnls_workspace *ws, const int *cols, int c, double dep);
/* The QR of the free columns again from their stacked columns (history too long). */
void nnls_refactorize(nnls_workspace *ws);
/* Drop free position q (its column goes to a bound), restoring the triangle. */
void nnls_remove_position(nnls_workspace *ws, int q);
void nnls_residual(nnls_workspace *ws, const double *x);
void nnls_residual_acc(nnls_workspace *ws, const double *x);
void nnls_gradient(nnls_workspace *ws, const double *x);
/* have_r: ws->r is the residual of the current x (it is not recomputed on entry). */
int nnls_inner_loop(nnls_workspace *ws, int cap, int *iter, int have_r);
double nnls_kkt_scale(const nnls_workspace *ws, double bnorm, double afro);
int nnls_finite_all(const double *v, int len);
/* The polish pass (nnls.h): whether it can change anything after the main pass, and
 * the pass itself (1 if stopped by the cap; on 0, ws->r and ws->g are those of x). */
int nnls_polish_worthwhile(nnls_workspace *ws, double bnorm, double afro);
int nnls_polish(nnls_workspace *ws, double bnorm, double afro, int cap, int *iter);
/* How far x_j may move towards zj before a bound (2: zj strictly inside). */
double nnls_step_ratio(double xj, double zj, double uj);
/* KKT violation of column j given ws->g. */
double nnls_violation(const nnls_workspace *ws, int j);
/* res's figures of x from ws->r and ws->g (those of x); the worst violation / tau_j. */
double nnls_finish(nnls_workspace *ws, const double *x, double bnorm, int iter,
                   nnls_result *res);
/* ws->g from op->gradient (minus mu x) while ws->hook_grad holds: 1; else 0 (nothing
 * written, and the hook is off for the rest of the reweight when it refused). */
int nnls_hook_gradient(nnls_workspace *ws, const double *x);
/* The exact pass: ws->r and ws->g of x through apply / apply_t (or A). */
void nnls_exact_pass(nnls_workspace *ws, const double *x);
/* The free columns' gradients (ws->g) within tau at the scale sc (nnls_kkt_scale). */
int nnls_free_settled(const nnls_workspace *ws, double sc);
/* Every column meets its KKT condition on ws->g at the scale sc. */
int nnls_kkt_holds(const nnls_workspace *ws, double sc);
/* ||T⁻ᵀ g_F|| (T the triangle in R, g_F = ws->g at the free positions; t: k doubles of
 * scratch): with At_F = Q [T; 0] it is ||Q_Fᵀ r||, the most that any correction of x_F
 * (to the free set's least squares) moves the residual, so g_j moves by at most
 * ||at_j|| times it. */
double nnls_free_top(const nnls_workspace *ws, double *t);
/* Some column at a bound violates its condition by more than cnorm_j * top + margin *
 * tau_j (tau_j = sc cnorm_j): no correction of x_F can fix it, the free set must change.
 * Uses ws->z as scratch. */
int nnls_bound_stuck(nnls_workspace *ws, double sc, double margin);
/* z (positions) = (UᵀU)⁻¹ z in place, U the upper triangle in R (nnls_reweight). */
void nnls_gram_solve(const nnls_workspace *ws, double *z);
/* nnls_reweight's active-set steps in the Gram space (core/nnls_gram.c): from x (its
 * states and free set, R = U with UᵀU their Gram for the new weights) to the optimum:
 * 1 (the polish could change nothing), 2 (it could), 0 (gave up: x, states, R changed). */
int nnls_gram_active(nnls_workspace *ws, double *x, double bnorm, nnls_result *res);

#endif
