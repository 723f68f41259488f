// Save -> load gives the same structure; damaged files are rejected with a reason.
#include <gtest/gtest.h>

#include <fstream>

#include <cmath>
#include <cstring>

#include "../fuzz/oct_checksums.h"
#include "helpers.h"
#include "octrace/file_io.h"
#include "octrace/error.h"
#include "octrace/backend.h"
#include "octrace/statistics.h"

namespace octrace::test {
namespace {

template <class T>
bool same_bytes(const LargeArray<T>& a, const LargeArray<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

TEST(OctreeFile, SaveLoadIsIdentity) {
  const Octree o = build_octree(make_procedural_scene({10000, 2}));
  const std::string path = ::testing::TempDir() + "scene.oct";
  save_octree(o, path);
  const Octree back = load_octree(path);
  EXPECT_TRUE(same_bytes(o.cells(), back.cells()));  // the records' slab words derived again, the same
  EXPECT_TRUE(same_bytes(o.triangles(), back.triangles()));
  EXPECT_EQ(o.references(), back.references());
  EXPECT_TRUE(same_bytes(o.cube_map(), back.cube_map()));
  EXPECT_TRUE(same_bytes(o.leaf_keys(), back.leaf_keys()));
  EXPECT_TRUE(same_bytes(o.leaf_cells(), back.leaf_cells()));
  // The loader derives these from what its validation found, the build from its own arrays.
  EXPECT_TRUE(same_bytes(o.locate_table(), back.locate_table()));
  EXPECT_TRUE(same_bytes(o.bounds_map(), back.bounds_map()));
  EXPECT_EQ(std::memcmp(o.scene_lo(), back.scene_lo(), sizeof o.scene_lo()), 0);
  EXPECT_EQ(std::memcmp(o.scene_hi(), back.scene_hi(), sizeof o.scene_hi()), 0);
  EXPECT_EQ(std::memcmp(o.dop_lo(), back.dop_lo(), sizeof o.dop_lo()), 0);
  EXPECT_EQ(std::memcmp(o.dop_hi(), back.dop_hi(), sizeof o.dop_hi()), 0);
  EXPECT_EQ(o.root_size(), back.root_size());
  EXPECT_EQ(o.stats().leaves_unbalanced, back.stats().leaves_unbalanced);
  EXPECT_EQ(o.source_triangles(), back.source_triangles());
}

void expect_rejected(const std::string& name, const std::string& bytes, const std::string& fragment) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path, std::ios::binary) << bytes;
  try {
    load_octree(path);
    ADD_FAILURE() << name << " loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(OctreeFile, RejectsDamagedFiles) {
  constexpr size_t kHeader = 184;  // the header's size in versions 4 to 7
  const std::string path = ::testing::TempDir() + "good.oct";
  save_octree(build_octree(random_soup(300, 1)), path);
  const std::string good = io::read_file_bytes(path);
  auto flipped = [&](size_t at) {
    std::string b = good;
    b[at] ^= 0x40;
    return b;
  };
  expect_rejected("short.oct", good.substr(0, 100), "shorter than its header");
  expect_rejected("magic.oct", flipped(0), "bad magic");
  std::string version = good;
  version[8] = 9;
  expect_rejected("version.oct", version, "file format version 9, this octrace reads version 7");
  version[8] = 6;  // the format before this one (records without their box): named, with the fix
  expect_rejected("version6.oct", version, "this octrace reads version 7: rebuild it with `octrace build`");
  expect_rejected("header.oct", flipped(40), "checksum");
  // An absurd leaf count with right checksums: refused by the cells' size, before any allocation
  // by it (the leaves have no array of their own since version 7).
  std::string leaves = good;
  const uint64_t absurd = 0xFFFFFFF0u;
  std::memcpy(leaves.data() + 72, &absurd, 8);
  fuzz::fix_checksums(leaves);
  expect_rejected("leaves.oct", leaves, "corrupt header (4294967280 leaves in");
  expect_rejected("truncated.oct", good.substr(0, good.size() - 4), "bytes, its header describes " + std::to_string(good.size()) + " (truncated or corrupt)");
  expect_rejected("longer.oct", good + "xxxx", "truncated or corrupt");
  expect_rejected("cells.oct", flipped(kHeader + 10), "corrupt cells");
  uint64_t cell_words = 0;
  std::memcpy(&cell_words, good.data() + 56, 8);
  expect_rejected("coords.oct", flipped(kHeader + 4 * cell_words + 1), "corrupt triangles");
  constexpr size_t kTable = 48;  // the geometry table (since version 5), here with empty arrays
  expect_rejected("map.oct", flipped(good.size() - kTable - 3), "corrupt cube map");
  expect_rejected("table.oct", flipped(good.size() - 3), "corrupt geometry table");
  expect_rejected("notable.oct", good.substr(0, good.size() - kTable), "truncated or corrupt");
  expect_rejected("none.oct", "", "shorter than its header");
}

// Several geometries, one with polygons: the file keeps which geometry and face each triangle is.
TEST(OctreeFile, KeepsGeometriesAndFaces) {
  Mesh scene = random_soup(40, 3);
  Mesh hexagon;
  for (int k = 0; k < 6; ++k) hexagon.positions.insert(hexagon.positions.end(), {std::cos(k * 1.0472f), std::sin(k * 1.0472f), 2.0f});
  hexagon.indices = {0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5};
  hexagon.faces = {7, 7, 7, 7};  // four triangles of the file's face 7
  EXPECT_EQ(scene.append_geometry(hexagon), 1u);
  const std::string path = ::testing::TempDir() + "geometries.oct";
  save_octree(build_octree(scene), path);
  const Mesh back = mesh_from_octree(load_octree(path));
  ASSERT_EQ(back.geometry_first, (std::vector<uint32_t>{0, 40}));
  EXPECT_EQ(back.geometry_of(39), 0u);
  EXPECT_EQ(back.geometry_of(41), 1u);
  EXPECT_EQ(back.face_of(39), 39u);
  EXPECT_EQ(back.face_of(43), 7u);
  // A table whose geometries do not start in order is refused, checksums and all right.
  std::string bytes = io::read_file_bytes(path);
  const size_t second = bytes.size() - 4 * (44 + 2) + 4;  // geometry_first[1], before the 44 faces
  const uint32_t wrong = 50;
  std::memcpy(bytes.data() + second, &wrong, 4);
  fuzz::fix_checksums(bytes);
  expect_rejected("order.oct", bytes, "geometry 1 starts at triangle 50");
}

}  // namespace
}  // namespace octrace::test
