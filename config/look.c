/* LOOK.ini reading and writing: see look.h. Parsed with inih from a string (no FILE, no
 * heap), whose return value is the line of the first error; the handler keeps the first
 * message. */
#include "look.h"

#include <errno.h>
#include <fcntl.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../core/afile.h"
#include "parse.h"

typedef struct look_ctx {
    const lux_venue *v;
    double *levels;
    unsigned char *seen; /* per luminaire: named already (caller-free: bit array on stack) */
    int nseen_cap;
    int saw_look;
    char msg[256];       /* first problem */
} look_ctx;

static int fail(look_ctx *c, const char *fmt, const char *a, const char *b)
{
    if (c->msg[0] == '\0')
        snprintf(c->msg, sizeof c->msg, fmt, a, b);
    return 0;
}

static int on_entry(void *user, const char *section, const char *name, const char *value)
{
    look_ctx *c = user;
    if (strcmp(section, "meta") == 0) {
        if (strcmp(name, "venue") != 0)
            return fail(c, "unknown key '%s' in [meta]%s", name, "");
        if (strcmp(value, c->v->name) != 0)
            return fail(c, "look is for venue '%s', not '%s'", value, c->v->name);
        return 1;
    }
    if (strcmp(section, "look") != 0)
        return fail(c, "unknown section [%s]%s (expected [look] or [meta])", section, "");
    c->saw_look = 1;
    uint32_t j;
    for (j = 0; j < c->v->nlum; j++)
        if (strcmp(c->v->lum[j].name, name) == 0)
            break;
    if (j == c->v->nlum)
        return fail(c, "unknown luminaire '%s' (not in venue '%s')", name, c->v->name);
    if (c->seen[j / 8] & (1u << (j % 8)))
        return fail(c, "luminaire '%s' given twice%s", name, "");
    double x;
    if (parse_double(value, &x) != LUX_OK || x < 0 || x > 1)
        return fail(c, "level '%s' of '%s' is not a number in [0, 1]", value, name);
    c->seen[j / 8] |= (unsigned char)(1u << (j % 8));
    c->levels[j] = x;
    return 1;
}

/* An inih reader over a file descriptor with a buffer on the caller's stack: reading a
 * look makes no heap allocation (glibc's fopen would) and holds no file-level state. */
typedef struct fd_lines {
    int fd;
    size_t pos, len;
    int err; /* errno of a failed read */
    int nul; /* the file holds a NUL byte: not text */
    char buf[4096];
} fd_lines;

static char *fd_gets(char *str, int num, void *stream)
{
    fd_lines *r = stream;
    int n = 0;
    while (n < num - 1) {
        if (r->pos == r->len) {
            ssize_t k = read(r->fd, r->buf, sizeof r->buf);
            if (k < 0 && errno == EINTR)
                continue;
            if (k < 0)
                r->err = errno;
            if (k <= 0)
                break;
            r->pos = 0;
            r->len = (size_t)k;
        }
        char ch = r->buf[r->pos++];
        r->nul |= ch == '\0';
        str[n++] = ch;
        if (ch == '\n')
            break;
    }
    str[n] = '\0';
    return n > 0 && !r->nul && !r->err ? str : NULL;
}

lux_status look_read(const char *path, const lux_venue *v, double *levels, lux_diag *d)
{
    unsigned char seen[(LUX_LUM_MAX + 7) / 8];
    if (v->nlum > LUX_LUM_MAX)
        return lux_diag_set(d, LUX_ERANGE, 0, NULL, "too many luminaires");
    memset(seen, 0, (v->nlum + 7) / 8);
    for (uint32_t j = 0; j < v->nlum; j++)
        levels[j] = 0.0;
    look_ctx c = {v, levels, seen, (int)sizeof seen, 0, ""};
    fd_lines r;
    r.fd = open(path, O_RDONLY);
    r.pos = r.len = 0;
    r.err = r.nul = 0;
    if (r.fd < 0)
        return lux_diag_set(d, errno == ENOENT ? LUX_ENOENT : LUX_EIO, 0, NULL,
                            "cannot open: %s", strerror(errno));
    int line = ini_parse_stream(fd_gets, &r, on_entry, &c);
    close(r.fd);
    if (r.err)
        return lux_diag_set(d, LUX_EIO, 0, NULL, "read failed: %s", strerror(r.err));
    if (r.nul)
        return lux_diag_set(d, LUX_EFORMAT, 0, NULL, "not a text file (NUL byte)");
    if (line != 0)
        return lux_diag_set(d, LUX_EFORMAT, line, NULL, "%s",
                            c.msg[0] ? c.msg : "not an INI line");
    if (!c.saw_look)
        return lux_diag_set(d, LUX_EFORMAT, 1, NULL, "no [look] section with levels");
    return LUX_OK;
}

/* Shortest "%.Ng" that reads back as exactly x. */
static void fmt_level(char *buf, size_t cap, double x)
{
    for (int p = 6; p <= 17; p++) {
        snprintf(buf, cap, "%.*g", p, x);
        if (strtod(buf, NULL) == x)
            return;
    }
}

lux_status look_write(const char *path, const lux_venue *v, const double *levels,
                      lux_diag *d)
{
    for (uint32_t j = 0; j < v->nlum; j++)
        if (!(levels[j] >= 0 && levels[j] <= 1))
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "level %g of '%s' outside [0, 1]",
                                levels[j], v->lum[j].name);
    afile a;
    if (afile_begin(&a, path) != 0)
        return lux_diag_set(d, LUX_EIO, 0, NULL, "cannot create %s: %s", a.tmp, strerror(errno));
    char line[LUX_NAME_MAX + 64];
    int k = snprintf(line, sizeof line, "[meta]\nvenue = %s\n\n[look]\n", v->name);
    afile_put(&a, line, (size_t)k);
    for (uint32_t j = 0; j < v->nlum; j++) {
        char num[40];
        fmt_level(num, sizeof num, levels[j]);
        k = snprintf(line, sizeof line, "%s = %s\n", v->lum[j].name, num);
        afile_put(&a, line, (size_t)k);
    }
    if (afile_end(&a, 1, path) != 0)
        return lux_diag_set(d, LUX_EIO, 0, NULL, "cannot write: %s", strerror(errno));
    return LUX_OK;
}
