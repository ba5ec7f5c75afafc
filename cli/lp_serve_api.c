/* serve's JSON API: one handler per endpoint (the list is the and DESIGN.md's).
 * Handlers validate everything before changing anything: a 400 names the field and what
 * is wrong, and leaves the state as it was. Looks are NAME.ini in the looks folder, NAME
 * of [A-Za-z0-9_-] only, so no request reaches outside it. */
#define _DEFAULT_SOURCE /* syscall() for getdents64: listing a folder without opendir's heap */
#include "lp_serve.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "../config/look.h"
#include "../core/photo.h"

#define LOOK_NAME_MAX 64

static int find_view(const serve *s, const char *name)
{
    for (uint32_t k = 0; k < s->e.venue.nviews; k++)
        if (strcmp(s->e.venue.views[k].name, name) == 0)
            return (int)k;
    return -1;
}

static int find_lum(const serve *s, const char *name)
{
    for (uint32_t j = 0; j < s->e.venue.nlum; j++)
        if (strcmp(s->e.venue.lum[j].name, name) == 0)
            return (int)j;
    return -1;
}

static int look_name_ok(const char *n)
{
    size_t k = 0;
    for (; n[k] != '\0'; k++) {
        char c = n[k];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
              c == '-' || c == '_'))
            return 0;
    }
    return k > 0 && k < LOOK_NAME_MAX;
}

static void answer(serve_req *r, js_out *o)
{
    if (o->over) {
        serve_error(r, 500, "answer larger than its buffer");
        return;
    }
    r->status = 200;
    r->ctype = "application/json";
    r->send = (const uint8_t *)r->out;
    r->send_len = o->len;
}

static void levels_json(const serve *s, js_out *o)
{
    jo_raw(o, "\"levels\":{");
    for (uint32_t j = 0; j < s->e.venue.nlum; j++) {
        jo_raw(o, j ? "," : "");
        jo_str(o, s->e.venue.lum[j].name);
        jo_raw(o, ":");
        jo_num(o, s->levels[j]);
    }
    jo_raw(o, "}");
}

static void report_json(const serve *s, js_out *o)
{
    jo_raw(o, "\"report\":");
    if (!s->have_res) {
        jo_raw(o, "null");
        return;
    }
    const engine_result *r = &s->res;
    const lux_venue *v = &s->e.venue;
    jo_raw(o, "{\"e_snr\":");
    jo_num(o, r->q.snr_rows > 0 ? r->q.e_snr : NAN);
    uint32_t nc = v->ncaches, c = nc ? r->q.worst_row % nc : 0;
    const lux_cache *ca = &v->caches[c];
    jo_raw(o, ",\"worst_miss_lux\":");
    jo_num(o, r->q.worst_miss);
    jo_raw(o, ",\"worst_miss_cache\":%u,\"worst_miss_surface\":", c);
    jo_str(o, v->surfaces[ca->surface].material);
    jo_raw(o, ",\"worst_miss_position\":[");
    for (int k = 0; k < 3; k++) {
        jo_raw(o, k ? "," : "");
        jo_num(o, ca->p[k]);
    }
    jo_raw(o, "],\"iterations\":%d,\"time_ms\":", r->nn.iterations);
    jo_num(o, s->res_ms);
    jo_raw(o, ",\"objective\":");
    jo_num(o, r->nn.objective);
    jo_raw(o, ",\"residual_weighted\":");
    jo_num(o, r->q.residual_weighted);
    jo_raw(o, ",\"luminaires_used\":%u,\"mu\":", r->used);
    jo_num(o, s->mu);
    jo_raw(o, "}");
}

/* What every state-changing answer carries. */
void serve_state_json(const serve *s, js_out *o)
{
    levels_json(s, o);
    jo_raw(o, ",");
    report_json(s, o);
    jo_raw(o, ",\"undo\":%d,\"redo\":%d,\"live\":%s,\"generation\":%llu,\"mu\":", s->nundo,
           s->nredo, s->live ? "true" : "false", (unsigned long long)s->gen);
    jo_num(o, s->mu);
}

