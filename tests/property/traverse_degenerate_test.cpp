// Octree walk vs brute force on the rays the sign tests find hardest (DIGEST "traps"): along
// axes, through cell faces, edges and corners, inside cell faces, grazing; and on degenerate
// meshes: flat, empty, one triangle, NaN vertices.
#include "hard_rays.h"
#include "helpers.h"

namespace octrace::test {
namespace {

TEST(PropertyDegenerate, HardRaysOnRandomSoup) {
  Mesh mesh = random_soup(1500, 21);
  add_degenerates(mesh, 100, 22);
  for (const OctreeOptions& options : {OctreeOptions{}, OctreeOptions{7, 2, 3, 0, false}}) {
    const Octree o = build_octree(mesh, options);
    expect_same_as_brute_force(o, triangles_of(mesh), hard_rays(mesh, o, 15000, 23), "hard rays");
  }
}

TEST(PropertyDegenerate, HardRaysOnClosedMesh) {
  const Mesh mesh = make_procedural_scene({10000, 9});
  const Octree o = build_octree(mesh);
  const auto rays = hard_rays(mesh, o, 15000, 31);
  expect_same_as_brute_force(o, triangles_of(mesh), rays, "hard rays, closed mesh");
  expect_same_as_brute_force(o, triangles_of(mesh), rays, "hard rays, closed mesh, any", Query::Any);
}

TEST(PropertyDegenerate, MeshFlatInOneAxis) {
  // A mesh in the plane z = 0.3: zero extent along z, and rays inside that plane.
  Mesh mesh = random_soup(1000, 41);
  for (size_t i = 2; i < mesh.positions.size(); i += 3) mesh.positions[i] = 0.3f;
  const Octree o = build_octree(mesh);
  auto rays = random_rays(mesh, 4000, 42);
  std::mt19937 rng(43);
  std::normal_distribution<float> normal;
  for (int i = 0; i < 2000; ++i) rays.push_back({{normal(rng), normal(rng), 0.3f}, 0.0f, {normal(rng), normal(rng), 0.0f}, kInf});
  auto more = hard_rays(mesh, o, 4000, 44);
  rays.insert(rays.end(), more.begin(), more.end());
  const size_t hits = expect_same_as_brute_force(o, triangles_of(mesh), rays, "flat mesh");
  EXPECT_GT(hits, 100u);
}

TEST(PropertyDegenerate, InvalidRaysMiss) {
  const Mesh mesh = random_soup(200, 51);
  const Octree o = build_octree(mesh);
  const float nan = std::nanf("");
  const std::vector<Ray> rays = {
      {{0.5f, 0.5f, -1}, 0, {0, 0, 0}, kInf},          // zero direction
      {{nan, 0.5f, -1}, 0, {0, 0, 1}, kInf},           // NaN origin
      {{0.5f, 0.5f, -1}, 0, {0, nan, 1}, kInf},        // NaN direction
      {{0.5f, 0.5f, -1}, 0, {0, kInf, 1}, kInf},       // infinite direction
      {{0.5f, 0.5f, -1}, 2.0f, {0, 0, 1}, 1.0f},       // tmin > tmax
      {{0.5f, 0.5f, -1}, 0, {0, 0, 1}, nan},           // NaN tmax
      {{0.5f, 0.5f, -1}, nan, {0, 0, 1}, kInf},        // NaN tmin
      {{-kInf, 0.5f, 0.5f}, 0, {1, 0, 0}, kInf},       // infinite origin
  };
  std::vector<Hit> hits(rays.size());
  trace(o, rays.data(), hits.data(), rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    EXPECT_EQ(hits[i].prim, -1) << "ray " << i;
    EXPECT_TRUE(std::isinf(hits[i].t)) << "ray " << i;
  }
}

TEST(PropertyDegenerate, EmptyAndTinyMeshes) {
  Mesh empty;
  const Octree e = build_octree(empty);
  EXPECT_EQ(e.leaf_count(), 1u);
  Ray r{{0, 0, -1}, 0, {0, 0, 1}, kInf};
  Hit h;
  trace(e, &r, &h, 1);
  EXPECT_FALSE(h.hit());

  Mesh one;
  one.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  one.indices = {0, 1, 2};
  const Octree o = build_octree(one);
  auto rays = random_rays(one, 5000, 61);
  expect_same_as_brute_force(o, triangles_of(one), rays, "one triangle");
  expect_same_as_brute_force(o, triangles_of(one), hard_rays(one, o, 5000, 62), "one triangle, hard rays");
}

TEST(PropertyDegenerate, TrianglesCollapsedByFloatRoundingAreNeverHit) {
  // A closed mesh moved far from the origin and rounded to float there: many triangles collapse
  // to segments on the float grid. Rays start on those segments' lines (their vertices, in
  // every direction) and in the box, and many rays of the box lie in faces' planes (their
  // directions are differences of grid points); none may hit a triangle without area, on the
  // lanes, the one-ray walk, the BVH or the brute force (raycheck found t = 0 hits on such
  // segments, and on faces seen edge-on).
  Mesh mesh = make_procedural_scene({10000, 13});
  auto has_area = [](const Triangle& t) {  // collinear on a float grid: the cross product is exactly zero
    const Vec3 e = t.v1 - t.v0, f = t.v2 - t.v0;
    return cross(e, f).x != 0.0f || cross(e, f).y != 0.0f || cross(e, f).z != 0.0f;
  };
  for (size_t i = 0; i < mesh.positions.size(); ++i) mesh.positions[i] = mesh.positions[i] * 0.02f + (i % 3 == 1 ? -20000.0f : 30000.0f);
  const auto tris = triangles_of(mesh);
  std::vector<Ray> rays = random_rays(mesh, 6000, 91);
  std::mt19937 rng(92);
  std::normal_distribution<float> normal;
  size_t collapsed = 0;
  for (const Triangle& t : tris) {
    if (has_area(t)) continue;
    ++collapsed;
    for (const Vec3& o : {t.v0, t.v1, t.v2}) rays.push_back({o, 0.0f, {normal(rng), normal(rng), normal(rng)}, kInf});
    rays.push_back({t.v0, 0.0f, t.v1 - t.v0, kInf});
  }
  ASSERT_GT(collapsed, 200u) << "the rounding should collapse triangles";
  const Octree o = build_octree(mesh);
  const size_t hits = expect_same_as_brute_force(o, tris, rays, "collapsed triangles");
  EXPECT_GT(hits, rays.size() / 4);
  std::vector<Hit> found(rays.size());
  trace(o, rays.data(), found.data(), rays.size());
  for (size_t i = 0; i < rays.size(); ++i)
    if (found[i].hit()) {
      ASSERT_TRUE(has_area(tris[static_cast<size_t>(found[i].prim)])) << "ray " << i << " hit a triangle without area";
    }
}

TEST(PropertyDegenerate, NonFiniteVerticesAreSkipped) {
  Mesh mesh = random_soup(500, 71);
  for (int k = 0; k < 20; ++k) mesh.positions[9 * k * 7 + (k % 9)] = k % 2 ? std::nanf("") : kInf;
  const Octree o = build_octree(mesh);
  EXPECT_EQ(o.stats().skipped_triangles, 20u);
  expect_same_as_brute_force(o, triangles_of(mesh), random_rays(mesh, 5000, 72), "NaN vertices");
}

}  // namespace
}  // namespace octrace::test

