/* felds — figures: the calls, which load the figures module (mod_plot.c, PLplot) on first
 * use, so that nothing else loads PLplot and cairo. */
#include "felds/plot.h"
#include "felds/module.h"
#include "felds/status.h"

typedef int plot_write_fn(const struct felds_plot *, const char *, struct felds_error *);
typedef int map_write_fn(const struct felds_plot_map *, const char *, struct felds_error *);

static felds_module_fn entry(const char *symbol, struct felds_error *err)
{
#ifdef FELDS_HAVE_PLOT
    return felds_module_function("plot", symbol, err);
#else
    (void)symbol;
    felds_error_set(err, FELDS_ERR_UNSUPPORTED,
                    "felds was built without figures (PLplot: -DFELDS_PLOT=ON)");
    return NULL;
#endif
}

int felds_plot_write(const struct felds_plot *plot, const char *path, struct felds_error *err)
{
    plot_write_fn *write = (plot_write_fn *)entry("felds_plot_module_write", err);
    return write ? write(plot, path, err) : FELDS_ERR_UNSUPPORTED;
}

int felds_plot_map_write(const struct felds_plot_map *map, const char *path,
                         struct felds_error *err)
{
    map_write_fn *write = (map_write_fn *)entry("felds_plot_module_map_write", err);
    return write ? write(map, path, err) : FELDS_ERR_UNSUPPORTED;
}
