/* The renderer's frame: the passes (render/rnd.h), the tile lists (binned by rnd_bin.c,
 * uploaded here), luminance and tone mapping. GL state is set fully by each pass, so
 * passes can run in any order. */
#define GL_GLEXT_PROTOTYPES 1
#include "rnd_int.h"

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <string.h>
#include <time.h>

#include "direct.h"
#include "relight.h"

lux_status rnd_mode_parse(const char *s, rnd_mode *m, lux_diag *d)
{
    static const char *names[] = {"lit", "error", "importance", "caches", "albedo", "isolux"};
    for (int i = 0; i < 6; i++) {
        if (strcmp(s, names[i]) == 0) {
            *m = (rnd_mode)i;
            return LUX_OK;
        }
    }
    return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                        "unknown mode '%s' (lit, error, importance, caches, albedo, isolux)", s);
}

static double now_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e3 + (double)t.tv_nsec * 1e-6;
}

/* Near and far planes that hold the whole venue box as seen from the eye. */
static void depth_range(const rnd_ctx *r, const view_cam *cam, double *nearp, double *farp)
{
    double far = 0;
    for (int i = 0; i < 8; i++) {
        double z = 0;
        for (int k = 0; k < 3; k++) {
            double c = (i >> k & 1) ? r->hi[k] : r->lo[k];
            z += (c - cam->eye[k]) * cam->fwd[k];
        }
        if (z > far)
            far = z;
    }
    far = far * 1.01 + 1e-3;
    double near = far * 1e-4;
    if (near < 1e-3)
        near = 1e-3;
    if (far <= near * 2)
        far = near * 2;
    *nearp = near;
    *farp = far;
}

/* Pass 1; the normal written is the side of the triangle that faces the eye. */
static void pass_gbuffer(rnd_ctx *r, const view_cam *cam, const float vp[16])
{
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_g);
    glViewport(0, 0, (GLsizei)r->w, (GLsizei)r->h);
    glDisable(GL_BLEND);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_CULL_FACE);
    static const float zero[4] = {0, 0, 0, 0};
    for (int i = 0; i < 3; i++)
        glClearBufferfv(GL_COLOR, i, zero);
    glClear(GL_DEPTH_BUFFER_BIT);
    glUseProgram(r->prog_g);
    glUniformMatrix4fv(glGetUniformLocation(r->prog_g, "u_vp"), 1, GL_FALSE, vp);
    glUniform3f(glGetUniformLocation(r->prog_g, "u_eye"), (float)cam->eye[0],
                (float)cam->eye[1], (float)cam->eye[2]);
    const GLuint third[2] = {r->prog_tiled, r->prog_splat}; /* step 3: caches facing the eye */
    for (int i = 0; i < 2; i++) {
        glUseProgram(third[i]);
        glUniform3f(glGetUniformLocation(third[i], "u_eye"), (float)cam->eye[0],
                    (float)cam->eye[1], (float)cam->eye[2]);
    }
    glUseProgram(r->prog_g);
    glBindVertexArray(r->vao_tri);
    if (r->ntri_verts > 0)
        glDrawArrays(GL_TRIANGLES, 0, (GLsizei)r->ntri_verts);
}

static void bind_gtex(rnd_ctx *r)
{
    GLuint tex[4] = {r->tex_pos, r->tex_nrm, r->tex_rho, r->tex_acc};
    for (int i = 0; i < 4; i++) {
        glActiveTexture((GLenum)(GL_TEXTURE0 + i));
        glBindTexture(GL_TEXTURE_2D, tex[i]);
    }
    glActiveTexture(GL_TEXTURE0);
}

/* Splat every cache with per-cache values vals[4*i..] (rgb used). */
static void pass_splat(rnd_ctx *r, const float vp[16])
{
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_acc);
    glViewport(0, 0, (GLsizei)r->w, (GLsizei)r->h);
    static const float zero[4] = {0, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 0, zero);
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE);
    glBlendEquation(GL_FUNC_ADD);
    glUseProgram(r->prog_splat);
    glUniformMatrix4fv(glGetUniformLocation(r->prog_splat, "u_vp"), 1, GL_FALSE, vp);
    bind_gtex(r);
    /* The y-flipped projection turns outside-CCW faces clockwise on screen, so GL calls
     * them back faces: culling GL's back faces keeps the box's far faces. */
    glEnable(GL_CULL_FACE);
    glFrontFace(GL_CCW);
    glCullFace(GL_BACK);
    glBindVertexArray(r->vao_splat);
    if (r->ncaches > 0)
        glDrawArraysInstanced(GL_TRIANGLES, 0, 36, (GLsizei)r->ncaches);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
}

