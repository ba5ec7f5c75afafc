/* Number and value parsing lives in core (core/parse.h); this header only forwards to it
 * for the files that still include it from config/ (to be replaced by core/parse.h). */
#ifndef LUX_PARSE_H
#define LUX_PARSE_H

#include "../core/parse.h"

#endif
