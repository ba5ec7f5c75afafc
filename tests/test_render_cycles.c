/* One engine through many cycles of stroke -> solve -> render -> push, as a long-running
 * program (the server) drives it: started once with its reservations (the renderer at the
 * frame's size, the push state, the light of the look), then each cycle paints targets on
 * the caches near a point that moves around the box, re-solves warm from the last levels,
 * renders the look through OSMesa and pushes it to the simulated rack (`luxpaint rack` on
 * 127.0.0.1, tests/rack_fixture.h). Truths:
 *   - heap calls (tests/heap_count.h) do not move after start-up: every cycle's stroke,
 *     solve, light, quantisation and push (libmodbus included) allocate nothing. The
 *     rnd_render call itself is left out of the count: the GL driver (Mesa) allocates on
 *     its own, as serve_alloc_test's shim leaves libraries out; our renderer's side of a
 *     frame is its arena block;
 *   - the levels equal those of a second engine started from cold on the same venue and
 *     solving the same targets from nothing each cycle (the problem is strictly convex at
 *     mu > 0, so both reach its one minimiser), within 1e-6 of full output;
 *   - and those the commands give: with --commands DIR the test leaves the venue (the
 *     .lpv both engines start from), the targets after the last stroke as a targets file
 *     ([caches] lines, [solve] mu) and the engine's levels in DIR, and tests/it_cycle.sh
 *     runs `luxpaint solve` on them and compares its look;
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
    return 4;
}

/* Cycle k's stroke: the caches within 0.9 m of a point walking around the floor and the
 * back wall get a target of 40 to 160 lux, importance 1. */
static void stroke(tgt_set *t, const lux_venue *v, int k)
{
    double a = 0.37 * k, px = 2.0 + 1.4 * cos(a), pz = 2.0 + 1.4 * sin(a);
    double py = (k % 3 == 0) ? 1.5 : 0.0, lux = 40.0 + 120.0 * (0.5 + 0.5 * sin(1.3 * k));
    static const double white[3] = {1, 1, 1};
    for (uint32_t c = 0; c < v->ncaches; c++) {
        const float *p = v->caches[c].p;
        double dx = p[0] - px, dy = p[1] - py, dz = p[2] - (k % 3 == 0 ? 0.0 : pz);
        if (dx * dx + dy * dy + dz * dz < 0.81)
            tgt_set_cache(t, c, lux, white, 1.0);
    }
}

static const char *commands_dir; /* --commands DIR */

/* The engine's targets as a targets file for `luxpaint solve`: one [caches] line per
 * painted cache (lux and importance read back exactly: %.17g), mu in [solve]. */
static int write_targets(const char *path, const lux_engine *e, double mu)
{
    FILE *f = fopen(path, "w");
    if (f == NULL)
        return -1;
    fprintf(f, "[solve]\nmu = %.17g\n\n[caches]\n", mu);
    for (uint32_t c = 0; c < e->targets.ncaches; c++)
        if (e->targets.painted[c])
            fprintf(f, "%u = %.17g, %.17g\n", c, e->targets.lux[c],
                    e->targets.importance[c]);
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
    engine_opts o = {.reserve = cycle_reserve};
    engine_opts oc = {0};
    CHECK_EQ_INT(engine_start(&e, lpv, &o, &d), LUX_OK);
    CHECK_EQ_INT(engine_start(&cold, lpv, &oc, &d), LUX_OK);
    /* start-up of what the cycles use: renderer, push engine, the rack link */
    size_t rb, pb;
    void *rmem = engine_block(&e, "renderer", &rb), *pmem = engine_block(&e, "push state", &pb);
    push_chan *ch = engine_block(&e, "channels", NULL);
    float *E = engine_block(&e, "light", NULL);
    for (uint32_t j = 0; j < NLUM; j++)
        ch[j] = (push_chan){j, 1, j, V.lum[j].curve, 10000};
    lux_arena pa;
    arena_init(&pa, pmem, pb, 0);
    push_engine pe;
    rnd_ctx *R = NULL;
    view_cam cam;
    const float eye[3] = {2.0f, 2.0f, 3.9f}, at[3] = {2.0f, 0.8f, 0.0f};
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
             view_setup(&cam, eye, at, 70.0f, V.up, FW, FH, &d) == LUX_OK;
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
        stroke(&e.targets, &e.venue, k);
        if (k == 0) {
            mu = 1e-4 * engine_mu_scale(&e, 0);
            CHECK(mu > 0);
        }
        engine_result r;
        lux_status s = engine_solve(&e, mu, 0, 0, k > 0, &r);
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
        CHECK(write_targets(tp, &e, mu) == 0 && write_levels(lp, &e) == 0);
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
