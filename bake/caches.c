/* Cache placement: see caches.h. Candidates are drawn area-proportionally over the kept
 * triangle sides, then accepted in draw order unless an accepted cache lies closer than
 * the spacing under D (eq. 2.19) -- dart throwing over a finite candidate pool. Each
 * candidate's area then goes to the cache that interpolates it most strongly, so a
 * cache's area is the surface it stands for (used for energy sums). */
#include "caches.h"

#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../core/interp.h"
#include "../core/parts.h"
#include "geom.h"
#include "rng.h"

#define MAX_CANDIDATES BAKE_MAX_CANDIDATES /* core/limits.h */
#define SIDE_PROBES 8

/* How close a covering surface must lie: a quarter of the spacing, at most 10 cm. */
static double cover_height(double sp)
{
    return fmin(0.1, CACHE_COVER_FRAC * sp);
}

static double wall_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct cand {
    float p[3], n[3];
    uint32_t tri;
} cand;

/* 1 when corner a sorts after corner b (x, then y, then z). */
static int corner_after(const float *a, const float *b)
{
    for (int k = 0; k < 3; k++)
        if (a[k] != b[k])
            return a[k] > b[k];
    return 0;
}

/* Triangle t with its corners in a fixed order (by position), and the normal and area of
 * that order. Side 0 of a triangle (s = 2 t) is the side this normal points to: it names
 * a side of the geometry, never the model's winding or vertex numbering, so a face and its
 * flipped twin get the same sides, probes and points. */
static void tri_geom(const bake_mesh *m, uint32_t t, const float **v0, const float **v1,
                     const float **v2, double n[3], double *area)
{
    const float *q[3];
    for (int k = 0; k < 3; k++)
        q[k] = &m->verts[3 * (size_t)m->tris[3 * (size_t)t + (size_t)k]];
    for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2 - a; b++)
            if (corner_after(q[b], q[b + 1])) {
                const float *tmp = q[b];
                q[b] = q[b + 1];
                q[b + 1] = tmp;
            }
    *v0 = q[0];
    *v1 = q[1];
    *v2 = q[2];
    *area = geom_tri_normal(*v0, *v1, *v2, n);
}

/* 1 when the model's winding of t agrees with tri_geom's side 0. */
static int winding_is_side0(const bake_mesh *m, uint32_t t)
{
    const float *v0, *v1, *v2;
    double n[3], w[3], area;
    tri_geom(m, t, &v0, &v1, &v2, n, &area);
    geom_tri_normal(&m->verts[3 * (size_t)m->tris[3 * (size_t)t]],
                    &m->verts[3 * (size_t)m->tris[3 * (size_t)t + 1]],
                    &m->verts[3 * (size_t)m->tris[3 * (size_t)t + 2]], w);
    return dot3(n, w) >= 0;
}

static void tri_point(const float *v0, const float *v1, const float *v2, double u, double v,
                      float out[3])
{
    double su = sqrt(u), a = 1 - su, b = su * (1 - v), c = su * v;
    for (int k = 0; k < 3; k++)
        out[k] = (float)(a * v0[k] + b * v1[k] + c * v2[k]);
}

/* Trace a ray: 1 when it hits, with the distance in *th, the side facing the ray (2 t or
 * 2 t + 1, as tri_geom names them) in *hs and that side's unit normal in sn. */
static int trace_side(const bake_mesh *m, const lux_rt *rt, const float org[3],
                      const float dir[3], float *th, uint32_t *hs, double sn[3])
{
    uint32_t hit;
    if (!rt_intersect(rt, org, dir, INFINITY, th, &hit))
        return 0;
    const float *w0, *w1, *w2;
    double hn[3], ha;
    tri_geom(m, hit, &w0, &w1, &w2, hn, &ha);
    const int back = hn[0] * dir[0] + hn[1] * dir[1] + hn[2] * dir[2] > 0;
    *hs = 2 * hit + (back ? 1u : 0u);
    for (int k = 0; k < 3; k++)
        sn[k] = back ? -hn[k] : hn[k];
    return 1;
}

/* The side test's question, "does some luminaire point lie in front of this probe point
 * (more than eps along the side's normal) with a clear line to it?", asked of every light
 * in turn: the reference, and what costs the time at thousands of candidates (every
 * probe of an unlit side tries every light). */
static int sees_light_brute(const lux_rt *rt, const cache_opts *o, const float p[3],
                            const double n[3], double sg, double eps)
{
    for (uint32_t i = 0; i < o->nlights; i++) {
        const float *q = &o->lights[3 * (size_t)i];
        double dd = sg * ((q[0] - p[0]) * n[0] + (q[1] - p[1]) * n[1] + (q[2] - p[2]) * n[2]);
        if (dd > eps && !rt_occluded(rt, p, q))
            return 1;
    }
    return 0;
}

/* The same answer from a tree of boxes over the lights (spatial-median splits, leaves of
 * at most LT_LEAF lights). A box is skipped whole when no corner of it lies in front of
 * the probe (the front test is linear, so no light in it does) or when the rays to all
 * its corners stop at one and the same triangle T before the corner: the cone from the
 * probe through T, beyond T's plane, is convex and holds the corners, so it holds the
 * box, and the segment to every light in the box crosses T (each crosses T's plane at a
 * fraction of its length at most the largest of the corners'). Only the lights of boxes
 * neither test settles are traced one by one, so the answer is the reference's, light
 * for light, and the cost follows how much of the bars the probe sees, not how many
 * spots they hold. */
#define LT_LEAF 8u
#define SEED_TREE_MIN 256u /* lights: at most this many, the side test asks each in turn */

typedef struct lt_node {
    float lo[3], hi[3];
    uint32_t first, count; /* its lights: idx[first .. first + count) */
    int32_t kid[2];        /* -1: a leaf */
} lt_node;

typedef struct light_tree {
    lt_node *node;
    uint32_t *idx;
    uint32_t nnode;
} light_tree;

static void lt_free(light_tree *t)
{
    free(t->node);
    free(t->idx);
    memset(t, 0, sizeof *t);
}

