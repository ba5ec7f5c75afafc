/* core/lsi against independent truth: the KKT conditions of the constrained problem
 * recomputed here in long double (stationarity, primal feasibility, multipliers >= 0,
 * complementary slackness), a brute force over every active set (each subset of the
 * constraints and bounds held as equalities, solved by Gaussian elimination on the
 * equality-constrained KKT system in long double: a different method from the solver's
 * QR + dual active set), core/nnls (a second solver) when only the bounds constrain, and
 * closed forms for infeasible sets. */
#include "harness.h"

#include <float.h>

#include "../core/lsi.h"
#include "../core/nnls.h"

static unsigned long long rng_state = 0x2545F4914F6CDD1DULL;
static double rnd(void) /* uniform [0, 1) */
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) * (1.0 / 9007199254740992.0);
}
static double rndn(void) { return (rnd() + rnd() + rnd() + rnd() - 2.0) * 1.7320508075688772; }

#define MMAX 120
#define NMAX 24
#define CMAX 40
static double gA[MMAX * NMAX], gb[MMAX], gw[MMAX], gu[NMAX], gC[CMAX * NMAX], gd[CMAX];
static double gx[NMAX], gx2[NMAX], glam[CMAX + 2 * NMAX];
static unsigned char gblock[1 << 22];
static lux_arena garena;
static lsi_workspace *gws;

static lsi_workspace *workspace(void)
{
    if (gws == NULL) {
        arena_init(&garena, gblock, sizeof gblock, 0);
        if (lsi_workspace_init(&gws, &garena, NMAX, CMAX) != LUX_OK)
            return NULL;
    }
    return gws;
}

typedef struct prob {
    int m, n, nc;
    double mu;
    int has_u, has_w;
    lsi_block blk;
    lsi_problem p;
} prob;

static void make_problem(prob *q, int m, int n, int nc, double mu, int has_u, int has_w)
{
    q->m = m, q->n = n, q->nc = nc, q->mu = mu, q->has_u = has_u, q->has_w = has_w;
    q->blk = (lsi_block){m, gA, m, gb, has_w ? gw : NULL};
    q->p = (lsi_problem){n, m > 0 ? 1 : 0, &q->blk, mu, has_u ? gu : NULL, nc, gC, nc > 0 ? nc : 1, gd};
}

/* Random data: A, b, w; u in [0.3, 1.3]; constraints around a point xf inside the box,
 * some of them tight at xf, so that the set is feasible. */
static void random_data(prob *q, double tight)
{
    int m = q->m, n = q->n, nc = q->nc;
    for (int i = 0; i < m * n; i++)
        gA[i] = rnd() < 0.3 ? 0.0 : rndn();
    for (int i = 0; i < m; i++) {
        gb[i] = 2 * rndn();
        gw[i] = rnd() < 0.1 ? 0.0 : 0.2 + rnd();
    }
    double xf[NMAX];
    for (int j = 0; j < n; j++) {
        gu[j] = 0.3 + rnd();
        xf[j] = gu[j] * rnd();
    }
    for (int i = 0; i < nc; i++) {
        double s = 0;
        for (int j = 0; j < n; j++) {
            gC[i + j * nc] = rnd() < 0.4 ? 0.0 : rndn();
            s += gC[i + j * nc] * xf[j];
        }
        gd[i] = s - (rnd() < tight ? 0.0 : rnd());
    }
}

/* Everything the KKT conditions need, at x with multipliers lam (size nc + 2n). Returns
 * the worst of: stationarity residual / its scale, infeasibility / scale, negative
 * multiplier / scale, complementarity / scale. */
