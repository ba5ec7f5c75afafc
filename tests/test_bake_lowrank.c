/* The low-rank transfer (issue 17) against the dense bake, which is the reference: the same
 * venue baked both ways (bake_venue, as luxbake). Truth: the dense path's S_direct and
 * S - S_direct column by column (the direct part exactly, the bounced part within the
 * error the low-rank bake recorded), its bounce count; and the .lpv round trip of the new
 * sections bit for bit, with damaged files refused by section name. */
#include "harness.h"

#include <unistd.h>

#include "../cli/lb_venue.h" /* bake_venue: venue.ini -> bake */
#include "../core/interp.h"
#include "../core/lpv.h"

static char dir[512];
static int threads = 2;         /* bake()'s thread count */
static double rank_error = 0;   /* and its rank_error (0: the venue's) */

static lux_status bake(const char *ini, int form, double spacing, bake_result *r)
{
    bake_params bp;
    memset(&bp, 0, sizeof bp);
    bp.spacing = spacing;
    bp.rays = 128;
    bp.bounces = -2; /* venue.ini's */
    bp.threads = threads;
    bp.rank_error = rank_error;
    bp.seed = 5;
    bp.transfer = form;
    lux_diag d;
    memset(&d, 0, sizeof d);
    lux_status s = bake_venue(ini, &bp, r, &d);
    if (s != LUX_OK)
        fprintf(stderr, "bake %s: %s:%d: %s\n", ini, r->errfile, d.line, d.msg);
    return s;
}

/* Every column: the sparse direct part equals S_direct (float noise aside), U C_j is
 * within the recorded error of S_j - S_direct_j. Returns the worst bounced error seen. */
static double compare(const bake_result *dn, const bake_result *lr, const char *what)
{
    const lux_venue *a = &dn->v, *b = &lr->v;
    CHECK_EQ_INT(b->s_form, LUX_S_LOWRANK);
    CHECK(b->S == NULL && b->S_direct == NULL && a->S_direct != NULL);
    CHECK_EQ_INT(a->nlum, b->nlum);
    CHECK_EQ_INT(a->ncaches, b->ncaches);
    CHECK_EQ_INT(a->nchannels, b->nchannels);
    CHECK_EQ_INT(a->bake.bounces, b->bake.bounces);
    if (a->nlum != b->nlum || a->ncaches != b->ncaches || a->nchannels != b->nchannels ||
        b->s_form != LUX_S_LOWRANK || a->S_direct == NULL)
        return 1;
    const size_t nc = a->ncaches, m = (size_t)a->nchannels * nc;
    float *dir_b = malloc(m * sizeof *dir_b);
    double worst = 0, worst_direct = 0;
    int bad = 0;
    for (uint32_t j = 0; j < a->nlum; j++) {
        /* direct: independent of the factors */
        memset(dir_b, 0, m * sizeof *dir_b);
        for (uint32_t e = b->sd_ptr[j]; e < b->sd_ptr[j + 1]; e++)
            for (uint32_t ch = 0; ch < b->nchannels; ch++)
                dir_b[ch * nc + b->sd_idx[e]] =
                    b->sd_val[e] * (b->nchannels == 1 ? 1.0f : b->lum[j].color[ch]);
        double dd = 0, dn2 = 0, bd = 0, bn2 = 0;
        for (size_t r = 0; r < m; r++) {
            double sd = a->S_direct[j * m + r], sb = a->S[j * m + r] - sd;
            double ub = 0;
            for (uint32_t q = 0; q < b->s_rank; q++)
                ub += (double)b->sb_U[(size_t)q * m + r] * b->sb_C[(size_t)j * b->s_rank + q];
            dd += (dir_b[r] - sd) * (dir_b[r] - sd);
            dn2 += sd * sd;
            bd += (ub - sb) * (ub - sb);
            bn2 += sb * sb;
        }
        double ed = dn2 > 0 ? sqrt(dd / dn2) : sqrt(dd), eb = bn2 > 0 ? sqrt(bd / bn2) : 0;
        worst_direct = fmax(worst_direct, ed);
        worst = fmax(worst, eb);
        /* float noise of two summation orders: 1e-5 beside the recorded error */
        if (!(eb <= b->s_rank_error + 1e-5) && bad++ < 5)
            fprintf(stderr, "%s: column %u (%s): bounced error %.3g > recorded %.3g\n", what,
                    j, a->lum[j].name, eb, (double)b->s_rank_error);
    }
    CHECK(worst_direct <= 1e-6);
    CHECK_EQ_INT(bad, 0);
    printf("# %s: %u luminaires, rank %u, recorded %.3g, worst column %.3g, direct %.2g\n",
           what, a->nlum, b->s_rank, (double)b->s_rank_error, worst, worst_direct);
    free(dir_b);
    return worst;
}

