/* libpng glue with arena-style memory, and PFM output of linear luminance. libpng reports
 * errors by longjmp; every setjmp frame here touches only volatile or unchanged locals. */
#include "png.h"

#include <errno.h>
#include <png.h>
#include <setjmp.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "../core/afile.h"

size_t png_scratch_bytes(uint32_t w)
{
    /* zlib deflate: 256 KiB window + hash at the default level; inflate 40 KiB; libpng's
     * structs and two rows of at most 8 bytes per pixel. Generous margins. */
    return (size_t)768 * 1024 + (size_t)4 * 8 * w;
}

static png_voidp scratch_malloc(png_structp p, png_alloc_size_t n)
{
    png_scratch *s = (png_scratch *)png_get_mem_ptr(p);
    size_t need = ((size_t)n + 15u) & ~(size_t)15u;
    if (s->cap - s->used < need)
        return NULL;
    void *out = s->base + s->used;
    s->used += need;
    return out;
}

static void scratch_free(png_structp p, png_voidp ptr)
{
    (void)p;
    (void)ptr; /* released all at once when the call ends */
}

typedef struct png_err {
    jmp_buf jb;
    char msg[128];
} png_err;

static void on_error(png_structp p, png_const_charp msg)
{
    png_err *e = (png_err *)png_get_error_ptr(p);
    snprintf(e->msg, sizeof e->msg, "%s", msg);
    longjmp(e->jb, 1);
}

static void on_warning(png_structp p, png_const_charp msg)
{
    (void)p;
    (void)msg;
}

/* Encode w x h RGB through libpng's write callbacks (io for write/flush) at zlib level
 * level: 0, or -1 with the reason in msg (size 128). One encoder for files and memory. */
static int encode_rgb(uint32_t w, uint32_t h, const uint8_t *rgb, png_scratch *s, int level,
                      void *io, png_rw_ptr write, png_flush_ptr flush, char *msg)
{
    s->used = 0;
    png_err err = {.msg = ""};
    png_structp volatile p = png_create_write_struct_2(PNG_LIBPNG_VER_STRING, &err, on_error,
                                                       on_warning, s, scratch_malloc,
                                                       scratch_free);
    png_infop volatile info = p ? png_create_info_struct(p) : NULL;
    if (p == NULL || info == NULL) {
        snprintf(msg, 128, "PNG scratch too small");
        return -1;
    }
    if (setjmp(err.jb)) {
        s->used = 0;
        snprintf(msg, 128, "PNG write failed: %.100s", err.msg);
        return -1;
    }
    png_set_write_fn(p, io, write, flush);
    png_set_IHDR(p, info, w, h, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_compression_level(p, level);
    if (level <= 1) /* speed first: one cheap filter instead of trying all five per row */
        png_set_filter(p, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
    png_write_info(p, info);
    for (uint32_t y = 0; y < h; y++)
        png_write_row(p, rgb + (size_t)3 * w * y);
    png_write_end(p, info);
    s->used = 0;
    return 0;
}

static void file_write(png_structp p, png_bytep data, size_t n)
{
    FILE *f = (FILE *)png_get_io_ptr(p);
    if (fwrite(data, 1, n, f) != n)
        png_error(p, "short write");
}

static void file_flush(png_structp p) { fflush((FILE *)png_get_io_ptr(p)); }

lux_status png_write_rgb(const char *path, uint32_t w, uint32_t h, const uint8_t *rgb,
                         png_scratch *s, lux_diag *d)
{
    char tmp[AFILE_TMP_MAX];
    FILE *f = afile_open(path, tmp);
    if (f == NULL)
        return lux_diag_set(d, LUX_EIO, 0, NULL, "%s: cannot write: %s", path,
                            strerror(errno));
    char msg[128];
    if (encode_rgb(w, h, rgb, s, 3, f, file_write, file_flush, msg) != 0) {
        afile_discard(f, tmp);
        return lux_diag_set(d, LUX_EIO, 0, NULL, "%s: %s", path, msg);
    }
    if (afile_commit(f, !ferror(f), tmp, path) != 0)
        return lux_diag_set(d, LUX_EIO, 0, NULL, "%s: write failed: %s", path, strerror(errno));
    return LUX_OK;
}

size_t png_encoded_max(uint32_t w, uint32_t h)
{
    /* deflate's stored-block worst case on the filtered rows (a filter byte per row),
     * 5 bytes per 16 KiB block, the chunk headers and CRCs of 8 KiB IDATs, and the rest */
    size_t raw = ((size_t)3 * w + 1) * h;
    return raw + 5 * (raw / 16384 + 1) + 12 * (raw / 8192 + 1) + 1024;
}

typedef struct mem_sink {
    uint8_t *p;
    size_t cap, len;
} mem_sink;

static void mem_write(png_structp p, png_bytep data, size_t n)
{
    mem_sink *m = (mem_sink *)png_get_io_ptr(p);
    if (m->cap - m->len < n)
        png_error(p, "encoded image larger than its buffer");
    memcpy(m->p + m->len, data, n);
    m->len += n;
}

static void mem_flush(png_structp p) { (void)p; }

lux_status png_encode_rgb(uint32_t w, uint32_t h, const uint8_t *rgb, uint8_t *out,
                          size_t cap, size_t *len, png_scratch *s, lux_diag *d)
{
    mem_sink m = {out, cap, 0};
    char msg[128];
    *len = 0;
    if (encode_rgb(w, h, rgb, s, 1, &m, mem_write, mem_flush, msg) != 0)
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "%s", msg);
    *len = m.len;
    return LUX_OK;
}

/* Open path and read its header; on success *pp and *ip are ready for reading rows. */
static lux_status read_open(const char *path, png_scratch *s, png_err *err, FILE **fo,
                            png_structp *pp, png_infop *ip, lux_diag *d)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return lux_diag_set(d, LUX_ENOENT, 0, NULL, "%s: cannot open: %s", path,
                            strerror(errno));
    unsigned char sig[8];
    if (fread(sig, 1, 8, f) != 8 || png_sig_cmp(sig, 0, 8) != 0) {
        fclose(f);
        return lux_diag_set(d, LUX_EFORMAT, 0, NULL, "%s: not a PNG file", path);
    }
    s->used = 0;
    png_structp p = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, err, on_error,
                                             on_warning, s, scratch_malloc, scratch_free);
    png_infop info = p ? png_create_info_struct(p) : NULL;
    if (p == NULL || info == NULL) {
        fclose(f);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "%s: PNG scratch too small", path);
    }
    *fo = f;
    *pp = p;
    *ip = info;
    return LUX_OK;
}

