/* The .lpv format shared by the loader (lpv.c) and the writer (lpv_write.c): the header
 * layout, the section table, and the codec that both directions run (lpv_io: one function
 * per record, used to write and to read, so the two cannot drift apart). Internal to
 * core/lpv*.c; callers use lpv.h. */
#ifndef LUX_LPV_FMT_H
#define LUX_LPV_FMT_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "ies.h"
#include "venue.h"

#define LPV_MAGIC "LUXPVEN"  /* 8 bytes with the NUL */
#define LPV_NSECT 14
#define LPV_NSECT_V2 11 /* version 2 files: the sections before the low-rank ones */
#define LPV_NCOUNTS 9
#define LPV_HEADER_FOR(ns) ((size_t)(8 + 4 + 4 + LPV_NCOUNTS * 4 + 8 + (ns) * 32 + 4))
#define LPV_HEADER_BYTES LPV_HEADER_FOR(LPV_NSECT)

/* The counts' bounds, LPV_MAX_*, are in limits.h (through venue.h). */

/* S holds the bounced part of the transfer (the whole of it when the venue has no split),
 * S_direct its direct part (no columns when there is no split), photometry the LM-63
 * tables of ies luminaires, grids the calculation grids with their rows. The loader sums
 * the two parts of S after both are read. */
/* Version 3 (issue 17): a low-rank venue (lux_venue.s_form) stores S as S_direct_sparse
 * (zstd of u32 ptr[nlum+1], u32 cache[nnz], f32 lux[nnz]) and S_lowrank (zstd of u32 k,
 * f32 recorded error, f32 U[m*k], f32 C[k*nlum]), both lossless, with S and S_direct
 * empty; a dense venue leaves those two empty. */
enum { SEC_META, SEC_SURF, SEC_CACHE, SEC_LUM, SEC_VIEW, SEC_VERT, SEC_TRI, SEC_S, SEC_GRID,
       SEC_SD, SEC_PHOT, SEC_SDS, SEC_SLR, SEC_REACH };
extern const char *const lpv_sec_name[LPV_NSECT]; /* the sections' names, for messages */

/* --- record codec ------------------------------------------------------------------- */

typedef struct lpv_io {
    unsigned char *p; /* buffer (NULL when only measuring) */
    size_t len, pos;  /* capacity and cursor */
    int writing;      /* 1: encode into p, 0: decode from p */
    int bad;          /* set on overrun or a non-finite / unterminated value */
} lpv_io;

/* The primitives, inline: the loader runs them once per stored number. */
static inline void io_bytes(lpv_io *c, void *v, size_t n)
{
    if (c->bad || n > c->len - c->pos) {
        c->bad = 1;
        return;
    }
    if (c->p != NULL) {
        if (c->writing)
            memcpy(c->p + c->pos, v, n);
        else
            memcpy(v, c->p + c->pos, n);
    }
    c->pos += n;
}

static inline void io_u32(lpv_io *c, uint32_t *v)
{
    unsigned char b[4] = {0}; /* zeroed: inlined, gcc cannot see io_bytes fill it */
    if (c->writing)
        for (int i = 0; i < 4; i++)
            b[i] = (unsigned char)(*v >> (8 * i));
    io_bytes(c, b, 4);
    if (!c->writing && !c->bad && c->p != NULL)
        *v = (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static inline void io_u64(lpv_io *c, uint64_t *v)
{
    uint32_t lo = (uint32_t)*v, hi = (uint32_t)(*v >> 32);
    io_u32(c, &lo);
    io_u32(c, &hi);
    if (!c->writing)
        *v = (uint64_t)hi << 32 | lo;
}

static inline void io_f32(lpv_io *c, float *v)
{
    uint32_t u;
    memcpy(&u, v, 4);
    io_u32(c, &u);
    if (!c->writing) {
        memcpy(v, &u, 4);
        if (!isfinite(*v))
            c->bad = 1;
    }
}

static inline void io_f32v(lpv_io *c, float *v, int n)
{
    for (int i = 0; i < n; i++)
        io_f32(c, &v[i]);
}

static inline void io_str(lpv_io *c, char *s, size_t n)
{
    io_bytes(c, s, n);
    if (!c->writing && !c->bad && c->p != NULL && memchr(s, '\0', n) == NULL)
        c->bad = 1;
}

/* Records of each section (lpv_fmt.c). */
void lpv_io_meta(lpv_io *c, lux_venue *v);
void lpv_io_surface(lpv_io *c, lux_surface *s);
void lpv_io_cache(lpv_io *c, lux_cache *k);
void lpv_io_lum(lpv_io *c, lux_luminaire *l);
/* One LM-63 table: counts, summary, angles, candela (cd NULL: measure or skip the arrays). */
void lpv_io_ies(lpv_io *c, lux_ies *t);
void lpv_io_view(lpv_io *c, lux_view *w);
/* One calculation grid; the grids section holds ngrids of these, then ngpoints (position,
 * normal) pairs, then G_direct and G_bounced as plain little-endian floats. */
void lpv_io_grid(lpv_io *c, lux_grid *g);
void lpv_io_tri(lpv_io *c, uint32_t *idx, uint32_t *surface);
/* Stored bytes of one record of each kind, measured by running its codec. */
size_t lpv_rec_bytes(int sec);

/* --- S codes: per-column scale, then a 16-bit small float per entry ------------------
 * An entry s of a column with maximum smax is stored as 0 when s < drop * smax (or s <=
 * 0), else as a code with 5 exponent bits e (s/smax in [2^-(e+1), 2^-e)) and `mbits`
 * mantissa bits: relative error <= 2^-(mbits+1), independent of the entry's magnitude. */

#define S_EBITS 5

/* The value (relative to the column maximum) of an S code of mbits mantissa bits. */
double lpv_s_decode(uint32_t code, int mbits);

/* --- header ------------------------------------------------------------------------- */

typedef struct lpv_sect {
    uint32_t crc;
    uint64_t offset, stored, loaded;
} lpv_sect;

typedef struct lpv_head {
    uint32_t version, header_bytes;
    int nsect;                    /* sections in this version's table */
    uint32_t counts[LPV_NCOUNTS]; /* nsurfaces ncaches nlum nviews nverts ntris nchannels
                                     ngrids ngpoints */
    uint64_t memory_budget;
    lpv_sect sect[LPV_NSECT];
    uint32_t crc;
} lpv_head;

/* The header up to its own CRC, for a table of nsect sections. */
void lpv_io_head(lpv_io *c, lpv_head *h, int nsect);
/* CRC-32 of n bytes (zlib's, in pieces of at most 2^30). */
uint32_t lpv_crc(const void *p, size_t n);
/* Arena bytes of ntables LM-63 tables holding ncd candela values in all. */
uint64_t lpv_phot_bytes(uint64_t ntables, uint64_t ncd);

#endif