static void shipped(const char *name, double spacing)
{
    char ini[1024];
    snprintf(ini, sizeof ini, "scenes/%s/venue.ini", name);
    if (access(ini, R_OK) != 0)
        SKIP("scenes/ not found (run from the repository root)");
    bake_result dn, lr;
    lux_status a = bake(ini, VCFG_XFER_DENSE, spacing, &dn);
    lux_status b = bake(ini, VCFG_XFER_LOWRANK, spacing, &lr);
    CHECK_EQ_INT(a, LUX_OK);
    CHECK_EQ_INT(b, LUX_OK);
    if (a == LUX_OK && b == LUX_OK) {
        compare(&dn, &lr, name);
        CHECK(lr.v.s_rank_error <= 1e-2); /* few luminaires: Q spans the first bounce */
    }
    bake_result_free(&dn);
    bake_result_free(&lr);
}

TEST(meeting_agrees_with_dense) { shipped("meeting", 0.35); }
TEST(blackbox_agrees_with_dense) { shipped("blackbox", 0.6); }
TEST(gallery_agrees_with_dense) { shipped("gallery", 0.4); }

/* office-renderpark (../shared) with a candidate grid of spots on the ceiling: more
 * columns than the range finder's first block, so Omega is random and the error sampled. */
static int office_ini_cands(const char *path, double spacing, double cand_spacing);

static int office_ini(const char *path, double spacing)
{
    return office_ini_cands(path, spacing, 0.05);
}

static int office_ini_cands(const char *path, double spacing, double cand_spacing)
{
    const char *sh = th_shared();
    char cwd[512] = "", obj[1100];
    if (sh == NULL || (sh[0] != '/' && getcwd(cwd, sizeof cwd) == NULL))
        return 0;
    snprintf(obj, sizeof obj, "%s%s%s/scenes/office-renderpark/office2.obj", cwd,
             cwd[0] ? "/" : "", sh);
    if (access(obj, R_OK) != 0)
        return 0;
    char text[6144];
    snprintf(text, sizeof text,
             "[venue]\nname = office-cands\nmodel = %s\nunit = m\nup = z\nmemory = 512M\n"
             "[bake]\nspacing = %g\nrays = 128\nbounces = auto\n"
             "[luminaire warm]\ntype = lambertian\nintensity = 800\nposition = 2, 2.8, 2.6\n"
             "color = 1, 0.85, 0.7\nregister = 0\n"
             "[candidates grid]\nline = 0.4,0.4,2.7 3.6,5.3,2.7\nspacing = %g\n"
             "type = spot\naim = down\nintensity = 3000\nbeam = 40\nmax = 400\n",
             obj, spacing, cand_spacing);
    FILE *f = fopen(path, "w");
    if (f == NULL)
        return 0;
    fputs(text, f);
    fclose(f);
    return 1;
}

/* office.ini with the bars at 0.3 m in the scratch directory; 0 when the scene is absent. */
static int office_at(char *ini, size_t n)
{
    snprintf(ini, n, "%s/office.ini", dir);
    return office_ini(ini, 0.3);
}

