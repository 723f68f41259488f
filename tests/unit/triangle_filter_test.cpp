// The float filter (device/triangle_filter.h): it never rules out a triangle that the exact
// double test accepts, on rays aimed at edges and vertices from near and far, at every scale,
// with windows that end just before or after the hit, and on rays that leave a triangle; it
// does rule out most clear misses and most hits outside the window; the host's eight lanes
// decide as the scalar code does.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cpu/kernels.h"
#include "octrace/device/triangle_filter.h"
#include "octrace/mesh.h"
#include "scene/leaf_blocks.h"

namespace octrace {
namespace {

/// Whether the double test accepts the triangle in the window [tmin, tmax].
bool double_test_accepts(const RayShear& s, const Triangle& t, float tmin = -kInf, float tmax = kInf) {
  Nearest best;
  return intersect(s, t, tmin, tmax, best);
}

/// The filter on a run of one triangle, window [tmin, limit] (the edges alone by default).
bool rejected(const Triangle& t, Ray ray, float tmin = -kInf, float limit = kInf) {
  static constexpr uint32_t kOne = 0;
  const TriangleRun run{&kOne, nullptr, &t.v0.x, 1};  // a wide leaf of one triangle
  ray.tmin = tmin;
  return surely_rejected(make_shear(ray), ray, run, 0, limit);
}

/// The double test's t of the ray's line through the triangle's plane (edges ignored).
double plane_t(const Triangle& t, const Ray& ray) {
  Triangle wide = t;  // the same plane, a triangle a thousand times larger around the first
  const Vec3 c = (t.v0 + t.v1 + t.v2) * (1.0f / 3.0f);
  wide.v0 = c + (t.v0 - c) * 1000.0f, wide.v1 = c + (t.v1 - c) * 1000.0f, wide.v2 = c + (t.v2 - c) * 1000.0f;
  Nearest best;
  return intersect(make_shear(ray), t, -kInf, kInf, best) || intersect(make_shear(ray), wide, -kInf, kInf, best) ? best.t : NAN;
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

TEST(TriangleFilter, NeverRulesOutWhatTheDoubleTestAccepts) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const float scales[] = {1e-6f, 1e-3f, 1.0f, 1e3f, 1e6f};
  const float offsets[] = {0.0f, 1.0f, 1e3f, 1e5f};
  const float distances[] = {1e-3f, 1.0f, 1e2f, 1e4f};
  // Window ends relative to the hit's t: just before or after it by a few roundings, a little,
  // a lot, or open.
  const double gaps[] = {0.0, 1e-7, 3e-7, 1e-6, 1e-5, 1e-3, 0.5};
  int accepted = 0, ruled_out = 0, in_window = 0, out_of_window = 0, window_ruled_out = 0, cases = 0;
  for (float scale : scales)
    for (float offset : offsets)
      for (float distance : distances)
        for (int i = 0; i < 2000; ++i) {
          const Case c = make_case(rng, scale, offset * scale, distance);
          const RayShear s = make_shear(c.ray);
          const bool accepts = double_test_accepts(s, c.tri), missed = rejected(c.tri, c.ray);
          ASSERT_FALSE(accepts && missed) << "scale " << scale << " offset " << offset << " distance " << distance << " case " << i;
          accepted += accepts;
          ruled_out += missed;
          ++cases;
          if (!accepts) continue;
          // The window around the hit (t = 1, the ray's direction ends on the triangle).
          const double t = plane_t(c.tri, c.ray), gap = gaps[i % 7] * (unit(rng) < 0.5f ? -1.0 : 1.0);
          const float tmin = unit(rng) < 0.5f ? static_cast<float>(t * (1.0 + gap)) : -kInf;
          const float limit = tmin == -kInf || unit(rng) < 0.5f ? static_cast<float>(t * (1.0 - gap)) : kInf;
          const bool kept = double_test_accepts(s, c.tri, tmin, limit), cut = rejected(c.tri, c.ray, tmin, limit);
          ASSERT_FALSE(kept && cut) << "window [" << tmin << ", " << limit << "] around t " << t << ", scale " << scale << " offset "
                                    << offset << " distance " << distance << " case " << i;
          in_window += kept;
          const bool clearly_out = !kept && gaps[i % 7] >= 1e-3;  // beyond the float error
          out_of_window += clearly_out;
          window_ruled_out += clearly_out && cut;
        }
  // Not vacuous: the double test accepts and rejects many, and the filter decides most misses
  // and most windows that leave the hit out by more than the float error.
  EXPECT_GT(accepted, cases / 5);
  EXPECT_GT(ruled_out, (cases - accepted) / 2);
  EXPECT_GT(in_window, accepted / 10);
  EXPECT_GT(window_ruled_out, out_of_window / 2);
}

TEST(TriangleFilter, RaysLeavingATriangleRuleItOutBeforeTmin) {
  // A secondary ray from a point of the triangle (the float hit point of a primary ray, as a
  // renderer makes it), with tmin = 1e-4 of the scene's size (a scene a hundred triangles
  // across): the double test finds t about 0 and rejects; the filter must agree and should say
  // so itself. And from 1e-3 sizes behind
  // the plane toward it, with tmin = 0: t is positive, and the filter must keep the triangle.
  std::mt19937 rng(13);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> n;
  int cases = 0, ruled_out = 0;
  for (float scale : {1e-3f, 1.0f, 1e3f})
    for (float offset : {0.0f, 10.0f, 1e3f})
      for (int i = 0; i < 3000; ++i) {
        const Case c = make_case(rng, scale, offset * scale, 1.0f);
        const float b1 = unit(rng) * 0.5f, b2 = unit(rng) * 0.5f;
        Ray ray;
        ray.org = c.tri.v0 + (c.tri.v1 - c.tri.v0) * b1 + (c.tri.v2 - c.tri.v0) * b2;
        ray.dir = Vec3{n(rng), n(rng), n(rng)};
        ray.tmin = 0.0f;
        ray.tmax = kInf;
        const float eps = 1e-2f * scale * (1.0f + offset);
        const RayShear s = make_shear(ray);
        const bool kept = double_test_accepts(s, c.tri, eps, kInf), cut = rejected(c.tri, ray, eps, kInf);
        ASSERT_FALSE(kept && cut) << "scale " << scale << " offset " << offset << " case " << i;
        ++cases;
        ruled_out += cut;
        // Back along the ray by 1e-3 of the scale: the triangle ahead, at t of about 1e-3.
        Ray behind = ray;
        behind.org = ray.org - ray.dir * (1e-3f * scale / std::sqrt(dot(ray.dir, ray.dir)));
        if (double_test_accepts(make_shear(behind), c.tri, 0.0f, kInf)) {
          ASSERT_FALSE(rejected(c.tri, behind, 0.0f, kInf)) << "from behind, scale " << scale << " offset " << offset << " case " << i;
        }
      }
  EXPECT_GT(ruled_out, cases * 9 / 10);
}

TEST(TriangleFilter, RulesOutClearMissesAndKeepsClearHits) {
  const Triangle t{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0};
  const Ray hit{{0.25f, 0.25f, 1.0f}, 0.0f, {0, 0, -1}, kInf}, miss{{0.75f, 0.75f, 1.0f}, 0.0f, {0, 0, -1}, kInf};
  EXPECT_FALSE(rejected(t, hit));
  EXPECT_TRUE(rejected(t, miss));
  // On the edge x + y = 1 and at a vertex: the double test accepts, the filter must keep them.
  const Ray edge{{0.5f, 0.5f, 1.0f}, 0.0f, {0, 0, -1}, kInf}, vertex{{1.0f, 0.0f, 1.0f}, 0.0f, {0, 0, -1}, kInf};
  EXPECT_FALSE(rejected(t, edge));
  EXPECT_FALSE(rejected(t, vertex));
  // The hit is at t = 1: kept by windows that hold it, ruled out by those that clearly do not.
  EXPECT_FALSE(rejected(t, hit, 0.0f, 1.0f));
  EXPECT_FALSE(rejected(t, hit, 1.0f, kInf));
  EXPECT_TRUE(rejected(t, hit, 1.001f, kInf));
  EXPECT_TRUE(rejected(t, hit, 0.0f, 0.999f));
  EXPECT_TRUE(rejected(t, hit, -kInf, -1.0f));
  const Ray backward{{0.25f, 0.25f, 1.0f}, 0.0f, {0, 0, 1}, kInf};  // the plane behind: t = -1
  EXPECT_TRUE(rejected(t, backward, 0.0f, kInf));
  EXPECT_FALSE(rejected(t, backward, -kInf, kInf));
}

TEST(TriangleFilter, WindowEndsAboveTheNearestHit) {
  // float_at_least: never below the double it stands for, and within a few floats of it.
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> exponent(-50.0, 38.0);
  for (int i = 0; i < 100000; ++i) {
    const double t = std::pow(10.0, exponent(rng)) * (i % 2 ? 1.0 : -1.0);
    const float f = float_at_least(t);
    ASSERT_GE(static_cast<double>(f), t) << t;
    ASSERT_LE(static_cast<double>(f), t + std::fabs(t) * 1e-6 + 1e-36) << t;
  }
  EXPECT_EQ(float_at_least(kInf), kInf);
  EXPECT_GE(static_cast<double>(float_at_least(3.4028235e38)), 3.4028235e38);
  Nearest best;
  const Ray ray{{0, 0, 0}, 0.0f, {0, 0, 1}, 5.0f};
  EXPECT_EQ(filter_limit(ray, best), 5.0f);  // no hit yet: tmax
  best.t = 2.0000000001;
  EXPECT_GE(static_cast<double>(filter_limit(ray, best)), best.t);
  EXPECT_LT(filter_limit(ray, best), 2.001f);
}

TEST(TriangleFilter, HugeCoordinatesGetNoVerdict) {
  const Triangle t{{3e38f, 0, 0}, {-3e38f, 1, 0}, {0, 3e38f, 0}, 0};
  const Ray r{{0.0f, -3e38f, 1.0f}, 0.0f, {0, 0, -1}, kInf};
  EXPECT_FALSE(rejected(t, r));
  EXPECT_FALSE(rejected(t, r, 1e30f, kInf));
  // A tiny direction: t in the 1e30s, whose products pass the float range; no verdict.
  const Triangle small{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0};
  const Ray slow{{0.25f, 0.25f, 1.0f}, 0.0f, {0, 0, -1e-30f}, kInf};
  EXPECT_FALSE(rejected(small, slow, 0.0f, 1e31f));
}

// Up to sixteen references: two blocks of eight, in one register where the set has sixteen
// lanes (filter_pair, what an any-hit ray's block pairs take), each bit as the one-triangle filter's.
TEST(TriangleFilter, LanesDecideAsOne) {
  std::vector<const Kernels*> sets;
  for (const Kernels* k : runnable_kernels())
    if (k->filter) sets.push_back(k);
  if (sets.empty()) GTEST_SKIP() << "this CPU runs no kernels with lanes (no AVX2)";
  std::mt19937 rng(12);
  for (int round = 0; round < 2000; ++round) {
    Triangle tris[16];
    const Case first = make_case(rng, 1.0f, 0.0f, 10.0f);
    tris[0] = first.tri;
    for (int i = 1; i < 16; ++i) tris[i] = make_case(rng, 1.0f, 0.0f, 10.0f).tri;
    // A leaf's block (triangle_run.h) of triangles named out of order, as a leaf's references
    // name triangles anywhere in the mesh; in odd rounds they share a vertex (a narrow block).
    const uint32_t n = 1 + static_cast<uint32_t>(round % 16);
    Mesh mesh;
    std::vector<uint32_t> ids(n);
    for (uint32_t i = 0; i < n; ++i) {
      ids[i] = (5 * i + 3) % 16;
      const Vec3 v[3] = {tris[i].v0, tris[i].v1, tris[i].v2};
      for (int k = 0; k < 3; ++k) {
        const bool shared = round % 2 == 1 && k == 0 && i > 0;
        mesh.indices.push_back(shared ? 0 : static_cast<uint32_t>(mesh.vertex_count()));
        if (!shared) mesh.positions.insert(mesh.positions.end(), {v[k].x, v[k].y, v[k].z});
      }
    }
    // Mesh indices in the block are ids[i], triangle i of `mesh` is reference i: renumber.
    Mesh named = mesh;
    named.indices.assign(48, 0);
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
    // Windows that hold t = 1 (the first triangle's hit), end just before it, or begin after.
    Ray ray = first.ray;
    const float limits[] = {kInf, 1.0f, 0.9999f, 0.5f};
    ray.tmin = round % 3 == 0 ? 1.0001f : 0.0f;
    const float limit = limits[round % 4];
    uint32_t scalar = 0;
    for (uint32_t i = 0; i < n; ++i) scalar |= (surely_rejected(s, ray, run, i, limit) ? 0u : 1u) << i;
    for (const Kernels* k : sets) ASSERT_EQ(k->filter(ray, run, 0, n, limit), scalar) << k->name << ", round " << round;
  }
}

}  // namespace
}  // namespace octrace
