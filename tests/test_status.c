/* core/status: every code has its own message and maps to a DESIGN.md exit status. */
#include "harness.h"
#include "../core/status.h"

TEST(messages_distinct)
{
    for (int i = 0; i < LUX_STATUS_COUNT; i++) {
        const char *m = lux_strerror((lux_status)i);
        CHECK(m != NULL && strcmp(m, "unknown status") != 0);
        for (int j = 0; j < i; j++)
            CHECK(strcmp(m, lux_strerror((lux_status)j)) != 0);
    }
}

TEST(exit_codes)
{
    CHECK_EQ_INT(lux_exit_code(LUX_OK), 0);
    CHECK_EQ_INT(lux_exit_code(LUX_EFORMAT), 2);
    CHECK_EQ_INT(lux_exit_code(LUX_ECRC), 2);
    CHECK_EQ_INT(lux_exit_code(LUX_EDEVICE), 3);
    CHECK_EQ_INT(lux_exit_code(LUX_EBUDGET), 4);
    CHECK_EQ_INT(lux_exit_code(LUX_ENOCONV), 4);
}

int main(void)
{
    RUN(messages_distinct);
    RUN(exit_codes);
    return TEST_DONE();
}
