/* serve's engine side: the painter and its undo ring, locks, mu, the solve, frames and
 * probes, and push fades ticked by the event loop. Every array is carved at start-up from
 * the engine's "server" block (serve_reserve sizes it from the header); nothing here
 * allocates afterwards. */
#include "lp_serve.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "../config/targets.h"
#include "../core/photo.h"
#include "../core/looks.h"
#include "lp_util.h"

static const double LUMA[3] = {LUX_LUMA_R, LUX_LUMA_G, LUX_LUMA_B};
static const double PI = LUX_PI;

static uint32_t paint_rows(void) { return 2u * SERVE_MAX_RADIUS + 3u; }

static uint32_t side(uint32_t s) { return s ? s : 1; }

/* Every piece of the reservation, in carving order; one table serves sizing and
 * carving so that they cannot drift. */
typedef struct piece {
    void **out;
    size_t bytes;
} piece;

/* The largest image served: the header's largest view, within --max-size. */
static void cap_size(const lpv_info *in, const serve_limits *lim, uint32_t *w, uint32_t *h)
{
    *w = side(in->view_w);
    *h = side(in->view_h);
    if (lim != NULL && lim->max_w > 0 && *w > lim->max_w)
        *w = lim->max_w;
    if (lim != NULL && lim->max_h > 0 && *h > lim->max_h)
        *h = lim->max_h;
}

static int pieces(serve *s, const lpv_info *in, const serve_limits *lim, piece *p)
{
    size_t n = side(in->ncaches), m = (size_t)side(in->nchannels) * n, L = side(in->nlum);
    uint32_t w, h;
    cap_size(in, lim, &w, &h);
    size_t snap = 2 * n * sizeof(float) + n + 3 * n * sizeof(float);
    size_t fr = png_encoded_max(w, h), fj = jpeg_encoded_max(w, h);
    fr = fr > fj ? fr : fj;
    size_t out = 16384 + L * 224 + (size_t)in->nsurfaces * 160 + (size_t)in->nviews * 96 +
                 SERVE_LOOKS_MAX * 80;
    int k = 0;
    serve_req *r = s ? s->reqs : NULL;
    serve_frame *f = s ? s->frames : NULL;
#define P(field, b) p[k++] = (piece){s ? (void **)&(field) : NULL, (b)}
    P(s->rnd, rnd_workspace_bytes(w, h, in->ncaches)); /* the renderer's block */
    P(s->rp.pos, rpaint_bytes(w, paint_rows(), 0));         /* G-buffer rows of a stroke */
    for (int u = 0; u < SERVE_UNDO; u++)
        P(s->snap[u].E, snap);
    P(s->file_lux, m * sizeof(double));
    P(s->file_imp, n * sizeof(double));
    P(s->file_painted, n);
    P(s->base0, m * sizeof(double));
    P(s->lockl, m * sizeof(double));
    P(s->lockx, L * sizeof(double));
    P(s->lock, L * sizeof(double));
    P(s->levels, L * sizeof(double));
    P(s->E, m * sizeof(float));
    P(s->err, n * sizeof(float));
    P(s->imp, n * sizeof(float));
    P(s->ey, n * sizeof(float));
    P(s->row, 4 * (size_t)w * sizeof(float));
    P(s->slots, L * sizeof(patch_slot));
    P(s->chans, L * sizeof(push_chan));
    P(s->push_mem, push_bytes(in->nlum));
    P(s->fade_from, L * sizeof(double));
    P(s->fade_to, L * sizeof(double));
    P(s->fade_cur, L * sizeof(double));
    P(s->pushed, L * sizeof(double));
    for (int u = 0; u < SERVE_UNDO; u++)
        P(s->snap_levels[u], L * sizeof(double));
    for (int q = 0; q < SERVE_FRAMES; q++)
        P(f[q].data, fr);
    P(s->ws_out, SERVE_WS_PRE + out); /* one WebSocket state message */
    size_t db = lim != NULL && lim->direct ? rdir_fixed_bytes(in->nlum, w, h) +
                                                 rdir_maps_bytes(in->nlum, SERVE_DIRECT_MAPS)
                                           : 0;
    P(s->direct_mem, db);
    size_t rb2 = lim != NULL && lim->direct
                     ? rlt_fixed_bytes(w, h, in->nlum) + (size_t)w * h * SERVE_RELIGHT_PX
                     : 0;
    P(s->relight_mem, rb2);
    for (int q = 0; q < SERVE_MAX_REQ; q++) {
        P(r[q].body, SERVE_BODY_MAX + 1);
        P(r[q].out, out);
    }
#undef P
    if (s != NULL) {
        for (int q = 0; q < SERVE_FRAMES; q++)
            f[q].cap = fr;
        for (int q = 0; q < SERVE_MAX_REQ; q++)
            r[q].out_cap = out;
        s->ws_cap = out;
        s->direct_bytes = db;
        s->relight_bytes = rb2;
    }
    return k;
}

