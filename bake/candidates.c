/* Candidate and emitter generation: see candidates.h. Surface placement draws points
 * area-proportionally (stratified over the cumulative triangle area), shuffles them and
 * accepts each unless an accepted one lies closer than the spacing -- the same dart
 * throwing the cache placement does, with plain Euclidean distance because candidates are
 * points in space, not surface samples. */
#include "candidates.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/vec3.h"
#include "caches.h"
#include "geom.h"
#include "rng.h"
#include "../core/photo.h"

#define OVERSAMPLE 8.0        /* random points per spacing^2 of area */
#define MAX_DRAWS BAKE_MAX_DRAWS /* random points per set (core/limits.h) */
#define CACHE_AREA 1.2        /* spacing^2 of one-sided area per cache (estimate) */
#define EMIT_LIFT 0.002       /* m: emitter patches off their surface (clears it for the
                                 occlusion rays, biases the light by less than 0.2 %) */

typedef struct gen {
    cand_gen *g;
    uint32_t cap;
    lux_diag *d;
    const lux_rt *rt;     /* may be NULL */
} gen;

void cand_gen_free(cand_gen *g)
{
    free(g->lum);
    free(g->set);
    free(g->fix);
    emit_free(&g->emit);
    memset(g, 0, sizeof *g);
}

static lux_status push(gen *G, const lux_luminaire *l, int32_t set)
{
    cand_gen *g = G->g;
    if (g->n >= CAND_MAX_TOTAL)
        return LUX_ERANGE;
    if (g->n == G->cap) {
        uint32_t nc = G->cap ? 2 * G->cap : 256;
        lux_luminaire *a = realloc(g->lum, (size_t)nc * sizeof *a);
        if (a == NULL)
            return LUX_ENOMEM;
        g->lum = a;
        int32_t *b = realloc(g->set, (size_t)nc * sizeof *b);
        if (b == NULL)
            return LUX_ENOMEM;
        g->set = b;
        uint32_t *fx = realloc(g->fix, (size_t)nc * sizeof *fx);
        if (fx == NULL)
            return LUX_ENOMEM;
        g->fix = fx;
        G->cap = nc;
    }
    g->lum[g->n] = *l;
    g->set[g->n] = set;
    g->fix[g->n] = UINT32_MAX;
    g->n++;
    return LUX_OK;
}

/* A random point on the surface triangles selected by sel (cdf over their areas). */
typedef struct tri_pick {
    const bake_mesh *m;
    uint32_t n;           /* selected triangles */
    uint32_t *tri;        /* (size n) */
    double *cdf;          /* (size n) cumulative area */
    double total;
} tri_pick;

/* Selection by surface (sel, size nsurfaces) or, when sel is NULL, the triangles whose
 * fixture (fix, size ntris) is f. */
static lux_status pick_init_fix(tri_pick *tp, const bake_mesh *m, const uint8_t *sel,
                                const uint32_t *fix, uint32_t f)
{
    memset(tp, 0, sizeof *tp);
    tp->m = m;
    tp->tri = malloc((size_t)(m->ntris ? m->ntris : 1) * sizeof *tp->tri);
    tp->cdf = malloc((size_t)(m->ntris ? m->ntris : 1) * sizeof *tp->cdf);
    if (tp->tri == NULL || tp->cdf == NULL)
        return LUX_ENOMEM;
    for (uint32_t t = 0; t < m->ntris; t++) {
        if (sel ? !sel[m->tri_surface[t]] : fix[t] != f)
            continue;
        const uint32_t *ix = &m->tris[3 * (size_t)t];
        double n[3];
        double a = geom_tri_normal(&m->verts[3 * (size_t)ix[0]], &m->verts[3 * (size_t)ix[1]],
                                   &m->verts[3 * (size_t)ix[2]], n);
        tp->total += a;
        tp->tri[tp->n] = t;
        tp->cdf[tp->n++] = tp->total;
    }
    return LUX_OK;
}

static lux_status pick_init(tri_pick *tp, const bake_mesh *m, const uint8_t *sel)
{
    return pick_init_fix(tp, m, sel, NULL, 0);
}

