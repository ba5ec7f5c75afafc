/* core/ies: the LM-63 parser and table evaluation. Real files from ../shared/photometry
 * against the peak candela and zonal-constant flux in its SOURCE.md (computed there by an
 * independent tool; 3.IES matches Photometric Toolbox, 2.2.ies (type B) the repository's
 * notebook), TILT=INCLUDE read, a malformed file refused, real files with trailing bytes
 * accepted with a warning or refused when the data is ambiguous, types B and A against
 * closed forms, synthetic in-test files for every symmetry against closed-form
 * flux and mirrored lookups, tokenising quirks, and a truncation / mutation fuzz loop
 * (run under ASan by make test) that must never crash, and the project's own sample
 * files against the flux their generator intended. */
#include "harness.h"
#include "../core/ies.h"

#include <dirent.h>
#include <stdint.h>

#define PI 3.14159265358979323846

static double cdbuf[IES_MAX_ANGLES * 8];

static lux_status parse(const char *text, lux_ies *t, lux_diag *d)
{
    memset(t, 0, sizeof *t);
    memset(d, 0, sizeof *d);
    t->cd = cdbuf;
    t->cd_cap = sizeof cdbuf / sizeof cdbuf[0];
    return ies_parse(text, strlen(text), t, d);
}

static const char *shared_file(const char *name, char *buf, size_t n)
{
    return th_shared_file("photometry", name, buf, n);
}

/* The numbers of ../shared/photometry/SOURCE.md. */
static const struct {
    const char *name;
    int nv, nh;
    double peak, flux_zc;
} real[] = {
    {"examp1.ies", 73, 5, 1065.2, 5297.39},
    {"ASA_15M_R2.ies", 37, 73, 6019, 9560.97},
    {"ies_light_example.ies", 73, 145, 336.2, 1276.87},
    {"3.IES", 37, 25, 4917.019, 13359.57},
    {"display.ies", 73, 2, 56580, 4069.75},
    {"luxpy_test_lid_file.ies", 91, 37, 1536.42, 5280.71},
    {"2.2.ies", 45, 45, 12718.04, 29972.58},           /* type B */
    {"TILT_TEST_SYNTHETIC.ies", 5, 1, 1000, 3266.23},  /* TILT=INCLUDE */
};

TEST(real_files_peak_and_flux)
{
    char path[4096];
    if (shared_file("3.IES", path, sizeof path) == NULL)
        SKIP("../shared/photometry absent");
    for (size_t i = 0; i < sizeof real / sizeof real[0]; i++) {
        lux_ies t;
        lux_diag d = {0};
        if (shared_file(real[i].name, path, sizeof path) == NULL) {
            fprintf(stderr, "missing %s\n", real[i].name);
            CHECK(0);
            continue;
        }
        lux_status s = ies_load(path, &t, &d);
        if (s != LUX_OK)
            fprintf(stderr, "%s:%d: %s\n", real[i].name, d.line, d.msg);
        CHECK(s == LUX_OK);
        if (s != LUX_OK)
            continue;
        CHECK_EQ_INT(t.nv, real[i].nv);
        CHECK_EQ_INT(t.nh, real[i].nh);
        CHECK_REL(ies_peak(&t), real[i].peak, 2e-6);
        CHECK_REL(ies_flux(&t), real[i].flux_zc, 1e-3);
        CHECK_REL(ies_flux(&t), real[i].flux_zc, 1e-5); /* it is the same rule */
        ies_free(&t);
    }
    /* Header details: examp1 is in feet (0.85 x 4.04 x .292 ft), 2 x 2900 lm, 63.7 W. */
    lux_ies t;
    lux_diag d;
    CHECK(ies_load(shared_file("examp1.ies", path, sizeof path), &t, &d) == LUX_OK);
    CHECK_NEAR(t.width, 0.85 * 0.3048, 1e-12);
    CHECK_NEAR(t.height, 0.292 * 0.3048, 1e-12);
    CHECK_NEAR(t.lumens_lamp, 5800, 1e-9);
    CHECK_NEAR(t.watts, 63.7, 1e-12);
    /* quadrant symmetry from 5 planes: the peak at (25, 90) is also at C = 270 and -90 */
    CHECK_REL(ies_candela(&t, 25, 270), 1065.2, 1e-9);
    CHECK_REL(ies_candela(&t, 25, -90), 1065.2, 1e-9);
    ies_free(&t);
    CHECK(ies_load(shared_file("3.IES", path, sizeof path), &t, &d) == LUX_OK);
    CHECK(t.lumens_lamp == -1.0); /* absolute photometry */
    ies_free(&t);
}

