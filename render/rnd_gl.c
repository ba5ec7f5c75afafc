/* The renderer's GL side: the OSMesa context, render targets, buffers and programs, the
 * venue's upload, read-back, and the context's accessors (render/rnd.h). The workspace
 * block is carved here, the context at its front. */
#define GL_GLEXT_PROTOTYPES 1
#include "rnd_int.h"

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../core/arena.h"
#include "../core/interp.h"
#include "../core/parts.h"
#include "../core/vec3.h"
#include "relight.h"

static size_t stage_floats_for(uint32_t ncaches)
{
    size_t a = (size_t)RND_STAGE_TRIS * RND_TRI_FLOATS, b = (size_t)ncaches * RND_INST_FLOATS;
    return a > b ? a : b;
}

static size_t tiles_for(uint32_t w, uint32_t h)
{
    return (size_t)((w + RND_TILE - 1) / RND_TILE) * ((h + RND_TILE - 1) / RND_TILE);
}

/* Room for the tile lists: 32 entries per tile plus 16 per cache covers views where a
 * cache's support spans a few tiles; closer views fall back to splatting. */
static size_t list_cap_for(uint32_t w, uint32_t h, uint32_t ncaches)
{
    return 32 * tiles_for(w, h) + 16 * (size_t)ncaches + 64;
}

uint32_t rnd_strip_rows(uint32_t h)
{
    return h < RND_STRIP ? h : RND_STRIP;
}

/* The pieces of the workspace, in carving order, the context first; a G-buffer-only
 * context (for painting) keeps no frame buffers. */
#define RND_PIECES 12
static void pieces(uint32_t w, uint32_t h, uint32_t ncaches, int gbuffer_only,
                   size_t sz[RND_PIECES])
{
    size_t px = (size_t)w * h, f = gbuffer_only ? 0 : 1;
    sz[0] = sizeof(struct rnd_ctx);                             /* the context */
    sz[1] = f * (size_t)w * rnd_strip_rows(h) * 4 * sizeof(float); /* strip */
    sz[2] = f * px * sizeof(float);                             /* lum */
    sz[3] = f * px;                                             /* mask */
    sz[4] = f * px * 3;                                         /* rgb */
    sz[5] = stage_floats_for(ncaches) * sizeof(float);          /* stage */
    sz[6] = png_scratch_bytes(w);                               /* png */
    sz[7] = f * 2 * tiles_for(w, h) * sizeof(uint32_t);         /* tile table */
    sz[8] = f * list_cap_for(w, h, ncaches) * sizeof(uint32_t); /* tile lists */
    sz[9] = f * (size_t)ncaches * sizeof(uint32_t) + 16;        /* tiles per cache */
    sz[10] = f * 12 * tiles_for(w, h) * sizeof(float);          /* tile bounds */
    sz[11] = f * (size_t)ncaches * sizeof(double);              /* caches' safe reach */
}

static size_t pieces_bytes(uint32_t w, uint32_t h, uint32_t ncaches, int gbuffer_only)
{
    size_t sz[RND_PIECES], n = 0;
    pieces(w, h, ncaches, gbuffer_only, sz);
    for (int i = 0; i < RND_PIECES; i++)
        n += arena_need(sz[i] ? sz[i] : 1, 16);
    return n;
}

size_t rnd_workspace_bytes(uint32_t w, uint32_t h, uint32_t ncaches)
{
    return pieces_bytes(w, h, ncaches, 0);
}

size_t rnd_gbuffer_workspace_bytes(uint32_t w, uint32_t h, uint32_t ncaches)
{
    return pieces_bytes(w, h, ncaches, 1);
}

lux_status rnd_gl_check(const char *pass, lux_diag *d)
{
    GLenum e = glGetError();
    if (e == GL_NO_ERROR)
        return LUX_OK;
    while (glGetError() != GL_NO_ERROR) {
    }
    return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "GL error 0x%04x in %s", (unsigned)e, pass);
}

static lux_status compile(GLenum kind, const char *src, GLuint *out, lux_diag *d)
{
    GLuint s = glCreateShader(kind);
    glShaderSource(s, 1, &src, NULL);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[200] = "";
        glGetShaderInfoLog(s, (GLsizei)sizeof log, NULL, log);
        glDeleteShader(s);
        for (char *c = log; *c; c++)
            if (*c == '\n')
                *c = ' ';
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "GL shader does not compile: %s", log);
    }
    *out = s;
    return LUX_OK;
}

