/* The bounced part on a low-rank basis: see lowrank.h. Blocks are row-major m x stride
 * (row r = ch * nc + i), the layout transfer.c's bounce operator works on. */
#include "lowrank.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rng.h"

#define LR_KMAX LOWRANK_KMAX
#define LR_BLOCK 32u   /* columns added per step of the range finder */
#define LR_SMALL 64u   /* up to this many luminaires Omega = I: Q spans B1 exactly */
#define LR_PMAX (LR_SMALL > 2 * LR_BLOCK ? LR_SMALL : 2 * LR_BLOCK) /* block width, at most */
#define LR_PBLOCKS 32u /* fixed blocks of rows for Q^T Y: the same sums on any thread count */
#define LR_NGROW 16u   /* columns the range finder judges its error on */
#define LR_NCHECK 64u  /* columns bounced explicitly for the recorded error (half random,
                          half suspects) */
#define LR_MARGIN 1.5   /* recorded error / measured, when not every column was checked */
#define AUTO_STOP 1e-3 /* as transfer.c: bounces = auto */
#define BOUNCE_CAP LUX_BOUNCES_MAX

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static uint32_t pad8(uint32_t n)
{
    return n == 0 ? 8 : (n + 7) / 8 * 8;
}

static double colour(const lr_ops *o, uint32_t j, uint32_t ch)
{
    return o->nch == 1 ? 1.0 : (double)o->desc[j].color[ch];
}

/* W (m x stride) = S0 Omega for Omega row-major n x w, or (om NULL) the columns cols[0..w)
 * of S0. */
static void s0_times(const lr_ops *o, const uint32_t *ptr, const uint32_t *idx,
                     const float *val, const double *om, const uint32_t *cols, uint32_t w,
                     float *W, uint32_t stride)
{
    const size_t m = (size_t)o->nch * o->nc;
    memset(W, 0, m * stride * sizeof *W);
    for (uint32_t t = 0; cols != NULL && t < w; t++) {
        const uint32_t j = cols[t];
        for (uint32_t e = ptr[j]; e < ptr[j + 1]; e++)
            for (uint32_t ch = 0; ch < o->nch; ch++)
                W[((size_t)ch * o->nc + idx[e]) * stride + t] =
                    (float)(colour(o, j, ch) * val[e]);
    }
    for (uint32_t j = 0; cols == NULL && j < o->nlum; j++) {
        const double *oj = &om[(size_t)j * w];
        for (uint32_t e = ptr[j]; e < ptr[j + 1]; e++)
            for (uint32_t ch = 0; ch < o->nch; ch++) {
                float *row = &W[((size_t)ch * o->nc + idx[e]) * stride];
                const double s = colour(o, j, ch) * val[e];
                for (uint32_t q = 0; q < w; q++)
                    row[q] += (float)(s * oj[q]);
            }
    }
}

/* The flux column j reflects, sum_i area_i sum_ch rho_i,ch colour_j,ch s0_ij: the scale of
 * its first bounce. */
static void reflected_flux(const lr_ops *o, const uint32_t *ptr, const uint32_t *idx,
                           const float *val, double *flux)
{
    for (uint32_t j = 0; j < o->nlum; j++) {
        double f = 0;
        for (uint32_t e = ptr[j]; e < ptr[j + 1]; e++) {
            const lux_cache *c = &o->caches[idx[e]];
            double rc = 0;
            for (uint32_t ch = 0; ch < o->nch; ch++)
                rc += (double)c->rho[o->nch == 1 ? 0 : ch] * colour(o, j, ch);
            f += (double)o->area[idx[e]] * rc * val[e];
        }
        flux[j] = f;
    }
}