static int32_t lt_build_node(light_tree *t, const float *lights, uint32_t first,
                             uint32_t count)
{
    const int32_t me = (int32_t)t->nnode++;
    lt_node *nd = &t->node[me];
    nd->first = first;
    nd->count = count;
    nd->kid[0] = nd->kid[1] = -1;
    for (int k = 0; k < 3; k++) {
        nd->lo[k] = INFINITY;
        nd->hi[k] = -INFINITY;
    }
    for (uint32_t i = first; i < first + count; i++)
        for (int k = 0; k < 3; k++) {
            const float v = lights[3 * (size_t)t->idx[i] + (size_t)k];
            nd->lo[k] = fminf(nd->lo[k], v);
            nd->hi[k] = fmaxf(nd->hi[k], v);
        }
    if (count <= LT_LEAF)
        return me;
    int ax = 0;
    for (int k = 1; k < 3; k++)
        if (nd->hi[k] - nd->lo[k] > nd->hi[ax] - nd->lo[ax])
            ax = k;
    const float mid = 0.5f * (nd->lo[ax] + nd->hi[ax]);
    uint32_t a = first, b = first + count; /* partition: [first, a) below mid */
    while (a < b) {
        if (lights[3 * (size_t)t->idx[a] + (size_t)ax] < mid) {
            a++;
        } else {
            uint32_t tmp = t->idx[a];
            t->idx[a] = t->idx[--b];
            t->idx[b] = tmp;
        }
    }
    if (a == first || a == first + count)
        return me; /* all at one point along the longest axis: a (large) leaf */
    const int32_t k0 = lt_build_node(t, lights, first, a - first);
    const int32_t k1 = lt_build_node(t, lights, a, first + count - a);
    t->node[me].kid[0] = k0; /* t->node is not moved: sized for the worst case */
    t->node[me].kid[1] = k1;
    return me;
}

static lux_status lt_build(light_tree *t, const float *lights, uint32_t n)
{
    memset(t, 0, sizeof *t);
    t->node = malloc((2 * (size_t)n + 1) * sizeof *t->node);
    t->idx = malloc(((size_t)n + 1) * sizeof *t->idx);
    if (t->node == NULL || t->idx == NULL) {
        lt_free(t);
        return LUX_ENOMEM;
    }
    for (uint32_t i = 0; i < n; i++)
        t->idx[i] = i;
    if (n > 0)
        lt_build_node(t, lights, 0, n);
    return LUX_OK;
}

/* A few triangles that stopped recent rays (one per thread): a segment that crosses one
 * of them well inside (segment-triangle test with margins on the barycentrics and the
 * ends, stricter than the tracer's) is occluded without a trace. */
#define OCC_N 4

typedef struct occ_cache {
    uint32_t tri[OCC_N];
    uint32_t n;
} occ_cache;

/* 1 when the segment p -> q crosses triangle t of m strictly inside, short of q by more
 * than the margin rt_occluded leaves at a segment's end. */
static int seg_crosses(const bake_mesh *m, uint32_t t, const float p[3], const float q[3])
{
    const float *a = &m->verts[3 * (size_t)m->tris[3 * (size_t)t]];
    const float *b = &m->verts[3 * (size_t)m->tris[3 * (size_t)t + 1]];
    const float *c = &m->verts[3 * (size_t)m->tris[3 * (size_t)t + 2]];
    double e1[3], e2[3], d[3], sv[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = (double)b[k] - a[k];
        e2[k] = (double)c[k] - a[k];
        d[k] = (double)q[k] - p[k];
        sv[k] = (double)p[k] - a[k];
    }
    double h[3] = {d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2],
                   d[0] * e2[1] - d[1] * e2[0]};
    const double det = dot3(e1, h);
    const double scale = sqrt(dot3(e1, e1) * dot3(e2, e2) * dot3(d, d));
    if (!(fabs(det) > 1e-9 * scale))
        return 0; /* (nearly) parallel */
    const double u = dot3(sv, h) / det;
    if (!(u > 1e-6 && u < 1 - 1e-6))
        return 0;
    double qv[3] = {sv[1] * e1[2] - sv[2] * e1[1], sv[2] * e1[0] - sv[0] * e1[2],
                    sv[0] * e1[1] - sv[1] * e1[0]};
    const double v = dot3(d, qv) / det;
    if (!(v > 1e-6 && u + v < 1 - 1e-6))
        return 0;
    const double f = dot3(e2, qv) / det; /* the crossing as a fraction of p -> q */
    return f > 1e-6 && f < 1 - 1e-3;
}

static int occ_hit(const occ_cache *oc, const bake_mesh *m, const float p[3], const float q[3])
{
    for (uint32_t i = 0; i < oc->n; i++)
        if (seg_crosses(m, oc->tri[i], p, q))
            return 1;
    return 0;
}

static void occ_add(occ_cache *oc, uint32_t tri)
{
    for (uint32_t i = 0; i < oc->n; i++)
        if (oc->tri[i] == tri)
            return;
    if (oc->n < OCC_N)
        oc->n++;
    memmove(&oc->tri[1], &oc->tri[0], (oc->n - 1) * sizeof oc->tri[0]);
    oc->tri[0] = tri;
}

/* Learn the triangle that stops p -> q (known to be occluded). */
static void occ_learn(occ_cache *oc, const lux_rt *rt, const float p[3], const float q[3])
{
    double d[3] = {(double)q[0] - p[0], (double)q[1] - p[1], (double)q[2] - p[2]};
    const double len = sqrt(dot3(d, d));
    if (!(len > 1e-6))
        return;
    float dir[3] = {(float)(d[0] / len), (float)(d[1] / len), (float)(d[2] / len)}, th;
    uint32_t tri;
    if (rt_intersect(rt, p, dir, (float)len, &th, &tri))
        occ_add(oc, tri);
}

/* The corner of box nd numbered c (bit k: hi along k); 0 when it repeats a lower one. */
static int lt_corner(const lt_node *nd, int c, float q[3])
{
    for (int k = 0; k < 3; k++) {
        const int up = (c >> k) & 1;
        if (up && nd->hi[k] == nd->lo[k])
            return 0;
        q[k] = up ? nd->hi[k] : nd->lo[k];
    }
    return 1;
}

