/* core/ldt: EULUMDAT. The two real .ldt files of ../shared/photometry against the peak and
 * zonal flux its SOURCE.md computed independently and against the flux the files state
 * (lamp flux x LORL), the luxpy pair (luxpy_test_lid_file.ldt and .ies: one luminaire in
 * both formats) against each other within 2 % in flux, peak and intensity at many
 * directions, the DFF the files state against the downward fraction of the integral, and
 * synthetic files for every symmetry indicator against closed-form flux and mirrored
 * lookups; malformed files refused on their line. */
#include "harness.h"
#include "../core/ies.h"
#include "../core/ldt.h"

#define PI 3.14159265358979323846

static double cdbuf[8192];

static const char *shared_file(const char *name, char *buf, size_t n)
{
    return th_shared_file("photometry", name, buf, n);
}

/* Downward share of the flux: the zonal rule over gamma <= 90 only, by a copy of the table
 * cut at 90 (independent of how the file states it). */
static double downward_fraction(const lux_ies *t)
{
    static lux_ies cut;
    cut = *t;
    int nv = 0;
    while (nv < t->nv && t->v[nv] <= 90.0)
        nv++;
    static double cd[IES_MAX_ANGLES * 64];
    for (int j = 0; j < t->nh; j++)
        for (int i = 0; i < nv; i++)
            cd[j * nv + i] = t->cd[j * t->nv + i];
    cut.nv = nv;
    cut.cd = cd;
    return ies_flux(&cut) / ies_flux(t);
}

TEST(real_files)
{
    char path[4096];
    if (shared_file("luxpy_test_lid_file.ldt", path, sizeof path) == NULL)
        SKIP("../shared/photometry absent");
    const struct {
        const char *name;
        int nv, nh;
        double peak, flux_zc, stated, lor, dff;
    } real[] = {
        {"4058075580664_FL_MAX_LUM_1200W_757_SYM_10_WAL.ldt", 91, 16, 2241610, 155273.8,
         154845, 0.999, 1.0},
        {"luxpy_test_lid_file.ldt", 91, 37, 1536.42, 5280.71, 5280, 0.88, 1.0},
    };
    for (int i = 0; i < 2; i++) {
        lux_ies t;
        lux_diag d = {0};
        CHECK(shared_file(real[i].name, path, sizeof path) != NULL);
        lux_status s = ies_load(path, &t, &d);
        if (s != LUX_OK)
            fprintf(stderr, "%s:%d: %s\n", real[i].name, d.line, d.msg);
        CHECK(s == LUX_OK);
        if (s != LUX_OK)
            continue;
        CHECK_EQ_INT(t.format, IES_FORMAT_LDT);
        CHECK_EQ_INT(t.nv, real[i].nv);
        CHECK_EQ_INT(t.nh, real[i].nh);
        CHECK_REL(ies_peak(&t), real[i].peak, 1e-6);
        CHECK_REL(ies_flux(&t), real[i].flux_zc, 1e-5);
        CHECK_REL(t.stated_lm, real[i].stated, 1e-9);
        CHECK_REL(ies_flux(&t), t.stated_lm, 0.01); /* the file agrees with itself */
        CHECK_NEAR(t.lor, real[i].lor, 1e-12);
        CHECK_NEAR(t.dff, real[i].dff, 1e-12);
        CHECK_NEAR(downward_fraction(&t), t.dff, 1e-9);
        CHECK(t.warning[0] == '\0');
        fprintf(stderr, "  %s: peak %.1f cd, flux %.1f lm, stated %.1f lm\n", real[i].name,
                ies_peak(&t), ies_flux(&t), t.stated_lm);
        ies_free(&t);
    }
}

