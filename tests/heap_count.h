/* Heap calls counted in a test binary: this header defines malloc, calloc, realloc and
 * free (forwarding to glibc's __libc_* entry points) and counts every call made while
 * heap_counting is non-zero into heap_calls. Under ASan the sanitizer owns malloc:
 * HEAP_COUNT_SKIP is defined instead and nothing is replaced. Include it in one file of
 * a test binary only. */
#ifndef LUX_HEAP_COUNT_H
#define LUX_HEAP_COUNT_H

#include <stddef.h>

#if defined(__SANITIZE_ADDRESS__)
#define HEAP_COUNT_SKIP 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HEAP_COUNT_SKIP 1
#endif
#endif

#ifndef HEAP_COUNT_SKIP
extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t size);
extern void *__libc_realloc(void *p, size_t n);
extern void __libc_free(void *p);
static volatile int heap_counting;
static volatile long heap_calls;
void *malloc(size_t n)
{
    heap_calls += heap_counting;
    return __libc_malloc(n);
}
void *calloc(size_t n, size_t size)
{
    heap_calls += heap_counting;
    return __libc_calloc(n, size);
}
void *realloc(void *p, size_t n)
{
    heap_calls += heap_counting;
    return __libc_realloc(p, n);
}
void free(void *p)
{
    heap_calls += heap_counting && p != NULL;
    __libc_free(p);
}
#endif

#endif
