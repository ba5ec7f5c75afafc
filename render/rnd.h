/* The preview renderer: deferred shading of the venue's caches through OSMesa (GL 3.3
 * core, float render targets), as in the thesis' section 4.2.
 *   pass 1  G-buffer: world position (w = 1 where a surface is hit), normal (the side of
 *           the triangle that faces the eye, whatever its winding; w the surface's owner),
 *           reflectance, from the preview triangles (flat);
 *   pass 2  every cache as a screen-space quad covering its radius; a fragment's weight is
 *           interp_weight_on (core/interp.h: only caches of the pixel's surface and side;
 *           cubic kernel, max(0, n_c . n_x)^2, squash sigma = 2), blended
 *           additively as (w * value, w) into an RGBA32F buffer;
 *   pass 3  normalise: lit L = rho * E / pi (cd/m^2, per RGB channel), error and importance
 *           value / w, albedo rho, caches normals (+ cache centres as dots, depth-tested).
 * Then read back, tone map (core/tonemap.h), luminaire markers coloured by level.
 * The OSMesa context is created once by rnd_open and kept (Mesa allocates internally); the
 * renderer's context and all of our buffers come from the caller's block of
 * rnd_workspace_bytes(). Image rows: row 0 is the top (core/view.h conventions). Not
 * thread-safe: one rnd_ctx per thread. The files: render/rnd_int.h. */
#ifndef LUX_RND_H
#define LUX_RND_H

#define RND_TILE 8   /* pixels per side of a shading tile */
#define RND_STRIP 64 /* image rows read back at a time */

#include <stddef.h>
#include <stdint.h>

#include "../core/status.h"
#include "../core/tonemap.h"
#include "../core/venue.h"
#include "../core/view.h"
#include "png.h"

typedef enum rnd_mode {
    RND_LIT = 0,        /* luminance rho E / pi, tone mapped */
    RND_ERROR = 1,      /* per-cache weighted target miss (cd/m^2), lit's tone mapping */
    RND_IMPORTANCE = 2, /* per-cache importance in [0, 1] as grey */
    RND_CACHES = 3,     /* surface normals as colour, cache centres as dots: yellow on
                           the side facing the eye, cyan on the far side */
    RND_ALBEDO = 4,     /* reflectance */
    RND_ISOLUX = 5      /* per-cache illuminance interpolated: rnd_lum holds lux (untone-
                           mapped); render/isolux.h paints the false colour */
} rnd_mode;

/* Parse "lit" | "error" | "importance" | "caches" | "albedo" | "isolux". Errors: LUX_EINVAL. */
lux_status rnd_mode_parse(const char *s, rnd_mode *m, lux_diag *d);

typedef struct rnd_frame {
    rnd_mode mode;
    const float *E;          /* (size nchannels*ncaches) illuminance, lux, laid out like
                                the rows of S: E[c*ncaches + i]; lit and error modes */
    const float *err;        /* (size ncaches) error mode: weighted miss, cd/m^2 */
    const float *importance; /* (size ncaches) importance mode */
    const double *levels;    /* (size nlum) luminaire levels for markers; NULL: none */
    int fixed_exposure;      /* 1: exposure ev; 0: Reinhard log-average key */
    double ev;
    const float *illum;      /* (size ncaches) isolux mode: photometric illuminance, lux */
    const double *direct_levels; /* lit mode with direct light attached (rdir_open): levels
                                    whose direct light is added per pixel (render/direct.h);
                                    E then holds the bounced part only. NULL: E is all the
                                    light */
} rnd_frame;

/* The renderer: private (render/rnd_int.h); rnd_open places it at the front of the
 * caller's block, so rnd_workspace_bytes counts it. */
typedef struct rnd_ctx rnd_ctx;


/* Bytes of the block rnd_open needs for a w x h image and up to ncaches caches. */
size_t rnd_workspace_bytes(uint32_t w, uint32_t h, uint32_t ncaches);

/* Bytes of the block rnd_open_gbuffer needs (no frame buffers: for painting). */
size_t rnd_gbuffer_workspace_bytes(uint32_t w, uint32_t h, uint32_t ncaches);

/* Create the GL context (3.3 core, RGBA32F colour targets checked) and the buffers, the
 * context itself at the front of mem; *out is the renderer, NULL on failure.
 * Errors: LUX_EDEVICE (no suitable GL: the diag says what is missing), LUX_ENOMEM (block
 * too small), LUX_EINVAL (zero or too large a size). */
lux_status rnd_open(rnd_ctx **out, uint32_t w, uint32_t h, uint32_t ncaches, void *mem,
                    size_t bytes, lux_diag *d);

/* The same for G-buffer read-back only (rnd_gbuffer, rnd_probe; rnd_render refuses). */
lux_status rnd_open_gbuffer(rnd_ctx **out, uint32_t w, uint32_t h, uint32_t ncaches,
                            void *mem, size_t bytes, lux_diag *d);

/* Upload v's preview triangles and caches (v must outlive the context's use of it).
 * Errors: LUX_ERANGE (more caches than rnd_open was sized for), LUX_EDEVICE (GL error). */
lux_status rnd_set_venue(rnd_ctx *r, const lux_venue *v, lux_diag *d);

