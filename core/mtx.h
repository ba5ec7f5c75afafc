/* Matrix Market files (real or integer, general; coordinate or array) read into and
 * written from dense column-major double arrays. The caller owns every buffer: read the
 * header first, size the storage from it, then read the entries. Errors name the line
 * (lux_diag.line, 1-based); NaN and Inf are bad input unless MTX_ALLOW_INF lets +inf in
 * (the upper-bounds file). Streams: the caller opens and closes the FILE. */
#ifndef LUX_MTX_H
#define LUX_MTX_H

#include <stdio.h>

#include "status.h"
#include "limits.h"

typedef struct mtx_info {
    int rows, cols;  /* from the size line (>= 1) */
    long nnz;        /* entries that follow: coordinate as declared, array rows*cols */
    int coordinate;  /* 1 coordinate, 0 array */
    int line;        /* last line read so far (the reader continues from here) */
} mtx_info;

enum {
    MTX_NONNEG = 1,    /* negative values are bad input */
    MTX_ALLOW_INF = 2  /* +inf is a valid value (still not NaN, not -inf) */
};

/* Read the banner, comment lines and the size line. Errors: LUX_EFORMAT (not Matrix
 * Market, unsupported kind, bad size line), LUX_ERANGE (sizes beyond int or 0). */
lux_status mtx_read_header(FILE *f, mtx_info *info, lux_diag *d);

/* Read the entries after mtx_read_header into a (column-major, lda >= rows, every entry
 * written: absent coordinate entries are 0). Errors: LUX_EFORMAT (unparsable line,
 * missing or extra entries), LUX_ERANGE (index outside the size), LUX_EINVAL (NaN, Inf,
 * negative under MTX_NONNEG, duplicate coordinate entry). */
lux_status mtx_read_dense(FILE *f, mtx_info *info, double *a, int lda, unsigned flags,
                          lux_diag *d);

/* Write a (rows x cols, column-major, lda >= rows) in array format, values with 17
 * significant digits (they read back bit for bit). Errors: LUX_EIO. */
lux_status mtx_write_dense(FILE *f, const double *a, int rows, int cols, int lda);

#endif
