/* LD_PRELOAD heap-call counter for luxpaint serve (tests/serve_alloc_test.py): counts the
 * malloc, calloc, realloc, posix_memalign, aligned_alloc, fopen, fopencookie and opendir calls made
 * directly from the luxpaint executable's own code (the caller's return address lies in
 * the executable's text), so the libraries' own allocations (libwebsockets, Mesa,
 * libmodbus) stay out of the count as DESIGN.md allows. SIGUSR2 writes the count so far
 * to $LUX_ALLOC_COUNT (one decimal line, appended). No allocation here: the maps are read
 * with open/read into a static buffer, forwarding goes to glibc's __libc_* entry points. */
#define _GNU_SOURCE
#include <dirent.h>
#include <dlfcn.h>
#include <fcntl.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t m);
extern void *__libc_realloc(void *p, size_t n);
extern void *__libc_memalign(size_t a, size_t n);

static uintptr_t lo, hi;     /* the executable's mappings */
static volatile long count;

static void on_usr2(int sig)
{
    (void)sig;
    const char *path = getenv("LUX_ALLOC_COUNT");
    if (path == NULL)
        return;
    char buf[32];
    int n = 0;
    long c = count;
    char tmp[24];
    int k = 0;
    do
        tmp[k++] = (char)('0' + c % 10);
    while ((c /= 10) > 0 && k < 20);
    while (k > 0)
        buf[n++] = tmp[--k];
    buf[n++] = '\n';
    int fd = open(path, O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
        ssize_t w = write(fd, buf, (size_t)n);
        (void)w;
        close(fd);
    }
}

__attribute__((constructor)) static void init(void)
{
    static char exe[4096], maps[1 << 16];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0)
        return;
    exe[n] = '\0';
    int fd = open("/proc/self/maps", O_RDONLY);
    if (fd < 0)
        return;
    ssize_t got = 0, r;
    while (got < (ssize_t)sizeof maps - 1 && (r = read(fd, maps + got, sizeof maps - 1 - (size_t)got)) > 0)
        got += r;
    close(fd);
    maps[got] = '\0';
    for (char *line = maps; line && *line; line = strchr(line, '\n') ? strchr(line, '\n') + 1 : NULL) {
        char *nl = strchr(line, '\n');
        if (nl)
            *nl = '\0';
        uintptr_t a = (uintptr_t)strtoull(line, NULL, 16);
        const char *dash = strchr(line, '-');
        uintptr_t b = dash ? (uintptr_t)strtoull(dash + 1, NULL, 16) : 0;
        const char *path = strchr(line, '/');
        if (path && strcmp(path, exe) == 0) {
            if (lo == 0 || a < lo)
                lo = a;
            if (b > hi)
                hi = b;
        }
        if (nl)
            *nl = '\n';
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_usr2;
    sa.sa_flags = SA_RESTART;
    sigaction(SIGUSR2, &sa, NULL);
}

#define OURS(ra) ((uintptr_t)(ra) >= lo && (uintptr_t)(ra) < hi)

void *malloc(size_t n)
{
    if (OURS(__builtin_return_address(0)))
        count++;
    return __libc_malloc(n);
}

void *calloc(size_t n, size_t m)
{
    if (OURS(__builtin_return_address(0)))
        count++;
    return __libc_calloc(n, m);
}

void *realloc(void *p, size_t n)
{
    if (OURS(__builtin_return_address(0)))
        count++;
    return __libc_realloc(p, n);
}

int posix_memalign(void **out, size_t a, size_t n)
{
    if (OURS(__builtin_return_address(0)))
        count++;
    *out = __libc_memalign(a, n);
    return *out ? 0 : 12;
}

void *aligned_alloc(size_t a, size_t n)
{
    if (OURS(__builtin_return_address(0)))
        count++;
    return __libc_memalign(a, n);
}

FILE *fopen(const char *path, const char *mode)
{
    static FILE *(*real)(const char *, const char *);
    if (OURS(__builtin_return_address(0)))
        count++;
    if (real == NULL)
        real = (FILE * (*)(const char *, const char *)) dlsym(RTLD_NEXT, "fopen");
    return real(path, mode);
}

/* core/afile's stdio streams (a FILE allocated like fopen's) */
FILE *fopencookie(void *cookie, const char *mode, cookie_io_functions_t io)
{
    static FILE *(*real)(void *, const char *, cookie_io_functions_t);
    if (OURS(__builtin_return_address(0)))
        count++;
    if (real == NULL)
        real = (FILE * (*)(void *, const char *, cookie_io_functions_t)) dlsym(RTLD_NEXT,
                                                                               "fopencookie");
    return real(cookie, mode, io);
}

DIR *opendir(const char *path)
{
    static DIR *(*real)(const char *);
    if (OURS(__builtin_return_address(0)))
        count++;
    if (real == NULL)
        real = (DIR * (*)(const char *)) dlsym(RTLD_NEXT, "opendir");
    return real(path);
}
