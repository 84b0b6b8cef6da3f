/* felds — small YAML files read as one document (yamlin.h). */
#include "yamlin.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int felds_yaml_fail(struct felds_yaml_in *in, const yaml_node_t *node, const char *key,
                    int status, const char *what)
{
    felds_error_set(in->err, status, "%s", what);
    felds_error_locate(in->err, in->path, node ? (int)node->start_mark.line + 1 : 0, key);
    return status;
}

int felds_yaml_load(const char *path, const char *kind, struct felds_yaml_in *in,
                    yaml_node_t **root, struct felds_error *err)
{
    memset(in, 0, sizeof *in);
    in->path = path, in->kind = kind, in->err = err;
    FILE *f = fopen(path, "rb");
    if (!f) {
        felds_error_set(err, FELDS_ERR_NOFILE, "cannot open: %s", strerror(errno));
        felds_error_locate(err, path, 0, NULL);
        return FELDS_ERR_NOFILE;
    }
    yaml_parser_t parser;
    if (!yaml_parser_initialize(&parser)) {
        fclose(f);
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory");
    }
    yaml_parser_set_input_file(&parser, f);
    int st = FELDS_OK;
    if (!yaml_parser_load(&parser, &in->doc)) {
        felds_error_set(err, FELDS_ERR_SYNTAX, "%s", parser.problem ? parser.problem : "bad YAML");
        felds_error_locate(err, path, (int)parser.problem_mark.line + 1, NULL);
        st = FELDS_ERR_SYNTAX;
    } else {
        yaml_document_t second;
        if (yaml_parser_load(&parser, &second)) {
            yaml_node_t *node = yaml_document_get_root_node(&second);
            if (node) {
                char what[96];
                snprintf(what, sizeof what, "a second YAML document: %s holds one", kind);
                st = felds_yaml_fail(in, node, NULL, FELDS_ERR_SYNTAX, what);
            }
            yaml_document_delete(&second);
        }
        *root = yaml_document_get_root_node(&in->doc);
        if (st == FELDS_OK && (!*root || (*root)->type != YAML_MAPPING_NODE)) {
            char what[96];
            snprintf(what, sizeof what, "%s is a mapping of keys", kind);
            st = felds_yaml_fail(in, *root, "", FELDS_ERR_SYNTAX, what);
        }
        if (st != FELDS_OK)
            yaml_document_delete(&in->doc);
    }
    yaml_parser_delete(&parser);
    fclose(f);
    return st;
}

void felds_yaml_free(struct felds_yaml_in *in)
{
    yaml_document_delete(&in->doc);
}

yaml_node_t *felds_yaml_lookup(struct felds_yaml_in *in, yaml_node_t *map, const char *key)
{
    for (yaml_node_pair_t *p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top;
         p++) {
        const char *k = felds_yaml_text(yaml_document_get_node(&in->doc, p->key));
        if (k && strcmp(k, key) == 0)
            return yaml_document_get_node(&in->doc, p->value);
    }
    return NULL;
}

int felds_yaml_known_keys(struct felds_yaml_in *in, yaml_node_t *map, const char *const *known,
                          const char *section)
{
    for (yaml_node_pair_t *p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top;
         p++) {
        yaml_node_t *k = yaml_document_get_node(&in->doc, p->key);
        const char *name = felds_yaml_text(k) ? felds_yaml_text(k) : "";
        int found = 0;
        for (int i = 0; known[i] && !found; i++)
            found = strcmp(name, known[i]) == 0;
        if (!found) {
            char key[96], what[96];
            snprintf(key, sizeof key, "%s%s%s", section, section[0] ? "." : "", name);
            snprintf(what, sizeof what, "unknown key in %s", in->kind);
            return felds_yaml_fail(in, k, key, FELDS_ERR_UNKNOWN_KEY, what);
        }
    }
    return FELDS_OK;
}

const char *felds_yaml_text(const yaml_node_t *node)
{
    return node && node->type == YAML_SCALAR_NODE ? (const char *)node->data.scalar.value : NULL;
}

int felds_yaml_number(struct felds_yaml_in *in, yaml_node_t *node, const char *key, double *v)
{
    char *end;
    const char *text = felds_yaml_text(node);
    if (!text)
        return felds_yaml_fail(in, node, key, FELDS_ERR_SYNTAX, "a number is expected");
    *v = strtod(text, &end);
    if (end == text || *end != '\0' || !isfinite(*v))
        return felds_yaml_fail(in, node, key, FELDS_ERR_SYNTAX, "not a number");
    return FELDS_OK;
}
