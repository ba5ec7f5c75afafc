/* luxpaint serve VENUE.lpv: the command. Start-up reads the header, sizes one arena for
 * the engine plus serve's own buffers (lp_serve_state.c's table), checks it against the
 * budget before loading, loads, opens the renderer, the painter, the rack link and the
 * libwebsockets context, prints the URL with the access token, then runs the event loop
 * until SIGTERM or SIGINT: the request being served finishes, the current look is saved
 * as autosave.ini in the looks folder, and the exit status is 0. */
#define _DEFAULT_SOURCE /* getrandom */
#include "lp_serve.h"

#include <errno.h>
#include <libwebsockets.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>

#include "../config/look.h"
#include "../config/parse.h"
#include "lp_util.h"

static volatile sig_atomic_t serve_stop;
static struct lws_context *serve_ctx;
static serve S; /* one per process: large, so static rather than on the stack */

static void on_signal(int sig)
{
    (void)sig;
    serve_stop = 1;
    if (serve_ctx != NULL)
        lws_cancel_service(serve_ctx); /* wakes the loop's poll */
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: luxpaint serve VENUE.lpv [--listen HOST:PORT] [--to URL] [--patch PATCH.ini]\n"
            "         [--targets TARGETS.ini] [--looks DIR] [--token-file FILE] [--look LOOK.ini]\n"
            "         [--memory SIZE] [--max-size WxH] [--direct pixel|cache]\n"
            "Serves the painting page, its JSON API (/api/...) over HTTP and a WebSocket\n"
            "(/ws) that sends every client the new state after each change.\n"
            "  --listen HOST:PORT  where to listen (default 127.0.0.1:8080; 0.0.0.0:8080 for\n"
            "                      the venue network; port 0: any free port, printed)\n"
            "  --to URL            the racks (default: the venue's [output] to)\n"
            "  --patch PATCH.ini   [luminaire NAME] unit_id/register/curve/scale overrides\n"
            "  --targets FILE      targets kept under every stroke (and solved at start)\n"
            "  --looks DIR         where looks are saved and loaded (default: looks/ beside\n"
            "                      the venue)\n"
            "  --token-file FILE   the access token (its first line); default: a new random\n"
            "                      token each start\n"
            "  --look LOOK.ini     the start look (default: every luminaire at %g %%)\n"
            "  --memory SIZE       arena budget (64M = 64 MiB), overriding the venue's\n"
            "  --max-size WxH      largest preview served: bigger views are scaled down to\n"
            "                      fit (default: each view at its own size); strokes and\n"
            "                      probes are in the served image's pixels\n"
            "  --direct pixel|cache  lit frames: direct light per pixel (shadow maps made at\n"
            "                      start, frames relit from a cache of the view) or all light\n"
            "                      from the caches as the solve sees it (default: pixel when\n"
            "                      the maps and the cache fit the budget, else cache, said)\n"
            "Frames: GET /api/frame?view=V&mode=M&format=jpeg|png (JPEG quality %d the default).\n"
            "Every request needs the token: ?token=, the lp_token cookie the page sets, or\n"
            "Authorization: Bearer (the WebSocket handshake too). Limits: %d requests in\n"
            "flight, bodies up to %d bytes, %d frames held (PNG or JPEG of the largest view),\n"
            "%d undo steps, brush radius up to %d pixels, %d WebSocket clients sending\n"
            "messages of up to %d bytes, %d sockets. SIGTERM or SIGINT tells the WebSocket\n"
            "clients, saves the look as autosave.ini and exits 0.\n",
            100 * SERVE_WASH, SERVE_JPEG_QUALITY, SERVE_MAX_REQ, SERVE_BODY_MAX, SERVE_FRAMES,
            SERVE_UNDO - 1, SERVE_MAX_RADIUS, SERVE_WS_MAX, SERVE_WS_IN_MAX, SERVE_FD_LIMIT);
}

typedef struct serve_args {
    const char *venue, *listen, *to, *patch, *targets, *looks, *token_file, *look, *memory;
    const char *max_size, *direct;
    char host[256];
    long port;
} serve_args;

