/* Deferred cache splatting through OSMesa; see rnd.h for the passes. GL state is set fully
 * by each pass, so passes can run in any order. */
#define GL_GLEXT_PROTOTYPES 1
#include "rnd_int.h"

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "../core/arena.h"
#include "../core/interp.h"
#include "../core/parts.h"
#include "../core/vec3.h"
#include "direct.h"
#include "relight.h"

#define RND_STAGE_TRIS 4096u /* triangles uploaded per chunk */
#define RND_TRI_FLOATS 30u   /* 3 vertices x (position, normal, reflectance, surface) */
#define RND_INST_FLOATS 12u  /* a cache's instance: centre, radius, normal, part, reach */
#define RND_ENTRY_TEXELS 4u  /* a tile list entry: 4 RGBA32F texels (fs_tiled) */
#define RND_STRANGER 1e-12   /* splatting: weight factor of another owner's cache, its
                                square that of a cache facing the eye only (the
                                tiled path sums those apart: interp_at_seen's steps; the
                                factor makes splatting agree with it to ~1e-6) */

enum { RESOLVE_LIT = 0, RESOLVE_RAW = 1, RESOLVE_ALBEDO = 2, RESOLVE_NORMALS = 3 };

#define RND_STR(a) #a
#define RND_XSTR(a) RND_STR(a)
_Static_assert(LUX_REACH_DIRS == 12, "the shaders pack 12 reach bytes, 3 a float, into a vec4");
/* interp_reach (core/interp.h) in GLSL: rb holds the cache's 12 reach bytes, 3 a float
 * (rnd_reach_pack), rb.x < 0 when the venue has none or nothing stops the cache. */
#define RND_REACH_GLSL \
    "float reach_f(vec3 p, float r, vec3 n, vec4 rb, vec3 x) {\n" \
    "  if (rb.x < 0.0) return 1.0;\n" \
    "  vec3 t1 = normalize(cross(n, abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));\n" \
    "  vec3 t2 = cross(n, t1), d = x - p; float a = dot(d, t1), b = dot(d, t2);\n" \
    "  float len = sqrt(a * a + b * b);\n" \
    "  if (!(len > 1e-9 * r)) return 1.0;\n" \
    "  const int K = " RND_XSTR(LUX_REACH_DIRS) "; const float st = 6.283185307179586 / float(K);\n" \
    "  const vec2 U[13] = vec2[13](vec2(1.0, 0.0), vec2(0.8660254, 0.5), vec2(0.5, 0.8660254),\n" \
    "    vec2(0.0, 1.0), vec2(-0.5, 0.8660254), vec2(-0.8660254, 0.5), vec2(-1.0, 0.0),\n" \
    "    vec2(-0.8660254, -0.5), vec2(-0.5, -0.8660254), vec2(0.0, -1.0), vec2(0.5, -0.8660254),\n" \
    "    vec2(0.8660254, -0.5), vec2(1.0, 0.0));\n" \
    "  float th = atan(b, a); if (th < 0.0) th += 6.283185307179586;\n" \
    "  int k0 = clamp(int(th / st), 0, K - 1), k1 = (k0 + 1) % K;\n" \
    "  vec2 u0 = U[k0], u1 = U[k0 + 1];\n" \
    "  float al = max(0.0, (a * u1.y - b * u1.x) * 2.0);\n" \
    "  float be = max(0.0, (b * u0.x - a * u0.y) * 2.0);\n" \
    "  uint b0 = (uint(rb[k0 / 3]) >> (8u * uint(k0 % 3))) & 255u;\n" \
    "  uint b1 = (uint(rb[k1 / 3]) >> (8u * uint(k1 % 3))) & 255u;\n" \
    "  float i0 = b0 == 255u ? 0.0 : 255.0 / ((float(b0) + 0.5) * r);\n" \
    "  float i1 = b1 == 255u ? 0.0 : 255.0 / ((float(b1) + 0.5) * r);\n" \
    "  float rho = al * i0 + be * i1;\n" \
    "  if (!(rho > 1.0)) return 1.0;\n" \
    "  float e = len * (1.0 - 1.0 / rho) / (" RND_XSTR(INTERP_REACH_SOFT) " * r);\n" \
    "  float g = e >= 1.0 ? 0.0 : 1.0 - (3.0 - 2.0 * e) * e * e;\n" \
    "  return " RND_XSTR(INTERP_REACH_FLOOR) " + (1.0 - " RND_XSTR(INTERP_REACH_FLOOR) ") * g;\n" \
    "}\n"

