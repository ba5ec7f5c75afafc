/* Emissive fixtures: the emitting triangles of a model grouped into the fixtures a
 * designer dims as one (DESIGN.md [venue] emissive =): per_object, the connected emitting
 * triangles of one group / object (sharing a corner position), named emit.GROUP (emit.
 * GROUP.1, .2, ... when the group holds several); per_material, every emitting triangle
 * of one material, named emit.MATERIAL. Each triangle emits from the side open to the
 * room, decided by probe rays (the side whose rays travel farther; the winding's front on
 * a tie), never from its winding alone. The bake then traces small Lambertian patches of
 * each fixture and sums their columns of S into the fixture's one column (emit_merge), so
 * the fixture is one luminaire with the total flux pi * sum L a. */
#ifndef LUX_BAKE_EMIT_H
#define LUX_BAKE_EMIT_H

#include <stdint.h>

#include "../core/status.h"
#include "../core/venue.h"
#include "import.h"
#include "rt.h"

typedef struct emit_fixture {
    char name[LUX_NAME_MAX];
    uint32_t ntris;        /* its triangles */
    double area;           /* m^2 */
    double centre[3];      /* area-weighted centroid, m */
    double normal[3];      /* unit area-weighted normal of the open sides */
} emit_fixture;

typedef struct emit_set {
    uint32_t n;            /* fixtures */
    emit_fixture *fx;      /* (size n) */
    uint32_t *tri_fix;     /* (size ntris) fixture of each triangle, UINT32_MAX: none */
    int8_t *tri_side;      /* (size ntris) +1 emits on the winding's front, -1 on its back */
} emit_set;

enum { EMIT_PER_OBJECT = 1, EMIT_PER_MATERIAL = 2 };

/* Group the triangles of the surfaces sel selects (size nsurfaces; NULL: every surface
 * with emit > 0) into fixtures by mode; rt (may be NULL: the winding decides) picks each
 * triangle's open side. Errors: LUX_ENOMEM. */
lux_status emit_find(const bake_mesh *m, const lux_rt *rt, const uint8_t *sel, int mode,
                     emit_set *out, lux_diag *d);
void emit_free(emit_set *e);

/* Sum columns [first + a_f, first + b_f) of S (rows x ncols, column-major) into column
 * first + f for each fixture f, where patch_fix (size npatch, non-decreasing) names the
 * fixture of each patch column first + p. Afterwards S holds first + nfix columns. */
void emit_merge(float *S, size_t rows, uint32_t first, const uint32_t *patch_fix,
                uint32_t npatch);

#endif
