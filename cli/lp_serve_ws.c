/* serve's WebSocket channel (/ws, on the same libwebsockets server and port as HTTP). The
 * handshake needs the token exactly as an HTTP request does (lp_serve_http.c refuses it
 * with 401 before the upgrade). At most SERVE_WS_MAX clients.
 *
 * Server to client: after every change of state (stroke, undo, redo, lock, mu, look load,
 * push, live, stop) every client is owed one text message, a JSON object:
 *   {"event": "stroke", "message": N, "levels": {...}, "report": {...}, "undo": U,
 *    "redo": R, "live": B, "generation": G, "mu": M, "frames": {"VIEW": G, ...},
 *    "timing": {"stroke_ms": ..., "stroke_cpu_ms": ..., "solve_ms": ..., "solve_cpu_ms": ...,
 *               "stroke_relit": 0|1 (the stroke read the relighting cache, no GL pass)}}
 * frames gives each view's frame sequence number: GET /api/frame?view=VIEW answers the
 * frame of that generation (x-lux-generation). The message is made when the client's
 * socket can take it, from the state at that moment, so a slow client's owed messages
 * coalesce into one (its "message" numbers jump) and it holds nothing of anyone else's.
 * On connecting, a client gets the current state (event "hello").
 * Client to server: a JSON object of at most SERVE_WS_IN_MAX bytes asks for the state
 * again (event "hello"); a longer message is closed with 1009, binary with 1003, text
 * that is not a JSON object with 1007.
 * Rendering ahead: after a change the JPEG frame of the view last painted or fetched, in
 * the mode last fetched (lit at first), is made on the next turn of the loop, so the page's request for it finds it made (not
 * after a stroke that says "more": true, the page's dab with another queued behind it). */
#include "lp_serve.h"

#include <libwebsockets.h>
#include <stdio.h>
#include <string.h>

_Static_assert(SERVE_WS_PRE >= LWS_PRE, "SERVE_WS_PRE must hold libwebsockets' LWS_PRE");

static lws_sorted_usec_list_t ahead_sul;
static serve *ahead_serve;

int serve_ws_count(const serve *s)
{
    int n = 0;
    for (int k = 0; k < SERVE_WS_MAX; k++)
        n += s->ws[k].used;
    return n;
}

int serve_ws_owed(const serve *s)
{
    for (int k = 0; k < SERVE_WS_MAX; k++)
        if (s->ws[k].used && s->ws[k].pending)
            return 1;
    return 0;
}

/* 1 while an answer or a state message is still to be written: those go first. */
static int writes_owed(const serve *s)
{
    for (int q = 0; q < SERVE_MAX_REQ; q++) {
        const serve_req *r = &s->reqs[q];
        if (r->used && r->dispatched && !r->waiting_push && r->frame == NULL)
            return 1; /* an answer to write */
        if (r->used && !r->dispatched && !r->refused)
            return 1; /* a request arriving (the next dab): serve it first */
    }
    return serve_ws_owed(s);
}

static void render_ahead(lws_sorted_usec_list_t *sul)
{
    serve *s = ahead_serve;
    /* wait for the writes, 1 ms at a time, but not for a client that does not read */
    if (writes_owed(s) && ++s->prerender_waits < SERVE_AHEAD_WAITS) {
        lws_sul_schedule((struct lws_context *)s->lws_ctx, 0, sul, render_ahead, 1000);
        return;
    }
    s->prerender_armed = 0;
    s->prerender_waits = 0;
    rnd_mode mode = (rnd_mode)s->hot_mode;
    if (*s->stop || serve_frame_ready(s, s->hot_view, mode))
        return;
    int busy = 0;
    lux_diag d = {0};
    /* not held: cached for the request that comes; an error shows when it is asked for */
    serve_frame_get(s, s->hot_view, mode, SERVE_JPEG, 0, &busy, &d);
}

void serve_ws_broadcast(serve *s, const char *event)
{
    s->msgs++;
    for (int k = 0; k < SERVE_WS_MAX; k++) {
        serve_ws *w = &s->ws[k];
        if (!w->used)
            continue;
        w->pending = 1;
        w->event = event;
        lws_callback_on_writable(w->wsi);
    }
    int ahead = strcmp(event, "stop") != 0 && !s->more_coming;
    s->more_coming = 0;
    if (ahead && !s->prerender_armed && s->lws_ctx != NULL) {
        ahead_serve = s;
        s->prerender_armed = 1;
        /* 1 ms: the answers and messages go out first */
        lws_sul_schedule((struct lws_context *)s->lws_ctx, 0, &ahead_sul, render_ahead, 1000);
    }
}

