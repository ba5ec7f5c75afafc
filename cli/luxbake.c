/* luxbake: the host half. VENUE.ini + model -> caches, S0, T, S -> VENUE.lpv.
 * stdout carries `key value` result lines; warnings, progress and errors go to stderr. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "lb_venue.h" /* bake_venue: venue.ini -> bake */
#include "../core/hygiene.h"
#include "../config/parse.h"
#include "../core/lpv.h"
#include "../core/status.h"
#include "prog_fs.h"

static void usage(FILE *f)
{
    fprintf(f, "usage: luxbake VENUE.ini -o VENUE.lpv [--spacing M] [--rays N] "
               "[--bounces N|auto] [--threads N] [--seed N]\n"
               "       luxbake --version\n\n"
               "exit status: 0 ok, 1 usage, 2 bad input, 3 I/O failure, 4 out of budget\n");
}

static void warn(void *ctx, const char *msg)
{
    (void)ctx;
    fprintf(stderr, "luxbake: warning: %s\n", msg);
}

typedef struct progress_state {
    double start;
    int shown;
} progress_state;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* One line on stderr, rewritten in place, once the bake has run for a second. */
static void progress(void *ctx, const char *stage, uint64_t done, uint64_t total)
{
    progress_state *p = ctx;
    double t = now_s() - p->start;
    if (t < 1.0)
        return;
    if (total)
        fprintf(stderr, "\rluxbake: %-8s %3.0f %%  %6.1f s", stage,
                100.0 * (double)done / (double)total, t);
    else
        fprintf(stderr, "\rluxbake: %-8s %5llu  %6.1f s", stage, (unsigned long long)done, t);
    fflush(stderr);
    p->shown = 1;
}

static void report_error(const char *file, const lux_diag *d, lux_status s)
{
    if (d->line > 0)
        fprintf(stderr, "%s:%d: %s\n", file, d->line, d->msg[0] ? d->msg : lux_strerror(s));
    else if (d->section[0])
        fprintf(stderr, "%s: section %s: %s\n", file, d->section,
                d->msg[0] ? d->msg : lux_strerror(s));
    else
        fprintf(stderr, "%s: %s\n", file, d->msg[0] ? d->msg : lux_strerror(s));
}

/* The rule luxpaint's commands follow (cli/lp_util.h lp_bad_flag): exit 2, the flag named. */
static int bad_flag(const char *flag, const char *val)
{
    fprintf(stderr, "luxbake: %s: '%s' is not a value in its range (see luxbake --help)\n", flag,
            val ? val : "");
    return LUX_EXIT_INPUT;
}

/* The command line after --help and --version: VENUE.ini, -o and the bake's flags into
 * *bp. Returns -1 to go on, else the exit status (usage shown, or the bad flag named). */
static int parse_args(int argc, char **argv, const char **ini_out, const char **out_out,
                      bake_params *bp)
{
    const char *ini = NULL, *out = NULL;
    memset(bp, 0, sizeof *bp);
    bp->bounces = -2;
    bp->threads = 2;
    bp->seed = 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        long n;
        double x;
        if (a[0] != '-' && ini == NULL) {
            ini = a;
            continue;
        }
        if (v == NULL) {
            usage(stderr);
            return LUX_EXIT_USAGE;
        }
        i++;
        if (strcmp(a, "-o") == 0) {
            out = v;
        } else if (strcmp(a, "--spacing") == 0) {
            if (parse_double(v, &x) != LUX_OK || !(x > 0))
                return bad_flag(a, v);
            bp->spacing = x;
        } else if (strcmp(a, "--rays") == 0) {
            if (parse_long(v, 1, 1000000, &n) != LUX_OK)
                return bad_flag(a, v);
            bp->rays = (int)n;
        } else if (strcmp(a, "--bounces") == 0) {
            if (strcmp(v, "auto") == 0)
                bp->bounces = -1;
            else if (parse_long(v, 0, LUX_BOUNCES_MAX, &n) == LUX_OK)
                bp->bounces = (int)n;
            else
                return bad_flag(a, v);
        } else if (strcmp(a, "--threads") == 0) {
            if (parse_long(v, 1, 256, &n) != LUX_OK)
                return bad_flag(a, v);
            bp->threads = (int)n;
        } else if (strcmp(a, "--seed") == 0) {
            if (parse_long(v, 0, 4294967295L, &n) != LUX_OK)
                return bad_flag(a, v);
            bp->seed = (uint32_t)n;
        } else {
            fprintf(stderr, "luxbake: unknown option '%s'\n", a);
            usage(stderr);
            return LUX_EXIT_USAGE;
        }
    }
    if (ini == NULL || out == NULL) {
        usage(stderr);
        return LUX_EXIT_USAGE;
    }
    *ini_out = ini;
    *out_out = out;
    return -1;
}

/* The result lines on stdout (`key value`): counts, the form of S, timings, grids and
 * import hygiene. err: the .lpv's quantisation error of S. */
