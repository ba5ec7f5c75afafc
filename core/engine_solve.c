/* The solve of the runtime engine (engine.h): the plain solve on S (dense or as the
 * factored operator, from the last free set, a warm start or the low-rank start guess),
 * the constrained solve with grid targets, the quality figures of a solve, and the mu
 * sweep with its L-curve knee. Start-up and everything else of the engine is engine.c. */
#include "engine.h"

#include "sop.h"
#include "sopn.h"

#include <math.h>
#include <string.h>

double engine_mu_scale(const lux_engine *e, int use_history)
{
    tgt_build_rows(&e->targets, use_history ? &e->history : NULL, NULL, e->b, e->w);
    size_t m = (size_t)e->m;
    double f = 0;
    if (e->lowrank) { /* ||W s_j|| from the factors, or formed column by column */
        size_t kk = (size_t)e->venue.s_rank * e->venue.s_rank;
        if (sopn_colnorms_gram(&e->venue, e->gu, e->w, e->dx, e->kscr, kk + m)) {
            for (size_t j = 0; j < (size_t)e->n; j++)
                f += e->dx[j] * e->dx[j];
            return f / e->n;
        }
        for (uint32_t j = 0; j < (uint32_t)e->n; j++) {
            sop_column(&e->venue, SOP_ALL, j, e->scr);
            for (size_t i = 0; i < m; i++)
                f += e->w[i] * e->scr[i] * e->w[i] * e->scr[i];
        }
        return f / e->n;
    }
    for (size_t j = 0; j < (size_t)e->n; j++)
        for (size_t i = 0; i < m; i++) {
            double a = e->w[i] * e->A[j * m + i];
            f += a * a;
        }
    return f / e->n;
}

/* The constrained solve (core/gsolve) on the rows tgt_build_rows made; r->nn gets the
 * figures that carry over (iterations, objective, residual, bound counts). */
static lux_status solve_grid(lux_engine *e, double mu, engine_result *r)
{
    if (!e->has_grid) /* no grids reserved, or a low-rank S (core/gsolve needs A) */
        return LUX_EINVAL;
    lux_status s = gsolve_run(&e->grid, &e->venue, &e->targets, e->A, e->m, e->b, e->w, e->u,
                              mu, e->x, &r->gs);
    if (s != LUX_OK && s != LUX_ENOCONV && s != LUX_EINFEAS)
        return s;
    r->constrained = 1;
    const lsi_result *l = &r->gs.lsi;
    double xx = 0;
    for (int j = 0; j < e->n; j++) {
        xx += e->x[j] * e->x[j];
        r->nn.nfree += e->x[j] > 0 && e->x[j] < e->u[j];
        r->nn.nupper += e->x[j] >= e->u[j] && e->u[j] > 0;
    }
    r->nn.iterations = l->iterations + l->phase1_iterations;
    r->nn.objective = l->objective;
    r->nn.residual_norm = sqrt(fmax(0, l->objective - mu * xx));
    r->nn.kkt_max = NAN; /* the LSI's optimality is its own (tests/test_lsi.c) */
    return s;
}

/* Entry (i, j) of a column-major matrix with g rows. */
static size_t at(int i, int j, int g) { return (size_t)j * (size_t)g + (size_t)i; }

/* In-place Cholesky of the g x g column-major G + ridge I (lower triangle, L Lᵀ); 0 when
 * a pivot is not positive. */
static int cholesky(double *G, int g, double ridge)
{
    for (int j = 0; j < g; j++) {
        double *Gj = G + (size_t)j * (size_t)g;
        double d = Gj[j] + ridge;
        for (int p = 0; p < j; p++) {
            double l = G[at(j, p, g)];
            d -= l * l;
        }
        if (!(d > 0))
            return 0;
        d = sqrt(d);
        Gj[j] = d;
        for (int i = j + 1; i < g; i++) {
            double t = Gj[i];
            for (int p = 0; p < j; p++)
                t -= G[at(i, p, g)] * G[at(j, p, g)];
            Gj[i] = t / d;
        }
    }
    return 1;
}

/* Into e->gj[ns..g): the columns with the largest score sc_j > 0 not already among
 * e->gj[0..ns), kept sorted by score; returns the new count. */
