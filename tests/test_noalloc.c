/* No heap allocation after start-up: this binary defines malloc, calloc, realloc and free
 * itself (forwarding to glibc's __libc_* entry points) and counts every call made after
 * the arena is sealed, over a full cycle: read the targets, read and advance the
 * importance history, solve, a mu sweep, the quality report. The count must be zero.
 * (The render and push parts of the cycle join when those modules land.)
 * Under ASan the sanitizer owns malloc, so the test skips there and runs natively and
 * on aarch64. */
#include "harness.h"
#include "venue_fixture.h"
#include "../config/targets.h"
#include "../core/engine.h"
#include "../core/gsolve.h"
#include "../core/lpv.h"

#if defined(__SANITIZE_ADDRESS__)
#define NOALLOC_SKIP 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define NOALLOC_SKIP 1
#endif
#endif

#ifndef NOALLOC_SKIP
extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t size);
extern void *__libc_realloc(void *p, size_t n);
extern void __libc_free(void *p);

static volatile int counting;
static volatile long calls;

void *malloc(size_t n)
{
    if (counting)
        calls++;
    return __libc_malloc(n);
}

void *calloc(size_t n, size_t size)
{
    if (counting)
        calls++;
    return __libc_calloc(n, size);
}

void *realloc(void *p, size_t n)
{
    if (counting)
        calls++;
    return __libc_realloc(p, n);
}

void free(void *p)
{
    if (counting && p != NULL)
        calls++;
    __libc_free(p);
}

static fx_venue F;
#endif

TEST(interposition_counts)
{
#ifdef NOALLOC_SKIP
    SKIP("ASan replaces malloc; this test runs natively and on aarch64");
#else
    /* the counter itself must see allocations, or a zero below proves nothing */
    counting = 1;
    calls = 0;
    void *volatile p = malloc(100);
    free(p);
    counting = 0;
    CHECK(calls == 2);
#endif
}

TEST(no_allocation_after_seal)
{
#ifdef NOALLOC_SKIP
    SKIP("ASan replaces malloc; this test runs natively and on aarch64");
#else
    fx_build(&F, 8, 6, 3);
    const char *venue = fx_tmp("na.lpv"), *tpath = fx_tmp("na.ini"), *spath = fx_tmp("na.st");
    lux_diag d;
    memset(&d, 0, sizeof d);
    CHECK(lpv_write(venue, &F.v, NULL, NULL, &d) == LUX_OK);
    CHECK(fx_write_text(tpath, "[solve]\nmu = 0.001\n"
                               "[target stage]\nsurface = stage_floor\nilluminance = 300\n"
                               "[target cyc]\nsurface = cyc\nluminance = 30\n"
                               "color = 1, 0.8, 0.6\nimportance = 2\n"
                               "[caches]\n3 = 100\n") == 0);
    remove(spath);
    lux_engine e;
    engine_opts o = {.fail_at = -1};
    CHECK(engine_start(&e, venue, &o, &d) == LUX_OK);
    CHECK(e.arena.sealed);

    counting = 1;
    calls = 0;
    cfg_targets_result tr;
    lux_status s = cfg_targets_read(tpath, &e.venue, &e.targets, &tr, e.text, e.text_cap, &d);
    CHECK(s == LUX_OK);
    CHECK(tgt_history_read(spath, e.venue.name, &e.history, &d) == LUX_ENOENT);
    tgt_history_reset(&e.history, e.targets.v);
    CHECK(tgt_history_update(&e.history, &e.targets, TGT_DELTA_DEFAULT) == 1);
    CHECK(tgt_history_write(spath, e.venue.name, &e.history, &d) == LUX_OK);
    CHECK(tgt_history_read(spath, e.venue.name, &e.history, &d) == LUX_OK);
    long after_io = calls;
    engine_result r;
    CHECK(engine_solve(&e, tr.solve.mu, 1, 0, 0, &r) == LUX_OK);
    CHECK(r.nn.iterations > 0); /* the solver really ran */
    double sc = engine_mu_scale(&e, 1);
    engine_sweep_row rows[9];
    int knee;
    CHECK(engine_mu_sweep(&e, sc * 1e-6, sc, 9, 1, 0, rows, &knee) == LUX_OK);
    engine_light(&e, e.xq, e.light);
    long total = calls;
    counting = 0;

    if (after_io != 0)
        fprintf(stderr, "targets/state I/O made %ld heap calls\n", after_io);
    if (total != after_io)
        fprintf(stderr, "solve made %ld heap calls\n", total - after_io);
    CHECK(total == 0);
    engine_stop(&e);
    remove(venue);
    remove(tpath);
    remove(spath);
    fx_free(&F);
#endif
}

