/* venue.ini parser: see venue_ini.h. inih calls one handler per key; our reader counts the
 * lines it hands to inih, so every key error names its own line. Checks that need a whole
 * section (required keys, aim points, defaults that depend on `up`) run after the file. */
#include "venue_ini.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ini_long.h"
#include "candidates.h"
#include "grid_ini.h"
#include "parse.h"
#include "../core/dimmer.h"
#include "../core/photo.h"

enum { SEC_NONE, SEC_VENUE, SEC_BAKE, SEC_MATERIAL, SEC_LUMINAIRE, SEC_OUTPUT, SEC_VIEW,
       SEC_CANDIDATES, SEC_GRID };

/* Bits of the luminaire keys given, for "required" and "does not apply" checks. */
enum {
    K_TYPE = 1u << 0, K_POS = 1u << 1, K_AIM = 1u << 2, K_INT = 1u << 3, K_FLUX = 1u << 4,
    K_BEAM = 1u << 5, K_FIELD = 1u << 6, K_SIZE = 1u << 7, K_LUMI = 1u << 8,
    K_ACROSS = 1u << 9, K_IES = 1u << 10, K_COLOR = 1u << 11, K_UNIT = 1u << 12,
    K_REG = 1u << 13, K_CURVE = 1u << 14, K_SCALE = 1u << 15, K_WATTS = 1u << 16,
    K_UNIV = 1u << 17, K_ADDR = 1u << 18, K_FINE = 1u << 19, K_PHOT = 1u << 20
};

#define MAX_KEYS 32

typedef struct parser {
    venue_cfg *cfg;
    lux_diag *d;
    lux_status st;                /* first error */
    int line;                     /* line being parsed (1-based) */
    int at_line_start;
    int too_long;
    /* the current section */
    char section[256];
    int kind, index, header_line;
    char keys[MAX_KEYS][32];      /* keys seen in the current section (duplicate check) */
    int nkeys;
    int seen_venue, seen_bake, seen_output;
    int last_header;              /* line of the last [section] header read */
    int header_pending;           /* a header was read since the last key */
    int view_line[VCFG_LINES_MAX]; /* header line of each [view] (0 past the cap) */
    int finishing_set;            /* finish_luminaire runs on a [candidates] prototype */
    int cand_hdr[VCFG_LINES_MAX], ncand_hdr; /* header lines of [candidates] (empty ones
                                                get no keys) */
    int grid_hdr[VCFG_LINES_MAX], ngrid_hdr; /* header lines of [grid] (likewise) */
    /* reader state */
    FILE *f;
    const char *text;
    ini_long il;                  /* logical lines of any length (continuations joined) */
} parser;

static int fail(parser *p, lux_status s, const char *fmt, const char *a, const char *b)
{
    if (p->st == LUX_OK) {
        char msg[256];
        snprintf(msg, sizeof msg, fmt, a ? a : "", b ? b : "");
        p->st = lux_diag_set(p->d, s, p->line, NULL, "%s", msg);
    }
    return 0;
}

/* A header names a known kind of section; caught here so an empty unknown section (one
 * without keys, which inih never reports) is an error too. */
static void check_header(parser *p, const char *h)
{
    static const char *kinds[] = {"venue", "bake", "output", "material", "luminaire", "view",
                                  "candidates", "grid"};
    while (*h == ' ' || *h == '\t')
        h++;
    size_t n = strcspn(h, " \t]");
    for (size_t i = 0; i < sizeof kinds / sizeof kinds[0]; i++)
        if (strlen(kinds[i]) == n && strncmp(h, kinds[i], n) == 0) {
            if (i == 6 && p->ncand_hdr < VCFG_LINES_MAX)
                p->cand_hdr[p->ncand_hdr++] = p->line;
            if (i == 7 && p->ngrid_hdr < VCFG_LINES_MAX)
                p->grid_hdr[p->ngrid_hdr++] = p->line;
            return;
        }
    char name[64];
    size_t k = strcspn(h, "]\r\n");
    snprintf(name, sizeof name, "%.*s", (int)(k < 60 ? k : 60), h);
    fail(p, LUX_EINVAL, "unknown section [%s]", name, NULL);
}

/* Line readers: inih asks for at most num bytes; a chunk that does not end the line means
 * the line is longer than inih can hold, which we refuse rather than split. */
static char *note_chunk(parser *p, char *s)
{
    if (s == NULL)
        return NULL;
    if (p->at_line_start) {
        p->line++;
        const char *q = s;
        while (*q == ' ' || *q == '\t')
            q++;
        if (*q == '[') {
            p->last_header = p->line;
            p->header_pending = 1;
            check_header(p, q + 1);
        }
    }
    size_t n = strlen(s);
    p->at_line_start = n > 0 && s[n - 1] == '\n';
    if (!p->at_line_start && !p->too_long) {
        /* a final line without newline is fine; anything else is too long */
        int c = p->f ? fgetc(p->f) : (unsigned char)*p->text;
        if (p->f && c != EOF)
            ungetc(c, p->f);
        if (c != EOF && c != '\0')
            p->too_long = p->line;
    }
    return s;
}