static void pick_free(tri_pick *tp)
{
    free(tp->tri);
    free(tp->cdf);
}

/* Point i of count, stratified in the area cdf: position and the triangle's front normal. */
static uint32_t pick_point(const tri_pick *tp, uint32_t i, uint32_t count, bake_rng *r,
                           float p[3], double n[3])
{
    double target = (i + rng_uniform(r)) / count * tp->total;
    uint32_t lo = 0, hi = tp->n - 1;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (tp->cdf[mid] > target)
            hi = mid;
        else
            lo = mid + 1;
    }
    const bake_mesh *m = tp->m;
    const uint32_t t = tp->tri[lo], *ix = &m->tris[3 * (size_t)t];
    const float *a = &m->verts[3 * (size_t)ix[0]], *b = &m->verts[3 * (size_t)ix[1]],
                *c = &m->verts[3 * (size_t)ix[2]];
    geom_tri_normal(a, b, c, n);
    double su = sqrt(rng_uniform(r)), v = rng_uniform(r);
    double wa = 1 - su, wb = su * (1 - v), wc = su * v;
    for (int k = 0; k < 3; k++)
        p[k] = (float)(wa * a[k] + wb * b[k] + wc * c[k]);
    return t;
}

static double dist2(const float a[3], const float b[3])
{
    double s = 0;
    for (int k = 0; k < 3; k++)
        s += ((double)a[k] - b[k]) * ((double)a[k] - b[k]);
    return s;
}

typedef struct dart {
    float p[3];
    double n[3];
    uint32_t tri;         /* the triangle it lies on */
} dart;

/* Dart throwing: draws points over tp, keeps those at least spacing from every kept one.
 * Returns the kept points (heap) in *out and their count; the draws, when wanted, stay in
 * *draws with the index of the kept point nearest to each (for area shares). */
static lux_status throw_darts(const tri_pick *tp, double spacing, uint32_t seed,
                              uint64_t stream, dart **out, uint32_t *nout, float **share)
{
    *out = NULL;
    *nout = 0;
    double want = ceil(OVERSAMPLE * tp->total / (spacing * spacing));
    uint32_t nd = want > MAX_DRAWS ? MAX_DRAWS : want < 64 ? 64 : (uint32_t)want;
    dart *dr = malloc((size_t)nd * sizeof *dr);
    dart *kept = malloc((size_t)nd * sizeof *kept);
    cache_hash h;
    lux_status s = cache_hash_init(&h, (float)spacing, nd);
    if (dr == NULL || kept == NULL || s != LUX_OK) {
        free(dr);
        free(kept);
        cache_hash_free(&h);
        return LUX_ENOMEM;
    }
    bake_rng r = rng_stream(seed, stream);
    for (uint32_t i = 0; i < nd; i++)
        dr[i].tri = pick_point(tp, i, nd, &r, dr[i].p, dr[i].n);
    for (uint32_t i = nd - 1; i > 0; i--) { /* acceptance order must not follow the cdf */
        uint32_t j = (uint32_t)(rng_next(&r) % (i + 1));
        dart t = dr[i];
        dr[i] = dr[j];
        dr[j] = t;
    }
    const double s2 = spacing * spacing;
    uint32_t nk = 0;
    for (uint32_t i = 0; i < nd; i++) {
        int32_t cc[3];
        cache_hash_cell(&h, dr[i].p, cc);
        int ok = 1;
        for (int dz = -1; dz <= 1 && ok; dz++)
            for (int dy = -1; dy <= 1 && ok; dy++)
                for (int dx = -1; dx <= 1 && ok; dx++) {
                    int32_t q[3] = {cc[0] + dx, cc[1] + dy, cc[2] + dz};
                    for (int32_t j = cache_hash_first(&h, q); j >= 0; j = h.next[j]) {
                        if (dist2(kept[j].p, dr[i].p) < s2) {
                            ok = 0;
                            break;
                        }
                    }
                }
        if (!ok)
            continue;
        kept[nk] = dr[i];
        cache_hash_insert(&h, nk, kept[nk].p);
        nk++;
    }
    if (share != NULL) { /* every draw stands for total/nd of area: give it to the nearest */
        *share = calloc(nk ? nk : 1, sizeof **share);
        if (*share == NULL) {
            free(dr); free(kept); cache_hash_free(&h);
            return LUX_ENOMEM;
        }
        const double per = tp->total / nd;
        for (uint32_t i = 0; i < nd; i++) {
            int32_t cc[3], best = -1;
            double bd = INFINITY;
            cache_hash_cell(&h, dr[i].p, cc);
            for (int reach = 1; best < 0; reach++) /* a kept point is within one spacing */
                for (int dz = -reach; dz <= reach; dz++)
                    for (int dy = -reach; dy <= reach; dy++)
                        for (int dx = -reach; dx <= reach; dx++) {
                            int32_t q[3] = {cc[0] + dx, cc[1] + dy, cc[2] + dz};
                            for (int32_t j = cache_hash_first(&h, q); j >= 0; j = h.next[j]) {
                                double e2 = dist2(kept[j].p, dr[i].p);
                                if (e2 < bd) {
                                    bd = e2;
                                    best = j;
                                }
                            }
                        }
            (*share)[best] += (float)per;
        }
    }
    free(dr);
    cache_hash_free(&h);
    *out = kept;
    *nout = nk;
    return LUX_OK;
}

