/* The Modbus link (hal/mb.c) against the simulated rack over real TCP on 127.0.0.1, with
 * registers read back by a separate plain libmodbus client; address parsing; the fault
 * wrapper's call counting. */
#include "harness.h"

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "../hal/mb.h"
#include "rack_fixture.h"

TEST(parse_tcp)
{
    hal_mb_addr a;
    lux_diag d;
    CHECK(hal_mb_parse_addr("tcp://127.0.0.1:1502", &a, &d) == LUX_OK);
    CHECK(a.kind == HAL_MB_TCP && strcmp(a.host, "127.0.0.1") == 0 && a.port == 1502);
    CHECK(hal_mb_parse_addr("tcp://rack-a.local", &a, &d) == LUX_OK);
    CHECK(strcmp(a.host, "rack-a.local") == 0 && a.port == 502);
    char buf[200];
    hal_mb_parse_addr("tcp://10.0.0.7:15020", &a, &d);
    hal_mb_format_addr(&a, buf, sizeof buf);
    CHECK(strcmp(buf, "tcp://10.0.0.7:15020") == 0);
    const char *badv[] = {"udp://1.2.3.4:5", "tcp://", "tcp://:502", "tcp://h:70000",
                          "tcp://h:12x", "127.0.0.1:502", ""};
    for (size_t i = 0; i < sizeof badv / sizeof *badv; i++) {
        d.msg[0] = '\0';
        CHECK(hal_mb_parse_addr(badv[i], &a, &d) == LUX_EINVAL);
        CHECK(d.msg[0] != '\0');
    }
}

TEST(parse_rtu)
{
    hal_mb_addr a;
    lux_diag d;
    CHECK(hal_mb_parse_addr("rtu:/dev/ttyUSB0?baud=19200&parity=E", &a, &d) == LUX_OK);
    CHECK(a.kind == HAL_MB_RTU && strcmp(a.device, "/dev/ttyUSB0") == 0);
    CHECK(a.baud == 19200 && a.parity == 'E' && a.data_bits == 8 && a.stop_bits == 1);
    CHECK(hal_mb_parse_addr("rtu:/dev/ttyS1?baud=9600&parity=n&stop=2&data=7", &a, &d) == LUX_OK);
    CHECK(a.baud == 9600 && a.parity == 'N' && a.stop_bits == 2 && a.data_bits == 7);
    CHECK(hal_mb_parse_addr("rtu:/dev/ttyAMA0", &a, &d) == LUX_OK);
    CHECK(a.baud == 19200 && a.parity == 'E'); /* Modbus' default framing */
    char buf[200];
    hal_mb_format_addr(&a, buf, sizeof buf);
    CHECK(strcmp(buf, "rtu:/dev/ttyAMA0?baud=19200&parity=E&data=8&stop=1") == 0);
    const char *badv[] = {"rtu:", "rtu:?baud=1", "rtu:/dev/x?baud=abc", "rtu:/dev/x?parity=X",
                          "rtu:/dev/x?speed=9600", "rtu:/dev/x?baud", "rtu:/dev/x?stop=3"};
    for (size_t i = 0; i < sizeof badv / sizeof *badv; i++)
        CHECK(hal_mb_parse_addr(badv[i], &a, &d) == LUX_EINVAL);
}

static lux_status open_link(hal_mb *m, hal_mb_lm *st, int port, uint32_t timeout_ms)
{
    char s[64];
    snprintf(s, sizeof s, "tcp://127.0.0.1:%d", port);
    hal_mb_addr a;
    hal_mb_parse_addr(s, &a, NULL);
    hal_mb_timeouts t = {timeout_ms, 0};
    lux_diag d;
    lux_status r = hal_mb_open(m, st, &a, &t, &d);
    if (r != LUX_OK)
        fprintf(stderr, "open: %s\n", d.msg);
    return r;
}

