/* luxpaint report VENUE.lpv --look LOOK.ini -o DIR/ [--targets T.ini] [--solve-out S.txt]: one
 * self-contained HTML page (DIR/index.html: inline style, no script, nothing fetched from
 * elsewhere) and its PNGs (an iso-lux view per venue view, an iso-lux plan per grid) for a
 * client or a sign-off: the venue, the luminaire schedule, each grid's figures (written
 * exactly as `measure --grid` prints them: cli/lp_grid.h), the targets met and missed as
 * evaluated here against TARGETS.ini (or as a saved solve output reported them), and the
 * bake's settings with its recorded errors. Every figure
 * sits in an element with a data-key attribute so tools (and tests) can read it back. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "../config/targets.h"
#include "../core/afile.h"
#include "../core/dimmer.h"
#include "../core/gsolve.h"
#include "../render/isolux.h"
#include "../render/rnd.h"
#include "lp_grid.h"
#include "lp_isolux.h"
#include "../core/looks.h"
#include "lp_util.h"
#include "../core/photo.h"

#define REPORT_W 960u   /* iso-lux views */
#define REPORT_H 540u
#define PLAN_W 720u     /* grid plans */
#define PLAN_H 400u
#define REPORT_VIEWS 8  /* views shown at most */
#define SOLVE_LINE 512
#define LEVEL_TOL 0.01  /* a level (illuminance =) is met within 1 % of it */

static void usage(FILE *f)
{
    fprintf(f, "usage: luxpaint report VENUE.lpv --look LOOK.ini -o DIR/ [--targets TARGETS.ini]\n"
               "         [--solve-out SOLVE.txt]\n"
               "Writes DIR/index.html, one self-contained page with its PNGs beside it: the\n"
               "venue, the luminaire schedule, each calculation grid's figures (as measure\n"
               "--grid prints them) and iso-lux plan, an iso-lux picture of each view, the\n"
               "targets met and missed and the bake's settings with its recorded errors.\n"
               "  --targets FILE    evaluate the look against every target of FILE: each grid\n"
               "                    target's level, min, max and uniformity (U0) against the\n"
               "                    grid's Em, Emin, Emax and U0 (ranges checked with luxpaint\n"
               "                    solve's constraint rows, met within what half a register\n"
               "                    step of the dimmers can move a point),\n"
               "                    each targeted surface's mean illuminance (and luminance)\n"
               "                    over its caches (met within 1 %%), and solve's worst miss\n"
               "  --solve-out FILE  also list the constraint lines of a saved `luxpaint solve`\n"
               "                    output\n");
}

/* Report's blocks: the targets and their grid solve (with --targets), the look's levels
 * and light, the grids' light, the renderer for the views, the plans' pictures and the
 * PNG writer's scratch. */
static int report_reserve(const lpv_info *in, engine_resv *r, void *u)
{
    const int *want_targets = u;
    size_t m = (size_t)in->nchannels * in->ncaches;
    int k = 0;
    if (*want_targets)
        r[k++] = (engine_resv){"targets", arena_need(tgt_set_bytes(in->ncaches, in->nchannels), 64) +
                                              arena_need(tgt_text_bytes(in->ncaches), 16) +
                                              3 * arena_need(m * sizeof(double), 16) +
                                              arena_need((in->nlum + 1u) * sizeof(double), 16) +
                                              gsolve_bytes(in->nchannels, in->ngpoints, in->nlum) +
                                              256, NULL};
    r[k++] = (engine_resv){"levels", ((size_t)in->nlum + 1) * sizeof(double), NULL};
    r[k++] = (engine_resv){"grid light", 3 * ((size_t)in->ngpoints + 1) * sizeof(double), NULL};
    r[k++] = (engine_resv){"light", (m + 1) * sizeof(float), NULL};
    r[k++] = (engine_resv){"illuminance", ((size_t)in->ncaches + 1) * sizeof(float), NULL};
    r[k++] = (engine_resv){"renderer", rnd_workspace_bytes(REPORT_W, REPORT_H, in->ncaches), NULL};
    r[k++] = (engine_resv){"plans", (size_t)PLAN_W * PLAN_H * 8, NULL};
    r[k++] = (engine_resv){"png scratch", png_scratch_bytes(PLAN_W) + 64, NULL};
    return k;
}

/* Text with HTML's five special characters escaped. */
static void esc(FILE *f, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '&': fputs("&amp;", f); break;
        case '"': fputs("&quot;", f); break;
        case '\'': fputs("&#39;", f); break;
        default: fputc(*s, f);
        }
    }
}

/* A file name for a grid or view: letters, digits, '-' and '_' kept, the rest '_'. */
static void safe_name(char *out, size_t cap, const char *prefix, uint32_t k, const char *name)
{
    int n = snprintf(out, cap, "%s%u-", prefix, k);
    for (const char *s = name; *s && n >= 0 && (size_t)n + 5 < cap; s++, n++) {
        char c = *s;
        int ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                 c == '-' || c == '_';
        out[n] = ok ? c : '_';
    }
    snprintf(out + n, cap - (size_t)n, ".png");
}

