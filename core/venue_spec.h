/* The parsed venue.ini: the plain data config/ fills (config/venue_ini.h, candidates.h,
 * grid_ini.h read the file) and bake/ reads (bake/bake.h bakes a spec), so that neither
 * folder includes the other (cli -> bake | render | config | hal -> core). Field meanings
 * and defaults are venue.ini's (DESIGN.md "File contracts"). */
#ifndef LUX_VENUE_SPEC_H
#define LUX_VENUE_SPEC_H

#include <stdint.h>

#include "limits.h"
#include "venue.h"

/* --- venue, materials, luminaires, views (config/venue_ini.h) ---------------------- */

typedef struct vcfg_material {    /* [material NAME] */
    char name[LUX_NAME_MAX];
    float rho[3];                 /* linear RGB, each in [0, 0.99] */
    int line;                     /* line of the section header */
    int sides;                    /* sides = : 0 auto (from the geometry), 1 or 2; when
                                     sides is given, reflectance may be left out (rho[0] < 0:
                                     keep the model's) */
    int sides_given;              /* 1 when the section has a sides = key */
} vcfg_material;

typedef struct vcfg_luminaire {   /* [luminaire NAME] */
    lux_luminaire l;              /* name, type, pos, aim (unit), across (as given, or 0
                                     for the default), color (luminance 1), beam/field,
                                     size, patch; peak_cd / flux_lm as given (0 when not
                                     given; area: peak_cd = luminance * width * height) */
    double luminance;             /* area: cd/m^2 (0 when not given) */
    char ies[LUX_TEXT_MAX];       /* ies: file path as written (relative to the venue file) */
    int line;                     /* line of the section header */
    /* parse state (private to the parser) */
    unsigned given;               /* keys given, as bits */
    int aim_kind;                 /* 0 default (down), 1 a point, 2 down */
    double aim_pt[3];
} vcfg_luminaire;

typedef struct venue_cfg {
    char name[LUX_NAME_MAX];      /* [venue] name (default: the section-less file name) */
    char model[LUX_TEXT_MAX];     /* [venue] model, as written (relative to the venue file) */
    int model_line;
    double unit_m;                /* metres per model unit (m 1, cm 0.01, ...) */
    uint32_t up;                  /* 0 x, 1 y, 2 z (default y) */
    uint64_t memory;              /* bytes (default 64 MiB) */
    double spacing;               /* [bake] m (default 0.25) */
    int rays;                     /* [bake] gather rays per cache (default 1000) */
    int bounces;                  /* [bake] count, or -1 for auto (default) */
    char output_to[LUX_TEXT_MAX]; /* [output] to, "" when absent */

    vcfg_material *mats;  int nmats,  mats_cap;   /* caller-owned (size mats_cap) */
    vcfg_luminaire *lums; int nlums,  lums_cap;   /* caller-owned (size lums_cap) */
    lux_view *views;      int nviews, views_cap;  /* caller-owned (size views_cap) */
    /* appended for candidate sets and emissive materials (config/candidates.h) */
    struct vcfg_candidates *cands; int ncands, cands_cap; /* caller-owned (size cands_cap) */
    int emissive;                 /* [venue] emissive = per_object (or luminaires): 1,
                                     per_material: 2, off (default): 0 (VCFG_EMIT_*) */
    /* appended for calculation grids (config/grid_ini.h) */
    struct vcfg_grid *grids; int ngrids, grids_cap;       /* caller-owned (size grids_cap) */
    /* appended (issue 17): [bake] transfer = dense | lowrank | auto (VCFG_XFER_*), and
       rank_error = the relative error target of a low-rank bounced part (default 0.05) */
    int transfer;
    double rank_error;
} venue_cfg;

enum { VCFG_XFER_AUTO = 0, VCFG_XFER_DENSE = 1, VCFG_XFER_LOWRANK = 2 };

enum { VCFG_EMIT_OFF = 0, VCFG_EMIT_PER_OBJECT = 1, VCFG_EMIT_PER_MATERIAL = 2 };

/* --- [candidates NAME] sets (config/candidates.h) ------------------------------------ */

#define CAND_MAX_POINTS LUX_CAND_POINTS_MAX /* explicit points per set (core/limits.h) */

typedef enum cand_place {
    CAND_NONE = 0,
    CAND_SURFACE = 1,       /* on surfaces by material or group name */
    CAND_POINTS = 2,        /* at the given points */
    CAND_LINE = 3           /* along a bar from pts[0] to pts[1] */
} cand_place;

typedef enum cand_aim {
    CAND_AIM_DOWN = 0,      /* along -up (default) */
    CAND_AIM_NORMAL = 1,    /* along the surface normal (surface sets; else down) */
    CAND_AIM_POINT = 2      /* towards aim_pt */
} cand_aim;

typedef struct vcfg_candidates {
    char name[LUX_NAME_MAX];
    int line;                       /* line of the section header */
    int place;                      /* cand_place */
    char surfaces[LUX_LIST_MAX];    /* surface = ..., comma-separated names as written */
    int npoints;
    double pts[CAND_MAX_POINTS][3]; /* points, or the two ends of the line; m */
    double spacing;                 /* m; 0 when not given */
    int aim;                        /* cand_aim */
    double aim_pt[3];
    long max;                       /* refuse to generate more than this; 0: no limit */
    vcfg_luminaire proto;           /* type and photometry (pos and aim set per candidate) */
} vcfg_candidates;

/* --- [grid NAME] calculation grids (config/grid_ini.h) ------------------------------- */

typedef struct vcfg_grid {
    char name[LUX_NAME_MAX];
    int line;                       /* line of the section header */
    int kind;                       /* lux_grid_kind, -1 until a place key is given */
    double a[2], b[2];              /* plane corners / vertical line ends, plan m */
    double h0, h1;                  /* plane: h0; vertical: h0..h1; m */
    int absolute;                   /* heights are levels along up, not above the floor */
    int has_height;
    char surfaces[LUX_LIST_MAX];    /* surface = ..., comma-separated names as written */
    int facing;                     /* vertical: 0 not given, 1 a point, 2 normal */
    double facing_pt[3];
    double spacing;                 /* m; 0: the default from the size */
} vcfg_grid;

#endif
