/* PATCH.ini parsing and patch checks: see patch.h. inih reads the file through our own
 * line reader so every key is known with its line number. */
#include "patch.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include <ini.h>

#include "../core/dimmer.h"
#include "parse.h"

typedef struct patch_ctx {
    FILE *f;
    int line;               /* line of the text inih holds now */
    int at_line_start;
    const lux_venue *v;
    patch_slot *p;
    lux_diag *d;
    lux_status err;
    char cur[LUX_NAME_MAX + 16];
    int cur_lum;            /* luminaire of the current section, -1 none */
    uint8_t seen_mark;
} patch_ctx;

static char *reader(char *str, int num, void *stream)
{
    patch_ctx *c = stream;
    char *s = fgets(str, num, c->f);
    if (s == NULL)
        return NULL;
    if (c->at_line_start)
        c->line++;
    size_t n = strlen(s);
    c->at_line_start = n > 0 && s[n - 1] == '\n';
    return s;
}

static int find_lum(const lux_venue *v, const char *name)
{
    for (uint32_t i = 0; i < v->nlum; i++)
        if (strcmp(v->lum[i].name, name) == 0)
            return (int)i;
    return -1;
}

static int fail(patch_ctx *c, const char *fmt, const char *a, const char *b)
{
    c->err = lux_diag_set(c->d, LUX_EFORMAT, c->line, NULL, fmt, a, b);
    return 0;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
    patch_ctx *c = user;
    if (strcmp(section, c->cur) != 0) {
        snprintf(c->cur, sizeof c->cur, "%s", section);
        if (strncmp(section, "luminaire ", 10) != 0)
            return fail(c, "unknown section [%s]%s (expected [luminaire NAME])", section, "");
        const char *lname = section + 10;
        while (*lname == ' ')
            lname++;
        c->cur_lum = find_lum(c->v, lname);
        if (c->cur_lum < 0)
            return fail(c, "no luminaire '%s' in the venue%s", lname, "");
    }
    patch_slot *s = &c->p[c->cur_lum];
    long x;
    if (strcmp(name, "unit_id") == 0) {
        if (parse_long(value, 0, 247, &x) != LUX_OK)
            return fail(c, "unit_id '%s' is not in 0..247%s", value, "");
        s->unit_id = (uint32_t)x;
        s->line = c->line;
        s->mb_set = 1;
    } else if (strcmp(name, "register") == 0) {
        if (parse_long(value, 0, 65535, &x) != LUX_OK)
            return fail(c, "register '%s' is not in 0..65535%s", value, "");
        s->reg = (uint32_t)x;
        s->line = c->line;
        s->mb_set = 1;
    } else if (strcmp(name, "universe") == 0) {
        if (parse_long(value, 1, 4294967294L, &x) != LUX_OK)
            return fail(c, "universe '%s' is not a DMX universe >= 1%s", value, "");
        s->universe = (uint32_t)x;
        s->dmx_line = c->line;
    } else if (strcmp(name, "address") == 0 || strcmp(name, "address_fine") == 0) {
        if (parse_long(value, 1, 512, &x) != LUX_OK)
            return fail(c, "%s '%s' is not a DMX slot in 1..512", name, value);
        *(name[7] == '\0' ? &s->address : &s->fine) = (uint32_t)x;
        s->dmx_line = c->line;
    } else if (strcmp(name, "scale") == 0) {
        if (parse_long(value, 1, 65535, &x) != LUX_OK)
            return fail(c, "scale '%s' is not in 1..65535%s", value, "");
        s->scale = (uint32_t)x;
    } else if (strcmp(name, "curve") == 0) {
        uint32_t cv;
        if (dimmer_curve_parse(value, &cv) != LUX_OK)
            return fail(c, "unknown curve '%s' (linear, square, scurve, invsquare)%s", value, "");
        s->curve = cv;
    } else {
        return fail(c, "unknown key '%s' (unit_id, register, curve, scale, universe, address, "
                       "address_fine)%s", name, "");
    }
    return 1;
}

void patch_init(const lux_venue *v, patch_slot *p)
{
    for (uint32_t i = 0; i < v->nlum; i++) {
        const lux_luminaire *l = &v->lum[i];
        p[i].unit_id = l->unit_id;
        p[i].reg = l->reg;
        p[i].curve = l->curve;
        p[i].scale = l->scale ? l->scale : DIMMER_DEFAULT_SCALE;
        p[i].line = 0;
        p[i].universe = l->universe;
        p[i].address = l->address;
        p[i].fine = l->address_fine;
        p[i].dmx_line = 0;
        p[i].mb_set = 0;
    }
}