static void pass_resolve(rnd_ctx *r, int kind)
{
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_out);
    glViewport(0, 0, (GLsizei)r->w, (GLsizei)r->h);
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    glUseProgram(r->prog_resolve);
    glUniform1i(glGetUniformLocation(r->prog_resolve, "u_kind"), kind);
    bind_gtex(r);
    glBindVertexArray(r->vao_empty);
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

static void pass_dots(rnd_ctx *r, const view_cam *cam, const float vp[16])
{
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_out);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    glDepthMask(GL_FALSE);
    glEnable(GL_PROGRAM_POINT_SIZE);
    glUseProgram(r->prog_dots);
    glUniformMatrix4fv(glGetUniformLocation(r->prog_dots, "u_vp"), 1, GL_FALSE, vp);
    glUniform3f(glGetUniformLocation(r->prog_dots, "u_eye"), (float)cam->eye[0],
                (float)cam->eye[1], (float)cam->eye[2]);
    glBindVertexArray(r->vao_splat);
    glVertexAttribDivisor(1, 0);
    glVertexAttribDivisor(2, 0);
    if (r->ncaches > 0)
        glDrawArrays(GL_POINTS, 0, (GLsizei)r->ncaches);
    glVertexAttribDivisor(1, 1);
    glVertexAttribDivisor(2, 1);
    glDisable(GL_DEPTH_TEST);
}

/* Stage per-cache values: rgb from channel-major E (1 or 3 channels) or a scalar array,
 * and in the fourth slot err (NULL: 0). */
static void stage_values(rnd_ctx *r, const float *E, uint32_t nch, const float *scalar,
                         const float *err)
{
    uint32_t n = r->ncaches;
    for (uint32_t i = 0; i < n; i++) {
        float *o = r->stage + 4 * (size_t)i;
        for (uint32_t c = 0; c < 3; c++) {
            if (scalar != NULL)
                o[c] = scalar[i];
            else
                o[c] = E[(size_t)(nch == 3 ? c : 0) * n + i];
        }
        o[3] = err != NULL ? err[i] : 0.0f;
    }
}

/* Run the tile-bounds pass for tiles of side ts (tx x ty of them) and read it back. */
static void tile_bounds(rnd_ctx *r, uint32_t ts, uint32_t tx, uint32_t ty)
{
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_bounds);
    glViewport(0, 0, (GLsizei)tx, (GLsizei)ty);
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    glUseProgram(r->prog_bounds);
    glUniform1i(glGetUniformLocation(r->prog_bounds, "u_tile"), (GLint)ts);
    glUniform2i(glGetUniformLocation(r->prog_bounds, "u_size"), (GLint)r->w, (GLint)r->h);
    bind_gtex(r);
    glBindVertexArray(r->vao_empty);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    size_t nt = (size_t)tx * ty;
    glBindFramebuffer(GL_READ_FRAMEBUFFER, r->fbo_bounds);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    for (int i = 0; i < 3; i++) {
        glReadBuffer((GLenum)(GL_COLOR_ATTACHMENT0 + i));
        glReadPixels(0, 0, (GLsizei)tx, (GLsizei)ty, GL_RGBA, GL_FLOAT,
                     r->bounds + 4 * nt * (size_t)i);
    }
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
}

/* The binning job of this frame for tiles of side ts, over the context's arrays. */
static rnd_bins bins_of(rnd_ctx *r, const view_cam *cam, double near, uint32_t ts)
{
    rnd_bins b = {.cam = cam, .near = near, .ts = ts, .bounds = r->bounds,
                  .caches = r->venue->caches, .ncaches = r->ncaches, .cap = r->list_cap,
                  .tab = r->tile_tab, .list = r->list, .ccount = r->ccount,
                  .tx = r->tiles_x, .ty = r->tiles_y, .used = r->list_used,
                  .raw = r->list_raw};
    return b;
}

/* Bin the caches into tile lists (rnd_bin_lists, over the tile bounds read back first) and
 * upload the tile table. Returns 1 when they fit list_cap. */
static int bin_once(rnd_ctx *r, const view_cam *cam, double near)
{
    uint32_t ts = r->frame_tile;
    uint32_t tx = (r->w + ts - 1) / ts, ty = (r->h + ts - 1) / ts;
    size_t ntiles = (size_t)tx * ty;
    tile_bounds(r, ts, tx, ty);
    rnd_bins b = bins_of(r, cam, near, ts);
    if (!rnd_bin_lists(&b))
        return 0;
    r->tiles_x = b.tx;
    r->tiles_y = b.ty;
    r->list_used = b.used;
    r->list_raw = b.raw;
    glBindBuffer(GL_TEXTURE_BUFFER, r->buf_tiles);
    glBufferSubData(GL_TEXTURE_BUFFER, 0, (GLsizeiptr)(2 * ntiles * sizeof(uint32_t)),
                    r->tile_tab);
    glBindBuffer(GL_TEXTURE_BUFFER, 0);
    return 1;
}