void rnd_reach_pack(const uint8_t *b, float o[4])
{
    int clear = 1; /* a cache nothing stops reads as one without reach: no work per pixel */
    for (int k = 0; b != NULL && k < LUX_REACH_DIRS; k++)
        clear &= b[k] == LUX_REACH_CLEAR;
    for (int j = 0; j < 4; j++)
        o[j] = clear ? -1.0f
                     : (float)((uint32_t)b[3 * j] | (uint32_t)b[3 * j + 1] << 8 |
                               (uint32_t)b[3 * j + 2] << 16);
}

static const char *vs_g =
    "#version 330 core\n"
    "layout(location=0) in vec3 a_p; layout(location=1) in vec3 a_n;\n"
    "layout(location=2) in vec3 a_rho; layout(location=3) in float a_sid;\n"
    "uniform mat4 u_vp;\n"
    "out vec3 v_p; flat out vec3 v_n; flat out vec3 v_rho; flat out float v_sid;\n"
    "void main() { v_p = a_p; v_n = a_n; v_rho = a_rho; v_sid = a_sid;\n"
    "  gl_Position = u_vp * vec4(a_p, 1.0); }\n";
static const char *fs_g =
    "#version 330 core\n"
    "in vec3 v_p; flat in vec3 v_n; flat in vec3 v_rho; flat in float v_sid;\n"
    "uniform vec3 u_eye;\n"
    "layout(location=0) out vec4 o_pos; layout(location=1) out vec4 o_nrm;\n"
    "layout(location=2) out vec4 o_rho;\n"
    "void main() { o_pos = vec4(v_p, 1.0);\n"
    "  o_nrm = vec4(dot(v_n, u_eye - v_p) < 0.0 ? -v_n : v_n, v_sid);\n"
    "  o_rho = vec4(v_rho, 1.0); }\n";

/* A cache's splat: the box that holds its kernel's support, half-extents r along two
 * tangents and r / (1 + sigma) along the normal (|d . n| (1 + sigma) <= |d + sigma (d . n) n|
 * < r inside the support). Only the box's far faces are drawn (front faces culled): they
 * cover the box's whole projection, also with the eye inside the box or a near face
 * clipped by the near plane, and each pixel once. */
static const char *vs_splat =
    "#version 330 core\n"
    "layout(location=0) in vec3 a_corner; layout(location=1) in vec4 a_pr;\n"
    "layout(location=2) in vec4 a_n; layout(location=3) in vec4 a_val;\n"
    "layout(location=4) in vec4 a_rb;\n"
    "uniform mat4 u_vp; uniform float u_sigma;\n"
    "flat out vec4 v_pr; flat out vec4 v_n; flat out vec3 v_val; flat out vec4 v_rb;\n"
    "void main() {\n"
    "  v_pr = a_pr; v_n = a_n; v_val = a_val.rgb; v_rb = a_rb;\n"
    "  vec3 n = a_n.xyz; float r = a_pr.w;\n"
    "  vec3 t1 = normalize(cross(n, abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));\n"
    "  vec3 t2 = cross(n, t1);\n"
    "  vec3 p = a_pr.xyz + 1.001 * r * (a_corner.x * t1 + a_corner.y * t2 +\n"
    "                                   a_corner.z / (1.0 + u_sigma) * n);\n"
    "  gl_Position = u_vp * vec4(p, 1.0);\n"
    "}\n";
static const char *fs_splat =
    "#version 330 core\n" RND_REACH_GLSL
    "uniform sampler2D u_pos; uniform sampler2D u_nrm; uniform float u_sigma;\n"
    "uniform float u_stranger; uniform vec3 u_eye;\n"
    "flat in vec4 v_pr; flat in vec4 v_n; flat in vec3 v_val; flat in vec4 v_rb;\n"
    "out vec4 o;\n"
    "void main() {\n"
    "  ivec2 ij = ivec2(gl_FragCoord.xy);\n"
    "  vec4 x = texelFetch(u_pos, ij, 0);\n"
    "  if (x.w == 0.0) discard;\n"
    "  vec3 dd = x.xyz - v_pr.xyz;\n"
    "  vec3 q = dd + u_sigma * dot(dd, v_n.xyz) * v_n.xyz;\n"
    "  float t = length(q) / v_pr.w;\n"
    "  if (t >= 1.0) discard;\n"
    "  vec4 nx = texelFetch(u_nrm, ij, 0);\n"
    "  float c = dot(v_n.xyz, nx.xyz), kk = 2.0 * t * t * t - 3.0 * t * t + 1.0;\n"
    "  float ce = max(0.0, dot(v_n.xyz, normalize(u_eye - x.xyz)));\n"
    "  float w = c > 0.0 ? kk * c * c : kk * ce * ce * u_stranger * u_stranger;\n"
    "  if (c > 0.0 && v_n.w != nx.w) w *= u_stranger;\n"
    "  w *= reach_f(v_pr.xyz, v_pr.w, v_n.xyz, v_rb, x.xyz);\n"
    "  if (w <= 0.0) discard;\n"
    "  o = vec4(w * v_val, w);\n"
    "}\n";
