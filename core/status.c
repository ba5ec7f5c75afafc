/* Status descriptions and the status -> exit code map. */
#include "status.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

lux_status lux_diag_set(lux_diag *d, lux_status s, int line, const char *section,
                        const char *fmt, ...)
{
    if (d == NULL)
        return s;
    d->line = line;
    snprintf(d->section, sizeof d->section, "%s", section ? section : "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(d->msg, sizeof d->msg, fmt, ap);
    va_end(ap);
    return s;
}

const char *lux_strerror(lux_status s)
{
    switch (s) {
    case LUX_OK: return "success";
    case LUX_EINVAL: return "invalid value";
    case LUX_EFORMAT: return "malformed input";
    case LUX_ENOENT: return "no such file";
    case LUX_ERANGE: return "index or count out of range";
    case LUX_ECRC: return "checksum mismatch";
    case LUX_ENOMEM: return "out of arena memory";
    case LUX_EBUDGET: return "memory budget too small";
    case LUX_ENOCONV: return "did not converge within the iteration cap";
    case LUX_EIO: return "input/output error";
    case LUX_EDEVICE: return "device error";
    case LUX_ETIMEOUT: return "device timed out";
    case LUX_ESEALED: return "allocation after start-up";
    case LUX_EINTR: return "interrupted";
    case LUX_EINFEAS: return "the constraints cannot all hold";
    case LUX_STATUS_COUNT: break;
    }
    return "unknown status";
}

int lux_exit_code(lux_status s)
{
    switch (s) {
    case LUX_OK: return LUX_EXIT_OK;
    case LUX_EINVAL: case LUX_EFORMAT: case LUX_ENOENT: case LUX_ERANGE: case LUX_ECRC:
        return LUX_EXIT_INPUT;
    case LUX_EIO: case LUX_EDEVICE: case LUX_ETIMEOUT: case LUX_EINTR:
        return LUX_EXIT_DEVICE;
    case LUX_ENOMEM: case LUX_EBUDGET: case LUX_ENOCONV: case LUX_ESEALED: case LUX_EINFEAS:
    case LUX_STATUS_COUNT:
        break;
    }
    return LUX_EXIT_BUDGET;
}
