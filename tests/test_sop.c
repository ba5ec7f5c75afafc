/* core/sop.c against the dense expansion of small random factored venues
 * (tests/sop_fixture.h builds it entry by entry from the contract's definition):
 * E = S x, g = S^T r and every column, for each part, in one and three channels; the
 * dense form's parts against sums over its own float arrays; sop_bytes against the sizes
 * of the arrays. */
#include "harness.h"
#include "sop_fixture.h"
#include "../core/sop.h"

/* The part of the exact expansion: Sd + Sb, Sd or Sb, entry (i, j). */
static double ex(const sopf *f, sop_part part, size_t i, uint32_t j)
{
    size_t m = (size_t)f->de.nchannels * f->de.ncaches, q = (size_t)j * m + i;
    double d = f->xd[q], b = f->xb[q];
    return part == SOP_ALL ? d + b : part == SOP_DIRECT ? d : b;
}

/* Scale of entry (i, j) for the tolerance: the dense form's bounced part is S - Sd of two
 * rounded floats, so its error is relative to |Sd| + |S|, not to the difference. */
static double mag(const sopf *f, size_t i, uint32_t j)
{
    size_t m = (size_t)f->de.nchannels * f->de.ncaches, q = (size_t)j * m + i;
    return 2 * fabs(f->xd[q]) + fabs(f->xb[q]);
}

/* Tolerance: float rounding (2^-24) of the entries, a few times, relative to their scale. */
static void check_form(const sopf *f, const lux_venue *v, sop_part part)
{
    size_t m = (size_t)f->de.nchannels * f->de.ncaches;
    uint32_t n = f->de.nlum;
    uint64_t s = 99;
    double *x = calloc(n, sizeof *x), *E = calloc(m, sizeof *E), *r = calloc(m, sizeof *r);
    double *g = calloc(n, sizeof *g), *col = calloc(m, sizeof *col);
    for (uint32_t j = 0; j < n; j++)
        x[j] = j % 3 == 1 ? 0.0 : sopf_u01(&s); /* zeros: the skipped columns */
    for (size_t i = 0; i < m; i++)
        r[i] = sopf_u01(&s) - 0.3;
    sop_light(v, part, x, E);
    for (size_t i = 0; i < m; i++) {
        double e = 0, a = 0;
        for (uint32_t j = 0; j < n; j++)
            e += ex(f, part, i, j) * x[j], a += mag(f, i, j) * fabs(x[j]);
        CHECK_NEAR(E[i], e, 1e-6 * a + 1e-12);
    }
    sop_light_t(v, part, r, g);
    for (uint32_t j = 0; j < n; j++) {
        double e = 0, a = 0;
        for (size_t i = 0; i < m; i++)
            e += ex(f, part, i, j) * r[i], a += mag(f, i, j) * fabs(r[i]);
        CHECK_NEAR(g[j], e, 1e-6 * a + 1e-12);
    }
    for (uint32_t j = 0; j < n; j++) {
        sop_column(v, part, j, col);
        for (size_t i = 0; i < m; i++)
            CHECK_NEAR(col[i], ex(f, part, i, j), 1e-6 * mag(f, i, j) + 1e-12);
    }
    free(x), free(E), free(r), free(g), free(col);
}

/* sop_rows: every row of S equals the formed columns' entries in that row. */
static void check_rows(const sopf *f, const lux_venue *v)
{
    size_t m = (size_t)v->nchannels * v->ncaches, n = v->nlum;
    double *cols = calloc(m * n, sizeof *cols), *rows = calloc(m * (n + 1), sizeof *rows);
    uint32_t *is = calloc(m, sizeof *is);
    for (uint32_t j = 0; j < n; j++)
        sop_column(v, SOP_ALL, j, cols + j * m);
    for (size_t i = 0; i < m; i++)
        is[i] = (uint32_t)(m - 1 - i); /* any order */
    sop_rows(v, is, (uint32_t)m, rows, n + 1);
    for (size_t s = 0; s < m; s++)
        for (size_t j = 0; j < n; j++)
            CHECK_NEAR(rows[s * (n + 1) + j], cols[j * m + is[s]],
                       1e-12 * mag(f, is[s], (uint32_t)j) + 1e-14);
    /* ascending rows (the direct entries merged per column, not searched per row): two of
     * every three rows across the channels, bit for bit the rows above */
    double *asc = calloc(m * n + 1, sizeof *asc);
    uint32_t na = 0;
    for (size_t i = 0; i < m; i++)
        if (i % 3 != 1)
            is[na++] = (uint32_t)i;
    sop_rows(v, is, na, asc, n);
    for (uint32_t s = 0; s < na; s++)
        for (size_t j = 0; j < n; j++)
            CHECK(asc[s * n + j] == rows[(m - 1 - is[s]) * (n + 1) + j]);
    free(cols), free(rows), free(is), free(asc);
}

/* sop_columns: every batch size 1 .. n (columns in any order, one repeated) equals
 * sop_column column by column. */
static void check_columns(const sopf *f, const lux_venue *v)
{
    size_t m = (size_t)v->nchannels * v->ncaches, n = v->nlum, ld = m + 3;
    double *one = calloc(m, sizeof *one), *cols = calloc(ld * (n + 1), sizeof *cols);
    uint32_t *js = calloc(n + 1, sizeof *js);
    for (size_t cnt = 1; cnt <= n + 1; cnt++) {
        for (size_t s = 0; s < cnt; s++)
            js[s] = (uint32_t)((s * 7 + cnt) % n); /* any order; cnt = n + 1 repeats one */
        sop_columns(v, SOP_ALL, js, (uint32_t)cnt, cols, ld);
        for (size_t s = 0; s < cnt; s++) {
            sop_column(v, SOP_ALL, js[s], one);
            for (size_t i = 0; i < m; i++)
                CHECK_NEAR(cols[s * ld + i], one[i], 1e-12 * mag(f, i, js[s]) + 1e-14);
        }
    }
    free(one), free(cols), free(js);
}