TEST(real_files_refused)
{
    char path[4096];
    if (shared_file("2.2.ies", path, sizeof path) == NULL)
        SKIP("../shared/photometry absent");
    const struct {
        const char *name, *says;
    } bad[] = {
        {"lampsets.ies", "do not increase"},
    };
    for (int i = 0; i < 1; i++) {
        lux_ies t;
        lux_diag d;
        memset(&d, 0, sizeof d);
        CHECK(shared_file(bad[i].name, path, sizeof path) != NULL);
        lux_status s = ies_load(path, &t, &d);
        CHECK(s == LUX_EFORMAT);
        CHECK(d.line > 0);
        CHECK(strstr(d.msg, bad[i].says) != NULL);
        CHECK(t.cd == NULL);
        fprintf(stderr, "  (expected) %s:%d: %s\n", bad[i].name, d.line, d.msg);
    }
    lux_ies t;
    lux_diag d;
    CHECK(ies_load("/nonexistent/x.ies", &t, &d) == LUX_ENOENT);
}

/* A synthetic file with the given C angles and per-plane constant candela rows (gamma
 * 0..gmax in nv steps). */
static void synth(char *buf, size_t n, const double *h, const double *val, int nh,
                  double gmax, int nv)
{
    int k = snprintf(buf, n, "IESNA:LM-63-2002\n[TEST] synthetic\nTILT=NONE\n"
                     "1 1000 1 %d %d 1 2 0.1 0.1 0\n1 1 10\n", nv, nh);
    for (int i = 0; i < nv; i++)
        k += snprintf(buf + k, n - (size_t)k, "%g ", gmax * i / (nv - 1));
    k += snprintf(buf + k, n - (size_t)k, "\n");
    for (int j = 0; j < nh; j++)
        k += snprintf(buf + k, n - (size_t)k, "%g ", h[j]);
    k += snprintf(buf + k, n - (size_t)k, "\n");
    for (int j = 0; j < nh; j++) {
        for (int i = 0; i < nv; i++)
            k += snprintf(buf + k, n - (size_t)k, "%g ", val[j]);
        k += snprintf(buf + k, n - (size_t)k, "\n");
    }
}

