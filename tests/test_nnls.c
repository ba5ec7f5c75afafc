/* core/nnls against independent truth: KKT conditions recomputed here in long double on
 * the stacked system [WA; sqrt(mu) I], brute force over every active set (each column
 * free, at 0 or at u) solved by normal equations in long double (a different method
 * from the solver's Householder QR), closed forms, and exact constructions. */
#include "harness.h"

#include <float.h>

#include "../core/nnls.h"

static unsigned long long rng_state = 0x9E3779B97F4A7C15ULL;
static double rnd(void) /* uniform [0, 1) */
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) * (1.0 / 9007199254740992.0);
}
static double rndn(void) /* roughly normal */
{
    return (rnd() + rnd() + rnd() + rnd() - 2.0) * 1.7320508075688772;
}

#define MMAX 200
#define NMAX 64
static double gA[MMAX * NMAX], gb[MMAX], gw[MMAX], gu[NMAX], gx[NMAX], gx2[NMAX];
static unsigned char gblock[1 << 23];
static lux_arena garena;
static nnls_workspace *gws;

static nnls_workspace *workspace(void)
{
    if (gws == NULL) {
        arena_init(&garena, gblock, sizeof gblock, 0);
        if (nnls_workspace_init(&gws, &garena, MMAX, NMAX) != LUX_OK)
            return NULL;
    }
    return gws;
}

/* Objective of the stacked system at x, in long double. */
static long double objective_ld(const nnls_problem *p, const double *x)
{
    long double f = 0;
    for (int i = 0; i < p->m; i++) {
        long double r = -(long double)p->b[i];
        for (int j = 0; j < p->n; j++)
            r += (long double)p->A[(size_t)i + (size_t)j * (size_t)p->lda] * x[j];
        long double wi = p->w ? p->w[i] : 1.0L;
        f += wi * wi * r * r;
    }
    for (int j = 0; j < p->n; j++)
        f += (long double)p->mu * x[j] * x[j];
    return f;
}

/* Worst KKT violation / tau_j (tau_j = NNLS_KKT_TOL eps ||at_j|| (||bt|| + ||At||_F ||x||)),
 * and feasibility (returns +inf if x leaves the box). */
static double kkt_ratio(const nnls_problem *p, const double *x)
{
    static long double r[400], cn[200]; /* up to the largest test problem */
    long double bn = 0, af = 0, xn = 0;
    for (int i = 0; i < p->m; i++) {
        long double wi = p->w ? p->w[i] : 1.0L, s = p->b[i];
        for (int j = 0; j < p->n; j++)
            s -= (long double)p->A[(size_t)i + (size_t)j * (size_t)p->lda] * x[j];
        r[i] = wi * wi * s;
        bn += wi * wi * (long double)p->b[i] * p->b[i];
    }
    for (int j = 0; j < p->n; j++) {
        double uj = p->u ? p->u[j] : INFINITY;
        if (!(x[j] >= 0 && x[j] <= uj))
            return INFINITY;
        xn += (long double)x[j] * x[j];
    }
    double worst = 0;

    for (int j = 0; j < p->n; j++) {
        long double c = p->mu;
        for (int i = 0; i < p->m; i++) {
            long double wi = p->w ? p->w[i] : 1.0L, a = p->A[(size_t)i + (size_t)j * (size_t)p->lda];
            c += wi * wi * a * a;
        }
        cn[j] = sqrtl(c);
        af += c;
    }
    long double scale = NNLS_KKT_TOL * DBL_EPSILON * (sqrtl(bn) + sqrtl(af) * sqrtl(xn));
    for (int j = 0; j < p->n; j++) {
        long double g = -(long double)p->mu * x[j];
        for (int i = 0; i < p->m; i++)
            g += (long double)p->A[(size_t)i + (size_t)j * (size_t)p->lda] * r[i];
        double uj = p->u ? p->u[j] : INFINITY;
        long double v;
        if (uj == 0)
            v = 0;
        else if (x[j] == 0)
            v = g > 0 ? g : 0;
        else if (x[j] == uj)
            v = g < 0 ? -g : 0;
        else
            v = fabsl(g);
        long double t = scale * cn[j];
        double q = v == 0 ? 0.0 : (t > 0 ? (double)(v / t) : INFINITY);
        if (q > worst)
            worst = q;
    }
    return worst;
}

static long double bt_norm2(const nnls_problem *p)
{
    long double s = 0;
    for (int i = 0; i < p->m; i++) {
        long double wi = p->w ? p->w[i] : 1.0L;
        s += wi * wi * (long double)p->b[i] * p->b[i];
    }
    return s;
}

/* Solve (A, b, ...) with the shared workspace; checks the result's own figures against
 * a recomputation. */
static lux_status solve(const nnls_problem *p, const double *x0, double *x, nnls_result *res)
{
    nnls_options o = {0, x0};
    lux_status st = nnls_solve(workspace(), p, &o, x, res);
    if (st == LUX_OK || st == LUX_ENOCONV) { /* figures recomputed from x, to rounding */
        long double f = objective_ld(p, x), af = 0, xn = 0;
        for (int j = 0; j < p->n; j++) {
            xn += (long double)x[j] * x[j];
            af += p->mu;
            for (int i = 0; i < p->m; i++) {
                long double wi = p->w ? p->w[i] : 1.0L, a = p->A[(size_t)i + (size_t)j * (size_t)p->lda];
                af += wi * wi * a * a;
            }
        }
        double slack = 64 * DBL_EPSILON * (double)(sqrtl(bt_norm2(p)) + sqrtl(af) * sqrtl(xn));
        CHECK_NEAR(sqrt(res->objective), sqrt((double)f), 1e-12 * sqrt((double)f) + slack);
    }
    return st;
}

/* Brute force: every assignment of free / at 0 / at u, the free part by normal equations
 * with Cholesky in long double (Gram matrix G = AᵀW²A + mu I and h = AᵀW²b formed once),
 * objective xᵀGx - 2hᵀx + bᵀW²b; the best over the feasible assignments. */
