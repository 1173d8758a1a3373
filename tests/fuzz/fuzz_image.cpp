// libFuzzer harness: see fuzz_targets.h (fuzzImage). Run by scripts/fuzz.sh.
#include "fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  selfloc::fuzz::fuzzImage(data, size);
  return 0;
}