TEST(shared_interior_with_candidates_agrees_with_dense)
{
    char ini[1024];
    if (!office_at(ini, sizeof ini))
        SKIP("office-renderpark not in ../shared/scenes (LUX_SHARED)");
    bake_result dn, lr;
    lux_status a = bake(ini, VCFG_XFER_DENSE, 0, &dn);
    lux_status b = bake(ini, VCFG_XFER_LOWRANK, 0, &lr);
    CHECK_EQ_INT(a, LUX_OK);
    CHECK_EQ_INT(b, LUX_OK);
    if (a == LUX_OK && b == LUX_OK) {
        CHECK(lr.v.nlum > 64); /* the randomised path */
        CHECK(lr.v.s_rank < lr.v.nlum);
        compare(&dn, &lr, "office + candidates");
        CHECK(lr.v.s_rank_error <= 1e-2);
    }
    bake_result_free(&dn);
    bake_result_free(&lr);
}

/* transfer = auto (venue.ini's default): dense below BAKE_LOWRANK_FROM luminaires, low-rank
 * from there on. */
/* The randomised low-rank path on 1 and 3 threads: the same factors bit for bit (the range
 * finder's sums go by fixed blocks of rows, the bounces by cache). A guard: on this small
 * venue the per-thread sums of the build before rounded to the same floats too; on
 * Sibenik with 300 candidates two bakes on 2 threads differed before and are equal now. */
TEST(lowrank_bake_does_not_depend_on_threads)
{
    char ini[1024];
    if (!office_at(ini, sizeof ini))
        SKIP("office-renderpark not in ../shared/scenes (LUX_SHARED)");
    bake_result a, b;
    rank_error = 0.004; /* the range finder grows past its first block, k < n */
    threads = 1;
    lux_status sa = bake(ini, VCFG_XFER_LOWRANK, 0, &a);
    threads = 3;
    lux_status sb = bake(ini, VCFG_XFER_LOWRANK, 0, &b);
    threads = 2;
    rank_error = 0;
    CHECK_EQ_INT(sa, LUX_OK);
    CHECK_EQ_INT(sb, LUX_OK);
    if (sa == LUX_OK && sb == LUX_OK) {
        CHECK(a.v.nlum > 64 && a.v.s_rank > 64); /* the randomised path, grown */
        CHECK_EQ_INT(a.v.ncaches, b.v.ncaches);
        CHECK_EQ_INT(a.v.s_rank, b.v.s_rank);
        CHECK(a.v.s_rank_error == b.v.s_rank_error);
        const size_t m = (size_t)a.v.nchannels * a.v.ncaches;
        if (a.v.ncaches == b.v.ncaches && a.v.s_rank == b.v.s_rank && a.v.s_rank > 0) {
            CHECK(memcmp(a.v.sb_U, b.v.sb_U, m * a.v.s_rank * sizeof *a.v.sb_U) == 0);
            CHECK(memcmp(a.v.sb_C, b.v.sb_C, (size_t)a.v.s_rank * a.v.nlum * sizeof *a.v.sb_C) == 0);
        }
        CHECK(a.v.sd_ptr[a.v.nlum] == b.v.sd_ptr[b.v.nlum]);
        printf("# 1 and 3 threads: rank %u, recorded %.3g, factors equal\n", a.v.s_rank,
               (double)a.v.s_rank_error);
    }
    bake_result_free(&a);
    bake_result_free(&b);
}

TEST(auto_picks_by_size)
{
    char ini[1024];
    snprintf(ini, sizeof ini, "%s/auto.ini", dir);
    if (!office_ini_cands(ini, 0.5, 0.05))
        SKIP("office-renderpark not in ../shared/scenes (LUX_SHARED)");
    bake_result a, b;
    CHECK_EQ_INT(bake(ini, 0, 0, &a), LUX_OK);
    CHECK(a.v.nlum < BAKE_LOWRANK_FROM);
    CHECK_EQ_INT(a.v.s_form, LUX_S_DENSE);
    CHECK(a.v.S != NULL);
    office_ini_cands(ini, 0.5, 0.025);
    CHECK_EQ_INT(bake(ini, 0, 0, &b), LUX_OK);
    CHECK(b.v.nlum >= BAKE_LOWRANK_FROM);
    CHECK_EQ_INT(b.v.s_form, LUX_S_LOWRANK);
    bake_result_free(&a);
    bake_result_free(&b);
}

