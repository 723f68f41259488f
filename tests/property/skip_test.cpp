// Rays that skip a triangle (TraceOptions::skip_prims): secondary rays leaving a surface at
// tmin = 0, as a renderer casts them without a self-intersection epsilon. Every backend must
// answer as an independent brute force that leaves the skipped triangle out of its loop: the
// octree (lanes and the one-ray walk) and the BVH exactly, on every kind of start (inside a
// triangle, on its edges and vertices, through a shared edge), for nearest and any hit, with
// and without reordering; Embree through its filter, up to its float rounding but never
// answering the skipped triangle.
#include <random>

#include "helpers.h"
#include "octrace/device/brute_force.h"
#include "octrace/device/traverse_octree.h"

namespace octrace::test {
namespace {

/// Rays from points of the mesh's triangles (inside, on an edge, on a vertex) in random
/// directions (either side), tmin = 0, each skipping the triangle it leaves; a few skip
/// nothing or a triangle far away, and a few are invalid.
struct SurfaceRays {
  std::vector<Ray> rays;
  std::vector<int32_t> skip;
};

SurfaceRays surface_rays(const Mesh& mesh, size_t count, uint32_t seed, bool interior_only = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> normal;
  SurfaceRays s;
  for (size_t i = 0; i < count; ++i) {
    const auto p = static_cast<uint32_t>(rng() % mesh.triangle_count());
    const Triangle t = mesh.triangle(p);
    float a = unit(rng), b = unit(rng);
    if (a + b > 1.0f) a = 1.0f - a, b = 1.0f - b;
    if (interior_only) a = 0.05f + 0.9f * a, b = (1.0f - a) * (0.05f + 0.9f * unit(rng));
    else if (i % 5 == 1) b = 0.0f;            // on an edge (shared with a neighbor, on a mesh)
    else if (i % 5 == 2) a = 0.0f, b = 0.0f;  // on a vertex
    const Vec3 o = t.v0 + (t.v1 - t.v0) * a + (t.v2 - t.v0) * b;
    const Vec3 d{normal(rng), normal(rng), normal(rng)};
    s.rays.push_back({o, 0.0f, d, i % 11 == 3 ? 0.05f : kInf});
    s.skip.push_back(i % 13 == 4 ? kNoSkip : i % 13 == 5 ? static_cast<int32_t>((p + 7) % mesh.triangle_count()) : static_cast<int32_t>(p));
  }
  s.rays[count / 2].dir = {0, 0, 0};  // invalid: a miss, whatever it skips
  return s;
}

/// Every triangle but the skipped one, with the shared test and tie rule: the reference's loop
/// (reference.h) leaves it out itself, so it does not rely on Nearest::skip.
std::vector<Hit> brute_force_without(const std::vector<Triangle>& tris, const SurfaceRays& s, Query q) {
  const Reference reference(tris);
  std::vector<Hit> ref(s.rays.size());
  parallel_for(s.rays.size(), 64, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const Ray& ray = s.rays[i];
      ref[i] = q == Query::Any ? occlusion_answer(ray, reference.trace<Query::Any>(ray, s.skip[i]).hit())
                               : reference.trace<Query::Closest>(ray, s.skip[i]);
    }
  });
  return ref;
}

size_t count_wrong(const std::vector<Hit>& got, const std::vector<Hit>& want) {
  size_t wrong = 0;
  for (size_t i = 0; i < got.size(); ++i) wrong += std::memcmp(&got[i], &want[i], sizeof(Hit)) != 0;
  return wrong;
}

