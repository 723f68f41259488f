// libFuzzer target: the .oct loader (checksums are recomputed over the input so that mutations
// reach the structural validation, not only the checksum test), then a few rays.
#include "fuzz_common.h"
#include "oct_checksums.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes = octrace::fuzz::bytes_of(data, size);
  if (size > 0 && data[0] & 1) octrace::fuzz::fix_checksums(bytes);
  try {
    octrace::fuzz::trace_a_few(octrace::parse_octree("fuzz.oct", bytes));
  } catch (const octrace::Error&) {
  }
  return 0;
}
