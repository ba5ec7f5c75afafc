/* Helpers shared by luxpaint's subcommands: see lp_util.h. */
#include "lp_util.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../config/look.h"
#include "../core/parse.h"

int lp_report_diag(const char *file, const lux_diag *d, lux_status s)
{
    const char *msg = d != NULL && d->msg[0] != '\0' ? d->msg : lux_strerror(s);
    if (d != NULL && d->line > 0)
        fprintf(stderr, "%s:%d: %s\n", file, d->line, msg);
    else if (d != NULL && d->section[0] != '\0')
        fprintf(stderr, "%s: section %s: %s\n", file, d->section, msg);
    else
        fprintf(stderr, "%s: %s\n", file, msg);
    return lux_exit_code(s);
}

void lp_start_faults(engine_opts *o)
{
    long k;
    const char *f = getenv("LUX_ARENA_FAIL_AT");
    if (f != NULL && parse_long(f, 1, 1L << 30, &k) == LUX_OK)
        o->fail_at = k;
}

void lp_start_sweep_end(lux_engine *e)
{
    if (getenv("LUX_ARENA_FAIL_AT") == NULL)
        return;
    printf("startup_allocs %zu\n", e->arena.count);
    fflush(stdout);
    engine_stop(e);
    exit(0);
}

int lp_start(lux_engine *e, const char *venue, engine_opts *o)
{
    lp_start_faults(o);
    lux_diag d = {0};
    lux_status s = engine_start(e, venue, o, &d);
    if (s != LUX_OK)
        return lp_report_diag(venue, &d, s);
    lp_start_sweep_end(e);
    return 0;
}

int lp_levels(const lux_venue *v, const char *look, double fallback, double *levels)
{
    for (uint32_t j = 0; j < v->nlum; j++)
        levels[j] = fallback;
    if (look == NULL)
        return 0;
    lux_diag d = {0};
    lux_status s = look_read(look, v, levels, &d);
    return s == LUX_OK ? 0 : lp_report_diag(look, &d, s);
}

static const lp_opt *find_opt(const lp_opt *opts, size_t n, const char *name)
{
    for (size_t k = 0; k < n; k++)
        if (strcmp(opts[k].name, name) == 0)
            return &opts[k];
    return NULL;
}

static int usage_error(const char *cmd, void (*usage)(FILE *), const char *what, const char *arg)
{
    fprintf(stderr, "luxpaint %s: %s '%s'\n", cmd, what, arg);
    usage(stderr);
    return LUX_EXIT_USAGE;
}

int lp_args(const char *cmd, int argc, char **argv, const lp_opt *opts, size_t nopts,
            const char **pos, int npos, void (*usage)(FILE *))
{
    int got = 0;
    for (int k = 0; k < npos; k++)
        pos[k] = NULL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return LUX_EXIT_OK;
        }
        if (a[0] != '-' || a[1] == '\0') { /* "-" alone is a positional (stdin) */
            if (got == npos)
                return usage_error(cmd, usage, "unexpected argument", a);
            pos[got++] = a;
            continue;
        }
        const lp_opt *o = find_opt(opts, nopts, a);
        if (o == NULL)
            return usage_error(cmd, usage, "unknown option", a);
        if (o->flag != NULL) {
            *o->flag = 1;
            continue;
        }
        if (i + 1 >= argc)
            return usage_error(cmd, usage, "no value after", a);
        const char *v = argv[++i];
        if (o->list != NULL) {
            if (*o->count == o->cap) {
                fprintf(stderr, "luxpaint %s: at most %d %s options\n", cmd, o->cap, a);
                return LUX_EXIT_USAGE;
            }
            o->list[(*o->count)++] = v;
        } else {
            *o->value = v;
        }
    }
    return -1;
}

int lp_usage_error(void (*usage)(FILE *))
{
    usage(stderr);
    return LUX_EXIT_USAGE;
}

int lp_bad_flag(const char *cmd, const char *flag, const char *value, const char *what)
{
    fprintf(stderr, "luxpaint %s: %s: '%s' is not %s\n", cmd, flag, value ? value : "", what);
    return LUX_EXIT_INPUT;
}