static double kkt_ratio(const prob *q, const double *x, const double *lam)
{
    int m = q->m, n = q->n, nc = q->nc;
    long double g[NMAX], an = 0, rn = 0, xn = 0;
    for (int j = 0; j < n; j++) {
        g[j] = 2.0L * q->mu * x[j];
        xn += (long double)x[j] * x[j];
    }
    for (int i = 0; i < m; i++) {
        long double wi = q->has_w ? gw[i] : 1.0L, r = -(long double)gb[i];
        for (int j = 0; j < n; j++)
            r += (long double)gA[i + j * m] * x[j];
        rn += wi * wi * (long double)gb[i] * gb[i];
        for (int j = 0; j < n; j++) {
            g[j] += 2.0L * wi * wi * gA[i + j * m] * r;
            an += wi * wi * (long double)gA[i + j * m] * gA[i + j * m];
        }
    }
    xn = sqrtl(xn), an = sqrtl(an), rn = sqrtl(rn);
    long double lsum = 0;
    for (int k = 0; k < nc + 2 * n; k++)
        lsum += fabsl((long double)lam[k]);
    long double scale = 2.0L * an * (rn + an * xn) + 2.0L * q->mu * xn + lsum + 1e-300L;
    double worst = 0;
    /* stationarity: g = C^T l_c + l_lo - l_up */
    for (int j = 0; j < n; j++) {
        long double s = g[j] - lam[nc + j] + lam[nc + n + j];
        for (int i = 0; i < nc; i++)
            s -= (long double)gC[i + j * nc] * lam[i];
        double v = (double)(fabsl(s) / scale) / 1e-8;
        worst = v > worst ? v : worst;
    }
    /* feasibility, signs, complementarity for each constraint */
    for (int k = 0; k < nc + 2 * n; k++) {
        long double sk, nk = 1, dk;
        if (k < nc) {
            sk = -(long double)gd[k];
            nk = 0;
            for (int j = 0; j < n; j++) {
                sk += (long double)gC[k + j * nc] * x[j];
                nk += (long double)gC[k + j * nc] * gC[k + j * nc];
            }
            nk = sqrtl(nk);
            dk = fabsl((long double)gd[k]);
        } else if (k < nc + n) {
            sk = x[k - nc];
            dk = 0;
        } else {
            if (!q->has_u) {
                if (lam[k] != 0)
                    worst = INFINITY;
                continue;
            }
            sk = gu[k - nc - n] - x[k - nc - n];
            dk = gu[k - nc - n];
        }
        long double cs = dk + nk * (xn + 1.0L); /* levels live on [0, ~1] */
        double feas = (double)(-sk / cs) / 1e-8;
        double sign = (double)(-(long double)lam[k] / scale) / 1e-10;
        double comp = (double)(fabsl((long double)lam[k] * sk) / (scale * cs)) / 1e-8;
        worst = feas > worst ? feas : worst;
        worst = sign > worst ? sign : worst;
        worst = comp > worst ? comp : worst;
    }
    return worst;
}

static long double objective_ld(const prob *q, const long double *x)
{
    long double f = 0;
    for (int i = 0; i < q->m; i++) {
        long double wi = q->has_w ? gw[i] : 1.0L, r = -(long double)gb[i];
        for (int j = 0; j < q->n; j++)
            r += (long double)gA[i + j * q->m] * x[j];
        f += wi * wi * r * r;
    }
    for (int j = 0; j < q->n; j++)
        f += (long double)q->mu * x[j] * x[j];
    return f;
}

/* Constraint k's normal and right-hand side (general, lower bound, upper bound). */
static void constraint(const prob *q, int k, long double *nrm, long double *rhs)
{
    int n = q->n, nc = q->nc;
    for (int j = 0; j < n; j++)
        nrm[j] = 0;
    if (k < nc) {
        for (int j = 0; j < n; j++)
            nrm[j] = gC[k + j * nc];
        *rhs = gd[k];
    } else if (k < nc + n) {
        nrm[k - nc] = 1;
        *rhs = 0;
    } else {
        nrm[k - nc - n] = -1;
        *rhs = -(long double)gu[k - nc - n];
    }
}

/* Solve the square system M y = v (size s, row-major in M) by Gaussian elimination with
 * partial pivoting; returns 0 when singular. */
