/* venue.ini parsing: defaults, derived values (aim point -> unit direction, colour
 * normalised to luminance 1, area panel photometry), patch defaults, and refusals with the
 * line of the problem. */
#include "harness.h"

#include "../config/venue_ini.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static vcfg_material mats[8];
static vcfg_luminaire lums[8];
static lux_view views[4];

static lux_status parse(const char *text, venue_cfg *c, lux_diag *d)
{
    venue_cfg_init(c, mats, 8, lums, 8, views, 4);
    memset(d, 0, sizeof *d);
    return venue_ini_parse(text, c, d);
}

TEST(defaults_and_derived_values)
{
    venue_cfg c;
    lux_diag d;
    lux_status s = parse("[venue]\nmodel = m.obj\nunit = cm\nup = z\n"
                         "[luminaire A]\ntype = spot\nposition = 0, 0, 3\naim = 3, 4, 3\n"
                         "intensity = 500\nbeam = 20\ncolor = 2, 1, 0.5\n"
                         "[luminaire B]\ntype = area\nposition = 0, 0, 2.9\nsize = 0.5, 2\n"
                         "luminance = 100 ; cd/m2\n"
                         "[view v]\neye = 0, -5, 1.7\ntarget = 0, 0, 1\n",
                         &c, &d);
    CHECK_EQ_INT(s, LUX_OK);
    if (s != LUX_OK) {
        fprintf(stderr, "line %d: %s\n", d.line, d.msg);
        return;
    }
    CHECK_NEAR(c.unit_m, 0.01, 1e-12);
    CHECK_EQ_INT(c.up, 2);
    CHECK_EQ_INT(c.memory, 64u << 20);
    CHECK_NEAR(c.spacing, 0.25, 0);
    CHECK_EQ_INT(c.rays, 1000);
    CHECK_EQ_INT(c.bounces, -1);
    CHECK_EQ_INT(c.nlums, 2);
    const lux_luminaire *a = &c.lums[0].l, *b = &c.lums[1].l;
    CHECK_NEAR(a->aim[0], 0.6, 1e-6); /* (3, 4, 0) / 5 */
    CHECK_NEAR(a->aim[1], 0.8, 1e-6);
    CHECK_NEAR(a->aim[2], 0.0, 1e-6);
    CHECK_NEAR(a->field_deg, 30.0, 1e-5); /* 1.5 beam */
    double y = 0.2126 * a->color[0] + 0.7152 * a->color[1] + 0.0722 * a->color[2];
    CHECK_NEAR(y, 1.0, 1e-6);
    CHECK_NEAR(a->color[0] / a->color[1], 2.0, 1e-6);
    /* patch defaults: unit 1, register = index, linear, 10000 */
    CHECK_EQ_INT(a->unit_id, 1);
    CHECK_EQ_INT(a->reg, 0);
    CHECK_EQ_INT(b->reg, 1);
    CHECK_EQ_INT(b->curve, LUX_CURVE_LINEAR);
    CHECK_EQ_INT(b->scale, 10000);
    CHECK_EQ_INT(a->candidate_set, -1);
    /* area: default aim is down the up axis; peak = L A, flux = pi L A */
    CHECK_NEAR(b->aim[2], -1.0, 0);
    CHECK_NEAR(b->peak_cd, 100.0, 1e-4);
    CHECK_NEAR(b->flux_lm, M_PI * 100.0, 1e-3);
    CHECK_EQ_INT(b->color[0] == 1.0f && b->color[1] == 1.0f && b->color[2] == 1.0f, 1);
    CHECK_EQ_INT(c.nviews, 1);
    CHECK_NEAR(c.views[0].fov_deg, 50.0, 0);
}

/* Every dimmer law the push engine knows can be named in venue.ini. */
TEST(dimmer_laws_by_name)
{
    static const char *const names[] = {"linear", "square", "scurve", "invsquare"};
    static const uint32_t ids[] = {LUX_CURVE_LINEAR, LUX_CURVE_SQUARE, LUX_CURVE_SCURVE,
                                   LUX_CURVE_INVSQUARE};
    for (int k = 0; k < 4; k++) {
        char text[256];
        snprintf(text, sizeof text,
                 "[venue]\nmodel = m.obj\n[luminaire A]\ntype = isotropic\n"
                 "position = 0, 1, 0\nintensity = 10\ncurve = %s\n", names[k]);
        venue_cfg c;
        lux_diag d;
        CHECK_EQ_INT(parse(text, &c, &d), LUX_OK);
        CHECK_EQ_INT(c.lums[0].l.curve, ids[k]);
    }
    venue_cfg c;
    lux_diag d;
    lux_status s = parse("[venue]\nmodel = m.obj\n[luminaire A]\ntype = isotropic\n"
                         "position = 0, 1, 0\nintensity = 10\ncurve = cubic\n", &c, &d);
    CHECK_EQ_INT(lux_exit_code(s), LUX_EXIT_INPUT);
    CHECK_EQ_INT(d.line, 7);
}

