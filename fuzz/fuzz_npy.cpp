// libFuzzer target: the .npy ray reader.
#include "fuzz_common.h"
#include "octrace/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    octrace::io::parse_rays_npy("fuzz.npy", octrace::fuzz::bytes_of(data, size));
  } catch (const octrace::Error&) {
  }
  return 0;
}