static char *read_lines(char *str, int num, void *stream)
{
    parser *p = stream;
    char *s = ini_long_gets(&p->il, str, num);
    if (p->il.too_long && !p->too_long)
        p->too_long = p->il.too_long;
    return note_chunk(p, s);
}

static int name_eq(const char *a, const char *b) { return strcmp(a, b) == 0; }

static void luminaire_defaults(vcfg_luminaire *v, const char *name, int line, uint32_t reg)
{
    memset(v, 0, sizeof *v);
    snprintf(v->l.name, sizeof v->l.name, "%s", name);
    v->line = line;
    v->l.color[0] = v->l.color[1] = v->l.color[2] = 1.0f;
    v->l.unit_id = 1;
    v->l.reg = reg;
    v->l.curve = LUX_CURVE_LINEAR;
    v->l.scale = 10000;
    v->l.candidate_set = -1;
}

/* [candidates NAME]: a new set; its photometry goes to proto like a [luminaire]. */
static int begin_candidates(parser *p, const char *name)
{
    venue_cfg *c = p->cfg;
    for (int i = 0; i < c->ncands; i++)
        if (name_eq(c->cands[i].name, name))
            return fail(p, LUX_EINVAL, "candidates %s given twice", name, NULL);
    if (c->ncands >= c->cands_cap)
        return fail(p, c->cands_cap ? LUX_ERANGE : LUX_EINVAL,
                    c->cands_cap ? "too many [candidates] sections"
                                                : "[candidates] sets are not read here", NULL,
                    NULL);
    vcfg_candidates *cs = &c->cands[c->ncands];
    memset(cs, 0, sizeof *cs);
    snprintf(cs->name, sizeof cs->name, "%s", name);
    cs->line = p->header_line;
    luminaire_defaults(&cs->proto, name, p->header_line, 0);
    cs->proto.l.candidate_set = c->ncands;
    p->index = c->ncands++;
    return 1;
}

/* [grid NAME]: a new calculation grid (config/grid_ini.h). */
static int begin_grid(parser *p, const char *name)
{
    venue_cfg *c = p->cfg;
    for (int i = 0; i < c->ngrids; i++)
        if (name_eq(c->grids[i].name, name))
            return fail(p, LUX_EINVAL, "grid %s given twice", name, NULL);
    if (c->ngrids >= c->grids_cap)
        return fail(p, c->grids_cap ? LUX_ERANGE : LUX_EINVAL,
                    c->grids_cap ? "too many [grid] sections" : "[grid] sections are not read here",
                    NULL, NULL);
    vcfg_grid *g = &c->grids[c->ngrids];
    memset(g, 0, sizeof *g);
    snprintf(g->name, sizeof g->name, "%s", name);
    g->line = p->header_line;
    g->kind = -1;
    g->h1 = NAN;
    p->index = c->ngrids++;
    return 1;
}

