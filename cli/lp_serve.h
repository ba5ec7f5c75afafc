/* luxpaint serve: the browser front end on the box. One process, one engine: the venue,
 * the solver, the painter, the renderer, the push engine and the web server's buffers are
 * sized from the .lpv header, checked against the memory budget, taken from one arena and
 * sealed before the first request; after that nothing of ours allocates (libwebsockets,
 * Mesa and libmodbus keep their own allocations, made at start-up where they allow it).
 * Single-threaded: libwebsockets' event loop calls the handlers; a solve or a frame runs
 * to its end inside one callback, sockets never block it (slow readers are written to as
 * they drain).
 * Files: lp_serve.c (command, start-up, loop, signals), lp_serve_http.c (requests,
 * token, routing, sending), lp_serve_api.c (the JSON endpoints), lp_serve_state.c
 * (painting, undo, locks, solve, frames, push fades), lp_serve_ws.c (the WebSocket
 * channel: a state message to every client after each change), lp_serve_jpeg.c (JPEG
 * frames through libjpeg-turbo), lp_serve_page.c (the page). */
#ifndef LUX_LP_SERVE_H
#define LUX_LP_SERVE_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "../config/patch.h"
#include "../core/engine.h"
#include "../core/interp.h"
#include "../core/paint.h"
#include "../core/push.h"
#include "../hal/clock.h"
#include "../hal/mb.h"
#include "../render/direct.h"
#include "../render/relight.h"
#include "../render/rnd.h"
#include "../render/rpaint.h"
#include "lp_json.h"

/* Limits (all stated in `luxpaint serve --help` and the README): SERVE_MAX_REQ,
 * SERVE_BODY_MAX, SERVE_FRAMES, SERVE_UNDO, SERVE_MAX_RADIUS, SERVE_FD_LIMIT,
 * SERVE_LOOKS_MAX, SERVE_PATH_MAX, SERVE_WS_MAX, SERVE_WS_IN_MAX are in core/limits.h. */
#define SERVE_SWEEP 21           /* points of GET /api/sweep */
#define SERVE_WASH 0.15          /* start look without --look: every luminaire at 15 % */
#define SERVE_LIVE_FADE 0.5      /* s: live mode's fade onto the racks */
#define SERVE_TICK_HZ 25.0       /* push frames per second while fading */
#define SERVE_CHUNK 16384        /* bytes written to a socket per writable callback */
#define SERVE_JPEG_QUALITY 90    /* libjpeg quality of JPEG frames (4:2:0) */
#define SERVE_DIRECT_MAPS (64u << 20) /* per-pixel direct light: shadow-map bytes at most,
                                         rdir_maps_bytes's own cap, so that the maps (and
                                         frames) are render --direct pixel's at a budget
                                         that gives render that room */
#define SERVE_RELIGHT_PX 96u /* --direct pixel: relighting cache bytes per pixel of the largest
                                frame (the black box with 40 lit needs about 77) */
#define SERVE_WS_PRE 64          /* bytes before a WebSocket message (>= LWS_PRE) */
#define SERVE_STOP_FLUSH_MS 300
#define SERVE_AHEAD_WAITS 20     /* ms rendering ahead waits for answers to be written */  /* SIGTERM: time the last WebSocket message may take */
#define SERVE_XSTR(x) #x
#define SERVE_STR(x) SERVE_XSTR(x)

typedef struct serve_snap {      /* the painter's state after some number of strokes */
    float *E;                    /* (size ncaches) photometric illuminance, lux */
    float *imp;                  /* (size ncaches) importance */
    uint8_t *painted;            /* (size ncaches) */
    float *col;                  /* (size 3*ncaches) colour of the latest stroke there */
} serve_snap;

typedef enum serve_fmt { SERVE_JPEG = 0, SERVE_PNG = 1 } serve_fmt;

