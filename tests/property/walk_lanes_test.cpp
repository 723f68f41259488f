// The lane walk (src/cpu/walk_lanes), in every set of kernels this CPU runs (src/cpu/kernels.h:
// eight lanes in AVX2, sixteen in AVX-512), against the same set's one-ray walk it transposes:
// for every ray the same hit, bit for bit, and the same leaves and triangles counted, for both
// queries. Each set's one-ray walk must agree with the portable walk the device runs: the same
// nearest hit and counts, and for any-hit a hit on the same rays in the same leaf (which hit
// may differ: the AVX sets take eight triangles at a time). Rays that miss the root, invalid
// rays and chunks shorter than the lanes are mixed in so that lanes finish and refill at every
// point of the walk. (trace() runs the widest set; the brute-force property tests check it too.)
#include <cmath>
#include <filesystem>
#include <random>

#include "cpu/coherence.h"
#include "cpu/kernels.h"
#include "helpers.h"
#include "octrace/device/traverse_octree.h"
#include "render/camera.h"

namespace octrace::test {
namespace {

/// One way of running a walk: hits and, when asked for, counters.
struct WalkRun {
  std::string name;
  std::vector<Hit> hits;
  std::vector<RayStats> stats;  ///< empty: run without counters
};

/// Set k's walk, in lanes or ray by ray, over the whole array in one chunk.
WalkRun run_walk(const Kernels& k, const OctreeView& v, Query q, bool in_lanes, bool counted, const std::vector<Ray>& rays,
                 const int32_t* skip = nullptr) {
  WalkRun run{std::string(k.name) + (in_lanes ? " lanes" : " one-ray walk") + (counted ? "" : " without counters") + (skip ? ", skipping" : ""),
              std::vector<Hit>(rays.size()), std::vector<RayStats>(counted ? rays.size() : 0)};
  k.octree(v, q, in_lanes, rays.data(), skip, run.hits.data(), counted ? run.stats.data() : nullptr, 0, rays.size());
  return run;
}

/// Bit-identical hits and, where `run` counted, identical counts.
void expect_same_walk(const WalkRun& want, const WalkRun& run, const std::vector<Ray>& rays, const std::string& label) {
  size_t wrong = 0, hit = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const Hit& h = want.hits[i];
    hit += h.hit();
    const bool counted = !run.stats.empty();
    const RayStats& one = want.stats[i];
    const bool same = std::memcmp(&h, &run.hits[i], sizeof(Hit)) == 0 &&
                      (!counted || (one.cells == run.stats[i].cells && one.tris == run.stats[i].tris && one.exact == run.stats[i].exact));
    if (!same && ++wrong <= 5)
      ADD_FAILURE() << label << run.name << ", ray " << i << ": " << want.name << " prim " << h.prim << " t " << h.t << " cells "
                    << one.cells << ", here prim " << run.hits[i].prim << " t " << run.hits[i].t << " cells "
                    << (counted ? run.stats[i].cells : 0);
  }
  EXPECT_EQ(wrong, 0u) << label << run.name;
  if (rays.size() >= 100) {
    EXPECT_GT(hit, rays.size() / 10) << label << ": too few hits to exercise the walk";
  }
}

template <Query Q>
void expect_lanes_match_one_ray_walk(const Octree& octree, const std::vector<Ray>& rays, const std::string& label) {
  const OctreeView v = octree.view();
  const std::string query = Q == Query::Any ? " any, " : " closest, ";
  // Each ray once as it is and once skipping the triangle it hit (the surface a secondary ray
  // leaves): the skipped triangle is not counted as an exact test on either side.
  std::vector<int32_t> own(rays.size(), kNoSkip);
  for (const Kernels* k : runnable_kernels()) {
    const WalkRun one = run_walk(*k, v, Q, false, true, rays);
    for (size_t i = 0; i < rays.size(); ++i) own[i] = one.hits[i].prim;  // the walk's own any-hit names a triangle too
    const int32_t* const skips[] = {nullptr, own.data()};
    for (const int32_t* skip : skips) {
      const WalkRun walked = skip ? run_walk(*k, v, Q, false, true, rays, skip) : one;
      size_t device_wrong = 0;
      for (size_t i = 0; i < rays.size(); ++i) {
        RayStats device;
        const Hit& h = walked.hits[i];
        const Hit d = trace_octree<Q>(v, rays[i], device, skip_of(skip, i));
        const RayStats& host = walked.stats[i];
        const bool same = Q == Query::Closest ? std::memcmp(&h, &d, sizeof(Hit)) == 0 && host.tris == device.tris && host.exact == device.exact
                                              : h.hit() == d.hit() && (!d.hit() || (d.t >= rays[i].tmin && d.t <= rays[i].tmax));
        if ((!same || host.cells != device.cells) && ++device_wrong <= 5)
          ADD_FAILURE() << label << query << walked.name << " against the portable walk, ray " << i << ": prim " << h.prim << " t " << h.t
                        << " exact " << host.exact << ", portable prim " << d.prim << " t " << d.t << " exact " << device.exact;
      }
      EXPECT_EQ(device_wrong, 0u) << label << query << walked.name << " against the portable walk";
      if (k->lanes == 0) continue;
      for (bool counted : {true, false}) expect_same_walk(walked, run_walk(*k, v, Q, true, counted, rays, skip), rays, label + query);
    }
  }
  // trace(): the chosen set over chunks on two threads. A camera's rays descend the hierarchy
  // instead (tile_descent_test.cpp), which counts the leaves it enters, not the walk's: only
  // their hits are compared.
  const WalkRun one = run_walk(kernels(), v, Q, false, true, rays);
  const bool descends = worth_descending(rays.data(), rays.size(), octree.root_size());
  for (bool counted : descends ? std::vector<bool>{false} : std::vector<bool>{true, false}) {
    WalkRun traced{std::string("trace()") + (counted ? "" : " without counters"), std::vector<Hit>(rays.size()),
                   std::vector<RayStats>(counted ? rays.size() : 0)};
    trace(octree, rays.data(), traced.hits.data(), rays.size(), {Q, 2}, counted ? traced.stats.data() : nullptr);
    expect_same_walk(one, traced, rays, label + query);
  }
}

/// Both queries.
void expect_lanes_match_one_ray_walk(const Octree& octree, const std::vector<Ray>& rays, const std::string& label) {
  expect_lanes_match_one_ray_walk<Query::Closest>(octree, rays, label);
  expect_lanes_match_one_ray_walk<Query::Any>(octree, rays, label);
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

void expect_start_of_lanes_is_start_of_each(const Kernels& k) {
  const uint32_t width = static_cast<uint32_t>(k.lanes);
  Mesh mesh = random_soup(2000, 47);
  const Octree octree = build_octree(mesh);
  const OctreeView v = octree.view();
  auto rays = awkward_rays(mesh, 20000, 48);
  // Every fourth ray from far away (kFarOrigin: the start point in double), half of them with
  // a tmin that brings them back inside the root.
  for (size_t i = 3; i < rays.size(); i += 4) {
    Ray& r = rays[i];
    const float back = (i % 8 == 3 ? 50.0f : 5000.0f) / std::sqrt(dot(r.dir, r.dir));
    r.org = r.org - r.dir * back;
    if (i % 16 == 3) r.tmin += back, r.tmax += back;
  }
  // Directions whose scale a float cannot hold (detail::ordinary_scale: start_walk's own).
  for (size_t i = 1; i < rays.size(); i += 10) rays[i].dir = rays[i].dir * (i % 20 == 1 ? 1e34f : 1e-36f), rays[i].tmax = kInf;
  size_t entered = 0;
  uint32_t guess = 0;  // kept from group to group, and now and then spoiled: it cannot change an answer
  for (size_t i = 0; i < rays.size(); i += width) {
    const auto n = static_cast<uint32_t>(std::min<size_t>(width, rays.size() - i) - (i / width % 5 == 0));  // some short groups
    WalkRay lanes[16];
    if (i / width % 7 == 3) guess = static_cast<uint32_t>(i * 2654435761u) % (octree.leaf_count() + 2);
    k.start_lanes(v, rays.data() + i, n, lanes, guess);
    for (uint32_t l = 0; l < n; ++l) {
      const WalkRay one = start_walk(v, rays[i + l]);
      ASSERT_EQ(one.cell, lanes[l].cell) << k.name << " lanes, ray " << i + l;
      if (one.cell == kNoCell) continue;
      ++entered;
      const WalkRay& w = lanes[l];
      const bool same = std::memcmp(one.org, w.org, sizeof one.org) == 0 && std::memcmp(one.dir, w.dir, sizeof one.dir) == 0 &&
                        std::memcmp(one.high, w.high, sizeof one.high) == 0 && std::memcmp(one.sign, w.sign, sizeof one.sign) == 0 && std::memcmp(one.inv, w.inv, sizeof one.inv) == 0 &&
                        one.corner == w.corner && std::memcmp(&one.t_start, &w.t_start, sizeof(double)) == 0 &&
                        std::memcmp(&one.scale, &w.scale, sizeof(double)) == 0 && std::memcmp(&one.tau_end, &w.tau_end, sizeof(float)) == 0;
      ASSERT_TRUE(same) << k.name << " lanes, ray " << i + l;
    }
  }
  EXPECT_GT(entered, rays.size() / 2);
}

// The leaf of a point from a guess is the search's, whatever the guess: right, a neighbour in
// Morton order, far, the last leaf, or no leaf at all; points on leaf faces and corners too.
TEST(PropertyWalkLanes, LocateWithAGuessIsTheSearch) {
  const Octree octree = build_octree(random_soup(3000, 49));
  const OctreeView v = octree.view();
  std::mt19937 rng(50);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::uniform_int_distribution<uint32_t> any_leaf(0, octree.leaf_count() - 1);
  for (int i = 0; i < 20000; ++i) {
    float p[3];
    const LeafBox b = octree.leaf_box(any_leaf(rng));
    for (int a = 0; a < 3; ++a) {
      const int where = (i >> (2 * a)) & 3;  // inside, on the low face, on the high face, anywhere
      p[a] = where == 0 ? b.lo[a] + unit(rng) * b.size : where == 1 ? b.lo[a] : where == 2 ? b.lo[a] + b.size : unit(rng);
    }
    const uint32_t want = detail::locate_leaf(v, p);
    const uint32_t leaf = octree.cells()[want + cell::kLeafIndex];
    const uint32_t last = octree.leaf_count() - 1;
    for (uint32_t guess : {leaf, leaf + 1, leaf - 1, 0u, last, any_leaf(rng), last + 1, 0xFFFFFFFFu}) {
      uint32_t g = guess;
      ASSERT_EQ(detail::locate_leaf(v, p, g), want) << "point " << i << ", guess " << guess;
      ASSERT_EQ(g, leaf);
    }
  }
}

TEST(PropertyWalkLanes, StartOfLanesIsTheStartOfEach) {
  int sets = 0;
  for (const Kernels* k : runnable_kernels())
    if (k->lanes) expect_start_of_lanes_is_start_of_each(*k), ++sets;
  if (sets == 0) GTEST_SKIP() << "this CPU runs no kernels with lanes (no AVX2)";
}

TEST(PropertyWalkLanes, RandomSoupWithDegenerates) {
  Mesh mesh = random_soup(3000, 41);
  add_degenerates(mesh, 300, 42);
  const Octree octree = build_octree(mesh);
  expect_lanes_match_one_ray_walk(octree, awkward_rays(mesh, 40000, 43), "soup");
}

TEST(PropertyWalkLanes, BuiltInSceneFromTheCameraAndFromInside) {
  const Mesh mesh = make_procedural_scene({60000, 3});
  const Octree octree = build_octree(mesh);
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  expect_lanes_match_one_ray_walk(octree, primary_rays(frame_box(lo, hi, 40.0f, 200, 150)), "built-in primary");
  expect_lanes_match_one_ray_walk(octree, with_misses(random_rays(mesh, 30000, 44)), "built-in random");
}

// Secondary rays from a frame's hits, in pixel order: neighbouring rays start in the same leaf
// and meet the same leaves, so the walk takes a leaf's triangle blocks from its recent leaves
// (RecentLeaves, walk_lanes.cpp) for lane after lane, of this group and of the others. The
// answers must not change, for either query.
TEST(PropertyWalkLanes, SecondaryRaysFromAFramesHits) {
  const Mesh mesh = make_procedural_scene({60000, 5});
  const Octree octree = build_octree(mesh);
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  const std::vector<Ray> frame = primary_rays(frame_box(lo, hi, 40.0f, 320, 240));
  std::vector<Hit> hits(frame.size());
  trace(octree, frame.data(), hits.data(), frame.size());
  const float size = std::sqrt(dot(hi - lo, hi - lo));
  std::mt19937 rng(49);
  std::normal_distribution<float> normal;
  std::vector<Ray> rays;
  for (size_t i = 0; i < frame.size(); ++i) {
    if (!hits[i].hit()) continue;
    const Triangle t = mesh.triangle(static_cast<uint32_t>(hits[i].prim));
    Vec3 n = cross(t.v1 - t.v0, t.v2 - t.v0);
    n = n * (1.0f / std::sqrt(dot(n, n)));
    if (dot(n, frame[i].dir) > 0.0f) n = n * -1.0f;  // the side the camera sees
    const Vec3 d = n * 0.3f + Vec3{normal(rng), normal(rng), normal(rng)};  // mostly grazing: more of them hit
    rays.push_back({frame[i].org + frame[i].dir * hits[i].t, 1e-4f * size, d, i % 2 ? kInf : 0.1f * size});
  }
  ASSERT_GT(rays.size(), frame.size() / 8);
  // That the rays do share leaves: a ray often starts in the leaf of the ray before it.
  const OctreeView v = octree.view();
  size_t same_start = 0;
  for (size_t i = 1; i < rays.size(); ++i) same_start += start_walk(v, rays[i]).cell == start_walk(v, rays[i - 1]).cell;
  EXPECT_GT(same_start, rays.size() / 4);
  expect_lanes_match_one_ray_walk(octree, rays, "built-in secondary");
}

TEST(PropertyWalkLanes, ChunksShorterThanTheLanes) {
  const Mesh mesh = make_procedural_scene({10000, 4});
  const Octree octree = build_octree(mesh);
  const auto rays = random_rays(mesh, 64, 45);
  for (size_t n : {1, 3, 7, 9, 17}) expect_lanes_match_one_ray_walk(octree, std::vector<Ray>(rays.begin(), rays.begin() + n * 2), "short");
  std::vector<Hit> none;
  trace(octree, rays.data(), none.data(), 0);  // no rays: nothing to do, nothing touched
}

TEST(PropertyWalkLanes, Bunny) {
  const std::string file = mesh_path("bun_zipper_le.ply");
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not present";
  const Mesh mesh = load_mesh(file);
  const Octree octree = build_octree(mesh);
  expect_lanes_match_one_ray_walk(octree, with_misses(random_rays(mesh, 50000, 46)), "bunny");
}

}  // namespace
}  // namespace octrace::test
