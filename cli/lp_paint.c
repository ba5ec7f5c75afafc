/* luxpaint paint VENUE.lpv --view NAME (--stroke X,Y,R,L [...] | --png FILE)
 *     --targets TARGETS.ini [--look LOOK.ini] [--name NAME]
 * Paints onto a view: relights the caches under the strokes (core/paint.h, starting from
 * the light of --look, default dark) to check that they land on surfaces, then appends a
 * [paint NAME] section with them to the targets file, atomically (temporary name, then
 * rename), so a front end or a script can paint step by step. */
#define _XOPEN_SOURCE 700 /* realpath */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "../core/afile.h"
#include "../core/interp.h"
#include "../config/targets.h"
#include "../core/paint.h"
#include "../core/view.h"
#include "../render/rnd.h"
#include "../render/rpaint.h"
#include "../core/looks.h"
#include "lp_util.h"
#include "../core/limits.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: luxpaint paint VENUE.lpv --view NAME (--stroke X,Y,R,L [X,Y,R,L ...] | "
            "--png FILE)\n"
            "         --targets TARGETS.ini [--look LOOK.ini] [--name NAME]\n"
            "Relights the caches under the strokes (pixel x, y, radius in pixels, luminance\n"
            "in cd/m2) in the view, starting from the light of --look (default: all off),\n"
            "and appends them to the targets file as a [paint NAME] section.\n");
}

typedef struct paint_sizes {
    uint32_t w, h;
} paint_sizes;

typedef struct paint_need {
    double rmax;           /* the largest stroke radius, px */
    int image;             /* a painted image (all rows held) */
    uint32_t iw, ih;       /* its size (the view must match it) */
} paint_need;

/* G-buffer rows held at once in an h-row view: the tallest stroke, or all for an image. */
static uint32_t held_rows(const paint_need *q, uint32_t h)
{
    if (q->image)
        return h;
    return 2 * q->rmax + 3 < (double)h ? (uint32_t)(2 * q->rmax + 3) : h;
}

/* Paint's blocks: the look's levels and light ("paint arrays"), and the G-buffer at the
 * size of the painted image, or of the largest view of the venue, with the painter's rows
 * ("renderer"); the caches' grid, the painter's workspace and state are the engine's
 * painter (engine_opts.painter). */
static int paint_reserve(const lpv_info *in, engine_resv *r, void *u)
{
    const paint_need *q = u;
    uint32_t w = q->image ? q->iw : in->view_w, h = q->image ? q->ih : in->view_h;
    size_t n = in->ncaches, m = (size_t)in->nchannels * n;
    r[0] = (engine_resv){"paint arrays", arena_need(in->nlum * sizeof(double), 16) +
                                             arena_need((m + 1) * sizeof(float), 16) + 64,
                         NULL};
    r[1] = (engine_resv){"renderer", rnd_gbuffer_workspace_bytes(w, h, in->ncaches) +
                                         rpaint_bytes(w, held_rows(q, h), q->image), NULL};
    return 2;
}

/* [paint] sections already in the targets file (the parser's scan; 0 when it does not
   exist yet, a count up to the first error otherwise). */
static int count_paint_sections(const char *path)
{
    paint_list count = {0};
    lux_diag d = {0};
    (void)cfg_targets_scan(path, &count, &d);
    return (int)count.nsec;
}

/* Copy path (if it exists) to a temporary file, append the section, rename over path. */
static int append_section(const char *path, const char *name, const char *view,
                          const char *const *strokes, int nstrokes, const char *png)
{
    char tmp[AFILE_TMP_MAX];
    FILE *out = afile_open(path, tmp);
    if (out == NULL) {
        fprintf(stderr, "%s: cannot write: %s\n", tmp, strerror(errno));
        return LUX_EXIT_DEVICE;
    }
    int ok = 1, last = '\n';
    FILE *in = fopen(path, "r");
    if (in != NULL) {
        char buf[8192];
        size_t k;
        while ((k = fread(buf, 1, sizeof buf, in)) > 0) {
            ok &= fwrite(buf, 1, k, out) == k;
            last = (unsigned char)buf[k - 1];
        }
        ok &= !ferror(in);
        fclose(in);
    } else if (errno != ENOENT) {
        fprintf(stderr, "%s: cannot read: %s\n", path, strerror(errno));
        afile_discard(out, tmp);
        return LUX_EXIT_DEVICE;
    }
    if (last != '\n')
        ok &= fputc('\n', out) != EOF;
    ok &= fprintf(out, "\n[paint %s]\nview = %s\n", name, view) > 0;
    for (int i = 0; i < nstrokes; i++)
        ok &= fprintf(out, "stroke = %s\n", strokes[i]) > 0;
    if (png != NULL)
        ok &= fprintf(out, "png = %s\n", png) > 0;
    if (afile_commit(out, ok, tmp, path) != 0) {
        fprintf(stderr, "%s: cannot write the targets file: %s\n", path, strerror(errno));
        return LUX_EXIT_DEVICE;
    }
    return 0;
}

