// The watertight ray/triangle test: values, orientation, degeneracy, no cracks, tie rule.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "octrace/device/triangle.h"

namespace octrace {
namespace {

Hit cast(const Triangle& t, const Ray& r) {
  Nearest h;
  intersect(make_shear(r), t, r.tmin, r.tmax, h);
  return h.hit;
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
    Nearest h;
    const RayShear sh = make_shear(r);
    intersect(sh, t0, r.tmin, r.tmax, h);
    intersect(sh, t1, r.tmin, r.tmax, h);
    ASSERT_TRUE(h.hit.hit()) << "crack at s=" << s;
  }
}

TEST(Triangle, EqualDistanceGoesToTheSmallerIndex) {
  const Triangle t0{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 5}, t1{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 3};
  const Ray r{{0.2f, 0.2f, 1}, 0.0f, {0, 0, -1}, kInf};
  const RayShear sh = make_shear(r);
  Nearest h;
  intersect(sh, t0, r.tmin, r.tmax, h);
  intersect(sh, t1, r.tmin, r.tmax, h);
  EXPECT_EQ(h.hit.prim, 3);
  Nearest g;
  intersect(sh, t1, r.tmin, r.tmax, g);
  intersect(sh, t0, r.tmin, r.tmax, g);
  EXPECT_EQ(g.hit.prim, 3);
}

TEST(Triangle, OriginOnTheTriangleHitsAtZero) {
  // The triangle in z = 0, the origin on it, directions of every slope: x or y dominant too,
  // where the sheared numerator rounded to -1e-17 and tmin = 0 refused it.
  const Triangle t{{-1, -1, 0}, {2, -1, 0}, {-1, 2, 0}, 0};
  std::mt19937 rng(3);
  std::normal_distribution<float> n;
  for (int i = 0; i < 20000; ++i) {
    const Ray r{{0.1f * n(rng), 0.1f * n(rng), 0.0f}, 0.0f, {n(rng), n(rng), 0.05f * n(rng)}, kInf};
    const Hit h = cast(t, r);
    ASSERT_TRUE(h.hit()) << "ray " << i;
    ASSERT_EQ(h.t, 0.0f) << "ray " << i;
  }
  // From its first vertex, in any plane.
  const Triangle slanted{{0.3f, 0.1f, 0.7f}, {1.3f, 0.4f, 0.2f}, {0.5f, 1.1f, 0.9f}, 1};
  for (int i = 0; i < 20000; ++i) {
    const Hit h = cast(slanted, {slanted.v0, 0.0f, {n(rng), n(rng), n(rng)}, kInf});
    ASSERT_TRUE(h.hit() && h.t == 0.0f) << "ray " << i;
  }
}

TEST(Triangle, TheWindowAndTiesAreOnTheDoubleT) {
  // A t whose double value lies just below tmin rounds up to it in float: outside the window.
  const Triangle t{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0};
  const Ray r{{0.2f, 0.2f, 1.0f}, 0.0f, {0, 0, -3.0f}, kInf};  // t = 1/3
  Nearest n;
  intersect(make_shear(r), t, r.tmin, r.tmax, n);
  ASSERT_TRUE(n.hit.hit());
  const bool rounded_up = static_cast<double>(n.hit.t) > n.t;
  Ray cut = r;
  (rounded_up ? cut.tmin : cut.tmax) = n.hit.t;
  EXPECT_FALSE(cast(t, cut).hit()) << "the float t is on the window's edge, the double t outside";
  (rounded_up ? cut.tmax : cut.tmin) = n.hit.t;
  (rounded_up ? cut.tmin : cut.tmax) = rounded_up ? 0.0f : kInf;
  EXPECT_TRUE(cast(t, cut).hit());
  // Two triangles 1e-9 apart along the ray: one float t, two double t; the nearer wins although
  // its index is larger.
  const Triangle nearer{{0, 0, 1e-9f}, {1, 0, 1e-9f}, {0, 1, 1e-9f}, 9}, farther{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2};
  const RayShear sh = make_shear(r);
  Nearest both;
  intersect(sh, farther, r.tmin, r.tmax, both);
  intersect(sh, nearer, r.tmin, r.tmax, both);
  EXPECT_EQ(both.hit.prim, 9);
}

TEST(Triangle, TBeyondTheFloatRangeIsAMiss) {
  const Triangle t{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0};
  const Hit far = cast(t, {{0.2f, 0.2f, 1.0f}, 0.0f, {0, 0, -1e-39f}, kInf});  // t = 1e39
  EXPECT_FALSE(far.hit());
  EXPECT_TRUE(std::isinf(far.t));
  const Hit tiny = cast(t, {{0.2f, 0.2f, 1.0f}, 0.0f, {0, 0, -1e38f}, kInf});  // t = 1e-38
  ASSERT_TRUE(tiny.hit());
  EXPECT_FLOAT_EQ(tiny.t, 1e-38f);
}

}  // namespace
}  // namespace octrace
