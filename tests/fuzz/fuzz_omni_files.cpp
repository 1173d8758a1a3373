// libFuzzer harness: see fuzz_targets.h (fuzzOmniFiles). Run by scripts/fuzz.sh.
#include "fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  selfloc::fuzz::fuzzOmniFiles(data, size);
  return 0;
}
