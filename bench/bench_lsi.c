/* Solve time with range targets on a calculation grid against the same solve without:
 * a synthetic room (a floor of G x G caches lit by N isotropic points on a ceiling grid at
 * 3 m, closed-form S), a work plane of P x P points at 0.75 m, cache targets with a
 * brighter middle. Rows: core/nnls (no grid targets: what luxpaint solve runs today),
 * core/gsolve with no binding range, with min = binding, with min + max + uniformity, and
 * an infeasible min (phase 1 + phase 2). Prints Markdown rows; times are the best of R.
 * Usage: bench_lsi [G N P R] (defaults 40 64 20 3). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../core/gsolve.h"
#include "../core/nnls.h"

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts); /* CPU time: the machine is shared */
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

static double point_e(const double *lp, const double *p, double I)
{
    double d[3] = {lp[0] - p[0], lp[1] - p[1], lp[2] - p[2]};
    double d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    return d[2] > 0 ? I * d[2] / sqrt(d2) / d2 : 0;
}

typedef struct bench {
    int m, n, np;
    double *A, *b, *w, *u, *x;
    float *G;
    lux_venue v;
    lux_grid grid;
    tgt_set t;
    gsolve gs;
    nnls_workspace *nw;
} bench;

static void report(const char *name, double ms, int iters, const gsolve *g, const double *x,
                   const lux_venue *v, int nc)
{
    double worst = 0;
    int missed = g != NULL ? gsolve_misses(g, v, x, 1e-6, NULL, 0, &worst) : 0;
    double e[4096], lo = INFINITY, hi = 0, mean = 0;
    if (g != NULL) {
        gsolve_light(g, x, e);
        for (uint32_t i = 0; i < g->ngp; i++) {
            lo = fmin(lo, e[i]), hi = fmax(hi, e[i]);
            mean += e[i] / g->ngp;
        }
        printf("| %s | %.1f | %d | %d | %.1f | %.1f | %.3f | %d |\n", name, ms, iters, nc, lo, hi,
               lo / mean, missed);
    } else {
        printf("| %s | %.1f | %d | 0 | | | | |\n", name, ms, iters);
    }
}

