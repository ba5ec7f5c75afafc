/* IES LM-63 photometry: evaluation of a parsed type C table (symmetry expansion, bilinear
 * interpolation, peak, zonal-constant flux) and the parser. Invariants of a parsed table:
 * 2 <= nv, 1 <= nh, angles strictly increasing, gamma in [0, 180], and the C range is one
 * of: one plane at 0, 0-90, 0-180, 90-270, 0-360, or 0-x with 180 < x < 360 (wrapping
 * linearly back to plane 0 at 360); cd[] holds nv*nh finite values >= 0, scaled. */
#include "ies.h"
#include "ldt.h"
#include "photo.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Index i with a[i] <= x <= a[i+1] (n >= 2, a increasing, a[0] <= x <= a[n-1]). */
static int bracket(const double *a, int n, double x)
{
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (a[mid] <= x)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* Intensity along the tabulated gamma at plane ih. */
static double along_gamma(const lux_ies *ies, int ih, double gamma)
{
    const double *row = ies->cd + (size_t)ih * (size_t)ies->nv;
    int i = bracket(ies->v, ies->nv, gamma);
    double t = (gamma - ies->v[i]) / (ies->v[i + 1] - ies->v[i]);
    return row[i] + t * (row[i + 1] - row[i]);
}

/* Map any C angle into the tabulated range by the table's symmetry; returns it in
 * [h[0], h[nh-1]] or, for a 0-x table, possibly in (x, 360) (the wrapping segment). */
static double fold_c(const lux_ies *ies, double c)
{
    c = fmod(c, 360.0);
    if (c < 0.0)
        c += 360.0;
    double first = ies->h[0], last = ies->h[ies->nh - 1];
    if (ies->nh == 1)
        return first;
    if (first == 90.0) { /* 90-270: mirror about the 90-270 plane, C -> 180 - C */
        if (c < 90.0)
            c = 180.0 - c;
        else if (c > 270.0)
            c = 540.0 - c;
        return c;
    }
    if (last == 90.0) { /* quadrant */
        if (c > 270.0)
            c = 360.0 - c;
        else if (c > 180.0)
            c = c - 180.0;
        else if (c > 90.0)
            c = 180.0 - c;
        return c;
    }
    if (last == 180.0) /* bilateral about the 0-180 plane */
        return c > 180.0 ? 360.0 - c : c;
    return c; /* 0-360, or 0-x with wrap */
}

/* Types B and A: bilinear in (v, h), 0 outside the table; h mirrored when it starts at 0. */
static double candela_ab(const lux_ies *ies, double gamma_deg, double c_deg)
{
    double g = gamma_deg * LUX_PI / 180.0, c = c_deg * LUX_PI / 180.0;
    double x = sin(g) * cos(c), y = sin(g) * sin(c), z = cos(g); /* C0, C90, beam axis */
    double v, h;
    if (ies->ptype == IES_TYPE_B) { /* pole along C0 */
        v = atan2(y, z) * 180.0 / LUX_PI;
        h = asin(x < -1 ? -1 : x > 1 ? 1 : x) * 180.0 / LUX_PI;
    } else { /* type A: pole along C90 */
        v = asin(y < -1 ? -1 : y > 1 ? 1 : y) * 180.0 / LUX_PI;
        h = atan2(x, z) * 180.0 / LUX_PI;
    }
    int nv = ies->nv, nh = ies->nh;
    if (ies->h[0] == 0.0 && h < 0.0)
        h = -h;
    if (!(v >= ies->v[0] && v <= ies->v[nv - 1]))
        return 0.0;
    int i = bracket(ies->v, nv, v);
    double t = (v - ies->v[i]) / (ies->v[i + 1] - ies->v[i]);
    if (nh == 1)
        return along_gamma(ies, 0, v);
    if (!(h >= ies->h[0] && h <= ies->h[nh - 1]))
        return 0.0;
    int j = bracket(ies->h, nh, h);
    double u = (h - ies->h[j]) / (ies->h[j + 1] - ies->h[j]);
    const double *a = ies->cd + (size_t)j * (size_t)nv, *b = a + nv;
    double ra = a[i] + t * (a[i + 1] - a[i]), rb = b[i] + t * (b[i + 1] - b[i]);
    return ra + u * (rb - ra);
}

double ies_candela(const lux_ies *ies, double gamma_deg, double c_deg)
{
    if (ies == NULL || ies->nv < 2 || ies->nh < 1 || ies->cd == NULL)
        return 0.0;
    if (ies->ptype == IES_TYPE_B || ies->ptype == IES_TYPE_A)
        return isfinite(gamma_deg) && isfinite(c_deg) ? candela_ab(ies, gamma_deg, c_deg) : 0.0;
    if (!(gamma_deg >= ies->v[0] && gamma_deg <= ies->v[ies->nv - 1]) || !isfinite(c_deg))
        return 0.0;
    if (ies->nh == 1)
        return along_gamma(ies, 0, gamma_deg);
    double c = fold_c(ies, c_deg);
    int nh = ies->nh;
    double last = ies->h[nh - 1];
    if (c > last) { /* 0-x table: between plane x and plane 0 (= 360) */
        double t = (c - last) / (360.0 - last);
        double a = along_gamma(ies, nh - 1, gamma_deg), b = along_gamma(ies, 0, gamma_deg);
        return a + t * (b - a);
    }
    if (c < ies->h[0])
        c = ies->h[0];
    int j = bracket(ies->h, nh, c);
    double t = (c - ies->h[j]) / (ies->h[j + 1] - ies->h[j]);
    double a = along_gamma(ies, j, gamma_deg), b = along_gamma(ies, j + 1, gamma_deg);
    return a + t * (b - a);
}

double ies_peak(const lux_ies *ies)
{
    double peak = 0.0;
    size_t n = (size_t)ies->nv * (size_t)ies->nh;
    for (size_t i = 0; i < n; i++)
        if (ies->cd[i] > peak)
            peak = ies->cd[i];
    return peak;
}

/* Integral over the whole circle of C of the intensity at gamma row iv (cd rad), by the
 * trapezoid rule over the tabulated planes and the symmetry's multiple. */
static double ring(const lux_ies *ies, int iv)
{
    int nv = ies->nv, nh = ies->nh;
    const double *cd = ies->cd;
    if (nh == 1)
        return 2.0 * LUX_PI * cd[iv];
    double s = 0.0;
    for (int j = 0; j + 1 < nh; j++)
        s += 0.5 * (cd[(size_t)j * (size_t)nv + (size_t)iv] +
                    cd[(size_t)(j + 1) * (size_t)nv + (size_t)iv]) *
             (ies->h[j + 1] - ies->h[j]);
    double first = ies->h[0], last = ies->h[nh - 1];
    if (first == 90.0 || last == 180.0)
        s *= 2.0;
    else if (last == 90.0)
        s *= 4.0;
    else if (last < 360.0) /* 0-x: the wrapping segment back to plane 0 */
        s += 0.5 * (cd[(size_t)(nh - 1) * (size_t)nv + (size_t)iv] + cd[iv]) * (360.0 - last);
    return s * LUX_PI / 180.0;
}

/* Types B and A: zones in the angle e from the polar plane (B: h, A: v), each ring the
 * trapezoid over the other angle p; dOmega = cos e de dp, so the zone weight is
 * sin e1 - sin e0. A table whose h starts at 0 is mirrored: twice the flux. */
static double flux_ab(const lux_ies *ies)
{
    int nv = ies->nv, nh = ies->nh, b = ies->ptype == IES_TYPE_B;
    int ne = b ? nh : nv, np = b ? nv : nh;
    const double *e = b ? ies->h : ies->v, *pa = b ? ies->v : ies->h;
    double flux = 0.0, prev = 0.0;
    for (int i = 0; i < ne; i++) {
        double r = 0.0;
        for (int k = 0; k + 1 < np; k++) {
            size_t i0 = b ? (size_t)i * (size_t)nv + (size_t)k : (size_t)k * (size_t)nv + (size_t)i;
            size_t i1 = b ? i0 + 1 : i0 + (size_t)nv;
            r += 0.5 * (ies->cd[i0] + ies->cd[i1]) * (pa[k + 1] - pa[k]) * LUX_PI / 180.0;
        }
        if (i > 0)
            flux += (sin(e[i] * LUX_PI / 180.0) - sin(e[i - 1] * LUX_PI / 180.0)) * 0.5 * (prev + r);
        prev = r;
    }
    return ies->h[0] == 0.0 && nh > 1 ? 2.0 * flux : flux;
}

double ies_flux(const lux_ies *ies)
{
    if (ies->ptype == IES_TYPE_B || ies->ptype == IES_TYPE_A)
        return flux_ab(ies);
    double flux = 0.0, prev = ring(ies, 0);
    for (int i = 0; i + 1 < ies->nv; i++) {
        double next = ring(ies, i + 1);
        double zone = cos(ies->v[i] * LUX_PI / 180.0) - cos(ies->v[i + 1] * LUX_PI / 180.0);
        flux += zone * 0.5 * (prev + next);
        prev = next;
    }
    return flux;
}

/* ---- Parsing ---------------------------------------------------------------------- */

#define IES_MAX_FILE (16u << 20) /* bigger than any real photometric file */

typedef struct cursor {
    const char *p, *end;
    int line;      /* 1-based line of p */
    int last_line; /* line of the last token read (for "file ends" errors) */
} cursor;

static int is_space(char c)
{
    /* LM-63 delimiters are blanks, commas and line ends; ^Z ends some DOS files. */
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == ',' || c == '\f' ||
           c == '\v' || c == '\x1a';
}

/* Blanks and line ends; a DOS end-of-file mark ends the text. */
static void skip_space(cursor *c)
{
    while (c->p < c->end && is_space(*c->p)) {
        if (*c->p == '\x1a') {
            c->p = c->end;
            return;
        }
        if (*c->p == '\n')
            c->line++;
        c->p++;
    }
}

/* A decimal number: [+-] digits [. digits] [e [+-] digits], at least one mantissa digit
 * (".292" and "5." are fine). Anything else - nan, inf, hex, stray letters - is not. */
static int valid_number(const char *s, size_t n)
{
    size_t i = 0, digits = 0;
    if (i < n && (s[i] == '+' || s[i] == '-'))
        i++;
    while (i < n && s[i] >= '0' && s[i] <= '9')
        i++, digits++;
    if (i < n && s[i] == '.') {
        i++;
        while (i < n && s[i] >= '0' && s[i] <= '9')
            i++, digits++;
    }
    if (digits == 0)
        return 0;
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < n && (s[i] == '+' || s[i] == '-'))
            i++;
        size_t ed = 0;
        while (i < n && s[i] >= '0' && s[i] <= '9')
            i++, ed++;
        if (ed == 0)
            return 0;
    }
    return i == n;
}

