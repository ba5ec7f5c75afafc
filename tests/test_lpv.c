/* core/lpv: round trip, the recorded compression error against an independent
 * recomputation, arena sizing from the header, and refusal of corrupt, truncated and
 * hostile files (every byte flipped, every length cut) without crashing. */
#include "harness.h"
#include "../core/ies.h"
#include "../core/lpv.h"

#include <stdint.h>
#include <unistd.h>
#include <zlib.h>

#define NS 3
#define NC 40
#define NL 4
#define NV 2
#define NVERT 6
#define NT 2
#define NCH 3

static lux_surface surf[NS];
static lux_cache cache[NC];
static lux_luminaire lum[NL];
static lux_view view[NV];
static float verts[3 * NVERT];
static uint32_t tris[3 * NT], tsurf[NT];
static float S[NCH * NC * NL];

static uint64_t rng = 88172645463325252ull;
static double urand(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (double)(rng >> 11) / 9007199254740992.0;
}

static void make_venue(lux_venue *v)
{
    memset(v, 0, sizeof *v);
    snprintf(v->name, sizeof v->name, "test box");
    snprintf(v->output_to, sizeof v->output_to, "tcp://127.0.0.1:1502");
    v->memory_budget = 64ull << 20;
    v->up = 1;
    v->bake.channels = NCH;
    v->bake.bounces = 3;
    v->bake.last_bounce_energy = 0.0007f;
    snprintf(v->bake.reasons, sizeof v->bake.reasons, "3 channels: coloured floor");
    for (int i = 0; i < NS; i++) {
        snprintf(surf[i].material, sizeof surf[i].material, "mat%d", i);
        snprintf(surf[i].group, sizeof surf[i].group, "grp%d", i);
        surf[i].rho[0] = surf[i].rho[1] = surf[i].rho[2] = 0.1f * (float)(i + 1);
        surf[i].area = 2.0f + (float)i;
    }
    for (int i = 0; i < NC; i++) {
        cache[i].p[0] = (float)i * 0.1f;
        cache[i].n[1] = 1.0f;
        cache[i].r = 0.25f;
        cache[i].surface = (uint32_t)(i % NS);
        cache[i].rho[0] = surf[i % NS].rho[0];
    }
    for (int j = 0; j < NL; j++) {
        snprintf(lum[j].name, sizeof lum[j].name, "L%d", j);
        lum[j].type = (uint32_t)j;
        lum[j].aim[1] = -1.0f;
        lum[j].color[0] = lum[j].color[1] = lum[j].color[2] = 1.0f;
        lum[j].unit_id = 1;
        lum[j].reg = (uint32_t)j;
        lum[j].scale = 10000;
        lum[j].candidate_set = -1;
    }
    for (int k = 0; k < NV; k++) {
        snprintf(view[k].name, sizeof view[k].name, "view%d", k);
        view[k].eye[2] = 5.0f;
        view[k].fov_deg = 50.0f;
    }
    for (int k = 0; k < 3 * NVERT; k++)
        verts[k] = (float)k;
    for (int k = 0; k < 3 * NT; k++)
        tris[k] = (uint32_t)k;
    tsurf[0] = 0;
    tsurf[1] = 2;
    /* wide dynamic range, as real transfer matrices have, and some exact zeros */
    for (int k = 0; k < NCH * NC * NL; k++)
        S[k] = (k % 7 == 3) ? 0.0f : (float)(500.0 * pow(10.0, -6.0 * urand()));
    v->nsurfaces = NS;
    v->surfaces = surf;
    v->ncaches = NC;
    v->caches = cache;
    v->nlum = NL;
    v->lum = lum;
    v->nviews = NV;
    v->views = view;
    v->nverts = NVERT;
    v->verts = verts;
    v->ntris = NT;
    v->tris = tris;
    v->tri_surface = tsurf;
    v->nchannels = NCH;
    v->S = S;
}

static char path[512];
static unsigned char block[1 << 20];

static void tmp_path(const char *name)
{
    const char *t = getenv("LUX_TMP");
    snprintf(path, sizeof path, "%s/%s.%ld.lpv", t ? t : "/tmp", name, (long)getpid());
}

