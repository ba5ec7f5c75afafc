/* luxpaint nnls: bounded weighted NNLS on Matrix Market files. All memory is the engine's
 * one block (engine_start_plain: named blocks sized from the file headers, sealed); the
 * data are read into it after the arena is sealed. x is written to a temporary name and
 * renamed, so a failed run leaves no partial output. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "../core/afile.h"
#include "../core/arena.h"
#include "../core/engine.h"
#include "../core/mtx.h"
#include "../core/nnls.h"
#include "../config/parse.h"
#include "../core/status.h"
#include "lp_util.h"

#define OUT_BUF 65536 /* stdio buffer of the output file, in the arena */
#define USAGE "usage: luxpaint nnls A.mtx b.mtx [--weights w.mtx] [--mu X] [--upper u.mtx] " \
              "[--max-iter N] -o x.mtx\n"

typedef struct input {
    const char *path;
    FILE *f;
    mtx_info info;
} input;

static int fail_input(const char *path, lux_status st, const lux_diag *d)
{
    if (d->line > 0)
        fprintf(stderr, "%s:%d: %s\n", path, d->line, d->msg);
    else
        fprintf(stderr, "%s: %s\n", path, d->msg[0] ? d->msg : lux_strerror(st));
    return lux_exit_code(st);
}

static int open_input(input *in, const char *path)
{
    in->path = path;
    in->f = NULL;
    if (path == NULL)
        return 0;
    in->f = fopen(path, "r");
    if (in->f == NULL) {
        fprintf(stderr, "%s: cannot open: %s\n", path, strerror(errno));
        return LUX_EXIT_INPUT;
    }
    lux_diag d = {0};
    lux_status st = mtx_read_header(in->f, &in->info, &d);
    if (st != LUX_OK)
        return fail_input(path, st, &d);
    return 0;
}

/* A vector file must be len x 1 or 1 x len. */
static int check_vector(const input *in, int len, const char *what)
{
    if (in->f == NULL)
        return 0;
    const mtx_info *i = &in->info;
    if ((i->rows == len && i->cols == 1) || (i->rows == 1 && i->cols == len))
        return 0;
    fprintf(stderr, "%s:%d: is %d x %d, expected %d x 1 (%s)\n", in->path, i->line, i->rows,
            i->cols, len, what);
    return LUX_EXIT_INPUT;
}

static int read_data(input *in, double *a, int lda, unsigned flags)
{
    if (in->f == NULL)
        return 0;
    lux_diag d = {0};
    lux_status st = mtx_read_dense(in->f, &in->info, a, in->info.rows == 1 ? 1 : lda, flags, &d);
    if (st != LUX_OK)
        return fail_input(in->path, st, &d);
    return 0;
}

/* The output goes to a temporary name opened at start-up (with its stdio buffer in the
 * arena, so writing allocates nothing) and is renamed over the target only when complete. */
typedef struct output {
    const char *path;
    char tmp[AFILE_TMP_MAX];
    FILE *f;
} output;

static int open_output(output *o, const char *path)
{
    o->path = path;
    o->f = NULL;
    o->f = afile_open(path, o->tmp);
    if (o->f == NULL) {
        fprintf(stderr, "%s: cannot write: %s\n", path, strerror(errno));
        return LUX_EXIT_DEVICE;
    }
    return 0;
}

static void discard_output(output *o)
{
    if (o->f) {
        afile_discard(o->f, o->tmp);
        o->f = NULL;
    }
}

static int finish_output(output *o, const double *x, int n)
{
    lux_status st = mtx_write_dense(o->f, x, n, 1, n);
    int failed = afile_commit(o->f, st == LUX_OK, o->tmp, o->path);
    o->f = NULL;
    if (failed) {
        fprintf(stderr, "%s: cannot write: %s\n", o->path, strerror(errno));
        return LUX_EXIT_DEVICE;
    }
    return 0;
}

/* The sizes the named blocks come from (engine_opts.reserve_u). */
typedef struct nnls_sizes {
    int m, n, weights, upper;
} nnls_sizes;

