/* Bake speed and what accuracy costs. Usage: bench_bake OFFICE.ini OUTDIR
 * Prints Markdown: the office bake (time per stage, rays/s beside Embree's raw ray rates
 * on the same scene), then error against a high-quality bake while one parameter at a time
 * (rays per cache, spacing, bounces, S compression) varies, then the same against the
 * closed form of a grey cube. Errors are area-weighted relative L1, at the reference's
 * cache points with both bakes interpolated there, of the luminance
 * Y = 0.2126 R + 0.7152 G + 0.0722 B of E: "all" with every luminaire at full, "per lum"
 * the mean over luminaires of each one's own error. */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../cli/lb_venue.h" /* bake_venue: venue.ini -> bake */
#include "../bake/rng.h"
#include "../bake/rt.h"
#include "../core/arena.h"
#include "../hal/fs.h"
#include "../core/interp.h"
#include "../core/lpv.h"

/* the spacing sweep's reference: finer caches, same rays and bounce rule */
#define FINE_SPACING 0.11

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int run(const char *ini, double spacing, int rays, int bounces, bake_result *r)
{
    bake_params bp;
    memset(&bp, 0, sizeof bp);
    bp.spacing = spacing;
    bp.rays = rays;
    bp.bounces = bounces;
    bp.threads = 2;
    bp.seed = 1;
    lux_diag d;
    memset(&d, 0, sizeof d);
    if (bake_venue(ini, &bp, r, &d) != LUX_OK) {
        fprintf(stderr, "bench_bake: %s:%d: %s\n", r->errfile, d.line, d.msg);
        return 0;
    }
    return 1;
}

/* Y of E at cache i for luminaire j (j < 0: all at full). */
static double lumY(const lux_venue *v, const float *S, uint32_t i, int j)
{
    const size_t m = (size_t)v->nchannels * v->ncaches;
    static const double w3[3] = {0.2126, 0.7152, 0.0722};
    double y = 0;
    for (uint32_t jj = 0; jj < v->nlum; jj++) {
        if (j >= 0 && (uint32_t)j != jj)
            continue;
        if (v->nchannels == 1)
            y += S[(size_t)jj * m + i];
        else
            for (uint32_t c = 0; c < 3; c++)
                y += w3[c] * S[(size_t)jj * m + (size_t)c * v->ncaches + i];
    }
    return y;
}

/* Per-cache Y values of (v, S): column 0 all at full, column 1 + j luminaire j. */
static float *y_values(const lux_venue *v, const float *S)
{
    const uint32_t nl = v->nlum;
    float *vals = malloc((size_t)v->ncaches * (nl + 1) * sizeof *vals);
    for (uint32_t i = 0; i < v->ncaches; i++) {
        vals[(size_t)i * (nl + 1)] = (float)lumY(v, S, i, -1);
        for (uint32_t j = 0; j < nl; j++)
            vals[(size_t)i * (nl + 1) + 1 + j] = (float)lumY(v, S, i, (int)j);
    }
    return vals;
}

/* Error of (v, S) against the reference: both interpolated, as `luxpaint measure` would,
 * at the reference's cache points (so different spacings compare on equal terms). */
static void error_vs(const bake_result *ref, const lux_venue *v, const float *S, double *all,
                     double *perlum)
{
    const lux_venue *rv = &ref->v;
    const uint32_t nl = v->nlum;
    size_t bytes = interp_grid_bytes(v->caches, v->ncaches);
    size_t rbytes = interp_grid_bytes(rv->caches, rv->ncaches);
    void *mem = malloc(bytes), *rmem = malloc(rbytes);
    interp_grid g, rg;
    interp_grid_build(&g, v->caches, v->ncaches, mem, bytes);
    interp_grid_build(&rg, rv->caches, rv->ncaches, rmem, rbytes);
    float *vals = y_values(v, S), *rvals = y_values(rv, rv->S);
    double *out = malloc((nl + 1) * sizeof *out), *want = malloc((nl + 1) * sizeof *want);
    double *num = calloc(nl + 1, sizeof *num), *den = calloc(nl + 1, sizeof *den);
    for (uint32_t k = 0; k < rv->ncaches; k++) {
        const lux_cache *c = &rv->caches[k];
        if (!(interp_at(&g, c->p, c->n, vals, (int)(nl + 1), (int)(nl + 1), out) > 0) ||
            !(interp_at(&rg, c->p, c->n, rvals, (int)(nl + 1), (int)(nl + 1), want) > 0))
            continue;
        double a = ref->cs.area[k];
        for (uint32_t q = 0; q <= nl; q++) {
            num[q] += a * fabs(out[q] - want[q]);
            den[q] += a * want[q];
        }
    }
    *all = den[0] > 0 ? num[0] / den[0] : 0;
    double s = 0;
    int n = 0;
    for (uint32_t q = 1; q <= nl; q++)
        if (den[q] > 0) {
            s += num[q] / den[q];
            n++;
        }
    *perlum = n ? s / n : 0;
    free(out); free(want); free(num); free(den); free(vals); free(rvals); free(mem); free(rmem);
}