/* Render one frame from cam (at most the size rnd_open was given): the output image (see
 * rnd_pixel), its luminance, coverage and 8-bit image (rnd_lum, rnd_mask, rnd_rgb). glGetError is checked after every pass. Errors: LUX_EINVAL (missing input
 * array for the mode, size mismatch), LUX_EDEVICE (a GL error, pass named in the diag). */
lux_status rnd_render(rnd_ctx *r, const view_cam *cam, const rnd_frame *f, lux_diag *d);

/* Run pass 1 only for cam and read rows [y0, y0 + rows) of the G-buffer back (rows 0: all;
 * each array 4*w*rows floats, row y0 first; any pointer may be NULL): pos.xyz world
 * position, pos.w 1 on a surface; nrm.xyz unit normal; rho.rgb reflectance. For painting
 * (core/paint.h). Errors: as rnd_render, LUX_EINVAL for rows beyond the image. */
lux_status rnd_gbuffer(rnd_ctx *r, const view_cam *cam, uint32_t y0, uint32_t rows,
                       float *pos, float *nrm, float *rho, lux_diag *d);

/* The output image of the last frame at pixel (x, y): linear RGB (cd/m^2 in lit and error
 * modes), alpha 1 on a surface. Returns 1 on a surface, 0 off it or out of the image. */
int rnd_pixel(rnd_ctx *r, uint32_t x, uint32_t y, float rgba[4]);

/* The G-buffer at pixel (x, y) of the last frame or G-buffer pass: world position and
 * normal. Returns 1 when a surface is there, 0 when not (or out of the image). */
int rnd_probe(rnd_ctx *r, uint32_t x, uint32_t y, float pos[3], float nrm[3]);

/* Write the last frame: a PNG of rnd_rgb, or, when path ends in ".pfm", rnd_lum as linear
 * luminance in cd/m^2. Atomic. Errors: LUX_EIO. */
lux_status rnd_write(rnd_ctx *r, const char *path, lux_diag *d);

/* Destroy the GL context (r NULL: nothing). The block stays the caller's. */
void rnd_close(rnd_ctx *r);

/* The last frame (or G-buffer pass): its size, and, after rnd_render, per pixel (row 0 the
 * top) its luminance (lit and error modes: cd/m^2; importance, isolux: the value; 0 off a
 * surface), coverage (1 on a surface) and tone-mapped 8-bit RGB, which overlays may draw
 * on before rnd_write (a G-buffer-only renderer has none: NULL). */
uint32_t rnd_width(const rnd_ctx *r);
uint32_t rnd_height(const rnd_ctx *r);
const float *rnd_lum(const rnd_ctx *r);
const uint8_t *rnd_mask(const rnd_ctx *r);
uint8_t *rnd_rgb(rnd_ctx *r);

/* Overlays on the last frame's 8-bit image (pixels outside it are skipped): a disc of
 * radius rad pixels around (cx, cy) in colour c, with a black ring of one pixel when
 * outline; the number n, digits 3 x 5 scaled by 2, white on a black box whose top left is
 * (x, y). The renderer draws its luminaire markers so; the plan view its fixtures. */
void rnd_disc(rnd_ctx *r, double cx, double cy, int rad, const uint8_t c[3], int outline);
void rnd_label(rnd_ctx *r, int x, int y, unsigned n);

/* The tone mapping the last frame used (op, ev, log_avg). */
const tm_params *rnd_tonemap(const rnd_ctx *r);

/* GL_VERSION and GL_RENDERER, for info lines. */
const char *rnd_gl_version(const rnd_ctx *r);

/* The venue rnd_set_venue was given (NULL before). */
const lux_venue *rnd_venue(const rnd_ctx *r);

/* The renderer's libpng/zlib memory, for PNG reads and encodes beside rnd_write. */
png_scratch *rnd_png(rnd_ctx *r);

/* 1 when the last frame came from the relighting cache (render/relight.h). */
int rnd_relit(const rnd_ctx *r);

/* How the last frame was made: shaded by tiles or splatted, the tile lists, wall-clock
 * phases (pass 1; passes 2-3 with read-back; tone mapping and markers). */
typedef struct rnd_stats {
    int tiled;                /* 1 when the last frame was shaded by tiles */
    uint32_t tile;            /* tile side the context bins with (RND_TILE or 2 RND_TILE) */
    uint32_t frame_tile;      /* tile side the last frame was binned with (tile, 2x, 4x) */
    uint32_t tiles_x, tiles_y;
    uint32_t list_cap;        /* list entries room (after the driver's limit) */
    uint32_t list_used;       /* entries the last frame's lists held */
    uint32_t list_raw;        /* entries before culling by tile bounds */
    double ms_gbuffer, ms_shade, ms_post;
} rnd_stats;
rnd_stats rnd_stats_of(const rnd_ctx *r);

/* Tests and benchmarks: always take the splatting path (on 1), or tile whenever the lists
 * fit (0, the default). */
void rnd_force_splat(rnd_ctx *r, int on);

/* Tests: room for the tile lists, at most what rnd_open gave (larger is clamped). */
void rnd_set_list_cap(rnd_ctx *r, uint32_t cap);

/* Attach a relighting cache (render/relight.h; rlt_open does) or detach it (NULL: every
 * frame the full way). */
struct rlt_ctx;
void rnd_set_relight(rnd_ctx *r, struct rlt_ctx *L);

#endif