static int parse_listen(serve_args *a)
{
    const char *c = strrchr(a->listen, ':');
    if (c == NULL || c == a->listen || (size_t)(c - a->listen) >= sizeof a->host ||
        parse_long(c + 1, 0, 65535, &a->port) != LUX_OK) {
        return lp_bad_flag("serve", "--listen", a->listen, "HOST:PORT");
    }
    snprintf(a->host, sizeof a->host, "%.*s", (int)(c - a->listen), a->listen);
    return 0;
}

/* The token: the first line of --token-file, or 128 random bits as hex. */
static int make_token(serve *s, const char *file)
{
    if (file == NULL) {
        unsigned char b[16];
        if (getrandom(b, sizeof b, 0) != (ssize_t)sizeof b) {
            fprintf(stderr, "luxpaint serve: no random source for the token: %s\n",
                    strerror(errno));
            return LUX_EXIT_DEVICE;
        }
        for (size_t i = 0; i < sizeof b; i++)
            snprintf(s->token + 2 * i, 3, "%02x", b[i]);
        s->token_len = 2 * sizeof b;
        return 0;
    }
    FILE *f = fopen(file, "r");
    char line[256] = "";
    if (f == NULL || fgets(line, sizeof line, f) == NULL) {
        fprintf(stderr, "%s: cannot read the token: %s\n", file, f ? "empty file" : strerror(errno));
        if (f)
            fclose(f);
        return LUX_EXIT_INPUT;
    }
    fclose(f);
    size_t n = strcspn(line, "\r\n");
    line[n] = '\0';
    int ok = n >= 16 && n < sizeof s->token;
    for (size_t i = 0; ok && i < n; i++) /* what a URL, a header and a cookie carry as is */
        ok = (line[i] >= 'a' && line[i] <= 'z') || (line[i] >= 'A' && line[i] <= 'Z') ||
             (line[i] >= '0' && line[i] <= '9') || line[i] == '-' || line[i] == '_' ||
             line[i] == '.' || line[i] == '~';
    if (!ok) {
        fprintf(stderr, "%s:1: the token must be 16-128 characters of A-Z a-z 0-9 - _ . ~\n",
                file);
        return LUX_EXIT_INPUT;
    }
    memcpy(s->token, line, n + 1);
    s->token_len = n;
    return 0;
}

static int looks_dir(serve *s, const serve_args *a)
{
    if (a->looks != NULL) {
        snprintf(s->looks, sizeof s->looks, "%s", a->looks);
    } else {
        const char *slash = strrchr(a->venue, '/');
        snprintf(s->looks, sizeof s->looks, "%.*slooks",
                 slash ? (int)(slash - a->venue + 1) : 0, a->venue);
    }
    if (mkdir(s->looks, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "luxpaint serve: cannot create the looks folder %s: %s\n", s->looks,
                strerror(errno));
        return LUX_EXIT_DEVICE;
    }
    return 0;
}

/* The patch, the push engine and the rack link (made now: libmodbus allocates). */
static int open_push(serve *s, const serve_args *a)
{
    const lux_venue *v = &s->e.venue;
    lux_diag d = {0};
    lux_status st;
    patch_init(v, s->slots);
    if (a->patch != NULL && (st = patch_read(a->patch, v, s->slots, &d)) != LUX_OK)
        return lp_report_diag(a->patch, &d, st);
    if ((st = patch_check(v, s->slots, &d)) != LUX_OK)
        return lp_report_diag(d.line > 0 ? a->patch : a->venue, &d, st);
    uint32_t nch = patch_channels(v, s->slots, s->chans);
    lux_arena pa;
    arena_init(&pa, s->push_mem, push_bytes(v->nlum), 0);
    if ((st = push_init(&s->pe, &pa, s->chans, nch, &d)) != LUX_OK)
        return lp_report_diag(a->venue, &d, st);
    s->clk = hal_clock_monotonic();
    const char *to = a->to ? a->to : v->output_to;
    if (to[0] == '\0') {
        printf("rack none (give --to or [output] to to push)\n");
        return 0;
    }
    if (hal_mb_parse_addr(to, &s->addr, &d) != LUX_OK) {
        fprintf(stderr, "luxpaint serve: %s: %s\n", a->to ? "--to" : a->venue, d.msg);
        return a->to ? LUX_EXIT_USAGE : LUX_EXIT_INPUT;
    }
    hal_mb_timeouts tmo = {300, 100};
    if ((st = hal_mb_open(&s->link, &s->lm, &s->addr, &tmo, &d)) != LUX_OK) {
        fprintf(stderr, "luxpaint serve: %s: %s\n", to, d.msg);
        return LUX_EXIT_DEVICE;
    }
    snprintf(s->to, sizeof s->to, "%s", to);
    s->have_rack = 1;
    printf("rack %s\n", s->to);
    return 0;
}