/* The constrained solve with grid targets (core/gsolve + core/lsi), feasible and
 * infeasible, over a venue in memory: its grid rows are the first caches' rows of S. */
TEST(no_allocation_in_grid_solve)
{
#ifdef NOALLOC_SKIP
    SKIP("ASan replaces malloc; this test runs natively and on aarch64");
#else
    enum { NP = 6, NL = 6 };
    fx_build(&F, 8, NL, 1);
    static float gd[NP * NL], pos[3 * NP], nrm[3 * NP];
    static lux_grid gr = {"desk", LUX_GRID_PLANE, 0, NP, 0.5f};
    for (int j = 0; j < NL; j++)
        for (int i = 0; i < NP; i++)
            gd[j * NP + i] = F.S[(size_t)j * F.v.ncaches + (size_t)i];
    F.v.ngrids = 1, F.v.grids = &gr, F.v.ngpoints = NP;
    F.v.gp_pos = pos, F.v.gp_nrm = nrm, F.v.G_direct = gd, F.v.G_bounced = NULL;
    static unsigned char blk[4 << 20];
    static double A[FX_MAX_CACHES * NL], b[FX_MAX_CACHES], w[FX_MAX_CACHES], u[NL], x[NL];
    static char text[] = "[target f]\nsurface = floor\nilluminance = 100\n"
                         "[target desk]\ngrid = desk\nmin = 150\nuniformity = 0.7\n";
    static char text2[] = "[target f]\nsurface = floor\nilluminance = 100\n"
                          "[target desk]\ngrid = desk\nmin = 100000\n";
    lux_arena a;
    arena_init(&a, blk, sizeof blk, 0);
    tgt_set t;
    gsolve g;
    CHECK(tgt_set_init(&t, &a, F.v.ncaches, 1) == LUX_OK);
    CHECK(gsolve_init(&g, &a, &F.v) == LUX_OK);
    arena_seal(&a);
    int m = (int)F.v.ncaches;
    for (size_t i = 0; i < (size_t)m * NL; i++)
        A[i] = (double)F.S[i];
    for (int j = 0; j < NL; j++)
        u[j] = 1;
    lux_diag d;
    cfg_targets_result tr;
    gsolve_result r;
    gsolve_miss ms[4];
    double worst;
    counting = 1;
    calls = 0;
    CHECK(cfg_targets_parse(text, &F.v, &t, &tr, NULL, &d) == LUX_OK);
    tgt_build_rows(&t, NULL, NULL, b, w);
    CHECK(gsolve_run(&g, &F.v, &t, A, m, b, w, u, 0.001, x, &r) == LUX_OK);
    CHECK(cfg_targets_parse(text2, &F.v, &t, &tr, NULL, &d) == LUX_OK);
    tgt_build_rows(&t, NULL, NULL, b, w);
    CHECK(gsolve_run(&g, &F.v, &t, A, m, b, w, u, 0.001, x, &r) == LUX_EINFEAS);
    CHECK(gsolve_misses(&g, &F.v, x, 1e-6, ms, 4, &worst) == NP);
    long total = calls;
    counting = 0;
    CHECK(r.lsi.phase1_iterations > 0); /* the infeasible path really ran */
    if (total != 0)
        fprintf(stderr, "grid solve made %ld heap calls\n", total);
    CHECK(total == 0);
    fx_free(&F);
#endif
}

int main(void)
{
    RUN(interposition_counts);
    RUN(no_allocation_after_seal);
    RUN(no_allocation_in_grid_solve);
    return TEST_DONE();
}
