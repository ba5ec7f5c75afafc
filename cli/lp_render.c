/* luxpaint render VENUE.lpv [--look LOOK.ini] [--targets TARGETS.ini]
 *     [--view NAME | --eye X,Y,Z --target X,Y,Z [--fov DEG]] [--size WxH]
 *     [--mode lit|error|importance|caches|albedo|isolux] [--exposure EV] -o OUT.png|OUT.pfm
 * A software preview through OSMesa (render/rnd.h). Without --look every luminaire is at
 * full. A .pfm output holds linear luminance in cd/m^2 (before tone mapping). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/photo.h"
#include "../core/tonemap.h"
#include "../core/view.h"
#include "../core/looks.h"
#include "../core/parse.h"
#include "../render/direct_start.h"
#include "../render/rnd.h"
#include "lp_grid.h"
#include "lp_isolux.h"
#include "lp_util.h"

#include "../config/targets.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: luxpaint render VENUE.lpv [--look LOOK.ini] [--targets TARGETS.ini]\n"
            "         [--view NAME | --eye X,Y,Z --target X,Y,Z [--fov DEG]] [--size WxH]\n"
            "         [--mode lit|error|importance|caches|albedo|isolux] [--exposure EV]\n"
            "         [--probe X,Y] [--direct pixel|cache] -o OUT.png|OUT.pfm\n"
            "Renders a preview of the look (default: every luminaire at full) from a view of\n"
            "the venue (default: its first view), 1280x720 unless the view or --size says\n"
            "otherwise. Tone mapping: Reinhard's global operator with the log-average key,\n"
            "or a fixed exposure (--exposure EV, or the view's exposure =). OUT.pfm holds\n"
            "linear luminance in cd/m2. error and importance need --targets (its [target]\n"
            "and [caches] parts; [paint] strokes are relit by solve). --probe X,Y\n"
            "prints the surface point, normal and luminance seen at pixel (X, Y).\n"
            "isolux: false colour in lux bands with iso-lines, the venue's grid points\n"
            "as dots and a legend (bands, lx, step); --probe then gives lux.\n"
            "--direct pixel (the default in lit mode) evaluates each lit luminaire's direct\n"
            "light per pixel with shadow maps and adds the bounced light of the caches;\n"
            "--direct cache shows all of the light from the caches, as the solve sees it.\n");
}

typedef struct render_args {
    const char *venue, *look, *targets, *view, *out, *size, *mode, *exposure;
    const char *eye, *target, *fov, *probe, *direct;
} render_args;

/* The combinations render accepts. */
static int parse_ok(const render_args *a)
{
    if (a->venue == NULL || a->out == NULL)
        return 0;
    if (a->view != NULL && (a->eye != NULL || a->target != NULL))
        return 0;
    if ((a->eye == NULL) != (a->target == NULL))
        return 0;
    return a->fov == NULL || a->eye != NULL;
}

/* -1: go on; else the exit status (0 after --help; usage errors print usage). */
static int parse_args(int argc, char **argv, render_args *a)
{
    memset(a, 0, sizeof *a);
    const lp_opt opts[] = {
        {"--look", .value = &a->look},   {"--targets", .value = &a->targets},
        {"--view", .value = &a->view},   {"-o", .value = &a->out},
        {"--size", .value = &a->size},   {"--mode", .value = &a->mode},
        {"--exposure", .value = &a->exposure}, {"--eye", .value = &a->eye},
        {"--target", .value = &a->target}, {"--fov", .value = &a->fov},
        {"--probe", .value = &a->probe}, {"--direct", .value = &a->direct}};
    int rc = lp_args("render", argc, argv, opts, sizeof opts / sizeof opts[0], &a->venue, 1,
                     usage);
    if (rc >= 0)
        return rc;
    if (!parse_ok(a))
        return lp_usage_error(usage);
    if (a->direct != NULL && strcmp(a->direct, "pixel") != 0 && strcmp(a->direct, "cache") != 0) {
        fprintf(stderr, "luxpaint render: --direct takes pixel or cache, not '%s'\n", a->direct);
        return LUX_EXIT_USAGE;
    }
    return -1;
}

typedef struct render_need {
    uint32_t w, h;         /* --size, or 0: the largest view or the default, whichever larger */
    int targets;           /* --targets given */
    int direct;            /* per-pixel direct light wanted */
} render_need;

/* Arena bytes read_targets takes for a while (given back when it returns). */
static size_t targets_bytes(uint32_t ncaches, uint32_t nch)
{
    size_t m = (size_t)nch * ncaches;
    return tgt_set_bytes(ncaches, nch) + arena_need(tgt_text_bytes(ncaches), 16) +
           3 * arena_need(m * sizeof(double), 16) + 256;
}

