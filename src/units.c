/* felds — unit expressions and quantities. */
#include "felds/units.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

enum { L = 0, M, T, I, K, A };

struct unit_symbol {
    const char *symbol;
    double scale;
    signed char dim[FELDS_DIM_COUNT]; /* m kg s A K rad */
    int prefixable;
};

/* Exact matches are tried before prefix + symbol, so "min", "G" (gauss) and "g0" win over
 * readings such as milli-inch or giga-nothing. */
static const struct unit_symbol units[] = {
    {"m", 1.0, {1, 0, 0, 0, 0, 0}, 1},
    {"g", 1e-3, {0, 1, 0, 0, 0, 0}, 1},
    {"s", 1.0, {0, 0, 1, 0, 0, 0}, 1},
    {"A", 1.0, {0, 0, 0, 1, 0, 0}, 1},
    {"K", 1.0, {0, 0, 0, 0, 1, 0}, 0},
    {"rad", 1.0, {0, 0, 0, 0, 0, 1}, 1},
    {"deg", PI / 180.0, {0, 0, 0, 0, 0, 1}, 0},
    {"min", 60.0, {0, 0, 1, 0, 0, 0}, 0},
    {"h", 3600.0, {0, 0, 1, 0, 0, 0}, 0},
    {"Hz", 1.0, {0, 0, -1, 0, 0, 0}, 1},
    {"N", 1.0, {1, 1, -2, 0, 0, 0}, 1},
    {"J", 1.0, {2, 1, -2, 0, 0, 0}, 1},
    {"W", 1.0, {2, 1, -3, 0, 0, 0}, 1},
    {"V", 1.0, {2, 1, -3, -1, 0, 0}, 1},
    {"Ohm", 1.0, {2, 1, -3, -2, 0, 0}, 1},
    {"\xce\xa9", 1.0, {2, 1, -3, -2, 0, 0}, 1}, /* Ω */
    {"T", 1.0, {0, 1, -2, -1, 0, 0}, 1},
    {"G", 1e-4, {0, 1, -2, -1, 0, 0}, 0}, /* gauss */
    {"Pa", 1.0, {-1, 1, -2, 0, 0, 0}, 1},
    {"g0", 9.80665, {1, 0, -2, 0, 0, 0}, 0}, /* standard gravity */
    {"%", 0.01, {0, 0, 0, 0, 0, 0}, 0},
    {"ppm", 1e-6, {0, 0, 0, 0, 0, 0}, 0},
    {"1", 1.0, {0, 0, 0, 0, 0, 0}, 0}, /* as in "1/s" */
};

struct prefix {
    const char *text;
    double scale;
};

static const struct prefix prefixes[] = {
    {"G", 1e9},         {"M", 1e6},  {"k", 1e3},   {"c", 1e-2},        {"m", 1e-3},
    {"u", 1e-6},        {"n", 1e-9}, {"p", 1e-12}, {"\xc2\xb5", 1e-6}, /* µ micro sign */
    {"\xce\xbc", 1e-6},                                                /* μ Greek mu */
};

#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

static const struct unit_symbol *find_exact(const char *s, size_t n)
{
    for (size_t i = 0; i < COUNT(units); i++)
        if (strlen(units[i].symbol) == n && memcmp(units[i].symbol, s, n) == 0)
            return &units[i];
    return NULL;
}

/* Resolves one symbol, perhaps prefixed ("mm", "kHz"), into scale and dimension. */
static int resolve_symbol(const char *s, size_t n, double *scale, const signed char **dim)
{
    const struct unit_symbol *u = find_exact(s, n);
    if (u) {
        *scale = u->scale;
        *dim = u->dim;
        return 1;
    }
    for (size_t i = 0; i < COUNT(prefixes); i++) {
        size_t p = strlen(prefixes[i].text);
        if (n > p && memcmp(s, prefixes[i].text, p) == 0) {
            u = find_exact(s + p, n - p);
            if (u && u->prefixable) {
                *scale = prefixes[i].scale * u->scale;
                *dim = u->dim;
                return 1;
            }
        }
    }
    return 0;
}

static int is_separator(const char *s)
{
    return *s == ' ' || *s == '\t' || *s == '*' || *s == '(' || *s == ')' ||
           (s[0] == '\xc2' && s[1] == '\xb7');
}

static size_t separator_length(const char *s)
{
    return (s[0] == '\xc2' && s[1] == '\xb7') ? 2 : 1;
}

/* Reads an exponent after a symbol: "^3", "^-1", "²", "³"; *exp stays 1 when none. */
static int read_exponent(const char **p, int *exp)
{
    const char *s = *p;
    *exp = 1;
    if (s[0] == '^') {
        char *end;
        long v = strtol(s + 1, &end, 10);
        if (end == s + 1 || v < -9 || v > 9)
            return 0;
        *exp = (int)v;
        *p = end;
    } else if (s[0] == '\xc2' && s[1] == '\xb2') {
        *exp = 2;
        *p = s + 2;
    } else if (s[0] == '\xc2' && s[1] == '\xb3') {
        *exp = 3;
        *p = s + 2;
    }
    return 1;
}