static int guess_pick(lux_engine *e, const double *sc, int ns)
{
    int g = e->gn, base = ns;
    for (int j = 0; j < e->n; j++) {
        double gj = sc[j];
        if (!(gj > 0) || e->u[j] == 0 || (ns == g && gj <= sc[e->gj[ns - 1]]))
            continue;
        int dup = 0;
        for (int t = 0; t < base && !dup; t++)
            dup = e->gj[t] == j;
        if (dup)
            continue;
        int p = ns < g ? ns++ : g - 1;
        while (p > base && sc[e->gj[p - 1]] < gj) {
            e->gj[p] = e->gj[p - 1];
            p--;
        }
        e->gj[p] = j;
    }
    return ns;
}

/* The bounded NNLS of the columns e->gj[0..ns) on their normal equations G = S_Jᵀ W² S_J +
 * mu I (from the factors, core/sopn.h), written as ||Lᵀ x - L⁻¹ S_Jᵀ W² b|| with G = L Lᵀ
 * (a small ridge when G is singular to rounding), K = Uᵀ W² U (both triangles) for e->w
 * and H its Uᵀ W² Sd (k x n, NULL: computed for the columns); e->gx gets x. sjb (size n) = Sᵀ W² b. */
static int guess_solve(lux_engine *e, const double *K, const double *H, double mu,
                       const double *sjb, int ns, int nold)
{
    const lux_venue *v = &e->venue;
    size_t k = v->s_rank, g = (size_t)e->gn;
    if (!sopn_gram_cols_h(v, K, H, e->w, e->gj, ns, nold, e->gK, g, e->gscr, 2 * k * g))
        return 0;
    double dmax = 0;
    for (int a = 0; a < ns; a++) {
        dmax = fmax(dmax, e->gK[at(a, a, (int)g)] + mu);
        e->gb[a] = sjb[e->gj[a]];
        e->gup[a] = e->u[e->gj[a]];
    }
    double ridge = 1e-12 * dmax;
    int ok = 0;
    for (int t = 0; t < 4 && !ok; t++, ridge *= 100) {
        for (int b = 0; b < ns; b++)
            memcpy(e->gG + at(0, b, ns), e->gK + at(0, b, (int)g), (size_t)ns * sizeof *e->gG);
        ok = cholesky(e->gG, ns, mu + ridge);
    }
    if (!ok)
        return 0;
    for (int a = 0; a < ns; a++) { /* gb = L⁻¹ gb; gA = Lᵀ (upper) */
        double t = e->gb[a];
        for (int p = 0; p < a; p++)
            t -= e->gG[at(a, p, ns)] * e->gb[p];
        e->gb[a] = t / e->gG[at(a, a, ns)];
        for (int i = 0; i < ns; i++)
            e->gA[at(i, a, ns)] = i <= a ? e->gG[at(a, i, ns)] : 0;
    }
    nnls_problem p = {ns, ns, e->gA, ns, e->gb, NULL, e->gup, 0.0};
    lux_status st = nnls_solve(e->gws, &p, NULL, e->gx, NULL);
    return st == LUX_OK || st == LUX_ENOCONV;
}

static int guess_rounds(lux_engine *e, double mu, const double *seed);

/* A warm guess may start from the last one's columns when its K, Gram and scratch are
 * those of the last solve's weights (e->w_prev) and few rows changed since: they are
 * updated by those rows (sopn_gram_reweight). 0: compute them afresh. */
static int guess_reuse(lux_engine *e)
{
    enum { REUSE_ROWS = 256 };
    int rows[REUSE_ROWS], nr = 0;
    if (!e->gvalid || !e->solved)
        return 0;
    for (int i = 0; i < e->m; i++)
        if (e->w[i] != e->w_prev[i]) {
            if (nr == REUSE_ROWS)
                return 0;
            rows[nr++] = i;
        }
    size_t k = e->venue.s_rank, g = (size_t)e->gn;
    return sopn_gram_reweight(&e->venue, e->w, e->w_prev, rows, nr, e->gj, e->gkeep, e->gK, g,
                              e->gscr, 2 * k * g);
}

/* A guess with more lit luminaires than the solver's free-set bound keeps the brightest
 * nfree_max (the solve could not enter more, and would take them in index order). */
