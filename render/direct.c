/* Per-pixel direct light with shadow maps; see direct.h. A map layer looks from the
 * luminaire along F with up U and right R = F x U: a point at d = x - pos lies at
 * (d.R, d.U) / (d.F tan(half)) in [-1, 1]^2 and the layer stores the distance of the
 * nearest surface there. The shader and rdir_visible share that convention and the bias. */
#define GL_GLEXT_PROTOTYPES 1
#include "direct.h"

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <math.h>
#include <string.h>
#include <time.h>

#include "../core/arena.h"
#include "../core/ies.h"
#include "../core/photo.h"
#include "../core/vec3.h"
#include "rnd_int.h"

#define FRUSTUM_MAX (70.0 * LUX_PI / 180.0) /* light within this of the axis: one frustum */
#define SLOT_VEC4 6 /* vec4s of one lit slot in the shader's block */
#define RDIR_XSTR(x) #x
#define RDIR_STR(x) RDIR_XSTR(x) /* a limit in the shaders' text */

static const double face_f[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0},
                                    {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
static const double face_u[6][3] = {{0, 1, 0}, {0, 1, 0}, {0, 0, 1},
                                    {0, 0, 1}, {0, 1, 0}, {0, 1, 0}};

static const char *vs_map =
    "#version 330 core\n"
    "layout(location=0) in vec3 a_p; uniform mat4 u_vp; out vec3 v_p;\n"
    "void main() { v_p = a_p; gl_Position = u_vp * vec4(a_p, 1.0); }\n";
static const char *fs_map =
    "#version 330 core\n"
    "in vec3 v_p; uniform vec3 u_lp; out vec4 o;\n"
    "void main() { o = vec4(length(v_p - u_lp), 0.0, 0.0, 1.0); }\n";
static const char *vs_full =
    "#version 330 core\n"
    "void main() { vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));\n"
    "  gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0); }\n";
/* Slot s: L[6s] pos, type; L[6s+1] axis, peak (cd; area: cd/m^2; ies: 1); L[6s+2] c0,
 * first layer (-1: none); L[6s+3] c90, cube; L[6s+4] colour x level, ies table;
 * L[6s+5] spot: tb, tf, p | area: width, height, side; w: tan(half) of the map. */
static const char *fs_direct =
    "#version 330 core\n"
    "uniform sampler2D u_pos; uniform sampler2D u_nrm; uniform sampler2D u_rho;\n"
    "uniform sampler2DArray u_shadow; uniform sampler2DArray u_ies;\n"
    "uniform usamplerBuffer u_tiles; uniform usamplerBuffer u_list;\n"
    "uniform int u_tiles_x; uniform int u_tile; uniform int u_res; uniform int u_raw;\n"
    "layout(std140) uniform Lums { vec4 L[" RDIR_STR(SLOT_VEC4) "u * " RDIR_STR(RDIR_MAX_LIT) "]; };\n"
    "out vec4 o;\n"

    "float visible(int s, int sub, vec3 d, float dist, float cr) {\n"
    "  int layer = int(L[6*s+2].w); if (layer < 0) return 1.0;\n"
    "  layer += 6 * sub;\n"
    "  vec3 F = L[6*s+1].xyz, U = L[6*s+3].xyz; float th = L[6*s+5].w;\n"
    "  if (L[6*s+3].w > 0.5) {\n" /* the face of the major axis, as face_f / face_u */
    "    vec3 q = abs(d);\n"
    "    bool bx = q.x >= q.y && q.x >= q.z, by = !bx && q.y >= q.z;\n"
    "    float sg = bx ? d.x : by ? d.y : d.z;\n"
    "    F = (bx ? vec3(1.0, 0.0, 0.0) : by ? vec3(0.0, 1.0, 0.0) : vec3(0.0, 0.0, 1.0))\n"
    "        * (sg > 0.0 ? 1.0 : -1.0);\n"
    "    U = by ? vec3(0.0, 0.0, 1.0) : vec3(0.0, 1.0, 0.0);\n"
    "    layer += (bx ? 0 : by ? 2 : 4) + (sg > 0.0 ? 0 : 1);\n"
    "  }\n"
    "  float z = dot(d, F); if (z <= 0.0) return 1.0;\n"
    "  vec2 uv = vec2(dot(d, cross(F, U)), dot(d, U)) / (z * th) * 0.5 + 0.5;\n"
    "  if (uv.x < 0.0 || uv.y < 0.0 || uv.x > 1.0 || uv.y > 1.0) return 1.0;\n"
    "  ivec2 ij = min(ivec2(uv * float(u_res)), ivec2(u_res - 1));\n"
    "  float stored = texelFetch(u_shadow, ivec3(ij, layer), 0).r;\n"
    "  float tw = 2.0 * th * z / float(u_res), c = max(cr, 0.05);\n"
    "  float bias = tw * (1.5 + 2.0 * min(sqrt(max(0.0, 1.0 - c * c)) / c, 20.0)) + 0.0005;\n"
    "  return dist - bias <= stored ? 1.0 : 0.0;\n"
    "}\n"
    "float ies(int t, vec3 dir, int s, float c) {\n"
    "  float g = degrees(acos(clamp(c, -1.0, 1.0)));\n"
    "  if (g > L[6*s+5].y) return 0.0;\n" /* beyond the reach: below RDIR_IES_CUT */
    "  float y = dot(dir, L[6*s+3].xyz), x = dot(dir, L[6*s+2].xyz);\n"
    "  float cc = (abs(x) + abs(y) > 1e-7) ? degrees(atan(y, x)) : 0.0;\n"
    "  if (cc < 0.0) cc += 360.0;\n"
    /* texel centres sit at the grid's angles: the sampler's bilinear filter interpolates
       between the four around (g, C) */
    "  vec2 uv = (vec2(cc, g) * 2.0 + 0.5) / vec2(721.0, 361.0);\n"
    "  return texture(u_ies, vec3(uv, float(t))).r;\n"
    "}\n"
    "float area(int s, vec3 x, vec3 n) {\n" /* each quadrant's samples see through its cube */
    "  vec4 p1 = L[6*s+1], p5 = L[6*s+5];\n"
    "  int k = int(p5.z); float e = 0.0, vq[4];\n"
    "  for (int q = 0; q < 4; q++) {\n"
    "    vec3 dq = x - (L[6*s].xyz + ((q & 1) == 1 ? 0.25 : -0.25) * p5.x * L[6*s+2].xyz\n"
    "                   + (q >= 2 ? 0.25 : -0.25) * p5.y * L[6*s+3].xyz);\n"
    "    float lq = length(dq);\n"
    "    vq[q] = visible(s, q, dq, lq, -dot(dq, n) / lq);\n"
    "  }\n"
    "  for (int i = 0; i < k * k; i++) {\n"
    "    int iu = i % k, iv = i / k;\n"
    "    float u = (float(iu) + 0.5) / float(k) - 0.5, v = (float(iv) + 0.5) / float(k) - 0.5;\n"
    "    vec3 dd = x - (L[6*s].xyz + u * p5.x * L[6*s+2].xyz + v * p5.y * L[6*s+3].xyz);\n"
    "    float q2 = dot(dd, dd), q = sqrt(q2);\n"
    "    float cs = dot(dd, p1.xyz) / q, cn = -dot(dd, n) / q;\n"
    "    if (cs > 0.0 && cn > 0.0)\n"
    "      e += cs * cn / q2 * vq[(2 * iu >= k ? 1 : 0) + (2 * iv >= k ? 2 : 0)];\n"
    "  }\n"
    "  return p1.w * p5.x * p5.y / float(k * k) * e;\n"
    "}\n"
    /* One loop per kind of luminaire: the shader runs every branch of an if for the whole
       vector, so each loop body holds only its kind's code. Group 0 spots, 1 ies, 2
       isotropic and lambertian, 3 area; u_tiles holds (offset, count) of each per tile. */
    "void main() {\n"
    "  ivec2 ij = ivec2(gl_FragCoord.xy);\n"
    "  vec4 xp = texelFetch(u_pos, ij, 0);\n"
    "  if (xp.w == 0.0) { o = vec4(0.0); return; }\n"
    "  vec3 x = xp.xyz, n = texelFetch(u_nrm, ij, 0).xyz, e = vec3(0.0);\n"
    "  int tile = (ij.y / u_tile) * u_tiles_x + ij.x / u_tile;\n"
    "  uvec4 g01 = texelFetch(u_tiles, 2 * tile), g23 = texelFetch(u_tiles, 2 * tile + 1);\n"
    "  for (uint k = g01.x; k < g01.x + g01.y; k++) {\n"
    "    int s = int(texelFetch(u_list, int(k)).r);\n"
    "    vec3 d = x - L[6*s].xyz; float r2 = dot(d, d), r = sqrt(r2), cr = -dot(d, n) / r;\n"
    "    float c = dot(d, L[6*s+1].xyz) / r, t = acos(clamp(c, -1.0, 1.0));\n"
    "    vec4 p5 = L[6*s+5];\n"
    "    if (cr <= 0.0 || t > p5.y + 1e-6 || r2 < 1e-12) continue;\n"
    "    float E = L[6*s+1].w * exp(-0.6931471805599453 * pow(t / p5.x, p5.z)) * cr / r2;\n"
    "    e += E * visible(s, 0, d, r, cr) * L[6*s+4].rgb;\n"
    "  }\n"
    "  for (uint k = g01.z; k < g01.z + g01.w; k++) {\n"
    "    int s = int(texelFetch(u_list, int(k)).r);\n"
    "    vec3 d = x - L[6*s].xyz; float r2 = dot(d, d), r = sqrt(r2), cr = -dot(d, n) / r;\n"
    "    if (cr <= 0.0 || r2 < 1e-12) continue;\n"
    "    vec3 dir = d / r;\n"
    "    float E = ies(int(L[6*s+4].w), dir, s, dot(dir, L[6*s+1].xyz)) * cr / r2;\n"
    "    if (E > 0.0) e += E * visible(s, 0, d, r, cr) * L[6*s+4].rgb;\n"
    "  }\n"
    "  for (uint k = g23.x; k < g23.x + g23.y; k++) {\n"
    "    int s = int(texelFetch(u_list, int(k)).r);\n"
    "    vec3 d = x - L[6*s].xyz; float r2 = dot(d, d), r = sqrt(r2), cr = -dot(d, n) / r;\n"
    "    if (cr <= 0.0 || r2 < 1e-12) continue;\n"
    "    float c = dot(d, L[6*s+1].xyz) / r;\n"
    "    float I = int(L[6*s].w) == 1 ? L[6*s+1].w * max(c, 0.0) : L[6*s+1].w;\n"
    "    if (I > 0.0) e += I * cr / r2 * visible(s, 0, d, r, cr) * L[6*s+4].rgb;\n"
    "  }\n"
    "  for (uint k = g23.z; k < g23.z + g23.w; k++) {\n"
    "    int s = int(texelFetch(u_list, int(k)).r);\n"
    "    e += area(s, x, n) * L[6*s+4].rgb;\n"
    "  }\n"
    "  o = u_raw == 1 ? vec4(e, 0.0) : vec4(texelFetch(u_rho, ij, 0).rgb * e * 0.3183098861837907, 0.0);\n"
    "}\n";

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

static size_t tiles_for(uint32_t w, uint32_t h)
{
    return (size_t)((w + RND_TILE - 1) / RND_TILE) * ((h + RND_TILE - 1) / RND_TILE) + 1;
}

/* The last maps' generation handed out (rdir_ctx.generation); contexts are opened at
 * start-up, one thread. */
static uint64_t rdir_generations;

size_t rdir_maps_bytes(uint32_t nlum, size_t cap)
{
    size_t half = RDIR_RES_MAX / 2, want = (size_t)nlum * 6 * half * half * sizeof(float);
    if (cap == 0)
        cap = (size_t)64 << 20;
    return want < cap ? want : cap;
}

/* The pieces of the fixed block, in carving order. */
#define RDIR_PIECES 11
static void pieces(uint32_t nlum, uint32_t w, uint32_t h, size_t sz[RDIR_PIECES])
{
    size_t t = tiles_for(w, h);
    sz[0] = nlum * sizeof(lum_model);
    sz[1] = nlum * sizeof(int32_t);
    sz[2] = RDIR_MAX_LIT * sizeof(uint32_t);
    sz[3] = RDIR_MAX_LIT;
    sz[4] = RDIR_MAX_LIT * sizeof(uint32_t);
    sz[5] = RDIR_MAX_LIT * sizeof(float);
    sz[6] = RDIR_MAX_LIT * sizeof(float);
    sz[7] = 4 * SLOT_VEC4 * RDIR_MAX_LIT * sizeof(float);
    sz[8] = 8 * t * sizeof(uint32_t);
    sz[9] = t * RDIR_LIST_PER_TILE * sizeof(uint32_t);
    sz[10] = (size_t)RDIR_IES_NG * RDIR_IES_NC * sizeof(float);
}

size_t rdir_fixed_bytes(uint32_t nlum, uint32_t w, uint32_t h)
{
    size_t sz[RDIR_PIECES], b = 0;
    pieces(nlum, w, h, sz);
    for (int i = 0; i < RDIR_PIECES; i++)
        b += arena_need(sz[i] ? sz[i] : 1, 16);
    return b + 64;
}

/* Largest angle from the axis at which the table gives more than frac of its peak (rad;
 * frac 0: any light); > pi/2: no cull. Beyond it every interpolated value is within frac
 * of the peak. */
static double ies_reach(const lux_ies *t, double frac)
{
    double g = 0, peak = 0;
    size_t ncd = (size_t)t->nh * (size_t)t->nv;
    for (size_t i = 0; i < ncd; i++)
        peak = t->cd[i] > peak ? t->cd[i] : peak;
    for (int iv = 0; iv < t->nv; iv++)
        for (int ih = 0; ih < t->nh; ih++)
            if (t->cd[(size_t)ih * (size_t)t->nv + (size_t)iv] > frac * peak && t->v[iv] > g)
                g = t->v[iv];
    /* the next tabulated angle still gets interpolated light */
    for (int iv = 0; iv + 1 < t->nv; iv++)
        if (t->v[iv] == g) {
            g = t->v[iv + 1];
            break;
        }
    return g * LUX_PI / 180.0;
}

/* The view-projection of a map layer with forward F, up U, half angle tan th. */
static void layer_matrix(const double pos[3], const double F[3], const double U[3], double th,
                         double nr, double fr, float m[16])
{
    double R[3];
    cross3(F, U, R);
    double f = 1.0 / th, a = (fr + nr) / (nr - fr), b = 2.0 * fr * nr / (nr - fr);
    double rows[3][3] = {{R[0], R[1], R[2]}, {U[0], U[1], U[2]}, {-F[0], -F[1], -F[2]}};
    double t[3];
    for (int i = 0; i < 3; i++)
        t[i] = -dot3(rows[i], pos);
    memset(m, 0, 16 * sizeof(float));
    for (int c = 0; c < 3; c++) { /* column-major: m[col*4 + row] */
        m[c * 4 + 0] = (float)(f * rows[0][c]);
        m[c * 4 + 1] = (float)(f * rows[1][c]);
        m[c * 4 + 2] = (float)(a * rows[2][c]);
        m[c * 4 + 3] = (float)(-rows[2][c]);
    }
    m[12] = (float)(f * t[0]);
    m[13] = (float)(f * t[1]);
    m[14] = (float)(a * t[2] + b);
    m[15] = (float)(-t[2]);
}

/* Choose a map per lit luminaire: kind, reach, layers. */
static lux_status plan_slots(rdir_ctx *D, const double *levels, lux_diag *d)
{
    const lux_venue *v = D->v;
    D->nlit = 0;
    D->nlayers = 0;
    for (uint32_t j = 0; j < v->nlum; j++) {
        D->slot[j] = -1;
        if (levels != NULL && !(levels[j] > 0))
            continue;
        if (D->nlit == RDIR_MAX_LIT)
            return lux_diag_set(d, LUX_ERANGE, 0, NULL,
                                "more than %u luminaires lit: per-pixel direct light takes "
                                "at most %u (use --direct cache)", RDIR_MAX_LIT, RDIR_MAX_LIT);
        const lum_model *m = &D->lm[j];
        uint32_t s = D->nlit++;
        double reach = 4.0, light = 4.0; /* everywhere; light: where any light leaves */
        if (m->type == LUX_LUM_SPOT)
            reach = light = m->spot_tf;
        else if (m->type == LUX_LUM_IES) {
            light = ies_reach(m->ies, 0);
            reach = ies_reach(m->ies, RDIR_IES_CUT);
        } else if (m->type == LUX_LUM_LAMBERTIAN)
            reach = light = LUX_PI / 2;
        int frustum = (m->type == LUX_LUM_SPOT || m->type == LUX_LUM_IES) && light <= FRUSTUM_MAX;
        D->slot[j] = (int32_t)s;
        D->lum_of[s] = j;
        D->cube[s] = (uint8_t)!frustum;
        D->reach[s] = (float)(reach > LUX_PI / 2 ? 4.0 : reach);
        D->tanh_[s] = (float)(frustum ? tan(light + 2.0 * LUX_PI / 180.0) : 1.0);
        D->layer[s] = D->nlayers;
        D->nlayers += frustum ? 1 : m->type == LUX_LUM_AREA ? 24 : 6; /* area: a cube per quadrant */
    }
    return LUX_OK;
}

/* Where map q of slot s looks from: the luminaire, or for an area source the centre of
 * quadrant q (0..3: u = -+1/4 by bit 0, v = -+1/4 by bit 1 of the panel). */
static void map_origin(const rdir_ctx *D, uint32_t s, int q, double o[3])
{
    const lum_model *m = &D->lm[D->lum_of[s]];
    double u = 0, v = 0;
    if (m->type == LUX_LUM_AREA) {
        u = (q & 1) ? 0.25 : -0.25;
        v = (q & 2) ? 0.25 : -0.25;
    }
    for (int k = 0; k < 3; k++)
        o[k] = m->pos[k] + u * m->width * m->c0[k] + v * m->height * m->c90[k];
}

/* The basis of layer f of slot s (f in 0..5 for cubes, 0 for a frustum). */
static void layer_basis(const rdir_ctx *D, uint32_t s, int f, double F[3], double U[3])
{
    const lum_model *m = &D->lm[D->lum_of[s]];
    for (int k = 0; k < 3; k++) {
        F[k] = D->cube[s] ? face_f[f][k] : m->axis[k];
        U[k] = D->cube[s] ? face_u[f][k] : m->c90[k];
    }
}

static lux_status render_maps(rdir_ctx *D, lux_diag *d)
{
    rnd_ctx *r = D->r;
    GLsizei res = (GLsizei)D->res;
    glGenTextures(1, &D->tex_shadow);
    glBindTexture(GL_TEXTURE_2D_ARRAY, D->tex_shadow);
    glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_R32F, res, res, (GLsizei)D->nlayers, 0, GL_RED,
                 GL_FLOAT, NULL);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glGenRenderbuffers(1, &D->rb);
    glBindRenderbuffer(GL_RENDERBUFFER, D->rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, res, res);
    glGenFramebuffers(1, &D->fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, D->fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, D->rb);
    lux_status st = rnd_gl_check("shadow map storage", d);
    if (st != LUX_OK)
        return st;
    glUseProgram(D->prog_map);
    glViewport(0, 0, res, res);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    const float far4[4] = {D->far_, 0, 0, 1};
    for (uint32_t s = 0; s < D->nlit; s++) {
        const lum_model *m = &D->lm[D->lum_of[s]];
        int nmaps = m->type == LUX_LUM_AREA ? 4 : 1;
        for (int g = 0; g < nmaps * (D->cube[s] ? 6 : 1); g++) {
            int f = D->cube[s] ? g % 6 : 0;
            uint32_t layer = D->layer[s] + (uint32_t)g;
            double F[3], U[3], o[3];
            float vp[16];
            map_origin(D, s, g / 6, o);
            glUniform3f(glGetUniformLocation(D->prog_map, "u_lp"), (float)o[0], (float)o[1],
                        (float)o[2]);
            layer_basis(D, s, f, F, U);
            layer_matrix(o, F, U, D->tanh_[s], D->near_, D->far_, vp);
            glFramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, D->tex_shadow, 0,
                                      (GLint)layer);
            if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
                return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "shadow map framebuffer incomplete");
            glClearBufferfv(GL_COLOR, 0, far4);
            glClear(GL_DEPTH_BUFFER_BIT);
            glUniformMatrix4fv(glGetUniformLocation(D->prog_map, "u_vp"), 1, GL_FALSE, vp);
            glBindVertexArray(r->vao_tri);
            if (r->ntri_verts > 0)
                glDrawArrays(GL_TRIANGLES, 0, (GLsizei)r->ntri_verts);
            glReadBuffer(GL_COLOR_ATTACHMENT0);
            glPixelStorei(GL_PACK_ALIGNMENT, 4);
            glReadPixels(0, 0, res, res, GL_RED, GL_FLOAT,
                         D->depth + (size_t)layer * D->res * D->res);
        }
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    return rnd_gl_check("shadow maps", d);
}

