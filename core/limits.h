/* The limits of luxpaint in one place: sizes of names, lists and tables that the
 * parsers, the .lpv format, the baker and the runtime share. Headers that used to define
 * these include this one and keep the names. Where one limit depends on another, the
 * dependency is checked at compile time. */
#ifndef LUX_LIMITS_H
#define LUX_LIMITS_H

/* text */
#define LUX_NAME_MAX 64            /* names incl. terminating NUL */
#define LUX_TEXT_MAX 256           /* free text: output address, reasons */
#define AFILE_TMP_MAX 4096         /* a path and its temporary name (core/afile.h) */

/* INI values (config/) */
#define LUX_LIST_MAX 4096          /* a list of names (surface = a, b, ...), bytes */
#define LUX_VALUE_MAX (64 * 1024)  /* one INI value, continuation lines joined, bytes */
#define LUX_VALUE_MAX_TEXT "65536" /* the same, for messages */
#define LUX_CAND_POINTS_MAX 1024   /* explicit points = of one [candidates] set */
#define LUX_CAND_POINTS_MAX_TEXT "1024"
#define CFG_PAINT_STROKES_MAX 64   /* strokes per [paint] section (config/targets.h) */
#define MTX_LINE_MAX 1024          /* a Matrix Market line, newline included (core/mtx.h) */

/* a venue as the .lpv holds it (core/lpv.c checks a file against these) */
#define LUX_LUM_MAX (1u << 16)     /* luminaires */
#define LUX_GPOINTS_MAX (1u << 22) /* calculation-grid points, all grids */
#define VIEW_MAX_SIDE 16384u       /* largest image side accepted (core/view.h) */

/* the baker (bake/) */
#define CAND_MAX_TOTAL 60000u      /* generated luminaires per bake (bake/candidates.h) */
#define GRID_MAX_POINTS 1000000u   /* all grids of a venue together (bake/grids.h) */

/* photometry tables (core/ies.h) */
#define IES_MAX_ANGLES 721         /* vertical or horizontal angles of one table */

/* painting (core/paint.h, cli/lp_paint.c) */
#define PAINT_MAX_SAMPLES 4096u    /* painted pixels used per stroke (evenly thinned beyond) */
#define PAINT_MAX_REACH 64u        /* caches that may reach one surface point */
#define LP_PAINT_MAX_STROKES CFG_PAINT_STROKES_MAX /* --stroke values of luxpaint paint */

/* outputs and devices (cli/, hal/) */
#define PLAN_PNG_MAX 1024u         /* longest side of the plan view, pixels */
#define HAL_DMX_MAX_UNIVERSES 32   /* universes one DMX output address may list */
#define RACK_MAX_UNITS 16          /* unit ids one simulated rack answers */
#define HAL_FS_PATH_MAX AFILE_TMP_MAX /* the fault layer names any output afile can write */
#define HAL_FS_OPEN_MAX 16         /* files open at once that the fault layer can name */

#ifdef __cplusplus /* hal/ola.cc includes the limits too */
#define LUX_STATIC_ASSERT(c, m) static_assert(c, m)
#else
#define LUX_STATIC_ASSERT(c, m) _Static_assert(c, m)
#endif
LUX_STATIC_ASSERT(LUX_LIST_MAX <= LUX_VALUE_MAX, "a list is one INI value");
LUX_STATIC_ASSERT(LUX_CAND_POINTS_MAX * 3 * 2 <= LUX_VALUE_MAX,
               "the most points fit in one value at their shortest (\"0,0,0;\")");
LUX_STATIC_ASSERT(LUX_CAND_POINTS_MAX <= CAND_MAX_TOTAL, "one set's points fit in a bake");
LUX_STATIC_ASSERT(CAND_MAX_TOTAL <= LUX_LUM_MAX, "generated luminaires fit in the .lpv");
LUX_STATIC_ASSERT(GRID_MAX_POINTS <= LUX_GPOINTS_MAX, "baked grid points fit in the .lpv");
LUX_STATIC_ASSERT(PLAN_PNG_MAX <= VIEW_MAX_SIDE, "the plan view is an image luxpaint draws");
LUX_STATIC_ASSERT(LUX_NAME_MAX + 32 <= LUX_TEXT_MAX, "a reason can quote a name");
LUX_STATIC_ASSERT(RACK_MAX_UNITS <= 247, "Modbus unit ids are 1..247");

#endif
