/* [candidates NAME] parsing (config/candidates.h through venue_ini_parse): the place
 * rules, spacing, aim rules and photometry as written, and refusals naming their line. */
#include "harness.h"

#include "../config/candidates.h"
#include "../config/grid_ini.h"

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

/* Point i of the long lists: distinct, with up to three decimals. */
static void point_of(int i, double p[3])
{
    p[0] = 0.125 * (i % 40);
    p[1] = 2.5 + 0.001 * i;
    p[2] = -0.5 * (i / 40);
}

/* "points = ..." with n points: one line (per_line 0) or per_line to an indented line,
 * with a blank line and an indented comment among them; some breaks after ';', some not.
 * Returns the number of lines the value spans. */
static int points_text(char *buf, size_t cap, int n, int per_line)
{
    size_t k = (size_t)snprintf(buf, cap, "points = ");
    int lines = 1;
    for (int i = 0; i < n; i++) {
        double p[3];
        point_of(i, p);
        int brk = per_line > 0 && i > 0 && i % per_line == 0;
        if (brk) {
            if (i / per_line == 2)
                k += (size_t)snprintf(buf + k, cap - k, "\n\n   ; a comment among them");
            lines += i / per_line == 2 ? 3 : 1;
            k += (size_t)snprintf(buf + k, cap - k, "%s\n    ", (i / per_line) % 2 ? ";" : "");
        } else if (i > 0) {
            k += (size_t)snprintf(buf + k, cap - k, "; ");
        }
        k += (size_t)snprintf(buf + k, cap - k, "%g,%g,%g", p[0], p[1], p[2]);
    }
    return lines;
}

static char big[128 * 1024];

/* Hundreds of points on one line and continued on indented lines: every point as
 * written, the keys after them read, and a later error still names its own line. */
TEST(hundreds_of_points_in_both_layouts)
{
    for (int per_line = 0; per_line <= 7; per_line += 7) {
        char pts[96 * 1024];
        int lines = points_text(pts, sizeof pts, 700, per_line);
        /* header 3 lines of [venue], [candidates] on line 4, points from line 5 */
        snprintf(big, sizeof big, "[venue]\nmodel = m.obj\nemissive = luminaires\n"
                                  "[candidates rig]\n%s\ntype = isotropic\nintensity = 5\n"
                                  "[material wood]\nreflectance = 2\n",
                 pts);
        venue_cfg c;
        lux_diag d;
        lux_status s = parse(big, &c, &d);
        CHECK_EQ_INT(s, LUX_EINVAL); /* the reflectance, after the list */
        CHECK_EQ_INT(d.line, 5 + lines + 3);
        CHECK(strstr(d.msg, "reflectance") != NULL);
        CHECK_EQ_INT(c.ncands, 1);
        CHECK_EQ_INT(sets[0].npoints, 700);
        int wrong = 0;
        for (int i = 0; i < sets[0].npoints && i < 700; i++) {
            double p[3];
            point_of(i, p);
            for (int a = 0; a < 3; a++)
                wrong += fabs(sets[0].pts[i][a] - p[a]) > 1e-12;
        }
        CHECK_EQ_INT(wrong, 0);
        CHECK_NEAR(sets[0].proto.l.peak_cd, 5, 0);
    }
}