static lux_status load(const char *p, lux_venue *out, lux_diag *d, lux_arena *a)
{
    arena_init(a, block, sizeof block, 0);
    return lpv_load(p, a, out, d);
}

TEST(round_trip)
{
    lux_venue v, w;
    make_venue(&v);
    tmp_path("rt");
    double err = -1;
    lux_diag d = {0};
    CHECK(lpv_write(path, &v, NULL, &err, &d) == LUX_OK);
    lpv_info info;
    CHECK(lpv_probe(path, &info, &d) == LUX_OK);
    CHECK_EQ_INT(info.ncaches, NC);
    CHECK_EQ_INT(info.nchannels, NCH);
    CHECK_EQ_INT(info.memory_budget, 64ull << 20);
    lux_arena a;
    CHECK(load(path, &w, &d, &a) == LUX_OK);
    /* the arena never holds more than the header said the load needs */
    CHECK(a.high <= info.load_bytes);
    CHECK(a.used <= info.persist_bytes);
    CHECK(strcmp(w.name, "test box") == 0);
    CHECK(strcmp(w.output_to, "tcp://127.0.0.1:1502") == 0);
    CHECK_EQ_INT(w.bake.bounces, 3);
    CHECK(strcmp(w.bake.reasons, v.bake.reasons) == 0);
    CHECK(strcmp(w.surfaces[2].material, "mat2") == 0 && strcmp(w.surfaces[1].group, "grp1") == 0);
    CHECK(memcmp(w.caches, cache, sizeof cache) == 0);
    CHECK(memcmp(w.lum, lum, sizeof lum) == 0);
    CHECK(memcmp(w.views, view, sizeof view) == 0);
    CHECK(memcmp(w.verts, verts, sizeof verts) == 0);
    CHECK(memcmp(w.tris, tris, sizeof tris) == 0 && memcmp(w.tri_surface, tsurf, sizeof tsurf) == 0);

    /* The recorded error is the DESIGN.md measure, recomputed here from both matrices,
     * and 16-bit codes keep each entry within 2^-12 relative whatever its magnitude. */
    size_t m = (size_t)NCH * NC;
    double worst = 0, worst_entry = 0;
    for (size_t i = 0; i < m; i++) {
        double num = 0, den = 0;
        for (size_t j = 0; j < NL; j++) {
            double a0 = S[j * m + i], a1 = w.S[j * m + i];
            num += fabs(a1 - a0);
            den += a0;
            if (a0 > 0 && fabs(a1 - a0) / a0 > worst_entry)
                worst_entry = fabs(a1 - a0) / a0;
            if (a0 == 0)
                CHECK(a1 == 0);
        }
        if (den > 0 && num / den > worst)
            worst = num / den;
    }
    CHECK_REL(err, worst, 1e-3);
    CHECK_REL(w.bake.s_error, worst, 1e-3);
    CHECK(worst_entry <= 1.0 / 4096.0);
    unlink(path);
}

TEST(drop_and_coarse_quantisation)
{
    lux_venue v, w;
    make_venue(&v);
    tmp_path("drop");
    lpv_write_opts o = {1e-3, 10, 3};
    double err = -1;
    lux_diag d = {0};
    CHECK(lpv_write(path, &v, &o, &err, &d) == LUX_OK);
    lux_arena a;
    CHECK(load(path, &w, &d, &a) == LUX_OK);
    size_t m = (size_t)NCH * NC;
    double colmax[NL] = {0}, worst = 0;
    for (size_t j = 0; j < NL; j++)
        for (size_t k = 0; k < m; k++)
            if (S[j * m + k] > colmax[j])
                colmax[j] = S[j * m + k];
    for (size_t i = 0; i < m; i++) {
        double num = 0, den = 0;
        for (size_t j = 0; j < NL; j++) {
            double a0 = S[j * m + i], a1 = w.S[j * m + i];
            if (a0 < 1e-3 * colmax[j])
                CHECK(a1 == 0); /* dropped */
            num += fabs(a1 - a0);
            den += a0;
        }
        if (den > 0 && num / den > worst)
            worst = num / den;
    }
    CHECK_REL(err, worst, 1e-3);
    CHECK(err > 1.0 / 4096.0); /* coarser than the default: the error must show it */
    unlink(path);
}

