/* felds fuzzing — the detector: the bytes as a square grey frame, as large as they fill (at
 * least 16 x 16), searched for the probe. */
#include "fuzz.h"
#include "felds/track.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    int side = 16;
    while ((size_t)(side + 1) * (side + 1) <= size && side < 256)
        side++;
    if ((size_t)side * side > size)
        return 0;
    struct felds_detect_options opt;
    felds_detect_options_default(&opt);
    opt.r_min = 3, opt.r_max = side / 2;
    struct felds_circle c;
    felds_detect_circle(data, side, side, &opt, &c, NULL);
    return 0;
}
