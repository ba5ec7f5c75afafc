/* The factored Gram kept for the current weights (core/sopn.h sopn_state) against the
 * venue's dense expansion (tests/sop_fixture.h, built entry by entry from the contract)
 * and against apply / apply_t (sop_light, sop_light_t, which test_sop checks): the
 * gradient hook g = Sᵀ W² (b - S x) and the Gram columns of the gram_cols hook, with a
 * direct part, 1 and 3 channels, weights off the common one, after updates by rows and
 * afresh; an updated state equals a fresh one to rounding. No heap call in the state's
 * work after its memory is handed over (tests/heap_count.h). */
#include "harness.h"
#include "heap_count.h"
#include "sop_fixture.h"
#include "../core/sop.h"
#include "../core/sopn.h"

#include <math.h>

/* The state's work makes no heap call (not counted under ASan, which owns malloc). */
#ifndef HEAP_COUNT_SKIP
#define HEAP_START() do { heap_calls = 0; heap_counting = 1; } while (0)
#define HEAP_NONE() do { heap_counting = 0; CHECK_EQ_INT((int)heap_calls, 0); } while (0)
#else
#define HEAP_START() do { } while (0)
#define HEAP_NONE() do { } while (0)
#endif

typedef struct fx {
    sopf f;
    size_t m, n, k;
    double *gu, *w, *b, *x, *g, *r, *gt, *G, *scr;
    void *mem;
    sopn_state st;
} fx;

static void fx_make(fx *t, uint32_t nc, uint32_t nch, uint32_t n, uint32_t k, uint64_t seed)
{
    memset(t, 0, sizeof *t);
    sopf_make(&t->f, nc, nch, n, k, 0.3, seed);
    t->m = (size_t)nc * nch, t->n = n, t->k = k;
    size_t m = t->m;
    t->gu = calloc(k * k + 1, sizeof(double));
    t->w = calloc(m, sizeof(double)), t->b = calloc(m, sizeof(double));
    t->r = calloc(m, sizeof(double));
    t->x = calloc(n, sizeof(double)), t->g = calloc(n, sizeof(double));
    t->gt = calloc(n, sizeof(double));
    t->G = calloc((size_t)n * n, sizeof(double));
    t->scr = calloc(m + k + 1, sizeof(double));
    t->mem = aligned_alloc(64, sopn_state_bytes(m, n, k));
    sopn_gram(&t->f.lo, t->gu, t->scr, m);
    sopn_state_init(&t->st, &t->f.lo, t->mem);
    for (size_t i = 0; i < m; i++) {
        t->w[i] = 1.5; /* the common weight */
        t->b[i] = i % 4 == 1 ? 0.0 : 100.0 * sopf_u01(&t->f.rng); /* unpainted rows: 0 */
    }
    for (size_t j = 0; j < n; j++) /* about a third at zero */
        t->x[j] = sopf_u01(&t->f.rng) < 0.35 ? 0.0 : sopf_u01(&t->f.rng);
}

static void fx_free(fx *t)
{
    sopf_free(&t->f);
    free(t->gu), free(t->w), free(t->b), free(t->r), free(t->x), free(t->g), free(t->gt);
    free(t->G), free(t->scr), free(t->mem);
}

/* Weight rows [i0, i0 + cnt) off the common one (0, 0.3, 4 in turn). */
static void paint(fx *t, size_t i0, size_t cnt, double scale)
{
    static const double ws[3] = {0.0, 0.3, 4.0};
    for (size_t i = i0; i < i0 + cnt && i < t->m; i++)
        t->w[i] = scale * ws[i % 3];
}

/* ||W a_j|| from the dense expansion, and ||W b||, ||W A||_F. */
static double wcol(const fx *t, size_t j)
{
    double s = 0;
    for (size_t i = 0; i < t->m; i++) {
        double a = t->w[i] * (t->f.xd[j * t->m + i] + t->f.xb[j * t->m + i]);
        s += a * a;
    }
    return sqrt(s);
}

/* The hook's gradient against sop_light / sop_light_t: relative 1e-10 of
 * ||W a_j|| (||W b|| + ||W A|| ||x||). */
