/* A parallel for over [0, n) in chunks: see par.h. Moved here from transfer.c, which
 * runs its direct light, gathers and bounces with it. */
#include "par.h"

#include <pthread.h>
#include <stdatomic.h>
#include <time.h>

typedef struct pool {
    bake_work_fn fn;
    void *ctx;
    uint32_t n, chunk;
    atomic_uint next;
    atomic_uint done;
    pthread_mutex_t mu;   /* with cv: wakes the caller when the last item is done */
    pthread_cond_t cv;
} pool;

typedef struct worker {
    pool *p;
    int tid;
} worker;

static void *work_loop(void *arg)
{
    worker *w = arg;
    pool *p = w->p;
    for (;;) {
        uint32_t b = atomic_fetch_add(&p->next, p->chunk);
        if (b >= p->n)
            break;
        uint32_t e = b + p->chunk < p->n ? b + p->chunk : p->n;
        p->fn(p->ctx, w->tid, b, e);
        if (atomic_fetch_add(&p->done, e - b) + (e - b) >= p->n) {
            pthread_mutex_lock(&p->mu);
            pthread_cond_signal(&p->cv);
            pthread_mutex_unlock(&p->mu);
        }
    }
    return NULL;
}

void bake_par_for(int nthreads, uint32_t n, uint32_t chunk, bake_work_fn fn, void *ctx,
                  bake_progress_fn progress, void *progress_ctx, const char *stage)
{
    pool p;
    p.fn = fn;
    p.ctx = ctx;
    p.n = n;
    p.chunk = chunk ? chunk : 1;
    atomic_init(&p.next, 0);
    atomic_init(&p.done, 0);
    pthread_mutex_init(&p.mu, NULL);
    pthread_cond_init(&p.cv, NULL);
    enum { MAXT = 256 };
    pthread_t th[MAXT];
    worker w[MAXT];
    int nt = nthreads < 1 ? 1 : nthreads > MAXT ? MAXT : nthreads;
    int started = 0;
    for (int t = 0; t < nt; t++) {
        w[t].p = &p;
        w[t].tid = t;
        if (pthread_create(&th[t], NULL, work_loop, &w[t]) != 0)
            break;
        started++;
    }
    if (started == 0) { /* no threads available: do it here */
        w[0].p = &p;
        w[0].tid = 0;
        work_loop(&w[0]);
    }
    pthread_mutex_lock(&p.mu);
    while (started > 0 && atomic_load(&p.done) < n) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        ts.tv_nsec += 100 * 1000 * 1000;
        if (ts.tv_nsec >= 1000000000L) {
            ts.tv_sec++;
            ts.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&p.cv, &p.mu, &ts);
        if (progress && atomic_load(&p.done) < n)
            progress(progress_ctx, stage, atomic_load(&p.done), n);
    }
    pthread_mutex_unlock(&p.mu);
    for (int t = 0; t < started; t++)
        pthread_join(th[t], NULL);
    pthread_mutex_destroy(&p.mu);
    pthread_cond_destroy(&p.cv);
    if (progress)
        progress(progress_ctx, stage, n, n);
}
