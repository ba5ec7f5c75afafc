/* The solve on a venue of either form of S (issue 17), as serve does it: engine_start, a
 * painted region, a cold solve, then one stroke and a warm re-solve from the last levels.
 * Usage: bench_lowrank VENUE.lpv. Prints key value lines: form, arena and S bytes, cold and
 * warm solve times, iterations, the luminaires used and the mean illuminance the solved
 * look gives on the painted region (to compare the forms). */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "../core/engine.h"
#include "../core/sop.h"
#include "clock.h"

/* Paint caches whose normal points up (floors), every `step`th from the first `from`, at
 * lux, importance 1; returns how many. */
static uint32_t paint_up(lux_engine *e, uint32_t from, uint32_t count, uint32_t step,
                         double lux)
{
    tgt_set *t = &e->targets;
    const lux_venue *v = &e->venue;
    const uint32_t up = v->up;
    uint32_t seen = 0, done = 0;
    for (uint32_t c = 0; c < t->ncaches && done < count; c++) {
        if (!(v->caches[c].n[up] > 0.9f))
            continue;
        if (seen++ < from || (seen - from - 1) % step != 0)
            continue;
        t->npainted += !t->painted[c];
        t->painted[c] = 1;
        t->importance[c] = 1.0;
        for (uint32_t ch = 0; ch < t->nchannels; ch++)
            t->lux[(size_t)ch * t->ncaches + c] = lux;
        done++;
    }
    return done;
}

static double cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return 1e3 * (double)ts.tv_sec + 1e-6 * (double)ts.tv_nsec;
}

static double mean_painted(const lux_engine *e)
{
    const tgt_set *t = &e->targets;
    double s = 0;
    uint32_t n = 0;
    for (uint32_t c = 0; c < t->ncaches; c++)
        if (t->painted[c]) {
            s += e->light[c]; /* channel 0 (the only one of a grey venue) */
            n++;
        }
    return n ? s / n : 0;
}

int main(int argc, char **argv)
{
    int hook = argc == 3 && strcmp(argv[2], "gram-cols") == 0;
    if (argc != 2 && !hook) {
        fprintf(stderr, "usage: bench_lowrank VENUE.lpv [gram-cols]\n");
        return 2;
    }
    lux_engine e;
    lux_diag d;
    memset(&d, 0, sizeof d);
    double t0 = (1e3 * now());
    lux_status s = engine_start(&e, argv[1], NULL, &d);
    if (s != LUX_OK) {
        fprintf(stderr, "%s: %s: %s\n", argv[1], d.section, d.msg);
        return 1;
    }
    double t_start = (1e3 * now()) - t0;
    nnls_gram_from_factors(e.ws, hook); /* gram-cols: entering columns' Gram from S's factors */
    const lux_venue *v = &e.venue;
    printf("form %s\nrank %u\nrank_error %.3g\n", v->s_form == LUX_S_LOWRANK ? "lowrank" : "dense",
           v->s_rank, (double)v->s_rank_error);
    printf("caches %u\nchannels %u\nluminaires %u\n", v->ncaches, v->nchannels, v->nlum);
    printf("s_bytes %zu\narena_bytes %llu\nbudget_bytes %llu\nstart_ms %.1f\n", sop_bytes(v),
           (unsigned long long)e.need.total, (unsigned long long)e.budget, t_start);
    uint32_t np = paint_up(&e, 0, 4000, 3, 300.0);
    double mu = 1e-6 * engine_mu_scale(&e, 0);
    engine_result r;
    t0 = (1e3 * now());
    double c0 = cpu_ms();
    s = engine_solve(&e, mu, 0, 0, 0, &r);
    double cold = (1e3 * now()) - t0, cold_cpu = cpu_ms() - c0;
    printf("painted %u\ncold_status %d\ncold_ms %.1f\ncold_iterations %d\ncold_used %u\n"
           "cold_mean_lux %.6g\n", np, (int)s, cold, r.nn.iterations, r.used, mean_painted(&e));
    printf("cold_free %d\ncold_refactorizations %d\ncold_cpu_ms %.1f\n", r.nn.nfree,
           r.nn.refactorizations, cold_cpu);
    /* one stroke: a small patch of the painted floor asks for more */
    memcpy(e.x0, e.x, (size_t)e.n * sizeof(double));
    uint32_t ns = paint_up(&e, 3 * np / 2, 40, 1, 450.0);
    t0 = (1e3 * now());
    c0 = cpu_ms();
    s = engine_solve(&e, mu, 0, 0, 1, &r);
    double warm = (1e3 * now()) - t0, warm_cpu = cpu_ms() - c0;
    printf("stroke %u\nwarm_status %d\nwarm_ms %.1f\nwarm_iterations %d\nwarm_used %u\n"
           "warm_mean_lux %.6g\nwarm_cpu_ms %.1f\nwarm_fast %d\nwarm_kkt %.3g\n", ns, (int)s,
           warm, r.nn.iterations, r.used, mean_painted(&e), warm_cpu, r.nn.fast, r.nn.kkt_max);
    /* a gentler stroke: the importance of those 40 caches a little up (the same lit set
     * as a rule: nnls_reweight's fast path, warm_fast 1 above says whether it served) */
    memcpy(e.x0, e.x, (size_t)e.n * sizeof(double));
    uint32_t nn = paint_up(&e, 3 * np / 2, 40, 1, 450.0);
    for (uint32_t c = 0, seen = 0, done = 0; c < e.targets.ncaches && done < nn; c++)
        if (e.venue.caches[c].n[e.venue.up] > 0.9f && seen++ >= 3 * np / 2)
            e.targets.importance[c] = 1.001, done++;
    t0 = (1e3 * now());
    c0 = cpu_ms();
    s = engine_solve(&e, mu, 0, 0, 1, &r);
    double nudge = (1e3 * now()) - t0, nudge_cpu = cpu_ms() - c0;
    printf("nudge_status %d\nnudge_ms %.1f\nnudge_cpu_ms %.1f\nnudge_fast %d\nnudge_kkt %.3g\n"
           "nudge_iterations %d\n", (int)s, nudge, nudge_cpu, r.nn.fast, r.nn.kkt_max,
           r.nn.iterations);
    engine_stop(&e);
    return 0;
}