static void api_venue(serve *s, serve_req *r)
{
    const lux_venue *v = &s->e.venue;
    js_out o;
    jo_init(&o, r->out, r->out_cap);
    jo_raw(&o, "{\"name\":");
    jo_str(&o, v->name);
    jo_raw(&o, ",\"views\":[");
    for (uint32_t k = 0; k < v->nviews; k++) {
        uint32_t w, h;
        serve_view_size(s, (int)k, &w, &h);
        jo_raw(&o, k ? ",{\"name\":" : "{\"name\":");
        jo_str(&o, v->views[k].name);
        jo_raw(&o, ",\"width\":%u,\"height\":%u}", w, h);
    }
    jo_raw(&o, "],\"luminaires\":[");
    for (uint32_t j = 0; j < v->nlum; j++) {
        const lux_luminaire *l = &v->lum[j];
        jo_raw(&o, j ? ",{\"name\":" : "{\"name\":");
        jo_str(&o, l->name);
        jo_raw(&o, ",\"level\":");
        jo_num(&o, s->levels[j]);
        jo_raw(&o, ",\"lock\":");
        jo_num(&o, s->lock[j]); /* NAN -> null */
        jo_raw(&o, ",\"unit\":%u,\"register\":%u}", s->slots[j].unit_id, s->slots[j].reg);
    }
    jo_raw(&o, "],\"surfaces\":[");
    for (uint32_t k = 0; k < v->nsurfaces; k++) {
        jo_raw(&o, k ? ",{\"material\":" : "{\"material\":");
        jo_str(&o, v->surfaces[k].material);
        jo_raw(&o, ",\"group\":");
        jo_str(&o, v->surfaces[k].group);
        jo_raw(&o, ",\"area_m2\":");
        jo_num(&o, v->surfaces[k].area);
        jo_raw(&o, "}");
    }
    jo_raw(&o, "],\"rack\":");
    if (s->have_rack)
        jo_str(&o, s->to);
    else
        jo_raw(&o, "null");
    static const char *const modes[] = {"lit", "error", "importance", "caches", "albedo", "isolux"};
    jo_raw(&o, ",\"ahead\":{\"view\":"); /* rendering ahead: what, and whether it is done */
    jo_str(&o, v->views[s->hot_view].name);
    jo_raw(&o, ",\"mode\":\"%s\",\"armed\":%s,\"made\":%s}", modes[s->hot_mode],
           s->prerender_armed ? "true" : "false",
           serve_frame_ready(s, s->hot_view, (rnd_mode)s->hot_mode) ? "true" : "false");
    jo_raw(&o, ",\"ws_clients\":%d,\"ws_max\":%d", serve_ws_count(s), SERVE_WS_MAX);
    jo_raw(&o, ",\"max_radius\":%d,\"caches\":%u,", SERVE_MAX_RADIUS, v->ncaches);
    serve_state_json(s, &o);
    jo_raw(&o, "}\n");
    answer(r, &o);
}

static void api_state(serve *s, serve_req *r, const char *extra)
{
    js_out o;
    jo_init(&o, r->out, r->out_cap);
    jo_raw(&o, "{%s", extra ? extra : "");
    serve_state_json(s, &o);
    jo_raw(&o, "}\n");
    answer(r, &o);
}

/* Parse the body; on failure the 400 is set and 0 returned. Fields outside allowed (a
 * NULL-terminated list) are refused, so that a typo is not silently ignored. */
static int body(serve_req *r, js_obj *ob, const char *const *allowed)
{
    char err[160];
    const char *text = r->body_len > 0 ? r->body : "{}";
    size_t len = r->body_len > 0 ? r->body_len : 2;
    if (js_parse(text, len, ob, err, sizeof err) != 0) {
        serve_error(r, 400, err);
        return 0;
    }
    for (int k = 0; k < ob->n; k++) {
        int ok = 0;
        for (int a = 0; allowed[a] != NULL; a++)
            ok |= strcmp(allowed[a], ob->f[k].key) == 0;
        if (!ok) {
            char m[96];
            snprintf(m, sizeof m, "unknown field '%s'", ob->f[k].key);
            serve_error(r, 400, m);
            return 0;
        }
    }
    return 1;
}

/* A number field: 1 and *x when present and a number in [lo, hi]; else 400 and 0
 * (required) or 1 with *x untouched (optional, absent). */