static int nnls_reserve(const lpv_info *info, engine_resv *r, void *u)
{
    (void)info; /* no venue */
    const nnls_sizes *z = u;
    uint64_t mm = (uint64_t)z->m, nn = (uint64_t)z->n, d = sizeof(double);
    int k = 0;
    r[k++] = (engine_resv){"A", mm * nn * d, NULL};
    r[k++] = (engine_resv){"b", mm * d, NULL};
    if (z->weights)
        r[k++] = (engine_resv){"weights", mm * d, NULL};
    if (z->upper)
        r[k++] = (engine_resv){"upper", nn * d, NULL};
    r[k++] = (engine_resv){"x", nn * d, NULL};
    r[k++] = (engine_resv){"solver", nnls_workspace_bytes(z->m, z->n), NULL};
    r[k++] = (engine_resv){"output buffer", OUT_BUF, NULL};
    return k;
}

static void usage(FILE *f)
{
    fputs(USAGE, f);
    if (f == stdout)
        printf("  minimises ||W(Ax-b)||^2 + mu ||x||^2 subject to 0 <= x <= u; prints\n"
               "  iterations, objective, residual_norm, kkt_max, time_ms, status\n"
               "  (converged; stalled: columns still violating KKT are numerically\n"
               "  dependent on the free ones; not_converged).\n"
               "  exit 4 when the iteration cap is reached (the best x is written).\n");
}

