/* core/arena: alignment, budget, high-water mark, sealing, and the fail-the-k-th sweep. */
#include "harness.h"
#include "../core/arena.h"

#include <stdint.h>

static unsigned char block[1 << 16];

TEST(alignment_and_bounds)
{
    lux_arena a;
    arena_init(&a, block, sizeof block, 0);
    void *p = NULL, *q = NULL;
    CHECK(arena_alloc(&a, 3, 0, &p) == LUX_OK);
    CHECK(arena_alloc(&a, 10, 64, &q) == LUX_OK);
    CHECK(((uintptr_t)p & 15u) == 0);
    CHECK(((uintptr_t)q & 63u) == 0);
    CHECK((unsigned char *)q >= (unsigned char *)p + 3);
    CHECK((unsigned char *)q + 10 <= block + sizeof block);
    CHECK(arena_alloc(&a, 8, 3, &p) == LUX_EINVAL);
    for (int i = 0; i < 10; i++)
        CHECK(((unsigned char *)q)[i] == 0);
}

TEST(budget_is_enforced)
{
    lux_arena a;
    arena_init(&a, block, sizeof block, 1000);
    void *p = NULL;
    CHECK(arena_alloc(&a, 1001, 1, &p) == LUX_ENOMEM);
    CHECK(p == NULL);
    CHECK(arena_alloc(&a, 1000, 1, &p) == LUX_OK);
    CHECK(arena_alloc(&a, 1, 1, &p) == LUX_ENOMEM);
    CHECK_EQ_INT(a.used, 1000);
    /* overflow in count * size is refused, not wrapped */
    CHECK(arena_array(&a, SIZE_MAX / 2, 4, &p) == LUX_ENOMEM);
}

TEST(high_water_and_reset)
{
    lux_arena a;
    arena_init(&a, block, sizeof block, 0);
    void *p;
    size_t m = arena_mark(&a);
    CHECK(arena_alloc(&a, 4096, 1, &p) == LUX_OK);
    arena_reset_to(&a, m);
    CHECK_EQ_INT(a.used, 0);
    CHECK_EQ_INT(a.high, 4096);
    CHECK(arena_alloc(&a, 100, 1, &p) == LUX_OK);
    CHECK_EQ_INT(a.high, 4096);
}

TEST(sealed_refuses)
{
    lux_arena a;
    arena_init(&a, block, sizeof block, 0);
    void *p;
    CHECK(arena_alloc(&a, 16, 0, &p) == LUX_OK);
    arena_seal(&a);
    CHECK(arena_alloc(&a, 16, 0, &p) == LUX_ESEALED);
    CHECK(p == NULL);
}

/* A caller that makes several allocations and must release nothing on failure: it reports
 * the first failing status. The sweep proves that every one of its failure points is
 * reached and reported, and that it succeeds once k passes the last allocation. */
static lux_status three_tables(lux_arena *a, double **x, int **idx, char **names)
{
    lux_status s;
    if ((s = arena_array(a, 100, sizeof **x, (void **)x)) != LUX_OK)
        return s;
    if ((s = arena_array(a, 50, sizeof **idx, (void **)idx)) != LUX_OK)
        return s;
    return arena_array(a, 200, 1, (void **)names);
}

TEST(fail_kth_sweep)
{
    lux_arena a;
    int k;
    for (k = 0; k < 100; k++) {
        arena_init(&a, block, sizeof block, 0);
        arena_fail_at(&a, k);
        double *x = NULL;
        int *idx = NULL;
        char *names = NULL;
        lux_status s = three_tables(&a, &x, &idx, &names);
        if (s == LUX_OK) {
            CHECK(x != NULL && idx != NULL && names != NULL);
            break;
        }
        CHECK(s == LUX_ENOMEM);
    }
    CHECK_EQ_INT(k, 3); /* fails at k = 0, 1, 2; first success at k = 3 */
}

int main(void)
{
    RUN(alignment_and_bounds);
    RUN(budget_is_enforced);
    RUN(high_water_and_reset);
    RUN(sealed_refuses);
    RUN(fail_kth_sweep);
    return TEST_DONE();
}