/* Bin with the context's tile side; when the lists overflow, with tiles twice and four
 * times as large (fewer tiles, fewer entries); 0 when none fits (splat instead). */
static int bin_caches(rnd_ctx *r, const view_cam *cam, double near)
{
    if (r->force_splat || r->list_cap == 0)
        return 0;
    for (r->frame_tile = r->tile; r->frame_tile <= 4 * r->tile; r->frame_tile *= 2)
        if (bin_once(r, cam, near))
            return 1;
    return 0;
}

/* Write the list entries with the staged values: stride texels of 4 floats each. */
static lux_status write_entries(rnd_ctx *r, int stride, lux_diag *d)
{
    size_t bytes = (size_t)r->list_used * RND_ENTRY_TEXELS * 4 * sizeof(float);
    (void)stride; /* every entry is 4 texels: the third holds the cache's part, the fourth
                     its reach */
    if (bytes == 0)
        return LUX_OK;
    glBindBuffer(GL_TEXTURE_BUFFER, r->buf_list);
    /* No invalidation: llvmpipe would give the buffer fresh storage (and page faults) each
       frame; the map waits for the last frame's draw instead, which has finished. */
    float *m = glMapBufferRange(GL_TEXTURE_BUFFER, 0, (GLsizeiptr)bytes, GL_MAP_WRITE_BIT);
    if (m == NULL) {
        glBindBuffer(GL_TEXTURE_BUFFER, 0);
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "GL cannot map the tile lists");
    }
    rnd_bins b = bins_of(r, NULL, 0, r->frame_tile);
    rnd_bin_entries(&b, r->venue, r->stage, r->reach_safe, m);
    glUnmapBuffer(GL_TEXTURE_BUFFER);
    glBindBuffer(GL_TEXTURE_BUFFER, 0);
    return rnd_gl_check("tile list upload", d);
}

static void pass_tiled(rnd_ctx *r, int kind, int stride, int with_err)
{
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_out);
    glViewport(0, 0, (GLsizei)r->w, (GLsizei)r->h);
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    glUseProgram(r->prog_tiled);
    glUniform1i(glGetUniformLocation(r->prog_tiled, "u_kind"), kind == RESOLVE_LIT ? 0 : 1);
    glUniform1i(glGetUniformLocation(r->prog_tiled, "u_tiles_x"), (GLint)r->tiles_x);
    glUniform1i(glGetUniformLocation(r->prog_tiled, "u_stride"), stride);
    glUniform1i(glGetUniformLocation(r->prog_tiled, "u_tile"), (GLint)r->frame_tile);
    glUniform1i(glGetUniformLocation(r->prog_tiled, "u_err"), with_err);
    static const GLenum both[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glDrawBuffers(with_err ? 2 : 1, both);
    bind_gtex(r);
    GLuint tb[2] = {r->tex_tiles, r->tex_list};
    for (int i = 0; i < 2; i++) {
        glActiveTexture((GLenum)(GL_TEXTURE4 + i));
        glBindTexture(GL_TEXTURE_BUFFER, tb[i]);
    }
    glActiveTexture(GL_TEXTURE0);
    glBindVertexArray(r->vao_empty);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glDrawBuffers(1, both);
}

/* Weights and normalisation for the staged values: by tiles when the frame was binned
 * (with_err: the staged misses too, into the second output), else splatting then the
 * resolve pass. */
static lux_status shade(rnd_ctx *r, const float vp[16], int kind, int stride, int with_err,
                        lux_diag *d)
{
    lux_status st;
    if (r->last_tiled) {
        st = write_entries(r, stride, d);
        if (st == LUX_OK) {
            pass_tiled(r, kind, stride, with_err);
            st = rnd_gl_check("pass 2 (tiled cache shading)", d);
        }
    } else {
        glBindBuffer(GL_ARRAY_BUFFER, r->vbo_val);
        glBufferSubData(GL_ARRAY_BUFFER, 0,
                        (GLsizeiptr)((size_t)r->ncaches * 4 * sizeof(float)), r->stage);
        glBindBuffer(GL_ARRAY_BUFFER, 0);
        pass_splat(r, vp);
        st = rnd_gl_check("pass 2 (cache splatting)", d);
        if (st == LUX_OK) {
            pass_resolve(r, kind);
            st = rnd_gl_check("pass 3 (normalisation)", d);
        }
    }
    return st;
}

