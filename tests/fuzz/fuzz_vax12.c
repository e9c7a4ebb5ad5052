/* libFuzzer target: the virtual AX-12's instruction receiver and executor
 * (tests/fuzz/run.sh). */
#include <stdlib.h>

#include "harness_vax12.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (harness_vax12(data, size)) abort();
    return 0;
}
