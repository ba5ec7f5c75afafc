/* Photometry constants in one place.
 * Units everywhere in luxpaint: lengths in metres, illuminance E in lux (lm/m^2),
 * luminance L in cd/m^2, intensity in cd, flux in lm. A Lambertian surface of reflectance
 * rho under illuminance E has luminance L = rho E / pi; an isotropic source of I cd emits
 * 4 pi I lm. Colours are linear Rec. 709 RGB; their luminance (the Y of CIE XYZ) weighs
 * the channels with the Rec. 709 / sRGB luma coefficients below. */
#ifndef LUX_PHOTO_H
#define LUX_PHOTO_H

#define LUX_PI 3.14159265358979323846

/* Rec. 709 luminance weights of linear R, G, B (they sum to 1). */
#define LUX_LUMA_R 0.2126
#define LUX_LUMA_G 0.7152
#define LUX_LUMA_B 0.0722

/* Luminance (Y) of a linear Rec. 709 colour. */
static inline double lux_luma(const double rgb[3])
{
    return LUX_LUMA_R * rgb[0] + LUX_LUMA_G * rgb[1] + LUX_LUMA_B * rgb[2];
}

/* The same for a float colour, computed in double. */
static inline double lux_luma_f(const float rgb[3])
{
    return LUX_LUMA_R * rgb[0] + LUX_LUMA_G * rgb[1] + LUX_LUMA_B * rgb[2];
}

#endif