static size_t compose(serve *s, serve_ws *w)
{
    char *buf = s->ws_out + SERVE_WS_PRE;
    js_out o;
    jo_init(&o, buf, s->ws_cap);
    jo_raw(&o, "{\"event\":");
    jo_str(&o, w->event);
    jo_raw(&o, ",\"message\":%llu,", (unsigned long long)s->msgs);
    serve_state_json(s, &o);
    jo_raw(&o, ",\"frames\":{");
    const lux_venue *v = &s->e.venue;
    for (uint32_t k = 0; k < v->nviews; k++) {
        jo_raw(&o, k ? "," : "");
        jo_str(&o, v->views[k].name);
        jo_raw(&o, ":%llu", (unsigned long long)s->gen);
    }
    jo_raw(&o, "},\"hot_view\":");
    jo_str(&o, v->views[s->hot_view].name);
    jo_raw(&o, ",\"timing\":{\"stroke_ms\":%.2f,\"stroke_cpu_ms\":%.2f,\"solve_ms\":%.2f,"
               "\"solve_cpu_ms\":%.2f,\"stroke_relit\":%d}}",
           s->stroke_ms, s->stroke_cpu_ms, s->res_ms, s->res_cpu_ms, s->stroke_relit);
    if (o.over) { /* cannot happen: sized as the largest API answer */
        jo_init(&o, buf, s->ws_cap);
        jo_raw(&o, "{\"event\":\"error\",\"error\":\"state message larger than its buffer\"}");
    }
    return o.len;
}

static int refuse(struct lws *wsi, enum lws_close_status code, const char *why)
{
    lws_close_reason(wsi, code, (unsigned char *)(uintptr_t)why, strlen(why));
    return -1;
}

static int receive(serve_ws *w, struct lws *wsi, const void *in, size_t len)
{
    if (lws_is_first_fragment(wsi))
        w->in_len = 0;
    if (lws_frame_is_binary(wsi))
        return refuse(wsi, LWS_CLOSE_STATUS_UNACCEPTABLE_OPCODE, "binary messages are not read");
    if (len > SERVE_WS_IN_MAX - w->in_len)
        return refuse(wsi, LWS_CLOSE_STATUS_MESSAGE_TOO_LARGE,
                      "messages are at most " SERVE_STR(SERVE_WS_IN_MAX) " bytes");
    memcpy(w->in + w->in_len, in, len);
    w->in_len += len;
    if (!lws_is_final_fragment(wsi))
        return 0;
    w->in[w->in_len] = '\0';
    js_obj ob;
    char err[120];
    if (js_parse(w->in, w->in_len, &ob, err, sizeof err) != 0)
        return refuse(wsi, LWS_CLOSE_STATUS_INVALID_PAYLOAD, "not a JSON object");
    w->in_len = 0;
    w->pending = 1;
    w->event = "hello";
    lws_callback_on_writable(wsi);
    return 0;
}

int serve_ws_callback(serve *s, struct lws *wsi, int reason, serve_ws **slot, void *in,
                      size_t len)
{
    serve_ws *w = *slot;
    switch (reason) {
    case LWS_CALLBACK_ESTABLISHED:
        for (int k = 0; k < SERVE_WS_MAX && w == NULL; k++)
            if (!s->ws[k].used)
                w = &s->ws[k];
        if (w == NULL) /* the handshake counted slots: cannot happen */
            return -1;
        memset(w, 0, sizeof *w);
        w->used = 1;
        w->wsi = wsi;
        w->pending = 1;
        w->event = "hello";
        *slot = w;
        lws_callback_on_writable(wsi);
        return 0;
    case LWS_CALLBACK_RECEIVE:
        return w == NULL ? -1 : receive(w, wsi, in, len);
    case LWS_CALLBACK_SERVER_WRITEABLE: {
        if (w == NULL || !w->pending)
            return 0;
        size_t n = compose(s, w);
        unsigned char *p = (unsigned char *)s->ws_out + SERVE_WS_PRE;
        if (lws_write(wsi, p, n, LWS_WRITE_TEXT) < (int)n)
            return -1;
        w->pending = 0;
        w->sent++;
        return 0;
    }
    case LWS_CALLBACK_CLOSED:
        if (w != NULL)
            w->used = 0, w->wsi = NULL;
        *slot = NULL;
        return 0;
    default:
        return 0;
    }
}
