// The eight-lane walk (src/cpu/walk8) against the one-ray walk it transposes: for every ray the
// same hit, bit for bit, and the same leaves and triangles counted, for both queries. Rays that
// miss the root, invalid rays and chunks shorter than eight lanes are mixed in so that lanes
// finish and refill at every point of the walk. (trace() runs the lanes whenever the host has
// AVX2; the brute-force property tests check them as well.)
#include <filesystem>

#include "cpu/start8.h"
#include "cpu/walk8.h"
#include "helpers.h"
#include "octrace/device/traverse_octree.h"
#include "render/camera.h"

namespace octrace::test {
namespace {

void expect_lanes_match_one_ray_walk(const Octree& octree, const std::vector<Ray>& rays, const std::string& label) {
#if !OCTRACE_WALK8
  GTEST_SKIP() << "this build has no AVX2: trace() runs the one-ray walk only";
#endif
  const OctreeView v = octree.view();
  for (Query q : {Query::Closest, Query::Any}) {
    std::vector<Hit> hits(rays.size());
    std::vector<RayStats> stats(rays.size());
    trace(octree, rays.data(), hits.data(), rays.size(), {q, 2}, stats.data());
    std::vector<Hit> plain(rays.size());
    trace(octree, rays.data(), plain.data(), rays.size(), {q, 2});
    size_t wrong = 0, hit = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      RayStats one;
      const Hit h = q == Query::Closest ? trace_octree<Query::Closest>(v, rays[i], one) : trace_octree<Query::Any>(v, rays[i], one);
      hit += h.hit();
      const bool same = std::memcmp(&h, &hits[i], sizeof(Hit)) == 0 && std::memcmp(&h, &plain[i], sizeof(Hit)) == 0 &&
                        one.cells == stats[i].cells && one.tris == stats[i].tris;
      if (!same && ++wrong <= 5)
        ADD_FAILURE() << label << (q == Query::Any ? " any" : " closest") << " ray " << i << ": one-ray walk prim " << h.prim << " t "
                      << h.t << " cells " << one.cells << ", lanes prim " << hits[i].prim << " t " << hits[i].t << " cells "
                      << stats[i].cells;
    }
    EXPECT_EQ(wrong, 0u) << label;
    if (rays.size() >= 100) {
      EXPECT_GT(hit, rays.size() / 10) << label << ": too few hits to exercise the walk";
    }
  }
}

/// Every fifth ray replaced by one that misses the root or is invalid.
std::vector<Ray> with_misses(std::vector<Ray> rays) {
  const float nan = std::nanf("");
  for (size_t i = 0; i < rays.size(); i += 5) {
    switch (i / 5 % 4) {
      case 0: rays[i].org = {100.0f, 100.0f, 100.0f}, rays[i].dir = {1.0f, 0.0f, 0.0f}; break;  // away from the root
      case 1: rays[i].dir = {0.0f, 0.0f, 0.0f}; break;
      case 2: rays[i].dir.y = nan; break;
      default: rays[i].tmin = rays[i].tmax + 1.0f;
    }
  }
  return rays;
}

/// Rays along axes and planes (tilted directions), from inside, with tmin past the scene.
std::vector<Ray> awkward_rays(const Mesh& mesh, size_t count, uint32_t seed) {
  std::vector<Ray> rays = with_misses(random_rays(mesh, count, seed));
  for (size_t i = 1; i < rays.size(); i += 3) {
    rays[i].dir[static_cast<int>(i % 3)] = 0.0f;
    if (i % 2) rays[i].dir[static_cast<int>((i + 1) % 3)] = -0.0f;
  }
  for (size_t i = 2; i < rays.size(); i += 11) rays[i].tmin = 1e6f;
  return rays;
}

TEST(PropertyWalk8, StartOfEightRaysIsTheStartOfEach) {
#if !OCTRACE_WALK8
  GTEST_SKIP() << "this build has no AVX2";
#else
  Mesh mesh = random_soup(2000, 47);
  const Octree octree = build_octree(mesh);
  const OctreeView v = octree.view();
  const auto rays = awkward_rays(mesh, 20000, 48);
  size_t entered = 0;
  for (size_t i = 0; i < rays.size(); i += 8) {
    const auto n = static_cast<uint32_t>(std::min<size_t>(8, rays.size() - i) - (i / 8 % 5 == 0));  // some short groups
    WalkRay lanes[8];
    start_walk8(v, rays.data() + i, n, lanes);
    for (uint32_t l = 0; l < n; ++l) {
      const WalkRay one = start_walk(v, rays[i + l]);
      ASSERT_EQ(one.cell, lanes[l].cell) << "ray " << i + l;
      if (one.cell == kNoCell) continue;
      ++entered;
      const WalkRay& w = lanes[l];
      const bool same = std::memcmp(one.org, w.org, sizeof one.org) == 0 && std::memcmp(one.dir, w.dir, sizeof one.dir) == 0 &&
                        std::memcmp(one.high, w.high, sizeof one.high) == 0 && std::memcmp(one.sign, w.sign, sizeof one.sign) == 0 &&
                        one.corner == w.corner && std::memcmp(&one.t_start, &w.t_start, sizeof(float)) == 0 &&
                        std::memcmp(&one.scale, &w.scale, sizeof(float)) == 0 && std::memcmp(&one.tau_end, &w.tau_end, sizeof(float)) == 0;
      ASSERT_TRUE(same) << "ray " << i + l;
    }
  }
  EXPECT_GT(entered, rays.size() / 2);
#endif
}

TEST(PropertyWalk8, RandomSoupWithDegenerates) {
  Mesh mesh = random_soup(3000, 41);
  add_degenerates(mesh, 300, 42);
  const Octree octree = build_octree(mesh);
  expect_lanes_match_one_ray_walk(octree, awkward_rays(mesh, 40000, 43), "soup");
}

TEST(PropertyWalk8, BuiltInSceneFromTheCameraAndFromInside) {
  const Mesh mesh = make_procedural_scene({60000, 3});
  const Octree octree = build_octree(mesh);
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  expect_lanes_match_one_ray_walk(octree, primary_rays(frame_box(lo, hi, 40.0f, 200, 150)), "built-in primary");
  expect_lanes_match_one_ray_walk(octree, with_misses(random_rays(mesh, 30000, 44)), "built-in random");
}

TEST(PropertyWalk8, ChunksShorterThanTheLanes) {
  const Mesh mesh = make_procedural_scene({10000, 4});
  const Octree octree = build_octree(mesh);
  const auto rays = random_rays(mesh, 64, 45);
  for (size_t n : {1, 3, 7, 9}) expect_lanes_match_one_ray_walk(octree, std::vector<Ray>(rays.begin(), rays.begin() + n * 2), "short");
  std::vector<Hit> none;
  trace(octree, rays.data(), none.data(), 0);  // no rays: nothing to do, nothing touched
}

TEST(PropertyWalk8, Bunny) {
  const std::string file = mesh_path("bun_zipper_le.ply");
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not present";
  const Mesh mesh = load_mesh(file);
  const Octree octree = build_octree(mesh);
  expect_lanes_match_one_ray_walk(octree, with_misses(random_rays(mesh, 50000, 46)), "bunny");
}

}  // namespace
}  // namespace octrace::test