/* cnt distinct columns of n, drawn from the stream (all of them when cnt == n). */
static void draw_columns(uint32_t n, uint32_t cnt, uint32_t seed, uint64_t stream,
                         uint32_t *perm, uint32_t *out)
{
    bake_rng g = rng_stream(seed, stream);
    for (uint32_t j = 0; j < n; j++)
        perm[j] = j;
    for (uint32_t t = 0; t < cnt; t++) {
        uint32_t u = t + (uint32_t)(rng_uniform(&g) * (double)(n - t));
        if (u >= n)
            u = n - 1;
        uint32_t tmp = perm[t];
        perm[t] = perm[u];
        perm[u] = tmp;
        out[t] = perm[t];
    }
}

static void gaussian(bake_rng *g, double *v, size_t n)
{
    for (size_t i = 0; i < n; i += 2) {
        double u1 = rng_uniform(g), u2 = rng_uniform(g);
        double r = sqrt(-2.0 * log(1.0 - u1)), a = 6.283185307179586 * u2;
        v[i] = r * cos(a);
        if (i + 1 < n)
            v[i + 1] = r * sin(a);
    }
}

/* CPU seconds of the process, all threads: beside the wall clock, what a phase costs on a
 * machine others share. */
static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef void (*lr_fn)(void *arg, int tid, uint32_t b, uint32_t e);

static void run_par(const lr_ops *o, uint32_t n, lr_fn fn, void *arg)
{
    if (o->par != NULL && o->threads > 1)
        o->par(o->ctx, n, fn, arg);
    else
        fn(arg, 0, 0, n);
}

/* The working state of the range finder. */
typedef struct rf {
    size_t m;
    uint32_t ldq, k;   /* Qd: m x ldq row-major, its first k columns orthonormal */
    double *Qd;
    double *H;         /* (size LR_PBLOCKS * ldq * pmax) projection coefficients per block
                          of rows */
    const lr_ops *o;
} rf;

typedef struct po_ctx {
    rf *f;
    double *Y;
    uint32_t p;
} po_ctx;

/* Q^T Y over the rows of blocks [b, e) of LR_PBLOCKS fixed blocks, each block's sum into
 * its own part of H: which thread does a block changes nothing. */
static void po_accum(void *arg, int tid, uint32_t b, uint32_t e)
{
    (void)tid;
    po_ctx *c = arg;
    const rf *f = c->f;
    const uint32_t k = f->k, p = c->p;
    const size_t rows = (f->m + LR_PBLOCKS - 1) / LR_PBLOCKS;
    for (uint32_t bl = b; bl < e; bl++) {
        double *H = &f->H[(size_t)bl * f->ldq * p];
        const size_t r1 = (bl + 1) * rows < f->m ? (bl + 1) * rows : f->m;
        for (size_t r = bl * rows; r < r1; r++) {
            const double *qr = &f->Qd[r * f->ldq], *yr = &c->Y[r * p];
            for (uint32_t a = 0; a < k; a++) {
                const double qa = qr[a];
                double *ha = &H[(size_t)a * p];
                for (uint32_t q = 0; q < p; q++)
                    ha[q] += qa * yr[q];
            }
        }
    }
}

static void po_update(void *arg, int tid, uint32_t b, uint32_t e)
{
    (void)tid;
    po_ctx *c = arg;
    const rf *f = c->f;
    const uint32_t k = f->k, p = c->p;
    for (size_t r = b; r < e; r++) {
        const double *qr = &f->Qd[r * f->ldq];
        double *yr = &c->Y[r * p];
        for (uint32_t a = 0; a < k; a++) {
            const double qa = qr[a], *ha = &f->H[(size_t)a * p];
            for (uint32_t q = 0; q < p; q++)
                yr[q] -= qa * ha[q];
        }
    }
}

/* Y (m x p row-major) -= Q Q^T Y (classical Gram-Schmidt against the accepted basis, rows
 * spread over the threads), a second time only when some column kept less than
 * LR_REORTH of its norm norm0 (size p): one pass leaves it orthogonal to Q within about
 * 1e-16 / (the share it kept), 1e-13 at most, where the basis is stored as float. */
