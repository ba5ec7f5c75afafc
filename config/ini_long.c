/* Logical INI lines of any length; see ini_long.h. */
#include "ini_long.h"

#include <stdio.h>
#include <string.h>

#define HANDED_OVER "\x01"

void ini_long_init(ini_long *r, int (*get)(void *src), void *src)
{
    memset(r, 0, offsetof(ini_long, buf));
    r->get = get;
    r->src = src;
    r->back = -1;
    r->buf[0] = '\0';
}

int ini_long_from_file(void *src) { return fgetc((FILE *)src); }

int ini_long_from_text(void *src)
{
    const char **t = src;
    return **t != '\0' ? (unsigned char)*(*t)++ : -1;
}

static int next(ini_long *r)
{
    int c = r->back;
    r->back = -1;
    return c >= 0 ? c : r->get(r->src);
}

static void put(ini_long *r, int c)
{
    if (r->len < INI_LONG_MAX)
        r->buf[r->len++] = (char)c;
    else if (!r->too_long)
        r->too_long = r->line;
}

/* The rest of a physical line (its '\n' dropped) appended to buf; c is its first byte. */
static void rest_of_line(ini_long *r, int c)
{
    for (; c >= 0 && c != '\n'; c = next(r))
        put(r, c);
}

/* Cut an inline comment (';' after a blank, as inih does) from buf[from..], and
 * trailing blanks. */
static void trim_piece(ini_long *r, size_t from)
{
    for (size_t i = from + 1; i < r->len; i++)
        if (r->buf[i] == ';' && (r->buf[i - 1] == ' ' || r->buf[i - 1] == '\t')) {
            r->len = i;
            break;
        }
    while (r->len > from && (r->buf[r->len - 1] == ' ' || r->buf[r->len - 1] == '\t' ||
                             r->buf[r->len - 1] == '\r'))
        r->len--;
}

/* buf holds a key line ("KEY = VALUE", not a header or comment). */
static int is_key_line(const ini_long *r)
{
    size_t i = 0;
    while (i < r->len && (r->buf[i] == ' ' || r->buf[i] == '\t'))
        i++;
    return i < r->len && r->buf[i] != '[' && r->buf[i] != ';' && r->buf[i] != '#' &&
           memchr(r->buf, '=', r->len) != NULL;
}

/* After a key line: join the indented lines that continue it. Returns how many. */
static int join_continuations(ini_long *r)
{
    int joined = 0;
    for (;;) {
        int c = next(r), indented = 0;
        while (c == ' ' || c == '\t') {
            indented = 1;
            c = next(r);
        }
        if (c < 0)
            return joined;
        if (c == '\n' || c == '\r' || c == ';' || c == '#') { /* blank or comment line */
            while (c >= 0 && c != '\n')
                c = next(r);
            r->line++;
            r->owed++;
            continue;
        }
        if (!indented) { /* the next line starts at the margin: not ours */
            r->back = c;
            return joined;
        }
        r->line++;
        r->owed++;
        joined++;
        char last = r->len > r->value_at ? r->buf[r->len - 1] : ';';
        if (last != ';' && last != ',')
            put(r, '\n');
        size_t from = r->len;
        rest_of_line(r, c);
        trim_piece(r, from);
    }
}

char *ini_long_gets(ini_long *r, char *str, int num)
{
    if (num < 4)
        return NULL;
    if (r->owed > 0) {
        r->owed--;
        str[0] = '\n';
        str[1] = '\0';
        return str;
    }
    int c = next(r);
    if (c < 0)
        return NULL;
    r->len = r->value_at = 0;
    r->line++;
    rest_of_line(r, c);
    int key = is_key_line(r), joined = 0;
    if (key) {
        const char *eq = memchr(r->buf, '=', r->len);
        r->value_at = (size_t)(eq - r->buf) + 1;
        trim_piece(r, r->value_at);
        while (r->value_at < r->len && (r->buf[r->value_at] == ' ' || r->buf[r->value_at] == '\t'))
            r->value_at++;
        joined = join_continuations(r);
    }
    r->buf[r->len] = '\0';
    if (!joined && r->len + 2 <= (size_t)num) { /* inih can take it as it is */
        memcpy(str, r->buf, r->len);
        str[r->len] = '\n';
        str[r->len + 1] = '\0';
        return str;
    }
    size_t klen = key ? r->value_at : 0;
    while (klen > 0 && r->buf[klen - 1] != '=')
        klen--;
    if (!key || klen + 3 > (size_t)num) { /* a long comment is dropped, a long header or
                                              key refused */
        size_t i = 0;
        while (i < r->len && (r->buf[i] == ' ' || r->buf[i] == '\t'))
            i++;
        if (!r->too_long && r->buf[i] != ';' && r->buf[i] != '#')
            r->too_long = r->line;
        str[0] = '\n';
        str[1] = '\0';
        return str;
    }
    memcpy(str, r->buf, klen);
    memcpy(str + klen, " " HANDED_OVER "\n", 4);
    return str;
}

const char *ini_long_value(const ini_long *r, const char *val)
{
    return strcmp(val, HANDED_OVER) == 0 ? r->buf + r->value_at : val;
}
