/* serve's HTTP side over libwebsockets: every path through one callback (the WebSocket
 * upgrade on /ws included: its token is checked here, its traffic is lp_serve_ws.c's).
 * A request takes one of SERVE_MAX_REQ slots (its body and answer buffers are the
 * arena's) from its headers to the last byte of its answer; the token is checked before
 * anything else; answers go out in SERVE_CHUNK pieces as the socket drains, so a slow
 * reader holds only its own slot. */
#include "lp_serve.h"

#include <libwebsockets.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct pss {
    serve_req *r;
    serve_ws *w; /* a WebSocket connection's slot */
} pss;

static lws_sorted_usec_list_t tick_sul; /* the push fade's tick */
static int tick_armed;
static serve *tick_serve;
static unsigned char sendbuf[LWS_PRE + SERVE_CHUNK];

int serve_token_ok(const serve *s, const char *t, size_t n)
{
    /* time depends on the real token's length only, never on where they differ */
    unsigned diff = (unsigned)(n != s->token_len);
    for (size_t i = 0; i < s->token_len; i++)
        diff |= (unsigned)((unsigned char)s->token[i] ^ (unsigned char)(i < n ? t[i] : 0));
    return diff == 0;
}

static serve_req *take(serve *s, struct lws *wsi)
{
    for (int q = 0; q < SERVE_MAX_REQ; q++) {
        serve_req *r = &s->reqs[q];
        if (r->used)
            continue;
        char *body = r->body, *out = r->out;
        size_t cap = r->out_cap;
        memset(r, 0, sizeof *r);
        r->body = body, r->out = out, r->out_cap = cap;
        r->used = 1;
        r->wsi = wsi;
        return r;
    }
    return NULL;
}

static void release(serve_req *r)
{
    if (r == NULL || !r->used)
        return;
    if (r->frame != NULL)
        r->frame->refs--;
    r->frame = NULL;
    r->used = 0;
    r->wsi = NULL;
}

/* The token the request presents: ?token=, Authorization: Bearer, or the lp_token cookie. */
int serve_token_presented(serve *s, struct lws *wsi)
{
    char buf[512];
    const char *t = lws_get_urlarg_by_name(wsi, "token=", buf, (int)sizeof buf);
    if (t != NULL)
        return serve_token_ok(s, t, strlen(t));
    int n = lws_hdr_copy(wsi, buf, (int)sizeof buf, WSI_TOKEN_HTTP_AUTHORIZATION);
    if (n > 7 && strncmp(buf, "Bearer ", 7) == 0)
        return serve_token_ok(s, buf + 7, strlen(buf + 7));
    n = lws_hdr_copy(wsi, buf, (int)sizeof buf, WSI_TOKEN_HTTP_COOKIE);
    for (char *c = n > 0 ? buf : NULL; c != NULL; c = strchr(c, ';')) {
        while (*c == ';' || *c == ' ')
            c++;
        if (strncmp(c, "lp_token=", 9) == 0) {
            char *v = c + 9, *end = strchr(v, ';');
            size_t len = end ? (size_t)(end - v) : strlen(v);
            return serve_token_ok(s, v, len);
        }
    }
    return 0;
}

int serve_query(serve_req *r, const char *name, char *out, size_t cap)
{
    char key[40], buf[256];
    snprintf(key, sizeof key, "%s=", name);
    const char *v = lws_get_urlarg_by_name(r->wsi, key, buf, (int)sizeof buf);
    if (v == NULL)
        return 0;
    snprintf(out, cap, "%s", v);
    return 1;
}

void serve_error(serve_req *r, int status, const char *msg)
{
    js_out o;
    jo_init(&o, r->out, r->out_cap);
    jo_raw(&o, "{\"error\":");
    jo_str(&o, msg);
    jo_raw(&o, ",\"status\":%d}\n", status);
    r->status = status;
    r->ctype = "application/json";
    r->send = (const uint8_t *)r->out;
    r->send_len = o.len;
}

/* Ready to answer: the writable callback sends headers, then the body. */
static void ready(serve_req *r)
{
    lws_callback_on_writable(r->wsi);
}

static void arm_tick(serve *s);

/* What a POST answered 200 changed, for the WebSocket message (NULL: nothing; a push
 * tells when its last frame is confirmed). */
static const char *changed(const serve_req *r)
{
    static const char *const ev[] = {"/api/stroke", "stroke", "/api/undo", "undo",
                                     "/api/redo", "redo", "/api/lock", "lock",
                                     "/api/mu", "mu", "/api/look/load", "look",
                                     "/api/live", "live", NULL};
    if (!r->post || r->status != 200)
        return NULL;
    for (int k = 0; ev[k] != NULL; k += 2)
        if (strcmp(ev[k], r->path) == 0)
            return ev[k + 1];
    return NULL;
}

static void dispatch(serve *s, serve_req *r)
{
    /* the work below (a solve, a frame) is ours, not the client's slowness: no
       libwebsockets timeout may expire on this request while it runs */
    lws_set_timeout(r->wsi, NO_PENDING_TIMEOUT, 0);
    r->dispatched = 1;
    serve_api(s, r);
    const char *ev = changed(r);
    if (ev != NULL)
        serve_ws_broadcast(s, ev);
    if (s->fading)
        arm_tick(s);
    if (!r->waiting_push)
        ready(r);
}