/* Start a new section: classify it and check for duplicates. */
static int begin_section(parser *p, const char *section)
{
    venue_cfg *c = p->cfg;
    snprintf(p->section, sizeof p->section, "%s", section);
    p->nkeys = 0;
    p->header_line = p->last_header;
    p->index = -1;
    const char *sp = strchr(section, ' ');
    char word[32] = "";
    const char *arg = NULL;
    if (sp != NULL && (size_t)(sp - section) < sizeof word) {
        memcpy(word, section, (size_t)(sp - section));
        word[sp - section] = '\0';
        arg = sp + 1;
        while (*arg == ' ')
            arg++;
    } else {
        snprintf(word, sizeof word, "%s", section);
    }
    int *seen = NULL;
    if (arg == NULL && name_eq(word, "venue")) {
        p->kind = SEC_VENUE; seen = &p->seen_venue;
    } else if (arg == NULL && name_eq(word, "bake")) {
        p->kind = SEC_BAKE; seen = &p->seen_bake;
    } else if (arg == NULL && name_eq(word, "output")) {
        p->kind = SEC_OUTPUT; seen = &p->seen_output;
    } else if (arg != NULL && *arg && name_eq(word, "material")) {
        p->kind = SEC_MATERIAL;
    } else if (arg != NULL && *arg && name_eq(word, "luminaire")) {
        p->kind = SEC_LUMINAIRE;
    } else if (arg != NULL && *arg && name_eq(word, "view")) {
        p->kind = SEC_VIEW;
    } else if (arg != NULL && *arg && name_eq(word, "candidates")) {
        p->kind = SEC_CANDIDATES;
    } else if (arg != NULL && *arg && name_eq(word, "grid")) {
        p->kind = SEC_GRID;
    } else {
        return fail(p, LUX_EINVAL, "unknown section [%s]", section, NULL);
    }
    if (seen != NULL) {
        if (*seen)
            return fail(p, LUX_EINVAL, "section [%s] given twice", section, NULL);
        *seen = 1;
        return 1;
    }
    char name[LUX_NAME_MAX] = {0}; /* zeros past the NUL: the bytes reach the .lpv */
    if (parse_name(arg, name, sizeof name) != LUX_OK || name[0] == '\0')
        return fail(p, LUX_EINVAL, "[%s]: name empty or longer than 63 bytes", section, NULL);
    if (p->kind == SEC_MATERIAL) {
        for (int i = 0; i < c->nmats; i++)
            if (name_eq(c->mats[i].name, name))
                return fail(p, LUX_EINVAL, "material %s given twice", name, NULL);
        if (c->nmats >= c->mats_cap)
            return fail(p, LUX_ERANGE, "too many [material] sections", NULL, NULL);
        vcfg_material *m = &c->mats[c->nmats];
        memset(m, 0, sizeof *m);
        memcpy(m->name, name, sizeof name);
        m->rho[0] = -1.0f; /* required */
        m->line = p->header_line;
        p->index = c->nmats++;
    } else if (p->kind == SEC_CANDIDATES) {
        return begin_candidates(p, name);
    } else if (p->kind == SEC_GRID) {
        return begin_grid(p, name);
    } else if (p->kind == SEC_LUMINAIRE) {
        for (int i = 0; i < c->nlums; i++)
            if (name_eq(c->lums[i].l.name, name))
                return fail(p, LUX_EINVAL, "luminaire %s given twice", name, NULL);
        if (c->nlums >= c->lums_cap)
            return fail(p, LUX_ERANGE, "too many [luminaire] sections", NULL, NULL);
        luminaire_defaults(&c->lums[c->nlums], name, p->header_line, (uint32_t)c->nlums);
        p->index = c->nlums++;
    } else {
        for (int i = 0; i < c->nviews; i++)
            if (name_eq(c->views[i].name, name))
                return fail(p, LUX_EINVAL, "view %s given twice", name, NULL);
        if (c->nviews >= c->views_cap)
            return fail(p, LUX_ERANGE, "too many [view] sections", NULL, NULL);
        lux_view *v = &c->views[c->nviews];
        memset(v, 0, sizeof *v);
        memcpy(v->name, name, sizeof name);
        v->fov_deg = -1.0f; /* eye, target required; fov defaults below */
        if (c->nviews < VCFG_LINES_MAX)
            p->view_line[c->nviews] = p->header_line;
        v->eye[0] = NAN;
        v->target[0] = NAN;
        p->index = c->nviews++;
    }
    return 1;
}

static int bad_value(parser *p, const char *key, const char *what)
{
    return fail(p, LUX_EINVAL, "%s: %s", key, what);
}

static int vec3(parser *p, const char *key, const char *val, float out[3])
{
    double v[3];
    if (parse_vec(val, 3, v) != LUX_OK)
        return bad_value(p, key, "expected three numbers x, y, z");
    for (int i = 0; i < 3; i++)
        out[i] = (float)v[i];
    return 1;
}

static int nonneg(parser *p, const char *key, const char *val, double *out, int positive)
{
    if (parse_double(val, out) != LUX_OK)
        return bad_value(p, key, "expected a number");
    if (*out < 0 || (positive && *out == 0))
        return bad_value(p, key, positive ? "must be positive" : "must not be negative");
    return 1;
}

static int rgb(parser *p, const char *key, const char *val, float out[3], double hi)
{
    double v[3];
    if (parse_rgb(val, v) != LUX_OK)
        return bad_value(p, key, "expected one grey value or r, g, b");
    for (int i = 0; i < 3; i++) {
        if (v[i] < 0 || v[i] > hi) {
            char msg[96];
            snprintf(msg, sizeof msg, "%g is outside [0, %g]", v[i], hi);
            return bad_value(p, key, msg);
        }
        out[i] = (float)v[i];
    }
    return 1;
}

