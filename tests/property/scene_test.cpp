// Scene (scene.h), the library's Open3D-shaped entry point: geometries and faces named right,
// every hit of a ray found once (against brute force), bad arguments refused by name, and the
// .oct bytes a scene travels as.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "hard_rays.h"
#include "helpers.h"
#include "octrace/scene.h"
#include "render/camera.h"

namespace octrace::test {
namespace {

/// Every triangle each ray meets in its window, by the double test, nearest first.
std::vector<std::vector<Hit>> all_hits_brute_force(const Mesh& m, const std::vector<Ray>& rays) {
  const std::vector<Triangle> tris = m.triangles();
  std::vector<std::vector<Hit>> out(rays.size());
  for (size_t r = 0; r < rays.size(); ++r) {
    if (!is_valid(rays[r])) continue;
    const RayShear s = make_shear(rays[r]);
    std::vector<std::pair<double, Hit>> found;
    for (const Triangle& t : tris) {
      Nearest one;
      if (intersect(s, t, rays[r].tmin, rays[r].tmax, one)) found.push_back({one.t, one.hit});
    }
    std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) {
      return a.first < b.first || (a.first == b.first && a.second.prim < b.second.prim);
    });
    for (const auto& f : found) out[r].push_back(f.second);
  }
  return out;
}

void expect_all_hits(const Octree& octree, const Mesh& mesh, const std::vector<Ray>& rays) {
  const AllHits all = trace_all_hits(octree, rays.data(), rays.size());
  const auto ref = all_hits_brute_force(mesh, rays);
  size_t wrong = 0, total = 0;
  for (size_t r = 0; r < rays.size(); ++r) {
    const size_t n = all.first[r + 1] - all.first[r];
    total += ref[r].size();
    bool same = n == ref[r].size();
    for (size_t k = 0; same && k < n; ++k) {
      const Hit& a = all.hits[all.first[r] + k];
      same = a.prim == ref[r][k].prim && a.t == ref[r][k].t && a.u == ref[r][k].u && a.v == ref[r][k].v;
    }
    if (!same && ++wrong <= 5) ADD_FAILURE() << "ray " << r << ": " << n << " hits, brute force " << ref[r].size();
  }
  EXPECT_EQ(wrong, 0u);
  EXPECT_GT(total, rays.size() / 4) << "the rays should cross the scene";
}

TEST(SceneProperty, AllHitsEqualBruteForce) {
  Mesh m = random_soup(3000, 21);
  add_degenerates(m, 200, 22);
  const Octree o = build_octree(m);
  std::vector<Ray> rays = random_rays(m, 3000, 23);
  for (const Ray& r : hard_rays(m, o, 2000, 24)) rays.push_back(r);
  expect_all_hits(o, m, rays);
}

TEST(SceneProperty, AllHitsOnARealMesh) {
  const std::string path = mesh_path("bun_zipper_le.ply");
  if (path.empty()) GTEST_SKIP() << "Stanford Bunny not found";
  const Mesh m = load_mesh(path);
  expect_all_hits(build_octree(m), m, random_rays(m, 2000, 25));
}

Mesh hexagon_at(float z) {
  Mesh h;
  h.name = "hexagon";
  for (int k = 0; k < 6; ++k) h.positions.insert(h.positions.end(), {std::cos(k * 1.0471976f), std::sin(k * 1.0471976f), z});
  return h;
}