static int guess(lux_engine *e, double mu, const double *seed)
{
    if (!guess_rounds(e, mu, seed))
        return 0;
    int lit = 0, cap = (int)e->need.nfree_max;
    for (int j = 0; j < e->n; j++)
        lit += e->dx[j] > 0;
    while (lit > cap) { /* rare (a look beyond the bound): drop the dimmest, one at a time */
        int jmin = -1;
        for (int j = 0; j < e->n; j++)
            if (e->dx[j] > 0 && (jmin < 0 || e->dx[j] < e->dx[jmin]))
                jmin = j;
        e->dx[jmin] = 0;
        lit--;
    }
    return 1;
}

/* A start for a low-rank solve, into e->dx: the small problem of guess_solve on the
 * columns with the largest gradient at the seed (NULL: at 0; else the seed's lit columns
 * are kept), then up to GUESS_ROUNDS more on the guess's own non-zero columns and the
 * largest gradients at its answer (one product each way on the factors). The exact solve
 * starts from it (its free set entered at once, not a batch at a time) and checks and
 * corrects it, so a poor guess costs time, never accuracy. 0: no guess. */
static int guess_rounds(lux_engine *e, double mu, const double *seed)
{
    enum { GUESS_ROUNDS = 8 };
    const lux_venue *v = &e->venue;
    size_t m = (size_t)e->m, k = v->s_rank, g = (size_t)e->gn;
    int n = e->n, keep = 0, nold = 0;
    double *sjb = e->x, *grad = e->xq; /* both free until the solve writes them */
    if (g < 1)
        return 0;
    memset(e->dx, 0, (size_t)n * sizeof *e->dx);
    /* K = Uᵀ W² U: the kept factored Gram brought to w (by the changed rows, or afresh),
       so the solve's hooks find it done, and Sᵀ W² b its gradient at 0; without one, K
       computed into kscr and Sᵀ W² b in one pass */
    const double *K = e->kscr, *H = NULL;
    int kept = e->gst_mem != NULL &&
               sopn_state_gradient(&e->gst, v, e->gu, e->w, e->b, e->dx, sjb, 1);
    if (kept) {
        K = e->gst.K, H = e->gst.H;
    } else {
        for (size_t i = 0; i < m; i++)
            e->scr[i] = e->w[i] * e->w[i] * e->b[i];
        sop_light_t(v, SOP_ALL, e->scr, sjb);
        sopn_weighted_gram(v, e->gu, e->w, e->kscr, e->scr, m); /* scr: free until the rounds */
        sopn_mirror(e->kscr, k);
    }
    if (seed != NULL && guess_reuse(e)) { /* the last guess's columns, updated */
        keep = nold = e->gkeep;
        for (int a = 0; a < keep; a++)
            e->dx[e->gj[a]] = seed[e->gj[a]];
    }
    e->gvalid = 0; /* until this guess settles */
    for (int j = 0; seed != NULL && j < n; j++)
        if (seed[j] > 0 && (size_t)keep < g && e->dx[j] == 0) {
            e->gj[keep++] = j;
            e->dx[j] = seed[j];
        }
    for (int round = 0;; round++) {
        const double *sc = sjb; /* the gradient at 0 */
        if (keep > 0) {         /* at the guess: from the kept Gram, or one pass each way */
            if (!kept || !sopn_state_gradient(&e->gst, v, e->gu, e->w, e->b, e->dx, grad, 0)) {
                sop_light(v, SOP_ALL, e->dx, e->scr);
                for (size_t i = 0; i < m; i++)
                    e->scr[i] = e->w[i] * e->w[i] * (e->b[i] - e->scr[i]);
                sop_light_t(v, SOP_ALL, e->scr, grad);
            }
            for (int j = 0; j < n; j++)
                grad[j] = e->dx[j] > 0 ? 0 : grad[j] - mu * e->dx[j];
            sc = grad;
        }
        int ns = guess_pick(e, sc, keep);
        if (ns == 0 || (ns == keep && round > 0) || !guess_solve(e, K, H, mu, sjb, ns, nold))
            return round > 0; /* nothing to add, or no better guess: keep the last one */
        memset(e->dx, 0, (size_t)n * sizeof *e->dx);
        int *from = e->gfrom;
        int before = keep, entered = 0;
        keep = 0;
        for (int a = 0; a < ns; a++) {
            e->dx[e->gj[a]] = e->gx[a];
            if (e->gx[a] > 0) {
                from[keep] = a;
                e->gj[keep++] = e->gj[a];
                entered += a >= before;
            }
        }
        sopn_gram_cols_keep(from, keep, k, e->gK, g, e->gscr, 2 * k * g);
        nold = keep;
        e->gvalid = 1, e->gkeep = keep; /* K, gK and gscr are those of gj[0..keep) */
        /* settled: none of the largest gradients at the last guess lights up */
        if (round == GUESS_ROUNDS || (size_t)keep == g || (round > 0 && entered == 0))
            return 1;
    }
}

