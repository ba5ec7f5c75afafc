/* A venue built in memory for render and paint tests (and the render bench): an open box
 * (floor y = 0, back wall z = 0, left wall x = 0, right wall x = L) with y up, caches on
 * a square grid over each face, and S from closed-form isotropic point sources:
 * E = I cos(theta) / d^2 at full output (no occlusion: every face sees every source).
 * Heap-allocated (tests only); fx_free releases it. */
#ifndef LUX_BOX_FIXTURE_H
#define LUX_BOX_FIXTURE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../core/venue.h"

typedef struct fx_face {
    float o[3], u[3], v[3]; /* corner and two edge vectors; normal = u x v (inward) */
    float rho;
} fx_face;

#define FX_NFACES 4
#define FX_L 4.0f /* box side, m */

static const fx_face fx_faces[FX_NFACES] = {
    {{0, 0, 0}, {0, 0, FX_L}, {FX_L, 0, 0}, 0.5f},        /* floor, normal +y */
    {{0, 0, 0}, {FX_L, 0, 0}, {0, FX_L, 0}, 0.7f},        /* back wall z = 0, normal +z */
    {{0, 0, 0}, {0, FX_L, 0}, {0, 0, FX_L}, 0.3f},        /* left wall x = 0, normal +x */
    {{FX_L, 0, 0}, {0, 0, FX_L}, {0, FX_L, 0}, 0.6f},     /* right wall x = L, normal -x */
};

static inline void fx_normal(const fx_face *f, float n[3])
{
    n[0] = f->u[1] * f->v[2] - f->u[2] * f->v[1];
    n[1] = f->u[2] * f->v[0] - f->u[0] * f->v[2];
    n[2] = f->u[0] * f->v[1] - f->u[1] * f->v[0];
    float l = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; k++)
        n[k] /= l;
}

/* Closed-form illuminance of source j at point p with normal n. */
static inline double fx_closed_E(const lux_luminaire *lum, const float p[3], const float n[3])
{
    double d[3], dd = 0, c = 0;
    for (int k = 0; k < 3; k++) {
        d[k] = (double)lum->pos[k] - p[k];
        dd += d[k] * d[k];
    }
    for (int k = 0; k < 3; k++)
        c += d[k] * n[k];
    c /= sqrt(dd);
    return c > 0 ? lum->peak_cd * c / dd : 0;
}

/* Build the box with per-face grids of g x g caches (radius = radius_factor * spacing)
 * and nlum isotropic sources of intensity I at the given positions (3 floats each). */
