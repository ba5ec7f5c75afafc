/* The .lpv venue file, loader side (the runtime's): see lpv.h for the contract, lpv_fmt.h
 * for the layout and the codec it shares with the writer (lpv_write.c, host side).
 * Layout (little-endian): a fixed header (magic, version, counts, memory budget, a table
 * of LPV_NSECT sections with offset, stored size, loaded size and CRC-32, then the CRC-32
 * of the header itself), followed by the sections in table order.
 * Loading takes all persistent arrays from the arena first, then uses the top of the
 * arena as scratch for each section (raw bytes, and for S the zstd context and the
 * decompressed codes) and gives it back, so load_bytes = persistent + largest scratch. */
#define ZSTD_STATIC_LINKING_ONLY
#include "lpv.h"
#include "lpv_fmt.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>
#include <zstd.h>

#include "interp.h"
#include "ies.h"
#include "parts.h"
#include "view.h"

/* The low-rank sections' counts from their loaded sizes: entries of the sparse direct
 * part and rank; 0 when the sizes cannot be (read_head refuses those). */
static uint64_t lr_nnz(const lpv_head *h)
{
    uint64_t n = h->counts[2], ld = h->sect[SEC_SDS].loaded;
    return ld >= 4 * (n + 1) && (ld - 4 * (n + 1)) % 8 == 0 ? (ld - 4 * (n + 1)) / 8 : 0;
}

static uint64_t lr_rank(const lpv_head *h)
{
    uint64_t mn = (uint64_t)h->counts[6] * h->counts[1] + h->counts[2], ld = h->sect[SEC_SLR].loaded;
    return ld >= 8 && mn > 0 && (ld - 8) % (4 * mn) == 0 ? (ld - 8) / (4 * mn) : 0;
}

/* Bytes of the persistent venue arrays, in load order, for the header's counts: the eight
 * fixed ones, the grids' five, S_direct when split, the photometry tables (their loaded
 * size), and the low-rank form's five (sd_ptr, sd_idx, sd_val, U, C). */
#define LPV_NARRAYS 21
static void array_sizes(const lpv_head *h, size_t sz[LPV_NARRAYS])
{
    const uint32_t *n = h->counts;
    const int lowrank = h->sect[SEC_SDS].loaded > 0, split = h->sect[SEC_SD].loaded > 0;
    size_t m = (size_t)n[6] * n[1], nnz = (size_t)lr_nnz(h), k = (size_t)lr_rank(h);
    sz[0] = n[0] * sizeof(lux_surface);
    sz[1] = n[1] * sizeof(lux_cache);
    sz[2] = n[2] * sizeof(lux_luminaire);
    sz[3] = n[3] * sizeof(lux_view);
    sz[4] = (size_t)n[4] * 3 * sizeof(float);
    sz[5] = (size_t)n[5] * 3 * sizeof(uint32_t);
    sz[6] = (size_t)n[5] * sizeof(uint32_t);
    sz[7] = lowrank ? 0 : m * n[2] * sizeof(float);
    sz[8] = n[7] * sizeof(lux_grid);
    sz[9] = sz[10] = (size_t)n[8] * 3 * sizeof(float);
    sz[11] = sz[12] = (size_t)n[6] * n[8] * n[2] * sizeof(float);
    sz[13] = split ? sz[7] : 0;
    sz[14] = (size_t)h->sect[SEC_PHOT].loaded;
    sz[15] = lowrank ? ((size_t)n[2] + 1) * sizeof(uint32_t) : 0;
    sz[16] = nnz * sizeof(uint32_t);
    sz[17] = nnz * sizeof(float);
    sz[18] = m * k * sizeof(float);
    sz[19] = k * n[2] * sizeof(float);
    sz[20] = (size_t)h->sect[SEC_REACH].stored; /* the caches' reach, raw */
}

/* Stored bytes of the grids section for these counts. */
static uint64_t grid_section_bytes(const uint32_t *n)
{
    return (uint64_t)n[7] * lpv_rec_bytes(SEC_GRID) + (uint64_t)n[8] * 24 +
           (uint64_t)n[6] * n[8] * n[2] * 8;
}

static uint64_t persist_bytes(const lpv_head *h)
{
    size_t sz[LPV_NARRAYS];
    uint64_t b = 0;
    array_sizes(h, sz);
    for (int i = 0; i < LPV_NARRAYS; i++)
        b += arena_need(sz[i], 0);
    return b;
}

/* Scratch the loader needs for the section: its raw bytes, and for S the decoder too. */
static uint64_t scratch_bytes(int sec, const lpv_sect *s)
{
    uint64_t b = arena_need((size_t)s->stored, 0);
    if (sec == SEC_S || sec == SEC_SD || sec == SEC_SDS || sec == SEC_SLR)
        b += arena_need((size_t)s->loaded, 0) + arena_need(ZSTD_estimateDCtxSize(), 64);
    return b;
}

/* The low-rank sections against the counts: both or neither, S and S_direct empty with
 * them, sizes that give whole entries and a rank no larger than the matrix. */
