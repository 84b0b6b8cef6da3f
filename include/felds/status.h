/* felds — status codes and the error record every fallible call fills.
 *
 * Library functions return FELDS_OK (0) or a negative status and never print, exit or
 * abort. Functions that can fail for reasons a user must read take a `struct felds_error *`
 * (which may be NULL) and fill it: the status, a message, and where known the source file,
 * its line and the key at fault. The record is caller-owned plain data; nothing to free.
 */
#ifndef FELDS_STATUS_H
#define FELDS_STATUS_H

#include "felds/export.h"

#include <stddef.h>

FELDS_BEGIN_DECLS

/* X(name, value, is_input_error, description) */
#define FELDS_STATUS_LIST(X)                                                                       \
    X(FELDS_OK, 0, 0, "success")                                                                   \
    X(FELDS_ERR_NOMEM, -1, 0, "out of memory")                                                     \
    X(FELDS_ERR_IO, -2, 0, "input/output error")                                                   \
    X(FELDS_ERR_NOFILE, -3, 1, "cannot open input file")                                           \
    X(FELDS_ERR_SYNTAX, -4, 1, "syntax error")                                                     \
    X(FELDS_ERR_UNKNOWN_KEY, -5, 1, "unknown key")                                                 \
    X(FELDS_ERR_TYPE, -6, 1, "wrong type")                                                         \
    X(FELDS_ERR_UNIT, -7, 1, "wrong or unknown unit")                                              \
    X(FELDS_ERR_MISSING, -8, 1, "missing required value")                                          \
    X(FELDS_ERR_RANGE, -9, 1, "value out of its physical range")                                   \
    X(FELDS_ERR_INVALID, -10, 1, "invalid argument")                                               \
    X(FELDS_ERR_NUMERIC, -11, 0, "numerical failure")                                              \
    X(FELDS_ERR_PLOT, -12, 0, "plotting failed")                                                 \
    X(FELDS_ERR_INTERRUPTED, -13, 0, "interrupted")                                              \
    X(FELDS_ERR_UNSUPPORTED, -14, 0, "not built into this felds")

enum felds_status {
#define FELDS_STATUS_ENUM(name, value, input, text) name = value,
    FELDS_STATUS_LIST(FELDS_STATUS_ENUM)
#undef FELDS_STATUS_ENUM
};

#define FELDS_ERROR_MESSAGE_MAX 384
#define FELDS_ERROR_SOURCE_MAX 256
#define FELDS_ERROR_KEY_MAX 128

struct felds_error {
    int status;                            /* an enum felds_status value */
    char source[FELDS_ERROR_SOURCE_MAX];   /* file name, "--set", or "" */
    int line;                              /* 1-based line in source; 0 when unknown */
    char key[FELDS_ERROR_KEY_MAX];         /* dotted key path, or "" */
    char message[FELDS_ERROR_MESSAGE_MAX]; /* what is wrong, lower case, no trailing dot */
};

/* The static description of a status ("unknown key"); never NULL. */
const char *felds_status_text(int status);

/* 1 when the status means bad input (the CLI's exit code 2), 0 otherwise. */
int felds_status_is_input_error(int status);

/* Clears err (NULL is allowed). */
void felds_error_clear(struct felds_error *err);

/* Fills err (NULL is allowed) with status and a printf-style message; returns status, so
 * that `return felds_error_set(err, FELDS_ERR_RANGE, "must be > 0");` reads naturally.
 * source, line and key are left as they are. */
int felds_error_set(struct felds_error *err, int status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Sets where the error is: source (may be NULL), line (0 if unknown), key (may be NULL). */
void felds_error_locate(struct felds_error *err, const char *source, int line, const char *key);

/* Writes "SOURCE:LINE: KEY: MESSAGE" (parts that are unknown are left out) into buf of size
 * n, always NUL-terminated. Returns buf. */
char *felds_error_format(const struct felds_error *err, char *buf, size_t n);

FELDS_END_DECLS

#endif
