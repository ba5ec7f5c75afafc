/* One engine through many cycles of stroke -> solve -> render -> push, as a long-running
 * program (the server) drives it: started once with its reservations (the renderer at the
 * frame's size, the push state, the light of the look, the painter and its G-buffer rows),
 * then each cycle paints one real stroke (X, Y, R, L on the venue's view, a disc walking
 * around the frame) through the engine's painter (engine_paint_section over render/rpaint.c's
 * G-buffer: the painted caches become targets of their new illuminance, as `luxpaint solve`
 * paints a [paint] section), re-solves warm from the last levels,
 * renders the look through OSMesa and pushes it to the simulated rack (`luxpaint rack` on
 * 127.0.0.1, tests/rack_fixture.h). Truths:
 *   - heap calls (tests/heap_count.h) do not move after start-up: every cycle's stroke,
 *     solve, light, quantisation and push (libmodbus included) allocate nothing. The
 *     rnd_render call and the stroke's G-buffer pass are left out of the count: the GL
 *     driver (Mesa) allocates on its own, as serve_alloc_test's shim leaves libraries
 *     out; our renderer's side of a frame is its arena block;
 *   - the levels equal those of a second engine started from cold on the same venue and
 *     solving the same targets from nothing each cycle (the problem is strictly convex at
 *     mu > 0, so both reach its one minimiser), within 1e-6 of full output;
 *   - and those the commands give: with --commands DIR the test leaves the venue (the
 *     .lpv both engines start from), the strokes as [paint] sections of a targets file
 *     ([solve] mu) and the engine's levels in DIR, and tests/it_cycle.sh runs `luxpaint
 *     solve` on them and compares its look exactly (why it can: see there);
 *   - what the rack holds equals the registers engine_quantise gives for the levels, read
 *     back with a plain libmodbus client every tenth cycle and at the end (the push link
 *     is closed and opened again around the read, uncounted: the rack serves one client
 *     at a time), besides push's own read-back (verify) every cycle.
 * 100 cycles on the host and under ASan; under qemu (aarch64, softpipe) 20 cycles of a
 * smaller frame. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../core/engine.h"
#include "../core/lpv.h"
#include "../core/looks.h"
#include "../core/push.h"
#include "../core/view.h"
#include "../hal/clock.h"
#include "../render/rnd.h"
#include "../render/rpaint.h"
#include "box_fixture.h"
#include "harness.h"
#include "heap_count.h"
#include "rack_fixture.h"

#if defined(__aarch64__)
#define CYCLES 20
#define FW 32u
#define FH 24u
#else
#define CYCLES 100
#define FW 64u
#define FH 48u
#endif
#define NLUM 6u

static const float LPOS[3 * NLUM] = {1.0f, 3.6f, 1.0f, 3.0f, 3.6f, 1.0f, 1.0f, 3.6f, 3.0f,
                                     3.0f, 3.6f, 3.0f, 2.0f, 2.0f, 3.5f, 0.5f, 1.0f, 2.0f};

/* The blocks this program asks for: the renderer at the frame's size, the push state and
 * its channels, the look's light for the renderer. */
static int cycle_reserve(const lpv_info *in, engine_resv *r, void *u)
{
    (void)u;
    r[0] = (engine_resv){"renderer", rnd_workspace_bytes(FW, FH, in->ncaches), NULL};
    r[1] = (engine_resv){"push state", push_bytes(in->nlum), NULL};
    r[2] = (engine_resv){"channels", in->nlum * sizeof(push_chan), NULL};
    r[3] = (engine_resv){"light", ((size_t)in->nchannels * in->ncaches + 1) * sizeof(float),
                         NULL};
    r[4] = (engine_resv){"paint rows", rpaint_bytes(FW, FH, 0), NULL}; /* the whole view */
    return 5;
}

/* Cycle k's stroke on the view: a disc walking around the frame (radius a tenth of its
 * width) asking for 5 to 20 cd/m2. Every figure is a float that %.9g writes back exactly,
 * so the [paint] section the commands read holds the same stroke. */
static paint_stroke cycle_stroke(int k)
{
    double a = 0.37 * k;
    paint_stroke ps = {(float)(0.5 * FW + 0.35 * FW * cos(a)),
                       (float)(0.5 * FH + 0.35 * FH * sin(a)), (float)(FW / 10),
                       (float)(5.0 + 15.0 * (0.5 + 0.5 * sin(1.3 * k)))};
    return ps;
}