static double brute_force(const nnls_problem *p)
{
    int n = p->n, m = p->m, base = p->u ? 3 : 2;
    static long double Gf[NMAX][NMAX], hf[NMAX];
    long double bb = 0;
    for (int i = 0; i < m; i++) {
        long double wi = p->w ? p->w[i] : 1.0L;
        bb += wi * wi * (long double)p->b[i] * p->b[i];
    }
    for (int a = 0; a < n; a++) {
        const double *ca = p->A + (size_t)a * (size_t)p->lda;
        hf[a] = 0;
        for (int i = 0; i < m; i++) {
            long double wi = p->w ? p->w[i] : 1.0L;
            hf[a] += wi * wi * (long double)ca[i] * p->b[i];
        }
        for (int c = 0; c <= a; c++) {
            const double *cc = p->A + (size_t)c * (size_t)p->lda;
            long double sum = a == c ? (long double)p->mu : 0.0L;
            for (int i = 0; i < m; i++) {
                long double wi = p->w ? p->w[i] : 1.0L;
                sum += wi * wi * (long double)ca[i] * cc[i];
            }
            Gf[a][c] = Gf[c][a] = sum;
        }
    }
    long total = 1;
    for (int j = 0; j < n; j++)
        total *= base;
    long double best = INFINITY;
    for (long code = 0; code < total; code++) {
        int st[NMAX], fr[NMAX], nf = 0, skip = 0;
        long c = code;
        long double x[NMAX];
        for (int j = 0; j < n; j++) {
            st[j] = (int)(c % base);
            c /= base;
            x[j] = st[j] == 2 ? p->u[j] : 0.0;
            if (st[j] == 1)
                fr[nf++] = j;
            if (st[j] == 2 && !isfinite(p->u[j]))
                skip = 1; /* a bound of +inf cannot be attained */
        }
        if (skip)
            continue;
        if (nf > 0) {
            long double G[NMAX][NMAX], h[NMAX];
            for (int a = 0; a < nf; a++) {
                h[a] = hf[fr[a]];
                for (int j = 0; j < n; j++)
                    if (st[j] == 2)
                        h[a] -= Gf[fr[a]][j] * x[j];
                for (int bq = 0; bq <= a; bq++)
                    G[a][bq] = Gf[fr[a]][fr[bq]];
            }
            int ok = 1; /* Cholesky (lower), refusing (near-)singular free sets */
            for (int a = 0; a < nf && ok; a++) {
                long double d = G[a][a], d0 = G[a][a];
                for (int t = 0; t < a; t++)
                    d -= G[a][t] * G[a][t];
                if (!(d > 1e-14L * d0)) {
                    ok = 0;
                    break;
                }
                G[a][a] = sqrtl(d);
                for (int bq = a + 1; bq < nf; bq++) {
                    long double sum = Gf[fr[bq]][fr[a]];
                    for (int t = 0; t < a; t++)
                        sum -= G[bq][t] * G[a][t];
                    G[bq][a] = sum / G[a][a];
                }
            }
            if (!ok)
                continue;
            for (int a = 0; a < nf; a++) {
                for (int t = 0; t < a; t++)
                    h[a] -= G[a][t] * h[t];
                h[a] /= G[a][a];
            }
            for (int a = nf - 1; a >= 0; a--) {
                for (int t = a + 1; t < nf; t++)
                    h[a] -= G[t][a] * h[t];
                h[a] /= G[a][a];
            }
            int feas = 1;
            for (int a = 0; a < nf; a++) {
                double uj = p->u ? p->u[fr[a]] : INFINITY;
                long double slack = 1e-12L * (1.0L + fabsl(h[a]));
                if (h[a] < -slack || h[a] > uj + slack)
                    feas = 0;
                x[fr[a]] = h[a] < 0 ? 0 : (h[a] > uj ? uj : h[a]);
            }
            if (!feas)
                continue;
        }
        long double f = bb;
        for (int a = 0; a < n; a++) {
            if (x[a] == 0)
                continue;
            f -= 2 * hf[a] * x[a];
            for (int c2 = 0; c2 < n; c2++)
                f += x[a] * Gf[a][c2] * x[c2];
        }
        if (f < best)
            best = f;
    }
    return (double)best;
}

/* Random problem in the globals. kind: 0 plain, 1 weights, 2 bounds, 3 weights+bounds+mu */
static nnls_problem random_problem(int m, int n, int kind)
{
    for (int i = 0; i < m * n; i++)
        gA[i] = rnd() < 0.8 ? rndn() : 0.0;
    for (int i = 0; i < m; i++) {
        gb[i] = rndn() * 2.0;
        gw[i] = 0.2 + 2.0 * rnd();
    }
    for (int j = 0; j < n; j++)
        gu[j] = rnd() < 0.2 ? INFINITY : 0.05 + rnd();
    nnls_problem p = {m, n, gA, m, gb, NULL, NULL, 0.0};
    if (kind == 1 || kind == 3)
        p.w = gw;
    if (kind >= 2)
        p.u = gu;
    if (kind == 3)
        p.mu = rnd() < 0.5 ? 0.0 : rnd();
    return p;
}

static void check_against_brute_force(const nnls_problem *p)
{
    nnls_result res;
    lux_status st = solve(p, NULL, gx, &res);
    CHECK_EQ_INT(st, LUX_OK);
    double bf = brute_force(p), scale = (double)bt_norm2(p) + 1e-300;
    CHECK_NEAR(res.objective, bf, 1e-10 * scale);
    CHECK(kkt_ratio(p, gx) <= 1.0);
    CHECK(res.kkt_max <= 1.0);
}

TEST(brute_force_nonneg)
{
    for (int t = 0; t < 40; t++) {
        int n = 1 + (int)(rnd() * 10), m = n + (int)(rnd() * 12);
        nnls_problem p = random_problem(m, n, t % 2);
        check_against_brute_force(&p);
    }
    nnls_problem p = random_problem(30, 12, 0);
    check_against_brute_force(&p);
}

TEST(brute_force_bounded)
{
    for (int t = 0; t < 40; t++) {
        int n = 1 + (int)(rnd() * 7), m = n + (int)(rnd() * 10);
        nnls_problem p = random_problem(m, n, 2 + t % 2);
        check_against_brute_force(&p);
    }
}

TEST(brute_force_wide) /* m < n */
{
    for (int t = 0; t < 20; t++) {
        int n = 4 + (int)(rnd() * 6), m = 1 + (int)(rnd() * (n - 1));
        nnls_problem p = random_problem(m, n, t % 4);
        check_against_brute_force(&p);
    }
}

/* History capacity forced down: the QR is rebuilt from A while solving. */
TEST(brute_force_with_rebuilds)
{
    int rebuilt = 0;
    for (int t = 0; t < 30; t++) {
        int n = 8 + (int)(rnd() * 4), m = n + 1;
        nnls_problem p = random_problem(m, n, t % 2);
        nnls_debug_limit_history(workspace(), 1, 1);
        nnls_result res;
        lux_status st = solve(&p, NULL, gx, &res);
        nnls_debug_limit_history(workspace(), 0, 0);
        CHECK_EQ_INT(st, LUX_OK);
        rebuilt += res.refactorizations > 0;
        double bf = brute_force(&p);
        CHECK_NEAR(res.objective, bf, 1e-10 * (double)bt_norm2(&p));
        CHECK(kkt_ratio(&p, gx) <= 1.0);
    }
    CHECK(rebuilt > 0);
}

/* Larger random problems: KKT only (several columns enter at once here). */
TEST(kkt_random_larger)
{
    for (int t = 0; t < 24; t++) {
        int n = 20 + (int)(rnd() * 44), m = (t % 3 == 0) ? n / 2 : n + (int)(rnd() * 100);
        nnls_problem p = random_problem(m, n, t % 4);
        if (t % 3 == 0 && p.mu == 0 && t % 2)
            p.mu = 0.01;
        nnls_result res;
        lux_status st = solve(&p, NULL, gx, &res);
        CHECK_EQ_INT(st, LUX_OK);
        CHECK(kkt_ratio(&p, gx) <= 1.0);
    }
}

/* A = U diag(s) Vᵀ with random orthogonal U (m x n) and V (n x n) from Householder
 * products; s log-spaced from 1 to 1/cond. Also returns A⁺ = V diag(1/s) Uᵀ in pinv. */
