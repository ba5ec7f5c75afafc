/* The solve with targets on calculation grids (TARGETS.ini [target X] grid = G):
 *     minimise ||W (A x - b)||^2 + ||Wg (Ag x - bg)||^2 + mu ||x||^2
 *     subject to  0 <= x <= u  and, for every point i of a grid with a range,
 *         E_i >= min,   E_i <= max,   E_i >= U0 * mean_k(E_k)   (U0 = Emin/Em at least)
 * A, b, W are the caches' rows (core/targets); Ag = G_direct + G_bounced, the grid rows
 * laid out like S (core/venue.h), with bg = the level and Wg = the importance of an
 * illuminance = target (a white level in every channel, as a cache target's) and weight 0
 * elsewhere. E_i is photometric: the grid row itself in a one-channel venue, the Rec. 709
 * luminance of the three channel rows in a three-channel one (the weights tgt_luminance
 * uses), so min/max are lux a meter reads. Several targets on one grid combine: the
 * largest min, the smallest max, the largest U0 hold (each constraint remembers the
 * target it came from). The constraints are hard (core/lsi): the solve meets them all or
 * says it cannot, with the look that misses the worst of them by the least.
 * Memory: everything from the arena at start-up (gsolve_bytes), nothing after. */
#ifndef LUX_GSOLVE_H
#define LUX_GSOLVE_H

#include <stddef.h>
#include <stdint.h>

#include "arena.h"
#include "lsi.h"
#include "status.h"
#include "targets.h"
#include "venue.h"

enum { GS_MIN = 0, GS_MAX = 1, GS_UNIFORMITY = 2 };

typedef struct gsolve {
    uint32_t nch, ngp;     /* channels, grid points */
    int n, mg;             /* luminaires; grid rows = nch * ngp */
    double *Ag;            /* (size mg*n) grid rows, column-major */
    double *Gp;            /* (size ngp*n) photometric rows (Ag itself when nch == 1) */
    double *bg, *wg;       /* (size mg) level targets and weights of the current solve */
    double *C;             /* (size 3*ngp*n) constraint rows, column-major, ld 3*ngp */
    double *d;             /* (size 3*ngp) right-hand sides */
    uint32_t *c_point;     /* (size 3*ngp) global grid point of each constraint */
    uint8_t *c_kind;       /* (size 3*ngp) GS_MIN / GS_MAX / GS_UNIFORMITY */
    uint8_t *c_req;        /* (size 3*ngp) index of the target it came from */
    double *c_bound;       /* (size 3*ngp) the target's value: lux, or U0 */
    double *E;             /* (size ngp) scratch: the light at the grid points */
    int nc;                /* constraints of the current solve */
    lsi_workspace *ws;
} gsolve;

typedef struct gsolve_result {
    lsi_result lsi;
    int nconstraints;      /* constraint rows of the solve */
    int ngrid_rows;        /* grid rows with a level target */
} gsolve_result;

/* A constraint as a designer reads it. */
typedef struct gsolve_miss {
    uint32_t req;          /* index into t->grid */
    uint32_t point;        /* point within its grid (0-based, GRID.csv's row order) */
    int kind;              /* GS_MIN / GS_MAX / GS_UNIFORMITY */
    double bound;          /* min or max (lux) or U0 */
    double got;            /* E_i (lux) for min/max, E_i / mean for uniformity */
    double miss_lux;       /* how far E_i is on the wrong side, lux (> 0: missed) */
} gsolve_miss;

/* Arena bytes gsolve_init needs for a venue of nch channels, ngp grid points, n
 * luminaires (0 when ngp == 0: nothing is reserved). */
size_t gsolve_bytes(uint32_t nch, uint32_t ngp, uint32_t n);

/* Take the arrays and copy the venue's grid rows (as double). Errors: LUX_ENOMEM,
 * LUX_EINVAL (no grid rows in v, or counts out of range). */
lux_status gsolve_init(gsolve *g, lux_arena *a, const lux_venue *v);

/* Solve the problem above for t's grid targets; A (m x n, lda m), b, w (size m) are the
 * caches' rows, u (size n) the bounds. x (size n) receives the levels. Returns LUX_OK,
 * LUX_EINFEAS (x misses by the least possible; see gsolve_misses), LUX_ENOCONV,
 * LUX_EINVAL. Never allocates. */
lux_status gsolve_run(gsolve *g, const lux_venue *v, const tgt_set *t, const double *A, int m,
                      const double *b, const double *w, const double *u, double mu,
                      double *x, gsolve_result *r);

/* out (size ngp) := the photometric illuminance of every grid point at levels x, lux. */
void gsolve_light(const gsolve *g, const double *x, double *out);

/* The constraints of the latest solve, evaluated at levels x: the ones missed by more
 * than tol_lux go into out (up to cap, worst first not guaranteed: in constraint order);
 * returns how many are missed in all. *worst (may be NULL) gets the largest miss (lux). */
int gsolve_misses(const gsolve *g, const lux_venue *v, const double *x, double tol_lux,
                  gsolve_miss *out, int cap, double *worst);

/* Build the constraint rows of t's grid targets (as gsolve_run does) without solving, so
 * that gsolve_misses evaluates any levels against them (luxpaint report). Errors:
 * LUX_EINVAL (g not initialised for v), LUX_ERANGE (a target names no grid of v). */
lux_status gsolve_build(gsolve *g, const lux_venue *v, const tgt_set *t, gsolve_result *r);

#endif
