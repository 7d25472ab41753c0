// libFuzzer entry point (scripts/fuzz.sh builds and runs it; docs/robustness.md).
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  polypipe::fuzz::run_input(data, size);
  return 0;
}
