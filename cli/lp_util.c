/* Helpers shared by luxpaint's subcommands: see lp_util.h. */
#include "lp_util.h"

#include <stdio.h>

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