static lux_status check_lowrank_sizes(const lpv_head *h, lux_diag *d)
{
    const lpv_sect *sp = &h->sect[SEC_SDS], *lr = &h->sect[SEC_SLR];
    const uint32_t *n = h->counts;
    const uint64_t m = (uint64_t)n[6] * n[1];
    if (sp->loaded == 0 && lr->loaded == 0)
        return sp->stored == 0 && lr->stored == 0
                   ? LUX_OK
                   : lux_diag_set(d, LUX_EFORMAT, 0, lpv_sec_name[sp->stored ? SEC_SDS : SEC_SLR],
                                  "data in an empty section");
    if (sp->loaded == 0 || lr->loaded == 0)
        return lux_diag_set(d, LUX_EFORMAT, 0, lpv_sec_name[sp->loaded ? SEC_SLR : SEC_SDS],
                            "a low-rank venue needs both S_direct_sparse and S_lowrank");
    if (h->sect[SEC_S].stored || h->sect[SEC_S].loaded || h->sect[SEC_SD].stored ||
        h->sect[SEC_SD].loaded)
        return lux_diag_set(d, LUX_EFORMAT, 0, lpv_sec_name[SEC_S],
                            "a low-rank venue holds no dense S");
    if ((lr_nnz(h) == 0 && sp->loaded != 4 * ((uint64_t)n[2] + 1)) ||
        lr_nnz(h) > (uint64_t)n[1] * n[2])
        return lux_diag_set(d, LUX_EFORMAT, 0, lpv_sec_name[SEC_SDS],
                            "decoded size %llu does not fit %u luminaires of %u caches",
                            (unsigned long long)sp->loaded, n[2], n[1]);
    uint64_t k = lr_rank(h);
    if ((k == 0 && lr->loaded != 8) || k > n[2] || k > m)
        return lux_diag_set(d, LUX_EFORMAT, 0, lpv_sec_name[SEC_SLR],
                            "decoded size %llu is no rank of a %llu x %u matrix",
                            (unsigned long long)lr->loaded, (unsigned long long)m, n[2]);
    return LUX_OK;
}

