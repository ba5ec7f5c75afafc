/* TARGETS.ini parser: see targets.h. inih reads logical lines through config/ini_long.h
 * (a key's indented continuation lines joined, values up to INI_LONG_MAX bytes) by a
 * reader that also counts lines (one per line handed to inih: the file's) and sees
 * section headers first, so every message names its line (a key's: the line of the key)
 * and each section is checked and applied when the next one starts. */
#include "targets.h"

#include <errno.h>
#include <fcntl.h>
#include <ini.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "ini_long.h"
#include "parse.h"

#include "../core/gridlux.h"


typedef enum { SEC_NONE, SEC_TARGET, SEC_CACHES, SEC_SOLVE, SEC_PAINT, SEC_META } sec_kind;

typedef struct target_sec {
    uint32_t nnames;     /* surface names given; the caches they name: t->selected */
    int kind;            /* 0 none yet, 1 illuminance, 2 luminance */
    double value;
    int value_line;
    double importance;
    int has_color;
    double color[3];
    int has_grid;        /* grid = NAME: a target on a calculation grid */
    tgt_grid_req greq;   /* its level and ranges */
} target_sec;

typedef struct parser {
    const lux_venue *v;
    tgt_set *t;
    cfg_targets_result *res;
    paint_list *list;    /* the caller's [paint] arrays, or NULL: refused */
    lux_diag *d;
    lux_status err;      /* first error; parsing stops there */
    const char *pos;     /* reader position in the text (cfg_targets_parse) */
    int line;            /* line last handed to inih */
    sec_kind kind;
    char sec_name[LUX_NAME_MAX];
    int sec_line;
    target_sec tg;
    paint_section paint; /* the [paint] section being read; its strokes go to the list */
    ini_long il;         /* the logical lines, from the text or the file */
} parser;