static int key_venue(parser *p, const char *key, const char *val)
{
    venue_cfg *c = p->cfg;
    if (name_eq(key, "name")) {
        if (parse_name(val, c->name, sizeof c->name) != LUX_OK)
            return bad_value(p, key, "longer than 63 bytes");
    } else if (name_eq(key, "model")) {
        if (parse_name(val, c->model, sizeof c->model) != LUX_OK || c->model[0] == '\0')
            return bad_value(p, key, "empty or too long");
        c->model_line = p->line;
    } else if (name_eq(key, "unit")) {
        static const struct { const char *n; double m; } units[] = {
            {"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}, {"in", 0.0254}, {"ft", 0.3048}};
        for (size_t i = 0; i < sizeof units / sizeof units[0]; i++)
            if (name_eq(val, units[i].n)) {
                c->unit_m = units[i].m;
                return 1;
            }
        return bad_value(p, key, "expected m, cm, mm, in or ft");
    } else if (name_eq(key, "up")) {
        if (name_eq(val, "x"))
            c->up = 0;
        else if (name_eq(val, "y"))
            c->up = 1;
        else if (name_eq(val, "z"))
            c->up = 2;
        else
            return bad_value(p, key, "expected x, y or z");
    } else if (name_eq(key, "emissive")) {
        if (name_eq(val, "per_object") || name_eq(val, "luminaires"))
            c->emissive = VCFG_EMIT_PER_OBJECT;
        else if (name_eq(val, "per_material"))
            c->emissive = VCFG_EMIT_PER_MATERIAL;
        else if (name_eq(val, "off"))
            c->emissive = VCFG_EMIT_OFF;
        else
            return bad_value(p, key, "expected per_object, per_material or off");
    } else if (name_eq(key, "memory")) {
        if (parse_bytes(val, &c->memory) != LUX_OK || c->memory == 0)
            return bad_value(p, key, "expected a size such as 64M");
    } else {
        return fail(p, LUX_EINVAL, "unknown key '%s' in [venue]", key, NULL);
    }
    return 1;
}

static int key_bake(parser *p, const char *key, const char *val)
{
    venue_cfg *c = p->cfg;
    long n;
    if (name_eq(key, "spacing")) {
        return nonneg(p, key, val, &c->spacing, 1);
    } else if (name_eq(key, "rays")) {
        if (parse_long(val, 1, 1000000, &n) != LUX_OK)
            return bad_value(p, key, "expected a count in 1..1000000");
        c->rays = (int)n;
    } else if (name_eq(key, "bounces")) {
        if (name_eq(val, "auto"))
            c->bounces = -1;
        else if (parse_long(val, 0, LUX_BOUNCES_MAX, &n) == LUX_OK)
            c->bounces = (int)n;
        else
            return bad_value(p, key, "expected auto or a count in 0.." LUX_BOUNCES_MAX_TEXT);
    } else if (name_eq(key, "transfer")) {
        if (name_eq(val, "auto"))
            c->transfer = VCFG_XFER_AUTO;
        else if (name_eq(val, "dense"))
            c->transfer = VCFG_XFER_DENSE;
        else if (name_eq(val, "lowrank"))
            c->transfer = VCFG_XFER_LOWRANK;
        else
            return bad_value(p, key, "expected dense, lowrank or auto");
    } else if (name_eq(key, "rank_error")) {
        if (!nonneg(p, key, val, &c->rank_error, 1))
            return 0;
        if (c->rank_error >= 1)
            return bad_value(p, key, "expected a fraction in (0, 1), such as 0.05");
    } else {
        return fail(p, LUX_EINVAL, "unknown key '%s' in [bake]", key, NULL);
    }
    return 1;
}

static int key_luminaire(parser *p, vcfg_luminaire *v, const char *key, const char *val)
{
    vcfg_luminaire *x = v;
    lux_luminaire *l = &v->l;
    double t;
    long n;
    if (name_eq(key, "type")) {
        static const char *types[] = {"isotropic", "lambertian", "spot", "area", "ies"};
        for (uint32_t i = 0; i < 5; i++)
            if (name_eq(val, types[i])) {
                l->type = i;
                x->given |= K_TYPE;
                return 1;
            }
        return bad_value(p, key, "expected isotropic, lambertian, spot, area or ies");
    } else if (name_eq(key, "position")) {
        x->given |= K_POS;
        return vec3(p, key, val, l->pos);
    } else if (name_eq(key, "aim")) {
        x->given |= K_AIM;
        if (name_eq(val, "down")) {
            x->aim_kind = 2;
            return 1;
        }
        if (parse_vec(val, 3, x->aim_pt) != LUX_OK)
            return bad_value(p, key, "expected a point x, y, z to aim at, or down");
        x->aim_kind = 1;
    } else if (name_eq(key, "intensity")) {
        x->given |= K_INT;
        if (!nonneg(p, key, val, &t, 1))
            return 0;
        l->peak_cd = (float)t;
    } else if (name_eq(key, "flux")) {
        x->given |= K_FLUX;
        if (!nonneg(p, key, val, &t, 1))
            return 0;
        l->flux_lm = (float)t;
    } else if (name_eq(key, "luminance")) {
        x->given |= K_LUMI;
        return nonneg(p, key, val, &v->luminance, 1);
    } else if (name_eq(key, "beam") || name_eq(key, "field")) {
        x->given |= key[0] == 'b' ? K_BEAM : K_FIELD;
        if (!nonneg(p, key, val, &t, 1))
            return 0;
        if (t >= 360)
            return bad_value(p, key, "a full angle must be below 360 degrees");
        *(key[0] == 'b' ? &l->beam_deg : &l->field_deg) = (float)t;
    } else if (name_eq(key, "size")) {
        double s[2];
        x->given |= K_SIZE;
        if (parse_vec(val, 2, s) != LUX_OK || !(s[0] > 0) || !(s[1] > 0))
            return bad_value(p, key, "expected two positive numbers width, height");
        l->size[0] = (float)s[0];
        l->size[1] = (float)s[1];
    } else if (name_eq(key, "across")) {
        x->given |= K_ACROSS;
        return vec3(p, key, val, l->across);
    } else if (name_eq(key, "ies") || name_eq(key, "photometry")) {
        /* photometry = takes LM-63 or EULUMDAT by content; ies = is the same key */
        unsigned bit = key[0] == 'i' ? K_IES : K_PHOT;
        if (x->given & (K_IES | K_PHOT) & ~bit)
            return bad_value(p, key, "give one of ies, photometry");
        x->given |= bit | K_IES;
        if (parse_name(val, v->ies, sizeof v->ies) != LUX_OK || v->ies[0] == '\0')
            return bad_value(p, key, "empty or too long");
    } else if (name_eq(key, "universe")) {
        x->given |= K_UNIV;
        if (parse_long(val, 1, 4294967294L, &n) != LUX_OK)
            return bad_value(p, key, "expected a DMX universe number >= 1");
        l->universe = (uint32_t)n;
    } else if (name_eq(key, "address") || name_eq(key, "address_fine")) {
        x->given |= key[7] == '\0' ? K_ADDR : K_FINE;
        if (parse_long(val, 1, 512, &n) != LUX_OK)
            return bad_value(p, key, "expected a DMX slot in 1..512");
        *(key[7] == '\0' ? &l->address : &l->address_fine) = (uint32_t)n;
    } else if (name_eq(key, "color")) {
        x->given |= K_COLOR;
        return rgb(p, key, val, l->color, 1e6);
    } else if (name_eq(key, "watts")) {
        x->given |= K_WATTS;
        if (!nonneg(p, key, val, &t, 0))
            return 0;
        l->watts = (float)t;
    } else if (name_eq(key, "unit_id")) {
        x->given |= K_UNIT;
        if (parse_long(val, 1, 247, &n) != LUX_OK)
            return bad_value(p, key, "expected a Modbus unit id in 1..247");
        l->unit_id = (uint32_t)n;
    } else if (name_eq(key, "register")) {
        x->given |= K_REG;
        if (parse_long(val, 0, 65535, &n) != LUX_OK)
            return bad_value(p, key, "expected a holding register in 0..65535");
        l->reg = (uint32_t)n;
    } else if (name_eq(key, "curve")) {
        x->given |= K_CURVE;
        if (dimmer_curve_parse(val, &l->curve) != LUX_OK)
            return bad_value(p, key, "expected linear, square, scurve or invsquare");
    } else if (name_eq(key, "scale")) {
        x->given |= K_SCALE;
        if (parse_long(val, 1, 65535, &n) != LUX_OK)
            return bad_value(p, key, "expected a register value in 1..65535");
        l->scale = (uint32_t)n;
    } else {
        return fail(p, LUX_EINVAL, "unknown key '%s' in [%s]", key,
                    p->kind == SEC_CANDIDATES ? "candidates" : "luminaire");
    }
    return 1;
}

/* A [candidates] key: the set's own keys, else a photometry key of its prototype. */
static int key_candidates(parser *p, const char *key, const char *val)
{
    char why[160];
    vcfg_candidates *c = &p->cfg->cands[p->index];
    int r = cand_key(c, key, val, why, sizeof why);
    if (r < 0)
        return fail(p, LUX_EINVAL, "%s%s", why, NULL);
    return r > 0 ? 1 : key_luminaire(p, &c->proto, key, val);
}

static int key_view(parser *p, const char *key, const char *val)
{
    lux_view *v = &p->cfg->views[p->index];
    double t;
    if (name_eq(key, "eye"))
        return vec3(p, key, val, v->eye);
    if (name_eq(key, "target"))
        return vec3(p, key, val, v->target);
    if (name_eq(key, "fov")) {
        if (parse_double(val, &t) != LUX_OK || !(t > 0 && t < 180))
            return bad_value(p, key, "expected a vertical angle in (0, 180) degrees");
        v->fov_deg = (float)t;
    } else if (name_eq(key, "size")) {
        if (parse_size(val, &v->width, &v->height) != LUX_OK)
            return bad_value(p, key, "expected WxH, each in 1..16384");
    } else if (name_eq(key, "exposure")) {
        if (parse_double(val, &t) != LUX_OK || fabs(t) > 64)
            return bad_value(p, key, "expected an exposure value in EV");
        v->exposure_ev = (float)t;
        v->has_exposure = 1;
    } else {
        return fail(p, LUX_EINVAL, "unknown key '%s' in [view]", key, NULL);
    }
    return 1;
}

static int handler(void *user, const char *section, const char *key, const char *val)
{
    parser *p = user;
    if (p->st != LUX_OK)
        return 0;
    if (p->too_long)
        return fail(p, LUX_EFORMAT, INI_LONG_TOO_LONG, NULL, NULL);
    val = ini_long_value(&p->il, val);
    if (section[0] == '\0')
        return fail(p, LUX_EINVAL, "key '%s' before any section", key, NULL);
    if (p->header_pending || p->nkeys == 0 || strcmp(section, p->section) != 0) {
        p->header_pending = 0;
        int line = p->line; /* a section's own errors name its header line */
        p->line = p->last_header;
        int ok = begin_section(p, section);
        p->line = line;
        if (!ok)
            return 0;
    }
    for (int i = 0; i < p->nkeys; i++)
        if (name_eq(p->keys[i], key))
            return fail(p, LUX_EINVAL, "key '%s' given twice in [%s]", key, section);
    if (p->nkeys < MAX_KEYS)
        snprintf(p->keys[p->nkeys++], sizeof p->keys[0], "%s", key);
    switch (p->kind) {
    case SEC_VENUE: return key_venue(p, key, val);
    case SEC_BAKE: return key_bake(p, key, val);
    case SEC_MATERIAL:
        if (name_eq(key, "sides")) {
            vcfg_material *m = &p->cfg->mats[p->index];
            if (name_eq(val, "auto"))
                m->sides = 0;
            else if (name_eq(val, "1") || name_eq(val, "2"))
                m->sides = val[0] - '0';
            else
                return bad_value(p, key, "expected 1, 2 or auto");
            m->sides_given = 1;
            return 1;
        }
        if (!name_eq(key, "reflectance"))
            return fail(p, LUX_EINVAL, "unknown key '%s' in [material]", key, NULL);
        return rgb(p, key, val, p->cfg->mats[p->index].rho, 0.99);
    case SEC_OUTPUT:
        if (!name_eq(key, "to"))
            return fail(p, LUX_EINVAL, "unknown key '%s' in [output]", key, NULL);
        if (parse_name(val, p->cfg->output_to, sizeof p->cfg->output_to) != LUX_OK)
            return bad_value(p, key, "too long");
        return 1;
    case SEC_VIEW: return key_view(p, key, val);
    case SEC_LUMINAIRE: return key_luminaire(p, &p->cfg->lums[p->index], key, val);
    case SEC_CANDIDATES: return key_candidates(p, key, val);
    case SEC_GRID: {
        char why[160];
        if (grid_key(&p->cfg->grids[p->index], key, val, why, sizeof why) < 0)
            return fail(p, LUX_EINVAL, "%s", why, NULL);
        return 1;
    }
    default: return 0;
    }
}

static void normalize3(float v[3])
{
    double n = sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]);
    for (int i = 0; i < 3; i++)
        v[i] = (float)(v[i] / n);
}

