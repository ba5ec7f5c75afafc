/* core/fixtures against independent truth: S built here in closed form (a 10 x 10 grid of
 * candidate downlights I = I0 cos^P(theta) over a floor grid of caches: E = I cos / d^2),
 * a painted pool checked by its own illuminance, a ground truth of three fixtures
 * recovered, objectives recomputed here from the returned levels (not taken from the
 * solver's report), and each capped answer re-solved over its own support by a plain
 * nnls_solve to show it is optimal there. */
#include "harness.h"

#include "../core/fixtures.h"

#define GX 24                    /* floor caches per side, 0.5 m apart over 12 m */
#define M (GX * GX)
#define CX 10                    /* candidates per side, 1.2 m apart */
#define N (CX * CX)
#define H 2.5                    /* candidate height above the floor, m */
#define I0 1000.0                /* peak cd at full */
#define P 6                      /* cos^P beam: a downlight */

static double A[M * N], A_copy[M * N], b[M], w[M], u[N], x[N], x2[N], inc[N];
static int rem[N];
static double cxy[M][2], lxy[N][2];
static unsigned char block[1 << 24];

static void build(void)
{
    for (int i = 0; i < M; i++) {
        cxy[i][0] = 0.25 + 0.5 * (i % GX);
        cxy[i][1] = 0.25 + 0.5 * (i / GX);
    }
    for (int j = 0; j < N; j++) {
        lxy[j][0] = 0.6 + 1.2 * (j % CX);
        lxy[j][1] = 0.6 + 1.2 * (j / CX);
        u[j] = 1.0;
        for (int i = 0; i < M; i++) {
            double dx = cxy[i][0] - lxy[j][0], dy = cxy[i][1] - lxy[j][1];
            double d2 = dx * dx + dy * dy + H * H, c = H / sqrt(d2);
            A[(size_t)j * M + (size_t)i] = I0 * pow(c, P) * c / d2; /* E = I cos / d^2 */
        }
    }
}

/* ||W(Ax - b)||^2 + mu ||x||^2, computed here. */
static double objective(const double *xv, double mu)
{
    double f = 0;
    for (int i = 0; i < M; i++) {
        double e = -b[i];
        for (int j = 0; j < N; j++)
            e += A[(size_t)j * M + (size_t)i] * xv[j];
        f += w[i] * w[i] * e * e;
    }
    for (int j = 0; j < N; j++)
        f += mu * xv[j] * xv[j];
    return f;
}

static fix_workspace *ws;
static lux_arena arena;

static int setup(void)
{
    if (ws)
        return 1;
    build();
    arena_init(&arena, block, sizeof block, 0);
    if (fix_workspace_bytes(M, N) + nnls_workspace_bytes(M, N) > sizeof block / 2)
        return 0;
    return fix_workspace_init(&ws, &arena, M, N, NULL) == LUX_OK;
}

/* The pool: 300 lx painted in a disc of radius R around (cx, cy), importance 1; the rest
 * of the floor painted dark at importance 0.05 (the thesis' v for unpainted caches). */
static void pool(double cx, double cy, double R)
{
    for (int i = 0; i < M; i++) {
        double dx = cxy[i][0] - cx, dy = cxy[i][1] - cy;
        int in = dx * dx + dy * dy <= R * R;
        b[i] = in ? 300.0 : 0.0;
        w[i] = in ? 1.0 : 0.05;
    }
}

static nnls_problem problem(double mu)
{
    nnls_problem p = {M, N, A, M, b, w, u, mu};
    return p;
}

static double pool_mean(const double *xv, double cx, double cy, double R)
{
    double s = 0;
    int n = 0;
    for (int i = 0; i < M; i++) {
        double dx = cxy[i][0] - cx, dy = cxy[i][1] - cy;
        if (dx * dx + dy * dy > R * R)
            continue;
        for (int j = 0; j < N; j++)
            s += A[(size_t)j * M + (size_t)i] * xv[j];
        n++;
    }
    return s / n;
}

TEST(pool_picks_candidates_above_it)
{
    if (!setup())
        FAIL("workspace does not fit");
    const double cx = 4.2, cy = 4.2, R = 1.0;
    pool(cx, cy, R);
    nnls_problem p = problem(0);
    fix_options o = {0, 0, 0, NULL};
    fix_result r;
    CHECK_EQ_INT(fix_select(ws, &p, &o, x, rem, inc, &r), LUX_OK);
    CHECK_EQ_INT(r.nremoved, 0);
    int used = 0;
    for (int j = 0; j < N; j++) {
        if (!(x[j] > 1e-9))
            continue;
        used++;
        double dx = lxy[j][0] - cx, dy = lxy[j][1] - cy;
        CHECK(sqrt(dx * dx + dy * dy) < 2.0); /* above the pool, none far from it */
    }
    CHECK(used >= 1);
    CHECK_EQ_INT(used, r.used);
    CHECK_REL(pool_mean(x, cx, cy, R), 300.0, 0.05);
    CHECK_REL(r.objective, objective(x, 0), 1e-9);
}

