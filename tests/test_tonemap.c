/* Tone mapping against its formulas: Reinhard's global operator with a log-average key,
 * fixed exposure (saturation-based, ISO 100), sRGB encoding, and the grey-to-luminance
 * inverse used by painted images. */
#include "../core/tonemap.h"
#include "harness.h"

TEST(log_average_is_the_geometric_mean_plus_delta)
{
    const float L[4] = {1.0f, 100.0f, 10.0f, 5.0f};
    const uint8_t mask[4] = {1, 1, 0, 0};
    double want = exp((log(1e-4 + 1.0) + log(1e-4 + 100.0)) / 2);
    CHECK_REL(tm_log_average(L, 4, 1, mask), want, 1e-12);
    CHECK_REL(tm_log_average(L, 2, 2, NULL), exp((log(1e-4 + 1) + log(1e-4 + 10)) / 2), 1e-12);
    CHECK_NEAR(tm_log_average(L, 4, 1, (const uint8_t[4]){0, 0, 0, 0}), TM_DELTA, 0);
}

TEST(reinhard_maps_the_key_luminance_to_a_over_one_plus_a)
{
    tm_params p = {.op = TM_REINHARD, .key = 0.18, .log_avg = 40.0};
    CHECK_NEAR(tm_display(&p, 40.0), 0.18 / 1.18, 1e-12);
    CHECK_NEAR(tm_display(&p, 400.0), 1.8 / 2.8, 1e-12);
    CHECK_NEAR(tm_display(&p, 0.0), 0.0, 0);
    CHECK(tm_display(&p, 1e9) < 1.0);
}

TEST(fixed_exposure_saturates_at_1_2_times_2_to_the_ev)
{
    CHECK_NEAR(tm_ev_saturation(0), 1.2, 1e-12);
    CHECK_NEAR(tm_ev_saturation(10), 1.2 * 1024, 1e-9);
    tm_params p = {.op = TM_FIXED, .ev = 4};
    CHECK_NEAR(tm_display(&p, 1.2 * 16 / 2), 0.5, 1e-12);
    CHECK_NEAR(tm_display(&p, 1000), 1.0, 0);
}

TEST(srgb_encoding_and_inverse)
{
    CHECK_NEAR(tm_srgb_encode(0.0031308), 12.92 * 0.0031308, 1e-9);
    CHECK_NEAR(tm_srgb_encode(0.5), 1.055 * pow(0.5, 1 / 2.4) - 0.055, 1e-12);
    for (double v = 0; v <= 1.0; v += 0.01)
        CHECK_NEAR(tm_srgb_decode(tm_srgb_encode(v)), v, 1e-12);
}

TEST(tm_map_keeps_chromaticity_and_background)
{
    const float rgb[8] = {10, 20, 30, 0, 4, 4, 4, 0};
    const uint8_t mask[2] = {1, 0}, bg[3] = {1, 2, 3};
    uint8_t out[6];
    tm_params p = {.op = TM_FIXED, .ev = 6}; /* Lsat 76.8 */
    tm_map(&p, rgb, 4, mask, 2, bg, out);
    for (int k = 0; k < 3; k++) {
        double want = tm_srgb_encode(rgb[k] / 76.8) * 255;
        CHECK(fabs(out[k] - want) <= 0.5 + 1e-9);
    }
    CHECK(out[3] == 1 && out[4] == 2 && out[5] == 3);
}

/* The 8-bit code tm_map writes is the nearest code to 255 * encode(v), for grey values
 * swept densely near black (where sRGB is steepest) and across the range, and on both
 * sides of every code boundary. */
TEST(tm_map_codes_are_the_nearest_srgb_codes)
{
    enum { N = 3000 };
    static float rgb[3 * N];
    static uint8_t out[3 * N];
    const uint8_t bg[3] = {0, 0, 0};
    for (int i = 0; i < N; i++) {
        double v;
        if (i < 1000)
            v = 0.01 * i / 1000.0;
        else if (i < 2000)
            v = (i - 1000) / 999.0;
        else { /* just below / above the boundary between codes k and k + 1 */
            int k = (i - 2000) / 4 % 255;
            double b = tm_srgb_decode((k + 0.5) / 255.0);
            v = b * (((i & 1) ? 1 + 1e-6 : 1 - 1e-6));
        }
        rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = (float)v;
    }
    tm_params p = {.op = TM_IDENTITY};
    tm_map(&p, rgb, 3, NULL, N, bg, out);
    int bad = 0;
    for (int i = 0; i < N; i++) {
        double want = floor(tm_srgb_encode(rgb[3 * i]) * 255 + 0.5);
        if (fabs(out[3 * i] - want) > 0 || out[3 * i + 1] != out[3 * i])
            bad++;
    }
    CHECK_EQ_INT(bad, 0);
}

TEST(grey_level_inverts_the_fixed_exposure)
{
    for (unsigned g = 0; g <= 255; g += 15) {
        double L = tm_grey_to_luminance(5, g);
        tm_params p = {.op = TM_FIXED, .ev = 5};
        double back = tm_srgb_encode(tm_display(&p, L)) * 255;
        CHECK_NEAR(back, (double)g, 1e-6);
    }
    CHECK_NEAR(tm_grey_to_luminance(5, 255), 1.2 * 32, 1e-9);
}

int main(void)
{
    RUN(log_average_is_the_geometric_mean_plus_delta);
    RUN(reinhard_maps_the_key_luminance_to_a_over_one_plus_a);
    RUN(fixed_exposure_saturates_at_1_2_times_2_to_the_ev);
    RUN(srgb_encoding_and_inverse);
    RUN(tm_map_keeps_chromaticity_and_background);
    RUN(tm_map_codes_are_the_nearest_srgb_codes);
    RUN(grey_level_inverts_the_fixed_exposure);
    return TEST_DONE();
}