/* 1 when one triangle of the cache stops the segments to every corner of box nd. */
static int lt_cached_shadow(const occ_cache *oc, const bake_mesh *m, const lt_node *nd,
                            const float p[3])
{
    for (uint32_t i = 0; i < oc->n; i++) {
        int all = 1;
        for (int c = 0; c < 8 && all; c++) {
            float q[3];
            if (lt_corner(nd, c, q) && !seg_crosses(m, oc->tri[i], p, q))
                all = 0;
        }
        if (all)
            return 1;
    }
    return 0;
}

/* 1 when the rays from p to every corner of box nd stop at one triangle, short of the
 * corner by more than the margin rt_occluded leaves at a segment's end. */
static int lt_shadowed(const lux_rt *rt, const lt_node *nd, const float p[3], occ_cache *oc)
{
    uint32_t tri0 = UINT32_MAX;
    for (int c = 0; c < 8; c++) {
        float q[3], dir[3];
        if (!lt_corner(nd, c, q))
            continue;
        double d[3] = {(double)q[0] - p[0], (double)q[1] - p[1], (double)q[2] - p[2]};
        const double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (!(len > 1e-6))
            return 0;
        for (int k = 0; k < 3; k++)
            dir[k] = (float)(d[k] / len);
        float th;
        uint32_t tri;
        if (!rt_intersect(rt, p, dir, (float)(len * (1.0 - 1e-3)), &th, &tri))
            return 0;
        if (tri0 == UINT32_MAX)
            occ_add(oc, tri);
        else if (tri != tri0)
            return 0;
        tri0 = tri;
    }
    return 1;
}

static int sees_light(const lux_rt *rt, const bake_mesh *m, const cache_opts *o,
                      const light_tree *t, int32_t *stack, occ_cache *oc, const float p[3],
                      const double n[3], double sg, double eps)
{
    if (t->nnode == 0)
        return 0;
    uint32_t sn = 0;
    stack[sn++] = 0;
    while (sn > 0) {
        const lt_node *nd = &t->node[stack[--sn]];
        double front = -INFINITY; /* the largest front distance over the box's corners */
        for (int c = 0; c < 8; c++) {
            double dd = 0;
            for (int k = 0; k < 3; k++)
                dd += ((double)(((c >> k) & 1) ? nd->hi[k] : nd->lo[k]) - p[k]) * n[k];
            front = fmax(front, sg * dd);
        }
        if (!(front > eps * (1.0 - 1e-9)))
            continue; /* no light of it in front: the reference skips them all */
        if (lt_cached_shadow(oc, m, nd, p))
            continue;
        if (nd->kid[0] < 0) {
            for (uint32_t i = nd->first; i < nd->first + nd->count; i++) {
                const float *q = &o->lights[3 * (size_t)t->idx[i]];
                double dd = sg * ((q[0] - p[0]) * n[0] + (q[1] - p[1]) * n[1] +
                                  (q[2] - p[2]) * n[2]);
                if (!(dd > eps) || occ_hit(oc, m, p, q))
                    continue;
                if (!rt_occluded(rt, p, q))
                    return 1;
                occ_learn(oc, rt, p, q);
            }
            continue;
        }
        if (lt_shadowed(rt, nd, p, oc))
            continue;
        stack[sn++] = nd->kid[1];
        stack[sn++] = nd->kid[0];
    }
    return 0;
}

#define SEED_CHUNK 64u /* sides per work item of the side test */

/* The side test over the sides, shared by its threads. Each side draws its probe points
 * from a stream of its own and each work item starts with an empty occluder cache (which
 * only saves traces: the answer is the reference's either way), so which thread tests a
 * side changes nothing: the result is the same for any thread count. */
typedef struct seed_ctx {
    const bake_mesh *m;
    const lux_rt *rt;
    const cache_opts *o;
    const light_tree *lt;
    int brute;
    double eps;
    uint32_t nside;
    uint8_t *kept;
    float *entry;
    atomic_uint next;
    atomic_int oom;
} seed_ctx;

static void seed_chunk(seed_ctx *c, uint32_t b, uint32_t e, int32_t *stack)
{
    const bake_mesh *m = c->m;
    const double eps = c->eps;
    occ_cache oc;
    memset(&oc, 0, sizeof oc);
    for (uint32_t s = b; s < e; s++) {
        const float *v0, *v1, *v2;
        double n[3], area;
        tri_geom(m, s / 2, &v0, &v1, &v2, n, &area);
        const double sg = (s & 1) ? -1.0 : 1.0;
        bake_rng rng = rng_stream(c->o->seed, (0x5153ull << 32) | s); /* this side's */
        int lit = 0;
        for (int pr = 0; pr < SIDE_PROBES && !lit; pr++) {
            float p[3];
            if (pr == 0) {
                tri_point(v0, v1, v2, 4.0 / 9.0, 0.5, p); /* the centroid */
            } else {
                const double u = rng_uniform(&rng);
                tri_point(v0, v1, v2, u, rng_uniform(&rng), p);
            }
            for (int k = 0; k < 3; k++)
                p[k] = (float)(p[k] + sg * eps * n[k]);
            lit = c->brute ? sees_light_brute(c->rt, c->o, p, n, sg, eps)
                           : sees_light(c->rt, m, c->o, c->lt, stack, &oc, p, n, sg, eps);
            if (lit)
                memcpy(&c->entry[3 * (size_t)s], p, sizeof p);
        }
        if (lit)
            c->kept[s] = 2; /* 2: a luminaire sees it; 1: reached by the flood */
    }
}

static void *seed_thread(void *arg)
{
    seed_ctx *c = arg;
    int32_t *stack = malloc((2 * (size_t)c->o->nlights + 2) * sizeof *stack);
    if (stack == NULL) {
        atomic_store(&c->oom, 1);
        return NULL;
    }
    for (;;) {
        const uint32_t b = atomic_fetch_add(&c->next, SEED_CHUNK);
        if (b >= c->nside)
            break;
        seed_chunk(c, b, b + SEED_CHUNK < c->nside ? b + SEED_CHUNK : c->nside, stack);
    }
    free(stack);
    return NULL;
}