static const char *type_name(uint32_t t)
{
    static const char *names[] = {"isotropic", "lambertian", "spot", "area", "ies"};
    return t < 5 ? names[t] : "?";
}

/* The patch column: DMX universe and slot(s) when on DMX, else Modbus unit and register. */
static void patch_text(FILE *f, const lux_luminaire *l)
{
    if (l->universe > 0) {
        fprintf(f, "universe %u, address %u", l->universe, l->address);
        if (l->address_fine > 0)
            fprintf(f, " (fine %u)", l->address_fine);
        return;
    }
    fprintf(f, "unit %u, register %u (scale %u)", l->unit_id, l->reg, l->scale);
}

typedef struct report {
    const lux_engine *en;  /* the venue and its blocks */
    const char *path;      /* the venue's file */
    const char *dir, *look, *solve_out, *targets;
    int want_targets;
    tgt_set t;             /* TARGETS.ini applied (--targets) */
    gsolve g;              /* its grid constraints (when the venue has grid points) */
    int have_g;
    double *le, *lb, *lw;  /* (size m) the look's light at the caches, targets, weights */
    double *half_step;     /* (size nlum) half a register step of light output at the look */
    char *text;            /* (size text_cap) TARGETS.ini's text */
    size_t text_cap;
    double *levels, *ed, *eb, *e;
    float *E, *illum;
    uint8_t *rgb, *mask;
    float *lux;
    png_scratch png;
    rnd_ctx *R;
    int have_gl;
    char views[REPORT_VIEWS][96];
    int nviews;
    int nmet, nmissed;     /* evaluated targets (--targets) */
} report;

static void head(FILE *f, const lux_venue *v)
{
    fprintf(f, "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>");
    esc(f, v->name);
    fprintf(f, " - lighting report</title>\n<style>\n"
               "body{font:14px/1.4 sans-serif;margin:2em;color:#222;max-width:1100px}\n"
               "h1{font-size:1.6em}h2{border-bottom:1px solid #999;margin-top:2em}\n"
               "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;"
               "padding:3px 8px;text-align:left}td.n{text-align:right;font-variant-numeric:"
               "tabular-nums}\nimg{max-width:100%%;border:1px solid #ccc}.hook{color:#a40;"
               "font-style:italic}.miss{color:#b00;font-weight:bold}.met{color:#070}\n"
               "</style></head><body>\n");
}

static void kv(FILE *f, const char *label, const char *key, const char *val)
{
    fprintf(f, "<tr><th>%s</th><td class=\"n\" data-key=\"%s\">", label, key);
    esc(f, val);
    fprintf(f, "</td></tr>\n");
}

static void venue_section(FILE *f, const report *rp)
{
    const lux_venue *v = &rp->en->venue;
    char b[64];
    fprintf(f, "<h1 id=\"venue\">");
    esc(f, v->name);
    fprintf(f, "</h1>\n<p>Venue file <code>");
    esc(f, rp->path);
    fprintf(f, "</code>, look <code>");
    esc(f, rp->look);
    fprintf(f, "</code>; luxpaint %s. Illuminance in lux (lm/m&sup2;), lengths in metres."
               "</p>\n<table id=\"venue-counts\">\n", LUX_VERSION);
    static const char *axes = "xyz";
    snprintf(b, sizeof b, "%c", axes[v->up < 3 ? v->up : 1]);
    kv(f, "vertical axis", "up", b);
    uint32_t c[7] = {v->nsurfaces, v->ncaches, v->nlum, v->nviews, v->ntris, v->ngrids,
                     v->ngpoints};
    static const char *lab[7] = {"surfaces", "caches", "luminaires", "views", "triangles",
                                 "grids", "grid points"};
    static const char *key[7] = {"surfaces", "caches", "luminaires", "views", "triangles",
                                 "grids", "grid_points"};
    for (int k = 0; k < 7; k++) {
        snprintf(b, sizeof b, "%u", c[k]);
        kv(f, lab[k], key[k], b);
    }
    fprintf(f, "</table>\n");
    for (int k = 0; k < rp->nviews; k++) {
        fprintf(f, "<figure><img src=\"%s\" alt=\"iso-lux view %d\" data-png=\"%s\">"
                   "<figcaption>Iso-lux view %d of %u (surfaces in lux bands, grid points "
                   "as dots)</figcaption></figure>\n", rp->views[k], k + 1, rp->views[k],
                k + 1, v->nviews);
    }
}

