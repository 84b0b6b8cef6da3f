/* felds CLI — a small streaming JSON writer for --json output (one object on stdout). */
#ifndef FELDS_CLI_JSON_H
#define FELDS_CLI_JSON_H

#include <stdio.h>

#define JSON_MAX_DEPTH 16

struct json {
    FILE *out;
    int depth;
    int count[JSON_MAX_DEPTH]; /* values written so far at each depth */
};

/* key is NULL inside arrays and for the top-level object. */
void json_init(struct json *j, FILE *out);
void json_object_begin(struct json *j, const char *key);
void json_object_end(struct json *j); /* the top-level end also writes a newline */
void json_array_begin(struct json *j, const char *key);
void json_array_end(struct json *j);
void json_number(struct json *j, const char *key, double v); /* NaN, Inf → null */
void json_int(struct json *j, const char *key, long v);
void json_bool(struct json *j, const char *key, int v);
void json_string(struct json *j, const char *key, const char *s);
void json_null(struct json *j, const char *key);
/* An array of n numbers. */
void json_numbers(struct json *j, const char *key, const double *v, int n);

#endif
