/* The bake against closed-form photometry. Every scene is written by the test itself (an
 * OBJ and a venue.ini in a scratch folder) and baked through bake_venue, the same call
 * luxbake makes; E at each cache is read from S at full output. */
#include "harness.h"

#include <stdint.h>
#include <unistd.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#include "../bake/bake.h"

static char dir[512]; /* the scratch folder (bake_fixture.h) */

static void scratch(void) { th_scratch(dir, sizeof dir, "bake"); }

#include "bake_fixture.h"

/* Damage an OBJ the way exports are damaged: mode 1 flips every face, 2 flips half of them
 * (a fixed pseudo-random half), 3 duplicates every face back to back (a reversed copy).
 * Other lines are kept. */
static void damage_obj(const char *in, char *out, size_t cap, int mode)
{
    size_t n = 0;
    uint32_t x = 12345u, face = 0;
    for (const char *l = in; *l && n + 1 < cap;) {
        const char *e = strchr(l, '\n');
        size_t len = e ? (size_t)(e - l) : strlen(l);
        int a, b, c;
        if (l[0] == 'f' && sscanf(l, "f %d %d %d", &a, &b, &c) == 3) {
            x = x * 1103515245u + 12345u;
            int flip = mode == 1 || (mode == 2 && ((x >> 16) & 1));
            if (mode == 2 && face++ == 0)
                flip = 1; /* at least one of each */
            n += (size_t)snprintf(out + n, cap - n, "f %d %d %d\n", a, flip ? c : b, flip ? b : c);
            if (mode == 3)
                n += (size_t)snprintf(out + n, cap - n, "f %d %d %d\n", a, c, b);
        } else {
            n += (size_t)snprintf(out + n, cap - n, "%.*s\n", (int)len, l);
        }
        l += len + (e ? 1 : 0);
    }
}

static const char *damage_name[4] = {"clean", "every face flipped", "half flipped",
                                     "duplicated back to back"};

/* Lambertian point source I0 = 1000 cd, 3 m above the centre of a black 4 x 4 m plane:
 * E = I0 cos^2 / d^2 = I0 h^2 / d^4. */