int lp_cmd_nnls(int argc, char **argv)
{
    const char *pos[2], *wpath = NULL, *upath = NULL, *out = NULL;
    const char *mu_s = NULL, *iter_s = NULL;
    double mu = 0;
    long max_iter = 0;
    const lp_opt opts[] = {{"--weights", .value = &wpath}, {"--upper", .value = &upath},
                           {"-o", .value = &out},          {"--mu", .value = &mu_s},
                           {"--max-iter", .value = &iter_s}};
    int rc = lp_args("nnls", argc, argv, opts, sizeof opts / sizeof opts[0], pos, 2, usage);
    if (rc >= 0)
        return rc;
    if (pos[1] == NULL || out == NULL) {
        fputs("luxpaint nnls: need A.mtx, b.mtx and -o x.mtx\n" USAGE, stderr);
        return LUX_EXIT_USAGE;
    }
    if (mu_s != NULL && (parse_double(mu_s, &mu) != LUX_OK || mu < 0))
        return lp_bad_flag("nnls", "--mu", mu_s, "a finite number >= 0");
    if (iter_s != NULL && parse_long(iter_s, 1, 1000000000L, &max_iter) != LUX_OK)
        return lp_bad_flag("nnls", "--max-iter", iter_s, "a positive integer");

    input in[4] = {{0}};
    const char *paths[4] = {pos[0], pos[1], wpath, upath};
    rc = 0;
    for (int k = 0; k < 4 && rc == 0; k++)
        rc = open_input(&in[k], paths[k]);
    const int m = in[0].info.rows, n = in[0].info.cols;
    if (rc == 0)
        rc = check_vector(&in[1], m, "one value per row of A");
    if (rc == 0)
        rc = check_vector(&in[2], m, "one weight per row of A");
    if (rc == 0)
        rc = check_vector(&in[3], n, "one bound per column of A");
    output ot = {0};
    if (rc == 0)
        rc = open_output(&ot, out);

    /* Start-up: the engine's, without a venue (core/engine.h engine_start_plain): the
     * data, the solver and the output buffer as named blocks sized from the headers. */
    lux_engine eng = {0};
    double *A = NULL, *b = NULL, *w = NULL, *u = NULL, *x = NULL;
    nnls_workspace *ws = NULL;
    if (rc == 0) {
        nnls_sizes sz = {m, n, wpath != NULL, upath != NULL};
        if (nnls_workspace_bytes(m, n) == 0 ||
            (size_t)m > SIZE_MAX / sizeof(double) / (size_t)n) {
            fprintf(stderr, "luxpaint nnls: cannot allocate memory for a %d x %d problem\n", m, n);
            rc = LUX_EXIT_BUDGET;
        }
        engine_opts eo = {.reserve = nnls_reserve, .reserve_u = &sz};
        lp_start_faults(&eo);
        lux_diag d = {0};
        lux_status st = rc == 0 ? engine_start_plain(&eng, &eo, &d) : LUX_OK;
        if (st == LUX_ERANGE) { /* a block over the engine's 1 TiB limit */
            fprintf(stderr, "luxpaint nnls: cannot allocate memory for a %d x %d problem\n", m, n);
            rc = LUX_EXIT_BUDGET;
        } else if (st != LUX_OK) {
            rc = lp_report_diag("luxpaint nnls", &d, st);
        }
        if (rc == 0) {
            A = engine_block(&eng, "A", NULL), b = engine_block(&eng, "b", NULL);
            w = engine_block(&eng, "weights", NULL), u = engine_block(&eng, "upper", NULL);
            x = engine_block(&eng, "x", NULL);
            size_t wsb, ob;
            void *wsm = engine_block(&eng, "solver", &wsb);
            void *obuf = engine_block(&eng, "output buffer", &ob);
            lux_arena sa; /* the workspace's own layout inside its block */
            arena_init(&sa, wsm, wsb, 0);
            st = nnls_workspace_init(&ws, &sa, m, n);
            arena_seal(&sa);
            if (st == LUX_OK && setvbuf(ot.f, obuf, _IOFBF, ob) != 0)
                st = LUX_EIO;
            if (st != LUX_OK) {
                fprintf(stderr, "luxpaint nnls: %s\n", lux_strerror(st));
                rc = lux_exit_code(st);
            }
        }
        if (rc == 0 && getenv("LUX_ARENA_FAIL_AT") != NULL) {
            discard_output(&ot); /* the sweep's start-up-only run writes nothing */
            for (int k = 0; k < 4; k++)
                if (in[k].f)
                    fclose(in[k].f);
            lp_start_sweep_end(&eng);
        }
    }
    if (rc == 0)
        rc = read_data(&in[0], A, m, 0);
    if (rc == 0)
        rc = read_data(&in[1], b, m, 0);
    if (rc == 0)
        rc = read_data(&in[2], w, m, MTX_NONNEG);
    if (rc == 0)
        rc = read_data(&in[3], u, n, MTX_NONNEG | MTX_ALLOW_INF);
    for (int k = 0; k < 4; k++)
        if (in[k].f)
            fclose(in[k].f);

    if (rc == 0) {
        nnls_problem p = {m, n, A, m, b, w, u, mu};
        nnls_options o = {(int)max_iter, NULL};
        nnls_result res;
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        lux_status st = nnls_solve(ws, &p, &o, x, &res);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        double ms = (double)(t1.tv_sec - t0.tv_sec) * 1e3 + (double)(t1.tv_nsec - t0.tv_nsec) * 1e-6;
        if (st != LUX_OK && st != LUX_ENOCONV) {
            fprintf(stderr, "luxpaint nnls: %s\n", lux_strerror(st));
            rc = lux_exit_code(st);
        } else {
            rc = finish_output(&ot, x, n);
            if (rc == 0) {
                printf("iterations %d\nobjective %.12g\nresidual_norm %.12g\nkkt_max %.3g\n"
                       "time_ms %.3f\nstatus %s\n",
                       res.iterations, res.objective, res.residual_norm, res.kkt_max, ms,
                       st != LUX_OK ? "not_converged" : (res.kkt_max <= 1 ? "converged" : "stalled"));
                printf("free %d\nat_upper %d\nat_zero %d\nrows %d\ncolumns %d\nmu %g\n"
                       "qr_rebuilds %d\n",
                       res.nfree, res.nupper, n - res.nfree - res.nupper, m, n, mu,
                       res.refactorizations);
                if (st == LUX_ENOCONV) {
                    fprintf(stderr, "luxpaint nnls: iteration cap %ld reached; the best "
                                    "feasible x is in %s (kkt_max %.3g)\n",
                            max_iter > 0 ? max_iter : 10L * n + 10, out, res.kkt_max);
                    rc = lux_exit_code(st);
                }
            }
        }
    }
    discard_output(&ot); /* any failure: no partial output */
    fflush(stdout);
    engine_stop(&eng);
    return rc;
}