/* Flag values, checked before anything is made or written: exit 2 naming the flag, as
 * every command. */
static int check_flags(serve *s, const serve_args *a, uint64_t *budget)
{
    lux_diag d = {0};
    if (a->direct != NULL && strcmp(a->direct, "pixel") != 0 && strcmp(a->direct, "cache") != 0)
        return lp_bad_flag("serve", "--direct", a->direct, "pixel or cache");
    s->lim.direct = a->direct == NULL || strcmp(a->direct, "pixel") == 0;
    if (a->max_size != NULL &&
        view_parse_size(a->max_size, &s->lim.max_w, &s->lim.max_h, &d) != LUX_OK) {
        fprintf(stderr, "luxpaint serve: --max-size: %s\n", d.msg);
        return LUX_EXIT_INPUT;
    }
    if (a->memory != NULL && (parse_bytes(a->memory, budget) != LUX_OK || *budget == 0))
        return lp_bad_flag("serve", "--memory", a->memory, "a size like 64M");
    return 0;
}

/* The engine with serve's reservation. Without --direct, lit frames take per-pixel direct
 * light through the relighting cache when its reservation (shadow maps + the cache of the
 * largest frame) fits the budget, else the caches' direct part, saying why. */
static int start_engine(serve *s, serve_args *a, uint64_t budget)
{
    engine_opts opt = {.budget = budget, .reserve = serve_reserve, .reserve_u = &s->lim,
                       .painter = 1};
    lp_start_faults(&opt);
    lux_diag d = {0};
    lux_status st = engine_start(&s->e, a->venue, &opt, &d);
    if (st == LUX_EBUDGET && a->direct == NULL) {
        printf("direct cache (per-pixel direct light with its relighting cache: %s)\n", d.msg);
        s->lim.direct = 0;
        memset(&d, 0, sizeof d);
        st = engine_start(&s->e, a->venue, &opt, &d);
    } else if (st == LUX_OK && !s->lim.direct) {
        printf("direct cache (--direct cache)\n");
    }
    if (st != LUX_OK)
        return lp_report_diag(a->venue, &d, st);
    lp_start_sweep_end(&s->e);
    char need[32], have[32];
    engine_fmt_mib(s->e.need.total, need, sizeof need);
    engine_fmt_mib(s->e.budget, have, sizeof have);
    printf("memory %s MiB of a %s MiB budget (serve's own part %.1f MiB)\n", need, have,
           (double)s->e.need.resv / 1048576.0);
    if (s->e.venue.nviews == 0) {
        fprintf(stderr, "%s: the venue has no views to paint on: give it a [view NAME]\n",
                a->venue);
        return LUX_EXIT_INPUT;
    }
    double *start = s->e.x0;
    for (int j = 0; j < s->e.n; j++)
        start[j] = SERVE_WASH;
    if (a->look != NULL && (st = look_read(a->look, &s->e.venue, start, &d)) != LUX_OK)
        return lp_report_diag(a->look, &d, st);
    int rc = serve_state_open(s, start);
    if (rc == 0)
        rc = open_push(s, a);
    if (rc == 0)
        rc = serve_read_targets(s, a->targets);
    return rc;
}

static struct lws_context *start_http(serve *s, serve_args *a, int *port)
{
    lws_set_log_level(LLL_ERR, NULL);
    struct lws_context_creation_info info;
    memset(&info, 0, sizeof info);
    info.port = (int)a->port;
    info.iface = a->host;
    info.protocols = serve_http_protocols(s);
    info.user = s;
    info.fd_limit_per_thread = SERVE_FD_LIMIT;
    info.timeout_secs = 20;
    info.keepalive_timeout = 10;
    info.options = strchr(a->host, ':') ? 0 : LWS_SERVER_OPTION_DISABLE_IPV6;
    struct lws_context *ctx = lws_create_context(&info);
    if (ctx == NULL) {
        fprintf(stderr, "luxpaint serve: cannot listen on %s\n", a->listen);
        return NULL;
    }
    struct lws_vhost *vh = lws_get_vhost_by_name(ctx, "default");
    *port = vh ? lws_get_vhost_listen_port(vh) : (int)a->port;
    return ctx;
}