static int gauss(long double *M, long double *v, int s)
{
    for (int c = 0; c < s; c++) {
        int piv = c;
        for (int r = c + 1; r < s; r++)
            if (fabsl(M[r * s + c]) > fabsl(M[piv * s + c]))
                piv = r;
        if (fabsl(M[piv * s + c]) < 1e-14L)
            return 0;
        if (piv != c) {
            for (int k = 0; k < s; k++) {
                long double t = M[c * s + k];
                M[c * s + k] = M[piv * s + k];
                M[piv * s + k] = t;
            }
            long double t = v[c];
            v[c] = v[piv];
            v[piv] = t;
        }
        for (int r = c + 1; r < s; r++) {
            long double f = M[r * s + c] / M[c * s + c];
            for (int k = c; k < s; k++)
                M[r * s + k] -= f * M[c * s + k];
            v[r] -= f * v[c];
        }
    }
    for (int c = s - 1; c >= 0; c--) {
        for (int k = c + 1; k < s; k++)
            v[c] -= M[c * s + k] * v[k];
        v[c] /= M[c * s + c];
    }
    return 1;
}

/* Brute force: every subset of the constraints held as equalities (size <= n); the
 * feasible equality-constrained minimiser of least objective. Returns its objective, or
 * +inf when no subset gives a feasible point. */
#define KMAX 14
static long double brute_force(const prob *q, long double *xbest)
{
    int n = q->n, nk = q->nc + (q->has_u ? 2 : 1) * n;
    long double best = INFINITY;
    long double H[NMAX * NMAX], g[NMAX];
    for (int a = 0; a < n; a++) {
        g[a] = 0;
        for (int b = 0; b < n; b++)
            H[a * n + b] = a == b ? (long double)q->mu : 0.0L;
    }
    for (int i = 0; i < q->m; i++) {
        long double w2 = q->has_w ? (long double)gw[i] * gw[i] : 1.0L;
        for (int a = 0; a < n; a++) {
            g[a] += w2 * gA[i + a * q->m] * gb[i];
            for (int b = 0; b < n; b++)
                H[a * n + b] += w2 * gA[i + a * q->m] * gA[i + b * q->m];
        }
    }
    for (long mask = 0; mask < (1L << nk); mask++) {
        int ks[KMAX], s = 0;
        for (int k = 0; k < nk; k++)
            if (mask & (1L << k))
                ks[s++] = k;
        if (s > n)
            continue;
        int sz = n + s;
        long double M[(NMAX + KMAX) * (NMAX + KMAX)], v[NMAX + KMAX];
        for (int a = 0; a < n; a++) {
            for (int b = 0; b < n; b++)
                M[a * sz + b] = H[a * n + b];
            v[a] = g[a];
        }
        for (int t = 0; t < s; t++) {
            long double nrm[NMAX], rhs;
            constraint(q, ks[t], nrm, &rhs);
            for (int a = 0; a < n; a++) {
                M[a * sz + n + t] = -nrm[a];
                M[(n + t) * sz + a] = nrm[a];
            }
            for (int t2 = 0; t2 < s; t2++)
                M[(n + t) * sz + n + t2] = 0;
            v[n + t] = rhs;
        }
        if (!gauss(M, v, sz))
            continue;
        int ok = 1;
        for (int k = 0; k < nk && ok; k++) {
            long double nrm[NMAX], rhs, sk = 0, sc = 1;
            constraint(q, k, nrm, &rhs);
            for (int a = 0; a < n; a++) {
                sk += nrm[a] * v[a];
                sc += fabsl(nrm[a] * v[a]);
            }
            ok = sk - rhs >= -1e-12L * (sc + fabsl(rhs));
        }
        if (!ok)
            continue;
        long double f = objective_ld(q, v);
        if (f < best) {
            best = f;
            for (int a = 0; a < n; a++)
                xbest[a] = v[a];
        }
    }
    return best;
}

static lux_status solve(prob *q, lsi_result *r)
{
    lsi_options o = {0, glam};
    return lsi_solve(workspace(), &q->p, &o, gx, r);
}

