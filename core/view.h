/* Pinhole cameras for previews and painting. A view looks from eye at target with a
 * vertical field of view; "up" is the venue's vertical axis. Pixels: origin at the top-left
 * corner, x right, y down, pixel (i, j) has its centre at (i + 0.5, j + 0.5).
 * Invariants of a view_cam: fwd, right, up orthonormal (right = fwd x up_axis), w, h > 0. */
#ifndef LUX_VIEW_H
#define LUX_VIEW_H

#include <stdint.h>

#include "status.h"
#include "venue.h"
#include "limits.h"

#define VIEW_DEFAULT_W 1280u
#define VIEW_DEFAULT_H 720u

typedef struct view_cam {
    double eye[3];
    double fwd[3], right[3], up[3]; /* orthonormal camera frame */
    double tan_half;                /* tan(fov / 2), vertical */
    double aspect;                  /* w / h */
    uint32_t w, h;                  /* image size, pixels */
} view_cam;

/* Build a camera. fov_deg in (0, 180), eye != target, w, h in 1..VIEW_MAX_SIDE, up_axis
 * 0..2 (x, y, z). A view looking straight along the up axis takes the next axis as up.
 * Errors: LUX_EINVAL with the reason in d. */
lux_status view_setup(view_cam *c, const float eye[3], const float target[3], float fov_deg,
                      uint32_t up_axis, uint32_t w, uint32_t h, lux_diag *d);

/* The camera of a venue view at size w x h (0, 0: the view's own size, else 1280x720).
 * Errors: as view_setup, with the view named in the diag. */
lux_status view_of(view_cam *c, const lux_venue *v, const lux_view *view, uint32_t w,
                   uint32_t h, lux_diag *d);

/* The image size of a view: its size = WxH, or the default 1280x720. */
void view_size(const lux_view *view, uint32_t *w, uint32_t *h);

/* Find [view NAME] in v. Errors: LUX_EINVAL ("unknown view NAME"). */
lux_status view_find(const lux_venue *v, const char *name, const lux_view **out,
                     lux_diag *d);

/* Project world point p to continuous pixel coordinates (px, py) and its depth along fwd
 * (metres). Returns 0 when p is not in front of the eye (depth <= 0), else 1; the point may
 * still fall outside [0, w) x [0, h). */
int view_project(const view_cam *c, const double p[3], double *px, double *py,
                 double *depth);

/* Unit direction of the ray from the eye through continuous pixel coordinates (px, py). */
void view_ray(const view_cam *c, double px, double py, double dir[3]);

/* Column-major view-projection matrix for OpenGL with depth range [near, far]. Its window
 * y equals the image y above (row 0 at the top), so a read-back row 0 is the top row. */
void view_gl_matrix(const view_cam *c, double near, double far, float m[16]);

/* Parse "WxH" (e.g. "1280x720") into w, h. Errors: LUX_EINVAL (zero, malformed, > max). */
lux_status view_parse_size(const char *s, uint32_t *w, uint32_t *h, lux_diag *d);

#endif