/* Each bad file gives its status and the line of the problem. */
TEST(refusals_name_the_line)
{
    static const struct {
        const char *text;
        int line;
        const char *msg;
    } cases[] = {
        {"[venue]\nmodel = m.obj\n[material x]\nreflectance = 0.995\n", 4, "outside [0, 0.99]"},
        {"[venue]\nmodel = m.obj\n[material x]\nreflectance = -0.1, 0.2, 0.3\n", 4, "outside"},
        {"[venue]\nmodel = m.obj\ncolour = 1\n", 3, "unknown key 'colour'"},
        {"[venue]\nmodel = m.obj\n\n[stage]\nx = 1\n", 4, "unknown section [stage]"},
        {"[venue]\nmodel = m.obj\n[candidates c]\nspacing = 1\n", 3, "not read here"},
        {"[venue]\nmodel = m.obj\nunit = furlong\n", 3, "expected m, cm"},
        {"[venue]\nmodel = m.obj\n[bake]\nrays = 10x\n", 4, "rays"},
        {"[venue]\nmodel = m.obj\n[bake]\nspacing = nan\n", 4, "spacing"},
        {"[venue]\nmodel = m.obj\n[luminaire a]\ntype = spot\nposition = 0,0,0\n"
         "intensity = 1\n", 3, "spot needs beam"},
        {"[venue]\nmodel = m.obj\n[luminaire a]\ntype = isotropic\nposition = 0,0,0\n"
         "intensity = 1\nbeam = 20\n", 3, "beam does not apply"},
        {"[venue]\nmodel = m.obj\n[luminaire a]\ntype = lambertian\nposition = 0,0,0\n"
         "intensity = 1\naim = 0,0,0\n", 3, "aim point equals"},
        {"[venue]\nmodel = m.obj\n[luminaire a]\ntype = isotropic\nposition = 0,0,0\n"
         "intensity = 1\n[luminaire a]\ntype = isotropic\n", 7, "given twice"},
        {"[venue]\nmodel = m.obj\n[luminaire a]\ntype = isotropic\nposition = 0,0,0\n"
         "intensity = 1\nregister = 70000\n", 7, "register"},
        {"[venue]\nmodel = m.obj\nmodel = n.obj\n", 3, "given twice"},
        {"[venue]\nname = x\n", 0, "model = is required"},
        {"[venue]\nmodel = m.obj\nthis line has no equals sign\n", 3, "key = value"},
        {"[venue]\nmodel = m.obj\n[lights]\n", 3, "unknown section [lights]"},
        {"[venue]\nmodel = m.obj\n[candidates c]\n", 3, "[candidates] section without keys"},
        {"[venue]\nmodel = m.obj\n[view v]\neye = 0,0,0\n", 3, "needs eye and target"},
        {"[venue]\nmodel = m.obj\n[material x]\nsides = 3\n", 4, "expected 1, 2 or auto"},
        {"[venue]\nmodel = m.obj\nemissive = yes\n", 3, "per_object, per_material or off"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        venue_cfg c;
        lux_diag d;
        lux_status s = parse(cases[i].text, &c, &d);
        CHECK(s == LUX_EINVAL || s == LUX_EFORMAT);
        if (cases[i].line > 0)
            CHECK_EQ_INT(d.line, cases[i].line);
        if (strstr(d.msg, cases[i].msg) == NULL) {
            th_failed_checks++;
            fprintf(stderr, "case %zu: message '%s' lacks '%s'\n", i, d.msg, cases[i].msg);
        }
    }
}

/* sides = and emissive = as DESIGN.md's round 2 contracts name them */
TEST(sides_and_emissive)
{
    venue_cfg c;
    lux_diag d;
    CHECK_EQ_INT(parse("[venue]\nmodel = m.obj\nemissive = per_material\n[material a]\n"
                       "sides = 2\n[material b]\nreflectance = 0.5\nsides = auto\n"
                       "[material c]\nsides = 1\nreflectance = 0.2\n", &c, &d), LUX_OK);
    CHECK_EQ_INT(c.emissive, VCFG_EMIT_PER_MATERIAL);
    CHECK_EQ_INT(c.nmats, 3);
    CHECK_EQ_INT(c.mats[0].sides, 2);
    CHECK(c.mats[0].rho[0] < 0); /* no reflectance: the model's stays */
    CHECK_EQ_INT(c.mats[1].sides, 0);
    CHECK_EQ_INT(c.mats[2].sides, 1);
    CHECK_NEAR(c.mats[2].rho[1], 0.2, 1e-6);
    CHECK_EQ_INT(parse("[venue]\nmodel = m.obj\nemissive = luminaires\n", &c, &d), LUX_OK);
    CHECK_EQ_INT(c.emissive, VCFG_EMIT_PER_OBJECT);
    CHECK_EQ_INT(parse("[venue]\nmodel = m.obj\n", &c, &d), LUX_OK);
    CHECK_EQ_INT(c.emissive, VCFG_EMIT_OFF);
}

TEST(missing_file)
{
    venue_cfg c;
    lux_diag d;
    venue_cfg_init(&c, mats, 8, lums, 8, views, 4);
    CHECK_EQ_INT(venue_ini_load("/nonexistent/venue.ini", &c, &d), LUX_ENOENT);
}

/* Issue 18's keys: photometry = beside ies =, the DMX patch and its refusals. */
TEST(photometry_and_dmx_keys)
{
    venue_cfg c;
    lux_diag d;
    const char *ok = "[venue]\nmodel = m.obj\n"
                     "[luminaire P]\ntype = ies\nposition = 0,1,0\nphotometry = a.ldt\n"
                     "universe = 3\naddress = 10\naddress_fine = 11\ncurve = square\n"
                     "[luminaire Q]\ntype = ies\nposition = 0,1,0\nies = b.ies\n";
    CHECK(parse(ok, &c, &d) == LUX_OK);
    CHECK(strcmp(c.lums[0].ies, "a.ldt") == 0);
    CHECK_EQ_INT(c.lums[0].l.universe, 3);
    CHECK_EQ_INT(c.lums[0].l.address, 10);
    CHECK_EQ_INT(c.lums[0].l.address_fine, 11);
    CHECK_EQ_INT(c.lums[0].l.unit_id, 0); /* off Modbus */
    CHECK_EQ_INT(c.lums[1].l.unit_id, 1); /* the Modbus default stays */
    CHECK_EQ_INT(c.lums[1].l.universe, 0);
    const struct {
        const char *keys, *says;
    } bad[] = {
        {"type = ies\nies = a.ies\nphotometry = b.ldt\n", "give one of ies, photometry"},
        {"type = spot\nintensity = 1\nbeam = 20\nphotometry = b.ldt\n", "ies does not apply"},
        {"type = isotropic\nintensity = 1\nuniverse = 1\n", "needs both universe and address"},
        {"type = isotropic\nintensity = 1\naddress = 5\n", "needs both universe and address"},
        {"type = isotropic\nintensity = 1\nuniverse = 1\naddress = 5\naddress_fine = 5\n",
         "another slot"},
        {"type = isotropic\nintensity = 1\nuniverse = 1\naddress = 5\nregister = 2\n",
         "luminaire L: patched to both a Modbus register and a DMX address"},
        {"type = isotropic\nintensity = 1\nuniverse = 1\naddress = 513\n", "1..512"},
        {"type = isotropic\nintensity = 1\nuniverse = 0\naddress = 1\n", "universe"},
    };
    char buf[512];
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        snprintf(buf, sizeof buf, "[venue]\nmodel = m.obj\n[luminaire L]\nposition = 0,1,0\n%s",
                 bad[i].keys);
        memset(&d, 0, sizeof d);
        lux_status s = parse(buf, &c, &d);
        if (s == LUX_OK || strstr(d.msg, bad[i].says) == NULL)
            fprintf(stderr, "case %zu: %d: %s\n", i, d.line, d.msg);
        CHECK(s != LUX_OK);
        CHECK(strstr(d.msg, bad[i].says) != NULL);
        CHECK(d.line > 0);
    }
}

int main(void)
{
    RUN(defaults_and_derived_values);
    RUN(dimmer_laws_by_name);
    RUN(refusals_name_the_line);
    RUN(sides_and_emissive);
    RUN(missing_file);
    RUN(photometry_and_dmx_keys);
    return TEST_DONE();
}
