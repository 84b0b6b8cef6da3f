/* felds fuzzing — the CSV readers that take a file: a force table, a B-H curve, a series of
 * friction against time and the contact measurements, each given the input. */
#include "fuzz.h"
#include "felds/fem.h"
#include "felds/impact.h"
#include "felds/series.h"
#include "felds/table.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input_file(data, size, ".csv");
    if (!path)
        return 0;
    struct felds_force_table t;
    if (felds_force_table_read_csv(&t, path, NULL) == FELDS_OK) {
        double f[3], p[3] = {0.001, 0, 0.03};
        felds_force_table_eval(&t, p, f);
        felds_force_table_free(&t);
    }
    struct felds_bh m;
    if (felds_bh_read_csv(&m, path, NULL) == FELDS_OK) {
        felds_bh_h(&m, 1.0);
        felds_bh_free(&m);
    }
    struct felds_series s;
    if (felds_series_read_csv(&s, path, "t", "s", "friction", "N", NULL) == FELDS_OK) {
        felds_series_eval(&s, 0.5);
        felds_series_free(&s);
    }
    struct felds_contact_stats c;
    felds_contact_from_measurements(path, &c, NULL);
    return 0;
}