static int num(serve_req *r, const js_obj *ob, const char *key, double lo, double hi,
               int required, double *x)
{
    const js_field *f = js_get(ob, key);
    char m[128];
    if (f == NULL && !required)
        return 1;
    if (f == NULL || f->type != JS_NUM || f->num < lo || f->num > hi) {
        snprintf(m, sizeof m, "'%s' must be a number from %g to %g", key, lo, hi);
        serve_error(r, 400, m);
        return 0;
    }
    *x = f->num;
    return 1;
}

static void api_stroke(serve *s, serve_req *r)
{
    static const char *const keys[] = {"view", "x", "y", "r", "luminance", "illuminance",
                                       "color", "more", NULL};
    js_obj ob;
    if (!body(r, &ob, keys))
        return;
    const js_field *fv = js_get(&ob, "view");
    int vi = fv && fv->type == JS_STR ? find_view(s, fv->str) : -1;
    if (vi < 0) {
        serve_error(r, 400, "'view' must name one of the venue's views");
        return;
    }
    uint32_t w, h;
    serve_view_size(s, vi, &w, &h);
    double x = 0, y = 0, rad = 0, val = 0;
    int has_l = js_get(&ob, "luminance") != NULL, has_e = js_get(&ob, "illuminance") != NULL;
    if (!num(r, &ob, "x", 0, w, 1, &x) || !num(r, &ob, "y", 0, h, 1, &y) ||
        !num(r, &ob, "r", 0.5, SERVE_MAX_RADIUS, 1, &rad))
        return;
    if (has_l == has_e) {
        serve_error(r, 400, "give exactly one of 'luminance' (cd/m2) and 'illuminance' (lux)");
        return;
    }
    if (!num(r, &ob, has_l ? "luminance" : "illuminance", 0, 1e7, 1, &val))
        return;
    const js_field *fc = js_get(&ob, "color");
    double col[3] = {1, 1, 1};
    if (fc != NULL) {
        int ok = fc->type == JS_ARR && fc->narr == 3;
        for (int k = 0; ok && k < 3; k++)
            ok = fc->arr[k] >= 0 && fc->arr[k] <= 1e3, col[k] = ok ? fc->arr[k] : 0;
        if (!ok || !(lux_luma(col) > 0)) {
            serve_error(r, 400, "'color' must be [r, g, b], linear, >= 0, not black");
            return;
        }
    }
    const js_field *fm = js_get(&ob, "more");
    if (fm != NULL && fm->type != JS_BOOL) {
        serve_error(r, 400, "'more' must be true (another dab follows at once) or false");
        return;
    }
    paint_stroke st = {(float)x, (float)y, (float)rad, (float)val};
    lux_diag d = {0};
    lux_status e = serve_stroke(s, vi, &st, has_e, fc ? col : NULL, &d);
    s->more_coming = fm != NULL && fm->b; /* no frame ahead: the next dab is on its way */
    if (e != LUX_OK) {
        serve_error(r, e == LUX_EINVAL || e == LUX_ERANGE ? 400 : 500,
                    d.msg[0] ? d.msg : lux_strerror(e));
        return;
    }
    char extra[200];
    snprintf(extra, sizeof extra,
             "\"stroke\":{\"samples\":%u,\"caches\":%u,\"rms_before_cdm2\":%.6g,"
             "\"rms_after_cdm2\":%.6g,\"relit\":%s},",
             s->stroke_res.samples, s->stroke_res.caches, s->stroke_res.rms_before,
             s->stroke_res.rms_after, s->stroke_relit ? "true" : "false");
    api_state(s, r, extra);
}

static void api_lock(serve *s, serve_req *r)
{
    static const char *const keys[] = {"luminaire", "level", NULL};
    js_obj ob;
    if (!body(r, &ob, keys))
        return;
    const js_field *fl = js_get(&ob, "luminaire"), *fv = js_get(&ob, "level");
    int j = fl && fl->type == JS_STR ? find_lum(s, fl->str) : -1;
    if (j < 0) {
        serve_error(r, 400, "'luminaire' must name one of the venue's luminaires");
        return;
    }
    double level = NAN;
    if (fv == NULL || (fv->type != JS_NULL && !num(r, &ob, "level", 0, 1, 1, &level))) {
        if (fv == NULL)
            serve_error(r, 400, "'level' must be a number from 0 to 1, or null to unlock");
        return;
    }
    s->lock[j] = level;
    s->settings++;
    lux_status e = serve_solve(s);
    if (!engine_filled(e)) {
        serve_error(r, 500, lux_strerror(e));
        return;
    }
    api_state(s, r, NULL);
}

