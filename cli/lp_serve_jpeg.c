/* serve's JPEG frames through libjpeg-turbo. One compressor, made at start-up and reused
 * for every frame; its output goes through our own destination manager straight into a
 * frame buffer of the arena (bounded: jpeg_encoded_max), never jpeg_mem_dest's realloc.
 * libjpeg's own working memory (its pools) is the library's, as with Mesa. Errors come back
 * through a longjmp from our error manager: libjpeg's default one would exit(). */
#include "lp_serve.h"

#include <setjmp.h>
#include <stdio.h>
#include <string.h>

#include <jpeglib.h>

typedef struct jerr {
    struct jpeg_error_mgr pub;
    jmp_buf jb;
    char msg[JMSG_LENGTH_MAX];
} jerr;

typedef struct jdest {
    struct jpeg_destination_mgr pub;
    uint8_t *buf;
    size_t cap;
    int full;
} jdest;

struct serve_jpeg {
    struct jpeg_compress_struct c;
    jerr err;
    jdest dest;
};

static struct serve_jpeg J; /* one per process, like the server itself */

static void on_error(j_common_ptr c)
{
    jerr *e = (jerr *)(void *)c->err;
    (*c->err->format_message)(c, e->msg);
    longjmp(e->jb, 1);
}

static void on_message(j_common_ptr c, int level)
{
    (void)c, (void)level; /* warnings: a library prints nothing */
}

static void dest_init(j_compress_ptr c)
{
    jdest *d = (jdest *)(void *)c->dest;
    d->pub.next_output_byte = d->buf;
    d->pub.free_in_buffer = d->cap;
    d->full = 0;
}

static boolean dest_empty(j_compress_ptr c)
{
    jdest *d = (jdest *)(void *)c->dest;
    d->full = 1; /* cannot happen within jpeg_encoded_max; refuse rather than grow */
    snprintf(((jerr *)(void *)c->err)->msg, JMSG_LENGTH_MAX, "JPEG larger than its buffer");
    longjmp(((jerr *)(void *)c->err)->jb, 1);
}

static void dest_term(j_compress_ptr c) { (void)c; }

size_t jpeg_encoded_max(uint32_t w, uint32_t h)
{
    /* libjpeg-turbo's worst case (tjBufSize) for 4:2:0: whole 16 x 16 MCUs at 3 bytes a
       pixel, plus the headers */
    size_t pw = ((size_t)w + 15) & ~(size_t)15, ph = ((size_t)h + 15) & ~(size_t)15;
    return pw * ph * 3 + 2048;
}

lux_status serve_jpeg_open(lux_diag *d)
{
    memset(&J, 0, sizeof J);
    J.c.err = jpeg_std_error(&J.err.pub);
    J.err.pub.error_exit = on_error;
    J.err.pub.emit_message = on_message;
    if (setjmp(J.err.jb)) {
        jpeg_destroy_compress(&J.c);
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "libjpeg: %s", J.err.msg);
    }
    jpeg_create_compress(&J.c);
    J.dest.pub.init_destination = dest_init;
    J.dest.pub.empty_output_buffer = dest_empty;
    J.dest.pub.term_destination = dest_term;
    J.c.dest = &J.dest.pub;
    J.c.in_color_space = JCS_RGB;
    J.c.input_components = 3;
    jpeg_set_defaults(&J.c);
    jpeg_set_quality(&J.c, SERVE_JPEG_QUALITY, TRUE);
    J.c.dct_method = JDCT_ISLOW;
    return LUX_OK;
}

void serve_jpeg_close(void) { jpeg_destroy_compress(&J.c); }

lux_status serve_jpeg_encode(uint32_t w, uint32_t h, const uint8_t *rgb, uint8_t *out,
                             size_t cap, size_t *len, lux_diag *d)
{
    *len = 0;
    J.dest.buf = out;
    J.dest.cap = cap;
    if (setjmp(J.err.jb)) {
        jpeg_abort_compress(&J.c);
        return lux_diag_set(d, J.dest.full ? LUX_ENOMEM : LUX_EDEVICE, 0, NULL, "libjpeg: %s",
                            J.err.msg);
    }
    J.c.image_width = w;
    J.c.image_height = h;
    jpeg_start_compress(&J.c, TRUE);
    JSAMPROW rows[16];
    while (J.c.next_scanline < h) {
        JDIMENSION k = 0, y = J.c.next_scanline;
        for (; k < 16 && y + k < h; k++)
            rows[k] = (JSAMPROW)(uintptr_t)(rgb + (size_t)(y + k) * 3 * w);
        jpeg_write_scanlines(&J.c, rows, k);
    }
    jpeg_finish_compress(&J.c);
    *len = cap - J.dest.pub.free_in_buffer;
    return LUX_OK;
}
