/* Painting light onto a view: the thesis' illumination brush (section 3.3), stroke
 * relighting with a similarity term on outgoing radiance (3.3.3, eq. 3.18-3.27).
 *
 * Painted pixels are carried to 3-D through the view's G-buffer (world position, normal,
 * reflectance per pixel, as render/rnd.h's rnd_gbuffer reads it back). Each painted pixel s
 * with reflectance rho_s > 0 is a sample with target luminance t_s (cd/m^2); the caches C
 * whose weight reaches some sample (interp_weight > 0) are the caches "under" the stroke.
 * Their new illuminances p (lux) minimise
 *     sum_s ( sum_c phi_sc p_c - t_s )^2 + lambda sum_{c in C} (rho_c/pi)^2 (p_c - p_old_c)^2
 * subject to p >= 0, with phi_sc = (rho_s / pi) w_sc / sum_c' w_sc' (normalised weights),
 * i.e. the painted luminance is fitted while each touched cache's own outgoing radiance
 * rho_c p_c / pi stays close to what it was (the thesis' similarity rows phi'_{c'c'} =
 * rho_c'). lambda = 1 weighs one cache's old radiance like one painted pixel.
 * p_old is the current light (state->E, from the look the painter starts from, then from
 * earlier strokes); the solution replaces it for the caches in C, which also get
 * importance 1; every other cache's importance decays as w := (1 - delta) v + delta w
 * (the thesis' importance history, 3.4.5, once per stroke; v and delta default to
 * table 5.1's 0.05 and 0.9, core/targets.h).
 * Illuminance here is photometric (lux): in a three-channel venue the caller passes the
 * luminance of the channels (0.2126 R + 0.7152 G + 0.0722 B) and rho is the luminance of
 * the reflectance. The solve is a Jacobi-preconditioned conjugate gradient on the normal
 * equations, with an active set for p >= 0 (bounded iterations). No allocation: the
 * caller hands in a block of paint_workspace_bytes(). */
#ifndef LUX_PAINT_H
#define LUX_PAINT_H

#include <stddef.h>
#include <stdint.h>

#include "interp.h"
#include "status.h"
#include "venue.h"
#include "limits.h"
#include "stroke.h"
#include "targets.h"

typedef struct paint_gbuf {     /* rows [y0, y0 + rows) of a view's G-buffer, row 0 at the top */
    uint32_t w, h;              /* the view's size, pixels */
    const float *pos;           /* (size 4*w*rows) world xyz; .w = 1 where a surface is;
                                   pixel (x, y) at 4*((y - y0)*w + x) */
    const float *nrm;           /* (size 4*w*rows) unit normal of the side facing the eye,
                                   w: the surface's owner (lux_surface.owner, float) */
    const float *rho;           /* (size 4*w*rows) reflectance rgb */
    uint32_t y0, rows;          /* rows held (rows 0: all h rows, y0 0); pixels outside them
                                   count as not painted */
    /* appended: the camera, for the renderer's third step (interp_at_seen): a pixel no
       cache of its side reaches takes the caches facing the eye */
    float eye[3];
    uint32_t has_eye;           /* 0: no third step */
    /* appended: where each pixel's blend of the caches is known already (a relighting
       cache of the view, render/relight.h), reach gives it and pos/nrm are not read for
       the weights (pos .w and rho still say which pixels are painted, and with what rho) */
    const struct paint_reach_src *reach; /* NULL: from pos and nrm through the grid */
} paint_gbuf;

/* The caches reaching pixel (x, y) (row 0 at the top) and their weights (any positive
 * scale: they are normalised per pixel): their count, or PAINT_MAX_REACH + 1 when more
 * reach it. idx and w have room for PAINT_MAX_REACH. */
typedef struct paint_reach_src {
    uint32_t (*at)(const void *ctx, uint32_t x, uint32_t y, uint32_t *idx, double *w);
    const void *ctx;
} paint_reach_src;

/* The caches and weights that paint_stroke_apply uses at held pixel (x, y) of gb: gb->reach
 * when given, else the grid's three steps from the G-buffer. Returns their count, or
 * PAINT_MAX_REACH + 1 when more reach it (idx, w: room for PAINT_MAX_REACH). */
