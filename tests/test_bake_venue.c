/* Real venue models (issue 15), through the real bake (bake_venue + lpv_write, as luxbake)
 * and the real runtime (luxpaint render to PFM, luxpaint measure as subprocesses).
 * Truths: the closed form E = I0 cos_e cos_r / d^2 of a Lambertian point source over
 * surfaces no bounce reaches (bounces = 0), the same model baked clean, and counts the
 * test builds into its own models. */
#include "harness.h"

#include <stdarg.h>
#include <stdint.h>
#include <sys/wait.h>
#include <unistd.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#include "../cli/lb_venue.h" /* bake_venue: venue.ini -> bake */
#include "../bake/hygiene.h"
#include "../core/interp.h"
#include "../core/lpv.h"
#include "../core/view.h"

static char dir[512];
static const char *LP;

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

/* Bake dir/ini into r (and dir/lpv when lpv is not NULL). */
static lux_status bake(const char *ini, const char *lpv, double spacing, int rays,
                       bake_result *r, capture *cap)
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
    bp.seed = 11;
    bp.log = &log;
    lux_diag d;
    memset(&d, 0, sizeof d);
    lux_status s = bake_venue(p, &bp, r, &d);
    if (s == LUX_OK && lpv != NULL) {
        snprintf(p, sizeof p, "%s/%s", dir, lpv);
        s = lpv_write(p, &r->v, NULL, NULL, &d);
    }
    if (s != LUX_OK)
        fprintf(stderr, "bake %s: %s:%d: %s\n", ini, r->errfile, d.line, d.msg);
    return s;
}

