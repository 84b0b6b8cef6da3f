/* felds CLI — every option's value checked where it enters: one table of what each option of
 * each command takes, and one set of rules (cli.h: cli_check_value). The commands still read
 * their values themselves, through the same parsers, once this has let them pass. */
#include "cli.h"
#include "felds/units.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum value_kind {
    V_TEXT,     /* a name, path or expression: any non-empty text */
    V_QUANTITY, /* a number with an optional unit of the given dimension */
    V_COUNT,    /* a whole number >= 1 */
    V_INDEX,    /* a whole number >= 0 */
    V_SEED,     /* a whole number from 0 to 2^64 - 1 */
    V_LIST,     /* `parts` quantities separated by ',' */
    V_RANGE,    /* `parts` quantities separated by ':' */
    V_RTOL,     /* a number in (0, 1) */
    V_SIZE,     /* WIDTHxHEIGHT, whole numbers >= 1 */
    V_MESH      /* fine, normal, coarse or an element size */
};

enum {
    POSITIVE = 1,  /* > 0 */
    NONNEG = 2,    /* >= 0 */
    UNIT_NEEDED = 4, /* a bare number is refused: metres are not what a user would guess */
    AT_MOST_ONE = 8  /* <= 1: a share */
};

struct value_rule {
    const char *commands; /* the commands, by spaces (a family's name for its sub-commands);
                             "" for every command */
    const char *option;
    enum value_kind kind;
    const char *unit; /* the SI unit whose dimension a quantity must have */
    unsigned flags;
    int parts; /* V_LIST and V_RANGE */
};

