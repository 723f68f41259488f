// The edges of the contract (README, "Answers you can rely on"): origins on a triangle with
// tmin = 0, windows cut at a hit's own t, ties in float, directions whose scale overflows a
// float, negative tmin. Every backend must return the brute force's answer, and the brute
// force must follow the contract: the window test and the tie rule on the test's double t.
#include <filesystem>

#include "helpers.h"

namespace octrace::test {
namespace {

/// Every available backend but Embree (which rounds in float) must equal the brute force.
void expect_exact_backends(const Mesh& mesh, const std::vector<Ray>& rays, const std::vector<Hit>& ref, const std::string& label) {
  expect_same_answers(*make_accelerator(Backend::Octree, mesh), rays, ref, label, Query::Closest);
  expect_same_answers(*make_accelerator(Backend::Bvh, mesh), rays, ref, label, Query::Closest);
}

/// t of the ray's crossing with triangle `prim`'s plane, in long double: an independent check
/// that the brute force's answer lies in the window.
long double plane_t(const Mesh& mesh, uint32_t prim, const Ray& r) {
  const Triangle t = mesh.triangle(prim);
  long double e1[3], e2[3], n[3], w[3];
  for (int a = 0; a < 3; ++a) {
    e1[a] = static_cast<long double>(t.v1[a]) - t.v0[a];
    e2[a] = static_cast<long double>(t.v2[a]) - t.v0[a];
    w[a] = static_cast<long double>(t.v0[a]) - r.org[a];
  }
  for (int a = 0; a < 3; ++a) n[a] = e1[(a + 1) % 3] * e2[(a + 2) % 3] - e1[(a + 2) % 3] * e2[(a + 1) % 3];
  long double num = 0, den = 0;
  for (int a = 0; a < 3; ++a) num += n[a] * w[a], den += n[a] * r.dir[a];
  return num / den;
}

TEST(PropertyContract, OriginOnAFlatMeshHitsAtZero) {
  // Origins on the triangles of a plane, tmin = 0, directions of every slope (many grazing,
  // where the dominant axis is not z): the nearest hit is the triangle under the origin, t = 0.
  const Mesh mesh = flat_grid(24, 1);
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> normal;
  std::vector<Ray> rays;
  for (int i = 0; i < 6000; ++i) {
    const Triangle t = mesh.triangle(static_cast<uint32_t>(rng() % mesh.triangle_count()));
    const float a = 0.05f + 0.9f * unit(rng), b = (1.0f - a) * (0.05f + 0.9f * unit(rng));
    const Vec3 o{t.v0.x + a * (t.v1.x - t.v0.x) + b * (t.v2.x - t.v0.x), t.v0.y + a * (t.v1.y - t.v0.y) + b * (t.v2.y - t.v0.y), 0.0f};
    Vec3 d{normal(rng), normal(rng), normal(rng) * (i % 3 == 0 ? 0.01f : 1.0f)};
    if (d.z == 0.0f) d.z = 0.5f;
    rays.push_back({o, 0.0f, d, kInf});
  }
  const auto ref = brute_force_answers(triangles_of(mesh), rays);
  size_t at_zero = 0;
  for (const Hit& h : ref) at_zero += h.hit() && h.t == 0.0f;
  EXPECT_EQ(at_zero, rays.size()) << "brute force: origins on the mesh must hit at t = 0";
  expect_exact_backends(mesh, rays, ref, "origins on a flat mesh");
  if (backend_available(Backend::Embree)) {
    std::vector<Hit> hits(rays.size());
    make_accelerator(Backend::Embree, mesh)->trace(rays.data(), hits.data(), rays.size(), {});
    size_t embree_zero = 0;
    for (const Hit& h : hits) embree_zero += h.hit() && h.t == 0.0f;
    EXPECT_EQ(embree_zero, rays.size()) << "embree";
  }
}

/// Rays from `distance` scene sizes away toward points of the mesh's box, and for each one that
/// hits, the same ray with tmin and then tmax set to the hit's t.
std::vector<Ray> windows_at_hits(const Mesh& mesh, float distance, size_t count, uint32_t seed) {
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  const Vec3 c = (lo + hi) * 0.5f, ext = hi - lo;
  const float r = std::sqrt(dot(ext, ext));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> normal;
  std::vector<Ray> rays;
  for (size_t i = 0; i < count; ++i) {
    Vec3 g{normal(rng), normal(rng), normal(rng)};
    const Vec3 o = c + g * (distance * r / std::sqrt(dot(g, g)));
    const Vec3 target{lo.x + unit(rng) * ext.x, lo.y + unit(rng) * ext.y, lo.z + unit(rng) * ext.z};
    rays.push_back({o, 0.0f, target - o, kInf});
  }
  const auto first = brute_force_answers(triangles_of(mesh), rays);
  std::vector<Ray> cut;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (!first[i].hit()) continue;
    Ray from = rays[i], to = rays[i];
    from.tmin = first[i].t;
    to.tmax = first[i].t;
    cut.push_back(from);
    cut.push_back(to);
  }
  return cut;
}

void expect_windows_kept(const Mesh& mesh, float distance, size_t count, uint32_t seed) {
  const auto rays = windows_at_hits(mesh, distance, count, seed);
  ASSERT_GT(rays.size(), count / 4);
  const auto ref = brute_force_answers(triangles_of(mesh), rays);
  size_t outside = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (!ref[i].hit()) continue;
    // The double t the window is tested on lies within rounding of the plane's t: the shear
    // of vertices 10^5 scene sizes away cancels all but 1e-9 of t's digits (measured).
    const long double t = plane_t(mesh, static_cast<uint32_t>(ref[i].prim), rays[i]);
    const long double slack = 1e-13L * distance * (t < 0 ? -t : t);
    outside += t < rays[i].tmin - slack || t > rays[i].tmax + slack;
  }
  EXPECT_EQ(outside, 0u) << "brute force answers outside [tmin, tmax] at " << distance << " scene sizes";
  expect_exact_backends(mesh, rays, ref, "windows at hits from " + std::to_string(distance) + " scene sizes");
}