#define LR_REORTH 1e-3
static void project_out(rf *f, double *Y, uint32_t p, const double *norm0)
{
    const uint32_t k = f->k;
    if (k == 0)
        return;
    po_ctx c = {f, Y, p};
    const size_t hs = (size_t)f->ldq * p;
    for (int pass = 0; pass < 2; pass++) {
        memset(f->H, 0, LR_PBLOCKS * hs * sizeof *f->H);
        run_par(f->o, LR_PBLOCKS, po_accum, &c);
        for (uint32_t t = 1; t < LR_PBLOCKS; t++) /* the blocks' sums into the first, in order */
            for (size_t q = 0; q < (size_t)k * p; q++)
                f->H[q] += f->H[(size_t)t * hs + q];
        run_par(f->o, (uint32_t)f->m, po_update, &c);
        double nn[LR_PMAX];
        memset(nn, 0, sizeof nn);
        for (size_t r = 0; r < f->m; r++)
            for (uint32_t b = 0; b < p; b++)
                nn[b] += Y[r * p + b] * Y[r * p + b];
        int again = 0;
        for (uint32_t b = 0; b < p; b++)
            again |= sqrt(nn[b]) < LR_REORTH * norm0[b];
        if (!again)
            break;
    }
}

/* Orthonormalise the block against itself column by column (two passes each, on a
 * column-major copy Yc of m x p) and append the columns that keep more than 1e-6 of their
 * norm. Returns the count appended. */
static uint32_t append_block(rf *f, const double *Y, uint32_t p, const double *norm0,
                             double *Yc)
{
    const size_t m = f->m;
    const uint32_t k0 = f->k;
    for (size_t r = 0; r < m; r++)
        for (uint32_t b = 0; b < p; b++)
            Yc[(size_t)b * m + r] = Y[r * p + b];
    uint32_t acc = 0; /* accepted columns, compacted to the front of Yc */
    for (uint32_t b = 0; b < p && k0 + acc < f->ldq; b++) {
        double *y = &Yc[(size_t)b * m];
        for (int pass = 0; pass < 2; pass++)
            for (uint32_t a = 0; a < acc; a++) {
                const double *q = &Yc[(size_t)a * m];
                double h = 0;
                for (size_t r = 0; r < m; r++)
                    h += q[r] * y[r];
                for (size_t r = 0; r < m; r++)
                    y[r] -= h * q[r];
            }
        double nn = 0;
        for (size_t r = 0; r < m; r++)
            nn += y[r] * y[r];
        nn = sqrt(nn);
        if (!(nn > 1e-6 * norm0[b]))
            continue; /* in the span already */
        double *dst = &Yc[(size_t)acc * m];
        for (size_t r = 0; r < m; r++)
            dst[r] = y[r] / nn;
        acc++;
    }
    for (size_t r = 0; r < m; r++)
        for (uint32_t a = 0; a < acc; a++)
            f->Qd[r * f->ldq + k0 + a] = Yc[(size_t)a * m + r];
    f->k = k0 + acc;
    return acc;
}

/* Add ||Q_new^T b_t||^2 for the columns [k0, k) to proj2 (size g); B row-major m x g. */
static void add_projection(const rf *f, uint32_t k0, const double *B, uint32_t g,
                           double *proj2, double *P)
{
    const uint32_t w = f->k - k0;
    memset(P, 0, (size_t)w * g * sizeof *P);
    for (size_t r = 0; r < f->m; r++) {
        const double *qr = &f->Qd[r * f->ldq + k0], *br = &B[r * g];
        for (uint32_t a = 0; a < w; a++)
            for (uint32_t t = 0; t < g; t++)
                P[(size_t)a * g + t] += qr[a] * br[t];
    }
    for (uint32_t a = 0; a < w; a++)
        for (uint32_t t = 0; t < g; t++)
            proj2[t] += P[(size_t)a * g + t] * P[(size_t)a * g + t];
}

