// The triangles' k-DOP, which start_walk uses to cull rays and to end walks (octree_view.h):
// its derived slabs hold every vertex, and the rays most likely to be culled wrongly, those
// that graze the mesh's extreme vertices along each slab from near and from very far, get
// exactly the brute force's answers.
#include <filesystem>

#include "helpers.h"
#include "octrace/device/traverse_octree.h"

namespace octrace::test {
namespace {

constexpr float kNormals[kDopDirections][3] = {{1, 1, 0}, {1, -1, 0}, {1, 0, 1},  {1, 0, -1}, {0, 1, 1},
                                               {0, 1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {-1, 1, 1}};

TEST(PropertyDop, DotsFollowTheNormals) {
  const float p[3] = {0.25f, -3.5f, 7.0f};
  float out[kDopDirections];
  dop_dots(p, out);
  for (int k = 0; k < kDopDirections; ++k) EXPECT_EQ(out[k], kNormals[k][0] * p[0] + kNormals[k][1] * p[1] + kNormals[k][2] * p[2]) << k;
}

void expect_slabs_hold_vertices(const Mesh& mesh, const Octree& o) {
  for (size_t i = 0; i < mesh.positions.size(); i += 3) {
    float p[3], n[kDopDirections];
    for (int a = 0; a < 3; ++a) p[a] = (mesh.positions[i + a] - o.root_lo()[a]) / o.root_size();
    dop_dots(p, n);
    for (int k = 0; k < kDopDirections; ++k) ASSERT_TRUE(o.dop_lo()[k] <= n[k] && n[k] <= o.dop_hi()[k]) << "vertex " << i / 3 << ", slab " << k;
  }
}

/// Rays through the extreme vertices of every slab, at right angles to its normal (grazing
/// it) and at random angles, from 1 to 10^4 scene sizes away.
std::vector<Ray> grazing_rays(const Mesh& mesh, uint32_t seed) {
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  const Vec3 ext = hi - lo;
  const float size = std::sqrt(dot(ext, ext));
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  std::vector<Ray> rays;
  for (int k = 0; k < kDopDirections; ++k) {
    const Vec3 n{kNormals[k][0], kNormals[k][1], kNormals[k][2]};
    for (float side : {-1.0f, 1.0f}) {
      size_t best = 0;
      for (size_t i = 0; i < mesh.vertex_count(); ++i)
        if (side * dot(n, mesh.vertex(i)) > side * dot(n, mesh.vertex(best))) best = i;
      const Vec3 v = mesh.vertex(best);
      for (float distance : {1.0f, 10.0f, 100.0f, 1e3f, 1e4f})
        for (int j = 0; j < 40; ++j) {
          Vec3 g{normal(rng), normal(rng), normal(rng)};
          if (j % 2 == 0) g = cross(g, n);  // along the slab's plane
          g = g * (1.0f / std::sqrt(dot(g, g)));
          const Vec3 org = v - g * (distance * size);
          rays.push_back({org, 0.0f, v - org, kInf});
        }
    }
  }
  return rays;
}

void expect_grazing_rays_exact(const Mesh& mesh, const std::string& label) {
  const Octree o = build_octree(mesh);
  expect_slabs_hold_vertices(mesh, o);
  const auto rays = grazing_rays(mesh, 71);
  const size_t hits = expect_same_as_brute_force(o, mesh.triangles(), rays, label);
  EXPECT_GT(hits, rays.size() / 4) << label << ": rays aimed at vertices should mostly hit";
}

TEST(PropertyDop, GrazingRaysOnASoup) {
  Mesh mesh = random_soup(2000, 72);
  add_degenerates(mesh, 100, 73);
  expect_grazing_rays_exact(mesh, "soup");
}

TEST(PropertyDop, GrazingRaysOnTheBuiltInScene) { expect_grazing_rays_exact(make_procedural_scene({30000, 6}), "built-in"); }

TEST(PropertyDop, GrazingRaysOnTheBunny) {
  const std::string file = mesh_path("bun_zipper_le.ply");
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not present";
  expect_grazing_rays_exact(load_mesh(file), "bunny");
}

TEST(PropertyDop, NoTrianglesCullEveryRay) {
  const Octree o = build_octree(Mesh{});
  for (int k = 0; k < kDopDirections; ++k) EXPECT_EQ(o.dop_lo()[k], 1e30f);
  const Ray r{{-1, 0.5f, 0.5f}, 0.0f, {1, 0, 0}, kInf};
  EXPECT_EQ(start_walk(o.view(), r).cell, kNoCell);
}

}  // namespace
}  // namespace octrace::test
