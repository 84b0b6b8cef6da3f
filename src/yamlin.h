/* felds — small YAML files read as one document (a camera.yaml, a drop's recordings file):
 * look-ups and checks that name the file, the line and the key. Not part of the public API.
 * The experiment file has its own reader (config.c), with overrides and derived keys. */
#ifndef FELDS_YAMLIN_H
#define FELDS_YAMLIN_H

#include "felds/status.h"

#include <yaml.h>

/* A loaded document; kind names the file's sort in messages ("a camera.yaml"). Owned by the
 * caller after felds_yaml_load succeeds: felds_yaml_free. */
struct felds_yaml_in {
    yaml_document_t doc;
    const char *path, *kind;
    struct felds_error *err;
};

/* Loads the file's one document (a second is refused) and its root mapping into *root. */
int felds_yaml_load(const char *path, const char *kind, struct felds_yaml_in *in,
                    yaml_node_t **root, struct felds_error *err);
void felds_yaml_free(struct felds_yaml_in *in);

/* Sets the error at node's line (0 without a node) and key; returns status. */
int felds_yaml_fail(struct felds_yaml_in *in, const yaml_node_t *node, const char *key,
                    int status, const char *what);

/* The value of key in map, or NULL. */
yaml_node_t *felds_yaml_lookup(struct felds_yaml_in *in, yaml_node_t *map, const char *key);

/* Every key of map is one of known (NULL-ended): a misspelt key would be dropped unseen.
 * section prefixes the key in the message. */
int felds_yaml_known_keys(struct felds_yaml_in *in, yaml_node_t *map, const char *const *known,
                          const char *section);

/* A scalar's text, or NULL for another node. */
const char *felds_yaml_text(const yaml_node_t *node);

/* A plain number. */
int felds_yaml_number(struct felds_yaml_in *in, yaml_node_t *node, const char *key, double *v);

#endif