static lux_status read_head(FILE *f, const char *path, lpv_head *h, lpv_info *info,
                            lux_diag *d)
{
    unsigned char buf[LPV_HEADER_BYTES];
    (void)path;
    size_t hb = LPV_HEADER_BYTES;
    if (fseek(f, 0, SEEK_END) != 0)
        return lux_diag_set(d, LUX_EIO, 0, "header", "cannot seek: %s", strerror(errno));
    long fsz = ftell(f);
    if (fsz < 0 || fseek(f, 0, SEEK_SET) != 0)
        return lux_diag_set(d, LUX_EIO, 0, "header", "cannot tell size: %s", strerror(errno));
    /* the version decides the header's size: read the part every version shares first */
    if ((size_t)fsz >= 16 && fread(buf, 1, 16, f) == 16) {
        uint32_t ver = (uint32_t)buf[8] | (uint32_t)buf[9] << 8 | (uint32_t)buf[10] << 16 |
                       (uint32_t)buf[11] << 24;
        if (memcmp(buf, LPV_MAGIC, 8) == 0 && ver != LPV_VERSION)
            return lux_diag_set(d, LUX_EFORMAT, 0, "header",
                                "version %u, this luxpaint reads version %u only (caches now "
                                "carry their reach along the surface): bake the venue again "
                                "with luxbake",
                                ver, LPV_VERSION);
    }
    if ((size_t)fsz < hb || fseek(f, 0, SEEK_SET) != 0 || fread(buf, 1, hb, f) != hb)
        return lux_diag_set(d, LUX_EFORMAT, 0, "header",
                            "file is %ld bytes, shorter than the %zu-byte header", fsz, hb);
    lpv_io c = {buf, hb, 0, 0, 0};
    memset(h, 0, sizeof *h);
    h->nsect = LPV_NSECT;
    lpv_io_head(&c, h, h->nsect);
    if (c.bad == 2)
        return lux_diag_set(d, LUX_EFORMAT, 0, "header", "not a luxpaint venue file (bad magic)");
    io_u32(&c, &h->crc);
    if (c.bad)
        return lux_diag_set(d, LUX_EFORMAT, 0, "header", "malformed header");
    if (h->version != LPV_VERSION)
        return lux_diag_set(d, LUX_EFORMAT, 0, "header",
                            "version %u, this luxpaint reads version %u only: bake the venue "
                            "again with luxbake",
                            h->version, LPV_VERSION);
    if (h->header_bytes != hb)
        return lux_diag_set(d, LUX_EFORMAT, 0, "header", "header size %u, expected %zu",
                            h->header_bytes, hb);
    if (lpv_crc(buf, hb - 4) != h->crc)
        return lux_diag_set(d, LUX_ECRC, 0, "header", "header checksum mismatch");

    const uint32_t *n = h->counts;
    static const uint32_t maxc[LPV_NCOUNTS] = {LPV_MAX_SURF, LPV_MAX_CACHES, LPV_MAX_LUM,
                                               LPV_MAX_VIEWS, LPV_MAX_VERTS, LPV_MAX_TRIS, 3,
                                               LPV_MAX_GRIDS, LPV_MAX_GPOINTS};
    static const char *const cname[LPV_NCOUNTS] = {"surfaces", "caches", "luminaires",
                                                   "views", "vertices", "triangles",
                                                   "channels", "grids", "grid points"};
    for (int i = 0; i < LPV_NCOUNTS; i++)
        if (n[i] > maxc[i])
            return lux_diag_set(d, LUX_ERANGE, 0, "header", "%s count %u exceeds the limit %u",
                                cname[i], n[i], maxc[i]);
    if (n[6] != 1 && n[6] != 3)
        return lux_diag_set(d, LUX_ERANGE, 0, "header", "channel count %u (must be 1 or 3)", n[6]);
    if ((uint64_t)n[1] * n[6] * n[2] > ((uint64_t)1 << 32))
        return lux_diag_set(d, LUX_ERANGE, 0, "header", "S of %u x %u is too large",
                            n[1] * n[6], n[2]);
    if ((uint64_t)n[8] * n[6] * n[2] > ((uint64_t)1 << 32) || (n[7] == 0) != (n[8] == 0))
        return lux_diag_set(d, LUX_ERANGE, 0, "header", "%u grids of %u points: bad counts",
                            n[7], n[8]);

    /* Expected sizes: fixed-record sections must match count x record size exactly. */
    static const int cidx[LPV_NSECT] = {-1, 0, 1, 2, 3, 4, 5, -1, -1, -1, -1, -1, -1, 1};
    uint64_t end = hb, scratch = 0;
    lux_status ls = check_lowrank_sizes(h, d);
    if (ls != LUX_OK)
        return ls;
    const int lowrank = h->sect[SEC_SDS].loaded > 0;
    for (int i = 0; i < h->nsect; i++) {
        const lpv_sect *s = &h->sect[i];
        int coded = i == SEC_S || i == SEC_SD || i == SEC_PHOT || i >= SEC_SDS;
        uint64_t want = (i == SEC_META)   ? lpv_rec_bytes(i)
                        : coded           ? 0
                        : (i == SEC_GRID) ? grid_section_bytes(n)
                                          : (uint64_t)n[cidx[i]] * lpv_rec_bytes(i);
        if (i == SEC_REACH && s->stored == 0)
            want = 0; /* a venue without reach (made by hand) */
        if (!coded && s->stored != want)
            return lux_diag_set(d, LUX_EFORMAT, 0, lpv_sec_name[i],
                                "stored size %llu, expected %llu for the counts in the header",
                                (unsigned long long)s->stored, (unsigned long long)want);
        if (i == SEC_S && !lowrank && s->loaded != (uint64_t)n[1] * n[6] * n[2] * 2)
            return lux_diag_set(d, LUX_EFORMAT, 0, lpv_sec_name[i],
                                "decoded size %llu does not match %u x %u entries",
                                (unsigned long long)s->loaded, n[1] * n[6], n[2]);
        if (i == SEC_SD && s->loaded != 0 && s->loaded != (uint64_t)n[1] * n[6] * n[2] * 2)
            return lux_diag_set(d, LUX_EFORMAT, 0, lpv_sec_name[i],
                                "decoded size %llu does not match %u x %u entries",
                                (unsigned long long)s->loaded, n[1] * n[6], n[2]);
        /* a table of nv x nh takes at least 28 + 4 (nv + nh + nv nh) stored bytes */
        if (i == SEC_PHOT && s->loaded > lpv_phot_bytes(s->stored / 28 + 1, s->stored / 4))
            return lux_diag_set(d, LUX_EFORMAT, 0, lpv_sec_name[i],
                                "loaded size %llu is impossible for %llu stored bytes",
                                (unsigned long long)s->loaded, (unsigned long long)s->stored);
        if (s->offset != end || s->stored > (uint64_t)fsz - end)
            return lux_diag_set(d, LUX_EFORMAT, 0, lpv_sec_name[i],
                                "section at %llu + %llu bytes lies outside the %ld-byte file",
                                (unsigned long long)s->offset, (unsigned long long)s->stored,
                                fsz);
        end += s->stored;
        uint64_t sb = scratch_bytes(i, s);
        if (sb > scratch)
            scratch = sb;
    }
    if (end != (uint64_t)fsz)
        return lux_diag_set(d, LUX_EFORMAT, 0, "header",
                            "%llu bytes of trailing data after the last section",
                            (unsigned long long)((uint64_t)fsz - end));
    if (info != NULL) {
        memset(info, 0, sizeof *info);
        info->version = h->version;
        info->nsurfaces = n[0];
        info->ncaches = n[1];
        info->nlum = n[2];
        info->nviews = n[3];
        info->nverts = n[4];
        info->ntris = n[5];
        info->nchannels = n[6];
        info->memory_budget = h->memory_budget;
        info->file_bytes = (uint64_t)fsz;
        /* the connected parts, computed from the geometry after the sections are read
           (core/parts.h): two persistent arrays and their scratch */
        uint64_t pb = parts_scratch_bytes(n[4], n[5], n[1]);
        info->persist_bytes = persist_bytes(h) + arena_need((size_t)n[5] * 4, 0) +
                              arena_need((size_t)n[1] * 4, 0);
        info->load_bytes = info->persist_bytes + (pb > scratch ? pb : scratch) + 16;
        info->s_stored_bytes = h->sect[SEC_S].stored + h->sect[SEC_SD].stored +
                               h->sect[SEC_SDS].stored + h->sect[SEC_SLR].stored;
        info->ngrids = n[7];
        info->ngpoints = n[8];
        info->s_form = lowrank ? LUX_S_LOWRANK : LUX_S_DENSE;
        info->s_rank = lowrank ? (uint32_t)lr_rank(h) : 0;
    }
    return LUX_OK;
}

/* v->tri_part and v->cache_part from the loaded geometry (core/parts.h), their scratch
 * given back. */
static lux_status load_parts(lux_venue *v, lux_arena *a, lux_diag *d)
{
    void *tp = NULL, *cp = NULL, *mem = NULL;
    size_t pb = parts_scratch_bytes(v->nverts, v->ntris, v->ncaches);
    lux_status s = pb ? arena_alloc(a, (size_t)v->ntris * 4, 0, &tp) : LUX_ERANGE;
    if (s == LUX_OK)
        s = arena_alloc(a, (size_t)v->ncaches * 4, 0, &cp);
    size_t mark = arena_mark(a);
    if (s == LUX_OK)
        s = arena_alloc(a, pb, 8, &mem);
    if (s == LUX_OK)
        s = parts_build(v, tp, cp, mem, pb);
    arena_reset_to(a, mark);
    if (s != LUX_OK)
        return lux_diag_set(d, s, 0, "caches", s == LUX_ENOMEM ? "no arena memory to find the "
                            "surfaces' parts" : "cannot find the surfaces' parts");
    v->tri_part = tp;
    v->cache_part = cp;
    return LUX_OK;
}