typedef struct rayjob {
    const lux_rt *rt;
    const bake_result *r;
    int occl;
    uint64_t n, hits;
    uint32_t seed;
} rayjob;

/* Raw rays: occlusion between random pairs of caches, or nearest hits from caches in
 * cosine directions -- the same queries the bake makes, without any bake work. */
static void *fire(void *arg)
{
    rayjob *j = arg;
    bake_rng g = rng_stream(j->seed, 99);
    const lux_cache *c = j->r->v.caches;
    const uint32_t n = j->r->v.ncaches;
    for (uint64_t k = 0; k < j->n; k++) {
        const lux_cache *a = &c[rng_next(&g) % n];
        float o[3] = {a->p[0] + 1e-3f * a->n[0], a->p[1] + 1e-3f * a->n[1],
                      a->p[2] + 1e-3f * a->n[2]};
        if (j->occl) {
            const lux_cache *b = &c[rng_next(&g) % n];
            j->hits += (uint64_t)rt_occluded(j->rt, o, b->p);
        } else {
            float d[3];
            double s = 0;
            for (int q = 0; q < 3; q++) {
                d[q] = (float)(rng_uniform(&g) * 2 - 1) + a->n[q];
                s += (double)d[q] * d[q];
            }
            for (int q = 0; q < 3; q++)
                d[q] = (float)(d[q] / sqrt(s));
            float t;
            uint32_t tri;
            j->hits += (uint64_t)rt_intersect(j->rt, o, d, INFINITY, &t, &tri);
        }
    }
    return NULL;
}

static double raw_rate(const bake_result *r, int occl)
{
    lux_rt rt;
    lux_diag d;
    if (rt_embree_create(r->mesh.verts, r->mesh.nverts, r->mesh.tris, r->mesh.ntris, &rt, &d))
        return 0;
    rayjob j[2];
    pthread_t th[2];
    double t0 = now_s();
    for (int k = 0; k < 2; k++) {
        j[k] = (rayjob){&rt, r, occl, 2000000, 0, (uint32_t)k + 1};
        pthread_create(&th[k], NULL, fire, &j[k]);
    }
    for (int k = 0; k < 2; k++)
        pthread_join(th[k], NULL);
    double t = now_s() - t0;
    rt_destroy(&rt);
    return 4e6 / t;
}

static void cube_files(const char *dir)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/cube.mtl", dir);
    FILE *f = fopen(p, "w");
    fputs("newmtl grey\nKd 0.5 0.5 0.5\n", f);
    fclose(f);
    snprintf(p, sizeof p, "%s/cube.obj", dir);
    f = fopen(p, "w");
    fputs("mtllib cube.mtl\nusemtl grey\nv -2 0 -2\nv 2 0 -2\nv 2 0 2\nv -2 0 2\n"
          "v -2 4 -2\nv 2 4 -2\nv 2 4 2\nv -2 4 2\nf 1 2 3\nf 1 3 4\nf 5 7 6\nf 5 8 7\n"
          "f 1 5 6\nf 1 6 2\nf 2 6 7\nf 2 7 3\nf 3 7 8\nf 3 8 4\nf 4 8 5\nf 4 5 1\n", f);
    fclose(f);
    snprintf(p, sizeof p, "%s/cube.ini", dir);
    f = fopen(p, "w");
    fputs("[venue]\nmodel = cube.obj\n[bake]\nspacing = 0.4\nrays = 256\n"
          "[luminaire bulb]\ntype = isotropic\nposition = 0, 2, 0\nflux = 10000\n", f);
    fclose(f);
}

static double cube_error(const char *ini, double spacing, int rays, int bounces, double *t)
{
    bake_result r;
    double t0 = now_s();
    if (!run(ini, spacing, rays, bounces, &r)) {
        bake_result_free(&r);
        return NAN;
    }
    *t = now_s() - t0;
    double s = 0, a = 0;
    for (uint32_t i = 0; i < r.v.ncaches; i++) {
        s += (double)r.cs.area[i] * r.v.S[i];
        a += r.cs.area[i];
    }
    bake_result_free(&r);
    double want = 10000.0 / 96 + 0.5 * 10000.0 / (96 * 0.5);
    return fabs(s / a - want) / want;
}

