/* The bake pipeline: see bake.h. Paths in venue.ini are relative to its folder. */
#include "bake.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../core/ies.h"
#include "candidates.h"
#include "emit.h"
#include "hygiene.h"
#include "rt.h"

/* CPU seconds of the process, all threads: beside the wall clock, what a phase costs on a
 * machine others share. */
static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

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

/* The name of a unit = value, for messages. */
static const char *unit_name(double unit_m)
{
    static const struct { double m; const char *name; } u[] = {
        {1.0, "m"}, {0.01, "cm"}, {0.001, "mm"}, {0.0254, "in"}, {0.3048, "ft"}};
    for (size_t i = 0; i < sizeof u / sizeof u[0]; i++)
        if (fabs(unit_m - u[i].m) < 1e-9)
            return u[i].name;
    return "?";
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
    free(r->v.G_direct);
    free(r->v.G_bounced);
    grids_free(&r->gp);
    free(r->v.S_direct);
    free(r->v.ies);
    free(r->lr.sd_ptr);
    free(r->lr.sd_idx);
    free(r->lr.sd_val);
    free(r->lr.r.U);
    free(r->lr.r.C);
    caches_free(&r->cs);
    import_free(&r->mesh);
    memset(r, 0, sizeof *r);
}

/* Emitter patches (the last luminaires, contiguous per fixture) become one luminaire per
 * fixture: their columns of S summed (emit_merge), one record with the total flux at the
 * area-weighted centre, aimed along the mean open normal, patched to the fixture's
 * register. */
static lux_status merge_fixtures(bake_result *r, const cand_gen *gen, uint32_t nhung,
                                 uint32_t up, lux_diag *d)
{
    lux_venue *v = &r->v;
    uint32_t first = UINT32_MAX;
    for (uint32_t j = 0; j < gen->n && first == UINT32_MAX; j++)
        if (gen->fix[j] != UINT32_MAX)
            first = j;
    if (first == UINT32_MAX)
        return LUX_OK;
    const uint32_t npatch = gen->n - first, nf = gen->emit.n, base = nhung + first;
    emit_merge(v->S, (size_t)v->nchannels * r->cs.n, base, gen->fix + first, npatch);
    if (v->S_direct != NULL) /* the direct part has the same columns */
        emit_merge(v->S_direct, (size_t)v->nchannels * r->cs.n, base, gen->fix + first, npatch);
    if (v->G_direct != NULL) { /* grid rows have the same columns */
        const size_t gr = (size_t)v->nchannels * r->gp.n;
        emit_merge(v->G_direct, gr, base, gen->fix + first, npatch);
        emit_merge(v->G_bounced, gr, base, gen->fix + first, npatch);
    }
    for (uint32_t f = 0; f < nf; f++) {
        const emit_fixture *fx = &gen->emit.fx[f];
        lux_luminaire l;
        memset(&l, 0, sizeof l);
        double flux = 0, rgb[3] = {0, 0, 0};
        for (uint32_t p = 0; p < npatch; p++) {
            const lux_luminaire *pl = &v->lum[base + p];
            if (gen->fix[first + p] != f)
                continue;
            flux += pl->flux_lm;
            for (int k = 0; k < 3; k++)
                rgb[k] += pl->flux_lm * pl->color[k];
            l.reg = pl->reg;
        }
        memcpy(l.name, fx->name, sizeof l.name);
        l.type = LUX_LUM_LAMBERTIAN;
        for (int k = 0; k < 3; k++) {
            l.pos[k] = (float)fx->centre[k];
            l.aim[k] = (float)fx->normal[k];
            l.color[k] = (float)(flux > 0 ? rgb[k] / flux : 1.0);
        }
        l.flux_lm = (float)flux;
        l.peak_cd = 0; /* from the flux: a Lambertian of the fixture's total flux */
        l.unit_id = 1;
        l.scale = 10000;
        l.candidate_set = -1;
        v->lum[base + f] = l;
        lux_status s = lum_model_init_up(&r->lm[base + f], &v->lum[base + f], NULL, up);
        if (s != LUX_OK)
            return lux_diag_set(d, s, 0, NULL, "fixture %s: photometry refused", l.name);
    }
    v->nlum = base + nf;
    return LUX_OK;
}

/* [bake] transfer: auto is low-rank from BAKE_LOWRANK_FROM luminaires on, when no
 * emissive fixtures need their patches merged (a dense-only step). */