TEST(kkt_random)
{
    double worst = 0;
    int infeas = 0;
    for (int trial = 0; trial < 300; trial++) {
        int n = 1 + (int)(rnd() * NMAX), m = (int)(rnd() * MMAX), nc = (int)(rnd() * CMAX);
        double mu = rnd() < 0.5 ? 0.0 : 0.01 + rnd();
        prob q;
        make_problem(&q, m, n, nc, mu, rnd() < 0.7, rnd() < 0.7);
        random_data(&q, 0.3);
        lsi_result r;
        lux_status s = solve(&q, &r);
        if (r.mu_floor > 0) { /* singular without a floor: the KKT of the floored problem */
            q.mu = mu + r.mu_floor;
        }
        CHECK(s == LUX_OK);
        infeas += s != LUX_OK;
        double k = kkt_ratio(&q, gx, glam);
        if (!(k <= 1))
            fprintf(stderr, "trial %d (m %d n %d nc %d mu %g): kkt ratio %g\n", trial, m, n, nc,
                    mu, k);
        worst = k > worst ? k : worst;
        CHECK(r.feasible == 1 && r.max_miss <= 1e-7 * (1 + fabs(r.max_miss)));
    }
    CHECK(worst <= 1);
    CHECK_EQ_INT(infeas, 0);
}

TEST(brute_force_small)
{
    long double xb[NMAX];
    int compared = 0;
    for (int trial = 0; trial < 400; trial++) {
        int n = 1 + (int)(rnd() * 4), nc = (int)(rnd() * 5);
        int has_u = rnd() < 0.6;
        if (nc + (has_u ? 2 : 1) * n > KMAX)
            nc = KMAX - (has_u ? 2 : 1) * n;
        int m = n + (int)(rnd() * 6);
        double mu = rnd() < 0.5 ? 0.0 : 0.05 + rnd();
        prob q;
        make_problem(&q, m, n, nc, mu, has_u, 1);
        random_data(&q, 0.5);
        for (int i = 0; i < m; i++)
            gw[i] = 0.2 + rnd(); /* every row counts: H is positive definite */
        lsi_result r;
        lux_status s = solve(&q, &r);
        long double fb = brute_force(&q, xb);
        CHECK(s == LUX_OK);
        CHECK(isfinite((double)fb));
        if (!isfinite((double)fb) || s != LUX_OK)
            continue;
        long double xn = 0;
        for (int j = 0; j < n; j++)
            xn += xb[j] * xb[j];
        for (int j = 0; j < n && r.mu_floor == 0; j++) /* floored: x is not unique */
            CHECK_NEAR(gx[j], (double)xb[j], 1e-7 * (1 + sqrt((double)xn)));
        if (fabs(r.objective - (double)fb) > 1e-9 * (1 + (double)fb)) {
            fprintf(stderr, "trial %d n %d nc %d m %d u %d mu %g: f %.9g brute %.9g kkt %g it %d\n",
                    trial, n, nc, m, has_u, mu, r.objective, (double)fb, kkt_ratio(&q, gx, glam),
                    r.iterations);
            for (int j = 0; j < n; j++)
                fprintf(stderr, "  x %g xb %g u %g\n", gx[j], (double)xb[j], gu[j]);
            for (int k = 0; k < nc + 2 * n; k++)
                fprintf(stderr, "  lam %d %g\n", k, glam[k]);
        }
        CHECK_NEAR(r.objective, (double)fb, 1e-9 * (1 + (double)fb));
        compared++;
    }
    CHECK(compared == 400);
}

TEST(agrees_with_nnls_when_only_bounds)
{
    static unsigned char blk[1 << 22];
    lux_arena a;
    arena_init(&a, blk, sizeof blk, 0);
    nnls_workspace *nw;
    CHECK(nnls_workspace_init(&nw, &a, MMAX, NMAX) == LUX_OK);
    for (int trial = 0; trial < 60; trial++) {
        int n = 2 + (int)(rnd() * (NMAX - 2)), m = n + (int)(rnd() * (MMAX - n));
        double mu = rnd() < 0.5 ? 0.0 : 0.1 * rnd();
        prob q;
        make_problem(&q, m, n, 0, mu, rnd() < 0.5, 1);
        random_data(&q, 0);
        lsi_result r;
        CHECK(solve(&q, &r) == LUX_OK);
        nnls_problem np = {m, n, gA, m, gb, gw, q.has_u ? gu : NULL, mu};
        nnls_result nr;
        CHECK(nnls_solve(nw, &np, NULL, gx2, &nr) == LUX_OK);
        double xn = 0;
        for (int j = 0; j < n; j++)
            xn += gx2[j] * gx2[j];
        if (r.mu_floor > 0)
            continue; /* a floored problem is not the same problem */
        for (int j = 0; j < n; j++)
            CHECK_NEAR(gx[j], gx2[j], 1e-7 * (1 + sqrt(xn)));
        CHECK_NEAR(r.objective, nr.objective, 1e-9 * (1 + nr.objective));
    }
}

