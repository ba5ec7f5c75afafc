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
#define VCFG_LINES_MAX 256         /* [view], [candidates], [grid] sections whose header line
                                      venue_ini.c keeps for its messages */
#define MTX_LINE_MAX 1024          /* a Matrix Market line, newline included (core/mtx.h) */

/* a venue as the .lpv holds it (core/lpv.c checks a file against these, lpv_write.c a
 * venue before writing it): bounds that keep every product below 2^62 and every index
 * in uint32_t */
#define LUX_LUM_MAX (1u << 16)     /* luminaires */
#define LUX_GPOINTS_MAX (1u << 22) /* calculation-grid points, all grids */
#define VIEW_MAX_SIDE 16384u       /* largest image side accepted (core/view.h) */
#define LPV_MAX_CACHES (1u << 24)
#define LPV_MAX_LUM LUX_LUM_MAX
#define LPV_MAX_SURF (1u << 20)
#define LPV_MAX_VIEWS 1024u
#define LPV_MAX_VERTS (1u << 26)
#define LPV_MAX_TRIS (1u << 26)
#define LPV_MAX_GRIDS 4096u
#define LPV_MAX_GPOINTS LUX_GPOINTS_MAX

/* the baker (bake/) */
#define CAND_MAX_TOTAL 60000u      /* generated luminaires per bake (bake/candidates.h) */
#define GRID_MAX_POINTS 1000000u   /* all grids of a venue together (bake/grids.h) */
#define BAKE_MAX_MATS 1024         /* [material] sections of a venue.ini (bake/bake.c) */
#define BAKE_MAX_LUMS 4096         /* hung [luminaire] sections */
#define BAKE_MAX_VIEWS 256         /* [view] sections */
#define BAKE_MAX_SETS 256          /* [candidates] sets */
#define BAKE_MAX_GRIDS 256         /* [grid] sections */
#define LUX_BOUNCES_MAX 200        /* bounces = N, and the cap of bounces = auto */
#define LUX_BOUNCES_MAX_TEXT "200"
#define BAKE_MAX_CANDIDATES 20000000u /* cache candidates scattered on the surfaces (bake/caches.c) */
#define BAKE_MAX_DRAWS 4000000u    /* random points per candidate set (bake/candidates.c) */
#define LOWRANK_KMAX 512u          /* the low-rank S's rank (bake/lowrank.h) */

/* the solver (core/lsi.h) */
#define LSI_BLOCKS_MAX 4           /* objective row blocks */

/* the renderer (render/) */
#define RDIR_RES_MAX 1024u         /* side of a shadow map at most, texels (render/direct.h) */
#define RDIR_RES_MIN 64u           /* below this the maps do not fit: rdir_open refuses */
#define RDIR_MAX_LIT 256u          /* luminaires with maps (the shader's uniform block) */
#define RDIR_LIST_PER_TILE 64u     /* tile list capacity per tile (beyond: no culling) */
#define ISO_MAX_BANDS 12           /* bands of an isolux picture (render/isolux.h) */

/* photometry tables (core/ies.h) */
#define IES_MAX_ANGLES 721         /* vertical or horizontal angles of one table */

/* painting (core/paint.h, cli/lp_paint.c) */
#define PAINT_MAX_SAMPLES 4096u    /* painted pixels used per stroke (evenly thinned beyond) */
#define PAINT_MAX_REACH 64u        /* caches that may reach one surface point */
#define LP_PAINT_MAX_STROKES CFG_PAINT_STROKES_MAX /* --stroke values of luxpaint paint */
#define PAINT_SECTIONS_MAX 256u    /* [paint] sections one targets file may hold (core/stroke.h) */
#define PAINT_STROKES_MAX 4096u    /* strokes of all its [paint] sections together */