typedef struct paint_args { /* the command line, checked */
    const char *venue, *viewn, *targets, *look, *png, *name;
    const char *strokes_txt[LP_PAINT_MAX_STROKES];
    int nstrokes;
    paint_stroke strokes[LP_PAINT_MAX_STROKES];
    char png_abs[PATH_MAX]; /* --png, made absolute for the targets file */
} paint_args;

/* Flags, strokes (also as plain words after the first: --stroke A B C, as DESIGN.md writes
   it), --name and --png; -1: go on, else the exit status. */
static int paint_flags(int argc, char **argv, paint_args *a)
{
    const lp_opt opts[] = {{"--view", .value = &a->viewn}, {"--targets", .value = &a->targets},
                           {"--look", .value = &a->look},  {"--png", .value = &a->png},
                           {"--name", .value = &a->name},
                           {"--stroke", .list = a->strokes_txt, .cap = LP_PAINT_MAX_STROKES,
                            .count = &a->nstrokes}};
    const char *pos[1 + LP_PAINT_MAX_STROKES];
    int rc = lp_args("paint", argc, argv, opts, sizeof opts / sizeof opts[0], pos,
                     1 + LP_PAINT_MAX_STROKES, usage);
    if (rc >= 0)
        return rc;
    a->venue = pos[0];
    for (int k = 1; k <= LP_PAINT_MAX_STROKES && pos[k] != NULL; k++) {
        if (a->nstrokes == LP_PAINT_MAX_STROKES) {
            fprintf(stderr, "luxpaint paint: at most %d strokes per call\n",
                    LP_PAINT_MAX_STROKES);
            return LUX_EXIT_USAGE;
        }
        a->strokes_txt[a->nstrokes++] = pos[k];
    }
    if (a->venue == NULL || a->viewn == NULL || a->targets == NULL ||
        (a->nstrokes == 0) == (a->png == NULL))
        return lp_usage_error(usage);
    lux_diag d = {0};
    for (int i = 0; i < a->nstrokes; i++) {
        if (paint_parse_stroke(a->strokes_txt[i], &a->strokes[i], &d) != LUX_OK) {
            fprintf(stderr, "luxpaint paint: --stroke: %s\n", d.msg);
            return LUX_EXIT_INPUT;
        }
    }
    const char *name = a->name;
    if (name != NULL && (strchr(name, ']') || strchr(name, '\n') || !name[0])) {
        fprintf(stderr, "luxpaint paint: --name '%s' cannot be a section name\n", name);
        return LUX_EXIT_INPUT;
    }
    if (a->png != NULL) {
        if (realpath(a->png, a->png_abs) == NULL) {
            fprintf(stderr, "%s: cannot open: %s\n", a->png, strerror(errno));
            return LUX_EXIT_INPUT;
        }
        if (strlen(a->png_abs) >= LUX_TEXT_MAX) { /* png = FILE of a targets file */
            fprintf(stderr, "luxpaint paint: --png: %s is longer than the %d bytes a "
                            "[paint] section holds\n", a->png_abs, LUX_TEXT_MAX - 1);
            return LUX_EXIT_INPUT;
        }
    }
    return -1;
}

typedef struct paint_bufs { /* the arena's arrays for one painting */
    double *levels;
    float *E;
    lux_painter *pt; /* the engine's: grid, workspace, state */
    lux_engine *e;   /* engine_paint_section paints through it */
} paint_bufs;

/* The arrays, the caches' lookup grid and the painter's workspace from the arena; 0 or
   the exit status. */
static int paint_bufs_take(lux_engine *e, const char *venue, paint_bufs *b)
{
    b->e = e;
    const lux_venue *v = &e->venue;
    const uint32_t n = v->ncaches;
    size_t bytes;
    void *mem = engine_block(e, "paint arrays", &bytes);
    lux_arena arena, *a = &arena;
    arena_init(a, mem, bytes, 0);
    if (arena_array(a, v->nlum ? v->nlum : 1, sizeof *b->levels, (void **)&b->levels) !=
            LUX_OK ||
        arena_array(a, (size_t)v->nchannels * n + 1, sizeof *b->E, (void **)&b->E) !=
            LUX_OK ||
        (b->pt = engine_painter(e)) == NULL) {
        fprintf(stderr, "%s: arena too small for painting\n", venue);
        return LUX_EXIT_BUDGET;
    }
    return 0;
}

/* Paint the strokes (or the image) over the look, then append the [paint] section to the
   targets file and print what it touched; 0 or the exit status. */
