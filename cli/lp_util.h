/* Small helpers shared by luxpaint's subcommands (printing belongs to the CLI). */
#ifndef LUX_LP_UTIL_H
#define LUX_LP_UTIL_H

#include <stddef.h>
#include <stdio.h>

#include "../core/engine.h"
#include "../core/status.h"

/* Print d for file on stderr as "FILE:LINE: msg", "FILE: section S: msg" or "FILE: msg"
 * (the status' description when d has no message). */
int lp_report_diag(const char *file, const lux_diag *d, lux_status s);

/* Every command's start-up: engine_start of venue with o, errors printed as
 * lp_report_diag does. Returns 0, or the exit status (nothing left allocated).
 * Test mode (tests/it_startup.sh): LUX_ARENA_FAIL_AT=k in the environment fails the k-th
 * arena allocation of start-up; a start-up that succeeds then prints "startup_allocs N"
 * (the allocations it made) and the program exits 0 there, before doing anything. */
int lp_start(lux_engine *e, const char *venue, engine_opts *o);

/* The two halves of the test mode, for a command that starts the engine itself (serve;
 * nnls, through engine_start_plain): the knob into o, and the end after a successful start-up. */
void lp_start_faults(engine_opts *o);
void lp_start_sweep_end(lux_engine *e);

/* Levels from LOOK.ini (look NULL: every luminaire at fallback). Prints errors; returns
 * an exit status. levels has v->nlum entries. */
int lp_levels(const lux_venue *v, const char *look, double fallback, double *levels);

/* One command-line option. "NAME VALUE" stores VALUE in *value (the last one given wins)
 * or, for a repeatable option, appends it to list (at most cap values, counted in
 * *count); a flag (flag set, no value) sets *flag to 1. */
typedef struct lp_opt {
    const char *name;     /* "--look", "-o" */
    const char **value;
    int *flag;
    const char **list;
    int cap, *count;
} lp_opt;

/* Parse argv[1..argc) of `luxpaint CMD`: the options in opts[0..nopts) and the positional
 * arguments (those not starting with '-', and "-") into pos[0..npos), in order, the rest NULL.
 * --help or -h prints usage on stdout. Returns -1 when the command should go on, else its
 * exit status: 0 after --help; LUX_EXIT_USAGE, with the reason and usage on stderr, for an
 * unknown option, an option without its value, too many repeats or positionals. */
int lp_args(const char *cmd, int argc, char **argv, const lp_opt *opts, size_t nopts,
            const char **pos, int npos, void (*usage)(FILE *));

/* Usage on stderr; returns LUX_EXIT_USAGE (a required argument is missing). */
int lp_usage_error(void (*usage)(FILE *));

/* The one rule for a bad flag value (not a number, not finite, out of range, malformed):
 * "luxpaint CMD: FLAG: 'VALUE' is not WHAT" on stderr; returns LUX_EXIT_INPUT (2). */
int lp_bad_flag(const char *cmd, const char *flag, const char *value, const char *what);

#endif