/* The office bake's stages and its ray rates beside Embree's raw ones. */
static void office_speed(const bake_result *b, double tbase)
{
    const xfer_stats *st = &b->st;
    double rays = (double)(st->occlusion_rays + st->gather_rays);
    double ray_s = st->direct_s + st->gather_s;
    printf("## luxbake: office-renderpark (%u triangles)\n\n", b->v.ntris);
    printf("Command: `make bench` (bench/bench_bake.sh: venue from bench/office_venue.sh, "
           "2 threads, seed 1).\n\n");
    printf("| caches | luminaires | channels | rays/cache | bounces | total s | direct s | "
           "gather s | bounces s | T entries |\n|---|---|---|---|---|---|---|---|---|---|\n");
    printf("| %u | %u | %u | %u | %u | %.2f | %.2f | %.2f | %.2f | %llu |\n\n", b->v.ncaches,
           b->v.nlum, b->v.nchannels, b->v.bake.rays, b->v.bake.bounces, tbase,
           st->direct_s, st->gather_s, st->bounce_s, (unsigned long long)st->t_nnz);
    printf("Bake %s the 10 s budget. Reasons: %s.\n\n", tbase <= 10 ? "meets" : "MISSES",
           b->v.bake.reasons);
    double occ = raw_rate(b, 1), isect = raw_rate(b, 0);
    printf("| rays per second (2 threads) | Mrays/s |\n|---|---|\n");
    printf("| bake: %.0f occlusion + gather rays over direct + gather time | %.2f |\n",
           rays, rays / ray_s / 1e6);
    printf("| Embree raw rtcOccluded1, cache to cache, same scene | %.2f |\n", occ / 1e6);
    printf("| Embree raw rtcIntersect1, cache hemisphere, same scene | %.2f |\n\n", isect / 1e6);
}

/* Rays per cache against the reference; 0 when a bake fails. */
static int sweep_rays(const char *ini, const bake_result *ref)
{
    printf("| varied | value | time s | error all | error per lum |\n|---|---|---|---|---|\n");
    static const int rayset[] = {64, 128, 256, 512, 1000, 2000};
    for (size_t k = 0; k < sizeof rayset / sizeof rayset[0]; k++) {
        bake_result r;
        double t0 = now_s();
        if (!run(ini, 0, rayset[k], -2, &r))
            return 0;
        double t = now_s() - t0, ea, ep;
        error_vs(ref, &r.v, r.v.S, &ea, &ep);
        printf("| rays | %d | %.2f | %.4f | %.4f |\n", rayset[k], t, ea, ep);
        bake_result_free(&r);
    }
    return 1;
}

/* Spacing against its own, finer reference; 0 when a bake fails. */
static int sweep_spacing(const char *ini)
{
    bake_result fine;
    double t0 = now_s();
    if (!run(ini, FINE_SPACING, 0, -2, &fine))
        return 0;
    double tfine = now_s() - t0;
    static const double spset[] = {0.35, 0.25, 0.2, 0.178, 0.14};
    for (size_t k = 0; k < sizeof spset / sizeof spset[0]; k++) {
        bake_result r;
        t0 = now_s();
        if (!run(ini, spset[k], 0, -2, &r))
            return 0;
        double t = now_s() - t0, ea, ep;
        error_vs(&fine, &r.v, r.v.S, &ea, &ep);
        printf("| spacing m (%u caches) * | %g | %.2f | %.4f | %.4f |\n", r.v.ncaches, spset[k],
               t, ea, ep);
        bake_result_free(&r);
    }
    printf("| spacing reference * | %g (%u caches) | %.2f | 0 | 0 |\n", FINE_SPACING,
           fine.v.ncaches, tfine);
    bake_result_free(&fine);
    return 1;
}

/* Bounces against the reference; 0 when a bake fails. */
static int sweep_bounces(const char *ini, const bake_result *ref)
{
    static const int bset[] = {0, 1, 2, 4, 8, -1};
    for (size_t k = 0; k < sizeof bset / sizeof bset[0]; k++) {
        bake_result r;
        double t0 = now_s();
        if (!run(ini, 0, 0, bset[k], &r))
            return 0;
        double t = now_s() - t0, ea, ep;
        error_vs(ref, &r.v, r.v.S, &ea, &ep);
        if (bset[k] < 0)
            printf("| bounces | auto (%u) | %.2f | %.4f | %.4f |\n", r.v.bake.bounces, t, ea, ep);
        else
            printf("| bounces | %d | %.2f | %.4f | %.4f |\n", bset[k], t, ea, ep);
        bake_result_free(&r);
    }
    return 1;
}

/* S compression: written, loaded back and compared with the uncompressed base bake
 * and the reference; 0 when a file cannot be written or read. */
