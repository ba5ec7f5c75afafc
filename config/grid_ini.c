/* [grid NAME] keys and whole-section checks: see grid_ini.h. */
#include "grid_ini.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "parse.h"

void venue_cfg_set_grids(venue_cfg *cfg, vcfg_grid *grids, int cap)
{
    cfg->grids = grids;
    cfg->grids_cap = cap;
    cfg->ngrids = 0;
}

static int bad(char *why, size_t cap, const char *key, const char *what)
{
    snprintf(why, cap, "%s: %s", key, what);
    return -1;
}

/* "X0,Y0 X1,Y1" (blank- or ';'-separated) into a, b: the first point ends after the
 * number that follows its comma. */
static int two_points(const char *val, double a[2], double b[2])
{
    char buf[LUX_TEXT_MAX];
    if (parse_name(val, buf, sizeof buf) != LUX_OK)
        return -1;
    char *q = strchr(buf, ','), *end = NULL;
    if (q == NULL)
        return -1;
    strtod(q + 1, &end);
    if (end == q + 1 || *end == '\0')
        return -1;
    char *rest = end;
    while (*rest == ' ' || *rest == '\t' || *rest == ';')
        rest++;
    *end = '\0';
    return parse_vec(buf, 2, a) == LUX_OK && parse_vec(rest, 2, b) == LUX_OK ? 0 : -1;
}

/* "H", "Z0..Z1", each optionally followed by "absolute". */
static int heights(vcfg_grid *g, const char *val, char *why, size_t cap)
{
    char buf[LUX_TEXT_MAX];
    if (parse_name(val, buf, sizeof buf) != LUX_OK)
        return bad(why, cap, "height", "too long");
    size_t n = strlen(buf);
    g->absolute = 0;
    if (n > 8 && strcmp(buf + n - 8, "absolute") == 0) {
        g->absolute = 1;
        buf[n - 8] = '\0';
        while (n > 8 && (buf[strlen(buf) - 1] == ' ' || buf[strlen(buf) - 1] == '\t'))
            buf[strlen(buf) - 1] = '\0';
    }
    char *dots = strstr(buf, "..");
    if (dots != NULL) {
        *dots = '\0';
        if (parse_double(buf, &g->h0) != LUX_OK || parse_double(dots + 2, &g->h1) != LUX_OK)
            return bad(why, cap, "height", "expected Z0..Z1 in metres (optionally 'absolute')");
        if (!(g->h1 > g->h0))
            return bad(why, cap, "height", "Z1 must be above Z0");
    } else {
        if (parse_double(buf, &g->h0) != LUX_OK)
            return bad(why, cap, "height", "expected a height in metres (optionally "
                                           "'absolute')");
        g->h1 = NAN;
    }
    g->has_height = 1;
    return 1;
}

static int set_kind(vcfg_grid *g, int kind, char *why, size_t cap, const char *key)
{
    if (g->kind >= 0)
        return bad(why, cap, key, "give only one of plane, surface and vertical");
    g->kind = kind;
    return 1;
}

int grid_key(vcfg_grid *g, const char *key, const char *val, char *why, size_t cap)
{
    if (strcmp(key, "plane") == 0 || strcmp(key, "vertical") == 0) {
        int plane = key[0] == 'p';
        if (set_kind(g, plane ? LUX_GRID_PLANE : LUX_GRID_VERTICAL, why, cap, key) < 0)
            return -1;
        if (two_points(val, g->a, g->b) != 0)
            return bad(why, cap, key, "expected two plan points X0,Y0 X1,Y1");
        if (plane && (g->a[0] == g->b[0] || g->a[1] == g->b[1]))
            return bad(why, cap, key, "the rectangle has no area");
        if (!plane && g->a[0] == g->b[0] && g->a[1] == g->b[1])
            return bad(why, cap, key, "the two ends are the same point");
        return 1;
    }
    if (strcmp(key, "surface") == 0) {
        if (set_kind(g, LUX_GRID_SURFACE, why, cap, key) < 0)
            return -1;
        if (parse_list(val, g->surfaces, sizeof g->surfaces) != LUX_OK || !g->surfaces[0])
            return bad(why, cap, key, "expected surface (material or group) names");
        return 1;
    }
    if (strcmp(key, "height") == 0)
        return heights(g, val, why, cap);
    if (strcmp(key, "facing") == 0) {
        char buf[LUX_TEXT_MAX];
        if (parse_name(val, buf, sizeof buf) == LUX_OK && strcmp(buf, "normal") == 0) {
            g->facing = 2;
            return 1;
        }
        if (parse_vec(val, 3, g->facing_pt) != LUX_OK)
            return bad(why, cap, key, "expected a point X,Y,Z or 'normal'");
        g->facing = 1;
        return 1;
    }
    if (strcmp(key, "spacing") == 0) {
        if (parse_double(val, &g->spacing) != LUX_OK || !(g->spacing > 0))
            return bad(why, cap, key, "expected a positive distance in metres");
        return 1;
    }
    snprintf(why, cap, "unknown key '%s' in [grid]", key);
    return -1;
}

lux_status grid_finish(vcfg_grid *g, lux_diag *d)
{
    const char *nm = g->name;
    if (g->kind < 0)
        return lux_diag_set(d, LUX_EINVAL, g->line, NULL,
                            "grid %s: give plane =, surface = or vertical =", nm);
    if (g->kind == LUX_GRID_SURFACE && (g->has_height || g->facing))
        return lux_diag_set(d, LUX_EINVAL, g->line, NULL,
                            "grid %s: height and facing do not apply to a surface grid", nm);
    if (g->kind != LUX_GRID_SURFACE && !g->has_height)
        return lux_diag_set(d, LUX_EINVAL, g->line, NULL, "grid %s: height = is required", nm);
    if (g->kind == LUX_GRID_PLANE && (g->facing || !isnan(g->h1)))
        return lux_diag_set(d, LUX_EINVAL, g->line, NULL,
                            "grid %s: a plane takes one height and no facing", nm);
    if (g->kind == LUX_GRID_VERTICAL && isnan(g->h1))
        return lux_diag_set(d, LUX_EINVAL, g->line, NULL,
                            "grid %s: a vertical grid takes height = Z0..Z1", nm);
    if (g->kind == LUX_GRID_VERTICAL && !g->facing)
        return lux_diag_set(d, LUX_EINVAL, g->line, NULL,
                            "grid %s: facing = X,Y,Z or normal is required", nm);
    return LUX_OK;
}
