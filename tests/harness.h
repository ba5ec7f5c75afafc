/* A small test runner. Each test file defines tests with TEST(name) and lists them in
 * main() via RUN(name); the binary prints one line per failed check and closes with
 * "N passed, N failed, N skipped", exiting non-zero when anything failed.
 * Checks never abort the process: a failed check marks the test failed and goes on. */
#ifndef LUX_HARNESS_H
#define LUX_HARNESS_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "../core/afile.h"
#include "../hal/fs.h"

/* Every output goes through core/afile: the tests write theirs through POSIX, installed
 * before main as a program installs it at start-up (test_afile swaps in the fault layer). */
__attribute__((constructor)) static void th_install_fs(void)
{
    afile_fs fs = hal_fs_posix();
    afile_use(&fs);
}

static int th_failed_checks; /* checks failed in the current test */
static int th_skipped;       /* current test asked to be skipped */
static int th_pass, th_fail, th_skip;
static const char *th_name;

#define TEST(name) static void name(void)

#define CHECK(cond)                                                                  \
    do {                                                                             \
        if (!(cond)) {                                                               \
            th_failed_checks++;                                                      \
            fprintf(stderr, "%s:%d: %s: check failed: %s\n", __FILE__, __LINE__,    \
                    th_name, #cond);                                                 \
        }                                                                            \
    } while (0)

/* |a - b| <= tol, with both values printed on failure. */
#define CHECK_NEAR(a, b, tol)                                                        \
    do {                                                                             \
        double th_a_ = (double)(a), th_b_ = (double)(b), th_t_ = (double)(tol);      \
        if (!(fabs(th_a_ - th_b_) <= th_t_)) {                                       \
            th_failed_checks++;                                                      \
            fprintf(stderr, "%s:%d: %s: %s = %.9g, %s = %.9g, |diff| %.3g > %.3g\n", \
                    __FILE__, __LINE__, th_name, #a, th_a_, #b, th_b_,               \
                    fabs(th_a_ - th_b_), th_t_);                                     \
        }                                                                            \
    } while (0)

/* Relative closeness: |a - b| <= rel * |b|. */
#define CHECK_REL(a, b, rel)                                                         \
    do {                                                                             \
        double th_a_ = (double)(a), th_b_ = (double)(b), th_r_ = (double)(rel);      \
        if (!(fabs(th_a_ - th_b_) <= th_r_ * fabs(th_b_))) {                         \
            th_failed_checks++;                                                      \
            fprintf(stderr, "%s:%d: %s: %s = %.9g, %s = %.9g, rel diff %.3g > %.3g\n", \
                    __FILE__, __LINE__, th_name, #a, th_a_, #b, th_b_,               \
                    th_b_ != 0 ? fabs(th_a_ - th_b_) / fabs(th_b_) : INFINITY, th_r_); \
        }                                                                            \
    } while (0)

#define CHECK_EQ_INT(a, b)                                                           \
    do {                                                                             \
        long long th_a_ = (long long)(a), th_b_ = (long long)(b);                    \
        if (th_a_ != th_b_) {                                                        \
            th_failed_checks++;                                                      \
            fprintf(stderr, "%s:%d: %s: %s = %lld, expected %s = %lld\n", __FILE__,  \
                    __LINE__, th_name, #a, th_a_, #b, th_b_);                        \
        }                                                                            \
    } while (0)

/* Fail the current test with a reason (a set-up step that should have worked: an arena,
 * a rack, a file) and return from it. Skips are only for what the machine cannot do. */
#define FAIL(reason)                                                                 \
    do {                                                                             \
        th_failed_checks++;                                                          \
        fprintf(stderr, "%s:%d: %s: failed: %s\n", __FILE__, __LINE__, th_name,      \
                reason);                                                             \
        return;                                                                      \
    } while (0)

/* Skip the current test with a reason (e.g. ../shared absent); returns from the test. */
#define SKIP(reason)                                                                 \
    do {                                                                             \
        th_skipped = 1;                                                              \
        fprintf(stderr, "%s: skipped: %s\n", th_name, reason);                       \
        return;                                                                      \
    } while (0)

#define RUN(name)                                                                    \
    do {                                                                             \
        th_name = #name;                                                             \
        th_failed_checks = 0;                                                        \
        th_skipped = 0;                                                              \
        name();                                                                      \
        if (th_skipped && th_failed_checks == 0) {                                   \
            th_skip++;                                                               \
        } else if (th_failed_checks == 0) {                                          \
            th_pass++;                                                               \
        } else {                                                                     \
            th_fail++;                                                               \
            fprintf(stderr, "FAIL %s\n", #name);                                     \
        }                                                                            \
    } while (0)

#define TEST_DONE()                                                                  \
    (printf("%d passed, %d failed, %d skipped\n", th_pass, th_fail, th_skip),        \
     th_fail == 0 ? 0 : 1)

/* Path of ../shared relative to the project root, or NULL with a message when absent. */
static inline const char *th_shared(void)
{
    const char *s = getenv("LUX_SHARED");
    if (s == NULL)
        s = "../shared";
    char probe[4096];
    snprintf(probe, sizeof probe, "%s/DESIGN.md", s);
    FILE *f = fopen(probe, "r");
    if (f == NULL)
        return NULL;
    fclose(f);
    return s;
}

/* dir/name under ../shared (e.g. "photometry", "3.IES") into buf when it is readable,
 * else NULL (the caller skips: the shared interiors are absent). */
static inline const char *th_shared_file(const char *dir, const char *name, char *buf,
                                         size_t n)
{
    const char *sh = th_shared();
    if (sh == NULL)
        return NULL;
    snprintf(buf, n, "%s/%s/%s", sh, dir, name);
    FILE *f = fopen(buf, "rb");
    if (f == NULL)
        return NULL;
    fclose(f);
    return buf;
}

/* Run "PROGRAM ARGS 2>&1" (PROGRAM as $LUXPAINT gives it: it may carry a qemu prefix),
 * its output into buf (size cap); the exit status, -1 when it could not run. */
static inline int th_run(const char *program, char *buf, size_t cap, const char *args)
{
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "%s %s 2>&1", program, args);
    FILE *p = popen(cmd, "r");
    if (p == NULL)
        return -1;
    size_t n = fread(buf, 1, cap - 1, p);
    buf[n] = '\0';
    int st = pclose(p);
    return st != -1 && WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* A fresh scratch folder under $LUX_TMP (or /tmp) named PREFIXXXXXXX, into dir. */
static inline void th_scratch(char *dir, size_t cap, const char *prefix)
{
    const char *t = getenv("LUX_TMP");
    snprintf(dir, cap, "%s/%sXXXXXX", t ? t : "/tmp", prefix);
    if (mkdtemp(dir) == NULL)
        snprintf(dir, cap, "/tmp");
}

/* Write text to dir/name (test input files). */
static inline void th_put(const char *dir, const char *name, const char *text)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *f = fopen(p, "w");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

#endif