/* The G-buffer for a stroke through render/rpaint.c, with the heap counter off around it:
 * the GL driver's own allocations, as for rnd_render (see the top). */
static lux_status cycle_gbuf(void *ctx, const lux_venue *v, const lux_view *view, uint32_t y0,
                             uint32_t rows, paint_gbuf *out, lux_diag *d)
{
#ifndef HEAP_COUNT_SKIP
    int was = heap_counting;
    heap_counting = 0;
#endif
    lux_status s = rpaint_gbuf(ctx, v, view, y0, rows, out, d);
#ifndef HEAP_COUNT_SKIP
    heap_counting = was;
#endif
    return s;
}

/* The stroke through the engine's painter, then every painted cache a white target of its
 * new illuminance and importance (core/paint.h paint_commit), as engine_paint ends. */
static lux_status stroke(lux_engine *e, const paint_env *env, const paint_stroke *ps,
                         lux_diag *d)
{
    paint_section sec = {.strokes = ps, .nstrokes = 1};
    snprintf(sec.view, sizeof sec.view, "%s", e->venue.views[0].name);
    lux_status s = engine_paint_section(e, env, &sec, NULL, d);
    return s != LUX_OK ? s : paint_commit(&engine_painter(e)->st, NULL, &e->targets, d);
}

static const char *commands_dir; /* --commands DIR */

/* The strokes as a targets file for `luxpaint solve`: [paint] sections of the view, the
 * strokes in cycle order (at most 50 a section: a section holds CFG_PAINT_STROKES_MAX),
 * each as `luxpaint paint --stroke` takes it and writes it back (tests/it_cycle.sh has
 * the command write the same sections), mu in [solve]. */
static int write_targets(const char *path, const lux_engine *e, const paint_stroke *ps,
                         int nstrokes, double mu)
{
    FILE *f = fopen(path, "w");
    if (f == NULL)
        return -1;
    fprintf(f, "[solve]\nmu = %.17g\n", mu);
    for (int k = 0; k < nstrokes; k++) {
        if (k % 50 == 0)
            fprintf(f, "\n[paint cycles.%d]\nview = %s\n", k / 50, e->venue.views[0].name);
        fprintf(f, "stroke = %.9g,%.9g,%.9g,%.9g\n", (double)ps[k].x, (double)ps[k].y,
                (double)ps[k].r, (double)ps[k].L);
    }
    return fclose(f);
}

/* One line per luminaire: its name, the solver's level, its quantised level (what the
 * look `luxpaint solve` writes holds) and the quantised levels of x - 1e-6 and x + 1e-6
 * (clamped to [0, 1]): the command's cold solve agrees with this engine's to the 1e-6
 * the cold engine is held to, so where those differ from the middle one (x within 1e-6 of
 * a register's rounding boundary) the command's register may be the neighbour. */
static int write_levels(const char *path, const lux_engine *e)
{
    FILE *f = fopen(path, "w");
    if (f == NULL)
        return -1;
    for (int j = 0; j < e->n; j++) {
        const lux_luminaire *l = &e->venue.lum[j];
        double lo = fmax(0.0, e->x[j] - 1e-6), hi = fmin(1.0, e->x[j] + 1e-6);
        fprintf(f, "%s %.17g %.17g %.17g %.17g\n", l->name, e->x[j],
                engine_quantise(l, e->x[j], NULL), engine_quantise(l, lo, NULL),
                engine_quantise(l, hi, NULL));
    }
    return fclose(f);
}

/* The same targets in the cold engine. */
static void copy_targets(tgt_set *to, const tgt_set *from)
{
    size_t m = (size_t)from->nchannels * from->ncaches;
    memcpy(to->lux, from->lux, m * sizeof *to->lux);
    memcpy(to->importance, from->importance, from->ncaches * sizeof *to->importance);
    memcpy(to->painted, from->painted, from->ncaches);
    to->npainted = from->npainted;
    to->v = from->v;
}

static int registers_match(const fixture *f, const lux_engine *e)
{
    uint16_t got[NLUM];
    if (fx_read(f, 1, 0, NLUM, got) != 0)
        return 0;
    int ok = 1;
    for (uint32_t j = 0; j < NLUM; j++) {
        uint32_t want;
        engine_quantise(&e->venue.lum[j], e->x[j], &want);
        if (got[j] != want) {
            fprintf(stderr, "register %u: rack holds %u, the engine's level %.9g gives %u\n",
                    j, got[j], e->x[j], want);
            ok = 0;
        }
    }
    return ok;
}