/* One reader for both entries: with rgba == NULL it only reports the size in *fw, *fh;
 * otherwise the image must be w x h and is decoded into rgba. */
static lux_status read_png(const char *path, uint32_t w, uint32_t h, uint8_t *rgba,
                           uint32_t *fw_out, uint32_t *fh_out, png_scratch *s, lux_diag *d)
{
    png_err err = {.msg = ""};
    FILE *f0 = NULL;
    png_structp p0 = NULL;
    png_infop i0 = NULL;
    lux_status st = read_open(path, s, &err, &f0, &p0, &i0, d);
    if (st != LUX_OK)
        return st;
    FILE *volatile f = f0;
    png_structp volatile p = p0; /* volatile: used after setjmp */
    png_infop volatile ip = i0;
    if (setjmp(err.jb)) {
        fclose(f);
        s->used = 0;
        return lux_diag_set(d, LUX_EFORMAT, 0, NULL, "%s: corrupt PNG: %s", path, err.msg);
    }
    png_set_sig_bytes(p, 8);
    png_init_io(p, f);
    png_read_info(p, ip);
    uint32_t fw = png_get_image_width(p, ip), fh = png_get_image_height(p, ip);
    if (rgba == NULL) {
        *fw_out = fw;
        *fh_out = fh;
        fclose(f);
        s->used = 0;
        return LUX_OK;
    }
    if (fw != w || fh != h) {
        fclose(f);
        s->used = 0;
        return lux_diag_set(d, LUX_EFORMAT, 0, NULL, "%s: image is %ux%u, the view is %ux%u",
                            path, fw, fh, w, h);
    }
    int ct = png_get_color_type(p, ip), bd = png_get_bit_depth(p, ip);
    if (bd == 16)
        png_set_strip_16(p);
    if (ct == PNG_COLOR_TYPE_PALETTE)
        png_set_palette_to_rgb(p);
    if (ct == PNG_COLOR_TYPE_GRAY && bd < 8)
        png_set_expand_gray_1_2_4_to_8(p);
    if (png_get_valid(p, ip, PNG_INFO_tRNS))
        png_set_tRNS_to_alpha(p);
    if (ct == PNG_COLOR_TYPE_GRAY || ct == PNG_COLOR_TYPE_GRAY_ALPHA)
        png_set_gray_to_rgb(p);
    if (!(ct & PNG_COLOR_MASK_ALPHA) && !png_get_valid(p, ip, PNG_INFO_tRNS))
        png_set_filler(p, 0xff, PNG_FILLER_AFTER);
    if (png_set_interlace_handling(p) != 1) {
        fclose(f);
        s->used = 0;
        return lux_diag_set(d, LUX_EFORMAT, 0, NULL, "%s: interlaced PNG not supported",
                            path);
    }
    png_read_update_info(p, ip);
    if (png_get_rowbytes(p, ip) != (size_t)4 * w) {
        fclose(f);
        s->used = 0;
        return lux_diag_set(d, LUX_EFORMAT, 0, NULL, "%s: unexpected PNG layout", path);
    }
    for (uint32_t y = 0; y < h; y++)
        png_read_row(p, rgba + (size_t)4 * w * y, NULL);
    fclose(f);
    s->used = 0;
    return LUX_OK;
}

