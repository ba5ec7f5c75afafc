/* The .lpv venue file, writer side (luxbake and the tests; the runtime binary does not
 * link it): encode every section with the codec of lpv_fmt.h, compress S, and write the
 * whole atomically. Host side: uses malloc. */
#include "lpv.h"
#include "lpv_fmt.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zstd.h>

#include "afile.h"
#include "interp.h"

static uint32_t s_encode(double v, int mbits)
{
    if (!(v > 0))
        return 0;
    int e = 0;
    double f = frexp(v, &e); /* v = f 2^e, f in [0.5, 1) */
    int ex = -e;             /* v in [2^-(ex+1), 2^-ex) */
    if (v >= 1.0)
        return ((uint32_t)1 << mbits) - 1; /* the maximum itself: ex 0, mantissa all ones */
    if (ex >= (1 << S_EBITS) - 1)
        return 0;
    double frac = f * 2.0 - 1.0; /* [0, 1) */
    uint32_t m = (uint32_t)lround(frac * (double)(1u << mbits));
    if (m == (1u << mbits)) { /* rounding carried into the next binade */
        m = 0;
        ex -= 1;
        if (ex < 0)
            return ((uint32_t)1 << mbits) - 1;
    }
    return (uint32_t)(ex + 1) << mbits | m;
}

/* Encode the matrix S (laid out as venue S) into a malloc'd section; returns its size in
 * *len and adds each row's sum and absolute coding error into rowsum and rowerr (size m),
 * so that the error of S = Sd + Sb is measured over both parts. */
static lux_status encode_s(const lux_venue *v, const float *S, const lpv_write_opts *o,
                           unsigned char **out, size_t *len, uint64_t *loaded, double *rowsum,
                           double *rowerr)
{
    size_t m = (size_t)v->nchannels * v->ncaches, n = v->nlum, mn = m * n;
    int bits = (o && o->quant_bits) ? o->quant_bits : 16;
    int mbits = bits - S_EBITS;
    if (mbits < 3)
        mbits = 3;
    if (mbits > 11)
        mbits = 11;
    double drop = o ? o->drop : 0.0;
    int level = (o && o->zstd_level) ? o->zstd_level : 9;
    size_t codes_len = 2 * mn;
    unsigned char *codes = malloc(codes_len ? codes_len : 1);
    float *scale = malloc((n ? n : 1) * sizeof *scale);
    size_t zcap = ZSTD_compressBound(codes_len);
    size_t head = 12 + 4 * n;
    unsigned char *sec = malloc(head + zcap);
    lux_status st = LUX_OK;
    if (!codes || !scale || !sec) {
        st = LUX_ENOMEM;
        goto done;
    }
    for (size_t j = 0; j < n; j++) {
        const float *col = S + j * m;
        double smax = 0;
        for (size_t i = 0; i < m; i++) {
            if (!isfinite(col[i]) || col[i] < 0) {
                st = LUX_EINVAL;
                goto done;
            }
            if (col[i] > smax)
                smax = col[i];
        }
        scale[j] = (float)smax;
        for (size_t i = 0; i < m; i++) {
            double x = col[i];
            uint32_t code = (smax > 0 && x >= drop * smax) ? s_encode(x / (double)scale[j], mbits) : 0;
            double back = lpv_s_decode(code, mbits) * (double)scale[j];
            rowsum[i] += x;
            rowerr[i] += fabs(back - x);
            codes[j * m + i] = (unsigned char)(code & 0xff);
            codes[mn + j * m + i] = (unsigned char)(code >> 8);
        }
    }
    lpv_io c = {sec, head, 0, 1, 0};
    uint32_t u = (uint32_t)mbits, r = (uint32_t)m, k = (uint32_t)n;
    io_u32(&c, &u);
    io_u32(&c, &r);
    io_u32(&c, &k);
    for (size_t j = 0; j < n; j++)
        io_f32(&c, &scale[j]);
    size_t zl = ZSTD_compress(sec + head, zcap, codes, codes_len, level);
    if (ZSTD_isError(zl)) {
        st = LUX_EIO;
        goto done;
    }
    *out = sec;
    sec = NULL;
    *len = head + zl;
    *loaded = codes_len;
done:
    free(codes);
    free(scale);
    free(sec);
    return st;
}

