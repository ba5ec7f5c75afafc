/* EULUMDAT parser: see ldt.h. A line cursor reads the fixed header one field a line, then
 * a token cursor reads the angle and intensity lists. The stored planes are a contiguous
 * run of the Mc C angles chosen by Isym, so the table keeps ies.c's C-range invariants. */
#include "ldt.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct lcur {
    const char *p, *end;
    int line; /* line of the next line to read (1-based) */
} lcur;

/* The next line, trimmed of blanks and CR; returns 0 at the end of the text. */
static int next_line(lcur *c, const char **s, size_t *n)
{
    if (c->p >= c->end)
        return 0;
    const char *a = c->p, *e = memchr(a, '\n', (size_t)(c->end - a));
    c->p = e ? e + 1 : c->end;
    if (!e)
        e = c->end;
    while (a < e && (*a == ' ' || *a == '\t'))
        a++;
    while (e > a && (e[-1] == '\r' || e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\x1a'))
        e--;
    *s = a;
    *n = (size_t)(e - a);
    c->line++;
    return 1;
}

/* A decimal number in s[0..n), '.' or a decimal ',' (one, and no '.'); 0 if not. */
static int to_number(const char *s, size_t n, double *out)
{
    char buf[64];
    if (n == 0 || n >= sizeof buf)
        return 0;
    memcpy(buf, s, n);
    buf[n] = '\0';
    char *comma = strchr(buf, ',');
    if (comma != NULL && strchr(buf, '.') == NULL && strchr(comma + 1, ',') == NULL)
        *comma = '.';
    for (size_t i = 0; i < n; i++)
        if (!(buf[i] == '+' || buf[i] == '-' || buf[i] == '.' || buf[i] == 'e' ||
              buf[i] == 'E' || (buf[i] >= '0' && buf[i] <= '9')))
            return 0;
    char *end;
    double v = strtod(buf, &end);
    if (end != buf + n || !isfinite(v))
        return 0;
    *out = v;
    return 1;
}

static lux_status line_number(lcur *c, double *v, const char *what, lux_diag *d)
{
    const char *s;
    size_t n;
    if (!next_line(c, &s, &n))
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "file ends before %s", what);
    if (!to_number(s, n, v))
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "%s: '%.*s' is not a number", what,
                            (int)(n < 24 ? n : 24), s);
    return LUX_OK;
}

static lux_status line_int(lcur *c, int *v, int lo, int hi, const char *what, lux_diag *d)
{
    double x;
    lux_status s = line_number(c, &x, what, d);
    if (s != LUX_OK)
        return s;
    if (x != floor(x) || x < lo || x > hi)
        return lux_diag_set(d, hi > 100 ? LUX_ERANGE : LUX_EFORMAT, c->line, NULL,
                            "%s %g is not a whole number in %d..%d", what, x, lo, hi);
    *v = (int)x;
    return LUX_OK;
}

static lux_status skip_lines(lcur *c, int k, const char *what, lux_diag *d)
{
    const char *s;
    size_t n;
    for (int i = 0; i < k; i++)
        if (!next_line(c, &s, &n))
            return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "file ends before %s", what);
    return LUX_OK;
}

/* The next blank-separated token of the lists (blank lines skipped). */
static lux_status next_token(lcur *c, double *v, const char *what, lux_diag *d)
{
    while (c->p < c->end) {
        char ch = *c->p;
        if (ch == '\n') {
            c->line++;
            c->p++;
        } else if (ch == ' ' || ch == '\t' || ch == '\r' || ch == ';') {
            c->p++;
        } else if (ch == '\x1a') {
            c->p = c->end;
        } else {
            break;
        }
    }
    if (c->p >= c->end)
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "file ends before %s", what);
    const char *s = c->p;
    while (c->p < c->end && !strchr(" \t\r\n;\x1a", *c->p))
        c->p++;
    size_t n = (size_t)(c->p - s);
    if (!to_number(s, n, v))
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "%s: '%.*s' is not a number", what,
                            (int)(n < 24 ? n : 24), s);
    return LUX_OK;
}

/* ies_next_fn over a EULUMDAT cursor. */
static lux_status ldt_next(void *cur, double *v, const char *what, int *line, lux_diag *d)
{
    lcur *c = cur;
    lux_status s = next_token(c, v, what, d);
    *line = c->line;
    return s;
}

typedef struct ldt_head {
    int ityp, isym, mc, ng, nsets, first, nstored; /* first stored plane, planes stored */
    double dc, dg, len_mm, wid_mm, hgt_mm, dff, lorl, cfli, flux1, watts1;
} ldt_head;

