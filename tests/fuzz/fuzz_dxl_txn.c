/* libFuzzer target: driver transactions hearing arbitrary bytes
 * (tests/fuzz/run.sh). */
#include <stdlib.h>

#include "harness_dxl_txn.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (harness_dxl_txn(data, size)) abort();
    return 0;
}
