/* Atomic file writes: write to "<path>.tmp.<pid>" beside the target, then rename it into
 * place, so that a reader sees the old file or the whole new one and a failure leaves
 * nothing half-written behind. Every output of every program goes through here.
 *
 * The writes reach the disk through a small file-system ops table (as SQLite's VFS): core
 * declares it, hal/fs.c fills it in for POSIX and, for tests, with a fault-injecting layer
 * over POSIX. A program installs one at start-up (afile_use); until then afile_open fails
 * with ENOSYS. */
#ifndef LUX_AFILE_H
#define LUX_AFILE_H

#include <stddef.h>
#include <stdio.h>
#include "limits.h"

typedef struct afile_ops {
    /* Create (or truncate) path for writing: a handle >= 0, or -1 with errno set. */
    int (*create)(void *self, const char *path);
    /* Write up to n bytes of buf: the count written (possibly short), or -1 with errno. */
    long (*write)(void *self, int h, const void *buf, size_t n);
    /* Flush h to stable storage; 0, or -1 with errno. */
    int (*sync)(void *self, int h);
    /* Close h; 0, or -1 with errno. */
    int (*close)(void *self, int h);
    /* Rename from onto to (atomically replacing it); 0, or -1 with errno. */
    int (*rename)(void *self, const char *from, const char *to);
    /* Remove path; 0, or -1 with errno. */
    int (*remove)(void *self, const char *path);
} afile_ops;

typedef struct afile_fs {
    const afile_ops *ops;
    void *self;
} afile_fs;

/* Install the file system the atomic writes go through (copied; *fs->self must outlive
 * the writes). NULL uninstalls. Programs call it once at start-up. */
void afile_use(const afile_fs *fs);

/* Create the temporary file for path (binary mode); its name goes to tmp (size
 * AFILE_TMP_MAX). Returns NULL with errno set on failure (ENAMETOOLONG: path too long). */
FILE *afile_open(const char *path, char tmp[AFILE_TMP_MAX]);

/* Finish: flush, sync and close f; when ok (the caller's writes all succeeded) and that
 * worked, rename tmp onto path. Otherwise tmp is removed. Returns 0 on success, -1 with
 * errno set. */
int afile_commit(FILE *f, int ok, const char *tmp, const char *path);

/* Give up: close f and remove tmp. */
void afile_discard(FILE *f, const char *tmp);

/* The same without a stdio stream (no allocation: for outputs written after start-up,
 * such as looks and the solver's state): begin, put any number of times, end. */
typedef struct afile {
    int h;   /* the ops' handle, -1 when closed */
    int ok;  /* every put so far succeeded */
    int err; /* errno of the first failure */
    char tmp[AFILE_TMP_MAX];
} afile;

/* Create the temporary for path. 0, or -1 with errno set (nothing to end). */
int afile_begin(afile *a, const char *path);
/* Append n bytes (a failure is remembered and reported by afile_end). */
void afile_put(afile *a, const void *data, size_t n);
/* Sync and close; when everything succeeded and ok, rename onto path, else remove the
 * temporary. 0, or -1 with errno set. */
int afile_end(afile *a, int ok, const char *path);

/* path, whole: data (n bytes) written atomically. 0, or -1 with errno set. */
int afile_write(const char *path, const void *data, size_t n);

#endif
