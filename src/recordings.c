/* felds — where a drop's recordings are (felds/recordings.h). */
#define _POSIX_C_SOURCE 200809L
#include "felds/recordings.h"
#include "felds/output.h"
#include "felds/units.h"

#include "yamlin.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* dir/name into out when it exists, else "". */
static void default_file(const char *dir, const char *name, char *out)
{
    char path[FELDS_RECORDING_PATH_MAX];
    out[0] = '\0';
    if (felds_output_join(path, sizeof path, dir, name, NULL) == FELDS_OK && exists(path))
        snprintf(out, FELDS_RECORDING_PATH_MAX, "%s", path);
}

/* felds synth drop's layout under dir. */
static void defaults(const struct felds_config *cfg, const char *dir, struct felds_recordings *r)
{
    default_file(dir, "loadcells.txt", r->loadcells);
    r->ncameras = cfg->n_cameras;
    static const char *const clips[] = {"video.mkv", "video.mp4", "frames"};
    static const char *const calibrations[] = {"calibration.csv", "camera.yaml"};
    for (int i = 0; i < cfg->n_cameras; i++) {
        struct felds_recorded_camera *c = &r->cameras[i];
        snprintf(c->name, sizeof c->name, "%s", cfg->cameras[i].name);
        c->clock_offset = NAN;
        char cameras[FELDS_RECORDING_PATH_MAX], own[FELDS_RECORDING_PATH_MAX];
        c->clip[0] = c->calibration[0] = '\0';
        if (felds_output_join(cameras, sizeof cameras, dir, "cameras", NULL) != FELDS_OK ||
            felds_output_join(own, sizeof own, cameras, c->name, NULL) != FELDS_OK)
            continue;
        for (int k = 0; k < 3 && !c->clip[0]; k++)
            default_file(own, clips[k], c->clip);
        for (int k = 0; k < 2 && !c->calibration[0]; k++)
            default_file(own, calibrations[k], c->calibration);
    }
}

/* A file named by the recordings file: relative to the file's folder, and there. */
static int named_file(struct felds_yaml_in *in, yaml_node_t *node, const char *key,
                      const char *dir, char *out)
{
    const char *text = felds_yaml_text(node);
    if (!text || !text[0])
        return felds_yaml_fail(in, node, key, FELDS_ERR_SYNTAX, "a file's path is expected");
    int n = text[0] == '/' ? snprintf(out, FELDS_RECORDING_PATH_MAX, "%s", text)
                           : snprintf(out, FELDS_RECORDING_PATH_MAX, "%s/%s", dir, text);
    if (n < 0 || n >= FELDS_RECORDING_PATH_MAX)
        return felds_yaml_fail(in, node, key, FELDS_ERR_INVALID, "the path is too long");
    if (!exists(out)) {
        char what[FELDS_RECORDING_PATH_MAX + 32];
        snprintf(what, sizeof what, "%s: %s", out, strerror(ENOENT));
        return felds_yaml_fail(in, node, key, FELDS_ERR_NOFILE, what);
    }
    return FELDS_OK;
}

static int quantity(struct felds_yaml_in *in, yaml_node_t *node, const char *key,
                    const char *unit, double *v)
{
    const char *text = felds_yaml_text(node);
    if (!text)
        return felds_yaml_fail(in, node, key, FELDS_ERR_SYNTAX, "a quantity is expected");
    struct felds_error e;
    felds_error_clear(&e);
    int st = felds_quantity_parse(text, unit, v, &e);
    return st == FELDS_OK ? st : felds_yaml_fail(in, node, key, st, e.message);
}

