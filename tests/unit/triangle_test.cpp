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

TEST(Triangle, SegmentsAreNotHitFromTheirOwnLine) {
  // A segment seen from a point of its own line projects to a point, yet the sheared edge
  // functions round to a tiny determinant of either sign: the test once hit it at t = 0
  // (raycheck, the Bunny moved to (1e4, -2e4, 3e4), where float rounding collapses triangles).
  std::mt19937 rng(3);
  std::normal_distribution<float> n;
  std::uniform_int_distribution<int> step(-40, 40);
  for (int i = 0; i < 20000; ++i) {
    // Vertices and origin on one line, all exact floats: integer multiples of an integer step.
    const Vec3 p{static_cast<float>(step(rng)), static_cast<float>(step(rng)), static_cast<float>(step(rng))};
    Vec3 d{static_cast<float>(step(rng) % 4), static_cast<float>(step(rng) % 4), static_cast<float>(step(rng) % 4)};
    if (i % 2) d = {static_cast<float>(step(rng) % 4), 0.0f, 0.0f};  // along an axis, as at 1e4 below
    const Vec3 base = i % 3 ? p : p + Vec3{9999.0f, -20000.0f, 30000.0f};
    const float s0 = static_cast<float>(step(rng)), s1 = static_cast<float>(step(rng)), s2 = static_cast<float>(step(rng));
    const Triangle seg{base + d * s0, base + d * s1, base + d * s2, 0};
    const Vec3 o = base + d * static_cast<float>(step(rng));
    const Ray r{o, 0.0f, {n(rng), n(rng), n(rng)}, kInf};
    ASSERT_FALSE(cast(seg, r).hit()) << "segment hit from its line, ray " << i;
    const Ray along{o, 0.0f, d * (step(rng) > 0 ? 1.0f : -1.0f), kInf};  // and along it
    if (d.x != 0.0f || d.y != 0.0f || d.z != 0.0f) {
      ASSERT_FALSE(cast(seg, along).hit()) << "segment hit along itself, ray " << i;
    }
  }
}

TEST(Triangle, RaysInTheTrianglesPlaneMiss) {
  // Edge-on: the exact determinant is zero, the computed one a rounding of either sign. A face
  // on a coarse float grid and rays on that grid, in its plane (n . d = 0 exactly: n = (-1, 1,
  // -1), the case raycheck's far Bunny gave), from points of the plane outside the face.
  const float g = 0x1p-9f;  // the float grid at 3e4
  const Vec3 a{29999.9863f, -19999.9863f, 30000.0059f};
  const Triangle face{a, a + Vec3{0, g, g}, a + Vec3{g, g, 0}, 0};
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> k(-64, 64);
  int in_plane = 0;
  for (int i = 0; i < 20000; ++i) {
    const float x = static_cast<float>(k(rng)), y = static_cast<float>(k(rng));  // o = a + x (g,g,0) + y (0,g,g): in the plane
    const Vec3 o = a + Vec3{x * g, (x + y) * g, y * g};
    const float dx = static_cast<float>(k(rng)), dy = static_cast<float>(k(rng));
    const Vec3 d{dx * g, (dx + dy) * g, dy * g};
    if (d.x == 0.0f && d.y == 0.0f) continue;
    ++in_plane;
    ASSERT_FALSE(cast(face, {o, 0.0f, d, kInf}).hit()) << "hit edge-on, ray " << i;
  }
  EXPECT_GT(in_plane, 19000);
  // Not too strict: a face far smaller than its distance is hit, and so is one at a grazing
  // 1e-6 of a radian.
  const Triangle small{{1000.0f, 0, 0}, {1000.0f, 1e-3f, 0}, {1000.0f, 0, 1e-3f}, 1};
  EXPECT_TRUE(cast(small, {{0, 2.5e-4f, 2.5e-4f}, 0.0f, {1.0f, 0, 0}, kInf}).hit());
  const Triangle wall{{0, 0, 0}, {0, 1, 0}, {0, 0, 1}, 2};
  const Hit graze = cast(wall, {{-1e-6f, -1.0f, 0.25f}, 0.0f, {1e-6f, 1.25f, 0}, kInf});
  EXPECT_EQ(graze.prim, 2);
  EXPECT_NEAR(graze.t, 1.0f, 1e-6f);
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
