/* Atomic writes (core/afile): the target holds the old file or the whole new one, and no
 * temporary file is left behind, whether the write succeeds or fails. */
#include <dirent.h>
#include <errno.h>
#include <sys/stat.h>

#include "../core/afile.h"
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

int main(void)
{
    th_scratch(dir, sizeof dir, "afile");
    RUN(commit_replaces_the_file_and_leaves_no_temporary);
    RUN(a_failed_write_keeps_the_old_file);
    RUN(a_rename_that_cannot_happen_is_reported);
    return TEST_DONE();
}