static const struct value_rule rules[] = {
    /* felds field, force, reach */
    {"field force fem", "at", V_LIST, "m", 0, 3},
    {"field force reach", "coil", V_LIST, "m", NONNEG, 3},
    {"field force reach", "loop", V_QUANTITY, "m", POSITIVE, 0},
    {"field force reach", "turns", V_QUANTITY, "", POSITIVE, 0},
    {"field force reach", "current", V_QUANTITY, "A", 0, 0},
    {"field force fem", "points", V_TEXT, NULL, 0, 0},
    {"field reach", "extent", V_LIST, "m", POSITIVE, 2},
    {"field reach", "step", V_QUANTITY, "m", POSITIVE, 0},
    {"force reach", "sphere", V_QUANTITY, "m", POSITIVE, 0},
    {"force reach", "shell", V_QUANTITY, "m", NONNEG, 0},
    {"force reach", "mu-r", V_QUANTITY, "", POSITIVE, 0},
    {"force reach", "saturation", V_QUANTITY, "T", POSITIVE, 0},
    {"force reach", "dipole", V_QUANTITY, "A m^2", 0, 0},
    {"force reach", "moment-axis", V_LIST, "", 0, 3},
    {"force reach", "model", V_TEXT, NULL, 0, 0},
    {"reach", "threshold", V_QUANTITY, "N", POSITIVE, 0},
    /* felds coil */
    {"coil", "voltage", V_QUANTITY, "V", POSITIVE, 0},
    {"coil", "current", V_QUANTITY, "A", POSITIVE, 0},
    {"coil", "r-inner", V_QUANTITY, "m", NONNEG, 0},
    {"coil", "r-outer", V_QUANTITY, "m", POSITIVE, 0},
    {"coil", "length", V_QUANTITY, "m", POSITIVE, 0},
    {"coil", "turns", V_QUANTITY, "", POSITIVE, 0},
    {"coil", "wire-diameter", V_QUANTITY, "m", POSITIVE | UNIT_NEEDED, 0},
    {"coil", "fill", V_QUANTITY, "", POSITIVE, 0},
    {"coil", "resistivity", V_QUANTITY, "Ohm m", POSITIVE, 0},
    {"coil", "geometry", V_LIST, "m", NONNEG, 2},
    {"coil", "keep-electrical", V_TEXT, NULL, 0, 0},
    /* felds gun and impact (whose own table gives the units: here the sizes' signs) */
    {"gun", "wire-diameter", V_QUANTITY, "m", POSITIVE | UNIT_NEEDED, 0},
    {"gun", "mean-diameter", V_QUANTITY, "m", POSITIVE | UNIT_NEEDED, 0},
    {"gun", "active-turns", V_QUANTITY, "", POSITIVE, 0},
    {"gun", "shear-modulus", V_QUANTITY, "Pa", POSITIVE, 0},
    {"gun", "density", V_QUANTITY, "kg/m^3", POSITIVE, 0},
    {"gun", "stiffness", V_QUANTITY, "N/m", POSITIVE, 0},
    {"gun", "velocity", V_QUANTITY, "m/s", NONNEG, 0},
    {"gun", "compression", V_QUANTITY, "m", NONNEG, 0},
    {"gun", "probe-mass", V_QUANTITY, "kg", POSITIVE, 0},
    {"gun", "ring-mass", V_QUANTITY, "kg", NONNEG, 0},
    {"gun", "spring-mass", V_QUANTITY, "kg", NONNEG, 0},
    {"gun", "friction", V_QUANTITY, "N", NONNEG, 0},
    {"gun", "gravity", V_QUANTITY, "m/s^2", 0, 0},
    {"gun", "distance", V_QUANTITY, "m", POSITIVE, 0},
    {"impact", "h0", V_QUANTITY, "m", POSITIVE, 0},
    {"impact", "h", V_QUANTITY, "m", NONNEG, 0},
    {"impact", "contact-time", V_QUANTITY, "s", POSITIVE, 0},
    {"impact", "frames", V_QUANTITY, "", POSITIVE, 0},
    {"impact", "fps", V_QUANTITY, "Hz", POSITIVE, 0},
    {"impact", "mass", V_QUANTITY, "kg", POSITIVE, 0},
    {"impact", "hb", V_QUANTITY, "", POSITIVE, 0},
    {"impact", "radius", V_QUANTITY, "m", POSITIVE, 0},
    {"impact", "velocity", V_QUANTITY, "m/s", POSITIVE, 0},
    {"impact", "measurements", V_TEXT, NULL, 0, 0},
    /* flights and studies */
    {"fly", "drop", V_TEXT, NULL, 0, 0},
    {"fly", "trajectory", V_TEXT, NULL, 0, 0},
    {"sweep montecarlo design", "vary", V_TEXT, NULL, 0, 0},
    {"sweep montecarlo design", "dist", V_TEXT, NULL, 0, 0},
    {"sweep montecarlo design bench", "runs", V_COUNT, NULL, 0, 0},
    {"sweep montecarlo design", "seed", V_SEED, NULL, 0, 0},
    {"sweep montecarlo design table", "threads", V_COUNT, NULL, 0, 0},
    {"sweep montecarlo design", "checkpoint", V_TEXT, NULL, 0, 0},
    {"fly sweep montecarlo design fit bench", "rtol", V_RTOL, NULL, 0, 0},
    {"sweep montecarlo", "paths", V_TEXT, NULL, 0, 0},
    {"design", "maximise", V_TEXT, NULL, 0, 0},
    {"design", "minimise", V_TEXT, NULL, 0, 0},
    {"design", "constraint", V_TEXT, NULL, 0, 0},
    {"design", "algorithm", V_TEXT, NULL, 0, 0},
    {"design", "pareto", V_TEXT, NULL, 0, 0},
    {"design", "search-runs", V_COUNT, NULL, 0, 0},
    {"design", "evaluations", V_COUNT, NULL, 0, 0},
    {"design", "starts", V_COUNT, NULL, 0, 0},
    {"design", "pareto-points", V_COUNT, NULL, 0, 0},
    {"design", "xtol", V_QUANTITY, "", POSITIVE, 0},
    /* the SEC, the FEM, tables */
    {"sec", "drop", V_TEXT, NULL, 0, 0},
    {"sec", "holding-force", V_QUANTITY, "N", NONNEG, 0},
    {"sec", "impact-speed", V_QUANTITY, "m/s", NONNEG, 0},
    {"fem", "gap", V_QUANTITY, "m", POSITIVE, 0},
    {"fem", "mesh", V_MESH, NULL, 0, 0},
    {"table", "x-range", V_RANGE, "m", 0, 2},
    {"table", "z-range", V_RANGE, "m", 0, 2},
    {"table", "step", V_QUANTITY, "m", POSITIVE, 0},
    {"table", "model", V_TEXT, NULL, 0, 0},
    {"table", "tolerance", V_QUANTITY, "", POSITIVE, 0},
    {"table", "mesh", V_MESH, NULL, 0, 0},
    {"table", "matrices", V_TEXT, NULL, 0, 0},
    {"table", "length-unit", V_TEXT, NULL, 0, 0},
    {"table", "force-unit", V_TEXT, NULL, 0, 0},
    {"table", "scale", V_QUANTITY, "", 0, 0},
    /* recordings and their analysis */
    {"synth", "drop", V_TEXT, NULL, 0, 0},
    {"synth", "duration", V_QUANTITY, "s", POSITIVE, 0},
    {"synth", "frames", V_RANGE, "", NONNEG, 2},
    {"synth", "video", V_TEXT, NULL, 0, 0},
    {"synth", "seed", V_SEED, NULL, 0, 0},
    {"loadcell", "experiment", V_TEXT, NULL, 0, 0},
    {"loadcell", "rate", V_QUANTITY, "Hz", POSITIVE, 0},
    {"loadcell", "window", V_RANGE, "s", 0, 2},
    {"loadcell", "segment", V_QUANTITY, "s", POSITIVE, 0},
    {"loadcell", "taper", V_TEXT, NULL, 0, 0},
    {"loadcell", "zero-pad", V_COUNT, NULL, 0, 0},
    {"track", "fps", V_QUANTITY, "Hz", POSITIVE, 0},
    {"track", "t0", V_QUANTITY, "s", 0, 0},
    {"track", "exposure", V_QUANTITY, "s", POSITIVE, 0},
    {"track", "readout", V_QUANTITY, "s", POSITIVE, 0},
    {"track", "radius", V_RANGE, "", POSITIVE, 2},
    {"track", "roi", V_RANGE, "", NONNEG, 4},
    {"track", "min-score", V_QUANTITY, "", POSITIVE | AT_MOST_ONE, 0},
    {"track", "accumulator", V_QUANTITY, "", POSITIVE, 0},
    {"track", "votes", V_QUANTITY, "", POSITIVE, 0},
    {"track", "preview", V_INDEX, NULL, 0, 0},
    {"track", "size", V_SIZE, NULL, 0, 0},
    {"track", "lens", V_TEXT, NULL, 0, 0},
    {"track", "camera", V_TEXT, NULL, 0, 0},
    {"track", "detections", V_TEXT, NULL, 0, 0},
    {"track", "sigma", V_QUANTITY, "", POSITIVE, 0},
    {"track", "probe-radius", V_QUANTITY, "m", POSITIVE, 0},
    {"track", "method", V_TEXT, NULL, 0, 0},
    {"track", "window", V_COUNT, NULL, 0, 0},
    {"track", "passes", V_COUNT, NULL, 0, 0},
    {"track", "order", V_INDEX, NULL, 0, 0},
    {"track", "from", V_QUANTITY, "s", 0, 0},
    {"track", "to", V_QUANTITY, "s", 0, 0},
    {"track", "mass", V_QUANTITY, "kg", POSITIVE, 0},
    {"track", "axis", V_TEXT, NULL, 0, 0},
    {"track", "min-lateral", V_QUANTITY, "m", NONNEG, 0},
    {"fit", "trajectory", V_TEXT, NULL, 0, 0},
    {"fit", "drop", V_TEXT, NULL, 0, 0},
    {"fit", "free", V_TEXT, NULL, 0, 0},
    {"fit", "launch-time", V_QUANTITY, "s", 0, 0},
    {"fit", "window", V_RANGE, "s", 0, 2},
    {"fit", "knots", V_COUNT, NULL, 0, 0},
    {"fit", "sigma", V_QUANTITY, "m", POSITIVE, 0},
    {"report", "drops", V_TEXT, NULL, 0, 0},
    {"report", "free", V_TEXT, NULL, 0, 0},
    /* figures and benchmarks */
    {"", "format", V_TEXT, NULL, 0, 0},
    {"bench", "video", V_TEXT, NULL, 0, 0},
};