/* Run a luxpaint command line (arguments after the program), output into buf; exit code. */
static int run(char *buf, size_t cap, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static int run(char *buf, size_t cap, const char *fmt, ...)
{
    char args[3072], cmd[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(args, sizeof args, fmt, ap);
    va_end(ap);
    snprintf(cmd, sizeof cmd, "%s %s 2>&1", LP, args);
    FILE *p = popen(cmd, "r");
    if (p == NULL)
        return -1;
    size_t n = fread(buf, 1, cap - 1, p);
    buf[n] = '\0';
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* A PFM of w x h into v, top row first (the file stores the bottom row first). */
static int pfm_load(const char *path, uint32_t w, uint32_t h, float *v)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return 0;
    unsigned fw = 0, fh = 0;
    double sc = 0;
    int ok = fscanf(f, "Pf %u %u %lf", &fw, &fh, &sc) == 3 && fw == w && fh == h && sc < 0 &&
             fgetc(f) == '\n';
    for (uint32_t r = 0; r < h && ok; r++)
        ok = fread(v + (size_t)w * (h - 1 - r), sizeof(float), w, f) == w;
    fclose(f);
    return ok;
}

/* Illuminance at p (normal n) from a downward Lambertian point source I0 at s. */
static double lamb_lux(const double s[3], double I0, const double p[3], const double n[3])
{
    double d[3] = {p[0] - s[0], p[1] - s[1], p[2] - s[2]};
    double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    double ce = -d[1] / l, cr = -(d[0] * n[0] + d[1] * n[1] + d[2] * n[2]) / l;
    return ce > 0 && cr > 0 ? I0 * ce * cr / (l * l) : 0.0;
}

static int cmp_f(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

/* ---- a rug on a floor, a poster on a wall ---- */

/* A black 6 x 3 x 4 m room (y up), grey floor; rug: 1 mm above the floor over x 2..4,
 * z 1.5..3, wound to face down (its back is the side seen); poster: 1 mm off the wall
 * x = 0 over y 1..1.8, z 1.5..2.5. */
static const double SRC[3] = {3.0, 2.8, 2.2}, I0 = 1000.0, RHO = 0.5;
static const double RUG[4] = {2.0, 4.0, 1.5, 3.0}, POSTER[4] = {1.0, 1.8, 1.5, 2.5};

static void write_room(int with_layers)
{
    char obj[4096];
    int n = snprintf(obj, sizeof obj,
                     "mtllib room.mtl\n"
                     "v 0 0 0\nv 6 0 0\nv 6 0 4\nv 0 0 4\nv 0 3 0\nv 6 3 0\nv 6 3 4\nv 0 3 4\n"
                     "usemtl floor\nf 1 3 2\nf 1 4 3\n"
                     "usemtl black\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\n"
                     "f 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n");
    if (with_layers)
        snprintf(obj + n, sizeof obj - (size_t)n,
                 "v %g 0.001 %g\nv %g 0.001 %g\nv %g 0.001 %g\nv %g 0.001 %g\n"
                 "usemtl rug\nf 9 10 11\nf 9 11 12\n"
                 "v 0.001 %g %g\nv 0.001 %g %g\nv 0.001 %g %g\nv 0.001 %g %g\n"
                 "usemtl poster\nf 13 14 15\nf 13 15 16\n",
                 RUG[0], RUG[2], RUG[1], RUG[2], RUG[1], RUG[3], RUG[0], RUG[3],
                 POSTER[0], POSTER[2], POSTER[1], POSTER[2], POSTER[1], POSTER[3],
                 POSTER[0], POSTER[3]);
    put(with_layers ? "rug.obj" : "norug.obj", obj);
    put("room.mtl", "newmtl floor\nKd 0.5 0.5 0.5\nnewmtl rug\nKd 0.5 0.5 0.5\n"
                    "newmtl poster\nKd 0.5 0.5 0.5\nnewmtl black\nKd 0 0 0\n");
    char ini[2048];
    snprintf(ini, sizeof ini,
             "[venue]\nmodel = %s\n[bake]\nbounces = 0\n"
             "[luminaire L]\ntype = lambertian\nposition = %g, %g, %g\nintensity = %g\n"
             "[view top]\neye = 3, 2.6, 2.25\ntarget = 3, 0, 2.25\nfov = 70\nsize = 160x120\n"
             "[view wall]\neye = 2.2, 1.4, 2.0\ntarget = 0, 1.4, 2.0\nfov = 40\nsize = 160x120\n",
             with_layers ? "rug.obj" : "norug.obj", SRC[0], SRC[1], SRC[2], I0);
    put(with_layers ? "rug.ini" : "norug.ini", ini);
}

typedef struct plane_px {  /* what a pixel sees on the plane k = c (axis k) */
    double p[3];
    int inside;            /* 1 in the layer's rectangle, 0 outside; -1 near its edge */
} plane_px;

/* The point pixel (x, y) of cam sees on the plane p[axis] = c, and where it lies against
 * rectangle rc (the two other axes, lo/hi pairs: for the floor x then z, for the wall y
 * then z), with a 3 cm band around the edge marked -1. 0 when the ray misses. */
static int on_plane(const view_cam *cam, uint32_t x, uint32_t y, int axis, double c,
                    const double rc[4], plane_px *o)
{
    double ray[3];
    view_ray(cam, x + 0.5, y + 0.5, ray);
    if (!(fabs(ray[axis]) > 1e-9))
        return 0;
    double t = (c - cam->eye[axis]) / ray[axis];
    if (!(t > 0))
        return 0;
    for (int k = 0; k < 3; k++)
        o->p[k] = cam->eye[k] + t * ray[k];
    int a = axis == 1 ? 0 : 1, b = 2;
    double u = o->p[a], v = o->p[b], m = 0.03;
    int in = u > rc[0] + m && u < rc[1] - m && v > rc[2] + m && v < rc[3] - m;
    int out = u < rc[0] - m || u > rc[1] + m || v < rc[2] - m || v > rc[3] + m;
    o->inside = in ? 1 : out ? 0 : -1;
    return 1;
}

/* The camera of a 160 x 120 view (y up) from eye e to target t; 1 on success. */
static int cam_of(view_cam *c, float ex, float ey, float ez, float tx, float ty, float tz,
                  float fov)
{
    lux_view vw = {.name = "v", .eye = {ex, ey, ez}, .target = {tx, ty, tz}, .fov_deg = fov,
                   .width = 160, .height = 120};
    lux_venue vv;
    memset(&vv, 0, sizeof vv);
    vv.up = 1;
    return view_of(c, &vv, &vw, 0, 0, NULL) == LUX_OK;
}

/* Render view of dir/lpv with the look to PFM into L (w x h), the direct light per pixel
 * or from the caches (direct = "pixel" | "cache"). */
static int render_pfm(const char *lpv, const char *view, const char *direct, float *L,
                      uint32_t w, uint32_t h)
{
    char out[8192], pfm[700];
    snprintf(pfm, sizeof pfm, "%s/%s-%s-%s.pfm", dir, lpv, view, direct);
    int rc = run(out, sizeof out, "render %s/%s --look %s/all.ini --view %s --direct %s -o %s",
                 dir, lpv, dir, view, direct, pfm);
    if (rc != 0)
        fprintf(stderr, "render %s: %s", view, out);
    return rc == 0 && pfm_load(pfm, w, h, L);
}

/* Distance of point (u, v) from the border of rectangle rc (inside or out). */
static double border_dist(double u, double v, const double rc[4])
{
    double du = fmax(rc[0] - u, u - rc[1]), dv = fmax(rc[2] - v, v - rc[3]);
    if (du <= 0 && dv <= 0)
        return fmin(-du, -dv);
    return sqrt(fmax(du, 0) * fmax(du, 0) + fmax(dv, 0) * fmax(dv, 0));
}

/* Check the pixels of a layer (inside == want) against the closed form and for smoothness
 * (none below half the median of its 7 x 7 neighbours of the same layer). Interpolation
 * near a border can only lean on the caches on its own side, so the closed form holds to
 * tol_in farther than INNER from every border (the layer's, the room's) and to tol_edge
 * everywhere. The tolerances are those of the bare floor (no rug, same spacing: 5 % and
 * 5.3 % worst when written), so a layer must render as well as a clean surface does.
 * Returns how many pixels were checked. */
#define INNER 0.15 /* m: 1.5 cache spacings */
#define SPACING 0.1
static int check_layer(const view_cam *cam, const float *L, int axis, double c, const double rc[4],
                       const double n[3], int want, double tol_in, double tol_edge,
                       const char *what)
{
    const uint32_t w = cam->w, h = cam->h;
    int checked = 0, rough = 0, inner = 0;
    double worst = 0, worst_in = 0;
    const int a = axis == 1 ? 0 : 1, b = 2;
    static const double room_lo[3] = {0, 0, 0}, room_hi[3] = {6, 3, 4};
    for (uint32_t y = 3; y + 3 < h; y++)
        for (uint32_t x = 3; x + 3 < w; x++) {
            plane_px q;
            if (!on_plane(cam, x, y, axis, c, rc, &q) || q.inside != want)
                continue;
            double wall = INFINITY;
            for (int k = 0; k < 3; k++)
                if (k != axis)
                    wall = fmin(wall, fmin(q.p[k] - room_lo[k], room_hi[k] - q.p[k]));
            if (wall < 0.03)
                continue; /* the room's own corners */
            double cf = RHO * lamb_lux(SRC, I0, q.p, n) / M_PI;
            double rel = fabs(L[(size_t)y * w + x] - cf) / cf;
            worst = fmax(worst, rel);
            if (wall > INNER && border_dist(q.p[a], q.p[b], rc) > INNER) {
                worst_in = fmax(worst_in, rel);
                inner++;
            }
            float nb[49];
            int k = 0;
            for (int dy = -3; dy <= 3; dy++)
                for (int dx = -3; dx <= 3; dx++) {
                    plane_px r2;
                    uint32_t xx = (uint32_t)((int)x + dx), yy = (uint32_t)((int)y + dy);
                    if (on_plane(cam, xx, yy, axis, c, rc, &r2) && r2.inside == want)
                        nb[k++] = L[(size_t)yy * w + xx];
                }
            qsort(nb, (size_t)k, sizeof nb[0], cmp_f);
            rough += L[(size_t)y * w + x] < 0.5f * nb[k / 2];
            checked++;
        }
    fprintf(stderr, "%s: %d pixels, worst relative error against the closed form %.2e "
                    "(%d pixels %.2f m inside: %.2e), %d below half their neighbourhood's "
                    "median\n", what, checked, worst, inner, INNER, worst_in, rough);
    CHECK(worst <= tol_edge);
    CHECK(worst_in <= tol_in);
    CHECK(inner > 100);
    CHECK_EQ_INT(rough, 0);
    return checked;
}

TEST(rug_and_poster_show_no_blotch_and_leave_the_floor_alone)
{
    if (LP == NULL)
        SKIP("LUXPAINT not set");
    write_room(1);
    write_room(0);
    put("all.ini", "[look]\nL = 1\n");
    bake_result r;
    lux_status st = bake("rug.ini", "rug.lpv", SPACING, 16, &r, NULL);
    CHECK_EQ_INT(st, LUX_OK);
    if (st == LUX_OK)
        fprintf(stderr, "rug room: %u caches, %u covered points dropped, %u coplanar "
                        "overlaps\n", r.v.ncaches, r.cs.covered, r.cs.coplanar_tris);
    CHECK(r.cs.coplanar_tris >= 2); /* the floor under the rug, the wall behind the poster */
    bake_result_free(&r);
    st = bake("norug.ini", "norug.lpv", SPACING, 16, &r, NULL);
    CHECK_EQ_INT(st, LUX_OK);
    bake_result_free(&r);
    /* The tolerance the bake states for this case: with 0 bounces every figure is direct
     * light; per pixel (render's default) it is evaluated from the luminaire's photometry
     * at each pixel, and the bounced part added from the caches (S - S_direct, 0 here but
     * for its quantisation) carries at most the compression error the .lpv records
     * (s_error, `luxpaint info`), plus single-precision shading (1e-4). The cache path
     * interpolates between caches and holds to the bare floor's own accuracy at this
     * spacing (5 %, 5.3 % worst near borders when written): 6 % inside, 12 % at rims. */
    char info[8192];
    double s_err = NAN;
    CHECK_EQ_INT(run(info, sizeof info, "info %s/rug.lpv", dir), 0);
    const char *se = strstr(info, "\ns_error ");
    if (se != NULL)
        s_err = strtod(se + 9, NULL);
    CHECK(s_err >= 0 && s_err < 0.01);
    const double tol = s_err + 1e-4;
    fprintf(stderr, "bake's stated error s_error %.3g: per-pixel tolerance %.3g\n", s_err, tol);
    const uint32_t w = 160, h = 120;
    float *A = malloc((size_t)w * h * sizeof *A), *B = malloc((size_t)w * h * sizeof *B);
    view_cam ct, cw; /* the ini's views */
    CHECK(cam_of(&ct, 3, 2.6f, 2.25f, 3, 0, 2.25f, 70));
    CHECK(cam_of(&cw, 2.2f, 1.4f, 2.0f, 0, 1.4f, 2.0f, 40));
    static const double up[3] = {0, 1, 0}, east[3] = {1, 0, 0};
    static const char *direct[2] = {"pixel", "cache"};
    for (int md = 0; md < 2; md++) {
        const double t_in = md == 0 ? tol : 0.06, t_edge = md == 0 ? tol : 0.12;
        fprintf(stderr, "-- direct light %s\n", md == 0 ? "per pixel" : "from the caches");
        if (render_pfm("rug.lpv", "top", direct[md], A, w, h) &&
            render_pfm("norug.lpv", "top", direct[md], B, w, h)) {
            CHECK(check_layer(&ct, A, 1, 0.001, RUG, up, 1, t_in, t_edge, "rug, from above") > 1000);
            CHECK(check_layer(&ct, A, 1, 0.0, RUG, up, 0, t_in, t_edge, "floor around the rug") > 1000);
            CHECK(check_layer(&ct, B, 1, 0.0, RUG, up, 0, t_in, t_edge, "the same floor, no rug") > 1000);
            /* the floor around the rug is unchanged by the rug */
            double worst = 0, sum = 0;
            int cnt = 0;
            for (uint32_t y = 0; y < h; y++)
                for (uint32_t x = 0; x < w; x++) {
                    plane_px q;
                    if (on_plane(&ct, x, y, 1, 0.0, RUG, &q) && q.inside == 0 && B[y * w + x] > 0) {
                        double rel = fabs(A[y * w + x] - B[y * w + x]) / B[y * w + x];
                        worst = fmax(worst, rel);
                        sum += rel;
                        cnt++;
                    }
                }
            fprintf(stderr, "floor around the rug against the floor without it: %d pixels, mean "
                            "%.2e, worst %.2e\n", cnt, sum / (cnt ? cnt : 1), worst);
            CHECK(cnt > 1000);
            CHECK(worst <= (md == 0 ? 2 * tol : 0.12));
            CHECK(sum / (cnt ? cnt : 1) <= (md == 0 ? 2 * tol : 0.02));
        } else {
            CHECK(0);
        }
        if (render_pfm("rug.lpv", "wall", direct[md], A, w, h))
            CHECK(check_layer(&cw, A, 0, 0.001, POSTER, east, 1, t_in, t_edge, "poster") > 1000);
        else
            CHECK(0);
    }
    free(A);
    free(B);
}

/* ---- caches blend only within the part they lie on ---- */

/* Two boxes of one material touching along a common edge of their tops (a desk and the
 * chair pushed against it: A x 1..3, B x 3..3.6, both y 0..0.8, z 1..2, corners shared),
 * a black panel standing on that edge (x = 3, y 0.8..1.6) so the Lambertian source over A
 * lights A's top and leaves B's in shadow; and a 2 cm thick partition of the same
 * material (x 4.5..4.52) lit on its -x face only. bounces = 0: A's top is I0 cos cos / d^2,
 * B's top and the partition's far face 0. */
static const double PSRC[3] = {2.0, 2.8, 1.5};
static const double BOX_A[4] = {1.0, 3.0, 1.0, 2.0}, BOX_B[4] = {3.0, 3.6, 1.0, 2.0};
static const double PART_FAR[4] = {0.2, 1.8, 0.7, 3.3}; /* the far face, y then z */

/* Append an axis-aligned box lo..hi as 12 triangles of material mtl to obj (n bytes used),
 * its corners numbered from *base (1-based OBJ indices). */
static int obj_box(char *obj, int n, size_t cap, int *base, const char *mtl, const double lo[3],
                   const double hi[3])
{
    for (int k = 0; k < 8; k++)
        n += snprintf(obj + n, cap - (size_t)n, "v %g %g %g\n", k & 1 ? hi[0] : lo[0],
                      k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]);
    static const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    n += snprintf(obj + n, cap - (size_t)n, "usemtl %s\n", mtl);
    for (int f = 0; f < 6; f++)
        n += snprintf(obj + n, cap - (size_t)n, "f %d %d %d\nf %d %d %d\n", *base + q[f][0],
                      *base + q[f][1], *base + q[f][2], *base + q[f][0], *base + q[f][2],
                      *base + q[f][3]);
    *base += 8;
    return n;
}

static void write_parts_room(void)
{
    char obj[8192];
    int base = 1;
    int n = snprintf(obj, sizeof obj,
                     "mtllib parts.mtl\n"
                     "v 0 0 0\nv 6 0 0\nv 6 0 4\nv 0 0 4\nv 0 3 0\nv 6 3 0\nv 6 3 4\nv 0 3 4\n"
                     "usemtl black\nf 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
                     "f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n"
                     "v 3 0.8 0.9\nv 3 0.8 2.1\nv 3 1.6 2.1\nv 3 1.6 0.9\nf 9 10 11\nf 9 11 12\n");
    base = 13;
    const double alo[3] = {BOX_A[0], 0, BOX_A[2]}, ahi[3] = {BOX_A[1], 0.8, BOX_A[3]};
    const double blo[3] = {BOX_B[0], 0, BOX_B[2]}, bhi[3] = {BOX_B[1], 0.8, BOX_B[3]};
    const double plo[3] = {4.5, 0, 0.5}, phi[3] = {4.52, 2.0, 3.5};
    n = obj_box(obj, n, sizeof obj, &base, "wood", alo, ahi);
    n = obj_box(obj, n, sizeof obj, &base, "wood", blo, bhi);
    obj_box(obj, n, sizeof obj, &base, "wood", plo, phi);
    put("parts.obj", obj);
    put("parts.mtl", "newmtl wood\nKd 0.5 0.5 0.5\nnewmtl black\nKd 0 0 0\n");
    char ini[2048];
    snprintf(ini, sizeof ini,
             "[venue]\nmodel = parts.obj\n[bake]\nbounces = 0\n"
             "[luminaire L]\ntype = lambertian\nposition = %g, %g, %g\nintensity = %g\n"
             "[view top]\neye = 3, 2.9, 1.5\ntarget = 3, 0, 1.5\nfov = 40\nsize = 160x120\n"
             "[view far]\neye = 5.9, 1.0, 2.0\ntarget = 4.5, 1.0, 2.0\nfov = 70\nsize = 160x120\n",
             PSRC[0], PSRC[1], PSRC[2], I0);
    put("parts.ini", ini);
}

TEST(touching_objects_and_a_partition_of_one_material_do_not_blend)
{
    if (LP == NULL)
        SKIP("LUXPAINT not set");
    write_parts_room();
    bake_result r;
    lux_status st = bake("parts.ini", "parts.lpv", SPACING, 16, &r, NULL);
    CHECK_EQ_INT(st, LUX_OK);
    if (st != LUX_OK)
        return;
    /* the parts the bake found: A's top and B's top apart though they share an edge */
    uint32_t ta = UINT32_MAX, tb = UINT32_MAX;
    for (uint32_t t = 0; t < r.v.ntris; t++) {
        const float *p0 = &r.v.verts[3 * (size_t)r.v.tris[3 * (size_t)t]];
        const float *p1 = &r.v.verts[3 * (size_t)r.v.tris[3 * (size_t)t + 1]];
        const float *p2 = &r.v.verts[3 * (size_t)r.v.tris[3 * (size_t)t + 2]];
        if (p0[1] == 0.8f && p1[1] == 0.8f && p2[1] == 0.8f) {
            double cx = ((double)p0[0] + p1[0] + p2[0]) / 3;
            if (cx < 3 && cx > 1)
                ta = r.v.tri_part[t];
            else if (cx > 3 && cx < 3.6)
                tb = r.v.tri_part[t];
        }
    }
    fprintf(stderr, "parts room: %u caches; part of A's top %u, of B's top %u\n", r.v.ncaches,
            ta, tb);
    CHECK(ta != UINT32_MAX && tb != UINT32_MAX && ta != tb);
    bake_result_free(&r);
    const uint32_t w = 160, h = 120;
    float *A = malloc((size_t)w * h * sizeof *A);
    view_cam ct, cf; /* the ini's views */
    CHECK(cam_of(&ct, 3, 2.9f, 1.5f, 3, 0, 1.5f, 40));
    CHECK(cam_of(&cf, 5.9f, 1.0f, 2.0f, 4.5f, 1.0f, 2.0f, 70));
    static const double up[3] = {0, 1, 0};
    static const char *direct[2] = {"pixel", "cache"};
    for (int md = 0; md < 2; md++) {
        /* tolerances on A: per pixel the bake's s_error bound of the rug test (0.1 % is
           well above it), from the caches the bare floor's 6 % / 12 % */
        const double t_in = md == 0 ? 1e-3 : 0.06, t_edge = md == 0 ? 1e-3 : 0.12;
        if (!render_pfm("parts.lpv", "top", direct[md], A, w, h)) {
            CHECK(0);
            continue;
        }
        double worst_a = 0, worst_a_in = 0, sum_a = 0, worst_b = 0;
        int na = 0, nb = 0;
        for (uint32_t y = 0; y < h; y++)
            for (uint32_t x = 0; x < w; x++) {
                plane_px q;
                double Lp = A[(size_t)y * w + x];
                if (on_plane(&ct, x, y, 1, 0.8, BOX_A, &q) && q.inside == 1) {
                    double cf0 = RHO * lamb_lux(PSRC, I0, q.p, up) / M_PI;
                    double rel = fabs(Lp - cf0) / cf0;
                    worst_a = fmax(worst_a, rel);
                    if (border_dist(q.p[0], q.p[2], BOX_A) > INNER)
                        worst_a_in = fmax(worst_a_in, rel);
                    sum_a += Lp;
                    na++;
                } else if (on_plane(&ct, x, y, 1, 0.8, BOX_B, &q) && q.inside == 1) {
                    worst_b = fmax(worst_b, Lp);
                    nb++;
                }
            }
        double mean_a = sum_a / (na ? na : 1);
        fprintf(stderr, "direct %s: A's top %d pixels, worst against the closed form %.2e "
                        "(%.2f m inside: %.2e); B's top in shadow %d pixels, brightest %.3g "
                        "cd/m2 (%.2e of A's mean %.1f)\n", direct[md], na, worst_a, INNER,
                worst_a_in, nb, worst_b, worst_b / mean_a, mean_a);
        CHECK(na > 1000 && nb > 300);
        CHECK(worst_a <= t_edge);
        CHECK(worst_a_in <= t_in);
        CHECK(worst_b <= 1e-4 * mean_a); /* no smudge of A's light on B */
        /* the partition's far face: dark as its closed form, whatever lights its near one */
        if (!render_pfm("parts.lpv", "far", direct[md], A, w, h)) {
            CHECK(0);
            continue;
        }
        double worst_f = 0;
        int nf = 0;
        for (uint32_t y = 0; y < h; y++)
            for (uint32_t x = 0; x < w; x++) {
                plane_px q;
                if (on_plane(&cf, x, y, 0, 4.52, PART_FAR, &q) && q.inside == 1) {
                    worst_f = fmax(worst_f, A[(size_t)y * w + x]);
                    nf++;
                }
            }
        fprintf(stderr, "direct %s: partition's far face %d pixels, brightest %.3g cd/m2\n",
                direct[md], nf, worst_f);
        CHECK(nf > 1000);
        CHECK(worst_f <= 1e-4 * mean_a);
    }
    free(A);
}

/* ---- import hygiene: degenerate and duplicate triangles, units ---- */

/* The black 4 x 4 m plane under a 1000 cd Lambertian at 3 m (E = I0 h^2 / d^4), written in
 * unit u (metres times scale), with extra lines for damage. */
static void write_plane(const char *name, double scale, const char *unit, const char *extra)
{
    char obj[2048], ini[1024], objname[256];
    snprintf(obj, sizeof obj, "mtllib plane.mtl\nusemtl black\n"
             "v %g 0 %g\nv %g 0 %g\nv %g 0 %g\nv %g 0 %g\nf 1 3 2\nf 1 4 3\n%s",
             -2 * scale, -2 * scale, 2 * scale, -2 * scale, 2 * scale, 2 * scale, -2 * scale,
             2 * scale, extra);
    snprintf(objname, sizeof objname, "%s.obj", name);
    put(objname, obj);
    put("plane.mtl", "newmtl black\nKd 0 0 0\n");
    snprintf(ini, sizeof ini, "[venue]\nmodel = %s\nunit = %s\n[luminaire L]\n"
             "type = lambertian\nposition = 0, 3, 0\nintensity = 1000\n", objname, unit);
    snprintf(objname, sizeof objname, "%s.ini", name);
    put(objname, ini);
}

/* Worst relative error of E at the plane's caches against the closed form. */
static double plane_worst(const bake_result *r)
{
    double worst = 0;
    for (uint32_t i = 0; i < r->v.ncaches; i++) {
        const lux_cache *c = &r->v.caches[i];
        double dx = c->p[0], dy = 3.0 - c->p[1], dz = c->p[2];
        double d2 = dx * dx + dy * dy + dz * dz, want = 1000.0 * dy * dy / (d2 * d2);
        worst = fmax(worst, fabs(r->v.S[i] - want) / want);
    }
    return worst;
}

TEST(duplicates_degenerates_and_millimetres_change_nothing)
{
    /* 3 degenerate triangles (a repeated corner, a collinear one, a point), 2 copies of the
       first face (same winding, and back to back) */
    write_plane("clean", 1, "m", "");
    write_plane("dirty", 1, "m", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 1 2\nf 5 6 7\nf 5 5 5\n"
                                 "f 1 3 2\nf 2 3 1\nf 1 2 3\n");
    write_plane("mm", 1000, "mm", "");
    write_plane("mm_as_m", 1000, "m", "");
    bake_result r;
    capture cap;
    const char *names[3] = {"clean.ini", "dirty.ini", "mm.ini"};
    for (int k = 0; k < 3; k++) {
        memset(&cap, 0, sizeof cap);
        lux_status st = bake(names[k], k == 1 ? "dirty.lpv" : NULL, 0.25, 16, &r, &cap);
        CHECK_EQ_INT(st, LUX_OK);
        if (st == LUX_OK) {
            double w = plane_worst(&r);
            fprintf(stderr, "%s: %u caches, worst %.4g, degenerate %u, duplicates %u, "
                            "extent %.3g m\n", names[k], r.v.ncaches, w, r.mesh.n_degenerate,
                    r.mesh.n_duplicate, hyg_extent(&r.mesh));
            CHECK(r.v.ncaches > 100);
            CHECK(w <= 0.005); /* the clean case's tolerance */
            CHECK_EQ_INT(r.mesh.n_degenerate, k == 1 ? 3 : 0);
            CHECK_EQ_INT(r.mesh.n_duplicate, k == 1 ? 3 : 0); /* a copy, and two back to back */
            CHECK_NEAR(hyg_extent(&r.mesh), 4.0, 1e-4);
            CHECK(strstr(cap.text, "unit =") == NULL);
        }
        bake_result_free(&r);
    }
    /* millimetres read as metres: a 4 km model, and the warning names unit = */
    memset(&cap, 0, sizeof cap);
    CHECK_EQ_INT(bake("mm_as_m.ini", "mm_as_m.lpv", 200.0, 4, &r, &cap), LUX_OK);
    fprintf(stderr, "mm read as m: %s", cap.text);
    CHECK(strstr(cap.text, "unit = (now m)") != NULL);
    CHECK(strstr(cap.text, "4000 m across") != NULL);
    bake_result_free(&r);
    /* luxpaint info reports the same from the .lpv */
    if (LP != NULL) {
        char out[16384];
        CHECK_EQ_INT(run(out, sizeof out, "info %s/dirty.lpv", dir), 0);
        CHECK(strstr(out, "\ndegenerate_dropped 3\n") != NULL);
        CHECK(strstr(out, "\nduplicates_dropped 3\n") != NULL);
        CHECK(strstr(out, "\narea_m2 black 16\n") != NULL);
        CHECK(strstr(out, "\nextent_m 4\n") != NULL);
        CHECK(strstr(out, "# warning") == NULL);
        CHECK_EQ_INT(run(out, sizeof out, "info %s/mm_as_m.lpv", dir), 0);
        CHECK(strstr(out, "\nextent_m 4000\n") != NULL);
        CHECK(strstr(out, "# warning: the model is 4000 m across") != NULL);
        CHECK(strstr(out, "check unit = in [venue]") != NULL);
    }
}

/* ---- a shared interior damaged as exports are: every face flipped ---- */

/* Copy src to dst, swapping two corners of every face line ("f a b c" -> "f a c b") when
 * flip; 0 on failure. */
static int copy_obj(const char *src, const char *dst, int flip)
{
    FILE *in = fopen(src, "r"), *out = fopen(dst, "w");
    int ok = in != NULL && out != NULL;
    char line[1024];
    while (ok && fgets(line, sizeof line, in) != NULL) {
        char a[64], b[64], c[64];
        if (flip && line[0] == 'f' && sscanf(line, "f %63s %63s %63s", a, b, c) == 3)
            fprintf(out, "f %s %s %s\n", a, c, b);
        else
            fputs(line, out);
    }
    if (in)
        fclose(in);
    if (out)
        fclose(out);
    return ok;
}

static const char *OFFICE_VIEWS =
    "[view desk]\neye = 0.6, 0.6, 1.6\ntarget = 3, 4, 0.8\nfov = 60\nsize = 160x90\n"
    "[view back]\neye = 3.4, 5.2, 1.7\ntarget = 1.5, 1.0, 0.5\nfov = 65\nsize = 160x90\n";

static void office_ini(const char *name, const char *model)
{
    char ini[8192];
    int n = snprintf(ini, sizeof ini, "[venue]\nmodel = %s\nunit = m\nup = z\n%s", model,
                     OFFICE_VIEWS);
    for (int i = 0; i < 12; i++)
        n += snprintf(ini + n, sizeof ini - (size_t)n,
                      "[luminaire L%d]\ntype = %s\nposition = %.2f, %.2f, 2.6\nintensity = %d\n"
                      "%s",
                      i, i % 3 == 2 ? "spot" : "lambertian", 0.6 + 1.0 * (i % 3),
                      0.6 + 1.4 * (i / 3), i % 3 == 2 ? 4000 : 800,
                      i % 3 == 2 ? "beam = 40\naim = 2, 3, 0\n" : "");
    put(name, ini);
}

/* Render view of lpv in mode, direct light per pixel or from the caches, into L; 1 on
 * success. */
static int render_mode(const char *lpv, const char *view, const char *mode, const char *direct,
                       float *L)
{
    char out[8192], pfm[700];
    snprintf(pfm, sizeof pfm, "%s/%s-%s-%s-%s.pfm", dir, lpv, view, mode, direct);
    int rc = run(out, sizeof out,
                 "render %s/%s --look %s/office-all.ini --view %s --mode %s --direct %s -o %s",
                 dir, lpv, dir, view, mode, direct, pfm);
    if (rc != 0)
        fprintf(stderr, "render %s %s: %s", lpv, view, out);
    return rc == 0 && pfm_load(pfm, 160, 90, L);
}

TEST(flipped_shared_interior_renders_lit_and_measures_the_same)
{
    const char *sh = th_shared();
    if (LP == NULL || sh == NULL)
        SKIP("LUXPAINT not set or ../shared absent");
    char src[1024], dst[1024];
    snprintf(src, sizeof src, "%s/scenes/office-renderpark/office2.obj", sh);
    FILE *probe = fopen(src, "r");
    if (probe == NULL)
        SKIP("office-renderpark not in ../shared/scenes");
    fclose(probe);
    snprintf(dst, sizeof dst, "%s/office2.obj", dir);
    CHECK(copy_obj(src, dst, 0));
    snprintf(dst, sizeof dst, "%s/flipped.obj", dir);
    CHECK(copy_obj(src, dst, 1));
    snprintf(src, sizeof src, "%s/scenes/office-renderpark/office2.mtl", sh);
    snprintf(dst, sizeof dst, "%s/office2.mtl", dir);
    CHECK(copy_obj(src, dst, 0));
    office_ini("office.ini", "office2.obj");
    office_ini("flipped.ini", "flipped.obj");
    char look[1024] = "[look]\n";
    for (int i = 0; i < 12; i++)
        snprintf(look + strlen(look), sizeof look - strlen(look), "L%d = 1\n", i);
    put("office-all.ini", look);
    bake_result clean, flip;
    lux_status a = bake("office.ini", "office.lpv", 0.25, 128, &clean, NULL);
    lux_status b = bake("flipped.ini", "flipped.lpv", 0.25, 128, &flip, NULL);
    CHECK_EQ_INT(a, LUX_OK);
    CHECK_EQ_INT(b, LUX_OK);
    if (a != LUX_OK || b != LUX_OK) {
        bake_result_free(&clean);
        bake_result_free(&flip);
        return;
    }
    fprintf(stderr, "office: faces lit against their winding %u clean, %u flipped (of %u)\n",
            clean.cs.faces_flipped, flip.cs.faces_flipped, flip.v.ntris);
    CHECK(flip.cs.faces_flipped > flip.v.ntris / 2);
    /* no black surfaces: every surface pixel (one that reflects: not a black window, not
     * sky) above 1 % of the view's median luminance with all luminaires on, in every view,
     * with the direct light per pixel (render's default) and from the caches alone, in
     * the flipped model and the clean one. */
    float *L = malloc(160 * 90 * sizeof *L), *R = malloc(160 * 90 * sizeof *R);
    float *srt = malloc(160 * 90 * sizeof *srt);
    static const char *views[2] = {"desk", "back"}, *lpvs[2] = {"flipped.lpv", "office.lpv"};
    static const char *modes[2] = {"pixel", "cache"};
    for (int v = 0; v < 2; v++)
        for (int f = 0; f < 2; f++)
            for (int md = 0; md < 2; md++) {
                if (!render_mode(lpvs[f], views[v], "albedo", modes[md], R) ||
                    !render_mode(lpvs[f], views[v], "lit", modes[md], L)) {
                    CHECK(0);
                    continue;
                }
                size_t n = 0;
                for (size_t i = 0; i < 160 * 90; i++)
                    if (R[i] > 0.005f)
                        srt[n++] = L[i];
                qsort(srt, n, sizeof *srt, cmp_f);
                double med = n ? srt[n / 2] : 0, least = n ? srt[0] : 0;
                size_t dark = 0;
                for (size_t i = 0; i < 160 * 90; i++)
                    if (R[i] > 0.005f && !(L[i] > 0.01 * med)) {
                        dark++;
                        fprintf(stderr, "  dark pixel %zu,%zu: %.3g cd/m2\n", i % 160, i / 160,
                                (double)L[i]);
                    }
                fprintf(stderr, "%s, view %s, direct %s: %zu surface pixels, median %.1f "
                                "cd/m2, darkest %.2f (%.2f %% of it), %zu at or below 1 %%\n",
                        lpvs[f], views[v], modes[md], n, med, least, 100 * least / med, dark);
                CHECK(n > 160 * 90 / 2);
                CHECK(med > 0);
                CHECK_EQ_INT(dark, 0);
            }
    free(L);
    free(R);
    free(srt);
    /* measure agrees with the unflipped bake at 20 points spread over the caches */
    int compared = 0;
    double worst = 0;
    for (uint32_t k = 0; k < 20; k++) {
        const lux_cache *c = &clean.v.caches[(size_t)k * clean.v.ncaches / 20];
        char out[2][4096];
        double e[2];
        for (int q = 0; q < 2; q++) {
            int rc = run(out[q], sizeof out[q],
                         "measure %s/%s --look %s/office-all.ini --at %.6f,%.6f,%.6f "
                         "--normal %.6f,%.6f,%.6f", dir, q ? "flipped.lpv" : "office.lpv", dir,
                         (double)c->p[0], (double)c->p[1], (double)c->p[2], (double)c->n[0],
                         (double)c->n[1], (double)c->n[2]);
            const char *p = strstr(out[q], "illuminance_lux ");
            e[q] = rc == 0 && p ? strtod(p + 16, NULL) : NAN;
        }
        CHECK(isfinite(e[0]) && isfinite(e[1]));
        if (!(isfinite(e[0]) && isfinite(e[1])))
            continue;
        double rel = fabs(e[1] - e[0]) / fmax(e[0], 1e-3);
        worst = fmax(worst, rel);
        compared++;
    }
    fprintf(stderr, "measure at %d points, flipped against clean: worst relative difference "
                    "%.2e\n", compared, worst);
    CHECK_EQ_INT(compared, 20);
    CHECK(worst <= 0.02);
    bake_result_free(&clean);
    bake_result_free(&flip);
}


/* ---- no light across a wall standing on one floor mesh ---- */

/* An open-topped 4 x 2.5 x 3 m box (y up, black walls, no ceiling) whose grey floor is one
 * mesh of two triangles running on under a black full-height partition (x 1.99..2.01, all
 * of z): the floor is one connected part and one plane on both sides of it. A Lambertian
 * source over each half, the west one 20 times the east's; bounces = 0, so each half's
 * floor is I cos cos / d^2 of its own source only (the partition hides the other), up to
 * the wall's foot. The same bake written without the caches' reach is the control: there
 * the caches of one side are blended into the other within a cache radius of the wall. */
static const double WSRC[3] = {1.0, 2.3, 1.5}, ESRC[3] = {3.0, 2.3, 1.5};
static const double WI0 = 1000.0, EI0 = 50.0;
#define WALL_X0 1.99
#define WALL_X1 2.01

static void write_partition(void)
{
    put("part.obj", "mtllib part.mtl\n"
                    "v 0 0 0\nv 4 0 0\nv 4 0 3\nv 0 0 3\n"
                    "v 0 2.5 0\nv 4 2.5 0\nv 4 2.5 3\nv 0 2.5 3\n"
                    "usemtl floor\nf 1 3 2\nf 1 4 3\n"
                    "usemtl black\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\n"
                    "f 4 1 5\nf 4 5 8\n"
                    "v 1.99 0 0\nv 2.01 0 0\nv 2.01 0 3\nv 1.99 0 3\n"
                    "v 1.99 2.5 0\nv 2.01 2.5 0\nv 2.01 2.5 3\nv 1.99 2.5 3\n"
                    "usemtl partition\n"
                    "f 9 13 16\nf 9 16 12\nf 10 11 15\nf 10 15 14\nf 13 14 15\nf 13 15 16\n");
    put("part.mtl", "newmtl floor\nKd 0.5 0.5 0.5\nnewmtl black\nKd 0 0 0\n"
                    "newmtl partition\nKd 0 0 0\n");
    char ini[2048];
    snprintf(ini, sizeof ini,
             "[venue]\nmodel = part.obj\n[bake]\nbounces = 0\n"
             "[luminaire W]\ntype = lambertian\nposition = %g, %g, %g\nintensity = %g\n"
             "[luminaire E]\ntype = lambertian\nposition = %g, %g, %g\nintensity = %g\n"
             "[view top]\neye = 2, 4, 1.5\ntarget = 2, 0, 1.5\nfov = 40\nsize = 240x180\n",
             WSRC[0], WSRC[1], WSRC[2], WI0, ESRC[0], ESRC[1], ESRC[2], EI0);
    put("part.ini", ini);
}

/* The floor pixels of the top view (240 x 180) against each half's closed form: the worst
 * relative error within one cache radius of the partition's foot (from 3 cm off it) and
 * farther than that (from 3 cm off the room's walls), per side; the darkest-to-brightest
 * step toward the wall on the dim side is what a leak shows. */
typedef struct side_err {
    double near_w, far_w, near_e, far_e; /* worst relative error: west/east, near/far */
    int n_near, n_far;
} side_err;

static side_err partition_errors(const view_cam *cam, const float *L, double radius)
{
    side_err e = {0, 0, 0, 0, 0, 0};
    static const double rc[4] = {-1, -1, -1, -1}, up[3] = {0, 1, 0};
    for (uint32_t y = 0; y < cam->h; y++)
        for (uint32_t x = 0; x < cam->w; x++) {
            plane_px q;
            if (!on_plane(cam, x, y, 1, 0.0, rc, &q))
                continue;
            double px = q.p[0], pz = q.p[2];
            if (px < 0.03 || px > 3.97 || pz < 0.03 || pz > 2.97)
                continue; /* the room's own corners */
            int west = px < WALL_X0;
            double dw = west ? WALL_X0 - px : px - WALL_X1;
            if (dw < 0.03)
                continue; /* the foot itself (and the partition seen from above) */
            double cf = RHO * (west ? lamb_lux(WSRC, WI0, q.p, up) : lamb_lux(ESRC, EI0, q.p, up)) /
                        M_PI;
            double rel = fabs(L[(size_t)y * cam->w + x] - cf) / cf;
            int near = dw < radius;
            double *slot = west ? (near ? &e.near_w : &e.far_w) : (near ? &e.near_e : &e.far_e);
            *slot = fmax(*slot, rel);
            if (near)
                e.n_near++;
            else
                e.n_far++;
        }
    return e;
}

TEST(a_wall_on_one_floor_mesh_lets_no_light_across)
{
    if (LP == NULL)
        SKIP("LUXPAINT not set");
    write_partition();
    put("both.ini", "[look]\nW = 1\nE = 1\n");
    bake_result r;
    lux_status st = bake("part.ini", "part.lpv", SPACING, 16, &r, NULL);
    CHECK_EQ_INT(st, LUX_OK);
    if (st != LUX_OK)
        return;
    CHECK(r.v.cache_reach != NULL);
    /* the floor is one part on both sides of the partition */
    uint32_t fpart = UINT32_MAX, parts_w = 0, parts_e = 0, blocked = 0;
    for (uint32_t i = 0; i < r.v.ncaches; i++) {
        const lux_cache *c = &r.v.caches[i];
        if (strcmp(r.v.surfaces[c->surface].material, "floor") != 0)
            continue;
        if (fpart == UINT32_MAX)
            fpart = r.v.cache_part[i];
        if (r.v.cache_part[i] == fpart)
            *(c->p[0] < 2 ? &parts_w : &parts_e) += 1;
        for (int k = 0; k < LUX_REACH_DIRS; k++)
            blocked += fabsf(c->p[0] - 2.0f) < c->r &&
                       r.v.cache_reach[(size_t)i * LUX_REACH_DIRS + (size_t)k] != LUX_REACH_CLEAR;
    }
    fprintf(stderr, "partition room: %u caches, floor caches on the floor's part: %u west, %u "
                    "east; %u reach probes near the wall blocked\n",
            r.v.ncaches, parts_w, parts_e, blocked);
    CHECK(parts_w > 100 && parts_e > 100);
    CHECK(blocked > 50);
    const double radius = r.v.caches[0].r;
    /* the control: the same venue without the caches' reach */
    char p[1024];
    snprintf(p, sizeof p, "%s/part_noreach.lpv", dir);
    lux_venue nr = r.v;
    nr.cache_reach = NULL;
    lux_diag d;
    memset(&d, 0, sizeof d);
    CHECK_EQ_INT(lpv_write(p, &nr, NULL, NULL, &d), LUX_OK);
    bake_result_free(&r);
    put("all.ini", "[look]\nW = 1\nE = 1\n");
    const uint32_t w = 240, h = 180;
    float *A = malloc((size_t)w * h * sizeof *A), *B = malloc((size_t)w * h * sizeof *B);
    view_cam cam;
    lux_view vw = {.name = "top", .eye = {2, 4, 1.5f}, .target = {2, 0, 1.5f}, .fov_deg = 40,
                   .width = w, .height = h};
    lux_venue vv;
    memset(&vv, 0, sizeof vv);
    vv.up = 1;
    CHECK(view_of(&cam, &vv, &vw, 0, 0, NULL) == LUX_OK);
    /* the cache path (all light from the caches, as the solve sees it) is where a leak
       would show with bounces = 0; tolerances as the rug's: 6 % inside, 12 % at rims */
    if (render_pfm("part.lpv", "top", "cache", A, w, h) &&
        render_pfm("part_noreach.lpv", "top", "cache", B, w, h)) {
        side_err a = partition_errors(&cam, A, radius), b = partition_errors(&cam, B, radius);
        fprintf(stderr, "with reach: within %.2f m of the wall: west %.3f east %.3f; farther: "
                        "west %.3f east %.3f (%d / %d pixels)\n",
                radius, a.near_w, a.near_e, a.far_w, a.far_e, a.n_near, a.n_far);
        fprintf(stderr, "without (control): within: west %.3f east %.3f; farther: west %.3f "
                        "east %.3f\n", b.near_w, b.near_e, b.far_w, b.far_e);
        CHECK(a.n_near > 1000 && a.n_far > 10000);
        CHECK(a.near_w <= 0.12 && a.near_e <= 0.12);
        CHECK(a.far_w <= 0.12 && a.far_e <= 0.12);
        /* the control leaks: the dim side steps up toward the wall, the bright one darkens */
        CHECK(b.near_e > 0.5 && b.near_w > 0.12);
    } else {
        CHECK(0);
    }
    /* per pixel the direct light is exact at every pixel; the caches add S - S_direct, 0
       here: both sides hold to the compression error whether or not the reach is there */
    if (render_pfm("part.lpv", "top", "pixel", A, w, h)) {
        side_err a = partition_errors(&cam, A, radius);
        fprintf(stderr, "per pixel: within: west %.4f east %.4f; farther: west %.4f east %.4f\n",
                a.near_w, a.near_e, a.far_w, a.far_e);
        CHECK(a.near_w <= 0.01 && a.near_e <= 0.01 && a.far_w <= 0.01 && a.far_e <= 0.01);
    } else {
        CHECK(0);
    }
    free(A);
    free(B);
}

int main(void)
{
    LP = getenv("LUXPAINT");
    th_scratch(dir, sizeof dir, "bakevenue");
    RUN(rug_and_poster_show_no_blotch_and_leave_the_floor_alone);
    RUN(touching_objects_and_a_partition_of_one_material_do_not_blend);
    RUN(a_wall_on_one_floor_mesh_lets_no_light_across);
    RUN(duplicates_degenerates_and_millimetres_change_nothing);
    RUN(flipped_shared_interior_renders_lit_and_measures_the_same);
    return TEST_DONE();
}
