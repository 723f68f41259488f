// Octree walk vs brute force, ray by ray, on seeded random scenes.
#include "helpers.h"

namespace octrace::test {
namespace {

struct Case {
  uint32_t seed;
  uint32_t triangles;
  OctreeOptions options;
};

class PropertyRandomSoup : public ::testing::TestWithParam<Case> {};

TEST_P(PropertyRandomSoup, ClosestAndAnyHitMatchBruteForce) {
  const Case& c = GetParam();
  Mesh mesh = random_soup(c.triangles, c.seed);
  add_degenerates(mesh, c.triangles / 20, c.seed + 1);
  const Octree octree = build_octree(mesh, c.options);
  const auto tris = triangles_of(mesh);
  const auto rays = random_rays(mesh, 12000, c.seed + 2);
  const size_t hits = expect_same_as_brute_force(octree, tris, rays, "closest");
  EXPECT_GT(hits, rays.size() / 10) << "the test should exercise hits";
  EXPECT_LT(hits, rays.size()) << "the test should exercise misses";
  expect_same_as_brute_force(octree, tris, random_rays(mesh, 3000, c.seed + 3), "any", Query::Any);
}

// Shallow and deep trees, tiny and large leaves, a coarse cube map (many kNoCell texels).
INSTANTIATE_TEST_SUITE_P(Seeds, PropertyRandomSoup,
                         ::testing::Values(Case{1, 1500, {}}, Case{2, 3000, {6, 2, 0, 0, false}}, Case{3, 800, {9, 1, 0, 0, false}},
                                           Case{4, 2000, {8, 16, 2, 0, false}}, Case{5, 400, {3, 4, 1, 0, false}}));

TEST(PropertyClosedMesh, RaysFromInsideAllHitAndMatchBruteForce) {
  // Watertightness: every ray from inside a closed surface must hit it.
  const Mesh mesh = make_procedural_scene({10000, 7});
  const Octree octree = build_octree(mesh);
  const auto tris = triangles_of(mesh);
  std::mt19937 rng(11);
  std::normal_distribution<float> normal;
  std::vector<Ray> rays(20000);
  for (size_t i = 0; i < rays.size(); ++i) {
    Vec3 o{normal(rng), normal(rng), normal(rng)};
    o = o * (0.5f * std::uniform_real_distribution<float>(0.0f, 1.0f)(rng) / std::sqrt(dot(o, o)));  // inside: radius >= 0.55
    rays[i] = {o, 0.0f, {normal(rng), normal(rng), normal(rng)}, kInf};
  }
  std::vector<Hit> hits(rays.size());
  trace(octree, rays.data(), hits.data(), rays.size());
  size_t missed = 0;
  for (const Hit& h : hits) missed += !h.hit();
  EXPECT_EQ(missed, 0u);
  expect_same_as_brute_force(octree, tris, rays, "inside");
}

TEST(PropertyClosedMesh, RaysFromSurfacePoints) {
  // Shadow and bounce rays leave a surface point; with tmin = 0 they may hit their own
  // triangle at t ~ 0, with a small tmin they must not.
  const Mesh mesh = make_procedural_scene({10000, 3});
  const Octree octree = build_octree(mesh);
  const auto tris = triangles_of(mesh);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> normal;
  std::vector<Ray> rays(20000);
  for (size_t i = 0; i < rays.size(); ++i) {
    const Triangle& t = tris[rng() % tris.size()];
    float u = unit(rng), v = unit(rng);
    if (u + v > 1.0f) { u = 1.0f - u; v = 1.0f - v; }
    const Vec3 p = t.v0 + (t.v1 - t.v0) * u + (t.v2 - t.v0) * v;
    rays[i] = {p, i % 2 ? 1e-4f : 0.0f, {normal(rng), normal(rng), normal(rng)}, kInf};
  }
  expect_same_as_brute_force(octree, tris, rays, "surface");
  expect_same_as_brute_force(octree, tris, rays, "surface any", Query::Any);
}

}  // namespace
}  // namespace octrace::test
