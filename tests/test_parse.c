/* config/parse: strict numbers, vectors, sizes and names. */
#include "harness.h"
#include "../config/parse.h"

TEST(numbers)
{
    double d;
    long l;
    CHECK(parse_double(" 2.5 ", &d) == LUX_OK && d == 2.5);
    CHECK(parse_double("2.5x", &d) == LUX_EINVAL);
    CHECK(parse_double("nan", &d) == LUX_EINVAL);
    CHECK(parse_double("inf", &d) == LUX_EINVAL);
    CHECK(parse_double("0x10", &d) == LUX_EINVAL);
    CHECK(parse_double("", &d) == LUX_EINVAL);
    CHECK(parse_double("1e999", &d) == LUX_EINVAL);
    CHECK(parse_long("247", 1, 247, &l) == LUX_OK && l == 247);
    CHECK(parse_long("248", 1, 247, &l) == LUX_EINVAL);
    CHECK(parse_long("1.5", 0, 9, &l) == LUX_EINVAL);
}

TEST(vectors)
{
    double v[3];
    CHECK(parse_vec("0, 6, 8", 3, v) == LUX_OK && v[0] == 0 && v[1] == 6 && v[2] == 8);
    CHECK(parse_vec("0, 6", 3, v) == LUX_EINVAL);
    CHECK(parse_vec("0, 6, 8, 9", 3, v) == LUX_EINVAL);
    CHECK(parse_vec("0;6;8", 3, v) == LUX_EINVAL);
    CHECK(parse_rgb("0.5", v) == LUX_OK && v[0] == 0.5 && v[2] == 0.5);
    CHECK(parse_rgb("1, 0.5, 0.25", v) == LUX_OK && v[1] == 0.5 && v[2] == 0.25);
}

TEST(bytes_and_sizes)
{
    uint64_t b;
    uint32_t w, h;
    CHECK(parse_bytes("64M", &b) == LUX_OK && b == 64ull << 20);
    CHECK(parse_bytes("1.5K", &b) == LUX_OK && b == 1536);
    CHECK(parse_bytes("2GiB", &b) == LUX_OK && b == 2ull << 30);
    CHECK(parse_bytes("12", &b) == LUX_OK && b == 12);
    CHECK(parse_bytes("-1M", &b) == LUX_EINVAL);
    CHECK(parse_bytes("64Q", &b) == LUX_EINVAL);
    CHECK(parse_size("1280x720", &w, &h) == LUX_OK && w == 1280 && h == 720);
    CHECK(parse_size("0x720", &w, &h) == LUX_EINVAL);
    CHECK(parse_size("1280", &w, &h) == LUX_EINVAL);
}

TEST(names)
{
    char n[8];
    CHECK(parse_name("  FOH1 ", n, sizeof n) == LUX_OK && strcmp(n, "FOH1") == 0);
    CHECK(parse_name("toolongname", n, sizeof n) == LUX_ERANGE);
}

int main(void)
{
    RUN(numbers);
    RUN(vectors);
    RUN(bytes_and_sizes);
    RUN(names);
    return TEST_DONE();
}
