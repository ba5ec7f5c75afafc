/* luxpaint: the runtime. Dispatches to one subcommand per file (cli/lp_NAME.c defines
 * int lp_cmd_NAME(int argc, char **argv) with argv[0] the subcommand name). Commands are
 * weak references, so a build lists only what is linked in; the exit statuses are
 * DESIGN.md's (0 ok, 1 usage, 2 bad input, 3 device, 4 budget / no convergence). */
#include <stdio.h>
#include <string.h>

#include "../core/status.h"
#include "prog_fs.h"

typedef int (*lp_cmd_fn)(int argc, char **argv);

#define LP_COMMANDS(X)                                                                 \
    X(info, "VENUE.lpv", "counts, memory, effects simulated, bounces used")            \
    X(measure, "VENUE.lpv --look LOOK.ini --at X,Y,Z --normal NX,NY,NZ | [--grid NAME] "  \
               "[-o GRID.csv]",                                                        \
      "illuminance (lux) and luminance (cd/m2) at a surface point, or on grids")       \
    X(solve, "VENUE.lpv --targets TARGETS.ini -o LOOK.ini [--mu X]",                   \
      "levels that best give the painted targets")                                     \
    X(render, "VENUE.lpv [--look LOOK.ini] [--view NAME] [--mode M] -o OUT.png",       \
      "software preview through OSMesa")                                               \
    X(push, "LOOK.ini --venue VENUE.lpv [--to tcp://HOST:PORT|rtu:DEV?baud=B&parity=P|"  \
            "ola:U[,U]|ola://HOST:PORT/U ...] [--fade S] [--tick HZ] [--hold S] "       \
            "[--patch PATCH.ini] [--timeout MS] [--retries N] [--verify]",              \
      "send levels to the dimmer racks over Modbus and to DMX universes through OLA")  \
    X(nnls, "A.mtx b.mtx [--weights w.mtx] [--mu X] [--upper u.mtx] -o x.mtx",         \
      "bounded weighted NNLS on Matrix Market files")                                  \
    X(paint, "VENUE.lpv --view NAME --stroke X,Y,R,L [...] --targets TARGETS.ini",     \
      "append painted strokes to a targets file")                                      \
    X(rack, "--listen HOST:PORT [--registers N] [fault switches: see rack --help]",     \
      "a simulated Modbus dimmer rack")                                                 \
    X(plan, "VENUE.lpv --look LOOK.ini -o PLAN.csv [--png PLAN.png]",                  \
      "the fixtures a look uses")                                                      \
    X(report, "VENUE.lpv --look LOOK.ini -o DIR/ [--solve-out SOLVE.txt]",             \
      "an HTML page with the schedule, grid figures and iso-lux plans")               \
    X(demo, "VENUE.lpv --targets TARGETS.ini [--out DIR] [--stroke X,Y,R,L ...]",       \
      "the runtime half of the demo job (make demo bakes first)")                      \
    X(serve, "VENUE.lpv [--listen HOST:PORT] [--to URL] [--patch PATCH.ini] "             \
             "[--targets T.ini] [--looks DIR] [--token-file FILE]",                     \
      "the painting page and JSON API in a browser (token printed at start)")

#define DECLARE(name, args, what) int lp_cmd_##name(int argc, char **argv) __attribute__((weak));
LP_COMMANDS(DECLARE)
#undef DECLARE

struct lp_command {
    const char *name, *args, *what;
    lp_cmd_fn fn;
};

#define ENTRY(name, args, what) {#name, args, what, lp_cmd_##name},
static const struct lp_command commands[] = {LP_COMMANDS(ENTRY)};
#undef ENTRY

static void usage(FILE *f)
{
    fprintf(f, "usage: luxpaint COMMAND [ARGS]   (luxpaint COMMAND --help for details)\n\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++) {
        if (commands[i].fn == NULL)
            continue;
        fprintf(f, "  luxpaint %-8s %s\n  %-17s %s\n", commands[i].name, commands[i].args,
                "", commands[i].what);
    }
    fprintf(f, "\n  luxpaint --version\n\nexit status: 0 ok, 1 usage, 2 bad input, "
               "3 device or I/O failure, 4 out of budget or not converged\n");
}

static int run_main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return LUX_EXIT_USAGE;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) {
        usage(stdout);
        return LUX_EXIT_OK;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("luxpaint %s\n", LUX_VERSION);
        return LUX_EXIT_OK;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++) {
        if (strcmp(argv[1], commands[i].name) != 0)
            continue;
        if (commands[i].fn == NULL) {
            fprintf(stderr, "luxpaint: '%s' is not available in this build\n", argv[1]);
            return LUX_EXIT_USAGE;
        }
        return commands[i].fn(argc - 1, argv + 1);
    }
    fprintf(stderr, "luxpaint: unknown command '%s' (try luxpaint --help)\n", argv[1]);
    return LUX_EXIT_USAGE;
}

int main(int argc, char **argv) { return prog_fs_main("luxpaint", argc, argv, run_main); }
