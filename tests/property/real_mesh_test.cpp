// The Stanford meshes from ../shared/meshes when present (skipped politely otherwise): every
// encoding reads the same, and the octree matches brute force ray by ray.
#include <filesystem>

#include "helpers.h"

namespace octrace::test {
namespace {

bool have(const std::string& file) { return std::filesystem::exists(mesh_path(file)); }

/// Two encodings of one scan must read to the same mesh.
void expect_same_mesh(const std::string& a, const std::string& b, size_t triangles) {
  if (!have(a) || !have(b)) GTEST_SKIP() << a << " or " << b << " not in " << OCTRACE_MESH_DIR;
  const Mesh first = load_mesh(mesh_path(a)), second = load_mesh(mesh_path(b));
  EXPECT_EQ(first.triangle_count(), triangles);
  EXPECT_EQ(first.positions, second.positions);
  EXPECT_EQ(first.indices, second.indices);
}

TEST(PropertyRealMesh, BunnyAsciiAndBinaryAgree) { expect_same_mesh("bun_zipper.ply", "bun_zipper_le.ply", 69451); }
TEST(PropertyRealMesh, DragonGzipAndBinaryAgree) { expect_same_mesh("dragon_vrip.ply.gz", "dragon_vrip_le.ply", 871414); }

void check_mesh(const std::string& file, size_t rays_per_kind) {
  if (!have(file)) GTEST_SKIP() << file << " not in " << OCTRACE_MESH_DIR;
  const Mesh mesh = load_mesh(mesh_path(file));
  const Octree o = build_octree(mesh);
  const auto tris = triangles_of(mesh);
  expect_same_as_brute_force(o, tris, random_rays(mesh, rays_per_kind, 1), file + " random");
  // Rays aimed at vertices: the watertight case.
  std::mt19937 rng(2);
  std::normal_distribution<float> n;
  Vec3 lo, hi;
  mesh_bounds(mesh, lo, hi);
  const Vec3 c = (lo + hi) * 0.5f;
  std::vector<Ray> at_vertices(rays_per_kind);
  for (Ray& r : at_vertices) {
    Vec3 g{n(rng), n(rng), n(rng)};
    const Vec3 org = c + g * (0.3f / std::sqrt(dot(g, g)));
    r = {org, 0.0f, mesh.vertex(mesh.indices[rng() % mesh.indices.size()]) - org, kInf};
  }
  expect_same_as_brute_force(o, tris, at_vertices, file + " at vertices");
}

TEST(PropertyRealMesh, BunnyMatchesBruteForce) { check_mesh("bun_zipper_le.ply", 3000); }
TEST(PropertyRealMesh, DragonMatchesBruteForce) { check_mesh("dragon_vrip_le.ply", 300); }

}  // namespace
}  // namespace octrace::test
