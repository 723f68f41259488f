// The float filter (device/triangle_filter.h): it never rules out a triangle that the exact
// double test accepts, on rays aimed at edges and vertices from near and far, at every scale;
// it does rule out most clear misses; the host's eight lanes decide as the scalar code does.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cpu/kernels.h"
#include "octrace/device/triangle_filter.h"
#include "octrace/mesh.h"
#include "scene/leaf_blocks.h"

namespace octrace {
namespace {

/// Whether the double test accepts the triangle on its edges alone (the window wide open).
bool double_test_accepts(const RayShear& s, const Triangle& t) {
  Nearest best;
  return intersect(s, t, -kInf, kInf, best);
}

/// A triangle at `scale` around `center`, and a ray from `distance` scales away aimed at the
/// point of barycentrics (b1, b2), which sit on or near an edge or a vertex.
struct Case {
  Triangle tri;
  Ray ray;
};

Case make_case(std::mt19937& rng, float scale, float offset, float distance) {
  std::normal_distribution<float> n;
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const Vec3 center{n(rng) * offset, n(rng) * offset, n(rng) * offset};
  Case c;
  c.tri.v0 = center + Vec3{n(rng), n(rng), n(rng)} * scale;
  c.tri.v1 = center + Vec3{n(rng), n(rng), n(rng)} * scale;
  c.tri.v2 = center + Vec3{n(rng), n(rng), n(rng)} * scale;
  c.tri.prim = 0;
  // Barycentrics near an edge (one of them within 1e-6 of 0 or beyond, or just outside by about
  // the test's 1e-7 tolerance), near a vertex (two), or anywhere in and around the triangle.
  const int kind = static_cast<int>(unit(rng) * 3.0f);
  auto near_zero = [&] {
    const float pick = unit(rng);
    return pick < 0.3f ? (unit(rng) - 0.5f) * 2e-6f : pick < 0.6f ? (unit(rng) - 0.5f) * 2e-9f : -1e-7f * (0.8f + 0.4f * unit(rng));
  };
  float b1 = unit(rng) * 1.4f - 0.2f, b2 = unit(rng) * 1.4f - 0.2f;
  if (kind == 0) b1 = near_zero();
  if (kind == 1) b1 = near_zero(), b2 = near_zero();
  const Vec3 target = c.tri.v0 + (c.tri.v1 - c.tri.v0) * b1 + (c.tri.v2 - c.tri.v0) * b2;
  const Vec3 away{n(rng), n(rng), n(rng)};
  c.ray.org = target + away * (distance * scale);
  c.ray.dir = target - c.ray.org;
  c.ray.tmin = 0.0f;
  c.ray.tmax = kInf;
  return c;
}

constexpr uint32_t kFirst = 0;  // the mesh index of a run of one triangle

TEST(TriangleFilter, NeverRulesOutWhatTheDoubleTestAccepts) {
  std::mt19937 rng(11);
  const float scales[] = {1e-6f, 1e-3f, 1.0f, 1e3f, 1e6f};
  const float offsets[] = {0.0f, 1.0f, 1e3f, 1e5f};
  const float distances[] = {1e-3f, 1.0f, 1e2f, 1e4f};
  int accepted = 0, ruled_out = 0, cases = 0;
  for (float scale : scales)
    for (float offset : offsets)
      for (float distance : distances)
        for (int i = 0; i < 2000; ++i) {
          const Case c = make_case(rng, scale, offset * scale, distance);
          const RayShear s = make_shear(c.ray);
          const TriangleRun run{&kFirst, nullptr, &c.tri.v0.x, 1};  // a wide leaf of one triangle
          const bool accepts = double_test_accepts(s, c.tri), missed = surely_missed(s, c.ray, run, 0);
          ASSERT_FALSE(accepts && missed) << "scale " << scale << " offset " << offset << " distance " << distance << " case " << i;
          accepted += accepts;
          ruled_out += missed;
          ++cases;
        }
  // Not vacuous: the double test accepts and rejects many, and the filter decides most misses.
  EXPECT_GT(accepted, cases / 5);
  EXPECT_GT(ruled_out, (cases - accepted) / 2);
}

TEST(TriangleFilter, RulesOutClearMissesAndKeepsClearHits) {
  const Triangle t{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0};
  const Ray hit{{0.25f, 0.25f, 1.0f}, 0.0f, {0, 0, -1}, kInf}, miss{{0.75f, 0.75f, 1.0f}, 0.0f, {0, 0, -1}, kInf};
  const TriangleRun run{&kFirst, nullptr, &t.v0.x, 1};
  EXPECT_FALSE(surely_missed(make_shear(hit), hit, run, 0));
  EXPECT_TRUE(surely_missed(make_shear(miss), miss, run, 0));
  // On the edge x + y = 1 and at a vertex: the double test accepts, the filter must keep them.
  const Ray edge{{0.5f, 0.5f, 1.0f}, 0.0f, {0, 0, -1}, kInf}, vertex{{1.0f, 0.0f, 1.0f}, 0.0f, {0, 0, -1}, kInf};
  EXPECT_FALSE(surely_missed(make_shear(edge), edge, run, 0));
  EXPECT_FALSE(surely_missed(make_shear(vertex), vertex, run, 0));
}

TEST(TriangleFilter, HugeCoordinatesGetNoVerdict) {
  const Triangle t{{3e38f, 0, 0}, {-3e38f, 1, 0}, {0, 3e38f, 0}, 0};
  const Ray r{{0.0f, -3e38f, 1.0f}, 0.0f, {0, 0, -1}, kInf};
  const TriangleRun run{&kFirst, nullptr, &t.v0.x, 1};
  EXPECT_FALSE(surely_missed(make_shear(r), r, run, 0));
}

TEST(TriangleFilter, EightLanesDecideAsOne) {
  std::vector<const Kernels*> sets;
  for (const Kernels* k : runnable_kernels())
    if (k->filter) sets.push_back(k);
  if (sets.empty()) GTEST_SKIP() << "this CPU runs no kernels with lanes (no AVX2)";
  std::mt19937 rng(12);
  for (int round = 0; round < 2000; ++round) {
    Triangle tris[8];
    const Case first = make_case(rng, 1.0f, 0.0f, 10.0f);
    tris[0] = first.tri;
    for (int i = 1; i < 8; ++i) tris[i] = make_case(rng, 1.0f, 0.0f, 10.0f).tri;
    // A leaf's block (triangle_run.h) of triangles named out of order, as a leaf's references
    // name triangles anywhere in the mesh; in odd rounds they share a vertex (a narrow block).
    const uint32_t n = 1 + static_cast<uint32_t>(round % 8);
    Mesh mesh;
    std::vector<uint32_t> ids(n);
    for (uint32_t i = 0; i < n; ++i) {
      ids[i] = (5 * i + 3) % 8;
      const Vec3 v[3] = {tris[i].v0, tris[i].v1, tris[i].v2};
      for (int k = 0; k < 3; ++k) {
        const bool shared = round % 2 == 1 && k == 0 && i > 0;
        mesh.indices.push_back(shared ? 0 : static_cast<uint32_t>(mesh.vertex_count()));
        if (!shared) mesh.positions.insert(mesh.positions.end(), {v[k].x, v[k].y, v[k].z});
      }
    }
    // Mesh indices in the block are ids[i], triangle i of `mesh` is reference i: renumber.
    Mesh named = mesh;
    named.indices.assign(24, 0);
    for (uint32_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) named.indices[3 * ids[i] + k] = mesh.indices[3 * i + k];
    VertexNumbering scratch(named.vertex_count());
    const LeafBlock plan(named, ids.data(), n, scratch);
    std::vector<uint32_t> data(plan.words() + 1, 0);  // and the pad word
    plan.write(data.data());
    ASSERT_EQ(static_cast<bool>(data[0] & leaf_block::kWideLeaf), round % 2 == 0 || n == 1) << "round " << round;
    const TriangleRun run = triangle_run(data.data(), 0, n);
    for (uint32_t i = 0; i < n; ++i) {
      ASSERT_EQ(run.prim(i), ids[i]);
      const Triangle t = run[i];
      ASSERT_EQ(t.v1.x, tris[i].v1.x) << "round " << round;
      ASSERT_EQ(t.v2.z, tris[i].v2.z) << "round " << round;
      if (round % 2 == 1) tris[i].v0 = tris[0].v0;
      ASSERT_EQ(t.v0.y, tris[i].v0.y) << "round " << round;
    }
    const RayShear s = make_shear(first.ray);
    uint32_t scalar = 0;
    for (uint32_t i = 0; i < n; ++i) scalar |= (surely_missed(s, first.ray, run, i) ? 0u : 1u) << i;
    for (const Kernels* k : sets) ASSERT_EQ(k->filter(first.ray, run, 0, n), scalar) << k->name << ", round " << round;
  }
}

}  // namespace
}  // namespace octrace