TEST(PropertySkip, EveryExactBackendAnswersAsTheBruteForceWithoutTheTriangle) {
  for (const Mesh& mesh : {make_procedural_scene({20000, 4}), flat_grid(40, 3, 2.0f), random_soup(3000, 6)}) {
    const SurfaceRays s = surface_rays(mesh, 6000, 8);
    const std::vector<Triangle> tris = triangles_of(mesh);
    const auto octree = make_accelerator(Backend::Octree, mesh);
    const auto bvh = make_accelerator(Backend::Bvh, mesh);
    for (Query q : {Query::Closest, Query::Any}) {
      const std::vector<Hit> want = brute_force_without(tris, s, q);
      for (bool reorder : {false, true})
        for (const Accelerator* a : {octree.get(), bvh.get()}) {
          TraceOptions o{q, 0, reorder};
          o.skip_prims = s.skip.data();
          std::vector<Hit> got(s.rays.size());
          a->trace(s.rays.data(), got.data(), got.size(), o);
          EXPECT_EQ(count_wrong(got, want), 0u) << mesh.name << " " << a->name() << (q == Query::Any ? " any" : " closest")
                                                << (reorder ? " reordered" : "");
        }
      // The one-ray walk (the device's path), and the brute force's own skip on every fourth ray
      // (4 is prime to the 5, 11 and 13 that vary the rays: every kind is among them). The
      // brute force tests every triangle, unculled: on all rays it was a sixth of the suite's time
      // under the sanitizers.
      const OctreeView v = octree->octree()->view();
      size_t walk_wrong = 0, brute_wrong = 0;
      for (size_t i = 0; i < s.rays.size(); ++i) {
        Hit walk = q == Query::Any ? trace_octree<Query::Any>(v, s.rays[i], s.skip[i]) : trace_octree<Query::Closest>(v, s.rays[i], s.skip[i]);
        if (q == Query::Any) walk = occlusion_answer(s.rays[i], walk.hit());
        walk_wrong += std::memcmp(&walk, &want[i], sizeof(Hit)) != 0;
        if (i % 4) continue;
        Hit brute = q == Query::Any ? trace_brute_force<Query::Any>(tris.data(), static_cast<uint32_t>(tris.size()), s.rays[i], s.skip[i])
                                    : trace_brute_force<Query::Closest>(tris.data(), static_cast<uint32_t>(tris.size()), s.rays[i], s.skip[i]);
        if (q == Query::Any) brute = occlusion_answer(s.rays[i], brute.hit());
        brute_wrong += std::memcmp(&brute, &want[i], sizeof(Hit)) != 0;
      }
      EXPECT_EQ(walk_wrong, 0u) << mesh.name << " one-ray walk";
      EXPECT_EQ(brute_wrong, 0u) << mesh.name << " brute force";
    }
  }
}

TEST(PropertySkip, WithoutTheSkipTheRaysHitTheirOwnSurface) {
  // What the skip is for: a point computed on a triangle lies a rounding off its plane, so at
  // tmin = 0 about half the rays leaving it hit it again at a tiny t (the others start just
  // behind it). Skipping that triangle, no answer names it.
  const Mesh mesh = make_procedural_scene({20000, 4});
  const SurfaceRays s = surface_rays(mesh, 5000, 9);
  const auto octree = make_accelerator(Backend::Octree, mesh);
  std::vector<Hit> plain(s.rays.size()), skipped(s.rays.size());
  octree->trace(s.rays.data(), plain.data(), plain.size(), {});
  TraceOptions o;
  o.skip_prims = s.skip.data();
  octree->trace(s.rays.data(), skipped.data(), skipped.size(), o);
  size_t self = 0, self_skipped = 0, asked = 0;
  for (size_t i = 0; i < s.rays.size(); ++i) {
    if (s.skip[i] == kNoSkip) continue;
    ++asked;
    self += plain[i].prim == s.skip[i];
    self_skipped += skipped[i].prim == s.skip[i];
  }
  EXPECT_GT(self, asked / 4) << "rays from a surface at tmin = 0 hit it again";
  EXPECT_EQ(self_skipped, 0u);
}

TEST(PropertySkip, EmbreeSkipsThroughItsFilter) {
  if (!backend_available(Backend::Embree)) GTEST_SKIP() << "built without Embree";
  const Mesh mesh = make_procedural_scene({20000, 4});
  // From inside the triangles: at an edge or a vertex the neighbors are hit at t = 0, where
  // Embree's float test rounds either way (contract_test.cpp).
  const SurfaceRays s = surface_rays(mesh, 20001, 10, true);  // the last packet and stream are partial
  const std::vector<Triangle> tris = triangles_of(mesh);
  std::vector<EmbreeConfig> configs;
  for (const char* name : {"embree-robust-high-1", "embree-default-medium-8", "embree-robust-high-16", "embree-default-high-1Mx64-coherent",
                           "embree-robust-medium-Npx1024"}) {
    EmbreeConfig c;
    ASSERT_TRUE(parse_embree_config(name, c)) << name;
    configs.push_back(c);
  }
  for (Query q : {Query::Closest, Query::Any}) {
    const std::vector<Hit> want = brute_force_without(tris, s, q);
    for (const auto& embree : make_embree_accelerators(mesh, configs)) {
      TraceOptions o{q, 0};
      o.skip_prims = s.skip.data();
      std::vector<Hit> got(s.rays.size());
      embree->trace(s.rays.data(), got.data(), got.size(), o);
      size_t differ = 0, skipped_named = 0;
      for (size_t i = 0; i < got.size(); ++i) {
        differ += got[i].hit() != want[i].hit() || (q == Query::Closest && got[i].prim != want[i].prim);
        skipped_named += q == Query::Closest && s.skip[i] != kNoSkip && got[i].prim == s.skip[i];
      }
      EXPECT_EQ(skipped_named, 0u) << embree->name();
      // Measured: every difference is a hit within 1e-8 of the start (the built-in scene's blobs
      // cross: another surface through the start point), where Embree's default flags round
      // either way; 21 of 20001 rays.
      EXPECT_LE(differ, got.size() / 500) << embree->name() << (q == Query::Any ? " any" : " closest") << ": " << differ << " differ";
    }
  }
}

}  // namespace
}  // namespace octrace::test