/* The solve without grid targets: from the last solve's free set when only b changed
 * (a low-rank venue: nnls_resolve), else from e->x0 (warm) or cold. */
static lux_status solve_plain(lux_engine *e, double mu, int warm, engine_result *r)
{
    size_t m = (size_t)e->m, n = (size_t)e->n;
    nnls_problem p = {e->m, e->n, e->A, e->m, e->b, e->w, e->u, mu};
    nnls_options o = {0, warm ? e->x0 : NULL};
    if (e->lowrank) /* S never changes: its formed columns serve every solve */
        nnls_keep_columns(e->ws, 1);
    int same = e->lowrank && warm && e->solved && mu == e->mu_prev &&
               memcmp(e->u, e->u_prev, n * sizeof *e->u) == 0 &&
               memcmp(e->x0, e->x, n * sizeof *e->x) == 0;
    int resume = same && memcmp(e->w, e->w_prev, m * sizeof *e->w) == 0;
    lux_status s = resume ? nnls_resolve(e->ws, &p, &e->op, &o, e->x, &r->nn) : LUX_EINVAL;
    if (same && s == LUX_EINVAL) { /* a stroke: the last free set, its Gram reweighted */
        s = nnls_reweight(e->ws, &p, &e->op, &o, e->x, &r->nn);
        if (s == LUX_OK)
            e->gvalid = 0; /* the guess's Gram is for older weights than w_prev will be */
    }
    if (s == LUX_EINVAL) {
        if (e->lowrank && guess(e, mu, warm ? e->x0 : NULL))
            o.x0 = e->dx; /* the start (warm: from the given levels) */
        s = e->lowrank ? nnls_solve_op(e->ws, &p, &e->op, &o, e->x, &r->nn)
                       : nnls_solve(e->ws, &p, &o, e->x, &r->nn);
    }
    e->solved = s == LUX_OK || s == LUX_ENOCONV;
    memcpy(e->w_prev, e->w, m * sizeof *e->w);
    memcpy(e->u_prev, e->u, n * sizeof *e->u);
    e->mu_prev = mu;
    return s;
}

lux_status engine_solve(lux_engine *e, double mu, int use_history, int use_base, int warm,
                        engine_result *r)
{
    memset(r, 0, sizeof *r);
    r->mu = mu;
    if (e->ws == NULL)
        return LUX_EINVAL;
    if (!isfinite(mu) || mu < 0)
        return LUX_EINVAL;
    tgt_build_rows(&e->targets, use_history ? &e->history : NULL, use_base ? e->base : NULL,
                   e->b, e->w);
    lux_status s;
    if (e->targets.ngrid > 0) {
        e->solved = 0; /* the LSI leaves nothing the solver could resume from */
        if ((s = solve_grid(e, mu, r)) != LUX_OK && s != LUX_ENOCONV && s != LUX_EINFEAS)
            return s;
    } else {
        s = solve_plain(e, mu, warm, r);
        if (s != LUX_OK && s != LUX_ENOCONV)
            return s;
    }
    /* Quality of the solver's levels, then of the levels the dimmers can give. */
    engine_light(e, e->x, e->light);
    tgt_quality_eval(&e->targets, e->light, e->b, e->w, &r->q_exact);
    double norm = 0;
    for (int j = 0; j < e->n; j++) {
        uint32_t reg;
        e->xq[j] = engine_quantise(&e->venue.lum[j], e->x[j], &reg);
        norm += e->xq[j] * e->xq[j];
        r->used += reg > 0;
    }
    r->solution_norm = sqrt(norm);
    /* light of the quantised look; the difference from the exact light is the
     * quantisation error in lux */
    size_t m = (size_t)e->m;
    double qmax = 0;
    for (int j = 0; j < e->n; j++)
        e->dx[j] = e->xq[j] - e->x[j];
    sop_light(&e->venue, SOP_ALL, e->dx, e->scr);
    for (size_t i = 0; i < m; i++) {
        if (fabs(e->scr[i]) > qmax)
            qmax = fabs(e->scr[i]);
        e->light[i] += e->scr[i];
    }
    r->quant_max_lux = qmax;
    tgt_quality_eval(&e->targets, e->light, e->b, e->w, &r->q);
    r->quant_extra = r->q.residual_weighted - r->q_exact.residual_weighted;
    return s;
}

