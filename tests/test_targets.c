/* core/targets + config/targets: TARGETS.ini applied to a venue built in memory, checked
 * against values worked out by hand (E = pi L / rho, colour split by luminance, the
 * thesis' history recurrence), errors checked for their line, the state file for
 * corruption. */
#include "harness.h"
#include "venue_fixture.h"
#include "../config/ini_long.h"
#include "../config/targets.h"
#include "../core/arena.h"
#include "../core/targets.h"

static unsigned char block[1 << 20];

typedef struct ctx {
    fx_venue f;
    lux_arena a;
    tgt_set t;
    tgt_history h;
    cfg_targets_result res;
    lux_diag d;
} ctx;

static ctx C;

static void setup(uint32_t nchannels)
{
    fx_free(&C.f);
    fx_build(&C.f, 6, 6, nchannels);
    arena_init(&C.a, block, sizeof block, 0);
    tgt_set_init(&C.t, &C.a, C.f.v.ncaches, nchannels);
    tgt_history_init(&C.h, &C.a, C.f.v.ncaches, nchannels);
}

static lux_status parse(const char *text)
{
    memset(&C.d, 0, sizeof C.d);
    return cfg_targets_parse(text, &C.f.v, &C.t, &C.res, NULL, &C.d);
}

static uint32_t surface_of(uint32_t c) { return C.f.caches[c].surface; }

TEST(illuminance_target_and_default_importance)
{
    setup(1);
    CHECK(parse("; the stage\n[target stage]\nsurface = stage_floor\nilluminance = 300\n"
                "importance = 2\n") == LUX_OK);
    uint32_t n = 0;
    for (uint32_t c = 0; c < C.f.v.ncaches; c++) {
        if (surface_of(c) == 0) {
            n++;
            CHECK(C.t.painted[c] == 1);
            CHECK_NEAR(C.t.lux[c], 300, 0);
            CHECK_NEAR(C.t.importance[c], 2, 0);
        } else {
            CHECK(C.t.painted[c] == 0);
            CHECK_NEAR(C.t.lux[c], 0, 0);
            CHECK_NEAR(C.t.importance[c], 0.05, 0);
        }
    }
    CHECK_EQ_INT(n, 18);
    CHECK_EQ_INT(C.t.npainted, 18);
    CHECK_EQ_INT(C.res.ntargets, 1);
}

TEST(luminance_converts_with_reflectance)
{
    setup(1);
    CHECK(parse("[target cyc]\nsurface = cyc\nluminance = 40\n") == LUX_OK);
    for (uint32_t c = 0; c < C.f.v.ncaches; c++)
        if (surface_of(c) == 2)
            CHECK_REL(C.t.lux[c], 3.14159265358979 * 40 / 0.8, 1e-6); /* L = rho E / pi */
    /* luminance 0 on a black surface asks for nothing impossible */
    CHECK(parse("[target m]\nsurface = masking\nluminance = 0\n") == LUX_OK);
}

TEST(groups_lists_and_order)
{
    setup(1);
    CHECK(parse("[target all]\nsurface = floor\nilluminance = 100\n") == LUX_OK);
    CHECK_EQ_INT(C.t.npainted, 36);
    CHECK(parse("[target two]\nsurface = cyc, masking\nilluminance = 10\n") == LUX_OK);
    CHECK_EQ_INT(C.t.npainted, 15);
    CHECK(parse("[target two]\nsurface = cyc\nsurface = house_floor\nilluminance = 10\n") ==
          LUX_OK);
    CHECK_EQ_INT(C.t.npainted, 30);
    /* later sections override earlier ones; [caches] lines too */
    CHECK(parse("[target all]\nsurface = floor\nilluminance = 100\n"
                "[target stage]\nsurface = stage_floor\nilluminance = 200\n"
                "[caches]\n0 = 55, 0.5\n50 = 7\n") == LUX_OK);
    CHECK_NEAR(C.t.lux[0], 55, 0);
    CHECK_NEAR(C.t.importance[0], 0.5, 0);
    CHECK_NEAR(C.t.lux[1], 200, 0);          /* cache 1: x = 0.33, stage */
    CHECK_NEAR(C.t.lux[35], 100, 0);         /* cache 35: x = 3.67, house */
    CHECK_NEAR(C.t.lux[50], 7, 0);           /* a masking cache */
    CHECK_NEAR(C.t.importance[50], 1, 0);
    CHECK_EQ_INT(C.t.npainted, 37);
    CHECK_EQ_INT(C.res.ncache_lines, 2);
}