/* The ies tables resampled on the shader's grid with ies_candela. */
static lux_status upload_ies(rdir_ctx *D, lux_diag *d)
{
    const lux_venue *v = D->v;
    GLsizei n = (GLsizei)(v->nies > 0 ? v->nies : 1);
    glGenTextures(1, &D->tex_ies);
    glBindTexture(GL_TEXTURE_2D_ARRAY, D->tex_ies);
    glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_R32F, RDIR_IES_NC, RDIR_IES_NG, n, 0, GL_RED,
                 GL_FLOAT, NULL);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    for (uint32_t t = 0; t < v->nies; t++) {
        for (int g = 0; g < RDIR_IES_NG; g++)
            for (int c = 0; c < RDIR_IES_NC; c++)
                D->ies_stage[(size_t)g * RDIR_IES_NC + (size_t)c] =
                    (float)ies_candela(&v->ies[t], g * RDIR_IES_STEP, c * RDIR_IES_STEP);
        glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, (GLint)t, RDIR_IES_NC, RDIR_IES_NG, 1,
                        GL_RED, GL_FLOAT, D->ies_stage);
    }
    return rnd_gl_check("ies tables", d);
}

static lux_status make_buffers(rdir_ctx *D, lux_diag *d)
{
    glGenBuffers(1, &D->ubo_buf);
    glBindBuffer(GL_UNIFORM_BUFFER, D->ubo_buf);
    glBufferData(GL_UNIFORM_BUFFER, (GLsizeiptr)(4 * SLOT_VEC4 * RDIR_MAX_LIT * sizeof(float)),
                 NULL, GL_DYNAMIC_DRAW);
    glBindBuffer(GL_UNIFORM_BUFFER, 0);
    GLuint bi = glGetUniformBlockIndex(D->prog_shade, "Lums");
    if (bi == GL_INVALID_INDEX)
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "direct shader has no uniform block");
    glUniformBlockBinding(D->prog_shade, bi, 0);
    GLuint *bufs[2] = {&D->buf_tiles, &D->buf_list}, *texs[2] = {&D->tex_tiles, &D->tex_list};
    size_t bytes[2] = {8 * (size_t)D->tiles_cap * 4 + 16, (size_t)D->list_cap * 4 + 16};
    GLenum fmt[2] = {GL_RGBA32UI, GL_R32UI};
    for (int i = 0; i < 2; i++) {
        glGenBuffers(1, bufs[i]);
        glBindBuffer(GL_TEXTURE_BUFFER, *bufs[i]);
        glBufferData(GL_TEXTURE_BUFFER, (GLsizeiptr)bytes[i], NULL, GL_DYNAMIC_DRAW);
        glGenTextures(1, texs[i]);
        glBindTexture(GL_TEXTURE_BUFFER, *texs[i]);
        glTexBuffer(GL_TEXTURE_BUFFER, fmt[i], *bufs[i]);
    }
    glBindTexture(GL_TEXTURE_BUFFER, 0);
    glBindBuffer(GL_TEXTURE_BUFFER, 0);
    glUseProgram(D->prog_shade);
    static const char *const names[7] = {"u_pos", "u_nrm", "u_rho", "u_shadow", "u_ies",
                                         "u_tiles", "u_list"};
    for (int i = 0; i < 7; i++)
        glUniform1i(glGetUniformLocation(D->prog_shade, names[i]), i);
    return rnd_gl_check("direct light buffers", d);
}