namespace octrace::test {
namespace {

TEST(PropertyDegenerate, HugeTinyAndDenormalCoordinates) {
  // The same scene at the scales a float can hold: the walk works in the root's frame, the
  // triangle test in double, so every scale must give the brute force's answers.
  for (float scale : {1e34f, 1e30f, 1e20f, 1e-20f, 1e-30f, 1e-34f}) {
    Mesh mesh = random_soup(300, 81);
    for (float& x : mesh.positions) x *= scale;
    const Octree o = build_octree(mesh);
    auto rays = random_rays(mesh, 3000, 82);
    expect_same_as_brute_force(o, triangles_of(mesh), rays, "scale " + std::to_string(scale));
  }
  // Denormal coordinates (below 1.2e-38) keep too few bits: the build refuses, naming the fix.
  Mesh tiny = random_soup(50, 83);
  for (float& x : tiny.positions) x *= 1e-41f;
  try {
    build_octree(tiny);
    ADD_FAILURE() << "a denormal scene was built";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scale the mesh up"), std::string::npos) << e.what();
  }
}

TEST(PropertyDegenerate, MemoryBudgetStopsTheBuildWithAnError) {
  const Mesh mesh = random_soup(2000, 91);
  OctreeOptions options;
  options.max_depth = 12;
  options.leaf_size = 1;
  options.max_memory = 4u << 20;  // 4 MiB
  try {
    build_octree(mesh, options);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--max-memory"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace octrace::test
