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
#include "../core/paint.h"
#include "../core/view.h"
#include "../render/rnd.h"
#include "../render/rpaint.h"
#include "lp_rt.h"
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

/* Everything paint takes beyond the venue, in the same arena; the G-buffer at the size of
 * the painted image, or of the largest view of the venue. */
static size_t paint_extra(const lpv_info *in, void *u)
{
    const paint_need *q = u;
    uint32_t w = q->image ? q->iw : in->view_w, h = q->image ? q->ih : in->view_h;
    size_t n = in->ncaches, m = (size_t)in->nchannels * n;
    return arena_need(in->nlum * sizeof(double), 16) + arena_need(m * sizeof(float), 16) +
           3 * arena_need(n * sizeof(float), 16) + arena_need((5 * n + 65) * 4, 16) +
           paint_workspace_bytes(in->ncaches, PAINT_MAX_SAMPLES) + 64 +
           arena_need(rnd_gbuffer_workspace_bytes(w, h, in->ncaches) +
                          rpaint_bytes(w, held_rows(q, h), q->image),
                      16);
}

static int count_paint_sections(const char *path)
{
    FILE *f = fopen(path, "r");
    if (f == NULL)
        return 0;
    char line[512];
    int n = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        const char *p = line;
        while (*p == ' ' || *p == '\t')
            p++;
        if (strncmp(p, "[paint ", 7) == 0)
            n++;
    }
    fclose(f);
    return n;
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