TEST(symmetries)
{
    char buf[8192];
    lux_ies t;
    lux_diag d;
    /* Axial, 0-180: 4 pi I. */
    double h1[] = {0}, v1[] = {250};
    synth(buf, sizeof buf, h1, v1, 1, 180, 19);
    CHECK(parse(buf, &t, &d) == LUX_OK);
    CHECK_REL(ies_flux(&t), 4 * PI * 250, 1e-12);
    CHECK_NEAR(ies_candela(&t, 77, 123), 250, 1e-12);
    CHECK(ies_candela(&t, 180.5, 0) == 0.0);
    /* Quadrant 0-90, planes 0/45/90 = a/b/c, gamma 0-90: the exact integral of the
     * piecewise-linear-in-C interpolant is 4 * (a+b)/2 * pi/4 + ... times (1 - cos 90). */
    double h2[] = {0, 45, 90}, v2[] = {100, 200, 400};
    synth(buf, sizeof buf, h2, v2, 3, 90, 10);
    CHECK(parse(buf, &t, &d) == LUX_OK);
    CHECK_REL(ies_flux(&t), 4 * ((100 + 200) / 2.0 + (200 + 400) / 2.0) * (PI / 4), 1e-12);
    CHECK_NEAR(ies_candela(&t, 30, 22.5), 150, 1e-9);
    CHECK_NEAR(ies_candela(&t, 30, 180 - 22.5), 150, 1e-9);
    CHECK_NEAR(ies_candela(&t, 30, 180 + 22.5), 150, 1e-9);
    CHECK_NEAR(ies_candela(&t, 30, -22.5), 150, 1e-9);
    CHECK_NEAR(ies_candela(&t, 30, 270), 400, 1e-9);
    CHECK(ies_candela(&t, 95, 0) == 0.0); /* nothing above the table */
    /* Bilateral 0-180, planes 0/90/180. */
    double h3[] = {0, 90, 180}, v3[] = {100, 300, 50};
    synth(buf, sizeof buf, h3, v3, 3, 180, 13);
    CHECK(parse(buf, &t, &d) == LUX_OK);
    CHECK_REL(ies_flux(&t), 2 * 2 * ((100 + 300) / 2.0 + (300 + 50) / 2.0) * (PI / 2), 1e-12);
    CHECK_NEAR(ies_candela(&t, 60, 270), 300, 1e-9);
    CHECK_NEAR(ies_candela(&t, 60, 315), 200, 1e-9); /* mirror of 45 */
    CHECK_NEAR(ies_candela(&t, 60, 135), 175, 1e-9);
    /* 90-270, mirrored about the 90-270 plane: C -> 180 - C. */
    double h4[] = {90, 180, 270}, v4[] = {100, 300, 50};
    synth(buf, sizeof buf, h4, v4, 3, 180, 13);
    CHECK(parse(buf, &t, &d) == LUX_OK);
    CHECK_REL(ies_flux(&t), 2 * 2 * ((100 + 300) / 2.0 + (300 + 50) / 2.0) * (PI / 2), 1e-12);
    CHECK_NEAR(ies_candela(&t, 10, 0), 300, 1e-9);
    CHECK_NEAR(ies_candela(&t, 10, 45), 200, 1e-9);  /* = C 135 */
    CHECK_NEAR(ies_candela(&t, 10, 315), 175, 1e-9); /* = C 225 */
    /* Full 0-360. */
    double h5[] = {0, 90, 180, 270, 360}, v5[] = {100, 200, 300, 400, 100};
    synth(buf, sizeof buf, h5, v5, 5, 180, 7);
    CHECK(parse(buf, &t, &d) == LUX_OK);
    CHECK_REL(ies_flux(&t), 2 * (150 + 250 + 350 + 250) * (PI / 2), 1e-12);
    CHECK_NEAR(ies_candela(&t, 10, -90), 400, 1e-9);
    CHECK_NEAR(ies_candela(&t, 10, 315), 250, 1e-9);
    CHECK_NEAR(ies_candela(&t, 10, 720 + 45), 150, 1e-9);
    /* 0-x wrapping: planes 0/120/240, the last segment back to plane 0 at 360. */
    double h6[] = {0, 120, 240}, v6[] = {100, 400, 700};
    synth(buf, sizeof buf, h6, v6, 3, 180, 7);
    CHECK(parse(buf, &t, &d) == LUX_OK);
    CHECK_REL(ies_flux(&t), 2 * (250 + 550 + 400) * (2 * PI / 3), 1e-12);
    CHECK_NEAR(ies_candela(&t, 10, 300), 400, 1e-9);
    CHECK_NEAR(ies_candela(&t, 10, -30), 250, 1e-9);
    /* Gamma interpolation: a row linear in gamma is reproduced between nodes. */
    const char *lin = "IESNA:LM-63-2002\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 0\n"
                      "0 45 90\n0\n100 55 10\n";
    CHECK(parse(lin, &t, &d) == LUX_OK);
    CHECK_NEAR(ies_candela(&t, 22.5, 0), 77.5, 1e-12);
    CHECK_NEAR(ies_candela(&t, 67.5, 33), 32.5, 1e-12);
    CHECK(t.lumens_lamp == -1.0);
    /* Zonal rule by hand for that row: zones (1 - cos45)(100+55)/2 + (cos45)(55+10)/2,
     * each times 2 pi. */
    double c45 = cos(PI / 4);
    CHECK_REL(ies_flux(&t), 2 * PI * ((1 - c45) * 77.5 + c45 * 32.5), 1e-12);
}