static lux_status open_file(const char *path, FILE **f, lux_diag *d)
{
    *f = fopen(path, "rb");
    if (*f != NULL)
        return LUX_OK;
    return lux_diag_set(d, errno == ENOENT ? LUX_ENOENT : LUX_EIO, 0, NULL, "cannot open: %s",
                        strerror(errno));
}

/* The largest view image in the views section, record by record (its CRC checked). */
static lux_status probe_views(FILE *f, const lpv_head *h, lpv_info *info, lux_diag *d)
{
    const lpv_sect *s = &h->sect[SEC_VIEW];
    const size_t rec = lpv_rec_bytes(SEC_VIEW);
    unsigned char buf[512];
    if (rec > sizeof buf)
        return lux_diag_set(d, LUX_EFORMAT, 0, lpv_sec_name[SEC_VIEW], "view record too large");
    if (fseek(f, (long)s->offset, SEEK_SET) != 0)
        return lux_diag_set(d, LUX_EIO, 0, lpv_sec_name[SEC_VIEW], "cannot seek");
    uLong crc = crc32(0L, Z_NULL, 0);
    for (uint32_t k = 0; k < h->counts[3]; k++) {
        if (fread(buf, 1, rec, f) != rec)
            return lux_diag_set(d, LUX_EIO, 0, lpv_sec_name[SEC_VIEW], "read failed");
        crc = crc32(crc, buf, (uInt)rec);
        lpv_io c = {buf, rec, 0, 0, 0};
        lux_view w;
        memset(&w, 0, sizeof w);
        lpv_io_view(&c, &w);
        uint32_t vw, vh;
        view_size(&w, &vw, &vh);
        if (vw <= VIEW_MAX_SIDE && vh <= VIEW_MAX_SIDE) { /* others: refused by the load */
            info->view_w = vw > info->view_w ? vw : info->view_w;
            info->view_h = vh > info->view_h ? vh : info->view_h;
        }
    }
    if ((uint32_t)crc != s->crc)
        return lux_diag_set(d, LUX_ECRC, 0, lpv_sec_name[SEC_VIEW], "checksum mismatch (file corrupt)");
    return LUX_OK;
}

lux_status lpv_probe(const char *path, lpv_info *info, lux_diag *d)
{
    FILE *f;
    lux_status s = open_file(path, &f, d);
    if (s != LUX_OK)
        return s;
    lpv_head h;
    lpv_info local;
    s = read_head(f, path, &h, info ? info : &local, d);
    if (s == LUX_OK)
        s = probe_views(f, &h, info ? info : &local, d);
    fclose(f);
    return s;
}

/* --- load --------------------------------------------------------------------------- */

static lux_status read_section(FILE *f, lux_arena *a, const lpv_head *h, int i,
                               unsigned char **buf, lux_diag *d)
{
    const lpv_sect *s = &h->sect[i];
    lux_status st = arena_alloc(a, (size_t)s->stored, 0, (void **)buf);
    if (st != LUX_OK)
        return lux_diag_set(d, st, 0, lpv_sec_name[i], "no arena memory for %llu bytes",
                            (unsigned long long)s->stored);
    if (fseek(f, (long)s->offset, SEEK_SET) != 0 ||
        fread(*buf, 1, (size_t)s->stored, f) != (size_t)s->stored)
        return lux_diag_set(d, LUX_EIO, 0, lpv_sec_name[i], "read failed");
    if (lpv_crc(*buf, (size_t)s->stored) != s->crc)
        return lux_diag_set(d, LUX_ECRC, 0, lpv_sec_name[i], "checksum mismatch (file corrupt)");
    return LUX_OK;
}

static lux_status check_unit(const float *n, const char *sec, uint32_t i, lux_diag *d)
{
    double len = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
    if (fabs(len - 1.0) > 1e-3)
        return lux_diag_set(d, LUX_EFORMAT, 0, sec, "entry %u: direction of length %g, not unit",
                            i, len);
    return LUX_OK;
}

/* The grids section (see lpv_io_grid): records checked to tile the points in order, unit
 * normals, finite non-negative rows. */
static lux_status decode_grids(lux_venue *v, lpv_io *c, const char *sn, lux_diag *d)
{
    uint32_t next = 0;
    for (uint32_t k = 0; k < v->ngrids && !c->bad; k++) {
        lux_grid *g = &v->grids[k];
        lpv_io_grid(c, g);
        if (c->bad)
            break;
        if (g->kind > LUX_GRID_VERTICAL || g->first != next || g->npoints == 0 ||
            g->npoints > v->ngpoints - next || !(g->spacing > 0))
            return lux_diag_set(d, LUX_ERANGE, 0, sn, "grid %u: kind %u, points %u + %u of %u",
                                k, g->kind, g->first, g->npoints, v->ngpoints);
        next += g->npoints;
    }
    if (!c->bad && next != v->ngpoints)
        return lux_diag_set(d, LUX_ERANGE, 0, sn, "grids hold %u of %u points", next,
                            v->ngpoints);
    for (uint32_t k = 0; k < v->ngpoints && !c->bad; k++) {
        io_f32v(c, &v->gp_pos[3 * (size_t)k], 3);
        io_f32v(c, &v->gp_nrm[3 * (size_t)k], 3);
        if (!c->bad && check_unit(&v->gp_nrm[3 * (size_t)k], sn, k, d) != LUX_OK)
            return LUX_EFORMAT;
    }
    size_t ng = (size_t)v->nchannels * v->ngpoints * v->nlum;
    float *G[2] = {v->G_direct, v->G_bounced};
    for (int h = 0; h < 2 && !c->bad; h++)
        for (size_t k = 0; k < ng && !c->bad; k++) {
            io_f32(c, &G[h][k]);
            if (!c->bad && G[h][k] < 0)
                return lux_diag_set(d, LUX_ERANGE, 0, sn, "negative grid entry");
        }
    return LUX_OK;
}