/* Rows split over several blocks are the same problem as one block of all of them. */
TEST(blocks_stack)
{
    for (int trial = 0; trial < 40; trial++) {
        int n = 2 + (int)(rnd() * 10), m = 3 * n, nc = (int)(rnd() * 10);
        prob q;
        make_problem(&q, m, n, nc, 0.01, 1, 1);
        random_data(&q, 0.4);
        lsi_result r1, r2;
        CHECK(solve(&q, &r1) == LUX_OK);
        memcpy(gx2, gx, sizeof gx);
        int m1 = (int)(rnd() * m);
        lsi_block bl[3] = {{m1, gA, m, gb, gw}, {m - m1, gA + m1, m, gb + m1, gw + m1},
                           {0, NULL, 0, NULL, NULL}};
        q.p.nblocks = 3;
        q.p.blocks = bl;
        CHECK(solve(&q, &r2) == LUX_OK);
        for (int j = 0; j < n; j++)
            CHECK_NEAR(gx[j], gx2[j], 1e-9);
        CHECK_NEAR(r2.objective, r1.objective, 1e-9 * (1 + r1.objective));
    }
}

/* min ||x - (0.5, 0.5)||^2, 0 <= x <= 1, x1 + x2 >= 3: the least relaxation is 1, met
 * at x = (1, 1) only. */
TEST(infeasible_box)
{
    prob q;
    make_problem(&q, 2, 2, 1, 0, 1, 0);
    memset(gA, 0, sizeof gA);
    gA[0] = gA[3] = 1;
    gb[0] = gb[1] = 0.5;
    gu[0] = gu[1] = 1;
    gC[0] = gC[1] = 1;
    gd[0] = 3;
    lsi_result r;
    CHECK(solve(&q, &r) == LUX_EINFEAS);
    CHECK(r.feasible == 0);
    CHECK_NEAR(r.relax, 1, 1e-6);
    CHECK_NEAR(r.max_miss, 1, 1e-6);
    CHECK_EQ_INT(r.worst, 0);
    CHECK_NEAR(gx[0], 1, 1e-6);
    CHECK_NEAR(gx[1], 1, 1e-6);
}

/* A point whose illuminance is E = g.x, g = (1, 2) lux per level: min 300 and max 200 at
 * once. The least miss is 50 lux either way (E = 250); among those looks the least
 * ||x||^2 is x = 250 g / ||g||^2 = (50, 100). */
TEST(infeasible_min_above_max)
{
    prob q;
    make_problem(&q, 2, 2, 2, 0, 0, 0);
    memset(gA, 0, sizeof gA);
    gA[0] = gA[3] = 1;
    gb[0] = gb[1] = 0;
    gC[0] = 1, gC[2] = 2;   /* row 0:  g x >= 300 */
    gC[1] = -1, gC[3] = -2; /* row 1: -g x >= -200 */
    gd[0] = 300, gd[1] = -200;
    lsi_result r;
    CHECK(solve(&q, &r) == LUX_EINFEAS);
    CHECK_NEAR(r.relax, 50, 1e-5);
    CHECK_NEAR(r.max_miss, 50, 1e-5);
    CHECK_NEAR(gx[0] + 2 * gx[1], 250, 1e-5);
    CHECK_NEAR(gx[0], 50, 1e-4);
    CHECK_NEAR(gx[1], 100, 1e-4);
}