typedef struct lr_work {
    uint32_t *perm, *grow, *chk;
    double *flux;      /* (size n) reflected flux per column */
    double *om, *Yd, *Yc, *Bg, *bn2, *proj2, *P, *norm0;
    float *W, *Y;
} lr_work;

static void work_free(lr_work *w)
{
    free(w->flux); free(w->perm); free(w->grow); free(w->chk); free(w->om); free(w->Yd); free(w->Yc); free(w->Bg);
    free(w->bn2); free(w->proj2); free(w->P); free(w->norm0); free(w->W); free(w->Y);
}

/* Step 1: the range finder. On return f->k columns of f->Qd span B1 to the error it
 * reports in *err (its growth sample, first bounce). */
static lux_status range_finder(const lr_ops *o, const uint32_t *ptr, const uint32_t *idx,
                               const float *val, rf *f, lr_work *w, double *err)
{
    const uint32_t n = o->nlum, g = n < LR_NGROW ? n : LR_NGROW;
    const uint32_t pmax = n <= LR_SMALL ? n : 2 * LR_BLOCK, Lp = pad8(pmax);
    const size_t m = f->m;
    w->grow = malloc(g * sizeof *w->grow);
    w->om = malloc((size_t)n * pmax * sizeof *w->om);
    w->Yd = malloc(m * pmax * sizeof *w->Yd);
    w->Yc = malloc(m * pmax * sizeof *w->Yc);
    w->Bg = malloc(m * g * sizeof *w->Bg);
    w->bn2 = calloc(g, sizeof *w->bn2);
    w->proj2 = calloc(g, sizeof *w->proj2);
    w->P = malloc((size_t)pmax * g * sizeof *w->P);
    w->norm0 = malloc(pmax * sizeof *w->norm0);
    w->W = malloc(m * Lp * sizeof *w->W);
    w->Y = malloc(m * Lp * sizeof *w->Y);
    f->H = malloc((size_t)LR_PBLOCKS * f->ldq * pmax * sizeof *f->H);
    if (!w->grow || !w->om || !w->Yd || !w->Yc || !w->Bg || !w->bn2 || !w->proj2 || !w->P ||
        !w->norm0 || !w->W || !w->Y || !f->H)
        return LUX_ENOMEM;
    /* the growth sample's first bounce, explicitly */
    draw_columns(n, g, o->seed, 0x6c72677277ull, w->perm, w->grow);
    s0_times(o, ptr, idx, val, NULL, w->grow, g, w->W, Lp);
    o->apply(o->ctx, w->W, w->Y, Lp, 0);
    for (size_t r = 0; r < m; r++)
        for (uint32_t t = 0; t < g; t++) {
            double y = w->Y[r * Lp + t];
            w->Bg[r * g + t] = y;
            w->bn2[t] += y * y;
        }
    bake_rng rng = rng_stream(o->seed, 0x6c726f6d656761ull);
    uint32_t *all = w->perm; /* Omega = I: the columns in order */
    for (;;) {
        uint32_t p = pmax;
        if (n > LR_SMALL && f->k > 0)
            p = LR_BLOCK;
        if (p > f->ldq - f->k)
            p = f->ldq - f->k;
        if (p == 0)
            break;
        if (n <= LR_SMALL) {
            for (uint32_t j = 0; j < n; j++)
                all[j] = j;
            s0_times(o, ptr, idx, val, NULL, all, n, w->W, Lp);
        } else {
            gaussian(&rng, w->om, (size_t)n * p);
            for (uint32_t j = 0; j < n; j++) /* equilibrate: D Omega */
                for (uint32_t q = 0; q < p; q++)
                    w->om[(size_t)j * p + q] *= w->flux[j] > 0 ? 1.0 / w->flux[j] : 0.0;
            s0_times(o, ptr, idx, val, w->om, NULL, p, w->W, Lp);
        }
        o->apply(o->ctx, w->W, w->Y, Lp, 0);
        for (uint32_t b = 0; b < p; b++)
            w->norm0[b] = 0;
        for (size_t r = 0; r < m; r++)
            for (uint32_t b = 0; b < p; b++) {
                double y = w->Y[r * Lp + b];
                w->Yd[r * p + b] = y;
                w->norm0[b] += y * y;
            }
        for (uint32_t b = 0; b < p; b++)
            w->norm0[b] = sqrt(w->norm0[b]);
        project_out(f, w->Yd, p, w->norm0);
        const uint32_t k0 = f->k, added = append_block(f, w->Yd, p, w->norm0, w->Yc);
        add_projection(f, k0, w->Bg, g, w->proj2, w->P);
        if (o->progress)
            o->progress(o->progress_ctx, "rank", f->k, 0);
        *err = 0;
        for (uint32_t t = 0; t < g; t++)
            if (w->bn2[t] > 0) {
                double e = sqrt(fmax(0.0, w->bn2[t] - w->proj2[t]) / w->bn2[t]);
                *err = fmax(*err, e);
            }
        /* the bounced part's error is at most about the first bounce's (the later bounces
           smooth the residual more than the light), and the recorded error is the
           measured one times LR_MARGIN: stop where that lands within the target */
        if (n <= LR_SMALL || added == 0 || *err <= o->target / LR_MARGIN || f->k >= f->ldq)
            break;
    }
    return LUX_OK;
}

