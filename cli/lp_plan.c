/* luxpaint plan VENUE.lpv --look LOOK.ini -o PLAN.csv [--png PLAN.png]: the rig plan of a
 * look — every fixture it uses with type, position, aim, level, output and power, sorted
 * by hanging position (height, then front to back, then across) — as CSV and as a
 * Markdown table on stdout. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../config/look.h"
#include "../core/lpv.h"

static const char *const type_name[] = {"isotropic", "lambertian", "spot", "area", "ies"};

static const lux_venue *sort_venue;

/* Hanging order: highest first (grid before booms), then front to back along the
 * horizontal axis that is not `up`'s neighbour, then across. */
static int by_position(const void *pa, const void *pb)
{
    const lux_luminaire *a = &sort_venue->lum[*(const uint32_t *)pa];
    const lux_luminaire *b = &sort_venue->lum[*(const uint32_t *)pb];
    int up = (int)sort_venue->up, h1 = (up + 1) % 3, h2 = (up + 2) % 3;
    /* heights within 5 cm count as one hanging position */
    long ya = lround(a->pos[up] * 20.0f), yb = lround(b->pos[up] * 20.0f);
    if (ya != yb)
        return ya > yb ? -1 : 1;
    if (a->pos[h2] != b->pos[h2])
        return a->pos[h2] > b->pos[h2] ? -1 : 1;
    if (a->pos[h1] != b->pos[h1])
        return a->pos[h1] < b->pos[h1] ? -1 : 1;
    return strcmp(a->name, b->name);
}

static void usage(FILE *f)
{
    fprintf(f, "usage: luxpaint plan VENUE.lpv --look LOOK.ini -o PLAN.csv [--png PLAN.png]\n"
               "Lists the fixtures the look uses (level > 0): name, type, position (m), aim,\n"
               "level, output (lm), power (W, when the venue gives watts), by hanging position.\n");
}

static int fail(const char *file, const lux_diag *d, lux_status s)
{
    if (d->line > 0)
        fprintf(stderr, "%s:%d: %s\n", file, d->line, d->msg);
    else if (d->section[0])
        fprintf(stderr, "%s: section %s: %s\n", file, d->section, d->msg);
    else
        fprintf(stderr, "%s: %s\n", file, d->msg[0] ? d->msg : lux_strerror(s));
    return lux_exit_code(s);
}

int lp_cmd_plan(int argc, char **argv)
{
    const char *venue = NULL, *lookp = NULL, *out = NULL, *png = NULL;
    for (int i = 1; i < argc; i++) {
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "--look") == 0 && v) {
            lookp = argv[++i];
        } else if (strcmp(argv[i], "-o") == 0 && v) {
            out = argv[++i];
        } else if (strcmp(argv[i], "--png") == 0 && v) {
            png = argv[++i];
        } else if (argv[i][0] != '-' && venue == NULL) {
            venue = argv[i];
        } else {
            usage(stderr);
            return LUX_EXIT_USAGE;
        }
    }
    if (venue == NULL || lookp == NULL || out == NULL) {
        usage(stderr);
        return LUX_EXIT_USAGE;
    }
    if (png != NULL) {
        fprintf(stderr, "luxpaint plan: --png is not available in this build\n");
        return LUX_EXIT_USAGE;
    }
    /* start-up: size everything from the header, then one block */
    lpv_info info;
    lux_diag d = {0};
    lux_status s = lpv_probe(venue, &info, &d);
    if (s != LUX_OK)
        return fail(venue, &d, s);
    size_t need = (size_t)info.load_bytes + arena_need(info.nlum * (sizeof(double) + 4), 0) * 2;
    void *block = malloc(need);
    if (block == NULL) {
        fprintf(stderr, "luxpaint plan: cannot allocate %zu bytes\n", need);
        return LUX_EXIT_BUDGET;
    }
    lux_arena a;
    arena_init(&a, block, need, 0);
    lux_venue v;
    double *levels = NULL;
    uint32_t *order = NULL;
    if ((s = lpv_load(venue, &a, &v, &d)) != LUX_OK) {
        free(block);
        return fail(venue, &d, s);
    }
    if (arena_array(&a, v.nlum ? v.nlum : 1, sizeof *levels, (void **)&levels) != LUX_OK ||
        arena_array(&a, v.nlum ? v.nlum : 1, sizeof *order, (void **)&order) != LUX_OK) {
        free(block);
        fprintf(stderr, "luxpaint plan: arena too small\n");
        return LUX_EXIT_BUDGET;
    }
    arena_seal(&a);
    if ((s = look_read(lookp, &v, levels, &d)) != LUX_OK) {
        free(block);
        return fail(lookp, &d, s);
    }
    uint32_t used = 0;
    for (uint32_t j = 0; j < v.nlum; j++)
        if (levels[j] > 0)
            order[used++] = j;
    sort_venue = &v;
    qsort(order, used, sizeof *order, by_position);

    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", out, (long)getpid());
    FILE *f = fopen(tmp, "w");
    if (f == NULL) {
        fprintf(stderr, "%s: cannot create: %s\n", tmp, strerror(errno));
        free(block);
        return LUX_EXIT_DEVICE;
    }
    double total_lm = 0, total_w = 0;
    int ok = fprintf(f, "name,type,x_m,y_m,z_m,aim_x,aim_y,aim_z,level,output_lm,power_w\n") > 0;
    printf("| fixture | type | position (m) | aim | level | output (lm) | power (W) |\n"
           "|---|---|---|---|---|---|---|\n");
    for (uint32_t k = 0; k < used && ok; k++) {
        const lux_luminaire *l = &v.lum[order[k]];
        double lv = levels[order[k]], lm = lv * l->flux_lm, w = lv * l->watts;
        const char *t = l->type < 5 ? type_name[l->type] : "?";
        char pw[32] = "";
        if (l->watts > 0)
            snprintf(pw, sizeof pw, "%.1f", w);
        total_lm += lm;
        total_w += w;
        ok = fprintf(f, "%s,%s,%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,%.4f,%.1f,%s\n", l->name, t,
                     (double)l->pos[0], (double)l->pos[1], (double)l->pos[2], (double)l->aim[0],
                     (double)l->aim[1], (double)l->aim[2], lv, lm, pw) > 0;
        printf("| %s | %s | %.2f, %.2f, %.2f | %.2f, %.2f, %.2f | %.3f | %.0f | %s |\n", l->name,
               t, (double)l->pos[0], (double)l->pos[1], (double)l->pos[2], (double)l->aim[0],
               (double)l->aim[1], (double)l->aim[2], lv, lm, pw[0] ? pw : "-");
    }
    ok = (fclose(f) == 0) && ok;
    if (!ok || rename(tmp, out) != 0) {
        unlink(tmp);
        fprintf(stderr, "%s: cannot write: %s\n", out, strerror(errno));
        free(block);
        return LUX_EXIT_DEVICE;
    }
    printf("\nfixtures_used %u\nfixtures_total %u\noutput_lm %.1f\n", used, v.nlum, total_lm);
    if (total_w > 0)
        printf("power_w %.1f\n", total_w);
    free(block);
    return 0;
}