/* Tiled shading: the weights of the caches binned to this pixel's tile, normalised, then
 * the resolve of fs_resolve. Each list entry is 4 texels: centre and radius; normal and
 * value 0; values 1 and 2 (u_stride 3), (u_err) the cache's miss, interpolated with the
 * same weights into the second output, so error mode shades once, and the cache's
 * surface's owner; its reach bytes (rnd_reach_pack), read only when the radius is stored
 * negative (the tile is not wholly within the cache's safe reach). Every weight is scaled
 * by the cache's reach (reach_f, interp_reach's mirror): no light across a wall on one mesh. interp_at_seen's rule: the caches of the pixel's owner (G-buffer normal
 * w) and side (the normal faces the eye); else those of any surface on that side; else
 * (a pixel seeing into a closed pocket through a crack between faces) those in reach that
 * face the eye, weighted by their cosine to it. */
static const char *fs_tiled =
    "#version 330 core\n" RND_REACH_GLSL
    "uniform sampler2D u_pos; uniform sampler2D u_nrm; uniform sampler2D u_rho;\n"
    "uniform usamplerBuffer u_tiles; uniform samplerBuffer u_list;\n"
    "uniform int u_tiles_x; uniform int u_tile; uniform int u_kind; uniform int u_stride;\n"
    "uniform int u_err; uniform float u_sigma; uniform vec3 u_eye;\n"
    "layout(location=0) out vec4 o; layout(location=1) out vec4 o_err;\n"
    "void main() {\n"
    "  ivec2 ij = ivec2(gl_FragCoord.xy);\n"
    "  vec4 x = texelFetch(u_pos, ij, 0);\n"
    "  if (x.w == 0.0) { o = vec4(0.0); o_err = vec4(0.0); return; }\n"
    "  vec4 nw = texelFetch(u_nrm, ij, 0); vec3 nx = nw.xyz;\n"
    "  uvec2 oc = texelFetch(u_tiles, (ij.y / u_tile) * u_tiles_x + ij.x / u_tile).xy;\n"
    "  vec4 acc = vec4(0.0), acc2 = vec4(0.0), acc3 = vec4(0.0);\n"
    "  float eacc = 0.0, eacc2 = 0.0, eacc3 = 0.0; vec3 ve = normalize(u_eye - x.xyz);\n"
    "  int base = 4 * int(oc.x), end = base + 4 * int(oc.y);\n"
    "  for (; base < end; base += 4) {\n"
    "    vec4 b = texelFetch(u_list, base + 1);\n"
    "    float cs = dot(b.xyz, nx), ce = dot(b.xyz, ve);\n"
    "    if (cs <= 0.0 && ce <= 0.0) continue;\n"
    "    vec4 a = texelFetch(u_list, base);\n"
    "    vec3 dd = x.xyz - a.xyz;\n"
    "    vec3 q = dd + u_sigma * dot(dd, b.xyz) * b.xyz;\n"
    "    float tt = length(q) / abs(a.w);\n"
    "    if (tt >= 1.0) continue;\n"
    "    float kk = 2.0 * tt * tt * tt - 3.0 * tt * tt + 1.0;\n"
    "    if (a.w < 0.0) kk *= reach_f(a.xyz, -a.w, b.xyz, texelFetch(u_list, base + 3), x.xyz);\n"
    "    float w = kk * cs * cs;\n"
    "    vec4 c = texelFetch(u_list, base + 2);\n"
    "    vec3 v = u_stride == 3 ? vec3(b.w, c.xy) : vec3(b.w);\n"
    "    if (cs <= 0.0) { w = kk * ce * ce; acc3 += vec4(w * v, w); eacc3 += w * c.z; }\n"
    "    else if (c.w == nw.w) { acc += vec4(w * v, w); eacc += w * c.z; }\n"
    "    else { acc2 += vec4(w * v, w); eacc2 += w * c.z; }\n"
    "  }\n"
    "  if (acc.w <= 0.0) { acc = acc2; eacc = eacc2; }\n"
    "  if (acc.w <= 0.0) { acc = acc3; eacc = eacc3; }\n"
    "  vec3 e = acc.w > 0.0 ? acc.rgb / acc.w : vec3(0.0);\n"
    "  float ee = u_err == 1 && acc.w > 0.0 ? eacc / acc.w : 0.0;\n"
    "  o_err = vec4(vec3(ee), 1.0);\n"
    "  vec3 rho = texelFetch(u_rho, ij, 0).rgb;\n"
    "  o = u_kind == 0 ? vec4(rho * e * 0.31830988618379067, 1.0) : vec4(e, 1.0);\n"
    "}\n";