static lws_sorted_usec_list_t flush_sul;
static int flush_over;

static void on_flush_over(lws_sorted_usec_list_t *sul)
{
    (void)sul;
    flush_over = 1;
}

/* SIGTERM: every WebSocket client is told (event "stop"), within SERVE_STOP_FLUSH_MS (a
 * client that does not read is not waited for longer). */
static void tell_stop(serve *s)
{
    if (serve_ws_count(s) == 0)
        return;
    serve_ws_broadcast(s, "stop");
    flush_over = 0;
    lws_sul_schedule(serve_ctx, 0, &flush_sul, on_flush_over,
                     (lws_usec_t)SERVE_STOP_FLUSH_MS * 1000);
    while (serve_ws_owed(s) && !flush_over)
        if (lws_service(serve_ctx, 0) < 0)
            break;
    lws_sul_cancel(&flush_sul);
}

static void save_on_exit(serve *s)
{
    char path[SERVE_PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/autosave.ini", s->looks);
    lux_diag d = {0};
    lux_status st = look_write(path, &s->e.venue, s->levels, &d);
    if (st == LUX_OK)
        printf("saved the current look to %s\n", path);
    else
        fprintf(stderr, "luxpaint serve: could not save the look: %s\n", d.msg);
}

int lp_cmd_serve(int argc, char **argv)
{
    serve_args a;
    memset(&a, 0, sizeof a);
    a.listen = "127.0.0.1:8080";
    const lp_opt opts[] = {{"--listen", .value = &a.listen},  {"--to", .value = &a.to},
                           {"--patch", .value = &a.patch},    {"--targets", .value = &a.targets},
                           {"--looks", .value = &a.looks},    {"--token-file", .value = &a.token_file},
                           {"--look", .value = &a.look},      {"--memory", .value = &a.memory},
                           {"--max-size", .value = &a.max_size}, {"--direct", .value = &a.direct}};
    int rc = lp_args("serve", argc, argv, opts, sizeof opts / sizeof opts[0], &a.venue, 1, usage);
    if (rc >= 0)
        return rc;
    if (a.venue == NULL)
        return lp_usage_error(usage);
    serve *s = &S;
    memset(s, 0, sizeof *s);
    s->venue_path = a.venue;
    s->stop = &serve_stop;
    uint64_t budget = 0;
    if ((rc = parse_listen(&a)) != 0 || (rc = check_flags(s, &a, &budget)) != 0 ||
        (rc = make_token(s, a.token_file)) != 0 || (rc = looks_dir(s, &a)) != 0)
        return rc;
    int port = 0;
    if ((rc = start_engine(s, &a, budget)) == 0 && (serve_ctx = start_http(s, &a, &port)) == NULL)
        rc = LUX_EXIT_DEVICE;
    if (rc != 0) {
        if (s->have_rack)
            hal_mb_destroy(&s->link);
        serve_state_close(s);
        engine_stop(&s->e);
        return rc;
    }
    s->lws_ctx = serve_ctx;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    printf("looks %s\n", s->looks);
    printf("listening on http://%s:%d\n", a.host, port);
    printf("open http://%s:%d/?token=%s\n", a.host, port, s->token);
    fflush(stdout);
    for (int n = 0; n >= 0 && !serve_stop;)
        n = lws_service(serve_ctx, 0);
    /* the request in hand has been answered (one thread); a fade in flight ends at the
       frame it reached, which the racks hold */
    tell_stop(s);
    save_on_exit(s);
    lws_context_destroy(serve_ctx);
    serve_ctx = NULL;
    if (s->have_rack)
        hal_mb_destroy(&s->link);
    serve_state_close(s);
    engine_stop(&s->e);
    printf("stopped\n");
    return LUX_EXIT_OK;
}