lux_status rdir_open(rdir_ctx *D, struct rnd_ctx *r, const double *levels, void *mem,
                     size_t bytes, lux_diag *d)
{
    memset(D, 0, sizeof *D);
    const lux_venue *v = r->venue;
    if (v == NULL)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "renderer has no venue");
    double t0 = now_ms();
    D->v = v;
    D->r = r;
    D->nlum = v->nlum;
    D->nch3 = v->nchannels == 3;
    lux_arena a;
    arena_init(&a, mem, bytes, 0);
    size_t sz[RDIR_PIECES];
    void *p[RDIR_PIECES];
    pieces(v->nlum, r->cap_w, r->cap_h, sz);
    for (int i = 0; i < RDIR_PIECES; i++)
        if (arena_alloc(&a, sz[i] ? sz[i] : 1, 16, &p[i]) != LUX_OK)
            return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "direct light: block too small");
    D->lm = p[0], D->slot = p[1], D->lum_of = p[2], D->cube = p[3], D->layer = p[4];
    D->tanh_ = p[5], D->reach = p[6], D->ubo = p[7], D->tiles = p[8], D->list = p[9];
    D->ies_stage = p[10];
    D->tiles_cap = (uint32_t)tiles_for(r->cap_w, r->cap_h);
    D->list_cap = D->tiles_cap * RDIR_LIST_PER_TILE;
    for (uint32_t j = 0; j < v->nlum; j++) {
        lux_luminaire l = v->lum[j]; /* lum_model_init writes its summary back */
        const lux_ies *t = NULL;
        if (l.type == LUX_LUM_IES && l.ies_table < v->nies)
            t = &v->ies[l.ies_table];
        if (lum_model_init_up(&D->lm[j], &l, t, v->up) != LUX_OK)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "luminaire %s: photometry refused",
                                v->lum[j].name);
    }
    lux_status st = plan_slots(D, levels, d);
    if (st != LUX_OK)
        return st;
    size_t room = bytes - a.used > 64 ? bytes - a.used - 64 : 0;
    D->res = RDIR_RES_MAX;
    while (D->res >= RDIR_RES_MIN &&
           (size_t)D->nlayers * D->res * D->res * sizeof(float) > room)
        D->res /= 2;
    if (D->res < RDIR_RES_MIN)
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL,
                            "shadow maps: %u layers do not fit %zu bytes at %u texels", D->nlayers,
                            room, RDIR_RES_MIN);
    D->maps_bytes = (size_t)D->nlayers * D->res * D->res * sizeof(float);
    if (arena_alloc(&a, D->maps_bytes ? D->maps_bytes : 1, 16, (void **)&D->depth) != LUX_OK)
        return lux_diag_set(d, LUX_ENOMEM, 0, NULL, "shadow maps do not fit");
    double diag = 0;
    for (int k = 0; k < 3; k++)
        diag += (r->hi[k] - r->lo[k]) * (r->hi[k] - r->lo[k]);
    D->near_ = 0.01f;
    D->far_ = (float)(4.0 * sqrt(diag) + 1.0);
    if (!OSMesaMakeCurrent((OSMesaContext)r->gl, r->osbuf, GL_UNSIGNED_BYTE, 1, 1))
        return lux_diag_set(d, LUX_EDEVICE, 0, NULL, "OSMesa cannot make the context current");
    GLint maxl = 0;
    glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &maxl);
    if (D->nlayers > (uint32_t)maxl)
        return lux_diag_set(d, LUX_ERANGE, 0, NULL, "%u shadow map layers, GL allows %d",
                            D->nlayers, (int)maxl);
    st = rnd_gl_program(vs_map, fs_map, &D->prog_map, d);
    if (st == LUX_OK)
        st = rnd_gl_program(vs_full, fs_direct, &D->prog_shade, d);
    if (st == LUX_OK && D->nlayers > 0)
        st = render_maps(D, d);
    if (st == LUX_OK)
        st = upload_ies(D, d);
    if (st == LUX_OK)
        st = make_buffers(D, d);
    if (st != LUX_OK)
        return st;
    r->direct = D;
    D->setup_ms = now_ms() - t0;
    D->generation = ++rdir_generations;
    return LUX_OK;
}