static long file_bytes(const char *p, unsigned char *buf, long cap)
{
    FILE *f = fopen(p, "rb");
    if (!f)
        return -1;
    long n = (long)fread(buf, 1, (size_t)cap, f);
    fclose(f);
    return n;
}

static void put_file(const char *p, const unsigned char *buf, long n)
{
    FILE *f = fopen(p, "wb");
    fwrite(buf, 1, (size_t)n, f);
    fclose(f);
}

static unsigned char orig[1 << 16], mod[1 << 16];

TEST(every_flip_and_cut_is_refused)
{
    lux_venue v, w;
    make_venue(&v);
    tmp_path("good");
    char good[512];
    snprintf(good, sizeof good, "%s", path);
    lux_diag d = {0};
    CHECK(lpv_write(good, &v, NULL, NULL, &d) == LUX_OK);
    long n = file_bytes(good, orig, sizeof orig);
    CHECK(n > 300 && n < (long)sizeof orig);
    tmp_path("bad");
    int refused = 0, tries = 0;
    for (long k = 0; k < n; k++) {
        memcpy(mod, orig, (size_t)n);
        mod[k] ^= (unsigned char)(1u << (k % 8));
        put_file(path, mod, n);
        lux_arena a;
        tries++;
        lux_status s = load(path, &w, &d, &a);
        if (s != LUX_OK)
            refused++;
        CHECK(s != LUX_OK);
        CHECK(d.msg[0] != '\0');
    }
    CHECK_EQ_INT(refused, tries);
    for (long cut = 0; cut < n; cut += (cut < 400 ? 1 : 37)) {
        put_file(path, orig, cut);
        lux_arena a;
        CHECK(load(path, &w, &d, &a) != LUX_OK);
    }
    /* appended garbage is refused too */
    memcpy(mod, orig, (size_t)n);
    mod[n] = 0;
    put_file(path, mod, n + 1);
    lux_arena a;
    CHECK(load(path, &w, &d, &a) == LUX_EFORMAT);
    CHECK(strstr(d.msg, "trailing") != NULL);
    unlink(path);
    unlink(good);
}

/* The direct/bounced split and the LM-63 tables survive the file: S loads as the total,
 * S_direct as its direct part (each within the 16-bit code's 2^-12 of the entry), and an
 * ies luminaire finds its table with every angle and candela value. */
static float Sd[NCH * NC * NL];
static double tab_cd[3 * 2];
TEST(split_and_photometry_round_trip)
{
    lux_venue v, w;
    make_venue(&v);
    for (int k = 0; k < NCH * NC * NL; k++)
        Sd[k] = (k % 5 == 0) ? S[k] : 0.37f * S[k];
    v.S_direct = Sd;
    static lux_ies t;
    memset(&t, 0, sizeof t);
    t.nv = 3;
    t.nh = 2;
    t.v[1] = 45;
    t.v[2] = 90;
    t.h[1] = 90;
    for (int k = 0; k < 6; k++)
        tab_cd[k] = 100.0 * (k + 1);
    t.cd = tab_cd;
    t.cd_cap = 6;
    t.lumens_lamp = -1;
    v.nies = 1;
    v.ies = &t;
    lum[NL - 1].type = LUX_LUM_IES; /* the last luminaire takes the table */
    lum[NL - 1].ies_table = 0;
    tmp_path("split");
    lux_diag d = {0};
    CHECK(lpv_write(path, &v, NULL, NULL, &d) == LUX_OK);
    lpv_info info;
    CHECK(lpv_probe(path, &info, &d) == LUX_OK);
    lux_arena a;
    CHECK(load(path, &w, &d, &a) == LUX_OK);
    CHECK(a.high <= info.load_bytes && a.used <= info.persist_bytes);
    CHECK(w.S_direct != NULL);
    for (int k = 0; k < NCH * NC * NL; k++) {
        CHECK(fabs(w.S[k] - S[k]) <= S[k] / 2048.0 + 1e-30);
        CHECK(fabs(w.S_direct[k] - Sd[k]) <= Sd[k] / 4096.0 + 1e-30);
    }
    CHECK_EQ_INT(w.nies, 1);
    CHECK_EQ_INT(w.ies[0].nv, 3);
    CHECK_EQ_INT(w.ies[0].nh, 2);
    CHECK(w.ies[0].v[1] == 45 && w.ies[0].h[1] == 90 && w.ies[0].lumens_lamp == -1);
    for (int k = 0; k < 6; k++)
        CHECK(w.ies[0].cd[k] == tab_cd[k]);
    /* without a split the venue loads with no direct part */
    lum[NL - 1].type = NL - 1;
    make_venue(&v);
    CHECK(lpv_write(path, &v, NULL, NULL, &d) == LUX_OK);
    CHECK(load(path, &w, &d, &a) == LUX_OK);
    CHECK(w.S_direct == NULL && w.nies == 0);
    unlink(path);
}

