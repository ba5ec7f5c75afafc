/* A test venue built in memory with closed-form photometry, no baker involved.
 * Floor (z = 0, normal +z): caches on a grid over [0,4] x [0,4]; x < 2 is material
 * "stage_floor", x >= 2 "house_floor", both in group "floor". A cyclorama wall at y = 4
 * facing -y (material "cyc", no group), and a black masking strip (material "masking",
 * reflectance 0) at x = 4 facing -x. Point (isotropic) luminaires hang at z = 3; the
 * direct illuminance at a cache is E = I cos(theta) / d^2 (cos clamped at 0), which is
 * S exactly: the runtime does not care how S was made. In a 3-channel venue each
 * luminaire has a colour and S(channel k) = colour_k * E. */
#ifndef LUX_VENUE_FIXTURE_H
#define LUX_VENUE_FIXTURE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../core/venue.h"

#define FX_SURF 4
#define FX_MAX_CACHES 512
#define FX_MAX_LUM 64

typedef struct fx_venue {
    lux_venue v;
    lux_surface surf[FX_SURF];
    lux_cache caches[FX_MAX_CACHES];
    lux_luminaire lum[FX_MAX_LUM];
    lux_view view;
    float verts[3 * 16];        /* preview geometry: four quads */
    uint32_t tris[3 * 8], tri_surface[8];
    float *S; /* malloc'd (size nchannels*ncaches*nlum) */
} fx_venue;

/* Quad a b c d (counter-clockwise seen from its front) of surface s as two triangles. */
static inline void fx_quad(fx_venue *f, const float q[12], uint32_t s)
{
    uint32_t v0 = f->v.nverts;
    memcpy(f->verts + 3 * v0, q, 12 * sizeof(float));
    f->v.nverts += 4;
    uint32_t t = f->v.ntris;
    uint32_t idx[6] = {v0, v0 + 1, v0 + 2, v0, v0 + 2, v0 + 3};
    memcpy(f->tris + 3 * t, idx, sizeof idx);
    f->tri_surface[t] = f->tri_surface[t + 1] = s;
    f->v.ntris += 2;
}

static inline void fx_surface(lux_surface *s, const char *mat, const char *grp, float rho)
{
    memset(s, 0, sizeof *s);
    snprintf(s->material, sizeof s->material, "%s", mat);
    snprintf(s->group, sizeof s->group, "%s", grp);
    s->rho[0] = s->rho[1] = s->rho[2] = rho;
    s->area = 1;
}

static inline void fx_cache(fx_venue *f, float x, float y, float z, float nx, float ny, float nz,
                     uint32_t surface)
{
    lux_cache *c = &f->caches[f->v.ncaches++];
    memset(c, 0, sizeof *c);
    c->p[0] = x, c->p[1] = y, c->p[2] = z;
    c->n[0] = nx, c->n[1] = ny, c->n[2] = nz;
    c->r = 0.3f;
    for (int k = 0; k < 3; k++)
        c->rho[k] = f->surf[surface].rho[k];
    c->surface = surface;
}

/* Closed-form direct illuminance of an isotropic point of intensity I at a cache. */
static inline double fx_direct(const lux_luminaire *l, const lux_cache *c)
{
    double d[3], d2 = 0, cosn = 0;
    for (int k = 0; k < 3; k++) {
        d[k] = (double)l->pos[k] - (double)c->p[k];
        d2 += d[k] * d[k];
    }
    for (int k = 0; k < 3; k++)
        cosn += d[k] * (double)c->n[k];
    cosn /= sqrt(d2);
    return cosn > 0 ? (double)l->peak_cd * cosn / d2 : 0;
}

/* Build the venue: grid g x g floor caches, a 4 x 3 wall, 3 masking caches, nlum lights
 * on a ring (so S has full column rank), nchannels 1 or 3. */
