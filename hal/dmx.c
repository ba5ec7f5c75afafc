/* DMX output addresses: see dmx.h. */
#include "dmx.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int hal_dmx_is_addr(const char *s) { return s != NULL && strncmp(s, "ola:", 4) == 0; }

/* "U[,U...]" into a: numbers 1..4294967294, no repeats. */
static lux_status parse_universes(const char *s, hal_dmx_addr *a, lux_diag *d)
{
    a->nuniverses = 0;
    while (1) {
        char *end;
        if (*s < '0' || *s > '9')
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "expected a universe number at '%.16s'",
                                s);
        unsigned long long u = strtoull(s, &end, 10);
        if (u < 1 || u > 4294967294ull)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "universe %llu is not in 1..4294967294",
                                u);
        if (a->nuniverses == HAL_DMX_MAX_UNIVERSES)
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "more than %d universes",
                                HAL_DMX_MAX_UNIVERSES);
        for (uint32_t i = 0; i < a->nuniverses; i++)
            if (a->universes[i] == u)
                return lux_diag_set(d, LUX_EINVAL, 0, NULL, "universe %llu listed twice", u);
        a->universes[a->nuniverses++] = (uint32_t)u;
        if (*end == '\0')
            return LUX_OK;
        if (*end != ',')
            return lux_diag_set(d, LUX_EINVAL, 0, NULL, "expected ',' or the end at '%.16s'",
                                end);
        s = end + 1;
    }
}

lux_status hal_dmx_parse_addr(const char *s, hal_dmx_addr *a, lux_diag *d)
{
    memset(a, 0, sizeof *a);
    if (!hal_dmx_is_addr(s))
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "'%.32s' is not ola:U[,U...] or "
                            "ola://HOST:PORT/U", s ? s : "");
    if (strncmp(s, "ola://", 6) != 0) {
        snprintf(a->host, sizeof a->host, "127.0.0.1");
        a->port = HAL_OLA_DEFAULT_PORT;
        return parse_universes(s + 4, a, d);
    }
    const char *h = s + 6, *colon = strchr(h, ':'), *slash = colon ? strchr(colon, '/') : NULL;
    if (colon == NULL || slash == NULL || colon == h || (size_t)(colon - h) >= sizeof a->host)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "'%.48s': expected ola://HOST:PORT/U", s);
    memcpy(a->host, h, (size_t)(colon - h));
    char *end;
    long port = strtol(colon + 1, &end, 10);
    if (end != slash || port < 1 || port > 65535)
        return lux_diag_set(d, LUX_EINVAL, 0, NULL, "'%.48s': port is not in 1..65535", s);
    a->port = (int)port;
    return parse_universes(slash + 1, a, d);
}

void hal_dmx_format_addr(const hal_dmx_addr *a, char *buf, size_t cap)
{
    int k = snprintf(buf, cap, "ola://%s:%d/", a->host, a->port);
    for (uint32_t i = 0; i < a->nuniverses && k > 0 && (size_t)k < cap; i++)
        k += snprintf(buf + k, cap - (size_t)k, "%s%u", i ? "," : "", a->universes[i]);
}