static void schedule_section(FILE *f, const report *rp)
{
    const lux_venue *v = &rp->en->venue;
    double watts = 0, watts_used = 0;
    uint32_t used = 0;
    fprintf(f, "<h2 id=\"schedule\">Luminaire schedule</h2>\n<table id=\"schedule-table\">\n"
               "<tr><th>#</th><th>name</th><th>type</th><th>photometry</th><th>file</th>"
               "<th>position x, y, z (m)</th><th>aim (unit direction)</th><th>level</th>"
               "<th>unit / register</th><th>power (W)</th></tr>\n");
    for (uint32_t j = 0; j < v->nlum; j++) {
        const lux_luminaire *l = &v->lum[j];
        const double lv = rp->levels[j];
        fprintf(f, "<tr data-luminaire=\"");
        esc(f, l->name);
        fprintf(f, "\"><td class=\"n\">%u</td><td>", j + 1);
        esc(f, l->name);
        fprintf(f, "</td><td>%s</td><td>%.6g cd peak, %.6g lm", type_name(l->type),
                (double)l->peak_cd, (double)l->flux_lm);
        if (l->type == LUX_LUM_SPOT)
            fprintf(f, ", beam %.3g&deg; field %.3g&deg;", (double)l->beam_deg,
                    (double)l->field_deg);
        if (l->type == LUX_LUM_AREA)
            fprintf(f, ", %.3g x %.3g m", (double)l->size[0], (double)l->size[1]);
        fprintf(f, "</td><td>");
        if (l->phot_file[0])
            esc(f, l->phot_file);
        else
            fprintf(f, "%s", l->type == LUX_LUM_IES ? "<span class=\"hook\">not recorded in "
                                                      "this .lpv</span>" : "&ndash;");
        fprintf(f, "</td><td class=\"n\">%.4g, %.4g, %.4g</td><td class=\"n\">%.3f, %.3f, "
                   "%.3f</td><td class=\"n\" data-key=\"level\">%.6g</td>",
                (double)l->pos[0], (double)l->pos[1], (double)l->pos[2], (double)l->aim[0],
                (double)l->aim[1], (double)l->aim[2], lv);
        fprintf(f, "<td>");
        patch_text(f, l);
        fprintf(f, "%s</td>", l->candidate_set >= 0 ? ", candidate" : "");
        if (l->watts > 0)
            fprintf(f, "<td class=\"n\">%.6g</td></tr>\n", (double)l->watts);
        else
            fprintf(f, "<td>&ndash;</td></tr>\n");
        watts += l->watts;
        if (lv > 0) {
            used++;
            watts_used += l->watts;
        }
    }
    fprintf(f, "</table>\n<p>%u of %u luminaires on in this look", used, v->nlum);
    if (watts > 0)
        fprintf(f, "; rated power of those on <span data-key=\"watts_on\">%.6g</span> W of "
                   "%.6g W installed", watts_used, watts);
    fprintf(f, ". Levels are light-output fractions of full.</p>\n");
}

/* Figures of grid k for the look into rp->ed/eb/e; returns them in st. */
static void grid_light(report *rp, uint32_t k, gridlux_stats *st)
{
    const lux_venue *v = &rp->en->venue;
    const lux_grid *g = &v->grids[k];
    gridlux_light(v, g, rp->levels, rp->ed, rp->eb);
    for (uint32_t q = 0; q < g->npoints; q++)
        rp->e[q] = rp->ed[q] + rp->eb[q];
    gridlux_figures(rp->e, g->npoints, st);
}

static int grids_section(FILE *f, report *rp)
{
    const lux_venue *v = &rp->en->venue;
    static const char *kinds[] = {"horizontal plane", "surface", "vertical"};
    fprintf(f, "<h2 id=\"grids\">Calculation grids</h2>\n");
    if (v->ngrids == 0)
        fprintf(f, "<p>The venue has no [grid] sections.</p>\n");
    for (uint32_t k = 0; k < v->ngrids; k++) {
        const lux_grid *g = &v->grids[k];
        gridlux_stats st;
        grid_light(rp, k, &st);
        fprintf(f, "<section class=\"grid\" data-grid=\"");
        esc(f, g->name);
        fprintf(f, "\"><h3>Grid ");
        esc(f, g->name);
        fprintf(f, "</h3>\n<table>\n<tr><th>kind</th><td>%s</td></tr>\n"
                   "<tr><th>spacing (m)</th><td class=\"n\">%.6g</td></tr>\n",
                g->kind < 3 ? kinds[g->kind] : "?", (double)g->spacing);
        fprintf(f, "<tr><th>points</th><td class=\"n\" data-key=\"points\">%u</td></tr>\n",
                st.points);
        const double val[5] = {st.em, st.emin, st.emax, st.u0, st.ud};
        static const char *key[5] = {"em_lux", "emin_lux", "emax_lux", "u0", "ud"};
        static const char *lab[5] = {"E<sub>m</sub> (lx)", "E<sub>min</sub> (lx)",
                                     "E<sub>max</sub> (lx)", "U<sub>0</sub> = E<sub>min</sub>"
                                     "/E<sub>m</sub>", "U<sub>d</sub> = E<sub>min</sub>/"
                                     "E<sub>max</sub>"};
        for (int q = 0; q < 5; q++)
            fprintf(f, "<tr><th>%s</th><td class=\"n\" data-key=\"%s\">" LP_GRID_FMT
                       "</td></tr>\n", lab[q], key[q], val[q]);
        fprintf(f, "</table>\n");
        char png[160], path[1200], title[160];
        safe_name(png, sizeof png, "grid", k + 1, g->name);
        snprintf(path, sizeof path, "%s/%s", rp->dir, png);
        snprintf(title, sizeof title, "grid %.60s: Em %.4g lx, Emin %.4g lx, U0 %.3g", g->name,
                 st.em, st.emin, st.u0);
        iso_scale s;
        iso_scale_auto(&s, st.emax);
        iso_plan(rp->rgb, PLAN_W, PLAN_H, rp->lux, rp->mask, v, g, rp->e, &s, title);
        lux_diag d = {0};
        lux_status ps = png_write_rgb(path, PLAN_W, PLAN_H, rp->rgb, &rp->png, &d);
        if (ps != LUX_OK)
            return lp_report_diag(path, &d, ps);
        fprintf(f, "<figure><img src=\"%s\" alt=\"iso-lux plan of grid ", png);
        esc(f, g->name);
        fprintf(f, "\" data-png=\"%s\"><figcaption>Iso-lux plan (%s; bands of %g lx)"
                   "</figcaption></figure>\n</section>\n", png,
                g->kind == LUX_GRID_VERTICAL ? "along the band, up" : "seen from above",
                s.step);
    }
    return 0;
}

