/* Strict value parsing: see parse.h. */
#include "parse.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *skip_blank(const char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    return s;
}

/* Parse one number at *s, advancing past it and trailing blanks. */
static lux_status number_at(const char **s, double *out)
{
    const char *p = skip_blank(*s);
    char *end = NULL;
    errno = 0;
    double v = strtod(p, &end);
    if (end == p || errno == ERANGE || !isfinite(v))
        return LUX_EINVAL;
    /* strtod accepts "inf"/"nan" and hex; isfinite covers the first, refuse hex too */
    for (const char *q = p; q < end; q++)
        if (*q == 'x' || *q == 'X')
            return LUX_EINVAL;
    *out = v;
    *s = skip_blank(end);
    return LUX_OK;
}

lux_status parse_double(const char *s, double *out)
{
    if (s == NULL)
        return LUX_EINVAL;
    double v;
    if (number_at(&s, &v) != LUX_OK || *s != '\0')
        return LUX_EINVAL;
    *out = v;
    return LUX_OK;
}

lux_status parse_long(const char *s, long lo, long hi, long *out)
{
    if (s == NULL)
        return LUX_EINVAL;
    const char *p = skip_blank(s);
    char *end = NULL;
    errno = 0;
    long v = strtol(p, &end, 10);
    if (end == p || errno == ERANGE)
        return LUX_EINVAL;
    if (*skip_blank(end) != '\0' || v < lo || v > hi)
        return LUX_EINVAL;
    *out = v;
    return LUX_OK;
}

lux_status parse_vec(const char *s, int n, double *out)
{
    if (s == NULL)
        return LUX_EINVAL;
    for (int i = 0; i < n; i++) {
        if (number_at(&s, &out[i]) != LUX_OK)
            return LUX_EINVAL;
        if (i + 1 < n) {
            if (*s != ',')
                return LUX_EINVAL;
            s++;
        }
    }
    return *s == '\0' ? LUX_OK : LUX_EINVAL;
}

lux_status parse_vec3f(const char *s, float out[3])
{
    double d[3];
    if (parse_vec(s, 3, d) != LUX_OK)
        return LUX_EINVAL;
    for (int k = 0; k < 3; k++)
        out[k] = (float)d[k];
    return LUX_OK;
}

lux_status parse_rgb(const char *s, double out[3])
{
    if (parse_vec(s, 3, out) == LUX_OK)
        return LUX_OK;
    if (parse_vec(s, 1, out) != LUX_OK)
        return LUX_EINVAL;
    out[1] = out[2] = out[0];
    return LUX_OK;
}

lux_status parse_bytes(const char *s, uint64_t *out)
{
    if (s == NULL)
        return LUX_EINVAL;
    const char *p = skip_blank(s);
    char *end = NULL;
    errno = 0;
    double v = strtod(p, &end);
    if (end == p || errno == ERANGE || !isfinite(v) || v < 0)
        return LUX_EINVAL;
    double mul = 1;
    switch (toupper((unsigned char)*end)) {
    case 'K': mul = 1024.0; end++; break;
    case 'M': mul = 1024.0 * 1024.0; end++; break;
    case 'G': mul = 1024.0 * 1024.0 * 1024.0; end++; break;
    default: break;
    }
    if (toupper((unsigned char)*end) == 'I' && mul > 1) /* accept "MiB" spelt out */
        end++;
    if (toupper((unsigned char)*end) == 'B')
        end++;
    if (*skip_blank(end) != '\0' || v * mul > 1.8e19)
        return LUX_EINVAL;
    *out = (uint64_t)(v * mul);
    return LUX_OK;
}

lux_status parse_size(const char *s, uint32_t *w, uint32_t *h)
{
    if (s == NULL)
        return LUX_EINVAL;
    const char *x = strchr(s, 'x');
    if (x == NULL)
        return LUX_EINVAL;
    char a[32];
    size_t n = (size_t)(x - s);
    if (n == 0 || n >= sizeof a)
        return LUX_EINVAL;
    memcpy(a, s, n);
    a[n] = '\0';
    long lw, lh;
    if (parse_long(a, 1, 16384, &lw) != LUX_OK || parse_long(x + 1, 1, 16384, &lh) != LUX_OK)
        return LUX_EINVAL;
    *w = (uint32_t)lw;
    *h = (uint32_t)lh;
    return LUX_OK;
}

lux_status parse_name(const char *s, char *out, size_t cap)
{
    if (s == NULL || cap == 0)
        return LUX_EINVAL;
    s = skip_blank(s);
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        n--;
    if (n >= cap)
        return LUX_ERANGE;
    memcpy(out, s, n);
    out[n] = '\0';
    return LUX_OK;
}

lux_status parse_list(const char *s, char *out, size_t cap)
{
    lux_status st = parse_name(s, out, cap);
    for (char *q = out; st == LUX_OK && *q; q++)
        if (*q == '\n')
            *q = ',';
    return st;
}
