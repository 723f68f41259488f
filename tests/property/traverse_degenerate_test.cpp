// Octree walk vs brute force on the rays the sign tests find hardest (DIGEST "traps"): along
// axes, through cell faces, edges and corners, inside cell faces, grazing; and on degenerate
// meshes: flat, empty, one triangle, NaN vertices.
#include "helpers.h"

namespace octrace::test {
namespace {

Vec3 to_world(const Octree& o, float x, float y, float z) {
  return {o.root_lo.x + x * o.root_size, o.root_lo.y + y * o.root_size, o.root_lo.z + z * o.root_size};
}

/// Points on leaf boundaries: face centers, edge midpoints and corners of random leaves.
std::vector<Vec3> boundary_points(const Octree& o, size_t count, std::mt19937& rng) {
  std::vector<Vec3> pts;
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (size_t i = 0; i < count; ++i) {
    const LeafBox& b = o.boxes[rng() % o.boxes.size()];
    float p[3];
    const int kind = static_cast<int>(i % 3);  // 0: on a face, 1: on an edge, 2: a corner
    for (int a = 0; a < 3; ++a) {
      const bool snap = a <= kind;
      p[a] = b.lo[a] + (snap ? (rng() % 2 ? b.size : 0.0f) : unit(rng) * b.size);
    }
    std::shuffle(p, p + 3, rng);
    pts.push_back(to_world(o, p[0], p[1], p[2]));
  }
  return pts;
}

std::vector<Ray> hard_rays(const Mesh& mesh, const Octree& o, size_t count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> normal;
  const std::vector<Vec3> pts = boundary_points(o, count, rng);
  Vec3 lo, hi;
  mesh_bounds(mesh, lo, hi);
  const Vec3 center = (lo + hi) * 0.5f;
  std::vector<Ray> rays;
  for (size_t i = 0; i < pts.size(); ++i) {
    const Vec3 p = pts[i];
    const int a = static_cast<int>(rng() % 3);
    Vec3 d{0, 0, 0};
    switch (i % 6) {
      case 0:  // axis-parallel through p, from outside the root
      case 1: {
        d[a] = (i % 2 ? 1.0f : -1.0f);
        Vec3 org = p;
        org[a] = d[a] > 0 ? o.root_lo[a] - 0.25f * o.root_size : o.root_lo[a] + 1.25f * o.root_size;
        rays.push_back({org, 0.0f, d, kInf});
        break;
      }
      case 2: {  // axis-parallel starting at p, inside the root
        d[a] = rng() % 2 ? 1.0f : -1.0f;
        rays.push_back({p, 0.0f, d, kInf});
        break;
      }
      case 3: {  // inside the face plane through p: no motion along axis a
        d = {normal(rng), normal(rng), normal(rng)};
        d[a] = 0.0f;
        rays.push_back({p, 0.0f, d, kInf});
        break;
      }
      case 4: {  // from far away exactly toward p (through a face, an edge or a corner)
        Vec3 g{normal(rng), normal(rng), normal(rng)};
        const Vec3 org = center + g * (o.root_size / std::sqrt(dot(g, g)));
        rays.push_back({org, 0.0f, p - org, kInf});
        break;
      }
      default: {  // grazing: almost parallel to a face, with a tiny or a denormal component
        d = {normal(rng), normal(rng), normal(rng)};
        d[a] = (rng() % 2 ? 1e-7f : 1e-40f) * (rng() % 2 ? 1.0f : -1.0f);
        rays.push_back({p - d * (0.5f * o.root_size), 0.0f, d, kInf});
      }
    }
  }
  return rays;
}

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

TEST(PropertyDegenerate, NonFiniteVerticesAreSkipped) {
  Mesh mesh = random_soup(500, 71);
  for (int k = 0; k < 20; ++k) mesh.positions[9 * k * 7 + (k % 9)] = k % 2 ? std::nanf("") : kInf;
  const Octree o = build_octree(mesh);
  EXPECT_EQ(o.stats.skipped_triangles, 20u);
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
