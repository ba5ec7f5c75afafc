/* The runtime engine: everything luxpaint holds for one venue, in one struct over one
 * arena; every command starts through it (cli/lp_util.c lp_start, serve's start_engine).
 * Start-up (engine_start) reads the .lpv header, sizes the arena (venue + solver workspace
 * + problem arrays + targets + the command's named blocks, engine_opts.reserve: renderer,
 * push state, solve's paint renderer and fixture selection, serve's buffers, its own
 * arrays; and with engine_opts.painter the painter's core side, core/paint.h lux_painter),
 * checks that against the memory budget BEFORE loading anything, takes one block with
 * malloc, loads the venue into it, takes every workspace and block, and seals the arena:
 * after engine_start returns, nothing allocates. A command finds its blocks with
 * engine_block(e, name, &bytes).
 * The solve: minimise ||W (A x - b)||^2 + mu ||x||^2 with 0 <= x <= 1, A = S (all
 * channels stacked as rows), b and W from the targets (core/targets.h).
 * The operations on a started engine, any number of times and without allocating:
 *   - targets: e->targets (core/targets.h tgt_set_*; a targets file through
 *     config/targets.c cfg_targets_read_paint into e->targets and e->text, its [paint]
 *     sections into the painter's list, engine_painter; engine_paint relights them into
 *     e->targets with the caller's G-buffer callbacks, render/rpaint.h: core does not
 *     draw). solve and serve paint a targets file this way; `luxpaint paint` and serve's
 *     browser strokes relight one stroke at a time over the same painter's grid and
 *     workspace (engine_paint_section, engine_stroke);
 *   - engine_solve (warm from e->x0), engine_mu_sweep, engine_mu_scale;
 *   - engine_light (E = S x, double; core/looks.h looks_light is its float form for the
 *     renderer) and engine_quantise (the dimmer's register and level);
 *   - the error map and the light at a point: core/looks.h looks_error_map, looks_at;
 *   - a frame: render/ (rnd_open over a block the command reserved at the largest size it
 *     draws); a push: core/push.h over its block.
 * tests/test_render_cycles.c drives one engine through stroke -> solve -> render -> push,
 * its strokes real paint strokes through engine_paint_section (tests/it_cycle.sh has
 * `luxpaint paint` write them as [paint] sections and compares the levels with
 * `luxpaint solve`'s of that file, exactly). */
#ifndef LUX_ENGINE_H
#define LUX_ENGINE_H

#include <stddef.h>
#include <stdint.h>

#include "arena.h"
#include "gsolve.h"
#include "lpv.h"
#include "nnls.h"
#include "paint.h"
#include "sopn.h"
#include "status.h"
#include "targets.h"
#include "venue.h"

#define ENGINE_BUDGET_DEFAULT (64ull << 20) /* when neither venue.ini nor --memory says */

/* The largest preview a painting command draws (the header does not carry view sizes,
 * and the budget is checked before the views are read). */
#define ENGINE_RENDER_W 1280u
#define ENGINE_RENDER_H 720u

/* One named block a command asks for at start-up (its arrays, the renderer's workspace at
 * the largest size it will draw, push state, server buffers), sized from the header by the
 * command: core knows nothing of what it holds. p is set by engine_start, 16-aligned and
 * zero-filled, inside the one block. */
#define ENGINE_RESV_MAX 12 /* the command's, and the engine's painter */
typedef struct engine_resv {
    const char *name;      /* for the budget message: "renderer", "levels", ... */
    uint64_t bytes;
    void *p;
} engine_resv;

/* A zero-initialised struct is valid: the venue's budget (or the default), the solver on,
 * no reservations, no fault. */
typedef struct engine_opts {
    uint64_t budget;       /* bytes (--memory); 0: the venue's memory =, else the default */
    int over_budget_ok;    /* load even when over budget (luxpaint info reports it) */
    int no_solver;         /* a command that only lights and shows looks: no solver, problem
                              arrays, targets or grid solve are reserved (e->ws is NULL) */
    long fail_at;          /* test mode: fail the k-th arena allocation of start-up,
                              counted from 1; 0 or negative: off */
    /* the command's named blocks: fills r[0..count) (names and bytes) from the header and
     * returns count (at most ENGINE_RESV_MAX), or -1 when it cannot size them (the
     * header's counts too large). NULL: none. */
    int (*reserve)(const lpv_info *info, engine_resv *r, void *u);
    void *reserve_u;
    int painter;           /* reserve the painter's core side (core/paint.h lux_painter, the
                              block ENGINE_PAINTER): engine_painter, engine_paint */
} engine_opts;

