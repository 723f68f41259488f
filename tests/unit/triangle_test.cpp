// The watertight ray/triangle test: values, orientation, degeneracy, no cracks, tie rule.
#include <gtest/gtest.h>

#include <random>

#include "octrace/device/triangle.h"

namespace octrace {
namespace {

Hit cast(const Triangle& t, const Ray& r) {
  Hit h;
  intersect(make_shear(r), t, r.tmin, r.tmax, h);
  return h;
}

TEST(Triangle, HitGivesDistanceAndBarycentrics) {
  const Triangle t{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 7};
  const Hit h = cast(t, {{0.25f, 0.5f, 2.0f}, 0.0f, {0, 0, -2.0f}, kInf});  // |d| = 2: t in units of d
  ASSERT_EQ(h.prim, 7);
  EXPECT_FLOAT_EQ(h.t, 1.0f);
  EXPECT_FLOAT_EQ(h.u, 0.25f);
  EXPECT_FLOAT_EQ(h.v, 0.5f);
  const Hit back = cast(t, {{0.25f, 0.5f, -2.0f}, 0.0f, {0, 0, 1.0f}, kInf});  // from behind
  EXPECT_EQ(back.prim, 7);
  EXPECT_FLOAT_EQ(back.t, 2.0f);
}

TEST(Triangle, RespectsTheInterval) {
  const Triangle t{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0};
  EXPECT_FALSE(cast(t, {{0.2f, 0.2f, 1}, 0.0f, {0, 0, -1}, 0.5f}).hit());
  EXPECT_FALSE(cast(t, {{0.2f, 0.2f, 1}, 1.5f, {0, 0, -1}, kInf}).hit());
  EXPECT_TRUE(cast(t, {{0.2f, 0.2f, 1}, 1.0f, {0, 0, -1}, 1.0f}).hit());  // closed interval
  EXPECT_FALSE(cast(t, {{0.7f, 0.7f, 1}, 0.0f, {0, 0, -1}, kInf}).hit());
}

TEST(Triangle, DegenerateTrianglesAreNeverHit) {
  const Triangle line{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, 0}, point{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, 1};
  std::mt19937 rng(1);
  std::normal_distribution<float> n;
  for (int i = 0; i < 10000; ++i) {
    const Ray r{{n(rng), n(rng), n(rng)}, 0.0f, {n(rng), n(rng), n(rng)}, kInf};
    EXPECT_FALSE(cast(line, r).hit());
    EXPECT_FALSE(cast(point, r).hit());
  }
}

TEST(Triangle, SharedEdgeHasNoCrack) {
  // Two triangles of a skewed (tilted, planar) quad, seen from above, so they project to both
  // sides of their shared diagonal: rays aimed at points of the diagonal must hit one. (On a
  // silhouette fold both triangles project to one side, and a miss is then correct.)
  auto tilt = [](float x, float y) { return Vec3{x, y, 0.3f + 0.2f * x - 0.1f * y}; };
  const Vec3 a = tilt(0.1f, 0.2f), b = tilt(1.3f, 0.1f), c = tilt(1.1f, 1.4f), d = tilt(0.0f, 1.2f);
  const Triangle t0{a, b, c, 0}, t1{a, c, d, 1};
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::normal_distribution<float> n;
  for (int i = 0; i < 100000; ++i) {
    const float s = 0.01f + 0.98f * u(rng);
    const Vec3 target = a + (c - a) * s;
    const Vec3 o{n(rng) * 3.0f, n(rng) * 3.0f, 2.0f + u(rng)};
    const Ray r{o, 0.0f, target - o, kInf};
    Hit h;
    const RayShear sh = make_shear(r);
    intersect(sh, t0, r.tmin, r.tmax, h);
    intersect(sh, t1, r.tmin, r.tmax, h);
    ASSERT_TRUE(h.hit()) << "crack at s=" << s;
  }
}

TEST(Triangle, EqualDistanceGoesToTheSmallerIndex) {
  const Triangle t0{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 5}, t1{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 3};
  const Ray r{{0.2f, 0.2f, 1}, 0.0f, {0, 0, -1}, kInf};
  const RayShear sh = make_shear(r);
  Hit h;
  intersect(sh, t0, r.tmin, r.tmax, h);
  intersect(sh, t1, r.tmin, r.tmax, h);
  EXPECT_EQ(h.prim, 3);
  Hit g;
  intersect(sh, t1, r.tmin, r.tmax, g);
  intersect(sh, t0, r.tmin, r.tmax, g);
  EXPECT_EQ(g.prim, 3);
}

}  // namespace
}  // namespace octrace
