/* Strict parsing of the values that appear in INI files and on command lines.
 * Every function rejects trailing garbage, NaN and Inf; none prints. */
#ifndef LUX_CORE_PARSE_H
#define LUX_CORE_PARSE_H

#include <stddef.h>
#include <stdint.h>

#include "status.h"

/* A finite double; LUX_EINVAL on anything else. */
lux_status parse_double(const char *s, double *out);

/* An integer in [lo, hi]. */
lux_status parse_long(const char *s, long lo, long hi, long *out);

/* n comma-separated finite numbers ("1, 2.5, -3"); exactly n of them. */
lux_status parse_vec(const char *s, int n, double *out);

/* "X,Y,Z" (parse_vec's rule) as floats. */
lux_status parse_vec3f(const char *s, float out[3]);

/* 1 or 3 comma-separated numbers: a grey value is repeated to r = g = b. */
lux_status parse_rgb(const char *s, double out[3]);

/* A byte size: plain bytes or with K/M/G suffix meaning KiB/MiB/GiB ("64M"). */
lux_status parse_bytes(const char *s, uint64_t *out);

/* "WxH" with both in [1, 16384]. */
lux_status parse_size(const char *s, uint32_t *w, uint32_t *h);

/* Copy at most cap-1 bytes of s trimmed of surrounding blanks; LUX_ERANGE if too long. */
lux_status parse_name(const char *s, char *out, size_t cap);

/* A value listing names ("a, b, c"; on one line, or continued on indented lines, whose
 * breaks config/ini_long.h turns into '\n') into out (size cap) as parse_name, each break
 * turned into ','. */
lux_status parse_list(const char *s, char *out, size_t cap);

#endif
