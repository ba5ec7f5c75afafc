/* Dimmer laws against independent truth: hand-worked register values, the published
 * table knots, and a brute-force search over every register value that uses only the
 * forward direction (control -> output) of each law — the code under test inverts it. */
#include "harness.h"

#include "../core/dimmer.h"
#include "laws.h"

TEST(linear_by_hand)
{
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_LINEAR, 10000, 0.5), 5000);
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_LINEAR, 10000, 0.12345), 1235); /* half up */
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_LINEAR, 10000, 0.12344), 1234);
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_LINEAR, 255, 0.5), 128);        /* 127.5 up */
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_LINEAR, 255, 0.3), 77);         /* 76.5 up */
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_LINEAR, 65535, 1.0), 65535);
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_LINEAR, 10000, 0.0), 0);
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_LINEAR, 10000, 1.5), 10000);
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_LINEAR, 10000, -0.2), 0);
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_LINEAR, 10000, NAN), 0);
}

TEST(square_by_hand)
{
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_SQUARE, 10000, 0.25), 5000); /* sqrt .25 = .5 */
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_SQUARE, 10000, 0.81), 9000);
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_SQUARE, 255, 0.5), 180);     /* 180.31 */
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_SQUARE, 100, 0.01), 10);
    CHECK_NEAR(dimmer_control(LUX_CURVE_SQUARE, 0.5), 0.70710678118654752, 1e-15);
}

TEST(table_knots_exact)
{
    /* At a knot the control is exactly k/10 of full. */
    for (int k = 0; k <= 10; k++) {
        CHECK_EQ_INT(dimmer_register(LUX_CURVE_SCURVE, 10000, S_KNOTS[k]), 1000 * k);
        CHECK_EQ_INT(dimmer_register(LUX_CURVE_INVSQUARE, 10000, INV_KNOTS[k]), 1000 * k);
        CHECK_NEAR(dimmer_output(LUX_CURVE_SCURVE, k / 10.0), S_KNOTS[k], 1e-15);
    }
    /* Halfway along a segment in output is halfway in control (linear within segments). */
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_SCURVE, 10000, 0.375), 4500);
    CHECK_EQ_INT(dimmer_register(LUX_CURVE_INVSQUARE, 10000, (0.3162 + 0.4472) / 2), 1500);
}

TEST(brute_force_all_laws)
{
    const uint32_t scales[3] = {100, 255, 10000};
    unsigned seed = 12345;
    for (uint32_t curve = 0; curve < DIMMER_NCURVES; curve++) {
        for (int si = 0; si < 3; si++) {
            for (int t = 0; t < 40; t++) {
                seed = seed * 1103515245u + 12345u;
                double out = (double)(seed >> 8) / (double)(1u << 24);
                long want = brute_register(curve, scales[si], out);
                long got = dimmer_register(curve, scales[si], out);
                if (got != want)
                    fprintf(stderr, "curve %u scale %u out %.9f: got %ld want %ld\n", curve,
                            scales[si], out, got, want);
                CHECK_EQ_INT(got, want);
            }
        }
    }
}

TEST(inverse_and_monotonic)
{
    for (uint32_t curve = 0; curve < DIMMER_NCURVES; curve++) {
        long prev = -1;
        double prevc = -1;
        for (int i = 0; i <= 2000; i++) {
            double out = i / 2000.0;
            double c = dimmer_control(curve, out);
            CHECK_NEAR(law_out(curve, c), out, 1e-12); /* forward of the inverse */
            CHECK_NEAR(dimmer_output(curve, c), out, 1e-12);
            CHECK(c >= prevc);
            long r = dimmer_register(curve, 10000, out);
            CHECK(r >= prev);
            prev = r;
            prevc = c;
        }
        CHECK_EQ_INT(dimmer_register(curve, 10000, 1.0), 10000);
        CHECK_EQ_INT(dimmer_register(curve, 10000, 0.0), 0);
    }
}

TEST(names)
{
    uint32_t c = 99;
    CHECK(dimmer_curve_parse("linear", &c) == LUX_OK && c == LUX_CURVE_LINEAR);
    CHECK(dimmer_curve_parse("square", &c) == LUX_OK && c == LUX_CURVE_SQUARE);
    CHECK(dimmer_curve_parse("scurve", &c) == LUX_OK && c == LUX_CURVE_SCURVE);
    CHECK(dimmer_curve_parse("invsquare", &c) == LUX_OK && c == LUX_CURVE_INVSQUARE);
    CHECK(dimmer_curve_parse("cubic", &c) == LUX_EINVAL);
    CHECK(strcmp(dimmer_curve_name(LUX_CURVE_SCURVE), "scurve") == 0);
    CHECK(strcmp(dimmer_curve_name(77), "?") == 0);
    CHECK(dimmer_table(LUX_CURVE_LINEAR) == NULL);
}

int main(void)
{
    RUN(linear_by_hand);
    RUN(square_by_hand);
    RUN(table_knots_exact);
    RUN(brute_force_all_laws);
    RUN(inverse_and_monotonic);
    RUN(names);
    return TEST_DONE();
}
