/* Matrix Market reader and writer (see mtx.h). Lines are read into a fixed buffer, so the
 * reader allocates nothing; every diagnostic carries the line it is about. */
#include "mtx.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* Next line into buf; 1 on success, 0 at end of file, -1 (diag set) if too long. */
static int next_line(FILE *f, char *buf, mtx_info *info, lux_diag *d, lux_status *st)
{
    if (fgets(buf, MTX_LINE_MAX, f) == NULL)
        return 0;
    info->line++;
    size_t len = strlen(buf);
    if (len == MTX_LINE_MAX - 1 && buf[len - 1] != '\n' && !feof(f)) {
        *st = lux_diag_set(d, LUX_EFORMAT, info->line, NULL, "line longer than %d characters",
                           MTX_LINE_MAX - 2);
        return -1;
    }
    return 1;
}

static int blank_or_comment(const char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    return *s == '\0' || *s == '%';
}

/* Parse a decimal integer token at *s; advances *s. */
static int parse_long(const char **s, long *v)
{
    char *end;
    errno = 0;
    long r = strtol(*s, &end, 10);
    if (end == *s || errno != 0 || (*end != '\0' && !isspace((unsigned char)*end)))
        return 0;
    *v = r;
    *s = end;
    return 1;
}

static int at_end(const char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    return *s == '\0';
}

lux_status mtx_read_header(FILE *f, mtx_info *info, lux_diag *d)
{
    char buf[MTX_LINE_MAX];
    lux_status st = LUX_OK;
    memset(info, 0, sizeof *info);
    int r = next_line(f, buf, info, d, &st);
    if (r < 0)
        return st;
    if (r == 0)
        return lux_diag_set(d, LUX_EFORMAT, 1, NULL, "empty file, expected a %%%%MatrixMarket banner");
    char tok[5][32];
    int nt = sscanf(buf, "%31s %31s %31s %31s %31s", tok[0], tok[1], tok[2], tok[3], tok[4]);
    if (nt < 1 || strcasecmp(tok[0], "%%MatrixMarket") != 0)
        return lux_diag_set(d, LUX_EFORMAT, 1, NULL, "not a Matrix Market file (no %%%%MatrixMarket banner)");
    if (nt != 5 || strcasecmp(tok[1], "matrix") != 0)
        return lux_diag_set(d, LUX_EFORMAT, 1, NULL, "banner must read '%%%%MatrixMarket matrix FORMAT FIELD SYMMETRY'");
    if (strcasecmp(tok[2], "coordinate") == 0)
        info->coordinate = 1;
    else if (strcasecmp(tok[2], "array") != 0)
        return lux_diag_set(d, LUX_EFORMAT, 1, NULL, "format '%s' is not supported (coordinate or array)", tok[2]);
    if (strcasecmp(tok[3], "real") != 0 && strcasecmp(tok[3], "integer") != 0)
        return lux_diag_set(d, LUX_EFORMAT, 1, NULL, "field '%s' is not supported (real or integer)", tok[3]);
    if (strcasecmp(tok[4], "general") != 0)
        return lux_diag_set(d, LUX_EFORMAT, 1, NULL, "symmetry '%s' is not supported (general only)", tok[4]);
    for (;;) {
        r = next_line(f, buf, info, d, &st);
        if (r < 0)
            return st;
        if (r == 0)
            return lux_diag_set(d, LUX_EFORMAT, info->line + 1, NULL, "file ends before the size line");
        if (!blank_or_comment(buf))
            break;
    }
    const char *s = buf;
    long v[3] = {0, 0, 0};
    int want = info->coordinate ? 3 : 2;
    for (int i = 0; i < want; i++)
        if (!parse_long(&s, &v[i]))
            return lux_diag_set(d, LUX_EFORMAT, info->line, NULL, "size line must be '%s'",
                                info->coordinate ? "ROWS COLS ENTRIES" : "ROWS COLS");
    if (!at_end(s))
        return lux_diag_set(d, LUX_EFORMAT, info->line, NULL, "unexpected text after the sizes");
    if (v[0] < 1 || v[1] < 1 || v[0] > INT_MAX || v[1] > INT_MAX)
        return lux_diag_set(d, LUX_ERANGE, info->line, NULL, "sizes %ld x %ld out of range (1 .. %d)",
                            v[0], v[1], INT_MAX);
    info->rows = (int)v[0];
    info->cols = (int)v[1];
    if ((double)v[0] * (double)v[1] > (double)LONG_MAX / 2)
        return lux_diag_set(d, LUX_ERANGE, info->line, NULL, "matrix too large");
    long total = v[0] * v[1];
    if (info->coordinate && (v[2] < 0 || v[2] > total))
        return lux_diag_set(d, LUX_ERANGE, info->line, NULL, "%ld entries in a %ld x %ld matrix", v[2],
                            v[0], v[1]);
    info->nnz = info->coordinate ? v[2] : total;
    return LUX_OK;
}