static int pick_transfer(int asked, uint32_t nlum, uint32_t nfix)
{
    if (asked == VCFG_XFER_DENSE || asked == VCFG_XFER_LOWRANK)
        return asked;
    return nlum >= BAKE_LOWRANK_FROM && nfix == 0 ? VCFG_XFER_LOWRANK : VCFG_XFER_DENSE;
}

/* Point the venue at the low-rank form transfer_bake left in r->lr. */
static void set_lowrank(bake_result *r)
{
    lux_venue *v = &r->v;
    v->ncaches = r->cs.n; /* set again with the rest below; the grids' expansion needs it */
    v->s_form = LUX_S_LOWRANK;
    v->sd_ptr = r->lr.sd_ptr;
    v->sd_idx = r->lr.sd_idx;
    v->sd_val = r->lr.sd_val;
    v->s_rank = r->lr.r.k;
    v->s_rank_error = r->lr.r.err;
    v->sb_U = r->lr.r.U;
    v->sb_C = r->lr.r.C;
}

/* S = Sd + U C of a low-rank venue, dense (heap), for the grids' gather; NULL: no memory. */
static float *expand_lowrank(const lux_venue *v)
{
    const size_t m = (size_t)v->nchannels * v->ncaches;
    float *S = malloc(m * v->nlum * sizeof *S + 1);
    for (uint32_t j = 0; S != NULL && j < v->nlum; j++)
        lowrank_column(v, j, &S[j * m]);
    return S;
}

/* What bake_spec's steps share: its arguments, the scene and candidates it owns, and what
 * one step works out for the next. */
typedef struct {
    const char *ini_path;
    const venue_cfg *cfg;
    const bake_params *p;
    bake_result *r;
    lux_diag *d;
    lux_rt rt;
    cand_gen gen;
    double spacing;
    int form;        /* VCFG_XFER_DENSE or VCFG_XFER_LOWRANK */
    uint32_t ncols;  /* columns of S (or of U) counted against the budget */
    uint32_t nl;     /* luminaires: hung, then generated */
    float *lights;   /* 3 floats per light point the caches are placed around */
    uint32_t nlights;
    double t0, c0;
} bake_job;

/* The model, its materials, its grid points, the surfaces' owners and parts. */
static lux_status load_model(bake_job *b)
{
    const venue_cfg *cfg = b->cfg;
    bake_result *r = b->r;
    lux_diag *d = b->d;
    char path[1024];
    join_path(path, sizeof path, b->ini_path, cfg->model);
    lux_status s = import_model(path, cfg->unit_m, &r->mesh, d);
    if (s == LUX_ENOENT || s == LUX_EIO) { /* point at the line that names it */
        char why[sizeof d->msg];
        snprintf(why, sizeof why, "%s", d ? d->msg : "");
        return lux_diag_set(d, s, cfg->model_line, NULL, "model %.60s: %.150s", cfg->model, why);
    }
    if (s != LUX_OK) {
        snprintf(r->errfile, sizeof r->errfile, "%s", path);
        return s;
    }
    s = import_materials(&r->mesh, cfg, b->p->log, d);
    if (s == LUX_OK) /* grid points now: a bad [grid] is reported before any ray */
        s = grids_layout(&r->mesh, cfg, &r->gp, d);
    if (s != LUX_OK)
        return s;
    r->extent_warned = hyg_check_extent(&r->mesh, unit_name(cfg->unit_m), b->p->log);
    for (uint32_t q = 0; q < r->mesh.nsurfaces; q++) { /* owner: first surface of its material */
        lux_surface *su = &r->mesh.surfaces[q];
        su->owner = q;
        for (uint32_t k = 0; k < q && su->owner == q; k++)
            if (strcmp(r->mesh.surfaces[k].material, su->material) == 0)
                su->owner = k;
    }
    if ((s = caches_mesh_parts(&r->mesh)) != LUX_OK) /* parts need the owners */
        lux_diag_set(d, s, 0, NULL, "out of memory for the model's parts");
    return s;
}

/* Candidate sets and emitters, the transfer form, and the memory they will take, before
 * the bake's rays. */