#define ENGINE_PAINTER "painter core" /* a command's own block must not take this name */

typedef struct engine_sizes { /* arena bytes of each part, alignment included */
    uint64_t load;         /* lpv_load's peak (from the header; it keeps persist_bytes) */
    uint64_t solver;       /* nnls workspace */
    uint64_t problem;      /* A as double, b, w, light, bounds, levels */
    uint64_t targets;      /* target set, history, targets-file text */
    uint64_t resv;         /* the command's named blocks (engine_opts.reserve) */
    uint64_t total;        /* max(load, persist + solver + problem + targets + resv +
                              grid) */
    uint64_t grid;         /* grid rows, constraints and the LSI workspace (core/gsolve),
                              0 for a venue without grid points */
    /* appended (issue 17) */
    uint32_t nfree_max;    /* the solver's free-set bound: n for a dense venue; for a
                              low-rank one the most free columns whose QR (m x nfree_max
                              doubles) fits the budget (engine_start), between
                              ENGINE_FREE_MIN and ENGINE_FREE_MAX */
} engine_sizes;

#define ENGINE_GUESS_MAX 256u /* columns in a low-rank cold solve's start guess */
#define ENGINE_FREE_MIN 16u /* a low-rank venue needs room for at least this many free
                               luminaires, else it is over budget */
#define ENGINE_FREE_MAX 192u /* and gets room for at most this many: a look holds a few
                               dozen luminaires between off and full, and the QR of
                               m x 192 doubles keeps the venue (27,000 caches x 3,
                               2,000 luminaires) at 1.4 bytes per S entry for S and solver */

typedef struct lux_engine {
    lpv_info info;         /* the header */
    lux_venue venue;       /* pointers into the arena */
    engine_sizes need;
    uint64_t budget;       /* bytes in force */
    void *block;           /* the one malloc (size need.total) */
    lux_arena arena;
    int m, n;              /* rows (nchannels * ncaches), columns (luminaires) */
    double *A;             /* (size m*n) S as double, column-major */
    double *b, *w;         /* (size m) targets and row weights of the current solve */
    double *light;         /* (size m) A x of the latest solution */
    double *base;          /* (size m) light of a starting look (unpainted caches' target) */
    double *u;             /* (size n) upper bounds: 1 */
    double *x, *xq;        /* (size n) levels: solver's and quantised to the dimmers */
    double *x0;            /* (size n) warm start / starting look */
    nnls_workspace *ws;    /* the solver's workspace */
    tgt_set targets;
    tgt_history history;
    char *text;            /* (size text_cap) targets-file text */
    size_t text_cap;
    engine_resv resv[ENGINE_RESV_MAX]; /* the command's named blocks */
    int nresv;
    gsolve grid;           /* the solve with grid targets (when the venue has grid points) */
    int has_grid;
    /* appended (issue 17): a low-rank venue is solved on S as an operator (core/sopn.h);
       A is then NULL and never formed. */
    int lowrank;
    nnls_operator op;      /* S through core/sop.h (low-rank venues) */
    double *scr;           /* (size m) scratch: the light of a level change */
    double *dx;            /* (size n) scratch: a level change */
    double *w_prev, *u_prev; /* (size m, n) weights and bounds of the last solve */
    double mu_prev;
    int solved;            /* the last solve left levels a re-solve may start from */
    /* appended: a low-rank venue keeps Uᵀ U (start-up), so column norms cost the painted
       rows, not all m (core/sopn.h sopn_colnorms_gram) */
    double *gu;            /* (size k*k) Uᵀ U, lower triangle; NULL for a dense venue */
    double *kscr;          /* (size k*k + m) scratch for the norms; scr is its last m */
    sopn_ctx opctx;        /* op's context: the venue and gu */
    /* the cold solve's start guess (low-rank venues, engine.c cold_guess): the normal
       equations of the gn columns with the largest gradient at 0 */
    int gn;                /* guess columns (min(n, ENGINE_GUESS_MAX)), 0: no guess */
    double *gK;            /* (size gn*gn) their Gram, kept across the guess's rounds */
    double *gG, *gA;       /* (size gn*gn) its Cholesky factor, and Lᵀ */
    double *gscr;          /* (size 2*k*gn) sopn_gram_cols' scratch */
    double *gb, *gx, *gup; /* (size gn) right-hand side, levels, bounds */
    int *gj;               /* (size gn) the columns */
    int *gfrom;            /* (size gn) positions of the columns a round keeps */
    nnls_workspace *gws;   /* the small solve's workspace (gn x gn) */
    /* appended (issue 17, warm re-solve): the last guess's columns gj[0..gkeep) with their
       Gram (gK) and Uᵀ W² Sd (gscr), for the weights w_prev (K: gst below), so that a
       warm guess updates them by the rows whose weight changed */
    int gvalid;            /* 1: they are the last solve's (engine_solve.c guess_rounds) */
    int gkeep;
    /* appended (issue 17, warm re-solve): the factored Gram K = Uᵀ W² U, H = Uᵀ W² Sd kept
       for the last weights (core/sopn.h sopn_state; low-rank venues with k > 0), which the
       operator's gram_cols and gradient hooks and the cold guess bring up to date */
    sopn_state gst;
    void *gst_mem;         /* its arena block, NULL: none */
} lux_engine;