static void on_tick(lws_sorted_usec_list_t *sul)
{
    (void)sul;
    serve *s = tick_serve;
    tick_armed = 0;
    if (serve_push_tick(s))
        serve_http_push_done(s);
    if (s->fading)
        arm_tick(s);
}

static void arm_tick(serve *s)
{
    if (tick_armed)
        return;
    tick_serve = s;
    tick_armed = 1;
    lws_sul_schedule((struct lws_context *)s->lws_ctx, 0, &tick_sul, on_tick,
                     (lws_usec_t)(1e6 / SERVE_TICK_HZ));
}

void serve_http_push_done(serve *s)
{
    for (int q = 0; q < SERVE_MAX_REQ; q++) {
        serve_req *r = &s->reqs[q];
        if (r->used && r->waiting_push) {
            r->waiting_push = 0;
            serve_api_push_done(s, r);
            ready(r);
        }
    }
    serve_ws_broadcast(s, "push");
}

static int write_headers(struct lws *wsi, serve *s, serve_req *r)
{
    unsigned char hb[LWS_PRE + 1024], *start = hb + LWS_PRE, *p = start,
                                       *end = hb + sizeof hb - 1;
    if (lws_add_http_common_headers(wsi, (unsigned)r->status, r->ctype, r->send_len, &p, end))
        return -1;
    static const char nocache[] = "no-store";
    if (lws_add_http_header_by_name(wsi, (const unsigned char *)"cache-control:",
                                    (const unsigned char *)nocache, (int)strlen(nocache), &p,
                                    end))
        return -1;
    if (r->set_cookie) { /* the page keeps the token in a cookie for its next loads */
        char c[200];
        int n = snprintf(c, sizeof c, "lp_token=%s; Path=/; HttpOnly; SameSite=Strict",
                         s->token);
        if (lws_add_http_header_by_name(wsi, (const unsigned char *)"set-cookie:",
                                        (const unsigned char *)c, n, &p, end))
            return -1;
    }
    if (r->close_after &&
        lws_add_http_header_by_name(wsi, (const unsigned char *)"connection:",
                                    (const unsigned char *)"close", 5, &p, end))
        return -1;
    if (r->frame != NULL) { /* which look it shows, and what making it took */
        char g[32];
        int n = snprintf(g, sizeof g, "%llu", (unsigned long long)r->frame_gen);
        if (lws_add_http_header_by_name(wsi, (const unsigned char *)"x-lux-generation:",
                                        (const unsigned char *)g, n, &p, end) ||
            lws_add_http_header_by_name(wsi, (const unsigned char *)"server-timing:",
                                        (const unsigned char *)r->timing,
                                        (int)strlen(r->timing), &p, end))
            return -1;
    }
    return lws_finalize_write_http_header(wsi, start, &p, end) ? -1 : 0;
}

static int writable(struct lws *wsi, serve *s, pss *ps, serve_req *r)
{
    if (r == NULL || !r->used || r->waiting_push)
        return 0;
    if (!r->headers_done) {
        if (write_headers(wsi, s, r) != 0)
            return -1;
        r->headers_done = 1;
        lws_callback_on_writable(wsi);
        return 0;
    }
    size_t left = r->send_len - r->sent, n = left < SERVE_CHUNK ? left : SERVE_CHUNK;
    int final = n == left;
    memcpy(sendbuf + LWS_PRE, r->send + r->sent, n);
    if (lws_write(wsi, sendbuf + LWS_PRE, n, final ? LWS_WRITE_HTTP_FINAL : LWS_WRITE_HTTP) <
        (int)n)
        return -1;
    r->sent += n;
    if (!final) {
        lws_callback_on_writable(wsi);
        return 0;
    }
    int close_after = r->close_after;
    release(r);
    ps->r = NULL; /* before the transaction ends: lws may free or reset ps there */
    if (close_after)
        return -1;
    return lws_http_transaction_completed(wsi) ? -1 : 0;
}