int main(int argc, char **argv)
{
    int G = argc > 1 ? atoi(argv[1]) : 40, N = argc > 2 ? atoi(argv[2]) : 64;
    int P = argc > 3 ? atoi(argv[3]) : 20, R = argc > 4 ? atoi(argv[4]) : 3;
    if (G < 2 || N < 1 || P < 1 || P * P > 4096 || R < 1)
        return 1;
    bench B;
    memset(&B, 0, sizeof B);
    B.m = G * G, B.n = N, B.np = P * P;
    size_t m = (size_t)B.m, n = (size_t)N, np = (size_t)B.np;
    B.A = malloc(m * n * sizeof(double));
    B.b = malloc(m * sizeof(double));
    B.w = malloc(m * sizeof(double));
    B.u = malloc(n * sizeof(double));
    B.x = malloc(n * sizeof(double));
    B.G = malloc(np * n * sizeof(float));
    int side = (int)ceil(sqrt((double)N));
    for (int j = 0; j < N; j++) {
        double lp[3] = {10.0 * (j % side + 0.5) / side, 10.0 * (j / side + 0.5) / side, 3};
        double I = 400 + 40 * (j % 7);
        for (int i = 0; i < B.m; i++) {
            double p[3] = {10.0 * (i % G + 0.5) / G, 10.0 * (i / G + 0.5) / G, 0};
            B.A[(size_t)j * m + (size_t)i] = point_e(lp, p, I);
        }
        for (int i = 0; i < B.np; i++) {
            double p[3] = {1 + 8.0 * (i % P + 0.5) / P, 1 + 8.0 * (i / P + 0.5) / P, 0.75};
            B.G[(size_t)j * np + (size_t)i] = (float)point_e(lp, p, I);
        }
        B.u[j] = 1;
    }
    for (int i = 0; i < B.m; i++) { /* a bright middle, a darker rim */
        double px = 10.0 * (i % G + 0.5) / G - 5, py = 10.0 * (i / G + 0.5) / G - 5;
        B.b[i] = 40 + 80 * exp(-(px * px + py * py) / 8);
        B.w[i] = 1;
    }
    snprintf(B.grid.name, sizeof B.grid.name, "work");
    B.grid.npoints = (uint32_t)np;
    B.v.nchannels = 1, B.v.nlum = (uint32_t)N, B.v.ngrids = 1, B.v.grids = &B.grid;
    B.v.ngpoints = (uint32_t)np, B.v.G_direct = B.G;
    size_t bytes = gsolve_bytes(1, (uint32_t)np, (uint32_t)N) + nnls_workspace_bytes(B.m, N) +
                   (1u << 20);
    void *blk = malloc(bytes);
    lux_arena a;
    arena_init(&a, blk, bytes, 0);
    if (gsolve_init(&B.gs, &a, &B.v) != LUX_OK || nnls_workspace_init(&B.nw, &a, B.m, N) != LUX_OK) {
        fprintf(stderr, "bench_lsi: workspace\n");
        return 1;
    }
    printf("Room: %d caches, %d luminaires, work plane of %d points; arena for the grid "
           "solve %.1f MiB.\n\n", B.m, N, B.np, (double)gsolve_bytes(1, (uint32_t)np, (uint32_t)N) / 1048576);
    printf("| solve | best CPU ms of %d | iterations | constraints | Emin lx | Emax lx | U0 | missed |\n", R);
    printf("|---|---|---|---|---|---|---|---|\n");
    /* without range targets: core/nnls */
    double best = INFINITY;
    nnls_result nr;
    for (int k = 0; k < R; k++) {
        nnls_problem p = {B.m, N, B.A, B.m, B.b, B.w, B.u, 0};
        double t0 = now_ms();
        nnls_solve(B.nw, &p, NULL, B.x, &nr);
        best = fmin(best, now_ms() - t0);
    }
    report("nnls, no grid targets", best, nr.iterations, NULL, B.x, &B.v, 0);
    double e[4096], lo = INFINITY, hi = 0, mean = 0;
    gsolve_light(&B.gs, B.x, e);
    for (int i = 0; i < B.np; i++)
        lo = fmin(lo, e[i]), hi = fmax(hi, e[i]), mean += e[i] / B.np;
    /* the ranges: relative to what the unconstrained look gives */
    struct { const char *name; double min, max, u0; } cases[] = {
        {"lsi, min below the darkest (not binding)", 0.5 * lo, -1, -1},
        {"lsi, min = darkest + 20 %", 1.2 * lo, -1, -1},
        {"lsi, min + max + uniformity", 1.1 * lo, 0.95 * hi, fmin(0.9, 1.15 * lo / mean)},
        {"lsi, infeasible min (x 100)", 100 * hi, -1, -1},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        tgt_grid_req rq;
        memset(&rq, 0, sizeof rq);
        snprintf(rq.name, sizeof rq.name, "work");
        rq.has_min = cases[c].min >= 0, rq.min = cases[c].min;
        rq.has_max = cases[c].max >= 0, rq.max = cases[c].max;
        rq.has_uniformity = cases[c].u0 > 0, rq.uniformity = cases[c].u0;
        B.t.ngrid = 1;
        B.t.grid[0] = rq;
        gsolve_result r;
        best = INFINITY;
        for (int k = 0; k < R; k++) {
            double t0 = now_ms();
            gsolve_run(&B.gs, &B.v, &B.t, B.A, B.m, B.b, B.w, B.u, 0, B.x, &r);
            best = fmin(best, now_ms() - t0);
        }
        report(cases[c].name, best, r.lsi.iterations + r.lsi.phase1_iterations, &B.gs, B.x, &B.v,
               r.nconstraints);
    }
    free(blk);
    free(B.A), free(B.b), free(B.w), free(B.u), free(B.x), free(B.G);
    return 0;
}