static lux_status decode_records(lux_venue *v, int i, unsigned char *buf, size_t len,
                                 lux_diag *d)
{
    lpv_io c = {buf, len, 0, 0, 0};
    const char *sn = lpv_sec_name[i];
    switch (i) {
    case SEC_META:
        lpv_io_meta(&c, v);
        if (!c.bad && v->up > 2)
            return lux_diag_set(d, LUX_ERANGE, 0, sn, "up axis %u (must be 0, 1 or 2)", v->up);
        if (!c.bad && v->bake.channels != v->nchannels)
            return lux_diag_set(d, LUX_EFORMAT, 0, sn, "bake channels %u but header says %u",
                                v->bake.channels, v->nchannels);
        break;
    case SEC_SURF:
        for (uint32_t k = 0; k < v->nsurfaces && !c.bad; k++) {
            lpv_io_surface(&c, &v->surfaces[k]);
            for (int j = 0; j < 3 && !c.bad; j++)
                if (v->surfaces[k].rho[j] < 0 || v->surfaces[k].rho[j] > 1)
                    return lux_diag_set(d, LUX_ERANGE, 0, sn, "surface %u: reflectance %g", k,
                                        (double)v->surfaces[k].rho[j]);
        }
        break;
    case SEC_CACHE:
        for (uint32_t k = 0; k < v->ncaches && !c.bad; k++) {
            lux_cache *ca = &v->caches[k];
            lpv_io_cache(&c, ca);
            if (c.bad)
                break;
            if (ca->surface >= v->nsurfaces)
                return lux_diag_set(d, LUX_ERANGE, 0, sn, "cache %u: surface %u of %u", k,
                                    ca->surface, v->nsurfaces);
            if (!(ca->r > 0))
                return lux_diag_set(d, LUX_ERANGE, 0, sn, "cache %u: radius %g", k,
                                    (double)ca->r);
            lux_status st = check_unit(ca->n, sn, k, d);
            if (st != LUX_OK)
                return st;
        }
        break;
    case SEC_LUM:
        for (uint32_t k = 0; k < v->nlum && !c.bad; k++) {
            lux_luminaire *l = &v->lum[k];
            lpv_io_lum(&c, l);
            if (c.bad)
                break;
            if (l->type > LUX_LUM_IES)
                return lux_diag_set(d, LUX_ERANGE, 0, sn, "luminaire %u: type %u", k, l->type);
            if (l->scale == 0 || l->scale > 65535 || l->reg > 65535 || l->unit_id > 255)
                return lux_diag_set(d, LUX_ERANGE, 0, sn,
                                    "luminaire %u: patch unit %u register %u scale %u", k,
                                    l->unit_id, l->reg, l->scale);
            if (l->address > 512 || l->address_fine > 512 || l->phot_format > 2)
                return lux_diag_set(d, LUX_ERANGE, 0, sn, "luminaire %u: DMX address %u/%u "
                                    "photometry format %u", k, l->address, l->address_fine,
                                    l->phot_format);
            if (l->candidate_set < -1)
                return lux_diag_set(d, LUX_ERANGE, 0, sn, "luminaire %u: candidate set %d", k,
                                    (int)l->candidate_set);
        }
        break;
    case SEC_VIEW:
        for (uint32_t k = 0; k < v->nviews && !c.bad; k++) {
            lpv_io_view(&c, &v->views[k]);
            if (!c.bad && !(v->views[k].fov_deg > 0 && v->views[k].fov_deg < 180))
                return lux_diag_set(d, LUX_ERANGE, 0, sn, "view %u: fov %g", k,
                                    (double)v->views[k].fov_deg);
        }
        break;
    case SEC_VERT:
        io_f32v(&c, v->verts, (int)(3 * v->nverts));
        break;
    case SEC_TRI:
        for (uint32_t k = 0; k < v->ntris && !c.bad; k++) {
            uint32_t *t = &v->tris[3 * k];
            lpv_io_tri(&c, t, &v->tri_surface[k]);
            if (c.bad)
                break;
            if (t[0] >= v->nverts || t[1] >= v->nverts || t[2] >= v->nverts ||
                v->tri_surface[k] >= v->nsurfaces)
                return lux_diag_set(d, LUX_ERANGE, 0, sn,
                                    "triangle %u: index out of range (%u %u %u, surface %u)", k,
                                    t[0], t[1], t[2], v->tri_surface[k]);
        }
        break;
    case SEC_GRID: {
        lux_status st = decode_grids(v, &c, sn, d);
        if (st != LUX_OK)
            return st;
        break;
    }
    case SEC_REACH:
        if (v->cache_reach != NULL)
            io_bytes(&c, v->cache_reach, (size_t)v->ncaches * LUX_REACH_DIRS);
        break;
    default: break;
    }
    if (c.bad || c.pos != len)
        return lux_diag_set(d, LUX_EFORMAT, 0, sn, "malformed record (non-finite or "
                                                   "unterminated value)");
    return LUX_OK;
}