typedef struct serve_frame {     /* one encoded image, shared by the requests sending it */
    uint8_t *data;               /* (size cap) */
    size_t cap, len;
    int refs;                    /* requests sending it */
    int view, mode, fmt;         /* what it shows, how it is encoded */
    int fresh;                   /* 1: made by the last serve_frame_get, 0: found made */
    double ms_render, ms_encode; /* wall clock of making it */
    double cpu_render, cpu_encode; /* process CPU time of the same (all threads), ms */
    double ms_gbuffer, ms_shade, ms_post; /* the renderer's own phases (rnd_ctx) */
    uint64_t gen;                /* the look generation it shows */
    uint64_t stamp;              /* last use, for reuse of the oldest */
} serve_frame;

typedef struct serve_limits {
    uint32_t max_w, max_h;       /* --max-size: largest image served (0: each view's own) */
    int direct;                  /* --direct pixel: per-pixel direct light in lit frames */
} serve_limits;

struct lws;
typedef struct serve_ws {        /* one WebSocket client */
    int used;
    struct lws *wsi;
    int pending;                 /* a state message is owed (coalesced: the latest state) */
    const char *event;           /* what changed last */
    uint64_t sent;               /* messages sent to it */
    char in[SERVE_WS_IN_MAX + 1]; /* the message it is sending us */
    size_t in_len;
} serve_ws;

typedef struct serve_req {       /* one request in flight */
    int used;
    struct lws *wsi;
    int post;                    /* POST (else GET) */
    char path[96];
    char *body;                  /* (size SERVE_BODY_MAX) */
    size_t body_len;
    int too_big;
    char *out;                   /* (size out_cap) JSON answer */
    size_t out_cap;
    const uint8_t *send;         /* what is being sent: out, the page or frame->png */
    size_t send_len, sent;
    serve_frame *frame;          /* held while sending */
    int status;
    const char *ctype;
    int close_after;             /* body left unread: close the connection after */
    int waiting_push;            /* the answer waits for the push's last frame */
    int headers_done;
    int set_cookie;              /* the page: hand the token over as a cookie */
    int refused;                 /* answered from its headers (401, 413, ...): never run */
    int dispatched;              /* handed to the API once; a late body callback is ignored */
    char timing[192];            /* frames: the Server-Timing header's value */
    uint64_t frame_gen;          /* frames: the look generation shown */
} serve_req;

