// The OLA backend of the DMX link (hal/ola.h): libola's OlaClient over a TCP connection to
// olad, driven by its own SelectServer. Each call issues one request and runs the event
// loop until its callback (or a timeout) ends it, so the C side sees plain blocking calls.
// C++ stays in this file; everything it hands back is a lux_status and a message.
extern "C" {
#include "ola.h"
}

#include <ola/DmxBuffer.h>
#include <ola/Logging.h>
#include <ola/client/OlaClient.h>
#include <ola/io/SelectServer.h>
#include <ola/network/IPV4Address.h>
#include <ola/network/SocketAddress.h>
#include <ola/network/TCPSocket.h>

#include <cstdio>
#include <cstring>
#include <new>
#include <string>
#include <vector>

namespace {

struct OlaLink {
    ola::io::SelectServer ss;
    ola::network::TCPSocket *sock = nullptr;
    ola::client::OlaClient *client = nullptr;
    ola::DmxBuffer buf;
    ola::network::IPV4SocketAddress where;
    uint32_t timeout_ms = 1000;
    bool lost = false;     // olad closed the connection (close_cb has run and freed itself)
    // Ours until it runs: OLA frees only the wrapper it puts around it when the client goes
    ola::SingleUseCallback0<void> *close_cb = nullptr;
    bool done = false;     // the request in flight was answered
    bool timed_out = false;
    std::string error;     // olad's answer when it failed
    // has_output: the universes olad reports with an output port
    std::vector<unsigned int> with_output;
};

OlaLink *link_of(hal_dmx *x) { return static_cast<OlaLink *>(x->self); }

void set_what(hal_dmx *x, const char *fmt, const char *a, const char *b = "")
{
    std::snprintf(x->what, sizeof x->what, fmt, a, b);
}

void drop(OlaLink *l)
{
    if (l->client != nullptr) {
        l->client->Stop();
        delete l->client;
        l->client = nullptr;
    }
    if (!l->lost)
        delete l->close_cb;
    l->close_cb = nullptr;
    if (l->sock != nullptr) {
        l->ss.RemoveReadDescriptor(l->sock);
        l->sock->Close();
        delete l->sock;
        l->sock = nullptr;
    }
}

void on_close(OlaLink *l)
{
    l->lost = true;
    l->ss.Terminate();
}

void on_timeout(OlaLink *l)
{
    l->timed_out = true;
    l->ss.Terminate();
}

// Run the loop until the request's callback sets done, olad goes away or time is up.
lux_status wait_answer(hal_dmx *x, const char *what)
{
    OlaLink *l = link_of(x);
    l->timed_out = false;
    ola::thread::timeout_id t =
        l->ss.RegisterSingleTimeout(l->timeout_ms, ola::NewSingleCallback(on_timeout, l));
    while (!l->done && !l->lost && !l->timed_out)
        l->ss.Run();
    if (!l->timed_out)
        l->ss.RemoveTimeout(t);
    if (l->lost) {
        set_what(x, "olad closed the connection during %s%s", what);
        drop(l);
        return LUX_EDEVICE;
    }
    if (!l->done) {
        set_what(x, "olad did not answer %s within the timeout%s", what);
        drop(l);
        return LUX_ETIMEOUT;
    }
    if (!l->error.empty()) {
        set_what(x, "olad refused %s: %s", what, l->error.c_str());
        return LUX_EDEVICE;
    }
    return LUX_OK;
}

void on_universes(OlaLink *l, const ola::client::Result &r,
                  const std::vector<ola::client::OlaUniverse> &us)
{
    l->done = true;
    l->error = r.Success() ? "" : r.Error();
    l->with_output.clear();
    for (const auto &u : us)
        if (u.OutputPortCount() > 0)
            l->with_output.push_back(u.Id());
    l->ss.Terminate();
}

void on_sent(OlaLink *l, const ola::client::Result &r)
{
    l->done = true;
    l->error = r.Success() ? "" : r.Error();
    l->ss.Terminate();
}

lux_status ola_connect(hal_dmx *x)
{
    OlaLink *l = link_of(x);
    if (l->client != nullptr)
        return LUX_OK;
    char where[64];
    std::snprintf(where, sizeof where, "%s", l->where.ToString().c_str());
    l->sock = ola::network::TCPSocket::Connect(l->where);
    if (l->sock == nullptr) {
        set_what(x, "cannot connect to olad at %s (is olad running?)%s", where);
        return LUX_EDEVICE;
    }
    l->sock->SetNoDelay();
    l->client = new (std::nothrow) ola::client::OlaClient(l->sock);
    l->lost = false;
    if (l->client == nullptr || !l->ss.AddReadDescriptor(l->sock) || !l->client->Setup()) {
        set_what(x, "cannot set up the OLA client for %s%s", where);
        drop(l);
        return LUX_EDEVICE;
    }
    l->close_cb = ola::NewSingleCallback(on_close, l);
    l->client->SetCloseHandler(l->close_cb);
    return LUX_OK;
}

void ola_close(hal_dmx *x) { drop(link_of(x)); }

lux_status ola_has_output(hal_dmx *x, uint32_t u, int *yes)
{
    OlaLink *l = link_of(x);
    *yes = 0;
    lux_status s = ola_connect(x);
    if (s != LUX_OK)
        return s;
    l->done = false;
    l->client->FetchUniverseList(ola::NewSingleCallback(on_universes, l));
    if ((s = wait_answer(x, "the universe list")) != LUX_OK)
        return s;
    for (unsigned int id : l->with_output)
        *yes |= id == u;
    return LUX_OK;
}

lux_status ola_send(hal_dmx *x, uint32_t u, const uint8_t *slots)
{
    OlaLink *l = link_of(x);
    lux_status s = ola_connect(x);
    if (s != LUX_OK)
        return s;
    l->buf.Set(slots, HAL_DMX_SLOTS);
    l->done = false;
    ola::client::SendDMXArgs args(ola::NewSingleCallback(on_sent, l));
    l->client->SendDMX(u, l->buf, args);
    char what[48];
    std::snprintf(what, sizeof what, "the frame for universe %u", u);
    return wait_answer(x, what);
}

void on_dmx(OlaLink *l, uint8_t *out, const ola::client::Result &r,
            const ola::client::DMXMetadata &, const ola::DmxBuffer &data)
{
    l->done = true;
    l->error = r.Success() ? "" : r.Error();
    unsigned int n = HAL_DMX_SLOTS;
    std::memset(out, 0, HAL_DMX_SLOTS);
    if (r.Success())
        data.Get(out, &n);
    l->ss.Terminate();
}

lux_status ola_read(hal_dmx *x, uint32_t u, uint8_t *slots)
{
    OlaLink *l = link_of(x);
    lux_status s = ola_connect(x);
    if (s != LUX_OK)
        return s;
    l->done = false;
    l->client->FetchDMX(u, ola::NewSingleCallback(on_dmx, l, slots));
    char what[48];
    std::snprintf(what, sizeof what, "the read of universe %u", u);
    return wait_answer(x, what);
}

void ola_destroy(hal_dmx *x)
{
    OlaLink *l = link_of(x);
    if (l == nullptr)
        return;
    drop(l);
    delete l;
    x->self = nullptr;
}

const hal_dmx_ops ola_ops = {ola_connect, ola_close, ola_has_output, ola_send, ola_read,
                             ola_destroy};

} // namespace

extern "C" lux_status hal_ola_open(hal_dmx *x, const hal_dmx_addr *a, uint32_t timeout_ms,
                                   lux_diag *d)
{
    x->ops = nullptr;
    x->self = nullptr;
    x->what[0] = '\0';
    // libola logs to stderr by default; library code does not print
    ola::InitLogging(ola::OLA_LOG_NONE, ola::OLA_LOG_NULL);
    ola::network::IPV4Address ip;
    if (!ola::network::IPV4Address::FromString(a->host, &ip))
        return lux_diag_set(d, LUX_EDEVICE, 0, nullptr, "OLA host '%s' is not an IPv4 address",
                            a->host);
    OlaLink *l = new (std::nothrow) OlaLink;
    if (l == nullptr)
        return lux_diag_set(d, LUX_EDEVICE, 0, nullptr, "out of memory for the OLA client");
    l->where = ola::network::IPV4SocketAddress(ip, static_cast<uint16_t>(a->port));
    l->timeout_ms = timeout_ms ? timeout_ms : 1000;
    l->buf.Blackout(); // sized to a whole universe now, not on the first frame
    x->self = l;
    x->ops = &ola_ops;
    return LUX_OK;
}