static void check_gradient(fx *t, int fresh)
{
    const lux_venue *v = &t->f.lo;
    HEAP_START();
    int ok = sopn_state_gradient(&t->st, v, t->gu, t->w, t->b, t->x, t->g, fresh);
    CHECK(ok == 1);
    HEAP_NONE();
    sop_light(v, SOP_ALL, t->x, t->r);
    double wb = 0, wa = 0, xx = 0;
    for (size_t i = 0; i < t->m; i++) {
        wb += t->w[i] * t->w[i] * t->b[i] * t->b[i];
        t->r[i] = t->w[i] * t->w[i] * (t->b[i] - t->r[i]);
    }
    sop_light_t(v, SOP_ALL, t->r, t->gt);
    for (size_t j = 0; j < t->n; j++) {
        double c = wcol(t, j);
        wa += c * c, xx += t->x[j] * t->x[j];
    }
    for (size_t j = 0; j < t->n; j++)
        CHECK_NEAR(t->g[j], t->gt[j], 1e-10 * wcol(t, j) * (sqrt(wb) + sqrt(wa * xx)) + 1e-300);
}

/* The Gram columns of js[nf .. nf + c) against the expansion's s_aᵀ W² s_b. */
static void check_gram(fx *t, const int *js, int nf, int c, int fresh)
{
    const lux_venue *v = &t->f.lo;
    size_t ld = (size_t)(nf + c);
    HEAP_START();
    int ok = sopn_state_gram_cols(&t->st, v, t->gu, t->w, js, nf, c, t->G, ld, t->scr, t->k,
                                  fresh);
    CHECK(ok == 1);
    HEAP_NONE();
    for (int s = 0; s < c; s++)
        for (int a = 0; a <= nf + s; a++) {
            size_t ja = (size_t)js[a], jb = (size_t)js[nf + s];
            long double e = 0;
            for (size_t i = 0; i < t->m; i++)
                e += (long double)t->w[i] * t->w[i] *
                     (t->f.xd[ja * t->m + i] + t->f.xb[ja * t->m + i]) *
                     (t->f.xd[jb * t->m + i] + t->f.xb[jb * t->m + i]);
            CHECK_NEAR(t->G[(size_t)s * ld + (size_t)a], (double)e,
                       1e-12 * wcol(t, ja) * wcol(t, jb) + 1e-300);
        }
}

/* The column norms from the state against sopn_colnorms (K afresh from every row) and
 * the expansion. */
static void check_colnorms(fx *t)
{
    double *c = calloc(t->n, sizeof *c), *c2 = calloc(t->n, sizeof *c2);
    size_t len = t->k * t->k + t->m + t->k;
    double *s = calloc(len, sizeof *s);
    HEAP_START();
    int ok = sopn_state_colnorms(&t->st, &t->f.lo, t->gu, t->w, c);
    CHECK(ok == 1);
    HEAP_NONE();
    CHECK(sopn_colnorms(&t->f.lo, t->w, c2, s, len) == 1);
    for (size_t j = 0; j < t->n; j++) {
        CHECK_NEAR(c[j], wcol(t, j), 1e-10 * wcol(t, j) + 1e-300);
        CHECK_NEAR(c[j], c2[j], 1e-10 * c2[j] + 1e-300);
    }
    free(c), free(c2), free(s);
}

/* K and H of two states for the same weights agree to rounding. */
static void check_same(const fx *t, const sopn_state *a, const sopn_state *b)
{
    double km = 0, hm = 0;
    for (size_t i = 0; i < t->k * t->k; i++)
        km = fmax(km, fabs(b->K[i]));
    for (size_t i = 0; i < t->k * t->n; i++)
        hm = fmax(hm, fabs(b->H[i]));
    for (size_t i = 0; i < t->k * t->k; i++)
        CHECK_NEAR(a->K[i], b->K[i], 1e-12 * km);
    for (size_t i = 0; i < t->k * t->n; i++)
        CHECK_NEAR(a->H[i], b->H[i], 1e-12 * hm + 1e-300);
}

