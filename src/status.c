/* felds — status codes and error records. */
#include "felds/felds.h"

#include <gsl/gsl_errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* GSL's default error handler aborts the process. libfelds checks the status of every GSL
 * call and reports it as its own, so it turns the handler off when it loads; a program that
 * wants a handler of its own sets it afterwards. */
__attribute__((constructor)) static void gsl_returns_its_errors(void)
{
    gsl_set_error_handler_off();
}

const char *felds_status_text(int status)
{
    switch (status) {
#define FELDS_STATUS_CASE(name, value, input, text)                                                \
    case value:                                                                                    \
        return text;
        FELDS_STATUS_LIST(FELDS_STATUS_CASE)
#undef FELDS_STATUS_CASE
    }
    return "unknown status";
}

int felds_status_is_input_error(int status)
{
    switch (status) {
#define FELDS_STATUS_INPUT(name, value, input, text)                                               \
    case value:                                                                                    \
        return input;
        FELDS_STATUS_LIST(FELDS_STATUS_INPUT)
#undef FELDS_STATUS_INPUT
    }
    return 0;
}

void felds_error_clear(struct felds_error *err)
{
    if (err)
        memset(err, 0, sizeof *err);
}

int felds_error_set(struct felds_error *err, int status, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
        err->status = status;
    }
    return status;
}

void felds_error_locate(struct felds_error *err, const char *source, int line, const char *key)
{
    if (!err)
        return;
    if (source)
        snprintf(err->source, sizeof err->source, "%s", source);
    err->line = line;
    if (key)
        snprintf(err->key, sizeof err->key, "%s", key);
}

char *felds_error_format(const struct felds_error *err, char *buf, size_t n)
{
    size_t used = 0;
    if (n == 0)
        return buf;
    buf[0] = '\0';
#define FELDS_APPEND(...)                                                                          \
    do {                                                                                           \
        int w = snprintf(buf + used, n - used, __VA_ARGS__);                                       \
        if (w > 0)                                                                                 \
            used += (size_t)w < n - used ? (size_t)w : n - used - 1;                               \
    } while (0)
    if (err->source[0] && err->line > 0)
        FELDS_APPEND("%s:%d: ", err->source, err->line);
    else if (err->source[0])
        FELDS_APPEND("%s: ", err->source);
    if (err->key[0])
        FELDS_APPEND("%s: ", err->key);
    FELDS_APPEND("%s", err->message[0] ? err->message : felds_status_text(err->status));
#undef FELDS_APPEND
    return buf;
}

const char *felds_version(void)
{
    return FELDS_VERSION;
}

int felds_built_with(const char *part)
{
    static const struct {
        const char *name;
        int on;
    } parts[] = {
#ifdef FELDS_HAVE_FEM
        {"fem", 1},
#endif
#ifdef FELDS_HAVE_PLOT
        {"plot", 1},
#endif
#ifdef FELDS_HAVE_MEDIA
        {"media", 1},
#endif
#ifdef _OPENMP
        {"openmp", 1},
#endif
        {"", 0}};
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; i++)
        if (parts[i].on && strcmp(parts[i].name, part) == 0)
            return 1;
    return 0;
}
