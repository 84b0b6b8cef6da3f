/* felds fuzzing — the image readers: the same bytes as a PNG, TIFF, BMP, PGM or PPM (told
 * apart by their first bytes, as felds_image_read does), and as 8 bits. */
#include "fuzz.h"
#include "felds/media.h"

#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_input_file(data, size, ".img");
    if (!path)
        return 0;
    struct felds_image im;
    if (felds_image_read(path, &im, NULL) == FELDS_OK) {
        unsigned char *px = malloc((size_t)im.width * im.height);
        if (px)
            felds_image_to_8(&im, felds_image_used_bits(&im), px);
        free(px);
        felds_image_free(&im);
    }
    return 0;
}