static lux_status at_line(parser *p, int line, const char *fmt, const char *name,
                          const char *what)
{
    char msg[256];
    snprintf(msg, sizeof msg, fmt, name, what);
    const char *lead = "luminaire ";
    if (p->finishing_set && strncmp(msg, lead, strlen(lead)) == 0) /* say what it is */
        return lux_diag_set(p->d, LUX_EINVAL, line, NULL, "candidates %s",
                            msg + strlen(lead));
    return lux_diag_set(p->d, LUX_EINVAL, line, NULL, "%s", msg);
}

/* The DMX patch keys: universe and address together, address_fine only with them and on
 * another slot; a luminaire on DMX is not on Modbus (given both: an error naming it). */
static lux_status dmx_patch(parser *p, vcfg_luminaire *x)
{
    lux_luminaire *l = &x->l;
    unsigned g = x->given;
    if (!(g & (K_UNIV | K_ADDR | K_FINE)))
        return LUX_OK;
    if (!(g & K_UNIV) || !(g & K_ADDR))
        return at_line(p, x->line, "luminaire %s: %s", l->name,
                       "a DMX patch needs both universe and address");
    if ((g & K_FINE) && l->address_fine == l->address)
        return at_line(p, x->line, "luminaire %s: %s", l->name,
                       "address_fine must be another slot than address");
    if (g & (K_UNIT | K_REG))
        return at_line(p, x->line, "luminaire %s: %s", l->name,
                       "patched to both a Modbus register and a DMX address: give one");
    if (g & K_SCALE)
        return at_line(p, x->line, "luminaire %s: %s", l->name,
                       "scale is for Modbus registers; DMX slots are 0-255 (0-65535 fine)");
    l->unit_id = 0; /* not on Modbus */
    l->reg = 0;
    return LUX_OK;
}