uint32_t paint_reach(const interp_grid *g, const paint_gbuf *gb, uint32_t x, uint32_t y,
                     uint32_t *idx, double *w);

typedef struct paint_opts {
    double lambda;              /* similarity weight (default 1) */
    double base_importance;     /* v: importance of never-painted caches (default
                                   TGT_V_DEFAULT, 0.05: core/targets.h, thesis table 5.1) */
    double history;             /* delta in [0, 1] (default TGT_DELTA_DEFAULT, 0.9; 1 = no
                                   decay) */
    uint32_t max_samples;       /* 0: PAINT_MAX_SAMPLES; at most what the work was sized for */
} paint_opts;

/* Defaults above: v and delta are the thesis' (core/targets.h, the one place they live). */
paint_opts paint_default_opts(void);

typedef struct paint_state {    /* the painter's running state, caller-owned */
    uint32_t ncaches;
    float *E;                   /* (size ncaches) current photometric illuminance, lux */
    float *importance;          /* (size ncaches) */
    uint8_t *painted;           /* (size ncaches) 1 once a stroke set the cache's target */
} paint_state;

typedef struct paint_result {
    uint32_t samples;           /* painted pixels used */
    uint32_t caches;            /* caches under the stroke (|C|) */
    uint32_t iterations;        /* CG iterations, all active-set rounds */
    double rms_before, rms_after; /* RMS of (painted luminance - target) over samples, cd/m^2 */
} paint_result;

typedef struct paint_work {     /* scratch, carved from the caller's block */
    uint32_t ncaches, max_samples;
    int32_t *local;             /* (size ncaches) cache -> column in C, or -1 */
    uint32_t *cols;             /* (size ncaches) column -> cache */
    uint32_t *spix;             /* (size max_samples) pixel of each sample */
    float *st, *srho;           /* (size max_samples) target and rho_s/pi of each sample */
    uint32_t *rowp;             /* (size max_samples+1) CSR row pointers of phi */
    uint32_t *ci;               /* (size max_samples*PAINT_MAX_REACH) column indices */
    float *cv;                  /* (size max_samples*PAINT_MAX_REACH) phi values */
    double *vec;                /* (size 9*ncaches) CG vectors */
    uint8_t *fixed;             /* (size ncaches) active set: 1 = held at 0 */
} paint_work;

/* Bytes of the block paint_work_init needs. */
size_t paint_workspace_bytes(uint32_t ncaches, uint32_t max_samples);

/* Carve the work arrays. Errors: LUX_ENOMEM (block too small). */
lux_status paint_work_init(paint_work *wk, uint32_t ncaches, uint32_t max_samples, void *mem,
                           size_t bytes);

/* Relight under one stroke. g indexes the venue's caches. Errors (state unchanged):
 * LUX_EINVAL (stroke outside the view, negative or non-finite values, a stroke that
 * covers no lit-able surface), LUX_ERANGE (more than PAINT_MAX_REACH caches reach a
 * point). */
lux_status paint_stroke_apply(paint_work *wk, const interp_grid *g, const paint_gbuf *gb,
                              const paint_stroke *s, const paint_opts *o, paint_state *st,
                              paint_result *res, lux_diag *d);

/* The G-buffer rows [*y0, *y0 + *rows) stroke s's disc spans in an image h rows high,
 * clamped to it; an off-image stroke still gets one row, so that paint_stroke_apply
 * reports it. */
void paint_stroke_rows(const paint_stroke *s, uint32_t h, uint32_t *y0, uint32_t *rows);

/* Relight under a painted image over the view (rgba, size 4*w*h, row 0 at the top):
 * pixels with alpha >= 128 are painted; their grey level (Rec. 709 luma of the sRGB
 * values) is luminance through the fixed exposure ev (core/tonemap.h,
 * tm_grey_to_luminance). One stroke for the purpose of importance history. Errors as
 * paint_stroke_apply. */
