// The scene bounds' cube map (src/octree/bounds_map.cpp) and the start leaf it gives: every
// texel that names a leaf lies in that leaf's closed box, the map knows nearly all of each face,
// and whichever way start_walk finds the first leaf (the root's map, the bounds map or the
// search), that leaf's closed box holds the point where the walk begins.
#include <filesystem>

#include "helpers.h"
#include "octrace/device/traverse_octree.h"
#include "render/camera.h"

namespace octrace::test {
namespace {

LeafBox box_of(const Octree& o, uint32_t address) { return record_box(o.cells().data() + address); }

bool holds(const LeafBox& b, const float p[3]) {
  for (int a = 0; a < 3; ++a)
    if (!(b.lo[a] <= p[a] && p[a] <= b.lo[a] + b.size)) return false;
  return true;
}

void expect_texels_inside_their_leaves(const Octree& o, const std::string& label, double min_known = 0.99) {
  ASSERT_FALSE(o.bounds_map().empty()) << label;
  const float res = static_cast<float>(1u << o.bounds_level());
  size_t known = 0;
  for (int face = 0; face < 6; ++face) {
    const int a = face / 2, b = (a + 1) % 3, c = (a + 2) % 3;
    const float plane = face & 1 ? o.scene_hi()[a] : o.scene_lo()[a];
    const BoundsFace& f = o.bounds_faces()[face];
    for (uint32_t y = 0; y < f.n[1]; ++y)
      for (uint32_t x = 0; x < f.n[0]; ++x) {
        const uint32_t address = o.bounds_map()[f.first + y * f.n[0] + x];
        if (address == kNoCell) continue;
        ++known;
        const LeafBox box = box_of(o, address);
        const float b0 = static_cast<float>(f.lo[0] + x) / res, c0 = static_cast<float>(f.lo[1] + y) / res;
        ASSERT_TRUE(box.lo[a] <= plane && plane <= box.lo[a] + box.size) << label << " face " << face;
        ASSERT_TRUE(box.lo[b] <= b0 && b0 + 1.0f / res <= box.lo[b] + box.size) << label << " face " << face << " texel " << x;
        ASSERT_TRUE(box.lo[c] <= c0 && c0 + 1.0f / res <= box.lo[c] + box.size) << label << " face " << face << " texel row " << y;
      }
  }
  // The level is chosen so that leaves no finer than the grid hold all but 2^-10 of the area
  // (or it is the finest allowed).
  EXPECT_GE(static_cast<double>(known), min_known * static_cast<double>(o.bounds_map().size())) << label;
}

/// Counts the rays that began on the scene's bounds; every start leaf must hold its start point.
size_t expect_start_leaves_hold_start_points(const Octree& o, const std::vector<Ray>& rays, const std::string& label) {
  const OctreeView v = o.view();
  size_t on_bounds = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const WalkRay w = start_walk(v, rays[i]);
    if (w.cell == kNoCell) continue;
    bool on_face = false;
    for (int a = 0; a < 3; ++a) on_face |= w.org[a] == o.scene_lo()[a] || w.org[a] == o.scene_hi()[a];
    on_bounds += on_face;
    if (!holds(box_of(o, w.cell), w.org)) {
      ADD_FAILURE() << label << " ray " << i << ": start point (" << w.org[0] << ", " << w.org[1] << ", " << w.org[2]
                    << ") outside its first leaf";
      return on_bounds;
    }
  }
  return on_bounds;
}

TEST(PropertyBoundsMap, RandomSoup) {
  Mesh mesh = random_soup(3000, 61);
  add_degenerates(mesh, 200, 62);
  const Octree o = build_octree(mesh);
  expect_texels_inside_their_leaves(o, "soup");
  EXPECT_GT(expect_start_leaves_hold_start_points(o, random_rays(mesh, 40000, 63), "soup"), 1000u);
}

TEST(PropertyBoundsMap, FlatMeshAndAxisRays) {
  // Every triangle in the plane z = 0.3: the bounds are 2^-15 thick along z, and rays along the
  // axes meet their faces edge-on or head-on.
  Mesh mesh = random_soup(500, 64);
  for (size_t k = 2; k < mesh.positions.size(); k += 3) mesh.positions[k] = 0.3f;
  const Octree o = build_octree(mesh);
  expect_texels_inside_their_leaves(o, "flat");
  std::vector<Ray> rays = random_rays(mesh, 20000, 65);
  for (size_t i = 0; i < rays.size(); i += 2) rays[i].dir[static_cast<int>(i / 2 % 3)] = 0.0f;
  EXPECT_GT(expect_start_leaves_hold_start_points(o, rays, "flat"), 1000u);
}

TEST(PropertyBoundsMap, LeavesFinerThanTheGridOnAFace) {
  // Thousands of tiny triangles in a small patch of the low x face: its leaves are much finer
  // than the grid the map chooses for the rest, so the patch stays kNoCell, beside texels that
  // name coarser leaves.
  Mesh mesh = random_soup(500, 67);
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  std::mt19937 rng(68);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (uint32_t t = 0; t < 2000; ++t) {  // a patch of 1/300 of the face's side: below 2^-10 of its area
    const float y = 0.5f + 0.003f * unit(rng), z = 0.5f + 0.003f * unit(rng), x = lo.x - 1e-4f * unit(rng), e = 1e-4f;
    const auto base = static_cast<uint32_t>(mesh.vertex_count());
    const float corners[9] = {x, y, z, x + e, y, z, x, y + e, z + e};
    mesh.positions.insert(mesh.positions.end(), corners, corners + 9);
    mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2});
  }
  const Octree o = build_octree(mesh);
  expect_texels_inside_their_leaves(o, "fine face", 0.0);
  size_t unknown = 0;
  for (uint32_t t : o.bounds_map()) unknown += t == kNoCell;
  EXPECT_GT(unknown, 0u) << "the test meant to leave texels to the search; level " << o.bounds_level() << ", " << o.bounds_map().size() << " texels";
  EXPECT_GT(expect_start_leaves_hold_start_points(o, random_rays(mesh, 40000, 69), "fine face"), 1000u);
}

TEST(PropertyBoundsMap, BuiltInSceneFromTheCamera) {
  const Mesh mesh = make_procedural_scene({60000, 5});
  const Octree o = build_octree(mesh);
  expect_texels_inside_their_leaves(o, "built-in");
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  const auto rays = primary_rays(frame_box(lo, hi, 40.0f, 160, 120));
  EXPECT_GT(expect_start_leaves_hold_start_points(o, rays, "built-in primary"), rays.size() / 4);
}

TEST(PropertyBoundsMap, Bunny) {
  const std::string file = mesh_path("bun_zipper_le.ply");
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not present";
  const Mesh mesh = load_mesh(file);
  const Octree o = build_octree(mesh);
  expect_texels_inside_their_leaves(o, "bunny");
  EXPECT_GT(expect_start_leaves_hold_start_points(o, random_rays(mesh, 40000, 66), "bunny"), 1000u);
}

TEST(PropertyBoundsMap, NoTrianglesNoMap) {
  const Octree o = build_octree(Mesh{});
  EXPECT_TRUE(o.bounds_map().empty());
  EXPECT_EQ(o.view().bounds_res, 0u);
  const Ray r{{-1, 0.5f, 0.5f}, 0.0f, {1, 0, 0}, kInf};
  EXPECT_FALSE(trace_octree(o.view(), r).hit());
}

}  // namespace
}  // namespace octrace::test