#define SERVE_PIECES (2 + 2 * SERVE_UNDO + 27 + SERVE_FRAMES + 2 * SERVE_MAX_REQ)

int serve_reserve(const lpv_info *info, engine_resv *r, void *u)
{
    piece p[SERVE_PIECES];
    int k = pieces(NULL, info, u, p);
    uint64_t total = 0;
    for (int i = 0; i < k; i++)
        total += arena_need(p[i].bytes, 16);
    r[0] = (engine_resv){SERVE_BLOCK, total, NULL};
    return 1;
}

static double clock_ms(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

double serve_now_ms(void) { return clock_ms(CLOCK_MONOTONIC); }

double serve_cpu_ms(void) { return clock_ms(CLOCK_PROCESS_CPUTIME_ID); }

void serve_view_size(const serve *s, int vi, uint32_t *w, uint32_t *h)
{
    view_size(&s->e.venue.views[vi], w, h);
    uint32_t mw = s->lim.max_w, mh = s->lim.max_h;
    if (mw == 0 || (*w <= mw && *h <= mh))
        return;
    double k = (double)mw / *w < (double)mh / *h ? (double)mw / *w : (double)mh / *h;
    *w = (uint32_t)(*w * k + 0.5) ? (uint32_t)(*w * k + 0.5) : 1; /* same aspect, fits */
    *h = (uint32_t)(*h * k + 0.5) ? (uint32_t)(*h * k + 0.5) : 1;
}

/* The camera of view vi at its served size. */
static lux_status serve_cam(const serve *s, int vi, view_cam *cam, lux_diag *d)
{
    uint32_t w, h;
    serve_view_size(s, vi, &w, &h);
    return view_of(cam, &s->e.venue, &s->e.venue.views[vi], w, h, d);
}

/* Photometric light of the caches from rows (size m) into out (size n). */
static void photometric(const lux_venue *v, const double *rows, float *out)
{
    uint32_t n = v->ncaches;
    for (uint32_t c = 0; c < n; c++) {
        double y = 0;
        for (uint32_t k = 0; k < v->nchannels; k++)
            y += (v->nchannels == 3 ? LUMA[k] : 1.0) * rows[(size_t)k * n + c];
        out[c] = (float)y;
    }
}

static void snap_copy(serve *s, int to, int from)
{
    size_t n = s->e.venue.ncaches;
    serve_snap *a = &s->snap[to], *b = &s->snap[from];
    memcpy(a->E, b->E, n * sizeof(float));
    memcpy(a->imp, b->imp, n * sizeof(float));
    memcpy(a->painted, b->painted, n);
    memcpy(a->col, b->col, 3 * n * sizeof(float));
}

/* The painter from the light of the start look: nothing painted, importance v. */
static void snap_reset(serve *s, int u)
{
    serve_snap *a = &s->snap[u];
    uint32_t n = s->e.venue.ncaches;
    photometric(&s->e.venue, s->base0, a->E);
    for (uint32_t c = 0; c < n; c++) {
        a->imp[c] = (float)TGT_V_DEFAULT;
        a->painted[c] = 0;
        a->col[3 * c] = a->col[3 * c + 1] = a->col[3 * c + 2] = 1;
    }
}

/* e->targets := the file's targets, then every painted cache of the live painter state. */
static void rebuild_targets(serve *s)
{
    tgt_set *t = &s->e.targets;
    uint32_t n = s->e.venue.ncaches;
    size_t m = (size_t)s->e.m;
    memcpy(t->lux, s->file_lux, m * sizeof(double));
    memcpy(t->importance, s->file_imp, n * sizeof(double));
    memcpy(t->painted, s->file_painted, n);
    t->npainted = s->file_npainted;
    const serve_snap *a = &s->snap[s->cur];
    for (uint32_t c = 0; c < n; c++) {
        if (!a->painted[c])
            continue;
        double col[3] = {a->col[3 * c], a->col[3 * c + 1], a->col[3 * c + 2]};
        tgt_set_cache(t, c, (double)a->E[c], col, (double)a->imp[c]);
    }
}

/* Quality and figures of the look x (size n, already quantised) against the true targets. */
static void evaluate(serve *s, engine_result *r)
{
    lux_engine *e = &s->e;
    engine_light(e, e->xq, e->light);
    tgt_build_rows(&e->targets, NULL, s->base0, e->b, e->w);
    tgt_quality_eval(&e->targets, e->light, e->b, e->w, &r->q);
    double norm = 0;
    r->used = 0;
    for (int j = 0; j < e->n; j++) {
        uint32_t reg;
        engine_quantise(&e->venue.lum[j], e->xq[j], &reg);
        norm += e->xq[j] * e->xq[j];
        r->used += reg > 0;
    }
    r->solution_norm = sqrt(norm);
}

/* Locked luminaires as a substitution: their light leaves the targets and the start
 * light (b - A_L x_L), their columns get upper bound 0, and after the solve they take
 * their locked level. sign +1 applies, -1 undoes. Returns the number locked. */
static int substitute_locks(serve *s, int sign)
{
    lux_engine *e = &s->e;
    int nl = 0;
    for (int j = 0; j < e->n; j++) {
        int locked = !isnan(s->lock[j]);
        s->lockx[j] = locked ? s->lock[j] : 0;
        e->u[j] = sign > 0 && locked ? 0 : 1;
        nl += locked;
    }
    if (nl == 0)
        return 0;
    engine_light(e, s->lockx, s->lockl);
    size_t m = (size_t)e->m;
    for (size_t i = 0; i < m; i++) {
        e->targets.lux[i] -= sign * s->lockl[i];
        e->base[i] = sign > 0 ? s->base0[i] - s->lockl[i] : s->base0[i];
    }
    return nl;
}

lux_status serve_solve(serve *s)
{
    lux_engine *e = &s->e;
    memcpy(e->base, s->base0, (size_t)e->m * sizeof(double));
    for (int j = 0; j < e->n; j++) /* warm start: the current look, within the bounds */
        e->x0[j] = isnan(s->lock[j]) ? s->levels[j] : 0;
    int nl = substitute_locks(s, +1);
    double t0 = serve_now_ms(), c0 = serve_cpu_ms();
    engine_result r;
    lux_status st = engine_solve(e, s->mu, 0, 1, 1, &r);
    s->res_ms = serve_now_ms() - t0;
    s->res_cpu_ms = serve_cpu_ms() - c0;
    if (nl > 0)
        substitute_locks(s, -1);
    if (!engine_filled(st))
        return st;
    for (int j = 0; j < e->n; j++)
        if (!isnan(s->lock[j]))
            e->xq[j] = engine_quantise(&e->venue.lum[j], s->lock[j], NULL);
    evaluate(s, &r);
    memcpy(s->levels, e->xq, (size_t)e->n * sizeof(double));
    memcpy(s->snap_levels[s->cur], s->levels, (size_t)e->n * sizeof(double));
    s->snap_res[s->cur] = r;
    s->snap_ms[s->cur] = s->res_ms;
    s->snap_settings[s->cur] = s->settings;
    s->res = r;
    s->have_res = 1;
    s->gen++;
    if (s->live && s->have_rack)
        serve_push_start(s, SERVE_LIVE_FADE);
    return st;
}

/* --direct pixel: shadow maps for every luminaire (levels change with each solve), made
 * now through the renderer's context; without a direct part in the venue, or when the maps
 * do not fit, frames take all their light from the caches (said once). */
static void open_direct(serve *s)
{
    const lux_venue *v = &s->e.venue;
    lux_diag d = {0};
    if (v->S_direct == NULL) {
        printf("direct cache (the venue has no direct part)\n");
        return;
    }
    lux_status st = rdir_open(&s->D, s->rnd, NULL, s->direct_mem, s->direct_bytes, &d);
    if (st != LUX_OK) {
        printf("direct cache (per-pixel direct light off: %s)\n", d.msg);
        return;
    }
    s->direct_on = 1;
    lux_diag dr = {0};
    s->relight_on = rlt_open(&s->RL, s->rnd, &s->D, s->relight_mem, s->relight_bytes, &dr) ==
                    LUX_OK;
    printf("direct pixel (%u luminaires, maps %u px %.1f MiB, %.1f ms), relighting cache ",
           s->D.nlit, s->D.res, (double)s->D.maps_bytes / 1048576.0, s->D.setup_ms);
    if (s->relight_on)
        printf("on (%.1f MiB for frames up to %ux%u)\n", (double)s->relight_bytes / 1048576.0,
               s->RL.cap_w, s->RL.cap_h);
    else
        printf("off: %s\n", dr.msg);
}

int serve_state_open(serve *s, const double *start)
{
    lux_engine *e = &s->e;
    const lux_venue *v = &e->venue;
    piece p[SERVE_PIECES];
    int k = pieces(s, &e->info, &s->lim, p);
    size_t bytes;
    void *blk = engine_block(e, SERVE_BLOCK, &bytes);
    lux_arena a;
    arena_init(&a, blk, blk != NULL ? bytes : 0, 0);
    for (int i = 0; i < k; i++)
        if (arena_alloc(&a, p[i].bytes, 16, p[i].out) != LUX_OK) {
            fprintf(stderr, "luxpaint serve: the reservation is short (piece %d)\n", i);
            return LUX_EXIT_BUDGET;
        }
    size_t n = v->ncaches;
    for (int u = 0; u < SERVE_UNDO; u++) { /* one piece per state, split here */
        serve_snap *a2 = &s->snap[u];
        a2->imp = a2->E + n;
        a2->col = a2->imp + n;
        a2->painted = (uint8_t *)(a2->col + 3 * n);
    }
    cap_size(&e->info, &s->lim, &s->cap_w, &s->cap_h);
    lux_diag d = {0};
    void *rmem = s->rnd, *pmem = s->rp.pos;
    s->rnd = NULL;
    s->pt = engine_painter(e); /* its grid has the renderer's owners (core/paint.h) */
    if (s->pt == NULL) {
        fprintf(stderr, "luxpaint serve: the painter was not reserved\n");
        return LUX_EXIT_BUDGET;
    }
    lux_status st;
    size_t rb = rnd_workspace_bytes(s->cap_w, s->cap_h, v->ncaches);
    st = rnd_open(&s->rnd, s->cap_w, s->cap_h, v->ncaches, rmem, rb, &d);
    s->rnd_open = st == LUX_OK;
    if (st == LUX_OK)
        st = rnd_set_venue(s->rnd, v, &d);
    if (st == LUX_OK)
        st = rpaint_init(&s->rp, s->rnd, s->cap_w, paint_rows(), 0, pmem,
                         rpaint_bytes(s->cap_w, paint_rows(), 0), &d);
    if (st == LUX_OK && (st = serve_jpeg_open(&d)) == LUX_OK)
        s->jpeg_open = 1;
    if (st != LUX_OK) {
        fprintf(stderr, "luxpaint serve: renderer: %s\n", d.msg);
        return lux_exit_code(st);
    }
    if (s->lim.direct)
        open_direct(s);
    s->popts = paint_default_opts(); /* the thesis' v and delta (core/targets.h) */
    for (int j = 0; j < e->n; j++) {
        s->lock[j] = NAN;
        s->levels[j] = engine_quantise(&v->lum[j], start[j], NULL);
    }
    engine_light(e, s->levels, s->base0);
    s->cur = 0;
    snap_reset(s, 0);
    memcpy(s->snap_levels[0], s->levels, (size_t)e->n * sizeof(double));
    return 0;
}

/* The --targets file, read once at start through the painter (its [paint] strokes relight
 * from the start look), kept as the file's part of every later target set. */
int serve_read_targets(serve *s, const char *path)
{
    lux_engine *e = &s->e;
    lux_diag d = {0};
    lux_status st = LUX_OK;
    if (path != NULL) {
        paint_env env = rpaint_env(&s->rp, &s->pt->work, &s->pt->grid, &s->popts);
        paint_state *ps = &s->pt->st; /* from the start look: the live state's */
        size_t n = e->venue.ncaches;
        memcpy(ps->E, s->snap[0].E, n * sizeof *ps->E);
        memcpy(ps->importance, s->snap[0].imp, n * sizeof *ps->importance);
        memcpy(ps->painted, s->snap[0].painted, n);
        cfg_targets_result tr;
        paint_list_clear(&s->pt->list);
        st = cfg_targets_read_paint(path, &e->venue, &e->targets, &tr, e->text, e->text_cap,
                                    &s->pt->list, &d);
        if (st == LUX_OK) /* the strokes relight from the start look */
            st = engine_paint(e, &env, &d);
        memcpy(s->snap[0].E, ps->E, n * sizeof *ps->E);
        memcpy(s->snap[0].imp, ps->importance, n * sizeof *ps->importance);
        if (st != LUX_OK)
            return lp_report_diag(path, &d, st);
        if (tr.solve.has_mu)
            s->mu = tr.solve.mu;
        memset(s->snap[0].painted, 0, e->venue.ncaches); /* the file holds those targets */
    } else {
        tgt_set_clear(&e->targets, TGT_V_DEFAULT);
    }
    memcpy(s->file_lux, e->targets.lux, (size_t)e->m * sizeof(double));
    memcpy(s->file_imp, e->targets.importance, e->venue.ncaches * sizeof(double));
    memcpy(s->file_painted, e->targets.painted, e->venue.ncaches);
    s->file_npainted = e->targets.npainted;
    if (path != NULL && e->targets.npainted > 0) {
        st = serve_solve(s);
        if (!engine_filled(st)) {
            fprintf(stderr, "luxpaint serve: solve failed: %s\n", lux_strerror(st));
            return lux_exit_code(st);
        }
    }
    return 0;
}

void serve_state_close(serve *s)
{
    if (s->relight_on)
        rlt_close(&s->RL);
    s->relight_on = 0;
    if (s->direct_on)
        rdir_close(&s->D);
    s->direct_on = 0;
    if (s->jpeg_open)
        serve_jpeg_close();
    s->jpeg_open = 0;
    if (s->rnd_open)
        rnd_close(s->rnd);
    s->rnd_open = 0;
}

lux_status serve_stroke(serve *s, int vi, const paint_stroke *ps, int illum,
                        const double col[3], lux_diag *d)
{
    lux_engine *e = &s->e;
    view_cam cam;
    uint32_t y0, rows;
    double t0 = serve_now_ms(), c0 = serve_cpu_ms();
    lux_status st = serve_cam(s, vi, &cam, d);
    if (st != LUX_OK)
        return st;
    paint_stroke_rows(ps, cam.h, &y0, &rows);
    if (rows > s->rp.cap_rows) /* cannot happen: radius is bounded by SERVE_MAX_RADIUS */
        return lux_diag_set(d, LUX_ERANGE, 0, NULL, "the stroke spans too many rows");
    paint_gbuf gb = {cam.w, cam.h, s->rp.pos, s->rp.nrm, s->rp.rho, y0, rows,
                     {(float)cam.eye[0], (float)cam.eye[1], (float)cam.eye[2]}, 1, NULL};
    /* the view's relighting cache holds its blend weights: no G-buffer pass */
    s->stroke_relit = s->relight_on && rlt_holds(&s->RL, &cam);
    if (s->stroke_relit)
        st = rpaint_relit(&s->rp, &s->RL, y0, rows, &gb, d);
    else
        st = rnd_gbuffer(s->rnd, &cam, y0, rows, s->rp.pos, s->rp.nrm, s->rp.rho, d);
    if (st != LUX_OK)
        return st;
    int next = (s->cur + 1) % SERVE_UNDO;
    snap_copy(s, next, s->cur);
    serve_snap *a = &s->snap[next];
    paint_state pst = {e->venue.ncaches, a->E, a->imp, a->painted};
    paint_stroke one = *ps;
    if (illum)
        one.L = 0; /* the caches under the disc get the illuminance itself, below */
    paint_result pr;
    st = engine_stroke(e, &gb, &one, &s->popts, &pst, &pr, d);
    if (st != LUX_OK)
        return st;
    for (uint32_t k = 0; k < pr.caches; k++) {
        uint32_t c = s->pt->work.cols[k];
        if (illum)
            a->E[c] = ps->L;
        for (uint32_t q = 0; q < 3; q++)
            a->col[3 * c + q] = col ? (float)col[q] : 1.0f;
    }
    s->stroke_res = pr;
    s->cur = next;
    s->nundo = s->nundo + 1 < SERVE_UNDO ? s->nundo + 1 : SERVE_UNDO - 1;
    s->nredo = 0;
    rebuild_targets(s);
    s->stroke_ms = serve_now_ms() - t0;
    s->stroke_cpu_ms = serve_cpu_ms() - c0;
    s->hot_view = vi;
    st = serve_solve(s);
    return engine_filled(st) ? LUX_OK : st;
}

/* Move to state cur: its stored look when nothing else changed since, else a new solve. */
static void restore(serve *s)
{
    rebuild_targets(s);
    if (s->snap_settings[s->cur] == s->settings) {
        memcpy(s->levels, s->snap_levels[s->cur], (size_t)s->e.n * sizeof(double));
        memcpy(s->e.xq, s->levels, (size_t)s->e.n * sizeof(double));
        s->res = s->snap_res[s->cur];
        s->res_ms = s->snap_ms[s->cur];
        evaluate(s, &s->res);
        s->gen++;
        if (s->live && s->have_rack)
            serve_push_start(s, SERVE_LIVE_FADE);
        return;
    }
    serve_solve(s);
}

int serve_undo(serve *s)
{
    if (s->nundo == 0)
        return 0;
    s->cur = (s->cur + SERVE_UNDO - 1) % SERVE_UNDO;
    s->nundo--;
    s->nredo++;
    restore(s);
    return 1;
}

int serve_redo(serve *s)
{
    if (s->nredo == 0)
        return 0;
    s->cur = (s->cur + 1) % SERVE_UNDO;
    s->nredo--;
    s->nundo++;
    restore(s);
    return 1;
}

void serve_set_look(serve *s, const double *levels)
{
    lux_engine *e = &s->e;
    for (int j = 0; j < e->n; j++)
        s->levels[j] = engine_quantise(&e->venue.lum[j], levels[j], NULL);
    engine_light(e, s->levels, s->base0);
    s->cur = 0;
    s->nundo = s->nredo = 0;
    snap_reset(s, 0);
    memcpy(s->snap_levels[0], s->levels, (size_t)e->n * sizeof(double));
    s->settings++;
    s->snap_settings[0] = s->settings;
    rebuild_targets(s);
    memcpy(e->xq, s->levels, (size_t)e->n * sizeof(double));
    memset(&s->res, 0, sizeof s->res);
    evaluate(s, &s->res);
    s->res_ms = 0;
    s->gen++;
    if (s->live && s->have_rack)
        serve_push_start(s, SERVE_LIVE_FADE);
}

/* Frame inputs for the current look: light, weighted miss as luminance, importance. */
static void frame_inputs(serve *s)
{
    lux_engine *e = &s->e;
    const lux_venue *v = &e->venue;
    looks_light(v, s->levels, s->E);
    uint32_t n = v->ncaches;
    /* the miss is of all the light; the frame then takes only the bounced part from the
       caches when the direct part comes per pixel */
    for (uint32_t c = 0; c < n; c++) {
        double m = 0, rho = 0;
        for (uint32_t k = 0; k < 3; k++)
            rho += LUMA[k] * v->caches[c].rho[k];
        for (uint32_t k = 0; k < v->nchannels; k++) {
            size_t row = (size_t)k * n + c;
            m += (v->nchannels == 3 ? LUMA[k] : 1.0) * e->w[row] * ((double)s->E[row] - e->b[row]);
        }
        s->err[c] = (float)(fabs(m) * rho / PI);
        s->imp[c] = (float)e->w[c];
    }
    if (s->direct_on)
        looks_light_bounced(v, s->levels, s->E);
}

/* The renderer's image of view vi in mode for the current look: the one it holds when it
 * is that already (a PNG after a JPEG of the same frame, a probe after a frame: never the
 * same frame rendered twice). */
static lux_status render(serve *s, int vi, rnd_mode mode, lux_diag *d)
{
    if (s->shown_ok && s->shown_view == vi && s->shown_mode == (int)mode &&
        s->shown_gen == s->gen)
        return LUX_OK;
    s->shown_ok = 0;
    const lux_view *view = &s->e.venue.views[vi];
    view_cam cam;
    lux_status st = serve_cam(s, vi, &cam, d);
    if (st != LUX_OK)
        return st;
    frame_inputs(s);
    int direct = s->direct_on && mode == RND_LIT;
    if (s->direct_on && !direct)
        looks_light(&s->e.venue, s->levels, s->E); /* other modes: all from the caches */
    rnd_frame f = {.mode = mode, .E = s->E, .err = s->err, .importance = s->imp,
                   .levels = s->levels, .fixed_exposure = (int)view->has_exposure,
                   .ev = view->exposure_ev, .direct_levels = direct ? s->levels : NULL};
    st = rnd_render(s->rnd, &cam, &f, d);
    const char *why = s->relight_on && direct ? rlt_fallback(&s->RL) : NULL;
    if (why != NULL)
        fprintf(stderr, "luxpaint serve: %s\n", why);
    s->shown_ok = st == LUX_OK;
    s->shown_view = vi, s->shown_mode = (int)mode, s->shown_gen = s->gen;
    return st;
}

int serve_frame_ready(const serve *s, int vi, rnd_mode mode)
{
    for (int q = 0; q < SERVE_FRAMES; q++) {
        const serve_frame *f = &s->frames[q];
        if (f->len > 0 && f->view == vi && f->mode == (int)mode && f->fmt == SERVE_JPEG &&
            f->gen == s->gen)
            return 1;
    }
    return 0;
}

serve_frame *serve_frame_get(serve *s, int vi, rnd_mode mode, serve_fmt fmt, int hold,
                             int *busy, lux_diag *d)
{
    *busy = 0;
    serve_frame *best = NULL;
    for (int q = 0; q < SERVE_FRAMES; q++) {
        serve_frame *f = &s->frames[q];
        if (f->len > 0 && f->view == vi && f->mode == (int)mode && f->fmt == (int)fmt &&
            f->gen == s->gen) {
            f->refs += hold;
            f->fresh = 0;
            f->stamp = ++s->stamp;
            return f;
        }
        if (f->refs == 0 && (best == NULL || f->stamp < best->stamp))
            best = f;
    }
    if (best == NULL) {
        *busy = 1;
        lux_diag_set(d, LUX_ENOMEM, 0, NULL, "every frame buffer is being sent; try again");
        return NULL;
    }
    best->len = 0;
    double t0 = serve_now_ms(), c0 = serve_cpu_ms();
    lux_status st = render(s, vi, mode, d);
    double t1 = serve_now_ms(), c1 = serve_cpu_ms();
    if (st == LUX_OK && fmt == SERVE_JPEG)
        st = serve_jpeg_encode(rnd_width(s->rnd), rnd_height(s->rnd), rnd_rgb(s->rnd),
                               best->data, best->cap, &best->len, d);
    else if (st == LUX_OK)
        st = png_encode_rgb(rnd_width(s->rnd), rnd_height(s->rnd), rnd_rgb(s->rnd), best->data,
                            best->cap, &best->len, rnd_png(s->rnd), d);
    if (st != LUX_OK) {
        best->len = 0;
        return NULL;
    }
    best->ms_render = t1 - t0, best->cpu_render = c1 - c0;
    rnd_stats rs = rnd_stats_of(s->rnd);
    best->ms_gbuffer = rs.ms_gbuffer, best->ms_shade = rs.ms_shade;
    best->ms_post = rs.ms_post;
    best->ms_encode = serve_now_ms() - t1, best->cpu_encode = serve_cpu_ms() - c1;
    best->view = vi;
    best->mode = (int)mode;
    best->fmt = (int)fmt;
    best->gen = s->gen;
    best->refs = hold;
    best->fresh = 1;
    best->stamp = ++s->stamp;
    return best;
}

lux_status serve_probe_at(serve *s, int vi, uint32_t x, uint32_t y, serve_probe *p,
                          lux_diag *d)
{
    memset(p, 0, sizeof *p);
    view_cam cam;
    lux_status st = serve_cam(s, vi, &cam, d);
    if (st == LUX_OK)
        st = rnd_gbuffer(s->rnd, &cam, y, 1, NULL, NULL, s->row, d);
    if (st != LUX_OK)
        return st;
    double rho = 0;
    for (int k = 0; k < 3; k++)
        rho += LUMA[k] * s->row[4 * (size_t)x + (size_t)k];
    if ((st = render(s, vi, RND_LIT, d)) != LUX_OK)
        return st;
    float pos[3], nrm[3];
    if (!rnd_probe(s->rnd, x, y, pos, nrm))
        return LUX_OK;
    p->hit = 1;
    p->L = rnd_lum(s->rnd)[(size_t)y * rnd_width(s->rnd) + x];
    for (int k = 0; k < 3; k++)
        p->pos[k] = pos[k], p->nrm[k] = nrm[k];
    double dist;
    p->cache = interp_nearest(&s->pt->grid, pos, &dist);
    if (rho > 0) {
        p->E = PI * p->L / rho; /* L = rho E / pi at the pixel */
    } else { /* a black surface still has an illuminance: interpolate the caches' */
        const lux_venue *v = &s->e.venue;
        for (uint32_t c = 0; c < v->ncaches; c++) {
            double yv = 0;
            for (uint32_t k = 0; k < v->nchannels; k++)
                yv += (v->nchannels == 3 ? LUMA[k] : 1.0) * s->E[(size_t)k * v->ncaches + c];
            s->ey[c] = (float)yv;
        }
        double out = 0;
        interp_at(&s->pt->grid, pos, nrm, s->ey, 1, 1, &out);
        p->E = out;
    }
    return LUX_OK;
}

void serve_push_start(serve *s, double fade_s)
{
    size_t L = (size_t)s->e.n;
    memcpy(s->fade_to, s->levels, L * sizeof(double));
    memcpy(s->fade_from, s->have_pushed ? s->pushed : s->levels, L * sizeof(double));
    s->fade_s = fade_s;
    s->fade_t0 = hal_clock_now(&s->clk);
    s->fading = 1;
}

int serve_push_tick(serve *s)
{
    if (!s->fading)
        return 0;
    double t = s->fade_s > 0 ? (double)(hal_clock_now(&s->clk) - s->fade_t0) / 1e9 / s->fade_s
                             : 1.0;
    int last = t >= 1;
    t = last ? 1 : t;
    for (int j = 0; j < s->e.n; j++)
        s->fade_cur[j] = s->fade_from[j] + (s->fade_to[j] - s->fade_from[j]) * t;
    push_opts o;
    push_opts_default(&o);
    o.retries = 1;
    o.backoff_max_ms = 100;
    o.verify = last;
    push_run(&s->pe, s->fade_cur, &s->link, &s->clk, &o, &s->pr);
    memcpy(s->pushed, s->fade_cur, (size_t)s->e.n * sizeof(double));
    s->have_pushed = 1;
    if (last) { /* racks may serve one client at a time: let others in between pushes */
        hal_mb_close(&s->link);
        s->fading = 0;
    }
    return last;
}
