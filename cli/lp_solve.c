/* luxpaint solve: from TARGETS.ini to a LOOK.ini whose levels the dimmers can give, with
 * a report of how good the answer is. All memory is taken at start-up (core/engine). */
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "../config/look.h"
#include "../config/parse.h"
#include "../config/targets.h"
#include "../core/engine.h"
#include "lp_solve_fix.h"
#include "lp_solve_grid.h"
#include "lp_solve_paint.h"
#include "lp_util.h"

#define SWEEP_POINTS 21 /* two per decade over ten decades */

static void usage(FILE *f)
{
    fprintf(f,
            "usage: luxpaint solve VENUE.lpv --targets TARGETS.ini -o LOOK.ini [--mu X]\n"
            "         [--mu-sweep] [--memory SIZE] [--state FILE|none] [--look LOOK.ini]\n"
            "  --mu X        Tikhonov weight (absolute; default: [solve] mu, else 0)\n"
            "  --mu-sweep    print the mu trade-off table and mark the knee; without --mu,\n"
            "                solve at the knee\n"
            "  --memory SIZE arena budget (64M = 64 MiB), overriding the venue's\n"
            "  --state FILE  importance history (default TARGETS.ini.state; none: off)\n"
            "  --look FILE   the current light: the starting point, and what caches no\n"
            "                target names aim at (default: darkness)\n"
            "prints key value lines; residuals and E_SNR are of the quantised look written.\n"
            "grid targets (min =, max =, uniformity =) are hard constraints: exit 4 when they\n"
            "cannot all hold, with the look that misses them least written and\n"
            "constraint_missed lines saying where and by how many lux.\n");
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

static void print_quality(const lux_engine *e, const engine_result *r, double ms)
{
    const tgt_quality *q = &r->q;
    printf("luminaires_used %u\n", r->used);
    printf("iterations %d\n", r->nn.iterations);
    printf("time_ms %.3f\n", ms);
    printf("objective %.9g\n", r->nn.objective);
    printf("residual_weighted %.9g\n", q->residual_weighted);
    printf("residual_unweighted %.9g\n", q->residual_unweighted);
    if (q->snr_rows > 0)
        printf("e_snr %.6g\n", q->e_snr);
    else
        printf("e_snr n/a\n");
    uint32_t nc = e->venue.ncaches;
    uint32_t c = q->worst_row % nc, ch = q->worst_row / nc;
    const lux_cache *ca = &e->venue.caches[c];
    printf("worst_miss_lux %.6g\n", q->worst_miss);
    printf("worst_miss_cache %u\n", c);
    const lux_surface *su = &e->venue.surfaces[ca->surface];
    printf("worst_miss_surface %s\n", su->material);
    if (su->group[0] != '\0')
        printf("worst_miss_group %s\n", su->group);
    printf("worst_miss_position %.4g,%.4g,%.4g\n", (double)ca->p[0], (double)ca->p[1],
           (double)ca->p[2]);
    if (e->venue.nchannels == 3)
        printf("worst_miss_channel %c\n", "rgb"[ch]);
    printf("quantisation_extra_error %.6g\n", r->quant_extra);
    printf("quantisation_max_lux %.6g\n", r->quant_max_lux);
    printf("solution_norm %.9g\n", r->solution_norm);
    if (r->constrained)
        printf("kkt_max n/a\n"); /* the constrained solve: tests/test_lsi.c checks its KKT */
    else
        printf("kkt_max %.3g\n", r->nn.kkt_max);
    printf("mu %.9g\n", r->mu);
}

typedef struct solve_run { /* one solve: the flags, and where its choices came from */
    const char *venue, *targets, *out, *state, *look;
    double mu;
    int has_mu, use_history, use_base, stroke;
    const char *mu_from, *history_from;
} solve_run;

/* The importance history from --state (reset when the file does not exist), updated with
   the targets just read; 0 or the exit status. */
static int solve_history(solve_run *q, lux_engine *e, lux_diag *d)
{
    lux_status s = tgt_history_read(q->state, e->venue.name, &e->history, d);
    if (s == LUX_ENOENT) {
        tgt_history_reset(&e->history, e->targets.v);
    } else if (s != LUX_OK) {
        lp_report_diag(q->state, d, s);
        fprintf(stderr, "luxpaint solve: remove it or pass --state none\n");
        return lux_exit_code(s);
    }
    q->stroke = tgt_history_update(&e->history, &e->targets, TGT_DELTA_DEFAULT);
    return 0;
}

/* --mu-sweep: residual and norm over SWEEP_POINTS values of mu, and the knee, which is
   the solve's mu unless one was given; 0 or the exit status. */
static int solve_sweep(solve_run *q, lux_engine *e)
{
    engine_sweep_row rows[SWEEP_POINTS];
    double scale = engine_mu_scale(e, q->use_history);
    int knee = -1;
    if (!(scale > 0)) {
        fprintf(stderr, "luxpaint solve: the targets weigh no light at all; no sweep\n");
        return 0;
    }
    lux_status s = engine_mu_sweep(e, scale * 1e-9, scale * 10, SWEEP_POINTS, q->use_history,
                                   q->use_base, rows, &knee);
    if (s != LUX_OK && s != LUX_ENOCONV) {
        fprintf(stderr, "luxpaint solve: sweep failed: %s\n", lux_strerror(s));
        return lux_exit_code(s);
    }
    printf("# mu residual_weighted solution_norm\n");
    for (int i = 0; i < SWEEP_POINTS; i++)
        printf("sweep %.6g %.9g %.9g%s\n", rows[i].mu, rows[i].residual_weighted,
               rows[i].solution_norm, i == knee ? " knee" : "");
    if (knee >= 0)
        printf("knee_mu %.6g\n", rows[knee].mu);
    else
        printf("knee_mu n/a\n");
    if (!q->has_mu && knee >= 0) {
        q->mu = rows[knee].mu;
        q->mu_from = "knee of the sweep";
    }
    return 0;
}

/* After a solve that filled levels (status s): write the look, print the figures, keep
   the history, and say what a partial result means; 0 or the exit status. */
static int solve_finish(const solve_run *q, lux_engine *e, engine_result *r, double ms,
                        const cfg_targets_result *tr, lux_status s, lux_diag *d)
{
    lux_status sw = look_write(q->out, &e->venue, e->xq, d);
    if (sw != LUX_OK) {
        lp_report_diag(q->out, d, sw);
        return lux_exit_code(sw);
    }
    print_quality(e, r, ms);
    lp_solve_grid_print(e, r);
    printf("mu_source %s\n", q->mu_from);
    printf("targeted_caches %u\n", e->targets.npainted);
    printf("importance_history %s\n", q->history_from);
    if (q->use_history)
        printf("strokes %u\n", e->history.strokes);
    if (tr->solve.has_max_fixtures)
        printf("# max_fixtures %ld is read but not applied yet (fixture caps: a later issue)\n",
               tr->solve.max_fixtures);
    if (q->use_history && q->stroke) {
        lux_status sh = tgt_history_write(q->state, e->venue.name, &e->history, d);
        if (sh != LUX_OK) {
            lp_report_diag(q->state, d, sh);
            fprintf(stderr, "luxpaint solve: %s is written; the importance history is not "
                            "(pass --state FILE or --state none)\n", q->out);
            return lux_exit_code(sh);
        }
    }
    int rc = LUX_EXIT_OK;
    if (s == LUX_EINFEAS) {
        fprintf(stderr, "luxpaint solve: the grid constraints cannot all hold; %s is the look "
                        "that misses them by the least (constraint_missed lines say where)\n",
                q->out);
        rc = LUX_EXIT_BUDGET;
    }
    if (s == LUX_ENOCONV) {
        fprintf(stderr, "luxpaint solve: the solver hit its iteration cap; the best levels "
                        "found are written to %s\n", q->out);
        rc = LUX_EXIT_BUDGET;
    }
    return rc;
}

/* solve's named blocks: the painter when the targets file paints (u: its scan, else
 * NULL), and fixture selection's ([solve] max_fixtures / fixture_cost). */
static int solve_reserve(const lpv_info *info, engine_resv *r, void *u)
{
    int k = 0;
    if (u != NULL)
        r[k++] = lp_solve_paint_resv(info, u);
    r[k++] = lp_solve_fix_resv(info);
    return k;
}

int lp_cmd_solve(int argc, char **argv)
{
    solve_run q;
    memset(&q, 0, sizeof q);
    const char *mu_s = NULL, *memory = NULL;
    int sweep = 0;
    engine_opts opt = {0};
    const lp_opt opts[] = {{"--targets", .value = &q.targets}, {"-o", .value = &q.out},
                           {"--state", .value = &q.state},     {"--look", .value = &q.look},
                           {"--mu", .value = &mu_s},           {"--memory", .value = &memory},
                           {"--mu-sweep", .flag = &sweep}};
    int rc = lp_args("solve", argc, argv, opts, sizeof opts / sizeof opts[0], &q.venue, 1, usage);
    if (rc >= 0)
        return rc;
    if (q.venue == NULL || q.targets == NULL || q.out == NULL)
        return lp_usage_error(usage);
    q.has_mu = mu_s != NULL;
    if (q.has_mu && (parse_double(mu_s, &q.mu) != LUX_OK || q.mu < 0))
        return lp_bad_flag("solve", "--mu", mu_s, "a finite number >= 0");
    if (memory != NULL && (parse_bytes(memory, &opt.budget) != LUX_OK || opt.budget == 0))
        return lp_bad_flag("solve", "--memory", memory, "a size like 64M");
    char state_buf[4096];
    if (q.state == NULL) {
        snprintf(state_buf, sizeof state_buf, "%s.state", q.targets);
        q.state = state_buf;
    }
    q.use_history = strcmp(q.state, "none") != 0;

    /* painting needs its buffers reserved with everything else, before loading */
    lp_paint_scan scan;
    int want_paint = lp_solve_can_paint() && lp_solve_targets_paint(q.targets, &scan) > 0;
    opt.reserve = solve_reserve;
    opt.reserve_u = want_paint ? &scan : NULL;
    opt.painter = want_paint;
    solve_paint *painter = NULL;
    paint_list *plist = NULL; /* the painter's: [paint] sections as parsed */

    lux_engine e;
    if ((rc = lp_start(&e, q.venue, &opt)) != 0)
        return rc;
    lux_diag d;
    memset(&d, 0, sizeof d);
    lux_status s;
    rc = LUX_EXIT_OK;
    if (q.look != NULL) {
        if ((s = look_read(q.look, &e.venue, e.x0, &d)) != LUX_OK) {
            lp_report_diag(q.look, &d, s);
            rc = lux_exit_code(s);
            goto done;
        }
        engine_light(&e, e.x0, e.base);
        q.use_base = 1;
    }
    if (want_paint &&
        (rc = lp_solve_paint_open(&painter, &e, &scan, q.use_base, q.targets, &plist)) != 0)
        goto done;
    cfg_targets_result tr;
    if ((s = cfg_targets_read_paint(q.targets, &e.venue, &e.targets, &tr, e.text, e.text_cap,
                                    plist, &d)) != LUX_OK) {
        lp_report_diag(q.targets, &d, s);
        rc = lux_exit_code(s);
        goto done;
    }
    if ((rc = lp_solve_paint_run(painter, &e, q.targets)) != 0) /* relight the strokes */
        goto done;
    /* painted strokes carry their own importance history (once per stroke, in file order);
     * the state file serves files of [target] and [caches] targets */
    q.history_from = !q.use_history ? "off" : tr.npaint > 0 ? "painter" : "state";
    if (tr.npaint > 0)
        q.use_history = 0;
    if (q.use_history && (rc = solve_history(&q, &e, &d)) != 0)
        goto done;
    if (!q.has_mu && tr.solve.has_mu) {
        q.mu = tr.solve.mu;
    }
    q.mu_from = q.has_mu ? "command line" : tr.solve.has_mu ? "targets file" : "default";
    if (sweep && (rc = solve_sweep(&q, &e)) != 0)
        goto done;
    engine_result r;
    double t1 = now_ms();
    s = engine_solve(&e, q.mu, q.use_history, q.use_base, q.use_base, &r);
    if (engine_filled(s)) { /* fixture cap and cost */
        lux_status sf = lp_solve_fix_apply(&e, q.mu, q.use_history, q.use_base,
                                           tr.solve.has_max_fixtures ? tr.solve.max_fixtures : 0,
                                           tr.solve.has_fixture_cost ? tr.solve.fixture_cost : 0,
                                           &r);
        s = sf != LUX_OK ? sf : s;
    }
    double ms = now_ms() - t1;
    if (!engine_filled(s)) {
        if (s == LUX_EINVAL && e.targets.ngrid > 0 && !e.has_grid)
            fprintf(stderr, "luxpaint solve: %s: grid targets, but %s carries no grid rows "
                            "(bake it with [grid] sections)\n", q.targets, q.venue);
        fprintf(stderr, "luxpaint solve: solver failed: %s\n", lux_strerror(s));
        rc = lux_exit_code(s);
        goto done;
    }
    rc = solve_finish(&q, &e, &r, ms, &tr, s, &d);
done:
    lp_solve_paint_close(painter);
    engine_stop(&e);
    return rc;
}