static int paint_run(const lux_venue *v, paint_args *a, paint_bufs *b, rpaint_ctx *P)
{
    const uint32_t n = v->ncaches;
    int rc = lp_levels(v, a->look, 0.0, b->levels);
    if (rc != 0)
        return rc;
    lux_diag d = {0};
    looks_light(v, b->levels, b->E);
    painter_reset(b->pt, v, NULL); /* importance v everywhere, nothing painted */
    looks_photometric(v, b->E, b->pt->st.E); /* from the look's light */
    paint_state st = b->pt->st;
    paint_env env = rpaint_env(P, &b->pt->work, &b->pt->grid, NULL);
    paint_section sec = {.strokes = a->strokes, .nstrokes = (uint32_t)a->nstrokes};
    snprintf(sec.view, sizeof sec.view, "%s", a->viewn);
    size_t pn = a->png != NULL ? strlen(a->png_abs) : 0;
    if (pn > 0 && pn < sizeof sec.image) /* paint_flags refused longer ones */
        memcpy(sec.image, a->png_abs, pn + 1);
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    lux_status s = engine_paint_section(b->e, &env, &sec, &st, &d);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (s != LUX_OK) {
        fprintf(stderr, "luxpaint paint: view %s: %s\n", a->viewn, d.msg);
        return lux_exit_code(s);
    }
    uint32_t touched = 0;
    for (uint32_t i = 0; i < n; i++)
        touched += st.painted[i];
    char auto_name[LUX_NAME_MAX + 16];
    const char *name = a->name;
    if (name == NULL) {
        snprintf(auto_name, sizeof auto_name, "%s.%03d", a->viewn,
                 count_paint_sections(a->targets) + 1);
        name = auto_name;
    }
    rc = append_section(a->targets, name, a->viewn, a->strokes_txt, a->nstrokes,
                        a->png ? a->png_abs : NULL);
    if (rc == 0)
        printf("section %s\nstrokes %d\ncaches %u\ntime_ms %.1f\n", name,
               a->png ? 1 : a->nstrokes, touched,
               (double)(t1.tv_sec - t0.tv_sec) * 1e3 + (double)(t1.tv_nsec - t0.tv_nsec) / 1e6);
    return rc;
}

int lp_cmd_paint(int argc, char **argv)
{
    paint_args a;
    memset(&a, 0, sizeof a);
    int rc = paint_flags(argc, argv, &a);
    if (rc >= 0)
        return rc;
    lux_diag d = {0};
    lux_engine e;
    paint_need need = {0, a.png != NULL, 0, 0};
    for (int i = 0; i < a.nstrokes; i++)
        need.rmax = a.strokes[i].r > need.rmax ? a.strokes[i].r : need.rmax;
    if (a.png != NULL) { /* its size first: memory is sized by it, and a wrong size is bad
                            input whatever the budget */
        size_t sb = png_scratch_bytes(VIEW_MAX_SIDE);
        png_scratch sc = {malloc(sb), sb, 0};
        lux_status ps =
            sc.base ? png_read_size(a.png_abs, &need.iw, &need.ih, &sc, &d) : LUX_ENOMEM;
        free(sc.base);
        if (ps != LUX_OK) {
            fprintf(stderr, "luxpaint paint: %s\n", d.msg);
            return lux_exit_code(ps);
        }
    }
    engine_opts eo = {.no_solver = 1, .reserve = paint_reserve, .reserve_u = &need,
                      .painter = 1};
    if ((rc = lp_start(&e, a.venue, &eo)) != 0)
        return rc;
    const lux_venue *v = &e.venue;
    const lux_view *view;
    lux_status s = view_find(v, a.viewn, &view, &d);
    if (s != LUX_OK) {
        engine_stop(&e);
        return lp_report_diag(a.venue, &d, s);
    }
    uint32_t w, h, n = v->ncaches;
    view_size(view, &w, &h);
    if (a.png != NULL && (need.iw != w || need.ih != h)) {
        fprintf(stderr, "luxpaint paint: %s: image is %ux%u, view %s is %ux%u\n", a.png,
                need.iw, need.ih, a.viewn, w, h);
        engine_stop(&e);
        return LUX_EXIT_INPUT;
    }
    paint_bufs b;
    if ((rc = paint_bufs_take(&e, a.venue, &b)) != 0) {
        engine_stop(&e);
        return rc;
    }
    uint32_t rows = held_rows(&need, h);
    size_t rbytes = rnd_gbuffer_workspace_bytes(w, h, n);
    size_t pbytes = rpaint_bytes(w, rows, a.png != NULL);
    size_t rcap;
    void *rmem = engine_block(&e, "renderer", &rcap);
    if (rbytes + pbytes > rcap) { /* a view larger than the header said */
        fprintf(stderr, "%s: the start-up arena has no room for %zu more bytes\n", a.venue,
                rbytes + pbytes);
        engine_stop(&e);
        return LUX_EXIT_BUDGET;
    }
    rnd_ctx *R = NULL;
    rpaint_ctx P;
    s = rnd_open_gbuffer(&R, w, h, n, rmem, rbytes, &d);
    if (s == LUX_OK)
        s = rpaint_init(&P, R, w, rows, a.png != NULL, (char *)rmem + rbytes, pbytes, &d);
    if (s != LUX_OK) {
        fprintf(stderr, "luxpaint paint: %s\n", d.msg);
        rnd_close(R);
        engine_stop(&e);
        return lux_exit_code(s);
    }
    rc = paint_run(v, &a, &b, &P);
    rnd_close(R);
    engine_stop(&e);
    return rc;
}