TEST(write_read_units)
{
    fixture f;
    if (fx_start(&f, fx_config(300)) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    hal_mb m;
    hal_mb_lm st;
    CHECK(open_link(&m, &st, f.port, 2000) == LUX_OK);
    CHECK(hal_mb_connect(&m) == LUX_OK);
    uint16_t v[HAL_MB_MAX_WRITE + 1], back[HAL_MB_MAX_READ];
    for (int i = 0; i <= HAL_MB_MAX_WRITE; i++)
        v[i] = (uint16_t)(1000 + 7 * i);
    lux_status s0 = hal_mb_write(&m, 2, 100, HAL_MB_MAX_WRITE, v); /* the protocol maximum */
    if (s0 != LUX_OK)
        fprintf(stderr, "write: %s\n", m.what);
    CHECK(s0 == LUX_OK);
    CHECK(hal_mb_write(&m, 2, 0, HAL_MB_MAX_WRITE + 1, v) == LUX_EINVAL); /* never sent */
    CHECK(hal_mb_read(&m, 2, 100, HAL_MB_MAX_WRITE, back) == LUX_OK);
    CHECK(memcmp(back, v, HAL_MB_MAX_WRITE * sizeof *v) == 0);
    uint16_t one = 4242;
    CHECK(hal_mb_write(&m, 1, 5, 1, &one) == LUX_OK);
    /* past the end: the slave's own illegal-address exception, and the link stays usable */
    CHECK(hal_mb_write(&m, 1, 299, 2, v) == LUX_EDEVICE);
    CHECK_EQ_INT(m.exception, HAL_MB_EXC_ILLEGAL_ADDRESS);
    /* a unit this rack does not serve */
    CHECK(hal_mb_write(&m, 9, 0, 1, v) == LUX_EDEVICE);
    CHECK_EQ_INT(m.exception, HAL_MB_EXC_GATEWAY_TARGET);
    CHECK(hal_mb_read(&m, 1, 5, 1, back) == LUX_OK && back[0] == 4242);
    hal_mb_close(&m);

    /* an independent client sees the values on the right units: unit ids were sent */
    uint16_t r2[HAL_MB_MAX_WRITE], r1[300];
    CHECK(fx_read(&f, 2, 100, HAL_MB_MAX_WRITE, r2) == 0);
    CHECK(memcmp(r2, v, sizeof r2) == 0);
    CHECK(fx_read(&f, 1, 0, 300, r1) == 0);
    for (int i = 0; i < 300; i++)
        CHECK_EQ_INT(r1[i], i == 5 ? 4242 : 0);
    hal_mb_destroy(&m);
    fx_stop(&f);
}

TEST(exceptions_for_a_range)
{
    rack_config c = fx_config(64);
    c.f.exc_code = HAL_MB_EXC_BUSY;
    c.f.exc_lo = 10;
    c.f.exc_hi = 12;
    fixture f;
    if (fx_start(&f, c) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    hal_mb m;
    hal_mb_lm st;
    CHECK(open_link(&m, &st, f.port, 2000) == LUX_OK);
    CHECK(hal_mb_connect(&m) == LUX_OK);
    uint16_t v[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    CHECK(hal_mb_write(&m, 1, 12, 3, v) == LUX_EDEVICE); /* touches 12 */
    CHECK_EQ_INT(m.exception, HAL_MB_EXC_BUSY);
    CHECK(hal_mb_write(&m, 1, 3, 8, v) == LUX_EDEVICE); /* 3..10 touches 10 */
    CHECK_EQ_INT(m.exception, HAL_MB_EXC_BUSY);
    CHECK(hal_mb_write(&m, 1, 2, 8, v) == LUX_OK);      /* 2..9: just below */
    CHECK(hal_mb_write(&m, 1, 13, 8, v) == LUX_OK);     /* 13..20: just past */
    CHECK(hal_mb_read(&m, 1, 11, 1, v) == LUX_EDEVICE); /* reads too */
    CHECK_EQ_INT(m.exception, HAL_MB_EXC_BUSY);
    hal_mb_destroy(&m);
    fx_stop(&f);
}

TEST(timeout_then_fresh_connection)
{
    rack_config c = fx_config(16);
    c.f.delay_ms = 400;
    c.f.delay_first = 1;
    fixture f;
    if (fx_start(&f, c) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    hal_mb m, m2;
    hal_mb_lm st, st2;
    CHECK(open_link(&m, &st, f.port, 100) == LUX_OK);
    CHECK(hal_mb_connect(&m) == LUX_OK);
    uint16_t v = 77, back = 0;
    CHECK(hal_mb_write(&m, 1, 3, 1, &v) == LUX_ETIMEOUT);
    CHECK_EQ_INT(m.exception, 0);
    hal_mb_close(&m);
    /* a patient link is served once the rack has finished with the slow request */
    CHECK(open_link(&m2, &st2, f.port, 5000) == LUX_OK);
    CHECK(hal_mb_connect(&m2) == LUX_OK);
    v = 78;
    CHECK(hal_mb_write(&m2, 1, 3, 1, &v) == LUX_OK);
    CHECK(hal_mb_read(&m2, 1, 3, 1, &back) == LUX_OK && back == 78);
    hal_mb_destroy(&m2);
    hal_mb_destroy(&m);
    fx_stop(&f);
}

TEST(refused_and_dropped)
{
    /* a bound socket that does not listen refuses connections */
    int s;
    int port = fx_refusing_port(&s);
    if (port == 0)
        FAIL("could not bind on 127.0.0.1");
    hal_mb m;
    hal_mb_lm st;
    CHECK(open_link(&m, &st, port, 500) == LUX_OK);
    CHECK(hal_mb_connect(&m) == LUX_EDEVICE);
    CHECK(strstr(m.what, "connect") != NULL);
    uint16_t v = 1;
    CHECK(hal_mb_write(&m, 1, 0, 1, &v) == LUX_EDEVICE); /* not connected */
    hal_mb_destroy(&m);
    close(s);

    rack_config c = fx_config(16);
    c.f.drop_after = 2;
    fixture f;
    if (fx_start(&f, c) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    CHECK(open_link(&m, &st, f.port, 2000) == LUX_OK);
    CHECK(hal_mb_connect(&m) == LUX_OK);
    CHECK(hal_mb_write(&m, 1, 0, 1, &v) == LUX_OK);
    CHECK(hal_mb_write(&m, 1, 1, 1, &v) == LUX_EDEVICE); /* the rack hung up */
    CHECK_EQ_INT(m.exception, 0);
    hal_mb_close(&m);
    CHECK(hal_mb_connect(&m) == LUX_OK); /* same context, new connection */
    CHECK(hal_mb_write(&m, 1, 1, 1, &v) == LUX_OK);
    hal_mb_destroy(&m);
    fx_stop(&f);
    CHECK_EQ_INT(fx_count(&f, "fault: dropping"), 1);
}

TEST(fault_wrapper_counts_calls)
{
    fixture f;
    if (fx_start(&f, fx_config(16)) != 0)
        FAIL("could not start a rack on 127.0.0.1");
    hal_mb inner, m;
    hal_mb_lm st;
    hal_mb_fault fl;
    CHECK(open_link(&inner, &st, f.port, 2000) == LUX_OK);
    hal_mb_fault_wrap(&m, &fl, &inner);
    fl.fail_from = 2; /* calls: 0 connect, 1 write, 2 write (fails), 3 connect, 4 write */
    fl.fail_n = 1;
    uint16_t v = 5, back = 0;
    CHECK(hal_mb_connect(&m) == LUX_OK);
    CHECK(hal_mb_write(&m, 1, 0, 1, &v) == LUX_OK);
    CHECK(hal_mb_write(&m, 1, 1, 1, &v) == LUX_EDEVICE);
    CHECK(st.connected == 0); /* an injected broken link is really closed */
    CHECK(hal_mb_connect(&m) == LUX_OK);
    CHECK(hal_mb_write(&m, 1, 1, 1, &v) == LUX_OK);
    CHECK_EQ_INT(fl.calls, 5);
    CHECK_EQ_INT(fl.injected, 1);
    /* an injected exception leaves the link open */
    fl.fail_from = fl.calls;
    fl.fail_exception = HAL_MB_EXC_BUSY;
    CHECK(hal_mb_read(&m, 1, 1, 1, &back) == LUX_EDEVICE && m.exception == HAL_MB_EXC_BUSY);
    CHECK(st.connected == 1);
    hal_mb_close(&m);
    hal_mb_destroy(&inner);
    uint16_t r[2];
    CHECK(fx_read(&f, 1, 0, 2, r) == 0 && r[0] == 5 && r[1] == 5);
    fx_stop(&f);
}

int main(void)
{
    RUN(parse_tcp);
    RUN(parse_rtu);
    RUN(write_read_units);
    RUN(exceptions_for_a_range);
    RUN(timeout_then_fresh_connection);
    RUN(refused_and_dropped);
    RUN(fault_wrapper_counts_calls);
    return TEST_DONE();
}