/* outputs and devices (cli/, hal/) */
#define PLAN_PNG_MAX 1024u         /* longest side of the plan view, pixels */
#define HAL_DMX_MAX_UNIVERSES 32   /* universes one DMX output address may list */
#define RACK_MAX_UNITS 16          /* unit ids one simulated rack answers */
#define HAL_FS_PATH_MAX AFILE_TMP_MAX /* the fault layer names any output afile can write */
#define HAL_FS_OPEN_MAX 16         /* files open at once that the fault layer can name */

/* luxpaint serve (cli/lp_serve.h; all stated in `luxpaint serve --help` and the README) */
#define SERVE_MAX_REQ 16           /* requests in flight at once; more wait or get 503 */
#define SERVE_BODY_MAX 4096        /* request body, bytes (413 beyond) */
#define SERVE_FRAMES 4             /* encoded frames held at once (being sent or cached) */
#define SERVE_UNDO 32              /* painter states kept: undo goes back 31 strokes */
#define SERVE_MAX_RADIUS 64        /* brush radius, pixels */
#define SERVE_FD_LIMIT 64          /* sockets libwebsockets may hold */
#define SERVE_LOOKS_MAX 256        /* looks GET /api/looks lists */
#define SERVE_PATH_MAX 4096        /* the --looks folder's path */
#define SERVE_WS_MAX 16            /* WebSocket clients at once (more: 503 at the handshake) */
#define SERVE_WS_IN_MAX 256        /* bytes of one message a WebSocket client may send */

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
LUX_STATIC_ASSERT(CFG_PAINT_STROKES_MAX <= PAINT_STROKES_MAX, "one full [paint] section fits");
LUX_STATIC_ASSERT(RACK_MAX_UNITS <= 247, "Modbus unit ids are 1..247");
LUX_STATIC_ASSERT((unsigned long long)LPV_MAX_CACHES * 3 * LPV_MAX_LUM * 4 < (1ull << 62),
                  "S (3 channels of float) has fewer than 2^62 bytes");
LUX_STATIC_ASSERT((unsigned long long)LPV_MAX_GPOINTS * 3 * LPV_MAX_LUM * 8 < (1ull << 62),
                  "the grids' rows have fewer than 2^62 bytes");
LUX_STATIC_ASSERT((unsigned long long)LPV_MAX_CACHES * 3 <= 0xffffffffull &&
                      (unsigned long long)LPV_MAX_TRIS * 3 <= 0xffffffffull,
                  "rows of S and vertex indices fit in uint32_t");
LUX_STATIC_ASSERT(BAKE_MAX_LUMS + CAND_MAX_TOTAL <= LPV_MAX_LUM,
                  "hung and generated luminaires fit in the .lpv");
LUX_STATIC_ASSERT(BAKE_MAX_VIEWS <= LPV_MAX_VIEWS, "a venue.ini's views fit in the .lpv");
LUX_STATIC_ASSERT(BAKE_MAX_VIEWS <= VCFG_LINES_MAX && BAKE_MAX_SETS <= VCFG_LINES_MAX &&
                      BAKE_MAX_GRIDS <= VCFG_LINES_MAX,
                  "every section the baker takes has its line for messages");
LUX_STATIC_ASSERT(BAKE_MAX_GRIDS <= LPV_MAX_GRIDS, "a venue.ini's grids fit in the .lpv");
LUX_STATIC_ASSERT(LOWRANK_KMAX <= LPV_MAX_LUM, "a rank is at most the luminaires");
LUX_STATIC_ASSERT(RDIR_RES_MIN <= RDIR_RES_MAX, "the smallest shadow map is no larger");
LUX_STATIC_ASSERT(RDIR_MAX_LIT <= LPV_MAX_LUM, "lit slots index luminaires");
LUX_STATIC_ASSERT(SERVE_WS_IN_MAX <= SERVE_BODY_MAX, "a WebSocket message is a request");
LUX_STATIC_ASSERT(SERVE_MAX_REQ + SERVE_WS_MAX < SERVE_FD_LIMIT,
                  "every request and WebSocket client has a socket beside the listener");
LUX_STATIC_ASSERT(SERVE_UNDO >= 2, "undo keeps the state before the last stroke");

#endif