/* Luminance and coverage of the output image, strip by strip; returns the log-average
 * over covered pixels. */
static lux_status luminance_pass(rnd_ctx *r, double *log_avg, lux_diag *d)
{
    uint32_t rows = rnd_strip_rows(r->h);
    for (uint32_t y0 = 0; y0 < r->h; y0 += rows) {
        uint32_t k = r->h - y0 < rows ? r->h - y0 : rows;
        rnd_read_strip(r, y0, k);
        size_t base = (size_t)y0 * r->w, n = (size_t)k * r->w;
        for (size_t i = 0; i < n; i++) {
            const float *o = r->strip + 4 * i;
            uint8_t m = o[3] > 0.5f;
            r->mask[base + i] = m;
            r->lum[base + i] = m ? (float)tm_luminance(o) : 0.0f;
        }
    }
    if (log_avg != NULL)
        *log_avg = tm_log_average(r->lum, (size_t)r->w * r->h, 1, r->mask);
    return rnd_gl_check("read-back", d);
}

/* Tone map the output image into r->rgb, strip by strip. */
static lux_status map_pass(rnd_ctx *r, lux_diag *d)
{
    static const uint8_t bg[3] = {20, 20, 24};
    uint32_t rows = rnd_strip_rows(r->h);
    for (uint32_t y0 = 0; y0 < r->h; y0 += rows) {
        uint32_t k = r->h - y0 < rows ? r->h - y0 : rows;
        rnd_read_strip(r, y0, k);
        size_t base = (size_t)y0 * r->w;
        tm_map(&r->tm, r->strip, 4, r->mask + base, (size_t)k * r->w, bg, r->rgb + 3 * base);
    }
    return rnd_gl_check("read-back", d);
}

/* Tone mapping of a frame, as f asks. */
static void tm_setup(rnd_ctx *r, const rnd_frame *f)
{
    memset(&r->tm, 0, sizeof r->tm);
    r->tm.op = f->fixed_exposure ? TM_FIXED : TM_REINHARD;
    r->tm.ev = f->ev;
    r->tm.key = TM_KEY;
}

/* What every pass needs first: a venue, a camera that fits, the context current, and the
 * view-projection matrix with near and far planes that hold the venue. */
static lux_status frame_begin(rnd_ctx *r, const view_cam *cam, float vp[16], double *nearp,
                              lux_diag *d)
{
    if (r->venue == NULL)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "renderer has no venue");
    if (cam->w > r->cap_w || cam->h > r->cap_h)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                            "view is %ux%u, the renderer was sized for %ux%u", cam->w, cam->h,
                            r->cap_w, r->cap_h);
    r->w = cam->w;
    r->h = cam->h;
    if (!OSMesaMakeCurrent((OSMesaContext)r->gl, r->osbuf, GL_UNSIGNED_BYTE, 1, 1))
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "OSMesa cannot make the context current");
    double far;
    depth_range(r, cam, nearp, &far);
    view_gl_matrix(cam, *nearp, far, vp);
    return LUX_OK;
}