static void run_family(uint32_t nc, uint32_t nch, uint32_t n, uint32_t k, uint64_t seed)
{
    fx t;
    fx_make(&t, nc, nch, n, k, seed);
    const lux_venue *v = &t.f.lo;
    paint(&t, t.m / 5, t.m / 7, 1.0);
    /* afresh: K and H from P and gu plus the painted rows */
    CHECK_EQ_INT(sopn_state_update(&t.st, v, t.gu, t.w), 3);
    CHECK_EQ_INT(sopn_state_update(&t.st, v, t.gu, t.w), 1); /* nothing changed */
    check_gradient(&t, 1);
    check_gradient(&t, 0); /* the kept Sᵀ W² b */
    check_gradient(&t, 1); /* the same W² b: kept */
    t.b[t.m / 2] += 25.0;  /* one row of b: the same weights, Sᵀ W² b again */
    check_gradient(&t, 1);
    int js[64], nj = 0;
    for (size_t j = 0; j < t.n && nj < 64; j += 2)
        js[nj++] = (int)j;
    for (size_t j = 1; j < t.n && nj < 64; j += 2)
        js[nj++] = (int)j;
    check_gram(&t, js, nj / 2, nj - nj / 2, 1);
    check_gram(&t, js, 0, nj, 0);
    check_colnorms(&t);
    /* strokes: a few rows change (some back to the common weight), K and H updated */
    void *mem2 = aligned_alloc(64, sopn_state_bytes(t.m, t.n, t.k));
    sopn_state fresh;
    sopn_state_init(&fresh, v, mem2);
    for (int stroke = 0; stroke < 3; stroke++) {
        paint(&t, (size_t)(stroke * 11 + 3) % t.m, 9, 0.5 + stroke);
        t.w[t.m / 5 + (size_t)stroke] = 1.5;
        for (size_t j = 0; j < t.n; j++)
            t.x[j] = t.x[j] > 0 ? t.x[j] * 1.1 : 0.0;
        t.b[(size_t)stroke * 7 % t.m] += 50.0;
        check_gradient(&t, 1);
        CHECK_EQ_INT((int)t.st.update_count, stroke + 1);
        check_gram(&t, js, nj - 3, 3, 1);
        fresh.valid = 0;
        CHECK_EQ_INT(sopn_state_update(&fresh, v, t.gu, t.w), 3);
        check_same(&t, &t.st, &fresh);
        check_colnorms(&t);
    }
    /* targets on a few rows only (Sᵀ W² b from those rows of U), and on most */
    for (size_t i = 0; i < t.m; i++)
        t.b[i] = i % 10 == 3 ? 80.0 + (double)i : 0.0;
    check_gradient(&t, 1);
    /* strokes on those: a row of b to 0, a new one, a weight where b is not 0: Sᵀ W² b
     * updated from those rows, equal to afresh (a second state) to rounding */
    unsigned long au = t.st.atb_update_count;
    for (size_t s2 = 0; s2 < 3; s2++) {
        t.b[(s2 * 10 + 3) % t.m] = 0.0;
        t.b[(s2 * 10 + 5) % t.m] = 40.0 + (double)s2;
        t.w[(s2 * 10 + 13) % t.m] *= 1.5;
        check_gradient(&t, 1);
    }
    CHECK_EQ_INT((int)(t.st.atb_update_count - au), 3);
    fresh.valid = 0, fresh.atb_valid = 0, fresh.yb_valid = 0;
    unsigned long af = fresh.atb_fresh_count;
    CHECK_EQ_INT(sopn_state_gradient(&fresh, v, t.gu, t.w, t.b, t.x, t.g, 1), 1);
    CHECK_EQ_INT((int)(fresh.atb_fresh_count - af), 1);
    CHECK_EQ_INT(fresh.yb_valid, 1); /* the few-rows afresh: Sdᵀ and Uᵀ apart */
    double am = 0;
    for (size_t j = 0; j < t.n; j++)
        am = fmax(am, fabs(fresh.atb[j]));
    for (size_t j = 0; j < t.n; j++)
        CHECK_NEAR(t.st.atb[j], fresh.atb[j], 1e-12 * am + 1e-300);
    for (size_t i = 0; i < t.m; i++)
        t.b[i] = i % 10 == 3 ? 0.0 : 30.0 + (double)(i % 7);
    check_gradient(&t, 1);
    /* past the update count: afresh again */
    t.st.updates = 32;
    paint(&t, 0, 3, 2.0);
    CHECK_EQ_INT(sopn_state_update(&t.st, v, t.gu, t.w), 3);
    check_gradient(&t, 0);
    /* no Uᵀ U: every row */
    t.st.valid = 0;
    CHECK_EQ_INT(sopn_state_update(&t.st, v, NULL, t.w), 3);
    check_gradient(&t, 1);
    free(mem2);
    fx_free(&t);
}

