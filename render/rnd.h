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
 * The OSMesa context is created once by rnd_open and kept (Mesa allocates internally); all
 * of our buffers come from the caller's block of rnd_workspace_bytes(). Image rows: row 0
 * is the top (core/view.h conventions). Not thread-safe: one rnd_ctx per thread. */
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
    RND_ISOLUX = 5      /* per-cache illuminance interpolated: r->lum holds lux (untone-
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
    const double *direct_levels; /* lit mode with rnd_ctx.direct: levels whose direct light
                                    is added per pixel (render/direct.h); E then holds the
                                    bounced part only. NULL: E is all the light */
} rnd_frame;

typedef struct rnd_ctx {
    void *gl;                 /* OSMesaContext */
    uint32_t w, h, ncaches_cap;
    char gl_version[96];      /* GL_VERSION and GL_RENDERER, for info lines */
    /* GL objects */
    unsigned fbo_g, tex_pos, tex_nrm, tex_rho, rb_depth;
    unsigned fbo_acc, tex_acc, fbo_out, tex_out;
    unsigned prog_g, prog_splat, prog_resolve, prog_dots;
    unsigned vao_tri, vbo_tri, vao_splat, vbo_quad, vbo_inst, vbo_val, vao_empty;
    uint32_t ntri_verts, ncaches;
    const lux_venue *venue;   /* set by rnd_set_venue, not owned */
    double lo[3], hi[3];      /* bounding box of triangles and caches, m */
    /* our buffers (carved from the caller's block) */
    float *strip;             /* (size 4*w*RND_STRIP) read-back rows of the output image:
                                 lit/error linear RGB cd/m^2, other modes display values in
                                 [0,1]; alpha 1 where a surface is (rnd_pixel reads one) */
    float *lum;               /* (size w*h) luminance of out (lit/error), 0 off-surface */
    uint8_t *mask;            /* (size w*h) 1 where a surface is */
    uint8_t *rgb;             /* (size 3*w*h) the tone-mapped 8-bit image */
    float *stage;             /* (size stage_floats) upload staging */
    size_t stage_floats;
    png_scratch png;          /* libpng/zlib memory */
    tm_params tm;             /* tone mapping the last frame used */
    unsigned char osbuf[64];  /* OSMesa's own (unused) colour buffer, 1x1 */
    uint32_t cap_w, cap_h;    /* largest frame: the size rnd_open was given; w, h above
                                 are the last frame's (a view may be smaller) */
    /* Tiled shading (the fast path): caches binned per RND_TILE x RND_TILE screen tile by
       the projection of their support box, each pixel sums the weights of its tile's list.
       When the lists overflow list_cap, the frame falls back to splatting (pass 2). */
    unsigned prog_tiled, buf_tiles, tex_tiles, buf_list, tex_list;
    uint32_t tiles_x, tiles_y, list_cap, list_used;
    uint32_t *tile_tab;       /* (size 2*tiles) offset and count of each tile's list */
    uint32_t *list;           /* (size list_cap) tiles each cache reaches, cache by cache */
    uint32_t *ccount;         /* (size ncaches) how many of list each cache has */
    /* Tile bounds, from a reduction pass over the G-buffer: per tile the world box of its
       surface points (lo.w = covered pixels) and the cone of its normals (axis, cosine of
       the half-angle); a cache joins a tile's list only when its support can reach one of
       those points from the front. */
    unsigned prog_bounds, fbo_bounds, tex_bounds[3];
    float *bounds;            /* (size 12*tiles) lo[4 t], hi[4 t], cone[4 t] read back */
    double *reach_safe;       /* (size ncaches) interp_reach_safe of each cache; NULL in a
                                 G-buffer-only context */
    uint32_t list_raw;        /* list entries the last frame before culling by tile bounds */
    int force_splat;          /* tests: always take the splatting path */
    int last_tiled;           /* 1 when the last frame was shaded by tiles */
    unsigned out_att;         /* colour attachment of fbo_out holding the last image: 0, or
                                 1 (tex_acc) for error mode shaded by tiles */
    uint32_t tile;            /* tile side in use: RND_TILE, or 2 RND_TILE when the driver's
                                 buffer textures are small */
    int gbuffer_only;         /* opened by rnd_open_gbuffer */
    uint32_t frame_tile;      /* tile side the last frame was binned with (tile, 2x, 4x) */
    double ms_gbuffer, ms_shade, ms_post; /* last frame: pass 1; passes 2-3 with read-back;
                                             tone mapping and markers (wall clock) */
    struct rdir_ctx *direct;  /* per-pixel direct light (rdir_open attaches), or NULL */
    struct rlt_ctx *relight;  /* relighting cache for a fixed view (render/relight.h:
                                 rlt_open attaches), or NULL */
    int relit;                /* 1 when the last frame came from the relighting cache */
} rnd_ctx;

/* For render/direct.c: build a GL program, and check glGetError after a pass. */
lux_status rnd_gl_program(const char *vs, const char *fs, unsigned *out, lux_diag *d);
lux_status rnd_gl_check(const char *pass, lux_diag *d);

/* A cache's LUX_REACH_DIRS reach bytes (NULL: none) as the shaders read them: 3 bytes an
 * integer-valued float (exact in float), all -1 for none or all clear (factor 1). */
void rnd_reach_pack(const uint8_t *b, float o[4]);

/* Bytes of the block rnd_open needs for a w x h image and up to ncaches caches. */
size_t rnd_workspace_bytes(uint32_t w, uint32_t h, uint32_t ncaches);

/* Bytes of the block rnd_open_gbuffer needs (no frame buffers: for painting). */
size_t rnd_gbuffer_workspace_bytes(uint32_t w, uint32_t h, uint32_t ncaches);

/* Create the GL context (3.3 core, RGBA32F colour targets checked) and the buffers.
 * Errors: LUX_EDEVICE (no suitable GL: the diag says what is missing), LUX_ENOMEM (block
 * too small), LUX_EINVAL (zero or too large a size). */
lux_status rnd_open(rnd_ctx *r, uint32_t w, uint32_t h, uint32_t ncaches, void *mem,
                    size_t bytes, lux_diag *d);

/* The same for G-buffer read-back only (rnd_gbuffer, rnd_probe; rnd_render refuses). */
lux_status rnd_open_gbuffer(rnd_ctx *r, uint32_t w, uint32_t h, uint32_t ncaches, void *mem,
                            size_t bytes, lux_diag *d);

/* Upload v's preview triangles and caches (v must outlive the context's use of it).
 * Errors: LUX_ERANGE (more caches than rnd_open was sized for), LUX_EDEVICE (GL error). */
lux_status rnd_set_venue(rnd_ctx *r, const lux_venue *v, lux_diag *d);

/* Render one frame from cam (at most the size rnd_open was given) into r->out, r->lum, r->mask
 * and r->rgb. glGetError is checked after every pass. Errors: LUX_EINVAL (missing input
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

/* Write the last frame: a PNG of r->rgb, or, when path ends in ".pfm", r->lum as linear
 * luminance in cd/m^2. Atomic. Errors: LUX_EIO. */
lux_status rnd_write(rnd_ctx *r, const char *path, lux_diag *d);

/* Destroy the GL context. The block stays the caller's. */
void rnd_close(rnd_ctx *r);

#endif
