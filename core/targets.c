/* Targets, importance and its history: see targets.h. Files are read and written with
 * POSIX calls into caller-owned memory, so nothing here allocates. */
#include "targets.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

#include "afile.h"
#include "photo.h"

#define STATE_MAGIC "LPIH"
#define STATE_VERSION 1u

size_t tgt_text_bytes(uint32_t ncaches)
{
    return (size_t)64 * 1024 + (size_t)32 * ncaches;
}

size_t tgt_set_bytes(uint32_t ncaches, uint32_t nchannels)
{
    size_t m = (size_t)ncaches * nchannels;
    return arena_need(m * sizeof(double), 16) + arena_need(ncaches * sizeof(double), 16) +
           2 * arena_need(ncaches, 16);
}

size_t tgt_history_bytes(uint32_t ncaches, uint32_t nchannels)
{
    size_t m = (size_t)ncaches * nchannels;
    return 2 * arena_need(ncaches * sizeof(float), 16) + arena_need(m * sizeof(float), 16);
}

lux_status tgt_set_init(tgt_set *t, lux_arena *a, uint32_t ncaches, uint32_t nchannels)
{
    memset(t, 0, sizeof *t);
    if (ncaches == 0 || (nchannels != 1 && nchannels != 3))
        return LUX_EINVAL;
    size_t m = (size_t)ncaches * nchannels;
    void *p1, *p2, *p3, *p4;
    lux_status s;
    if ((s = arena_array(a, m, sizeof(double), &p1)) != LUX_OK ||
        (s = arena_array(a, ncaches, sizeof(double), &p2)) != LUX_OK ||
        (s = arena_array(a, ncaches, 1, &p3)) != LUX_OK ||
        (s = arena_array(a, ncaches, 1, &p4)) != LUX_OK)
        return s;
    t->ncaches = ncaches;
    t->nchannels = nchannels;
    t->lux = p1;
    t->importance = p2;
    t->painted = p3;
    t->selected = p4;
    memset(t->selected, 0, ncaches);
    tgt_set_clear(t, TGT_V_DEFAULT);
    return LUX_OK;
}

lux_status tgt_history_init(tgt_history *h, lux_arena *a, uint32_t ncaches,
                            uint32_t nchannels)
{
    memset(h, 0, sizeof *h);
    if (ncaches == 0 || (nchannels != 1 && nchannels != 3))
        return LUX_EINVAL;
    void *p1, *p2, *p3;
    lux_status s;
    if ((s = arena_array(a, ncaches, sizeof(float), &p1)) != LUX_OK ||
        (s = arena_array(a, ncaches, sizeof(float), &p2)) != LUX_OK ||
        (s = arena_array(a, (size_t)ncaches * nchannels, sizeof(float), &p3)) != LUX_OK)
        return s;
    h->ncaches = ncaches;
    h->nchannels = nchannels;
    h->h = p1;
    h->last_imp = p2;
    h->last_lux = p3;
    tgt_history_reset(h, TGT_V_DEFAULT);
    return LUX_OK;
}

void tgt_set_clear(tgt_set *t, double v)
{
    size_t m = (size_t)t->ncaches * t->nchannels;
    for (size_t i = 0; i < m; i++)
        t->lux[i] = 0;
    for (uint32_t c = 0; c < t->ncaches; c++) {
        t->importance[c] = v;
        t->painted[c] = 0;
    }
    t->npainted = 0;
    t->v = v;
    t->ngrid = 0;
}

lux_status tgt_set_grid(tgt_set *t, const tgt_grid_req *r)
{
    if (t->ngrid >= TGT_GRID_REQ_MAX)
        return LUX_ERANGE;
    int any = r->has_level || r->has_min || r->has_max || r->has_uniformity;
    if (!any || (r->has_level && !(isfinite(r->level) && r->level >= 0 &&
                                   isfinite(r->importance) && r->importance >= 0)) ||
        (r->has_min && !(isfinite(r->min) && r->min >= 0)) ||
        (r->has_max && !(isfinite(r->max) && r->max >= 0)) ||
        (r->has_min && r->has_max && r->min > r->max) ||
        (r->has_uniformity && !(r->uniformity > 0 && r->uniformity <= 1)))
        return LUX_EINVAL;
    t->grid[t->ngrid++] = *r;
    return LUX_OK;
}