TEST(PropertyContract, WindowsCutAtAHitFromFarAway) {
  const Mesh blob = make_procedural_scene({20000, 5});
  for (float distance : {1e3f, 1e4f, 1e5f}) expect_windows_kept(blob, distance, 3000, 6);
}

TEST(PropertyContract, WindowsCutAtAHitOnTheBunny) {
  const std::string path = mesh_path("bun_zipper_le.ply");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is not here";
  const Mesh bunny = load_mesh(path);
  for (float distance : {1e4f, 1e5f}) expect_windows_kept(bunny, distance, 2000, 7);
}

/// Appends `more` to `mesh` (its triangles numbered after mesh's).
void append(Mesh& mesh, const Mesh& more) {
  const auto base = static_cast<uint32_t>(mesh.vertex_count());
  mesh.positions.insert(mesh.positions.end(), more.positions.begin(), more.positions.end());
  for (uint32_t i : more.indices) mesh.indices.push_back(base + i);
}

/// A square of side `side` in the plane z = `z`, centered on (x, y): two triangles.
Mesh ground(float x, float y, float z, float side) {
  Mesh m;
  const float h = side / 2;
  m.positions = {x - h, y - h, z, x + h, y - h, z, x + h, y + h, z, x - h, y + h, z};
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

TEST(PropertyContract, TiesInFloatGoToTheNearerDoubleT) {
  // A blob cut by a ground quad 10^4 times its size through its middle, seen from 10^4 blob
  // sizes, rays aimed where its triangles cross the ground: the ground's t and the blob's
  // round to one float there (half a float step is 3e-4 blob sizes), and the truly nearer one
  // must win in every backend; the brute force had taken the smaller index.
  Mesh scene = make_procedural_scene({10000, 8});
  Vec3 lo, hi;
  scene.bounds(lo, hi);
  const Vec3 c = (lo + hi) * 0.5f, ext = hi - lo;
  const auto blob_triangles = static_cast<uint32_t>(scene.triangle_count());
  append(scene, ground(c.x, c.y, c.z, 1e4f * ext.x));
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<Ray> rays;
  while (rays.size() < 3000) {
    const Triangle t = scene.triangle(static_cast<uint32_t>(rng() % blob_triangles));
    // Where edge v0 -> v1 crosses z = c.z, if it does.
    if ((t.v0.z - c.z) * (t.v1.z - c.z) >= 0.0f) continue;
    const float s = (c.z - t.v0.z) / (t.v1.z - t.v0.z);
    const Vec3 target = t.v0 + (t.v1 - t.v0) * s;
    const float a = 6.2831853f * unit(rng);
    const Vec3 o = target + Vec3{std::cos(a), std::sin(a), 0.05f + 0.5f * unit(rng)} * (1e4f * ext.x);
    rays.push_back({o, 0.0f, target - o, kInf});
  }
  const auto tris = triangles_of(scene);
  const auto ref = brute_force_answers(tris, rays);
  const std::vector<Triangle> quad(tris.end() - 2, tris.end());
  const auto ground_hits = brute_force_answers(quad, rays);
  // Where the ground's float t ties with the answer's, the answer is the one whose plane the
  // ray crosses first (long double).
  size_t ties = 0, farther = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const Hit &h = ref[i], &g = ground_hits[i];
    if (!h.hit() || !g.hit() || g.t != h.t || g.prim == h.prim) continue;
    ++ties;
    const long double mine = plane_t(scene, static_cast<uint32_t>(h.prim), rays[i]), other = plane_t(scene, static_cast<uint32_t>(g.prim), rays[i]);
    farther += mine > other * (1.0L + 1e-9L);
  }
  EXPECT_GT(ties, 100u);
  EXPECT_EQ(farther, 0u) << "of " << ties << " float ties, the farther triangle won";
  expect_exact_backends(scene, rays, ref, "ties at 10^4 sizes");
}