lux_status png_read_size(const char *path, uint32_t *w, uint32_t *h, png_scratch *s,
                         lux_diag *d)
{
    return read_png(path, 0, 0, NULL, w, h, s, d);
}

lux_status png_read_rgba(const char *path, uint32_t w, uint32_t h, uint8_t *rgba,
                         png_scratch *s, lux_diag *d)
{
    uint32_t fw, fh;
    return read_png(path, w, h, rgba, &fw, &fh, s, d);
}

lux_status pfm_write(const char *path, uint32_t w, uint32_t h, const float *v, lux_diag *d)
{
    char tmp[AFILE_TMP_MAX];
    FILE *f = afile_open(path, tmp);
    if (f == NULL)
        return lux_diag_set(d, LUX_EIO, 0, NULL, "%s: cannot write: %s", path,
                            strerror(errno));
    fprintf(f, "Pf\n%u %u\n-1.0\n", w, h);
    int bad = 0;
    for (uint32_t r = 0; r < h && !bad; r++) { /* PFM stores the bottom row first */
        const float *row = v + (size_t)w * (h - 1 - r);
        for (uint32_t x = 0; x < w; x++) {
            unsigned char b[4];
            uint32_t u;
            memcpy(&u, &row[x], 4);
            for (int k = 0; k < 4; k++)
                b[k] = (unsigned char)(u >> (8 * k));
            if (fwrite(b, 1, 4, f) != 4) {
                bad = 1;
                break;
            }
        }
    }
    if (afile_commit(f, !bad, tmp, path) != 0)
        return lux_diag_set(d, LUX_EIO, 0, NULL, "%s: write failed: %s", path, strerror(errno));
    return LUX_OK;
}

lux_status pfm_read(const char *path, uint32_t w, uint32_t h, float *v, lux_diag *d)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return lux_diag_set(d, LUX_ENOENT, 0, NULL, "%s: cannot open", path);
    unsigned fw = 0, fh = 0;
    double scale = 0;
    if (fscanf(f, "Pf %u %u %lf", &fw, &fh, &scale) != 3 || fgetc(f) != '\n' || fw != w ||
        fh != h || !(scale < 0)) {
        fclose(f);
        return lux_diag_set(d, LUX_EFORMAT, 0, NULL, "%s: not a %ux%u little-endian grey PFM",
                            path, w, h);
    }
    for (uint32_t r = 0; r < h; r++) {
        float *row = v + (size_t)w * (h - 1 - r);
        for (uint32_t x = 0; x < w; x++) {
            unsigned char b[4];
            if (fread(b, 1, 4, f) != 4) {
                fclose(f);
                return lux_diag_set(d, LUX_EFORMAT, 0, NULL, "%s: truncated", path);
            }
            uint32_t u = (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 |
                         (uint32_t)b[3] << 24;
            memcpy(&row[x], &u, 4);
        }
    }
    fclose(f);
    return LUX_OK;
}