/* One row of the evaluated targets: what the target asks, what the look gives (in unit),
 * met or missed, and by how much (miss, in miss_unit; > 0 on the wrong side). */
static void target_row(FILE *f, const char *name, const char *on, const char *kind, double asks,
                       double gives, const char *unit, int met, double miss, double tol,
                       const char *miss_unit)
{
    fprintf(f, "<tr data-target=\"");
    esc(f, name);
    fprintf(f, "\" data-kind=\"%s\"><td>", kind);
    esc(f, name);
    fprintf(f, "</td><td>");
    esc(f, on);
    fprintf(f, "</td><td>%s</td><td class=\"n\" data-key=\"asks\">" LP_GRID_FMT "</td>"
               "<td class=\"n\" data-key=\"gives\">" LP_GRID_FMT "</td><td>%s</td>"
               "<td class=\"%s\" data-key=\"verdict\">%s</td><td class=\"n\" data-key=\"miss\">"
               LP_GRID_FMT "</td><td class=\"n\" data-key=\"tol\">%.3g</td><td>%s</td></tr>\n",
            kind, asks, gives, unit, met ? "met" : "miss", met ? "met" : "missed",
            miss > 0 ? miss : 0.0, tol, miss_unit);
}

/* Range k (GS_MIN / GS_MAX / GS_UNIFORMITY) of grid target rq checked at the look's levels
 * with gsolve's own constraint rows (those luxpaint solve imposes): the number of points
 * missed by more than tol_lux, the worst miss (lux) in *worst. */
static int range_missed(report *rp, const tgt_grid_req *rq, int k, double tol_lux, double *worst)
{
    const lux_venue *v = &rp->en->venue;
    static tgt_set one; /* big (TGT_GRID_REQ_MAX requests): off the stack */
    one = rp->t;
    one.ngrid = 1;
    one.grid[0] = *rq;
    one.grid[0].has_level = 0;
    one.grid[0].has_min = k == GS_MIN;
    one.grid[0].has_max = k == GS_MAX;
    one.grid[0].has_uniformity = k == GS_UNIFORMITY;
    gsolve_result gr;
    *worst = 0;
    if (gsolve_build(&rp->g, v, &one, &gr) != LUX_OK)
        return -1;
    return gsolve_misses(&rp->g, v, rp->levels, tol_lux, NULL, 0, worst);
}

/* Half a register step of each luminaire's light output at the look's level: the most its
 * dimmer's rounding (core/dimmer) can have moved it from the solver's level. */
static void half_steps(report *rp)
{
    const lux_venue *v = &rp->en->venue;
    for (uint32_t j = 0; j < v->nlum; j++) {
        const lux_luminaire *l = &v->lum[j];
        uint32_t scale = l->scale != 0 ? l->scale : DIMMER_DEFAULT_SCALE;
        scale = scale > 65535 ? 65535 : scale;
        uint32_t r = dimmer_register(l->curve, scale, rp->levels[j]);
        double at = dimmer_output(l->curve, (double)r / scale), h = 0;
        if (r < scale)
            h = fabs(dimmer_output(l->curve, (double)(r + 1) / scale) - at);
        if (r > 0) {
            double dn = fabs(at - dimmer_output(l->curve, (double)(r - 1) / scale));
            h = dn > h ? dn : h;
        }
        rp->half_step[j] = h / 2;
    }
}

