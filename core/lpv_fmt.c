/* The .lpv codec both directions share (lpv_fmt.h): records, header, S codes, CRC. */
#include "lpv_fmt.h"

#include <zlib.h>

#include "arena.h"
#include "interp.h"

const char *const lpv_sec_name[LPV_NSECT] = {"meta", "surfaces", "caches", "luminaires",
                                                "views", "vertices", "triangles", "S",
                                                "grids", "S_direct", "photometry",
                                                "S_direct_sparse", "S_lowrank", "reach"};

void lpv_io_meta(lpv_io *c, lux_venue *v)
{
    lux_bake_info *b = &v->bake;
    io_str(c, v->name, sizeof v->name);
    io_str(c, v->output_to, sizeof v->output_to);
    io_u32(c, &v->up);
    io_u32(c, &b->channels);
    io_u32(c, &b->bounces);
    io_f32(c, &b->last_bounce_energy);
    io_f32(c, &b->spacing);
    io_u32(c, &b->rays);
    io_u32(c, &b->seed);
    io_f32(c, &b->s_error);
    io_f32(c, &b->s_drop);
    io_f32(c, &b->bake_seconds);
    io_str(c, b->reasons, sizeof b->reasons);
    io_u32(c, &b->degenerate); /* version 2: import hygiene */
    io_u32(c, &b->duplicates);
    io_u32(c, &b->coplanar);
    io_u32(c, &b->flipped);
    io_u32(c, &b->two_sided);
    io_u32(c, &b->covered);
}

void lpv_io_surface(lpv_io *c, lux_surface *s)
{
    io_str(c, s->material, sizeof s->material);
    io_str(c, s->group, sizeof s->group);
    io_f32v(c, s->rho, 3);
    io_f32(c, &s->area);
    io_f32(c, &s->emit);
    io_u32(c, &s->owner); /* version 2 */
}

void lpv_io_cache(lpv_io *c, lux_cache *k)
{
    io_f32v(c, k->p, 3);
    io_f32v(c, k->n, 3);
    io_f32(c, &k->r);
    io_f32v(c, k->rho, 3);
    io_u32(c, &k->surface);
}

void lpv_io_lum(lpv_io *c, lux_luminaire *l)
{
    uint32_t cs = (uint32_t)l->candidate_set;
    io_str(c, l->name, sizeof l->name);
    io_u32(c, &l->type);
    io_f32v(c, l->pos, 3);
    io_f32v(c, l->aim, 3);
    io_f32v(c, l->across, 3);
    io_f32v(c, l->color, 3);
    io_f32(c, &l->peak_cd);
    io_f32(c, &l->flux_lm);
    io_f32(c, &l->watts);
    io_f32(c, &l->beam_deg);
    io_f32(c, &l->field_deg);
    io_f32v(c, l->size, 2);
    io_u32(c, &l->unit_id);
    io_u32(c, &l->reg);
    io_u32(c, &l->curve);
    io_u32(c, &l->scale);
    io_u32(c, &cs);
    l->candidate_set = (int32_t)cs;
    io_u32(c, &l->universe); /* appended (issue 18) */
    io_u32(c, &l->address);
    io_u32(c, &l->address_fine);
    io_str(c, l->phot_file, sizeof l->phot_file);
    io_u32(c, &l->phot_format);
    io_f32(c, &l->phot_stated_lm);
    io_u32(c, &l->ies_table);
}

/* One LM-63 table: counts, summary, angles, candela (cd NULL: measure or skip the arrays). */
void lpv_io_ies(lpv_io *c, lux_ies *t)
{
    uint32_t nv = (uint32_t)t->nv, nh = (uint32_t)t->nh;
    float f[5] = {(float)t->lumens_lamp, (float)t->watts, (float)t->width, (float)t->length,
                  (float)t->height};
    io_u32(c, &nv);
    io_u32(c, &nh);
    io_f32v(c, f, 5);
    if (!c->writing) {
        if (nv < 2 || nv > IES_MAX_ANGLES || nh < 1 || nh > IES_MAX_ANGLES)
            c->bad = 1;
        if (c->bad)
            return;
        t->nv = (int)nv, t->nh = (int)nh;
        t->lumens_lamp = f[0], t->watts = f[1], t->width = f[2], t->length = f[3];
        t->height = f[4];
    }
    double *arr[3] = {t->v, t->h, t->cd};
    size_t len[3] = {nv, nh, (size_t)nv * nh};
    for (int a = 0; a < 3 && !c->bad; a++) {
        if (arr[a] == NULL) { /* skip: the loader's sizing pass */
            if (len[a] * 4 > c->len - c->pos)
                c->bad = 1;
            else
                c->pos += len[a] * 4;
            continue;
        }
        for (size_t k = 0; k < len[a]; k++) {
            float x = (float)arr[a][k];
            io_f32(c, &x);
            arr[a][k] = x;
        }
    }
}