TEST(PropertyContract, DirectionsBeyondTheFloatRange) {
  // |d| / scene size far past what a float holds: t is tiny (down to subnormal) or huge; the hit
  // is a hit when its t is a finite float, and every backend agrees.
  for (auto [scale, length] : {std::pair{1.0f, 3e38f}, std::pair{1e-20f, 1e20f}, std::pair{1.0f, 1e-40f}, std::pair{1e30f, 1e-10f}}) {
    Mesh mesh = make_procedural_scene({10000, 10});
    for (float& x : mesh.positions) x *= scale;
    auto rays = random_rays(mesh, 3000, 11);
    for (Ray& r : rays) {
      const float n = std::sqrt(dot(r.dir, r.dir));
      r.dir = r.dir * (1.0f / n);
      r.dir = r.dir * length;
      r.tmin = 0.0f;
      r.tmax = kInf;
    }
    const auto ref = brute_force_answers(triangles_of(mesh), rays);
    size_t hits = 0, inconsistent = 0;
    for (const Hit& h : ref) hits += h.hit(), inconsistent += h.hit() != std::isfinite(h.t);
    EXPECT_EQ(inconsistent, 0u) << "a hit must have a finite t (scale " << scale << ", |d| " << length << ")";
    // Where t passes 3.4e38 (scene size over |d| near 1e40) most rays miss: only those that
    // start within 1e-2 of a triangle still have a float t.
    const bool t_fits = scale / length < 1e37f;
    if (t_fits) EXPECT_GT(hits, rays.size() / 4) << "scale " << scale << ", |d| " << length;
    else EXPECT_LT(hits, rays.size() / 20) << "t beyond the float range is a miss (scale " << scale << ", |d| " << length << ")";
    expect_exact_backends(mesh, rays, ref, "scale " + std::to_string(scale) + ", |d| " + std::to_string(length));
  }
}

TEST(PropertyContract, NegativeWindows) {
  // Windows behind the origin, [-b, -a], and windows around it, [-b, b], on a blob and the
  // axis-aligned squares of a CAD-like part (flat boxes: the BVH's slab test, scaled by Ize's
  // factor, refused every flat box behind the origin).
  Mesh blob = make_procedural_scene({20000, 12});
  Vec3 lo, hi;
  blob.bounds(lo, hi);
  const Vec3 c = (lo + hi) * 0.5f;
  for (int k = 0; k < 5; ++k) append(blob, ground(c.x, c.y, lo.z + (hi.z - lo.z) * 0.2f * k, (hi.x - lo.x) * 0.3f));
  auto rays = random_rays(blob, 6000, 13);
  std::mt19937 rng(14);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (size_t i = 0; i < rays.size(); ++i) {
    const float b = 0.5f + 3.0f * unit(rng);
    rays[i].tmin = -b;
    rays[i].tmax = i % 2 ? -b * unit(rng) : b;
  }
  const auto ref = brute_force_answers(triangles_of(blob), rays);
  size_t hits = 0;
  for (const Hit& h : ref) hits += h.hit();
  EXPECT_GT(hits, rays.size() / 4);
  expect_exact_backends(blob, rays, ref, "negative windows");
}

