/* Dimmer laws: the map from a luminaire's light output (fraction of full, in [0, 1]) to
 * the control value its dimmer needs (fraction of full control), and back.
 * Every law is continuous and strictly increasing on [0, 1] with 0 -> 0 and 1 -> 1, so the
 * inverse exists and a fade that is monotonic in output is monotonic in control.
 * Everything is computed in double; rounding to the register scale (half up) is the last
 * step (dimmer_register). Table laws are piecewise linear in output over control knots
 * spaced evenly at 10 % of control. */
#ifndef LUX_DIMMER_H
#define LUX_DIMMER_H

#include <stdint.h>

#include "status.h"
#include "venue.h"

#define DIMMER_NCURVES 4u         /* laws known: LUX_CURVE_LINEAR .. LUX_CURVE_INVSQUARE */
#define DIMMER_DEFAULT_SCALE 10000u /* register value at full: 0.01 % steps */
#define DIMMER_TABLE_KNOTS 11     /* control 0, 10, ..., 100 % */

/* Control fraction for light output fraction out (clamped to [0, 1]); NaN gives 0. */
double dimmer_control(uint32_t curve, double out);

/* Light output fraction that control fraction c (clamped to [0, 1]) gives: the inverse. */
double dimmer_output(uint32_t curve, double c);

/* Register value for output at the given scale: round half up of control * scale (a value
 * within 1e-9 of a half is the half), in [0, min(scale, 65535)]. */
uint16_t dimmer_register(uint32_t curve, uint32_t scale, double out);

/* The output table of a table law (DIMMER_TABLE_KNOTS values, output at control k/10),
 * or NULL for an analytic law or an unknown id. */
const double *dimmer_table(uint32_t curve);

/* Law name <-> id: "linear", "square", "scurve", "invsquare". LUX_EINVAL when unknown. */
lux_status dimmer_curve_parse(const char *name, uint32_t *curve);
const char *dimmer_curve_name(uint32_t curve); /* "?" when unknown */

#endif