typedef struct serve {
    serve_limits lim;            /* set before start-up: the sizing reads it */
    lux_engine e;
    const char *venue_path;
    rnd_ctx *rnd;
    int rnd_open, jpeg_open;
    rpaint_ctx rp;
    lux_painter *pt;             /* the engine's painter (engine_opts.painter): the cache
                                    grid, the relighting workspace, the --targets file's
                                    [paint] sections */
    paint_opts popts;
    serve_snap snap[SERVE_UNDO]; /* a ring: cur is the live state, undo/redo walk it */
    int cur, nundo, nredo;
    double *snap_levels[SERVE_UNDO]; /* (size nlum each) the look solved for that state */
    engine_result snap_res[SERVE_UNDO];
    double snap_ms[SERVE_UNDO];
    uint64_t snap_settings[SERVE_UNDO]; /* settings in force when it was solved */
    uint64_t settings;           /* bumped by every lock, mu and look change */
    paint_result stroke_res;     /* the latest stroke's */
    double *file_lux, *file_imp; /* (size m, n) the --targets file's targets */
    uint8_t *file_painted;       /* (size ncaches) */
    uint32_t file_npainted;
    double *base0;               /* (size m) light of the start look */
    double *lockl, *lockx;       /* (size m, nlum) locked luminaires' light and levels */
    double *lock;                /* (size nlum) locked level, or NAN when free */
    double *levels;              /* (size nlum) the current look (dimmer-quantised) */
    float *E, *err, *imp, *ey;   /* (size m, ncaches x 3) frame and probe inputs */
    float *row;                  /* (size 4*cap_w) one G-buffer row for probes */
    uint32_t cap_w, cap_h;       /* the largest view */
    double mu;
    engine_result res;           /* the latest solve's report */
    double res_ms, res_cpu_ms;   /* its wall clock and CPU time */
    double stroke_ms, stroke_cpu_ms; /* the latest stroke's painting (before the solve) */
    int stroke_relit;            /* 1: it read the relighting cache, not a G-buffer pass */
    int have_res;
    uint64_t gen, stamp;         /* look generation (frames cache on it), use counter */
    /* push */
    patch_slot *slots;
    push_chan *chans;
    push_engine pe;
    void *push_mem;              /* (size push_bytes(nlum)) */
    hal_mb link;
    hal_mb_lm lm;
    hal_mb_addr addr;
    int have_rack;
    char to[256];
    double *fade_from, *fade_to, *fade_cur, *pushed; /* (size nlum) */
    int have_pushed, fading, live;
    double fade_s;
    int64_t fade_t0;
    push_result pr;
    hal_clock clk;
    /* per-pixel direct light (--direct pixel) */
    rdir_ctx D;
    void *direct_mem;            /* (size direct_bytes) */
    size_t direct_bytes;
    int direct_on;
    rlt_ctx RL;                  /* the relighting cache over D (render/relight.h) */
    void *relight_mem;
    size_t relight_bytes;
    int relight_on;
    /* server */
    serve_frame frames[SERVE_FRAMES];
    serve_ws ws[SERVE_WS_MAX];
    char *ws_out;                /* (size SERVE_WS_PRE + ws_cap) one state message */
    size_t ws_cap;
    uint64_t msgs;               /* state messages broadcast */
    int hot_view, hot_mode;      /* the view last painted or fetched and the mode it was
                                    last fetched in (JPEG): rendered ahead */
    int prerender_armed, prerender_waits;
    int more_coming;             /* the stroke said another dab follows: no frame ahead */
    int shown_ok, shown_view, shown_mode; /* the image the renderer holds (rnd.rgb, lum) */
    uint64_t shown_gen;
    png_scratch png;
    serve_req reqs[SERVE_MAX_REQ];
    char token[129];
    size_t token_len;
    char looks[SERVE_PATH_MAX];
    void *lws_ctx;
    volatile sig_atomic_t *stop;
} serve;

/* ---- lp_serve_state.c ---- */
/* engine_opts.reserve for serve: one block, SERVE_BLOCK, of everything serve takes beyond
 * the engine (u is the serve_limits, may be NULL). Returns 1. */
#define SERVE_BLOCK "server"
int serve_reserve(const lpv_info *info, engine_resv *r, void *u);
/* Carve the reservation, open the renderer and painter. Returns 0 or an exit status
 * (message printed). */
int serve_state_open(serve *s, const double *start_levels);
/* Read the --targets file (NULL: none) as the fixed part of every solve; solves once when
 * it names any cache. Returns 0 or an exit status (message printed). */
int serve_read_targets(serve *s, const char *path);
void serve_state_close(serve *s);
/* Solve the current targets (file + strokes) with the locks and mu; s->levels, s->res. */
lux_status serve_solve(serve *s);
/* Paint one stroke (illum != 0: value is lux, else cd/m^2) in view vi, then solve.
 * Errors: LUX_EINVAL with a message in d (nothing changed). */
lux_status serve_stroke(serve *s, int vi, const paint_stroke *st, int illum,
                        const double col[3], lux_diag *d);
int serve_undo(serve *s);  /* 1 done, 0 nothing to undo */
int serve_redo(serve *s);
/* Replace the look (a loaded LOOK.ini): new start, strokes forgotten. */
void serve_set_look(serve *s, const double *levels);
/* Render view vi in mode into a frame encoded as fmt (cached by view, mode, format and
 * generation); NULL when every frame buffer is being sent (503) or on a renderer or
 * encoder error (d). The frame is held (refs + 1) for the caller (hold 0: not held, for
 * rendering ahead). *busy is set when every buffer is in use. */
serve_frame *serve_frame_get(serve *s, int vi, rnd_mode mode, serve_fmt fmt, int hold,
                             int *busy, lux_diag *d);
