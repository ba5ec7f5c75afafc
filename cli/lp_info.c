/* luxpaint info: what a venue holds, what its bake simulated and why, and what memory
 * the runtime needs for it against its budget. key value lines. */
#include <stdio.h>
#include <string.h>

#include "../core/engine.h"
#include "../core/sop.h"
#include "../core/hygiene.h"
#include "../core/interp.h"
#include "../render/rnd.h"
#include "lp_util.h"

/* One line per luminaire that has a photometry file: name, file, format, the flux the file
 * states (lamp lumens for LM-63, lamp lumens x LORL for EULUMDAT; "none" for absolute
 * LM-63) and the flux integrated from its table. */
static void print_photometry(const lux_venue *v)
{
    static const char *const fmt[3] = {"none", "LM-63", "EULUMDAT"};
    for (uint32_t j = 0; j < v->nlum; j++) {
        const lux_luminaire *l = &v->lum[j];
        if (l->phot_file[0] == '\0')
            continue;
        char stated[32];
        if (l->phot_stated_lm >= 0)
            snprintf(stated, sizeof stated, "%.6g", (double)l->phot_stated_lm);
        else
            snprintf(stated, sizeof stated, "none");
        printf("photometry %s %s %s stated_lm %s integrated_lm %.6g\n", l->name, l->phot_file,
               fmt[l->phot_format <= 2 ? l->phot_format : 0], stated, (double)l->flux_lm);
    }
}

int lp_cmd_info(int argc, char **argv)
{
    if (argc == 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        printf("usage: luxpaint info VENUE.lpv\n"
               "prints key value lines: counts, what the bake simulated, memory\n");
        return LUX_EXIT_OK;
    }
    if (argc != 2 || argv[1][0] == '-') {
        fprintf(stderr, "usage: luxpaint info VENUE.lpv\n");
        return LUX_EXIT_USAGE;
    }
    const char *path = argv[1];
    lux_engine e;
    /* load even when over budget: info is where the designer finds out */
    engine_opts opt = {.over_budget_ok = 1};
    int rc = lp_start(&e, path, &opt);
    if (rc != 0)
        return rc;
    const lux_venue *v = &e.venue;
    const lux_bake_info *b = &v->bake;
    printf("name %s\n", v->name);
    printf("caches %u\n", v->ncaches);
    printf("surfaces %u\n", v->nsurfaces);
    printf("luminaires %u\n", v->nlum);
    printf("views %u\n", v->nviews);
    printf("triangles %u\n", v->ntris);
    printf("channels %u\n", v->nchannels);
    printf("bounces %u\n", b->bounces);
    printf("last_bounce_energy %.6g\n", (double)b->last_bounce_energy);
    printf("spacing %.6g\n", (double)b->spacing);
    printf("rays %u\n", b->rays);
    printf("s_error %.6g\n", (double)b->s_error);
    /* the caches' reach along their surfaces (core/interp.h): how many of their probes
       met geometry within the radius (a wall, a leg) */
    uint64_t probes = (uint64_t)v->ncaches * LUX_REACH_DIRS, blocked = 0;
    for (uint64_t k = 0; v->cache_reach != NULL && k < probes; k++)
        blocked += v->cache_reach[k] != LUX_REACH_CLEAR;
    if (v->cache_reach != NULL)
        printf("reach_dirs %d\nreach_blocked %.4g\n", LUX_REACH_DIRS,
               probes ? (double)blocked / (double)probes : 0.0);
    else
        printf("reach_dirs 0\n");
    printf("grids %u\ngrid_points %u\n", v->ngrids, v->ngpoints);
    printf("file_bytes %llu\n", (unsigned long long)e.info.file_bytes);
    printf("load_bytes %llu\n", (unsigned long long)e.info.load_bytes);
    printf("arena_bytes %llu\n", (unsigned long long)e.need.total);
    /* the renderer at the largest preview a painting command draws */
    printf("render_bytes %llu\n",
           (unsigned long long)arena_need(rnd_workspace_bytes(ENGINE_RENDER_W, ENGINE_RENDER_H,
                                                              e.info.ncaches), 16));
    printf("memory_budget %llu\n", (unsigned long long)e.budget);
    printf("budget_ok %s\n", e.need.total <= e.budget ? "yes" : "no");
    printf("reasons %s\n", b->reasons[0] != '\0' ? b->reasons : "(none recorded)");
    char hy[8192];
    lux_hygiene_text(v, 1, hy, sizeof hy);
    fputs(hy, stdout);
    { /* S as stored and as held (bench_plan's Table 5.2 columns) */
        size_t m = (size_t)v->nchannels * v->ncaches, sn = m * v->nlum, nz = 0;
        for (uint32_t j = 0; j < v->nlum; j++) { /* S's columns, in either form */
            sop_column(v, SOP_ALL, j, e.scr);
            for (size_t i = 0; i < m; i++)
                nz += e.scr[i] != 0.0;
        }
        printf("s_raw_bytes %zu\ns_stored_bytes %llu\ns_density %.6g\n", 4 * sn,
               (unsigned long long)e.info.s_stored_bytes, sn ? (double)nz / (double)sn : 0.0);
    }
    /* the form of S in memory (issue 17): dense, or sparse direct + low-rank bounced */
    printf("s_form %s\n", v->s_form == LUX_S_LOWRANK ? "lowrank" : "dense");
    if (v->s_form == LUX_S_LOWRANK)
        printf("s_rank %u\ns_rank_error %.6g\nsd_entries %u\n", v->s_rank,
               (double)v->s_rank_error, v->sd_ptr[v->nlum]);
    printf("s_bytes %zu\n", sop_bytes(v));
    double cond = 0;
    if (e.m >= e.n && e.A != NULL && /* a low-rank S is never formed whole */
        nnls_condest(e.ws, e.A, e.m, e.n, e.m, &cond) == LUX_OK)
        printf("cond_estimate %.6g\n", cond);
    else
        printf("cond_estimate n/a\n");
    print_photometry(v);
    char a[32], m[32];
    engine_fmt_mib(e.need.total, a, sizeof a);
    engine_fmt_mib(e.budget, m, sizeof m);
    printf("# the runtime needs %s MiB of its %s MiB budget%s\n", a, m,
           e.need.total <= e.budget ? "" : ": solve will refuse this venue");
    engine_stop(&e);
    return LUX_EXIT_OK;
}