TEST(PropertyContract, GridAlignedMeshAlongItsEdges) {
  // Unit squares of the plane z = 0 and of x = 0, vertices on integers, rays along the grid's
  // lines and inside its planes: edge-touching hits, every backend the brute force's.
  Mesh mesh = flat_grid(8, 15);
  for (size_t i = 0; i < mesh.positions.size(); i += 3) {
    mesh.positions[i] = std::round(mesh.positions[i]);
    mesh.positions[i + 1] = std::round(mesh.positions[i + 1]);
  }
  const auto n = static_cast<uint32_t>(mesh.vertex_count());
  for (uint32_t i = 0; i < n; ++i) mesh.positions.insert(mesh.positions.end(), {0.0f, mesh.positions[3 * i], mesh.positions[3 * i + 1]});
  const auto t = static_cast<uint32_t>(mesh.triangle_count());
  for (uint32_t i = 0; i < 3 * t; ++i) mesh.indices.push_back(mesh.indices[i] + n);
  std::mt19937 rng(16);
  std::vector<Ray> rays;
  for (int i = 0; i < 6000; ++i) {
    const float a = static_cast<float>(rng() % 9), b = static_cast<float>(rng() % 9), h = static_cast<float>(rng() % 3) * 0.5f;
    const float s = rng() % 2 ? 1.0f : -1.0f, tmin = rng() % 3 == 0 ? -20.0f : 0.0f;
    switch (i % 4) {
      case 0: rays.push_back({{a, b, 5.0f * s}, tmin, {0, 0, -s}, kInf}); break;      // onto grid vertices
      case 1: rays.push_back({{-2.0f * s + 4, b, h}, tmin, {s, 0, 0}, kInf}); break;  // along y = b, across x = 0
      case 2: rays.push_back({{a, -1.0f, 0.0f}, tmin, {0, 1, 0}, kInf}); break;       // inside both planes' lines
      default: rays.push_back({{0.0f, a, b + 3.0f}, tmin, {0, s * 0.5f, -1.0f}, kInf});  // inside the plane x = 0
    }
  }
  const auto ref = brute_force_answers(triangles_of(mesh), rays);
  expect_exact_backends(mesh, rays, ref, "grid-aligned mesh");
}

TEST(PropertyContract, EmbreeTakesEveryRay) {
  // Embree refuses negative tnear and directions it cannot invert (its assertions abort the
  // process); the backend answers such rays by the contract, within Embree's float rounding.
  if (!backend_available(Backend::Embree)) GTEST_SKIP() << "built without Embree";
  const Mesh blob = make_procedural_scene({10000, 17});
  auto rays = random_rays(blob, 4000, 18);
  for (size_t i = 0; i < rays.size(); ++i) {
    if (i % 3 == 0) rays[i].tmin = -2.0f;
    if (i % 3 == 1) rays[i].dir = rays[i].dir * 1e25f, rays[i].tmax = kInf;
    if (i % 3 == 2) rays[i].dir = rays[i].dir * 1e-25f, rays[i].tmax = kInf;
  }
  rays[7].dir = {0.0f, 0.0f, 0.0f};  // answered as misses: Embree gets them as inactive rays
  rays[8].org.x = std::nanf("");
  const auto ref = brute_force_answers(triangles_of(blob), rays);
  for (const auto& accel : make_embree_accelerators(blob, all_embree_configs())) {  // every call: rays, packets, streams
    std::vector<Hit> hits(rays.size());
    accel->trace(rays.data(), hits.data(), rays.size(), {});
    size_t differ = 0;
    for (size_t i = 0; i < rays.size(); ++i)
      differ += hits[i].prim != ref[i].prim && !(hits[i].hit() && std::fabs(hits[i].t - ref[i].t) <= 1e-5f * std::fabs(ref[i].t));
    EXPECT_LE(differ, rays.size() / 500) << accel->name();
    EXPECT_FALSE(hits[7].hit() || hits[8].hit()) << accel->name();
  }
}

}  // namespace
}  // namespace octrace::test