static void conditioned(int m, int n, double cond, double *A, double *pinv)
{
    static double U[MMAX * MMAX], V[NMAX * NMAX], v[MMAX];
    for (int pass = 0; pass < 2; pass++) {
        int d = pass == 0 ? m : n;
        double *Q = pass == 0 ? U : V;
        for (int i = 0; i < d * d; i++)
            Q[i] = (i % (d + 1)) == 0 ? 1.0 : 0.0;
        for (int h = 0; h < 4; h++) { /* Q <- Q (I - 2 v vᵀ / vᵀv) */
            double vv = 0;
            for (int i = 0; i < d; i++) {
                v[i] = rndn();
                vv += v[i] * v[i];
            }
            for (int i = 0; i < d; i++) {
                double s = 0;
                for (int k = 0; k < d; k++)
                    s += Q[i + k * d] * v[k];
                for (int k = 0; k < d; k++)
                    Q[i + k * d] -= 2.0 * s * v[k] / vv;
            }
        }
    }
    for (int j = 0; j < n; j++)
        for (int i = 0; i < m; i++) {
            double s = 0;
            for (int k = 0; k < n; k++) {
                double sk = pow(cond, -(double)k / (n - 1));
                s += U[i + k * m] * sk * V[j + k * n];
            }
            A[i + j * m] = s;
        }
    if (pinv)
        for (int i = 0; i < m; i++)
            for (int j = 0; j < n; j++) {
                double s = 0;
                for (int k = 0; k < n; k++)
                    s += V[j + k * n] * U[i + k * m] / pow(cond, -(double)k / (n - 1));
                pinv[j + i * n] = s;
            }
}

TEST(ill_conditioned)
{
    const double conds[] = {1e8, 1e10, 1e12};
    for (int c = 0; c < 3; c++) {
        for (int t = 0; t < 3; t++) {
            int m = 40, n = 12 + 8 * t;
            conditioned(m, n, conds[c], gA, NULL);
            for (int i = 0; i < m; i++)
                gb[i] = rndn();
            nnls_problem p = {m, n, gA, m, gb, t == 1 ? gw : NULL, t == 2 ? gu : NULL, 0.0};
            nnls_result res;
            CHECK_EQ_INT(solve(&p, NULL, gx, &res), LUX_OK);
            double q = kkt_ratio(&p, gx);
            CHECK(q <= 1.0);
            if (q > 1.0)
                fprintf(stderr, "  cond %g t %d: kkt ratio %g\n", conds[c], t, q);
        }
    }
}

TEST(duplicate_zero_and_near_columns)
{
    int m = 30, n = 10;
    for (int t = 0; t < 12; t++) {
        nnls_problem p = random_problem(m, n, t % 4);
        for (int i = 0; i < m; i++) {
            gA[i + 1 * m] = gA[i + 0 * m];                        /* duplicate */
            gA[i + 3 * m] = 0.0;                                  /* zero */
            gA[i + 5 * m] = gA[i + 4 * m] * (1.0 + 1e-9 * rndn()); /* nearly identical */
            gA[i + 7 * m] = 2.0 * gA[i + 6 * m];                  /* parallel */
        }
        nnls_result res;
        CHECK_EQ_INT(solve(&p, NULL, gx, &res), LUX_OK);
        CHECK(kkt_ratio(&p, gx) <= 1.0);
        CHECK(gx[3] == 0.0 || p.mu > 0);
        if (n <= 10 && !p.u) { /* 2^10 sets: affordable */
            double bf = brute_force(&p);
            CHECK_NEAR(res.objective, bf, 1e-9 * (double)bt_norm2(&p));
        }
    }
}

TEST(rank_deficient)
{
    int m = 40, n = 16, r = 5;
    static double B[MMAX * 8], C[8 * NMAX];
    for (int t = 0; t < 6; t++) {
        for (int i = 0; i < m * r; i++)
            B[i] = rndn();
        for (int i = 0; i < r * n; i++)
            C[i] = rnd();
        for (int j = 0; j < n; j++)
            for (int i = 0; i < m; i++) {
                double s = 0;
                for (int k = 0; k < r; k++)
                    s += B[i + k * m] * C[k + j * r];
                gA[i + j * m] = s;
            }
        for (int i = 0; i < m; i++)
            gb[i] = rndn();
        nnls_problem p = {m, n, gA, m, gb, NULL, t % 2 ? gu : NULL, 0.0};
        nnls_result res;
        CHECK_EQ_INT(solve(&p, NULL, gx, &res), LUX_OK);
        CHECK(kkt_ratio(&p, gx) <= 1.0);
        CHECK(res.nfree <= r);
    }
}

TEST(ties_at_zero)
{
    /* A = [I; I; 1ᵀ-blocks]: b zero on most coordinates, so most gradients are exactly 0
     * at the optimum; a few coordinates pull negative, a few positive. */
    int n = 24, m = 2 * n;
    memset(gA, 0, sizeof gA);
    for (int j = 0; j < n; j++) {
        gA[j + j * m] = 1.0;
        gA[n + j + j * m] = 1.0;
    }
    for (int i = 0; i < m; i++)
        gb[i] = 0.0;
    gb[2] = 1.0;
    gb[n + 2] = 1.0;
    gb[5] = -1.0;
    gb[7] = 0.5;
    nnls_problem p = {m, n, gA, m, gb, NULL, NULL, 0.0};
    nnls_result res;
    CHECK_EQ_INT(solve(&p, NULL, gx, &res), LUX_OK);
    CHECK(kkt_ratio(&p, gx) <= 1.0);
    CHECK_NEAR(gx[2], 1.0, 1e-14);
    CHECK_NEAR(gx[7], 0.25, 1e-14);
    CHECK(gx[5] == 0.0);
    /* Many equal columns tie for entry. */
    for (int j = 0; j < n; j++)
        for (int i = 0; i < m; i++)
            gA[i + j * m] = (i % 3 == 0) ? 1.0 : 0.0;
    for (int i = 0; i < m; i++)
        gb[i] = (i % 3 == 0) ? 2.0 : -1.0;
    CHECK_EQ_INT(solve(&p, NULL, gx, &res), LUX_OK);
    CHECK(kkt_ratio(&p, gx) <= 1.0);
    double sum = 0;
    for (int j = 0; j < n; j++)
        sum += gx[j];
    CHECK_NEAR(sum, 2.0, 1e-12); /* any split of the level among the equal columns */
}

TEST(scaling)
{
    const double s[] = {1e-20, 1e20};
    for (int t = 0; t < 4; t++) {
        int m = 30, n = 12;
        nnls_problem p = random_problem(m, n, t);
        nnls_result r0, r1;
        CHECK_EQ_INT(solve(&p, NULL, gx, &r0), LUX_OK);
        static double A2[MMAX * NMAX], b2[MMAX], u2[NMAX];
        for (int k = 0; k < 2; k++) {
            for (int i = 0; i < m * n; i++)
                A2[i] = gA[i] * s[k];
            for (int i = 0; i < m; i++)
                b2[i] = gb[i] * s[k];
            for (int j = 0; j < n; j++)
                u2[j] = gu[j];
            /* (sA, sb, mu s^2) has the same minimiser */
            nnls_problem q = {m, n, A2, m, b2, p.w, p.u ? u2 : NULL, p.mu * s[k] * s[k]};
            CHECK_EQ_INT(solve(&q, NULL, gx2, &r1), LUX_OK);
            CHECK(kkt_ratio(&q, gx2) <= 1.0);
            for (int j = 0; j < n; j++)
                CHECK_NEAR(gx2[j], gx[j], 1e-8 * (1.0 + fabs(gx[j])));
            CHECK_REL(r1.objective, r0.objective * s[k] * s[k], 1e-9);
        }
    }
}

TEST(b_in_span)
{
    int m = 50, n = 20;
    nnls_problem p = random_problem(m, n, 0);
    for (int j = 0; j < n; j++)
        gx2[j] = j % 3 == 0 ? 0.0 : 0.5 + rnd();
    for (int i = 0; i < m; i++) {
        double s = 0;
        for (int j = 0; j < n; j++)
            s += gA[i + j * m] * gx2[j];
        gb[i] = s;
    }
    nnls_result res;
    CHECK_EQ_INT(solve(&p, NULL, gx, &res), LUX_OK);
    CHECK(kkt_ratio(&p, gx) <= 1.0);
    CHECK(res.residual_norm <= 1e-12 * sqrt((double)bt_norm2(&p)));
    for (int j = 0; j < n; j++)
        CHECK_NEAR(gx[j], gx2[j], 1e-10);
}