TEST(colour_targets_per_channel)
{
    setup(3);
    CHECK(parse("[target cyc]\nsurface = cyc\nilluminance = 100\ncolor = 1, 0.5, 0\n") ==
          LUX_OK);
    double y = 0.2126 + 0.7152 * 0.5; /* luminance of the colour */
    uint32_t nc = C.f.v.ncaches, c = 36; /* first wall cache */
    CHECK(surface_of(c) == 2);
    CHECK_NEAR(C.t.lux[c], 100 / y, 1e-9);
    CHECK_NEAR(C.t.lux[nc + c], 50 / y, 1e-9);
    CHECK_NEAR(C.t.lux[2 * nc + c], 0, 0);
    /* the photometric value is kept: the rows' luminance is the target */
    double rgb[3] = {C.t.lux[c], C.t.lux[nc + c], C.t.lux[2 * nc + c]};
    CHECK_NEAR(tgt_luminance(rgb), 100, 1e-9);
    /* luminance with colour: per channel pi L c_k / rho_k */
    CHECK(parse("[target cyc]\nsurface = cyc\nluminance = 10\ncolor = 0.5\n") == LUX_OK);
    for (uint32_t k = 0; k < 3; k++)
        CHECK_REL(C.t.lux[k * nc + c], 3.14159265358979 * 10 / 0.8, 1e-6);
    /* no target without colour is white: equal channels */
    CHECK(parse("[target s]\nsurface = stage_floor\nilluminance = 80\n") == LUX_OK);
    CHECK_NEAR(C.t.lux[0], 80, 0);
    CHECK_NEAR(C.t.lux[nc], 80, 0);
    CHECK_NEAR(C.t.lux[2 * nc], 80, 0);
}

TEST(solve_and_meta_sections)
{
    setup(1);
    CHECK(parse("[meta]\nvenue = fixture\n[solve]\nmu = 0.25\nmax_fixtures = 12\n"
                "[target s]\nsurface = stage_floor\nilluminance = 80\n") == LUX_OK);
    CHECK(C.res.solve.has_mu && C.res.solve.mu == 0.25);
    CHECK(C.res.solve.has_max_fixtures && C.res.solve.max_fixtures == 12);
}

typedef struct bad_case {
    const char *text;
    int line;
    const char *says;
} bad_case;

