/* Painted strokes as plain data: what a [paint NAME] section of TARGETS.ini, the command
 * line of `luxpaint paint` and a stroke from serve's browser say. The targets parser
 * (config/targets.c) fills these arrays and knows nothing else of painting; the painter
 * (core/paint.h) reads them. No allocation: paint_list_init carves a caller block. */
#ifndef LUX_STROKE_H
#define LUX_STROKE_H

#include <stddef.h>
#include <stdint.h>

#include "limits.h"
#include "status.h"

typedef struct paint_stroke {   /* one dab of the brush in a view */
    float x, y;                 /* disc centre, pixels (origin top-left, y down) */
    float r;                    /* radius, pixels: pixels whose centre lies within r */
    float L;                    /* target luminance, cd/m^2 (>= 0) */
} paint_stroke;

typedef struct paint_section {  /* one [paint NAME] section, or one paint command */
    char name[LUX_NAME_MAX];    /* "" when not from a file */
    int line;                   /* line of the section header (0: not from a file) */
    char view[LUX_NAME_MAX];    /* the view painted on */
    char image[LUX_TEXT_MAX];   /* png = FILE as written ("" when strokes are given); a
                                   relative path starts at paint_env.dir */
    int has_exposure;           /* exposure = EV given (else the view's) */
    double exposure_ev;
    const paint_stroke *strokes;
    uint32_t nstrokes;          /* at most CFG_PAINT_STROKES_MAX */
} paint_section;

/* The [paint] sections of one targets file, in file order, in caller-owned arrays. */
typedef struct paint_list {
    paint_section *sec;         /* (size sec_cap) NULL: sections are checked and counted
                                   in nsec (from their header on) but not kept: a reader
                                   that ignores painting, or one sizing the painter */
    uint32_t nsec, sec_cap;
    paint_stroke *strokes;      /* (size stroke_cap) every section's strokes, in order */
    uint32_t nstrokes, stroke_cap;
    double max_radius;          /* the widest stroke's radius, pixels (0: none) */
    uint32_t nimages;           /* sections that paint a png = */
    uint32_t ncaches;
    uint8_t *later;             /* (size ncaches, when sec) 1 where a [target] section or
                                   [caches] line after the last [paint] section set the
                                   cache's target: it overrides the painted light there
                                   (later sections override earlier ones) */
} paint_list;

/* Bytes of the block paint_list_init needs for PAINT_SECTIONS_MAX sections,
 * PAINT_STROKES_MAX strokes and ncaches caches (alignment included). */
size_t paint_list_bytes(uint32_t ncaches);

/* Carve the arrays from mem; the list starts empty. Errors: LUX_ENOMEM (block too small). */
lux_status paint_list_init(paint_list *l, uint32_t ncaches, void *mem, size_t bytes);

/* Empty the list (nothing kept, nothing set later). */
void paint_list_clear(paint_list *l);

#endif