/* Encode the fixed-record section i of v into a malloc'd buffer. */
static lux_status encode_records(lux_venue *v, int i, unsigned char **out, size_t *len)
{
    static const int cidx[LPV_NSECT] = {-1, 0, 1, 2, 3, 4, 5, -1, 6, -1, -1, -1, -1, 1};
    uint32_t counts[7] = {v->nsurfaces, v->ncaches, v->nlum, v->nviews, v->nverts, v->ntris,
                          v->ngrids};
    size_t cnt = i == SEC_META ? 1 : i == SEC_REACH && v->cache_reach == NULL ? 0 : counts[cidx[i]];
    size_t n = cnt * lpv_rec_bytes(i);
    if (i == SEC_GRID)
        n += (size_t)v->ngpoints * 24 + (size_t)v->nchannels * v->ngpoints * v->nlum * 8;
    unsigned char *b = malloc(n ? n : 1);
    if (b == NULL)
        return LUX_ENOMEM;
    lpv_io c = {b, n, 0, 1, 0};
    for (size_t k = 0; k < cnt; k++) {
        switch (i) {
        case SEC_META: lpv_io_meta(&c, v); break;
        case SEC_SURF: lpv_io_surface(&c, &v->surfaces[k]); break;
        case SEC_CACHE: lpv_io_cache(&c, &v->caches[k]); break;
        case SEC_LUM: lpv_io_lum(&c, &v->lum[k]); break;
        case SEC_VIEW: lpv_io_view(&c, &v->views[k]); break;
        case SEC_VERT: io_f32v(&c, &v->verts[3 * k], 3); break;
        case SEC_TRI: lpv_io_tri(&c, &v->tris[3 * k], &v->tri_surface[k]); break;
        case SEC_GRID: lpv_io_grid(&c, &v->grids[k]); break;
        case SEC_REACH: io_bytes(&c, &v->cache_reach[k * LUX_REACH_DIRS], LUX_REACH_DIRS); break;
        default: break;
        }
    }
    if (i == SEC_GRID) {
        size_t ng = (size_t)v->nchannels * v->ngpoints * v->nlum;
        for (size_t k = 0; k < v->ngpoints; k++) {
            io_f32v(&c, &v->gp_pos[3 * k], 3);
            io_f32v(&c, &v->gp_nrm[3 * k], 3);
        }
        for (size_t k = 0; k < ng; k++)
            io_f32(&c, &v->G_direct[k]);
        for (size_t k = 0; k < ng; k++)
            io_f32(&c, &v->G_bounced[k]);
    }
    *out = b;
    *len = n;
    return LUX_OK;
}

/* Encode the photometry tables; *loaded = the arena bytes they take when loaded. */
static lux_status encode_phot(const lux_venue *v, unsigned char **out, size_t *len,
                              uint64_t *loaded)
{
    size_t n = 4;
    uint64_t ncd = 0;
    for (uint32_t k = 0; k < v->nies; k++) {
        const lux_ies *t = &v->ies[k];
        size_t c = (size_t)t->nv * (size_t)t->nh;
        n += 4 * (7 + (size_t)t->nv + (size_t)t->nh + c);
        ncd += c;
    }
    unsigned char *b = malloc(n);
    if (b == NULL)
        return LUX_ENOMEM;
    lpv_io c = {b, n, 0, 1, 0};
    uint32_t nt = v->nies;
    io_u32(&c, &nt);
    for (uint32_t k = 0; k < v->nies; k++) {
        lux_ies t = v->ies[k]; /* the codec takes non-const tables; writing reads only */
        lpv_io_ies(&c, &t);
    }
    *out = b;
    *len = n;
    *loaded = lpv_phot_bytes(nt, ncd);
    return c.bad ? LUX_EINVAL : LUX_OK;
}