double tgt_luminance(const double rgb[3])
{
    return lux_luma(rgb);
}

/* Colour normalised to luminance 1 (white when col is NULL). */
static lux_status unit_colour(const double *col, double out[3])
{
    if (col == NULL) {
        out[0] = out[1] = out[2] = 1;
        return LUX_OK;
    }
    for (int k = 0; k < 3; k++)
        if (!isfinite(col[k]) || col[k] < 0)
            return LUX_EINVAL;
    double y = tgt_luminance(col);
    if (!(y > 0))
        return LUX_EINVAL;
    for (int k = 0; k < 3; k++)
        out[k] = col[k] / y;
    return LUX_OK;
}

static void mark(tgt_set *t, uint32_t c, double imp)
{
    t->importance[c] = imp;
    if (!t->painted[c]) {
        t->painted[c] = 1;
        t->npainted++;
    }
}

lux_status tgt_set_cache(tgt_set *t, uint32_t c, double e, const double col[3], double imp)
{
    if (c >= t->ncaches)
        return LUX_ERANGE;
    if (!isfinite(e) || e < 0 || !isfinite(imp) || imp < 0)
        return LUX_EINVAL;
    double u[3];
    if (unit_colour(col, u) != LUX_OK)
        return LUX_EINVAL;
    if (t->nchannels == 1)
        t->lux[c] = e;
    else
        for (uint32_t k = 0; k < 3; k++)
            t->lux[(size_t)k * t->ncaches + c] = e * u[k];
    mark(t, c, imp);
    return LUX_OK;
}

lux_status tgt_set_cache_luminance(tgt_set *t, const lux_venue *v, uint32_t c, double l,
                                   const double col[3], double imp)
{
    if (c >= t->ncaches || c >= v->ncaches)
        return LUX_ERANGE;
    if (!isfinite(l) || l < 0 || !isfinite(imp) || imp < 0)
        return LUX_EINVAL;
    double u[3];
    if (unit_colour(col, u) != LUX_OK)
        return LUX_EINVAL;
    const float *rho = v->caches[c].rho;
    if (t->nchannels == 1) {
        double r[3] = {rho[0], rho[1], rho[2]};
        double g = tgt_luminance(r);
        if (l > 0 && !(g > 0))
            return LUX_EINVAL;
        t->lux[c] = l > 0 ? LUX_PI * l / g : 0;
    } else {
        for (uint32_t k = 0; k < 3; k++) {
            double lk = l * u[k];
            if (lk > 0 && !(rho[k] > 0))
                return LUX_EINVAL;
            t->lux[(size_t)k * t->ncaches + c] = lk > 0 ? LUX_PI * lk / rho[k] : 0;
        }
    }
    mark(t, c, imp);
    return LUX_OK;
}

void tgt_history_reset(tgt_history *h, double v)
{
    for (uint32_t c = 0; c < h->ncaches; c++) {
        h->h[c] = (float)v;
        h->last_imp[c] = -1;
    }
    size_t m = (size_t)h->ncaches * h->nchannels;
    for (size_t i = 0; i < m; i++)
        h->last_lux[i] = 0;
    h->strokes = 0;
}

void tgt_history_stroke(tgt_history *h, const uint8_t *painted, double v, double delta)
{
    for (uint32_t c = 0; c < h->ncaches; c++)
        h->h[c] = painted[c] ? 1.0f : (float)((1 - delta) * v + delta * h->h[c]);
    h->strokes++;
}