/* Tile bounds: one fragment per tile of side u_tile. Its surface points' world box (lo.w:
 * how many) and the cone around their mean normal (w: the least cosine to the axis, -1 when
 * the normals cancel). */
static const char *fs_bounds =
    "#version 330 core\n"
    "uniform sampler2D u_pos; uniform sampler2D u_nrm; uniform int u_tile; uniform ivec2 u_size;\n"
    "layout(location=0) out vec4 o_lo; layout(location=1) out vec4 o_hi;\n"
    "layout(location=2) out vec4 o_cone;\n"
    "void main() {\n"
    "  ivec2 p0 = ivec2(gl_FragCoord.xy) * u_tile, p1 = min(p0 + u_tile, u_size);\n"
    "  vec3 lo = vec3(3.0e38), hi = vec3(-3.0e38), ns = vec3(0.0); float k = 0.0;\n"
    "  for (int y = p0.y; y < p1.y; y++) for (int x = p0.x; x < p1.x; x++) {\n"
    "    vec4 q = texelFetch(u_pos, ivec2(x, y), 0);\n"
    "    if (q.w == 0.0) continue;\n"
    "    lo = min(lo, q.xyz); hi = max(hi, q.xyz); k += 1.0;\n"
    "    ns += texelFetch(u_nrm, ivec2(x, y), 0).xyz;\n"
    "  }\n"
    "  float ln = length(ns), m = -1.0; vec3 ax = vec3(0.0);\n"
    "  if (k > 0.0 && ln > 1e-3 * k) {\n"
    "    ax = ns / ln; m = 1.0;\n"
    "    for (int y = p0.y; y < p1.y; y++) for (int x = p0.x; x < p1.x; x++) {\n"
    "      if (texelFetch(u_pos, ivec2(x, y), 0).w == 0.0) continue;\n"
    "      m = min(m, dot(ax, texelFetch(u_nrm, ivec2(x, y), 0).xyz));\n"
    "    }\n"
    "  }\n"
    "  o_lo = vec4(lo, k); o_hi = vec4(hi, 0.0); o_cone = vec4(ax, m);\n"
    "}\n";
static const char *vs_full =
    "#version 330 core\n"
    "void main() { vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));\n"
    "  gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0); }\n";
static const char *fs_resolve =
    "#version 330 core\n"
    "uniform sampler2D u_pos; uniform sampler2D u_nrm; uniform sampler2D u_rho;\n"
    "uniform sampler2D u_acc; uniform int u_kind;\n"
    "out vec4 o;\n"
    "void main() {\n"
    "  ivec2 ij = ivec2(gl_FragCoord.xy);\n"
    "  if (texelFetch(u_pos, ij, 0).w == 0.0) { o = vec4(0.0); return; }\n"
    "  vec4 a = texelFetch(u_acc, ij, 0);\n"
    "  vec3 e = a.w > 0.0 ? a.rgb / a.w : vec3(0.0);\n"
    "  vec3 rho = texelFetch(u_rho, ij, 0).rgb;\n"
    "  if (u_kind == 0) o = vec4(rho * e * 0.31830988618379067, 1.0);\n"
    "  else if (u_kind == 1) o = vec4(e, 1.0);\n"
    "  else if (u_kind == 2) o = vec4(rho, 1.0);\n"
    "  else o = vec4(0.15 + 0.5 * (0.5 * texelFetch(u_nrm, ij, 0).xyz + 0.5), 1.0);\n"
    "}\n";
/* Cache centres as dots: yellow for a cache on the side facing the eye, cyan for one on
 * the far side of its surface (seen through nothing: depth-tested), so the sides the bake
 * decided can be checked by eye. */
