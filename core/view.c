/* Camera frames, projection and pixel rays; see view.h for the pixel convention. */
#include "view.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vec3.h"
#include "photo.h"


lux_status view_setup(view_cam *c, const float eye[3], const float target[3], float fov_deg,
                      uint32_t up_axis, uint32_t w, uint32_t h, lux_diag *d)
{
    memset(c, 0, sizeof *c);
    if (w == 0 || h == 0 || w > VIEW_MAX_SIDE || h > VIEW_MAX_SIDE)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "image size %ux%u must be 1..%u per side",
                            w, h, VIEW_MAX_SIDE);
    if (!(fov_deg > 0.0f && fov_deg < 180.0f))
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "fov %g must be in (0, 180) degrees",
                            (double)fov_deg);
    if (up_axis > 2)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "up axis %u is not x, y or z", up_axis);
    for (int k = 0; k < 3; k++) {
        if (!isfinite(eye[k]) || !isfinite(target[k]))
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "eye and target must be finite");
        c->eye[k] = eye[k];
        c->fwd[k] = (double)target[k] - (double)eye[k];
    }
    if (unit3(c->fwd) <= 1e-9)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "eye and target are the same point");
    double upv[3] = {0, 0, 0};
    upv[up_axis] = 1.0;
    cross3(c->fwd, upv, c->right);
    if (unit3(c->right) < 1e-6) { /* looking along the vertical: take the next axis */
        upv[up_axis] = 0.0;
        upv[(up_axis + 1) % 3] = 1.0;
        cross3(c->fwd, upv, c->right);
        unit3(c->right);
    }
    cross3(c->right, c->fwd, c->up);
    unit3(c->up);
    c->tan_half = tan((double)fov_deg * LUX_PI / 360.0);
    c->w = w;
    c->h = h;
    c->aspect = (double)w / (double)h;
    return LUX_OK;
}

void view_size(const lux_view *view, uint32_t *w, uint32_t *h)
{
    int given = view != NULL && view->width > 0 && view->height > 0;
    *w = given ? view->width : VIEW_DEFAULT_W;
    *h = given ? view->height : VIEW_DEFAULT_H;
}

lux_status view_of(view_cam *c, const lux_venue *v, const lux_view *view, uint32_t w,
                   uint32_t h, lux_diag *d)
{
    if (w == 0 || h == 0)
        view_size(view, &w, &h);
    lux_status st = view_setup(c, view->eye, view->target, view->fov_deg, v->up, w, h, d);
    if (st != LUX_OK && d != NULL) {
        char msg[sizeof d->msg];
        snprintf(msg, sizeof msg, "%s", d->msg);
        lux_diag_set(d, st, 0, NULL, "view '%s': %s", view->name, msg);
    }
    return st;
}

lux_status view_find(const lux_venue *v, const char *name, const lux_view **out,
                     lux_diag *d)
{
    for (uint32_t i = 0; i < v->nviews; i++) {
        if (strcmp(v->views[i].name, name) == 0) {
            *out = &v->views[i];
            return LUX_OK;
        }
    }
    *out = NULL;
    return lux_diag_set(d, LUX_EINVAL, 0, NULL, "unknown view '%s' (the venue has %u)", name,
                        v->nviews);
}

int view_project(const view_cam *c, const double p[3], double *px, double *py,
                 double *depth)
{
    double r[3] = {p[0] - c->eye[0], p[1] - c->eye[1], p[2] - c->eye[2]};
    double z = dot3(r, c->fwd);
    *depth = z;
    if (!(z > 0)) {
        *px = *py = 0;
        return 0;
    }
    double nx = dot3(r, c->right) / (z * c->tan_half * c->aspect);
    double ny = dot3(r, c->up) / (z * c->tan_half);
    *px = (nx + 1.0) * 0.5 * (double)c->w;
    *py = (1.0 - ny) * 0.5 * (double)c->h;
    return 1;
}

void view_ray(const view_cam *c, double px, double py, double dir[3])
{
    double nx = 2.0 * px / (double)c->w - 1.0;
    double ny = 1.0 - 2.0 * py / (double)c->h;
    double a = nx * c->tan_half * c->aspect, b = ny * c->tan_half;
    for (int k = 0; k < 3; k++)
        dir[k] = c->fwd[k] + a * c->right[k] + b * c->up[k];
    unit3(dir);
}

void view_gl_matrix(const view_cam *c, double near, double far, float m[16])
{
    /* Rows of the view-projection matrix: clip = P * V * (p, 1). The y row is negated so
     * that GL's window y (bottom-up) counts image rows top-down. */
    double sx = 1.0 / (c->tan_half * c->aspect), sy = -1.0 / c->tan_half;
    double A = (far + near) / (far - near), B = -2.0 * far * near / (far - near);
    double rows[4][4];
    const double *axes[3] = {c->right, c->up, c->fwd};
    double scale[3] = {sx, sy, A};
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 3; k++)
            rows[i][k] = scale[i] * axes[i][k];
        rows[i][3] = -scale[i] * dot3(axes[i], c->eye);
    }
    rows[2][3] += B;
    for (int k = 0; k < 3; k++)
        rows[3][k] = c->fwd[k];
    rows[3][3] = -dot3(c->fwd, c->eye);
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            m[j * 4 + i] = (float)rows[i][j];
}

lux_status view_parse_size(const char *s, uint32_t *w, uint32_t *h, lux_diag *d)
{
    char *end;
    unsigned long a = strtoul(s, &end, 10);
    if (end == s || (*end != 'x' && *end != 'X'))
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "size '%s' is not WxH", s);
    const char *s2 = end + 1;
    unsigned long b = strtoul(s2, &end, 10);
    if (end == s2 || *end != '\0')
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "size '%s' is not WxH", s);
    if (a == 0 || b == 0 || a > VIEW_MAX_SIDE || b > VIEW_MAX_SIDE)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "size '%s' must be 1..%u per side", s,
                            VIEW_MAX_SIDE);
    *w = (uint32_t)a;
    *h = (uint32_t)b;
    return LUX_OK;
}
