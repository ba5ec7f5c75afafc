/* Atomic file writes: write to "<path>.tmp.<pid>" beside the target, then rename it into
 * place, so that a reader sees the old file or the whole new one and a failure leaves
 * nothing half-written behind. */
#ifndef LUX_AFILE_H
#define LUX_AFILE_H

#include <stddef.h>
#include <stdio.h>

#define AFILE_TMP_MAX 4096 /* room for a temporary name */

/* Create the temporary file for path (binary mode); its name goes to tmp (size
 * AFILE_TMP_MAX). Returns NULL with errno set on failure (ENAMETOOLONG: path too long). */
FILE *afile_open(const char *path, char tmp[AFILE_TMP_MAX]);

/* Finish: flush, sync and close f; when ok (the caller's writes all succeeded) and that
 * worked, rename tmp onto path. Otherwise tmp is removed. Returns 0 on success, -1 with
 * errno set. */
int afile_commit(FILE *f, int ok, const char *tmp, const char *path);

/* Give up: close f and remove tmp. */
void afile_discard(FILE *f, const char *tmp);

#endif