static void api_mu(serve *s, serve_req *r)
{
    static const char *const keys[] = {"mu", NULL};
    js_obj ob;
    double mu = 0;
    if (!body(r, &ob, keys) || !num(r, &ob, "mu", 0, 1e30, 1, &mu))
        return;
    s->mu = mu;
    s->settings++;
    lux_status e = serve_solve(s);
    if (!engine_filled(e)) {
        serve_error(r, 500, lux_strerror(e));
        return;
    }
    api_state(s, r, NULL);
}

static void api_undo(serve *s, serve_req *r, int redo)
{
    static const char *const keys[] = {NULL};
    js_obj ob;
    if (!body(r, &ob, keys))
        return;
    int done = redo ? serve_redo(s) : serve_undo(s);
    api_state(s, r, done ? "\"done\":true," : "\"done\":false,");
}

static void api_sweep(serve *s, serve_req *r)
{
    lux_engine *e = &s->e;
    double scale = engine_mu_scale(e, 0);
    js_out o;
    jo_init(&o, r->out, r->out_cap);
    if (!(scale > 0)) {
        serve_error(r, 400, "nothing is painted or targeted yet: there is no trade-off");
        return;
    }
    engine_sweep_row rows[SERVE_SWEEP];
    int knee = -1;
    for (int j = 0; j < e->n; j++) /* locked luminaires sit out the sweep, as in a solve */
        e->u[j] = isnan(s->lock[j]) ? 1 : 0;
    memcpy(e->base, s->base0, (size_t)e->m * sizeof(double));
    lux_status st = engine_mu_sweep(e, scale * 1e-9, scale * 10, SERVE_SWEEP, 0, 1, rows, &knee);
    for (int j = 0; j < e->n; j++)
        e->u[j] = 1;
    memcpy(e->xq, s->levels, (size_t)e->n * sizeof(double));
    if (st != LUX_OK && st != LUX_ENOCONV) {
        serve_error(r, 500, lux_strerror(st));
        return;
    }
    jo_raw(&o, "{\"points\":[");
    for (int i = 0; i < SERVE_SWEEP; i++) {
        jo_raw(&o, i ? ",{\"mu\":" : "{\"mu\":");
        jo_num(&o, rows[i].mu);
        jo_raw(&o, ",\"residual_weighted\":");
        jo_num(&o, rows[i].residual_weighted);
        jo_raw(&o, ",\"solution_norm\":");
        jo_num(&o, rows[i].solution_norm);
        jo_raw(&o, ",\"iterations\":%d}", rows[i].iterations);
    }
    jo_raw(&o, "],\"knee\":%d,\"knee_mu\":", knee);
    jo_num(&o, knee >= 0 ? rows[knee].mu : NAN);
    jo_raw(&o, ",\"mu\":");
    jo_num(&o, s->mu);
    jo_raw(&o, "}\n");
    answer(r, &o);
}

/* Query view, and x, y when want_xy, as integers inside the view. 0 on a 400. */
static int query_view(serve *s, serve_req *r, int want_xy, int *vi, uint32_t *x, uint32_t *y)
{
    char v[LUX_NAME_MAX + 8] = "", xs[32] = "", ys[32] = "";
    *vi = serve_query(r, "view", v, sizeof v) ? find_view(s, v) : -1;
    if (*vi < 0) {
        serve_error(r, 400, "?view= must name one of the venue's views");
        return 0;
    }
    if (!want_xy)
        return 1;
    uint32_t w, h;
    serve_view_size(s, *vi, &w, &h);
    char *e1 = NULL, *e2 = NULL;
    long lx = -1, ly = -1;
    if (serve_query(r, "x", xs, sizeof xs) && serve_query(r, "y", ys, sizeof ys)) {
        lx = strtol(xs, &e1, 10);
        ly = strtol(ys, &e2, 10);
    }
    if (e1 == NULL || e2 == NULL || *e1 != '\0' || *e2 != '\0' || e1 == xs || e2 == ys ||
        lx < 0 || ly < 0 || lx >= (long)w || ly >= (long)h) {
        char m[96];
        snprintf(m, sizeof m, "?x= and ?y= must be whole pixels inside the %ux%u view", w, h);
        serve_error(r, 400, m);
        return 0;
    }
    *x = (uint32_t)lx;
    *y = (uint32_t)ly;
    return 1;
}