/* Rows of grid target q; returns how many of them are missed (*nrows gets the rows). */
static int grid_target_rows(FILE *f, report *rp, uint32_t q, int *nrows)
{
    const lux_venue *v = &rp->en->venue;
    const tgt_grid_req *rq = &rp->t.grid[q];
    gridlux_stats st;
    grid_light(rp, rq->grid, &st);
    char on[LUX_NAME_MAX + 8];
    snprintf(on, sizeof on, "grid %s", v->grids[rq->grid].name);
    int missed = 0;
    if (rq->has_level) {
        double miss = fabs(st.em - rq->level);
        int met = miss <= LEVEL_TOL * rq->level;
        target_row(f, rq->name, on, "illuminance", rq->level, st.em, "lx (E<sub>m</sub>)", met,
                   miss, LEVEL_TOL * rq->level, "lx");
        missed += !met, (*nrows)++;
    }
    static const char *kind[3] = {"min", "max", "uniformity"};
    static const char *unit[3] = {"lx (E<sub>min</sub>)", "lx (E<sub>max</sub>)",
                                  "U<sub>0</sub>"};
    const int has[3] = {rq->has_min, rq->has_max, rq->has_uniformity};
    const double bound[3] = {rq->min, rq->max, rq->uniformity};
    const double gives[3] = {st.emin, st.emax, st.u0};
    const lux_grid *gr = &v->grids[rq->grid];
    double qmax = 0; /* how far the dimmers' steps may move a point of this grid, lux */
    if (rp->have_g) {
        gsolve_light(&rp->g, rp->half_step, rp->g.E);
        for (uint32_t i = 0; i < gr->npoints; i++)
            qmax = rp->g.E[gr->first + i] > qmax ? rp->g.E[gr->first + i] : qmax;
    }
    for (int k = 0; k < 3; k++) {
        if (!has[k])
            continue;
        double bl = k == GS_UNIFORMITY ? bound[k] * st.em : bound[k], worst;
        /* solve's own tolerance, and the quantisation of the look to the dimmers */
        double tol = LSI_FEAS_TOL * 10 * (bl + 1) + qmax * (k == GS_UNIFORMITY ? 1 + bound[k] : 1);
        int n = range_missed(rp, rq, k, tol, &worst);
        target_row(f, rq->name, on, kind[k], bound[k], gives[k], unit[k], n == 0, worst, tol,
                   "lx");
        missed += n != 0, (*nrows)++;
    }
    return missed;
}

/* Photometric value of row set r of cache c: the row itself, or Rec. 709 luma of three. */
static double photometric(const lux_venue *v, const double *r, uint32_t c, const float *rho)
{
    if (v->nchannels != 3)
        return r[c] * (rho != NULL ? (double)rho[0] : 1.0);
    double rgb[3];
    for (uint32_t k = 0; k < 3; k++)
        rgb[k] = r[(size_t)k * v->ncaches + c] * (rho != NULL ? (double)rho[k] : 1.0);
    return tgt_luminance(rgb);
}

/* Rows of the targeted surfaces (each material and model group of the venue): the mean
 * over its targeted caches of what the targets ask and the look gives, illuminance (lx)
 * and luminance (cd/m^2, rho E / pi). */
static int surface_target_rows(FILE *f, report *rp, int *nrows)
{
    const lux_venue *v = &rp->en->venue;
    int missed = 0;
    for (uint32_t s = 0; s < v->nsurfaces; s++) {
        double sum[4] = {0, 0, 0, 0};
        uint32_t nc = 0;
        for (uint32_t c = 0; c < v->ncaches; c++) {
            if (v->caches[c].surface != s || !rp->t.painted[c])
                continue;
            const float *rho = v->caches[c].rho;
            sum[0] += photometric(v, rp->t.lux, c, NULL);
            sum[1] += photometric(v, rp->le, c, NULL);
            sum[2] += photometric(v, rp->t.lux, c, rho) / LUX_PI;
            sum[3] += photometric(v, rp->le, c, rho) / LUX_PI;
            nc++;
        }
        if (nc == 0)
            continue;
        char on[2 * LUX_NAME_MAX + 48];
        const lux_surface *su = &v->surfaces[s];
        if (su->group[0] != '\0')
            snprintf(on, sizeof on, "surface %s, group %s (%u caches)", su->material, su->group,
                     nc);
        else
            snprintf(on, sizeof on, "surface %s (%u caches)", su->material, nc);
        for (int k = 0; k < 2; k++) {
            double asks = sum[2 * k] / nc, gives = sum[2 * k + 1] / nc;
            double miss = fabs(gives - asks);
            int met = miss <= LEVEL_TOL * asks;
            target_row(f, v->surfaces[s].material, on, k == 0 ? "illuminance" : "luminance",
                       asks, gives, k == 0 ? "lx (mean)" : "cd/m&sup2; (mean)", met, miss,
                       LEVEL_TOL * asks, k == 0 ? "lx" : "cd/m&sup2;");
            missed += !met && k == 0, (*nrows) += k == 0;
        }
    }
    return missed;
}