/* The low-rank sections of v into sec/len/loaded (see the enum); lossless. */
static lux_status encode_lowrank(const lux_venue *v, const lpv_write_opts *o,
                                 unsigned char **sec, size_t *len, uint64_t *loaded)
{
    const size_t n = v->nlum, m = (size_t)v->nchannels * v->ncaches, k = v->s_rank;
    const size_t nnz = v->sd_ptr[n];
    const size_t raw_len[2] = {4 * (n + 1) + 8 * nnz, 8 + 4 * k * (m + n)};
    const int id[2] = {SEC_SDS, SEC_SLR};
    int level = (o && o->zstd_level) ? o->zstd_level : 9;
    for (int t = 0; t < 2; t++) {
        unsigned char *raw = malloc(raw_len[t]);
        size_t zcap = ZSTD_compressBound(raw_len[t]);
        unsigned char *z = malloc(zcap);
        if (!raw || !z) {
            free(raw);
            free(z);
            return LUX_ENOMEM;
        }
        lpv_io c = {raw, raw_len[t], 0, 1, 0};
        lux_venue w = *v; /* the codec takes non-const pointers; nothing is written through */
        if (t == 0) {
            for (size_t j = 0; j <= n; j++)
                io_u32(&c, &w.sd_ptr[j]);
            for (size_t e = 0; e < nnz; e++)
                io_u32(&c, &w.sd_idx[e]);
            for (size_t e = 0; e < nnz; e++)
                io_f32(&c, &w.sd_val[e]);
        } else {
            uint32_t kk = (uint32_t)k;
            io_u32(&c, &kk);
            io_f32(&c, &w.s_rank_error);
            for (size_t q = 0; q < m * k; q++)
                io_f32(&c, &w.sb_U[q]);
            for (size_t q = 0; q < k * n; q++)
                io_f32(&c, &w.sb_C[q]);
        }
        size_t zl = c.bad ? 0 : ZSTD_compress(z, zcap, raw, raw_len[t], level);
        free(raw);
        if (c.bad || ZSTD_isError(zl)) {
            free(z);
            return c.bad ? LUX_EINVAL : LUX_EIO;
        }
        sec[id[t]] = z;
        len[id[t]] = zl;
        loaded[id[t]] = raw_len[t];
    }
    return LUX_OK;
}

/* The S and S_direct sections: with a split, S holds max(0, S - S_direct) and S_direct
 * the direct part; without one S is stored whole and S_direct is empty. *err: the
 * recorded compression error of the total (DESIGN.md). */
static lux_status encode_parts(const lux_venue *v, const lpv_write_opts *o,
                               unsigned char **sec, size_t *len, uint64_t *loaded,
                               double *err)
{
    size_t m = (size_t)v->nchannels * v->ncaches, mn = m * v->nlum;
    if (v->s_form == LUX_S_LOWRANK) {
        *err = 0; /* stored as it is */
        return encode_lowrank(v, o, sec, len, loaded);
    }
    double *rowsum = calloc(m ? m : 1, sizeof *rowsum);
    double *rowerr = calloc(m ? m : 1, sizeof *rowerr);
    float *Sb = v->S_direct ? malloc((mn ? mn : 1) * sizeof *Sb) : NULL;
    lux_status st = LUX_OK;
    if (!rowsum || !rowerr || (v->S_direct && !Sb))
        st = LUX_ENOMEM;
    for (size_t k = 0; st == LUX_OK && Sb && k < mn; k++) {
        float b = v->S[k] - v->S_direct[k];
        Sb[k] = b > 0 ? b : 0.0f;
    }
    if (st == LUX_OK)
        st = encode_s(v, Sb ? Sb : v->S, o, &sec[SEC_S], &len[SEC_S], &loaded[SEC_S], rowsum,
                      rowerr);
    if (st == LUX_OK && v->S_direct)
        st = encode_s(v, v->S_direct, o, &sec[SEC_SD], &len[SEC_SD], &loaded[SEC_SD], rowsum,
                      rowerr);
    double worst = 0;
    for (size_t i = 0; st == LUX_OK && i < m; i++)
        if (rowsum[i] > 0 && rowerr[i] / rowsum[i] > worst)
            worst = rowerr[i] / rowsum[i];
    *err = worst;
    free(rowsum);
    free(rowerr);
    free(Sb);
    return st;
}

lux_status lpv_write(const char *path, const lux_venue *vin, const lpv_write_opts *opt,
                     double *out_error, lux_diag *d)
{
    return lpv_write_version(path, vin, opt, LPV_VERSION, out_error, d);
}