/* Aim of a candidate at p: down, the given normal, or towards the set's point. */
static int resolve_aim(const vcfg_candidates *c, uint32_t up, const double p[3],
                       const double n[3], float aim[3])
{
    double a[3] = {0, 0, 0};
    if (c->aim == CAND_AIM_POINT) {
        for (int k = 0; k < 3; k++)
            a[k] = c->aim_pt[k] - p[k];
    } else if (c->aim == CAND_AIM_NORMAL && n != NULL) {
        memcpy(a, n, sizeof a);
    } else {
        a[up] = -1;
    }
    double len = sqrt(dot3(a, a));
    if (!(len > 1e-9))
        return 0;
    for (int k = 0; k < 3; k++)
        aim[k] = (float)(a[k] / len);
    return 1;
}

static lux_status emit_one(gen *G, const vcfg_candidates *c, int32_t set, uint32_t k,
                           uint32_t reg, const double p[3], const double n[3], uint32_t up)
{
    lux_luminaire l = c->proto.l;
    int w = snprintf(l.name, sizeof l.name, "%s.%03u", c->name, k);
    if (w < 0 || w >= (int)sizeof l.name)
        return lux_diag_set(G->d, LUX_EINVAL, c->line, NULL,
                            "candidates %s: name too long for %s.NNN", c->name, c->name);
    for (int q = 0; q < 3; q++)
        l.pos[q] = (float)p[q];
    if (!resolve_aim(c, up, p, n, l.aim))
        return lux_diag_set(G->d, LUX_EINVAL, c->line, NULL,
                            "candidates %s: aim point is on candidate %s", c->name, l.name);
    l.candidate_set = set;
    l.reg = reg;
    lux_status s = push(G, &l, set);
    if (s == LUX_ERANGE)
        return lux_diag_set(G->d, LUX_EINVAL, c->line, NULL,
                            "candidates %s: more than %u generated luminaires in the venue",
                            c->name, CAND_MAX_TOTAL);
    return s == LUX_OK ? s : lux_diag_set(G->d, s, 0, NULL, "out of memory");
}

/* Offset off a surface: enough to clear it for the ray tracer, small against the room. */
static double lift(double spacing)
{
    return fmin(0.02, 0.1 * spacing);
}

/* A set on emissive surfaces only: one candidate per fixture (emit.h), lifted off its
 * centroid along its open side. */