TEST(all_negative_optimum)
{
    int m = 40, n = 15;
    for (int i = 0; i < m * n; i++)
        gA[i] = rnd();
    for (int i = 0; i < m; i++) { /* b = -A y, y > 0: Aᵀb < 0 componentwise */
        double s = 0;
        for (int j = 0; j < n; j++)
            s += gA[i + j * m] * (0.5 + rnd());
        gb[i] = -s;
    }
    nnls_problem p = {m, n, gA, m, gb, NULL, NULL, 0.0};
    nnls_result res;
    CHECK_EQ_INT(solve(&p, NULL, gx, &res), LUX_OK);
    for (int j = 0; j < n; j++)
        CHECK(gx[j] == 0.0);
    CHECK_EQ_INT(res.iterations, 0);
    CHECK_NEAR(res.objective, (double)bt_norm2(&p), 1e-12 * (double)bt_norm2(&p));
}

TEST(single_column)
{
    for (int t = 0; t < 20; t++) {
        int m = 1 + (int)(rnd() * 20);
        nnls_problem p = random_problem(m, 1, t % 4);
        if (t % 5 == 0)
            p.mu = 3.0;
        long double num = 0, den = p.mu;
        for (int i = 0; i < m; i++) {
            long double wi = p.w ? p.w[i] : 1.0L;
            num += wi * wi * gA[i] * gb[i];
            den += wi * wi * gA[i] * gA[i];
        }
        double x = den > 0 ? (double)(num / den) : 0.0;
        double u = p.u ? p.u[0] : INFINITY;
        x = x < 0 ? 0 : (x > u ? u : x);
        nnls_result res;
        CHECK_EQ_INT(solve(&p, NULL, gx, &res), LUX_OK);
        CHECK_NEAR(gx[0], x, 1e-13 * (1 + fabs(x)));
    }
}

TEST(upper_bounds_mostly_active)
{
    for (int t = 0; t < 10; t++) {
        int m = 40, n = t < 5 ? 8 : 30;
        nnls_problem p = random_problem(m, n, 2);
        for (int i = 0; i < m * n; i++)
            gA[i] = rnd();
        for (int i = 0; i < m; i++) { /* wants levels near 5, bounds near 1 */
            double s = 0;
            for (int j = 0; j < n; j++)
                s += gA[i + j * m] * 5.0;
            gb[i] = s * (1.0 + 0.1 * rndn());
        }
        for (int j = 0; j < n; j++)
            gu[j] = 0.5 + rnd();
        nnls_result res;
        CHECK_EQ_INT(solve(&p, NULL, gx, &res), LUX_OK);
        CHECK(kkt_ratio(&p, gx) <= 1.0);
        CHECK(res.nupper >= n * 2 / 3);
        if (n <= 8) {
            double bf = brute_force(&p);
            CHECK_NEAR(res.objective, bf, 1e-10 * (double)bt_norm2(&p));
        }
    }
    /* u = 0 fixes a column at 0 even with a strongly positive gradient. */
    nnls_problem p = random_problem(20, 5, 2);
    for (int i = 0; i < 100; i++)
        gA[i] = 1.0;
    for (int i = 0; i < 20; i++)
        gb[i] = 10.0;
    gu[0] = 0.0;
    nnls_result res;
    CHECK_EQ_INT(solve(&p, NULL, gx, &res), LUX_OK);
    CHECK(gx[0] == 0.0);
    CHECK(kkt_ratio(&p, gx) <= 1.0);
}

/* mu = 0 and large mu, against the closed form (AᵀW²A + mu I)⁻¹ AᵀW²b when all free. */
TEST(tikhonov_closed_form)
{
    const double mus[] = {0.0, 1e-3, 1.0, 1e3, 1e8};
    int m = 30, n = 10;
    for (int k = 0; k < 5; k++) {
        for (int i = 0; i < m * n; i++)
            gA[i] = rnd();
        for (int i = 0; i < m; i++) {
            double s = 0;
            for (int j = 0; j < n; j++)
                s += gA[i + j * m] * (1.0 + rnd());
            gb[i] = s;
            gw[i] = 0.5 + rnd();
        }
        nnls_problem p = {m, n, gA, m, gb, gw, NULL, mus[k]};
        long double G[NMAX][NMAX + 1];
        for (int a = 0; a < n; a++) {
            G[a][n] = 0;
            for (int i = 0; i < m; i++)
                G[a][n] += (long double)gw[i] * gw[i] * gA[i + a * m] * gb[i];
            for (int c = 0; c < n; c++) {
                long double s = a == c ? (long double)mus[k] : 0.0L;
                for (int i = 0; i < m; i++)
                    s += (long double)gw[i] * gw[i] * gA[i + a * m] * gA[i + c * m];
                G[a][c] = s;
            }
        }
        for (int a = 0; a < n; a++) /* Gauss-Jordan with partial pivoting */ {
            int piv = a;
            for (int r = a + 1; r < n; r++)
                if (fabsl(G[r][a]) > fabsl(G[piv][a]))
                    piv = r;
            for (int c = 0; c <= n; c++) {
                long double t = G[a][c];
                G[a][c] = G[piv][c];
                G[piv][c] = t;
            }
            for (int r = 0; r < n; r++) {
                if (r == a)
                    continue;
                long double f = G[r][a] / G[a][a];
                for (int c = a; c <= n; c++)
                    G[r][c] -= f * G[a][c];
            }
        }
        nnls_result res;
        CHECK_EQ_INT(solve(&p, NULL, gx, &res), LUX_OK);
        CHECK(kkt_ratio(&p, gx) <= 1.0);
        for (int j = 0; j < n; j++) {
            double xc = (double)(G[j][n] / G[j][j]);
            CHECK(xc > 0); /* the construction keeps every column free */
            CHECK_NEAR(gx[j], xc, 1e-8 * (fabs(xc) + 1e-300) + 1e-14);
        }
    }
}

TEST(warm_start)
{
    for (int t = 0; t < 12; t++) {
        int n = 10 + (int)(rnd() * 40), m = n + 20;
        nnls_problem p = random_problem(m, n, t % 4);
        nnls_result rc, rw;
        CHECK_EQ_INT(solve(&p, NULL, gx, &rc), LUX_OK);
        /* re-solve from the answer: same point, nothing to change */
        static double x0[NMAX];
        memcpy(x0, gx, sizeof(double) * (size_t)n);
        CHECK_EQ_INT(solve(&p, x0, gx2, &rw), LUX_OK);
        CHECK_EQ_INT(rw.iterations, 0);
        for (int j = 0; j < n; j++)
            CHECK_NEAR(gx2[j], gx[j], 1e-10 * (1 + fabs(gx[j])));
        /* a stroke later: b changes, warm and cold agree */
        for (int i = 0; i < m; i++)
            gb[i] += 0.3 * rndn();
        CHECK_EQ_INT(solve(&p, NULL, gx, &rc), LUX_OK);
        CHECK_EQ_INT(solve(&p, x0, gx2, &rw), LUX_OK);
        CHECK(kkt_ratio(&p, gx2) <= 1.0);
        CHECK_NEAR(rw.objective, rc.objective, 1e-10 * (double)bt_norm2(&p));
        /* a warm start outside the box is clipped into it */
        for (int j = 0; j < n; j++)
            x0[j] = 10.0 * rndn();
        CHECK_EQ_INT(solve(&p, x0, gx2, &rw), LUX_OK);
        CHECK_NEAR(rw.objective, rc.objective, 1e-10 * (double)bt_norm2(&p));
    }
}