/* Which triangle sides can light reach? Seeds: sides with a luminaire point in front of
 * them and a clear line from one of a few probe points on them (tested on o->threads
 * threads). Then a flood: probe rays from every reached side mark the side they hit (the
 * one facing the ray). Sides never reached (outer faces of a closed room, the inside of a
 * closed slab) get no caches. A side is entered at one point (the probe point that saw a
 * luminaire, the point a flood ray hit) and floods only from the points of it reachable
 * from there without crossing geometry: a ray slipping through a slot onto the part of a face that sticks out of a
 * closed box (office-renderpark's window sill) opens the outside of that part, not the
 * inside of the box. */
static lux_status reach_sides(const bake_mesh *m, const lux_rt *rt, const cache_opts *o,
                              double eps, double cover_h, bake_rng *rng, uint8_t *kept)
{
    const uint32_t nside = 2 * m->ntris;
    uint32_t *queue = malloc((size_t)nside * sizeof *queue);
    float *entry = malloc((size_t)nside * 3 * sizeof *entry);
    /* a few lights: asking each is cheaper than the tree's corner rays */
    const int brute = o->brute_seeds || o->nlights <= SEED_TREE_MIN;
    light_tree lt;
    memset(&lt, 0, sizeof lt);
    if (queue == NULL || entry == NULL ||
        (!brute && lt_build(&lt, o->lights, o->nlights) != LUX_OK)) {
        free(queue);
        free(entry);
        return LUX_ENOMEM;
    }
    seed_ctx sc;
    memset(&sc, 0, sizeof sc);
    sc.m = m;
    sc.rt = rt;
    sc.o = o;
    sc.lt = &lt;
    sc.brute = brute;
    sc.eps = eps;
    sc.nside = nside;
    sc.kept = kept;
    sc.entry = entry;
    atomic_init(&sc.next, 0);
    atomic_init(&sc.oom, 0);
    enum { MAXT = 64 };
    pthread_t tid[MAXT];
    const int nt = o->threads < 1 ? 1 : o->threads > MAXT ? MAXT : o->threads;
    int started = 0;
    for (int t = 1; t < nt; t++) { /* this thread is the first */
        if (pthread_create(&tid[started], NULL, seed_thread, &sc) != 0)
            break;
        started++;
    }
    seed_thread(&sc);
    for (int t = 0; t < started; t++)
        pthread_join(tid[t], NULL);
    lt_free(&lt);
    if (atomic_load(&sc.oom)) {
        free(queue);
        free(entry);
        return LUX_ENOMEM;
    }
    uint32_t qn = 0;
    for (uint32_t s = 0; s < nside; s++) /* the seeds in side order, as one thread has them */
        if (kept[s] == 2)
            queue[qn++] = s;
    const double sp2 = o->spacing * o->spacing;
    for (uint32_t qi = 0; qi < qn; qi++) {
        const uint32_t s = queue[qi];
        const float *v0, *v1, *v2;
        double n[3], area, tx[3], bx[3];
        tri_geom(m, s / 2, &v0, &v1, &v2, n, &area);
        const double sg = (s & 1) ? -1.0 : 1.0;
        for (int k = 0; k < 3; k++)
            n[k] *= sg;
        geom_basis(n, tx, bx);
        double want = 64.0 * area / sp2;
        int nr = want < 16 ? 16 : want > 512 ? 512 : (int)want;
        for (int r = 0; r < nr; r++) {
            float p[3], dir[3];
            tri_point(v0, v1, v2, rng_uniform(rng), rng_uniform(rng), p);
            double u1 = rng_uniform(rng), u2 = rng_uniform(rng);
            geom_cosine_dir(n, tx, bx, u1, u2, dir);
            for (int k = 0; k < 3; k++)
                p[k] = (float)(p[k] + eps * n[k]);
            float th, nf[3] = {(float)n[0], (float)n[1], (float)n[2]};
            uint32_t hit;
            if (rt_occluded(rt, &entry[3 * (size_t)s], p))
                continue; /* not reachable from where light entered this side */
            /* a point right under something (a wall behind a painting) opens no side */
            if (rt_intersect(rt, p, nf, (float)cover_h, &th, &hit))
                continue;
            uint32_t hs;
            double sn[3];
            if (!trace_side(m, rt, p, dir, &th, &hs, sn))
                continue;
            if (!kept[hs]) {
                kept[hs] = 1;
                for (int k = 0; k < 3; k++) /* entered here, just off the side hit */
                    entry[3 * (size_t)hs + (size_t)k] =
                        (float)(p[k] + (double)dir[k] * th + eps * sn[k]);
                queue[qn++] = hs;
            }
        }
    }
    free(queue);
    free(entry);
    return LUX_OK;
}

/* [material] sides = overrides on the flood's decision (see cache_opts). */
static void apply_sides(const bake_mesh *m, const uint8_t *sides, uint8_t *kept)
{
    if (sides == NULL)
        return;
    for (uint32_t t = 0; t < m->ntris; t++) {
        const uint32_t front = winding_is_side0(m, t) ? 0u : 1u; /* the winding's side */
        uint8_t want = sides[m->tri_surface[t]], *f = &kept[2 * t + front],
                *b = &kept[2 * t + 1 - front];
        if (want == 2) {
            *f = *f ? *f : 1;
            *b = *b ? *b : 1;
        } else if (want == 1) {
            int back = *b > *f; /* the side a luminaire sees, else the one reached */
            *f = back ? 0 : (*f ? *f : 1);
            *b = back ? *b : 0;
        }
    }
}

/* Is candidate point p (normal n) covered: does the ray along n hit geometry within h (a
 * rug on it, a poster or a painting against it), or does that ray from a point h/2 beside
 * it hit a parallel surface that close (the point lies at the edge of a layer, where the
 * layer's rim would shadow it and smear a dark cache over the floor beside)? A point
 * beside a wall or under a table is not: its normal ray runs free. *parallel: the layer
 * found is parallel to this surface (a coplanar overlap, not a corner or a leg). */