/* 1 when the light of luminaire m, leaving within the cone of half angle with cosine rc and
 * sine rs about its axis (rc < -1: everywhere), can reach the sphere (c, rad). */
static int reaches(const lum_model *m, double rc, double rs, const double c[3], double rad)
{
    if (rc < -1)
        return 1;
    double w[3] = {c[0] - m->pos[0], c[1] - m->pos[1], c[2] - m->pos[2]};
    double dist = sqrt(dot3(w, w));
    if (dist <= rad)
        return 1;
    double sd = rad / dist, cd = sqrt(1.0 - sd * sd);
    return dot3(w, m->axis) / dist >= rc * cd - rs * sd - 1e-6;
}

/* 1 unless every surface point of a tile (within rad of c, normals within the cone
 * axis cone[0..2], least cosine cone[3]; -1 when they cancel) turns its back on p. */
static int faces(const double p[3], const float *cone, const double c[3], double rad)
{
    if (!(cone[3] > -1))
        return 1;
    double w[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]}, ax[3] = {cone[0], cone[1], cone[2]};
    double dist = sqrt(dot3(w, w));
    if (dist <= rad)
        return 1;
    /* the angle to p from the axis must exceed 90 deg + the cone's half angle al + the
       sphere's angular radius be seen from p for every point to face away; in cosines
       (no acos per pair: this runs for every tile and luminaire each frame): when
       al + be >= 90 deg nothing faces away, else cos(angle) <= -sin(al + be) */
    double ca = fmax(-1.0, fmin(1.0, (double)cone[3])), sa = sqrt(1.0 - ca * ca);
    double sb = rad / dist, cb = sqrt(1.0 - sb * sb);
    if (ca * cb - sa * sb <= 1e-9)
        return 1;
    return dot3(w, ax) / dist > -(sa * cb + ca * sb) - 1e-6;
}

