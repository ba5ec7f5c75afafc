/* "No allocation in the send loop": count the process's malloc/calloc/realloc calls made
 * by this thread while push_run works, for a short and a ten times longer fade, with and
 * without a dropped connection to recover from. The counts must not grow with the work
 * (and are expected to be zero). Counting interposes malloc for our code and the shared
 * libraries (libmodbus) — glibc's calls to itself are not seen — so it runs only outside
 * ASan, which has its own allocator. */
#include "harness.h"

#include "../core/push.h"
#include "../hal/clock.h"
#include "rack_fixture.h"

#if defined(__SANITIZE_ADDRESS__)
#define NO_COUNT 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define NO_COUNT 1
#endif
#endif

#ifndef NO_COUNT
extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t m);
extern void *__libc_realloc(void *p, size_t n);
static _Thread_local int counting;
static long nallocs;
void *malloc(size_t n)
{
    nallocs += counting;
    return __libc_malloc(n);
}
void *calloc(size_t n, size_t m)
{
    nallocs += counting;
    return __libc_calloc(n, m);
}
void *realloc(void *p, size_t n)
{
    nallocs += counting;
    return __libc_realloc(p, n);
}
#endif

#ifndef NO_COUNT
#define N 300
static unsigned char block[1 << 18];

/* Allocations during one push of a fade of fade_s seconds (virtual clock), optionally with
 * the rack dropping the connection mid-fade. */
static long allocs_for(double fade_s, int drop, uint32_t *frames)
{
    rack_config c = fx_config(512);
    if (drop)
        c.f.drop_after = 40;
    fixture f;
    if (fx_start(&f, c) != 0)
        return -1;
    push_chan ch[N];
    double lev[N];
    for (uint32_t i = 0; i < N; i++) {
        push_chan x = {i, 1 + i % 2, i / 2 * 3, i % 4, 10000};
        ch[i] = x;
        lev[i] = (double)i / N;
    }
    lux_arena a;
    arena_init(&a, block, sizeof block, 0);
    push_engine e;
    lux_diag d;
    long n = -1;
    char addr[64];
    snprintf(addr, sizeof addr, "tcp://127.0.0.1:%d", f.port);
    hal_mb_addr ad;
    hal_mb link;
    hal_mb_lm lm;
    if (push_init(&e, &a, ch, N, &d) == LUX_OK && hal_mb_parse_addr(addr, &ad, &d) == LUX_OK &&
        hal_mb_open(&link, &lm, &ad, NULL, &d) == LUX_OK) {
        arena_seal(&a);
        push_opts o;
        push_opts_default(&o);
        o.fade_s = fade_s;
        o.verify = 1;
        int64_t t = 0;
        hal_clock clk = hal_clock_virtual(&t);
        push_result r;
        nallocs = 0;
        counting = 1;
        lux_status s = push_run(&e, lev, &link, &clk, &o, &r);
        counting = 0;
        n = nallocs;
        CHECK(s == LUX_OK);
        CHECK(!drop || r.reconnects == 1);
        *frames = r.frames_sent;
        hal_mb_destroy(&link);
    }
    fx_stop(&f);
    return n;
}
#endif

TEST(allocations_do_not_grow_with_frames)
{
#ifdef NO_COUNT
    SKIP("allocation counting runs outside ASan");
#else
    /* the counter itself works: it sees what libmodbus allocates for a context */
    nallocs = 0;
    counting = 1;
    modbus_t *m = modbus_new_tcp("127.0.0.1", 1502);
    counting = 0;
    modbus_free(m);
    CHECK(nallocs >= 1);
    uint32_t f1 = 0, f2 = 0, f3 = 0;
    long a1 = allocs_for(0.2, 0, &f1), a2 = allocs_for(2.0, 0, &f2), a3 = allocs_for(2.0, 1, &f3);
    fprintf(stderr, "allocations: %ld in %u frames, %ld in %u frames, %ld in %u frames with a "
                    "reconnect\n", a1, f1, a2, f2, a3, f3);
    CHECK_EQ_INT(f1, 5);
    CHECK_EQ_INT(f2, 50);
    CHECK(a1 >= 0);
    CHECK_EQ_INT(a2, a1);
    CHECK_EQ_INT(a3, a1);
    CHECK_EQ_INT(a1, 0);
#endif
}

int main(void)
{
    RUN(allocations_do_not_grow_with_frames);
    return TEST_DONE();
}