typedef struct co_ctx {
    const lr_ops *o;
    const uint32_t *ptr, *idx;
    const float *val, *Z;
    uint32_t k, Lk;
    double *acc;       /* (size threads * k) */
    float *C;
} co_ctx;

static void co_columns(void *arg, int tid, uint32_t b, uint32_t e)
{
    co_ctx *c = arg;
    const lr_ops *o = c->o;
    const uint32_t k = c->k;
    double *acc = &c->acc[(size_t)tid * k];
    for (uint32_t j = b; j < e; j++) {
        memset(acc, 0, k * sizeof *acc);
        for (uint32_t q = c->ptr[j]; q < c->ptr[j + 1]; q++)
            for (uint32_t ch = 0; ch < o->nch; ch++) {
                const double s = colour(o, j, ch) * c->val[q];
                const float *zr = &c->Z[((size_t)ch * o->nc + c->idx[q]) * c->Lk];
                for (uint32_t a = 0; a < k; a++)
                    acc[a] += s * zr[a];
            }
        for (uint32_t a = 0; a < k; a++)
            c->C[(size_t)j * k + a] = (float)acc[a];
    }
}

/* Step 2: C (k x n column-major) = (T^T Q)^T S0, columns spread over the threads. Qf: m x Lk
 * row-major float. */
static lux_status coefficients(const lr_ops *o, const uint32_t *ptr, const uint32_t *idx,
                               const float *val, const float *Qf, uint32_t k, uint32_t Lk,
                               float *C)
{
    const size_t m = (size_t)o->nch * o->nc;
    const int nt = o->threads > 1 ? o->threads : 1;
    float *Z = malloc(m * Lk * sizeof *Z);
    double *acc = malloc(((size_t)nt * k + 1) * sizeof *acc);
    if (!Z || !acc) {
        free(Z);
        free(acc);
        return LUX_ENOMEM;
    }
    o->apply(o->ctx, Qf, Z, Lk, 1);
    co_ctx c = {o, ptr, idx, val, Z, k, Lk, acc, C};
    run_par(o, o->nlum, co_columns, &c);
    free(Z);
    free(acc);
    return LUX_OK;
}

/* Area-weighted energy per channel of the basis part of a block, all luminaires at full:
 * sum_i area_i sum_q X(ch i, q) c1s_q. */
