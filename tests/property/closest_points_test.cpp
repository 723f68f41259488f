// Closest points (scene/closest_points.h, Scene::compute_closest_points) and occupancy: the
// BVH's search against the brute force over every triangle, point by point.
#include "helpers.h"
#include "octrace/scene.h"
#include "scene/closest_points.h"

namespace octrace::test {
namespace {

/// The brute force: every triangle, the same tie rule (smaller index on equal distance).
ClosestPoint closest_by_brute_force(const std::vector<Triangle>& tris, const float point[3]) {
  const double p[3] = {point[0], point[1], point[2]};
  ClosestPoint best;
  if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) return best;
  for (const Triangle& t : tris) best.consider(closest_on_triangle(p, t), static_cast<int32_t>(t.prim));
  return best;
}

/// Points in and around the mesh's box, far away, on its vertices and on its edges' midpoints.
std::vector<float> query_points(const Mesh& m, size_t count, uint32_t seed) {
  Vec3 lo, hi;
  m.bounds(lo, hi);
  const Vec3 ext = hi - lo;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(-0.2f, 1.2f);
  std::normal_distribution<float> normal;
  std::vector<float> p;
  for (size_t i = 0; i < count; ++i) {
    Vec3 q{lo.x + unit(rng) * ext.x, lo.y + unit(rng) * ext.y, lo.z + unit(rng) * ext.z};
    if (i % 10 == 0) q = q + Vec3{normal(rng), normal(rng), normal(rng)} * (20.0f * std::sqrt(dot(ext, ext)));  // far away
    if (i % 10 == 1) q = m.vertex(m.indices[rng() % m.indices.size()]);
    if (i % 10 == 2) {
      const size_t t = rng() % m.triangle_count();
      q = (m.vertex(m.indices[3 * t]) + m.vertex(m.indices[3 * t + 1])) * 0.5f;
    }
    p.insert(p.end(), {q.x, q.y, q.z});
  }
  return p;
}

void expect_same_as_brute_force(const Mesh& mesh, const BvhOptions& options, const std::vector<float>& points, const std::string& label) {
  const Bvh bvh = build_bvh(mesh, options);
  const auto tris = triangles_of(mesh);
  const size_t n = points.size() / 3;
  std::vector<ClosestPoint> found(n);
  closest_points(bvh, points.data(), n, found.data());
  size_t wrong = 0;
  for (size_t i = 0; i < n; ++i) {
    const ClosestPoint ref = closest_by_brute_force(tris, &points[3 * i]);
    if (found[i].prim == ref.prim && found[i].at.d2 == ref.at.d2) continue;
    if (++wrong <= 5)
      ADD_FAILURE() << label << " point " << i << " (" << points[3 * i] << ", " << points[3 * i + 1] << ", " << points[3 * i + 2]
                    << "): got triangle " << found[i].prim << " at d2 " << found[i].at.d2 << ", brute force " << ref.prim << " at " << ref.at.d2;
  }
  EXPECT_EQ(wrong, 0u) << label << ": " << wrong << " of " << n << " points differ";
}

TEST(ClosestOnTriangle, InsideOnEdgesAtVerticesAndFlat) {
  const Triangle t{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, 0};
  auto at = [&](double x, double y, double z) {
    const double p[3] = {x, y, z};
    return closest_on_triangle(p, t);
  };
  const PointOnTriangle above = at(0.5, 0.5, 3.0);  // projects inside
  EXPECT_DOUBLE_EQ(above.d2, 9.0);
  EXPECT_DOUBLE_EQ(above.q[0], 0.5);
  EXPECT_DOUBLE_EQ(above.u, 0.25);
  EXPECT_DOUBLE_EQ(above.v, 0.25);
  const PointOnTriangle edge = at(1.0, -1.0, 0.0);  // beside edge v0v1
  EXPECT_DOUBLE_EQ(edge.d2, 1.0);
  EXPECT_DOUBLE_EQ(edge.u, 0.5);
  EXPECT_DOUBLE_EQ(edge.v, 0.0);
  const PointOnTriangle corner = at(-1.0, -1.0, 1.0);  // beyond v0
  EXPECT_DOUBLE_EQ(corner.d2, 3.0);
  EXPECT_DOUBLE_EQ(corner.u + corner.v, 0.0);
  const PointOnTriangle hypotenuse = at(2.0, 2.0, 0.0);  // beyond edge v1v2, at its middle
  EXPECT_DOUBLE_EQ(hypotenuse.d2, 2.0);
  EXPECT_DOUBLE_EQ(hypotenuse.u, 0.5);
  EXPECT_DOUBLE_EQ(hypotenuse.v, 0.5);
  // A segment and a point: the nearest point of the segment, and the point itself.
  const double p[3] = {1.0, 5.0, 0.0};
  const PointOnTriangle seg = closest_on_triangle(p, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, 1});
  EXPECT_DOUBLE_EQ(seg.d2, 25.0);
  const PointOnTriangle dot = closest_on_triangle(p, {{3, 5, 0}, {3, 5, 0}, {3, 5, 0}, 2});
  EXPECT_DOUBLE_EQ(dot.d2, 4.0);
  // Against a dense sampling of random triangles: never farther than the nearest sample, and
  // the point lies on the triangle (its weights in [0, 1] and the point they give).
  std::mt19937 rng(7);
  std::normal_distribution<float> normal;
  for (int i = 0; i < 300; ++i) {
    const Triangle r{{normal(rng), normal(rng), normal(rng)}, {normal(rng), normal(rng), normal(rng)}, {normal(rng), normal(rng), normal(rng)}, 0};
    const double q[3] = {2.0 * normal(rng), 2.0 * normal(rng), 2.0 * normal(rng)};
    const PointOnTriangle c = closest_on_triangle(q, r);
    ASSERT_GE(c.u, 0.0);
    ASSERT_GE(c.v, 0.0);
    ASSERT_LE(c.u + c.v, 1.0 + 1e-12);
    double sampled = 1e300;
    const double v0[3] = {r.v0.x, r.v0.y, r.v0.z}, v1[3] = {r.v1.x, r.v1.y, r.v1.z}, v2[3] = {r.v2.x, r.v2.y, r.v2.z};
    auto on_triangle = [&](double u, double v, int k) { return v0[k] + u * (v1[k] - v0[k]) + v * (v2[k] - v0[k]); };
    constexpr int kSteps = 60;
    for (int a = 0; a <= kSteps; ++a)
      for (int b = 0; a + b <= kSteps; ++b) {
        double d2 = 0.0;
        for (int k = 0; k < 3; ++k) d2 += (on_triangle(double(a) / kSteps, double(b) / kSteps, k) - q[k]) * (on_triangle(double(a) / kSteps, double(b) / kSteps, k) - q[k]);
        sampled = std::min(sampled, d2);
      }
    ASSERT_LE(c.d2, sampled * (1 + 1e-12)) << "triangle " << i;
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(on_triangle(c.u, c.v, k), c.q[k], 1e-9) << "triangle " << i;
  }
}