/* A file of the previous version is refused with a message saying to bake again. */
TEST(old_version_refused)
{
    lux_venue v, w;
    make_venue(&v);
    tmp_path("oldver");
    lux_diag d = {0};
    CHECK(lpv_write(path, &v, NULL, NULL, &d) == LUX_OK);
    long n = file_bytes(path, orig, sizeof orig);
    orig[8] = 1, orig[9] = orig[10] = orig[11] = 0; /* version 1, as before the split */
    put_file(path, orig, n);
    lux_arena a;
    CHECK(load(path, &w, &d, &a) == LUX_EFORMAT);
    CHECK(strstr(d.msg, "version 1") != NULL && strstr(d.msg, "bake") != NULL);
    unlink(path);
}

TEST(hostile_counts_with_valid_header_crc)
{
    /* A header claiming 2^24 + 1 caches, re-checksummed so only the bound can catch it. */
    lux_venue v, w;
    make_venue(&v);
    tmp_path("hostile");
    lux_diag d = {0};
    CHECK(lpv_write(path, &v, NULL, NULL, &d) == LUX_OK);
    long n = file_bytes(path, orig, sizeof orig);
    uint32_t huge = (1u << 24) + 1;
    for (int i = 0; i < 4; i++)
        orig[20 + i] = (unsigned char)(huge >> (8 * i)); /* counts[1] = ncaches at offset 20 */
    uLong c = crc32(0L, Z_NULL, 0);
    c = crc32(c, orig, 8 + 4 + 4 + 36 + 8 + 14 * 32); /* version 4: 14 sections */
    for (int i = 0; i < 4; i++)
        orig[8 + 4 + 4 + 36 + 8 + 14 * 32 + i] = (unsigned char)(c >> (8 * i));
    put_file(path, orig, n);
    lux_arena a;
    CHECK(load(path, &w, &d, &a) == LUX_ERANGE);
    CHECK(strcmp(d.section, "header") == 0);
    CHECK(strstr(d.msg, "caches") != NULL);
    unlink(path);
}

TEST(small_arena_fails_cleanly)
{
    lux_venue v, w;
    make_venue(&v);
    tmp_path("small");
    lux_diag d = {0};
    CHECK(lpv_write(path, &v, NULL, NULL, &d) == LUX_OK);
    lpv_info info;
    CHECK(lpv_probe(path, &info, &d) == LUX_OK);
    /* every allocation of the loader fails in turn, then it succeeds */
    int k;
    for (k = 0; k < 100; k++) {
        lux_arena a;
        arena_init(&a, block, sizeof block, 0);
        arena_fail_at(&a, k);
        lux_status s = lpv_load(path, &a, &w, &d);
        if (s == LUX_OK)
            break;
        CHECK(s == LUX_ENOMEM);
        CHECK(w.caches == NULL);
    }
    CHECK(k > 8 && k < 100);
    lux_arena a;
    arena_init(&a, block, sizeof block, (size_t)info.persist_bytes / 2);
    CHECK(lpv_load(path, &a, &w, &d) == LUX_ENOMEM);
    unlink(path);
}