static void block_energy(const lr_ops *o, const float *X, uint32_t L, uint32_t k,
                         const double *c1s, double e[3])
{
    for (uint32_t ch = 0; ch < o->nch; ch++) {
        double s = 0;
        for (uint32_t i = 0; i < o->nc; i++) {
            const float *xr = &X[((size_t)ch * o->nc + i) * L];
            double rs = 0;
            for (uint32_t q = 0; q < k; q++)
                rs += xr[q] * c1s[q];
            s += (double)o->area[i] * rs;
        }
        e[ch] = s;
    }
}

/* Step 3: acc = sum_b T^b X (X = cur on entry: m x L), stopping as the dense bake does. */
static lux_status series(const lr_ops *o, float *cur, float *acc, uint32_t L, uint32_t k,
                         const double *c1s, lr_result *r)
{
    const size_t m = (size_t)o->nch * o->nc, mL = m * L;
    float *nxt = malloc(mL * sizeof *nxt), *mine = nxt; /* cur stays the caller's */
    if (nxt == NULL)
        return LUX_ENOMEM;
    memcpy(acc, cur, mL * sizeof *acc);
    double total[3] = {o->total[0], o->total[1], o->total[2]}, e[3] = {0, 0, 0};
    double eprev[3] = {0, 0, 0};
    const int cap = o->bounces < 0 ? BOUNCE_CAP : o->bounces;
    int b = 0;
    for (;;) {
        if (b > 0) {
            o->apply(o->ctx, cur, nxt, L, 0);
            float *t = cur;
            cur = nxt;
            nxt = t;
            for (size_t q = 0; q < mL; q++)
                acc[q] += cur[q];
        }
        b++;
        if (o->progress)
            o->progress(o->progress_ctx, "bounce", (uint64_t)b, 0);
        memcpy(eprev, e, sizeof e);
        block_energy(o, cur, L, k, c1s, e);
        int small = 1;
        r->last = 0;
        for (uint32_t ch = 0; ch < o->nch; ch++) {
            total[ch] += e[ch];
            double fr = total[ch] > 0 ? e[ch] / total[ch] : 0;
            r->last = fmax(r->last, fr);
            if (fr >= AUTO_STOP)
                small = 0;
        }
        if (b >= cap || (o->bounces < 0 && small))
            break;
    }
    r->bounces = b;
    r->capped = o->bounces < 0 && r->last >= AUTO_STOP;
    /* the tail past the cap, as transfer.c: the last bounce times q / (1 - q), q per
       channel from the totals of all luminaires */
    for (uint32_t ch = 0; r->capped && ch < o->nch; ch++) {
        if (!(eprev[ch] > 0) || !(e[ch] > 0) || !(e[ch] < eprev[ch]))
            continue;
        double q = e[ch] / eprev[ch], fq = q / (1 - q);
        r->qmax = fmax(r->qmax, q);
        for (size_t i = (size_t)ch * o->nc * L; i < ((size_t)ch + 1) * o->nc * L; i++)
            acc[i] += (float)(fq * cur[i]);
    }
    free(mine);
    return LUX_OK;
}

typedef struct ce_ctx {
    const lr_ops *o;
    const float *acc, *C;
    uint32_t L, k;
    const uint32_t *chk;
    double *err;       /* (size nchk) */
} ce_ctx;

static void ce_columns(void *arg, int tid, uint32_t b, uint32_t e)
{
    (void)tid;
    ce_ctx *c = arg;
    const size_t m = (size_t)c->o->nch * c->o->nc;
    const uint32_t k = c->k;
    for (uint32_t t = b; t < e; t++) {
        const float *cj = &c->C[(size_t)c->chk[t] * k];
        double d2 = 0, n2 = 0;
        for (size_t r = 0; r < m; r++) {
            const float *ar = &c->acc[r * c->L];
            double ap = 0;
            for (uint32_t q = 0; q < k; q++)
                ap += (double)ar[q] * cj[q];
            double ex = ar[k + t];
            d2 += (ex - ap) * (ex - ap);
            n2 += ex * ex;
        }
        c->err[t] = n2 > 0 ? sqrt(d2 / n2) : 0;
    }
}