lux_status paint_image_apply(paint_work *wk, const interp_grid *g, const paint_gbuf *gb,
                             const uint8_t *rgba, double ev, const paint_opts *o,
                             paint_state *st, paint_result *res, lux_diag *d);

/* ---- Painting a section: its strokes, or its image, on a view of the venue. ----
 * The caller (solve's [paint] sections, `luxpaint paint`, serve's --targets file) parses,
 * then paints through the engine (core/engine.h engine_paint: each section through
 * engine_paint_section -> paint_apply, then paint_commit) with an environment: the
 * G-buffer and PNG reading live in render/ (which core cannot include), so they come in
 * as callbacks: render/rpaint.h provides both (rpaint_env()). Importance history advances
 * once per stroke. */
typedef lux_status (*paint_gbuf_fn)(void *ctx, const lux_venue *v, const lux_view *view,
                                    uint32_t y0, uint32_t rows, paint_gbuf *out,
                                    lux_diag *d);
typedef lux_status (*paint_image_fn)(void *ctx, const char *path, uint32_t w, uint32_t h,
                                     const uint8_t **rgba, lux_diag *d);

typedef struct paint_env {
    paint_gbuf_fn gbuf;         /* G-buffer rows [y0, y0+rows) of a view at its size
                                   (default 1280x720); may hold more rows than asked */
    paint_image_fn image;       /* read a w x h PNG as RGBA; wrong size is LUX_EFORMAT */
    void *ctx;                  /* passed to both */
    paint_work *work;
    const interp_grid *grid;    /* over v->caches */
    paint_opts opts;
    const char *dir;            /* where a relative image path starts (NULL or "": as
                                   written) */
} paint_env;

/* Apply a section's strokes (each with the G-buffer rows its disc spans), then its image
 * (all rows). Errors: LUX_EINVAL (unknown view, a painted
 * image with no exposure in the section or the view, bad stroke), LUX_EFORMAT (image of
 * the wrong size or unreadable), and the callbacks' errors. */
lux_status paint_apply(const paint_env *env, const lux_venue *v, const paint_section *sec,
                       paint_state *st, lux_diag *d);

/* After a targets file's sections are painted (core/engine.h engine_paint, each through
 * engine_paint_section): every painted cache of st becomes a white target of its new
 * illuminance with its importance from st, in t, except where l->later says a later
 * [target] or [caches] line set it (l NULL: none did). Errors: tgt_set_cache's, with
 * d->line the last section's header line and the message "painting gave cache C a bad
 * value". */
lux_status paint_commit(const paint_state *st, const paint_list *l, tgt_set *t, lux_diag *d);

/* ---- The painter: its core side in one block (the engine reserves it when
 * engine_opts.painter is set, core/engine.h engine_painter): the cache grid with its
 * owners, the relighting workspace, the light and importance it paints from, and the
 * [paint] sections a targets file holds. The G-buffer and PNG reading (paint_env's
 * callbacks, render/rpaint.h rpaint_env over p->work and p->grid) stay the caller's. */
typedef struct lux_painter {
    interp_grid grid;
    paint_work work;
    paint_state st;
    paint_list list;
} lux_painter;

/* Bytes of the block painter_init needs for ncaches caches (the struct included). */
uint64_t painter_bytes(uint32_t ncaches);

/* Carve the painter from mem (bytes from painter_bytes(v->ncaches)), build the grid over
 * v's caches and start it dark (painter_reset). Errors: LUX_ENOMEM (block too small),
 * LUX_ERANGE (a cache position the grid cannot hold). */
lux_status painter_init(lux_painter **out, const lux_venue *v, void *mem, size_t bytes);

/* Start over: the light is the photometric illuminance of rows (size nchannels *
 * ncaches, lux per channel; NULL: dark), importance v (TGT_V_DEFAULT) everywhere, nothing
 * painted, no sections. */
void painter_reset(lux_painter *p, const lux_venue *v, const double *rows);

/* Parse "X,Y,R,L" into a stroke. Errors: LUX_EINVAL (malformed, non-finite, R <= 0,
 * L < 0). */
lux_status paint_parse_stroke(const char *s, paint_stroke *out, lux_diag *d);

#endif