static void check_all(uint32_t nch, uint32_t k, double fill, uint64_t seed)
{
    sopf f;
    sopf_make(&f, 37, nch, 11, k, fill, seed);
    for (int p = 0; p < 3; p++) {
        check_form(&f, &f.lo, (sop_part)p);
        check_form(&f, &f.de, (sop_part)p);
    }
    check_rows(&f, &f.lo);
    check_rows(&f, &f.de);
    check_columns(&f, &f.lo);
    sopf_free(&f);
}

TEST(lowrank_three_channels) { check_all(3, 4, 0.3, 1); }
TEST(lowrank_one_channel) { check_all(1, 3, 0.5, 2); }
TEST(lowrank_rank_zero_and_empty_columns) { check_all(3, 0, 0.0, 3); }
TEST(lowrank_full_direct) { check_all(3, 6, 1.0, 4); }
/* sop_rows' register blocks: k past two stack chunks (64) and not a multiple of 4, rows
 * past three groups (32) and not a multiple of 4, an odd number of columns (11) */
TEST(lowrank_rows_blocked) { check_all(3, 131, 0.2, 5); }
/* sop_columns' register blocks: batches of 16 .. 22 columns (4 at a time, then the rest),
 * k past one chunk (128), rows not a multiple of 8 */
TEST(lowrank_columns_blocked)
{
    sopf f;
    sopf_make(&f, 37, 3, 21, 131, 0.2, 6);
    check_columns(&f, &f.lo);
    sopf_free(&f);
}

/* A dense venue without a split: DIRECT is 0, BOUNCED is all of S. */
TEST(dense_without_split)
{
    sopf f;
    sopf_make(&f, 20, 3, 5, 2, 0.4, 5);
    lux_venue v = f.de;
    v.S_direct = NULL;
    size_t m = 60;
    double x[5] = {1, 0, 2, 0.5, 3}, E[60], E2[60], r[60], g[5];
    sop_light(&v, SOP_DIRECT, x, E);
    for (size_t i = 0; i < m; i++)
        CHECK(E[i] == 0);
    sop_light(&v, SOP_BOUNCED, x, E);
    sop_light(&v, SOP_ALL, x, E2);
    for (size_t i = 0; i < m; i++) {
        double e = 0;
        for (uint32_t j = 0; j < 5; j++)
            e += (double)v.S[j * m + i] * x[j];
        CHECK_NEAR(E[i], e, 1e-9 * e);
        CHECK(E[i] == E2[i]);
        r[i] = 1.0;
    }
    sop_light_t(&v, SOP_DIRECT, r, g);
    for (int j = 0; j < 5; j++)
        CHECK(g[j] == 0);
    sopf_free(&f);
}

/* sop_light_f over several row chunks (m = 4,500 > its 2,048-row chunk, channel
 * boundaries inside chunks): each entry the double product rounded once, and that
 * product against the expansion. */
TEST(float_output_in_chunks)
{
    sopf f;
    sopf_make(&f, 1500, 3, 6, 3, 0.2, 8);
    size_t m = 4500;
    double x[6] = {0.5, 0, 1, 0.25, 0, 2}, *E = calloc(m, sizeof *E);
    float *Ef = calloc(m, sizeof *Ef);
    for (int form = 0; form < 2; form++) {
        const lux_venue *v = form ? &f.de : &f.lo;
        for (int p = 0; p < 3; p++) {
            sop_light(v, (sop_part)p, x, E);
            sop_light_f(v, (sop_part)p, x, Ef);
            int bad = 0;
            for (size_t i = 0; i < m; i++) {
                double e = 0, a = 0;
                for (uint32_t j = 0; j < 6; j++)
                    e += ex(&f, (sop_part)p, i, j) * x[j], a += mag(&f, i, j) * x[j];
                bad += Ef[i] != (float)E[i] || !(fabs(E[i] - e) <= 1e-6 * a + 1e-12);
            }
            CHECK_EQ_INT(bad, 0);
        }
    }
    free(E), free(Ef);
    sopf_free(&f);
}

TEST(bytes_are_the_arrays)
{
    sopf f;
    sopf_make(&f, 30, 3, 7, 5, 0.25, 6);
    size_t m = 90, n = 7, nz = f.lo.sd_ptr[7];
    CHECK_EQ_INT(sop_bytes(&f.lo), (n + 1) * 4 + nz * 8 + (m * 5 + 5 * n) * 4);
    CHECK_EQ_INT(sop_bytes(&f.de), 2 * m * n * 4);
    lux_venue v = f.de;
    v.S_direct = NULL;
    CHECK_EQ_INT(sop_bytes(&v), m * n * 4);
    sopf_free(&f);
}

int main(void)
{
    RUN(lowrank_three_channels);
    RUN(lowrank_one_channel);
    RUN(lowrank_rank_zero_and_empty_columns);
    RUN(lowrank_full_direct);
    RUN(lowrank_rows_blocked);
    RUN(lowrank_columns_blocked);
    RUN(dense_without_split);
    RUN(float_output_in_chunks);
    RUN(bytes_are_the_arrays);
    return TEST_DONE();
}