/* Step 4: max over the checked columns of ||Sb_j - U C_j|| / ||Sb_j||, the explicit Sb_j in
 * acc's columns k.. (one column per work item); -1 when out of memory. */
static double check_error(const lr_ops *o, const float *acc, uint32_t L, uint32_t k,
                          const float *C, const uint32_t *chk, uint32_t nchk)
{
    double *err = calloc(nchk + 1, sizeof *err), worst = 0;
    if (err == NULL)
        return -1;
    ce_ctx c = {o, acc, C, L, k, chk, err};
    run_par(o, nchk, ce_columns, &c);
    for (uint32_t t = 0; t < nchk; t++)
        worst = fmax(worst, err[t]);
    free(err);
    return worst;
}

/* The columns to check: all when n <= cnt, else half at random and the rest the suspects,
 * the largest flux / ||C_j|| (reflected light the basis holds least of) not drawn yet. */
static void pick_checks(uint32_t n, uint32_t cnt, uint32_t seed, const float *C, uint32_t k,
                        const double *flux, uint32_t *perm, uint32_t *out)
{
    const uint32_t nr = cnt == n ? cnt : cnt / 2;
    draw_columns(n, nr, seed, 0x6c72636865636bull, perm, out);
    for (uint32_t t = nr; t < cnt; t++) {
        double best = -1;
        uint32_t at = t;
        for (uint32_t u = t; u < n; u++) { /* perm[t..n) are the columns not drawn */
            const uint32_t j = perm[u];
            double c2 = 0;
            for (uint32_t q = 0; q < k; q++)
                c2 += (double)C[(size_t)j * k + q] * C[(size_t)j * k + q];
            double score = flux[j] > 0 ? flux[j] / (sqrt(c2) + 1e-300) : 0;
            if (score > best) {
                best = score;
                at = u;
            }
        }
        uint32_t tmp = perm[t];
        perm[t] = perm[at];
        perm[at] = tmp;
        out[t] = perm[t];
    }
}

