/* felds — loading the modules that hold the heavy dependencies (felds/module.h). */
#define _GNU_SOURCE /* dladdr */
#include "felds/module.h"
#include "felds/status.h"

#include <dlfcn.h>
#include <limits.h>
#include <stdio.h>
#include <string.h>
#include <threads.h>

static once_flag lock_once = ONCE_FLAG_INIT;
static mtx_t lock;

static void lock_init(void)
{
    mtx_init(&lock, mtx_plain);
}

/* The folder of libfelds itself, found from the address of one of its objects: the modules
 * sit beside it wherever the library was installed or built. */
static int module_path(const char *name, char *path, size_t size)
{
    static const char anchor = 0;
    Dl_info info;
    if (!dladdr(&anchor, &info) || !info.dli_fname)
        return -1;
    const char *slash = strrchr(info.dli_fname, '/');
    int dir = slash ? (int)(slash - info.dli_fname) : 1;
    int n = snprintf(path, size, "%.*s/felds-modules/felds-%s.so", dir,
                     slash ? info.dli_fname : ".", name);
    return n > 0 && (size_t)n < size ? 0 : -1;
}

/* A module's handle, loaded once. Global symbols: Open MPI's own plug-ins look for libmpi's. */
static void *module_handle(const char *name, struct felds_error *err)
{
    static struct {
        char name[16];
        void *handle;
    } loaded[8];
    static int n_loaded;
    for (int i = 0; i < n_loaded; i++)
        if (strcmp(loaded[i].name, name) == 0)
            return loaded[i].handle;
    char path[PATH_MAX];
    if (strlen(name) >= sizeof loaded[0].name || module_path(name, path, sizeof path)) {
        felds_error_set(err, FELDS_ERR_UNSUPPORTED, "cannot locate felds's module '%s'", name);
        return NULL;
    }
    void *h = dlopen(path, RTLD_NOW | RTLD_GLOBAL);
    if (!h) {
        const char *why = dlerror();
        felds_error_set(err, FELDS_ERR_UNSUPPORTED, "cannot load felds's module %s: %s", path,
                        why ? why : "unknown reason");
        return NULL;
    }
    if (n_loaded < (int)(sizeof loaded / sizeof loaded[0])) {
        strcpy(loaded[n_loaded].name, name);
        loaded[n_loaded++].handle = h;
    }
    return h;
}

felds_module_fn felds_module_function(const char *name, const char *symbol, struct felds_error *err)
{
    call_once(&lock_once, lock_init);
    mtx_lock(&lock);
    void *h = module_handle(name, err), *p = NULL;
    if (h && !(p = dlsym(h, symbol)))
        felds_error_set(err, FELDS_ERR_UNSUPPORTED, "felds's module '%s' has no %s", name, symbol);
    mtx_unlock(&lock);
    /* dlsym's object pointer as a function pointer: POSIX gives them one representation */
    _Static_assert(sizeof(felds_module_fn) == sizeof(void *), "function pointers differ");
    felds_module_fn f = NULL;
    memcpy(&f, &p, sizeof f);
    return f;
}