static int fail(parser *p, lux_status s, int line, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

/* Record the first error (the handler then returns 0, the reader stops). */
static int fail(parser *p, lux_status s, int line, const char *fmt, ...)
{
    if (p->err == LUX_OK) {
        p->err = s;
        if (p->d != NULL) {
            char msg[sizeof p->d->msg];
            va_list ap;
            va_start(ap, fmt);
            vsnprintf(msg, sizeof msg, fmt, ap);
            va_end(ap);
            lux_diag_set(p->d, s, line, NULL, "%s", msg);
        }
    }
    return 0;
}

static int surface_exists(const lux_venue *v, const char *name)
{
    for (uint32_t s = 0; s < v->nsurfaces; s++)
        if (strcmp(v->surfaces[s].material, name) == 0 ||
            strcmp(v->surfaces[s].group, name) == 0)
            return 1;
    return 0;
}

/* Mark in t->selected the caches on surfaces whose material or group is name. */
static void select_caches(const lux_venue *v, tgt_set *t, const char *name)
{
    for (uint32_t c = 0; c < v->ncaches; c++) {
        const lux_surface *s = &v->surfaces[v->caches[c].surface];
        if (strcmp(s->material, name) == 0 ||
            (s->group[0] != '\0' && strcmp(s->group, name) == 0))
            t->selected[c] = 1;
    }
}

/* A [target] with grid = NAME: its level and ranges, checked, into the set. */
static void finish_grid_target(parser *p)
{
    target_sec *tg = &p->tg;
    tgt_grid_req *g = &tg->greq;
    const char *nm = p->sec_name;
    if (tg->nnames > 0) {
        fail(p, LUX_EFORMAT, p->sec_line, "target '%s': give surface = or grid =, not both", nm);
        return;
    }
    if (tg->kind == 2) {
        fail(p, LUX_EFORMAT, tg->value_line,
             "target '%s': grid points are receivers with no reflectance: use illuminance =",
             nm);
        return;
    }
    if (tg->has_color) {
        fail(p, LUX_EFORMAT, p->sec_line,
             "target '%s': color = applies to surfaces; grid targets are photometric", nm);
        return;
    }
    g->has_level = tg->kind == 1;
    g->level = tg->value;
    g->importance = tg->importance;
    if (!g->has_level && !g->has_min && !g->has_max && !g->has_uniformity) {
        fail(p, LUX_EFORMAT, p->sec_line,
             "target '%s': needs illuminance =, min =, max = or uniformity =", nm);
        return;
    }
    if (g->has_min && g->has_max && g->min > g->max) {
        fail(p, LUX_EINVAL, p->sec_line, "target '%s': min = %g is above max = %g", nm,
             g->min, g->max);
        return;
    }
    snprintf(g->name, sizeof g->name, "%s", nm);
    g->line = p->sec_line;
    if (tgt_set_grid(p->t, g) != LUX_OK) {
        fail(p, LUX_ERANGE, p->sec_line, "target '%s': more than %d grid targets", nm,
             TGT_GRID_REQ_MAX);
        return;
    }
    p->res->ntargets++;
}

/* Check and apply the section that just ended. */
static void finish_section(parser *p)
{
    if (p->err != LUX_OK || (p->v == NULL && p->kind != SEC_PAINT)) /* a scan: paint only */
        return;
    if (p->kind == SEC_TARGET && p->tg.has_grid) {
        finish_grid_target(p);
    } else if (p->kind == SEC_TARGET) {
        target_sec *tg = &p->tg;
        tgt_grid_req *g = &tg->greq;
        if (g->has_min || g->has_max || g->has_uniformity) {
            fail(p, LUX_EFORMAT, p->sec_line,
                 "target '%s': min =, max = and uniformity = apply to calculation grids "
                 "(give grid = NAME)", p->sec_name);
            return;
        }
        if (tg->nnames == 0) {
            fail(p, LUX_EFORMAT, p->sec_line, "target '%s': no surface =", p->sec_name);
            return;
        }
        if (tg->kind == 0) {
            fail(p, LUX_EFORMAT, p->sec_line,
                 "target '%s': needs illuminance = (lux) or luminance = (cd/m2)", p->sec_name);
            return;
        }
        uint32_t hit = 0;
        for (uint32_t c = 0; c < p->v->ncaches; c++) {
            const lux_cache *ca = &p->v->caches[c];
            if (!p->t->selected[c])
                continue;
            const double *col = tg->has_color ? tg->color : NULL;
            lux_status s = tg->kind == 1
                               ? tgt_set_cache(p->t, c, tg->value, col, tg->importance)
                               : tgt_set_cache_luminance(p->t, p->v, c, tg->value, col,
                                                         tg->importance);
            if (s != LUX_OK) {
                fail(p, LUX_EINVAL, tg->value_line,
                     "target '%s': luminance on a surface of reflectance 0 (%s) cannot be "
                     "reached",
                     p->sec_name, p->v->surfaces[ca->surface].material);
                return;
            }
            if (p->list != NULL && p->list->later != NULL)
                p->list->later[c] = 1;
            hit++;
        }
        if (hit == 0) {
            fail(p, LUX_EINVAL, p->sec_line, "target '%s': its surfaces have no caches",
                 p->sec_name);
            return;
        }
        p->res->ntargets++;
    } else if (p->kind == SEC_PAINT) {
        paint_section *pa = &p->paint;
        paint_list *l = p->list;
        if (pa->view[0] == '\0') {
            fail(p, LUX_EFORMAT, p->sec_line, "paint '%s': no view =", p->sec_name);
            return;
        }
        if ((pa->nstrokes == 0) == (pa->image[0] == '\0')) {
            fail(p, LUX_EFORMAT, p->sec_line,
                 "paint '%s': needs either stroke(s) = or png =, not both", p->sec_name);
            return;
        }
        if (l->sec != NULL) {
            l->sec[l->nsec++] = *pa;
            if (l->later != NULL) /* the last [paint] so far: nothing set after it yet */
                memset(l->later, 0, l->ncaches);
        }
        l->nimages += pa->image[0] != '\0';
        p->res->npaint++;
    }
}

/* Start the section named by a header line's text (between the brackets). */
static void begin_section(parser *p, const char *text, int line)
{
    finish_section(p);
    if (p->err != LUX_OK)
        return;
    char kind[32];
    const char *sp = text;
    while (*sp != '\0' && *sp != ' ' && *sp != '\t')
        sp++;
    size_t kn = (size_t)(sp - text);
    if (kn >= sizeof kind)
        kn = sizeof kind - 1;
    memcpy(kind, text, kn);
    kind[kn] = '\0';
    if (parse_name(sp, p->sec_name, sizeof p->sec_name) != LUX_OK) {
        fail(p, LUX_EFORMAT, line, "section name too long");
        return;
    }
    p->sec_line = line;
    int named = p->sec_name[0] != '\0';
    if (strcmp(kind, "target") == 0 && named) {
        p->kind = SEC_TARGET;
        memset(&p->tg, 0, sizeof p->tg);
        p->tg.importance = 1;
        if (p->t != NULL)
            memset(p->t->selected, 0, p->t->ncaches);
    } else if (strcmp(kind, "paint") == 0 && named) {
        p->kind = SEC_PAINT;
        memset(&p->paint, 0, sizeof p->paint);
        snprintf(p->paint.name, sizeof p->paint.name, "%s", p->sec_name);
        p->paint.line = line;
        if (p->list == NULL)
            fail(p, LUX_EINVAL, line,
                 "[paint %s]: painted targets are not supported in this build (use "
                 "[target] or [caches])",
                 p->sec_name);
        else if (p->list->sec != NULL && p->list->nsec >= p->list->sec_cap)
            fail(p, LUX_ERANGE, line, "[paint %s]: more than %u [paint] sections in one "
                 "targets file", p->sec_name, p->list->sec_cap);
        else if (p->list->sec != NULL)
            p->paint.strokes = p->list->strokes + p->list->nstrokes;
        else
            p->list->nsec++; /* counting: a section from its header on */
    } else if (strcmp(kind, "caches") == 0 && !named) {
        p->kind = SEC_CACHES;
    } else if (strcmp(kind, "solve") == 0 && !named) {
        p->kind = SEC_SOLVE;
    } else if (strcmp(kind, "meta") == 0 && !named) {
        p->kind = SEC_META;
    } else {
        fail(p, LUX_EFORMAT, line,
             "unknown section [%s] (expected [target NAME], [caches], [solve], [paint NAME] "
             "or [meta])",
             text);
    }
}

/* fgets-style reader over ini_long: counts lines, sees headers before inih does. */
static char *reader(char *str, int num, void *stream)
{
    parser *p = stream;
    if (p->err != LUX_OK || ini_long_gets(&p->il, str, num) == NULL)
        return NULL;
    p->line++;
    if (p->il.too_long) {
        fail(p, LUX_EFORMAT, p->line, INI_LONG_TOO_LONG);
        return NULL;
    }
    /* A section header: "[...]" after blanks, ignoring what follows the bracket. */
    const char *s = str;
    while (*s == ' ' || *s == '\t')
        s++;
    if (*s == '[') {
        const char *close = strchr(s, ']');
        if (close == NULL) {
            fail(p, LUX_EFORMAT, p->line, "section header without ']'");
            return NULL;
        }
        char text[LUX_NAME_MAX + 32];
        char raw[LUX_NAME_MAX + 32];
        size_t tn = (size_t)(close - s - 1);
        if (tn >= sizeof raw) {
            fail(p, LUX_EFORMAT, p->line, "section name too long");
            return NULL;
        }
        memcpy(raw, s + 1, tn);
        raw[tn] = '\0';
        parse_name(raw, text, sizeof text);
        begin_section(p, text, p->line);
    }
    return str;
}

static int bad_number(parser *p, const char *key, const char *what)
{
    return fail(p, LUX_EINVAL, p->line, "%s must be %s", key, what);
}

static int on_target(parser *p, const char *name, const char *value)
{
    target_sec *tg = &p->tg;
    if (strcmp(name, "surface") == 0 || strcmp(name, "surfaces") == 0) {
        const char *s = value;
        while (1) { /* names split at commas and at continuation lines' breaks */
            size_t n = strcspn(s, ",\n");
            char raw[LUX_NAME_MAX + 1], one[LUX_NAME_MAX];
            if (n >= sizeof raw || parse_name((memcpy(raw, s, n), raw[n] = '\0', raw), one,
                                              sizeof one) != LUX_OK)
                return fail(p, LUX_EINVAL, p->line, "surface name too long");
            if (one[0] == '\0')
                return fail(p, LUX_EINVAL, p->line, "empty surface name");
            if (!surface_exists(p->v, one))
                return fail(p, LUX_EINVAL, p->line,
                            "unknown surface '%s' (no material or group of that name in "
                            "venue '%s')",
                            one, p->v->name);
            select_caches(p->v, p->t, one);
            tg->nnames++;
            if (s[n] == '\0')
                break;
            s += n + 1;
        }
        return 1;
    }
    if (strcmp(name, "illuminance") == 0 || strcmp(name, "luminance") == 0) {
        int k = name[0] == 'i' ? 1 : 2;
        if (tg->kind != 0 && tg->kind != k)
            return fail(p, LUX_EFORMAT, p->line,
                        "give illuminance = or luminance =, not both");
        double x;
        if (parse_double(value, &x) != LUX_OK)
            return bad_number(p, name, "a finite number");
        if (x < 0)
            return bad_number(p, name, "zero or positive");
        tg->kind = k;
        tg->value = x;
        tg->value_line = p->line;
        return 1;
    }
    if (strcmp(name, "grid") == 0) {
        char one[LUX_NAME_MAX];
        if (parse_name(value, one, sizeof one) != LUX_OK || one[0] == '\0')
            return fail(p, LUX_EINVAL, p->line, "bad grid name");
        int gi = gridlux_find(p->v, one);
        if (gi < 0)
            return fail(p, LUX_EINVAL, p->line,
                        "unknown grid '%s' (venue '%s' has %u calculation grids; they come "
                        "from [grid NAME] in venue.ini)",
                        one, p->v->name, p->v->ngrids);
        if (tg->has_grid)
            return fail(p, LUX_EFORMAT, p->line, "one grid = per target");
        tg->has_grid = 1;
        tg->greq.grid = (uint32_t)gi;
        return 1;
    }
    if (strcmp(name, "min") == 0 || strcmp(name, "max") == 0) {
        double x;
        if (parse_double(value, &x) != LUX_OK || x < 0)
            return bad_number(p, name, "a finite illuminance >= 0 (lux)");
        if (name[1] == 'i')
            tg->greq.has_min = 1, tg->greq.min = x;
        else
            tg->greq.has_max = 1, tg->greq.max = x;
        return 1;
    }
    if (strcmp(name, "uniformity") == 0) {
        double x;
        if (parse_double(value, &x) != LUX_OK || !(x > 0 && x <= 1))
            return bad_number(p, name, "U0 = Emin/Em in (0, 1]");
        tg->greq.has_uniformity = 1;
        tg->greq.uniformity = x;
        return 1;
    }
    if (strcmp(name, "importance") == 0) {
        double x;
        if (parse_double(value, &x) != LUX_OK || x < 0)
            return bad_number(p, name, "a finite number >= 0");
        tg->importance = x;
        return 1;
    }
    if (strcmp(name, "color") == 0 || strcmp(name, "colour") == 0) {
        double c[3];
        if (parse_rgb(value, c) != LUX_OK || c[0] < 0 || c[1] < 0 || c[2] < 0 ||
            !(tgt_luminance(c) > 0))
            return bad_number(p, name, "r, g, b: non-negative and not black");
        memcpy(tg->color, c, sizeof c);
        tg->has_color = 1;
        return 1;
    }
    return fail(p, LUX_EFORMAT, p->line, "unknown key '%s' in [target %s]", name, p->sec_name);
}

static int on_caches(parser *p, const char *name, const char *value)
{
    long idx;
    if (parse_long(name, 0, (long)p->v->ncaches - 1, &idx) != LUX_OK)
        return fail(p, LUX_ERANGE, p->line, "cache index '%s' is not in 0..%u", name,
                    p->v->ncaches - 1);
    double x[2];
    if (parse_vec(value, 2, x) != LUX_OK) {
        if (parse_vec(value, 1, x) != LUX_OK)
            return bad_number(p, "a cache target", "lux [, importance], finite numbers");
        x[1] = 1;
    }
    if (x[0] < 0 || x[1] < 0)
        return bad_number(p, "a cache target", "zero or positive");
    tgt_set_cache(p->t, (uint32_t)idx, x[0], NULL, x[1]);
    if (p->list != NULL && p->list->later != NULL)
        p->list->later[idx] = 1;
    p->res->ncache_lines++;
    return 1;
}

static int on_paint(parser *p, const char *name, const char *value)
{
    paint_section *pa = &p->paint;
    paint_list *l = p->list;
    if (strcmp(name, "view") == 0) {
        if (parse_name(value, pa->view, sizeof pa->view) != LUX_OK || pa->view[0] == '\0')
            return fail(p, LUX_EINVAL, p->line, "bad view name");
        return 1;
    }
    if (strcmp(name, "png") == 0) {
        if (parse_name(value, pa->image, sizeof pa->image) != LUX_OK || pa->image[0] == '\0')
            return fail(p, LUX_EINVAL, p->line, "bad png file name");
        return 1;
    }
    if (strcmp(name, "exposure") == 0) {
        if (parse_double(value, &pa->exposure_ev) != LUX_OK)
            return bad_number(p, name, "a finite number (EV)");
        pa->has_exposure = 1;
        return 1;
    }
    if (strcmp(name, "stroke") == 0 || strcmp(name, "strokes") == 0) {
        const char *s = value;
        while (1) { /* strokes split at ';' and at continuation lines' breaks */
            size_t n = strcspn(s, ";\n");
            char one[128];
            double x[4];
            if (n >= sizeof one)
                return bad_number(p, name, "X, Y, R, L");
            memcpy(one, s, n);
            one[n] = '\0';
            if (parse_vec(one, 4, x) != LUX_OK || x[2] <= 0 || x[3] < 0)
                return bad_number(p, name, "X, Y, R, L with R > 0 and L >= 0");
            if (pa->nstrokes == CFG_PAINT_STROKES_MAX)
                return fail(p, LUX_ERANGE, p->line, "more than %d strokes in one [paint]",
                            CFG_PAINT_STROKES_MAX);
            if (x[2] > l->max_radius)
                l->max_radius = x[2];
            if (l->sec != NULL) {
                if (l->nstrokes >= l->stroke_cap)
                    return fail(p, LUX_ERANGE, p->line, "more than %u strokes in the [paint] "
                                "sections of one targets file", l->stroke_cap);
                l->strokes[l->nstrokes++] =
                    (paint_stroke){(float)x[0], (float)x[1], (float)x[2], (float)x[3]};
            }
            pa->nstrokes++;
            if (s[n] == '\0')
                break;
            s += n + 1;
        }
        return 1;
    }
    return fail(p, LUX_EFORMAT, p->line, "unknown key '%s' in [paint %s]", name, p->sec_name);
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
    parser *p = user;
    (void)section; /* the reader has seen the header and set p->kind */
    if (p->err != LUX_OK)
        return 0;
    value = ini_long_value(&p->il, value);
    if (p->v == NULL && p->kind != SEC_PAINT && p->kind != SEC_NONE)
        return 1; /* a scan checks [paint] only; the parse with the venue does the rest */
    switch (p->kind) {
    case SEC_NONE:
        return fail(p, LUX_EFORMAT, p->line, "'%s =' before any section", name);
    case SEC_TARGET:
        return on_target(p, name, value);
    case SEC_CACHES:
        return on_caches(p, name, value);
    case SEC_PAINT:
        return on_paint(p, name, value);
    case SEC_SOLVE:
        if (strcmp(name, "mu") == 0) {
            double x;
            if (parse_double(value, &x) != LUX_OK || x < 0)
                return bad_number(p, "mu", "a finite number >= 0");
            p->res->solve.has_mu = 1;
            p->res->solve.mu = x;
            return 1;
        }
        if (strcmp(name, "max_fixtures") == 0) {
            long n;
            if (parse_long(value, 1, 1000000, &n) != LUX_OK)
                return bad_number(p, "max_fixtures", "a whole number >= 1");
            p->res->solve.has_max_fixtures = 1;
            p->res->solve.max_fixtures = n;
            return 1;
        }
        if (strcmp(name, "fixture_cost") == 0) { /* core/fixtures.h: lambda per fixture */
            double x;
            if (parse_double(value, &x) != LUX_OK || x < 0)
                return bad_number(p, "fixture_cost", "a finite number >= 0");
            p->res->solve.has_fixture_cost = 1;
            p->res->solve.fixture_cost = x;
            return 1;
        }
        return fail(p, LUX_EFORMAT, p->line, "unknown key '%s' in [solve]", name);
    case SEC_META:
        if (strcmp(name, "venue") == 0) {
            char vn[LUX_NAME_MAX];
            if (parse_name(value, vn, sizeof vn) != LUX_OK || strcmp(vn, p->v->name) != 0)
                return fail(p, LUX_EINVAL, p->line,
                            "targets are for venue '%s', not '%s'", value, p->v->name);
            return 1;
        }
        return fail(p, LUX_EFORMAT, p->line, "unknown key '%s' in [meta]", name);
    }
    return 0;
}

/* inih over the reader, then the last section and the file-wide checks (p->t NULL: a
 * scan, which asks for no targets). */
static lux_status run(parser *p)
{
    int rc = ini_parse_stream(reader, p, handler, p);
    finish_section(p);
    if (p->err != LUX_OK)
        return p->err;
    if (rc != 0)
        return lux_diag_set(p->d, LUX_EFORMAT, rc > 0 ? rc : p->line, NULL,
                            "not an INI line (expected [section] or key = value)");
    if (p->t != NULL && p->t->npainted == 0 && p->t->ngrid == 0 && p->res->npaint == 0)
        return lux_diag_set(p->d, LUX_EINVAL, p->line > 0 ? p->line : 1, NULL,
                            "no targets: give a [target NAME] section or [caches] lines");
    return LUX_OK;
}

static void parser_init(parser *p, const lux_venue *v, tgt_set *t, cfg_targets_result *res,
                        paint_list *paint, lux_diag *d)
{
    memset(p, 0, sizeof *p);
    memset(res, 0, sizeof *res);
    p->v = v;
    p->t = t;
    p->res = res;
    p->d = d;
    p->list = paint;
    if (paint != NULL)
        paint_list_clear(paint);
    if (t != NULL)
        tgt_set_clear(t, TGT_V_DEFAULT);
}

lux_status cfg_targets_parse(const char *text, const lux_venue *v, tgt_set *t,
                             cfg_targets_result *res, paint_list *paint, lux_diag *d)
{
    parser p;
    parser_init(&p, v, t, res, paint, d);
    p.pos = text;
    ini_long_init(&p.il, ini_long_from_text, &p.pos);
    return run(&p);
}

lux_status cfg_targets_scan(const char *path, paint_list *paint, lux_diag *d)
{
    paint->sec = NULL; /* counting only */
    FILE *f = fopen(path, "r");
    if (f == NULL)
        return lux_diag_set(d, errno == ENOENT ? LUX_ENOENT : LUX_EIO, 0, NULL,
                            "cannot open: %s", strerror(errno));
    parser p;
    cfg_targets_result res;
    parser_init(&p, NULL, NULL, &res, paint, d);
    ini_long_init(&p.il, ini_long_from_file, f);
    lux_status s = run(&p);
    if (s == LUX_OK && ferror(f))
        s = lux_diag_set(d, LUX_EIO, 0, NULL, "read failed");
    fclose(f);
    return s;
}

lux_status cfg_targets_read(const char *path, const lux_venue *v, tgt_set *t,
                            cfg_targets_result *res, char *buf, size_t cap, lux_diag *d)
{
    return cfg_targets_read_paint(path, v, t, res, buf, cap, NULL, d);
}

lux_status cfg_targets_read_paint(const char *path, const lux_venue *v, tgt_set *t,
                                  cfg_targets_result *res, char *buf, size_t cap,
                                  paint_list *paint, lux_diag *d)
{
    int fd = open(path, O_RDONLY);
    if (fd < 0)
        return lux_diag_set(d, errno == ENOENT ? LUX_ENOENT : LUX_EIO, 0, NULL,
                            "cannot open: %s", strerror(errno));
    size_t n = 0;
    lux_status s = LUX_OK;
    while (n + 1 < cap) {
        ssize_t k = read(fd, buf + n, cap - 1 - n);
        if (k < 0 && errno == EINTR)
            continue;
        if (k < 0) {
            s = LUX_EIO;
            break;
        }
        if (k == 0)
            break;
        n += (size_t)k;
    }
    char probe;
    if (s == LUX_OK && n + 1 >= cap && read(fd, &probe, 1) > 0)
        s = LUX_ERANGE;
    close(fd);
    if (s == LUX_EIO)
        return lux_diag_set(d, s, 0, NULL, "read failed: %s", strerror(errno));
    if (s == LUX_ERANGE)
        return lux_diag_set(d, s, 0, NULL,
                            "targets file is larger than the %zu bytes reserved for it", cap - 1);
    buf[n] = '\0';
    if (memchr(buf, '\0', n) != NULL)
        return lux_diag_set(d, LUX_EFORMAT, 0, NULL, "not a text file (NUL byte)");
    return cfg_targets_parse(buf, v, t, res, paint, d);
}
