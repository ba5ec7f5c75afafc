/* PNG files through libpng, with libpng's and zlib's memory taken from a caller-owned
 * scratch block (a bump allocator reset after every call), so no heap allocation happens
 * after start-up. Writing is atomic: a temporary name, then rename. */
#ifndef LUX_PNG_H
#define LUX_PNG_H

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"

/* Scratch bytes a read or write of an image w pixels wide needs (libpng + zlib state). */
size_t png_scratch_bytes(uint32_t w);

typedef struct png_scratch {
    unsigned char *base; /* (size cap) caller-owned */
    size_t cap, used;
} png_scratch;

/* Write w x h 8-bit RGB (rgb[3*(y*w + x)], row 0 at the top) to path.
 * Errors: LUX_EIO (cannot write, diag names path), LUX_ENOMEM (scratch too small). */
lux_status png_write_rgb(const char *path, uint32_t w, uint32_t h, const uint8_t *rgb,
                         png_scratch *s, lux_diag *d);

/* Bytes of the largest PNG png_encode_rgb can make of a w x h RGB image. */
size_t png_encoded_max(uint32_t w, uint32_t h);

/* Encode w x h 8-bit RGB as PNG into out (size cap, png_encoded_max is always enough);
 * *len gets the size. Made for speed (zlib level 1, the Sub filter): previews sent over
 * a network. No allocation (scratch as png_write_rgb). Errors: LUX_ENOMEM
 * (out or scratch too small). */
lux_status png_encode_rgb(uint32_t w, uint32_t h, const uint8_t *rgb, uint8_t *out,
                          size_t cap, size_t *len, png_scratch *s, lux_diag *d);

/* Read the size of the PNG at path. Errors: LUX_ENOENT, LUX_EFORMAT. */
lux_status png_read_size(const char *path, uint32_t *w, uint32_t *h, png_scratch *s,
                         lux_diag *d);

/* Read path as 8-bit RGBA into rgba (size 4*w*h, row 0 at the top); the file must be
 * exactly w x h (any colour type and depth is converted). Errors: LUX_ENOENT,
 * LUX_EFORMAT (not a PNG, corrupt, or another size: the diag says which). */
lux_status png_read_rgba(const char *path, uint32_t w, uint32_t h, uint8_t *rgba,
                         png_scratch *s, lux_diag *d);

/* Write w x h single-channel float (row 0 at the top) as a PFM ("Pf", little-endian,
 * bottom row first as the format says), atomically. Errors: LUX_EIO. */
lux_status pfm_write(const char *path, uint32_t w, uint32_t h, const float *v, lux_diag *d);

/* Read a grey PFM written by pfm_write (for tests and tools) into v (size w*h, top row
 * first); *w, *h must match the file. Errors: LUX_ENOENT, LUX_EFORMAT. */
lux_status pfm_read(const char *path, uint32_t w, uint32_t h, float *v, lux_diag *d);

#endif
