/* The small JSON serve needs: a strict reader for one flat request object (keys to
 * numbers, strings, booleans, null, or arrays of up to JS_ARRAY_MAX numbers) and a writer
 * into a caller buffer that records overflow instead of truncating silently. No
 * allocation: every object and buffer is the caller's. */
#ifndef LUX_LP_JSON_H
#define LUX_LP_JSON_H

#include <stddef.h>

#define JS_FIELDS_MAX 16  /* keys in one request object */
#define JS_KEY_MAX 32     /* bytes of a key, terminator included */
#define JS_STR_MAX 128    /* bytes of a string value, terminator included */
#define JS_ARRAY_MAX 4    /* numbers in an array value */

typedef enum js_type { JS_NULL, JS_BOOL, JS_NUM, JS_STR, JS_ARR } js_type;

typedef struct js_field {
    char key[JS_KEY_MAX];
    js_type type;
    int b;                     /* JS_BOOL */
    double num;                /* JS_NUM (finite) */
    char str[JS_STR_MAX];      /* JS_STR, UTF-8 as sent (escapes decoded, \u below 0x80) */
    double arr[JS_ARRAY_MAX];  /* JS_ARR */
    int narr;
} js_field;

typedef struct js_obj {
    int n;
    js_field f[JS_FIELDS_MAX];
} js_obj;

/* Parse text[0..len) as one object. Returns 0, or -1 with a message in err (size cap)
 * naming the byte offset and the problem (bad syntax, a duplicate or too long key, too
 * many fields, a nested object, a number that is not finite). */
int js_parse(const char *text, size_t len, js_obj *o, char *err, size_t cap);

/* The field named key, or NULL. */
const js_field *js_get(const js_obj *o, const char *key);

typedef struct js_out {
    char *p;       /* (size cap) caller's buffer; always NUL-terminated */
    size_t cap, len;
    int over;      /* 1 once something did not fit */
} js_out;

void jo_init(js_out *o, char *buf, size_t cap);
/* Append printf-formatted raw text. */
void jo_raw(js_out *o, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Append s as a JSON string (quoted, escaped). */
void jo_str(js_out *o, const char *s);
/* Append a number (%.9g), null when not finite. */
void jo_num(js_out *o, double x);

#endif