static inline void fx_build(lux_venue *v, int g, float radius_factor, uint32_t nlum,
                            const float *lpos, float I)
{
    memset(v, 0, sizeof *v);
    strcpy(v->name, "fixture box");
    v->up = 1;
    v->nsurfaces = FX_NFACES;
    v->surfaces = calloc(FX_NFACES, sizeof(lux_surface));
    v->nverts = 4 * FX_NFACES;
    v->verts = calloc(3 * (size_t)v->nverts, sizeof(float));
    v->ntris = 2 * FX_NFACES;
    v->tris = calloc(3 * (size_t)v->ntris, sizeof(uint32_t));
    v->tri_surface = calloc(v->ntris, sizeof(uint32_t));
    v->ncaches = (uint32_t)(FX_NFACES * g * g);
    v->caches = calloc(v->ncaches, sizeof(lux_cache));
    v->nlum = nlum;
    v->lum = calloc(nlum ? nlum : 1, sizeof(lux_luminaire));
    v->nchannels = 1;
    v->S = calloc((size_t)v->ncaches * (nlum ? nlum : 1), sizeof(float));
    float sp = FX_L / (float)g;
    uint32_t ci = 0;
    for (uint32_t f = 0; f < FX_NFACES; f++) {
        const fx_face *F = &fx_faces[f];
        lux_surface *s = &v->surfaces[f];
        snprintf(s->material, sizeof s->material, "face%u", f);
        s->rho[0] = s->rho[1] = s->rho[2] = F->rho;
        s->area = FX_L * FX_L;
        float *vt = v->verts + 12 * f;
        for (int c = 0; c < 4; c++) {
            float a = (c == 1 || c == 2) ? 1.0f : 0.0f, b = (c >= 2) ? 1.0f : 0.0f;
            for (int k = 0; k < 3; k++)
                vt[3 * c + k] = F->o[k] + a * F->u[k] + b * F->v[k];
        }
        uint32_t b0 = 4 * f, *t = v->tris + 6 * f; /* (0,1,2), (0,2,3): u x v winding */
        t[0] = b0; t[1] = b0 + 1; t[2] = b0 + 2;
        t[3] = b0; t[4] = b0 + 2; t[5] = b0 + 3;
        v->tri_surface[2 * f] = v->tri_surface[2 * f + 1] = f;
        float n[3];
        fx_normal(F, n);
        for (int i = 0; i < g; i++) {
            for (int j = 0; j < g; j++) {
                lux_cache *c = &v->caches[ci++];
                float a = ((float)i + 0.5f) / (float)g, b = ((float)j + 0.5f) / (float)g;
                for (int k = 0; k < 3; k++) {
                    c->p[k] = F->o[k] + a * F->u[k] + b * F->v[k];
                    c->n[k] = n[k];
                    c->rho[k] = F->rho;
                }
                c->r = radius_factor * sp;
                c->surface = f;
            }
        }
    }
    for (uint32_t j = 0; j < nlum; j++) {
        lux_luminaire *L = &v->lum[j];
        snprintf(L->name, sizeof L->name, "P%u", j + 1);
        L->type = LUX_LUM_ISOTROPIC;
        memcpy(L->pos, lpos + 3 * j, 3 * sizeof(float));
        L->color[0] = L->color[1] = L->color[2] = 1;
        L->peak_cd = I;
        L->flux_lm = 4.0f * 3.14159265f * I;
        L->scale = 10000;
        L->unit_id = 1;
        L->reg = j;
        L->candidate_set = -1;
        for (uint32_t i = 0; i < v->ncaches; i++)
            v->S[(size_t)j * v->ncaches + i] = (float)fx_closed_E(L, v->caches[i].p,
                                                                  v->caches[i].n);
    }
}

/* Ray from o along unit d against the faces: nearest hit distance, point, face; -1 none. */
static inline int fx_raycast(const double o[3], const double d[3], double *t_out,
                             float hit[3])
{
    int best = -1;
    double bt = INFINITY;
    for (int f = 0; f < FX_NFACES; f++) {
        const fx_face *F = &fx_faces[f];
        float n[3];
        fx_normal(F, n);
        double dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
        if (fabs(dn) < 1e-12)
            continue;
        double t = ((F->o[0] - o[0]) * n[0] + (F->o[1] - o[1]) * n[1] + (F->o[2] - o[2]) * n[2]) /
                   dn;
        if (!(t > 1e-9) || t >= bt)
            continue;
        double q[3], a = 0, b = 0, uu = 0, vv = 0;
        for (int k = 0; k < 3; k++) {
            q[k] = o[k] + t * d[k] - F->o[k];
            a += q[k] * F->u[k];
            b += q[k] * F->v[k];
            uu += (double)F->u[k] * F->u[k];
            vv += (double)F->v[k] * F->v[k];
        }
        a /= uu;
        b /= vv;
        if (a < 0 || a > 1 || b < 0 || b > 1)
            continue;
        bt = t;
        best = f;
    }
    if (best >= 0) {
        *t_out = bt;
        for (int k = 0; k < 3; k++)
            hit[k] = (float)(o[k] + bt * d[k]);
    }
    return best;
}

static inline void fx_free(lux_venue *v)
{
    free(v->surfaces);
    free(v->verts);
    free(v->tris);
    free(v->tri_surface);
    free(v->caches);
    free(v->lum);
    free(v->S);
    free(v->views);
    memset(v, 0, sizeof *v);
}

#endif