TEST(tokenising_and_factors)
{
    lux_ies a, b;
    lux_diag d;
    static double cda[64], cdb[64];
    /* The plain form. */
    const char *plain = "IESNA:LM-63-2002\n[TEST] plain\nTILT=NONE\n"
                        "2 500 2.0 3 2 1 1 1 2 0.5\n0.9 0.95 12\n"
                        "0 45 90\n0 90\n10 20.5 0.25\n40 50 60\n";
    memset(&a, 0, sizeof a);
    a.cd = cda;
    a.cd_cap = 64;
    CHECK(ies_parse(plain, strlen(plain), &a, &d) == LUX_OK);
    double k = 2.0 * 0.9 * 0.95; /* multiplier x ballast x ballast-lamp */
    CHECK_NEAR(a.cd[1], 20.5 * k, 1e-12);
    CHECK_NEAR(a.cd[2], 0.25 * k, 1e-12);
    CHECK_NEAR(a.cd[5], 60 * k, 1e-12);
    CHECK_NEAR(a.lumens_lamp, 1000, 1e-12);
    CHECK_NEAR(a.length, 2 * 0.3048, 1e-12);
    /* The same numbers with CRLF, [MORE] lines, commas, leading dots, trailing blanks,
     * tabs, an exponent, lists wrapped mid-row, a ^Z at the end, no version line. */
    const char *messy = "Some Maker  BY: X/1986\r\n[MORE] not really a keyword\r\n"
                        "free text line TILT=INCLUDE inside text is not the TILT line\r\n"
                        "  TILT = NONE  \r\n2,500 2.0\t3 2 1\r\n 1 1 2 .5 \r\n"
                        ".9 .95 12 \r\n0 45\r\n 90 0\r\n90 10 2.05e1 \r\n.25 40\r\n"
                        "50 +6e1 \r\n\x1a";
    memset(&b, 0, sizeof b);
    b.cd = cdb;
    b.cd_cap = 64;
    lux_status s = ies_parse(messy, strlen(messy), &b, &d);
    if (s != LUX_OK)
        fprintf(stderr, "messy:%d: %s\n", d.line, d.msg);
    CHECK(s == LUX_OK);
    CHECK_EQ_INT(b.nv, 3);
    CHECK_EQ_INT(b.nh, 2);
    for (int i = 0; i < 6; i++)
        CHECK_NEAR(b.cd[i], a.cd[i], 1e-12);
    CHECK_NEAR(b.height, 0.5 * 0.3048, 1e-12);
    /* LM-63-2019: the second factor is the file generation type, not a photometric one. */
    const char *v2019 = "IES:LM-63-2019\n[TEST] x\n[MANUFAC] y\nTILT=NONE\n"
                        "1 -1 1 2 1 1 2 0 0 0\n1 1.10100 5\n0 90\n0\n100 0\n";
    CHECK(parse(v2019, &a, &d) == LUX_OK);
    CHECK_NEAR(a.cd[0], 100, 1e-12);
    const char *v95 = "IESNA95\nTILT=NONE\n1 -1 1 2 1 1 2 0 0 0\n1 1.1 5\n0 90\n0\n100 0\n";
    CHECK(parse(v95, &a, &d) == LUX_OK);
    CHECK_NEAR(a.cd[0], 110, 1e-12);
}

/* Each of these must be refused with EFORMAT (or ERANGE where said), on the named line,
 * with a message containing the given words. */