/* The shader's loop a luminaire type goes to. */
static int group_of(const lum_model *m)
{
    return m->type == LUX_LUM_SPOT ? 0 : m->type == LUX_LUM_IES ? 1
           : m->type == LUX_LUM_AREA ? 3 : 2;
}

/* Per tile and group, the list of active slots (indices into this frame's block) whose
 * light can reach the tile's surface points, culled by the renderer's tile bounds when it
 * has them; returns the tile side and count across (one tile for the whole image when
 * there are no bounds or the lists overflow). */
static void bin_slots(rdir_ctx *D, const uint32_t *act, uint32_t nact, uint32_t *ts,
                      uint32_t *tx)
{
    const rnd_ctx *r = D->r;
    size_t nt = (size_t)r->tiles_x * r->tiles_y, k = 0;
    double rc[RDIR_MAX_LIT], rs[RDIR_MAX_LIT];
    int grp[RDIR_MAX_LIT];
    for (uint32_t i = 0; i < nact; i++) {
        double a = D->reach[act[i]];
        rc[i] = a > LUX_PI / 2 + 1e-9 ? -2.0 : cos(a);
        rs[i] = sin(a);
        grp[i] = group_of(&D->lm[D->lum_of[act[i]]]);
    }
    D->pairs_kept = 0;
    D->pairs_total = 0;
    int over = !(r->last_tiled && nt > 0 && nt <= D->tiles_cap);
    for (size_t t = 0; t < nt && !over; t++) {
        const float *lo = r->bounds + 4 * t, *hi = r->bounds + 4 * (nt + t);
        const float *cone = r->bounds + 4 * (2 * nt + t);
        uint32_t *tab = D->tiles + 8 * t;
        double c[3], rad = 0;
        for (int q = 0; q < 3; q++) {
            c[q] = 0.5 * ((double)lo[q] + hi[q]);
            rad += 0.25 * ((double)hi[q] - lo[q]) * ((double)hi[q] - lo[q]);
        }
        rad = sqrt(rad) + 1e-4;
        for (int g = 0; g < 4 && !over; g++) {
            tab[2 * g] = (uint32_t)k;
            tab[2 * g + 1] = 0;
            for (uint32_t i = 0; i < nact && lo[3] > 0; i++) {
                const lum_model *m = &D->lm[D->lum_of[act[i]]];
                if (grp[i] != g)
                    continue;
                D->pairs_total++;
                if (!reaches(m, rc[i], rs[i], c, rad) || !faces(m->pos, cone, c, rad))
                    continue;
                if (k == D->list_cap) {
                    over = 1;
                    break;
                }
                D->list[k++] = i;
                tab[2 * g + 1]++;
            }
        }
    }
    if (!over) {
        D->pairs_kept = k;
        D->ntiles_used = (uint32_t)nt;
        *ts = r->frame_tile;
        *tx = r->tiles_x;
        return;
    }
    k = 0;
    for (int g = 0; g < 4; g++) {
        D->tiles[2 * g] = (uint32_t)k;
        D->tiles[2 * g + 1] = 0;
        for (uint32_t i = 0; i < nact; i++)
            if (grp[i] == g) {
                D->list[k++] = i;
                D->tiles[2 * g + 1]++;
            }
    }
    D->ntiles_used = 1;
    D->pairs_kept = D->pairs_total = nact;
    *ts = 1u << 16;
    *tx = 1;
}