/* The next number, described as `what` in errors. */
static lux_status next_number(cursor *c, double *out, lux_diag *d, const char *what);

/* ies_next_fn over an LM-63 cursor. */
static lux_status lm63_next(void *cur, double *v, const char *what, int *line, lux_diag *d)
{
    cursor *c = cur;
    lux_status s = next_number(c, v, d, what);
    *line = c->line;
    return s;
}

lux_status ies_read_candela(lux_ies *ies, size_t n, double scale, const char *noun,
                            ies_next_fn next, void *cur, lux_diag *d)
{
    char what[64];
    for (size_t i = 0; i < n; i++) {
        snprintf(what, sizeof what, "%s %zu of %zu", noun, i + 1, n);
        double v;
        int line = 0;
        lux_status s = next(cur, &v, what, &line, d);
        if (s != LUX_OK)
            return s;
        if (v < 0)
            return lux_diag_set(d, LUX_EFORMAT, line, NULL, "%s is negative (%g)", what, v);
        ies->cd[i] = v * scale;
    }
    return LUX_OK;
}

static lux_status next_number(cursor *c, double *out, lux_diag *d, const char *what)
{
    skip_space(c);
    if (c->p >= c->end)
        return lux_diag_set(d, LUX_EFORMAT, c->last_line ? c->last_line : c->line, NULL,
                            "file ends before %s", what);
    const char *s = c->p;
    c->last_line = c->line;
    while (c->p < c->end && !is_space(*c->p))
        c->p++;
    size_t n = (size_t)(c->p - s);
    char buf[64];
    if (n >= sizeof buf || !valid_number(s, n))
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "%s: '%.*s' is not a number", what,
                            (int)(n < 24 ? n : 24), s);
    memcpy(buf, s, n);
    buf[n] = '\0';
    double v = strtod(buf, NULL);
    if (!isfinite(v))
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "%s: '%s' is out of range", what,
                            buf);
    *out = v;
    return LUX_OK;
}

