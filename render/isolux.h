/* Iso-lux pictures on the CPU: false colour in lux bands, iso-lines where the band
 * changes, a legend drawn into the image (band colours, their lux values, the unit, the
 * scale) with a small built-in 5x7 bitmap font, grid points as coloured dots, and the
 * plan of one calculation grid. Images are 8-bit RGB, row 0 at the top. The renderer gives
 * the per-pixel illuminance (rnd.h RND_ISOLUX: r->lum holds lux); nothing here allocates. */
#ifndef LUX_ISOLUX_H
#define LUX_ISOLUX_H

#include <stddef.h>
#include <stdint.h>

#include "../core/venue.h"
#include "../core/view.h"

/* ISO_MAX_BANDS: core/limits.h */

/* Bands [k step, (k + 1) step) for k < nbands - 1; the last band is every value from
 * (nbands - 1) step up. step is 1, 2, 2.5 or 5 times a power of ten. */
typedef struct iso_scale {
    double step;   /* lux */
    int nbands;    /* 2..ISO_MAX_BANDS */
} iso_scale;

/* The scale for values up to emax (lux): the smallest nice step with at most 10 bands
 * below emax. emax <= 0 gives step 1. */
void iso_scale_auto(iso_scale *s, double emax);

/* Band of e (0 .. nbands-1; negative values are band 0). */
int iso_band(const iso_scale *s, double e);

/* Colour of band k of n (distinct for every k: a colour maps back to one band). */
void iso_band_rgb(int k, int n, uint8_t rgb[3]);

/* Band of an exact band colour, or -1 when rgb is none of the n band colours. */
int iso_rgb_band(const uint8_t rgb[3], int n);

/* Paint rgb (size 3*w*h) where mask is set with the band colour of lux, and iso-lines
 * (near black) on the pixels whose band differs from their right or lower neighbour. */
void iso_paint(uint8_t *rgb, uint32_t w, uint32_t h, const float *lux, const uint8_t *mask,
               const iso_scale *s);

/* The legend box in the lower right corner: a title, one swatch per band with its range
 * "A - B lx" (the top band "> A lx"), largest first. */
void iso_legend(uint8_t *rgb, uint32_t w, uint32_t h, const iso_scale *s, const char *title);

/* Text at (x, y) (top left of the first glyph), glyph cells 6x9 pixels times zoom. */
void iso_text(uint8_t *rgb, uint32_t w, uint32_t h, int x, int y, const char *text,
              const uint8_t col[3], int zoom);

/* Width in pixels of text at zoom. */
int iso_text_width(const char *text, int zoom);

/* Grid points seen by cam as dots in their band colour (dark outline); visible(ctx, px,
 * py, depth) (may be NULL) says whether a point at that pixel and distance from the eye
 * is in front of the surfaces. e[k] is the illuminance of point g->first + k. Returns the
 * number of dots drawn. */
uint32_t iso_points(uint8_t *rgb, const view_cam *cam, const lux_venue *v, const lux_grid *g,
                    const double *e, const iso_scale *s,
                    int (*visible)(void *ctx, double px, double py, double depth), void *ctx);

/* The plan of grid g (values e[k] of its points): the grid's own 2D layout (plane: the
 * plan axes, x right and the second axis down; vertical: along the line and up; surface:
 * projected along its mean normal's largest axis) filling rgb (size 3*w*h) with a margin,
 * bilinear between the points of plane and vertical grids, cells around the points of
 * surface grids; iso-lines, the legend and a title line. */
void iso_plan(uint8_t *rgb, uint32_t w, uint32_t h, float *lux, uint8_t *mask,
              const lux_venue *v, const lux_grid *g, const double *e, const iso_scale *s,
              const char *title);
/* (lux and mask: caller's scratch, size w*h each) */

#endif