/* Arena bytes engine_start needs for the venue this header describes. Errors: LUX_ERANGE
 * (counts too large for the solver's int sizes or for size_t). */
lux_status engine_sizes_for(const lpv_info *info, engine_sizes *sz);
/* The same without the solver's parts (no_solver non-zero) and with resv more bytes of
 * named blocks. */
lux_status engine_sizes_with(const lpv_info *info, int no_solver, uint64_t resv,
                             engine_sizes *sz);

/* The budget in force without --memory: the venue's memory =, else the default. */
uint64_t engine_budget_of(const lpv_info *info);

/* The block of the reservation called name (NULL when there is none); *bytes (may be
 * NULL) gets its size. */
void *engine_block(const lux_engine *e, const char *name, size_t *bytes);

/* The painter engine_start built (engine_opts.painter), or NULL. */
lux_painter *engine_painter(const lux_engine *e);

/* Paint: every [paint] section of the painter's list (a targets file's, parsed into
 * engine_painter(e)->list) in file order through engine_paint_section from the painter's
 * light and importance, then its painted caches into e->targets (core/paint.h
 * paint_commit); nothing when the list keeps no section. env holds the caller's G-buffer
 * and image callbacks (render/rpaint.h rpaint_env); its work and grid are set to the
 * painter's. Errors: LUX_EINVAL without a painter; engine_paint_section's with d->line
 * the section's header line (when the painter names none) and the message
 * "paint 'NAME': ..."; paint_commit's. Never allocates. */
lux_status engine_paint(lux_engine *e, const paint_env *env, lux_diag *d);

/* One section (its strokes, then its image) through the painter's workspace and grid
 * (core/paint.h paint_apply) from st (NULL: the painter's own light and importance): the
 * one way a section enters the painter (engine_paint's, and `luxpaint paint`'s strokes).
 * Errors: LUX_EINVAL without a painter, and paint_apply's. Never allocates. */
lux_status engine_paint_section(lux_engine *e, const paint_env *env, const paint_section *sec,
                                paint_state *st, lux_diag *d);

/* One stroke over G-buffer rows gb the caller drew (the rows paint_stroke_rows names), through
 * the painter's workspace and grid (core/paint.h paint_stroke_apply) from st (NULL: the
 * painter's): serve's browser strokes, and the same arithmetic paint_apply runs per stroke,
 * so a stroke relit here equals the one a [paint] section holds. res and the painter's
 * work.cols name the caches it touched. Errors: LUX_EINVAL without a painter, and
 * paint_stroke_apply's. Never allocates. */
lux_status engine_stroke(lux_engine *e, const paint_gbuf *gb, const paint_stroke *s,
                         const paint_opts *o, paint_state *st, paint_result *res, lux_diag *d);

/* Start: probe, ask the command for its reservations, size, check the whole against the
 * budget ("needs X MiB, budget is Y MiB (venue .., solver .., each reservation ..)":
 * LUX_EBUDGET, before anything is loaded), allocate, load, take workspaces and hand out
 * the reservations, seal: after it returns nothing allocates. On failure nothing
 * is left allocated. Errors: lpv's, LUX_EBUDGET, LUX_ENOMEM, LUX_ERANGE. */
lux_status engine_start(lux_engine *e, const char *lpv_path, const engine_opts *opt,
                        lux_diag *d);

/* Start over a venue the caller holds in memory (tests, benches): the engine uses v's
 * arrays in place (they must outlive it) and takes only its own parts from the arena,
 * sized from v and checked against opt's budget as engine_start does. */
lux_status engine_start_venue(lux_engine *e, const lux_venue *v, const engine_opts *opt,
                              lux_diag *d);