static int covered(const bake_mesh *m, const lux_rt *rt, const float p[3], const float n[3],
                   double eps, double h, int *parallel)
{
    double nd[3] = {n[0], n[1], n[2]}, tx[3], bx[3];
    geom_basis(nd, tx, bx);
    *parallel = 0;
    for (int q = 0; q < 5; q++) {
        static const double off[5][2] = {{0, 0}, {1, 0}, {-1, 0}, {0, 1}, {0, -1}};
        float org[3], th;
        uint32_t hit;
        for (int k = 0; k < 3; k++)
            org[k] = (float)(p[k] + eps * n[k] + 0.5 * h * (off[q][0] * tx[k] + off[q][1] * bx[k]));
        if (!rt_intersect(rt, org, n, (float)h, &th, &hit))
            continue;
        const float *w0, *w1, *w2;
        double hn[3], ha;
        tri_geom(m, hit, &w0, &w1, &w2, hn, &ha);
        *parallel = fabs(dot3(hn, nd)) > 0.985;
        if (q == 0 || *parallel)
            return 1;
    }
    return 0;
}

/* Is candidate point p (normal n) in a pocket the flood never entered: of 8 fixed rays
 * over its hemisphere, do more hit sides no light reaches (kept[] 0) than sides it does,
 * at least 3 of them? The foot of a chair leg below the floor it stands in, the inside of
 * a box a slot lets one ray into: a cache there is dark and would darken the lit part of
 * its face around it. Rays that leave the model count for neither. */
static int enclosed(const bake_mesh *m, const lux_rt *rt, const uint8_t *kept, const float p[3],
                    const float n[3], double eps)
{
    double nd[3] = {n[0], n[1], n[2]}, tx[3], bx[3];
    geom_basis(nd, tx, bx);
    int open = 0, shut = 0;
    for (int q = 0; q < 8; q++) {
        float org[3], dir[3], th;
        uint32_t hs;
        double sn[3], u2 = q * 0.618034 + 0.3;
        geom_cosine_dir(nd, tx, bx, (q + 0.5) / 8.0, u2 - floor(u2), dir);
        for (int k = 0; k < 3; k++)
            org[k] = (float)(p[k] + eps * n[k]);
        if (!trace_side(m, rt, org, dir, &th, &hs, sn))
            continue;
        if (kept[hs])
            open++;
        else
            shut++;
        const int left = 7 - q; /* rays still to trace: stop once the answer is known */
        if (shut + left < 3 || shut + left <= open)
            return 0;
    }
    return shut >= 3 && shut > open;
}

/* 1 when some cache of part `part` in h (cpart: the caches' parts) reaches point x (normal
 * nx) with radius r. */
static int reached(const cache_hash *h, const lux_cache *c, const uint32_t *cpart,
                   uint32_t part, const float x[3], const float nx[3], double r)
{
    int32_t cc[3];
    cache_hash_cell(h, x, cc);
    const int reach = (int)ceil(r / h->cell);
    for (int dz = -reach; dz <= reach; dz++)
        for (int dy = -reach; dy <= reach; dy++)
            for (int dx = -reach; dx <= reach; dx++) {
                int32_t q[3] = {cc[0] + dx, cc[1] + dy, cc[2] + dz};
                for (int32_t j = cache_hash_first(h, q); j >= 0; j = h->next[j]) {
                    if (cpart[j] != part)
                        continue;
                    lux_cache t = c[j];
                    t.r = (float)r;
                    if (interp_weight_on(&t, cpart[j], part, x, nx) > 0)
                        return 1;
                }
            }
    return 0;
}

/* Every kept side must be lit where it shows: at the points of a lattice over it (its
 * corners pulled a tenth towards the centroid, points at most half a radius apart along
 * its longest edge) some cache of its surface on that side must reach (the faces of a thin
 * table leg, a window sill 5 cm deep and 4.5 m long). A point no cache reaches, that
 * nothing covers and no pocket encloses, gets a cache. Returns how many were added, at
 * most cap - *n. */
static uint32_t cover_sides(const bake_mesh *m, const lux_rt *rt, const uint8_t *kept,
                            const double *cdf, lux_cache *c, uint32_t *cpart, uint32_t *n,
                            uint32_t cap, cache_hash *h, double sp, double r, double eps)
{
    uint32_t added = 0;
    const double cover_h = cover_height(sp);
    for (uint32_t side = 0; side < 2 * m->ntris; side++) {
        if (!(cdf[side] - (side ? cdf[side - 1] : 0) > 0))
            continue; /* not kept */
        const float *v[3];
        double nn[3], ar, longest = 0;
        tri_geom(m, side / 2, &v[0], &v[1], &v[2], nn, &ar);
        for (int e = 0; e < 3; e++) {
            const float *a = v[e], *b = v[(e + 1) % 3];
            double l2 = 0;
            for (int k = 0; k < 3; k++)
                l2 += ((double)a[k] - b[k]) * ((double)a[k] - b[k]);
            longest = fmax(longest, sqrt(l2));
        }
        const int N = (int)fmin(64.0, fmax(1.0, ceil(longest / (0.5 * r))));
        const double sg = (side & 1) ? -1.0 : 1.0;
        const uint32_t surf = m->tri_surface[side / 2];
        for (int i = 0; i <= N; i++)
            for (int j = 0; i + j <= N; j++) {
                if (*n >= cap)
                    return added;
                float x[3], nx[3];
                const double b0 = (double)i / N, b1 = (double)j / N, b2 = 1.0 - b0 - b1;
                for (int k = 0; k < 3; k++) {
                    double cen = (v[0][k] + v[1][k] + v[2][k]) / 3.0;
                    double pt = b0 * v[0][k] + b1 * v[1][k] + b2 * v[2][k];
                    x[k] = (float)(0.9 * pt + 0.1 * cen);
                    nx[k] = (float)(sg * nn[k]);
                }
                int par;
                if (reached(h, c, cpart, m->tri_part[side / 2], x, nx, r) ||
                    covered(m, rt, x, nx, eps, cover_h, &par) || enclosed(m, rt, kept, x, nx, eps))
                    continue;
                memset(&c[*n], 0, sizeof c[*n]);
                memcpy(c[*n].p, x, sizeof x);
                memcpy(c[*n].n, nx, sizeof nx);
                c[*n].surface = surf;
                cpart[*n] = m->tri_part[side / 2];
                cache_hash_insert(h, *n, x);
                (*n)++;
                added++;
            }
    }
    return added;
}