/* The .lpv: the low-rank sections round trip bit for bit; a damaged file is refused with
 * the section named; a version 2 file (dense) still loads. */
static lux_status load(const char *path, void **mem, lux_venue *v, lux_diag *d)
{
    lpv_info info;
    memset(d, 0, sizeof *d);
    lux_status s = lpv_probe(path, &info, d);
    if (s != LUX_OK)
        return s;
    size_t cap = (size_t)info.load_bytes + 4096;
    *mem = malloc(cap);
    lux_arena ar;
    arena_init(&ar, *mem, cap, cap);
    return lpv_load(path, &ar, v, d);
}

TEST(lpv_round_trip_of_the_lowrank_sections)
{
    bake_result lr;
    if (access("scenes/meeting/venue.ini", R_OK) != 0)
        SKIP("scenes/ not found");
    CHECK_EQ_INT(bake("scenes/meeting/venue.ini", VCFG_XFER_LOWRANK, 0.5, &lr), LUX_OK);
    char path[1024], bad[1024];
    snprintf(path, sizeof path, "%s/lr.lpv", dir);
    lux_diag d;
    memset(&d, 0, sizeof d);
    CHECK_EQ_INT(lpv_write(path, &lr.v, NULL, NULL, &d), LUX_OK);
    void *mem = NULL;
    lux_venue v;
    CHECK_EQ_INT(load(path, &mem, &v, &d), LUX_OK);
    const size_t m = (size_t)v.nchannels * v.ncaches;
    CHECK_EQ_INT(v.s_form, LUX_S_LOWRANK);
    CHECK(v.S == NULL && v.S_direct == NULL);
    CHECK_EQ_INT(v.s_rank, lr.v.s_rank);
    CHECK(v.s_rank_error == lr.v.s_rank_error);
    if (v.s_form == LUX_S_LOWRANK && v.s_rank == lr.v.s_rank) {
        CHECK(memcmp(v.sd_ptr, lr.v.sd_ptr, (v.nlum + 1) * 4) == 0);
        CHECK(memcmp(v.sd_idx, lr.v.sd_idx, (size_t)v.sd_ptr[v.nlum] * 4) == 0);
        CHECK(memcmp(v.sd_val, lr.v.sd_val, (size_t)v.sd_ptr[v.nlum] * 4) == 0);
        CHECK(memcmp(v.sb_U, lr.v.sb_U, m * v.s_rank * 4) == 0);
        CHECK(memcmp(v.sb_C, lr.v.sb_C, (size_t)v.s_rank * v.nlum * 4) == 0);
    }
    /* the caches' reach (version 4) round trips too */
    CHECK(v.cache_reach != NULL && lr.v.cache_reach != NULL);
    if (v.cache_reach && lr.v.cache_reach)
        CHECK(memcmp(v.cache_reach, lr.v.cache_reach, (size_t)v.ncaches * LUX_REACH_DIRS) == 0);
    free(mem);
    /* truncated: cut the last bytes (the S_lowrank section is near the end) */
    FILE *f = fopen(path, "rb");
    fseek(f, 0, SEEK_END);
    long sz = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *buf = malloc((size_t)sz);
    CHECK(fread(buf, 1, (size_t)sz, f) == (size_t)sz);
    fclose(f);
    snprintf(bad, sizeof bad, "%s/cut.lpv", dir);
    f = fopen(bad, "wb");
    fwrite(buf, 1, (size_t)sz - 7, f);
    fclose(f);
    mem = NULL;
    CHECK(load(bad, &mem, &v, &d) != LUX_OK);
    CHECK(strstr(d.msg, "section") != NULL || d.section[0] != 0);
    printf("# truncated: %s: %s\n", d.section, d.msg);
    free(mem);
    /* a flipped byte inside S_lowrank (before the reach section, the last): its checksum
       names it */
    buf[sz - 3 - (long)lr.v.ncaches * LUX_REACH_DIRS] ^= 0x5a;
    f = fopen(bad, "wb");
    fwrite(buf, 1, (size_t)sz, f);
    fclose(f);
    mem = NULL;
    CHECK_EQ_INT(load(bad, &mem, &v, &d), LUX_ECRC);
    CHECK(strcmp(d.section, "S_lowrank") == 0);
    printf("# corrupt: %s: %s\n", d.section, d.msg);
    free(mem);
    free(buf);
    bake_result_free(&lr);
}