TEST(lambertian_over_black_plane)
{
    put("scene.mtl", "newmtl black\nKd 0 0 0\n");
    put("plane.obj", "mtllib scene.mtl\nusemtl black\n"
                     "v -2 0 -2\nv 2 0 -2\nv 2 0 2\nv -2 0 2\nf 1 3 2\nf 1 4 3\n");
    put("plane.ini", "[venue]\nmodel = plane.obj\n[luminaire L]\ntype = lambertian\n"
                     "position = 0, 3, 0\nintensity = 1000\n");
    bake_result r;
    if (bake("plane.ini", 0.25, 64, &r, NULL) != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    CHECK_EQ_INT(r.v.nchannels, 1);
    CHECK_EQ_INT(r.v.bake.bounces, 0);
    CHECK(strstr(r.v.bake.reasons, "black") != NULL);
    CHECK(r.v.ncaches > 100);
    int up = 0;
    double worst = 0;
    for (uint32_t i = 0; i < r.v.ncaches; i++) {
        const lux_cache *c = &r.v.caches[i];
        if (c->n[1] < 0.99f)
            continue; /* the underside sees no luminaire and gets no caches */
        up++;
        double dx = c->p[0], dy = 3.0 - c->p[1], dz = c->p[2];
        double d2 = dx * dx + dy * dy + dz * dz;
        double want = 1000.0 * dy * dy / (d2 * d2);
        double rel = fabs(r.v.S[i] - want) / want;
        if (rel > worst)
            worst = rel;
    }
    CHECK_EQ_INT(up, r.v.ncaches);
    CHECK(worst <= 0.005);
    if (worst > 0.005)
        fprintf(stderr, "worst relative error %.4g\n", worst);
    bake_result_free(&r);
}

/* The same plane lit by an IES file (written here) whose table is I0 cos(gamma), 5 degree
 * steps, aimed down: the table path through the bake gives I0 h^2 / d^4 too, to within the
 * table's linear interpolation of cos (under 0.1 % for these angles). */
TEST(ies_table_over_black_plane)
{
    char ies[4096];
    size_t n = (size_t)snprintf(ies, sizeof ies, "IESNA:LM-63-2002\nTILT=NONE\n"
                                "1 -1 1 19 1 1 2 0 0 0\n1 1 0\n");
    for (int k = 0; k <= 18; k++)
        n += (size_t)snprintf(ies + n, sizeof ies - n, "%d%s", 5 * k, k < 18 ? " " : "\n0\n");
    for (int k = 0; k <= 18; k++)
        n += (size_t)snprintf(ies + n, sizeof ies - n, "%.4f%s", 1000.0 * cos(5 * k * M_PI / 180),
                              k < 18 ? " " : "\n");
    put("cos.ies", ies);
    put("scene.mtl", "newmtl black\nKd 0 0 0\n");
    put("plane.obj", "mtllib scene.mtl\nusemtl black\n"
                     "v -2 0 -2\nv 2 0 -2\nv 2 0 2\nv -2 0 2\nf 1 3 2\nf 1 4 3\n");
    put("iesplane.ini", "[venue]\nmodel = plane.obj\n[luminaire T]\ntype = ies\n"
                        "position = 0, 3, 0\naim = 0, 0, 0\nies = cos.ies\n");
    bake_result r;
    if (bake("iesplane.ini", 0.3, 16, &r, NULL) != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    double worst = 0;
    for (uint32_t i = 0; i < r.v.ncaches; i++) {
        const lux_cache *c = &r.v.caches[i];
        double dx = c->p[0], dy = 3.0 - c->p[1], dz = c->p[2];
        double d2 = dx * dx + dy * dy + dz * dz;
        double want = 1000.0 * dy * dy / (d2 * d2);
        worst = fmax(worst, fabs(r.v.S[i] - want) / want);
    }
    CHECK(r.v.ncaches > 50);
    CHECK(worst <= 0.005);
    if (worst > 0.005)
        fprintf(stderr, "worst relative error %.4g\n", worst);
    bake_result_free(&r);
}

/* Area-weighted mean of E over the caches (channel ch, luminaire 0). */
static double area_mean(const bake_result *r, uint32_t ch)
{
    double s = 0, a = 0;
    for (uint32_t i = 0; i < r->v.ncaches; i++) {
        s += (double)r->cs.area[i] * r->v.S[(size_t)ch * r->v.ncaches + i];
        a += r->cs.area[i];
    }
    return s / a;
}

/* Isotropic 10 000 lm at the centre of a closed 4 m cube, reflectance 0.5: the area mean
 * of the total illuminance is Phi/A + rho Phi / (A (1 - rho)) = 208.33 lx (CIE 171 style).
 * The model's orientation cannot change it: the same with every face flipped, half
 * flipped and every face duplicated back to back (damage_obj), each within the clean
 * case's tolerance of the closed form. */
static void grey_cube_case(int mode)
{
    char obj[2048], bad[4096];
    put("scene.mtl", "newmtl grey\nKd 0.8 0.8 0.8\n");
    box_obj(obj, sizeof obj, 2, 4, 2, "grey");
    damage_obj(obj, bad, sizeof bad, mode);
    put("cube.obj", bad);
    put("cube.ini", "[venue]\nmodel = cube.obj\n[material grey]\nreflectance = 0.5\n"
                    "[luminaire bulb]\ntype = isotropic\nposition = 0, 2, 0\nflux = 10000\n");
    bake_result r;
    if (bake("cube.ini", 0.4, 256, &r, NULL) != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    double A = 96.0, phi = 10000.0, rho = 0.5;
    CHECK_EQ_INT(r.v.nchannels, 1);
    CHECK(r.v.bake.bounces >= 8);
    CHECK(strstr(r.v.bake.reasons, "no visibility rays") != NULL); /* convex shell */
    double sa = 0;
    for (uint32_t i = 0; i < r.v.ncaches; i++)
        sa += r.cs.area[i];
    CHECK_REL(sa, A, 1e-3); /* cache areas tile the inner faces */
    double want = phi / A + rho * phi / (A * (1 - rho)), got = area_mean(&r, 0);
    fprintf(stderr, "grey cube, %s: mean E %.2f lx (closed form %.2f), faces flipped %u, "
                    "duplicates dropped %u\n",
            damage_name[mode], got, want, r.cs.faces_flipped, r.mesh.n_duplicate);
    CHECK_REL(got, want, 0.01);
    CHECK_EQ_INT(r.mesh.n_duplicate, mode == 3 ? 12 : 0);
    /* box_obj winds its faces to face out of the cube: the clean cube has all 12 lit
     * against their winding, the flipped one none */
    if (mode != 2)
        CHECK_EQ_INT(r.cs.faces_flipped, mode == 1 ? 0 : 12);
    if (mode == 2)
        CHECK(r.cs.faces_flipped > 0 && r.cs.faces_flipped < 12);
    CHECK_EQ_INT(r.cs.faces_two_sided, 0);
    bake_result_free(&r);
}

TEST(isotropic_in_grey_cube)
{
    for (int mode = 0; mode < 4; mode++)
        grey_cube_case(mode);
}

/* [material X] sides = overrides what the geometry decides: 2 puts caches on the outer
 * faces of the closed cube too (their normals point out), 1 keeps the side the luminaire
 * sees (inside, against box_obj's outward winding); the inner light is the same. */
TEST(material_sides_override)
{
    char obj[2048], ini[512];
    put("scene.mtl", "newmtl grey\nKd 0.5 0.5 0.5\n");
    box_obj(obj, sizeof obj, 2, 4, 2, "grey");
    put("cube.obj", obj);
    for (int sides = 1; sides <= 2; sides++) {
        snprintf(ini, sizeof ini, "[venue]\nmodel = cube.obj\n[material grey]\nsides = %d\n"
                                  "[luminaire bulb]\ntype = isotropic\nposition = 0, 2, 0\n"
                                  "flux = 10000\n", sides);
        put("sides.ini", ini);
        bake_result r;
        if (bake("sides.ini", 0.5, 64, &r, NULL) != LUX_OK) {
            CHECK(0);
            bake_result_free(&r);
            continue;
        }
        uint32_t out = 0, in = 0;
        for (uint32_t i = 0; i < r.v.ncaches; i++) {
            const lux_cache *c = &r.v.caches[i];
            double d = c->p[0] * c->n[0] + (c->p[1] - 2.0) * c->n[1] + c->p[2] * c->n[2];
            out += d > 0;
            in += d < 0;
        }
        fprintf(stderr, "sides = %d: %u caches inside, %u outside, %u faces two-sided\n",
                sides, in, out, r.cs.faces_two_sided);
        CHECK(in > 100);
        CHECK_EQ_INT(out, sides == 2 ? out : 0);
        if (sides == 2)
            CHECK(out > 100);
        CHECK_EQ_INT(r.cs.faces_two_sided, sides == 2 ? 12 : 0);
        CHECK_EQ_INT(r.cs.faces_flipped, sides == 2 ? 0 : 12);
        bake_result_free(&r);
    }
}

/* The same cube with coloured walls: three channels, each channel's mean by its own rho. */
TEST(coloured_cube_three_channels)
{
    char obj[2048];
    put("scene.mtl", "newmtl paint\nKd 0.6 0.3 0.1\n");
    box_obj(obj, sizeof obj, 2, 4, 2, "paint");
    put("ccube.obj", obj);
    put("ccube.ini", "[venue]\nmodel = ccube.obj\n"
                     "[luminaire bulb]\ntype = isotropic\nposition = 0, 2, 0\nflux = 10000\n");
    bake_result r;
    if (bake("ccube.ini", 0.5, 128, &r, NULL) != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    CHECK_EQ_INT(r.v.nchannels, 3);
    CHECK(strstr(r.v.bake.reasons, "3 channels") != NULL);
    const double A = 96.0, phi = 10000.0, rho[3] = {0.6, 0.3, 0.1};
    for (uint32_t ch = 0; ch < 3; ch++)
        CHECK_REL(area_mean(&r, ch), phi / A + rho[ch] * phi / (A * (1 - rho[ch])), 0.015);
    bake_result_free(&r);
}

/* Form factor from a point to a parallel rectangle [0,a] x [0,b] at height h, the point
 * below the corner: F = 1/(2 pi) (A/sqrt(1+A^2) atan(B/sqrt(1+A^2)) + B/sqrt(1+B^2)
 * atan(A/sqrt(1+B^2))), A = a/h, B = b/h; signed corner sums give any offset. */
static double ff_corner(double a, double b, double h)
{
    double sg = (a < 0 ? -1 : 1) * (b < 0 ? -1 : 1);
    double A = fabs(a) / h, B = fabs(b) / h;
    double sa = sqrt(1 + A * A), sb = sqrt(1 + B * B);
    return sg * (A / sa * atan(B / sa) + B / sb * atan(A / sb)) / (2 * M_PI);
}

static double ff_rect(double x0, double x1, double z0, double z1, double h)
{
    return ff_corner(x1, z1, h) - ff_corner(x0, z1, h) - ff_corner(x1, z0, h) +
           ff_corner(x0, z0, h);
}

/* A 1 x 1 m panel of 1000 cd/m^2 centred on the ceiling of a black 4 x 4 x 3 m room:
 * floor E = pi L F, whatever the faces' orientation (damage_obj). */
static void black_room_case(int mode)
{
    char obj[2048], bad[4096];
    put("scene.mtl", "newmtl black\nKd 0 0 0\n");
    box_obj(obj, sizeof obj, 2, 3, 2, "black");
    damage_obj(obj, bad, sizeof bad, mode);
    put("room.obj", bad);
    put("room.ini", "[venue]\nmodel = room.obj\n[luminaire panel]\ntype = area\n"
                    "position = 0, 2.999, 0\naim = 0, 0, 0\nsize = 1, 1\nluminance = 1000\n");
    bake_result r;
    if (bake("room.ini", 0.3, 16, &r, NULL) != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    CHECK_EQ_INT(r.v.bake.bounces, 0);
    int nfloor = 0;
    double worst = 0;
    for (uint32_t i = 0; i < r.v.ncaches; i++) {
        const lux_cache *c = &r.v.caches[i];
        if (c->n[1] < 0.99f)
            continue;
        nfloor++;
        double h = 2.999 - c->p[1];
        double F = ff_rect(-0.5 - c->p[0], 0.5 - c->p[0], -0.5 - c->p[2], 0.5 - c->p[2], h);
        double want = M_PI * 1000.0 * F;
        double rel = fabs(r.v.S[i] - want) / want;
        if (rel > worst)
            worst = rel;
    }
    fprintf(stderr, "black room, %s: %d floor caches, worst relative error %.4g\n",
            damage_name[mode], nfloor, worst);
    CHECK(nfloor > 50);
    CHECK(worst <= 0.01);
    CHECK_EQ_INT(r.mesh.n_duplicate, mode == 3 ? 12 : 0);
    bake_result_free(&r);
}

/* The room case under the same damage as the cube. */
TEST(area_source_black_room)
{
    for (int mode = 0; mode < 4; mode++)
        black_room_case(mode);
}

/* A closed tessellated sphere, rho = 0.8, isotropic source at the centre: the indirect
 * illuminance is Phi rho / (A (1 - rho)) everywhere; bounces = auto must get there. */
static void sphere_case(double rho, const char *mtl, int want_cap)
{
    enum { NU = 48, NV = 24 };
    const double R = 2.0;
    static char obj[NU * NV * 80 + 4096];
    size_t n = (size_t)snprintf(obj, sizeof obj, "mtllib scene.mtl\nusemtl wall\n");
    double pv[(NV + 1) * NU][3];
    for (int j = 0; j <= NV; j++)
        for (int i = 0; i < NU; i++) {
            double th = M_PI * j / NV, ph = 2 * M_PI * i / NU;
            double *v = pv[j * NU + i];
            v[0] = R * sin(th) * cos(ph);
            v[1] = R * cos(th);
            v[2] = R * sin(th) * sin(ph);
            n += (size_t)snprintf(obj + n, sizeof obj - n, "v %.9f %.9f %.9f\n", v[0], v[1], v[2]);
        }
    double area = 0;
    for (int j = 0; j < NV; j++)
        for (int i = 0; i < NU; i++) {
            int a = j * NU + i, b = j * NU + (i + 1) % NU, c = a + NU, d = b + NU;
            int tri[2][3] = {{a, c, b}, {b, c, d}};
            for (int t = 0; t < 2; t++) {
                if ((j == 0 && t == 0) || (j == NV - 1 && t == 1))
                    continue; /* the pole rows are fans */
                const double *p0 = pv[tri[t][0]], *p1 = pv[tri[t][1]], *p2 = pv[tri[t][2]];
                double e1[3], e2[3];
                for (int k = 0; k < 3; k++) {
                    e1[k] = p1[k] - p0[k];
                    e2[k] = p2[k] - p0[k];
                }
                double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2],
                       cz = e1[0] * e2[1] - e1[1] * e2[0];
                area += 0.5 * sqrt(cx * cx + cy * cy + cz * cz);
                n += (size_t)snprintf(obj + n, sizeof obj - n, "f %d %d %d\n", tri[t][0] + 1,
                                      tri[t][1] + 1, tri[t][2] + 1);
            }
        }
    put("scene.mtl", mtl);
    put("sphere.obj", obj);
    put("sphere.ini", "[venue]\nmodel = sphere.obj\n[bake]\nbounces = auto\n"
                      "[luminaire bulb]\ntype = isotropic\nposition = 0, 0, 0\nflux = 10000\n");
    bake_result r;
    capture cap = {""};
    if (bake("sphere.ini", 0.35, 256, &r, &cap) != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    const double phi = 10000.0;
    const double want = phi * rho / (area * (1 - rho));
    /* direct light from the isotropic source, I cos / d^2, computed here */
    double worst = 0;
    for (uint32_t i = 0; i < r.v.ncaches; i++) {
        const lux_cache *c = &r.v.caches[i];
        double d2 = 0, dot = 0;
        for (int k = 0; k < 3; k++) {
            d2 += (double)c->p[k] * c->p[k];
            dot += -(double)c->p[k] * c->n[k];
        }
        double direct = phi / (4 * M_PI) * dot / (sqrt(d2) * d2);
        double rel = fabs(r.v.S[i] - direct - want) / want;
        if (rel > worst)
            worst = rel;
    }
    if (want_cap) { /* 0.99^200 of the light is still bouncing: the tail is extrapolated */
        CHECK_EQ_INT(r.v.bake.bounces, 200);
        CHECK(strstr(cap.text, "cap of 200") != NULL);
        CHECK(strstr(r.v.bake.reasons, "extrapolated") != NULL);
    } else {
        CHECK(r.v.bake.bounces >= 20);
        CHECK(r.v.bake.last_bounce_energy < 1e-3);
    }
    CHECK(worst <= 0.02);
    fprintf(stderr, "sphere rho %.2f: %u caches, %u bounces, worst indirect error %.4g\n",
            rho, r.v.ncaches, r.v.bake.bounces, worst);
    bake_result_free(&r);
}

TEST(sphere_indirect_uniform)
{
    sphere_case(0.8, "newmtl wall\nKd 0.8 0.8 0.8\n", 0);
}

/* Kd = 1 from the model is clamped to 0.99: auto reaches the bounce cap, and the
 * extrapolated tail still gives Phi rho / (A (1 - rho)) = 99 times the direct light. */
TEST(sphere_white_reaches_cap)
{
    sphere_case(0.99, "newmtl wall\nKd 1 1 1\n", 1);
}

/* A narrow spot aimed at a wall through a small plate right in front of it: every cache
 * inside its beam is on the wall behind the plate, so none sees it and the bake says so. */
TEST(blocked_luminaire_warns)
{
    char obj[4096];
    put("scene.mtl", "newmtl grey\nKd 0.5 0.5 0.5\n");
    box_obj(obj, sizeof obj, 2, 3, 2, "grey");
    size_t n = strlen(obj);
    snprintf(obj + n, sizeof obj - n, "g plate\nv 0.1 1.2 -0.3\nv 0.1 1.8 -0.3\n"
             "v 0.1 1.8 0.3\nv 0.1 1.2 0.3\nf 9 10 11\nf 9 11 12\n");
    put("shut.obj", obj);
    put("shut.ini", "[venue]\nmodel = shut.obj\n[bake]\nbounces = 2\n"
                    "[luminaire hidden]\ntype = spot\nposition = 0, 1.5, 0\naim = 2, 1.5, 0\n"
                    "intensity = 1000\nbeam = 30\nfield = 40\n"
                    "[luminaire open]\ntype = isotropic\nposition = 1, 2, 1\nintensity = 100\n");
    bake_result r;
    capture cap = {""};
    if (bake("shut.ini", 0.4, 32, &r, &cap) != LUX_OK) {
        CHECK(0);
        bake_result_free(&r);
        return;
    }
    CHECK(strstr(cap.text, "luminaire hidden: its light is blocked at every cache") != NULL);
    CHECK(strstr(cap.text, "luminaire open") == NULL);
    CHECK(strstr(r.v.bake.reasons, "visibility traced") != NULL);
    CHECK_EQ_INT(r.v.bake.bounces, 2);
    /* direct light of the hidden spot is zero everywhere, bounced light too */
    double sum = 0;
    for (uint32_t i = 0; i < r.v.ncaches; i++)
        sum += r.v.S[i];
    CHECK(sum == 0.0);
    bake_result_free(&r);
}

int main(void)
{
    scratch();
    RUN(lambertian_over_black_plane);
    RUN(ies_table_over_black_plane);
    RUN(isotropic_in_grey_cube);
    RUN(material_sides_override);
    RUN(coloured_cube_three_channels);
    RUN(area_source_black_room);
    RUN(sphere_indirect_uniform);
    RUN(sphere_white_reaches_cap);
    RUN(blocked_luminaire_warns);
    return TEST_DONE();
}
