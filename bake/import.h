/* Model import through assimp's C API: every triangle of every mesh instance in the node
 * tree, transformed to world space and scaled to metres (`unit =`); nothing is rotated
 * (`up =` only orients views and panels). One surface per (material name, group name)
 * pair, with the material's diffuse colour (Kd) as reflectance; venue.ini [material]
 * sections then override it (import_materials). The mesh is heap-owned (import_free). */
#ifndef LUX_IMPORT_H
#define LUX_IMPORT_H

#include <stdint.h>

#include "../core/venue_spec.h"
#include "../core/status.h"
#include "../core/venue.h"

/* Warnings from library code go to the caller's sink; it decides whether to print. */
typedef struct bake_log {
    void (*warn)(void *ctx, const char *msg);
    void *ctx;
} bake_log;

/* printf-style warning through log (log or log->warn may be NULL). */
void bake_warn(const bake_log *log, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

typedef struct bake_mesh {
    uint32_t nverts;    float *verts;        /* (size 3*nverts) metres */
    uint32_t ntris;     uint32_t *tris;      /* (size 3*ntris) */
    uint32_t *tri_surface;                   /* (size ntris) */
    uint32_t nsurfaces; lux_surface *surfaces; /* (size nsurfaces) rho as in the model */
    float lo[3], hi[3];                      /* bounding box, m */
    /* appended: emitted colour per surface (MTL Ke, glTF emissive), linear RGB taken as
     * cd/m^2; surfaces[s].emit is its luminance. */
    float *emit_rgb;                         /* (size 3*nsurfaces) */
    uint32_t emit_cap;
    /* appended: import hygiene (bake/hygiene.h) */
    uint32_t n_degenerate;                   /* zero-area triangles dropped */
    uint32_t n_duplicate;                    /* triangles dropped as copies of another
                                                (same corners, either winding) */
    double hygiene_s;                        /* wall clock of finding them */
    /* appended: connected parts (core/parts.h), set by caches_mesh_parts */
    uint32_t *tri_part;                      /* (size ntris) */
    double parts_s;                          /* wall clock of finding them */
} bake_mesh;

/* Import path (any format assimp reads), scaling coordinates by unit_m. Degenerate
 * (zero-area) triangles and copies of a triangle (same three corners in any order, so
 * also a face duplicated back to back) are dropped and counted (n_degenerate,
 * n_duplicate). Errors: LUX_ENOENT (missing), LUX_EIO (unreadable),
 * LUX_EFORMAT (assimp refused it; NaN/Inf coordinates — line given for OBJ files; no
 * triangles). Keeps stdout clean while assimp runs. */
lux_status import_model(const char *path, double unit_m, bake_mesh *m, lux_diag *d);

/* Apply venue.ini [material NAME] overrides (NAME must name a material of the model:
 * LUX_EINVAL with the section's line otherwise), then clamp model reflectances to
 * [0, 0.99], warning once per clamped material. */
lux_status import_materials(bake_mesh *m, const venue_cfg *cfg, const bake_log *log,
                            lux_diag *d);

void import_free(bake_mesh *m);

#endif