/* The look against every target of TARGETS.ini (--targets). */
static void targets_eval(FILE *f, report *rp)
{
    const lux_venue *v = &rp->en->venue;
    fprintf(f, "<p>The look against every target of <code>");
    esc(f, rp->targets);
    fprintf(f, "</code>: grid ranges with the constraint rows <code>luxpaint solve</code> "
               "imposes (met within how far half a register step of every dimmer can move a "
               "point), levels and surfaces met within %g %% of what they ask.</p>\n"
               "<table id=\"targets-eval\">\n<tr><th>target</th><th>on</th><th>asks</th><th>"
               "value</th><th>the look gives</th><th>unit</th><th>verdict</th><th>missed by"
               "</th><th>tolerance</th><th></th></tr>\n", LEVEL_TOL * 100);
    int rows = 0, missed = 0;
    half_steps(rp);
    for (uint32_t q = 0; q < rp->t.ngrid; q++)
        missed += grid_target_rows(f, rp, q, &rows);
    looks_light(v, rp->levels, rp->E);
    size_t m = (size_t)v->nchannels * v->ncaches;
    for (size_t i = 0; i < m; i++)
        rp->le[i] = (double)rp->E[i];
    missed += surface_target_rows(f, rp, &rows);
    fprintf(f, "</table>\n<p><span data-key=\"targets_met\">%d</span> of <span data-key="
               "\"targets\">%d</span> targets met, <span data-key=\"targets_missed\">%d</span>"
               " missed.", rows - missed, rows, missed);
    if (rp->t.npainted > 0) { /* the worst miss over targeted caches, as solve prints it */
        tgt_quality qy;
        tgt_build_rows(&rp->t, NULL, NULL, rp->lb, rp->lw);
        tgt_quality_eval(&rp->t, rp->le, rp->lb, rp->lw, &qy);
        const lux_cache *ca = &v->caches[qy.worst_row % v->ncaches];
        fprintf(f, " Worst miss at a targeted cache: <span data-key=\"worst_miss_lux\">%.6g"
                   "</span> lx (cache %u on ", qy.worst_miss, qy.worst_row % v->ncaches);
        esc(f, v->surfaces[ca->surface].material);
        fprintf(f, " at %.4g, %.4g, %.4g m).", (double)ca->p[0], (double)ca->p[1],
                (double)ca->p[2]);
    }
    fprintf(f, "</p>\n");
    rp->nmet = rows - missed;
    rp->nmissed = missed;
}

/* The targets, as `luxpaint solve` reported them (its stdout saved to a file). */
static int targets_section(FILE *f, report *rp)
{
    fprintf(f, "<h2 id=\"targets\">Targets</h2>\n");
    if (rp->targets != NULL)
        targets_eval(f, rp);
    if (rp->solve_out == NULL) {
        if (rp->targets == NULL)
            fprintf(f, "<p class=\"hook\" id=\"targets-hook\">Targets not evaluated here: "
                       "give --targets TARGETS.ini (the look against every target) or "
                       "--solve-out SOLVE.txt (the output of <code>luxpaint solve</code>) to "
                       "list the targets met and missed.</p>\n");
        return 0;
    }
    FILE *in = fopen(rp->solve_out, "r");
    if (in == NULL) {
        fprintf(stderr, "%s: cannot open: %s\n", rp->solve_out, strerror(errno));
        return LUX_EXIT_INPUT;
    }
    char line[SOLVE_LINE];
    int rows = 0, met_known = 0;
    fprintf(f, "<table id=\"targets-table\">\n");
    while (fgets(line, sizeof line, in) != NULL) {
        line[strcspn(line, "\r\n")] = '\0';
        static const char *keys[] = {"constraints ", "constraints_met ", "constraints_missed ",
                                     "constraint_worst_miss_lux ", "objective ", "residual_norm "};
        for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++) {
            size_t n = strlen(keys[k]);
            if (strncmp(line, keys[k], n) != 0)
                continue;
            char key[40];
            snprintf(key, sizeof key, "%.*s", (int)(n - 1), keys[k]);
            int met = k == 1;
            met_known |= met;
            fprintf(f, "<tr><th>%s</th><td class=\"n%s\" data-key=\"%s\">", key,
                    met ? (strcmp(line + n, "yes") == 0 ? " met" : " miss") : "", key);
            esc(f, line + n);
            fprintf(f, "</td></tr>\n");
            rows++;
        }
        if (strncmp(line, "constraint_missed ", 18) == 0) {
            fprintf(f, "<tr><th class=\"miss\">missed</th><td data-key=\"constraint_missed\">");
            esc(f, line + 18);
            fprintf(f, "</td></tr>\n");
            rows++;
        }
    }
    fclose(in);
    fprintf(f, "</table>\n");
    if (rows == 0 || !met_known)
        fprintf(f, "<p class=\"hook\">%s holds no grid-constraint lines (constraints_met): "
                   "the solve had no grid targets, or this luxpaint's solve does not report "
                   "them yet.</p>\n", rows == 0 ? "The solve output" : "It");
    return 0;
}