static lux_status next_count(cursor *c, int *out, int max, lux_diag *d, const char *what)
{
    double v;
    lux_status s = next_number(c, &v, d, what);
    if (s != LUX_OK)
        return s;
    if (v != floor(v) || v < 1)
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "%s must be a whole number >= 1, "
                            "not %g", what, v);
    if (v > max)
        return lux_diag_set(d, LUX_ERANGE, c->line, NULL, "%s %g is more than %d", what, v, max);
    *out = (int)v;
    return LUX_OK;
}

static int contains(const char *s, size_t n, const char *word)
{
    size_t w = strlen(word);
    for (size_t i = 0; i + w <= n; i++)
        if (memcmp(s + i, word, w) == 0)
            return 1;
    return 0;
}

/* Header: the version line (if any), keyword and free-text lines, up to TILT=. Leaves c
 * after the TILT line; *v2019 when the file says LM-63-2019, *tilt 1 for TILT=INCLUDE. */
static lux_status parse_header(cursor *c, int *v2019, int *tilt, lux_diag *d)
{
    *v2019 = 0;
    *tilt = 0;
    for (int first = 1; c->p < c->end; first = 0) {
        const char *s = c->p, *e = memchr(s, '\n', (size_t)(c->end - s));
        int has_nl = e != NULL;
        const char *next = has_nl ? e + 1 : c->end;
        if (!has_nl)
            e = c->end;
        while (s < e && (*s == ' ' || *s == '\t'))
            s++;
        while (e > s && (e[-1] == '\r' || e[-1] == ' ' || e[-1] == '\t'))
            e--;
        size_t n = (size_t)(e - s);
        if (first && contains(s, n, "LM-63-2019"))
            *v2019 = 1;
        if (n >= 4 && memcmp(s, "TILT", 4) == 0) {
            const char *q = s + 4;
            while (q < e && (*q == ' ' || *q == '\t'))
                q++;
            if (q < e && *q == '=') {
                q++;
                while (q < e && (*q == ' ' || *q == '\t'))
                    q++;
                size_t vn = (size_t)(e - q);
                *tilt = vn == 7 && memcmp(q, "INCLUDE", 7) == 0;
                if (!*tilt && !(vn == 4 && memcmp(q, "NONE", 4) == 0))
                    return lux_diag_set(d, LUX_EFORMAT, c->line, NULL,
                                        "TILT=%.*s: tilt factors in a separate file are not "
                                        "supported (TILT=NONE, or TILT=INCLUDE with the table "
                                        "in the file)", (int)(vn < 64 ? vn : 64), q);
                c->p = next;
                c->line += has_nl;
                return LUX_OK;
            }
        }
        c->p = next;
        c->line += has_nl;
    }
    return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "no TILT= line: not an LM-63 file");
}

