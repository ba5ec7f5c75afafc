/* The renderer's GLSL programs as data (render/rnd.h describes the passes; rnd_gl.c
 * compiles them): the G-buffer, cache splats, tiled shading, tile bounds, the resolve and
 * the cache dots. */
#include "rnd_int.h"

#include "../core/interp.h"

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

const char *const rnd_vs_g =
    "#version 330 core\n"
    "layout(location=0) in vec3 a_p; layout(location=1) in vec3 a_n;\n"
    "layout(location=2) in vec3 a_rho; layout(location=3) in float a_sid;\n"
    "uniform mat4 u_vp;\n"
    "out vec3 v_p; flat out vec3 v_n; flat out vec3 v_rho; flat out float v_sid;\n"
    "void main() { v_p = a_p; v_n = a_n; v_rho = a_rho; v_sid = a_sid;\n"
    "  gl_Position = u_vp * vec4(a_p, 1.0); }\n";
const char *const rnd_fs_g =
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
const char *const rnd_vs_splat =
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
const char *const rnd_fs_splat =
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
const char *const rnd_fs_tiled =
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
const char *const rnd_fs_bounds =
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
const char *const rnd_vs_full =
    "#version 330 core\n"
    "void main() { vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));\n"
    "  gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0); }\n";
const char *const rnd_fs_resolve =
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
const char *const rnd_vs_dots =
    "#version 330 core\n"
    "layout(location=1) in vec4 a_pr; layout(location=2) in vec4 a_n;\n"
    "uniform mat4 u_vp; uniform vec3 u_eye; flat out float v_front;\n"
    "void main() { vec3 u = normalize(u_eye - a_pr.xyz);\n"
    "  v_front = dot(a_n.xyz, u) > 0.0 ? 1.0 : 0.0;\n"
    "  gl_Position = u_vp * vec4(a_pr.xyz + 0.5 * a_pr.w * u, 1.0); gl_PointSize = 3.0; }\n";
const char *const rnd_fs_dots =
    "#version 330 core\n"
    "flat in float v_front; out vec4 o;\n"
    "void main() { o = v_front > 0.5 ? vec4(1.0, 0.92, 0.25, 1.0) : vec4(0.2, 0.85, 1.0, 1.0); }\n";