static void print_results(const bake_result *r, double err)
{
    const xfer_stats *st = &r->st;
    printf("caches %u\n", r->v.ncaches);
    printf("luminaires %u\n", r->v.nlum);
    uint32_t ncand = 0, nemit = 0; /* generated: candidate sets, emissive materials */
    for (uint32_t j = 0; j < r->v.nlum; j++) {
        ncand += r->v.lum[j].candidate_set >= 0;
        nemit += r->v.lum[j].candidate_set < 0 && strncmp(r->v.lum[j].name, "emit.", 5) == 0;
    }
    printf("candidates %u\nemitters %u\n", ncand, nemit);
    printf("triangles %u\n", r->v.ntris);
    printf("channels %u\n", r->v.nchannels);
    printf("bounces %u\n", r->v.bake.bounces);
    printf("last_bounce_energy %.3g\n", (double)r->v.bake.last_bounce_energy);
    printf("rays %u\n", r->v.bake.rays);
    printf("spacing %g\n", (double)r->v.bake.spacing);
    printf("occlusion_rays %llu\n", (unsigned long long)st->occlusion_rays);
    printf("gather_rays %llu\n", (unsigned long long)st->gather_rays);
    printf("gather_lost %llu\n", (unsigned long long)st->lost_hits);
    printf("t_entries %llu\n", (unsigned long long)st->t_nnz);
    printf("s_error %.3g\n", err);
    /* the form of S (issue 17): dense, or sparse direct + low-rank bounced */
    if (r->v.s_form == LUX_S_LOWRANK) {
        printf("s_form lowrank\ns_rank %u\ns_rank_error %.3g\n", r->v.s_rank,
               (double)r->v.s_rank_error);
        printf("s_rank_checked %u\ns_rank_error_measured %.3g\ns_range_error %.3g\n",
               r->lr.r.checked, (double)r->lr.r.measured, (double)r->lr.r.range_err);
        printf("sd_entries %u\n", r->v.sd_ptr[r->v.nlum]);
        printf("time_range_ms %.0f\n", 1000.0 * r->lr.r.range_s);
        printf("cpu_range_ms %.0f\ncpu_series_ms %.0f\n", 1000.0 * r->lr.r.range_cpu,
               1000.0 * r->lr.r.series_cpu);
    } else {
        printf("s_form dense\n");
    }
    printf("time_ms %.0f\n", 1000.0 * r->seconds);
    printf("time_place_ms %.0f\n", 1000.0 * r->place_s);
    printf("time_direct_ms %.0f\n", 1000.0 * st->direct_s);
    printf("time_gather_ms %.0f\n", 1000.0 * st->gather_s);
    printf("time_bounces_ms %.0f\n", 1000.0 * st->bounce_s);
    /* CPU seconds of all threads per phase: what compares on a shared machine */
    printf("cpu_ms %.0f\ncpu_place_ms %.0f\ncpu_direct_ms %.0f\ncpu_gather_ms %.0f\n"
           "cpu_bounces_ms %.0f\n", 1000.0 * r->cpu, 1000.0 * r->place_cpu,
           1000.0 * st->direct_cpu, 1000.0 * st->gather_cpu, 1000.0 * st->bounce_cpu);
    /* issue 15's decisions: sides from the geometry, covered and enclosed points, coverage,
       duplicates, parts */
    printf("time_venue_ms %.0f\n", 1000.0 * (r->cs.decide_s + r->mesh.hygiene_s + r->mesh.parts_s));
    /* the caches' reach along their surfaces (LUX_REACH_DIRS probes a cache) */
    printf("time_reach_ms %.0f\n", 1000.0 * r->cs.reach_s);
    printf("reasons %s\n", r->v.bake.reasons);
    if (r->v.ngrids > 0) { /* calculation grids (bake/grids.h) */
        printf("grids %u\ngrid_points %u\n", r->v.ngrids, r->v.ngpoints);
        printf("grid_occlusion_rays %llu\ngrid_gather_rays %llu\ngrid_lost %llu\n",
               (unsigned long long)r->gst.occlusion_rays, (unsigned long long)r->gst.gather_rays,
               (unsigned long long)r->gst.lost_hits);
        printf("time_grids_ms %.0f\n", 1000.0 * r->gst.seconds);
    }
    /* import hygiene: what the model carried and what the geometry decided */
    static char hy[16384];
    lux_hygiene_text(&r->v, 0, hy, sizeof hy);
    fputs(hy, stdout);
}

static int run_main(int argc, char **argv)
{
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        usage(stdout);
        return LUX_EXIT_OK;
    }
    if (argc >= 2 && strcmp(argv[1], "--version") == 0) {
        printf("luxbake %s\n", LUX_VERSION);
        return LUX_EXIT_OK;
    }
    const char *ini = NULL, *out = NULL;
    bake_params bp;
    int rc = parse_args(argc, argv, &ini, &out, &bp);
    if (rc >= 0)
        return rc;
    bake_log log = {warn, NULL};
    progress_state ps = {now_s(), 0};
    bp.log = &log;
    bp.progress = progress;
    bp.progress_ctx = &ps;

    bake_result r;
    lux_diag d;
    memset(&d, 0, sizeof d);
    lux_status s = bake_venue(ini, &bp, &r, &d);
    if (ps.shown)
        fputc('\n', stderr);
    if (s != LUX_OK) {
        report_error(r.errfile, &d, s);
        bake_result_free(&r);
        return lux_exit_code(s);
    }
    lpv_write_opts wo = {0.0, 16, 9};
    double err = 0;
    memset(&d, 0, sizeof d);
    s = lpv_write(out, &r.v, &wo, &err, &d);
    if (s != LUX_OK) {
        report_error(out, &d, s);
        bake_result_free(&r);
        return lux_exit_code(s);
    }
    print_results(&r, err);
    bake_result_free(&r);
    return LUX_EXIT_OK;
}

int main(int argc, char **argv) { return prog_fs_main("luxbake", argc, argv, run_main); }