static const char *vs_dots =
    "#version 330 core\n"
    "layout(location=1) in vec4 a_pr; layout(location=2) in vec4 a_n;\n"
    "uniform mat4 u_vp; uniform vec3 u_eye; flat out float v_front;\n"
    "void main() { vec3 u = normalize(u_eye - a_pr.xyz);\n"
    "  v_front = dot(a_n.xyz, u) > 0.0 ? 1.0 : 0.0;\n"
    "  gl_Position = u_vp * vec4(a_pr.xyz + 0.5 * a_pr.w * u, 1.0); gl_PointSize = 3.0; }\n";
static const char *fs_dots =
    "#version 330 core\n"
    "flat in float v_front; out vec4 o;\n"
    "void main() { o = v_front > 0.5 ? vec4(1.0, 0.92, 0.25, 1.0) : vec4(0.2, 0.85, 1.0, 1.0); }\n";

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

/* Rows read back at a time: the float image is never held whole. */
static uint32_t strip_rows(uint32_t h)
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
    sz[1] = f * (size_t)w * strip_rows(h) * 4 * sizeof(float); /* strip */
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

static double now_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e3 + (double)t.tv_nsec * 1e-6;
}

static lux_status gl_check(const char *pass, lux_diag *d)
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

lux_status rnd_gl_check(const char *pass, lux_diag *d)
{
    return gl_check(pass, d);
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
    return gl_check("render target set-up", d);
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
    return gl_check("buffer set-up", d);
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
        st = program(vs_g, fs_g, &r->prog_g, d);
    if (st == LUX_OK)
        st = program(vs_splat, fs_splat, &r->prog_splat, d);
    if (st == LUX_OK)
        st = program(vs_full, fs_resolve, &r->prog_resolve, d);
    if (st == LUX_OK)
        st = program(vs_dots, fs_dots, &r->prog_dots, d);
    if (st == LUX_OK)
        st = program(vs_full, fs_tiled, &r->prog_tiled, d);
    if (st == LUX_OK)
        st = program(vs_full, fs_bounds, &r->prog_bounds, d);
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
    st = gl_check("program set-up", d);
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
    return gl_check("venue upload", d);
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

static lux_status read_rows(rnd_ctx *r, GLuint fbo, GLenum attachment, uint32_t y0,
                            uint32_t rows, float *dst, lux_diag *d)
{
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    glReadBuffer(attachment);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, (GLint)y0, (GLsizei)r->w, (GLsizei)rows, GL_RGBA, GL_FLOAT, dst);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    return gl_check("read-back", d);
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

/* Tile rectangle [x0, x1] x [y0, y1] of cache c's support box seen from cam, or 0 when it
 * is off screen. A box reaching in front of the near plane takes the whole screen. */
static int cache_tiles(const rnd_ctx *r, const view_cam *cam, double near, const lux_cache *c,
                       int32_t rect[4])
{
    double n[3] = {c->n[0], c->n[1], c->n[2]}, a[3], t1[3], t2[3];
    if (fabs(n[0]) < 0.9) {
        a[0] = 1, a[1] = 0, a[2] = 0;
    } else {
        a[0] = 0, a[1] = 1, a[2] = 0;
    }
    cross3(n, a, t1); /* the tangents the splat shader uses */
    unit3(t1);
    cross3(n, t1, t2);
    double rr = 1.01 * c->r, rn = rr / (1.0 + INTERP_SIGMA);
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    /* Only the part of the box in front of the near plane can be seen: project its corners
       there and the points where its edges cross the plane z = zn. */
    double q[8][3], z[8], zn = near;
    for (int i = 0; i < 8; i++) {
        double sa = (i & 1) ? 1 : -1, sb = (i & 2) ? 1 : -1, sc = (i & 4) ? 1 : -1;
        z[i] = 0;
        for (int k = 0; k < 3; k++) {
            q[i][k] = c->p[k] + rr * (sa * t1[k] + sb * t2[k]) + rn * sc * n[k];
            z[i] += (q[i][k] - cam->eye[k]) * cam->fwd[k];
        }
    }
    int seen = 0;
    for (int i = 0; i < 8; i++) {
        double px, py, zz;
        if (z[i] >= zn && view_project(cam, q[i], &px, &py, &zz)) {
            x0 = fmin(x0, px), x1 = fmax(x1, px), y0 = fmin(y0, py), y1 = fmax(y1, py);
            seen = 1;
        }
        for (int b = 1; b < 8; b <<= 1) { /* edges i -> i ^ b, each once */
            int j = i ^ b;
            if (j < i || (z[i] >= zn) == (z[j] >= zn))
                continue;
            double t = (zn - z[i]) / (z[j] - z[i]), e[3];
            for (int k = 0; k < 3; k++)
                e[k] = q[i][k] + t * (q[j][k] - q[i][k]);
            if (view_project(cam, e, &px, &py, &zz)) {
                x0 = fmin(x0, px), x1 = fmax(x1, px), y0 = fmin(y0, py), y1 = fmax(y1, py);
                seen = 1;
            }
        }
    }
    if (!seen)
        return 0; /* wholly behind the near plane */
    int full = !(isfinite(x0) && isfinite(x1) && isfinite(y0) && isfinite(y1));
    double W = cam->w, H = cam->h;
    if (full) {
        x0 = 0, y0 = 0, x1 = W - 1, y1 = H - 1;
    } else {
        x0 -= 1, y0 -= 1, x1 += 1, y1 += 1; /* a pixel of margin for rounding */
        if (x1 < 0 || y1 < 0 || x0 >= W || y0 >= H)
            return 0;
        x0 = fmax(x0, 0), y0 = fmax(y0, 0), x1 = fmin(x1, W - 1), y1 = fmin(y1, H - 1);
    }
    rect[0] = (int32_t)x0 / (int32_t)r->frame_tile;
    rect[1] = (int32_t)y0 / (int32_t)r->frame_tile;
    rect[2] = (int32_t)x1 / (int32_t)r->frame_tile;
    rect[3] = (int32_t)y1 / (int32_t)r->frame_tile;
    return 1;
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

/* 1 when cache c can give weight to a point of tile t: some covered point lies in the
 * support's sphere (radius r) and slab (|d . n| < r / (1 + sigma)), and some normal there
 * faces the cache's (the cone test). A margin keeps float rounding on the safe side. */
static int tile_keeps(const float *b, size_t nt, size_t t, const lux_cache *c)
{
    const float *lo = b + 4 * t, *hi = b + 4 * (nt + t), *cone = b + 4 * (2 * nt + t);
    if (!(lo[3] > 0))
        return 0; /* no surface in the tile */
    double rr = 1.001 * c->r + 1e-6, rn = rr / (1.0 + INTERP_SIGMA), d2 = 0, pc = 0, ext = 0;
    for (int k = 0; k < 3; k++) {
        double p = c->p[k], e = p < lo[k] ? lo[k] - p : p > hi[k] ? p - hi[k] : 0;
        d2 += e * e;
        pc += ((double)lo[k] + hi[k]) * 0.5 * c->n[k] - p * c->n[k];
        ext += ((double)hi[k] - lo[k]) * 0.5 * fabs((double)c->n[k]);
    }
    if (d2 >= rr * rr || fabs(pc) - ext >= rn)
        return 0;
    double m = cone[3];
    if (m > 0) { /* every normal within acos(m) of the axis: cull when none faces c */
        double dot = c->n[0] * cone[0] + c->n[1] * cone[1] + c->n[2] * cone[2];
        if (dot < -sqrt(1 - m * m) - 1e-3)
            return 0;
    }
    return 1;
}

/* Bin the caches into tile lists and upload the tile table: r->list gets, cache by cache,
 * the tiles each cache reaches (r->ccount[i] of them); write_entries scatters them into
 * tile order. Returns 1 when they fit list_cap. */
static int bin_once(rnd_ctx *r, const view_cam *cam, double near)
{
    uint32_t ts = r->frame_tile;
    uint32_t tx = (r->w + ts - 1) / ts, ty = (r->h + ts - 1) / ts;
    size_t ntiles = (size_t)tx * ty, total = 0, raw = 0;
    uint32_t *tab = r->tile_tab;
    const lux_cache *cs = r->venue->caches;
    tile_bounds(r, ts, tx, ty);
    memset(tab, 0, 2 * ntiles * sizeof(uint32_t));
    for (uint32_t i = 0; i < r->ncaches; i++) {
        int32_t q[4];
        r->ccount[i] = 0;
        if (!cache_tiles(r, cam, near, &cs[i], q))
            continue;
        raw += (size_t)(q[2] - q[0] + 1) * (size_t)(q[3] - q[1] + 1);
        for (int32_t y = q[1]; y <= q[3]; y++)
            for (int32_t x = q[0]; x <= q[2]; x++) {
                size_t t = (size_t)y * tx + (size_t)x;
                if (!tile_keeps(r->bounds, ntiles, t, &cs[i]))
                    continue;
                if (total == r->list_cap)
                    return 0;
                r->list[total++] = (uint32_t)t;
                r->ccount[i]++;
                tab[2 * t + 1]++;
            }
    }
    uint32_t run = 0;
    for (size_t t = 0; t < ntiles; t++) {
        tab[2 * t] = run;
        run += tab[2 * t + 1];
    }
    r->tiles_x = tx;
    r->tiles_y = ty;
    r->list_used = run;
    r->list_raw = (uint32_t)raw;
    glBindBuffer(GL_TEXTURE_BUFFER, r->buf_tiles);
    glBufferSubData(GL_TEXTURE_BUFFER, 0, (GLsizeiptr)(2 * ntiles * sizeof(uint32_t)), tab);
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

/* The farthest point of tile t's world box (r->bounds, nt tiles) from p, squared. */
static double tile_far2(const float *b, size_t nt, size_t t, const float p[3])
{
    const float *lo = b + 4 * t, *hi = b + 4 * (nt + t);
    double s = 0;
    for (int k = 0; k < 3; k++) {
        double e = fmax(fabs((double)lo[k] - p[k]), fabs((double)hi[k] - p[k]));
        s += e * e;
    }
    return s;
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
    /* each tile's count (uploaded already) serves as its fill cursor, back to the count
       when done; within a tile, entries keep cache order */
    uint32_t *tab = r->tile_tab;
    size_t ntiles = (size_t)r->tiles_x * r->tiles_y, k = 0;
    for (size_t t = 0; t < ntiles; t++)
        tab[2 * t + 1] = 0;
    const lux_cache *cs = r->venue->caches;
    double *safe = r->reach_safe;
    for (uint32_t c = 0; c < r->ncaches; c++) {
        const float *v = r->stage + 4 * (size_t)c;
        for (uint32_t j = 0; j < r->ccount[c]; j++) {
            uint32_t *e = tab + 2 * (size_t)r->list[k++];
            float *o = m + (size_t)(e[0] + e[1]++) * RND_ENTRY_TEXELS * 4;
            o[0] = cs[c].p[0], o[1] = cs[c].p[1], o[2] = cs[c].p[2], o[3] = cs[c].r;
            o[4] = cs[c].n[0], o[5] = cs[c].n[1], o[6] = cs[c].n[2], o[7] = v[0];
            o[8] = v[1], o[9] = v[2], o[10] = v[3];
            o[11] = (float)parts_cache_key(r->venue, c);
            /* a tile wholly within the cache's safe reach needs no rule (factor 1) */
            const uint8_t *rb = r->venue->cache_reach;
            rb = rb ? rb + (size_t)c * LUX_REACH_DIRS : NULL;
            if (rb != NULL && tile_far2(r->bounds, ntiles, r->list[k - 1], cs[c].p) <=
                                  safe[c] * safe[c])
                rb = NULL;
            rnd_reach_pack(rb, o + 12);
            if (rb != NULL && o[12] >= 0.0f)
                o[3] = -o[3]; /* the radius' sign: this entry needs the rule (4th texel) */
        }
    }
    glUnmapBuffer(GL_TEXTURE_BUFFER);
    glBindBuffer(GL_TEXTURE_BUFFER, 0);
    return gl_check("tile list upload", d);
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
            st = gl_check("pass 2 (tiled cache shading)", d);
        }
    } else {
        glBindBuffer(GL_ARRAY_BUFFER, r->vbo_val);
        glBufferSubData(GL_ARRAY_BUFFER, 0,
                        (GLsizeiptr)((size_t)r->ncaches * 4 * sizeof(float)), r->stage);
        glBindBuffer(GL_ARRAY_BUFFER, 0);
        pass_splat(r, vp);
        st = gl_check("pass 2 (cache splatting)", d);
        if (st == LUX_OK) {
            pass_resolve(r, kind);
            st = gl_check("pass 3 (normalisation)", d);
        }
    }
    return st;
}

/* Read rows [y0, y0 + n) of the output image into the strip. */
static void read_strip(rnd_ctx *r, uint32_t y0, uint32_t n)
{
    glBindFramebuffer(GL_READ_FRAMEBUFFER, r->fbo_out);
    glReadBuffer((GLenum)(GL_COLOR_ATTACHMENT0 + r->out_att));
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, (GLint)y0, (GLsizei)r->w, (GLsizei)n, GL_RGBA, GL_FLOAT, r->strip);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
}