/* Random infeasible sets: random constraints that all hold at x = u, plus sum x >= sum u + 1,
 * which no point of the box meets. Its least miss is 1, reached at x = u only (any other
 * point of the box has sum x < sum u), where the others hold: so relax = max_miss = 1 and
 * x = u is the closed form. */
TEST(infeasible_random_least_violation)
{
    for (int trial = 0; trial < 100; trial++) {
        int n = 2 + (int)(rnd() * 10), m = n + (int)(rnd() * 30), nc = 1 + (int)(rnd() * 10);
        prob q;
        make_problem(&q, m, n, nc, rnd() < 0.5 ? 0.0 : 0.1, 1, 1);
        random_data(&q, 0.3);
        /* constraint 0: sum x >= sum u + 1 cannot hold; the least miss is 1 (x = u),
         * and only if the others allow x = u: make them all hold at u */
        for (int j = 0; j < n; j++)
            gC[0 + j * nc] = 1;
        double su = 0;
        for (int j = 0; j < n; j++)
            su += gu[j];
        gd[0] = su + 1;
        for (int i = 1; i < nc; i++) {
            double s = 0;
            for (int j = 0; j < n; j++)
                s += gC[i + j * nc] * gu[j];
            if (s < gd[i])
                gd[i] = s; /* still holds at x = u */
        }
        lsi_result r;
        CHECK(solve(&q, &r) == LUX_EINFEAS);
        CHECK_NEAR(r.relax, 1, 1e-6);
        CHECK_NEAR(r.max_miss, 1, 1e-6);
        for (int j = 0; j < n; j++)
            CHECK_NEAR(gx[j], gu[j], 1e-6);
    }
}

/* Degenerate sets: a constraint repeated, a multiple of another, one equal to a bound,
 * one weakly active (the unconstrained optimum lies on it). KKT and brute force. */
TEST(degenerate_and_redundant)
{
    long double xb[NMAX];
    for (int trial = 0; trial < 120; trial++) {
        int n = 2 + (int)(rnd() * 2), nc = 4;
        int m = n + 3;
        prob q;
        make_problem(&q, m, n, nc, 0.05, 1, 1);
        random_data(&q, 1.0);
        for (int i = 0; i < m; i++)
            gw[i] = 0.5 + rnd();
        for (int j = 0; j < n; j++) {
            gC[1 + j * nc] = gC[0 + j * nc];       /* repeated */
            gC[2 + j * nc] = 2 * gC[0 + j * nc];   /* multiple */
            gC[3 + j * nc] = j == 0 ? 1.0 : 0.0;   /* x_0 >= 0: a bound again */
        }
        gd[1] = gd[0];
        gd[2] = 2 * gd[0];
        gd[3] = 0;
        lsi_result r;
        CHECK(solve(&q, &r) == LUX_OK);
        double k = kkt_ratio(&q, gx, glam);
        CHECK(k <= 1);
        if (!(k <= 1)) {
            fprintf(stderr, "trial %d n %d kkt %g\n", trial, n, k);
            for (int kk = 0; kk < nc + 2 * n; kk++)
                fprintf(stderr, "  lam %d %g\n", kk, glam[kk]);
        }
        long double fb = brute_force(&q, xb);
        CHECK_NEAR(r.objective, (double)fb, 1e-9 * (1 + (double)fb));
        for (int j = 0; j < n; j++)
            CHECK_NEAR(gx[j], (double)xb[j], 1e-6);
    }
    /* weakly active: b = A xs with xs inside the box, constraint c.x >= c.xs */
    for (int trial = 0; trial < 50; trial++) {
        int n = 3, m = 8, nc = 2;
        prob q;
        make_problem(&q, m, n, nc, 0, 0, 0);
        random_data(&q, 1.0);
        double xs[3] = {0.2 + rnd(), 0.2 + rnd(), 0.2 + rnd()};
        for (int i = 0; i < m; i++) {
            gb[i] = 0;
            for (int j = 0; j < n; j++)
                gb[i] += gA[i + j * m] * xs[j];
        }
        for (int i = 0; i < nc; i++) {
            gd[i] = 0;
            for (int j = 0; j < n; j++)
                gd[i] += gC[i + j * nc] * xs[j];
        }
        lsi_result r;
        CHECK(solve(&q, &r) == LUX_OK);
        for (int j = 0; j < n; j++)
            CHECK_NEAR(gx[j], xs[j], 1e-8);
        CHECK(kkt_ratio(&q, gx, glam) <= 1);
    }
}

