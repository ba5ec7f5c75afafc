/* The targets parser alone: this binary links config/ and core/ without the painter
 * (the Makefile leaves core/paint.o out of its library, so a call from the parser into
 * painting would not link). [paint] sections come back as plain data in the caller's
 * arrays, in file order with their header lines, their strokes contiguous; full arrays
 * and bad [paint] input are refused naming the file's line; the arrays' block is checked. */
#include "harness.h"
#include "venue_fixture.h"
#include "../config/targets.h"
#include "../core/arena.h"
#include "../core/stroke.h"
#include "../core/targets.h"

static unsigned char block[1 << 20];
static unsigned char lmem[1 << 18];
static fx_venue F;
static tgt_set T;
static cfg_targets_result R;

static void setup(void)
{
    fx_build(&F, 6, 6, 1);
    lux_arena a;
    arena_init(&a, block, sizeof block, 0);
    tgt_set_init(&T, &a, F.v.ncaches, 1);
}

TEST(sections_and_strokes_fill_the_callers_arrays_in_file_order)
{
    paint_list l;
    CHECK(paint_list_init(&l, F.v.ncaches, lmem, sizeof lmem) == LUX_OK);
    lux_diag d = {0};
    const char *text = "; painted twice\n"
                       "[paint a]\nview = front\nstroke = 1, 2, 3, 4; 5, 6, 7, 8\n"
                       "[target t]\nsurface = cyc\nilluminance = 10\n"
                       "[paint b]\nview = front\npng = look.png\nexposure = 2\n"
                       "[paint c]\nview = front\nstroke = 9, 10, 11, 12\n";
    CHECK(cfg_targets_parse(text, &F.v, &T, &R, &l, &d) == LUX_OK);
    CHECK_EQ_INT(l.nsec, 3);
    CHECK_EQ_INT(R.npaint, 3);
    CHECK_EQ_INT(R.ntargets, 1);
    CHECK_EQ_INT(l.nstrokes, 3);
    const char *names[3] = {"a", "b", "c"};
    const int lines[3] = {2, 8, 12};
    const uint32_t counts[3] = {2, 0, 1};
    for (int k = 0; k < 3; k++) {
        CHECK(strcmp(l.sec[k].name, names[k]) == 0 && strcmp(l.sec[k].view, "front") == 0);
        CHECK_EQ_INT(l.sec[k].line, lines[k]);
        CHECK_EQ_INT(l.sec[k].nstrokes, counts[k]);
    }
    /* every stroke's four numbers, in the order written, from one array */
    CHECK(l.sec[0].strokes == &l.strokes[0] && l.sec[2].strokes == &l.strokes[2]);
    for (uint32_t i = 0; i < l.nstrokes; i++) {
        float k = (float)(i == 2 ? 8 : 4 * i);
        CHECK(l.strokes[i].x == k + 1 && l.strokes[i].y == k + 2 && l.strokes[i].r == k + 3 &&
              l.strokes[i].L == k + 4);
    }
    CHECK(strcmp(l.sec[1].image, "look.png") == 0 && l.sec[1].has_exposure &&
          l.sec[1].exposure_ev == 2);
    /* the [target] came before the last [paint]: nothing marked to override the painter */
    uint32_t later = 0;
    for (uint32_t c = 0; c < F.v.ncaches; c++)
        later += l.later[c];
    CHECK_EQ_INT(later, 0);
    CHECK(T.npainted > 0);
    /* a second parse starts from an empty list */
    CHECK(cfg_targets_parse("[paint z]\nview = front\nstroke = 1,1,1,1\n", &F.v, &T, &R, &l,
                            &d) == LUX_OK);
    CHECK(l.nsec == 1 && l.nstrokes == 1 && strcmp(l.sec[0].name, "z") == 0);
}

TEST(full_arrays_are_refused_at_the_line_that_overflows)
{
    paint_list l;
    CHECK(paint_list_init(&l, F.v.ncaches, lmem, sizeof lmem) == LUX_OK);
    l.sec_cap = 2;
    lux_diag d = {0};
    CHECK(cfg_targets_parse("[paint a]\nview = front\nstroke = 1,1,1,1\n"
                            "[paint b]\nview = front\nstroke = 1,1,1,1\n"
                            "[paint c]\nview = front\nstroke = 1,1,1,1\n",
                            &F.v, &T, &R, &l, &d) == LUX_ERANGE);
    CHECK_EQ_INT(d.line, 7);
    CHECK(strstr(d.msg, "more than 2 [paint] sections") != NULL);
    l.sec_cap = PAINT_SECTIONS_MAX;
    l.stroke_cap = 3;
    CHECK(cfg_targets_parse("[paint a]\nview = front\nstroke = 1,1,1,1; 2,2,2,2\n"
                            "[paint b]\nview = front\nstroke = 1,1,1,1\nstroke = 3,3,3,3\n",
                            &F.v, &T, &R, &l, &d) == LUX_ERANGE);
    CHECK_EQ_INT(d.line, 7);
    CHECK(strstr(d.msg, "more than 3 strokes") != NULL);
    /* the block for the arrays: what paint_list_bytes says is enough; room for the
       sections alone is not */
    size_t need = paint_list_bytes(F.v.ncaches);
    CHECK(need <= sizeof lmem);
    CHECK(paint_list_init(&l, F.v.ncaches, lmem, need) == LUX_OK);
    CHECK(l.sec_cap == PAINT_SECTIONS_MAX && l.stroke_cap == PAINT_STROKES_MAX);
    CHECK(paint_list_init(&l, F.v.ncaches, lmem, PAINT_SECTIONS_MAX * sizeof(paint_section)) ==
          LUX_ENOMEM);
}