/* Start without a venue (luxpaint nnls): only the command's named blocks (opt->reserve,
 * called with a zeroed header: the command sizes them from its own data through
 * reserve_u), in one block, sealed. The budget is opt->budget, 0: the blocks' own total
 * (the problem's size; there is no venue.ini to set one). Over it: the budget message
 * "needs X MiB, budget is Y MiB (NAME A MiB, ...)", LUX_EBUDGET, before allocating.
 * opt->painter is refused (LUX_EINVAL). Errors: LUX_EBUDGET, LUX_ENOMEM, LUX_ERANGE. */
lux_status engine_start_plain(lux_engine *e, const engine_opts *opt, lux_diag *d);

/* Release the block (end of the program). Safe on a zeroed or stopped engine. */
void engine_stop(lux_engine *e);

typedef struct engine_result {
    nnls_result nn;        /* the solver's own report (on the unquantised levels) */
    double mu;
    tgt_quality q;         /* quality of the quantised levels (what the look gives) */
    tgt_quality q_exact;   /* quality of the solver's levels */
    double quant_extra;    /* q.residual_weighted - q_exact.residual_weighted */
    double quant_max_lux;  /* max_i |A (xq - x)|_i, lux */
    double solution_norm;  /* ||xq|| */
    uint32_t used;         /* luminaires with a non-zero register value */
    int constrained;       /* 1: the targets name grids and the solve was core/gsolve's
                              (nn.kkt_max is then NAN; gs holds the LSI's report) */
    gsolve_result gs;
} engine_result;

/* Solve for the current targets (e->targets, with e->history when use_history) at mu:
 * fills e->b, e->w, e->x, e->xq, e->light. Unpainted caches aim at e->base when
 * use_base, else 0. warm: start from e->x0. Targets on grids make it the constrained
 * solve of core/gsolve.h (warm is then ignored). A warm solve of a low-rank venue whose
 * weights, bounds and mu are those of the last solve, starting from its levels (a stroke
 * that only retargets painted caches), re-solves from the solver's free set and QR
 * (nnls_resolve) instead of rebuilding them. Returns LUX_OK, LUX_ENOCONV or
 * LUX_EINFEAS (best levels and result still filled), LUX_EINVAL (bad mu, or grid targets
 * in a venue whose grids were not reserved). Never allocates. */
lux_status engine_solve(lux_engine *e, double mu, int use_history, int use_base, int warm,
                        engine_result *r);

/* 1 when a solve's status still left its levels and result filled (OK, not converged
 * within the cap, or constraints that cannot all hold). */
static inline int engine_filled(lux_status st)
{
    return st == LUX_OK || st == LUX_ENOCONV || st == LUX_EINFEAS;
}

/* out (size m) := A x, the light levels x (size n) give, lux per row (core/sop.h, in
 * either form of S). */
void engine_light(const lux_engine *e, const double *x, double *out);

/* The level a dimmer can actually give: control = its law (core/dimmer) of level,
 * register = round half up of control * scale (0: the default 10000), back to light
 * output through the law's inverse. *reg (may be NULL) gets the register. */
double engine_quantise(const lux_luminaire *l, double level, uint32_t *reg);

/* One point of the mu trade-off curve. */
typedef struct engine_sweep_row {
    double mu, residual_weighted, solution_norm;
    int iterations;
    lux_status status;
} engine_sweep_row;

/* Solve at count values of mu from hi down to lo (log-spaced, warm-started from the
 * previous); rows (size count) get the trade-off. Returns the index of the knee (the
 * point of maximum curvature of the log-log curve) in *knee. count in [3, 256]. */
lux_status engine_mu_sweep(lux_engine *e, double lo, double hi, int count, int use_history,
                           int use_base, engine_sweep_row *rows, int *knee);

/* The knee of an L-curve given as points (rho_i, eta_i), i = 0..n-1, ordered by rising
 * mu (rising residual, falling norm): the interior point of maximum signed (Menger)
 * curvature of (log rho, log eta) scaled to the unit box, over points whose neighbours
 * are at least 1 % of the box away (flat stretches are rounding noise). Returns -1 when
 * n < 3, a value is not positive, or no point bends the right way. */
int engine_lcurve_knee(const double *rho, const double *eta, int n);

/* A mu scale for this problem: ||W A||_F^2 / n, so that the sweep spans the curve. */
double engine_mu_scale(const lux_engine *e, int use_history);

/* bytes as MiB for messages: three significant digits ("37.2", "32", "0.00391"). */
void engine_fmt_mib(uint64_t bytes, char *buf, size_t cap);

#endif