/* S and S_direct sections: u32 mbits, u32 rows, u32 cols, f32 scale[cols], zstd frame of
 * the codes as two byte planes (all low bytes, then all high bytes). S_direct of a venue
 * without a split is empty (loaded 0): nothing to decode. */
static lux_status decode_s(lux_venue *v, lux_arena *a, int sec, unsigned char *buf,
                           size_t len, uint64_t loaded, lux_diag *d)
{
    const char *sn = lpv_sec_name[sec];
    size_t m = (size_t)v->nchannels * v->ncaches, n = v->nlum;
    float *S = sec == SEC_SD ? v->S_direct : v->S;
    if (sec == SEC_SD && loaded == 0)
        return len == 0 ? LUX_OK
                        : lux_diag_set(d, LUX_EFORMAT, 0, sn, "data in an empty section");
    lpv_io c = {buf, len, 0, 0, 0};
    uint32_t mbits = 0, rows = 0, cols = 0;
    io_u32(&c, &mbits);
    io_u32(&c, &rows);
    io_u32(&c, &cols);
    if (c.bad || mbits < 3 || mbits > 11 || rows != m || cols != n)
        return lux_diag_set(d, LUX_EFORMAT, 0, sn, "bad S header (%u bits, %u x %u)", mbits,
                            rows, cols);
    size_t scale_pos = c.pos;
    if (n * 4 > len - c.pos)
        return lux_diag_set(d, LUX_EFORMAT, 0, sn, "truncated column scales");
    c.pos += n * 4;
    const unsigned char *z = buf + c.pos;
    size_t zlen = len - c.pos;
    unsigned long long fcs = ZSTD_getFrameContentSize(z, zlen);
    if (fcs != (unsigned long long)loaded)
        return lux_diag_set(d, LUX_EFORMAT, 0, sn, "compressed frame holds %llu bytes, "
                            "expected %llu", fcs, (unsigned long long)loaded);
    unsigned char *codes, *wk;
    size_t wsz = ZSTD_estimateDCtxSize();
    lux_status st = arena_alloc(a, (size_t)loaded, 0, (void **)&codes);
    if (st == LUX_OK)
        st = arena_alloc(a, wsz, 64, (void **)&wk);
    if (st != LUX_OK)
        return lux_diag_set(d, st, 0, sn, "no arena memory to decode S");
    ZSTD_DCtx *dc = ZSTD_initStaticDCtx(wk, wsz);
    if (dc == NULL)
        return lux_diag_set(d, LUX_ENOMEM, 0, sn, "zstd context does not fit");
    size_t got = ZSTD_decompressDCtx(dc, codes, (size_t)loaded, z, zlen);
    if (ZSTD_isError(got) || got != loaded)
        return lux_diag_set(d, LUX_EFORMAT, 0, sn, "zstd: %s",
                            ZSTD_isError(got) ? ZSTD_getErrorName(got) : "short frame");
    size_t mn = m * n;
    for (size_t j = 0; j < n; j++) {
        float scale = 0;
        lpv_io sc = {buf, len, scale_pos + 4 * j, 0, 0};
        io_f32(&sc, &scale);
        if (sc.bad || scale < 0)
            return lux_diag_set(d, LUX_EFORMAT, 0, sn, "column %zu: bad scale", j);
        for (size_t i = 0; i < m; i++) {
            size_t k = j * m + i;
            uint32_t code = (uint32_t)codes[k] | (uint32_t)codes[mn + k] << 8;
            if ((code >> mbits) >= (1u << S_EBITS))
                return lux_diag_set(d, LUX_EFORMAT, 0, sn, "entry (%zu, %zu): bad code", i, j);
            S[k] = (float)(lpv_s_decode(code, (int)mbits) * scale);
        }
    }
    if (sec == SEC_SD) /* S was read as the bounced part: make it the total */
        for (size_t k = 0; k < mn; k++)
            v->S[k] += S[k];
    return LUX_OK;
}

/* Photometry section: u32 ntables, then each table (lpv_io_ies). A sizing pass finds the
 * tables and candela counts, which must give the header's loaded size exactly; then the
 * tables are read into the arena and every ies luminaire's table index is checked. */