static lux_status gen_fixtures(gen *G, const bake_mesh *m, const venue_cfg *cfg, int si,
                               const uint8_t *sel, uint32_t *reg)
{
    const vcfg_candidates *c = &cfg->cands[si];
    emit_set es;
    lux_status s = emit_find(m, G->rt, sel, EMIT_PER_OBJECT, &es, G->d);
    if (s == LUX_OK && c->max > 0 && es.n > (uint32_t)c->max)
        s = lux_diag_set(G->d, LUX_EINVAL, c->line, NULL,
                         "candidates %s: the emissive surfaces hold %u fixtures, more than "
                         "max = %ld", c->name, es.n, c->max);
    for (uint32_t f = 0; f < es.n && s == LUX_OK; f++) {
        double q[3];
        for (int k = 0; k < 3; k++)
            q[k] = es.fx[f].centre[k] + lift(c->spacing > 0 ? c->spacing : 0.2) *
                                            es.fx[f].normal[k];
        s = emit_one(G, c, si, f, (*reg)++, q, es.fx[f].normal, cfg->up);
    }
    if (es.fx != NULL)
        emit_free(&es);
    return s;
}

static lux_status gen_surface(gen *G, const bake_mesh *m, const venue_cfg *cfg, int si,
                              uint32_t seed, uint32_t *reg)
{
    const vcfg_candidates *c = &cfg->cands[si];
    uint8_t *sel = calloc(m->nsurfaces ? m->nsurfaces : 1, 1);
    if (sel == NULL)
        return lux_diag_set(G->d, LUX_ENOMEM, 0, NULL, "out of memory");
    /* every listed name must name something */
    const char *p = c->surfaces;
    while (*p) {
        while (*p == ' ' || *p == '\t' || *p == ',')
            p++;
        const char *e = p;
        while (*e && *e != ',')
            e++;
        const char *t = e;
        while (t > p && (t[-1] == ' ' || t[-1] == '\t'))
            t--;
        char one[LUX_NAME_MAX];
        snprintf(one, sizeof one, "%.*s", (int)(t - p < 63 ? t - p : 63), p);
        int found = 0;
        for (uint32_t s = 0; s < m->nsurfaces; s++)
            if (strcmp(m->surfaces[s].material, one) == 0 ||
                strcmp(m->surfaces[s].group, one) == 0) {
                sel[s] = 1;
                found = 1;
            }
        if (one[0] && !found) {
            free(sel);
            return lux_diag_set(G->d, LUX_EINVAL, c->line, NULL,
                                "candidates %s: no material or group named '%s' in the model",
                                c->name, one);
        }
        p = e;
    }
    int all_emit = 1;
    for (uint32_t q = 0; q < m->nsurfaces; q++)
        all_emit &= !sel[q] || m->surfaces[q].emit > 0;
    if (all_emit) {
        lux_status se = gen_fixtures(G, m, cfg, si, sel, reg);
        free(sel);
        return se;
    }
    tri_pick tp;
    lux_status s = pick_init(&tp, m, sel);
    free(sel);
    if (s == LUX_OK && !(tp.total > 0))
        s = lux_diag_set(G->d, LUX_EINVAL, c->line, NULL,
                         "candidates %s: the named surfaces have no area", c->name);
    dart *k = NULL;
    uint32_t nk = 0;
    if (s == LUX_OK && throw_darts(&tp, c->spacing, seed, 0xCA0D00u + (uint64_t)si, &k, &nk,
                                   NULL) != LUX_OK)
        s = lux_diag_set(G->d, LUX_ENOMEM, 0, NULL, "out of memory");
    pick_free(&tp);
    if (s == LUX_OK && c->max > 0 && nk > (uint32_t)c->max)
        s = lux_diag_set(G->d, LUX_EINVAL, c->line, NULL,
                         "candidates %s: spacing %g gives %u candidates, more than max = %ld",
                         c->name, c->spacing, nk, c->max);
    const double off = lift(c->spacing);
    for (uint32_t i = 0; i < nk && s == LUX_OK; i++) {
        double n[3], q[3], down[3] = {0, 0, 0};
        memcpy(n, k[i].n, sizeof n);
        down[cfg->up] = -1;
        /* the side the candidate hangs on: the one it aims from */
        double want = 1;
        if (c->aim == CAND_AIM_DOWN)
            want = dot3(n, down);
        else if (c->aim == CAND_AIM_POINT) {
            double to[3];
            for (int j = 0; j < 3; j++)
                to[j] = c->aim_pt[j] - k[i].p[j];
            want = dot3(n, to);
        }
        for (int j = 0; j < 3; j++) {
            if (want < 0)
                n[j] = -n[j];
            q[j] = k[i].p[j] + off * n[j];
        }
        s = emit_one(G, c, si, i, (*reg)++, q, n, cfg->up);
    }
    free(k);
    return s;
}