static lux_status plan_candidates(bake_job *b)
{
    const venue_cfg *cfg = b->cfg;
    const bake_params *p = b->p;
    bake_result *r = b->r;
    lux_diag *d = b->d;
    cand_gen *gen = &b->gen;
    b->spacing = p->spacing > 0 ? p->spacing : cfg->spacing;
    lux_status s = cand_generate(&r->mesh, &b->rt, cfg, b->spacing, p->seed,
                                 (uint32_t)cfg->nlums, gen, d);
    if (s == LUX_OK && (uint32_t)cfg->nlums + gen->n == 0)
        s = lux_diag_set(d, LUX_EINVAL, 0, NULL, "no luminaires, candidates or emitters: "
                                                 "nothing to bake");
    b->form = pick_transfer(p->transfer ? p->transfer : cfg->transfer,
                            (uint32_t)cfg->nlums + gen->n, gen->emit.n);
    if (s == LUX_OK && b->form == VCFG_XFER_LOWRANK && gen->emit.n > 0)
        s = lux_diag_set(d, LUX_EINVAL, 0, NULL, "[bake] transfer = lowrank: the venue has "
                         "%u emissive fixtures, which only the dense transfer merges from "
                         "their patches (use transfer = dense or auto)", gen->emit.n);
    /* S's bytes against the budget: dense S, or for the low-rank form the largest U it can
       take (rank up to LOWRANK_KMAX columns; the sparse direct part comes on top) */
    const uint32_t all = (uint32_t)cfg->nlums + gen->n;
    b->ncols = b->form == VCFG_XFER_DENSE ? all : all < LOWRANK_KMAX ? all : LOWRANK_KMAX;
    if (s == LUX_OK && gen->n > 0) {
        uint32_t ch = cand_channels(&r->mesh, gen->lum, gen->n);
        for (int j = 0; j < cfg->nlums && ch == 1; j++)
            ch = cand_channels(&r->mesh, &cfg->lums[j].l, 1);
        s = cand_check_budget(ch, cand_estimate_caches(&r->mesh, b->spacing), b->ncols, gen->n,
                              cfg->memory, 1, d);
    }
    return s;
}

/* Luminaire j's photometry: its IES table (a candidate set shares its first member's),
 * the record's photometry fields and its emission model. */
static lux_status lum_photometry(bake_job *b, uint32_t j, int32_t set, uint32_t set_first,
                                 const vcfg_luminaire *src)
{
    bake_result *r = b->r;
    lux_luminaire *l = &r->v.lum[j];
    const lux_ies *tab = NULL;
    if (l->type == LUX_LUM_IES) {
        const uint32_t first = set >= 0 ? set_first : j;
        char path[1024];
        if (first == j) {
            join_path(path, sizeof path, b->ini_path, src->ies);
            lux_status s = ies_load(path, &r->ies[j], b->d);
            if (s != LUX_OK) {
                snprintf(r->errfile, sizeof r->errfile, "%s", path);
                return s;
            }
            r->v.ies[r->v.nies++] = r->ies[j];
        }
        tab = &r->ies[first];
        if (first == j && tab->warning[0] != '\0')
            bake_warn(b->p->log, "%s:%d: warning: %s", path, tab->warning_line, tab->warning);
        const char *base = strrchr(src->ies, '/');
        base = base ? base + 1 : src->ies;
        size_t bn = strlen(base) < sizeof l->phot_file - 1 ? strlen(base)
                                                            : sizeof l->phot_file - 1;
        memcpy(l->phot_file, base, bn); /* a long name is cut: it is for display */
        l->phot_file[bn] = '\0';
        l->phot_format = (uint32_t)tab->format;
        l->phot_stated_lm = (float)tab->stated_lm;
        l->ies_table = r->v.nies - 1; /* a set's members follow its first */
    } else {
        l->phot_file[0] = '\0';
        l->phot_format = 0;
        l->phot_stated_lm = -1.0f;
    }
    lux_status s = lum_model_init_up(&r->lm[j], l, tab, b->cfg->up);
    if (s != LUX_OK)
        s = lux_diag_set(b->d, LUX_EINVAL, src ? src->line : 0, NULL,
                         "luminaire %s: photometry refused (%s)", l->name, lux_strerror(s));
    return s;
}

/* The venue's luminaires (hung, then generated ones), their models, and the light points
 * (one per luminaire, five per area source) the caches are placed around. */