/* Render's blocks: levels, E, error and importance, the isolux view's grid points, the
 * renderer at the largest image this call can ask for, the targets, per-pixel direct. */
static int render_reserve(const lpv_info *in, engine_resv *r, void *u)
{
    render_need *q = u;
    uint32_t w = q->w, h = q->h;
    if (w == 0) {
        w = in->view_w > VIEW_DEFAULT_W ? in->view_w : VIEW_DEFAULT_W;
        h = in->view_h > VIEW_DEFAULT_H ? in->view_h : VIEW_DEFAULT_H;
    }
    size_t m = (size_t)in->nchannels * in->ncaches, used = 0;
    int k = 0;
    r[k++] = (engine_resv){"levels", ((size_t)in->nlum + 1) * sizeof(double), NULL};
    r[k++] = (engine_resv){"light", (m + 1) * sizeof(float), NULL};
    r[k++] = (engine_resv){"error", ((size_t)in->ncaches + 1) * sizeof(float), NULL};
    r[k++] = (engine_resv){"importance", ((size_t)in->ncaches + 1) * sizeof(float), NULL};
    r[k++] = (engine_resv){"grid points", 2 * ((size_t)in->ngpoints + 1) * sizeof(double), NULL};
    r[k++] = (engine_resv){"renderer", rnd_workspace_bytes(w, h, in->ncaches), NULL};
    if (q->targets)
        r[k++] = (engine_resv){"targets", targets_bytes(in->ncaches, in->nchannels), NULL};
    for (int i = 0; i < k; i++)
        used += arena_need((size_t)r[i].bytes, 16);
    if (q->direct)
        r[k++] = (engine_resv){"direct", rdir_start_bytes(in, w, h, used), NULL};
    return k;
}

/* Per-cache error (weighted miss as luminance) and importance from a targets file. */

static int read_targets(const lux_engine *e, const char *path, const float *E, float *err,
                        float *imp)
{
    const lux_venue *v = &e->venue;
    size_t m = (size_t)v->nchannels * v->ncaches, tb = tgt_text_bytes(v->ncaches), bytes;
    void *mem = engine_block(e, "targets", &bytes);
    lux_arena arena, *a = &arena;
    arena_init(a, mem, bytes, 0);
    const size_t mark = arena_mark(a);
    tgt_set t;
    char *buf;
    double *base, *b, *w;
    lux_diag d = {0};
    lux_status s = tgt_set_init(&t, a, v->ncaches, v->nchannels);
    if (s == LUX_OK)
        s = arena_array(a, tb, 1, (void **)&buf);
    if (s == LUX_OK)
        s = arena_array(a, m, sizeof(double), (void **)&base);
    if (s == LUX_OK)
        s = arena_array(a, m, sizeof(double), (void **)&b);
    if (s == LUX_OK)
        s = arena_array(a, m, sizeof(double), (void **)&w);
    if (s != LUX_OK) {
        arena_reset_to(a, mark);
        return lp_report_diag(path, NULL, s);
    }
    /* [paint] strokes are relit by solve from the light at the time they were painted;
     * the error and importance views show the [target] and [caches] parts */
    cfg_targets_result res;
    paint_list skip = {0}; /* no arrays: sections checked and counted, not kept */
    s = cfg_targets_read_paint(path, v, &t, &res, buf, tb, &skip, &d);
    if (s != LUX_OK) {
        arena_reset_to(a, mark);
        return lp_report_diag(path, &d, s);
    }
    for (size_t i = 0; i < m; i++)
        base[i] = E[i];
    tgt_build_rows(&t, NULL, base, b, w);
    looks_error_map(v, E, b, w, err, imp);
    arena_reset_to(a, mark);
    return 0;
}

typedef struct render_opts { /* the flags' values, checked */
    rnd_mode mode;
    uint32_t w, h;      /* --size (0: the view's) */
    double ev;          /* --exposure, or the view's */
    int fixed;          /* 1: a fixed exposure (ev) */
    long probe[2];      /* --probe X,Y */
    float eye[3], target[3], fov;
} render_opts;