/* Read from a file, as solve and serve do: the message names the line of the bad value. */
TEST(bad_paint_input_names_the_files_line)
{
    paint_list l;
    CHECK(paint_list_init(&l, F.v.ncaches, lmem, sizeof lmem) == LUX_OK);
    static char buf[4096];
    static const struct {
        const char *text;
        int line;
        lux_status s;
        const char *msg;
    } bad[] = {
        {"[target t]\nsurface = cyc\nilluminance = 1\n[paint p]\nview = front\n"
         "stroke = 1, 2, 0, 4\n", 6, LUX_EINVAL, "R > 0"},
        {"[paint p]\nview = front\nstroke = 1, 2, 3\n", 3, LUX_EINVAL, "X, Y, R, L"},
        {"[paint p]\nview = front\nstroke = 1, 2, 3, -1\n", 3, LUX_EINVAL, "L >= 0"},
        {"\n[paint p]\nstroke = 1, 2, 3, 4\n", 2, LUX_EFORMAT, "no view"},
        {"[paint p]\nview = front\n", 1, LUX_EFORMAT, "either stroke"},
        {"[paint p]\nview = front\npng = a.png\nstroke = 1,2,3,4\n", 1, LUX_EFORMAT, "not both"},
        {"[paint p]\nview = front\nexposure = x\npng = a.png\n", 3, LUX_EINVAL, "EV"},
        {"[paint p]\nview = front\nbrush = 3\n", 3, LUX_EFORMAT, "unknown key 'brush'"},
    };
    const char *path = fx_tmp("plain.ini");
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        CHECK(fx_write_text(path, bad[i].text) == 0);
        lux_diag d = {0};
        lux_status s = cfg_targets_read_paint(path, &F.v, &T, &R, buf, sizeof buf, &l, &d);
        CHECK_EQ_INT(s, bad[i].s);
        CHECK_EQ_INT(d.line, bad[i].line);
        CHECK(strstr(d.msg, bad[i].msg) != NULL);
        if (strstr(d.msg, bad[i].msg) == NULL)
            fprintf(stderr, "case %zu: line %d: %s\n", i, d.line, d.msg);
        CHECK_EQ_INT(l.nsec, 0);
    }
    /* a reader with no list refuses [paint] at its header */
    CHECK(fx_write_text(path, "[target t]\nsurface = cyc\nilluminance = 1\n[paint p]\n"
                              "view = front\nstroke = 1,2,3,4\n") == 0);
    lux_diag d = {0};
    CHECK(cfg_targets_read(path, &F.v, &T, &R, buf, sizeof buf, &d) == LUX_EINVAL);
    CHECK_EQ_INT(d.line, 4);
    remove(path);
}

/* The scan before start-up (no venue): the same parser counts [paint] sections, the
 * widest stroke and the images; other sections are left to the parse with the venue (an
 * unknown surface passes), bad [paint] input is refused at its line, and a count stops
 * there. */
TEST(the_scan_sizes_painting_without_a_venue)
{
    const char *path = fx_tmp("scan.ini");
    CHECK(fx_write_text(path, "[target t]\nsurface = nowhere_in_any_venue\nilluminance = 1\n"
                              "[caches]\n999999 = 5\n"
                              "[paint a]\nview = v\nstroke = 1,1,12.5,1; 2,2,40,3\n"
                              "[paint b]\nview = v\npng = b.png\n"
                              "[paint c]\nview = v\nstroke = 5,5,7,1\n") == 0);
    paint_list l;
    CHECK(paint_list_init(&l, F.v.ncaches, lmem, sizeof lmem) == LUX_OK);
    lux_diag d = {0};
    CHECK(cfg_targets_scan(path, &l, &d) == LUX_OK);
    CHECK(l.sec == NULL && l.nsec == 3 && l.nimages == 1 && l.max_radius == 40);
    CHECK(fx_write_text(path, "[paint a]\nview = v\nstroke = 1,1,9,1\n\n[paint b]\n"
                              "view = v\nstroke = 1,1,-2,1\n") == 0);
    paint_list c = {0};
    CHECK(cfg_targets_scan(path, &c, &d) == LUX_EINVAL);
    CHECK_EQ_INT(d.line, 7);
    CHECK(c.nsec == 2 && c.max_radius == 9);
    paint_list none = {0};
    CHECK(cfg_targets_scan(fx_tmp("no_such.ini"), &none, &d) == LUX_ENOENT && none.nsec == 0);
    remove(path);
}

int main(void)
{
    setup();
    RUN(sections_and_strokes_fill_the_callers_arrays_in_file_order);
    RUN(full_arrays_are_refused_at_the_line_that_overflows);
    RUN(bad_paint_input_names_the_files_line);
    RUN(the_scan_sizes_painting_without_a_venue);
    fx_free(&F);
    return TEST_DONE();
}
