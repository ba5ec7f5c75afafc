/* Atomic file writes; see afile.h. The FILE the callers write to is a stdio stream over
 * the installed ops (fopencookie), so every byte goes through them. */
#define _GNU_SOURCE /* fopencookie */
#include "afile.h"

#include <errno.h>
#include <stdint.h>
#include <sys/types.h>
#include <unistd.h>

static afile_fs installed; /* set once at start-up by the program (afile_use) */

void afile_use(const afile_fs *fs)
{
    installed = fs != NULL ? *fs : (afile_fs){NULL, NULL};
}

static int handle_of(void *cookie) { return (int)(intptr_t)cookie; }

/* Write all n bytes to h (a short count is retried; 0 means the disk is full). The count
 * written, less than n with errno set on failure. */
static size_t put_all(int h, const void *buf, size_t n)
{
    size_t off = 0;
    while (off < n) {
        long w = installed.ops->write(installed.self, h, (const char *)buf + off, n - off);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            if (w == 0)
                errno = ENOSPC;
            break;
        }
        off += (size_t)w;
    }
    return off;
}

/* Sync, then close h: 0, or -1 with the first failure's errno. */
static int sync_close(int h)
{
    int ok = installed.ops->sync(installed.self, h) == 0;
    int err = errno;
    ok = (installed.ops->close(installed.self, h) == 0) && ok;
    if (!ok && err != 0)
        errno = err;
    return ok ? 0 : -1;
}

/* All or an error: stdio may drop the rest of a buffer it wrote short without an error
 * the caller sees, so a short write is reported as a failed one. */
static ssize_t cookie_write(void *cookie, const char *buf, size_t n)
{
    return put_all(handle_of(cookie), buf, n) == n ? (ssize_t)n : -1;
}

/* Closing syncs first: the stream is closed only by afile_commit / afile_discard. */
static int cookie_close(void *cookie) { return sync_close(handle_of(cookie)) == 0 ? 0 : EOF; }

/* The temporary's name for path; -1 (ENAMETOOLONG / ENOSYS) when none can be made. */
static int tmp_name(const char *path, char tmp[AFILE_TMP_MAX])
{
    int k = snprintf(tmp, AFILE_TMP_MAX, "%s.tmp.%ld", path, (long)getpid());
    if (k < 0 || k >= AFILE_TMP_MAX) {
        errno = ENAMETOOLONG;
        return -1;
    }
    if (installed.ops == NULL) {
        errno = ENOSYS;
        return -1;
    }
    return 0;
}

/* Rename tmp onto path when ok, else remove it; 0, or -1 with errno (err when !ok). */
static int finish(int ok, int err, const char *tmp, const char *path)
{
    if (ok && installed.ops->rename(installed.self, tmp, path) != 0) {
        ok = 0;
        err = errno;
    }
    if (!ok) {
        installed.ops->remove(installed.self, tmp);
        errno = err ? err : EIO;
        return -1;
    }
    return 0;
}

int afile_begin(afile *a, const char *path)
{
    a->h = -1;
    a->ok = 1;
    a->err = 0;
    if (tmp_name(path, a->tmp) != 0)
        return -1;
    a->h = installed.ops->create(installed.self, a->tmp);
    return a->h < 0 ? -1 : 0;
}

void afile_put(afile *a, const void *data, size_t n)
{
    if (a->ok && put_all(a->h, data, n) != n) {
        a->ok = 0;
        a->err = errno;
    }
}

int afile_end(afile *a, int ok, const char *path)
{
    int err = a->ok ? 0 : a->err;
    ok = ok && a->ok;
    if (sync_close(a->h) != 0 && ok) {
        ok = 0;
        err = errno;
    }
    a->h = -1;
    return finish(ok, err, a->tmp, path);
}

FILE *afile_open(const char *path, char tmp[AFILE_TMP_MAX])
{
    if (tmp_name(path, tmp) != 0)
        return NULL;
    int h = installed.ops->create(installed.self, tmp);
    if (h < 0)
        return NULL;
    cookie_io_functions_t io = {NULL, cookie_write, NULL, cookie_close};
    FILE *f = fopencookie((void *)(intptr_t)h, "wb", io);
    if (f == NULL) {
        int err = errno;
        installed.ops->close(installed.self, h);
        installed.ops->remove(installed.self, tmp);
        errno = err;
    }
    return f;
}

int afile_commit(FILE *f, int ok, const char *tmp, const char *path)
{
    errno = 0;
    ok = (fflush(f) == 0) && !ferror(f) && ok; /* an error stdio met on the way counts */
    int err = ok ? 0 : (errno ? errno : EIO);
    errno = 0;
    if (fclose(f) != 0 && ok) {
        ok = 0;
        err = errno ? errno : EIO;
    }
    return finish(ok, err, tmp, path);
}

void afile_discard(FILE *f, const char *tmp)
{
    if (f != NULL)
        fclose(f);
    if (installed.ops != NULL)
        installed.ops->remove(installed.self, tmp);
}

int afile_write(const char *path, const void *data, size_t n)
{
    afile a;
    if (afile_begin(&a, path) != 0)
        return -1;
    afile_put(&a, data, n);
    return afile_end(&a, 1, path);
}
