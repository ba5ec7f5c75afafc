/* venue.ini (DESIGN.md "File contracts"): the venue, bake parameters, material overrides,
 * luminaires with their patch, the default output and views. Parsed with inih; every value
 * strictly (config/parse.h). Unknown sections or keys, duplicates, missing required keys and
 * out-of-range values are errors with the line in the diag. [candidates NAME] sets are
 * parsed by config/candidates.h (refused unless the caller gave room for them, so a bake
 * never silently drops fixtures).
 * The caller owns all storage: the section arrays and their capacities are handed in. */
#ifndef LUX_VENUE_INI_H
#define LUX_VENUE_INI_H

#include <stdint.h>

#include "../core/status.h"
#include "../core/venue.h"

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

/* Point cfg at the caller's arrays and zero the counts. */
void venue_cfg_init(venue_cfg *cfg, vcfg_material *mats, int mats_cap, vcfg_luminaire *lums,
                    int lums_cap, lux_view *views, int views_cap);

/* Parse path into cfg. Errors: LUX_ENOENT / LUX_EIO (cannot open or read), LUX_EINVAL /
 * LUX_EFORMAT (bad content; diag.line is the line), LUX_ERANGE (more sections than the
 * capacities). Never prints. */
lux_status venue_ini_load(const char *path, venue_cfg *cfg, lux_diag *d);

/* The same, from text in memory (tests, patch files). */
lux_status venue_ini_parse(const char *text, venue_cfg *cfg, lux_diag *d);

#endif