static lux_status program(const char *vs, const char *fs, GLuint *out, lux_diag *d)
{
    GLuint v, f;
    lux_status st = compile(GL_VERTEX_SHADER, vs, &v, d);
    if (st != LUX_OK)
        return st;
    st = compile(GL_FRAGMENT_SHADER, fs, &f, d);
    if (st != LUX_OK) {
        glDeleteShader(v);
        return st;
    }
    GLuint p = glCreateProgram();
    glAttachShader(p, v);
    glAttachShader(p, f);
    glLinkProgram(p);
    glDeleteShader(v);
    glDeleteShader(f);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        glDeleteProgram(p);
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "GL program does not link");
    }
    *out = p;
    return LUX_OK;
}

lux_status rnd_gl_program(const char *vs, const char *fs, unsigned *out, lux_diag *d)
{
    return program(vs, fs, out, d);
}

static GLuint float_tex(uint32_t w, uint32_t h)
{
    GLuint t;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, (GLsizei)w, (GLsizei)h, 0, GL_RGBA, GL_FLOAT,
                 NULL);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    return t;
}

static lux_status fbo_complete(const char *what, lux_diag *d)
{
    GLenum s = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (s != GL_FRAMEBUFFER_COMPLETE)
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL,
                            "float render targets (GL_RGBA32F) unsupported: %s framebuffer "
                            "status 0x%04x",
                            what, (unsigned)s);
    return LUX_OK;
}

static lux_status make_targets(rnd_ctx *r, lux_diag *d)
{
    GLsizei w = (GLsizei)r->cap_w, h = (GLsizei)r->cap_h;
    r->tex_pos = float_tex(r->cap_w, r->cap_h);
    r->tex_nrm = float_tex(r->cap_w, r->cap_h);
    r->tex_rho = float_tex(r->cap_w, r->cap_h);
    r->tex_acc = float_tex(r->cap_w, r->cap_h);
    r->tex_out = float_tex(r->cap_w, r->cap_h);
    glGenRenderbuffers(1, &r->rb_depth);
    glBindRenderbuffer(GL_RENDERBUFFER, r->rb_depth);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);

    glGenFramebuffers(1, &r->fbo_g);
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_g);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, r->tex_pos, 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, r->tex_nrm, 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT2, GL_TEXTURE_2D, r->tex_rho, 0);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                              r->rb_depth);
    static const GLenum three[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1,
                                    GL_COLOR_ATTACHMENT2};
    glDrawBuffers(3, three);
    lux_status st = fbo_complete("G-buffer", d);
    if (st != LUX_OK)
        return st;

    glGenFramebuffers(1, &r->fbo_acc);
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_acc);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, r->tex_acc, 0);
    if ((st = fbo_complete("accumulation", d)) != LUX_OK)
        return st;

    glGenFramebuffers(1, &r->fbo_out);
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_out);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, r->tex_out, 0);
    /* the error image of one-pass error mode (tiled) goes to the second attachment */
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, r->tex_acc, 0);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                              r->rb_depth);
    if ((st = fbo_complete("output", d)) != LUX_OK)
        return st;

    uint32_t tx = (r->cap_w + RND_TILE - 1) / RND_TILE, ty = (r->cap_h + RND_TILE - 1) / RND_TILE;
    glGenFramebuffers(1, &r->fbo_bounds);
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_bounds);
    for (int i = 0; i < 3; i++) {
        r->tex_bounds[i] = float_tex(tx, ty);
        glFramebufferTexture2D(GL_FRAMEBUFFER, (GLenum)(GL_COLOR_ATTACHMENT0 + i), GL_TEXTURE_2D,
                               r->tex_bounds[i], 0);
    }
    glDrawBuffers(3, three);
    if ((st = fbo_complete("tile bounds", d)) != LUX_OK)
        return st;
    return rnd_gl_check("render target set-up", d);
}