static void api_frame(serve *s, serve_req *r)
{
    int vi;
    uint32_t x, y;
    if (!query_view(s, r, 0, &vi, &x, &y))
        return;
    char ms[32] = "lit", fs[16] = "jpeg";
    serve_query(r, "mode", ms, sizeof ms);
    serve_query(r, "format", fs, sizeof fs);
    rnd_mode mode;
    lux_diag d = {0};
    if (strcmp(ms, "caches") == 0 || rnd_mode_parse(ms, &mode, &d) != LUX_OK) {
        serve_error(r, 400, "?mode= must be lit, error, importance or albedo");
        return;
    }
    int png = strcmp(fs, "png") == 0;
    if (!png && strcmp(fs, "jpeg") != 0) {
        serve_error(r, 400, "?format= must be jpeg (the default) or png");
        return;
    }
    int busy = 0;
    double t0 = serve_now_ms();
    serve_frame *f = serve_frame_get(s, vi, mode, png ? SERVE_PNG : SERVE_JPEG, 1, &busy, &d);
    if (f == NULL) {
        serve_error(r, busy ? 503 : 500, d.msg);
        return;
    }
    s->hot_view = vi;
    if (!png)
        s->hot_mode = (int)mode; /* what the page shows: rendered ahead after a change */
    r->frame = f;
    r->frame_gen = f->gen;
    r->status = 200;
    r->ctype = png ? "image/png" : "image/jpeg";
    r->send = f->data;
    r->send_len = f->len;
    /* made now or ahead (cached): the browser's developer tools and the bench read it */
    snprintf(r->timing, sizeof r->timing,
             "render;dur=%.1f, gbuffer;dur=%.1f, shade;dur=%.1f, post;dur=%.1f, "
             "encode;dur=%.1f, render_cpu;dur=%.1f, encode_cpu;dur=%.1f, %s;dur=%.1f",
             f->ms_render, f->ms_gbuffer, f->ms_shade, f->ms_post, f->ms_encode,
             f->cpu_render, f->cpu_encode,
             f->fresh ? "made" : "cached", serve_now_ms() - t0);
}

static void api_probe(serve *s, serve_req *r)
{
    int vi;
    uint32_t x, y;
    if (!query_view(s, r, 1, &vi, &x, &y))
        return;
    serve_probe p;
    lux_diag d = {0};
    if (serve_probe_at(s, vi, x, y, &p, &d) != LUX_OK) {
        serve_error(r, 500, d.msg);
        return;
    }
    js_out o;
    jo_init(&o, r->out, r->out_cap);
    jo_raw(&o, "{\"view\":");
    jo_str(&o, s->e.venue.views[vi].name);
    jo_raw(&o, ",\"x\":%u,\"y\":%u,\"surface\":", x, y);
    if (!p.hit || p.cache == UINT32_MAX) {
        jo_raw(&o, "null}\n");
        answer(r, &o);
        return;
    }
    const lux_surface *su = &s->e.venue.surfaces[s->e.venue.caches[p.cache].surface];
    jo_str(&o, su->material);
    jo_raw(&o, ",\"group\":");
    jo_str(&o, su->group);
    jo_raw(&o, ",\"luminance_cdm2\":");
    jo_num(&o, p.L);
    jo_raw(&o, ",\"illuminance_lux\":");
    jo_num(&o, p.E);
    jo_raw(&o, ",\"position\":[");
    for (int k = 0; k < 3; k++) {
        jo_raw(&o, k ? "," : "");
        jo_num(&o, p.pos[k]);
    }
    jo_raw(&o, "],\"normal\":[");
    for (int k = 0; k < 3; k++) {
        jo_raw(&o, k ? "," : "");
        jo_num(&o, p.nrm[k]);
    }
    jo_raw(&o, "],\"cache\":%u}\n", p.cache);
    answer(r, &o);
}

