/* Atomic file writes; see afile.h. */
#include "afile.h"

#include <errno.h>
#include <unistd.h>

FILE *afile_open(const char *path, char tmp[AFILE_TMP_MAX])
{
    int k = snprintf(tmp, AFILE_TMP_MAX, "%s.tmp.%ld", path, (long)getpid());
    if (k < 0 || k >= AFILE_TMP_MAX) {
        errno = ENAMETOOLONG;
        return NULL;
    }
    return fopen(tmp, "wb");
}

int afile_commit(FILE *f, int ok, const char *tmp, const char *path)
{
    ok = (fflush(f) == 0) && ok;
    ok = (fsync(fileno(f)) == 0) && ok;
    int err = ok ? 0 : (errno ? errno : EIO);
    if (fclose(f) != 0 && ok) {
        ok = 0;
        err = errno;
    }
    if (ok && rename(tmp, path) != 0) {
        ok = 0;
        err = errno;
    }
    if (!ok) {
        remove(tmp);
        errno = err;
        return -1;
    }
    return 0;
}

void afile_discard(FILE *f, const char *tmp)
{
    if (f != NULL)
        fclose(f);
    remove(tmp);
}
