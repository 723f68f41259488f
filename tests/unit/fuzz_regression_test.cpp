// Inputs the fuzzers once crashed on (fuzz/regressions/), replayed through the same path: each
// must now load, or fail with octrace::Error -- never crash (the sanitizer build checks UB too).
#include <gtest/gtest.h>

#include <filesystem>

#include "../fuzz/oct_checksums.h"
#include "octrace/file_io.h"
#include "octrace/npy.h"
#include "octrace/error.h"
#include "octrace/octree.h"
#include "cpu/trace.h"

namespace octrace {
namespace {

TEST(FuzzRegressions, EveryInputFailsCleanly) {
  size_t replayed = 0;
  for (const auto& entry : std::filesystem::directory_iterator(OCTRACE_FUZZ_REGRESSIONS)) {
    const std::string path = entry.path().string(), ext = entry.path().extension().string();
    std::string bytes = io::read_file_bytes(path);
    SCOPED_TRACE(path);
    try {
      if (ext == ".oct") {
        if (!bytes.empty() && bytes[0] & 1) fuzz::fix_checksums(bytes);
        const Octree o = parse_octree(path, bytes);
        Ray r{{-1, 0.5f, 0.5f}, 0, {1, 0, 0}, kInf};
        Hit h;
        trace(o, &r, &h, 1);
      } else if (ext == ".ply") {
        build_octree(parse_ply(path, bytes));
      } else if (ext == ".obj") {
        build_octree(parse_obj(path, bytes));
      } else if (ext == ".stl") {
        build_octree(parse_stl(path, bytes));
      } else if (ext == ".off") {
        build_octree(parse_off(path, bytes));
      } else if (ext == ".gltf" || ext == ".glb") {
        build_octree(parse_gltf(path, bytes));
      } else if (ext == ".npy") {
        io::parse_rays_npy(path, bytes);
      } else {
        continue;
      }
    } catch (const Error&) {
    }
    ++replayed;
  }
  EXPECT_GE(replayed, 1u);
}

}  // namespace
}  // namespace octrace