/* All bounds fixed at 0 except one; every constraint runs through it. */
TEST(fixed_columns_and_zero_columns)
{
    prob q;
    int n = 4, m = 6, nc = 1;
    make_problem(&q, m, n, nc, 0, 1, 0);
    random_data(&q, 1.0);
    for (int i = 0; i < m; i++)
        gA[i + 3 * m] = 0; /* column 3 lights nothing: R singular, the floor applies */
    gu[0] = gu[1] = 0;
    gu[2] = 1;
    gu[3] = 1;
    gC[0] = 0, gC[1] = 0, gC[2] = 1, gC[3] = 0;
    gd[0] = 0.75; /* x_2 >= 0.75 */
    lsi_result r;
    CHECK(solve(&q, &r) == LUX_OK);
    CHECK(r.mu_floor > 0);
    CHECK(gx[0] == 0 && gx[1] == 0);
    CHECK(gx[2] >= 0.75 - 1e-9);
    CHECK_NEAR(gx[3], 0, 1e-6); /* the floor prefers the least level */
}

TEST(invalid_input)
{
    prob q;
    make_problem(&q, 4, 2, 1, 0, 1, 1);
    random_data(&q, 0.5);
    lsi_result r;
    q.p.mu = -1;
    CHECK(solve(&q, &r) == LUX_EINVAL);
    q.p.mu = 0;
    gd[0] = NAN;
    CHECK(solve(&q, &r) == LUX_EINVAL);
    gd[0] = 0;
    gu[1] = -1;
    CHECK(solve(&q, &r) == LUX_EINVAL);
    gu[1] = 1;
    q.p.n = NMAX + 1;
    CHECK(solve(&q, &r) == LUX_EINVAL);
    q.p.n = 2;
    q.p.nc = CMAX + 1;
    CHECK(solve(&q, &r) == LUX_EINVAL);
    q.p.nc = 1;
    gw[0] = -1;
    CHECK(solve(&q, &r) == LUX_EINVAL);
    gw[0] = 1;
    CHECK(solve(&q, &r) == LUX_OK);
}

TEST(workspace_out_of_memory)
{
    static unsigned char blk[1 << 20];
    size_t need = lsi_workspace_bytes(20, 30);
    CHECK(need > 0 && need < sizeof blk);
    for (long k = 0; k < 64; k++) {
        lux_arena a;
        arena_init(&a, blk, sizeof blk, 0);
        arena_fail_at(&a, k);
        lsi_workspace *w;
        lux_status s = lsi_workspace_init(&w, &a, 20, 30);
        if (s == LUX_OK) {
            CHECK(k >= 19); /* every block was asked for */
            break;
        }
        CHECK(s == LUX_ENOMEM && w == NULL);
    }
    lux_arena a;
    arena_init(&a, blk, sizeof blk, 0);
    lsi_workspace *w;
    CHECK(lsi_workspace_init(&w, &a, 20, 30) == LUX_OK);
    CHECK(a.used <= need);
    arena_init(&a, blk, need - 1, 0);
    CHECK(lsi_workspace_init(&w, &a, 20, 30) == LUX_ENOMEM || a.used <= need);
    CHECK(lsi_workspace_bytes(0, 1) == 0);
}

int main(void)
{
    RUN(kkt_random);
    RUN(brute_force_small);
    RUN(agrees_with_nnls_when_only_bounds);
    RUN(blocks_stack);
    RUN(infeasible_box);
    RUN(infeasible_min_above_max);
    RUN(infeasible_random_least_violation);
    RUN(degenerate_and_redundant);
    RUN(fixed_columns_and_zero_columns);
    RUN(invalid_input);
    RUN(workspace_out_of_memory);
    return TEST_DONE();
}