/* Stored planes for each Isym: [first, first + n) of the Mc planes. */
static lux_status stored_planes(ldt_head *h, int line, lux_diag *d)
{
    int mc = h->mc;
    if ((h->isym == 2 || h->isym == 3) && mc % 2 != 0)
        return lux_diag_set(d, LUX_EFORMAT, line, NULL, "Isym %d needs an even Mc, not %d",
                            h->isym, mc);
    if ((h->isym == 3 || h->isym == 4) && mc % 4 != 0)
        return lux_diag_set(d, LUX_EFORMAT, line, NULL, "Isym %d needs Mc a multiple of 4, "
                            "not %d", h->isym, mc);
    switch (h->isym) {
    case 0: h->first = 0, h->nstored = mc; break;
    case 1: h->first = 0, h->nstored = 1; break;
    case 2: h->first = 0, h->nstored = mc / 2 + 1; break;
    case 3: h->first = mc / 4, h->nstored = mc / 2 + 1; break;
    default: h->first = 0, h->nstored = mc / 4 + 1; break;
    }
    return LUX_OK;
}

/* Everything before the C angles. */
static lux_status parse_head(lcur *c, ldt_head *h, lux_diag *d)
{
    lux_status s;
    memset(h, 0, sizeof *h);
    if ((s = skip_lines(c, 1, "the company line", d)) != LUX_OK ||
        (s = line_int(c, &h->ityp, 0, 3, "type indicator Ityp", d)) != LUX_OK ||
        (s = line_int(c, &h->isym, 0, 4, "symmetry indicator Isym", d)) != LUX_OK ||
        (s = line_int(c, &h->mc, 1, IES_MAX_ANGLES, "number of C-planes Mc", d)) != LUX_OK)
        return s;
    int mc_line = c->line;
    if ((s = line_number(c, &h->dc, "C-plane distance Dc", d)) != LUX_OK ||
        (s = line_int(c, &h->ng, 2, IES_MAX_ANGLES, "number of gamma angles Ng", d)) != LUX_OK ||
        (s = line_number(c, &h->dg, "gamma distance Dg", d)) != LUX_OK ||
        (s = skip_lines(c, 5, "the report, name, number, file and date lines", d)) != LUX_OK ||
        (s = line_number(c, &h->len_mm, "luminaire length", d)) != LUX_OK ||
        (s = line_number(c, &h->wid_mm, "luminaire width", d)) != LUX_OK ||
        (s = line_number(c, &h->hgt_mm, "luminaire height", d)) != LUX_OK ||
        (s = skip_lines(c, 6, "the luminous area lines", d)) != LUX_OK ||
        (s = line_number(c, &h->dff, "downward flux fraction DFF", d)) != LUX_OK ||
        (s = line_number(c, &h->lorl, "light output ratio LORL", d)) != LUX_OK ||
        (s = line_number(c, &h->cfli, "intensity conversion factor", d)) != LUX_OK ||
        (s = skip_lines(c, 1, "the tilt line", d)) != LUX_OK ||
        (s = line_int(c, &h->nsets, 1, 20, "number of lamp sets", d)) != LUX_OK)
        return s;
    if (h->dff < 0 || h->dff > 100 || h->lorl < 0 || h->lorl > 100)
        return lux_diag_set(d, LUX_EFORMAT, c->line - 2, NULL, "DFF %g / LORL %g outside "
                            "0..100 %%", h->dff, h->lorl);
    if (!(h->cfli > 0))
        return lux_diag_set(d, LUX_EFORMAT, c->line - 1, NULL, "conversion factor %g is not "
                            "positive", h->cfli);
    if ((s = stored_planes(h, mc_line, d)) != LUX_OK)
        return s;
    for (int k = 0; k < h->nsets; k++) {
        double nl, w, flux;
        if ((s = line_number(c, &nl, "number of lamps", d)) != LUX_OK ||
            (s = skip_lines(c, 1, "the lamp type", d)) != LUX_OK ||
            (s = line_number(c, &flux, "lamp set flux", d)) != LUX_OK)
            return s;
        if (!(flux > 0))
            return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "lamp set %d flux %g is not "
                                "positive", k + 1, flux);
        /* colour temperature and colour rendering are text ("3000K", "1B") */
        if ((s = skip_lines(c, 2, "the colour lines", d)) != LUX_OK ||
            (s = line_number(c, &w, "lamp set watts", d)) != LUX_OK)
            return s;
        if (k == 0)
            h->flux1 = flux, h->watts1 = w;
    }
    return skip_lines(c, 10, "the ten direct ratios", d);
}

lux_status ldt_table_size(const char *text, size_t len, size_t *ncd, lux_diag *d)
{
    lcur c = {text, text + len, 0};
    ldt_head h;
    lux_status s = parse_head(&c, &h, d);
    if (s == LUX_OK)
        *ncd = (size_t)h.nstored * (size_t)h.ng;
    return s;
}

/* n increasing angles in [lo, hi] into a. */
static lux_status read_list(lcur *c, double *a, int n, double lo, double hi, const char *what,
                            lux_diag *d)
{
    for (int i = 0; i < n; i++) {
        lux_status s = next_token(c, &a[i], what, d);
        if (s != LUX_OK)
            return s;
        if (a[i] < lo || a[i] > hi)
            return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "%s %g is outside %g..%g", what,
                                a[i], lo, hi);
        if (i > 0 && !(a[i] > a[i - 1]))
            return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "%s do not increase (%g after "
                                "%g)", what, a[i], a[i - 1]);
    }
    return LUX_OK;
}