TEST(Scene, NamesGeometriesAndFaces) {
  // An OBJ whose face 1 is a hexagon (four triangles): hits on it say face 1, not triangle 4.
  const std::string obj = ::testing::TempDir() + "hexagon.obj";
  std::ofstream(obj) << "v 5 5 0\nv 6 5 0\nv 5 6 0\n"
                        "v 1 0 0\nv 0.5 0.866 0\nv -0.5 0.866 0\nv -1 0 0\nv -0.5 -0.866 0\nv 0.5 -0.866 0\n"
                        "f 1 2 3\nf 4 5 6 7 8 9\n";
  Scene scene = Scene::load(obj);
  const Mesh second = hexagon_at(-2.0f);
  std::vector<float> v = second.positions;
  const std::vector<uint32_t> tris = {0, 1, 2, 2, 3, 4, 4, 5, 0, 0, 2, 4};
  EXPECT_EQ(scene.add_triangles(v.data(), 6, tris.data(), 4), 1u);
  EXPECT_EQ(scene.geometry_count(), 2u);
  // Rays down the z axis through x = -0.6 (the hexagon's last triangles), into both.
  const std::vector<Ray> rays = {{{-0.6f, 0.1f, 1.0f}, 0.0f, {0, 0, -1}, kInf}, {{-0.6f, 0.1f, -1.0f}, 0.0f, {0, 0, -1}, kInf},
                                 {{9, 9, 1}, 0.0f, {0, 0, -1}, kInf}, {{5.2f, 5.2f, 1}, 0.0f, {0, 0, -1}, kInf}};
  float t[4], uv[8], normal[12];
  uint32_t geometry[4], primitive[4];
  scene.cast_rays({rays.data(), rays.size()}, CastResult{t, geometry, primitive, uv, normal});
  EXPECT_EQ(t[0], 1.0f);
  EXPECT_EQ(geometry[0], 0u);
  EXPECT_EQ(primitive[0], 1u);
  EXPECT_EQ(geometry[1], 1u);
  EXPECT_EQ(primitive[1], 1u);  // the triangle (2, 3, 4) of the second geometry
  EXPECT_EQ(t[1], 1.0f);
  EXPECT_EQ(geometry[2], kInvalidId);
  EXPECT_EQ(primitive[2], kInvalidId);
  EXPECT_TRUE(std::isinf(t[2]));
  EXPECT_EQ(primitive[3], 0u);
  EXPECT_NEAR(std::fabs(normal[2]), 1.0f, 1e-6f);
  int32_t counts[4];
  scene.count_intersections({rays.data(), rays.size()}, counts);
  EXPECT_EQ(counts[0], 2);
  EXPECT_EQ(counts[1], 1);
  EXPECT_EQ(counts[2], 0);
  const IntersectionList list = scene.list_intersections({rays.data(), rays.size()});
  ASSERT_EQ(list.ray_splits, (std::vector<uint64_t>{0, 2, 3, 3, 4}));
  EXPECT_EQ(list.geometry_ids, (std::vector<uint32_t>{0, 1, 1, 0}));
  EXPECT_EQ(list.t_hit[0], 1.0f);
  EXPECT_EQ(list.t_hit[1], 3.0f);
  bool occluded[4];
  scene.test_occlusions({rays.data(), rays.size()}, occluded);
  EXPECT_TRUE(occluded[0] && occluded[1] && !occluded[2] && occluded[3]);

  // The .oct bytes keep both geometries and the hexagon's face.
  Scene back = Scene::from_octree_bytes("scene bytes", scene.octree_bytes());
  uint32_t geometry2[4], primitive2[4];
  back.cast_rays({rays.data(), rays.size()}, CastResult{nullptr, geometry2, primitive2});
  EXPECT_TRUE(std::equal(geometry, geometry + 4, geometry2));
  EXPECT_TRUE(std::equal(primitive, primitive + 4, primitive2));
  SceneOptions bvh;
  bvh.backend = "bvh";
  Scene other = Scene::from_octree_bytes("scene bytes", scene.octree_bytes(), bvh);
  other.cast_rays({rays.data(), rays.size()}, CastResult{nullptr, geometry2, primitive2});
  EXPECT_TRUE(std::equal(primitive, primitive + 4, primitive2));
}

/// The rays as (N, 6) rows: origin, direction.
std::vector<float> six_columns(const std::vector<Ray>& rays) {
  std::vector<float> six;
  for (const Ray& r : rays) six.insert(six.end(), {r.org.x, r.org.y, r.org.z, r.dir.x, r.dir.y, r.dir.z});
  return six;
}

/// The rows of `six` whose t or face from Scene::cast_rays differ from `want`'s.
size_t cast_differences(Scene& scene, const std::vector<float>& six, const std::vector<Hit>& want) {
  std::vector<float> t(want.size());
  std::vector<uint32_t> prim(want.size());
  scene.cast_rays(RayRows(six.data(), want.size(), 6), CastResult{t.data(), nullptr, prim.data()});
  size_t wrong = 0;
  for (size_t i = 0; i < want.size(); ++i)
    wrong += t[i] != want[i].t || prim[i] != (want[i].hit() ? static_cast<uint32_t>(want[i].prim) : kInvalidId);
  return wrong;
}