/* The same read from a file (venue_ini_load) with a bad point: FILE:LINE is the key's. */
TEST(a_bad_point_in_a_long_list_names_its_line)
{
    char dir[512], path[600], pts[96 * 1024];
    th_scratch(dir, sizeof dir, "candidates");
    for (int per_line = 0; per_line <= 9; per_line += 9) {
        points_text(pts, sizeof pts, 400, per_line);
        char *mid = strstr(pts + 3000, "; ");
        if (mid != NULL)
            memcpy(mid, ";x", 2);
        snprintf(big, sizeof big, "[venue]\nmodel = m.obj\n\n[candidates rig]\n%s\n"
                                  "type = isotropic\nintensity = 5\n", pts);
        th_put(dir, "venue.ini", big);
        snprintf(path, sizeof path, "%s/venue.ini", dir);
        venue_cfg c;
        lux_diag d;
        venue_cfg_init(&c, mats, 4, lums, 4, views, 2);
        venue_cfg_set_candidates(&c, sets, 4);
        memset(&d, 0, sizeof d);
        CHECK_EQ_INT(venue_ini_load(path, &c, &d), LUX_EINVAL);
        CHECK_EQ_INT(d.line, 5);
        CHECK(strstr(d.msg, "expected points x, y, z") != NULL);
    }
    /* more points than a set holds, and a value longer than any */
    points_text(pts, sizeof pts, LUX_CAND_POINTS_MAX + 1, 0);
    snprintf(big, sizeof big, "[venue]\nmodel = m.obj\n[candidates rig]\n%s\n", pts);
    venue_cfg c;
    lux_diag d;
    CHECK_EQ_INT(parse(big, &c, &d), LUX_EINVAL);
    CHECK_EQ_INT(d.line, 4);
    CHECK(strstr(d.msg, "more than " LUX_CAND_POINTS_MAX_TEXT " points") != NULL);
    size_t k = (size_t)snprintf(big, sizeof big, "[venue]\nmodel = m.obj\n[candidates rig]\n"
                                                 "surface = ");
    while (k < LUX_VALUE_MAX + 100)
        k += (size_t)snprintf(big + k, sizeof big - k, "s%zu, ", k);
    snprintf(big + k, sizeof big - k, "\nspacing = 1\n");
    CHECK_EQ_INT(parse(big, &c, &d), LUX_EFORMAT);
    CHECK_EQ_INT(d.line, 4);
    CHECK(strstr(d.msg, "value longer than " LUX_VALUE_MAX_TEXT " bytes") != NULL);
}

/* A long surface list on one line, and continued: the names as written, breaks as ','. */
TEST(long_surface_lists)
{
    char list[8192], cont[8192], want[8192];
    size_t a = 0, b = 0, w = 0;
    for (int i = 0; i < 150; i++) {
        a += (size_t)snprintf(list + a, sizeof list - a, "%sgroup_%03d", i ? ", " : "", i);
        w += (size_t)snprintf(want + w, sizeof want - w, "%sgroup_%03d",
                              i == 0 ? "" : i % 10 == 0 ? "," : ", ", i);
        b += (size_t)snprintf(cont + b, sizeof cont - b, "%sgroup_%03d",
                              i == 0 ? "" : i % 10 == 0 ? "\n  " : ", ", i);
    }
    const char *vals[2] = {list, cont};
    for (int k = 0; k < 2; k++) {
        snprintf(big, sizeof big, "[venue]\nmodel = m.obj\n[candidates rig]\nsurface = %s\n"
                                  "spacing = 1\ntype = isotropic\nintensity = 5\n"
                                  "[grid g]\nsurface = %s\nspacing = 0.5\nbogus = 1\n",
                 vals[k], vals[k]);
        venue_cfg c;
        lux_diag d;
        static vcfg_grid grids[2];
        venue_cfg_init(&c, mats, 4, lums, 4, views, 2);
        venue_cfg_set_candidates(&c, sets, 4);
        venue_cfg_set_grids(&c, grids, 2);
        memset(&d, 0, sizeof d);
        CHECK(venue_ini_parse(big, &c, &d) != LUX_OK); /* bogus, naming its line */
        int extra = k == 1 ? 14 : 0;                    /* the continuation lines */
        CHECK_EQ_INT(d.line, 11 + 2 * extra);
        CHECK(strcmp(sets[0].surfaces, k == 0 ? list : want) == 0);
        CHECK(c.ngrids == 1 && strcmp(grids[0].surfaces, k == 0 ? list : want) == 0);
    }
}

int main(void)
{
    RUN(sets_as_written);
    RUN(refusals_name_the_line);
    RUN(hundreds_of_points_in_both_layouts);
    RUN(a_bad_point_in_a_long_list_names_its_line);
    RUN(long_surface_lists);
    return TEST_DONE();
}