TEST(one_engine_many_cycles)
{
    static lux_venue V;
    fx_build(&V, 8, 1.6f, NLUM, LPOS, 300.0f);
    /* the view the strokes are painted on and the frames rendered from, at the frame's size */
    V.nviews = 1;
    V.views = calloc(1, sizeof *V.views);
    if (V.views == NULL) {
        CHECK(0);
        fx_free(&V);
        return;
    }
    V.views[0] = (lux_view){"cycle", {2.0f, 2.0f, 3.9f}, {2.0f, 0.8f, 0.0f}, 70.0f, FW, FH, 0, 0};
    /* both engines start from the venue as a file, as the commands do */
    char lpv[600];
    const char *tmp = getenv("LUX_TMP");
    if (commands_dir != NULL)
        snprintf(lpv, sizeof lpv, "%s/venue.lpv", commands_dir);
    else
        snprintf(lpv, sizeof lpv, "%s/cycles%ld.lpv", tmp ? tmp : "/tmp", (long)getpid());
    lpv_write_opts wo = {0, 24, 3};
    double werr = 0;
    lux_diag wd = {0};
    if (lpv_write(lpv, &V, &wo, &werr, &wd) != LUX_OK) {
        fprintf(stderr, "lpv_write %s: %s\n", lpv, wd.msg);
        CHECK(0);
        fx_free(&V);
        return;
    }
    fixture f;
    rack_config rc = fx_config(64);
    if (fx_start(&f, rc) != 0) {
        CHECK(0); /* the rack is part of the test: failing to start it is a failure */
        fx_free(&V);
        return;
    }
    lux_engine e, cold;
    lux_diag d = {0};
    engine_opts o = {.reserve = cycle_reserve, .painter = 1};
    engine_opts oc = {0};
    CHECK_EQ_INT(engine_start(&e, lpv, &o, &d), LUX_OK);
    CHECK_EQ_INT(engine_start(&cold, lpv, &oc, &d), LUX_OK);
    /* start-up of what the cycles use: renderer, push engine, the rack link */
    size_t rb, pb;
    void *rmem = engine_block(&e, "renderer", &rb), *pmem = engine_block(&e, "push state", &pb);
    push_chan *ch = engine_block(&e, "channels", NULL);
    float *E = engine_block(&e, "light", NULL);
    size_t qb;
    void *qmem = engine_block(&e, "paint rows", &qb);
    lux_painter *pt = engine_painter(&e);
    rpaint_ctx P;
    paint_env env = {0};
    static paint_stroke strokes[CYCLES];
    for (uint32_t j = 0; j < NLUM; j++)
        ch[j] = (push_chan){j, 1, j, V.lum[j].curve, 10000};
    lux_arena pa;
    arena_init(&pa, pmem, pb, 0);
    push_engine pe;
    rnd_ctx *R = NULL;
    view_cam cam;
    char addr[64];
    snprintf(addr, sizeof addr, "tcp://127.0.0.1:%d", f.port);
    hal_mb_addr ad;
    hal_mb link;
    hal_mb_lm lm;
    memset(&link, 0, sizeof link);
    int up = push_init(&pe, &pa, ch, NLUM, &d) == LUX_OK &&
             hal_mb_parse_addr(addr, &ad, &d) == LUX_OK &&
             hal_mb_open(&link, &lm, &ad, NULL, &d) == LUX_OK &&
             rnd_open(&R, FW, FH, V.ncaches, rmem, rb, &d) == LUX_OK &&
             rnd_set_venue(R, &e.venue, &d) == LUX_OK &&
             view_of(&cam, &e.venue, &e.venue.views[0], 0, 0, &d) == LUX_OK && pt != NULL &&
             rpaint_init(&P, R, FW, FH, 0, qmem, qb, &d) == LUX_OK;
    if (up) { /* the painter starts dark, importance v everywhere, as solve's does */
        painter_reset(pt, &e.venue, NULL);
        env = rpaint_env(&P, &pt->work, &pt->grid, NULL);
        env.gbuf = cycle_gbuf;
    }
    arena_seal(&pa);
    if (!up)
        fprintf(stderr, "start-up: %s\n", d.msg);
    CHECK(up);
    tgt_set_clear(&e.targets, 0.05);
    tgt_set_clear(&cold.targets, 0.05);
    double mu = 0;
    long before = 0, worst_calls = 0;
    (void)worst_calls; /* counted outside ASan only */
    double worst_dx = 0;
    int regs_ok = 1, solved = 0, frames = 0;
    int64_t t = 0;
    hal_clock clk = hal_clock_virtual(&t);
    push_opts po;
    push_opts_default(&po);
    po.fade_s = 0; /* a cut: one frame per push */
    po.verify = 1;
#ifndef HEAP_COUNT_SKIP
    heap_calls = 0;
    heap_counting = 1;
#endif
    for (int k = 0; up && k < CYCLES; k++) {
        strokes[k] = cycle_stroke(k);
        lux_status s = stroke(&e, &env, &strokes[k], &d);
        if (s != LUX_OK)
            fprintf(stderr, "stroke %d: %s\n", k, d.msg);
        CHECK(s == LUX_OK);
        if (k == 0) {
            mu = 1e-4 * engine_mu_scale(&e, 0);
            CHECK(mu > 0);
        }
        engine_result r;
        s = engine_solve(&e, mu, 0, 0, k > 0, &r);
        solved += engine_filled(s);
        memcpy(e.x0, e.x, (size_t)e.n * sizeof *e.x); /* the next cycle starts here */
        looks_light(&e.venue, e.x, E);
        rnd_frame fr = {.mode = RND_LIT, .E = E, .levels = e.x};
#ifndef HEAP_COUNT_SKIP
        heap_counting = 0; /* the GL driver's own allocations (see the top) */
#endif
        s = rnd_render(R, &cam, &fr, &d);
#ifndef HEAP_COUNT_SKIP
        heap_counting = 1;
#endif
        frames += s == LUX_OK;
        push_result pr;
        s = push_run(&pe, e.x, &link, &clk, &po, &pr);
        CHECK(s == LUX_OK && pr.status == LUX_OK);
#ifndef HEAP_COUNT_SKIP
        heap_counting = 0; /* the second method and the read-back are the test's own */
        if (heap_calls > worst_calls)
            worst_calls = heap_calls;
#endif
        copy_targets(&cold.targets, &e.targets);
        engine_result rc2;
        CHECK(engine_filled(engine_solve(&cold, mu, 0, 0, 0, &rc2)));
        for (int j = 0; j < e.n; j++)
            worst_dx = fmax(worst_dx, fabs(e.x[j] - cold.x[j]));
        if (k % 10 == 9 || k == CYCLES - 1) { /* the rack serves one client at a time */
            hal_mb_destroy(&link);
            regs_ok &= registers_match(&f, &e);
            memset(&link, 0, sizeof link);
            up = hal_mb_open(&link, &lm, &ad, NULL, &d) == LUX_OK;
            CHECK(up);
        }
#ifndef HEAP_COUNT_SKIP
        heap_counting = 1;
#endif
    }
#ifndef HEAP_COUNT_SKIP
    heap_counting = 0;
    before = heap_calls;
#endif
    double sum = 0;
    for (int j = 0; j < e.n; j++)
        sum += e.x[j];
    fprintf(stderr, "%d cycles: %d solves, %d frames of %ux%u, worst |x - x_cold| %.3g, "
                    "levels sum %.4g, heap calls after start-up %ld\n",
            CYCLES, solved, frames, FW, FH, worst_dx, sum, before);
    CHECK_EQ_INT(solved, CYCLES);
    CHECK_EQ_INT(frames, CYCLES);
    CHECK(worst_dx < 1e-6);
    CHECK(sum > 0.1); /* the strokes lit something */
    CHECK(regs_ok);
    if (commands_dir != NULL) {
        char tp[600], lp[600];
        snprintf(tp, sizeof tp, "%s/targets.ini", commands_dir);
        snprintf(lp, sizeof lp, "%s/levels.txt", commands_dir);
        CHECK(write_targets(tp, &e, strokes, CYCLES, mu) == 0 && write_levels(lp, &e) == 0);
    } else {
        unlink(lpv);
    }
#ifndef HEAP_COUNT_SKIP
    CHECK_EQ_INT(worst_calls, 0);
    CHECK_EQ_INT(before, 0);
    /* the counter works: it sees a call of ours */
    heap_counting = 1;
    void *p = malloc(16);
    heap_counting = 0;
    free(p);
    CHECK(heap_calls == before + 1);
#endif
    rnd_close(R);
    hal_mb_destroy(&link);
    engine_stop(&cold);
    engine_stop(&e);
    fx_stop(&f);
    fx_free(&V);
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "--commands") == 0)
        commands_dir = argv[2];
    RUN(one_engine_many_cycles);
    return TEST_DONE();
}