void lpv_io_view(lpv_io *c, lux_view *w)
{
    io_str(c, w->name, sizeof w->name);
    io_f32v(c, w->eye, 3);
    io_f32v(c, w->target, 3);
    io_f32(c, &w->fov_deg);
    io_u32(c, &w->width);
    io_u32(c, &w->height);
    io_f32(c, &w->exposure_ev);
    io_u32(c, &w->has_exposure);
}

/* One calculation grid; the grids section holds ngrids of these, then ngpoints (position,
 * normal) pairs, then G_direct and G_bounced as plain little-endian floats (exact: grid
 * rows are few, and their numbers are the ones a designer signs off). */
void lpv_io_grid(lpv_io *c, lux_grid *g)
{
    io_str(c, g->name, sizeof g->name);
    io_u32(c, &g->kind);
    io_u32(c, &g->first);
    io_u32(c, &g->npoints);
    io_f32(c, &g->spacing);
}

void lpv_io_tri(lpv_io *c, uint32_t *idx, uint32_t *surface)
{
    for (int i = 0; i < 3; i++)
        io_u32(c, &idx[i]);
    io_u32(c, surface);
}

/* Stored bytes of one record of each kind, measured by running its codec. */
size_t lpv_rec_bytes(int sec)
{
    lpv_io c = {NULL, SIZE_MAX, 0, 1, 0};
    lux_venue v;
    lux_surface s;
    lux_cache k;
    lux_luminaire l;
    lux_view w;
    lux_grid g;
    uint32_t t[4];
    float f[3];
    memset(&v, 0, sizeof v);
    memset(&s, 0, sizeof s);
    memset(&k, 0, sizeof k);
    memset(&l, 0, sizeof l);
    memset(&w, 0, sizeof w);
    memset(&g, 0, sizeof g);
    memset(t, 0, sizeof t);
    memset(f, 0, sizeof f);
    switch (sec) {
    case SEC_META: lpv_io_meta(&c, &v); break;
    case SEC_SURF: lpv_io_surface(&c, &s); break;
    case SEC_CACHE: lpv_io_cache(&c, &k); break;
    case SEC_LUM: lpv_io_lum(&c, &l); break;
    case SEC_VIEW: lpv_io_view(&c, &w); break;
    case SEC_VERT: io_f32v(&c, f, 3); break;
    case SEC_TRI: lpv_io_tri(&c, t, &t[3]); break;
    case SEC_GRID: lpv_io_grid(&c, &g); break;
    case SEC_REACH: io_bytes(&c, t, LUX_REACH_DIRS <= sizeof t ? LUX_REACH_DIRS : 0); break;
    default: break;
    }
    return c.pos;
}

double lpv_s_decode(uint32_t code, int mbits)
{
    if (code == 0)
        return 0.0;
    uint32_t ex1 = code >> mbits, m = code & ((1u << mbits) - 1);
    if (ex1 == 0) /* codes below 1<<mbits other than 0: the column maximum */
        return 1.0;
    double f = 0.5 * (1.0 + (double)m / (double)(1u << mbits));
    return ldexp(f, -(int)(ex1 - 1));
}

void lpv_io_head(lpv_io *c, lpv_head *h, int nsect)
{
    char magic[8];
    memcpy(magic, LPV_MAGIC, 8);
    io_bytes(c, magic, 8);
    if (!c->writing && memcmp(magic, LPV_MAGIC, 8) != 0)
        c->bad = 2;
    io_u32(c, &h->version);
    io_u32(c, &h->header_bytes);
    for (int i = 0; i < LPV_NCOUNTS; i++)
        io_u32(c, &h->counts[i]);
    io_u64(c, &h->memory_budget);
    for (int i = 0; i < nsect; i++) {
        uint32_t id = (uint32_t)i;
        io_u32(c, &id);
        if (!c->writing && id != (uint32_t)i)
            c->bad = 1;
        io_u32(c, &h->sect[i].crc);
        io_u64(c, &h->sect[i].offset);
        io_u64(c, &h->sect[i].stored);
        io_u64(c, &h->sect[i].loaded);
    }
}

uint32_t lpv_crc(const void *p, size_t n)
{
    uLong c = crc32(0L, Z_NULL, 0);
    const unsigned char *b = p;
    while (n > 0) { /* zlib takes uInt lengths */
        uInt k = n > (1u << 30) ? (1u << 30) : (uInt)n;
        c = crc32(c, b, k);
        b += k;
        n -= k;
    }
    return (uint32_t)c;
}

/* Arena bytes of ntables LM-63 tables holding ncd candela values in all. */
uint64_t lpv_phot_bytes(uint64_t ntables, uint64_t ncd)
{
    return arena_need((size_t)ntables * sizeof(lux_ies), 16) +
           arena_need((size_t)ncd * sizeof(double), 16);
}