/* Larger problems, where many columns enter in batches of up to NNLS_BLOCK: KKT, and a
 * warm start from a perturbed answer agreeing with the cold start. Own buffers. */
TEST(kkt_large_batches)
{
    enum { LM = 300, LN = 160 };
    static double A[LM * LN], b[LM], w[LM], u[LN], x[LN], x2[LN];
    static unsigned char blk[1 << 23];
    lux_arena a;
    nnls_workspace *ws;
    arena_init(&a, blk, sizeof blk, 0);
    CHECK_EQ_INT(nnls_workspace_init(&ws, &a, LM, LN), LUX_OK);
    if (ws == NULL)
        return;
    for (int t = 0; t < 6; t++) {
        int m = t == 5 ? 100 : LM, n = LN;
        for (int i = 0; i < m * n; i++)
            A[i] = rnd();
        for (int j = 0; j < n; j++) {
            x2[j] = rnd() < 0.7 ? 0.5 + rnd() : 0.0;
            u[j] = t % 2 ? 0.6 + rnd() : INFINITY;
        }
        for (int i = 0; i < m; i++) {
            double sum = 0;
            for (int j = 0; j < n; j++)
                sum += A[i + j * m] * x2[j];
            b[i] = sum * (1.0 + 0.05 * rndn());
            w[i] = 0.5 + rnd();
        }
        nnls_problem p = {m, n, A, m, b, t >= 2 ? w : NULL, u, t >= 4 ? 0.1 : 0.0};
        nnls_result rc, rw;
        CHECK_EQ_INT(nnls_solve(ws, &p, NULL, x, &rc), LUX_OK);
        CHECK(kkt_ratio(&p, x) <= 1.0);
        for (int j = 0; j < n; j++)
            x2[j] = x[j] * (1.0 + 0.2 * rndn());
        nnls_options o = {0, x2};
        CHECK_EQ_INT(nnls_solve(ws, &p, &o, x2, &rw), LUX_OK);
        CHECK(kkt_ratio(&p, x2) <= 1.0);
        CHECK_NEAR(rw.objective, rc.objective, 1e-10 * (double)bt_norm2(&p));
    }
}

TEST(iteration_cap)
{
    int m = 60, n = 40;
    for (int i = 0; i < m * n; i++)
        gA[i] = rnd();
    for (int i = 0; i < m; i++)
        gb[i] = rnd();
    nnls_problem p = {m, n, gA, m, gb, NULL, NULL, 0.0};
    nnls_options o = {1, NULL};
    nnls_result res;
    lux_status st = nnls_solve(workspace(), &p, &o, gx, &res);
    CHECK_EQ_INT(st, LUX_ENOCONV);
    CHECK(res.iterations <= 1);
    CHECK(res.kkt_max > 1.0);
    CHECK(kkt_ratio(&p, gx) < INFINITY); /* feasible */
    CHECK(res.objective < (double)bt_norm2(&p)); /* better than x = 0 */
    CHECK_NEAR(res.objective, (double)objective_ld(&p, gx), 1e-12 * res.objective);
    o.max_iter = 0; /* default cap: converges */
    CHECK_EQ_INT(nnls_solve(workspace(), &p, &o, gx, &res), LUX_OK);
    CHECK(res.iterations <= 10 * n + 10);
}

/* A stored with lda > m (padding rows hold NaN, which must never be read) gives the
 * same answer as the packed layout. */
TEST(leading_dimension)
{
    int m = 30, n = 12, lda = 33;
    static double Ap[33 * 12];
    nnls_problem p = random_problem(m, n, 3);
    for (int j = 0; j < n; j++)
        for (int i = 0; i < lda; i++)
            Ap[i + j * lda] = i < m ? gA[i + j * m] : NAN;
    nnls_result r1, r2;
    CHECK_EQ_INT(solve(&p, NULL, gx, &r1), LUX_OK);
    nnls_problem q = p;
    q.A = Ap;
    q.lda = lda;
    CHECK_EQ_INT(solve(&q, NULL, gx2, &r2), LUX_OK);
    for (int j = 0; j < n; j++)
        CHECK_NEAR(gx2[j], gx[j], 1e-14 * (1 + fabs(gx[j])));
    CHECK(kkt_ratio(&q, gx2) <= 1.0);
}

TEST(invalid_input)
{
    nnls_problem p = random_problem(10, 4, 3);
    nnls_result res;
    nnls_workspace *ws = workspace();
    nnls_problem q = p;
    q.m = MMAX + 1;
    CHECK_EQ_INT(nnls_solve(ws, &q, NULL, gx, &res), LUX_EINVAL);
    q = p;
    q.lda = 5;
    CHECK_EQ_INT(nnls_solve(ws, &q, NULL, gx, &res), LUX_EINVAL);
    q = p;
    q.mu = -1;
    CHECK_EQ_INT(nnls_solve(ws, &q, NULL, gx, &res), LUX_EINVAL);
    q.mu = NAN;
    CHECK_EQ_INT(nnls_solve(ws, &q, NULL, gx, &res), LUX_EINVAL);
    q = p;
    double keep = gA[7];
    gA[7] = NAN;
    CHECK_EQ_INT(nnls_solve(ws, &q, NULL, gx, &res), LUX_EINVAL);
    gA[7] = INFINITY;
    CHECK_EQ_INT(nnls_solve(ws, &q, NULL, gx, &res), LUX_EINVAL);
    gA[7] = keep;
    gw[3] = -0.5;
    CHECK_EQ_INT(nnls_solve(ws, &q, NULL, gx, &res), LUX_EINVAL);
    gw[3] = 1.0;
    gu[2] = -1.0;
    CHECK_EQ_INT(nnls_solve(ws, &q, NULL, gx, &res), LUX_EINVAL);
    gu[2] = NAN;
    CHECK_EQ_INT(nnls_solve(ws, &q, NULL, gx, &res), LUX_EINVAL);
    gu[2] = INFINITY;
    gb[0] = NAN;
    CHECK_EQ_INT(nnls_solve(ws, &q, NULL, gx, &res), LUX_EINVAL);
    gb[0] = 1.0;
    CHECK_EQ_INT(nnls_solve(ws, &q, NULL, gx, &res), LUX_OK);
}

TEST(workspace_out_of_memory)
{
    static unsigned char block[1 << 20];
    int m = 50, n = 20;
    size_t need = nnls_workspace_bytes(m, n);
    CHECK(need > 0 && need <= sizeof block);
    lux_arena a;
    nnls_workspace *ws = NULL;
    int ok_at = -1;
    for (long k = 0; k < 100 && ok_at < 0; k++) {
        arena_init(&a, block, sizeof block, 0);
        arena_fail_at(&a, k);
        lux_status st = nnls_workspace_init(&ws, &a, m, n);
        if (st == LUX_OK)
            ok_at = (int)k;
        else {
            CHECK_EQ_INT(st, LUX_ENOMEM);
            CHECK(ws == NULL);
        }
    }
    CHECK(ok_at > 0);
    /* exactly the advertised size is enough, one byte less of budget is not */
    arena_init(&a, block, sizeof block, need);
    CHECK_EQ_INT(nnls_workspace_init(&ws, &a, m, n), LUX_OK);
    CHECK(a.used <= need);
    arena_seal(&a); /* solving allocates nothing */
    nnls_problem p = random_problem(m, n, 3);
    nnls_result res;
    CHECK_EQ_INT(nnls_solve(ws, &p, NULL, gx, &res), LUX_OK);
    CHECK(kkt_ratio(&p, gx) <= 1.0);
    arena_init(&a, block, sizeof block, 1000);
    CHECK_EQ_INT(nnls_workspace_init(&ws, &a, m, n), LUX_ENOMEM);
    CHECK_EQ_INT(nnls_workspace_init(&ws, &a, 0, n), LUX_EINVAL);
}

