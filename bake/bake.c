/* The bake pipeline: see bake.h. Paths in venue.ini are relative to its folder. */
#include "bake.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../core/ies.h"
#include "candidates.h"
#include "rt.h"

enum { MAX_MATS = 1024, MAX_LUMS = 4096, MAX_VIEWS = 256, MAX_SETS = 256 };

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* dir of base joined with rel (rel kept when absolute). */
static void join_path(char *out, size_t cap, const char *base, const char *rel)
{
    const char *slash = strrchr(base, '/');
    if (rel[0] == '/' || slash == NULL)
        snprintf(out, cap, "%s", rel);
    else
        snprintf(out, cap, "%.*s/%s", (int)(slash - base), base, rel);
}

void bake_result_free(bake_result *r)
{
    if (r->ies)
        for (uint32_t j = 0; j < r->v.nlum; j++)
            ies_free(&r->ies[j]);
    free(r->ies);
    free(r->lm);
    free(r->v.lum);
    free(r->v.views);
    free(r->v.S);
    free(r->v.S_direct);
    free(r->v.ies);
    caches_free(&r->cs);
    import_free(&r->mesh);
    memset(r, 0, sizeof *r);
}

lux_status bake_venue(const char *ini_path, const bake_params *p, bake_result *r, lux_diag *d)
{
    memset(r, 0, sizeof *r);
    double t0 = now_s();
    snprintf(r->errfile, sizeof r->errfile, "%s", ini_path);
    venue_cfg cfg;
    vcfg_material *mats = calloc(MAX_MATS, sizeof *mats);
    vcfg_luminaire *lums = calloc(MAX_LUMS, sizeof *lums);
    lux_view *views = calloc(MAX_VIEWS, sizeof *views);
    vcfg_candidates *sets = calloc(MAX_SETS, sizeof *sets);
    cand_gen gen = {0, NULL, NULL};
    if (mats == NULL || lums == NULL || views == NULL || sets == NULL) {
        free(mats); free(lums); free(views); free(sets);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory");
    }
    venue_cfg_init(&cfg, mats, MAX_MATS, lums, MAX_LUMS, views, MAX_VIEWS);
    venue_cfg_set_candidates(&cfg, sets, MAX_SETS);
    r->v.views = views;
    lux_status s = venue_ini_load(ini_path, &cfg, d);
    if (s == LUX_OK && cfg.nlums == 0 && cfg.ncands == 0 && !cfg.emissive)
        s = lux_diag_set(d, LUX_EINVAL, 0, NULL, "no [luminaire] sections: nothing to bake");
    if (s != LUX_OK)
        goto out;
    r->v.nviews = (uint32_t)cfg.nviews;

    /* the model */
    char path[1024];
    join_path(path, sizeof path, ini_path, cfg.model);
    s = import_model(path, cfg.unit_m, &r->mesh, d);
    if (s == LUX_ENOENT || s == LUX_EIO) { /* point at the line that names it */
        char why[sizeof d->msg];
        snprintf(why, sizeof why, "%s", d ? d->msg : "");
        s = lux_diag_set(d, s, cfg.model_line, NULL, "model %.60s: %.150s", cfg.model, why);
        goto out;
    }
    if (s != LUX_OK) {
        snprintf(r->errfile, sizeof r->errfile, "%s", path);
        goto out;
    }
    s = import_materials(&r->mesh, &cfg, p->log, d);
    if (s != LUX_OK)
        goto out;

    /* candidate sets and emitters, and the memory they will take, before any ray */
    const double spacing = p->spacing > 0 ? p->spacing : cfg.spacing;
    s = cand_generate(&r->mesh, &cfg, spacing, p->seed, (uint32_t)cfg.nlums, &gen, d);
    if (s == LUX_OK && (uint32_t)cfg.nlums + gen.n == 0)
        s = lux_diag_set(d, LUX_EINVAL, 0, NULL, "no luminaires, candidates or emitters: "
                                                 "nothing to bake");
    if (s == LUX_OK && gen.n > 0) {
        uint32_t ch = cand_channels(&r->mesh, gen.lum, gen.n);
        for (int j = 0; j < cfg.nlums && ch == 1; j++)
            ch = cand_channels(&r->mesh, &cfg.lums[j].l, 1);
        s = cand_check_budget(ch, cand_estimate_caches(&r->mesh, spacing),
                              (uint32_t)cfg.nlums + gen.n, gen.n, cfg.memory, 1, d);
    }
    if (s != LUX_OK)
        goto out;

    /* luminaires */
    const uint32_t nl = (uint32_t)cfg.nlums + gen.n;
    r->v.lum = calloc(nl, sizeof *r->v.lum);
    r->lm = calloc(nl, sizeof *r->lm);
    r->ies = calloc(nl, sizeof *r->ies);
    r->v.ies = calloc(nl ? nl : 1, sizeof *r->v.ies); /* shallow copies of r->ies' tables */
    float *lights = calloc((size_t)nl * 5 * 3, sizeof *lights);
    if (r->v.lum == NULL || r->lm == NULL || r->ies == NULL || r->v.ies == NULL ||
        lights == NULL) {
        free(lights);
        s = lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory");
        goto out;
    }
    r->v.nlum = nl;
    uint32_t nlights = 0, set_first = 0;
    int32_t last_set = -2;
    for (uint32_t j = 0; j < nl; j++) {
        lux_luminaire *l = &r->v.lum[j];
        /* hung luminaires, then generated ones (their set gives the photometry source) */
        const int32_t set = j < (uint32_t)cfg.nlums ? -1 : gen.set[j - (uint32_t)cfg.nlums];
        const vcfg_luminaire *src = j < (uint32_t)cfg.nlums ? &cfg.lums[j]
                                    : set >= 0 ? &cfg.cands[set].proto : NULL;
        *l = j < (uint32_t)cfg.nlums ? cfg.lums[j].l : gen.lum[j - (uint32_t)cfg.nlums];
        if (set != last_set) { /* a set's members are contiguous */
            last_set = set;
            set_first = j;
        }
        const lux_ies *tab = NULL;
        if (l->type == LUX_LUM_IES) {
            /* a candidate set shares the table of its first member */
            const uint32_t first = set >= 0 ? set_first : j;
            if (first == j) {
                join_path(path, sizeof path, ini_path, src->ies);
                s = ies_load(path, &r->ies[j], d);
                if (s != LUX_OK) {
                    snprintf(r->errfile, sizeof r->errfile, "%s", path);
                    free(lights);
                    goto out;
                }
                r->v.ies[r->v.nies++] = r->ies[j];
            }
            tab = &r->ies[first];
            l->ies_table = r->v.nies - 1; /* a set's members follow its first */
        }
        s = lum_model_init_up(&r->lm[j], l, tab, cfg.up);
        if (s != LUX_OK) {
            s = lux_diag_set(d, LUX_EINVAL, src ? src->line : 0, NULL,
                             "luminaire %s: photometry refused (%s)", l->name,
                             lux_strerror(s));
            free(lights);
            goto out;
        }
        const lum_model *m = &r->lm[j];
        for (int k = 0; k < 3; k++)
            lights[3 * nlights + (uint32_t)k] = (float)m->pos[k];
        nlights++;
        if (m->type == LUX_LUM_AREA)
            for (int q = 0; q < 4; q++, nlights++)
                for (int k = 0; k < 3; k++)
                    lights[3 * nlights + (uint32_t)k] =
                        (float)(m->pos[k] + ((q & 1) ? 0.5 : -0.5) * m->width * m->c0[k] +
                                ((q & 2) ? 0.5 : -0.5) * m->height * m->c90[k]);
    }

    /* geometry, caches, light transport */
    lux_rt rt;
    s = rt_embree_create(r->mesh.verts, r->mesh.nverts, r->mesh.tris, r->mesh.ntris, &rt, d);
    if (s != LUX_OK) {
        free(lights);
        goto out;
    }
    cache_opts co = {spacing, 0, 0, p->seed, lights, nlights};
    double tp = now_s();
    r->import_s = tp - t0;
    s = caches_place(&r->mesh, &rt, &co, &r->cs, d);
    r->place_s = now_s() - tp;
    free(lights);
    if (s == LUX_OK && gen.n > 0) /* the same check with the caches placed, before S0 */
        s = cand_check_budget(cand_channels(&r->mesh, r->v.lum, nl), r->cs.n, nl, gen.n,
                              cfg.memory, 0, d);
    if (s == LUX_OK) {
        xfer_opts xo;
        memset(&xo, 0, sizeof xo);
        xo.rays = p->rays > 0 ? p->rays : cfg.rays;
        xo.bounces = p->bounces >= -1 ? p->bounces : cfg.bounces;
        xo.threads = p->threads > 0 ? p->threads : 2;
        xo.seed = p->seed;
        xo.log = p->log;
        xo.progress = p->progress;
        xo.progress_ctx = p->progress_ctx;
        xo.S_direct = &r->v.S_direct;
        s = transfer_bake(&r->mesh, &rt, &r->cs, r->lm, r->v.lum, nl, &xo, &r->v.S,
                          &r->v.nchannels, &r->v.bake, &r->st, d);
    }
    rt_destroy(&rt);
    if (s != LUX_OK)
        goto out;

    lux_venue *v = &r->v;
    if (cfg.name[0])
        memcpy(v->name, cfg.name, sizeof v->name);
    else {
        const char *b = strrchr(ini_path, '/');
        b = b ? b + 1 : ini_path;
        size_t n = strcspn(b, ".");
        snprintf(v->name, sizeof v->name, "%.*s", (int)(n < 63 ? n : 63), b);
    }
    memcpy(v->output_to, cfg.output_to, sizeof v->output_to);
    v->memory_budget = cfg.memory;
    v->up = cfg.up;
    v->nsurfaces = r->mesh.nsurfaces;
    v->surfaces = r->mesh.surfaces;
    v->ncaches = r->cs.n;
    v->caches = r->cs.c;
    v->nverts = r->mesh.nverts;
    v->verts = r->mesh.verts;
    v->ntris = r->mesh.ntris;
    v->tris = r->mesh.tris;
    v->tri_surface = r->mesh.tri_surface;
    v->bake.spacing = (float)spacing;
    r->seconds = now_s() - t0;
    v->bake.bake_seconds = (float)r->seconds;
out:
    free(mats);
    free(lums);
    free(sets);
    cand_gen_free(&gen);
    return s;
}