/* The angle from the axis (deg) beyond which slot s's ies light is dropped (> 180: none). */
static float ies_cut_deg(const rdir_ctx *D, uint32_t s)
{
    return D->reach[s] > LUX_PI ? 360.0f : (float)((double)D->reach[s] * 180.0 / LUX_PI);
}

/* Slot data of luminaire j (slot s) for the shader into entry k of the block: its light
 * times mul (per channel). */
static void fill_slot(rdir_ctx *D, uint32_t j, uint32_t k, const float mul[3])
{
    const lux_venue *v = D->v;
    uint32_t s = (uint32_t)D->slot[j];
    const lum_model *m = &D->lm[j];
    float *o = D->ubo + 4 * SLOT_VEC4 * k; /* the block holds the active slots in order */
    double peak = m->type == LUX_LUM_AREA ? m->luminance
                  : m->type == LUX_LUM_IES ? 1.0 : m->intensity;
    float q[SLOT_VEC4][4] = {
        {(float)m->pos[0], (float)m->pos[1], (float)m->pos[2], (float)m->type},
        {(float)m->axis[0], (float)m->axis[1], (float)m->axis[2], (float)peak},
        {(float)m->c0[0], (float)m->c0[1], (float)m->c0[2], (float)D->layer[s]},
        {(float)m->c90[0], (float)m->c90[1], (float)m->c90[2], (float)D->cube[s]},
        {mul[0], mul[1], mul[2], (float)v->lum[j].ies_table},
        {(float)m->spot_tb, (float)m->spot_tf, (float)m->spot_p, D->tanh_[s]}};
    if (m->type == LUX_LUM_AREA)
        q[5][0] = (float)m->width, q[5][1] = (float)m->height, q[5][2] = RDIR_AREA_SIDE;
    if (m->type == LUX_LUM_IES)
        q[5][1] = ies_cut_deg(D, s);
    memcpy(o, q, sizeof q);
}