TEST(errors_name_their_line)
{
    setup(1);
    /* a value over ini_long's cap (64 KiB): refused at its key's line */
    static char overcap[INI_LONG_MAX + 200];
    size_t at = (size_t)snprintf(overcap, sizeof overcap, "[target a]\nsurface = cyc");
    while (at < INI_LONG_MAX + 100) /* appended at the end, not strcat's rescans (qemu) */
        at += (size_t)snprintf(overcap + at, sizeof overcap - at, ", cyc");
    snprintf(overcap + at, sizeof overcap - at, "\nilluminance = 5\n");
    const bad_case cases[] = {
        {"[target a]\nsurface = nosuch\nilluminance = 1\n", 2, "unknown surface 'nosuch'"},
        {"[target a]\nsurface = cyc, nope\nilluminance = 1\n", 2, "unknown surface 'nope'"},
        {"[target a]\nsurface = cyc\nilluminance = -5\n", 3, "zero or positive"},
        {"[target a]\nsurface = cyc\nilluminance = nan\n", 3, "finite"},
        {"[target a]\nsurface = cyc\nluminance = inf\n", 3, "finite"},
        {"[target a]\nsurface = cyc\nilluminance = 1\nimportance = -1\n", 4, "importance"},
        {"", 1, "no targets"},
        {"[solve]\nmu = 1\n", 2, "no targets"},
        {"[target a]\nilluminance = 5\n", 1, "no surface"},
        {"[target a]\nsurface = cyc\n", 1, "illuminance"},
        {"[target a]\nsurface = cyc\nilluminance = 1\nluminance = 2\n", 4, "not both"},
        {"[bogus]\nx = 1\n", 1, "unknown section"},
        {"x = 1\n", 1, "before any section"},
        {"[caches]\n51 = 3\n", 2, "not in 0..50"},
        {"[caches]\n3 = -3\n", 2, "zero or positive"},
        {"[paint p]\nview = front\nstroke = 1,2,3,4\n", 1, "not supported in this build"},
        {"[target a]\nsurface = masking\nluminance = 5\n", 3, "reflectance 0"},
        {"[meta]\nvenue = other\n[target a]\nsurface = cyc\nilluminance = 1\n", 2,
         "for venue 'other'"},
        {"[target a]\nsurface = cyc\nilluminance = 5\nfoo = 1\n", 4, "unknown key 'foo'"},
        {"[target a]\nsurface = cyc\nilluminance = 5\n\n[target b]\nilluminance = 1\n", 5,
         "no surface"},
        {"[solve]\nmu = -1\n", 2, "mu"},
        {"[target a]\nsurface = cyc\nilluminance = 5\ncolor = 0, 0, 0\n", 4, "color"},
        {"[target a\n", 1, "']'"},
        {"[target a]\nsurface = cyc\nilluminance = 5\njunk line\n", 4, "INI"},
        {overcap, 2, "value longer than " INI_LONG_MAX_TEXT " bytes"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        lux_status s = parse(cases[i].text);
        if (s == LUX_OK || C.d.line != cases[i].line || strstr(C.d.msg, cases[i].says) == NULL) {
            fprintf(stderr, "case %zu: status %d line %d (want %d) msg '%s' (want '%s')\n", i,
                    (int)s, C.d.line, cases[i].line, C.d.msg, cases[i].says);
            CHECK(0);
        }
        CHECK(lux_exit_code(s) == LUX_EXIT_INPUT);
    }
}

/* A [target] names any number of surfaces, on one line of any length or continued on
 * indented lines (blank and comment lines among them): the caches selected are exactly
 * those on the named surfaces, counted here from the fixture's own surface table, and
 * the three spellings give the same set; a bad name deep in a continued list names the
 * key's line, and the lines after a continued list keep the file's numbering. */
TEST(long_surface_lists)
{
    setup(1);
    static char one[1024], cont[2048];
    strcpy(one, "[target many]\nsurface = cyc");
    strcpy(cont, "[target many]\nsurface = cyc,\n");
    for (int i = 0; i < 30; i++) { /* 61 names, past the old 16 and the old 196 bytes */
        strcat(one, ", masking, cyc");
        strcat(cont, i % 2 ? "  masking, cyc,\n" : "\t masking\n\n  ; a comment\n    cyc\n");
    }
    strcat(one, "\nilluminance = 10\n");
    strcat(cont, "  masking\nilluminance = 10\n");
    CHECK(strlen(one) > 250);
    uint32_t want = 0;
    for (uint32_t c = 0; c < C.f.v.ncaches; c++) {
        const char *m = C.f.v.surfaces[surface_of(c)].material;
        want += strcmp(m, "cyc") == 0 || strcmp(m, "masking") == 0;
    }
    CHECK(want > 0 && want < C.f.v.ncaches);
    static double lux[3][64];
    static uint8_t painted[3][64];
    const char *texts[3] = {one, cont,
                            "[target many]\nsurface = cyc\nsurface = masking\nilluminance = 10\n"};
    CHECK(C.f.v.ncaches <= 64);
    for (int k = 0; k < 3; k++) {
        CHECK(parse(texts[k]) == LUX_OK);
        CHECK_EQ_INT(C.t.npainted, want);
        for (uint32_t c = 0; c < C.f.v.ncaches; c++) {
            const char *m = C.f.v.surfaces[surface_of(c)].material;
            int on = strcmp(m, "cyc") == 0 || strcmp(m, "masking") == 0;
            CHECK_EQ_INT(C.t.painted[c], on);
            lux[k][c] = C.t.lux[c];
            painted[k][c] = C.t.painted[c];
        }
        CHECK(memcmp(lux[k], lux[0], sizeof lux[0]) == 0);
        CHECK(memcmp(painted[k], painted[0], sizeof painted[0]) == 0);
    }
    /* the continued list's physical lines: 2 + 30 pieces (4 or 1 lines each) + 1 */
    int lines = 1;
    for (const char *q = cont; *q; q++)
        lines += *q == '\n';
    static char bad[2200];
    snprintf(bad, sizeof bad, "%sfoo = 1\n", cont);
    CHECK(parse(bad) == LUX_EFORMAT);
    CHECK_EQ_INT(C.d.line, lines);
    CHECK(strstr(C.d.msg, "unknown key 'foo'") != NULL);
    snprintf(bad, sizeof bad, "[target many]\nsurface = cyc,\n  masking,\n\n  cyc, nosuch,\n"
                              "  masking\nilluminance = 10\n");
    CHECK(parse(bad) == LUX_EINVAL);
    CHECK_EQ_INT(C.d.line, 2);
    CHECK(strstr(C.d.msg, "unknown surface 'nosuch'") != NULL);
}

/* [paint] sections are kept as parsed in the caller's arrays, with the line of their
 * header for the painter's messages; a [target] after the last [paint] is marked to
 * override the painted light (later[]); a bad section's error names its line and keeps
 * nothing. (The painter, engine_paint, needs a G-buffer: test_solve_paint.) */
TEST(paint_sections_are_kept_in_the_callers_arrays)
{
    setup(1);
    static unsigned char lmem[1 << 18];
    paint_list l;
    CHECK(paint_list_bytes(C.f.v.ncaches) <= sizeof lmem);
    CHECK(paint_list_init(&l, C.f.v.ncaches, lmem, sizeof lmem) == LUX_OK);
    const char *text = "[paint front.001]\nview = front\nstroke = 640, 360, 120, 45\n"
                       "stroke = 10,20,5,0; 11,21,6,1.5\nexposure = -1.5\n";
    memset(&C.d, 0, sizeof C.d);
    CHECK(cfg_targets_parse(text, &C.f.v, &C.t, &C.res, &l, &C.d) == LUX_OK);
    CHECK_EQ_INT(l.nsec, 1);
    const paint_section *last = &l.sec[0];
    CHECK(strcmp(last->name, "front.001") == 0 && strcmp(last->view, "front") == 0);
    CHECK_EQ_INT(last->line, 1);
    CHECK_EQ_INT(last->nstrokes, 3);
    CHECK(last->strokes == l.strokes && l.nstrokes == 3);
    CHECK(last->strokes[0].x == 640 && last->strokes[0].r == 120 &&
          last->strokes[0].L == 45);
    CHECK(last->strokes[2].y == 21 && last->strokes[2].L == 1.5f);
    CHECK(last->has_exposure && last->exposure_ev == -1.5);
    CHECK(last->image[0] == '\0');
    CHECK(C.t.npainted == 0 && C.res.npaint == 1); /* the painter makes the targets */
    /* a png instead; a later [target] overrides what the paint sets */
    CHECK(cfg_targets_parse("[paint p]\nview = front\npng = p.png\n[target s]\n"
                            "surface = floor\nilluminance = 5\n",
                            &C.f.v, &C.t, &C.res, &l, &C.d) == LUX_OK);
    CHECK(l.nsec == 1 && strcmp(l.sec[0].image, "p.png") == 0 && l.sec[0].nstrokes == 0);
    CHECK(C.t.lux[7] == 5);
    int marked = 0;
    for (uint32_t c = 0; c < C.f.v.ncaches; c++) {
        CHECK_EQ_INT(l.later[c], C.t.painted[c]);
        marked += l.later[c];
    }
    CHECK(marked > 0 && l.later[7] == 1);
    /* a [target] before the last [paint] is painted over: not marked */
    CHECK(cfg_targets_parse("[target s]\nsurface = floor\nilluminance = 5\n[paint p]\n"
                            "view = front\nstroke = 1, 2, 3, 4\n",
                            &C.f.v, &C.t, &C.res, &l, &C.d) == LUX_OK);
    CHECK(l.nsec == 1 && l.sec[0].line == 4 && l.later[7] == 0 && C.t.lux[7] == 5);
    /* both strokes and a png, or neither, or no view: refused, naming the line */
    CHECK(cfg_targets_parse("[paint p]\nview = front\npng = a.png\nstroke = 1,2,3,4\n",
                            &C.f.v, &C.t, &C.res, &l, &C.d) == LUX_EFORMAT);
    CHECK_EQ_INT(l.nsec, 0);
    CHECK(cfg_targets_parse("[paint p]\nstroke = 1,2,3,4\n", &C.f.v, &C.t, &C.res, &l,
                            &C.d) == LUX_EFORMAT);
    CHECK(cfg_targets_parse("[paint p]\nview = front\nstroke = 1,2,0,4\n", &C.f.v, &C.t,
                            &C.res, &l, &C.d) == LUX_EINVAL);
    CHECK_EQ_INT(C.d.line, 3);
    CHECK_EQ_INT(l.nsec, 0);
    /* a list without arrays checks and counts sections, keeping nothing */
    paint_list count = {0};
    CHECK(cfg_targets_parse(text, &C.f.v, &C.t, &C.res, &count, &C.d) == LUX_OK);
    CHECK(count.nsec == 1 && count.nstrokes == 0 && C.res.npaint == 1);
}

TEST(read_from_file_and_size_limit)
{
    setup(1);
    const char *p = fx_tmp("t.ini");
    CHECK(fx_write_text(p, "[target s]\nsurface = stage_floor\nilluminance = 80\n") == 0);
    static char buf[4096];
    memset(&C.d, 0, sizeof C.d);
    CHECK(cfg_targets_read(p, &C.f.v, &C.t, &C.res, buf, sizeof buf, &C.d) == LUX_OK);
    CHECK_EQ_INT(C.t.npainted, 18);
    CHECK(cfg_targets_read(p, &C.f.v, &C.t, &C.res, buf, 20, &C.d) == LUX_ERANGE);
    CHECK(cfg_targets_read(fx_tmp("none.ini"), &C.f.v, &C.t, &C.res, buf, sizeof buf, &C.d) ==
          LUX_ENOENT);
    remove(p);
}

TEST(history_follows_the_thesis_recurrence)
{
    setup(1);
    double v = 0.05, delta = 0.9;
    tgt_history_reset(&C.h, v);
    /* stroke 1 paints the stage */
    CHECK(parse("[target s]\nsurface = stage_floor\nilluminance = 80\n") == LUX_OK);
    CHECK(tgt_history_update(&C.h, &C.t, delta) == 1);
    CHECK_NEAR(C.h.h[0], 1, 0);
    CHECK_NEAR(C.h.h[49], v, 1e-7);
    /* the same targets again: no stroke, nothing moves (solve is repeatable) */
    CHECK(tgt_history_update(&C.h, &C.t, delta) == 0);
    CHECK_NEAR(C.h.h[0], 1, 0);
    CHECK_EQ_INT(C.h.strokes, 1);
    /* stroke 2 adds the cyc; the stage fades: (1 - delta) v + delta * 1 */
    CHECK(parse("[target s]\nsurface = stage_floor\nilluminance = 80\n"
                "[target c]\nsurface = cyc\nilluminance = 20\n") == LUX_OK);
    CHECK(tgt_history_update(&C.h, &C.t, delta) == 1);
    double stage2 = (1 - delta) * v + delta;
    CHECK_NEAR(C.h.h[0], stage2, 1e-6);
    CHECK_NEAR(C.h.h[36], 1, 0);
    /* stroke 3 changes the stage level: the stage is fresh, the cyc fades once */
    CHECK(parse("[target s]\nsurface = stage_floor\nilluminance = 90\n"
                "[target c]\nsurface = cyc\nilluminance = 20\n") == LUX_OK);
    CHECK(tgt_history_update(&C.h, &C.t, delta) == 1);
    CHECK_NEAR(C.h.h[0], 1, 0);
    CHECK_NEAR(C.h.h[36], stage2, 1e-6);
    CHECK_NEAR(C.h.h[49], v, 1e-7); /* never painted: stays at v */
    CHECK_EQ_INT(C.h.strokes, 3);
    /* weights: importance * history for painted caches, v elsewhere */
    static double b[64], w[64];
    tgt_build_rows(&C.t, &C.h, NULL, b, w);
    CHECK_NEAR(w[36], stage2, 1e-6);
    CHECK_NEAR(b[36], 20, 0);
    CHECK_NEAR(w[49], v, 0);
    CHECK_NEAR(b[49], 0, 0);
    /* the plain stroke update (what painting calls) */
    uint8_t painted[64] = {0};
    painted[49] = 1;
    tgt_history_stroke(&C.h, painted, v, delta);
    CHECK_NEAR(C.h.h[49], 1, 0);
    CHECK_NEAR(C.h.h[0], (1 - delta) * v + delta, 1e-6);
}

TEST(state_file_round_trip_and_corruption)
{
    setup(1);
    tgt_history_reset(&C.h, 0.05);
    CHECK(parse("[target s]\nsurface = stage_floor\nilluminance = 80\n") == LUX_OK);
    tgt_history_update(&C.h, &C.t, 0.9);
    const char *p = fx_tmp("t.state");
    CHECK(tgt_history_write(p, "fixture", &C.h, &C.d) == LUX_OK);
    float h0 = C.h.h[0], h40 = C.h.h[40];
    tgt_history_reset(&C.h, 0.05);
    CHECK(tgt_history_read(p, "fixture", &C.h, &C.d) == LUX_OK);
    CHECK(C.h.h[0] == h0 && C.h.h[40] == h40 && C.h.strokes == 1);
    /* after reading, the same targets are no new stroke */
    CHECK(tgt_history_update(&C.h, &C.t, 0.9) == 0);
    CHECK(tgt_history_read(p, "other", &C.h, &C.d) == LUX_EFORMAT);
    /* flip one byte in the arrays: the CRC catches it */
    FILE *fp = fopen(p, "r+b");
    CHECK(fp != NULL);
    if (fp != NULL) {
        fseek(fp, 100, SEEK_SET);
        int ch = fgetc(fp);
        fseek(fp, 100, SEEK_SET);
        fputc(ch ^ 0x40, fp);
        fclose(fp);
    }
    CHECK(tgt_history_read(p, "fixture", &C.h, &C.d) == LUX_ECRC);
    /* truncated */
    CHECK(truncate(p, 50) == 0);
    CHECK(tgt_history_read(p, "fixture", &C.h, &C.d) == LUX_EFORMAT);
    remove(p);
    CHECK(tgt_history_read(p, "fixture", &C.h, &C.d) == LUX_ENOENT);
}

TEST(quality_by_hand)
{
    /* two caches, one channel: targets 100 (w 1) and 50 (w 0.05, unpainted) */
    static double lux[2], imp[2];
    static uint8_t painted[2];
    tgt_set t = {.ncaches = 2, .nchannels = 1, .lux = lux, .importance = imp, .painted = painted,
                 .npainted = 1, .v = 0.05};
    lux[0] = 100, imp[0] = 1, painted[0] = 1;
    lux[1] = 0, imp[1] = 0.05, painted[1] = 0;
    double b[2] = {100, 0}, w[2] = {1, 0.05}, e[2] = {98, 20};
    tgt_quality q;
    tgt_quality_eval(&t, e, b, w, &q);
    CHECK_NEAR(q.residual_weighted, sqrt(4 + 0.0025 * 400), 1e-12);
    CHECK_NEAR(q.residual_unweighted, sqrt(4 + 400), 1e-12);
    CHECK_NEAR(q.e_snr, 100.0 / 2.0, 1e-12); /* only the row with w > 0.5 and b != 0 */
    CHECK_EQ_INT(q.snr_rows, 1);
    CHECK_NEAR(q.worst_miss, 2, 1e-12);       /* unpainted misses do not count */
    CHECK_EQ_INT(q.worst_row, 0);
    e[0] = 100; /* exact: capped, not infinite */
    tgt_quality_eval(&t, e, b, w, &q);
    CHECK_NEAR(q.e_snr, TGT_SNR_CAP, 1e-6);
}

int main(void)
{
    RUN(illuminance_target_and_default_importance);
    RUN(luminance_converts_with_reflectance);
    RUN(groups_lists_and_order);
    RUN(colour_targets_per_channel);
    RUN(solve_and_meta_sections);
    RUN(errors_name_their_line);
    RUN(long_surface_lists);
    RUN(paint_sections_are_kept_in_the_callers_arrays);
    RUN(read_from_file_and_size_limit);
    RUN(history_follows_the_thesis_recurrence);
    RUN(state_file_round_trip_and_corruption);
    RUN(quality_by_hand);
    fx_free(&C.f);
    return TEST_DONE();
}