/* Keep the candidates of cs[0..*nc) that nothing covers (covered()) and that no pocket
 * encloses (enclosed()), in order; count the dropped ones and the triangles where a
 * parallel layer covers them into out. */
static lux_status drop_covered(const bake_mesh *m, const lux_rt *rt, const uint8_t *kept,
                               cand *cs, uint32_t *nc, double eps, double h, cache_set *out)
{
    uint8_t *copl = calloc(m->ntris ? m->ntris : 1, 1);
    if (copl == NULL)
        return LUX_ENOMEM;
    uint32_t nkeep = 0;
    for (uint32_t i = 0; i < *nc; i++) {
        int par;
        if (covered(m, rt, cs[i].p, cs[i].n, eps, h, &par)) {
            out->covered++;
            if (par && !copl[cs[i].tri / 2]) {
                copl[cs[i].tri / 2] = 1;
                out->coplanar_tris++;
            }
            continue;
        }
        if (enclosed(m, rt, kept, cs[i].p, cs[i].n, eps)) {
            out->covered++;
            continue;
        }
        cs[nkeep++] = cs[i];
    }
    free(copl);
    *nc = nkeep;
    return LUX_OK;
}

/* The parts of m's triangles, and with caches c (n of them) theirs, through parts_build
 * on a venue view of the mesh: the loader's computation, so bake and runtime agree. */
static lux_status mesh_parts(const bake_mesh *m, const lux_cache *c, uint32_t n,
                             uint32_t *tri_part, uint32_t *cache_part)
{
    lux_venue v;
    memset(&v, 0, sizeof v);
    v.nverts = m->nverts, v.verts = m->verts, v.ntris = m->ntris, v.tris = m->tris;
    v.tri_surface = m->tri_surface, v.nsurfaces = m->nsurfaces, v.surfaces = m->surfaces;
    v.ncaches = n, v.caches = (lux_cache *)(uintptr_t)c;
    size_t b = parts_scratch_bytes(m->nverts, m->ntris, n);
    void *mem = b ? malloc(b) : NULL;
    lux_status s = mem ? parts_build(&v, tri_part, cache_part, mem, b) : LUX_ENOMEM;
    free(mem);
    return s;
}

lux_status caches_mesh_parts(bake_mesh *m)
{
    double t0 = wall_s();
    free(m->tri_part);
    m->tri_part = malloc((m->ntris ? m->ntris : 1) * sizeof *m->tri_part);
    lux_status s = m->tri_part ? mesh_parts(m, NULL, 0, m->tri_part, NULL) : LUX_ENOMEM;
    m->parts_s = wall_s() - t0;
    return s;
}

/* The caches' reach (core/interp.h): LUX_REACH_DIRS rays a cache in its tangent plane,
 * from its centre lifted by the cover height along its normal (clear of the surface and
 * of a rug or poster lying on it, which the covered test handles), out to its radius. */
static lux_status reach_probes(const lux_rt *rt, cache_set *out, double lift)
{
    out->reach = malloc((size_t)(out->n ? out->n : 1) * LUX_REACH_DIRS);
    if (out->reach == NULL)
        return LUX_ENOMEM;
    for (uint32_t i = 0; i < out->n; i++) {
        const lux_cache *c = &out->c[i];
        double t1[3], t2[3];
        interp_reach_frame(c->n, t1, t2);
        float org[3];
        for (int k = 0; k < 3; k++)
            org[k] = (float)((double)c->p[k] + lift * c->n[k]);
        for (int j = 0; j < LUX_REACH_DIRS; j++) {
            float dir[3], t = 0;
            uint32_t tri;
            double dj[3];
            interp_reach_dir(t1, t2, j, dj);
            for (int k = 0; k < 3; k++)
                dir[k] = (float)dj[k];
            int hit = rt_intersect(rt, org, dir, c->r, &t, &tri);
            out->reach[(size_t)i * LUX_REACH_DIRS + (size_t)j] =
                interp_reach_code(hit ? (double)t : INFINITY, (double)c->r);
        }
    }
    return LUX_OK;
}

void caches_free(cache_set *s)
{
    free(s->c);
    free(s->area);
    free(s->part);
    free(s->reach);
    memset(s, 0, sizeof *s);
}

/* What caches_place's steps share: the scratch arrays (freed by placer_free) and what
 * one step hands the next. */
typedef struct {
    const bake_mesh *m;
    const lux_rt *rt;
    const cache_opts *o;
    double sp, rf, eps;
    uint32_t nside;   /* two sides per triangle */
    uint8_t *kept;    /* per side: it gets caches */
    double *cdf;      /* cumulative area over kept sides */
    double total;     /* kept area */
    cand *cs;         /* candidate points */
    uint32_t nc, nc_all;
    lux_cache *c;     /* the caches, cap of them */
    float *area;
    uint32_t *cpart;  /* each cache's part while placing */
    uint8_t *has;     /* per surface: it has a cache */
    uint32_t n, cap;
    cache_hash h;
} placer;

static void placer_free(placer *pl)
{
    free(pl->kept);
    free(pl->cdf);
    free(pl->cs);
    free(pl->c);
    free(pl->area);
    free(pl->cpart);
    free(pl->has);
    cache_hash_free(&pl->h);
    memset(pl, 0, sizeof *pl);
}

