// The libFuzzer entry of one target; TOWERSCAN_FUZZ_ENTRY names its function in FuzzTargets.h.
#include "tests/fuzz/FuzzTargets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)towerscan::fuzz::TOWERSCAN_FUZZ_ENTRY(data, size);
  return 0;
}