int tgt_history_update(tgt_history *h, const tgt_set *t, double delta)
{
    /* The caches this stroke paints: painted now and new or changed since last seen.
     * The flags are kept in last_imp's sign for the moment: -2 marks "painted anew". */
    int any = 0;
    for (uint32_t c = 0; c < h->ncaches; c++) {
        if (!t->painted[c]) {
            h->last_imp[c] = -1;
            continue;
        }
        int changed = h->last_imp[c] != (float)t->importance[c];
        for (uint32_t k = 0; k < h->nchannels && !changed; k++) {
            size_t r = (size_t)k * h->ncaches + c;
            changed = h->last_lux[r] != (float)t->lux[r];
        }
        if (changed) {
            any = 1;
            h->last_imp[c] = -2;
        }
    }
    if (!any)
        return 0;
    for (uint32_t c = 0; c < h->ncaches; c++) {
        int fresh = h->last_imp[c] == -2;
        h->h[c] = fresh ? 1.0f : (float)((1 - delta) * t->v + delta * h->h[c]);
        if (t->painted[c]) {
            h->last_imp[c] = (float)t->importance[c];
            for (uint32_t k = 0; k < h->nchannels; k++) {
                size_t r = (size_t)k * h->ncaches + c;
                h->last_lux[r] = (float)t->lux[r];
            }
        }
    }
    h->strokes++;
    return 1;
}

/* The state file: header, then h, last_imp, last_lux as little-endian floats, then the
 * CRC-32 of everything before it. The runtime targets are little-endian (x86-64,
 * aarch64), so arrays are written as they lie in memory. */
typedef struct state_header {
    char magic[4];
    uint32_t version, ncaches, nchannels, strokes, reserved;
    char venue[LUX_NAME_MAX];
} state_header;

static lux_status read_all(int fd, void *buf, size_t n)
{
    unsigned char *p = buf;
    while (n > 0) {
        ssize_t k = read(fd, p, n);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            return k == 0 ? LUX_EFORMAT : LUX_EIO;
        p += k;
        n -= (size_t)k;
    }
    return LUX_OK;
}

lux_status tgt_history_read(const char *path, const char *venue_name, tgt_history *h,
                            lux_diag *d)
{
    int fd = open(path, O_RDONLY);
    if (fd < 0)
        return errno == ENOENT ? LUX_ENOENT
                               : lux_diag_set(d, LUX_EIO, 0, NULL, "cannot open: %s",
                                              strerror(errno));
    state_header hd;
    size_t m = (size_t)h->ncaches * h->nchannels;
    lux_status s = read_all(fd, &hd, sizeof hd);
    if (s == LUX_OK && (memcmp(hd.magic, STATE_MAGIC, 4) != 0 || hd.version != STATE_VERSION))
        s = LUX_EFORMAT;
    if (s != LUX_OK) {
        close(fd);
        return lux_diag_set(d, s, 0, "header", "not a luxpaint importance state file");
    }
    hd.venue[LUX_NAME_MAX - 1] = '\0';
    if (strcmp(hd.venue, venue_name) != 0 || hd.ncaches != h->ncaches ||
        hd.nchannels != h->nchannels) {
        close(fd);
        return lux_diag_set(d, LUX_EFORMAT, 0, "header",
                            "state is for venue '%s' with %u caches, not this venue", hd.venue,
                            hd.ncaches);
    }
    uint32_t crc_file = 0;
    if ((s = read_all(fd, h->h, h->ncaches * sizeof(float))) == LUX_OK &&
        (s = read_all(fd, h->last_imp, h->ncaches * sizeof(float))) == LUX_OK &&
        (s = read_all(fd, h->last_lux, m * sizeof(float))) == LUX_OK)
        s = read_all(fd, &crc_file, sizeof crc_file);
    unsigned char extra;
    if (s == LUX_OK && read(fd, &extra, 1) != 0)
        s = LUX_EFORMAT;
    close(fd);
    if (s != LUX_OK) {
        tgt_history_reset(h, TGT_V_DEFAULT);
        return lux_diag_set(d, s, 0, "arrays", "state file has the wrong size");
    }
    uLong crc = crc32(0L, Z_NULL, 0);
    crc = crc32(crc, (const Bytef *)&hd, (uInt)sizeof hd);
    crc = crc32(crc, (const Bytef *)h->h, (uInt)(h->ncaches * sizeof(float)));
    crc = crc32(crc, (const Bytef *)h->last_imp, (uInt)(h->ncaches * sizeof(float)));
    crc = crc32(crc, (const Bytef *)h->last_lux, (uInt)(m * sizeof(float)));
    int ok = (uint32_t)crc == crc_file;
    for (uint32_t c = 0; ok && c < h->ncaches; c++)
        ok = isfinite(h->h[c]) && h->h[c] >= 0 && h->h[c] <= 1 && isfinite(h->last_imp[c]);
    for (size_t i = 0; ok && i < m; i++)
        ok = isfinite(h->last_lux[i]);
    if (!ok) {
        tgt_history_reset(h, TGT_V_DEFAULT);
        return lux_diag_set(d, LUX_ECRC, 0, "arrays", "state file is corrupt (CRC or values)");
    }
    h->strokes = hd.strokes;
    return LUX_OK;
}