TEST(malformed_inputs)
{
    const char *H = "IESNA:LM-63-2002\n[TEST] t\nTILT=NONE\n";
    const struct {
        const char *body, *says;
        int line;
        lux_status s;
    } cases[] = {
        {"1 -1 1 3 1 1 2 0 0 0\n1 1 0\n0 45 45\n0\n1 2 3\n", "do not increase", 6, LUX_EFORMAT},
        {"1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n10\n1 2\n", "horizontal angles", 7, LUX_EFORMAT},
        {"1 -1 1 2 2 1 2 0 0 0\n1 1 0\n0 90\n0 120\n1 2 3 4\n", "0-180", 7, LUX_EFORMAT},
        {"1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 2 3 4\n", "do not match", 8, LUX_EFORMAT},
        {"1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 nan\n", "not a number", 8, LUX_EFORMAT},
        {"1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 inf\n", "not a number", 8, LUX_EFORMAT},
        {"1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 0x10\n", "not a number", 8, LUX_EFORMAT},
        {"1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 -2\n", "negative", 8, LUX_EFORMAT},
        {"1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1\n", "file ends", 8, LUX_EFORMAT},
        {"1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 190\n0\n1 2\n", "outside", 6, LUX_EFORMAT},
        {"1 -1 1 2 1 4 2 0 0 0\n1 1 0\n0 90\n0\n1 2\n", "not 1, 2 or 3", 4, LUX_EFORMAT},
        {"1 -1 1 2 2 2 2 0 0 0\n1 1 0\n0 90\n-45 90\n1 2 3 4\n", "start at", 7, LUX_EFORMAT},
        {"1 -1 1 2 1 1 3 0 0 0\n1 1 0\n0 90\n0\n1 2\n", "units type", 4, LUX_EFORMAT},
        {"1 -1 1 2.5 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 2\n", "whole number", 4, LUX_EFORMAT},
        {"1 -1 1 722 1 1 2 0 0 0\n1 1 0\n", "more than", 4, LUX_ERANGE},
        {"1 -1 1 700 700 1 2 0 0 0\n1 1 0\n", "does not fit", 5, LUX_ERANGE},
        {"1 -1 0 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 2\n", "positive", 4, LUX_EFORMAT},
        {"1 -5 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n1 2\n", "lumens", 4, LUX_EFORMAT},
        {"1 -1 1 1 1 1 2 0 0 0\n1 1 0\n0\n0\n1\n", "at least 2", 4, LUX_EFORMAT},
    };
    char buf[512];
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        snprintf(buf, sizeof buf, "%s%s", H, cases[i].body);
        lux_ies t;
        lux_diag d;
        lux_status s = parse(buf, &t, &d);
        if (s != cases[i].s || strstr(d.msg, cases[i].says) == NULL || d.line != cases[i].line)
            fprintf(stderr, "case %zu: status %d line %d: %s\n", i, (int)s, d.line, d.msg);
        CHECK(s == cases[i].s);
        CHECK(strstr(d.msg, cases[i].says) != NULL);
        CHECK_EQ_INT(d.line, cases[i].line);
    }
    lux_ies t;
    lux_diag d;
    CHECK(parse("IESNA:LM-63-2002\nTILT=lamp.tlt\n1 -1 1\n", &t, &d) == LUX_EFORMAT);
    CHECK(strstr(d.msg, "separate file") != NULL);
    CHECK(strstr(d.msg, "not supported") != NULL && d.line == 2);
    CHECK(parse("IESNA:LM-63-2002\n[TEST] x\n", &t, &d) == LUX_EFORMAT);
    CHECK(strstr(d.msg, "TILT") != NULL);
    CHECK(parse("", &t, &d) == LUX_EFORMAT);
}