/* 1. which sides of which triangles get caches; cumulative area over kept sides */
static lux_status choose_sides(placer *pl, cache_set *out, lux_diag *d)
{
    const bake_mesh *m = pl->m;
    const uint32_t nside = pl->nside;
    pl->cdf = malloc((size_t)nside * sizeof *pl->cdf);
    if (pl->cdf == NULL)
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory");
    bake_rng rng_reach = rng_stream(pl->o->seed, 0x5152);
    double t0 = wall_s();
    uint8_t *kept = pl->kept = calloc(nside, 1);
    if (kept == NULL ||
        reach_sides(m, pl->rt, pl->o, pl->eps, cover_height(pl->sp), &rng_reach, kept) != LUX_OK)
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory");
    apply_sides(m, pl->o->sides, kept);
    out->decide_s += wall_s() - t0;
    for (uint32_t t = 0; t < m->ntris; t++) {
        const int front = winding_is_side0(m, t) ? 0 : 1; /* the winding's side */
        out->faces_flipped += !kept[2 * t + (uint32_t)front] && kept[2 * t + 1 - (uint32_t)front];
        out->faces_two_sided += kept[2 * t] && kept[2 * t + 1];
    }
    double total = 0;
    for (uint32_t s = 0; s < nside; s++) {
        const float *v0, *v1, *v2;
        double n[3], area;
        tri_geom(m, s / 2, &v0, &v1, &v2, n, &area);
        if (kept[s]) {
            total += area;
            out->sides_kept++;
        } else {
            out->sides_dropped++;
        }
        pl->cdf[s] = total;
    }
    pl->total = total;
    if (!(total > 0))
        return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                            "no surface can receive light: no luminaire in front of any "
                            "triangle and nothing to reflect from");
    return LUX_OK;
}

/* 2. candidates, area-proportional (stratified in the cdf), then shuffled */
static lux_status draw_candidates(placer *pl, double over, lux_diag *d)
{
    const bake_mesh *m = pl->m;
    const double total = pl->total;
    bake_rng rng = rng_stream(pl->o->seed, 0x5151);
    double want = ceil(over * total / (pl->sp * pl->sp));
    uint32_t nc = want > MAX_CANDIDATES ? MAX_CANDIDATES : (uint32_t)want;
    if (nc < 64)
        nc = 64;
    cand *cs = pl->cs = malloc((size_t)nc * sizeof *cs);
    if (cs == NULL)
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory for %u candidates", nc);
    pl->nc = nc;
    for (uint32_t i = 0; i < nc; i++) {
        double target = (i + rng_uniform(&rng)) / nc * total;
        uint32_t lo = 0, hi = pl->nside - 1;
        while (lo < hi) {
            uint32_t mid = lo + (hi - lo) / 2;
            if (pl->cdf[mid] > target)
                hi = mid;
            else
                lo = mid + 1;
        }
        const float *v0, *v1, *v2;
        double n[3], area;
        tri_geom(m, lo / 2, &v0, &v1, &v2, n, &area);
        double sg = (lo & 1) ? -1.0 : 1.0;
        tri_point(v0, v1, v2, rng_uniform(&rng), rng_uniform(&rng), cs[i].p);
        for (int k = 0; k < 3; k++)
            cs[i].n[k] = (float)(sg * n[k]);
        cs[i].tri = lo;
    }
    /* stratified order follows the cdf; shuffle so acceptance is not biased along it */
    for (uint32_t i = nc - 1; i > 0; i--) {
        uint32_t j = (uint32_t)(rng_next(&rng) % (i + 1));
        cand t = cs[i];
        cs[i] = cs[j];
        cs[j] = t;
    }
    return LUX_OK;
}

/* 3. dart throwing under D among the caches of one surface; at most nc caches plus
 * one per surface */
static void throw_darts(placer *pl)
{
    const bake_mesh *m = pl->m;
    const cand *cs = pl->cs;
    lux_cache *c = pl->c;
    cache_hash *h = &pl->h;
    uint32_t n = 0;
    for (uint32_t i = 0; i < pl->nc && pl->has; i++) {
        int32_t cc[3];
        cache_hash_cell(h, cs[i].p, cc);
        int ok = 1;
        for (int dz = -1; dz <= 1 && ok; dz++)
            for (int dy = -1; dy <= 1 && ok; dy++)
                for (int dx = -1; dx <= 1 && ok; dx++) {
                    int32_t q[3] = {cc[0] + dx, cc[1] + dy, cc[2] + dz};
                    for (int32_t j = cache_hash_first(h, q); j >= 0; j = h->next[j])
                        if (pl->cpart[j] == m->tri_part[cs[i].tri / 2] &&
                            cache_sym_dist(c[j].p, c[j].n, cs[i].p, cs[i].n) < pl->sp) {
                            ok = 0;
                            break;
                        }
                }
        if (!ok)
            continue;
        uint32_t tri = cs[i].tri / 2, surf = m->tri_surface[tri];
        memcpy(c[n].p, cs[i].p, sizeof c[n].p);
        memcpy(c[n].n, cs[i].n, sizeof c[n].n);
        c[n].surface = surf;
        pl->cpart[n] = m->tri_part[tri];
        pl->has[surf] = 1;
        cache_hash_insert(h, n, c[n].p);
        n++;
    }
    pl->n = n;
}

/* 4. every surface with area above a small threshold gets one cache: at the centroid
 * of its largest kept triangle side */
static void force_surfaces(placer *pl, cache_set *out)
{
    const bake_mesh *m = pl->m;
    lux_cache *c = pl->c;
    const double min_area = fmin(1e-4, 1e-2 * pl->sp * pl->sp);
    for (uint32_t s = 0; s < m->nsurfaces && pl->has; s++) {
        if (pl->has[s] || !(m->surfaces[s].area > min_area))
            continue;
        double best = 0;
        uint32_t bs = UINT32_MAX;
        for (uint32_t side = 0; side < pl->nside; side++) {
            if (m->tri_surface[side / 2] != s)
                continue;
            double a = pl->cdf[side] - (side ? pl->cdf[side - 1] : 0);
            if (a > best) {
                best = a;
                bs = side;
            }
        }
        if (bs == UINT32_MAX)
            continue; /* no side of it can receive light */
        const float *v0, *v1, *v2;
        double nn[3], ar;
        tri_geom(m, bs / 2, &v0, &v1, &v2, nn, &ar);
        double sg = (bs & 1) ? -1.0 : 1.0;
        const uint32_t n = pl->n;
        for (int k = 0; k < 3; k++) {
            c[n].p[k] = (v0[k] + v1[k] + v2[k]) / 3.0f;
            c[n].n[k] = (float)(sg * nn[k]);
        }
        c[n].surface = s;
        pl->cpart[n] = m->tri_part[bs / 2];
        cache_hash_insert(&pl->h, n, c[n].p);
        pl->n++;
        out->forced++;
    }
}

