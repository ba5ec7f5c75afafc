/* The limits of luxpaint in one place: sizes of names, lists and tables that the
 * parsers, the .lpv format and the runtime share. Where one limit depends on another the
 * dependency is checked at compile time. */
#ifndef LUX_LIMITS_H
#define LUX_LIMITS_H

/* INI values */
#define LUX_LIST_MAX 4096          /* a list of names (surface = a, b, ...), bytes */
#define LUX_VALUE_MAX (64 * 1024)  /* one INI value, continuation lines joined, bytes */
#define LUX_VALUE_MAX_TEXT "65536" /* the same, for messages */
#define LUX_CAND_POINTS_MAX 1024   /* explicit points = of one [candidates] set */
#define LUX_CAND_POINTS_MAX_TEXT "1024"

_Static_assert(LUX_LIST_MAX <= LUX_VALUE_MAX, "a list is one INI value");
_Static_assert(LUX_CAND_POINTS_MAX * 3 * 2 <= LUX_VALUE_MAX,
               "the most points fit in one value at their shortest (\"0,0,0;\")");

#endif