lux_status patch_read(const char *path, const lux_venue *v, patch_slot *p, lux_diag *d)
{
    patch_ctx c;
    memset(&c, 0, sizeof c);
    c.f = fopen(path, "r");
    if (c.f == NULL)
        return lux_diag_set(d, errno == ENOENT ? LUX_ENOENT : LUX_EIO, 0, NULL, "cannot open: %s",
                            strerror(errno));
    c.at_line_start = 1;
    c.v = v;
    c.p = p;
    c.d = d;
    c.cur_lum = -1;
    c.cur[0] = '\x01'; /* no section matches: the first key sets it */
    c.cur[1] = '\0';
    for (uint32_t i = 0; i < v->nlum; i++)
        p[i].mb_set = 0;
    int rc = ini_parse_stream(reader, &c, handler, &c);
    fclose(c.f);
    if (c.err != LUX_OK)
        return c.err;
    for (uint32_t i = 0; i < v->nlum; i++) { /* moved to DMX, unless it said both */
        patch_slot *s = &p[i];
        if (s->dmx_line == 0)
            continue;
        if (s->mb_set)
            return lux_diag_set(d, LUX_EFORMAT, s->dmx_line, NULL, "luminaire %s: patched to "
                                "both a Modbus register and a DMX address: give one",
                                v->lum[i].name);
        s->unit_id = 0;
    }
    if (rc != 0)
        return lux_diag_set(d, LUX_EFORMAT, rc > 0 ? rc : 0, NULL, "not a valid INI line");
    return LUX_OK;
}

static const char *where(const patch_slot *s, char *buf, size_t cap)
{
    if (s->line > 0)
        snprintf(buf, cap, "line %d", s->line);
    else
        snprintf(buf, cap, "the venue");
    return buf;
}

/* The DMX half of patch_check: complete, in range, and no two on one slot. */
static lux_status check_dmx(const lux_venue *v, const patch_slot *p, uint32_t i, lux_diag *d)
{
    const patch_slot *s = &p[i];
    char sec[LUX_NAME_MAX + 16];
    snprintf(sec, sizeof sec, "luminaire %s", v->lum[i].name);
    const char *in = s->dmx_line ? NULL : sec;
    if (s->unit_id != 0)
        return lux_diag_set(d, LUX_EFORMAT, s->dmx_line, in, "luminaire %s: patched to both "
                            "a Modbus register and a DMX address", v->lum[i].name);
    if (s->address < 1 || s->address > 512 || s->fine > 512 || s->fine == s->address)
        return lux_diag_set(d, LUX_EFORMAT, s->dmx_line, in, "luminaire %s: DMX universe %u "
                            "needs an address in 1..512 (and address_fine another slot)",
                            v->lum[i].name, s->universe);
    for (uint32_t j = 0; j < i; j++) {
        const patch_slot *t = &p[j];
        if (t->universe != s->universe)
            continue;
        uint32_t a[2] = {s->address, s->fine}, b[2] = {t->address, t->fine};
        for (int x = 0; x < 2; x++)
            for (int y = 0; y < 2; y++)
                if (a[x] != 0 && a[x] == b[y])
                    return lux_diag_set(d, LUX_EFORMAT, s->dmx_line, in, "luminaire %s: "
                                        "universe %u slot %u is already luminaire %s's",
                                        v->lum[i].name, s->universe, a[x], v->lum[j].name);
    }
    return LUX_OK;
}

lux_status patch_check(const lux_venue *v, const patch_slot *p, lux_diag *d)
{
    for (uint32_t i = 0; i < v->nlum; i++) {
        const patch_slot *s = &p[i];
        if (s->universe != 0) {
            lux_status st = check_dmx(v, p, i, d);
            if (st != LUX_OK)
                return st;
            continue;
        }
        if (s->unit_id == 0)
            continue;
        if (s->unit_id > 247 || s->reg > 65535 || s->curve >= DIMMER_NCURVES || s->scale < 1 ||
            s->scale > 65535) {
            char sec[LUX_NAME_MAX + 16];
            snprintf(sec, sizeof sec, "luminaire %s", v->lum[i].name);
            return lux_diag_set(d, LUX_EFORMAT, s->line, s->line ? NULL : sec,
                                "patch out of range: unit %u register %u curve %u scale %u",
                                s->unit_id, s->reg, s->curve, s->scale);
        }
        for (uint32_t j = 0; j < i; j++) {
            const patch_slot *t = &p[j];
            if (t->unit_id != s->unit_id || t->reg != s->reg)
                continue;
            /* blame the later of the two settings: a patch line if either has one */
            const patch_slot *late = s, *early = t;
            uint32_t li = i, ei = j;
            if (t->line > s->line) {
                late = t, early = s;
                li = j, ei = i;
            }
            char w[32], sec[LUX_NAME_MAX + 16];
            snprintf(sec, sizeof sec, "luminaire %s", v->lum[li].name);
            return lux_diag_set(d, LUX_EFORMAT, late->line, late->line ? NULL : sec,
                                "luminaire %s: unit %u register %u is already luminaire %s's (%s)",
                                v->lum[li].name, s->unit_id, s->reg, v->lum[ei].name,
                                where(early, w, sizeof w));
        }
    }
    return LUX_OK;
}

uint32_t patch_channels(const lux_venue *v, const patch_slot *p, push_chan *ch)
{
    uint32_t n = 0;
    for (uint32_t i = 0; i < v->nlum; i++) {
        if (p[i].unit_id == 0)
            continue;
        push_chan c = {i, p[i].unit_id, p[i].reg, p[i].curve, p[i].scale};
        ch[n++] = c;
    }
    return n;
}

uint32_t patch_dmx_channels(const lux_venue *v, const patch_slot *p, push_dmx_chan *ch)
{
    uint32_t n = 0;
    for (uint32_t i = 0; i < v->nlum; i++) {
        if (p[i].universe == 0)
            continue;
        push_dmx_chan c = {i, p[i].universe, p[i].address, p[i].fine, p[i].curve};
        ch[n++] = c;
    }
    return n;
}