static uint64_t rng = 88172645463325252ull;
static uint64_t next_rand(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

/* Parse an exact-size heap copy (so ASan sees any read past the end); must not crash. */
static int parse_copy(const char *text, size_t len)
{
    char *copy = malloc(len ? len : 1);
    memcpy(copy, text, len);
    lux_ies t;
    lux_diag d;
    memset(&t, 0, sizeof t);
    t.cd = cdbuf;
    t.cd_cap = sizeof cdbuf / sizeof cdbuf[0];
    lux_status s = ies_parse(copy, len, &t, &d);
    int ok = s == LUX_OK || ((s == LUX_EFORMAT || s == LUX_ERANGE) && d.msg[0] != '\0');
    if (s == LUX_OK) /* a success must be a usable table */
        ok = ok && t.nv >= 2 && t.nh >= 1 && isfinite(ies_flux(&t)) && ies_peak(&t) >= 0;
    free(copy);
    return ok;
}

TEST(fuzz_truncations_and_mutations)
{
    char path[4096];
    const char *p = shared_file("examp1.ies", path, sizeof path);
    char *text = NULL;
    size_t len = 0;
    if (p != NULL) {
        FILE *f = fopen(p, "rb");
        text = malloc(1 << 16);
        len = fread(text, 1, 1 << 16, f);
        fclose(f);
    } else { /* still fuzz without ../shared, on a synthetic file */
        static const double h[] = {0, 45, 90}, v[] = {100, 200, 400};
        text = malloc(8192);
        synth(text, 8192, h, v, 3, 90, 10);
        len = strlen(text);
    }
    int bad = 0;
    for (size_t cut = 0; cut <= len; cut += 1 + cut / 50)
        bad += !parse_copy(text, cut);
    char *m = malloc(len);
    const char junk[] = "0123456789.-+eE ,\n\r\tTILT=NONE[]x\x1a\0\xff";
    for (int round = 0; round < 2000; round++) {
        memcpy(m, text, len);
        int edits = 1 + (int)(next_rand() % 4);
        for (int e = 0; e < edits; e++)
            m[next_rand() % len] = junk[next_rand() % (sizeof junk - 1)];
        size_t cut = round % 3 == 0 ? (size_t)(next_rand() % (len + 1)) : len;
        bad += !parse_copy(m, cut);
    }
    CHECK_EQ_INT(bad, 0);
    CHECK(parse_copy(text, len)); /* the intact file parses */
    free(m);
    free(text);
}

/* The value of a header keyword such as "[_FLUX]" in a file, or NAN. */
static double keyword(const char *text, const char *key)
{
    const char *k = strstr(text, key);
    return k ? strtod(k + strlen(key), NULL) : NAN;
}

/* The sample files under scenes/ies were generated by tools/mkies.py from analytic
 * distributions whose exact integral is the [_FLUX] keyword: the table's zonal flux must
 * reproduce it, the table's half-peak and tenth-peak angles the declared beam and field. */
TEST(sample_files)
{
    const char *root = getenv("LUX_ROOT");
    char dir[4096], path[4096 + 260];
    snprintf(dir, sizeof dir, "%s/scenes/ies", root ? root : ".");
    DIR *dp = opendir(dir);
    CHECK(dp != NULL);
    if (dp == NULL)
        return;
    int files = 0;
    struct dirent *e;
    while ((e = readdir(dp)) != NULL) {
        size_t n = strlen(e->d_name);
        if (n < 4 || strcmp(e->d_name + n - 4, ".ies") != 0)
            continue;
        files++;
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        FILE *f = fopen(path, "rb");
        static char text[1 << 17];
        size_t len = f ? fread(text, 1, sizeof text - 1, f) : 0;
        if (f)
            fclose(f);
        text[len] = '\0';
        lux_ies t;
        lux_diag d;
        lux_status s = ies_load(path, &t, &d);
        if (s != LUX_OK)
            fprintf(stderr, "%s:%d: %s\n", path, d.line, d.msg);
        CHECK(s == LUX_OK);
        if (s != LUX_OK)
            continue;
        CHECK(strstr(text, "IESNA:LM-63-2002") == text);
        CHECK(strstr(text, "[MANUFAC] luxpaint sample data") != NULL);
        CHECK(strstr(text, "[LUMCAT]") && strstr(text, "[LUMINAIRE]") && strstr(text, "[LAMP]"));
        CHECK(t.lumens_lamp == -1.0); /* absolute photometry, all of them */
        double flux = keyword(text, "[_FLUX]"), peak = keyword(text, "[_PEAK]");
        CHECK_REL(ies_flux(&t), flux, 5e-3);
        CHECK_REL(ies_peak(&t), peak, 1e-2);
        double beam = keyword(text, "[_BEAM]"), field = keyword(text, "[_FIELD]");
        if (!isnan(beam)) {
            double pk = ies_candela(&t, 0, 0);
            CHECK_REL(ies_candela(&t, beam / 2, 0), 0.5 * pk, 1e-2);
            CHECK_REL(ies_candela(&t, field / 2, 0), 0.1 * pk, 2e-2);
        } else { /* the asymmetric one: more light towards C0 than towards C180 */
            CHECK(ies_candela(&t, 40, 0) > 3 * ies_candela(&t, 40, 180));
            CHECK_REL(ies_candela(&t, 40, 90), ies_candela(&t, 40, 270), 1e-12);
        }
        fprintf(stderr, "  %s: peak %.0f cd, zonal flux %.1f lm, intended %.0f lm\n",
                e->d_name, ies_peak(&t), ies_flux(&t), flux);
        ies_free(&t);
    }
    closedir(dp);
    CHECK(files >= 5);
}

/* Real files as they are found: a 1986 file (display.ies) with trailing bytes, a DOS
 * end-of-file mark, a stray line or one blank value after the table is the same table with
 * a warning naming the line; two more numbers make the counts ambiguous: refused. */
static lux_status load_with_tail(const char *path, const char *tail, lux_ies *t, lux_diag *d)
{
    FILE *f = fopen(path, "rb");
    static char text[1 << 16];
    size_t n = f ? fread(text, 1, sizeof text - 64, f) : 0;
    if (f)
        fclose(f);
    size_t k = strlen(tail);
    memcpy(text + n, tail, k);
    memset(t, 0, sizeof *t);
    memset(d, 0, sizeof *d);
    t->cd = cdbuf;
    t->cd_cap = sizeof cdbuf / sizeof cdbuf[0];
    return ies_parse(text, n + k, t, d);
}

TEST(trailing_bytes_real_1986)
{
    char path[4096];
    if (shared_file("display.ies", path, sizeof path) == NULL)
        SKIP("../shared/photometry absent");
    lux_ies t;
    lux_diag d;
    int lines = 1; /* the last line's number */
    FILE *f = fopen(path, "rb");
    for (int ch; (ch = fgetc(f)) != EOF;)
        lines += ch == '\n';
    fclose(f);
    const struct {
        const char *tail;
        int warns, line; /* line of the warning (0: none), relative to the file's end */
    } ok[] = {
        {"\x1a", 0, 0},
        {"\r\n\x1a garbage after the end-of-file mark 1 2 3", 0, 0},
        {"\r\nEND OF FILE\r\n", 1, 1},
        {"\r\n0\r\n", 1, 1},
        {",\r\n\r\n", 0, 0},
    };
    for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++) {
        lux_status s = load_with_tail(path, ok[i].tail, &t, &d);
        CHECK(s == LUX_OK);
        if (s != LUX_OK) {
            fprintf(stderr, "tail %zu: %d: %s\n", i, d.line, d.msg);
            continue;
        }
        CHECK_REL(ies_flux(&t), 4069.75, 1e-5);
        CHECK_REL(ies_peak(&t), 56580, 1e-9);
        CHECK_EQ_INT(t.warning[0] != '\0', ok[i].warns);
        if (ok[i].warns) {
            CHECK_EQ_INT(t.warning_line, lines + ok[i].line);
            fprintf(stderr, "  (expected) display.ies:%d: warning: %s\n", t.warning_line,
                    t.warning);
        }
    }
    CHECK(load_with_tail(path, "\r\n12 13\r\n", &t, &d) == LUX_EFORMAT);
    CHECK(strstr(d.msg, "do not match") != NULL);
    CHECK_EQ_INT(d.line, lines + 1);
}