lux_status lpv_write_version(const char *path, const lux_venue *vin, const lpv_write_opts *opt,
                             int version, double *out_error, lux_diag *d)
{
    lux_venue v = *vin; /* a shallow copy: the codec needs non-const pointers; nothing is
                           written through them */
    if (v.nchannels != 1 && v.nchannels != 3)
        return lux_diag_set(d, LUX_EINVAL, 0, "header", "channel count %u", v.nchannels);
    if (v.ncaches > LPV_MAX_CACHES || v.nlum > LPV_MAX_LUM || v.nsurfaces > LPV_MAX_SURF ||
        v.nviews > LPV_MAX_VIEWS || v.nverts > LPV_MAX_VERTS || v.ntris > LPV_MAX_TRIS ||
        v.ngrids > LPV_MAX_GRIDS || v.ngpoints > LPV_MAX_GPOINTS ||
        (v.ngrids == 0) != (v.ngpoints == 0))
        return lux_diag_set(d, LUX_ERANGE, 0, "header", "a count exceeds the format's limits");
    unsigned char *sec[LPV_NSECT] = {0};
    size_t len[LPV_NSECT] = {0};
    uint64_t loaded[LPV_NSECT] = {0};
    double err = 0;
    lux_status s = encode_parts(&v, opt, sec, len, loaded, &err);
    if (s == LUX_EINVAL)
        lux_diag_set(d, s, 0, "S", "S holds a negative or non-finite entry");
    if (s == LUX_OK) {
        s = encode_phot(&v, &sec[SEC_PHOT], &len[SEC_PHOT], &loaded[SEC_PHOT]);
        if (s == LUX_EINVAL)
            lux_diag_set(d, s, 0, "photometry", "a table holds a non-finite value");
    }
    v.bake.s_error = (float)err;
    v.bake.s_drop = opt ? (float)opt->drop : 0.0f;
    v.bake.channels = v.nchannels;
    if (version != 2 && version != LPV_VERSION)
        return lux_diag_set(d, LUX_EINVAL, 0, "header", "cannot write version %d", version);
    const int nsect = version == 2 ? LPV_NSECT_V2 : LPV_NSECT;
    const size_t hbytes = LPV_HEADER_FOR(nsect);
    if (s == LUX_OK && nsect == LPV_NSECT_V2 && v.s_form != LUX_S_DENSE)
        s = lux_diag_set(d, LUX_EINVAL, 0, "header", "version 2 holds no low-rank S");
    for (int i = 0; i < LPV_NSECT && s == LUX_OK; i++)
        if ((i <= SEC_PHOT && i != SEC_S && i != SEC_SD && i != SEC_PHOT) ||
            (i == SEC_REACH && nsect == LPV_NSECT))
            s = encode_records(&v, i, &sec[i], &len[i]);

    lpv_head h;
    memset(&h, 0, sizeof h);
    h.version = nsect == LPV_NSECT ? LPV_VERSION : 2;
    h.header_bytes = (uint32_t)hbytes;
    uint32_t cn[LPV_NCOUNTS] = {v.nsurfaces, v.ncaches, v.nlum, v.nviews, v.nverts, v.ntris,
                                v.nchannels, v.ngrids, v.ngpoints};
    memcpy(h.counts, cn, sizeof cn);
    h.memory_budget = v.memory_budget;
    uint64_t off = hbytes;
    for (int i = 0; i < nsect && s == LUX_OK; i++) {
        h.sect[i].offset = off;
        h.sect[i].stored = len[i];
        h.sect[i].loaded =
            (i == SEC_S || i == SEC_SD || i == SEC_PHOT || i >= SEC_SDS) ? loaded[i] : len[i];
        h.sect[i].crc = lpv_crc(sec[i], len[i]);
        off += len[i];
    }
    unsigned char hb[LPV_HEADER_BYTES];
    lpv_io c = {hb, hbytes, 0, 1, 0};
    lpv_io_head(&c, &h, nsect);
    h.crc = lpv_crc(hb, hbytes - 4);
    io_u32(&c, &h.crc);

    char tmp[AFILE_TMP_MAX];
    FILE *f = NULL;
    if (s == LUX_OK) {
        f = afile_open(path, tmp);
        if (f == NULL)
            s = lux_diag_set(d, LUX_EIO, 0, NULL, "cannot create %s: %s", tmp, strerror(errno));
    } else if (s == LUX_ENOMEM) {
        lux_diag_set(d, s, 0, NULL, "out of memory while encoding");
    }
    if (f != NULL) {
        int ok = fwrite(hb, 1, hbytes, f) == hbytes;
        for (int i = 0; i < nsect && ok; i++)
            ok = len[i] == 0 || fwrite(sec[i], 1, len[i], f) == len[i]; /* empty S_direct */
        if (afile_commit(f, ok, tmp, path) != 0)
            s = lux_diag_set(d, LUX_EIO, 0, NULL, "write failed: %s", strerror(errno));
    }
    for (int i = 0; i < LPV_NSECT; i++)
        free(sec[i]);
    if (s == LUX_OK && out_error != NULL)
        *out_error = err;
    return s;
}