static lux_status build_luminaires(bake_job *b)
{
    const venue_cfg *cfg = b->cfg;
    bake_result *r = b->r;
    const uint32_t nl = (uint32_t)cfg->nlums + b->gen.n, nhung = (uint32_t)cfg->nlums;
    b->nl = nl;
    r->v.lum = calloc(nl, sizeof *r->v.lum);
    r->lm = calloc(nl, sizeof *r->lm);
    r->ies = calloc(nl, sizeof *r->ies);
    r->v.ies = calloc(nl ? nl : 1, sizeof *r->v.ies); /* shallow copies of r->ies' tables */
    float *lights = b->lights = calloc((size_t)nl * 5 * 3, sizeof *lights);
    if (r->v.lum == NULL || r->lm == NULL || r->ies == NULL || r->v.ies == NULL ||
        lights == NULL)
        return lux_diag_set(b->d, LUX_ENOMEM, 0, NULL, "out of memory");
    r->v.nlum = nl;
    uint32_t nlights = 0, set_first = 0;
    int32_t last_set = -2;
    for (uint32_t j = 0; j < nl; j++) {
        lux_luminaire *l = &r->v.lum[j];
        /* hung luminaires, then generated ones (their set gives the photometry source) */
        const int32_t set = j < nhung ? -1 : b->gen.set[j - nhung];
        const vcfg_luminaire *src = j < nhung ? &cfg->lums[j]
                                    : set >= 0 ? &cfg->cands[set].proto : NULL;
        *l = j < nhung ? cfg->lums[j].l : b->gen.lum[j - nhung];
        if (set != last_set) { /* a set's members are contiguous */
            last_set = set;
            set_first = j;
        }
        lux_status s = lum_photometry(b, j, set, set_first, src);
        if (s != LUX_OK)
            return s;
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
    b->nlights = nlights;
    return LUX_OK;
}

/* The irradiance caches around the light points (each surface's sides from its material),
 * then the budget checked again with their number known. */
static lux_status place_caches(bake_job *b)
{
    const venue_cfg *cfg = b->cfg;
    const bake_params *p = b->p;
    bake_result *r = b->r;
    uint8_t *sides = calloc(r->mesh.nsurfaces ? r->mesh.nsurfaces : 1, 1);
    if (sides == NULL)
        return lux_diag_set(b->d, LUX_ENOMEM, 0, NULL, "out of memory");
    for (int i = 0; i < cfg->nmats; i++)
        for (uint32_t q = 0; q < r->mesh.nsurfaces; q++)
            if (strcmp(r->mesh.surfaces[q].material, cfg->mats[i].name) == 0)
                sides[q] = (uint8_t)cfg->mats[i].sides;
    cache_opts co = {b->spacing, 0, 0, p->seed, b->lights, b->nlights, sides, 0,
                     p->threads > 0 ? p->threads : 2};
    double tp = now_s(), cp = cpu_s();
    r->import_s = tp - b->t0;
    lux_status s = caches_place(&r->mesh, &b->rt, &co, &r->cs, b->d);
    r->place_s = now_s() - tp;
    r->place_cpu = cpu_s() - cp;
    free(b->lights);
    b->lights = NULL;
    free(sides);
    if (s == LUX_OK && b->gen.n > 0) /* again with the caches placed */
        s = cand_check_budget(cand_channels(&r->mesh, r->v.lum, b->nl), r->cs.n, b->ncols,
                              b->gen.n, cfg->memory, 0, b->d);
    return s;
}

/* Light transport: S (dense, or low-rank with its sparse direct part), then the grids,
 * which gather the caches' total light. */
static lux_status bake_transport(bake_job *b)
{
    const bake_params *p = b->p;
    bake_result *r = b->r;
    lux_diag *d = b->d;
    xfer_opts xo;
    memset(&xo, 0, sizeof xo);
    xo.rays = p->rays > 0 ? p->rays : b->cfg->rays;
    xo.bounces = p->bounces >= -1 ? p->bounces : b->cfg->bounces;
    xo.threads = p->threads > 0 ? p->threads : 2;
    xo.seed = p->seed;
    xo.log = p->log;
    xo.progress = p->progress;
    xo.progress_ctx = p->progress_ctx;
    xo.S_direct = &r->v.S_direct;
    r->lr.target = p->rank_error > 0 ? p->rank_error : b->cfg->rank_error;
    if (b->form == VCFG_XFER_LOWRANK) {
        xo.S_direct = NULL;
        xo.lowrank = &r->lr;
    }
    lux_status s = transfer_bake(&r->mesh, &b->rt, &r->cs, r->lm, r->v.lum, b->nl, &xo,
                                 &r->v.S, &r->v.nchannels, &r->v.bake, &r->st, d);
    if (s == LUX_OK && b->form == VCFG_XFER_LOWRANK)
        set_lowrank(r);
    grid_opts go = {xo.rays, xo.threads, xo.seed, 0};
    float *Sg = r->v.S; /* the grids gather the caches' total light */
    if (s == LUX_OK && r->gp.n > 0 && Sg == NULL && (Sg = expand_lowrank(&r->v)) == NULL)
        s = lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory for the grids' S");
    if (s == LUX_OK && r->gp.n > 0) {
        if (p->progress)
            p->progress(p->progress_ctx, "grids", 0, r->gp.n);
        s = grids_bake(&r->mesh, &b->rt, &r->cs, Sg, r->v.nchannels, r->lm, r->v.lum, b->nl,
                       &r->gp, &go, &r->v.G_direct, &r->v.G_bounced, &r->gst, d);
        if (p->progress)
            p->progress(p->progress_ctx, "grids", r->gp.n, r->gp.n);
    }
    if (Sg != r->v.S)
        free(Sg);
    return s;
}

/* The venue record: its name (venue.ini's file name without the suffix when it gives
 * none), budget and axes, and the mesh's, caches' and grids' arrays, which it borrows. */
static void fill_venue(bake_job *b)
{
    const venue_cfg *cfg = b->cfg;
    bake_result *r = b->r;
    lux_venue *v = &r->v;
    if (cfg->name[0])
        memcpy(v->name, cfg->name, sizeof v->name);
    else {
        const char *base = strrchr(b->ini_path, '/');
        base = base ? base + 1 : b->ini_path;
        size_t n = strcspn(base, ".");
        snprintf(v->name, sizeof v->name, "%.*s", (int)(n < 63 ? n : 63), base);
    }
    memcpy(v->output_to, cfg->output_to, sizeof v->output_to);
    v->memory_budget = cfg->memory;
    v->up = cfg->up;
    v->nsurfaces = r->mesh.nsurfaces;
    v->surfaces = r->mesh.surfaces;
    v->ncaches = r->cs.n;
    v->caches = r->cs.c;
    v->nverts = r->mesh.nverts;
    v->verts = r->mesh.verts;
    v->ntris = r->mesh.ntris;
    v->tris = r->mesh.tris;
    v->tri_surface = r->mesh.tri_surface;
    v->tri_part = r->mesh.tri_part; /* owned by mesh and cs, as the arrays above */
    v->cache_part = r->cs.part;
    v->cache_reach = r->cs.reach;
    v->ngrids = r->gp.ngrids;
    v->grids = r->gp.grids;
    v->ngpoints = r->gp.n;
    v->gp_pos = r->gp.pos;
    v->gp_nrm = r->gp.nrm;
    v->bake.spacing = (float)b->spacing;
    v->bake.degenerate = r->mesh.n_degenerate;
    v->bake.duplicates = r->mesh.n_duplicate;
    v->bake.coplanar = r->cs.coplanar_tris;
    v->bake.flipped = r->cs.faces_flipped;
    v->bake.two_sided = r->cs.faces_two_sided;
    v->bake.covered = r->cs.covered;
}

lux_status bake_spec(const char *ini_path, const venue_cfg *cfg, const bake_params *p,
                     bake_result *r, lux_diag *d)
{
    memset(r, 0, sizeof *r);
    bake_job b;
    memset(&b, 0, sizeof b);
    b.ini_path = ini_path;
    b.cfg = cfg;
    b.p = p;
    b.r = r;
    b.d = d;
    b.t0 = now_s();
    b.c0 = cpu_s();
    snprintf(r->errfile, sizeof r->errfile, "%s", ini_path);
    r->v.views = cfg->views;
    lux_status s = LUX_OK;
    if (cfg->nlums == 0 && cfg->ncands == 0 && !cfg->emissive)
        s = lux_diag_set(d, LUX_EINVAL, 0, NULL, "no [luminaire] sections: nothing to bake");
    if (s != LUX_OK)
        goto out;
    r->v.nviews = (uint32_t)cfg->nviews;
    /* the scene after the model: emitters and emissive candidates pick their open side
       with it */
    if ((s = load_model(&b)) != LUX_OK ||
        (s = rt_embree_create(r->mesh.verts, r->mesh.nverts, r->mesh.tris, r->mesh.ntris,
                              &b.rt, d)) != LUX_OK ||
        (s = plan_candidates(&b)) != LUX_OK || (s = build_luminaires(&b)) != LUX_OK ||
        (s = place_caches(&b)) != LUX_OK)
        goto out;
    s = bake_transport(&b);
    rt_destroy(&b.rt);
    if (s == LUX_OK && b.gen.emit.n > 0)
        s = merge_fixtures(r, &b.gen, (uint32_t)cfg->nlums, cfg->up, d);
    if (s != LUX_OK)
        goto out;
    fill_venue(&b);
    r->seconds = now_s() - b.t0;
    r->cpu = cpu_s() - b.c0;
    r->v.bake.bake_seconds = (float)r->seconds;
out:
    free(b.lights);
    rt_destroy(&b.rt);
    cand_gen_free(&b.gen);
    return s;
}