/* The body's look name: 1 and the file's path in path, or 0 with the 400 set. */
static int look_path(serve *s, serve_req *r, char *path, size_t cap, char *name)
{
    static const char *const keys[] = {"name", NULL};
    js_obj ob;
    if (!body(r, &ob, keys))
        return 0;
    const js_field *f = js_get(&ob, "name");
    if (f == NULL || f->type != JS_STR || !look_name_ok(f->str)) {
        serve_error(r, 400, "'name' must be 1-63 letters, digits, '-' or '_'");
        return 0;
    }
    snprintf(name, LOOK_NAME_MAX, "%.63s", f->str);
    snprintf(path, cap, "%.4000s/%.63s.ini", s->looks, name);
    return 1;
}

static void api_look_save(serve *s, serve_req *r)
{
    char path[SERVE_PATH_MAX + 80], name[LOOK_NAME_MAX];
    if (!look_path(s, r, path, sizeof path, name))
        return;
    lux_diag d = {0};
    lux_status e = look_write(path, &s->e.venue, s->levels, &d);
    if (e != LUX_OK) {
        serve_error(r, 500, d.msg[0] ? d.msg : lux_strerror(e));
        return;
    }
    char extra[LOOK_NAME_MAX + 32];
    snprintf(extra, sizeof extra, "\"saved\":\"%s\",", name);
    api_state(s, r, extra);
}

static void api_look_load(serve *s, serve_req *r)
{
    char path[SERVE_PATH_MAX + 80], name[LOOK_NAME_MAX];
    if (!look_path(s, r, path, sizeof path, name))
        return;
    lux_diag d = {0};
    lux_status e = look_read(path, &s->e.venue, s->e.x0, &d);
    if (e == LUX_ENOENT) {
        serve_error(r, 404, "no look of that name in the looks folder");
        return;
    }
    if (e != LUX_OK) {
        char m[400];
        snprintf(m, sizeof m, "%s.ini:%d: %s", name, d.line, d.msg);
        serve_error(r, 400, m);
        return;
    }
    serve_set_look(s, s->e.x0);
    char extra[LOOK_NAME_MAX + 32];
    snprintf(extra, sizeof extra, "\"loaded\":\"%s\",", name);
    api_state(s, r, extra);
}

struct dirent64_ { /* the kernel's linux_dirent64 */
    uint64_t ino;
    int64_t off;
    unsigned short reclen;
    unsigned char type;
    char name[];
};