/* The full-screen pass over the nact active slots filled in the block: added to the
 * output image (raw 0: rho/pi E), or written over it (raw 1: E itself, lux). */
static lux_status draw(rdir_ctx *D, const uint32_t *act, uint32_t nact, int raw, lux_diag *d)
{
    rnd_ctx *r = D->r;
    uint32_t ts, tx;
    bin_slots(D, act, nact, &ts, &tx);
    glBindBuffer(GL_UNIFORM_BUFFER, D->ubo_buf);
    glBufferSubData(GL_UNIFORM_BUFFER, 0, (GLsizeiptr)(4 * SLOT_VEC4 * RDIR_MAX_LIT * sizeof(float)),
                    D->ubo);
    glBindBuffer(GL_UNIFORM_BUFFER, 0);
    glBindBufferBase(GL_UNIFORM_BUFFER, 0, D->ubo_buf);
    glBindBuffer(GL_TEXTURE_BUFFER, D->buf_tiles);
    glBufferSubData(GL_TEXTURE_BUFFER, 0, (GLsizeiptr)(8 * (size_t)D->ntiles_used * 4), D->tiles);
    glBindBuffer(GL_TEXTURE_BUFFER, D->buf_list);
    glBufferSubData(GL_TEXTURE_BUFFER, 0, (GLsizeiptr)((size_t)D->pairs_kept * 4 + 4), D->list);
    glBindBuffer(GL_TEXTURE_BUFFER, 0);

    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_out);
    static const GLenum att0 = GL_COLOR_ATTACHMENT0;
    glDrawBuffers(1, &att0);
    glViewport(0, 0, (GLsizei)r->w, (GLsizei)r->h);
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    if (raw) {
        glDisable(GL_BLEND);
    } else {
        glEnable(GL_BLEND);
        glBlendFunc(GL_ONE, GL_ONE);
        glBlendEquation(GL_FUNC_ADD);
    }
    glUseProgram(D->prog_shade);
    glUniform1i(glGetUniformLocation(D->prog_shade, "u_tiles_x"), (GLint)tx);
    glUniform1i(glGetUniformLocation(D->prog_shade, "u_tile"), (GLint)ts);
    glUniform1i(glGetUniformLocation(D->prog_shade, "u_res"), (GLint)D->res);
    glUniform1i(glGetUniformLocation(D->prog_shade, "u_raw"), raw);
    const GLuint t2d[3] = {r->tex_pos, r->tex_nrm, r->tex_rho};
    for (int i = 0; i < 3; i++) {
        glActiveTexture((GLenum)(GL_TEXTURE0 + i));
        glBindTexture(GL_TEXTURE_2D, t2d[i]);
    }
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_2D_ARRAY, D->tex_shadow);
    glActiveTexture(GL_TEXTURE4);
    glBindTexture(GL_TEXTURE_2D_ARRAY, D->tex_ies);
    glActiveTexture(GL_TEXTURE5);
    glBindTexture(GL_TEXTURE_BUFFER, D->tex_tiles);
    glActiveTexture(GL_TEXTURE6);
    glBindTexture(GL_TEXTURE_BUFFER, D->tex_list);
    glActiveTexture(GL_TEXTURE0);
    glBindVertexArray(r->vao_empty);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glDisable(GL_BLEND);
    return rnd_gl_check("direct light pass", d);
}

lux_status rdir_shade(rdir_ctx *D, const double *levels, lux_diag *d)
{
    const lux_venue *v = D->v;
    uint32_t act[RDIR_MAX_LIT], nact = 0;
    for (uint32_t j = 0; j < v->nlum; j++) {
        if (!(levels[j] > 0))
            continue;
        if (D->slot[j] < 0)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL,
                                "luminaire %s is lit but has no shadow map", v->lum[j].name);
        float mul[3];
        for (int c = 0; c < 3; c++)
            mul[c] = (float)levels[j] * (D->nch3 ? v->lum[j].color[c] : 1.0f);
        fill_slot(D, j, nact, mul);
        act[nact++] = (uint32_t)D->slot[j];
    }
    if (nact == 0)
        return LUX_OK;
    return draw(D, act, nact, 0, d);
}