TEST(twin_agrees_with_lm63)
{
    char p1[4096], p2[4096];
    if (shared_file("luxpy_test_lid_file.ldt", p1, sizeof p1) == NULL ||
        shared_file("luxpy_test_lid_file.ies", p2, sizeof p2) == NULL)
        SKIP("../shared/photometry absent");
    lux_ies a, b;
    lux_diag d;
    CHECK(ies_load(p1, &a, &d) == LUX_OK);
    CHECK(ies_load(p2, &b, &d) == LUX_OK);
    CHECK_EQ_INT(a.format, IES_FORMAT_LDT);
    CHECK_EQ_INT(b.format, IES_FORMAT_LM63);
    CHECK_REL(ies_flux(&a), ies_flux(&b), 0.02);
    CHECK_REL(ies_peak(&a), ies_peak(&b), 0.02);
    double worst = 0;
    for (int g = 0; g <= 90; g += 3)
        for (int c = 0; c < 360; c += 7) {
            double x = ies_candela(&a, g, c), y = ies_candela(&b, g, c);
            double e = fabs(x - y) / ies_peak(&b);
            worst = e > worst ? e : worst;
        }
    CHECK(worst <= 0.02);
    fprintf(stderr, "  luxpy pair: flux %.2f / %.2f lm, worst intensity gap %.2g of peak\n",
            ies_flux(&a), ies_flux(&b), worst);
    ies_free(&a);
    ies_free(&b);
}

/* A synthetic file: Mc = 4 planes (0, 90, 180, 270), gamma 0..180 in 7 steps, lamp set
 * 2000 lm, conversion factor 1.5 (so candela = 3 x the stored value), each stored plane
 * constant at vals[j]. comma: write numbers with a decimal comma. */
static size_t synth(char *buf, size_t n, int isym, const double *vals, int nstored, int comma)
{
    int k = snprintf(buf, n, "Maker\r\n1\r\n%d\r\n4\r\n%s\r\n7\r\n30\r\nrep\r\nname\r\nnum\r\n"
                     "file\r\ndate\r\n100\r\n50\r\n20\r\n90\r\n40\r\n0\r\n0\r\n0\r\n0\r\n50\r\n"
                     "%s\r\n1.5\r\n0\r\n1\r\n2\r\nT8\r\n2000\r\n3000K\r\n1B\r\n36\r\n",
                     isym, comma ? "90,0" : "90", comma ? "80,5" : "80.5");
    for (int i = 0; i < 10; i++)
        k += snprintf(buf + k, n - (size_t)k, "0.5\r\n");
    for (int j = 0; j < 4; j++)
        k += snprintf(buf + k, n - (size_t)k, "%d\r\n", 90 * j);
    for (int i = 0; i < 7; i++)
        k += snprintf(buf + k, n - (size_t)k, "%d\r\n", 30 * i);
    for (int j = 0; j < nstored; j++)
        for (int i = 0; i < 7; i++)
            k += snprintf(buf + k, n - (size_t)k, "%g\r\n", vals[j]);
    return (size_t)k;
}

static lux_status parse(const char *buf, size_t n, lux_ies *t, lux_diag *d)
{
    memset(t, 0, sizeof *t);
    memset(d, 0, sizeof *d);
    t->cd = cdbuf;
    t->cd_cap = sizeof cdbuf / sizeof cdbuf[0];
    return ldt_parse(buf, n, t, d);
}