static lux_status gen_points(gen *G, const venue_cfg *cfg, int si, uint32_t *reg)
{
    const vcfg_candidates *c = &cfg->cands[si];
    if (c->place == CAND_POINTS) {
        for (int i = 0; i < c->npoints; i++) {
            lux_status s = emit_one(G, c, si, (uint32_t)i, (*reg)++, c->pts[i], NULL, cfg->up);
            if (s != LUX_OK)
                return s;
        }
        return LUX_OK;
    }
    double dir[3], len = 0;
    for (int k = 0; k < 3; k++) {
        dir[k] = c->pts[1][k] - c->pts[0][k];
        len += dir[k] * dir[k];
    }
    len = sqrt(len);
    double cnt = floor(len / c->spacing + 1e-9) + 1;
    if (c->max > 0 && cnt > (double)c->max)
        return lux_diag_set(G->d, LUX_EINVAL, c->line, NULL,
                            "candidates %s: spacing %g gives %.0f candidates, more than "
                            "max = %ld", c->name, c->spacing, cnt, c->max);
    if (cnt > CAND_MAX_TOTAL)
        return lux_diag_set(G->d, LUX_EINVAL, c->line, NULL,
                            "candidates %s: spacing %g gives %.0f candidates, more than %u",
                            c->name, c->spacing, cnt, CAND_MAX_TOTAL);
    const uint32_t n = (uint32_t)cnt;
    const double start = 0.5 * (len - (cnt - 1) * c->spacing); /* centred on the bar */
    for (uint32_t i = 0; i < n; i++) {
        double p[3], t = (start + i * c->spacing) / len;
        for (int k = 0; k < 3; k++)
            p[k] = c->pts[0][k] + t * dir[k];
        lux_status s = emit_one(G, c, si, i, (*reg)++, p, NULL, cfg->up);
        if (s != LUX_OK)
            return s;
    }
    return LUX_OK;
}

/* The patches of every emissive fixture (emit.h): Lambertian emitters of about the cache
 * spacing over its triangles, each on its triangle's open side with I0 = L a for its share
 * a of the area (flux pi L a); g->fix names each patch's fixture, whose columns of S the
 * bake sums (emit_merge). */
static lux_status gen_emitters(gen *G, const bake_mesh *m, const lux_rt *rt, int mode,
                               double spacing, uint32_t seed, uint32_t *reg)
{
    cand_gen *g = G->g;
    lux_status s = emit_find(m, rt, NULL, mode, &g->emit, G->d);
    for (uint32_t f = 0; f < g->emit.n && s == LUX_OK; f++) {
        tri_pick tp;
        dart *k = NULL;
        float *share = NULL;
        uint32_t nk = 0;
        s = pick_init_fix(&tp, m, NULL, g->emit.tri_fix, f);
        if (s == LUX_OK && tp.total > 0)
            s = throw_darts(&tp, spacing, seed, 0xE1100u + f, &k, &nk, &share);
        pick_free(&tp);
        if (s != LUX_OK) {
            s = lux_diag_set(G->d, LUX_ENOMEM, 0, NULL, "out of memory");
            break;
        }
        for (uint32_t i = 0; i < nk && s == LUX_OK; i++) {
            const uint32_t si = m->tri_surface[k[i].tri];
            const float *e = &m->emit_rgb[3 * (size_t)si];
            const double L = m->surfaces[si].emit, sg = g->emit.tri_side[k[i].tri];
            lux_luminaire l;
            memset(&l, 0, sizeof l);
            snprintf(l.name, sizeof l.name, "%.50s.p%u", g->emit.fx[f].name, i);
            l.type = LUX_LUM_LAMBERTIAN;
            for (int q = 0; q < 3; q++) {
                l.pos[q] = (float)(k[i].p[q] + EMIT_LIFT * sg * k[i].n[q]);
                l.aim[q] = (float)(sg * k[i].n[q]);
                l.color[q] = (float)(e[q] / L);
            }
            if (e[0] == e[1] && e[1] == e[2])
                l.color[0] = l.color[1] = l.color[2] = 1.0f;
            l.peak_cd = (float)(L * share[i]);       /* I0 = L a: flux pi L a */
            l.flux_lm = (float)(LUX_PI * L * share[i]);
            l.unit_id = 1;
            l.reg = *reg;
            l.scale = 10000;
            l.candidate_set = -1;
            s = push(G, &l, -1);
            if (s == LUX_OK)
                g->fix[g->n - 1] = f;
            else
                s = lux_diag_set(G->d, s == LUX_ERANGE ? LUX_EINVAL : s, 0, NULL,
                                 "emissive %s: more than %u generated luminaires",
                                 g->emit.fx[f].name, CAND_MAX_TOTAL);
        }
        (*reg)++;
        free(k);
        free(share);
    }
    return s;
}