lux_status rdir_shade_split(rdir_ctx *D, const uint32_t *lums, uint32_t n, lux_diag *d)
{
    uint32_t act[3];
    if (n > 3)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "split pass: %u luminaires, at most 3", n);
    for (uint32_t k = 0; k < n; k++) {
        if (lums[k] >= D->nlum || D->slot[lums[k]] < 0)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "split pass: luminaire %u has no map",
                                lums[k]);
        float mul[3] = {0, 0, 0};
        mul[k] = 1.0f;
        fill_slot(D, lums[k], k, mul);
        act[k] = (uint32_t)D->slot[lums[k]];
    }
    return draw(D, act, n, 1, d);
}

/* Visibility of x (normal n) in map q of slot s (rdir_visible's lookup, the shader's). */
static int visible_in(const rdir_ctx *D, uint32_t s, int q, const double x[3], const double n[3])
{
    double o[3];
    map_origin(D, s, q, o);
    double dv[3] = {x[0] - o[0], x[1] - o[1], x[2] - o[2]};
    double dist = sqrt(dot3(dv, dv));
    if (!(dist > 1e-6))
        return 1;
    double cr = -dot3(dv, n) / dist, F[3], U[3], R[3];
    int f = 0;
    if (D->cube[s]) {
        double a[3] = {fabs(dv[0]), fabs(dv[1]), fabs(dv[2])};
        f = (a[0] >= a[1] && a[0] >= a[2]) ? (dv[0] > 0 ? 0 : 1)
            : (a[1] >= a[2])               ? (dv[1] > 0 ? 2 : 3)
                                           : (dv[2] > 0 ? 4 : 5);
    }
    layer_basis(D, s, f, F, U);
    cross3(F, U, R);
    double z = dot3(dv, F), th = D->tanh_[s];
    if (z <= 0)
        return 1;
    double u = dot3(dv, R) / (z * th) * 0.5 + 0.5, w = dot3(dv, U) / (z * th) * 0.5 + 0.5;
    if (u < 0 || w < 0 || u > 1 || w > 1)
        return 1;
    uint32_t iu = (uint32_t)(u * D->res), iw = (uint32_t)(w * D->res);
    iu = iu < D->res ? iu : D->res - 1;
    iw = iw < D->res ? iw : D->res - 1;
    size_t layer = D->layer[s] + 6u * (uint32_t)q + (uint32_t)f;
    float stored = D->depth[(layer * D->res + iw) * D->res + iu];
    double tw = 2.0 * th * z / D->res, c = cr > 0.05 ? cr : 0.05;
    double t = sqrt(fmax(0.0, 1.0 - c * c)) / c;
    double bias = tw * (1.5 + 2.0 * (t < 20.0 ? t : 20.0)) + 0.0005;
    return dist - bias <= (double)stored;
}

int rdir_visible(const rdir_ctx *D, uint32_t j, const double x[3], const double n[3])
{
    if (j >= D->nlum || D->slot[j] < 0)
        return 1;
    uint32_t s = (uint32_t)D->slot[j];
    int nq = D->lm[j].type == LUX_LUM_AREA ? 4 : 1, any = 0;
    for (int q = 0; q < nq && !any; q++)
        any = visible_in(D, s, q, x, n);
    return any;
}

/* 1 when x lies beyond slot s's ies cut (as the shader: float angle in degrees). */
static int beyond_cut(const rdir_ctx *D, uint32_t s, const lum_model *m, const double x[3])
{
    double dv[3] = {x[0] - m->pos[0], x[1] - m->pos[1], x[2] - m->pos[2]};
    double r = sqrt(dot3(dv, dv));
    if (!(r > 0))
        return 0;
    double c = fmax(-1.0, fmin(1.0, dot3(dv, m->axis) / r));
    return acos(c) * 180.0 / LUX_PI > (double)ies_cut_deg(D, s);
}

void rdir_point(const rdir_ctx *D, const double *levels, const double x[3], const double n[3],
                double rgb[3])
{
    const lux_venue *v = D->v;
    rgb[0] = rgb[1] = rgb[2] = 0;
    for (uint32_t j = 0; j < v->nlum; j++) {
        if (!(levels[j] > 0))
            continue;
        const lum_model *m = &D->lm[j];
        int cnt = lum_sample_count(m, RDIR_AREA_SIDE * RDIR_AREA_SIDE), vq[4] = {1, 1, 1, 1};
        uint32_t s = D->slot[j] >= 0 ? (uint32_t)D->slot[j] : 0;
        if (m->type == LUX_LUM_AREA && D->slot[j] >= 0)
            for (int q = 0; q < 4; q++)
                vq[q] = visible_in(D, s, q, x, n);
        if (m->type == LUX_LUM_IES && D->slot[j] >= 0 && beyond_cut(D, s, m, x))
            continue; /* the shader's cut */
        double e = 0;
        for (int k = 0; k < cnt; k++) {
            double from[3], lux = 0;
            lum_sample(m, k, cnt, x, n, from, &lux);
            int iu = k % RDIR_AREA_SIDE, iv = k / RDIR_AREA_SIDE; /* lum_sample's strata */
            e += lux * vq[(2 * iu >= RDIR_AREA_SIDE) + 2 * (2 * iv >= RDIR_AREA_SIDE)];
        }
        if (!(e > 0) || (m->type != LUX_LUM_AREA && !rdir_visible(D, j, x, n)))
            continue;
        for (int c = 0; c < 3; c++)
            rgb[c] += levels[j] * e * (D->nch3 ? v->lum[j].color[c] : 1.0);
    }
}

void rdir_close(rdir_ctx *D)
{
    if (D->r != NULL && D->r->direct == D)
        D->r->direct = NULL;
    memset(D, 0, sizeof *D);
}