size_t hit_count(const std::vector<Hit>& hits) {
  return static_cast<size_t>(std::count_if(hits.begin(), hits.end(), [](const Hit& h) { return h.hit(); }));
}

// Rays read in place as six or eight columns, the window replaced or not, on more rays than
// one slice: the answers of the Ray array traced as it is.
TEST(Scene, ReadsRaysInPlace) {
  const Mesh m = random_soup(2000, 26);
  Scene scene;
  scene.add_mesh(m);
  std::vector<Ray> rays = random_rays(m, 20000, 27);
  for (Ray& r : rays) r.tmin = 0, r.tmax = kInf;
  const std::vector<float> six = six_columns(rays);
  std::vector<Hit> want(rays.size());
  scene.accelerator().trace(rays.data(), want.data(), rays.size(), {});
  EXPECT_EQ(cast_differences(scene, six, want), 0u);
  EXPECT_GT(hit_count(want), rays.size() / 4);
  // A window that ends before every hit sees nothing; the rows' own window sees the hits.
  RayRows early(six.data(), rays.size(), 6);
  early.tfar = 0.0f;
  early.tnear = 0.0f;
  std::vector<char> occluded(rays.size());
  scene.test_occlusions(early, reinterpret_cast<bool*>(occluded.data()));
  size_t at_zero = 0;
  for (size_t i = 0; i < rays.size(); ++i) at_zero += occluded[i] != 0;
  EXPECT_EQ(at_zero, 0u);
  scene.test_occlusions({rays.data(), rays.size()}, reinterpret_cast<bool*>(occluded.data()));
  size_t seen = 0;
  for (size_t i = 0; i < rays.size(); ++i) seen += (occluded[i] != 0) == want[i].hit();
  EXPECT_EQ(seen, rays.size());
}

// A camera's rays in rows (as create_rays_pinhole lays them out) are cast in slices of whole
// bands of rows, which the octree traces in tiles: every ray's answer still its own.
TEST(Scene, CastsACamerasRowsInBands) {
  const Mesh m = make_procedural_scene({30000, 28});
  Scene scene;
  scene.add_mesh(m);
  Vec3 lo, hi;
  m.bounds(lo, hi);
  const Camera camera = frame_box(lo, hi, 3.5f, 600, 120);  // narrow pixels (1024^2 at 31 degrees): the tiles descend
  const std::vector<Ray> rays = primary_rays(camera);
  TraceOptions whole;  // the batch in one piece, on one thread
  whole.threads = 1;
  std::vector<Hit> want(rays.size());
  scene.accelerator().trace(rays.data(), want.data(), rays.size(), whole);
  EXPECT_EQ(cast_differences(scene, six_columns(rays), want), 0u);
  EXPECT_GT(hit_count(want), rays.size() / 20);
}

TEST(Scene, RefusesBadArgumentsByName) {
  Scene scene;
  auto expect_refused = [](auto&& call, const std::string& fragment) {
    try {
      call();
      ADD_FAILURE() << "accepted; expected: " << fragment;
    } catch (const ArgumentError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const float nan_v[9] = {0, 0, 0, 1, NAN, 0, 0, 1, 0};
  const uint32_t t[3] = {0, 1, 2}, far[3] = {0, 1, 3};
  expect_refused([&] { scene.add_triangles(v, 0, t, 1); }, "vertices: an empty array");
  expect_refused([&] { scene.add_triangles(v, 3, t, 0); }, "triangles: an empty array");
  expect_refused([&] { scene.add_triangles(nan_v, 3, t, 1); }, "vertices: row 1 has a NaN");
  expect_refused([&] { scene.add_triangles(v, 3, far, 1); }, "triangles: row 0 names vertex 3 of 3");
  const Ray ray{{0.2f, 0.2f, 1}, 0, {0, 0, -1}, kInf};
  bool occluded = false;
  expect_refused([&] { scene.test_occlusions({&ray, 1}, &occluded); }, "no geometry");
  EXPECT_THROW(Scene(SceneOptions{"octopus", {}}), Error);
  scene.add_triangles(v, 3, t, 1);
  scene.test_occlusions({&ray, 1}, &occluded);
  EXPECT_TRUE(occluded);
}

}  // namespace
}  // namespace octrace::test