int engine_lcurve_knee(const double *rho, const double *eta, int n)
{
    if (n < 3)
        return -1;
    /* (log rho, log eta) scaled to the unit box, so both axes count alike */
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (int i = 0; i < n; i++) {
        if (!(rho[i] > 0 && eta[i] > 0 && isfinite(rho[i]) && isfinite(eta[i])))
            return -1;
        x0 = fmin(x0, log(rho[i])), x1 = fmax(x1, log(rho[i]));
        y0 = fmin(y0, log(eta[i])), y1 = fmax(y1, log(eta[i]));
    }
    if (!(x1 - x0 > 1e-12) || !(y1 - y0 > 1e-12))
        return -1; /* the curve does not move along both axes: no corner */
    /* Menger curvature 4 area / (a b c) of each interior point with its neighbours.
     * Segments shorter than KNEE_MIN_STEP (1 %) of the box are where rho and eta have stopped
     * moving (tiny mu): their directions are rounding noise, so they are skipped. */
    const double KNEE_MIN_STEP = 1e-2, KNEE_MIN_CURVATURE = 1e-2;
    int best = -1;
    double kbest = KNEE_MIN_CURVATURE;
    for (int i = 1; i + 1 < n; i++) {
        double px[3], py[3];
        for (int k = 0; k < 3; k++) {
            px[k] = (log(rho[i - 1 + k]) - x0) / (x1 - x0);
            py[k] = (log(eta[i - 1 + k]) - y0) / (y1 - y0);
        }
        double ax = px[1] - px[0], ay = py[1] - py[0], bx = px[2] - px[1], by = py[2] - py[1];
        double la = hypot(ax, ay), lb = hypot(bx, by), lc = hypot(px[2] - px[0], py[2] - py[0]);
        if (la < KNEE_MIN_STEP || lb < KNEE_MIN_STEP || !(lc > 0))
            continue;
        /* turning from "norm falls" to "residual grows" is counter-clockwise: k > 0 */
        double k = 2 * (ax * by - ay * bx) / (la * lb * lc);
        if (k > kbest) {
            kbest = k;
            best = i;
        }
    }
    return best;
}

lux_status engine_mu_sweep(lux_engine *e, double lo, double hi, int count, int use_history,
                           int use_base, engine_sweep_row *rows, int *knee)
{
    *knee = -1;
    if (count < 3 || count > 256 || !(lo > 0) || !(hi > lo) || !isfinite(hi))
        return LUX_EINVAL;
    double rho[256], eta[256];
    lux_status worst = LUX_OK;
    /* from large mu (tiny levels) down, each warm-started from the previous */
    for (int k = 0; k < count; k++) {
        double t = (double)k / (count - 1);
        double mu = hi * pow(lo / hi, t);
        engine_result r;
        lux_status s = engine_solve(e, mu, use_history, use_base, k > 0, &r);
        if (s != LUX_OK && s != LUX_ENOCONV && s != LUX_EINFEAS)
            return s;
        if (s != LUX_OK)
            worst = s;
        memcpy(e->x0, e->x, (size_t)e->n * sizeof(double));
        /* the curve of the solver's own levels (quantisation would make it jagged) */
        double nx = 0;
        for (int j = 0; j < e->n; j++)
            nx += e->x[j] * e->x[j];
        int row = count - 1 - k; /* rows in rising mu */
        rows[row] = (engine_sweep_row){mu, r.q_exact.residual_weighted, sqrt(nx),
                                       r.nn.iterations, s};
    }
    for (int i = 0; i < count; i++) {
        rho[i] = rows[i].residual_weighted;
        eta[i] = rows[i].solution_norm;
    }
    *knee = engine_lcurve_knee(rho, eta, count);
    return worst;
}
