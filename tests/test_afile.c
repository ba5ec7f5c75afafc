/* Atomic writes (core/afile): the target holds the old file or the whole new one, and no
 * temporary file is left behind, whether the write succeeds or fails. */
#include <dirent.h>
#include <errno.h>
#include <sys/stat.h>

#include "../core/afile.h"
#include "../hal/fs.h"
#include "harness.h"

static char dir[512];

/* The file's contents (up to cap - 1 bytes), "" when it does not exist. */
static const char *contents(const char *path, char *buf, size_t cap)
{
    buf[0] = '\0';
    FILE *f = fopen(path, "r");
    if (f == NULL)
        return buf;
    size_t n = fread(buf, 1, cap - 1, f);
    buf[n] = '\0';
    fclose(f);
    return buf;
}

/* How many entries the scratch folder holds (temporary files included). */
static int entries(void)
{
    DIR *d = opendir(dir);
    int n = 0;
    for (struct dirent *e; d != NULL && (e = readdir(d)) != NULL;)
        n += e->d_name[0] != '.';
    if (d)
        closedir(d);
    return n;
}

TEST(commit_replaces_the_file_and_leaves_no_temporary)
{
    char path[600], tmp[AFILE_TMP_MAX], buf[64];
    snprintf(path, sizeof path, "%s/out.txt", dir);
    th_put(dir, "out.txt", "old");
    FILE *f = afile_open(path, tmp);
    CHECK(f != NULL);
    fputs("new contents", f);
    CHECK(strcmp(contents(path, buf, sizeof buf), "old") == 0); /* not visible before the commit */
    CHECK_EQ_INT(afile_commit(f, 1, tmp, path), 0);
    CHECK(strcmp(contents(path, buf, sizeof buf), "new contents") == 0);
    CHECK_EQ_INT(entries(), 1);
}

TEST(a_failed_write_keeps_the_old_file)
{
    char path[600], tmp[AFILE_TMP_MAX], buf[64];
    snprintf(path, sizeof path, "%s/keep.txt", dir);
    th_put(dir, "keep.txt", "old");
    int before = entries();
    FILE *f = afile_open(path, tmp);
    CHECK(f != NULL);
    fputs("half", f);
    CHECK_EQ_INT(afile_commit(f, 0, tmp, path), -1); /* the caller saw a write fail */
    CHECK(strcmp(contents(path, buf, sizeof buf), "old") == 0);
    CHECK_EQ_INT(entries(), before);
    f = afile_open(path, tmp);
    CHECK(f != NULL);
    afile_discard(f, tmp);
    CHECK(strcmp(contents(path, buf, sizeof buf), "old") == 0);
    CHECK_EQ_INT(entries(), before);
}

TEST(a_rename_that_cannot_happen_is_reported)
{
    char path[600], tmp[AFILE_TMP_MAX];
    snprintf(path, sizeof path, "%s/sub", dir); /* a folder: rename(file, dir) fails */
    CHECK_EQ_INT(mkdir(path, 0700), 0);
    int before = entries();
    FILE *f = afile_open(path, tmp);
    CHECK(f != NULL);
    fputs("x", f);
    CHECK_EQ_INT(afile_commit(f, 1, tmp, path), -1);
    CHECK(errno != 0);
    CHECK_EQ_INT(entries(), before);
    snprintf(path, sizeof path, "%s/no/such/folder/x", dir);
    CHECK(afile_open(path, tmp) == NULL);
}

/* A file bigger than stdio's buffer, so that it takes several write calls. */
static char big[3 * 8192 + 17];

/* Write big to path through the stream (stdio = 1) or the stream-free path. */
static int write_big(const char *path, int stdio)
{
    if (!stdio)
        return afile_write(path, big, sizeof big);
    char tmp[AFILE_TMP_MAX];
    FILE *f = afile_open(path, tmp);
    if (f == NULL)
        return -1;
    int ok = 1;
    for (size_t i = 0; i < sizeof big && ok; i += 1000) /* many small puts */
        ok = fwrite(big + i, 1, i + 1000 <= sizeof big ? 1000 : sizeof big - i, f) > 0;
    return afile_commit(f, ok, tmp, path);
}

/* Every call of every op fails in turn (the counts from a clean run): the call returns
 * -1 with errno set, the old file is intact, no temporary is left; without the fault the
 * whole file arrives. */
TEST(every_fault_at_every_step_keeps_the_old_file)
{
    char path[600], buf[64];
    for (size_t i = 0; i < sizeof big; i++)
        big[i] = (char)('a' + i % 26);
    snprintf(path, sizeof path, "%s/fault.bin", dir);
    for (int stdio = 0; stdio <= 1; stdio++) {
        hal_fs_fault f;
        CHECK_EQ_INT(hal_fs_fault_parse("count", &f), 0);
        afile_fs fs = hal_fs_faulty(&f);
        afile_use(&fs);
        th_put(dir, "fault.bin", "old");
        CHECK_EQ_INT(write_big(path, stdio), 0);
        CHECK_EQ_INT(f.fired, 0);
        long calls[HAL_FS_NOPS];
        memcpy(calls, f.calls, sizeof calls);
        CHECK_EQ_INT(calls[HAL_FS_CREATE], 1);
        CHECK(calls[HAL_FS_WRITE] >= (stdio ? 3 : 1));
        FILE *in = fopen(path, "rb");
        static char back[sizeof big + 1];
        size_t n = in ? fread(back, 1, sizeof back, in) : 0;
        if (in)
            fclose(in);
        CHECK(n == sizeof big && memcmp(back, big, n) == 0);
        int before = entries();
        for (int op = 0; op < HAL_FS_NOPS; op++)
            for (long k = 1; k <= calls[op]; k++) {
                char spec[32];
                snprintf(spec, sizeof spec, "%s:%ld", hal_fs_op_name(op), k);
                CHECK_EQ_INT(hal_fs_fault_parse(spec, &f), 0);
                th_put(dir, "fault.bin", "old");
                errno = 0;
                int r = write_big(path, stdio);
                int e = errno;
                CHECK(f.fired);
                CHECK(strcmp(f.hit, path) == 0);
                if (r != -1)
                    fprintf(stderr, "%s (stdio %d) did not fail\n", spec, stdio);
                CHECK_EQ_INT(r, -1);
                CHECK(e != 0);
                CHECK(strcmp(contents(path, buf, sizeof buf), "old") == 0);
                CHECK_EQ_INT(entries(), before);
            }
    }
    hal_fs_fault bad;
    CHECK_EQ_INT(hal_fs_fault_parse("write:0", &bad), -1);
    CHECK_EQ_INT(hal_fs_fault_parse("unlink:1", &bad), -1);
    CHECK_EQ_INT(hal_fs_fault_parse("sync:2x", &bad), -1);
    afile_fs px = hal_fs_posix();
    afile_use(&px);
}

int main(void)
{
    th_scratch(dir, sizeof dir, "afile");
    RUN(commit_replaces_the_file_and_leaves_no_temporary);
    RUN(a_failed_write_keeps_the_old_file);
    RUN(a_rename_that_cannot_happen_is_reported);
    RUN(every_fault_at_every_step_keeps_the_old_file);
    return TEST_DONE();
}
