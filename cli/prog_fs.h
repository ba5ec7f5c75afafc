/* The start of luxpaint's and luxbake's main: every output goes through core/afile over
 * hal's file system, POSIX or (LUX_FS_FAULT, tests) the fault layer, whose calls and
 * fault are reported on stderr at exit ("fs_calls ...; fs_fault OP #N on PATH"). */
#ifndef LUX_CLI_PROG_FS_H
#define LUX_CLI_PROG_FS_H

#include <stdio.h>
#include <stdlib.h>

#include "../core/status.h"
#include "../hal/fs.h"

static inline int prog_fs_main(const char *prog, int argc, char **argv,
                               int (*run)(int argc, char **argv))
{
    hal_fs_fault fault;
    int fs = hal_fs_install(&fault);
    if (fs < 0) {
        fprintf(stderr, "%s: LUX_FS_FAULT: '%s' is not OP:N (create, write, sync, close, "
                        "rename) or count\n", prog, getenv("LUX_FS_FAULT"));
        return LUX_EXIT_USAGE;
    }
    int rc = run(argc, argv);
    if (fs == 1) {
        char line[HAL_FS_PATH_MAX + 160];
        hal_fs_describe(&fault, line, sizeof line);
        fprintf(stderr, "%s\n", line);
    }
    return rc;
}

#endif