static lux_status read_angles(cursor *c, double *a, int n, double lo, double hi,
                              const char *what, lux_diag *d);

/* TILT=INCLUDE: lamp-to-luminaire geometry (1..3), the pair count, the angles and the
 * multiplying factors. Read and checked, not applied. */
static lux_status parse_tilt(cursor *c, int *npairs, lux_diag *d)
{
    double geom, a[IES_MAX_ANGLES];
    lux_status s = next_number(c, &geom, d, "TILT lamp-to-luminaire geometry");
    if (s != LUX_OK)
        return s;
    if (geom != 1.0 && geom != 2.0 && geom != 3.0)
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "TILT lamp-to-luminaire geometry "
                            "%g is not 1, 2 or 3", geom);
    if ((s = next_count(c, npairs, IES_MAX_ANGLES, d, "number of TILT angles")) != LUX_OK)
        return s;
    if ((s = read_angles(c, a, *npairs, 0.0, 180.0, "TILT angles", d)) != LUX_OK)
        return s;
    for (int i = 0; i < *npairs; i++) {
        if ((s = next_number(c, &a[i], d, "TILT multiplying factor")) != LUX_OK)
            return s;
        if (a[i] < 0)
            return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "TILT multiplying factor %g is "
                                "negative", a[i]);
    }
    return LUX_OK;
}