static int camera_entry(struct felds_yaml_in *in, yaml_node_t *map, const char *dir,
                        struct felds_recorded_camera *c)
{
    static const char *const keys[] = {"clip", "fps", "calibration", "clock_offset",
                                       "clock_sigma", NULL};
    char section[64], key[96];
    snprintf(section, sizeof section, "cameras.%s", c->name);
    if (map->type != YAML_MAPPING_NODE)
        return felds_yaml_fail(in, map, section, FELDS_ERR_SYNTAX,
                               "a camera's entry is a mapping (clip, fps, calibration, ...)");
    int st = felds_yaml_known_keys(in, map, keys, section);
    yaml_node_t *v;
#define KEY(name) (snprintf(key, sizeof key, "%s." name, section), key)
    if (st == FELDS_OK && (v = felds_yaml_lookup(in, map, "clip")))
        st = named_file(in, v, KEY("clip"), dir, c->clip);
    if (st == FELDS_OK && (v = felds_yaml_lookup(in, map, "calibration")))
        st = named_file(in, v, KEY("calibration"), dir, c->calibration);
    if (st == FELDS_OK && (v = felds_yaml_lookup(in, map, "fps")) &&
        (st = quantity(in, v, KEY("fps"), "Hz", &c->fps)) == FELDS_OK && !(c->fps > 0))
        st = felds_yaml_fail(in, v, key, FELDS_ERR_RANGE, "a frame rate must be > 0");
    if (st == FELDS_OK && (v = felds_yaml_lookup(in, map, "clock_offset")))
        st = quantity(in, v, KEY("clock_offset"), "s", &c->clock_offset);
    if (st == FELDS_OK && (v = felds_yaml_lookup(in, map, "clock_sigma")) &&
        (st = quantity(in, v, KEY("clock_sigma"), "s", &c->clock_sigma)) == FELDS_OK &&
        !(c->clock_sigma >= 0))
        st = felds_yaml_fail(in, v, key, FELDS_ERR_RANGE, "a standard error must be >= 0");
#undef KEY
    return st;
}

static int from_file(const struct felds_config *cfg, struct felds_yaml_in *in, yaml_node_t *root,
                     const char *dir, struct felds_recordings *r)
{
    static const char *const keys[] = {"loadcells", "cameras", NULL};
    int st = felds_yaml_known_keys(in, root, keys, "");
    yaml_node_t *v = felds_yaml_lookup(in, root, "loadcells");
    if (st == FELDS_OK && v)
        st = named_file(in, v, "loadcells", dir, r->loadcells);
    yaml_node_t *cams = felds_yaml_lookup(in, root, "cameras");
    if (st != FELDS_OK || !cams)
        return st;
    if (cams->type != YAML_MAPPING_NODE)
        return felds_yaml_fail(in, cams, "cameras", FELDS_ERR_SYNTAX,
                               "cameras is a mapping of the experiment's camera names");
    for (yaml_node_pair_t *p = cams->data.mapping.pairs.start;
         st == FELDS_OK && p < cams->data.mapping.pairs.top; p++) {
        yaml_node_t *k = yaml_document_get_node(&in->doc, p->key);
        const char *name = felds_yaml_text(k) ? felds_yaml_text(k) : "";
        int i = 0;
        while (i < cfg->n_cameras && strcmp(cfg->cameras[i].name, name) != 0)
            i++;
        char key[96];
        snprintf(key, sizeof key, "cameras.%s", name);
        if (i == cfg->n_cameras)
            return felds_yaml_fail(in, k, key, FELDS_ERR_UNKNOWN_KEY,
                                   "not a camera of the experiment (its cameras: section)");
        st = camera_entry(in, yaml_document_get_node(&in->doc, p->value), dir, &r->cameras[i]);
    }
    return st;
}

int felds_recordings_find(const struct felds_config *cfg, const char *path,
                          struct felds_recordings *out, struct felds_error *err)
{
    memset(out, 0, sizeof *out);
    struct stat sb;
    if (stat(path, &sb) != 0) {
        felds_error_set(err, FELDS_ERR_NOFILE, "%s: %s", path, strerror(errno));
        return FELDS_ERR_NOFILE;
    }
    if (S_ISDIR(sb.st_mode)) {
        defaults(cfg, path, out);
        return FELDS_OK;
    }
    char dir[FELDS_RECORDING_PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash)
        *slash = '\0';
    else
        snprintf(dir, sizeof dir, ".");
    defaults(cfg, dir, out);
    struct felds_yaml_in in;
    yaml_node_t *root;
    int st = felds_yaml_load(path, "a recordings file", &in, &root, err);
    if (st != FELDS_OK)
        return st;
    st = from_file(cfg, &in, root, dir, out);
    felds_yaml_free(&in);
    return st;
}
