// libFuzzer harness: see fuzz_targets.h (fuzzSegmentMap). Run by scripts/fuzz.sh.
#include "fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  selfloc::fuzz::fuzzSegmentMap(data, size);
  return 0;
}
