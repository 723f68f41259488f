// libFuzzer target: the glTF reader (tinygltf), then the octree build and a few rays.
#include "fuzz_common.h"
#include "octrace/mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    octrace::fuzz::build_and_trace(octrace::parse_gltf("fuzz.gltf", octrace::fuzz::bytes_of(data, size)));
  } catch (const octrace::Error&) {
  }
  return 0;
}