lux_status rnd_render(rnd_ctx *r, const view_cam *cam, const rnd_frame *f, lux_diag *d)
{
    const lux_venue *v = r->venue;
    if (r->gbuffer_only)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "renderer was opened for G-buffers only");
    if ((f->mode == RND_LIT || f->mode == RND_ERROR) && f->E == NULL)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "mode needs the illuminance of the look");
    if (f->mode == RND_ERROR && f->err == NULL)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "error mode needs targets");
    if (f->mode == RND_IMPORTANCE && f->importance == NULL)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "importance mode needs targets");
    if (f->mode == RND_ISOLUX && f->illum == NULL)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "isolux mode needs the illuminance");
    lux_status st;
    if (f->mode == RND_LIT && f->direct_levels != NULL && r->direct && r->relight) {
        int done = 0; /* a view the relighting cache holds: no GL pass */
        if (cam->w > r->cap_w || cam->h > r->cap_h)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "view is %ux%u, the renderer was "
                                "sized for %ux%u", cam->w, cam->h, r->cap_w, r->cap_h);
        tm_setup(r, f);
        st = rlt_frame(r->relight, cam, f, &done, d);
        if (st != LUX_OK || done) {
            if (st == LUX_OK)
                rnd_markers(r, cam, f);
            return st;
        }
    }
    r->relit = 0;
    double near;
    float vp[16];
    st = frame_begin(r, cam, vp, &near, d);
    if (st != LUX_OK)
        return st;
    double t0 = now_ms();
    pass_gbuffer(r, cam, vp);
    glFinish();
    double t1 = now_ms();
    r->ms_gbuffer = t1 - t0;
    st = rnd_gl_check("pass 1 (G-buffer)", d);
    if (st != LUX_OK)
        return st;
    r->out_att = 0;
    r->last_tiled = (f->mode == RND_LIT || f->mode == RND_ERROR || f->mode == RND_IMPORTANCE ||
                     f->mode == RND_ISOLUX) &&
                    bin_caches(r, cam, near);

    tm_setup(r, f);
    int tonemap = 1;
    switch (f->mode) {
    case RND_LIT:
    case RND_ERROR: {
        /* tiled error mode shades the look and its miss in one pass */
        int both = f->mode == RND_ERROR && r->last_tiled;
        stage_values(r, f->E, v->nchannels, NULL, both ? f->err : NULL);
        st = shade(r, vp, RESOLVE_LIT, both || v->nchannels == 3 ? 3 : 2, both, d);
        if (st == LUX_OK && f->mode == RND_LIT && f->direct_levels != NULL && r->direct)
            st = rdir_shade(r->direct, f->direct_levels, d); /* + rho/pi E_direct */
        if (st != LUX_OK)
            return st;
        st = luminance_pass(r, &r->tm.log_avg, d);
        if (st == LUX_OK && f->mode == RND_ERROR) { /* the error, in the lit tone mapping */
            if (both) {
                r->out_att = 1;
            } else {
                stage_values(r, NULL, 1, f->err, NULL);
                st = shade(r, vp, RESOLVE_RAW, 2, 0, d);
            }
            if (st == LUX_OK)
                st = luminance_pass(r, NULL, d);
        }
        break;
    }
    case RND_IMPORTANCE:
    case RND_ISOLUX: /* a scalar per cache, interpolated as is (lum = the value) */
        stage_values(r, NULL, 1, f->mode == RND_ISOLUX ? f->illum : f->importance, NULL);
        st = shade(r, vp, RESOLVE_RAW, 2, 0, d);
        tonemap = 0;
        break;
    case RND_CACHES:
    case RND_ALBEDO:
        pass_resolve(r, f->mode == RND_CACHES ? RESOLVE_NORMALS : RESOLVE_ALBEDO);
        st = rnd_gl_check("pass 3 (resolve)", d);
        if (st == LUX_OK && f->mode == RND_CACHES) {
            pass_dots(r, cam, vp);
            st = rnd_gl_check("cache dots", d);
        }
        tonemap = 0;
        break;
    default:
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "unknown render mode %d", (int)f->mode);
    }
    if (st != LUX_OK)
        return st;
    if (!tonemap) {
        r->tm.op = TM_IDENTITY;
        st = luminance_pass(r, NULL, d);
        if (st != LUX_OK)
            return st;
    }
    double t2 = now_ms();
    r->ms_shade = t2 - t1;
    st = map_pass(r, d);
    if (st != LUX_OK)
        return st;
    rnd_markers(r, cam, f);
    r->ms_post = now_ms() - t2;
    return LUX_OK;
}

lux_status rnd_gbuffer(rnd_ctx *r, const view_cam *cam, uint32_t y0, uint32_t rows,
                       float *pos, float *nrm, float *rho, lux_diag *d)
{
    double near;
    float vp[16];
    lux_status st = frame_begin(r, cam, vp, &near, d);
    if (st != LUX_OK)
        return st;
    pass_gbuffer(r, cam, vp);
    st = rnd_gl_check("pass 1 (G-buffer)", d);
    if (rows == 0)
        y0 = 0, rows = r->h;
    if (y0 >= r->h || rows > r->h - y0)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "G-buffer rows %u..%u beyond the %u-row image",
                            y0, y0 + rows, r->h);
    float *dst[3] = {pos, nrm, rho};
    for (int i = 0; i < 3 && st == LUX_OK; i++)
        if (dst[i] != NULL)
            st = rnd_read_rows(r, r->fbo_g, (GLenum)(GL_COLOR_ATTACHMENT0 + i), y0, rows, dst[i], d);
    return st;
}

lux_status rnd_write(rnd_ctx *r, const char *path, lux_diag *d)
{
    size_t len = strlen(path);
    if (len >= 4 && strcmp(path + len - 4, ".pfm") == 0)
        return pfm_write(path, r->w, r->h, r->lum, d);
    return png_write_rgb(path, r->w, r->h, r->rgb, &r->png, d);
}
