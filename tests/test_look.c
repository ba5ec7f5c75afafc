/* config/look: levels round-trip exactly; every kind of bad line is refused with its line. */
#include "harness.h"
#include "../config/look.h"

#include <unistd.h>

static lux_luminaire lum[3];
static lux_venue v;
static char path[512];

static void setup(void)
{
    memset(&v, 0, sizeof v);
    snprintf(v.name, sizeof v.name, "Black box");
    for (int j = 0; j < 3; j++)
        snprintf(lum[j].name, sizeof lum[j].name, "FOH%d", j + 1);
    v.nlum = 3;
    v.lum = lum;
    const char *t = getenv("LUX_TMP");
    snprintf(path, sizeof path, "%s/look.%ld.ini", t ? t : "/tmp", (long)getpid());
}

static void put(const char *text)
{
    FILE *f = fopen(path, "w");
    fputs(text, f);
    fclose(f);
}

TEST(round_trip_exact)
{
    setup();
    double in[3] = {0.1 + 0.2, 1.0 / 3.0, 0.0}, out[3] = {-1, -1, -1};
    lux_diag d = {0};
    CHECK(look_write(path, &v, in, &d) == LUX_OK);
    CHECK(look_read(path, &v, out, &d) == LUX_OK);
    for (int j = 0; j < 3; j++)
        CHECK(out[j] == in[j]);
    double bad[3] = {0.5, 1.5, 0};
    CHECK(look_write(path, &v, bad, &d) == LUX_EINVAL);
    CHECK(look_read(path, &v, out, &d) == LUX_OK); /* the old file is untouched */
    CHECK(out[0] == in[0]);
    unlink(path);
}

TEST(unnamed_get_zero)
{
    setup();
    put("[look]\nFOH2 = 0.75 ; comment\n");
    double out[3] = {9, 9, 9};
    lux_diag d = {0};
    CHECK(look_read(path, &v, out, &d) == LUX_OK);
    CHECK(out[0] == 0 && out[1] == 0.75 && out[2] == 0);
    unlink(path);
}

static void expect_bad(const char *text, int line, const char *needle)
{
    put(text);
    double out[3];
    lux_diag d = {0};
    CHECK(look_read(path, &v, out, &d) == LUX_EFORMAT);
    CHECK_EQ_INT(d.line, line);
    if (strstr(d.msg, needle) == NULL) {
        fprintf(stderr, "message '%s' lacks '%s'\n", d.msg, needle);
        CHECK(0);
    }
}

TEST(bad_lines)
{
    setup();
    expect_bad("[look]\nFOH1 = 0.5\nFOH9 = 0.5\n", 3, "unknown luminaire 'FOH9'");
    expect_bad("[look]\nFOH1 = 1.5\n", 2, "not a number in [0, 1]");
    expect_bad("[look]\nFOH1 = nan\n", 2, "not a number");
    expect_bad("[look]\nFOH1 = -0.1\n", 2, "not a number");
    expect_bad("[look]\nFOH1 = 0.5\nFOH1 = 0.6\n", 3, "twice");
    expect_bad("[meta]\nvenue = Gallery\n[look]\nFOH1 = 1\n", 2, "not 'Black box'");
    expect_bad("[looks]\nFOH1 = 1\n", 2, "unknown section");
    expect_bad("[look]\nthis is not ini\n", 2, "not an INI line");
    expect_bad("; empty\n", 1, "no [look]");
    double out[3];
    lux_diag d = {0};
    CHECK(look_read("/nonexistent/look.ini", &v, out, &d) == LUX_ENOENT);
    unlink(path);
}

int main(void)
{
    RUN(round_trip_exact);
    RUN(unnamed_get_zero);
    RUN(bad_lines);
    return TEST_DONE();
}