static lux_status decode_phot(lux_venue *v, void *mem, unsigned char *buf, size_t len,
                              uint64_t loaded, lux_diag *d)
{
    const char *sn = lpv_sec_name[SEC_PHOT];
    lpv_io c = {buf, len, 0, 0, 0};
    uint32_t nt = 0;
    uint64_t ncd = 0;
    io_u32(&c, &nt);
    if (c.bad || nt > LPV_MAX_LUM)
        return lux_diag_set(d, LUX_EFORMAT, 0, sn, "bad table count");
    for (uint32_t k = 0; k < nt && !c.bad; k++) {
        lpv_io q = c;
        uint32_t cnt[2] = {0, 0};
        io_u32(&q, &cnt[0]);
        io_u32(&q, &cnt[1]);
        if (q.bad || cnt[0] < 2 || cnt[0] > IES_MAX_ANGLES || cnt[1] < 1 ||
            cnt[1] > IES_MAX_ANGLES)
            return lux_diag_set(d, LUX_EFORMAT, 0, sn, "table %u: bad angle counts", k);
        uint64_t need = 4 * (7 + (uint64_t)cnt[0] + cnt[1] + (uint64_t)cnt[0] * cnt[1]);
        if (need > c.len - c.pos)
            return lux_diag_set(d, LUX_EFORMAT, 0, sn, "table %u: truncated", k);
        c.pos += (size_t)need;
        ncd += (uint64_t)cnt[0] * cnt[1];
    }
    if (c.pos != len || lpv_phot_bytes(nt, ncd) != loaded)
        return lux_diag_set(d, LUX_EFORMAT, 0, sn, "tables do not match the header's size");
    lux_ies *tabs = NULL;
    double *cd = NULL;
    lux_arena sub; /* the block lpv_load set aside: lpv_phot_bytes(nt, ncd) */
    arena_init(&sub, mem, (size_t)loaded, 0);
    lux_status st = arena_alloc(&sub, nt * sizeof(lux_ies), 16, (void **)&tabs);
    if (st == LUX_OK)
        st = arena_alloc(&sub, (size_t)ncd * sizeof(double), 16, (void **)&cd);
    if (st != LUX_OK)
        return lux_diag_set(d, st, 0, sn, "no arena memory for the tables");
    c.pos = 4;
    for (uint32_t k = 0; k < nt && !c.bad; k++) {
        memset(&tabs[k], 0, sizeof tabs[k]);
        tabs[k].cd = cd;
        lpv_io_ies(&c, &tabs[k]);
        tabs[k].cd_cap = (size_t)tabs[k].nv * (size_t)tabs[k].nh;
        for (int i = 0; i < tabs[k].nv * tabs[k].nh && !c.bad; i++)
            if (cd[i] < 0)
                c.bad = 1;
        for (int i = 1; i < tabs[k].nv && !c.bad; i++)
            if (!(tabs[k].v[i] > tabs[k].v[i - 1]))
                c.bad = 1;
        for (int i = 1; i < tabs[k].nh && !c.bad; i++)
            if (!(tabs[k].h[i] > tabs[k].h[i - 1]))
                c.bad = 1;
        cd += tabs[k].cd_cap;
    }
    if (c.bad)
        return lux_diag_set(d, LUX_EFORMAT, 0, sn, "malformed table (angles not increasing, "
                                                   "negative or non-finite candela)");
    v->nies = nt;
    v->ies = tabs;
    for (uint32_t j = 0; j < v->nlum; j++)
        if (v->lum[j].type == LUX_LUM_IES && v->lum[j].ies_table >= nt)
            return lux_diag_set(d, LUX_ERANGE, 0, sn, "luminaire %u: table %u of %u", j,
                                v->lum[j].ies_table, nt);
    return LUX_OK;
}

/* zstd frame buf[0..len) of exactly `loaded` bytes into arena scratch *out. */
static lux_status unzstd(lux_arena *a, const char *sn, const unsigned char *buf, size_t len,
                         uint64_t loaded, unsigned char **out, lux_diag *d)
{
    unsigned long long fcs = ZSTD_getFrameContentSize(buf, len);
    if (fcs != (unsigned long long)loaded)
        return lux_diag_set(d, LUX_EFORMAT, 0, sn, "compressed frame holds %llu bytes, "
                            "expected %llu (truncated or corrupt)", fcs,
                            (unsigned long long)loaded);
    unsigned char *wk;
    size_t wsz = ZSTD_estimateDCtxSize();
    lux_status st = arena_alloc(a, (size_t)loaded, 0, (void **)out);
    if (st == LUX_OK)
        st = arena_alloc(a, wsz, 64, (void **)&wk);
    if (st != LUX_OK)
        return lux_diag_set(d, st, 0, sn, "no arena memory to decode the section");
    ZSTD_DCtx *dc = ZSTD_initStaticDCtx(wk, wsz);
    if (dc == NULL)
        return lux_diag_set(d, LUX_ENOMEM, 0, sn, "zstd context does not fit");
    size_t got = ZSTD_decompressDCtx(dc, *out, (size_t)loaded, buf, len);
    if (ZSTD_isError(got) || got != loaded)
        return lux_diag_set(d, LUX_EFORMAT, 0, sn, "zstd: %s",
                            ZSTD_isError(got) ? ZSTD_getErrorName(got) : "short frame");
    return LUX_OK;
}

/* The low-rank sections (see the enum): every pointer, index and value checked. In a
 * low-rank venue the dense S sections are empty (read_head checked their sizes). */