TEST(missing_file)
{
    lux_venue w;
    lux_diag d = {0};
    lux_arena a;
    CHECK(load("/nonexistent/venue.lpv", &w, &d, &a) == LUX_ENOENT);
    lpv_info info;
    CHECK(lpv_probe("/nonexistent/venue.lpv", &info, &d) == LUX_ENOENT);
}

/* The grids section: two grids round-trip exactly (plain floats); records that do not
 * tile the points in order, a normal that is not unit and a negative row are refused
 * with the section named. */
TEST(grids_section)
{
    lux_venue v, w;
    make_venue(&v);
    enum { NP = 5 };
    static lux_grid g[2];
    static float pos[3 * NP], nrm[3 * NP], gd[NCH * NP * NL], gb[NCH * NP * NL];
    memset(g, 0, sizeof g);
    snprintf(g[0].name, sizeof g[0].name, "desk");
    g[0].kind = LUX_GRID_PLANE, g[0].first = 0, g[0].npoints = 3, g[0].spacing = 0.5f;
    snprintf(g[1].name, sizeof g[1].name, "faces");
    g[1].kind = LUX_GRID_VERTICAL, g[1].first = 3, g[1].npoints = 2, g[1].spacing = 0.25f;
    for (int k = 0; k < NP; k++) {
        pos[3 * k] = 0.1f * (float)k, pos[3 * k + 1] = 0.75f, pos[3 * k + 2] = -0.3f;
        nrm[3 * k + 1] = 1.0f;
    }
    for (int k = 0; k < NCH * NP * NL; k++) {
        gd[k] = (float)(300.0 * urand());
        gb[k] = (float)(40.0 * urand());
    }
    v.ngrids = 2, v.grids = g, v.ngpoints = NP, v.gp_pos = pos, v.gp_nrm = nrm;
    v.G_direct = gd, v.G_bounced = gb;
    tmp_path("grids");
    lux_diag d = {0};
    CHECK(lpv_write(path, &v, NULL, NULL, &d) == LUX_OK);
    lux_arena a;
    CHECK(load(path, &w, &d, &a) == LUX_OK);
    CHECK_EQ_INT(w.ngrids, 2);
    CHECK_EQ_INT(w.ngpoints, NP);
    if (w.ngrids == 2) {
        CHECK(memcmp(w.grids, g, sizeof g) == 0);
        CHECK(memcmp(w.gp_pos, pos, sizeof pos) == 0);
        CHECK(memcmp(w.gp_nrm, nrm, sizeof nrm) == 0);
        CHECK(memcmp(w.G_direct, gd, sizeof gd) == 0);
        CHECK(memcmp(w.G_bounced, gb, sizeof gb) == 0);
    }
    for (int bad = 0; bad < 3; bad++) {
        lux_grid gg[2];
        memcpy(gg, g, sizeof gg);
        float n2[3 * NP], b2[NCH * NP * NL];
        memcpy(n2, nrm, sizeof n2);
        memcpy(b2, gb, sizeof b2);
        if (bad == 0)
            gg[1].first = 2; /* overlaps the first grid */
        if (bad == 1)
            n2[4] = 0.5f;
        if (bad == 2)
            b2[7] = -1.0f;
        v.grids = gg, v.gp_nrm = n2, v.G_bounced = b2;
        CHECK(lpv_write(path, &v, NULL, NULL, &d) == LUX_OK);
        memset(&d, 0, sizeof d);
        lux_status st = load(path, &w, &d, &a);
        CHECK(st == (bad == 1 ? LUX_EFORMAT : LUX_ERANGE));
        CHECK(strcmp(d.section, "grids") == 0);
        CHECK_EQ_INT(w.ngrids, 0); /* a refused load leaves nothing */
    }
    unlink(path);
}

int main(void)
{
    RUN(round_trip);
    RUN(drop_and_coarse_quantisation);
    RUN(every_flip_and_cut_is_refused);
    RUN(split_and_photometry_round_trip);
    RUN(old_version_refused);
    RUN(hostile_counts_with_valid_header_crc);
    RUN(small_arena_fails_cleanly);
    RUN(missing_file);
    RUN(grids_section);
    return TEST_DONE();
}