TEST(condition_estimate)
{
    static double pinv[NMAX * MMAX];
    const double conds[] = {10.0, 1e4, 1e8, 1e12};
    for (int c = 0; c < 4; c++) {
        for (int t = 0; t < 2; t++) {
            int m = t ? 20 : 35, n = 20;
            conditioned(m, n, conds[c], gA, pinv);
            double a1 = 0, p1 = 0;
            for (int j = 0; j < n; j++) {
                double s = 0;
                for (int i = 0; i < m; i++)
                    s += fabs(gA[i + j * m]);
                a1 = fmax(a1, s);
            }
            for (int i = 0; i < m; i++) {
                double s = 0;
                for (int j = 0; j < n; j++)
                    s += fabs(pinv[j + i * n]);
                p1 = fmax(p1, s);
            }
            double truth = a1 * p1, est;
            CHECK_EQ_INT(nnls_condest(workspace(), gA, m, n, m, &est), LUX_OK);
            /* Hager's estimate is a lower bound, in practice within a small factor */
            CHECK(est <= truth * (1 + 1e-6 * (conds[c] / 1e4 + 1)));
            CHECK(est >= truth / 3.0);
        }
    }
    double est;
    for (int i = 0; i < 20 * 5; i++)
        gA[i] = rnd();
    for (int i = 0; i < 20; i++)
        gA[i + 4 * 20] = gA[i + 1 * 20] + gA[i + 2 * 20]; /* rank 4 */
    CHECK_EQ_INT(nnls_condest(workspace(), gA, 20, 5, 20, &est), LUX_OK);
    CHECK(est == INFINITY || est > 1e13);
    CHECK_EQ_INT(nnls_condest(workspace(), gA, 3, 5, 20, &est), LUX_OK);
    CHECK(est == INFINITY);
    gA[0] = NAN;
    CHECK_EQ_INT(nnls_condest(workspace(), gA, 20, 5, 20, &est), LUX_EINVAL);
}

/* ---------- the tight cluster (issue 17) ---------- */

/* Luminaire j at height h over position s (j - (n-1)/2) lighting a line of m caches on
 * [-4, 4]: A_ij = h / (h^2 + (t_i - c_j)^2)^1.5, direct transport (cos^3 / d^2). Tight
 * clusters of these columns are nearly identical; h = 3 min(1, 10/n) so that wide clusters
 * of many can still be well conditioned. tools/mkcluster.py writes the same family. */
static void cluster_kernel(int m, int n, double s, double *A)
{
    double h = n > 10 ? 30.0 / n : 3.0;
    for (int j = 0; j < n; j++)
        for (int i = 0; i < m; i++) {
            double d = -4.0 + 8.0 * i / (m - 1) - s * (j - 0.5 * (n - 1));
            A[i + j * m] = h / pow(h * h + d * d, 1.5);
        }
}

/* The spacing giving cond_1(A) = cond (bisection on log s; the condition falls as the
 * cluster widens up to the length of the line). A in gA, planted x* in [0.5, 1.5] in gx2,
 * b = A x* in gb. Returns the condition reached. */
static double cluster_problem(int m, int n, double cond)
{
    double lo = 1e-9, hi = 8.0 / (n - 1), c = 0;
    for (int it = 0; it < 60; it++) {
        double s = sqrt(lo * hi);
        cluster_kernel(m, n, s, gA);
        CHECK_EQ_INT(nnls_condest(workspace(), gA, m, n, m, &c), LUX_OK);
        if (c > cond)
            lo = s;
        else
            hi = s;
    }
    cluster_kernel(m, n, hi, gA);
    CHECK_EQ_INT(nnls_condest(workspace(), gA, m, n, m, &c), LUX_OK);
    for (int j = 0; j < n; j++)
        gx2[j] = 0.5 + rnd();
    for (int i = 0; i < m; i++) {
        double sum = 0;
        for (int j = 0; j < n; j++)
            sum += gA[i + j * m] * gx2[j];
        gb[i] = sum;
    }
    return c;
}

/* Long-double QR of A (m x n) by modified Gram-Schmidt run twice (a method and precision
 * apart from the solver's Householder QR in double): R (n x n upper), c = Qᵀb, and
 * ||b - Q c||^2, the part of ||b||^2 no combination of the columns reaches. */
static long double qr_mgs2_ld(const nnls_problem *p, long double R[NMAX][NMAX], long double *c)
{
    static long double Q[NMAX][MMAX];
    long double v[MMAX];
    const int m = p->m, n = p->n;
    for (int j = 0; j <= n; j++) {
        const double *a = j < n ? p->A + (size_t)j * (size_t)p->lda : p->b;
        for (int i = 0; i < m; i++)
            v[i] = a[i];
        for (int i = 0; i < j; i++) {
            long double *Rc = j < n ? &R[i][j] : &c[i];
            *Rc = 0;
            for (int pass = 0; pass < 2; pass++) {
                long double d = 0;
                for (int r = 0; r < m; r++)
                    d += Q[i][r] * v[r];
                for (int r = 0; r < m; r++)
                    v[r] -= d * Q[i][r];
                *Rc += d;
            }
        }
        long double nv = 0;
        for (int r = 0; r < m; r++)
            nv += v[r] * v[r];
        if (j == n)
            return nv;
        R[j][j] = sqrtl(nv);
        for (int r = 0; r < m; r++)
            Q[j][r] = nv > 0 ? v[r] / R[j][j] : 0.0L;
    }
    return 0;
}

/* min ||R_F z - c|| over the columns fr[0..k) of R (n x n) by Householder in long double:
 * z (k), returns the squared residual, or -1 if R_F is (numerically) singular. */
static long double subset_ls_ld(long double R[NMAX][NMAX], const long double *c, int n,
                                const int *fr, int k, long double *z)
{
    long double M[NMAX][NMAX], y[NMAX];
    for (int i = 0; i < n; i++) {
        y[i] = c[i];
        for (int a = 0; a < k; a++)
            M[i][a] = R[i][fr[a]];
    }
    for (int a = 0; a < k; a++) {
        long double nx = 0, cn = 0;
        for (int i = a; i < n; i++)
            nx += M[i][a] * M[i][a];
        for (int i = 0; i < n; i++)
            cn += M[i][a] * M[i][a];
        if (!(nx > 1e-32L * cn))
            return -1;
        long double alpha = M[a][a], beta = alpha > 0 ? -sqrtl(nx) : sqrtl(nx);
        /* v = (alpha - beta, M[a+1..][a]), H = I - v vᵀ / (beta (beta - alpha)) */
        M[a][a] = alpha - beta;
        long double vv = -beta * M[a][a];
        for (int b2 = a + 1; b2 <= k; b2++) {
            long double d = 0;
            for (int i = a; i < n; i++)
                d += M[i][a] * (b2 < k ? M[i][b2] : y[i]);
            d /= vv;
            for (int i = a; i < n; i++) {
                if (b2 < k)
                    M[i][b2] -= d * M[i][a];
                else
                    y[i] -= d * M[i][a];
            }
        }
        M[a][a] = beta;
    }
    for (int a = k - 1; a >= 0; a--) {
        long double s = y[a];
        for (int b2 = a + 1; b2 < k; b2++)
            s -= M[a][b2] * z[b2];
        z[a] = s / M[a][a];
    }
    long double res = 0;
    for (int i = k; i < n; i++)
        res += y[i] * y[i];
    return res;
}