TEST(three_channels_rank_seven) { run_family(150, 3, 13, 7, 1); }
TEST(one_channel_rank_thirteen) { run_family(200, 1, 9, 13, 2); }
TEST(rank_past_a_row_block) { run_family(90, 3, 17, 70, 3); }

/* The state operator's apply keeps (x, S x): sopn_state_light gives it back bit for bit
 * for the same x (== sop_light exactly), and declines for any other x, however close. */
static void run_light(uint32_t nc, uint32_t nch, uint32_t n, uint32_t k, uint64_t seed)
{
    fx t;
    fx_make(&t, nc, nch, n, k, seed);
    const lux_venue *v = &t.f.lo;
    sopn_ctx ctx;
    nnls_operator op;
    sopn_operator_state(&ctx, v, t.gu, &t.st, &op);
    double *y = calloc(t.m, sizeof(double)), *ref = calloc(t.m, sizeof(double));
    CHECK_EQ_INT(sopn_state_light(&t.st, v, t.x, y), 0); /* nothing kept yet */
    HEAP_START();
    op.apply(op.ctx, t.x, t.r);
    for (size_t i = 0; i < t.m; i++)
        y[i] = -1.0;
    int hit = sopn_state_light(&t.st, v, t.x, y);
    HEAP_NONE();
    CHECK_EQ_INT(hit, 1);
    sop_light(v, SOP_ALL, t.x, ref);
    CHECK(memcmp(y, ref, t.m * sizeof *y) == 0);
    CHECK(memcmp(t.r, ref, t.m * sizeof *y) == 0);
    /* one entry changed by one ulp: not the kept x */
    size_t j = t.n / 2;
    t.x[j] = nextafter(t.x[j], 2.0);
    for (size_t i = 0; i < t.m; i++)
        y[i] = -1.0;
    CHECK_EQ_INT(sopn_state_light(&t.st, v, t.x, y), 0);
    CHECK(y[0] == -1.0 && y[t.m - 1] == -1.0); /* untouched */
    op.apply(op.ctx, t.x, t.r); /* the new x is kept */
    CHECK_EQ_INT(sopn_state_light(&t.st, v, t.x, y), 1);
    sop_light(v, SOP_ALL, t.x, ref);
    CHECK(memcmp(y, ref, t.m * sizeof *y) == 0);
    free(y), free(ref);
    fx_free(&t);
}

TEST(kept_light_three_channels) { run_light(150, 3, 13, 7, 5); }
TEST(kept_light_one_channel) { run_light(200, 1, 9, 13, 6); }

/* A dense venue or rank 0: the hooks decline. */
TEST(declines_without_factors)
{
    fx t;
    fx_make(&t, 40, 3, 5, 3, 4);
    CHECK_EQ_INT(sopn_state_gradient(&t.st, &t.f.de, t.gu, t.w, t.b, t.x, t.g, 1), 0);
    int js[2] = {0, 1};
    CHECK_EQ_INT(sopn_state_gram_cols(&t.st, &t.f.de, t.gu, t.w, js, 1, 1, t.G, 2, t.scr, 3, 1),
                 0);
    fx_free(&t);
}

int main(void)
{
    RUN(three_channels_rank_seven);
    RUN(one_channel_rank_thirteen);
    RUN(rank_past_a_row_block);
    RUN(declines_without_factors);
    RUN(kept_light_three_channels);
    RUN(kept_light_one_channel);
    return TEST_DONE();
}
