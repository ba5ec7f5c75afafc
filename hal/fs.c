/* POSIX file operations for core/afile, and the fault-injecting layer over them. */
#include "fs.h"

#include <errno.h>
#include <stdio.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int px_create(void *self, const char *path)
{
    (void)self;
    return open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
}

static long px_write(void *self, int h, const void *buf, size_t n)
{
    (void)self;
    return (long)write(h, buf, n);
}

static int px_sync(void *self, int h)
{
    (void)self;
    return fsync(h);
}

static int px_close(void *self, int h)
{
    (void)self;
    return close(h);
}

static int px_rename(void *self, const char *from, const char *to)
{
    (void)self;
    return rename(from, to);
}

static int px_remove(void *self, const char *path)
{
    (void)self;
    return unlink(path);
}

static const afile_ops posix_ops = {px_create, px_write, px_sync, px_close, px_rename, px_remove};

afile_fs hal_fs_posix(void) { return (afile_fs){&posix_ops, NULL}; }

static const char *const op_names[HAL_FS_NOPS] = {"create", "write", "sync", "close", "rename"};

const char *hal_fs_op_name(int op) { return op >= 0 && op < HAL_FS_NOPS ? op_names[op] : "count"; }

int hal_fs_fault_parse(const char *spec, hal_fs_fault *f)
{
    memset(f, 0, sizeof *f);
    for (int k = 0; k < HAL_FS_OPEN_MAX; k++)
        f->open[k].h = -1;
    f->op = HAL_FS_NOPS;
    if (strcmp(spec, "count") == 0)
        return 0;
    const char *colon = strchr(spec, ':');
    for (int op = 0; colon != NULL && op < HAL_FS_NOPS; op++) {
        if (strlen(op_names[op]) != (size_t)(colon - spec) ||
            strncmp(spec, op_names[op], (size_t)(colon - spec)) != 0)
            continue;
        char *end;
        errno = 0;
        long n = strtol(colon + 1, &end, 10);
        if (errno != 0 || end == colon + 1 || *end != '\0' || n < 1)
            return -1;
        f->op = op;
        f->at = n;
        return 0;
    }
    return -1;
}

/* The target of a temporary "<path>.tmp.<pid>" (the name itself when it is not one). */
static void target_of(const char *tmp, char out[HAL_FS_PATH_MAX])
{
    snprintf(out, HAL_FS_PATH_MAX, "%s", tmp);
    char *t = strstr(out, ".tmp.");
    for (char *n; t != NULL && (n = strstr(t + 1, ".tmp.")) != NULL;)
        t = n;
    if (t != NULL)
        *t = '\0';
}

/* Count a call of op on the output path; 1 when this is the one to fail. */
static int strikes(hal_fs_fault *f, int op, const char *path)
{
    if (++f->calls[op] != f->at || f->op != op)
        return 0;
    f->fired = 1;
    target_of(path, f->hit);
    return 1;
}

static int slot_of(const hal_fs_fault *f, int h)
{
    for (int k = 0; k < HAL_FS_OPEN_MAX; k++)
        if (f->open[k].h == h)
            return k;
    return -1;
}

static int ft_create(void *self, const char *path)
{
    hal_fs_fault *f = self;
    if (strikes(f, HAL_FS_CREATE, path)) {
        errno = EACCES;
        return -1;
    }
    int h = px_create(NULL, path), k = h >= 0 ? slot_of(f, -1) : -1;
    if (k >= 0) {
        f->open[k].h = h;
        f->open[k].full = 0;
        snprintf(f->open[k].path, HAL_FS_PATH_MAX, "%s", path);
    }
    return h;
}

static long ft_write(void *self, int h, const void *buf, size_t n)
{
    hal_fs_fault *f = self;
    int k = slot_of(f, h);
    const char *path = k >= 0 ? f->open[k].path : "?";
    if (k >= 0 && f->open[k].full) {
        errno = ENOSPC;
        return -1;
    }
    if (!strikes(f, HAL_FS_WRITE, path))
        return px_write(NULL, h, buf, n);
    if (k >= 0)
        f->open[k].full = 1;
    if (n / 2 == 0) {
        errno = ENOSPC;
        return -1;
    }
    return px_write(NULL, h, buf, n / 2); /* short: the rest finds the disk full */
}

static int ft_sync(void *self, int h)
{
    hal_fs_fault *f = self;
    int k = slot_of(f, h);
    if (strikes(f, HAL_FS_SYNC, k >= 0 ? f->open[k].path : "?")) {
        errno = EIO;
        return -1;
    }
    return px_sync(NULL, h);
}

static int ft_close(void *self, int h)
{
    hal_fs_fault *f = self;
    int k = slot_of(f, h);
    int hit = strikes(f, HAL_FS_CLOSE, k >= 0 ? f->open[k].path : "?");
    if (k >= 0)
        f->open[k].h = -1;
    int r = px_close(NULL, h);
    if (hit) {
        errno = EIO;
        return -1;
    }
    return r;
}

static int ft_rename(void *self, const char *from, const char *to)
{
    if (strikes(self, HAL_FS_RENAME, to)) {
        errno = EIO;
        return -1;
    }
    return px_rename(NULL, from, to);
}

static const afile_ops fault_ops = {ft_create, ft_write, ft_sync, ft_close, ft_rename, px_remove};

afile_fs hal_fs_faulty(hal_fs_fault *f) { return (afile_fs){&fault_ops, f}; }

int hal_fs_install(hal_fs_fault *f)
{
    const char *spec = getenv("LUX_FS_FAULT");
    afile_fs fs = hal_fs_posix();
    int r = 0;
    if (spec != NULL && spec[0] != '\0')
        r = hal_fs_fault_parse(spec, f) == 0 ? 1 : -1;
    if (r == 1)
        fs = hal_fs_faulty(f);
    afile_use(&fs);
    return r;
}

void hal_fs_describe(const hal_fs_fault *f, char *buf, size_t n)
{
    int k = snprintf(buf, n, "fs_calls create %ld write %ld sync %ld close %ld rename %ld",
                     f->calls[HAL_FS_CREATE], f->calls[HAL_FS_WRITE], f->calls[HAL_FS_SYNC],
                     f->calls[HAL_FS_CLOSE], f->calls[HAL_FS_RENAME]);
    if (f->fired && k > 0 && (size_t)k < n)
        snprintf(buf + k, n - (size_t)k, "; fs_fault %s #%ld on %s", hal_fs_op_name(f->op),
                 f->at, f->hit);
}
