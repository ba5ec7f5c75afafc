/* Cache placement's side test with many luminaires: the light tree (bake/caches.c) must
 * give the reference's answer, light for light, so the caches are the same, bit for bit,
 * as when every light is asked in turn, and the same for any thread count of the side
 * test. The scene
 * is written here: a closed room with a closed box, a pillar and a free-standing
 * partition in it, three bars of spots under the ceiling (some behind the partition) and
 * a bar above the roof outside (the roof's outer face is lit by those only). */
#include "harness.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "../bake/caches.h"
#include "../bake/import.h"
#include "../bake/rt.h"

static char dir[512];

/* Append the 12 triangles of box lo..hi (its 8 corners from vertex *nv + 1). */
static size_t put_box(char *o, size_t n, size_t cap, int *nv, const double lo[3],
                      const double hi[3])
{
    for (int c = 0; c < 8; c++)
        n += (size_t)snprintf(o + n, cap - n, "v %g %g %g\n", (c & 1) ? hi[0] : lo[0],
                              (c & 2) ? hi[1] : lo[1], (c & 4) ? hi[2] : lo[2]);
    static const int f[12][3] = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5},
                                 {0, 5, 1}, {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4},
                                 {1, 5, 7}, {1, 7, 3}};
    for (int t = 0; t < 12; t++)
        n += (size_t)snprintf(o + n, cap - n, "f %d %d %d\n", *nv + 1 + f[t][0],
                              *nv + 1 + f[t][1], *nv + 1 + f[t][2]);
    *nv += 8;
    return n;
}

static int place(const bake_mesh *m, const lux_rt *rt, const float *lights, uint32_t nl,
                 int brute, int threads, cache_set *cs)
{
    cache_opts o;
    memset(&o, 0, sizeof o);
    o.spacing = 0.5;
    o.seed = 11;
    o.lights = lights;
    o.nlights = nl;
    o.brute_seeds = brute;
    o.threads = threads;
    lux_diag d;
    memset(&d, 0, sizeof d);
    return caches_place(m, rt, &o, cs, &d) == LUX_OK;
}

static int same_caches(const cache_set *a, const cache_set *b)
{
    return a->n == b->n && a->sides_kept == b->sides_kept &&
           a->sides_dropped == b->sides_dropped && a->covered == b->covered &&
           memcmp(a->c, b->c, (size_t)a->n * sizeof *a->c) == 0 &&
           memcmp(a->area, b->area, (size_t)a->n * sizeof *a->area) == 0;
}

TEST(light_tree_places_the_reference_caches)
{
    static char obj[65536];
    size_t n = 0;
    int nv = 0;
    const double room_lo[3] = {0, 0, 0}, room_hi[3] = {12, 4, 8};
    const double box_lo[3] = {2, 0, 2}, box_hi[3] = {3.5, 0.8, 3};
    const double pil_lo[3] = {6, 0, 3.8}, pil_hi[3] = {6.4, 4, 4.2};
    n = put_box(obj, n, sizeof obj, &nv, room_lo, room_hi);
    n = put_box(obj, n, sizeof obj, &nv, box_lo, box_hi);
    n = put_box(obj, n, sizeof obj, &nv, pil_lo, pil_hi);
    /* the partition: a thin sheet from the floor to 3 m, x = 9, z 1..7, in 8 x 8 quads
     * (so the side test has several work items for its threads) */
    enum { PQ = 8 };
    for (int a = 0; a <= PQ; a++)
        for (int b = 0; b <= PQ; b++)
            n += (size_t)snprintf(obj + n, sizeof obj - n, "v 9 %g %g\n", 3.0 * a / PQ,
                                  1.0 + 6.0 * b / PQ);
    for (int a = 0; a < PQ; a++)
        for (int b = 0; b < PQ; b++) {
            const int v00 = nv + 1 + a * (PQ + 1) + b, v10 = v00 + PQ + 1;
            n += (size_t)snprintf(obj + n, sizeof obj - n, "f %d %d %d\nf %d %d %d\n", v00,
                                  v00 + 1, v10 + 1, v00, v10 + 1, v10);
        }
    nv += (PQ + 1) * (PQ + 1);
    th_put(dir, "room.obj", obj);
    char path[1024];
    snprintf(path, sizeof path, "%s/room.obj", dir);
    bake_mesh m;
    lux_diag d;
    memset(&m, 0, sizeof m);
    memset(&d, 0, sizeof d);
    if (import_model(path, 1.0, &m, &d) != LUX_OK) {
        FAIL(d.msg);
        return;
    }
    for (uint32_t q = 0; q < m.nsurfaces; q++)
        m.surfaces[q].owner = q;
    CHECK(caches_mesh_parts(&m) == LUX_OK);
    lux_rt rt;
    memset(&rt, 0, sizeof rt);
    CHECK(rt_embree_create(m.verts, m.nverts, m.tris, m.ntris, &rt, &d) == LUX_OK);

    /* three bars of 120 spots at 3.5 m (x 0.5 .. 11.5; the far ends behind the partition
     * from the room's west half), 60 above the roof; 420 > the tree's threshold */
    enum { NL = 420 };
    static float lights[3 * NL];
    for (int i = 0; i < NL; i++) {
        float *q = &lights[3 * i];
        if (i < 360) {
            q[0] = (float)(0.5 + 11.0 * (i % 120) / 119.0);
            q[1] = 3.5f;
            q[2] = (float)(2.0 + 2.0 * (i / 120));
        } else {
            q[0] = (float)(1.0 + 10.0 * (i - 360) / 59.0);
            q[1] = 5.0f;
            q[2] = 4.0f;
        }
    }
    cache_set ref, tree, tree3, ref2;
    memset(&ref, 0, sizeof ref);
    memset(&tree, 0, sizeof tree);
    memset(&tree3, 0, sizeof tree3);
    memset(&ref2, 0, sizeof ref2);
    CHECK(place(&m, &rt, lights, NL, 1, 1, &ref));
    CHECK(place(&m, &rt, lights, NL, 0, 1, &tree));
    /* the side test on threads: the same caches whatever their count */
    CHECK(place(&m, &rt, lights, NL, 0, 3, &tree3));
    CHECK(place(&m, &rt, lights, NL, 1, 2, &ref2));
    /* the scene decides something: the closed box's and pillar's insides and the room's
     * outer walls get nothing, the roof's outer face (lit from above) does */
    CHECK(ref.sides_dropped > 0 && ref.sides_kept > 0 && ref.n > 100);
    int roof = 0; /* caches on the room's top face, looking up, above the ceiling */
    for (uint32_t i = 0; i < ref.n; i++)
        roof += ref.c[i].p[1] > 3.99f && ref.c[i].n[1] > 0.99f;
    CHECK(roof > 0);
    CHECK(same_caches(&ref, &tree));
    CHECK(same_caches(&ref, &tree3));
    CHECK(same_caches(&ref, &ref2));
    printf("  %u caches, %u sides kept, %u dropped, %d on the roof\n", ref.n, ref.sides_kept,
           ref.sides_dropped, roof);
    caches_free(&ref);
    caches_free(&tree);
    caches_free(&tree3);
    caches_free(&ref2);
    rt_destroy(&rt);
    import_free(&m);
}

int main(void)
{
    th_scratch(dir, sizeof dir, "place");
    RUN(light_tree_places_the_reference_caches);
    return TEST_DONE();
}