/* 1 when the JPEG frame of view vi in mode for the current look is made already. */
int serve_frame_ready(const serve *s, int vi, rnd_mode mode);
/* Wall clock and process CPU time (all threads), ms. */
double serve_now_ms(void);
double serve_cpu_ms(void);
/* Luminance, illuminance, surface and position at pixel (x, y) of view vi. */
typedef struct serve_probe {
    int hit;
    double L, E, pos[3], nrm[3];
    uint32_t cache;
} serve_probe;
lux_status serve_probe_at(serve *s, int vi, uint32_t x, uint32_t y, serve_probe *p,
                          lux_diag *d);
/* The size a view is served at: its own, or scaled down to fit --max-size. */
void serve_view_size(const serve *s, int vi, uint32_t *w, uint32_t *h);
/* Start a fade of the current look onto the racks over fade_s seconds. */
void serve_push_start(serve *s, double fade_s);
/* One fade tick (call at SERVE_TICK_HZ while s->fading); returns 1 when the fade ended
 * (s->pr holds the last frame's result, verified). */
int serve_push_tick(serve *s);

/* ---- lp_serve_jpeg.c ---- */
/* Bytes of the largest JPEG of a w x h image. */
size_t jpeg_encoded_max(uint32_t w, uint32_t h);
/* The compressor (once, at start-up: libjpeg allocates its own). Errors: LUX_EDEVICE. */
lux_status serve_jpeg_open(lux_diag *d);
void serve_jpeg_close(void);
/* Encode w x h 8-bit RGB (row 0 at the top) into out (size cap); *len its size.
 * Errors: LUX_ENOMEM (out too small), LUX_EDEVICE (libjpeg refused). */
lux_status serve_jpeg_encode(uint32_t w, uint32_t h, const uint8_t *rgb, uint8_t *out,
                             size_t cap, size_t *len, lux_diag *d);

/* ---- lp_serve_ws.c ---- */
/* A state message (event: what changed) owed to every WebSocket client; the lit frame of
 * the hot view is rendered ahead on the next turn of the loop. */
void serve_ws_broadcast(serve *s, const char *event);
/* The WebSocket side of the one callback (reasons LWS_CALLBACK_ESTABLISHED ... CLOSED);
 * slot is the connection's own pointer. */
int serve_ws_callback(serve *s, struct lws *wsi, int reason, serve_ws **slot, void *in,
                      size_t len);
/* Clients connected; 1 while any message is still owed. */
int serve_ws_count(const serve *s);
int serve_ws_owed(const serve *s);

/* ---- lp_serve_api.c ---- */
/* levels, report, undo/redo, live, generation and mu as JSON members (no braces). */
void serve_state_json(const serve *s, js_out *o);
/* Answer the request (r->status, r->out filled, or r->frame / the page). */
void serve_api(serve *s, serve_req *r);
/* The JSON answer of a finished push, for the requests waiting on it. */
void serve_api_push_done(serve *s, serve_req *r);

/* ---- lp_serve_http.c ---- */
/* The libwebsockets protocol table (one HTTP protocol) over serve s. */
const void *serve_http_protocols(serve *s);
/* Complete the requests waiting for the push that just ended. */
void serve_http_push_done(serve *s);
/* Query argument name of r into out (size cap): 1 when present. */
int serve_query(serve_req *r, const char *name, char *out, size_t cap);
/* r's answer: {"error": msg, "status": status}. */
void serve_error(serve_req *r, int status, const char *msg);
/* Constant-time comparison of a presented token with s->token: 1 when equal. */
int serve_token_ok(const serve *s, const char *t, size_t n);
/* 1 when the request on wsi presents the token (?token=, Authorization: Bearer, cookie). */
int serve_token_presented(serve *s, struct lws *wsi);

/* ---- lp_serve_page.c ---- */
extern const char lp_serve_page[];     /* the page, NUL-terminated */
size_t lp_serve_page_len(void);

#endif