/* 1 when command is one of the space-separated names in list, or list is "". */
static int names(const char *list, const char *command)
{
    size_t n = strlen(command);
    if (!list[0])
        return 1;
    for (const char *p = list; (p = strstr(p, command)) != NULL; p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0'))
            return 1;
    return 0;
}

static const struct value_rule *find_rule(const char *command, const char *option)
{
    for (size_t i = 0; i < sizeof rules / sizeof rules[0]; i++)
        if (strcmp(rules[i].option, option) == 0 && names(rules[i].commands, command))
            return &rules[i];
    return NULL;
}

/* "--OPTION: MESSAGE (got 'TEXT')" (the value once: not when the message quotes it), exit
 * status 2. */
static int refuse(const char *option, const char *message, const char *text)
{
    char quoted[256];
    snprintf(quoted, sizeof quoted, "'%s'", text);
    if (strstr(message, quoted))
        fprintf(stderr, "felds: error: --%s: %s\n", option, message);
    else
        fprintf(stderr, "felds: error: --%s: %s (got %s)\n", option, message, quoted);
    return 2;
}

/* A whole number in [lo, hi], all digits (no sign, no space, no junk). */
static int whole(const char *text, unsigned long long lo, unsigned long long hi)
{
    if (!isdigit((unsigned char)text[0]))
        return 0;
    char *end;
    errno = 0;
    unsigned long long v = strtoull(text, &end, 10);
    return !*end && !errno && v >= lo && v <= hi;
}

/* A quantity by the rule's unit and signs; text (the whole value) for the message. */
static int check_quantity(const struct value_rule *r, const char *part, const char *text)
{
    struct felds_error err;
    double v;
    felds_error_clear(&err);
    if (felds_quantity_parse(part, r->unit, &v, &err) != FELDS_OK)
        return refuse(r->option, err.message, text);
    if ((r->flags & UNIT_NEEDED) && v != 0) {
        char *end;
        strtod(part, &end);
        end += strspn(end, " ");
        if (!*end)
            return refuse(r->option, "give its unit (0.6mm): a bare number would be metres", text);
    }
    if ((r->flags & POSITIVE) && !(v > 0))
        return refuse(r->option, "must be > 0", text);
    if ((r->flags & NONNEG) && !(v >= 0))
        return refuse(r->option, "must be >= 0", text);
    if ((r->flags & AT_MOST_ONE) && !(v <= 1))
        return refuse(r->option, "must be <= 1", text);
    return 0;
}

/* The rule's `parts` quantities separated by sep. */
static int check_parts(const struct value_rule *r, const char *text, char sep)
{
    char part[128], expected[64];
    snprintf(expected, sizeof expected, "expected %d values separated by '%c'", r->parts, sep);
    const char *p = text;
    for (int i = 0; i < r->parts; i++, p++) {
        const char *stop = i + 1 < r->parts ? strchr(p, sep) : p + strlen(p);
        if (!stop || (size_t)(stop - p) >= sizeof part || memchr(p, sep, (size_t)(stop - p)))
            return refuse(r->option, expected, text);
        memcpy(part, p, (size_t)(stop - p));
        part[stop - p] = '\0';
        if (check_quantity(r, part, text))
            return 2;
        p = stop;
    }
    return 0;
}

int cli_check_value(const char *command, const char *option, const char *text)
{
    const struct value_rule *r = find_rule(command, option);
    if (!r)
        return 0; /* not a value of this table's: the command checks it */
    if (!text[0])
        return refuse(option, "needs a value, not an empty one", text);
    switch (r->kind) {
    case V_TEXT:
        return 0;
    case V_QUANTITY:
        return check_quantity(r, text, text);
    case V_COUNT:
        return whole(text, 1, INT_MAX) ? 0
                                       : refuse(option, "expected a whole number >= 1", text);
    case V_INDEX:
        return whole(text, 0, INT_MAX) ? 0
                                       : refuse(option, "expected a whole number >= 0", text);
    case V_SEED:
        return whole(text, 0, ULLONG_MAX)
                   ? 0
                   : refuse(option, "expected a whole number from 0 to 2^64 - 1", text);
    case V_LIST:
        return check_parts(r, text, ',');
    case V_RANGE:
        return check_parts(r, text, ':');
    case V_RTOL: {
        char *end;
        double v = strtod(text, &end);
        return end != text && !*end && v > 0 && v < 1
                   ? 0
                   : refuse(option, "expected a number in (0, 1)", text);
    }
    case V_SIZE: {
        const char *x = strchr(text, 'x');
        char w[32];
        if (!x || (size_t)(x - text) >= sizeof w)
            return refuse(option, "expected WIDTHxHEIGHT in pixels", text);
        memcpy(w, text, (size_t)(x - text));
        w[x - text] = '\0';
        return whole(w, 1, 1 << 20) && whole(x + 1, 1, 1 << 20)
                   ? 0
                   : refuse(option, "expected WIDTHxHEIGHT in pixels", text);
    }
    case V_MESH:
        if (!strcmp(text, "fine") || !strcmp(text, "normal") || !strcmp(text, "coarse"))
            return 0;
        {
            struct value_rule size = {r->commands, r->option, V_QUANTITY, "m", POSITIVE, 0};
            return check_quantity(&size, text, text);
        }
    }
    return 0;
}

void cli_print_value_rules(FILE *out)
{
    static const char *const kinds[] = {"text",  "quantity", "count", "index", "seed",
                                        "list",  "range",    "rtol",  "size",  "mesh"};
    for (size_t i = 0; i < sizeof rules / sizeof rules[0]; i++) {
        const struct value_rule *r = &rules[i];
        fprintf(out, "%-19s --%-16s %-8s", r->commands[0] ? r->commands : "(every command)",
                r->option, kinds[r->kind]);
        if (r->parts)
            fprintf(out, " %d parts", r->parts);
        if (r->unit)
            fprintf(out, " in %s", r->unit[0] ? r->unit : "1");
        if (r->flags & POSITIVE)
            fputs(", > 0", out);
        if (r->flags & NONNEG)
            fputs(", >= 0", out);
        if (r->flags & AT_MOST_ONE)
            fputs(", <= 1", out);
        if (r->flags & UNIT_NEEDED)
            fputs(", unit required", out);
        fputc('\n', out);
    }
}