/* Types B and A: a constant intensity over the front hemisphere (v, h in -90..90) is 2 pi I
 * exactly under the sine-zone rule; a table mirrored from h = 0 is the same; lookups at a
 * direction follow the axes of ies.h (B: pole along C0; A: pole along C90). */
TEST(types_b_and_a)
{
    for (int type = 2; type <= 3; type++) {
        char buf[4096];
        int k = snprintf(buf, sizeof buf, "IESNA91\nTILT=NONE\n1 -1 1 5 5 %d 2 0 0 0\n1 1 0\n"
                         "-90 -45 0 45 90\n-90 -45 0 45 90\n", type);
        for (int i = 0; i < 25; i++)
            k += snprintf(buf + k, sizeof buf - (size_t)k, "300 ");
        lux_ies t;
        lux_diag d;
        CHECK(parse(buf, &t, &d) == LUX_OK);
        CHECK_EQ_INT(t.ptype, type);
        CHECK_REL(ies_flux(&t), 2 * PI * 300, 1e-12);
        CHECK_NEAR(ies_candela(&t, 60, 33), 300, 1e-9);
        CHECK(ies_candela(&t, 120, 33) == 0.0); /* behind the luminaire */
        /* mirrored in h, and a ramp in v (B) / h (A) to check which axis is which */
        k = snprintf(buf, sizeof buf, "IESNA:LM-63-1995\nTILT=NONE\n1 -1 1 3 2 %d 2 0 0 0\n"
                     "1 1 0\n-90 0 90\n0 90\n100 200 300 100 200 300\n", type);
        CHECK(parse(buf, &t, &d) == LUX_OK);
        CHECK_REL(ies_flux(&t), 2 * PI * 200, 1e-12); /* mean of a linear ramp over v */
        /* type B: v tilts towards C90, so (gamma 30, C 90) is v = 30: 200 + 100/3;
         * type A: v is the elevation towards C90 too. At C 0 (towards the pole for B), v = 0. */
        CHECK_NEAR(ies_candela(&t, 30, 90), 200 + 100.0 / 3, 1e-9);
        CHECK_NEAR(ies_candela(&t, 30, 0), 200, 1e-9);
        CHECK_NEAR(ies_candela(&t, 30, 180), 200, 1e-9); /* mirrored h */
    }
}

