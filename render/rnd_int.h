/* The renderer's private parts, for the files of render/ only (callers use render/rnd.h's
 * functions): the context, and what its files share. They split along its seams:
 *   rnd_gl.c       the OSMesa context, targets, buffers, programs, venue upload, read-back,
 *                  the workspace and the accessors
 *   rnd_glsl.c     the GLSL sources, as data
 *   rnd_bin.c      tile binning of the caches, without GL (rnd_bin.h; tests/test_rnd_bin.c)
 *   rnd_frame.c    a frame's passes, tile list upload, luminance and tone mapping
 *   rnd_overlay.c  markers, discs and numbers on the 8-bit image (the plan view's too) */
#ifndef LUX_RND_INT_H
#define LUX_RND_INT_H

#include "rnd.h"
#include "rnd_bin.h"

#define RND_STAGE_TRIS 4096u /* triangles uploaded per chunk */
#define RND_TRI_FLOATS 30u   /* 3 vertices x (position, normal, reflectance, surface) */
#define RND_INST_FLOATS 12u  /* a cache's instance: centre, radius, normal, part, reach */
#define RND_STRANGER 1e-12   /* splatting: weight factor of another owner's cache, its
                                square that of a cache facing the eye only (the
                                tiled path sums those apart: interp_at_seen's steps; the
                                factor makes splatting agree with it to ~1e-6) */

/* What the resolve and tiled passes output (u_kind). */
enum { RESOLVE_LIT = 0, RESOLVE_RAW = 1, RESOLVE_ALBEDO = 2, RESOLVE_NORMALS = 3 };

struct rnd_ctx {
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
    uint32_t list_cap_max;    /* list_cap as rnd_open left it (rnd_set_list_cap's bound) */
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
};

/* The programs' sources (rnd_glsl.c). */
extern const char *const rnd_vs_g, *const rnd_fs_g;           /* pass 1, G-buffer */
extern const char *const rnd_vs_splat, *const rnd_fs_splat;   /* pass 2, splatting */
extern const char *const rnd_fs_tiled, *const rnd_fs_bounds;  /* tiled shading, tile bounds */
extern const char *const rnd_vs_full, *const rnd_fs_resolve;  /* full screen; pass 3 */
extern const char *const rnd_vs_dots, *const rnd_fs_dots;     /* cache centres */

/* Build a GL program, and check glGetError after a pass (rnd_gl.c; render/direct.c's too). */
lux_status rnd_gl_program(const char *vs, const char *fs, unsigned *out, lux_diag *d);
lux_status rnd_gl_check(const char *pass, lux_diag *d);

/* Rows read back at a time: the float image is never held whole. */
uint32_t rnd_strip_rows(uint32_t h);

/* Read rows [y0, y0 + rows) of framebuffer fbo's colour attachment (a GLenum) into dst
 * (4 floats a pixel); read rows [y0, y0 + n) of the output image into r->strip. */
lux_status rnd_read_rows(rnd_ctx *r, unsigned fbo, unsigned attachment, uint32_t y0,
                         uint32_t rows, float *dst, lux_diag *d);
void rnd_read_strip(rnd_ctx *r, uint32_t y0, uint32_t n);

/* Each luminaire's marker coloured by its level (f->levels NULL: none; rnd_overlay.c). */
void rnd_markers(rnd_ctx *r, const view_cam *cam, const rnd_frame *f);


#endif
