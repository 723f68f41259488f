// libFuzzer target: the .npy readers, rays and triangle indices (trace --skip).
#include "fuzz_common.h"
#include "octrace/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes = octrace::fuzz::bytes_of(data, size);
  try {
    octrace::io::parse_rays_npy("fuzz.npy", bytes);
  } catch (const octrace::Error&) {
  }
  try {
    octrace::io::parse_prims_npy("fuzz.npy", bytes, 16, 100);
  } catch (const octrace::Error&) {
  }
  return 0;
}
