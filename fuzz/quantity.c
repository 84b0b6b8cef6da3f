/* felds fuzzing — the quantity and unit parsers: the input's first line as a value for each
 * kind of quantity, and as a unit. */
#include "fuzz.h"
#include "felds/units.h"

#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = malloc(size + 1);
    if (!text)
        return 0;
    memcpy(text, data, size);
    text[size] = '\0';
    static const char *const units[] = {"m", "kg", "s", "m/s^2", "N/m", "Ohm m", "rad", "",
                                        "A m^2", "mV/V"};
    for (size_t i = 0; i < sizeof units / sizeof units[0]; i++) {
        double v;
        felds_quantity_parse(text, units[i], &v, NULL);
    }
    struct felds_unit u;
    felds_unit_parse(text, &u, NULL);
    free(text);
    return 0;
}