/* TILT=INCLUDE: the table is read and checked; 1991 and 1986 headers; a truncated tilt
 * table is refused on its line. */
TEST(tilt_include_and_headers)
{
    lux_ies t;
    lux_diag d;
    const char *inc = "IESNA:LM-63-1991\n[TEST] x\nTILT=INCLUDE\n1\n4\n0 45 90 180\n"
                      "1 .9 .8 1\n1 1000 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n100 50\n";
    CHECK(parse(inc, &t, &d) == LUX_OK);
    CHECK_EQ_INT(t.tilt_n, 4);
    CHECK_NEAR(t.cd[1], 50, 1e-12);
    const char *bad = "IESNA:LM-63-2002\nTILT=INCLUDE\n1\n4\n0 45 90 180\n1 .9\n";
    CHECK(parse(bad, &t, &d) == LUX_EFORMAT);
    CHECK(strstr(d.msg, "TILT multiplying factor") != NULL);
    const char *geom = "IESNA:LM-63-2002\nTILT=INCLUDE\n7\n";
    CHECK(parse(geom, &t, &d) == LUX_EFORMAT && d.line == 3);
    const char *y86 = "ACME LIGHTING 1986\nTILT=NONE\n1 1000 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n"
                      "100 50\n";
    CHECK(parse(y86, &t, &d) == LUX_OK);
    CHECK_EQ_INT(t.format, IES_FORMAT_LM63);
    CHECK_NEAR(t.stated_lm, 1000, 1e-12);
}

int main(void)
{
    RUN(real_files_peak_and_flux);
    RUN(real_files_refused);
    RUN(symmetries);
    RUN(tokenising_and_factors);
    RUN(malformed_inputs);
    RUN(fuzz_truncations_and_mutations);
    RUN(sample_files);
    RUN(trailing_bytes_real_1986);
    RUN(types_b_and_a);
    RUN(tilt_include_and_headers);
    return TEST_DONE();
}
