/* felds — the parts of felds that load on demand.
 *
 * Gmsh and CHOLMOD (the FEM), PLplot (figures), Open MPI (the CLI's processes) and libpng
 * with FFmpeg (media) pull in some hundred shared libraries between them. They are built into modules of their own,
 * loaded the first time a call needs one, so that everything else starts without them:
 * felds-NAME.so in the folder felds-modules beside libfelds (build tree and installation
 * alike). A loaded module stays loaded for the life of the process.
 */
#ifndef FELDS_MODULE_H
#define FELDS_MODULE_H

#include "felds/export.h"

FELDS_BEGIN_DECLS

struct felds_error;

/* Any function's type, to be cast to the entry point's own. */
typedef void (*felds_module_fn)(void);

/* The function SYMBOL of module NAME ("fem", "plot", "mpi", "media"), loading the module on first use.
 * Thread-safe. NULL with err set (FELDS_ERR_UNSUPPORTED, naming the file and why) when the
 * module is not there or does not define the symbol. */
felds_module_fn felds_module_function(const char *name, const char *symbol,
                                      struct felds_error *err);

FELDS_END_DECLS

#endif
