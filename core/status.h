/* Status codes shared by every luxpaint module.
 * Library code returns a lux_status and never prints, exits or aborts; the CLI maps a
 * status to an exit code (lux_exit_code) and a message (lux_strerror). */
#ifndef LUX_STATUS_H
#define LUX_STATUS_H

typedef enum lux_status {
    LUX_OK = 0,
    LUX_EINVAL,     /* bad argument or bad input value (exit 2) */
    LUX_EFORMAT,    /* malformed file contents (exit 2) */
    LUX_ENOENT,     /* file not found (exit 2) */
    LUX_ERANGE,     /* index or count out of its bounds (exit 2) */
    LUX_ECRC,       /* checksum mismatch (exit 2) */
    LUX_ENOMEM,     /* arena or budget exhausted (exit 4) */
    LUX_EBUDGET,    /* the configured memory budget is too small (exit 4) */
    LUX_ENOCONV,    /* iteration cap reached; best result returned (exit 4) */
    LUX_EIO,        /* disk or read/write failure (exit 3) */
    LUX_EDEVICE,    /* device failure: Modbus peer, connection (exit 3) */
    LUX_ETIMEOUT,   /* device did not answer in time (exit 3) */
    LUX_ESEALED,    /* allocation attempted after start-up (programmer error, exit 4) */
    LUX_EINTR,      /* interrupted by the user (exit 3) */
    LUX_EINFEAS,    /* constraints cannot all hold; best result returned (exit 4) */
    LUX_STATUS_COUNT
} lux_status;

/* The process exit statuses of DESIGN.md. */
enum {
    LUX_EXIT_OK = 0,
    LUX_EXIT_USAGE = 1,
    LUX_EXIT_INPUT = 2,
    LUX_EXIT_DEVICE = 3,
    LUX_EXIT_BUDGET = 4
};

/* Where a problem in an input was found, for the CLI's one-line error message:
 * "FILE:LINE: msg" when line > 0, "FILE: section NAME: msg" when section is set. */
typedef struct lux_diag {
    int line;           /* 1-based line in a text file, 0 when not applicable */
    char section[64];   /* section or part of a binary file, "" when not applicable */
    char msg[256];      /* what is wrong */
} lux_diag;

/* printf-style: fill d (which may be NULL) and return s, so callers can
 * "return lux_diag_set(d, LUX_EFORMAT, line, NULL, "...", ...);". */
lux_status lux_diag_set(lux_diag *d, lux_status s, int line, const char *section,
                        const char *fmt, ...) __attribute__((format(printf, 5, 6)));

/* A short, static, human-readable description of s; never NULL. */
const char *lux_strerror(lux_status s);

/* The exit status of DESIGN.md that a command failing with s should return. */
int lux_exit_code(lux_status s);

#endif