TEST(three_fixtures_recovered)
{
    if (!setup())
        FAIL("workspace does not fit");
    double truth[N] = {0};
    truth[12] = 0.3;
    truth[57] = 0.8;
    truth[83] = 0.55;
    for (int i = 0; i < M; i++) {
        b[i] = 0;
        w[i] = 1;
        for (int j = 0; j < N; j++)
            b[i] += A[(size_t)j * M + (size_t)i] * truth[j];
    }
    nnls_problem p = problem(0);
    fix_options o = {0, 0, 0, NULL};
    fix_result r;
    CHECK_EQ_INT(fix_select(ws, &p, &o, x, rem, inc, &r), LUX_OK);
    for (int j = 0; j < N; j++)
        CHECK_NEAR(x[j], truth[j], 1e-6);
    CHECK_EQ_INT(r.used, 3);
    /* the same with a cap of three: nothing to remove */
    o.max_fixtures = 3;
    CHECK_EQ_INT(fix_select(ws, &p, &o, x, rem, inc, &r), LUX_OK);
    CHECK_EQ_INT(r.nremoved, 0);
    CHECK_NEAR(x[57], 0.8, 1e-6);
}

TEST(cap_of_four_reports_the_loss)
{
    if (!setup())
        FAIL("workspace does not fit");
    const double cx = 6.0, cy = 5.4, R = 2.6; /* a big pool: many fixtures uncapped */
    pool(cx, cy, R);
    const double mu = 1e-3;
    nnls_problem p = problem(mu);
    memcpy(A_copy, A, sizeof A);
    /* the uncapped optimum by a plain solve */
    nnls_workspace *nw = NULL;
    size_t mark = arena_mark(&arena);
    CHECK_EQ_INT(nnls_workspace_init(&nw, &arena, M, N), LUX_OK);
    nnls_result nr;
    CHECK_EQ_INT(nnls_solve(nw, &p, NULL, x2, &nr), LUX_OK);
    const double f0 = objective(x2, mu);
    int used0 = 0;
    for (int j = 0; j < N; j++)
        used0 += x2[j] > 1e-9;
    CHECK(used0 > 4); /* else the cap would not bite and the test would prove nothing */

    fix_options o = {4, 0, 0, NULL};
    fix_result r;
    CHECK_EQ_INT(fix_select(ws, &p, &o, x, rem, inc, &r), LUX_OK);
    CHECK(memcmp(A, A_copy, sizeof A) == 0); /* A restored bit for bit */
    int used = 0;
    for (int j = 0; j < N; j++)
        used += x[j] > 1e-9;
    CHECK(used <= 4);
    CHECK_EQ_INT(r.used, used);
    CHECK_EQ_INT(r.used0, used0);
    CHECK(r.nremoved >= used0 - 4);
    const double f = objective(x, mu);
    double sum = 0;
    for (int k = 0; k < r.nremoved; k++) {
        CHECK(inc[k] >= -1e-9 * f);
        CHECK(x[rem[k]] == 0.0);
        sum += inc[k];
    }
    CHECK(f > f0); /* quality was lost ... */
    CHECK_REL(sum, f - f0, 1e-6); /* ... and the report says how much */
    CHECK_REL(r.objective0, f0, 1e-9);
    /* optimal over its own support: a plain solve restricted to it gives the same */
    for (int j = 0; j < N; j++)
        u[j] = x[j] > 1e-9 ? 1.0 : 0.0;
    CHECK_EQ_INT(nnls_solve(nw, &p, NULL, x2, &nr), LUX_OK);
    CHECK_REL(f, objective(x2, mu), 1e-7);
    for (int j = 0; j < N; j++)
        u[j] = 1.0;
    arena_reset_to(&arena, mark);
}

TEST(cost_per_fixture)
{
    if (!setup())
        FAIL("workspace does not fit");
    const double cx = 6.0, cy = 5.4, R = 2.6;
    pool(cx, cy, R);
    nnls_problem p = problem(0);
    fix_options o = {0, 0, 0, NULL};
    fix_result r0, r;
    CHECK_EQ_INT(fix_select(ws, &p, &o, x2, rem, inc, &r0), LUX_OK);
    /* a fixture that costs more than all the light is worth: none is kept */
    double bb = 0;
    for (int i = 0; i < M; i++)
        bb += w[i] * w[i] * b[i] * b[i];
    o.cost = 2 * bb;
    CHECK_EQ_INT(fix_select(ws, &p, &o, x, rem, inc, &r), LUX_OK);
    CHECK_EQ_INT(r.used, 0);
    /* a moderate cost: fewer fixtures, and the total (objective + cost) no worse */
    o.cost = 0.1 * r0.objective0;
    CHECK_EQ_INT(fix_select(ws, &p, &o, x, rem, inc, &r), LUX_OK);
    CHECK(r.used < r0.used);
    CHECK(objective(x, 0) + o.cost * r.used <= objective(x2, 0) + o.cost * r0.used);
}

TEST(bad_arguments)
{
    if (!setup())
        FAIL("workspace does not fit");
    nnls_problem p = problem(0);
    fix_options o = {-1, 0, 0, NULL};
    fix_result r;
    CHECK_EQ_INT(fix_select(ws, &p, &o, x, rem, inc, &r), LUX_EINVAL);
    o.max_fixtures = 0;
    o.cost = NAN;
    CHECK_EQ_INT(fix_select(ws, &p, &o, x, rem, inc, &r), LUX_EINVAL);
    CHECK(fix_workspace_bytes(0, 5) == 0);
}

int main(void)
{
    RUN(pool_picks_candidates_above_it);
    RUN(three_fixtures_recovered);
    RUN(cap_of_four_reports_the_loss);
    RUN(cost_per_fixture);
    RUN(bad_arguments);
    return TEST_DONE();
}