static lux_status make_geometry(rnd_ctx *r, lux_diag *d)
{
    glGenVertexArrays(1, &r->vao_empty);
    glGenVertexArrays(1, &r->vao_tri);
    glGenBuffers(1, &r->vbo_tri);
    glBindVertexArray(r->vao_tri);
    glBindBuffer(GL_ARRAY_BUFFER, r->vbo_tri);
    GLsizei stride = 10 * sizeof(float);
    for (GLuint k = 0; k < 4; k++) {
        glEnableVertexAttribArray(k);
        glVertexAttribPointer(k, k < 3 ? 3 : 1, GL_FLOAT, GL_FALSE, stride,
                              (const void *)(uintptr_t)(k * 3 * sizeof(float)));
    }

    /* the unit cube, 12 triangles counter-clockwise seen from outside */
    static const float cube[36 * 3] = {
        -1, -1, 1,  1, -1, 1,  1, 1, 1,    -1, -1, 1,  1, 1, 1,  -1, 1, 1,    /* +z */
        1, -1, -1,  -1, -1, -1,  -1, 1, -1,  1, -1, -1,  -1, 1, -1,  1, 1, -1, /* -z */
        1, -1, 1,  1, -1, -1,  1, 1, -1,    1, -1, 1,  1, 1, -1,  1, 1, 1,     /* +x */
        -1, -1, -1,  -1, -1, 1,  -1, 1, 1,  -1, -1, -1,  -1, 1, 1,  -1, 1, -1, /* -x */
        -1, 1, 1,  1, 1, 1,  1, 1, -1,      -1, 1, 1,  1, 1, -1,  -1, 1, -1,   /* +y */
        -1, -1, -1,  1, -1, -1,  1, -1, 1,  -1, -1, -1,  1, -1, 1,  -1, -1, 1, /* -y */
    };
    glGenVertexArrays(1, &r->vao_splat);
    glGenBuffers(1, &r->vbo_quad);
    glGenBuffers(1, &r->vbo_inst);
    glGenBuffers(1, &r->vbo_val);
    glBindVertexArray(r->vao_splat);
    glBindBuffer(GL_ARRAY_BUFFER, r->vbo_quad);
    glBufferData(GL_ARRAY_BUFFER, sizeof cube, cube, GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, NULL);
    glBindBuffer(GL_ARRAY_BUFFER, r->vbo_inst);
    glBufferData(GL_ARRAY_BUFFER,
                 (GLsizeiptr)((size_t)r->ncaches_cap * RND_INST_FLOATS * sizeof(float) + 48),
                 NULL, GL_STATIC_DRAW);
    static const GLuint inst_loc[3] = {1, 2, 4}; /* centre and radius, normal, reach */
    for (GLuint k = 0; k < 3; k++) {
        glEnableVertexAttribArray(inst_loc[k]);
        glVertexAttribPointer(inst_loc[k], 4, GL_FLOAT, GL_FALSE, RND_INST_FLOATS * sizeof(float),
                              (const void *)(uintptr_t)(k * 4 * sizeof(float)));
        glVertexAttribDivisor(inst_loc[k], 1);
    }
    glBindBuffer(GL_ARRAY_BUFFER, r->vbo_val);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)((size_t)r->ncaches_cap * 4 * sizeof(float) + 16),
                 NULL, GL_DYNAMIC_DRAW);
    glEnableVertexAttribArray(3);
    glVertexAttribPointer(3, 4, GL_FLOAT, GL_FALSE, 0, NULL);
    glVertexAttribDivisor(3, 1);
    glBindVertexArray(0);

    /* texture buffers for tiled shading: the tile table, and the lists with each entry's
       cache data inline (3 RGBA32F texels: centre and radius, normal and value 0,
       values 1 and 2), written through a mapping each frame */
    GLint maxtb = 0;
    glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &maxtb);
    /* softpipe (Mesa 22) reports 65536 texels but reads those from 32768 on as zero
       (found by test_render_frame); stay below that there */
    const char *ren = (const char *)glGetString(GL_RENDERER);
    if (ren != NULL && strstr(ren, "softpipe") != NULL && maxtb > 32768)
        maxtb = 32768;
    if ((size_t)r->list_cap * RND_ENTRY_TEXELS > (size_t)maxtb)
        r->list_cap = (uint32_t)maxtb / RND_ENTRY_TEXELS;
    /* Small tiles shade fewer candidates per pixel but need longer lists: with a small
       texel limit, double the tile side (a quarter of the tiles, about a third of the
       entries). */
    r->tile = maxtb < (1 << 20) ? 2 * RND_TILE : RND_TILE;
    size_t ntiles = tiles_for(r->cap_w, r->cap_h);
    glGenBuffers(1, &r->buf_tiles);
    glBindBuffer(GL_TEXTURE_BUFFER, r->buf_tiles);
    glBufferData(GL_TEXTURE_BUFFER, (GLsizeiptr)(2 * ntiles * sizeof(uint32_t) + 16), NULL,
                 GL_DYNAMIC_DRAW);
    glGenTextures(1, &r->tex_tiles);
    glBindTexture(GL_TEXTURE_BUFFER, r->tex_tiles);
    glTexBuffer(GL_TEXTURE_BUFFER, GL_RG32UI, r->buf_tiles);
    glGenBuffers(1, &r->buf_list);
    glBindBuffer(GL_TEXTURE_BUFFER, r->buf_list);
    glBufferData(GL_TEXTURE_BUFFER,
                 (GLsizeiptr)((size_t)r->list_cap * RND_ENTRY_TEXELS * 4 * sizeof(float) + 64),
                 NULL, GL_STREAM_DRAW);
    glGenTextures(1, &r->tex_list);
    glBindTexture(GL_TEXTURE_BUFFER, r->tex_list);
    glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, r->buf_list);
    glBindTexture(GL_TEXTURE_BUFFER, 0);
    glBindBuffer(GL_TEXTURE_BUFFER, 0);
    return rnd_gl_check("buffer set-up", d);
}

