/* felds — the on-disk cache of costly results (the pot core's force table, made by the FEM
 * in some seconds), so that a second run with the same inputs starts at once.
 *
 * Off until a directory is set: the CLI sets $XDG_CACHE_HOME/felds (or ~/.cache/felds).
 * Each entry is one file named by a 64-bit hash of a key, the text of everything the result
 * depends on; the file holds the key too, and an entry whose key differs is not used. Files
 * are written to a temporary name and renamed into place, so several processes may fill the
 * cache at once: each reads a whole entry or none.
 */
#ifndef FELDS_CACHE_H
#define FELDS_CACHE_H

#include "felds/export.h"

#include <stddef.h>

#include "felds/status.h"

FELDS_BEGIN_DECLS

/* Sets the cache's directory (copied; created with its parent when first written), or turns
 * the cache off with NULL or "". Not thread-safe: set it before any work starts.
 * FELDS_ERR_INVALID when the path is too long. */
int felds_cache_set_dir(const char *dir, struct felds_error *err);

/* The cache's directory, "" when off (static storage). */
const char *felds_cache_dir(void);

/* The path of the entry for key of the given kind ("table"): DIR/KIND-HASH.bin, into out of
 * size n, the directory made if need be. FELDS_ERR_UNSUPPORTED when the cache is off. */
int felds_cache_path(const char *kind, const char *key, char *out, size_t n,
                     struct felds_error *err);

FELDS_END_DECLS

#endif