/* Whole-section checks for one luminaire: required keys per type, keys that do not apply,
 * aim resolved to a unit direction, across made orthogonal, colour normalised. */
static lux_status finish_luminaire(parser *p, vcfg_luminaire *v)
{
    vcfg_luminaire *x = v;
    lux_luminaire *l = &v->l;
    const char *nm = l->name;
    const int ln = v->line;
    if (!(x->given & K_TYPE))
        return at_line(p, ln, "luminaire %s: missing type%s", nm, "");
    if (!(x->given & K_POS))
        return at_line(p, ln, "luminaire %s: missing position%s", nm, "");
    static const unsigned allowed[5] = {
        [LUX_LUM_ISOTROPIC] = K_INT | K_FLUX,
        [LUX_LUM_LAMBERTIAN] = K_AIM | K_INT | K_FLUX,
        [LUX_LUM_SPOT] = K_AIM | K_INT | K_FLUX | K_BEAM | K_FIELD | K_ACROSS,
        [LUX_LUM_AREA] = K_AIM | K_SIZE | K_LUMI | K_ACROSS,
        [LUX_LUM_IES] = K_AIM | K_ACROSS | K_IES};
    static const char *keyname[21] = {"type", "position", "aim", "intensity", "flux", "beam",
                                      "field", "size", "luminance", "across", "ies", "color",
                                      "unit_id", "register", "curve", "scale", "watts",
                                      "universe", "address", "address_fine", "photometry"};
    static const char *types[5] = {"isotropic", "lambertian", "spot", "area", "ies"};
    const unsigned always = K_TYPE | K_POS | K_COLOR | K_UNIT | K_REG | K_CURVE | K_SCALE |
                            K_WATTS | K_UNIV | K_ADDR | K_FINE;
    unsigned extra = x->given & ~(allowed[l->type] | always);
    if (l->type == LUX_LUM_IES)
        extra &= ~(unsigned)K_PHOT;
    else if (extra & K_PHOT)
        extra = (extra & ~(unsigned)K_PHOT) | K_IES;
    for (int b = 0; b < 20; b++)
        if (extra & (1u << b)) {
            char what[96];
            snprintf(what, sizeof what, "%s does not apply to type %s", keyname[b],
                     types[l->type]);
            return at_line(p, ln, "luminaire %s: %s", nm, what);
        }
    unsigned g = x->given;
    lux_status ds = dmx_patch(p, x);
    if (ds != LUX_OK)
        return ds;
    switch (l->type) {
    case LUX_LUM_ISOTROPIC:
    case LUX_LUM_LAMBERTIAN:
    case LUX_LUM_SPOT:
        if (!(g & (K_INT | K_FLUX)) || (g & K_INT && g & K_FLUX))
            return at_line(p, ln, "luminaire %s: give exactly one of intensity, flux%s", nm,
                           "");
        if (l->type == LUX_LUM_SPOT) {
            if (!(g & K_BEAM))
                return at_line(p, ln, "luminaire %s: spot needs beam%s", nm, "");
            if (!(g & K_FIELD))
                l->field_deg = 1.5f * l->beam_deg;
            if (l->field_deg > 359.0f)
                l->field_deg = 359.0f;
            if (!(l->field_deg > l->beam_deg))
                return at_line(p, ln, "luminaire %s: field must be wider than beam%s", nm, "");
        }
        break;
    case LUX_LUM_AREA:
        if (!(g & K_SIZE) || !(g & K_LUMI))
            return at_line(p, ln, "luminaire %s: area needs size and luminance%s", nm, "");
        /* far-field peak and flux of a one-sided Lambertian panel */
        l->peak_cd = (float)(v->luminance * l->size[0] * l->size[1]);
        l->flux_lm = (float)(LUX_PI * v->luminance * l->size[0] * l->size[1]);
        break;
    case LUX_LUM_IES:
        if (!(g & K_IES))
            return at_line(p, ln, "luminaire %s: ies needs an ies file%s", nm, "");
        break;
    default: break;
    }
    /* aim */
    const uint32_t up = p->cfg->up;
    if (x->aim_kind == 1) {
        for (int i = 0; i < 3; i++)
            l->aim[i] = (float)(x->aim_pt[i] - l->pos[i]);
        double n2 = (double)l->aim[0] * l->aim[0] + (double)l->aim[1] * l->aim[1] +
                    (double)l->aim[2] * l->aim[2];
        if (!(n2 > 1e-12))
            return at_line(p, ln, "luminaire %s: aim point equals the position%s", nm, "");
        normalize3(l->aim);
    } else {
        l->aim[0] = l->aim[1] = l->aim[2] = 0.0f;
        l->aim[up] = -1.0f;
    }
    /* across: kept as given (lum_model_init_up makes it orthogonal to the aim) or left
     * zero, which selects DESIGN.md's default from the up axis there */
    if (!(g & K_ACROSS))
        l->across[0] = l->across[1] = l->across[2] = 0.0f;
    /* colour: linear RGB normalised to luminance 1 (Rec. 709 weights) */
    double y = lux_luma_f(l->color);
    if (!(y > 0))
        return at_line(p, ln, "luminaire %s: color has no luminance%s", nm, "");
    if (l->color[0] == l->color[1] && l->color[1] == l->color[2]) {
        l->color[0] = l->color[1] = l->color[2] = 1.0f; /* exactly grey */
    } else {
        for (int i = 0; i < 3; i++)
            l->color[i] = (float)(l->color[i] / y);
    }
    return LUX_OK;
}