lux_status cand_generate(const bake_mesh *m, const lux_rt *rt, const venue_cfg *cfg,
                         double cache_spacing, uint32_t seed, uint32_t first_reg, cand_gen *g,
                         lux_diag *d)
{
    memset(g, 0, sizeof *g);
    gen G = {g, 0, d, rt};
    uint32_t reg = first_reg;
    for (int i = 0; i < cfg->ncands; i++) {
        const vcfg_candidates *c = &cfg->cands[i];
        uint32_t before = g->n;
        lux_status s = c->place == CAND_SURFACE ? gen_surface(&G, m, cfg, i, seed, &reg)
                                                : gen_points(&G, cfg, i, &reg);
        if (s == LUX_OK && g->n == before)
            s = lux_diag_set(d, LUX_EINVAL, c->line, NULL, "candidates %s: no candidates",
                             c->name);
        if (s != LUX_OK) {
            cand_gen_free(g);
            return s;
        }
    }
    if (cfg->emissive) {
        lux_status s = gen_emitters(&G, m, rt, cfg->emissive, cache_spacing, seed, &reg);
        if (s != LUX_OK) {
            cand_gen_free(g);
            return s;
        }
    }
    return LUX_OK;
}

uint32_t cand_estimate_caches(const bake_mesh *m, double spacing)
{
    double a = 0;
    for (uint32_t s = 0; s < m->nsurfaces; s++)
        a += m->surfaces[s].area;
    double n = a / (CACHE_AREA * spacing * spacing) + m->nsurfaces;
    return n > 4e9 ? UINT32_MAX : (uint32_t)n;
}

uint32_t cand_channels(const bake_mesh *m, const lux_luminaire *lum, uint32_t nlum)
{
    for (uint32_t s = 0; s < m->nsurfaces; s++) {
        const float *r = m->surfaces[s].rho;
        if (r[0] != r[1] || r[1] != r[2])
            return 3;
    }
    for (uint32_t j = 0; j < nlum; j++) {
        const float *c = lum[j].color;
        if (c[0] != c[1] || c[1] != c[2])
            return 3;
    }
    return 1;
}

lux_status cand_check_budget(uint32_t channels, uint32_t ncaches, uint32_t nlum,
                             uint32_t ncand, uint64_t budget, int estimated, lux_diag *d)
{
    const double bytes = 4.0 * channels * (double)ncaches * nlum, mib = 1024.0 * 1024.0;
    if (budget == 0 || bytes <= (double)budget)
        return LUX_OK;
    return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                        "S needs %.1f MiB (%u channel%s x %s%u caches x %u luminaires, %u of "
                        "them candidates or emitters), budget is %.1f MiB (memory =)",
                        bytes / mib, channels, channels == 1 ? "" : "s",
                        estimated ? "about " : "", ncaches, nlum, ncand,
                        (double)budget / mib);
}