static void bake_section(FILE *f, const lux_venue *v)
{
    const lux_bake_info *b = &v->bake;
    char s[LUX_TEXT_MAX + 32];
    fprintf(f, "<h2 id=\"bake\">Bake settings and recorded errors</h2>\n<table id=\"bake-table\">\n");
    snprintf(s, sizeof s, "%u", b->channels), kv(f, "channels", "channels", s);
    snprintf(s, sizeof s, "%u", b->bounces), kv(f, "bounces", "bounces", s);
    snprintf(s, sizeof s, "%.6g", (double)b->last_bounce_energy);
    kv(f, "energy of the last bounce (fraction)", "last_bounce_energy", s);
    snprintf(s, sizeof s, "%.6g", (double)b->spacing), kv(f, "cache spacing (m)", "spacing", s);
    snprintf(s, sizeof s, "%u", b->rays), kv(f, "gather rays per cache", "rays", s);
    snprintf(s, sizeof s, "%u", b->seed), kv(f, "seed", "seed", s);
    snprintf(s, sizeof s, "%.6g", (double)b->s_error);
    kv(f, "compression error of S (worst cache)", "s_error", s);
    snprintf(s, sizeof s, "%.6g", (double)b->s_drop), kv(f, "drop threshold", "s_drop", s);
    snprintf(s, sizeof s, "%.6g", (double)b->bake_seconds), kv(f, "bake time (s)", "bake_seconds", s);
    kv(f, "what was simulated, and why", "reasons", b->reasons[0] ? b->reasons : "(none recorded)");
    fprintf(f, "</table>\n<p>Grid rows are stored exact (plain floats): their figures carry "
               "no compression error; their bounced part carries the caches' interpolation "
               "and the gather's sampling.</p>\n");
}

/* An iso-lux picture of each view (up to REPORT_VIEWS). */
static int view_pngs(report *rp)
{
    const lux_venue *v = &rp->en->venue;
    if (!rp->have_gl)
        return 0;
    looks_light(v, rp->levels, rp->E);
    looks_photometric(v, rp->E, rp->illum);
    for (uint32_t k = 0; k < v->nviews && k < REPORT_VIEWS; k++) {
        view_cam cam;
        lux_diag d = {0};
        lux_status s = view_of(&cam, v, &v->views[k], REPORT_W, REPORT_H, &d);
        rnd_frame fr = {.mode = RND_ISOLUX, .illum = rp->illum};
        if (s == LUX_OK)
            s = rnd_render(rp->R, &cam, &fr, &d);
        if (s != LUX_OK) {
            fprintf(stderr, "luxpaint report: view %s: %s\n", v->views[k].name, d.msg);
            return lux_exit_code(s);
        }
        lp_isolux_paint(rp->R, &cam, v, rp->levels, rp->ed, NULL);
        char path[1200];
        safe_name(rp->views[rp->nviews], sizeof rp->views[0], "view", k + 1, v->views[k].name);
        snprintf(path, sizeof path, "%s/%s", rp->dir, rp->views[rp->nviews]);
        s = rnd_write(rp->R, path, &d);
        if (s != LUX_OK)
            return lp_report_diag(path, &d, s);
        rp->nviews++;
    }
    return 0;
}

static int write_page(report *rp)
{
    char path[1200], tmp[AFILE_TMP_MAX];
    snprintf(path, sizeof path, "%s/index.html", rp->dir);
    int rc = view_pngs(rp);
    if (rc != 0)
        return rc;
    FILE *f = afile_open(path, tmp);
    if (f == NULL) {
        fprintf(stderr, "%s: cannot create: %s\n", path, strerror(errno));
        return LUX_EXIT_DEVICE;
    }
    const lux_venue *v = &rp->en->venue;
    head(f, v);
    venue_section(f, rp);
    schedule_section(f, rp);
    rc = grids_section(f, rp);
    if (rc == 0)
        rc = targets_section(f, rp);
    if (rc == 0)
        bake_section(f, v);
    fprintf(f, "</body></html>\n");
    if (rc != 0) {
        afile_discard(f, tmp);
        return rc;
    }
    if (afile_commit(f, !ferror(f), tmp, path) != 0) {
        fprintf(stderr, "%s: write failed: %s\n", path, strerror(errno));
        return LUX_EXIT_DEVICE;
    }
    printf("report %s\nviews %d\ngrids %u\nluminaires %u\npngs %d\n", path, rp->nviews,
           v->ngrids, v->nlum, rp->nviews + (int)v->ngrids);
    if (rp->targets != NULL)
        printf("targets_met %d\ntargets_missed %d\n", rp->nmet, rp->nmissed);
    return 0;
}

