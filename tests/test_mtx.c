/* core/mtx: hand-written Matrix Market texts against the values they spell out, write/read
 * round trips bit for bit, and every malformed case naming its line. */
#include "harness.h"

#include <float.h>

#include "../core/mtx.h"

static double buf[64];

/* Parse text; returns the status, fills *info and *d. */
static lux_status parse(const char *text, mtx_info *info, unsigned flags, lux_diag *d)
{
    FILE *f = fmemopen((void *)text, strlen(text), "r");
    if (f == NULL)
        return LUX_EIO;
    memset(d, 0, sizeof *d);
    lux_status st = mtx_read_header(f, info, d);
    if (st == LUX_OK) {
        if ((long)info->rows * info->cols > 64)
            st = LUX_ERANGE;
        else
            st = mtx_read_dense(f, info, buf, info->rows, flags, d);
    }
    fclose(f);
    return st;
}

TEST(coordinate)
{
    mtx_info in;
    lux_diag d;
    const char *t = "%%MatrixMarket matrix coordinate real general\n"
                    "% a comment\n"
                    "%\n"
                    "3 2 3\n"
                    "1 1 1.5\n"
                    "3 2 -2e-3\n"
                    "2 1 7\n";
    CHECK_EQ_INT(parse(t, &in, 0, &d), LUX_OK);
    CHECK_EQ_INT(in.rows, 3);
    CHECK_EQ_INT(in.cols, 2);
    CHECK_EQ_INT(in.nnz, 3);
    CHECK(buf[0] == 1.5 && buf[1] == 7.0 && buf[2] == 0.0);
    CHECK(buf[3] == 0.0 && buf[4] == 0.0 && buf[5] == -2e-3);
}

TEST(array_and_integer)
{
    mtx_info in;
    lux_diag d;
    const char *t = "%%MatrixMarket matrix array integer general\n"
                    "2 3\n1\n2\n3\n4\n5\n6\n";
    CHECK_EQ_INT(parse(t, &in, 0, &d), LUX_OK);
    for (int i = 0; i < 6; i++)
        CHECK(buf[i] == (double)(i + 1)); /* column-major */
    const char *u = "%%MATRIXMARKET Matrix Array Real General\n3 1\n1\ninf\n+Infinity\n";
    CHECK_EQ_INT(parse(u, &in, MTX_ALLOW_INF | MTX_NONNEG, &d), LUX_OK);
    CHECK(buf[0] == 1.0 && isinf(buf[1]) && buf[1] > 0 && isinf(buf[2]));
}

TEST(round_trip)
{
    double a[12] = {0.0, -0.0, 1.0 / 3.0, DBL_MAX, DBL_MIN, 4.9e-324, -1e-300, 1e20,
                    3.141592653589793, -2.5, 123456789.123456789, 1e-20};
    char text[4096];
    FILE *f = fmemopen(text, sizeof text, "w");
    CHECK(f != NULL);
    if (f == NULL)
        return;
    CHECK_EQ_INT(mtx_write_dense(f, a, 4, 3, 4), LUX_OK);
    fclose(f);
    mtx_info in;
    lux_diag d;
    CHECK_EQ_INT(parse(text, &in, 0, &d), LUX_OK);
    CHECK_EQ_INT(in.rows, 4);
    CHECK_EQ_INT(in.cols, 3);
    for (int i = 0; i < 12; i++)
        CHECK(memcmp(&buf[i], &a[i], sizeof(double)) == 0);
}

struct bad_case {
    const char *text;
    unsigned flags;
    lux_status st;
    int line;
    const char *words; /* expected in the message */
};