/* After the intensities: as LM-63 (ies.c), one stray token is a warning, more numbers an
 * error. */
static lux_status trailing(lcur *c, lux_ies *ies, lux_diag *d)
{
    int tokens = 0, numbers = 0, line = 0;
    double v;
    lux_diag tmp;
    while (1) {
        memset(&tmp, 0, sizeof tmp);
        lux_status s = next_token(c, &v, "", &tmp);
        if (s != LUX_OK && strstr(tmp.msg, "file ends") != NULL)
            break;
        if (tokens++ == 0)
            line = c->line;
        numbers += s == LUX_OK;
    }
    if (tokens == 0)
        return LUX_OK;
    if (numbers >= 2)
        return lux_diag_set(d, LUX_EFORMAT, line, NULL, "%d more numbers after the %d x %d "
                            "intensity table: Mc, Ng or Isym do not match the data", numbers,
                            ies->nh, ies->nv);
    snprintf(ies->warning, sizeof ies->warning, "ignored %d token%s after the intensity table",
             tokens, tokens == 1 ? "" : "s");
    ies->warning_line = line;
    return LUX_OK;
}

lux_status ldt_parse(const char *text, size_t len, lux_ies *ies, lux_diag *d)
{
    if (text == NULL || ies == NULL)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "no text or no table");
    lcur c = {text, text + len, 0};
    ldt_head h;
    lux_status s = parse_head(&c, &h, d);
    if (s != LUX_OK)
        return s;
    size_t ncd = (size_t)h.nstored * (size_t)h.ng;
    if (ies->cd == NULL || ncd > ies->cd_cap)
        return lux_diag_set(d, LUX_ERANGE, c.line, NULL, "table of %d x %d values does not fit "
                            "in %zu", h.ng, h.nstored, ies->cd_cap);
    double call[IES_MAX_ANGLES];
    int cline = c.line + 1;
    if ((s = read_list(&c, call, h.mc, 0.0, 360.0, "C angles", d)) != LUX_OK ||
        (s = read_list(&c, ies->v, h.ng, 0.0, 180.0, "gamma angles", d)) != LUX_OK)
        return s;
    for (int j = 0; j < h.nstored; j++)
        ies->h[j] = call[h.first + j];
    static const double want_first[5] = {0, 0, 0, 90, 0}, want_last[5] = {-1, 0, 180, 270, 90};
    double last = ies->h[h.nstored - 1];
    if (ies->h[0] != want_first[h.isym] || (h.isym > 0 && last != want_last[h.isym]) ||
        (h.isym == 0 && h.mc > 1 && last <= 180.0))
        return lux_diag_set(d, LUX_EFORMAT, cline, NULL, "C angles: Isym %d stores planes "
                            "%g..%g, which is not the range it means", h.isym, ies->h[0], last);
    double scale = h.flux1 / 1000.0 * h.cfli;
    if ((s = ies_read_candela(ies, ncd, scale, "intensity", ldt_next, &c, d)) != LUX_OK)
        return s;
    ies->warning[0] = '\0';
    ies->warning_line = 0;
    ies->nv = h.ng;
    ies->nh = h.nstored;
    if ((s = trailing(&c, ies, d)) != LUX_OK)
        return s;
    ies->lumens_lamp = h.flux1;
    ies->watts = h.watts1 > 0 ? h.watts1 : 0;
    ies->length = h.len_mm / 1000.0;
    ies->width = (h.wid_mm > 0 ? h.wid_mm : h.len_mm) / 1000.0;
    ies->height = h.hgt_mm / 1000.0;
    ies->format = IES_FORMAT_LDT;
    ies->ptype = IES_TYPE_C;
    ies->tilt_n = 0;
    ies->lor = h.lorl / 100.0;
    ies->dff = h.dff / 100.0;
    ies->stated_lm = h.flux1 * ies->lor;
    ies->nlampsets = h.nsets;
    return LUX_OK;
}

int ldt_sniff(const char *text, size_t len)
{
    lcur c = {text, text + len, 0};
    const char *s;
    size_t n;
    for (int i = 0; i < 400 && next_line(&c, &s, &n); i++)
        if (n >= 4 && memcmp(s, "TILT", 4) == 0)
            return 0;
    c.p = text;
    c.line = 0;
    double ityp, isym;
    return next_line(&c, &s, &n) && next_line(&c, &s, &n) && to_number(s, n, &ityp) &&
           next_line(&c, &s, &n) && to_number(s, n, &isym) && ityp >= 0 && ityp <= 3 &&
           isym >= 0 && isym <= 4 && ityp == floor(ityp) && isym == floor(isym);
}
