/* hal/dmx (output addresses) and core/push_dmx (slot values, patch checks): addresses as
 * DESIGN.md writes them and the refusals, the DMX law against values worked out by hand
 * (8-bit round(255 c), 16-bit round(65535 c) split coarse/fine, c from the curve: linear
 * c = level, square c = sqrt(level)), and push_dmx_init's refusal of slots shared or out of
 * range. The engine itself runs against a real olad in tests/it_ola.sh. */
#include "harness.h"
#include "../core/arena.h"
#include "../core/push_dmx.h"
#include "../core/venue.h"
#include "../hal/dmx.h"

TEST(addresses)
{
    hal_dmx_addr a;
    lux_diag d;
    CHECK(hal_dmx_is_addr("ola:1") && !hal_dmx_is_addr("tcp://x:1") && !hal_dmx_is_addr(NULL));
    CHECK(hal_dmx_parse_addr("ola:1,2,7", &a, &d) == LUX_OK);
    CHECK(strcmp(a.host, "127.0.0.1") == 0 && a.port == 9010);
    CHECK_EQ_INT(a.nuniverses, 3);
    CHECK_EQ_INT(a.universes[2], 7);
    CHECK(hal_dmx_parse_addr("ola://10.0.0.5:9011/4", &a, &d) == LUX_OK);
    CHECK(strcmp(a.host, "10.0.0.5") == 0 && a.port == 9011 && a.universes[0] == 4);
    char buf[128];
    hal_dmx_format_addr(&a, buf, sizeof buf);
    CHECK(strcmp(buf, "ola://10.0.0.5:9011/4") == 0);
    const char *bad[] = {"ola:", "ola:0", "ola:1,1", "ola:1;2", "ola:x", "ola://h/1",
                         "ola://h:0/1", "ola://h:70000/1", "ola://:9010/1", "ola://h:9010/",
                         "ola:4294967295"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        memset(&d, 0, sizeof d);
        CHECK(hal_dmx_parse_addr(bad[i], &a, &d) == LUX_EINVAL);
        CHECK(d.msg[0] != '\0');
    }
}

TEST(values_by_hand)
{
    push_dmx_chan c8 = {0, 1, 1, 0, LUX_CURVE_LINEAR}, c16 = {0, 1, 2, 3, LUX_CURVE_SQUARE};
    CHECK_EQ_INT(push_dmx_value(&c8, 0.5), 128);   /* 127.5 rounds half up */
    CHECK_EQ_INT(push_dmx_value(&c8, 1.0), 255);
    CHECK_EQ_INT(push_dmx_value(&c8, 0.0), 0);
    CHECK_EQ_INT(push_dmx_value(&c8, 0.77), 196); /* 196.35 */
    CHECK_EQ_INT(push_dmx_value(&c16, 0.3), 35895); /* sqrt(.3) 65535 = 35894.96 */
    CHECK_EQ_INT(push_dmx_value(&c16, 0.25), 32768); /* 32767.5 rounds up */
    CHECK_EQ_INT(push_dmx_value(&c16, 1.0), 65535);
    CHECK_EQ_INT(push_dmx_value(&c16, 1.5), 65535); /* clamped */
}

TEST(init_refusals)
{
    static unsigned char mem[1 << 16];
    lux_arena a;
    lux_diag d;
    uint32_t u[2] = {1, 2};
    const struct {
        push_dmx_chan c[2];
        const char *says;
    } cases[] = {
        {{{0, 1, 1, 0, 0}, {1, 1, 1, 0, 0}}, "share universe 1 slot 1"},
        {{{0, 1, 1, 2, 0}, {1, 1, 2, 0, 0}}, "share universe 1 slot 2"},
        {{{0, 1, 5, 0, 0}, {1, 3, 1, 0, 0}}, "universe 3 is not one"},
        {{{0, 1, 513, 0, 0}, {1, 2, 1, 0, 0}}, "out of range"},
        {{{0, 1, 4, 4, 0}, {1, 2, 1, 0, 0}}, "out of range"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        arena_init(&a, mem, sizeof mem, sizeof mem);
        push_dmx_engine e;
        memset(&d, 0, sizeof d);
        CHECK(push_dmx_init(&e, &a, cases[i].c, 2, u, 2, &d) == LUX_EINVAL);
        if (strstr(d.msg, cases[i].says) == NULL)
            fprintf(stderr, "case %zu: %s\n", i, d.msg);
        CHECK(strstr(d.msg, cases[i].says) != NULL);
    }
    /* the same slot in two universes is fine, and the arena holds what _bytes says */
    push_dmx_chan ok[2] = {{0, 1, 1, 2, 0}, {1, 2, 1, 2, 0}};
    arena_init(&a, mem, push_dmx_bytes(2, 2), push_dmx_bytes(2, 2));
    push_dmx_engine e;
    CHECK(push_dmx_init(&e, &a, ok, 2, u, 2, &d) == LUX_OK);
    CHECK_EQ_INT(e.ch_u[1], 1);
}

int main(void)
{
    RUN(addresses);
    RUN(values_by_hand);
    RUN(init_refusals);
    return TEST_DONE();
}
