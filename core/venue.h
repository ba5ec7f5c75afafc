/* The venue as the runtime holds it: everything luxbake computes and luxpaint needs.
 * One struct owns counts and pointers into the arena (or, in luxbake, into heap blocks
 * the baker owns). Units: metres, lux (lm/m^2), candela, lumens, cd/m^2.
 * Invariants: every index (cache -> surface, triangle -> vertex/surface) is < its count;
 * normals are unit length; S is dense, float, column-major with m = channels * ncaches
 * rows and nlum columns: E(channel c, cache i) = sum_j S[j*m + c*ncaches + i] * level_j.
 * Extend structs only by appending fields (the .lpv layout is versioned by lpv.c). */
#ifndef LUX_VENUE_H
#define LUX_VENUE_H

#include <stddef.h>
#include <stdint.h>

#include "limits.h"

typedef enum lux_lum_type {
    LUX_LUM_ISOTROPIC = 0,
    LUX_LUM_LAMBERTIAN = 1,
    LUX_LUM_SPOT = 2,
    LUX_LUM_AREA = 3,
    LUX_LUM_IES = 4
} lux_lum_type;

/* Dimmer laws: control value from light output. More lookup laws are appended. */
typedef enum lux_curve {
    LUX_CURVE_LINEAR = 0, /* control = output */
    LUX_CURVE_SQUARE = 1, /* output = control^2, control = sqrt(output) */
    LUX_CURVE_SCURVE = 2, /* lookup table: analogue-style S law (core/dimmer.c) */
    LUX_CURVE_INVSQUARE = 3 /* lookup table: "inverse square" law, output ~ sqrt(control) */
} lux_curve;

typedef struct lux_surface {   /* one named material (targets select by these names) */
    char material[LUX_NAME_MAX];
    char group[LUX_NAME_MAX];  /* model group / object name, "" when none */
    float rho[3];              /* diffuse reflectance, linear RGB, each in [0, 0.99] */
    float area;                /* total area, m^2 */
    float emit;                /* emitted luminance, cd/m^2 (0: not emissive) */
    uint32_t owner;            /* appended (.lpv 2): the first surface of the same material;
                                  caches blend only within one owner (core/interp.h), so
                                  a rug never takes the floor's light, while the groups of
                                  one stage floor blend without seams */
} lux_surface;

typedef struct lux_cache {
    float p[3];                /* position, m */
    float n[3];                /* unit normal */
    float r;                   /* interpolation radius, m */
    float rho[3];              /* reflectance at the cache (copy of its surface's) */
    uint32_t surface;          /* index into surfaces */
} lux_cache;

typedef struct lux_luminaire {
    char name[LUX_NAME_MAX];   /* "FOH1", or "SET.017" for a candidate */
    uint32_t type;             /* lux_lum_type */
    float pos[3];              /* m */
    float aim[3];              /* unit direction of the beam axis */
    float across[3];           /* unit direction of C0 / panel width */
    float color[3];            /* linear RGB, luminance 1 */
    float peak_cd;             /* peak intensity at full output, cd */
    float flux_lm;             /* total flux at full output, lm */
    float watts;               /* electrical power at full, 0 when unknown */
    float beam_deg, field_deg; /* spot: full angles at 50 % and 10 % of peak */
    float size[2];             /* area: width, height, m */
    uint32_t unit_id;          /* patch: Modbus unit id (1..247) */
    uint32_t reg;              /* patch: 0-based holding register */
    uint32_t curve;            /* patch: lux_curve */
    uint32_t scale;            /* patch: register value at full (default 10000) */
    int32_t candidate_set;     /* -1: hung luminaire; else index of its candidate set */
    /* appended (issue 18): DMX patch (OLA) and where the photometry came from */
    uint32_t universe;         /* patch: DMX universe, 0: not on DMX (then unit_id/reg) */
    uint32_t address;          /* patch: DMX slot 1..512 (the coarse one of a 16-bit pair) */
    uint32_t address_fine;     /* patch: fine slot of a 16-bit pair, 1..512; 0: 8-bit */
    char phot_file[LUX_NAME_MAX]; /* ies / photometry file, base name; "" for none */
    uint32_t phot_format;      /* 0 none, 1 LM-63, 2 EULUMDAT (IES_FORMAT_*) */
    float phot_stated_lm;      /* luminaire flux the file states, lm; -1: states none */
    uint32_t ies_table;        /* type ies: index into the venue's ies tables */
} lux_luminaire;

typedef struct lux_view {
    char name[LUX_NAME_MAX];
    float eye[3], target[3];   /* m */
    float fov_deg;             /* vertical field of view, degrees */
    uint32_t width, height;    /* pixels (0: use the default 1280x720) */
    float exposure_ev;         /* fixed exposure when has_exposure */
    uint32_t has_exposure;
} lux_view;