static void set_sampler(GLuint prog, const char *name, GLint unit)
{
    glUniform1i(glGetUniformLocation(prog, name), unit);
}

static lux_status open_ctx(rnd_ctx **out, uint32_t w, uint32_t h, uint32_t ncaches,
                           void *mem, size_t bytes, int gbuffer_only, lux_diag *d)
{
    *out = NULL;
    if (w == 0 || h == 0 || w > VIEW_MAX_SIDE || h > VIEW_MAX_SIDE)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "image size %ux%u must be 1..%u per side",
                            w, h, VIEW_MAX_SIDE);
    lux_arena a;
    arena_init(&a, mem, bytes, 0);
    void *p[RND_PIECES];
    size_t sz[RND_PIECES];
    pieces(w, h, ncaches, gbuffer_only, sz);
    size_t list_cap = gbuffer_only ? 0 : list_cap_for(w, h, ncaches);
    for (int i = 0; i < RND_PIECES; i++) {
        if (arena_alloc(&a, sz[i] ? sz[i] : 1, 16, &p[i]) != LUX_OK)
            return lux_diag_set(d, LUX_ENOMEM, 0, NULL,
                                "render workspace: %zu bytes given, %zu needed", bytes,
                                pieces_bytes(w, h, ncaches, gbuffer_only));
    }
    rnd_ctx *r = p[0];
    memset(r, 0, sizeof *r);
    r->stage_floats = stage_floats_for(ncaches);
    r->gbuffer_only = gbuffer_only;
    r->strip = p[1];
    r->lum = p[2];
    r->mask = p[3];
    r->rgb = p[4];
    r->stage = p[5];
    r->png.base = p[6];
    r->png.cap = sz[6];
    r->tile_tab = p[7];
    r->list = p[8];
    r->ccount = p[9];
    r->bounds = p[10];
    r->reach_safe = gbuffer_only ? NULL : p[11];
    r->list_cap = (uint32_t)list_cap;
    r->w = r->cap_w = w;
    r->h = r->cap_h = h;
    r->ncaches_cap = ncaches;

    static const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0,
                                  OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                                  OSMESA_CONTEXT_MAJOR_VERSION, 3,
                                  OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    OSMesaContext ctx = OSMesaCreateContextAttribs(attribs, NULL);
    if (ctx == NULL)
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL,
                            "OSMesa cannot create an OpenGL 3.3 core context");
    r->gl = ctx;
    if (!OSMesaMakeCurrent(ctx, r->osbuf, GL_UNSIGNED_BYTE, 1, 1)) {
        rnd_close(r);
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "OSMesa cannot make the context current");
    }
    const char *ver = (const char *)glGetString(GL_VERSION);
    const char *ren = (const char *)glGetString(GL_RENDERER);
    snprintf(r->gl_version, sizeof r->gl_version, "%s; %s", ver ? ver : "?", ren ? ren : "?");
    int major = 0, minor = 0;
    if (ver == NULL || sscanf(ver, "%d.%d", &major, &minor) != 2 ||
        major * 10 + minor < 33) {
        rnd_close(r);
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "OpenGL 3.3 needed, the driver offers %s",
                            r->gl_version);
    }
    GLint maxtex = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxtex);
    if ((GLint)w > maxtex || (GLint)h > maxtex) {
        rnd_close(r);
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "image size %ux%u exceeds the driver's %d",
                            w, h, (int)maxtex);
    }
    lux_status st = make_targets(r, d);
    if (st == LUX_OK)
        st = make_geometry(r, d);
    if (st == LUX_OK)
        st = program(rnd_vs_g, rnd_fs_g, &r->prog_g, d);
    if (st == LUX_OK)
        st = program(rnd_vs_splat, rnd_fs_splat, &r->prog_splat, d);
    if (st == LUX_OK)
        st = program(rnd_vs_full, rnd_fs_resolve, &r->prog_resolve, d);
    if (st == LUX_OK)
        st = program(rnd_vs_dots, rnd_fs_dots, &r->prog_dots, d);
    if (st == LUX_OK)
        st = program(rnd_vs_full, rnd_fs_tiled, &r->prog_tiled, d);
    if (st == LUX_OK)
        st = program(rnd_vs_full, rnd_fs_bounds, &r->prog_bounds, d);
    if (st != LUX_OK) {
        rnd_close(r);
        return st;
    }
    glUseProgram(r->prog_splat);
    set_sampler(r->prog_splat, "u_pos", 0);
    set_sampler(r->prog_splat, "u_nrm", 1);
    glUniform1f(glGetUniformLocation(r->prog_splat, "u_sigma"), (float)INTERP_SIGMA);
    glUniform1f(glGetUniformLocation(r->prog_splat, "u_stranger"), (float)RND_STRANGER);
    glUseProgram(r->prog_resolve);
    set_sampler(r->prog_resolve, "u_pos", 0);
    set_sampler(r->prog_resolve, "u_nrm", 1);
    set_sampler(r->prog_resolve, "u_rho", 2);
    set_sampler(r->prog_resolve, "u_acc", 3);
    glUseProgram(r->prog_tiled);
    set_sampler(r->prog_tiled, "u_pos", 0);
    set_sampler(r->prog_tiled, "u_nrm", 1);
    set_sampler(r->prog_tiled, "u_rho", 2);
    set_sampler(r->prog_tiled, "u_tiles", 4);
    set_sampler(r->prog_tiled, "u_list", 5);
    glUniform1f(glGetUniformLocation(r->prog_tiled, "u_sigma"), (float)INTERP_SIGMA);
    glUseProgram(r->prog_bounds);
    set_sampler(r->prog_bounds, "u_pos", 0);
    set_sampler(r->prog_bounds, "u_nrm", 1);
    glUseProgram(0);
    st = rnd_gl_check("program set-up", d);
    if (st != LUX_OK) {
        rnd_close(r);
        return st;
    }
    r->list_cap_max = r->list_cap;
    *out = r;
    return LUX_OK;
}