/* Parse one value token at *s under flags; advances *s. */
static lux_status parse_value(const char **s, double *out, unsigned flags, int line, lux_diag *d)
{
    char *end;
    double v = strtod(*s, &end);
    if (end == *s || (*end != '\0' && !isspace((unsigned char)*end)))
        return lux_diag_set(d, LUX_EFORMAT, line, NULL, "expected a number");
    *s = end;
    if (isnan(v))
        return lux_diag_set(d, LUX_EINVAL, line, NULL, "value is not a number (NaN)");
    if (isinf(v) && !((flags & MTX_ALLOW_INF) && v > 0))
        return lux_diag_set(d, LUX_EINVAL, line, NULL, "infinite value");
    if ((flags & MTX_NONNEG) && v < 0)
        return lux_diag_set(d, LUX_EINVAL, line, NULL, "negative value %g", v);
    *out = v;
    return LUX_OK;
}

lux_status mtx_read_dense(FILE *f, mtx_info *info, double *a, int lda, unsigned flags,
                          lux_diag *d)
{
    char buf[MTX_LINE_MAX];
    lux_status st = LUX_OK;
    const size_t ld = (size_t)lda;
    if (lda < info->rows)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "leading dimension below the row count");
    if (info->coordinate) /* NaN marks "not yet given": values themselves are never NaN */
        for (int j = 0; j < info->cols; j++)
            for (int i = 0; i < info->rows; i++)
                a[(size_t)i + (size_t)j * ld] = NAN;
    long got = 0;
    for (;;) {
        int r = next_line(f, buf, info, d, &st);
        if (r < 0)
            return st;
        if (r == 0)
            break;
        if (blank_or_comment(buf))
            continue;
        const char *s = buf;
        if (info->coordinate) {
            if (got == info->nnz)
                return lux_diag_set(d, LUX_EFORMAT, info->line, NULL,
                                    "more entries than the %ld the size line declares", info->nnz);
            long i, j;
            double v;
            if (!parse_long(&s, &i) || !parse_long(&s, &j))
                return lux_diag_set(d, LUX_EFORMAT, info->line, NULL, "entry must be 'ROW COL VALUE'");
            if (i < 1 || i > info->rows || j < 1 || j > info->cols)
                return lux_diag_set(d, LUX_ERANGE, info->line, NULL,
                                    "entry (%ld, %ld) outside the %d x %d matrix", i, j,
                                    info->rows, info->cols);
            if ((st = parse_value(&s, &v, flags, info->line, d)) != LUX_OK)
                return st;
            if (!at_end(s))
                return lux_diag_set(d, LUX_EFORMAT, info->line, NULL, "unexpected text after the value");
            double *dst = &a[(size_t)(i - 1) + (size_t)(j - 1) * ld];
            if (!isnan(*dst))
                return lux_diag_set(d, LUX_EINVAL, info->line, NULL, "entry (%ld, %ld) given twice", i, j);
            *dst = v;
            got++;
        } else {
            while (!at_end(s)) {
                if (got == info->nnz)
                    return lux_diag_set(d, LUX_EFORMAT, info->line, NULL,
                                        "more values than the %d x %d the size line declares",
                                        info->rows, info->cols);
                double v;
                if ((st = parse_value(&s, &v, flags, info->line, d)) != LUX_OK)
                    return st;
                long i = got % info->rows, j = got / info->rows;
                a[(size_t)i + (size_t)j * ld] = v;
                got++;
            }
        }
    }
    if (got < info->nnz)
        return lux_diag_set(d, LUX_EFORMAT, info->line, NULL,
                            "file ends after %ld of the %ld %s the size line declares", got,
                            info->nnz, info->coordinate ? "entries" : "values");
    if (info->coordinate)
        for (int j = 0; j < info->cols; j++)
            for (int i = 0; i < info->rows; i++)
                if (isnan(a[(size_t)i + (size_t)j * ld]))
                    a[(size_t)i + (size_t)j * ld] = 0.0;
    return LUX_OK;
}

lux_status mtx_write_dense(FILE *f, const double *a, int rows, int cols, int lda)
{
    if (rows < 1 || cols < 1 || lda < rows)
        return LUX_EINVAL;
    fprintf(f, "%%%%MatrixMarket matrix array real general\n%d %d\n", rows, cols);
    for (int j = 0; j < cols; j++)
        for (int i = 0; i < rows; i++)
            fprintf(f, "%.17g\n", a[(size_t)i + (size_t)j * (size_t)lda]);
    if (fflush(f) != 0 || ferror(f))
        return LUX_EIO;
    return LUX_OK;
}
