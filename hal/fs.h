/* The file system under core/afile's atomic writes: POSIX, and for tests a layer over
 * POSIX that fails one chosen call (disk faults, as the rack simulator injects link
 * faults). Programs pick one at start-up: hal_fs_from_env reads LUX_FS_FAULT. */
#ifndef LUX_HAL_FS_H
#define LUX_HAL_FS_H

#include "../core/afile.h"
#include "../core/limits.h"

/* open(O_CREAT|O_TRUNC), write, fsync, close, rename, unlink. */
afile_fs hal_fs_posix(void);

enum { HAL_FS_CREATE, HAL_FS_WRITE, HAL_FS_SYNC, HAL_FS_CLOSE, HAL_FS_RENAME, HAL_FS_NOPS };

/* One fault: the at-th call (from 1) of op fails: create with EACCES, write short (half
 * the bytes; every later write to that file ENOSPC), sync and close with EIO (close still
 * closes), rename with EIO. op HAL_FS_NOPS: no fault, calls only counted. */
typedef struct hal_fs_fault {
    int op;
    long at;
    long calls[HAL_FS_NOPS]; /* calls of each op so far */
    int fired;               /* the fault happened */
    char hit[HAL_FS_PATH_MAX]; /* the output it hit (the target, not the temporary) */
    struct {
        int h, full;
        char path[HAL_FS_PATH_MAX];
    } open[HAL_FS_OPEN_MAX];
} hal_fs_fault;

/* Parse "OP:N" (OP create | write | sync | close | rename, N >= 1) or "count". 0, or -1
 * when spec is not one of those. */
int hal_fs_fault_parse(const char *spec, hal_fs_fault *f);

/* The fault layer over POSIX; f is caller-owned and must outlive the writes. */
afile_fs hal_fs_faulty(hal_fs_fault *f);

/* The name of op (for messages). */
const char *hal_fs_op_name(int op);

/* A program's file system: POSIX, or with LUX_FS_FAULT=OP:N|count in the environment
 * the fault layer over f. Returns 1 when the fault layer is in use, 0 for POSIX, -1 when
 * LUX_FS_FAULT is malformed (POSIX installed). Installs the choice (afile_use). */
int hal_fs_install(hal_fs_fault *f);

/* What the fault layer saw, one line for the program to print at exit:
 * "fs_calls create C write W sync S close X rename R[; fs_fault OP #N on PATH]". */
void hal_fs_describe(const hal_fs_fault *f, char *buf, size_t n);

#endif