lux_status rnd_open(rnd_ctx **out, uint32_t w, uint32_t h, uint32_t ncaches, void *mem,
                    size_t bytes, lux_diag *d)
{
    return open_ctx(out, w, h, ncaches, mem, bytes, 0, d);
}

lux_status rnd_open_gbuffer(rnd_ctx **out, uint32_t w, uint32_t h, uint32_t ncaches,
                            void *mem, size_t bytes, lux_diag *d)
{
    return open_ctx(out, w, h, ncaches, mem, bytes, 1, d);
}

void rnd_close(rnd_ctx *r)
{
    if (r != NULL && r->gl != NULL) {
        OSMesaDestroyContext((OSMesaContext)r->gl);
        r->gl = NULL;
    }
}

static void grow_box(rnd_ctx *r, const float p[3], double pad)
{
    for (int k = 0; k < 3; k++) {
        if (p[k] - pad < r->lo[k])
            r->lo[k] = p[k] - pad;
        if (p[k] + pad > r->hi[k])
            r->hi[k] = p[k] + pad;
    }
}

lux_status rnd_set_venue(rnd_ctx *r, const lux_venue *v, lux_diag *d)
{
    if (v->ncaches > r->ncaches_cap)
        return lux_diag_set(d, LUX_ERANGE, 0, NULL,
                            "venue has %u caches, the renderer was sized for %u", v->ncaches,
                            r->ncaches_cap);
    r->venue = v;
    for (int k = 0; k < 3; k++) {
        r->lo[k] = INFINITY;
        r->hi[k] = -INFINITY;
    }
    /* Triangles, expanded to flat-shaded vertices, uploaded in chunks of the stage. */
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, r->vbo_tri);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)((size_t)v->ntris * RND_TRI_FLOATS * sizeof(float)),
                 NULL, GL_STATIC_DRAW);
    size_t done = 0, fill = 0;
    uint32_t kept = 0;
    for (uint32_t t = 0; t < v->ntris; t++) {
        const float *q[3];
        for (int k = 0; k < 3; k++)
            q[k] = v->verts + 3 * (size_t)v->tris[3 * (size_t)t + (size_t)k];
        double e1[3], e2[3], n[3];
        for (int k = 0; k < 3; k++) {
            e1[k] = (double)q[1][k] - q[0][k];
            e2[k] = (double)q[2][k] - q[0][k];
        }
        cross3(e1, e2, n);
        if (!(unit3(n) > 0))
            continue; /* degenerate: covers no pixel */
        const float *rho = v->surfaces[v->tri_surface[t]].rho;
        float *o = r->stage + fill;
        for (int k = 0; k < 3; k++) {
            for (int c = 0; c < 3; c++) {
                o[10 * k + c] = q[k][c];
                o[10 * k + 3 + c] = (float)n[c];
                o[10 * k + 6 + c] = rho[c];
            }
            o[10 * k + 9] = (float)parts_tri_key(v, t);
            grow_box(r, q[k], 0);
        }
        fill += RND_TRI_FLOATS;
        kept++;
        if (fill + RND_TRI_FLOATS > r->stage_floats || t + 1 == v->ntris) {
            glBufferSubData(GL_ARRAY_BUFFER, (GLintptr)(done * sizeof(float)),
                            (GLsizeiptr)(fill * sizeof(float)), r->stage);
            done += fill;
            fill = 0;
        }
    }
    if (fill > 0)
        glBufferSubData(GL_ARRAY_BUFFER, (GLintptr)(done * sizeof(float)),
                        (GLsizeiptr)(fill * sizeof(float)), r->stage);
    r->ntri_verts = 3 * kept;

    /* Caches: centre and radius, normal and surface, reach. */
    for (uint32_t i = 0; i < v->ncaches; i++) {
        const lux_cache *c = &v->caches[i];
        float *o = r->stage + RND_INST_FLOATS * (size_t)i;
        const uint8_t *rb = v->cache_reach ? v->cache_reach + (size_t)i * LUX_REACH_DIRS : NULL;
        rnd_reach_pack(rb, o + 8);
        if (r->reach_safe != NULL)
            r->reach_safe[i] = interp_reach_safe(c, rb);
        o[0] = c->p[0];
        o[1] = c->p[1];
        o[2] = c->p[2];
        o[3] = c->r;
        o[4] = c->n[0];
        o[5] = c->n[1];
        o[6] = c->n[2];
        o[7] = (float)parts_cache_key(v, i);
        grow_box(r, c->p, (double)c->r);
    }
    glBindBuffer(GL_ARRAY_BUFFER, r->vbo_inst);
    if (v->ncaches > 0)
        glBufferSubData(GL_ARRAY_BUFFER, 0,
                        (GLsizeiptr)((size_t)v->ncaches * RND_INST_FLOATS * sizeof(float)), r->stage);
    r->ncaches = v->ncaches;
    if (!(r->lo[0] <= r->hi[0])) {
        for (int k = 0; k < 3; k++) {
            r->lo[k] = -1;
            r->hi[k] = 1;
        }
    }
    return rnd_gl_check("venue upload", d);
}

