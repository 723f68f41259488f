// Faces with sixteen neighbors, octrace's 4:1 balance (cell::kMaxLevelStep): the built trees
// have them, the neighbor the walk picks behind one holds the point where the ray crosses that
// face, and rays that cross them get the brute force's answers.
#include <filesystem>

#include "helpers.h"
#include "octrace/device/traverse_octree.h"
#include "octrace/statistics.h"

namespace octrace::test {
namespace {

/// Walks each ray as trace_octree() does, without triangles, and checks every exit through a
/// face of sixteen: the chosen leaf's closed box holds the crossing point of the ray's line
/// with the exit plane, computed in double, up to `slack` (rounding of a pick at a quarter
/// line). Returns the rays that crossed at least one such face.
std::vector<Ray> rays_through_sixteen(const Octree& octree, const std::vector<Ray>& rays, size_t& crossings) {
  const OctreeView v = octree.view();
  constexpr double kSlack = 1e-5;  // root units: the walk's rounding is near 2^-24
  std::vector<Ray> through;
  crossings = 0;
  for (const Ray& ray : rays) {
    const WalkRay w = start_walk(v, ray);
    bool crossed = false;
    uint32_t address = w.cell;
    for (uint32_t step = 0; address != kNoCell && step < v.leaf_count; ++step) {
      const uint32_t* rec = v.cells + address;
      const LeafBox box = record_box(rec);
      const LeafExit e = leaf_exit(w, box, w.tau_end);
      if (e.stop) break;
      const uint32_t next = next_leaf(rec, e, w, box);
      if (next != kNoCell && cell::neighbor_count(rec[cell::kNeighborCounts], e.face) == 16) {
        ++crossings;
        crossed = true;
        const int a = e.face >> 1;
        const double plane = box.lo[a] + ((e.face & 1) ? box.size : 0.0f);
        const double tau = (plane - w.org[a]) / w.dir[a];
        const LeafBox picked = record_box(v.cells + next);
        for (int k = 0; k < 3; ++k) {
          const double p = w.org[k] + tau * w.dir[k];
          EXPECT_GE(p, picked.lo[k] - kSlack) << "axis " << k << " of the crossing, face " << e.face;
          EXPECT_LE(p, picked.lo[k] + picked.size + kSlack) << "axis " << k << " of the crossing, face " << e.face;
        }
      }
      address = next;
    }
    if (crossed) through.push_back(ray);
  }
  return through;
}

void expect_sixteen_faces_walked_exactly(const Mesh& mesh, const std::vector<Ray>& rays, const std::string& label) {
  const Octree octree = build_octree(mesh);
  EXPECT_GT(compute_statistics(octree).sixteen_faces, 0u) << label << ": the test needs faces of sixteen";
  size_t crossings = 0;
  const std::vector<Ray> through = rays_through_sixteen(octree, rays, crossings);
  EXPECT_GT(through.size(), rays.size() / 20) << label;
  expect_same_as_brute_force(octree, triangles_of(mesh), through, label + " through faces of sixteen");
}

TEST(PropertySixteen, BuiltTreesHaveThemAndFewerLeavesThanTwoToOne) {
  for (const Mesh& mesh : {make_procedural_scene({30000, 2}), random_soup(4000, 3)}) {
    const Octree octree = build_octree(mesh);
    EXPECT_GT(compute_statistics(octree).sixteen_faces, 0u);
    EXPECT_LT(octree.leaf_count(), count_leaves_2to1(mesh));
    EXPECT_GE(octree.leaf_count(), octree.stats().leaves_unbalanced);
  }
}

TEST(PropertySixteen, BuiltInSceneRandomRays) {
  const Mesh mesh = make_procedural_scene({30000, 2});
  expect_sixteen_faces_walked_exactly(mesh, random_rays(mesh, 20000, 5), "built-in");
}

TEST(PropertySixteen, SoupWithDegenerates) {
  Mesh mesh = random_soup(4000, 3);
  add_degenerates(mesh, 200, 4);
  expect_sixteen_faces_walked_exactly(mesh, random_rays(mesh, 20000, 6), "soup");
}

TEST(PropertySixteen, Bunny) {
  const std::string file = mesh_path("bun_zipper_le.ply");
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not present";
  const Mesh mesh = load_mesh(file);
  expect_sixteen_faces_walked_exactly(mesh, random_rays(mesh, 20000, 7), "bunny");
}

}  // namespace
}  // namespace octrace::test