lux_status lowrank_bounced(const lr_ops *o, const uint32_t *ptr, const uint32_t *idx,
                           const float *val, lr_result *r, lux_diag *d)
{
    memset(r, 0, sizeof *r);
    const uint32_t n = o->nlum;
    const size_t m = (size_t)o->nch * o->nc;
    rf f = {m, n < LR_KMAX ? n : LR_KMAX, 0, NULL, NULL, o};
    lr_work w;
    memset(&w, 0, sizeof w);
    float *Qf = NULL, *cur = NULL, *acc = NULL;
    double *c1s = NULL, ferr = 0;
    lux_status s = LUX_ENOMEM;
    double t0 = now_s(), c0 = cpu_s();
    f.Qd = malloc(m * f.ldq * sizeof *f.Qd);
    w.perm = malloc(n * sizeof *w.perm);
    w.flux = malloc(n * sizeof *w.flux);
    if (w.flux != NULL)
        reflected_flux(o, ptr, idx, val, w.flux);
    if (f.Qd == NULL || w.perm == NULL || w.flux == NULL ||
        range_finder(o, ptr, idx, val, &f, &w, &ferr) != LUX_OK)
        goto out;
    const uint32_t k = f.k, Lk = pad8(k);
    r->range_err = (float)ferr;
    Qf = malloc(m * Lk * sizeof *Qf);
    r->C = malloc(((size_t)k * n + 1) * sizeof *r->C);
    c1s = calloc(k ? k : 1, sizeof *c1s);
    if (!Qf || !r->C || !c1s)
        goto out;
    for (size_t q = 0; q < m * Lk; q++)
        Qf[q] = 0;
    for (size_t row = 0; row < m; row++)
        for (uint32_t q = 0; q < k; q++)
            Qf[row * Lk + q] = (float)f.Qd[row * f.ldq + q];
    free(f.Qd);
    f.Qd = NULL;
    if (coefficients(o, ptr, idx, val, Qf, k, Lk, r->C) != LUX_OK)
        goto out;
    for (uint32_t j = 0; j < n; j++)
        for (uint32_t q = 0; q < k; q++)
            c1s[q] += r->C[(size_t)j * k + q];
    r->range_s = now_s() - t0;
    r->range_cpu = cpu_s() - c0;

    /* the series on [Q | explicit first bounces of the check sample] */
    t0 = now_s();
    c0 = cpu_s();
    const uint32_t nchk = n < LR_NCHECK ? n : LR_NCHECK, L = pad8(k + nchk);
    w.chk = malloc(nchk * sizeof *w.chk);
    cur = malloc(m * L * sizeof *cur);
    acc = malloc(m * L * sizeof *acc);
    free(w.W);
    w.W = malloc(m * L * sizeof *w.W);
    if (!w.chk || !cur || !acc || !w.W)
        goto out;
    pick_checks(n, nchk, o->seed, r->C, k, w.flux, w.perm, w.chk);
    s0_times(o, ptr, idx, val, NULL, w.chk, nchk, w.W, L);
    o->apply(o->ctx, w.W, cur, L, 0);
    for (size_t row = 0; row < m; row++) {
        float *cr = &cur[row * L];
        memmove(cr + k, cr, nchk * sizeof *cr);
        memcpy(cr, &Qf[row * Lk], k * sizeof *cr);
        for (uint32_t q = k + nchk; q < L; q++)
            cr[q] = 0;
    }
    free(Qf);
    Qf = NULL;
    if (series(o, cur, acc, L, k, c1s, r) != LUX_OK)
        goto out;
    const double measured = check_error(o, acc, L, k, r->C, w.chk, nchk);
    if (measured < 0)
        goto out;
    r->measured = (float)measured;
    r->err = nchk == n ? r->measured : (float)(LR_MARGIN * r->measured);
    r->checked = nchk;
    r->U = malloc((m * k + 1) * sizeof *r->U);
    if (r->U == NULL)
        goto out;
    for (uint32_t q = 0; q < k; q++)
        for (size_t row = 0; row < m; row++)
            r->U[(size_t)q * m + row] = acc[row * L + q];
    r->k = k;
    r->series_s = now_s() - t0;
    r->series_cpu = cpu_s() - c0;
    s = LUX_OK;
out:
    free(f.Qd);
    free(f.H);
    free(Qf);
    free(cur);
    free(acc);
    free(c1s);
    work_free(&w);
    if (s != LUX_OK) {
        free(r->U);
        free(r->C);
        r->U = r->C = NULL;
        return lux_diag_set(d, s, 0, NULL, "out of memory for the low-rank bounced part");
    }
    return LUX_OK;
}

void lowrank_column(const lux_venue *v, uint32_t j, float *col)
{
    const size_t nc = v->ncaches, m = (size_t)v->nchannels * nc;
    const uint32_t k = v->s_rank;
    for (size_t r = 0; r < m; r++)
        col[r] = 0;
    for (uint32_t q = 0; q < k; q++) {
        const float c = v->sb_C[(size_t)j * k + q], *u = &v->sb_U[(size_t)q * m];
        for (size_t r = 0; r < m; r++)
            col[r] += u[r] * c;
    }
    for (uint32_t e = v->sd_ptr[j]; e < v->sd_ptr[j + 1]; e++)
        for (uint32_t ch = 0; ch < v->nchannels; ch++)
            col[(size_t)ch * nc + v->sd_idx[e]] +=
                (float)(v->sd_val[e] * (v->nchannels == 1 ? 1.0 : (double)v->lum[j].color[ch]));
}