/* Check the flags' values into o; -1: go on, else the exit status. */
static int render_flags(const render_args *a, render_opts *o)
{
    lux_diag d = {0};
    o->mode = RND_LIT;
    if (a->mode != NULL && rnd_mode_parse(a->mode, &o->mode, &d) != LUX_OK) {
        fprintf(stderr, "luxpaint render: %s\n", d.msg);
        return LUX_EXIT_USAGE;
    }
    if ((o->mode == RND_ERROR || o->mode == RND_IMPORTANCE) && a->targets == NULL) {
        fprintf(stderr, "luxpaint render: --mode %s needs --targets\n", a->mode);
        return LUX_EXIT_USAGE;
    }
    o->w = 0, o->h = 0;
    if (a->size != NULL && view_parse_size(a->size, &o->w, &o->h, &d) != LUX_OK) {
        fprintf(stderr, "luxpaint render: --size: %s\n", d.msg);
        return LUX_EXIT_INPUT;
    }
    char *end;
    o->ev = 0;
    o->fixed = a->exposure != NULL;
    if (a->exposure != NULL) {
        o->ev = strtod(a->exposure, &end);
        if (end == a->exposure || *end != '\0' || !(o->ev > -60 && o->ev < 60)) {
            fprintf(stderr, "luxpaint render: --exposure '%s' is not an EV in (-60, 60)\n",
                    a->exposure);
            return LUX_EXIT_INPUT;
        }
    }
    o->probe[0] = o->probe[1] = -1;
    if (a->probe != NULL) {
        if (sscanf(a->probe, "%ld,%ld", &o->probe[0], &o->probe[1]) != 2 || o->probe[0] < 0 ||
            o->probe[1] < 0) {
            fprintf(stderr, "luxpaint render: --probe '%s' is not X,Y pixels\n", a->probe);
            return LUX_EXIT_INPUT;
        }
    }
    o->fov = 50.0f;
    if (a->eye != NULL) {
        if (parse_vec3f(a->eye, o->eye) != LUX_OK || parse_vec3f(a->target, o->target) != LUX_OK) {
            fprintf(stderr, "luxpaint render: --eye and --target take X,Y,Z\n");
            return LUX_EXIT_INPUT;
        }
        if (a->fov != NULL) {
            o->fov = strtof(a->fov, &end);
            if (end == a->fov || *end != '\0' || !(o->fov > 0 && o->fov < 180))
                return lp_bad_flag("render", "--fov", a->fov, "an angle in (0, 180) degrees");
        }
    }
    return -1;
}

/* The camera: --eye/--target, else --view, else the venue's first view (whose stored
   exposure holds unless --exposure was given). */
static lux_status render_camera(const lux_venue *v, const render_args *a, render_opts *o,
                                view_cam *cam, lux_diag *d)
{
    if (a->eye != NULL) {
        uint32_t w = o->w, h = o->h;
        if (w == 0)
            w = VIEW_DEFAULT_W, h = VIEW_DEFAULT_H;
        return view_setup(cam, o->eye, o->target, o->fov, v->up, w, h, d);
    }
    const lux_view *view = NULL;
    lux_status s;
    if (a->view != NULL)
        s = view_find(v, a->view, &view, d);
    else if (v->nviews > 0) {
        view = &v->views[0];
        s = LUX_OK;
    } else
        s = lux_diag_set(d, LUX_EINVAL, 0, NULL,
                         "the venue has no views: give --view or --eye/--target");
    if (s == LUX_OK)
        s = view_of(cam, v, view, o->w, o->h, d);
    if (s == LUX_OK && !o->fixed && view->has_exposure) {
        o->fixed = 1;
        o->ev = view->exposure_ev;
    }
    return s;
}

/* The figures of a written frame on stdout, and --probe's point; 0 or the exit status. */
static int render_report(rnd_ctx *R, const rdir_ctx *D, const view_cam *cam,
                         const render_args *a, const render_opts *o, int direct)
{
    size_t lit = 0;
    for (size_t i = 0; i < (size_t)cam->w * cam->h; i++)
        lit += rnd_mask(R)[i];
    printf("width %u\nheight %u\nmode %s\nsurface_pixels %zu\n", cam->w, cam->h,
           a->mode ? a->mode : "lit", lit);
    if (o->mode == RND_LIT || o->mode == RND_ERROR) {
        if (rnd_tonemap(R)->op == TM_FIXED)
            printf("exposure_ev %g\n", rnd_tonemap(R)->ev);
        else
            printf("log_average_cdm2 %.6g\n", rnd_tonemap(R)->log_avg);
    }
    printf("renderer %s\n", rnd_gl_version(R));
    if (o->mode == RND_LIT)
        printf("direct %s\n", direct ? "pixel" : "cache");
    if (direct)
        printf("shadow_maps %u\nshadow_res %u\nshadow_mib %.2f\nshadow_setup_ms %.1f\n",
               D->nlayers, D->res, (double)D->maps_bytes / 1048576.0, D->setup_ms);
    if (a->probe == NULL)
        return 0;
    float pp[3], pn[3];
    uint32_t px = (uint32_t)o->probe[0], py = (uint32_t)o->probe[1];
    if (px >= cam->w || py >= cam->h) {
        fprintf(stderr, "luxpaint render: --probe %s is outside the %ux%u image\n", a->probe,
                cam->w, cam->h);
        return LUX_EXIT_INPUT;
    }
    if (rnd_probe(R, px, py, pp, pn))
        printf("probe_point %.7g,%.7g,%.7g\nprobe_normal %.7g,%.7g,%.7g\n%s %.6g\n",
               (double)pp[0], (double)pp[1], (double)pp[2], (double)pn[0], (double)pn[1],
               (double)pn[2],
               o->mode == RND_ISOLUX ? "probe_illuminance_lux" : "probe_luminance_cdm2",
               (double)rnd_lum(R)[(size_t)py * cam->w + px]);
    else
        printf("probe_point none\n");
    return 0;
}

