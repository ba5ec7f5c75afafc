/* Minimal strict JSON for serve's requests and answers; see lp_json.h. */
#include "lp_json.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct js_in {
    const char *s;
    size_t len, i;
    char *err;
    size_t cap;
} js_in;

static int fail(js_in *in, const char *what)
{
    snprintf(in->err, in->cap, "bad JSON at byte %zu: %s", in->i, what);
    return -1;
}

static void ws(js_in *in)
{
    while (in->i < in->len && (in->s[in->i] == ' ' || in->s[in->i] == '\t' ||
                               in->s[in->i] == '\n' || in->s[in->i] == '\r'))
        in->i++;
}

static int peek(js_in *in) { return in->i < in->len ? (unsigned char)in->s[in->i] : -1; }

static int hexval(int c)
{
    return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10
                                          : c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
}

static int string(js_in *in, char *out, size_t cap)
{
    if (peek(in) != '"')
        return fail(in, "expected a string");
    in->i++;
    size_t n = 0;
    for (;;) {
        int c = peek(in);
        if (c < 0)
            return fail(in, "unterminated string");
        in->i++;
        if (c == '"')
            break;
        if (c < 0x20)
            return fail(in, "control character in a string");
        if (c == '\\') {
            int e = peek(in);
            in->i++;
            const char *from = "\"\\/bfnrt", *to = "\"\\/\b\f\n\r\t";
            const char *k = e > 0 ? strchr(from, e) : NULL;
            if (e == 'u') {
                int v = 0;
                for (int q = 0; q < 4; q++, in->i++) {
                    int h = hexval(peek(in));
                    if (h < 0)
                        return fail(in, "bad \\u escape");
                    v = v * 16 + h;
                }
                if (v == 0 || v >= 0x80)
                    return fail(in, "only \\u0001-\\u007f escapes are accepted");
                c = v;
            } else if (k != NULL && e != 0) {
                c = (unsigned char)to[k - from];
            } else {
                return fail(in, "bad escape");
            }
        }
        if (n + 1 >= cap)
            return fail(in, "string too long");
        out[n++] = (char)c;
    }
    out[n] = '\0';
    return 0;
}

static int number(js_in *in, double *x)
{
    const char *p = in->s + in->i;
    size_t k = 0, room = in->len - in->i;
    char buf[64];
    while (k < room && k < sizeof buf - 1 && p[k] != '\0' && strchr("+-0123456789.eE", p[k]) != NULL)
        buf[k] = p[k], k++;
    buf[k] = '\0';
    if (k == 0 || (buf[0] != '-' && (buf[0] < '0' || buf[0] > '9')))
        return fail(in, "expected a value");
    char *end;
    double v = strtod(buf, &end);
    if ((size_t)(end - buf) != k || !isfinite(v))
        return fail(in, "bad number");
    in->i += k;
    *x = v;
    return 0;
}

static int word(js_in *in, const char *w)
{
    size_t n = strlen(w);
    if (in->len - in->i < n || memcmp(in->s + in->i, w, n) != 0)
        return fail(in, "expected a value");
    in->i += n;
    return 0;
}

static int value(js_in *in, js_field *f)
{
    int c = peek(in);
    if (c == '"') {
        f->type = JS_STR;
        return string(in, f->str, sizeof f->str);
    }
    if (c == 't' || c == 'f') {
        f->type = JS_BOOL;
        f->b = c == 't';
        return word(in, c == 't' ? "true" : "false");
    }
    if (c == 'n') {
        f->type = JS_NULL;
        return word(in, "null");
    }
    if (c == '[') {
        f->type = JS_ARR;
        in->i++;
        ws(in);
        if (peek(in) == ']') {
            in->i++;
            return 0;
        }
        for (;;) {
            if (f->narr >= JS_ARRAY_MAX)
                return fail(in, "array too long");
            ws(in);
            if (number(in, &f->arr[f->narr++]) != 0)
                return -1;
            ws(in);
            c = peek(in);
            in->i++;
            if (c == ']')
                return 0;
            if (c != ',')
                return fail(in, "expected , or ]");
        }
    }
    if (c == '{')
        return fail(in, "nested objects are not accepted");
    f->type = JS_NUM;
    return number(in, &f->num);
}

int js_parse(const char *text, size_t len, js_obj *o, char *err, size_t cap)
{
    js_in in = {text, len, 0, err, cap};
    memset(o, 0, sizeof *o);
    ws(&in);
    if (peek(&in) != '{')
        return fail(&in, "expected an object");
    in.i++;
    ws(&in);
    if (peek(&in) == '}') {
        in.i++;
    } else {
        for (;;) {
            if (o->n >= JS_FIELDS_MAX)
                return fail(&in, "too many fields");
            js_field *f = &o->f[o->n];
            ws(&in);
            if (string(&in, f->key, sizeof f->key) != 0)
                return -1;
            if (js_get(o, f->key) != NULL)
                return fail(&in, "duplicate key");
            ws(&in);
            if (peek(&in) != ':')
                return fail(&in, "expected :");
            in.i++;
            ws(&in);
            if (value(&in, f) != 0)
                return -1;
            o->n++;
            ws(&in);
            int c = peek(&in);
            in.i++;
            if (c == '}')
                break;
            if (c != ',')
                return fail(&in, "expected , or }");
        }
    }
    ws(&in);
    if (in.i != len)
        return fail(&in, "text after the object");
    return 0;
}

const js_field *js_get(const js_obj *o, const char *key)
{
    for (int k = 0; k < o->n; k++)
        if (strcmp(o->f[k].key, key) == 0)
            return &o->f[k];
    return NULL;
}

void jo_init(js_out *o, char *buf, size_t cap)
{
    o->p = buf;
    o->cap = cap;
    o->len = 0;
    o->over = 0;
    if (cap > 0)
        buf[0] = '\0';
}

void jo_raw(js_out *o, const char *fmt, ...)
{
    if (o->over)
        return;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(o->p + o->len, o->cap - o->len, fmt, ap);
    va_end(ap);
    if (n < 0 || (size_t)n >= o->cap - o->len) {
        o->over = 1;
        o->p[o->len] = '\0';
        return;
    }
    o->len += (size_t)n;
}

void jo_str(js_out *o, const char *s)
{
    jo_raw(o, "\"");
    for (; *s != '\0' && !o->over; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            jo_raw(o, "\\%c", c);
        else if (c < 0x20)
            jo_raw(o, "\\u%04x", c);
        else
            jo_raw(o, "%c", c);
    }
    jo_raw(o, "\"");
}

void jo_num(js_out *o, double x)
{
    if (isfinite(x))
        jo_raw(o, "%.9g", x);
    else
        jo_raw(o, "null");
}