/* n strictly increasing angles in [lo, hi]. */
static lux_status read_angles(cursor *c, double *a, int n, double lo, double hi,
                              const char *what, lux_diag *d)
{
    for (int i = 0; i < n; i++) {
        lux_status s = next_number(c, &a[i], d, what);
        if (s != LUX_OK)
            return s;
        if (a[i] < lo || a[i] > hi)
            return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "%s %g is outside %g..%g",
                                what, a[i], lo, hi);
        if (i > 0 && !(a[i] > a[i - 1]))
            return lux_diag_set(d, LUX_EFORMAT, c->line, NULL,
                                "%s do not increase (%g after %g)", what, a[i], a[i - 1]);
    }
    return LUX_OK;
}

/* The C-plane ranges LM-63 type C knows (see the file comment). */
static int valid_c_range(const double *h, int nh)
{
    double first = h[0], last = h[nh - 1];
    if (nh == 1)
        return first == 0.0;
    if (first == 90.0)
        return last == 270.0;
    return first == 0.0 && (last == 90.0 || last == 180.0 || (last > 180.0 && last <= 360.0));
}

/* Shared by ies_parse and ies_table_size: everything up to the angle lists. */
typedef struct ies_head {
    int nv, nh, v2019, tilt, tilt_n;
    double lamps, lumens, mult, ptype, units, w, l, h, ballast, blf, watts;
} ies_head;

static lux_status parse_head(cursor *c, ies_head *hd, lux_diag *d)
{
    lux_status s = parse_header(c, &hd->v2019, &hd->tilt, d);
    if (s != LUX_OK)
        return s;
    hd->tilt_n = 0;
    if (hd->tilt && (s = parse_tilt(c, &hd->tilt_n, d)) != LUX_OK)
        return s;
    /* Each value is checked as soon as it is read, so the diag names its line. */
    if ((s = next_number(c, &hd->lamps, d, "number of lamps")) != LUX_OK)
        return s;
    if (!(hd->lamps > 0) || hd->lamps != floor(hd->lamps))
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "number of lamps %g is not a whole "
                            "number >= 1", hd->lamps);
    if ((s = next_number(c, &hd->lumens, d, "lumens per lamp")) != LUX_OK)
        return s;
    if (!(hd->lumens > 0) && hd->lumens != -1.0)
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "lumens per lamp %g is neither "
                            "positive nor -1 (absolute)", hd->lumens);
    if ((s = next_number(c, &hd->mult, d, "candela multiplier")) != LUX_OK)
        return s;
    if (!(hd->mult > 0))
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "candela multiplier %g is not "
                            "positive", hd->mult);
    if ((s = next_count(c, &hd->nv, IES_MAX_ANGLES, d, "number of vertical angles")) !=
            LUX_OK ||
        (s = next_count(c, &hd->nh, IES_MAX_ANGLES, d, "number of horizontal angles")) !=
            LUX_OK)
        return s;
    if (hd->nv < 2)
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "only %d vertical angle: a "
                            "distribution needs at least 2", hd->nv);
    if ((s = next_number(c, &hd->ptype, d, "photometric type")) != LUX_OK)
        return s;
    if (hd->ptype != 1.0 && hd->ptype != 2.0 && hd->ptype != 3.0)
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "photometric type %g is not 1, 2 "
                            "or 3", hd->ptype);
    if ((s = next_number(c, &hd->units, d, "units type")) != LUX_OK)
        return s;
    if (hd->units != 1.0 && hd->units != 2.0)
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "units type %g is not 1 (feet) or 2 "
                            "(metres)", hd->units);
    if ((s = next_number(c, &hd->w, d, "luminous width")) != LUX_OK ||
        (s = next_number(c, &hd->l, d, "luminous length")) != LUX_OK ||
        (s = next_number(c, &hd->h, d, "luminous height")) != LUX_OK)
        return s;
    if ((s = next_number(c, &hd->ballast, d, "ballast factor")) != LUX_OK)
        return s;
    if (!(hd->ballast > 0))
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "ballast factor %g is not positive",
                            hd->ballast);
    if ((s = next_number(c, &hd->blf, d, "ballast-lamp factor")) != LUX_OK)
        return s;
    if (!hd->v2019 && !(hd->blf > 0))
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "ballast-lamp factor %g is not "
                            "positive", hd->blf);
    if ((s = next_number(c, &hd->watts, d, "input watts")) != LUX_OK)
        return s;
    if (hd->watts < 0)
        return lux_diag_set(d, LUX_EFORMAT, c->line, NULL, "input watts %g is negative",
                            hd->watts);
    return LUX_OK;
}

