/* felds fuzzing — the experiment loader: any bytes as an experiment file, then finished and
 * written back as YAML. */
#include "fuzz.h"
#include "felds/config.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static struct felds_config cfg; /* large: off the stack */
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_config_load_string(&cfg, (const char *)data, (unsigned long)size, "fuzz", &err) ==
            FELDS_OK &&
        felds_config_finish(&cfg, &err) == FELDS_OK) {
        char *yaml = NULL;
        if (felds_config_to_yaml(&cfg, &yaml, &err) == FELDS_OK)
            felds_config_yaml_free(yaml);
    }
    return 0;
}
