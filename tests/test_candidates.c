/* [candidates NAME] parsing (config/candidates.h through venue_ini_parse): the place
 * rules, spacing, aim rules and photometry as written, and refusals naming their line. */
#include "harness.h"

#include "../config/candidates.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static vcfg_material mats[4];
static vcfg_luminaire lums[4];
static lux_view views[2];
static vcfg_candidates sets[4];

static lux_status parse(const char *text, venue_cfg *c, lux_diag *d)
{
    venue_cfg_init(c, mats, 4, lums, 4, views, 2);
    venue_cfg_set_candidates(c, sets, 4);
    memset(d, 0, sizeof *d);
    return venue_ini_parse(text, c, d);
}

TEST(sets_as_written)
{
    venue_cfg c;
    lux_diag d;
    lux_status s = parse("[venue]\nmodel = m.obj\nemissive = luminaires\n"
                         "[candidates grid]\nsurface = ceiling, truss\nspacing = 0.5\n"
                         "type = spot\naim = down\nintensity = 3000\nbeam = 40\nmax = 400\n"
                         "watts = 150\ncolor = 1, 0.5, 0.25\n"
                         "[candidates bar]\nline = 0,1,6  10,1,6\nspacing = 2\n"
                         "type = isotropic\nflux = 1000\naim = 5, 0, 0\n"
                         "[candidates pts]\npoints = 1,2,5.8; 3,2,5.8;4,4,4\n"
                         "type = lambertian\nintensity = 10\naim = normal\n",
                         &c, &d);
    CHECK_EQ_INT(s, LUX_OK);
    if (s != LUX_OK) {
        fprintf(stderr, "line %d: %s\n", d.line, d.msg);
        return;
    }
    CHECK_EQ_INT(c.emissive, 1);
    CHECK_EQ_INT(c.ncands, 3);
    const vcfg_candidates *g = &sets[0], *b = &sets[1], *p = &sets[2];
    CHECK(strcmp(g->name, "grid") == 0 && g->line == 4);
    CHECK_EQ_INT(g->place, CAND_SURFACE);
    CHECK(strcmp(g->surfaces, "ceiling, truss") == 0);
    CHECK_NEAR(g->spacing, 0.5, 0);
    CHECK_EQ_INT(g->aim, CAND_AIM_DOWN);
    CHECK_EQ_INT(g->max, 400);
    CHECK_EQ_INT(g->proto.l.type, LUX_LUM_SPOT);
    CHECK_NEAR(g->proto.l.peak_cd, 3000, 0);
    CHECK_NEAR(g->proto.l.field_deg, 60, 1e-4); /* default field = 1.5 beam */
    CHECK_NEAR(g->proto.l.watts, 150, 0);
    CHECK_EQ_INT(g->proto.l.candidate_set, 0);
    /* colour normalised to luminance 1 as for [luminaire] */
    double y = 0.2126 * g->proto.l.color[0] + 0.7152 * g->proto.l.color[1] +
               0.0722 * g->proto.l.color[2];
    CHECK_NEAR(y, 1.0, 1e-6);
    CHECK_NEAR(g->proto.l.color[0] / g->proto.l.color[2], 4.0, 1e-5);
    CHECK_EQ_INT(b->place, CAND_LINE);
    CHECK_EQ_INT(b->npoints, 2);
    CHECK_NEAR(b->pts[0][2], 6, 0);
    CHECK_NEAR(b->pts[1][0], 10, 0);
    CHECK_EQ_INT(b->aim, CAND_AIM_POINT);
    CHECK_NEAR(b->aim_pt[0], 5, 0);
    CHECK_EQ_INT(b->proto.l.candidate_set, 1);
    CHECK_EQ_INT(p->place, CAND_POINTS);
    CHECK_EQ_INT(p->npoints, 3);
    CHECK_NEAR(p->pts[2][1], 4, 0);
    CHECK_EQ_INT(p->aim, CAND_AIM_NORMAL);
}

TEST(refusals_name_the_line)
{
    static const struct {
        const char *text;
        int line;
        const char *msg;
    } cases[] = {
        {"[candidates a]\nsurface = x\nline = 0,0,0 1,1,1\nspacing = 1\ntype = isotropic\n"
         "intensity = 1\n", 5, "give only one"},
        {"[candidates a]\nline = 0,0,0 0,0,0\nspacing = 1\n", 4, "same point"},
        {"[candidates a]\nline = 0,0,0\nspacing = 1\n", 4, "two points"},
        {"[candidates a]\npoints = 1,2\n", 4, "points x, y, z"},
        {"[candidates a]\nsurface = x\nspacing = 0\n", 5, "must be positive"},
        {"[candidates a]\nsurface = x\nspacing = -2\n", 5, "must be positive"},
        {"[candidates a]\nsurface = x\nposition = 1,2,3\n", 5, "not position"},
        {"[candidates a]\nsurface = x\nregister = 3\n", 5, "no patch"},
        {"[candidates a]\nsurface = x\nbogus = 3\n", 5, "unknown key 'bogus' in [candidates]"},
        {"[candidates a]\nsurface = x\nmax = 0\n", 5, "max"},
        {"[candidates a]\nsurface = x\naim = sideways\n", 5, "normal, down or a point"},
        {"[candidates a]\nsurface = x\ntype = spot\nintensity = 1\n", 3, "spacing = is required"},
        {"[candidates a]\nsurface = x\nspacing = 1\ntype = spot\nintensity = 1\n", 3,
         "candidates a: spot needs beam"},
        {"[candidates a]\nsurface = x\nspacing = 1\n", 3, "candidates a: missing type"},
        {"[candidates a]\npoints = 1,1,1; 2,2,2\nmax = 1\ntype = isotropic\nintensity = 1\n", 3,
         "more than max = 1"},
        {"[candidates a]\npoints = 1,1,1\ntype = isotropic\nintensity = 1\n"
         "[candidates a]\npoints = 1,1,1\n", 7, "given twice"},
        {"emissive = maybe\n", 3, "per_object, per_material or off"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char text[512];
        snprintf(text, sizeof text, "[venue]\nmodel = m.obj\n%s", cases[i].text);
        venue_cfg c;
        lux_diag d;
        lux_status s = parse(text, &c, &d);
        CHECK(s == LUX_EINVAL || s == LUX_EFORMAT);
        CHECK_EQ_INT(d.line, cases[i].line);
        if (strstr(d.msg, cases[i].msg) == NULL) {
            fprintf(stderr, "case %zu: '%s' lacks '%s'\n", i, d.msg, cases[i].msg);
            CHECK(0);
        }
    }
}

int main(void)
{
    RUN(sets_as_written);
    RUN(refusals_name_the_line);
    return TEST_DONE();
}