static void api_looks(serve *s, serve_req *r)
{
    static char names[SERVE_LOOKS_MAX][LOOK_NAME_MAX];
    static char dbuf[16384] __attribute__((aligned(8)));
    int n = 0;
    int fd = open(s->looks, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    for (long got; fd >= 0 && (got = syscall(SYS_getdents64, fd, dbuf, sizeof dbuf)) > 0;) {
        for (long off = 0; off < got;) {
            struct dirent64_ *de = (struct dirent64_ *)(void *)(dbuf + off);
            off += de->reclen;
            size_t len = strlen(de->name);
            if (len < 5 || len - 4 >= LOOK_NAME_MAX || strcmp(de->name + len - 4, ".ini") != 0)
                continue;
            char nm[LOOK_NAME_MAX];
            snprintf(nm, sizeof nm, "%.*s", (int)(len - 4), de->name);
            if (!look_name_ok(nm) || n >= SERVE_LOOKS_MAX)
                continue;
            int k = n++; /* insertion sort: few names, no allocation */
            while (k > 0 && strcmp(names[k - 1], nm) > 0) {
                memcpy(names[k], names[k - 1], LOOK_NAME_MAX);
                k--;
            }
            memcpy(names[k], nm, LOOK_NAME_MAX);
        }
    }
    if (fd >= 0)
        close(fd);
    js_out o;
    jo_init(&o, r->out, r->out_cap);
    jo_raw(&o, "{\"looks\":[");
    for (int k = 0; k < n; k++) {
        jo_raw(&o, k ? "," : "");
        jo_str(&o, names[k]);
    }
    jo_raw(&o, "],\"folder\":");
    jo_str(&o, s->looks);
    jo_raw(&o, "}\n");
    answer(r, &o);
}

static void api_push(serve *s, serve_req *r)
{
    static const char *const keys[] = {"fade", NULL};
    js_obj ob;
    double fade = 0;
    if (!body(r, &ob, keys) || !num(r, &ob, "fade", 0, 60, 0, &fade))
        return;
    if (!s->have_rack) {
        serve_error(r, 400, "no rack: start serve with --to tcp://HOST:PORT or give the "
                            "venue an [output] to");
        return;
    }
    serve_push_start(s, fade);
    r->waiting_push = 1; /* answered by serve_api_push_done after the last frame */
}

void serve_api_push_done(serve *s, serve_req *r)
{
    const push_engine *pe = &s->pe;
    js_out o;
    jo_init(&o, r->out, r->out_cap);
    jo_raw(&o, "{\"to\":");
    jo_str(&o, s->to);
    jo_raw(&o, ",\"registers\":%u,\"confirmed\":%u,\"unconfirmed\":%u,\"frames\":%u,"
               "\"retries\":%u,\"link_error\":",
           pe->n, pe->n - s->pr.unconfirmed, s->pr.unconfirmed, s->pr.frames_sent,
           s->pr.retries);
    jo_str(&o, s->pr.what);
    jo_raw(&o, ",\"not_confirmed\":[");
    int first = 1;
    for (uint32_t i = 0; i < pe->n; i++) {
        if (pe->confirmed[i])
            continue;
        const push_chan *c = &pe->ch[i];
        jo_raw(&o, first ? "{\"luminaire\":" : ",{\"luminaire\":");
        first = 0;
        jo_str(&o, s->e.venue.lum[c->lum].name);
        jo_raw(&o, ",\"unit\":%u,\"register\":%u,\"wanted\":%u}", c->unit, c->reg,
               pe->target[i]);
    }
    jo_raw(&o, "],");
    serve_state_json(s, &o);
    jo_raw(&o, "}\n");
    answer(r, &o);
}

static void api_live(serve *s, serve_req *r)
{
    static const char *const keys[] = {"on", NULL};
    js_obj ob;
    if (!body(r, &ob, keys))
        return;
    const js_field *f = js_get(&ob, "on");
    if (f == NULL || f->type != JS_BOOL) {
        serve_error(r, 400, "'on' must be true or false");
        return;
    }
    if (f->b && !s->have_rack) {
        serve_error(r, 400, "no rack: start serve with --to tcp://HOST:PORT or give the "
                            "venue an [output] to");
        return;
    }
    s->live = f->b;
    if (s->live)
        serve_push_start(s, SERVE_LIVE_FADE);
    api_state(s, r, NULL);
}

typedef struct route {
    const char *path;
    int post;
    void (*fn)(serve *s, serve_req *r);
} route;

static void api_undo1(serve *s, serve_req *r) { api_undo(s, r, 0); }
static void api_redo1(serve *s, serve_req *r) { api_undo(s, r, 1); }

static void page(serve *s, serve_req *r)
{
    (void)s;
    r->status = 200;
    r->ctype = "text/html; charset=utf-8";
    r->send = (const uint8_t *)lp_serve_page;
    r->send_len = lp_serve_page_len();
    r->set_cookie = 1;
}

static const route routes[] = {
    {"/", 0, page},
    {"/index.html", 0, page},
    {"/api/venue", 0, api_venue},
    {"/api/stroke", 1, api_stroke},
    {"/api/undo", 1, api_undo1},
    {"/api/redo", 1, api_redo1},
    {"/api/lock", 1, api_lock},
    {"/api/mu", 1, api_mu},
    {"/api/sweep", 0, api_sweep},
    {"/api/frame", 0, api_frame},
    {"/api/probe", 0, api_probe},
    {"/api/look/save", 1, api_look_save},
    {"/api/looks", 0, api_looks},
    {"/api/look/load", 1, api_look_load},
    {"/api/push", 1, api_push},
    {"/api/live", 1, api_live},
};

void serve_api(serve *s, serve_req *r)
{
    for (size_t k = 0; k < sizeof routes / sizeof routes[0]; k++) {
        if (strcmp(routes[k].path, r->path) != 0)
            continue;
        if (routes[k].post != r->post) {
            serve_error(r, 405, routes[k].post ? "this path takes POST" : "this path takes GET");
            return;
        }
        routes[k].fn(s, r);
        return;
    }
    serve_error(r, 404, "no such path");
}
