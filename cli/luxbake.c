/* luxbake: the host half. VENUE.ini + model -> caches, S0, T, S -> VENUE.lpv. */
#include <stdio.h>
#include <string.h>

#include "../core/status.h"

static void usage(FILE *f)
{
    fprintf(f, "usage: luxbake VENUE.ini -o VENUE.lpv [--spacing M] [--rays N] "
               "[--bounces N|auto] [--threads N] [--seed N]\n"
               "       luxbake --version\n\n"
               "exit status: 0 ok, 1 usage, 2 bad input, 3 I/O failure, 4 out of budget\n");
}

int main(int argc, char **argv)
{
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        usage(stdout);
        return LUX_EXIT_OK;
    }
    if (argc >= 2 && strcmp(argv[1], "--version") == 0) {
        printf("luxbake %s\n", LUX_VERSION);
        return LUX_EXIT_OK;
    }
    usage(stderr);
    if (argc >= 2)
        fprintf(stderr, "luxbake: baking is not built yet (issue 3)\n");
    return LUX_EXIT_USAGE;
}