/* After the table. ^Z ends the file (DOS); nothing else: fine. Two or more numbers: the
 * header's counts do not match the data (which numbers are the table is then a guess):
 * refused. Otherwise (one stray token, text lines): accepted with a warning. */
static lux_status check_trailing(cursor *c, lux_ies *ies, const ies_head *hd, lux_diag *d)
{
    skip_space(c);
    int line = c->line, numbers = 0, tokens = 0;
    const char *first = c->p;
    size_t first_n = 0;
    while (c->p < c->end) {
        const char *t = c->p;
        while (c->p < c->end && !is_space(*c->p))
            c->p++;
        size_t n = (size_t)(c->p - t);
        if (tokens++ == 0)
            first_n = n;
        numbers += valid_number(t, n);
        skip_space(c);
    }
    if (tokens == 0)
        return LUX_OK;
    if (numbers >= 2)
        return lux_diag_set(d, LUX_EFORMAT, line, NULL,
                            "%d more numbers after the %d x %d candela table: the header's "
                            "counts do not match the data", numbers, hd->nv, hd->nh);
    snprintf(ies->warning, sizeof ies->warning, "ignored %d token%s after the %d x %d candela "
             "table, from '%.*s'", tokens, tokens == 1 ? "" : "s", hd->nv, hd->nh,
             (int)(first_n < 24 ? first_n : 24), first);
    ies->warning_line = line;
    return LUX_OK;
}

lux_status ies_table_size(const char *text, size_t len, size_t *ncd, lux_diag *d)
{
    cursor c = {text, text + len, 1, 0};
    ies_head hd;
    lux_status s = parse_head(&c, &hd, d);
    if (s == LUX_OK)
        *ncd = (size_t)hd.nv * (size_t)hd.nh;
    return s;
}

lux_status ies_parse(const char *text, size_t len, lux_ies *ies, lux_diag *d)
{
    if (text == NULL || ies == NULL)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "no text or no table");
    cursor c = {text, text + len, 1, 0};
    ies_head hd;
    lux_status s = parse_head(&c, &hd, d);
    if (s != LUX_OK)
        return s;
    size_t ncd = (size_t)hd.nv * (size_t)hd.nh;
    if (ies->cd == NULL || ncd > ies->cd_cap)
        return lux_diag_set(d, LUX_ERANGE, c.line, NULL, "table of %d x %d values does not "
                            "fit in %zu", hd.nv, hd.nh, ies->cd_cap);
    const int ptype = (int)hd.ptype;
    const double vlo = ptype == IES_TYPE_C ? 0.0 : -90.0, vhi = ptype == IES_TYPE_C ? 180.0 : 90.0;
    const double hlo = ptype == IES_TYPE_C ? 0.0 : ptype == IES_TYPE_B ? -90.0 : -180.0;
    const double hhi = ptype == IES_TYPE_C ? 360.0 : ptype == IES_TYPE_B ? 90.0 : 180.0;
    if ((s = read_angles(&c, ies->v, hd.nv, vlo, vhi, "vertical angles", d)) != LUX_OK)
        return s;
    skip_space(&c);
    int hline = c.line;
    if ((s = read_angles(&c, ies->h, hd.nh, hlo, hhi, "horizontal angles", d)) != LUX_OK)
        return s;
    if (ptype == IES_TYPE_C && !valid_c_range(ies->h, hd.nh))
        return lux_diag_set(d, LUX_EFORMAT, hline, NULL,
                            "horizontal angles %g..%g: type C needs one plane at 0, or 0-90, "
                            "0-180, 90-270, 0-360 (or 0 to more than 180)",
                            ies->h[0], ies->h[hd.nh - 1]);
    if (ptype == IES_TYPE_B && hd.nh > 1 && ies->h[0] != 0.0 && ies->h[0] != hlo)
        return lux_diag_set(d, LUX_EFORMAT, hline, NULL, "horizontal angles start at %g: type "
                            "B needs %g (full) or 0 (mirrored)", ies->h[0], hlo);
    double scale = hd.mult * hd.ballast * (hd.v2019 ? 1.0 : hd.blf);
    if ((s = ies_read_candela(ies, ncd, scale, "candela value", lm63_next, &c, d)) != LUX_OK)
        return s;
    ies->warning[0] = '\0';
    ies->warning_line = 0;
    if ((s = check_trailing(&c, ies, &hd, d)) != LUX_OK)
        return s;
    double unit = hd.units == 1.0 ? 0.3048 : 1.0;
    ies->nv = hd.nv;
    ies->nh = hd.nh;
    ies->lumens_lamp = hd.lumens < 0 ? -1.0 : hd.lamps * hd.lumens;
    ies->watts = hd.watts;
    ies->width = hd.w * unit;
    ies->length = hd.l * unit;
    ies->height = hd.h * unit;
    ies->format = IES_FORMAT_LM63;
    ies->ptype = ptype;
    ies->tilt_n = hd.tilt_n;
    ies->stated_lm = ies->lumens_lamp;
    ies->lor = ies->dff = -1.0;
    ies->nlampsets = 1;
    return LUX_OK;
}