/* Luminance and coverage of the output image, strip by strip; returns the log-average
 * over covered pixels. */
static lux_status luminance_pass(rnd_ctx *r, double *log_avg, lux_diag *d)
{
    uint32_t rows = strip_rows(r->h);
    for (uint32_t y0 = 0; y0 < r->h; y0 += rows) {
        uint32_t k = r->h - y0 < rows ? r->h - y0 : rows;
        read_strip(r, y0, k);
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
    return gl_check("read-back", d);
}

/* Tone map the output image into r->rgb, strip by strip. */
static lux_status map_pass(rnd_ctx *r, lux_diag *d)
{
    static const uint8_t bg[3] = {20, 20, 24};
    uint32_t rows = strip_rows(r->h);
    for (uint32_t y0 = 0; y0 < r->h; y0 += rows) {
        uint32_t k = r->h - y0 < rows ? r->h - y0 : rows;
        read_strip(r, y0, k);
        size_t base = (size_t)y0 * r->w;
        tm_map(&r->tm, r->strip, 4, r->mask + base, (size_t)k * r->w, bg, r->rgb + 3 * base);
    }
    return gl_check("read-back", d);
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

static void marker(rnd_ctx *r, double cx, double cy, double level)
{
    const int rad = 5;
    double t = level < 0 ? 0 : level > 1 ? 1 : level;
    uint8_t col[3] = {(uint8_t)(60 + 195 * t), (uint8_t)(60 + 170 * t), (uint8_t)(160 - 120 * t)};
    int x0 = (int)floor(cx), y0 = (int)floor(cy);
    for (int dy = -rad - 1; dy <= rad + 1; dy++) {
        for (int dx = -rad - 1; dx <= rad + 1; dx++) {
            int x = x0 + dx, y = y0 + dy;
            if (x < 0 || y < 0 || x >= (int)r->w || y >= (int)r->h)
                continue;
            double dd = sqrt((double)(dx * dx + dy * dy));
            if (dd > rad + 1)
                continue;
            uint8_t *o = r->rgb + 3 * ((size_t)y * r->w + (size_t)x);
            if (dd > rad)
                o[0] = o[1] = o[2] = 0;
            else
                memcpy(o, col, 3);
        }
    }
}

/* Tone mapping of a frame, as f asks. */
static void tm_setup(rnd_ctx *r, const rnd_frame *f)
{
    memset(&r->tm, 0, sizeof r->tm);
    r->tm.op = f->fixed_exposure ? TM_FIXED : TM_REINHARD;
    r->tm.ev = f->ev;
    r->tm.key = TM_KEY;
}

/* Each luminaire's marker coloured by its level (f->levels NULL: none). */
static void markers(rnd_ctx *r, const view_cam *cam, const rnd_frame *f)
{
    const lux_venue *v = r->venue;
    if (f->levels == NULL)
        return;
    for (uint32_t j = 0; j < v->nlum; j++) {
        double p[3] = {v->lum[j].pos[0], v->lum[j].pos[1], v->lum[j].pos[2]}, px, py, z;
        if (view_project(cam, p, &px, &py, &z))
            marker(r, px, py, f->levels[j]);
    }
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
                markers(r, cam, f);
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
    st = gl_check("pass 1 (G-buffer)", d);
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
        st = gl_check("pass 3 (resolve)", d);
        if (st == LUX_OK && f->mode == RND_CACHES) {
            pass_dots(r, cam, vp);
            st = gl_check("cache dots", d);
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
    markers(r, cam, f);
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
    st = gl_check("pass 1 (G-buffer)", d);
    if (rows == 0)
        y0 = 0, rows = r->h;
    if (y0 >= r->h || rows > r->h - y0)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "G-buffer rows %u..%u beyond the %u-row image",
                            y0, y0 + rows, r->h);
    float *dst[3] = {pos, nrm, rho};
    for (int i = 0; i < 3 && st == LUX_OK; i++)
        if (dst[i] != NULL)
            st = read_rows(r, r->fbo_g, (GLenum)(GL_COLOR_ATTACHMENT0 + i), y0, rows, dst[i], d);
    return st;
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

lux_status rnd_write(rnd_ctx *r, const char *path, lux_diag *d)
{
    size_t len = strlen(path);
    if (len >= 4 && strcmp(path + len - 4, ".pfm") == 0)
        return pfm_write(path, r->w, r->h, r->lum, d);
    return png_write_rgb(path, r->w, r->h, r->rgb, &r->png, d);
}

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