/* A file of an older version (2: dense, 3: no reach) is refused with a message to bake
 * again: its caches carry no reach, so they would blend across walls. */
TEST(older_versions_are_refused)
{
    bake_result dn;
    if (access("scenes/meeting/venue.ini", R_OK) != 0)
        SKIP("scenes/ not found");
    CHECK_EQ_INT(bake("scenes/meeting/venue.ini", VCFG_XFER_DENSE, 0.5, &dn), LUX_OK);
    char p2[1024], p3[1024];
    snprintf(p2, sizeof p2, "%s/v2.lpv", dir);
    snprintf(p3, sizeof p3, "%s/v3.lpv", dir);
    lux_diag d;
    memset(&d, 0, sizeof d);
    CHECK_EQ_INT(lpv_write_version(p2, &dn.v, NULL, 2, NULL, &d), LUX_OK);
    CHECK_EQ_INT(lpv_write(p3, &dn.v, NULL, NULL, &d), LUX_OK);
    lpv_info i2;
    CHECK_EQ_INT(lpv_probe(p2, &i2, &d), LUX_EFORMAT);
    CHECK(strstr(d.msg, "version 2") != NULL && strstr(d.msg, "bake the venue again") != NULL);
    printf("# %s: %s\n", d.section, d.msg);
    void *m2 = NULL, *m3 = NULL;
    lux_venue a, b;
    CHECK_EQ_INT(load(p2, &m2, &a, &d), LUX_EFORMAT);
    CHECK_EQ_INT(load(p3, &m3, &b, &d), LUX_OK);
    CHECK(b.cache_reach != NULL && b.S != NULL);
    /* the current file with its version field set to 3 */
    FILE *f = fopen(p3, "r+b");
    CHECK(f != NULL);
    if (f != NULL) {
        unsigned char three[4] = {3, 0, 0, 0};
        CHECK(fseek(f, 8, SEEK_SET) == 0 && fwrite(three, 1, 4, f) == 4);
        fclose(f);
        CHECK_EQ_INT(lpv_probe(p3, &i2, &d), LUX_EFORMAT);
        CHECK(strstr(d.msg, "version 3") != NULL && strstr(d.msg, "bake") != NULL);
    }
    /* a low-rank venue cannot be written as version 2 */
    bake_result lr;
    CHECK_EQ_INT(bake("scenes/meeting/venue.ini", VCFG_XFER_LOWRANK, 0.5, &lr), LUX_OK);
    CHECK(lpv_write_version(p2, &lr.v, NULL, 2, NULL, &d) == LUX_EINVAL);
    free(m2);
    free(m3);
    bake_result_free(&dn);
    bake_result_free(&lr);
}

int main(void)
{
    th_scratch(dir, sizeof dir, "bakelr");
    RUN(meeting_agrees_with_dense);
    RUN(blackbox_agrees_with_dense);
    RUN(gallery_agrees_with_dense);
    RUN(shared_interior_with_candidates_agrees_with_dense);
    RUN(lowrank_bake_does_not_depend_on_threads);
    RUN(auto_picks_by_size);
    RUN(lpv_round_trip_of_the_lowrank_sections);
    RUN(older_versions_are_refused);
    return TEST_DONE();
}
