/* render --mode isolux: see lp_isolux.h. */
#include "lp_isolux.h"

#include <math.h>
#include <stdio.h>

#include "../core/gridlux.h"

typedef struct vis_ctx {
    rnd_ctx *r;
    const view_cam *cam;
} vis_ctx;

/* A grid point is seen unless a surface at its pixel is clearly nearer the eye. */
static int visible(void *ctx, double px, double py, double depth)
{
    vis_ctx *c = ctx;
    float pos[3], nrm[3];
    if (!rnd_probe(c->r, (uint32_t)px, (uint32_t)py, pos, nrm))
        return 1;
    double d2 = 0;
    for (int k = 0; k < 3; k++)
        d2 += (pos[k] - c->cam->eye[k]) * (pos[k] - c->cam->eye[k]);
    return sqrt(d2) >= depth - 0.02 - 0.01 * depth;
}

void lp_isolux_paint(rnd_ctx *r, const view_cam *cam, const lux_venue *v,
                     const double *levels, double *gbuf, FILE *info)
{
    double emax = 0;
    const uint32_t w = rnd_width(r), h = rnd_height(r);
    const size_t n = (size_t)w * h;
    const float *lum = rnd_lum(r);
    const uint8_t *mask = rnd_mask(r);
    uint8_t *rgb = rnd_rgb(r);
    for (size_t i = 0; i < n; i++)
        if (mask[i] && lum[i] > emax)
            emax = lum[i];
    double *ed = gbuf, *eb = gbuf + v->ngpoints + 1;
    for (uint32_t k = 0; k < v->ngrids; k++) { /* the scale covers the grids too */
        gridlux_light(v, &v->grids[k], levels, ed, eb);
        for (uint32_t q = 0; q < v->grids[k].npoints; q++)
            emax = fmax(emax, ed[q] + eb[q]);
    }
    iso_scale s;
    iso_scale_auto(&s, emax);
    iso_paint(rgb, w, h, lum, mask, &s);
    uint32_t dots = 0;
    vis_ctx vc = {r, cam};
    for (uint32_t k = 0; k < v->ngrids; k++) {
        const lux_grid *g = &v->grids[k];
        gridlux_light(v, g, levels, ed, eb);
        for (uint32_t q = 0; q < g->npoints; q++)
            ed[q] += eb[q];
        dots += iso_points(rgb, cam, v, g, ed, &s, visible, &vc);
    }
    iso_legend(rgb, w, h, &s, "illuminance, lx");
    if (info != NULL)
        fprintf(info, "isolux_step_lux %g\nisolux_bands %d\nisolux_max_lux %.6g\ngrid_dots %u\n", s.step,
           s.nbands, emax, dots);
}