/* Headers are in: method, path, token, body size. */
static int on_http(struct lws *wsi, serve *s, pss *ps, const char *path)
{
    serve_req *r = take(s, wsi);
    if (r == NULL) {
        lws_return_http_status(wsi, HTTP_STATUS_SERVICE_UNAVAILABLE,
                               "every request slot is busy; try again");
        return -1;
    }
    ps->r = r;
    snprintf(r->path, sizeof r->path, "%s", path);
    r->post = lws_hdr_total_length(wsi, WSI_TOKEN_POST_URI) > 0;
    int get = lws_hdr_total_length(wsi, WSI_TOKEN_GET_URI) > 0;
    char cl[32] = "";
    long len = -1;
    if (lws_hdr_copy(wsi, cl, (int)sizeof cl, WSI_TOKEN_HTTP_CONTENT_LENGTH) > 0)
        len = strtol(cl, NULL, 10);
    /* a POST without Content-Length has no body (libwebsockets 4.1 closes the connection
       on a chunked request body) */
    int body_pending = r->post && len > 0;
    r->close_after = body_pending; /* until the body is read, the stream is not reusable */
    if (!r->post && !get) {
        serve_error(r, 405, "only GET and POST are served");
    } else if (strlen(path) >= sizeof r->path) {
        serve_error(r, 404, "no such path");
    } else if (!serve_token_presented(s, wsi)) {
        serve_error(r, 401, "missing or wrong access token: open the URL serve printed at "
                            "start, or send ?token=, a cookie or Authorization: Bearer");
    } else if (r->post && len > SERVE_BODY_MAX) {
        serve_error(r, 413, "request body larger than " SERVE_STR(SERVE_BODY_MAX) " bytes");
    } else if (body_pending) {
        r->close_after = 0;
        return 0; /* wait for the body */
    } else {
        dispatch(s, r);
        return 0;
    }
    r->refused = 1; /* answered from the headers: a body still arriving is read and dropped */
    ready(r);
    return 0;
}

/* The WebSocket handshake: /ws only, the token exactly as for HTTP, a free slot. >0: refused
 * with an HTTP answer sent (lws ends the connection). */
static int confirm_upgrade(struct lws *wsi, serve *s)
{
    char path[16] = "";
    lws_hdr_copy(wsi, path, (int)sizeof path, WSI_TOKEN_GET_URI);
    int status = 0;
    const char *msg = NULL;
    if (strcmp(path, "/ws") != 0)
        status = 404, msg = "WebSocket is served on /ws only";
    else if (!serve_token_presented(s, wsi))
        status = 401, msg = "missing or wrong access token";
    else if (serve_ws_count(s) >= SERVE_WS_MAX)
        status = 503, msg = "every WebSocket slot (" SERVE_STR(SERVE_WS_MAX) ") is taken";
    if (status == 0)
        return 0;
    lws_return_http_status(wsi, (unsigned)status, msg);
    return 1;
}

static int callback(struct lws *wsi, enum lws_callback_reasons reason, void *user, void *in,
                    size_t len)
{
    pss *ps = user;
    struct lws_context *ctx = lws_get_context(wsi);
    serve *s = ctx ? lws_context_user(ctx) : NULL;
    switch (reason) {
    case LWS_CALLBACK_HTTP_CONFIRM_UPGRADE:
        return confirm_upgrade(wsi, s);
    case LWS_CALLBACK_ESTABLISHED:
    case LWS_CALLBACK_RECEIVE:
    case LWS_CALLBACK_SERVER_WRITEABLE:
    case LWS_CALLBACK_CLOSED:
        return ps == NULL ? -1 : serve_ws_callback(s, wsi, (int)reason, &ps->w, in, len);
    case LWS_CALLBACK_HTTP:
        return on_http(wsi, s, ps, (const char *)in);
    case LWS_CALLBACK_HTTP_BODY: {
        serve_req *r = ps->r;
        if (r == NULL || r->wsi != wsi)
            return -1;
        if (r->refused || r->dispatched || len == 0) { /* lws may report an empty body */
            return 0;
        } else if (len > SERVE_BODY_MAX - r->body_len) {
            r->too_big = 1;
        } else {
            memcpy(r->body + r->body_len, in, len);
            r->body_len += len;
        }
        return 0;
    }
    case LWS_CALLBACK_HTTP_BODY_COMPLETION: {
        serve_req *r = ps->r;
        if (r == NULL || r->wsi != wsi)
            return -1;
        if (r->refused || r->dispatched) /* answered already (no body was announced) */
            return 0;
        r->close_after = r->close_after || r->too_big;
        r->body[r->body_len] = '\0';
        if (r->too_big) {
            serve_error(r, 413, "request body larger than " SERVE_STR(SERVE_BODY_MAX) " bytes");
            ready(r);
        } else {
            dispatch(s, r);
        }
        return 0;
    }
    case LWS_CALLBACK_HTTP_WRITEABLE: {
        serve_req *r = ps != NULL && ps->r != NULL && ps->r->wsi == wsi ? ps->r : NULL;
        return writable(wsi, s, ps, r);
    }
    case LWS_CALLBACK_CLOSED_HTTP:
    case LWS_CALLBACK_HTTP_DROP_PROTOCOL:
        if (ps != NULL && ps->r != NULL && ps->r->wsi == wsi)
            release(ps->r);
        if (ps != NULL)
            ps->r = NULL;
        return 0;
    default:
        break;
    }
    return lws_callback_http_dummy(wsi, reason, user, in, len);
}

/* A WebSocket client may ask for the subprotocol "luxpaint" or none; both land here (a
 * client's message is bounded by lp_serve_ws.c whatever the receive buffer). */
static const struct lws_protocols protocols[] = {
    {"http", callback, sizeof(pss), 0, 0, NULL, 0},
    {"luxpaint", callback, sizeof(pss), SERVE_WS_IN_MAX, 1, NULL, SERVE_CHUNK},
    {NULL, NULL, 0, 0, 0, NULL, 0},
};

const void *serve_http_protocols(serve *s)
{
    (void)s;
    return protocols;
}