/* The arrays --targets needs, from the arena at start-up. */
static int targets_reserve(report *rp)
{
    size_t bytes;
    void *mem = engine_block(rp->en, "targets", &bytes);
    lux_arena arena, *a = &arena;
    arena_init(a, mem, bytes, 0);
    const lux_venue *v = &rp->en->venue;
    size_t m = (size_t)v->nchannels * v->ncaches;
    rp->text_cap = tgt_text_bytes(v->ncaches);
    if (tgt_set_init(&rp->t, a, v->ncaches, v->nchannels) != LUX_OK ||
        arena_array(a, rp->text_cap, 1, (void **)&rp->text) != LUX_OK ||
        arena_array(a, 3 * m, sizeof(double), (void **)&rp->le) != LUX_OK ||
        arena_array(a, v->nlum + 1u, sizeof(double), (void **)&rp->half_step) != LUX_OK)
        return -1;
    rp->lb = rp->le + m;
    rp->lw = rp->lb + m;
    if (v->ngpoints > 0 && v->nlum > 0) {
        if (gsolve_init(&rp->g, a, v) != LUX_OK)
            return -1;
        rp->have_g = 1;
    }
    return 0;
}

int lp_cmd_report(int argc, char **argv)
{
    report rp;
    memset(&rp, 0, sizeof rp);
    const char *venue = NULL, *out = NULL;
    const lp_opt opts[] = {{"--look", .value = &rp.look}, {"-o", .value = &out},
                           {"--solve-out", .value = &rp.solve_out},
                           {"--targets", .value = &rp.targets}};
    int rc = lp_args("report", argc, argv, opts, sizeof opts / sizeof opts[0], &venue, 1, usage);
    if (rc >= 0)
        return rc;
    if (venue == NULL || rp.look == NULL || out == NULL)
        return lp_usage_error(usage);
    if (rp.solve_out != NULL) { /* bad input is found before any picture is made */
        FILE *so = fopen(rp.solve_out, "r");
        if (so == NULL) {
            fprintf(stderr, "%s: cannot open: %s\n", rp.solve_out, strerror(errno));
            return LUX_EXIT_INPUT;
        }
        fclose(so);
    }
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", out);
    for (size_t n = strlen(dir); n > 1 && dir[n - 1] == '/'; n--)
        dir[n - 1] = '\0';
    rp.dir = dir;
    lux_engine e;
    rp.want_targets = rp.targets != NULL;
    engine_opts eo = {.no_solver = 1, .reserve = report_reserve, .reserve_u = &rp.want_targets};
    if ((rc = lp_start(&e, venue, &eo)) != 0)
        return rc;
    /* the folder once start-up has succeeded: a venue over budget leaves nothing behind */
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "%s: cannot create the folder: %s\n", dir, strerror(errno));
        engine_stop(&e);
        return LUX_EXIT_DEVICE;
    }
    rp.en = &e;
    rp.path = venue;
    const lux_venue *v = &e.venue;
    size_t np = (size_t)v->ngpoints + 1, rb, pb;
    void *rmem = engine_block(&e, "renderer", &rb), *pmem = engine_block(&e, "png scratch", &pb);
    rp.levels = engine_block(&e, "levels", NULL);
    rp.ed = engine_block(&e, "grid light", NULL);
    rp.E = engine_block(&e, "light", NULL);
    rp.illum = engine_block(&e, "illuminance", NULL);
    rp.lux = engine_block(&e, "plans", NULL);
    if (rp.targets != NULL && targets_reserve(&rp) != 0) {
        fprintf(stderr, "%s: the arena has no room for the report\n", venue);
        engine_stop(&e);
        return LUX_EXIT_BUDGET;
    }
    rp.eb = rp.ed + np;
    rp.e = rp.eb + np;
    rp.rgb = (uint8_t *)(rp.lux + (size_t)PLAN_W * PLAN_H);
    rp.mask = rp.rgb + 3 * (size_t)PLAN_W * PLAN_H;
    lux_diag d = {0};
    rp.png.base = pmem;
    rp.png.cap = pb;
    rp.png.used = 0;
    if (v->nviews > 0) {
        lux_status s = rnd_open(&rp.R, REPORT_W, REPORT_H, v->ncaches, rmem, rb, &d);
        if (s == LUX_OK)
            s = rnd_set_venue(rp.R, v, &d);
        if (s != LUX_OK) {
            rnd_close(rp.R);
            engine_stop(&e);
            fprintf(stderr, "luxpaint report: %s\n", d.msg);
            return lux_exit_code(s);
        }
        rp.have_gl = 1;
    }
    rc = lp_levels(v, rp.look, 0.0, rp.levels);
    if (rc == 0 && rp.targets != NULL) { /* bad targets are found before any picture */
        cfg_targets_result tr;
        lux_status s = cfg_targets_read(rp.targets, v, &rp.t, &tr, rp.text, rp.text_cap, &d);
        if (s != LUX_OK)
            rc = lp_report_diag(rp.targets, &d, s);
    }
    if (rc == 0)
        rc = write_page(&rp);
    if (rp.have_gl)
        rnd_close(rp.R);
    engine_stop(&e);
    return rc;
}