/* Brute force for NNLS with bounds (no weights or mu) that stays exact at conditions far
 * past what normal equations bear: one long-double QR of A, then for every assignment of
 * free / at 0 / at u the free part's least squares on R's columns against c - R_U u_U.
 * Returns the best objective; x (n) its minimiser. */
static double brute_force_qr(const nnls_problem *p, double *xbest)
{
    static long double R[NMAX][NMAX];
    long double c[NMAX], cu[NMAX], z[NMAX], best = INFINITY;
    const int n = p->n, base = p->u ? 3 : 2;
    long double out = qr_mgs2_ld(p, R, c);
    long total = 1;
    for (int j = 0; j < n; j++)
        total *= base;
    for (long code = 0; code < total; code++) {
        int fr[NMAX] = {0}, st[NMAX], k = 0, feas = 1;
        long q = code;
        for (int i = 0; i < n; i++)
            cu[i] = c[i];
        for (int j = 0; j < n; j++, q /= base) {
            st[j] = (int)(q % base);
            if (st[j] == 1)
                fr[k++] = j;
            if (st[j] == 2 && !(p->u[j] < INFINITY))
                feas = 0;
            for (int i = 0; st[j] == 2 && feas && i <= j; i++)
                cu[i] -= R[i][j] * p->u[j];
        }
        long double f = feas ? subset_ls_ld(R, cu, n, fr, k, z) : -1;
        if (f < 0)
            continue;
        for (int a = 0; a < k; a++) {
            double uj = p->u ? p->u[fr[a]] : INFINITY;
            feas &= z[a] >= -1e-12L * (1.0L + fabsl(z[a]));
            feas &= z[a] <= uj + 1e-12L * (1.0L + uj);
        }
        if (!feas || out + f >= best)
            continue;
        best = out + f;
        for (int j = 0; j < n; j++)
            xbest[j] = st[j] == 2 ? p->u[j] : 0.0;
        for (int a = 0; a < k; a++)
            xbest[fr[a]] = z[a] > 0 ? (double)z[a] : 0.0;
    }
    return (double)best;
}

/* ||b|| + ||A||_F ||x||: the scale of what rounding x and b to double can reach. */
static double attainable(const nnls_problem *p, const double *x)
{
    long double af = 0, xn = 0;
    for (int j = 0; j < p->n; j++) {
        xn += (long double)x[j] * x[j];
        for (int i = 0; i < p->m; i++)
            af += (long double)p->A[i + j * p->lda] * p->A[i + j * p->lda];
    }
    return (double)(sqrtl(bt_norm2(p)) + sqrtl(af) * sqrtl(xn));
}

/* What every member of the family must give: converged, KKT in long double, every column
 * free, the residual at rounding level, and x* back to the forward error cond eps allows. */
static void check_cluster_answer(const nnls_problem *p, const double *x, lux_status st,
                                 const nnls_result *res, double cond, double best)
{
    double floor = 32 * DBL_EPSILON * attainable(p, x), xs = 0, dx = 0;
    double rx = sqrt((double)objective_ld(p, x));
    CHECK_EQ_INT(st, LUX_OK);
    CHECK(kkt_ratio(p, x) <= 1.0);
    CHECK_EQ_INT(res->nfree, p->n);
    CHECK(rx <= best + floor);
    CHECK(best <= rx + floor); /* the oracle is no worse than what the solver reached */
    for (int j = 0; j < p->n; j++) {
        xs += gx2[j] * gx2[j];
        dx += (x[j] - gx2[j]) * (x[j] - gx2[j]);
    }
    CHECK(sqrt(dx) <= 64 * cond * DBL_EPSILON * sqrt(xs));
    if (rx > best + floor || res->nfree != p->n)
        fprintf(stderr, "  cluster %d x %d cond %.2g: residual %.3g (optimum %.3g, floor %.3g), "
                "%d free\n", p->m, p->n, cond, rx, best, floor, res->nfree);
}

/* The case from the issue: 60 x 10, condition about 4e7, b = A x* with x* > 0. The optimum
 * has every column free and residual about 1e-15 ||b||; the tolerance scaled by ||b|| +
 * ||A|| ||x|| alone stopped with columns at zero and residual about 1e-7 ||b||. */
TEST(cluster_issue_case)
{
    static double xb[NMAX];
    double cond = cluster_problem(60, 10, 4e7);
    CHECK(cond > 2e7 && cond < 8e7);
    nnls_problem p = {60, 10, gA, 60, gb, NULL, NULL, 0.0};
    nnls_result res;
    lux_status st = solve(&p, NULL, gx, &res);
    double best = sqrt(brute_force_qr(&p, xb));
    CHECK(best <= 1e-14 * sqrt((double)bt_norm2(&p)));
    CHECK(res.residual_norm <= 1e-14 * sqrt((double)bt_norm2(&p)));
    check_cluster_answer(&p, gx, st, &res, cond, best);
}

/* Clusters of 2 to 12 luminaires at conditions 1e5 to 1e10 against the brute force over
 * every active set; then a warm start from the answer with a third of the columns zeroed
 * (the point the loose tolerance stopped at) must come back to the same optimum. */
TEST(cluster_brute_force)
{
    static const int ns[] = {2, 3, 5, 8, 10, 12};
    static const double conds[] = {1e5, 1e7, 4e7, 1e9, 1e10};
    static double xb[NMAX], x0[NMAX];
    for (int a = 0; a < 6; a++)
        for (int c = 0; c < 5; c++) {
            int n = ns[a], m = 60;
            double cond = cluster_problem(m, n, conds[c]);
            CHECK(cond > conds[c] / 2 && cond < conds[c] * 2);
            nnls_problem p = {m, n, gA, m, gb, NULL, NULL, 0.0};
            nnls_result res;
            lux_status st = solve(&p, NULL, gx, &res);
            double best = sqrt(brute_force_qr(&p, xb));
            for (int j = 0; j < n; j++)
                CHECK(xb[j] > 0); /* the oracle's optimum: every column free */
            check_cluster_answer(&p, gx, st, &res, cond, best);
            for (int j = 0; j < n; j++)
                x0[j] = j % 3 == 1 ? 0.0 : gx[j];
            st = solve(&p, x0, gx, &res);
            check_cluster_answer(&p, gx, st, &res, cond, best);
        }
}

/* Clusters with upper bounds below some planted levels (every third at 0.7 x*_j): the
 * bounded columns sit at u and their near-twins make up nearly all of the difference, so
 * the optimum's residual is small but not zero: the tolerance's hardest regime. Against
 * the brute force over every free / at 0 / at u assignment. */
TEST(cluster_bounded)
{
    static const int ns[] = {3, 5, 8};
    static const double conds[] = {1e6, 1e9};
    static double xb[NMAX];
    for (int a = 0; a < 3; a++)
        for (int c = 0; c < 2; c++) {
            int n = ns[a], m = 60;
            double cond = cluster_problem(m, n, conds[c]);
            for (int j = 0; j < n; j++)
                gu[j] = j % 3 == 1 ? 0.7 * gx2[j] : INFINITY;
            nnls_problem p = {m, n, gA, m, gb, NULL, gu, 0.0};
            nnls_result res;
            CHECK_EQ_INT(solve(&p, NULL, gx, &res), LUX_OK);
            double best = sqrt(brute_force_qr(&p, xb)), rx = sqrt((double)objective_ld(&p, gx));
            double floor = 32 * DBL_EPSILON * attainable(&p, gx);
            CHECK(kkt_ratio(&p, gx) <= 1.0);
            CHECK(rx <= best + floor);
            CHECK(best <= rx + floor);
            CHECK(res.nupper >= 1);
            if (!(rx <= best + floor))
                fprintf(stderr, "  bounded cluster n %d cond %.2g: residual %.3g, "
                        "optimum %.3g\n", n, cond, rx, best);
        }
}