/* 5. each candidate's area to the cache that interpolates it most (nearest under D
 * when no kernel reaches it); pl->h holds the caches in cells of their radius */
static void assign_areas(placer *pl)
{
    const cand *cs = pl->cs;
    const lux_cache *c = pl->c;
    const cache_hash *h = &pl->h;
    const double per = pl->total / pl->nc_all;
    for (uint32_t i = 0; i < pl->nc; i++) {
        int32_t cc[3];
        cache_hash_cell(h, cs[i].p, cc);
        double bw = 0, bd = INFINITY;
        int32_t bi = -1, bdi = -1;
        for (int dz = -1; dz <= 1; dz++)
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++) {
                    int32_t q[3] = {cc[0] + dx, cc[1] + dy, cc[2] + dz}, qc[3];
                    for (int32_t j = cache_hash_first(h, q); j >= 0; j = h->next[j]) {
                        cache_hash_cell(h, c[j].p, qc);
                        if (qc[0] != q[0] || qc[1] != q[1] || qc[2] != q[2])
                            continue;
                        double w = interp_weight(&c[j], cs[i].p, cs[i].n);
                        if (w > bw) {
                            bw = w;
                            bi = j;
                        }
                        double ds = cache_sym_dist(c[j].p, c[j].n, cs[i].p, cs[i].n);
                        if (ds < bd) {
                            bd = ds;
                            bdi = j;
                        }
                    }
                }
        if (bi < 0)
            bi = bdi;
        if (bi >= 0)
            pl->area[bi] += (float)per;
    }
}

/* The caches' parts and reach, once out holds them (freed here on failure). */
static lux_status finish_caches(const bake_mesh *m, const lux_rt *rt, double sp,
                                cache_set *out, lux_diag *d)
{
    double t0 = wall_s();
    uint32_t *tp = malloc((m->ntris ? m->ntris : 1) * sizeof *tp);
    out->part = malloc((out->n ? out->n : 1) * sizeof *out->part);
    lux_status st = tp && out->part ? mesh_parts(m, out->c, out->n, tp, out->part) : LUX_ENOMEM;
    free(tp);
    out->decide_s += wall_s() - t0;
    if (st != LUX_OK) {
        caches_free(out);
        return lux_diag_set(d, st, 0, NULL, "out of memory for the caches' parts");
    }
    t0 = wall_s();
    st = reach_probes(rt, out, cover_height(sp));
    out->reach_s = wall_s() - t0;
    if (st != LUX_OK) {
        caches_free(out);
        return lux_diag_set(d, st, 0, NULL, "out of memory for the caches' reach");
    }
    return LUX_OK;
}

lux_status caches_place(const bake_mesh *m, const lux_rt *rt, const cache_opts *o,
                        cache_set *out, lux_diag *d)
{
    memset(out, 0, sizeof *out);
    if (!(o->spacing > 0))
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "cache spacing must be positive");
    placer pl;
    memset(&pl, 0, sizeof pl);
    pl.m = m;
    pl.rt = rt;
    pl.o = o;
    pl.sp = o->spacing;
    pl.rf = o->radius_factor > 0 ? o->radius_factor : 1.5;
    const double over = o->oversample > 0 ? o->oversample : 8.0;
    double diag = 0;
    for (int k = 0; k < 3; k++)
        diag += ((double)m->hi[k] - m->lo[k]) * ((double)m->hi[k] - m->lo[k]);
    pl.eps = fmax(1e-5, 1e-4 * sqrt(diag)); /* as transfer.c */
    pl.nside = 2 * m->ntris;
    const double sp = pl.sp, rf = pl.rf;
    lux_status st = choose_sides(&pl, out, d);
    if (st == LUX_OK)
        st = draw_candidates(&pl, over, d);
    if (st != LUX_OK) {
        placer_free(&pl);
        return st;
    }

    /* 2b. drop covered candidates (under a rug, behind a poster) */
    pl.nc_all = pl.nc; /* each candidate stands for total / nc_all of the area */
    double t0 = wall_s();
    if (drop_covered(m, rt, pl.kept, pl.cs, &pl.nc, pl.eps, cover_height(sp), out) != LUX_OK) {
        placer_free(&pl);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory");
    }
    out->decide_s += wall_s() - t0;

    pl.cap = pl.nc + m->nsurfaces + 4 * pl.nside;
    pl.c = calloc(pl.cap, sizeof *pl.c);
    pl.area = calloc(pl.cap, sizeof *pl.area);
    pl.cpart = calloc(pl.cap, sizeof *pl.cpart);
    st = cache_hash_init(&pl.h, (float)sp, pl.cap);
    if (pl.c == NULL || pl.area == NULL || pl.cpart == NULL || st != LUX_OK) {
        placer_free(&pl);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory");
    }
    pl.has = calloc(m->nsurfaces ? m->nsurfaces : 1, 1);
    throw_darts(&pl);
    force_surfaces(&pl, out);
    t0 = wall_s();
    out->forced += cover_sides(m, rt, pl.kept, pl.cdf, pl.c, pl.cpart, &pl.n, pl.cap, &pl.h, sp,
                               rf * sp, pl.eps);
    out->decide_s += wall_s() - t0;
    for (uint32_t i = 0; i < pl.n; i++) {
        pl.c[i].r = (float)(rf * sp);
        for (int k = 0; k < 3; k++)
            pl.c[i].rho[k] = m->surfaces[pl.c[i].surface].rho[k];
    }
    cache_hash_free(&pl.h);
    st = cache_hash_init(&pl.h, (float)(rf * sp), pl.n);
    if (st != LUX_OK) {
        placer_free(&pl);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory");
    }
    for (uint32_t i = 0; i < pl.n; i++)
        cache_hash_insert(&pl.h, i, pl.c[i].p);
    assign_areas(&pl);
    out->n = pl.n;
    out->c = pl.c;
    out->area = pl.area;
    pl.c = NULL; /* out owns them now */
    pl.area = NULL;
    placer_free(&pl);
    return finish_caches(m, rt, sp, out, d);
}
