/* Per-pixel direct light speed (issue 16): lit frames per second at a size with the direct
 * light of every lit luminaire evaluated per pixel with shadow maps (render/direct.h),
 * against the cache-only lit view, and the shadow maps' set-up time and memory, for each
 * view of each .lpv named. Levels: LOOK.ini given with --look (matched to the venue by its
 * luminaire names; unknown names are skipped), else every luminaire at full.
 * Usage: bench_direct [--size WxH] [--frames N] [--look LOOK.ini] [--maps MiB] VENUE.lpv ...
 * Prints Markdown table rows (the .sh script adds the headers). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "../config/look.h"
#include "../core/arena.h"
#include "../core/lpv.h"
#include "../core/view.h"
#include "../render/direct.h"
#include "../render/relight.h"
#include "../render/rnd.h"
#include "clock.h"



static double last_cpu;
static int relight_only;         /* --relight: the relit fade table instead */
static size_t relight_pool = (size_t)48 << 20; /* CPU seconds (all threads) per frame of the last fps() */

static double fps(rnd_ctx *R, const view_cam *cam, const rnd_frame *f, int frames)
{
    lux_diag d = {0};
    if (rnd_render(R, cam, f, &d) != LUX_OK) {
        fprintf(stderr, "bench_direct: %s\n", d.msg);
        return 0;
    }
    double t0 = now(), c0 = cpu_seconds();
    for (int i = 0; i < frames; i++)
        rnd_render(R, cam, f, NULL);
    last_cpu = (cpu_seconds() - c0) / frames;
    return frames / (now() - t0);
}

/* E = (S - S_direct) x (bounced) or S x (all), per row. */
static void light(const lux_venue *v, const double *lv, int bounced, float *E)
{
    size_t m = (size_t)v->nchannels * v->ncaches;
    for (size_t i = 0; i < m; i++) {
        double e = 0;
        for (uint32_t j = 0; j < v->nlum; j++) {
            size_t k = (size_t)j * m + i;
            e += lv[j] * (v->S[k] - (bounced && v->S_direct ? v->S_direct[k] : 0.0f));
        }
        E[i] = (float)(e > 0 ? e : 0);
    }
}

/* The bounced part per cache, column by column as a caller does each frame (lp_rt's
 * looks_light_bounced): E = max(0, (S - S_direct) x). */
static void light_cols(const lux_venue *v, const double *lv, float *E)
{
    size_t m = (size_t)v->nchannels * v->ncaches;
    memset(E, 0, m * sizeof *E);
    for (uint32_t j = 0; j < v->nlum; j++) {
        if (lv[j] == 0)
            continue;
        const float *s = v->S + (size_t)j * m, *sd = v->S_direct + (size_t)j * m;
        float l = (float)lv[j];
        for (size_t i = 0; i < m; i++)
            E[i] += l * (s[i] - sd[i]);
    }
    for (size_t i = 0; i < m; i++)
        E[i] = E[i] > 0 ? E[i] : 0.0f;
}

/* Relit fade on one view: frame k has levels look x (0.55 + 0.45 cos(k/4)), the bounced
 * part recomputed per cache each frame; the first frame builds the cache. Prints the
 * build's wall time and the cache's bytes, then fps of the frames after it: wall clock,
 * and 1 / (CPU seconds per frame) (relit frames run on one thread, no GL). */
static void relit(rnd_ctx *R, rlt_ctx *L, const lux_venue *v, const view_cam *cam,
                  const double *look, double *lv, float *Eb, int frames, const char *vname,
                  size_t fixed)
{
    lux_diag d = {0};
    rlt_invalidate(L);
    rnd_frame f = {.mode = RND_LIT, .E = Eb, .direct_levels = lv};
    memcpy(lv, look, v->nlum * sizeof *lv);
    light_cols(v, lv, Eb);
    double t0 = now();
    if (rnd_render(R, cam, &f, &d) != LUX_OK) {
        fprintf(stderr, "bench_direct: %s\n", d.msg);
        return;
    }
    double build = now() - t0;
    const char *why = rlt_fallback(L);
    int n = 4 * frames;
    double comp = 0, ph[3] = {0, 0, 0}, c0 = cpu_seconds();
    t0 = now();
    for (int k = 1; k <= n; k++) {
        double s = 0.55 + 0.45 * cos(k / 4.0);
        for (uint32_t j = 0; j < v->nlum; j++)
            lv[j] = look[j] * s;
        light_cols(v, lv, Eb);
        double q0 = cpu_seconds();
        rnd_render(R, cam, &f, NULL);
        comp += 1e3 * (cpu_seconds() - q0);
        ph[0] += L->ms_sum, ph[1] += L->ms_logavg, ph[2] += L->ms_map;
    }
    double fw = n / (now() - t0), fc = n / (cpu_seconds() - c0);
    uint32_t lit = 0;
    for (uint32_t j = 0; j < v->nlum; j++)
        lit += look[j] > 0;
    printf("| %s | %s | %u of %u | %s | %.0f | %.1f + %.1f | %u | %.1f | %.1f + %.1f | %.2f (%.1f) |\n",
           v->name, vname, lit, v->nlum, why ? "no: full path" : "yes", 1e3 * build,
           (double)fixed / 1048576.0, (double)L->view_bytes / 1048576.0, L->nblk, comp / n,
           (ph[0] + ph[1]) / n, ph[2] / n, fw, fc);
    if (why)
        fprintf(stderr, "%s\n", why);
}