/* Clusters of 16 to 50 (m = 4 n rows): too many sets to enumerate, so the truth is the
 * long-double least squares over all columns (the optimum: it is strictly positive, and
 * the problem is convex), the planted x*, KKT in long double, and agreement of a cold
 * start with warm starts from all ones and from x* with half its columns zeroed. */
TEST(cluster_large)
{
    static const int ns[] = {16, 24, 35, 50};
    static const double conds[] = {1e5, 1e7, 1e10};
    static long double R[NMAX][NMAX];
    static double x0[NMAX], xc[NMAX];
    long double c[NMAX], z[NMAX];
    int all[NMAX];
    for (int j = 0; j < NMAX; j++)
        all[j] = j;
    for (int a = 0; a < 4; a++)
        for (int k = 0; k < 3; k++) {
            int n = ns[a], m = 4 * n > 60 ? 4 * n : 60;
            double cond = cluster_problem(m, n, conds[k]);
            CHECK(cond > conds[k] / 2 && cond < conds[k] * 2);
            nnls_problem p = {m, n, gA, m, gb, NULL, NULL, 0.0};
            long double out = qr_mgs2_ld(&p, R, c), f = subset_ls_ld(R, c, n, all, n, z);
            CHECK(f >= 0);
            for (int j = 0; j < n; j++)
                CHECK(z[j] > 0);
            double best = sqrt((double)(out + (f > 0 ? f : 0)));
            nnls_result res;
            lux_status st = solve(&p, NULL, xc, &res);
            check_cluster_answer(&p, xc, st, &res, cond, best);
            for (int start = 0; start < 2; start++) {
                for (int j = 0; j < n; j++)
                    x0[j] = start == 0 ? 1.0 : (j % 2 ? 0.0 : gx2[j]);
                st = solve(&p, x0, gx, &res);
                check_cluster_answer(&p, gx, st, &res, cond, best);
                double d = 0, s = 0;
                for (int j = 0; j < n; j++) {
                    d += (gx[j] - xc[j]) * (gx[j] - xc[j]);
                    s += xc[j] * xc[j];
                }
                CHECK(sqrt(d) <= 128 * cond * DBL_EPSILON * sqrt(s));
            }
        }
}

/* The polish pre-check's zero-column rule (nnls.h): columns whose W part is exactly zero
 * (luminaires lighting no weighted row), mu > 0, on a problem that decouples by column
 * (each column its own block of rows, so the optimum is the closed form x_j = clip(a_jᵀ
 * W² b / (||W a_j||² + mu), 0, u_j)): free columns, one at its upper bound and two at 0
 * pointing firmly into them. With the rule the pre-check says 0; without it 1 (the zero
 * columns' g_j = 0 is no firm push), and the polish that then runs changes nothing, bit
 * for bit. A zero column held at its upper bound (u tiny, so mu u stays within tau) is not
 * skipped: the same problem's pre-check then says 1. */
TEST(zero_columns_polish_rule)
{
    enum { M = 40, N = 10, B = 4 };
    double A[M * N], b[M], w[M], u[N], x0[N], x[N], xoff[N];
    memset(A, 0, sizeof A);
    for (int i = 0; i < M; i++)
        w[i] = 0.5 + rnd(), b[i] = i >= B * 7 ? rndn() : 0.0; /* rows no column lights */
    for (int j = 0; j < 7; j++) { /* 0..3 free, 4 at u, 5 and 6 at 0; 7..9 zero columns */
        double t = j < 4 ? 0.5 : (j == 4 ? 3.0 : -1.0);
        for (int i = B * j; i < B * j + B; i++) {
            A[(size_t)j * M + (size_t)i] = 0.2 + rnd();
            b[i] = t * A[(size_t)j * M + (size_t)i];
        }
    }
    for (int upper_zero = 0; upper_zero < 2; upper_zero++) {
        for (int j = 0; j < N; j++)
            u[j] = 1.0, x0[j] = 0.0;
        if (upper_zero)
            u[9] = 1e-12, x0[9] = 1.0; /* warm start at its bound, where it stays */
        nnls_problem p = {M, N, A, M, b, w, u, 1e-3};
        nnls_result r, roff;
        nnls_workspace *ws = workspace();
        CHECK_EQ_INT(solve(&p, x0, x, &r), LUX_OK);
        int check = nnls_debug_polish_check(ws);
        for (int j = 0; j < N - upper_zero; j++) { /* (9 at u: within tau of its 0) */
            double c = p.mu, h = 0;
            for (int i = 0; i < M; i++) {
                double a = A[(size_t)j * M + (size_t)i];
                c += w[i] * w[i] * a * a, h += w[i] * w[i] * a * b[i];
            }
            double xj = h / c < 0 ? 0 : (h / c > u[j] ? u[j] : h / c);
            CHECK_NEAR(x[j], xj, 1e-14 * (xj > 1e-300 ? xj : 1.0));
        }
        CHECK(x[4] == 1.0 && x[5] == 0.0 && x[6] == 0.0 && x[7] == 0.0 && x[8] == 0.0);
        CHECK(r.kkt_max <= 1.0 && kkt_ratio(&p, x) <= 1.0);
        if (upper_zero) {
            CHECK(x[9] == u[9]);
            CHECK_EQ_INT(check, 1); /* at its upper bound the zero column is judged */
            continue;
        }
        CHECK_EQ_INT(check, 0);
        nnls_debug_zero_rule(ws, 0);
        CHECK_EQ_INT(solve(&p, x0, xoff, &roff), LUX_OK);
        CHECK_EQ_INT(nnls_debug_polish_check(ws), 1); /* so the polish ran */
        nnls_debug_zero_rule(ws, 1);
        CHECK(memcmp(x, xoff, sizeof x) == 0);
        CHECK_EQ_INT(r.iterations, roff.iterations);
        CHECK(r.objective == roff.objective);
    }
}

int main(void)
{
    if (workspace() == NULL) {
        fprintf(stderr, "workspace: cannot initialise\n");
        return 1;
    }
    RUN(brute_force_nonneg);
    RUN(brute_force_bounded);
    RUN(brute_force_wide);
    RUN(brute_force_with_rebuilds);
    RUN(kkt_random_larger);
    RUN(ill_conditioned);
    RUN(duplicate_zero_and_near_columns);
    RUN(rank_deficient);
    RUN(ties_at_zero);
    RUN(scaling);
    RUN(b_in_span);
    RUN(all_negative_optimum);
    RUN(single_column);
    RUN(upper_bounds_mostly_active);
    RUN(tikhonov_closed_form);
    RUN(warm_start);
    RUN(kkt_large_batches);
    RUN(iteration_cap);
    RUN(leading_dimension);
    RUN(invalid_input);
    RUN(workspace_out_of_memory);
    RUN(condition_estimate);
    RUN(cluster_issue_case);
    RUN(cluster_brute_force);
    RUN(cluster_bounded);
    RUN(cluster_large);
    RUN(zero_columns_polish_rule);
    return TEST_DONE();
}