static lux_status finish(parser *p)
{
    venue_cfg *c = p->cfg;
    if (!p->seen_venue || c->model[0] == '\0')
        return lux_diag_set(p->d, LUX_EINVAL, p->line > 0 ? 1 : 0, NULL,
                            "[venue] model = is required");
    for (int i = 0; i < c->nmats; i++)
        if (c->mats[i].rho[0] < 0 && !c->mats[i].sides_given)
            return lux_diag_set(p->d, LUX_EINVAL, c->mats[i].line, NULL,
                                "material %s: missing reflectance", c->mats[i].name);
    for (int i = 0; i < c->nlums; i++) {
        lux_status s = finish_luminaire(p, &c->lums[i]);
        if (s != LUX_OK)
            return s;
    }
    for (int h = 0; h < p->ncand_hdr; h++) { /* a header inih never reported */
        int seen = 0;
        for (int i = 0; i < c->ncands; i++)
            seen |= c->cands[i].line == p->cand_hdr[h];
        if (!seen)
            return lux_diag_set(p->d, LUX_EINVAL, p->cand_hdr[h], NULL,
                                "[candidates] section without keys: give surface, points or "
                                "line, spacing and a type");
    }
    for (int i = 0; i < c->ncands; i++) {
        vcfg_candidates *cs = &c->cands[i];
        cs->proto.given |= K_POS; /* positions come at bake time */
        cs->proto.aim_kind = 2;   /* checked as down; the set's aim rule wins later */
        lux_status s = cand_finish(cs, p->d);
        p->finishing_set = 1;
        if (s == LUX_OK)
            s = finish_luminaire(p, &cs->proto);
        p->finishing_set = 0;
        if (s != LUX_OK)
            return s;
    }
    for (int h = 0; h < p->ngrid_hdr; h++) { /* a header inih never reported */
        int seen = 0;
        for (int i = 0; i < c->ngrids; i++)
            seen |= c->grids[i].line == p->grid_hdr[h];
        if (!seen)
            return lux_diag_set(p->d, LUX_EINVAL, p->grid_hdr[h], NULL,
                                "[grid] section without keys: give plane, surface or vertical");
    }
    for (int i = 0; i < c->ngrids; i++) {
        lux_status s = grid_finish(&c->grids[i], p->d);
        if (s != LUX_OK)
            return s;
    }
    for (int i = 0; i < c->nviews; i++) {
        lux_view *v = &c->views[i];
        if (isnan(v->eye[0]) || isnan(v->target[0]))
            return lux_diag_set(p->d, LUX_EINVAL, i < VCFG_LINES_MAX ? p->view_line[i] : 0, NULL,
                                "view %s: needs eye and target", v->name);
        if (v->fov_deg < 0)
            v->fov_deg = 50.0f;
    }
    return LUX_OK;
}

