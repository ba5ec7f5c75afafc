/* A parallel for over [0, n): nthreads threads take chunks of chunk items in turn and
 * call fn(ctx, tid, begin, end) on each; the calling thread waits and, about every 0.1 s,
 * reports progress(progress_ctx, stage, done, n) (progress may be NULL), and once more
 * with done = n at the end. If no thread can be started, the caller does the work. */
#ifndef LUX_PAR_H
#define LUX_PAR_H

#include <stdint.h>

typedef void (*bake_work_fn)(void *ctx, int tid, uint32_t begin, uint32_t end);
typedef void (*bake_progress_fn)(void *ctx, const char *stage, uint64_t done, uint64_t total);

void bake_par_for(int nthreads, uint32_t n, uint32_t chunk, bake_work_fn fn, void *ctx,
                  bake_progress_fn progress, void *progress_ctx, const char *stage);

#endif
