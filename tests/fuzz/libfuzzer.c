/* libfuzzer.c - libFuzzer's entry point for one harness, chosen at compile
 * time: clang -fsanitize=fuzzer -DFUZZ_TARGET=fuzz_scene ... (make fuzz). A
 * broken property is a crash to libFuzzer: the harness has printed it. */
#include "fuzz.h"
#include <stdlib.h>

#ifndef FUZZ_TARGET
#error "define FUZZ_TARGET to a harness function, e.g. -DFUZZ_TARGET=fuzz_scene"
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (FUZZ_TARGET(data, size)) abort();
    return 0;
}