/* Reading back */

lux_status rnd_read_rows(rnd_ctx *r, unsigned fbo, unsigned attachment, uint32_t y0,
                         uint32_t rows, float *dst, lux_diag *d)
{
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    glReadBuffer(attachment);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, (GLint)y0, (GLsizei)r->w, (GLsizei)rows, GL_RGBA, GL_FLOAT, dst);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    return rnd_gl_check("read-back", d);
}

void rnd_read_strip(rnd_ctx *r, uint32_t y0, uint32_t n)
{
    glBindFramebuffer(GL_READ_FRAMEBUFFER, r->fbo_out);
    glReadBuffer((GLenum)(GL_COLOR_ATTACHMENT0 + r->out_att));
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, (GLint)y0, (GLsizei)r->w, (GLsizei)n, GL_RGBA, GL_FLOAT, r->strip);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
}

int rnd_pixel(rnd_ctx *r, uint32_t x, uint32_t y, float rgba[4])
{
    if (r->relit && r->relight)
        return rlt_pixel(r->relight, x, y, rgba);
    if (x >= r->w || y >= r->h)
        return 0;
    glBindFramebuffer(GL_READ_FRAMEBUFFER, r->fbo_out);
    glReadBuffer((GLenum)(GL_COLOR_ATTACHMENT0 + r->out_att));
    glReadPixels((GLint)x, (GLint)y, 1, 1, GL_RGBA, GL_FLOAT, rgba);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    return glGetError() == GL_NO_ERROR && rgba[3] > 0.5f;
}

