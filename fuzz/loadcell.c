/* felds fuzzing — the load-cell reader (LabVIEW measurement files and delimited text, the
 * separators and decimal comma detected, or a rate given) and the analysis of what it reads. */
#include "fuzz.h"
#include "felds/loadcell.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input_file(data, size, ".txt");
    if (!path)
        return 0;
    static const struct felds_loadcell_read_options ways[] = {{-1, 0}, {1, 0}, {0, 1000}};
    for (size_t i = 0; i < sizeof ways / sizeof ways[0]; i++) {
        struct felds_loadcell_recording rec;
        if (felds_loadcell_read(path, &ways[i], &rec, NULL) != FELDS_OK)
            continue;
        struct felds_loadcell_analysis a;
        if (felds_loadcell_to_newtons(&rec, 2.94, NULL) == FELDS_OK &&
            felds_loadcell_analyse(&rec, NULL, &a, NULL) == FELDS_OK)
            felds_loadcell_analysis_free(&a);
        felds_loadcell_recording_free(&rec);
    }
    return 0;
}