lux_status tgt_history_write(const char *path, const char *venue_name,
                             const tgt_history *h, lux_diag *d)
{
    state_header hd;
    memset(&hd, 0, sizeof hd);
    memcpy(hd.magic, STATE_MAGIC, 4);
    hd.version = STATE_VERSION;
    hd.ncaches = h->ncaches;
    hd.nchannels = h->nchannels;
    hd.strokes = h->strokes;
    snprintf(hd.venue, sizeof hd.venue, "%s", venue_name);
    size_t m = (size_t)h->ncaches * h->nchannels;
    uLong crc = crc32(0L, Z_NULL, 0);
    crc = crc32(crc, (const Bytef *)&hd, (uInt)sizeof hd);
    crc = crc32(crc, (const Bytef *)h->h, (uInt)(h->ncaches * sizeof(float)));
    crc = crc32(crc, (const Bytef *)h->last_imp, (uInt)(h->ncaches * sizeof(float)));
    crc = crc32(crc, (const Bytef *)h->last_lux, (uInt)(m * sizeof(float)));
    uint32_t crc32v = (uint32_t)crc;
    afile a;
    if (afile_begin(&a, path) != 0)
        return lux_diag_set(d, LUX_EIO, 0, NULL, "cannot create %s: %s", a.tmp, strerror(errno));
    afile_put(&a, &hd, sizeof hd);
    afile_put(&a, h->h, h->ncaches * sizeof(float));
    afile_put(&a, h->last_imp, h->ncaches * sizeof(float));
    afile_put(&a, h->last_lux, m * sizeof(float));
    afile_put(&a, &crc32v, sizeof crc32v);
    if (afile_end(&a, 1, path) != 0)
        return lux_diag_set(d, LUX_EIO, 0, NULL, "cannot write the state file: %s",
                            strerror(errno));
    return LUX_OK;
}

void tgt_build_rows(const tgt_set *t, const tgt_history *h, const double *base,
                    double *b, double *w)
{
    for (uint32_t k = 0; k < t->nchannels; k++)
        for (uint32_t c = 0; c < t->ncaches; c++) {
            size_t r = (size_t)k * t->ncaches + c;
            if (t->painted[c]) {
                b[r] = t->lux[r];
                w[r] = t->importance[c] * (h != NULL ? (double)h->h[c] : 1.0);
            } else {
                b[r] = base != NULL ? base[r] : 0;
                w[r] = t->v;
            }
        }
}

void tgt_quality_eval(const tgt_set *t, const double *e, const double *b, const double *w,
                      tgt_quality *q)
{
    memset(q, 0, sizeof *q);
    double sw = 0, su = 0, snr = 0;
    for (uint32_t k = 0; k < t->nchannels; k++)
        for (uint32_t c = 0; c < t->ncaches; c++) {
            size_t r = (size_t)k * t->ncaches + c;
            double res = e[r] - b[r];
            sw += w[r] * w[r] * res * res;
            su += res * res;
            if (w[r] > TGT_SNR_MIN_IMPORTANCE && b[r] != 0) {
                double noise = fabs(w[r] * res);
                double floor_ = fabs(b[r]) / TGT_SNR_CAP;
                snr += fabs(b[r]) / (noise > floor_ ? noise : floor_);
                q->snr_rows++;
            }
            if (t->painted[c] && fabs(res) > q->worst_miss) {
                q->worst_miss = fabs(res);
                q->worst_row = (uint32_t)r;
            }
        }
    q->residual_weighted = sqrt(sw);
    q->residual_unweighted = sqrt(su);
    q->e_snr = q->snr_rows > 0 ? snr / q->snr_rows : NAN;
}
