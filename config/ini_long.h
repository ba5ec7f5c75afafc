/* Logical lines of any length for inih: a reader between the file (or text) and
 * ini_parse_stream that joins a key's indented continuation lines onto it (as inih's
 * multiline values are written) and hands a value too long for inih's 200-byte line
 * buffer over beside it: inih gets "KEY = \x01" and the handler asks ini_long_value for
 * the real value. A joined continuation is separated by '\n' unless the line before ends
 * in ';' or ',' (list parsers take '\n' as a separator). Blank and comment lines between
 * continuations, and every continuation line, are handed to inih as empty lines, so its
 * line count (and the caller's, one per returned line) stays the file's. The one value
 * buffer is reused: inih calls the handler on a line before it reads the next. */
#ifndef LUX_INI_LONG_H
#define LUX_INI_LONG_H

#include <stddef.h>

#include "../core/limits.h"

#define INI_LONG_MAX LUX_VALUE_MAX           /* one logical value, continuations joined */
#define INI_LONG_MAX_TEXT LUX_VALUE_MAX_TEXT
#define INI_LONG_TOO_LONG "value longer than " INI_LONG_MAX_TEXT " bytes" /* the message */

typedef struct ini_long {
    int (*get)(void *src); /* next byte of the source, or -1 at its end */
    void *src;
    int back;              /* a byte read ahead and put back, -1 when none */
    int owed;              /* empty lines still to hand to inih */
    int line;              /* physical lines read so far */
    int too_long;          /* line of the first value longer than INI_LONG_MAX, 0: none */
    size_t len, value_at;  /* the current logical line in buf; its value starts at value_at */
    char buf[INI_LONG_MAX + 2];
} ini_long;

/* Start reading from get/src. */
void ini_long_init(ini_long *r, int (*get)(void *src), void *src);

/* Sources for ini_long_init: a FILE * (src), or a text whose position is a const char *
 * that src points to (advanced as bytes are read; the text ends at its NUL). */
int ini_long_from_file(void *src);
int ini_long_from_text(void *src);

/* The ini_reader (fgets-like) over r: the next line for inih, NULL at the end. */
char *ini_long_gets(ini_long *r, char *str, int num);

/* The value inih passed to a handler: itself, or the long value handed over beside it. */
const char *ini_long_value(const ini_long *r, const char *val);

#endif