static inline void fx_build(fx_venue *f, int g, int nlum, uint32_t nchannels)
{
    memset(f, 0, sizeof *f);
    lux_venue *v = &f->v;
    snprintf(v->name, sizeof v->name, "fixture");
    fx_surface(&f->surf[0], "stage_floor", "floor", 0.5f);
    fx_surface(&f->surf[1], "house_floor", "floor", 0.25f);
    fx_surface(&f->surf[2], "cyc", "", 0.8f);
    fx_surface(&f->surf[3], "masking", "", 0.0f);
    v->nsurfaces = FX_SURF;
    v->surfaces = f->surf;
    for (int i = 0; i < g; i++)
        for (int j = 0; j < g; j++) {
            float x = 4.0f * ((float)i + 0.5f) / (float)g, y = 4.0f * ((float)j + 0.5f) / (float)g;
            fx_cache(f, x, y, 0, 0, 0, 1, x < 2 ? 0u : 1u);
        }
    for (int i = 0; i < 4; i++)
        for (int k = 0; k < 3; k++)
            fx_cache(f, 0.5f + (float)i, 4, 0.5f + (float)k, 0, -1, 0, 2);
    for (int k = 0; k < 3; k++)
        fx_cache(f, 4, 2, 0.5f + (float)k, -1, 0, 0, 3);
    v->caches = f->caches;
    v->nlum = (uint32_t)nlum;
    v->lum = f->lum;
    for (int j = 0; j < nlum; j++) {
        lux_luminaire *l = &f->lum[j];
        memset(l, 0, sizeof *l);
        snprintf(l->name, sizeof l->name, "L%02d", j);
        double a = 2 * 3.14159265358979 * j / nlum;
        double r = 0.6 + 1.2 * (j % 2);
        l->pos[0] = (float)(2 + r * cos(a));
        l->pos[1] = (float)(2 + r * sin(a));
        l->pos[2] = 3;
        l->aim[2] = -1;
        l->across[0] = 1;
        l->color[0] = l->color[1] = l->color[2] = 1;
        if (nchannels == 3) { /* a few tinted units, normalised to luminance 1 */
            float t[3] = {1.0f + 0.3f * (float)(j % 3 == 0), 1.0f, 1.0f + 0.5f * (float)(j % 3 == 1)};
            float y = 0.2126f * t[0] + 0.7152f * t[1] + 0.0722f * t[2];
            for (int k = 0; k < 3; k++)
                l->color[k] = t[k] / y;
        }
        l->peak_cd = 500.0f + 100.0f * (float)j;
        l->flux_lm = l->peak_cd * 4.0f * 3.14159265f;
        l->unit_id = 1;
        l->reg = (uint32_t)j;
        l->curve = j % 2 ? LUX_CURVE_SQUARE : LUX_CURVE_LINEAR;
        l->scale = 10000;
        l->candidate_set = -1;
    }
    v->nchannels = nchannels;
    size_t m = (size_t)nchannels * v->ncaches;
    f->S = calloc(m * (size_t)nlum, sizeof(float));
    for (int j = 0; j < nlum; j++)
        for (uint32_t k = 0; k < nchannels; k++)
            for (uint32_t i = 0; i < v->ncaches; i++)
                f->S[(size_t)j * m + k * v->ncaches + i] =
                    (float)(fx_direct(&f->lum[j], &f->caches[i]) *
                            (nchannels == 3 ? (double)f->lum[j].color[k] : 1.0));
    v->S = f->S;
    snprintf(f->view.name, sizeof f->view.name, "front");
    f->view.eye[1] = -3, f->view.eye[2] = 1.7f;
    f->view.target[0] = 2, f->view.target[1] = 2;
    f->view.fov_deg = 50;
    v->nviews = 1;
    v->views = &f->view;
    v->bake.channels = nchannels;
    v->bake.bounces = 0;
    v->bake.spacing = 4.0f / (float)g;
    v->bake.rays = 0;
    snprintf(v->bake.reasons, sizeof v->bake.reasons, "test fixture: direct light only");
    v->up = 2;
    /* preview triangles over the same surfaces the caches sample */
    v->verts = f->verts;
    v->tris = f->tris;
    v->tri_surface = f->tri_surface;
    const float stage[12] = {0, 0, 0, 2, 0, 0, 2, 4, 0, 0, 4, 0};
    const float house[12] = {2, 0, 0, 4, 0, 0, 4, 4, 0, 2, 4, 0};
    const float cyc[12] = {0, 4, 0, 4, 4, 0, 4, 4, 3, 0, 4, 3};
    const float mask[12] = {4, 1.5f, 0, 4, 1.5f, 3, 4, 2.5f, 3, 4, 2.5f, 0};
    fx_quad(f, stage, 0);
    fx_quad(f, house, 1);
    fx_quad(f, cyc, 2);
    fx_quad(f, mask, 3);
}

static inline void fx_free(fx_venue *f)
{
    free(f->S);
    f->S = NULL;
}

/* Write text to path (tests' scratch files). */
static inline int fx_write_text(const char *path, const char *text)
{
    FILE *fp = fopen(path, "w");
    if (fp == NULL)
        return -1;
    fputs(text, fp);
    return fclose(fp);
}

/* A scratch path under $LUX_TMP (or /tmp) unique to this process. */
static inline const char *fx_tmp(const char *name)
{
    static char buf[8][512];
    static int k;
    const char *dir = getenv("LUX_TMP");
    char *p = buf[k++ % 8];
    snprintf(p, 512, "%s/fx%ld_%s", dir != NULL ? dir : "/tmp", (long)getpid(), name);
    return p;
}

#endif