static int symbol_char(const char *s)
{
    unsigned char c = (unsigned char)*s;
    return c && !is_separator(s) && c != '/' && c != '^' &&
           !(s[0] == '\xc2' && (s[1] == '\xb2' || s[1] == '\xb3'));
}

int felds_unit_parse(const char *text, struct felds_unit *u, struct felds_error *err)
{
    const char *p = text;
    int sign = 1, depth = 0, dangling = 0; /* dangling: a '/' or '*' with no unit after yet */
    memset(u, 0, sizeof *u);
    u->scale = 1.0;
    while (*p) {
        if (*p == '(' || *p == ')') {
            depth += *p == '(' ? 1 : -1;
            if (depth < 0)
                return felds_error_set(err, FELDS_ERR_UNIT, "unbalanced ')' in unit '%s'", text);
            p++;
            continue;
        }
        if (is_separator(p)) {
            dangling |= *p == '*';
            p += separator_length(p);
            continue;
        }
        if (*p == '/') {
            sign = -1, dangling = 1;
            p++;
            continue;
        }
        dangling = 0;
        const char *start = p;
        while (symbol_char(p))
            p++;
        size_t n = (size_t)(p - start);
        double scale;
        const signed char *dim;
        int exp;
        if (n == 0 || !resolve_symbol(start, n, &scale, &dim))
            return felds_error_set(err, FELDS_ERR_UNIT, "unknown unit '%.*s' in '%s'",
                                   (int)(n ? n : 1), start, text);
        if (!read_exponent(&p, &exp))
            return felds_error_set(err, FELDS_ERR_UNIT, "bad exponent in unit '%s'", text);
        exp *= sign;
        u->scale *= pow(scale, exp);
        for (int d = 0; d < FELDS_DIM_COUNT; d++)
            u->dim[d] = (signed char)(u->dim[d] + exp * dim[d]);
    }
    if (depth != 0)
        return felds_error_set(err, FELDS_ERR_UNIT, "unbalanced '(' in unit '%s'", text);
    if (dangling)
        return felds_error_set(err, FELDS_ERR_UNIT, "unit '%s' ends in an operator", text);
    return FELDS_OK;
}

int felds_unit_same_dimension(const struct felds_unit *a, const struct felds_unit *b)
{
    return memcmp(a->dim, b->dim, sizeof a->dim) == 0;
}

/* A number must start like a decimal literal: strtod would also take "inf", "nan" and hex. */
static int starts_like_decimal(const char *s)
{
    if (*s == '+' || *s == '-')
        s++;
    if (*s == '.')
        s++;
    if (!isdigit((unsigned char)*s))
        return 0;
    return !(s[0] == '0' && (s[1] == 'x' || s[1] == 'X'));
}

static int mentions_non_finite(const char *s)
{
    while (*s == ' ' || *s == '+' || *s == '-' || *s == '.')
        s++;
    return (strncmp(s, "nan", 3) == 0 || strncmp(s, "NaN", 3) == 0 || strncmp(s, "inf", 3) == 0 ||
            strncmp(s, "Inf", 3) == 0 || strncmp(s, "NAN", 3) == 0 || strncmp(s, "INF", 3) == 0);
}

int felds_quantity_parse(const char *text, const char *expected, double *si,
                         struct felds_error *err)
{
    const char *s = text;
    while (*s == ' ' || *s == '\t')
        s++;
    if (mentions_non_finite(s))
        return felds_error_set(err, FELDS_ERR_RANGE, "must be a finite number, not '%s'", text);
    if (!starts_like_decimal(s))
        return felds_error_set(err, FELDS_ERR_TYPE, "expected a number (unit %s), got '%s'",
                               expected, text);
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno == ERANGE && fabs(v) > 1.0)
        return felds_error_set(err, FELDS_ERR_RANGE, "'%s' is too large", text);
    if (!isfinite(v))
        return felds_error_set(err, FELDS_ERR_RANGE, "must be a finite number, not '%s'", text);
    if (*end && *end != ' ' && *end != '\t' && (unsigned char)*end < 0x80 &&
        !isalpha((unsigned char)*end) && *end != '%')
        return felds_error_set(err, FELDS_ERR_TYPE, "expected a number (unit %s), got '%s'",
                               expected, text);

    struct felds_unit given, want;
    int st = felds_unit_parse(expected, &want, err);
    if (st != FELDS_OK)
        return st;
    st = felds_unit_parse(end, &given, err);
    if (st != FELDS_OK)
        return st;
    int bare = 1;
    for (const char *q = end; *q; q++)
        if (*q != ' ' && *q != '\t')
            bare = 0;
    if (bare) {
        *si = v; /* a bare number is SI already */
        return FELDS_OK;
    }
    if (!felds_unit_same_dimension(&given, &want)) {
        while (*end == ' ' || *end == '\t')
            end++;
        return felds_error_set(err, FELDS_ERR_UNIT, "unit '%s' does not fit a quantity in %s", end,
                               expected);
    }
    double r = v * given.scale;
    if (!isfinite(r))
        return felds_error_set(err, FELDS_ERR_RANGE, "'%s' is too large", text);
    *si = r;
    return FELDS_OK;
}