static int sweep_compression(const bake_result *base, const bake_result *ref,
                             const char *outdir)
{
    static const struct { double drop; int bits; } cset[] = {
        {0, 16}, {1e-4, 16}, {1e-3, 16}, {1e-2, 16}, {0, 12}, {0, 8}};
    for (size_t k = 0; k < sizeof cset / sizeof cset[0]; k++) {
        char path[1024];
        snprintf(path, sizeof path, "%s/office_c%zu.lpv", outdir, k);
        lpv_write_opts wo = {cset[k].drop, cset[k].bits, 9};
        double rec = 0;
        lux_diag d;
        double t0 = now_s();
        if (lpv_write(path, &base->v, &wo, &rec, &d) != LUX_OK) {
            fprintf(stderr, "bench_bake: %s: %s\n", path, d.msg);
            return 0;
        }
        lpv_info info;
        lpv_probe(path, &info, &d);
        void *block = malloc(info.load_bytes);
        lux_arena a;
        arena_init(&a, block, info.load_bytes, 0);
        lux_venue lv;
        if (lpv_load(path, &a, &lv, &d) != LUX_OK) {
            fprintf(stderr, "bench_bake: load %s: %s\n", path, d.msg);
            return 0;
        }
        double t = now_s() - t0, ea, ep, ba, bpl;
        error_vs(base, &lv, lv.S, &ea, &ep);   /* against the uncompressed S */
        error_vs(ref, &lv, lv.S, &ba, &bpl);   /* against the reference */
        printf("| S drop/bits (%.0f KiB, recorded %.2g) | %g / %d | %.2f | %.4f (vs ref %.4f) | "
               "%.4f (vs ref %.4f) |\n", (double)info.s_stored_bytes / 1024, rec, cset[k].drop,
               cset[k].bits, t, ea, ba, ep, bpl);
        free(block);
    }
    return 1;
}

/* The closed form: grey cube, isotropic source, area mean 208.33 lx. */
static void closed_form(const char *outdir)
{
    cube_files(outdir);
    char cube[1024];
    snprintf(cube, sizeof cube, "%s/cube.ini", outdir);
    printf("### Closed form: 4 m grey cube (rho 0.5), 10 000 lm at the centre, "
           "area mean 208.33 lx\n\n| varied | value | time s | relative error |\n|---|---|---|---|\n");
    static const int crays[] = {16, 64, 256, 1024};
    for (size_t k = 0; k < 4; k++) {
        double t, e = cube_error(cube, 0, crays[k], -2, &t);
        printf("| rays | %d | %.2f | %.4f |\n", crays[k], t, e);
    }
    static const double csp[] = {0.8, 0.4, 0.2};
    for (size_t k = 0; k < 3; k++) {
        double t, e = cube_error(cube, csp[k], 0, -2, &t);
        printf("| spacing m | %g | %.2f | %.4f |\n", csp[k], t, e);
    }
    static const int cb[] = {1, 2, 4, 8, -1};
    for (size_t k = 0; k < 5; k++) {
        double t, e = cube_error(cube, 0, 0, cb[k], &t);
        if (cb[k] < 0)
            printf("| bounces | auto | %.2f | %.4f |\n", t, e);
        else
            printf("| bounces | %d | %.2f | %.4f |\n", cb[k], t, e);
    }
    printf("\n");
}

int main(int argc, char **argv)
{
    hal_fs_fault unused; /* outputs through POSIX (LUX_FS_FAULT applies here too) */
    hal_fs_install(&unused);
    if (argc != 3) {
        fprintf(stderr, "usage: bench_bake OFFICE.ini OUTDIR\n");
        return 1;
    }
    const char *ini = argv[1], *outdir = argv[2];
    bake_result base, ref;
    double t0 = now_s();
    if (!run(ini, 0, 0, -2, &base))
        return 1;
    office_speed(&base, now_s() - t0);
    /* the reference: same caches (same spacing and seed), 4x the rays, bounces to 1e-3 */
    if (!run(ini, 0, 4000, -1, &ref))
        return 1;
    printf("Reference: %u rays per cache, %u bounces (auto), same caches.\n\n",
           ref.v.bake.rays, ref.v.bake.bounces);
    if (!sweep_rays(ini, &ref) || !sweep_spacing(ini) || !sweep_bounces(ini, &ref) ||
        !sweep_compression(&base, &ref, outdir))
        return 1;
    printf("\n\\* spacing rows are measured against the finer reference bake at %g m, the "
           "others against the same caches with 4000 rays. Compression rows: time is write + "
           "load; the first error is against the same bake uncompressed; 'recorded' is the "
           ".lpv's worst-cache error max_i sum_j |dS_ij| / sum_j S_ij, which is 1 as soon as "
           "dropping empties a dim cache's row.\n\n", FINE_SPACING);
    bake_result_free(&ref);
    bake_result_free(&base);
    closed_form(outdir);
    return 0;
}
