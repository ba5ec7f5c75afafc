/* Helpers shared by luxpaint's subcommands: see lp_util.h. */
#include "lp_util.h"

#include <stdio.h>

void lp_report_diag(const char *file, const lux_diag *d, lux_status s)
{
    const char *msg = d->msg[0] != '\0' ? d->msg : lux_strerror(s);
    if (d->line > 0)
        fprintf(stderr, "%s:%d: %s\n", file, d->line, msg);
    else if (d->section[0] != '\0')
        fprintf(stderr, "%s: section %s: %s\n", file, d->section, msg);
    else
        fprintf(stderr, "%s: %s\n", file, msg);
}
