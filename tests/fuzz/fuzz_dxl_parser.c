/* libFuzzer target: the driver's status packet parser (tests/fuzz/run.sh). */
#include <stdlib.h>

#include "harness_dxl_parser.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (harness_dxl_parser(data, size)) abort();
    return 0;
}