static lux_status decode_lowrank(lux_venue *v, lux_arena *a, int sec, unsigned char *buf,
                                 size_t len, uint64_t loaded, lux_diag *d)
{
    const char *sn = lpv_sec_name[sec];
    if (sec != SEC_SDS && sec != SEC_SLR)
        return len == 0 ? LUX_OK : lux_diag_set(d, LUX_EFORMAT, 0, sn, "data in an empty section");
    if (loaded == 0)
        return len == 0 ? LUX_OK : lux_diag_set(d, LUX_EFORMAT, 0, sn, "data in an empty section");
    unsigned char *raw;
    lux_status st = unzstd(a, sn, buf, len, loaded, &raw, d);
    if (st != LUX_OK)
        return st;
    lpv_io c = {raw, (size_t)loaded, 0, 0, 0};
    const size_t n = v->nlum, m = (size_t)v->nchannels * v->ncaches;
    if (sec == SEC_SDS) {
        const size_t nnz = ((size_t)loaded - 4 * (n + 1)) / 8;
        for (size_t j = 0; j <= n; j++)
            io_u32(&c, &v->sd_ptr[j]);
        for (size_t j = 0; j < n; j++)
            if (v->sd_ptr[j] > v->sd_ptr[j + 1])
                return lux_diag_set(d, LUX_EFORMAT, 0, sn, "column %zu: bad extent", j);
        if (v->sd_ptr[0] != 0 || v->sd_ptr[n] != nnz)
            return lux_diag_set(d, LUX_EFORMAT, 0, sn, "columns hold %u of %zu entries",
                                v->sd_ptr[n], nnz);
        for (size_t e = 0; e < nnz; e++)
            io_u32(&c, &v->sd_idx[e]);
        for (size_t j = 0; j < n; j++)
            for (uint32_t e = v->sd_ptr[j]; e < v->sd_ptr[j + 1]; e++)
                if (v->sd_idx[e] >= v->ncaches || (e > v->sd_ptr[j] && v->sd_idx[e] <= v->sd_idx[e - 1]))
                    return lux_diag_set(d, LUX_EFORMAT, 0, sn, "column %zu: cache index %u "
                                        "out of range or out of order", j, v->sd_idx[e]);
        for (size_t e = 0; e < nnz && !c.bad; e++) {
            io_f32(&c, &v->sd_val[e]);
            if (!(v->sd_val[e] >= 0))
                c.bad = 1;
        }
        return c.bad ? lux_diag_set(d, LUX_EFORMAT, 0, sn, "bad or negative value") : LUX_OK;
    }
    uint32_t k = 0;
    io_u32(&c, &k);
    io_f32(&c, &v->s_rank_error);
    if (c.bad || k != v->s_rank || !(v->s_rank_error >= 0))
        return lux_diag_set(d, LUX_EFORMAT, 0, sn, "rank %u or error %g does not match the "
                            "section's size", k, (double)v->s_rank_error);
    for (size_t q = 0; q < m * k && !c.bad; q++)
        io_f32(&c, &v->sb_U[q]);
    for (size_t q = 0; q < (size_t)k * n && !c.bad; q++)
        io_f32(&c, &v->sb_C[q]);
    return c.bad ? lux_diag_set(d, LUX_EFORMAT, 0, sn, "non-finite value in U or C") : LUX_OK;
}

lux_status lpv_load(const char *path, lux_arena *a, lux_venue *v, lux_diag *d)
{
    FILE *f;
    memset(v, 0, sizeof *v);
    lux_status s = open_file(path, &f, d);
    if (s != LUX_OK)
        return s;
    lpv_head h;
    s = read_head(f, path, &h, NULL, d);
    const uint32_t *n = h.counts;
    void *p9 = NULL; /* the photometry tables' block */
    if (s == LUX_OK) {
        v->nsurfaces = n[0];
        v->ncaches = n[1];
        v->nlum = n[2];
        v->nviews = n[3];
        v->nverts = n[4];
        v->ntris = n[5];
        v->nchannels = n[6];
        v->memory_budget = h.memory_budget;
        v->ngrids = n[7];
        v->ngpoints = n[8];
        void *p[LPV_NARRAYS];
        size_t sz[LPV_NARRAYS];
        array_sizes(&h, sz);
        for (int i = 0; i < LPV_NARRAYS && s == LUX_OK; i++)
            if ((s = arena_alloc(a, sz[i], 0, &p[i])) != LUX_OK)
                lux_diag_set(d, s, 0, "header", "no arena memory for the venue arrays");
        if (s == LUX_OK) {
            v->surfaces = p[0];
            v->caches = p[1];
            v->lum = p[2];
            v->views = p[3];
            v->verts = p[4];
            v->tris = p[5];
            v->tri_surface = p[6];
            v->S = sz[7] > 0 ? p[7] : NULL;
            v->grids = v->ngrids ? p[8] : NULL;
            v->gp_pos = v->ngrids ? p[9] : NULL;
            v->gp_nrm = v->ngrids ? p[10] : NULL;
            v->G_direct = v->ngrids ? p[11] : NULL;
            v->G_bounced = v->ngrids ? p[12] : NULL;
            v->S_direct = sz[13] > 0 ? p[13] : NULL;
            v->cache_reach = sz[20] > 0 ? p[20] : NULL;
            p9 = p[14];
            if (sz[15] > 0) { /* the low-rank form (decode_lowrank fills it) */
                v->s_form = LUX_S_LOWRANK;
                v->sd_ptr = p[15];
                v->sd_idx = p[16];
                v->sd_val = p[17];
                v->sb_U = p[18];
                v->sb_C = p[19];
                v->s_rank = (uint32_t)lr_rank(&h);
            }
        }
    }
    for (int i = 0; i < h.nsect && s == LUX_OK; i++) {
        size_t mark = arena_mark(a);
        unsigned char *buf = NULL;
        s = read_section(f, a, &h, i, &buf, d);
        if (s == LUX_OK && (i == SEC_SDS || i == SEC_SLR ||
                            (v->s_form == LUX_S_LOWRANK && (i == SEC_S || i == SEC_SD))))
            s = decode_lowrank(v, a, i, buf, (size_t)h.sect[i].stored, h.sect[i].loaded, d);
        else if (s == LUX_OK)
            s = (i == SEC_S || i == SEC_SD)
                    ? decode_s(v, a, i, buf, (size_t)h.sect[i].stored, h.sect[i].loaded, d)
                : i == SEC_PHOT
                    ? decode_phot(v, p9, buf, (size_t)h.sect[i].stored, h.sect[i].loaded, d)
                    : decode_records(v, i, buf, (size_t)h.sect[i].stored, d);
        arena_reset_to(a, mark);
    }
    fclose(f);
    if (s == LUX_OK)
        s = load_parts(v, a, d);
    if (s != LUX_OK)
        memset(v, 0, sizeof *v);
    return s;
}