int lp_cmd_render(int argc, char **argv)
{
    render_args a;
    int pa = parse_args(argc, argv, &a);
    if (pa >= 0)
        return pa;
    render_opts o;
    if ((pa = render_flags(&a, &o)) >= 0)
        return pa;
    const rnd_mode mode = o.mode;

    /* start-up, in one arena sized from the file before loading: the venue, then the
       camera (now that views are known), the renderer, the targets */
    lux_engine e;
    lux_diag d = {0};
    int direct = mode == RND_LIT && (a.direct == NULL || strcmp(a.direct, "pixel") == 0);
    render_need need = {o.w, o.h, a.targets != NULL, direct};
    engine_opts eo = {.no_solver = 1, .reserve = render_reserve, .reserve_u = &need};
    int rc = lp_start(&e, a.venue, &eo);
    if (rc != 0)
        return rc;
    const lux_venue *v = &e.venue;
    view_cam cam;
    lux_status s = render_camera(v, &a, &o, &cam, &d);
    if (s != LUX_OK) {
        engine_stop(&e);
        return lp_report_diag(a.venue, &d, s);
    }
    double *levels = engine_block(&e, "levels", NULL), *gbuf = engine_block(&e, "grid points", NULL);
    float *E = engine_block(&e, "light", NULL), *err = engine_block(&e, "error", NULL),
          *imp = engine_block(&e, "importance", NULL);
    size_t rbytes = rnd_workspace_bytes(cam.w, cam.h, v->ncaches), rcap, dbytes;
    void *rmem = engine_block(&e, "renderer", &rcap), *dmem = engine_block(&e, "direct", &dbytes);
    if (rbytes > rcap) { /* a view larger than the header said */
        fprintf(stderr, "%s: the start-up arena has no room for %zu more bytes\n", a.venue,
                rbytes);
        engine_stop(&e);
        return LUX_EXIT_BUDGET;
    }
    rnd_ctx *R = NULL;
    s = rnd_open(&R, cam.w, cam.h, v->ncaches, rmem, rbytes, &d);
    if (s == LUX_OK)
        s = rnd_set_venue(R, v, &d);
    if (s != LUX_OK) {
        rnd_close(R);
        engine_stop(&e);
        fprintf(stderr, "luxpaint render: %s\n", d.msg);
        return lux_exit_code(s);
    }
    rc = lp_levels(v, a.look, 1.0, levels);
    rdir_ctx D;
    memset(&D, 0, sizeof D);
    if (rc == 0 && direct)
        direct = rdir_start(&D, R, v, a.venue, levels, dmem, dbytes) == 0;
    if (rc == 0 && direct)
        looks_light_bounced(v, levels, E); /* the direct part comes per pixel */
    else if (rc == 0)
        looks_light(v, levels, E);
    if (rc == 0 && a.targets != NULL && mode != RND_ISOLUX)
        rc = read_targets(&e, a.targets, E, err, imp);
    if (rc == 0 && mode == RND_ISOLUX)
        looks_photometric(v, E, imp); /* lux per cache, interpolated as is */
    if (rc == 0) {
        rnd_frame f = {.mode = mode, .E = E, .err = err, .importance = imp, .levels = levels,
                       .fixed_exposure = o.fixed, .ev = o.ev, .illum = imp,
                       .direct_levels = direct ? levels : NULL};
        if (mode == RND_ISOLUX)
            f.levels = NULL; /* markers would hide the colours they sit on */
        s = rnd_render(R, &cam, &f, &d);
        if (s == LUX_OK && mode == RND_ISOLUX)
            lp_isolux_paint(R, &cam, v, levels, gbuf, stdout);
        if (s == LUX_OK)
            s = rnd_write(R, a.out, &d);
        if (s != LUX_OK) {
            fprintf(stderr, "luxpaint render: %s\n", d.msg);
            rc = lux_exit_code(s);
        } else {
            rc = render_report(R, &D, &cam, &a, &o, direct);
        }
    }
    rdir_close(&D);
    rnd_close(R);
    engine_stop(&e);
    return rc;
}