typedef struct lux_bake_info { /* what luxbake simulated, and why (luxpaint info) */
    uint32_t channels;         /* 1 (all grey) or 3 */
    uint32_t bounces;          /* bounces used */
    float last_bounce_energy;  /* fraction of the total added by the last bounce */
    float spacing;             /* cache spacing, m */
    uint32_t rays;             /* gather rays per cache */
    uint32_t seed;
    float s_error;             /* compression error: max_i sum_j |dS_ij| / sum_j S_ij */
    float s_drop;              /* relative threshold below which S entries were dropped */
    float bake_seconds;
    char reasons[LUX_TEXT_MAX];/* e.g. "1 channel: all materials and luminaires grey; ..." */
    /* appended (.lpv version 2): import hygiene, what the model carried and what the
       geometry decided (bake/hygiene.h, bake/caches.h) */
    uint32_t degenerate;       /* zero-area triangles dropped */
    uint32_t duplicates;       /* copies of a triangle dropped (either winding) */
    uint32_t coplanar;         /* triangles lying under a parallel surface (rug, poster) */
    uint32_t flipped;          /* triangles lit only on the back of their winding */
    uint32_t two_sided;        /* triangles with caches on both sides */
    uint32_t covered;          /* cache candidates dropped as covered */
} lux_bake_info;

typedef enum lux_grid_kind {   /* [grid NAME] in venue.ini */
    LUX_GRID_PLANE = 0,        /* horizontal plane at a height */
    LUX_GRID_SURFACE = 1,      /* points on a named surface, its normal */
    LUX_GRID_VERTICAL = 2      /* a vertical band facing a direction */
} lux_grid_kind;

typedef struct lux_grid {      /* a calculation grid: receivers, not surfaces */
    char name[LUX_NAME_MAX];
    uint32_t kind;             /* lux_grid_kind */
    uint32_t first;            /* index of its first point in the venue's grid points */
    uint32_t npoints;          /* points of this grid (consecutive from first) */
    float spacing;             /* m */
} lux_grid;

typedef struct lux_venue {
    char name[LUX_NAME_MAX];
    char output_to[LUX_TEXT_MAX]; /* default Modbus address, "" when none */
    uint64_t memory_budget;       /* bytes (venue.ini memory =), 0 = default */
    uint32_t up;                  /* vertical axis: 0 x, 1 y, 2 z */
    lux_bake_info bake;

    uint32_t nsurfaces;  lux_surface *surfaces;    /* (size nsurfaces) */
    uint32_t ncaches;    lux_cache *caches;        /* (size ncaches) */
    uint32_t nlum;       lux_luminaire *lum;       /* (size nlum) */
    uint32_t nviews;     lux_view *views;          /* (size nviews) */
    uint32_t nverts;     float *verts;             /* preview geometry (size 3*nverts) */
    uint32_t ntris;      uint32_t *tris;           /* vertex indices (size 3*ntris) */
    uint32_t *tri_surface;                         /* surface of each triangle (size ntris) */
    uint32_t nchannels;                            /* rows of S = nchannels * ncaches */
    float *S;                                      /* (size nchannels*ncaches*nlum) */
    /* Calculation grids: rows of S for receiver points, the direct part exact at each
       point and the bounced part gathered from the caches, laid out like S with
       ngpoints in place of ncaches: E(c, point i) = sum_j (Gd + Gb)[j*mg + c*ngpoints + i]
       * level_j, mg = nchannels * ngpoints. All NULL / 0 when the venue has no grids. */
    uint32_t ngrids;     lux_grid *grids;          /* (size ngrids) */
    uint32_t ngpoints;                             /* points of all grids */
    float *gp_pos;                                 /* (size 3*ngpoints) position, m */
    float *gp_nrm;                                 /* (size 3*ngpoints) unit receiver normal */
    float *G_direct;                               /* (size nchannels*ngpoints*nlum) lux */
    float *G_bounced;                              /* (size nchannels*ngpoints*nlum) lux */
    /* The direct part of S (first-bounce light, S0 of the bake), laid out like S; S itself
       stays the total, so S - S_direct is the bounced part. NULL when the venue carries no
       split (a venue written without one: its S is all "bounced"). */
    float *S_direct;                               /* (size nchannels*ncaches*nlum) lux */
    uint32_t nies;       struct lux_ies *ies;      /* LM-63 tables of ies luminaires
                                                      (size nies; lux_luminaire.ies_table) */
    /* Form of S in memory (issue 17; core/sop.h says how E = S x reads each form). */
    uint32_t s_form;                               /* lux_s_form */
    uint32_t *sd_ptr;                              /* LOWRANK: (size nlum+1) */
    uint32_t *sd_idx;                              /* LOWRANK: (size sd_ptr[nlum]) cache */
    float *sd_val;                                 /* LOWRANK: (size sd_ptr[nlum]) lux */
    uint32_t s_rank;                               /* LOWRANK: k */
    float s_rank_error;                            /* LOWRANK: recorded relative error */
    float *sb_U;                                   /* LOWRANK: (size m*k) column-major */
    float *sb_C;                                   /* LOWRANK: (size k*nlum) column-major */
    /* Connected parts (core/parts.h), computed from the geometry when the venue is loaded
       or baked, not stored: caches blend only into the part they lie on. NULL: blend by
       lux_surface.owner. */
    uint32_t *tri_part;                            /* (size ntris) lowest triangle of the part */
    uint32_t *cache_part;                          /* (size ncaches) part the cache lies on */
    /* appended (.lpv 4): how far each cache reaches along its surface before geometry
       blocks it, LUX_REACH_DIRS bytes a cache (core/interp.h); NULL: no reach rule */
    uint8_t *cache_reach;                          /* (size LUX_REACH_DIRS * ncaches) */
} lux_venue;

typedef enum lux_s_form {
    LUX_S_DENSE = 0,     /* S (and S_direct) dense float m x n */
    LUX_S_LOWRANK = 1    /* Sd sparse single-channel + Sb = U C */
} lux_s_form;

#endif
