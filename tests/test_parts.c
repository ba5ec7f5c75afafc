/* core/parts: connected parts against models whose parts the test knows by construction:
 * a box whose every corner is a separate vertex (welding joins it into one part), two boxes
 * of one material touching along an edge (two parts), two floor panels of one material in
 * two groups sharing an edge (one part), stage panels meeting at a T-junction (one part)
 * and one a gap away (its own), a second material on the same corners (its own part),
 * caches on each (the part of the triangle under them), and the scratch bound. */
#include "harness.h"
#include "../core/parts.h"

#include <stdint.h>

enum { MAXV = 256, MAXT = 128 };
static float V[3 * MAXV];
static uint32_t T[3 * MAXT], TS[MAXT], nv, nt;

/* An axis-aligned box lo..hi of surface s: 12 triangles, each with its own 3 vertices (as
 * an export that does not share corners writes it). */
static uint32_t box(const float lo[3], const float hi[3], uint32_t s)
{
    static const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    uint32_t first = nt;
    for (int f = 0; f < 6; f++)
        for (int h = 0; h < 2; h++) {
            int c[3] = {q[f][0], q[f][1 + h], q[f][2 + h]};
            for (int k = 0; k < 3; k++) {
                for (int a = 0; a < 3; a++)
                    V[3 * nv + (uint32_t)a] = (c[k] >> a) & 1 ? hi[a] : lo[a];
                T[3 * nt + (uint32_t)k] = nv++;
            }
            TS[nt++] = s;
        }
    return first;
}

/* A quad x0..x1 by z0..z1 at y = 0, two triangles of surface s. */
static uint32_t quad(float x0, float x1, float z0, float z1, uint32_t s)
{
    const float p[4][3] = {{x0, 0, z0}, {x1, 0, z0}, {x1, 0, z1}, {x0, 0, z1}};
    static const int tri[2][3] = {{0, 1, 2}, {0, 2, 3}};
    uint32_t first = nt;
    for (int h = 0; h < 2; h++) {
        for (int k = 0; k < 3; k++) {
            memcpy(&V[3 * nv], p[tri[h][k]], sizeof p[0]);
            T[3 * nt + (uint32_t)k] = nv++;
        }
        TS[nt++] = s;
    }
    return first;
}

TEST(parts_follow_shared_edges_and_materials)
{
    nv = nt = 0;
    /* surfaces: 0 wood/desk, 1 wood/chair, 2 floor/a, 3 floor/b, 4 paint (own material),
       5 stage/up, 6 stage/left, 7 stage/right, 8 stage/apart */
    lux_surface su[9];
    memset(su, 0, sizeof su);
    const uint32_t owner[9] = {0, 0, 2, 2, 4, 5, 5, 5, 5};
    for (int i = 0; i < 9; i++)
        su[i].owner = owner[i];
    const float a0[3] = {1, 0, 1}, a1[3] = {3, 0.8f, 2}, b0[3] = {3, 0, 1}, b1[3] = {3.6f, 0.8f, 2};
    uint32_t ta = box(a0, a1, 0), tb = box(b0, b1, 1);
    uint32_t f1 = quad(0, 2, 3, 4, 2), f2 = quad(2, 4, 3, 4, 3); /* share the edge x = 2 */
    uint32_t pq = quad(0, 2, 3, 4, 4); /* the same corners as f1, another material */
    /* stage panels meeting at a T-junction: up x 10..14, z 0..1; left and right x 10..12 and
       12..14, z 1..2 (their edges lie along up's one edge); apart: z 2.5..3, a gap away */
    uint32_t s1 = quad(10, 14, 0, 1, 5), s2 = quad(10, 12, 1, 2, 6), s3 = quad(12, 14, 1, 2, 7);
    uint32_t s4 = quad(10, 14, 2.5f, 3, 8);
    lux_cache c[4];
    memset(c, 0, sizeof c);
    const float cp[4][3] = {{2.9f, 0.8f, 1.5f}, {3.1f, 0.8f, 1.5f}, {3.0f, 0, 3.5f}, {1, 0, 3.5f}};
    const uint32_t cs[4] = {0, 1, 3, 4};
    for (int i = 0; i < 4; i++) {
        memcpy(c[i].p, cp[i], sizeof cp[i]);
        c[i].n[1] = 1;
        c[i].r = 0.3f;
        c[i].surface = cs[i];
    }
    lux_venue v;
    memset(&v, 0, sizeof v);
    v.nverts = nv, v.verts = V, v.ntris = nt, v.tris = T, v.tri_surface = TS;
    v.nsurfaces = 9, v.surfaces = su, v.ncaches = 4, v.caches = c;
    size_t b = parts_scratch_bytes(nv, nt, 4);
    void *mem = malloc(b);
    uint32_t tp[MAXT], cpart[4];
    CHECK_EQ_INT(parts_build(&v, tp, cpart, mem, b), LUX_OK);
    /* welded: one part, named by its lowest triangle; B touches A (its -x face on A's +x
       face, four triangles on each of those edges): its own part. The two faces in
       contact (triangles 10, 11 of A and 8, 9 of B) are cut off from both. */
    for (uint32_t t = 0; t < 12; t++) {
        if (t < 10)
            CHECK_EQ_INT(tp[ta + t], ta);
        if (t < 8 || t > 9)
            CHECK_EQ_INT(tp[tb + t], tb);
    }
    CHECK(tp[ta + 10] != ta && tp[ta + 10] != tb);
    for (uint32_t t = f1; t < f2 + 2; t++) /* two groups, one edge: one floor */
        CHECK_EQ_INT(tp[t], f1);
    CHECK_EQ_INT(tp[pq], pq);
    CHECK_EQ_INT(tp[pq + 1], pq);
    CHECK(s2 == s1 + 2 && s3 == s2 + 2);
    for (uint32_t t = s1; t < s3 + 2; t++) /* joined across the T-junction's open edges */
        CHECK_EQ_INT(tp[t], s1);
    CHECK_EQ_INT(tp[s4], s4);
    CHECK_EQ_INT(tp[s4 + 1], s4);
    CHECK_EQ_INT(cpart[0], ta); /* on A's top, 10 cm from B's */
    CHECK_EQ_INT(cpart[1], tb);
    CHECK_EQ_INT(cpart[2], f1); /* on the second floor panel: the floor's part */
    CHECK_EQ_INT(cpart[3], pq); /* the paint's cache, on the paint */
    /* too little scratch is refused, not overrun */
    CHECK_EQ_INT(parts_build(&v, tp, cpart, mem, 64), LUX_ENOMEM);
    free(mem);
}

int main(void)
{
    RUN(parts_follow_shared_edges_and_materials);
    return TEST_DONE();
}
