/* [candidates NAME] keys and whole-section checks: see candidates.h. The photometry keys
 * are not parsed here: venue_ini.c gives them to the same code that parses [luminaire],
 * so a candidate fixture means exactly what a hung one does. */
#include "candidates.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "parse.h"

void venue_cfg_set_candidates(venue_cfg *cfg, vcfg_candidates *sets, int cap)
{
    cfg->cands = sets;
    cfg->cands_cap = cap;
    cfg->ncands = 0;
}

static int bad(char *why, size_t cap, const char *key, const char *what)
{
    snprintf(why, cap, "%s: %s", key, what);
    return -1;
}

/* "x,y,z; x,y,z; ..." into c->pts: one line of any length, or continued on indented
 * lines (joined by '\n', which separates points as ';' does). */
static int parse_points(vcfg_candidates *c, const char *val, char *why, size_t cap)
{
    c->npoints = 0;
    for (const char *s = val;;) {
        size_t n = strcspn(s, ";\n");
        char one[96];
        if (n >= sizeof one)
            return bad(why, cap, "points", "expected points x, y, z separated by ';'");
        memcpy(one, s, n);
        one[n] = '\0';
        if (c->npoints >= CAND_MAX_POINTS)
            return bad(why, cap, "points", "more than " LUX_CAND_POINTS_MAX_TEXT " points");
        if (parse_vec(one, 3, c->pts[c->npoints]) != LUX_OK)
            return bad(why, cap, "points", "expected points x, y, z separated by ';'");
        c->npoints++;
        if (s[n] == '\0')
            break;
        s += n + 1;
    }
    return 1;
}

/* "x,y,z  x,y,z" (blank- or ';'-separated) into pts[0], pts[1]. */
static int parse_line(vcfg_candidates *c, const char *val, char *why, size_t cap)
{
    char buf[LUX_TEXT_MAX];
    if (parse_name(val, buf, sizeof buf) != LUX_OK)
        return bad(why, cap, "line", "too long");
    /* the first point ends after the number that follows its second comma */
    char *q = buf, *end = NULL;
    for (int commas = 0; *q && commas < 2; q++)
        commas += *q == ',';
    strtod(q, &end);
    if (end == q || *end == '\0')
        return bad(why, cap, "line", "expected two points x,y,z  x,y,z");
    char *second = end;
    while (*second == ' ' || *second == '\t' || *second == ';')
        second++;
    *end = '\0';
    if (parse_vec(buf, 3, c->pts[0]) != LUX_OK || parse_vec(second, 3, c->pts[1]) != LUX_OK)
        return bad(why, cap, "line", "expected two points x,y,z  x,y,z");
    double len2 = 0;
    for (int k = 0; k < 3; k++)
        len2 += (c->pts[1][k] - c->pts[0][k]) * (c->pts[1][k] - c->pts[0][k]);
    if (!(len2 > 1e-12))
        return bad(why, cap, "line", "the two ends are the same point");
    c->npoints = 2;
    return 1;
}

static int set_place(vcfg_candidates *c, int place, char *why, size_t cap)
{
    if (c->place != CAND_NONE && c->place != place)
        return bad(why, cap, "surface/points/line", "give only one of them");
    c->place = place;
    return 1;
}

int cand_key(vcfg_candidates *c, const char *key, const char *val, char *why, size_t cap)
{
    if (strcmp(key, "surface") == 0) {
        if (set_place(c, CAND_SURFACE, why, cap) < 0)
            return -1;
        if (parse_list(val, c->surfaces, sizeof c->surfaces) != LUX_OK || !c->surfaces[0])
            return bad(why, cap, key, "expected material or group names");
        return 1;
    }
    if (strcmp(key, "points") == 0)
        return set_place(c, CAND_POINTS, why, cap) < 0 ? -1 : parse_points(c, val, why, cap);
    if (strcmp(key, "line") == 0)
        return set_place(c, CAND_LINE, why, cap) < 0 ? -1 : parse_line(c, val, why, cap);
    if (strcmp(key, "spacing") == 0) {
        if (parse_double(val, &c->spacing) != LUX_OK)
            return bad(why, cap, key, "expected a number of metres");
        if (!(c->spacing > 0))
            return bad(why, cap, key, "must be positive (metres between candidates)");
        return 1;
    }
    if (strcmp(key, "aim") == 0) {
        if (strcmp(val, "down") == 0)
            c->aim = CAND_AIM_DOWN;
        else if (strcmp(val, "normal") == 0)
            c->aim = CAND_AIM_NORMAL;
        else if (parse_vec(val, 3, c->aim_pt) == LUX_OK)
            c->aim = CAND_AIM_POINT;
        else
            return bad(why, cap, key, "expected normal, down or a point x, y, z");
        return 1;
    }
    if (strcmp(key, "max") == 0) {
        if (parse_long(val, 1, 1000000, &c->max) != LUX_OK)
            return bad(why, cap, key, "expected a count in 1..1000000");
        return 1;
    }
    if (strcmp(key, "position") == 0)
        return bad(why, cap, key, "candidates take surface, points or line, not position");
    if (strcmp(key, "unit_id") == 0 || strcmp(key, "register") == 0 ||
        strcmp(key, "curve") == 0 || strcmp(key, "scale") == 0 ||
        strcmp(key, "universe") == 0 || strcmp(key, "address") == 0 ||
        strcmp(key, "address_fine") == 0)
        return bad(why, cap, key, "candidates have no patch (patch the fixtures you hang)");
    return 0;
}

lux_status cand_finish(vcfg_candidates *c, lux_diag *d)
{
    if (c->place == CAND_NONE)
        return lux_diag_set(d, LUX_EINVAL, c->line, NULL,
                            "candidates %s: give surface, points or line", c->name);
    if ((c->place == CAND_SURFACE || c->place == CAND_LINE) && !(c->spacing > 0))
        return lux_diag_set(d, LUX_EINVAL, c->line, NULL,
                            "candidates %s: spacing = is required (metres, > 0)", c->name);
    if (c->aim == CAND_AIM_POINT)
        for (int i = 0; i < c->npoints && c->place == CAND_POINTS; i++) {
            double n2 = 0;
            for (int k = 0; k < 3; k++)
                n2 += (c->aim_pt[k] - c->pts[i][k]) * (c->aim_pt[k] - c->pts[i][k]);
            if (!(n2 > 1e-12))
                return lux_diag_set(d, LUX_EINVAL, c->line, NULL,
                                    "candidates %s: aim point equals point %d", c->name,
                                    i + 1);
        }
    if (c->max > 0 && c->place == CAND_POINTS && c->npoints > c->max)
        return lux_diag_set(d, LUX_EINVAL, c->line, NULL,
                            "candidates %s: %d points, more than max = %ld", c->name,
                            c->npoints, c->max);
    return LUX_OK;
}