TEST(symmetry_indicators)
{
    char buf[8192];
    lux_ies t;
    lux_diag d;
    /* the four planes of the full distribution, as each Isym stores a subset of them */
    const double p[4] = {10, 20, 30, 40}; /* C0, C90, C180, C270 */
    /* Isym 0: all four, wrapping C270 -> C360 = C0; flux = pi sum p (ring pi/2 sum p,
     * times the integral of sin gamma over 0..180 = 2), times the scale 3. */
    size_t n = synth(buf, sizeof buf, 0, p, 4, 0);
    CHECK(ldt_sniff(buf, n));
    CHECK(parse(buf, n, &t, &d) == LUX_OK);
    CHECK_REL(ies_flux(&t), 3 * PI * (10 + 20 + 30 + 40), 1e-12);
    CHECK_NEAR(ies_candela(&t, 50, 315), 3 * (40 + 10) / 2.0, 1e-9);
    /* Isym 1: one plane: 4 pi I. */
    n = synth(buf, sizeof buf, 1, p, 1, 0);
    CHECK(parse(buf, n, &t, &d) == LUX_OK);
    CHECK_EQ_INT(t.nh, 1);
    CHECK_REL(ies_flux(&t), 3 * 4 * PI * 10, 1e-12);
    CHECK_NEAR(ies_candela(&t, 50, 200), 30, 1e-9);
    /* Isym 2: C0, C90, C180 mirrored about C0-C180: C270 = C90. */
    const double q[3] = {10, 20, 30};
    n = synth(buf, sizeof buf, 2, q, 3, 0);
    CHECK(parse(buf, n, &t, &d) == LUX_OK);
    CHECK_EQ_INT(t.nh, 3);
    CHECK_NEAR(ies_candela(&t, 50, 270), 60, 1e-9);
    CHECK_REL(ies_flux(&t), 3 * PI * (10 + 20 + 30 + 20), 1e-12);
    /* Isym 3: C90, C180, C270 mirrored about C90-C270: C0 = C180. */
    n = synth(buf, sizeof buf, 3, q, 3, 0);
    CHECK(parse(buf, n, &t, &d) == LUX_OK);
    CHECK_NEAR(t.h[0], 90, 0);
    CHECK_NEAR(ies_candela(&t, 50, 0), 3 * 20, 1e-9);
    CHECK_NEAR(ies_candela(&t, 50, 45), 3 * 15, 1e-9); /* = C135 */
    CHECK_REL(ies_flux(&t), 3 * PI * (10 + 20 + 30 + 20), 1e-12);
    /* Isym 4: C0, C90 mirrored about both: C180 = C0, C270 = C90. */
    const double r[2] = {10, 30};
    n = synth(buf, sizeof buf, 4, r, 2, 1); /* and with decimal commas */
    CHECK(parse(buf, n, &t, &d) == LUX_OK);
    CHECK_NEAR(ies_candela(&t, 50, 180), 30, 1e-9);
    CHECK_NEAR(ies_candela(&t, 50, 270), 90, 1e-9);
    CHECK_REL(ies_flux(&t), 3 * PI * (10 + 30 + 10 + 30), 1e-12);
    CHECK_NEAR(t.lor, 0.805, 1e-12);
    CHECK_NEAR(t.stated_lm, 2000 * 0.805, 1e-9);
    CHECK_NEAR(t.length, 0.1, 1e-12);
    CHECK_NEAR(t.watts, 36, 1e-12);
}

TEST(malformed)
{
    char buf[8192];
    lux_ies t;
    lux_diag d;
    const double p[4] = {10, 20, 30, 40};
    size_t n = synth(buf, sizeof buf, 0, p, 4, 0);
    /* truncated anywhere: refused, never a crash; an exact-size heap copy, so ASan (make
       test) sees any read past the end */
    for (size_t cut = 0; cut < n; cut += 7) {
        char *copy = malloc(cut ? cut : 1);
        memcpy(copy, buf, cut);
        lux_status s = parse(copy, cut, &t, &d);
        free(copy);
        if (s == LUX_OK) /* only a cut inside the last value "40\r\n" still parses */
            CHECK(cut + 4 >= n);
        else
            CHECK((s == LUX_EFORMAT || s == LUX_ERANGE) && d.msg[0] != '\0');
    }
    /* two more numbers: Mc / Isym do not match the data */
    memcpy(buf + n, "5\r\n6\r\n", 6);
    CHECK(parse(buf, n + 6, &t, &d) == LUX_EFORMAT);
    CHECK(strstr(d.msg, "do not match") != NULL);
    /* one stray token: a warning */
    memcpy(buf + n, "end\r\n", 5);
    CHECK(parse(buf, n + 5, &t, &d) == LUX_OK);
    CHECK(strstr(t.warning, "ignored 1 token") != NULL);
    /* Isym 5 on line 3; Isym 3 with the planes not at 90..270 */
    n = synth(buf, sizeof buf, 0, p, 4, 0);
    buf[strlen("Maker\r\n1\r\n")] = '5';
    CHECK(parse(buf, n, &t, &d) == LUX_EFORMAT);
    CHECK_EQ_INT(d.line, 3);
    /* an LM-63 file is not EULUMDAT */
    const char *ies = "IESNA:LM-63-2002\nTILT=NONE\n1 1000 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 2\n";
    CHECK(!ldt_sniff(ies, strlen(ies)));
}

int main(void)
{
    RUN(real_files);
    RUN(twin_agrees_with_lm63);
    RUN(symmetry_indicators);
    RUN(malformed);
    return TEST_DONE();
}