int rnd_probe(rnd_ctx *r, uint32_t x, uint32_t y, float pos[3], float nrm[3])
{
    if (x >= r->w || y >= r->h)
        return 0;
    float p[4] = {0, 0, 0, 0}, n[4] = {0, 0, 0, 0};
    glBindFramebuffer(GL_READ_FRAMEBUFFER, r->fbo_g);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels((GLint)x, (GLint)y, 1, 1, GL_RGBA, GL_FLOAT, p);
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels((GLint)x, (GLint)y, 1, 1, GL_RGBA, GL_FLOAT, n);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    for (int k = 0; k < 3; k++) {
        pos[k] = p[k];
        nrm[k] = n[k];
    }
    return glGetError() == GL_NO_ERROR && p[3] == 1.0f;
}

/* Accessors */
uint32_t rnd_width(const rnd_ctx *r)
{
    return r->w;
}

uint32_t rnd_height(const rnd_ctx *r)
{
    return r->h;
}

const float *rnd_lum(const rnd_ctx *r)
{
    return r->gbuffer_only ? NULL : r->lum;
}

const uint8_t *rnd_mask(const rnd_ctx *r)
{
    return r->gbuffer_only ? NULL : r->mask;
}

uint8_t *rnd_rgb(rnd_ctx *r)
{
    return r->gbuffer_only ? NULL : r->rgb;
}

const tm_params *rnd_tonemap(const rnd_ctx *r)
{
    return &r->tm;
}

const char *rnd_gl_version(const rnd_ctx *r)
{
    return r->gl_version;
}

const lux_venue *rnd_venue(const rnd_ctx *r)
{
    return r->venue;
}

png_scratch *rnd_png(rnd_ctx *r)
{
    return &r->png;
}

int rnd_relit(const rnd_ctx *r)
{
    return r->relit;
}

rnd_stats rnd_stats_of(const rnd_ctx *r)
{
    rnd_stats s = {.tiled = r->last_tiled, .tile = r->tile, .frame_tile = r->frame_tile,
                   .tiles_x = r->tiles_x, .tiles_y = r->tiles_y, .list_cap = r->list_cap,
                   .list_used = r->list_used, .list_raw = r->list_raw,
                   .ms_gbuffer = r->ms_gbuffer, .ms_shade = r->ms_shade, .ms_post = r->ms_post};
    return s;
}

void rnd_force_splat(rnd_ctx *r, int on)
{
    r->force_splat = on;
}

void rnd_set_list_cap(rnd_ctx *r, uint32_t cap)
{
    r->list_cap = cap < r->list_cap_max ? cap : r->list_cap_max;
}

void rnd_set_relight(rnd_ctx *r, struct rlt_ctx *L)
{
    r->relight = L;
}

