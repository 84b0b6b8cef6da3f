/* felds CLI — streaming JSON writer. */
#include "json.h"

#include <math.h>

void json_init(struct json *j, FILE *out)
{
    j->out = out;
    j->depth = 0;
    j->count[0] = 0;
}

static void put_string(FILE *out, const char *s)
{
    fputc('"', out);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if (*p == '"' || *p == '\\')
            fprintf(out, "\\%c", *p);
        else if (*p == '\n')
            fputs("\\n", out);
        else if (*p < 0x20)
            fprintf(out, "\\u%04x", *p);
        else
            fputc(*p, out);
    }
    fputc('"', out);
}

/* Writes the separator and the key that go before a value. */
static void prefix(struct json *j, const char *key)
{
    if (j->count[j->depth]++ > 0)
        fputc(',', j->out);
    if (key) {
        put_string(j->out, key);
        fputc(':', j->out);
    }
}

static void begin(struct json *j, const char *key, char c)
{
    prefix(j, key);
    fputc(c, j->out);
    if (j->depth + 1 < JSON_MAX_DEPTH)
        j->count[++j->depth] = 0;
}

static void end(struct json *j, char c)
{
    fputc(c, j->out);
    if (j->depth > 0)
        j->depth--;
    if (j->depth == 0 && c == '}')
        fputc('\n', j->out);
}

void json_object_begin(struct json *j, const char *key)
{
    begin(j, key, '{');
}

void json_object_end(struct json *j)
{
    end(j, '}');
}

void json_array_begin(struct json *j, const char *key)
{
    begin(j, key, '[');
}

void json_array_end(struct json *j)
{
    end(j, ']');
}

void json_number(struct json *j, const char *key, double v)
{
    prefix(j, key);
    if (isfinite(v))
        fprintf(j->out, "%.17g", v);
    else
        fputs("null", j->out);
}

void json_int(struct json *j, const char *key, long v)
{
    prefix(j, key);
    fprintf(j->out, "%ld", v);
}

void json_bool(struct json *j, const char *key, int v)
{
    prefix(j, key);
    fputs(v ? "true" : "false", j->out);
}

void json_string(struct json *j, const char *key, const char *s)
{
    prefix(j, key);
    put_string(j->out, s);
}

void json_null(struct json *j, const char *key)
{
    prefix(j, key);
    fputs("null", j->out);
}

void json_numbers(struct json *j, const char *key, const double *v, int n)
{
    json_array_begin(j, key);
    for (int i = 0; i < n; i++)
        json_number(j, NULL, v[i]);
    json_array_end(j);
}
