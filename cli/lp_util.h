/* Small helpers shared by luxpaint's subcommands (printing belongs to the CLI). */
#ifndef LUX_LP_UTIL_H
#define LUX_LP_UTIL_H

#include "../core/status.h"

/* Print d for file on stderr as "FILE:LINE: msg", "FILE: section S: msg" or "FILE: msg"
 * (the status' description when d has no message). */
int lp_report_diag(const char *file, const lux_diag *d, lux_status s);

#endif
