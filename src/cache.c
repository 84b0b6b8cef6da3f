/* felds — the on-disk cache. */
#include "felds/cache.h"
#include "felds/output.h"

#include "internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char cache_dir[FELDS_PATH_MAX];

int felds_cache_set_dir(const char *dir, struct felds_error *err)
{
    if (!dir)
        dir = "";
    if (strlen(dir) + 64 >= sizeof cache_dir) /* room for the entries' names */
        return felds_error_set(err, FELDS_ERR_INVALID, "the cache's directory name is too long");
    snprintf(cache_dir, sizeof cache_dir, "%s", dir);
    return FELDS_OK;
}

const char *felds_cache_dir(void)
{
    return cache_dir;
}

/* The directory and its parent ($XDG_CACHE_HOME itself may not exist yet). */
static int make_dirs(struct felds_error *err)
{
    char parent[FELDS_PATH_MAX];
    snprintf(parent, sizeof parent, "%s", cache_dir);
    char *slash = strrchr(parent, '/');
    if (slash && slash != parent) {
        *slash = '\0';
        felds_output_mkdir(parent, NULL); /* if this fails, so does the next, with a message */
    }
    return felds_output_mkdir(cache_dir, err);
}

int felds_cache_path(const char *kind, const char *key, char *out, size_t n,
                     struct felds_error *err)
{
    if (!cache_dir[0])
        return felds_error_set(err, FELDS_ERR_UNSUPPORTED, "the cache is off");
    int st = make_dirs(err);
    if (st != FELDS_OK)
        return st;
    unsigned long long h = felds_fnv1a(0xcbf29ce484222325ULL, key, strlen(key));
    char name[64];
    snprintf(name, sizeof name, "%s-%016llx.bin", kind, h);
    return felds_output_join(out, n, cache_dir, name, err);
}

/* ---- entries ---------------------------------------------------------------------------- */

struct entry_tag {
    char tag[8];
    double one;
    unsigned long long key_length;
};

int felds_cache_entry_write_key(FILE *f, const char tag[8], const char *key)
{
    struct entry_tag t = {.one = 1.0, .key_length = strlen(key)};
    memcpy(t.tag, tag, sizeof t.tag);
    return fwrite(&t, sizeof t, 1, f) == 1 && fwrite(key, 1, t.key_length, f) == t.key_length;
}

int felds_cache_entry_has_key(FILE *f, const char tag[8], const char *key)
{
    struct entry_tag t;
    size_t len = strlen(key);
    if (fread(&t, sizeof t, 1, f) != 1 || memcmp(t.tag, tag, sizeof t.tag) != 0 || t.one != 1.0 ||
        t.key_length != len)
        return 0;
    char *stored = felds_cache_entry_read(f, 1, len);
    int same = stored && memcmp(stored, key, len) == 0;
    free(stored);
    return same;
}

void *felds_cache_entry_read(FILE *f, size_t size, size_t n)
{
    void *v = malloc(size * (n ? n : 1));
    if (v && fread(v, size, n, f) != n) {
        free(v);
        return NULL;
    }
    return v;
}