lux_status ies_load(const char *path, lux_ies *ies, lux_diag *d)
{
    ies->cd = NULL;
    ies->cd_cap = 0;
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return lux_diag_set(d, errno == ENOENT ? LUX_ENOENT : LUX_EIO, 0, NULL,
                            "cannot open: %s", strerror(errno));
    long size = -1;
    if (fseek(f, 0, SEEK_END) == 0)
        size = ftell(f);
    if (size < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return lux_diag_set(d, LUX_EIO, 0, NULL, "cannot read (not a regular file?)");
    }
    if ((unsigned long)size > IES_MAX_FILE) {
        fclose(f);
        return lux_diag_set(d, LUX_EFORMAT, 0, NULL, "larger than %u bytes: not a "
                            "photometric file", IES_MAX_FILE);
    }
    char *text = malloc((size_t)size + 1);
    if (text == NULL) {
        fclose(f);
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory");
    }
    size_t len = fread(text, 1, (size_t)size, f);
    int err = ferror(f) || len != (size_t)size;
    fclose(f);
    lux_status s = LUX_OK;
    size_t ncd = 0;
    int ldt = !err && ldt_sniff(text, len);
    if (err)
        s = lux_diag_set(d, LUX_EIO, 0, NULL, "read error");
    else
        s = ldt ? ldt_table_size(text, len, &ncd, d) : ies_table_size(text, len, &ncd, d);
    if (s == LUX_OK) {
        ies->cd = malloc((ncd ? ncd : 1) * sizeof *ies->cd);
        ies->cd_cap = ies->cd ? ncd : 0;
        s = ies->cd == NULL ? lux_diag_set(d, LUX_ENOMEM, 0, NULL, "out of memory")
            : ldt           ? ldt_parse(text, len, ies, d)
                            : ies_parse(text, len, ies, d);
    } else if (!ldt && strstr(d->msg, "no TILT= line") != NULL) {
        s = lux_diag_set(d, LUX_EFORMAT, d->line, NULL, "neither LM-63 (no TILT= line) nor "
                         "EULUMDAT (lines 2 and 3 are not Ityp 0-3 and Isym 0-4)");
    }
    free(text);
    if (s != LUX_OK)
        ies_free(ies);
    return s;
}

const char *ies_format_name(int format)
{
    return format == IES_FORMAT_LDT ? "EULUMDAT" : format == IES_FORMAT_LM63 ? "LM-63" : "none";
}

void ies_free(lux_ies *ies)
{
    free(ies->cd);
    ies->cd = NULL;
    ies->cd_cap = 0;
}