static void bench_venue(const char *path, uint32_t w, uint32_t h, int frames, const char *look,
                        size_t maps)
{
    lpv_info info;
    lux_diag d = {0};
    if (lpv_probe(path, &info, &d) != LUX_OK) {
        fprintf(stderr, "%s: %s\n", path, d.msg);
        return;
    }
    void *blk = malloc(info.load_bytes);
    lux_arena a;
    arena_init(&a, blk, info.load_bytes, 0);
    lux_venue v;
    if (blk == NULL || lpv_load(path, &a, &v, &d) != LUX_OK || v.S_direct == NULL) {
        fprintf(stderr, "%s: %s\n", path, blk ? d.msg : "out of memory");
        free(blk);
        return;
    }
    double *lv = malloc((v.nlum + 1) * sizeof *lv);
    float *Eb = malloc(((size_t)v.nchannels * v.ncaches + 1) * sizeof *Eb);
    float *Ea = malloc(((size_t)v.nchannels * v.ncaches + 1) * sizeof *Ea);
    size_t rb = rnd_workspace_bytes(w, h, v.ncaches), db = rdir_fixed_bytes(v.nlum, w, h) + maps;
    void *rm = malloc(rb), *dm = malloc(db);
    for (uint32_t j = 0; j < v.nlum; j++)
        lv[j] = 1.0;
    if (look != NULL && look_read(look, &v, lv, &d) != LUX_OK)
        fprintf(stderr, "%s: %s (every luminaire at full)\n", look, d.msg);
    uint32_t lit = 0;
    for (uint32_t j = 0; j < v.nlum; j++)
        lit += lv[j] > 0;
    light(&v, lv, 1, Eb);
    light(&v, lv, 0, Ea);
    rnd_ctx *R = NULL;
    rdir_ctx D;
    rlt_ctx L;
    size_t lb = rlt_fixed_bytes(w, h, v.nlum) + relight_pool;
    void *lm = malloc(lb);
    double *look0 = malloc((v.nlum + 1) * sizeof *look0);
    memcpy(look0, lv, v.nlum * sizeof *lv);
    if (rnd_open(&R, w, h, v.ncaches, rm, rb, &d) != LUX_OK || rnd_set_venue(R, &v, &d) != LUX_OK ||
        rdir_open(&D, R, lv, dm, db, &d) != LUX_OK) {
        fprintf(stderr, "%s: %s\n", path, d.msg);
    } else {
        for (uint32_t k = 0; k < v.nviews; k++) {
            view_cam cam;
            if (view_of(&cam, &v, &v.views[k], w, h, &d) != LUX_OK)
                continue;
            rnd_frame fd = {.mode = RND_LIT, .E = Eb, .direct_levels = lv};
            rnd_frame fc = {.mode = RND_LIT, .E = Ea};
            if (relight_only) {
                if (lm != NULL && rlt_open(&L, R, &D, lm, lb, &d) == LUX_OK) {
                    relit(R, &L, &v, &cam, look0, lv, Eb, frames, v.views[k].name,
                          rlt_fixed_bytes(w, h, v.nlum));
                    rlt_close(&L);
                }
                memcpy(lv, look0, v.nlum * sizeof *lv);
                light(&v, lv, 1, Eb);
                continue;
            }
            double f1 = fps(R, &cam, &fd, frames), c1 = last_cpu;
            double kept = D.pairs_total ? (double)D.pairs_kept / (double)D.pairs_total : 1.0;
            double f0 = fps(R, &cam, &fc, frames), c0 = last_cpu;
            if (relight_only == 0)
                printf("| %s | %s | %u of %u | %u x %u px | %.1f | %.0f | %.2f (%.1f) | %.2f (%.1f) "
                       "| %.0f %% |\n",
                       v.name, v.views[k].name, lit, v.nlum, D.nlayers, D.res,
                       (double)D.maps_bytes / 1048576.0, D.setup_ms, f1, 2.0 / c1, f0, 2.0 / c0,
                       100.0 * kept);
            else if (lm != NULL && rlt_open(&L, R, &D, lm, lb, &d) == LUX_OK) {
                relit(R, &L, &v, &cam, look0, lv, Eb, frames, v.views[k].name,
                          rlt_fixed_bytes(w, h, v.nlum));
                rlt_close(&L);
            }
        }
        rdir_close(&D);
        rnd_close(R);
    }
    free(rm);
    free(dm);
    free(lm);
    free(look0);
    free(lv);
    free(Eb);
    free(Ea);
    free(blk);
}

int main(int argc, char **argv)
{
    uint32_t w = 1280, h = 720;
    int frames = 5;
    const char *look = NULL;
    size_t maps = (size_t)64 << 20;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--size") == 0 && i + 1 < argc) {
            if (view_parse_size(argv[++i], &w, &h, NULL) != LUX_OK)
                return 1;
        } else if (strcmp(argv[i], "--frames") == 0 && i + 1 < argc) {
            frames = atoi(argv[++i]);
        } else if (strcmp(argv[i], "--look") == 0 && i + 1 < argc) {
            look = argv[++i];
        } else if (strcmp(argv[i], "--relight") == 0 && i + 1 < argc) {
            relight_only = 1;
            relight_pool = (size_t)atoi(argv[++i]) << 20;
        } else if (strcmp(argv[i], "--maps") == 0 && i + 1 < argc) {
            maps = (size_t)atoi(argv[++i]) << 20;
        } else {
            bench_venue(argv[i], w, h, frames > 0 ? frames : 1, look, maps);
        }
    }
    return 0;
}