void venue_cfg_init(venue_cfg *cfg, vcfg_material *mats, int mats_cap, vcfg_luminaire *lums,
                    int lums_cap, lux_view *views, int views_cap)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->mats = mats;
    cfg->mats_cap = mats_cap;
    cfg->lums = lums;
    cfg->lums_cap = lums_cap;
    cfg->views = views;
    cfg->views_cap = views_cap;
}

static lux_status run(parser *p, ini_reader reader)
{
    venue_cfg *c = p->cfg;
    c->nmats = c->nlums = c->nviews = c->ncands = c->ngrids = 0;
    c->emissive = 0;
    c->name[0] = c->model[0] = c->output_to[0] = '\0';
    c->unit_m = 1.0;
    c->up = 1;
    c->memory = 64u << 20;
    c->spacing = 0.25;
    c->rays = 1000;
    c->bounces = -1;
    c->transfer = VCFG_XFER_AUTO;
    c->rank_error = 0.05;
    int r = ini_parse_stream(reader, p, handler, p);
    if (p->st != LUX_OK)
        return p->st;
    if (p->too_long)
        return lux_diag_set(p->d, LUX_EFORMAT, p->too_long, NULL, "%s", INI_LONG_TOO_LONG);
    if (r != 0) /* inih's own syntax error: no ']' or no '=' */
        return lux_diag_set(p->d, LUX_EFORMAT, r, NULL,
                            "not a [section] header or a key = value line");
    return finish(p);
}

static lux_status parse_with(venue_cfg *cfg, lux_diag *d, FILE *f, const char *text)
{
    parser p;
    memset(&p, 0, sizeof p);
    p.cfg = cfg;
    p.d = d;
    p.at_line_start = 1;
    p.f = f;
    p.text = text;
    if (f != NULL)
        ini_long_init(&p.il, ini_long_from_file, f);
    else
        ini_long_init(&p.il, ini_long_from_text, &p.text);
    return run(&p, read_lines);
}

lux_status venue_ini_parse(const char *text, venue_cfg *cfg, lux_diag *d)
{
    return parse_with(cfg, d, NULL, text);
}

lux_status venue_ini_load(const char *path, venue_cfg *cfg, lux_diag *d)
{
    FILE *f = fopen(path, "r");
    if (f == NULL)
        return lux_diag_set(d, errno == ENOENT ? LUX_ENOENT : LUX_EIO, 0, NULL, "%s",
                            strerror(errno));
    lux_status s = parse_with(cfg, d, f, NULL);
    if (s == LUX_OK && ferror(f))
        s = lux_diag_set(d, LUX_EIO, 0, NULL, "read error");
    fclose(f);
    return s;
}
