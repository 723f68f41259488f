// The tests' reference (reference.h) skips triangles whose padded box the ray's line misses:
// it must give the plain brute force's answers, bit for bit, for both queries, on the rays
// where a cull could go wrong: along the axes (zero and negative-zero components), grazing
// faces, aimed exactly at vertices and edges from near and from far, with tiny and huge
// directions, from points on the triangles, and on triangles that are degenerate, huge, tiny
// or not finite; on a soup, and on a mesh whose blocks of nearby triangles are skipped whole;
// and leaving out a triangle it names (the skip tests' reference) as a plain loop leaves it out.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "hard_rays.h"
#include "helpers.h"

namespace octrace::test {
namespace {

std::vector<Triangle> awkward_triangles(const Mesh& mesh) {
  std::vector<Triangle> tris = mesh.triangles();
  const float nan = std::nanf(""), inf = kInf;
  auto n = static_cast<uint32_t>(tris.size());
  tris.push_back({{nan, 0.5f, 0.5f}, {0.5f, 0.6f, 0.5f}, {0.5f, 0.5f, 0.6f}, n++});
  tris.push_back({{inf, 0.5f, 0.5f}, {0.5f, 0.6f, 0.5f}, {0.5f, 0.5f, 0.6f}, n++});
  tris.push_back({{0.5f, -inf, 0.5f}, {0.5f, 0.6f, inf}, {0.5f, 0.5f, 0.6f}, n++});
  tris.push_back({{-1e4f, -1e4f, 0.3f}, {1e4f, -1e4f, 0.3f}, {0.0f, 1e4f, 0.3f}, n++});                // huge
  tris.push_back({{0.4f, 0.4f, 0.4f}, {0.4f + 1e-6f, 0.4f, 0.4f}, {0.4f, 0.4f + 1e-6f, 0.4f}, n++});  // tiny
  tris.push_back({{0.2f, 0.2f, 0.7f}, {0.8f, 0.2f, 0.7f}, {0.2f, 0.8f, 0.7f}, n++});                  // axis-aligned
  return tris;
}

std::vector<Ray> awkward_rays(const Mesh& mesh, const std::vector<Triangle>& tris, size_t n) {
  const Octree octree = build_octree(mesh);
  std::vector<Ray> rays = random_rays(mesh, n, 83);
  const std::vector<Ray> hard = hard_rays(mesh, octree, n, 84);
  rays.insert(rays.end(), hard.begin(), hard.end());
  std::mt19937 rng(85);
  std::normal_distribution<float> normal;
  for (size_t i = 0; i < n; ++i) {
    const Triangle& t = tris[rng() % (tris.size() - 6)];
    const float w[3] = {i % 3 == 0 ? 1.0f : 0.0f, i % 3 == 1 ? 0.5f : 0.25f, i % 3 == 2 ? 0.5f : 0.0f};  // a vertex or an edge
    const Vec3 target = i % 4 == 3 ? t.v1 : t.v0 * w[0] + t.v1 * w[1] + t.v2 * w[2] + t.v0 * (1.0f - w[0] - w[1] - w[2]);
    Vec3 g{normal(rng), normal(rng), normal(rng)};
    if (i % 5 == 0) g[static_cast<int>(i % 3)] = i % 2 ? 0.0f : -0.0f;
    const float distance = i % 4 == 0 ? 1e4f : i % 4 == 1 ? 3.0f : 1e-3f;
    const Vec3 org = target + g * (distance / std::sqrt(dot(g, g)));
    Vec3 d = target - org;
    if (i % 7 == 0) d = d * 1e-36f;
    if (i % 7 == 1) d = d * 1e34f;
    rays.push_back({org, 0.0f, d, kInf});
    rays.push_back({target, 0.0f, g, kInf});  // from a point on the triangle
  }
  for (size_t i = 0; i < rays.size(); i += 9) rays[i].tmax = 0.3f;
  return rays;
}

/// Every triangle but `without`, the loop leaving it out itself.
template <Query Q>
Hit plain_without(const std::vector<Triangle>& tris, const Ray& ray, int32_t without) {
  Nearest best;
  if (!is_valid(ray)) return best.hit;
  const RayShear shear = make_shear(ray);
  for (const Triangle& t : tris)
    if (static_cast<int32_t>(t.prim) != without && intersect(shear, t, ray.tmin, ray.tmax, best) && Q == Query::Any) break;
  return best.hit;
}

template <Query Q>
void expect_reference_is_brute_force(const std::vector<Triangle>& tris, const std::vector<Ray>& rays) {
  const Reference reference(tris);
  size_t wrong = 0, hits = 0, wrong_without = 0, asked_without = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const Hit culled = reference.trace<Q>(rays[i]), every = trace_brute_force<Q>(tris.data(), static_cast<uint32_t>(tris.size()), rays[i]);
    hits += every.hit();
    if (std::memcmp(&culled, &every, sizeof(Hit)) != 0 && ++wrong <= 5)
      ADD_FAILURE() << "ray " << i << ": culled prim " << culled.prim << " t " << culled.t << ", every triangle prim " << every.prim << " t "
                    << every.t;
    // Without the triangle it hit (every third such ray, for the time): the next one behind it.
    if (!every.hit() || i % 3 || Q == Query::Any) continue;
    ++asked_without;
    const Hit left = reference.trace<Q>(rays[i], every.prim), plain = plain_without<Q>(tris, rays[i], every.prim);
    if (std::memcmp(&left, &plain, sizeof(Hit)) != 0 && ++wrong_without <= 5)
      ADD_FAILURE() << "ray " << i << " without " << every.prim << ": culled prim " << left.prim << ", every other triangle prim " << plain.prim;
  }
  EXPECT_EQ(wrong, 0u) << (Q == Query::Any ? "any" : "closest");
  EXPECT_GT(hits, rays.size() / 4);
  EXPECT_EQ(wrong_without, 0u);
  if (Q == Query::Closest) {
    EXPECT_GT(asked_without, rays.size() / 20);
  }
}

TEST(Reference, CullChangesNoAnswer) {
  Mesh mesh = random_soup(3000, 81);
  add_degenerates(mesh, 300, 82);
  const std::vector<Triangle> tris = awkward_triangles(mesh);
  const std::vector<Ray> rays = awkward_rays(mesh, tris, 3000);
  expect_reference_is_brute_force<Query::Closest>(tris, rays);
  expect_reference_is_brute_force<Query::Any>(tris, rays);
  // A mesh that lists nearby triangles together, as mesh files do: blocks are skipped whole.
  const Mesh scene = make_procedural_scene({10000, 86});
  const std::vector<Triangle> ordered = awkward_triangles(scene);
  const std::vector<Ray> at_scene = awkward_rays(scene, ordered, 800);
  expect_reference_is_brute_force<Query::Closest>(ordered, at_scene);
  expect_reference_is_brute_force<Query::Any>(ordered, at_scene);
}

}  // namespace
}  // namespace octrace::test
