/* Bake tests' scratch scenes: an OBJ and venue.ini written by the test into a scratch
 * folder, baked through bake_venue (the call luxbake makes), and the OBJ of a box. The
 * including test defines `static char dir[512]` (its scratch folder). */
#ifndef LUX_BAKE_FIXTURE_H
#define LUX_BAKE_FIXTURE_H

#include "harness.h"

#include "../cli/lb_venue.h" /* bake_venue: venue.ini -> bake */

static void put(const char *name, const char *text) { th_put(dir, name, text); }

typedef struct capture {
    char text[4096];
} capture;

static void on_warn(void *ctx, const char *msg)
{
    capture *c = ctx;
    size_t n = strlen(c->text);
    snprintf(c->text + n, sizeof c->text - n, "%s\n", msg);
}

static lux_status bake(const char *ini, double spacing, int rays, bake_result *r, capture *cap)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", dir, ini);
    static capture none;
    bake_log log = {on_warn, cap ? cap : &none};
    bake_params bp;
    memset(&bp, 0, sizeof bp);
    bp.spacing = spacing;
    bp.rays = rays;
    bp.bounces = -2;
    bp.threads = 2;
    bp.seed = 7;
    bp.log = &log;
    lux_diag d;
    memset(&d, 0, sizeof d);
    lux_status s = bake_venue(p, &bp, r, &d);
    if (s != LUX_OK)
        fprintf(stderr, "bake %s: %s:%d: %s\n", ini, r->errfile, d.line, d.msg);
    return s;
}

/* An axis-aligned box x in [-a, a], y in [0, h], z in [-b, b] as 12 triangles. */
static void box_obj(char *out, size_t cap, double a, double h, double b, const char *mtl)
{
    snprintf(out, cap,
             "mtllib scene.mtl\nusemtl %s\n"
             "v %g 0 %g\nv %g 0 %g\nv %g 0 %g\nv %g 0 %g\n"
             "v %g %g %g\nv %g %g %g\nv %g %g %g\nv %g %g %g\n"
             "f 1 2 3\nf 1 3 4\nf 5 7 6\nf 5 8 7\n"
             "f 1 5 6\nf 1 6 2\nf 2 6 7\nf 2 7 3\nf 3 7 8\nf 3 8 4\nf 4 8 5\nf 4 5 1\n",
             mtl, -a, -b, a, -b, a, b, -a, b, -a, h, -b, a, h, -b, a, h, b, -a, h, b);
}

#endif