TEST(malformed)
{
    const char *H = "%%MatrixMarket matrix coordinate real general\n";
    static char t[32][256];
    const struct bad_case cases[] = {
        {"", 0, LUX_EFORMAT, 1, "empty"},
        {"hello\n", 0, LUX_EFORMAT, 1, "banner"},
        {"%%MatrixMarket matrix coordinate complex general\n1 1 1\n1 1 1 0\n", 0, LUX_EFORMAT, 1, "complex"},
        {"%%MatrixMarket matrix coordinate real symmetric\n1 1 1\n1 1 1\n", 0, LUX_EFORMAT, 1, "symmetric"},
        {"%%MatrixMarket matrix coordinate pattern general\n1 1 1\n1 1\n", 0, LUX_EFORMAT, 1, "pattern"},
        {"%%MatrixMarket matrix sparse real general\n", 0, LUX_EFORMAT, 1, "sparse"},
        {"%%MatrixMarket vector coordinate real general\n", 0, LUX_EFORMAT, 1, "banner"},
        {NULL, 0, LUX_EFORMAT, 3, "size line"},       /* 1: "% c\n2 x 1\n" */
        {NULL, 0, LUX_ERANGE, 2, "out of range"},     /* 2: "0 2 0" */
        {NULL, 0, LUX_ERANGE, 2, "entries"},          /* 3: too many entries declared */
        {NULL, 0, LUX_ERANGE, 4, "outside"},          /* 4: index out of range */
        {NULL, 0, LUX_EINVAL, 3, "NaN"},              /* 5: nan */
        {NULL, 0, LUX_EINVAL, 4, "infinite"},         /* 6: inf without the flag */
        {NULL, MTX_ALLOW_INF, LUX_EINVAL, 3, "infinite"}, /* 7: -inf even with the flag */
        {NULL, MTX_NONNEG, LUX_EINVAL, 4, "negative"},    /* 8 */
        {NULL, 0, LUX_EINVAL, 4, "twice"},            /* 9: duplicate */
        {NULL, 0, LUX_EFORMAT, 3, "ends after 1"},    /* 10: too few entries */
        {NULL, 0, LUX_EFORMAT, 6, "more entries"},    /* 11 */
        {NULL, 0, LUX_EFORMAT, 3, "unexpected text"}, /* 12 */
        {NULL, 0, LUX_EFORMAT, 3, "number"},          /* 13 */
        {NULL, 0, LUX_EFORMAT, 3, "ROW COL VALUE"},   /* 14 */
        {NULL, 0, LUX_EFORMAT, 2, "size line"},       /* 15: header only */
        {"%%MatrixMarket matrix array real general\n2 2\n1\n2\n3\n", 0, LUX_EFORMAT, 5, "ends after 3"},
        {"%%MatrixMarket matrix array real general\n1 2\n1 2 3\n", 0, LUX_EFORMAT, 3, "more values"},
        {"%%MatrixMarket matrix array real general\n2 1\n1\n1e999\n", 0, LUX_EINVAL, 4, "infinite"},
        {"%%MatrixMarket matrix array real general\n2 1 5\n", 0, LUX_EFORMAT, 2, "unexpected"},
    };
    const char *body[] = {
        NULL,
        "%% c\n2 x 1\n",
        "0 2 0\n",
        "2 2 5\n",
        "2 2 2\n1 1 1\n3 1 1\n",
        "2 2 1\n1 1 nan\n",
        "2 2 2\n1 1 1\n2 2 inf\n",
        "2 2 1\n1 1 -inf\n",
        "2 2 2\n1 1 1\n2 2 -0.5\n",
        "2 2 2\n1 2 1\n1 2 1\n",
        "2 2 2\n1 1 1\n",
        "2 2 2\n1 1 1\n2 2 1\n\n1 2 3\n",
        "2 2 1\n1 1 1 junk\n",
        "2 2 1\n1 1 one\n",
        "2 2 1\n1 1.5 1\n",
        "",
    };
    int nc = (int)(sizeof cases / sizeof cases[0]);
    for (int c = 0; c < nc; c++) {
        const char *text = cases[c].text;
        if (text == NULL) {
            snprintf(t[c], sizeof t[c], "%s%s", H, body[c - 6]);
            text = t[c];
        }
        mtx_info in;
        lux_diag d;
        lux_status st = parse(text, &in, cases[c].flags, &d);
        CHECK_EQ_INT(st, cases[c].st);
        CHECK_EQ_INT(d.line, cases[c].line);
        if (strstr(d.msg, cases[c].words) == NULL) {
            th_failed_checks++;
            fprintf(stderr, "case %d: message '%s' lacks '%s'\n", c, d.msg, cases[c].words);
        }
    }
}

TEST(long_line)
{
    static char t[4096];
    int n = snprintf(t, sizeof t, "%%%%MatrixMarket matrix array real general\n1 1\n");
    memset(t + n, ' ', 2000);
    strcpy(t + n + 2000, "1\n");
    mtx_info in;
    lux_diag d;
    CHECK_EQ_INT(parse(t, &in, 0, &d), LUX_EFORMAT);
    CHECK_EQ_INT(d.line, 3);
    CHECK(strstr(d.msg, "longer") != NULL);
}

int main(void)
{
    RUN(coordinate);
    RUN(array_and_integer);
    RUN(round_trip);
    RUN(malformed);
    RUN(long_line);
    return TEST_DONE();
}