TEST(PropertyClosestPoints, SameAsBruteForceOnSoups) {
  Mesh mesh = random_soup(1500, 61);
  add_degenerates(mesh, 100, 62);
  const auto points = query_points(mesh, 2000, 63);
  expect_same_as_brute_force(mesh, {}, points, "soup");
  expect_same_as_brute_force(mesh, {1, 1.0f, 0}, points, "soup, leaves of one triangle");
  expect_same_as_brute_force(mesh, {32, 0.1f, 0}, points, "soup, large leaves");
}

TEST(PropertyClosestPoints, SameAsBruteForceOnClosedAndFlatMeshes) {
  const Mesh closed = make_procedural_scene({10000, 5});
  expect_same_as_brute_force(closed, {}, query_points(closed, 1500, 64), "closed mesh");
  const Mesh grid = flat_grid(40, 65, 0.5f);
  expect_same_as_brute_force(grid, {}, query_points(grid, 3000, 66), "wavy grid");
  const Mesh flat = flat_grid(30, 67);
  expect_same_as_brute_force(flat, {}, query_points(flat, 2000, 68), "flat grid");
}

TEST(Scene, ClosestPointsNameGeometriesAndFaces) {
  Scene scene;
  const float a[] = {0, 0, 0, 1, 0, 0, 0, 1, 0}, b[] = {0, 0, 5, 1, 0, 5, 0, 1, 5, 1, 1, 5};
  const uint32_t one[] = {0, 1, 2}, two[] = {0, 1, 2, 1, 3, 2};
  scene.add_triangles(a, 3, one, 1);
  scene.add_triangles(b, 4, two, 2);
  const float points[] = {0.2f, 0.2f, 1.0f, 0.9f, 0.9f, 4.0f, NAN, 0.0f, 0.0f};
  float q[9], d[3], uv[6], normal[9];
  uint32_t g[3], f[3];
  scene.compute_closest_points(points, 3, {q, d, g, f, uv, normal});
  EXPECT_EQ(g[0], 0u);
  EXPECT_EQ(f[0], 0u);
  EXPECT_FLOAT_EQ(d[0], 1.0f);
  EXPECT_FLOAT_EQ(q[2], 0.0f);
  EXPECT_FLOAT_EQ(uv[0], 0.2f);
  EXPECT_FLOAT_EQ(normal[2], 1.0f);
  EXPECT_EQ(g[1], 1u);
  EXPECT_EQ(f[1], 1u);  // the second triangle of geometry 1
  EXPECT_FLOAT_EQ(d[1], 1.0f);
  EXPECT_EQ(g[2], kInvalidId);
  EXPECT_EQ(f[2], kInvalidId);
  EXPECT_TRUE(std::isinf(d[2]));
  EXPECT_TRUE(std::isnan(q[6]));
}

TEST(Scene, OccupancyInsideAndOutsideAClosedMesh) {
  // The procedural scene is closed, and every point within radius 0.5 of its center is inside
  // (PropertyClosedMesh); points beyond its box are outside.
  const Mesh mesh = make_procedural_scene({20000, 7});
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  Scene scene;
  scene.add_mesh(mesh);
  std::mt19937 rng(8);
  std::normal_distribution<float> normal;
  std::vector<float> points;
  std::vector<float> expected;
  for (int i = 0; i < 2000; ++i) {
    Vec3 g{normal(rng), normal(rng), normal(rng)};
    g = g * (1.0f / std::sqrt(dot(g, g)));
    const bool in = i % 2 == 0;
    const Vec3 p = in ? g * (0.5f * std::uniform_real_distribution<float>(0.0f, 1.0f)(rng)) : (hi - lo) * 0.5f + hi + g * 0.1f;
    points.insert(points.end(), {p.x, p.y, p.z});
    expected.push_back(in ? 1.0f : 0.0f);
  }
  for (uint32_t samples : {1u, 3u}) {
    std::vector<float> occupied(expected.size());
    scene.compute_occupancy(points.data(), expected.size(), samples, occupied.data());
    EXPECT_EQ(occupied, expected) << samples << " samples";
  }
  float one;
  EXPECT_THROW(scene.compute_occupancy(points.data(), 1, 2, &one), ArgumentError);
  EXPECT_THROW(scene.compute_occupancy(points.data(), 1, 0, &one), ArgumentError);
}

}  // namespace
}  // namespace octrace::test