int lp_cmd_paint(int argc, char **argv)
{
    const char *venue = NULL, *viewn = NULL, *targets = NULL, *look = NULL, *png = NULL,
               *name = NULL;
    const char *strokes_txt[LP_PAINT_MAX_STROKES];
    int nstrokes = 0;
    const lp_opt opts[] = {{"--view", .value = &viewn}, {"--targets", .value = &targets},
                           {"--look", .value = &look},  {"--png", .value = &png},
                           {"--name", .value = &name},
                           {"--stroke", .list = strokes_txt, .cap = LP_PAINT_MAX_STROKES,
                            .count = &nstrokes}};
    /* strokes also as plain words after the first (--stroke A B C, as DESIGN.md writes it) */
    const char *pos[1 + LP_PAINT_MAX_STROKES];
    int rc = lp_args("paint", argc, argv, opts, sizeof opts / sizeof opts[0], pos,
                     1 + LP_PAINT_MAX_STROKES, usage);
    if (rc >= 0)
        return rc;
    venue = pos[0];
    for (int k = 1; k <= LP_PAINT_MAX_STROKES && pos[k] != NULL; k++) {
        if (nstrokes == LP_PAINT_MAX_STROKES) {
            fprintf(stderr, "luxpaint paint: at most %d strokes per call\n",
                    LP_PAINT_MAX_STROKES);
            return LUX_EXIT_USAGE;
        }
        strokes_txt[nstrokes++] = pos[k];
    }
    if (venue == NULL || viewn == NULL || targets == NULL || (nstrokes == 0) == (png == NULL))
        return lp_usage_error(usage);
    paint_stroke strokes[LP_PAINT_MAX_STROKES];
    lux_diag d = {0};
    for (int i = 0; i < nstrokes; i++) {
        if (paint_parse_stroke(strokes_txt[i], &strokes[i], &d) != LUX_OK) {
            fprintf(stderr, "luxpaint paint: --stroke: %s\n", d.msg);
            return LUX_EXIT_INPUT;
        }
    }
    if (name != NULL && (strchr(name, ']') || strchr(name, '\n') || !name[0])) {
        fprintf(stderr, "luxpaint paint: --name '%s' cannot be a section name\n", name);
        return LUX_EXIT_INPUT;
    }
    char png_abs[PATH_MAX];
    if (png != NULL) {
        if (realpath(png, png_abs) == NULL) {
            fprintf(stderr, "%s: cannot open: %s\n", png, strerror(errno));
            return LUX_EXIT_INPUT;
        }
    }

    lprt r;
    paint_need need = {0, png != NULL, 0, 0};
    for (int i = 0; i < nstrokes; i++)
        need.rmax = strokes[i].r > need.rmax ? strokes[i].r : need.rmax;
    if (png != NULL) { /* its size first: memory is sized by it, and a wrong size is bad
                          input whatever the budget */
        size_t sb = png_scratch_bytes(VIEW_MAX_SIDE);
        png_scratch sc = {malloc(sb), sb, 0};
        lux_status ps =
            sc.base ? png_read_size(png_abs, &need.iw, &need.ih, &sc, &d) : LUX_ENOMEM;
        free(sc.base);
        if (ps != LUX_OK) {
            fprintf(stderr, "luxpaint paint: %s\n", d.msg);
            return lux_exit_code(ps);
        }
    }
    rc = lprt_open(&r, venue, paint_extra, &need);
    if (rc != 0)
        return rc;
    const lux_venue *v = &r.v;
    const lux_view *view;
    lux_status s = view_find(v, viewn, &view, &d);
    if (s != LUX_OK) {
        lprt_close(&r);
        return lprt_fail(venue, &d, s);
    }
    uint32_t w, h, n = v->ncaches;
    view_size(view, &w, &h);
    if (png != NULL && (need.iw != w || need.ih != h)) {
        fprintf(stderr, "luxpaint paint: %s: image is %ux%u, view %s is %ux%u\n", png,
                need.iw, need.ih, viewn, w, h);
        lprt_close(&r);
        return LUX_EXIT_INPUT;
    }
    double *levels;
    float *E, *Ey, *imp;
    uint8_t *painted;
    void *gmem, *wmem;
    size_t gbytes = interp_grid_bytes(v->caches, n);
    size_t wbytes = paint_workspace_bytes(n, PAINT_MAX_SAMPLES);
    interp_grid g;
    paint_work work;
    if (arena_array(&r.a, v->nlum ? v->nlum : 1, sizeof *levels, (void **)&levels) != LUX_OK ||
        arena_array(&r.a, (size_t)v->nchannels * n + 1, sizeof *E, (void **)&E) != LUX_OK ||
        arena_array(&r.a, n + 1, sizeof *Ey, (void **)&Ey) != LUX_OK ||
        arena_array(&r.a, n + 1, sizeof *imp, (void **)&imp) != LUX_OK ||
        arena_array(&r.a, n + 1, 1, (void **)&painted) != LUX_OK || gbytes == 0 ||
        arena_alloc(&r.a, gbytes, 16, &gmem) != LUX_OK ||
        interp_grid_build(&g, v->caches, n, gmem, gbytes) != LUX_OK ||
        interp_grid_owners(&g, v) != LUX_OK ||
        arena_alloc(&r.a, wbytes, 16, &wmem) != LUX_OK ||
        paint_work_init(&work, n, PAINT_MAX_SAMPLES, wmem, wbytes) != LUX_OK) {
        lprt_close(&r);
        fprintf(stderr, "%s: arena too small for painting\n", venue);
        return LUX_EXIT_BUDGET;
    }
    uint32_t rows = held_rows(&need, h);
    size_t rbytes = rnd_gbuffer_workspace_bytes(w, h, n);
    size_t pbytes = rpaint_bytes(w, rows, png != NULL);
    void *rmem;
    if ((rc = lprt_block(&r, rbytes + pbytes, &rmem)) != 0) {
        lprt_close(&r);
        return rc;
    }
    arena_seal(&r.a); /* start-up is over */
    rnd_ctx R;
    rpaint_ctx P;
    s = rnd_open_gbuffer(&R, w, h, n, rmem, rbytes, &d);
    if (s == LUX_OK)
        s = rpaint_init(&P, &R, w, rows, png != NULL, (char *)rmem + rbytes, pbytes, &d);
    if (s != LUX_OK) {
        fprintf(stderr, "luxpaint paint: %s\n", d.msg);
        rnd_close(&R);
        lprt_close(&r);
        return lux_exit_code(s);
    }
    rc = lprt_levels(&r, look, 0.0, levels);
    if (rc == 0) {
        lprt_light(v, levels, E);
        lprt_photometric(v, E, Ey);
        paint_opts o = paint_default_opts();
        for (uint32_t i = 0; i < n; i++) {
            imp[i] = (float)o.base_importance;
            painted[i] = 0;
        }
        paint_state st = {n, Ey, imp, painted};
        paint_env env = rpaint_env(&P, &work, &g, &o);
        paint_section sec = {.view = viewn, .strokes = strokes, .nstrokes = (uint32_t)nstrokes,
                             .image = png ? png_abs : NULL};
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        s = paint_apply(&env, v, &sec, &st, &d);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        if (s != LUX_OK) {
            fprintf(stderr, "luxpaint paint: view %s: %s\n", viewn, d.msg);
            rc = lux_exit_code(s);
        } else {
            uint32_t touched = 0;
            for (uint32_t i = 0; i < n; i++)
                touched += painted[i];
            char auto_name[LUX_NAME_MAX + 16];
            if (name == NULL) {
                snprintf(auto_name, sizeof auto_name, "%s.%03d", viewn,
                         count_paint_sections(targets) + 1);
                name = auto_name;
            }
            rc = append_section(targets, name, viewn, strokes_txt, nstrokes,
                                png ? png_abs : NULL);
            if (rc == 0)
                printf("section %s\nstrokes %d\ncaches %u\ntime_ms %.1f\n", name,
                       png ? 1 : nstrokes, touched,
                       (double)(t1.tv_sec - t0.tv_sec) * 1e3 +
                           (double)(t1.tv_nsec - t0.tv_nsec) / 1e6);
        }
    }
    rnd_close(&R);
    lprt_close(&r);
    return rc;
}
