// The tile descent (src/cpu/tile_descent), in every set of kernels this CPU runs that has it,
// against the same set's one-ray walk: for every ray the same nearest hit, bit for bit, and for
// any-hit a hit on the same rays, inside the window, on a triangle the ray really hits. The rays
// are a camera's (tiles and rows, from outside and from inside the scene, straddling the axes'
// octants), the awkward rays of the lane walk's tests (degenerate triangles, axis-parallel,
// from far away, extreme scales, invalid), all of them skipping a triangle too, in registers
// cut short. The derived hierarchy it descends is checked against the leaves it is made of.
#include <filesystem>
#include <random>

#include "cpu/coherence.h"
#include "cpu/kernels.h"
#include "cpu/trace.h"
#include "hard_rays.h"
#include "helpers.h"
#include "octrace/device/brute_force.h"
#include "octrace/device/traverse_octree.h"
#include "render/camera.h"
#include "render/ray_order.h"

namespace octrace::test {
namespace {

/// Every fifth ray replaced by one that misses the root or is invalid; every third along an
/// axis or a plane; some with tmin past the scene; some from far away or with extreme scales.
std::vector<Ray> awkward(std::vector<Ray> rays) {
  const float nan = std::nanf("");
  for (size_t i = 0; i < rays.size(); ++i) {
    Ray& r = rays[i];
    if (i % 3 == 1) r.dir[static_cast<int>(i % 3)] = 0.0f;
    if (i % 6 == 1) r.dir[static_cast<int>((i + 1) % 3)] = -0.0f;
    if (i % 11 == 2) r.tmin = 1e6f;
    if (i % 13 == 3) {  // from 50 or 5000 root sizes back (kFarOrigin), some brought back by tmin
      const float back = (i % 26 == 3 ? 50.0f : 5000.0f) / std::sqrt(dot(r.dir, r.dir));
      r.org = r.org - r.dir * back;
      if (i % 39 == 3) r.tmin += back, r.tmax += back;
    }
    if (i % 17 == 4) r.dir = r.dir * (i % 34 == 4 ? 1e34f : 1e-36f), r.tmax = kInf;
    if (i % 19 == 5) r.dir = r.dir * (i % 38 == 5 ? 3e5f : 3e-6f);  // near kSmallest and kLargest
    if (i % 5 == 0) {
      switch (i / 5 % 4) {
        case 0: r.org = {100.0f, 100.0f, 100.0f}, r.dir = {1.0f, 0.0f, 0.0f}; break;
        case 1: r.dir = {0.0f, 0.0f, 0.0f}; break;
        case 2: r.dir.y = nan; break;
        default: r.tmin = r.tmax + 1.0f;
      }
    }
  }
  return rays;
}

/// The camera's rays in Morton order of their pixels: any 8 or 16 consecutive rays a tile.
std::vector<Ray> in_tiles(const Camera& camera) {
  const std::vector<Ray> rows = primary_rays(camera);
  std::vector<uint32_t> pixel(rows.size());
  for (size_t i = 0; i < pixel.size(); ++i) pixel[i] = static_cast<uint32_t>(i);
  return permuted(rows, morton_order(pixel, camera.width));
}

/// The rays on which `other` differs from the walk's answers `walked`, each reported (the first
/// five): for the nearest hit, any bit; for any hit, a hit where the walk has none or the
/// reverse, or a hit on a triangle the ray does not meet in its window. `hits` counts the walk's.
size_t differences(const std::vector<Ray>& rays, const std::vector<Triangle>& triangles, Query q, const int32_t* skip,
                   const std::vector<Hit>& walked, const std::vector<Hit>& other, const std::string& what, size_t& hits) {
  size_t wrong = 0;
  hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const Hit& w = walked[i];
    const Hit& d = other[i];
    hits += w.hit();
    bool same = std::memcmp(&w, &d, sizeof(Hit)) == 0;
    if (q == Query::Any && !same && w.hit() == d.hit()) {
      // Another triangle may answer first: it must be one the ray hits in its window.
      const Ray& r = rays[i];
      Nearest n;
      n.skip = skip_of(skip, i);
      same = d.prim >= 0 && static_cast<size_t>(d.prim) < triangles.size() &&
             intersect(make_shear(r), triangles[static_cast<size_t>(d.prim)], r.tmin, r.tmax, n) && n.hit.t == d.t;
    }
    if (!same && ++wrong <= 5)
      ADD_FAILURE() << what << ", ray " << i << ": walk prim " << w.prim << " t " << w.t << ", other prim " << d.prim << " t " << d.t;
  }
  return wrong;
}

/// The walk's answers for `rays`, and the walk's own first hits, for skipping.
std::vector<Hit> walk(const Kernels& k, const OctreeView& v, Query q, const std::vector<Ray>& rays, const int32_t* skip) {
  std::vector<Hit> walked(rays.size());
  k.octree(v, q, false, rays.data(), skip, walked.data(), nullptr, 0, rays.size());
  return walked;
}
std::vector<int32_t> first_hits(const std::vector<Hit>& hits) {
  std::vector<int32_t> own(hits.size());
  for (size_t i = 0; i < hits.size(); ++i) own[i] = hits[i].prim;
  return own;
}

/// trace()'s answers (and counts, where `counts` is not null) for `rays`, as a caller gets them.
std::vector<Hit> traced(const Octree& octree, const std::vector<Ray>& rays, Query q, const int32_t* skip, RayStats* counts = nullptr) {
  TraceOptions options;
  options.query = q;
  options.skip_prims = skip;
  std::vector<Hit> hits(rays.size());
  trace(octree, rays.data(), hits.data(), rays.size(), options, counts);
  return hits;
}

/// The one-ray walk's answers and the descent's, in chunks that leave registers short.
void expect_descent_is_the_walk(const Mesh& mesh, const Octree& octree, const std::vector<Ray>& rays, const std::string& label) {
  const OctreeView v = octree.view();
  const std::vector<Triangle> triangles = mesh.triangles();
  int sets = 0;
  for (const Kernels* k : runnable_kernels()) {
    if (!k->octree_tiles) continue;
    ++sets;
    for (Query q : {Query::Closest, Query::Any}) {
      std::vector<Hit> descended(rays.size());
      std::vector<RayStats> counts(rays.size());
      const std::vector<int32_t> own = first_hits(walk(*k, v, q, rays, nullptr));
      for (const int32_t* skip : {static_cast<const int32_t*>(nullptr), static_cast<const int32_t*>(own.data())}) {
        const std::vector<Hit> walked = walk(*k, v, q, rays, skip);
        // Chunks of 1 to 37 rays, so that registers start anywhere and end short.
        for (size_t begin = 0, step = 1; begin < rays.size(); begin += step, step = step % 37 + 5) {
          const size_t end = std::min(rays.size(), begin + step);
          k->octree_tiles(v, q, rays.data(), skip, descended.data(), begin % 2 ? counts.data() : nullptr, begin, end);
        }
        const std::string what = label + ", " + k->name + (q == Query::Any ? " any" : " closest") + (skip ? ", skipping" : "");
        size_t hits = 0;
        EXPECT_EQ(differences(rays, triangles, q, skip, walked, descended, what, hits), 0u) << what;
        if (!skip && rays.size() >= 100) {  // (skipping its first hit, a ray from inside a closed shell leaves through the hole)
          EXPECT_GT(hits, rays.size() / 20) << what << ": too few hits to exercise the descent";
        }
      }
    }
  }
  if (sets == 0) GTEST_SKIP() << "this CPU runs no kernels with lanes (no AVX2)";
}

Camera camera_of(const Mesh& mesh, uint32_t width, uint32_t height) {
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  return frame_box(lo, hi, 40.0f, width, height);
}

TEST(PropertyTileDescent, HierarchyHoldsEveryLeafWithTrianglesOnceInItsCube) {
  for (const Mesh& mesh : {random_soup(3000, 61), make_procedural_scene({20000, 62})}) {
    const Octree octree = build_octree(mesh);
    const OctreeView v = octree.view();
    std::vector<int> seen(octree.leaf_count(), 0);
    struct Cube {
      uint32_t ref;
      float lo[3], size;
    };
    std::vector<Cube> todo{{v.root_ref, {0, 0, 0}, 1.0f}};
    size_t nodes = 0;
    while (!todo.empty()) {
      const Cube c = todo.back();
      todo.pop_back();
      ASSERT_NE(c.ref, kNoCell);
      if (c.ref & kLeafRef) {
        const uint32_t address = c.ref & ~kLeafRef;
        const uint32_t leaf = octree.cells()[address + cell::kLeafIndex];
        ASSERT_LT(leaf, octree.leaf_count());
        const LeafBox b = octree.leaf_box(leaf);
        EXPECT_EQ(octree.leaf_cells()[leaf], address);
        EXPECT_GT(octree.cells()[address + cell::kTriCount], 0u);
        for (int a = 0; a < 3; ++a) EXPECT_EQ(b.lo[a], c.lo[a]);
        EXPECT_EQ(b.size, c.size);
        ++seen[leaf];
        continue;
      }
      ++nodes;
      ASSERT_LT(c.ref, octree.hierarchy().size());
      bool any = false;
      for (uint32_t k = 0; k < 8; ++k) {
        const uint32_t child = octree.hierarchy()[c.ref].child[k];
        if (child == kNoCell) continue;
        any = true;
        const float half = 0.5f * c.size;
        todo.push_back({child, {c.lo[0] + (k & 1 ? half : 0), c.lo[1] + (k & 2 ? half : 0), c.lo[2] + (k & 4 ? half : 0)}, half});
      }
      EXPECT_TRUE(any) << "an inner cube with nothing below";
    }
    EXPECT_EQ(nodes, octree.hierarchy().size()) << "every inner cube reached once";
    for (uint32_t leaf = 0; leaf < octree.leaf_count(); ++leaf) {
      const bool full = octree.cells()[octree.leaf_cells()[leaf] + cell::kTriCount] > 0;
      EXPECT_EQ(seen[leaf], full ? 1 : 0) << "leaf " << leaf;
    }
  }
  EXPECT_EQ(build_octree(Mesh{}).view().root_ref, kNoCell);
}

TEST(PropertyTileDescent, SoupWithDegeneratesAndAwkwardRays) {
  Mesh mesh = random_soup(3000, 63);
  add_degenerates(mesh, 300, 64);
  const Octree octree = build_octree(mesh);
  expect_descent_is_the_walk(mesh, octree, awkward(random_rays(mesh, 8000, 65)), "soup");  // (random rays descend slowly)
}

TEST(PropertyTileDescent, CameraTilesRowsAndFromInside) {
  const Mesh mesh = make_procedural_scene({60000, 66});
  const Octree octree = build_octree(mesh);
  const Camera outside = camera_of(mesh, 160, 120);
  expect_descent_is_the_walk(mesh, octree, in_tiles(outside), "built-in tiles");
  expect_descent_is_the_walk(mesh, octree, primary_rays(outside), "built-in rows");
  Camera inside = outside;  // the eye at the scene's center, looking along the octants' borders
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  inside.eye = (lo + hi) * 0.5f;
  inside.target = inside.eye + Vec3{1.0f, 0.0f, 0.0f};
  inside.fov_degrees = 120.0f;
  expect_descent_is_the_walk(mesh, octree, in_tiles(inside), "built-in from inside");
  Camera axis = outside;  // straight down an axis: tiles straddle the octants
  axis.eye = outside.target + Vec3{0.0f, 0.0f, 3.0f * (hi.z - lo.z)};
  expect_descent_is_the_walk(mesh, octree, in_tiles(axis), "built-in along z");
}

TEST(PropertyTileDescent, Bunny) {
  const std::string file = mesh_path("bun_zipper_le.ply");
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not present";
  const Mesh mesh = load_mesh(file);
  const Octree octree = build_octree(mesh);
  expect_descent_is_the_walk(mesh, octree, in_tiles(camera_of(mesh, 256, 256)), "bunny tiles");
  expect_descent_is_the_walk(mesh, octree, random_rays(mesh, 3000, 67), "bunny random");
}

// trace() given a camera's rays row by row traces them in 8x8 tiles (ray_grid.h): each ray's
// answer, and its counts, where it belongs, the answers the walk's; an image whose width is no
// multiple of 8 and rays after it.
TEST(PropertyTileDescent, TraceTilesACamerasRows) {
  const Mesh mesh = make_procedural_scene({60000, 71});
  const Octree octree = build_octree(mesh);
  const OctreeView v = octree.view();
  const Kernels& k = kernels();
  if (!k.octree_tiles) GTEST_SKIP() << "this CPU runs no kernels with lanes (no AVX2)";
  Camera camera = camera_of(mesh, 517, 120);
  camera.fov_degrees = 4.8f;  // pixels as narrow as 1024^2 at 24 degrees: its tiles descend
  std::vector<Ray> rays = primary_rays(camera);
  const std::vector<Ray> more = random_rays(mesh, 7, 72);
  rays.insert(rays.end(), more.begin(), more.end());
  ASSERT_EQ(grid_worth_tiling(rays.data(), rays.size(), octree.root_size()).width, 517u);
  const std::vector<Triangle> triangles = mesh.triangles();
  for (Query q : {Query::Closest, Query::Any}) {
    const std::vector<int32_t> own = first_hits(walk(k, v, q, rays, nullptr));
    for (const int32_t* skip : {static_cast<const int32_t*>(nullptr), static_cast<const int32_t*>(own.data())}) {
      std::vector<RayStats> counts(rays.size());
      const std::vector<Hit> found = traced(octree, rays, q, skip, counts.data());
      const std::string what = std::string("camera rows") + (q == Query::Any ? ", any" : ", closest") + (skip ? ", skipping" : "");
      size_t hits = 0;
      EXPECT_EQ(differences(rays, triangles, q, skip, walk(k, v, q, rays, skip), found, what, hits), 0u) << what;
      if (!skip) {
        EXPECT_GT(hits, rays.size() / 5) << what;
      }
      size_t misplaced = 0;  // a ray that hit was counted visiting a leaf and testing a triangle
      for (size_t i = 0; i < rays.size(); ++i) misplaced += found[i].hit() && (counts[i].cells == 0 || counts[i].tris == 0);
      EXPECT_EQ(misplaced, 0u) << what;
    }
  }
}

// trace() given shadow rays toward a light from points of a surface in rows, some points
// missing (as the pixels that hit are: no grid), sorts them by origin (worth_sorting) and traces
// them sorted: every ray's answer where it belongs, the walk's, nearest and any.
TEST(PropertyTileDescent, TraceSortsShadowRaysInRows) {
  const Mesh mesh = make_procedural_scene({60000, 73});
  const Octree octree = build_octree(mesh);
  const OctreeView v = octree.view();
  const Kernels& k = kernels();
  if (!k.octree_tiles) GTEST_SKIP() << "this CPU runs no kernels with lanes (no AVX2)";
  const Vec3 light = to_world(octree, 0.6f, 10.0f, 0.4f);
  std::mt19937 rng(75);
  std::vector<Ray> rays;
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 200; ++x) {
      if (rng() % 10 < 3) continue;  // three in ten points missing
      const Vec3 p = to_world(octree, 0.2f + 0.002f * x, 0.3f, 0.2f + 0.002f * y);
      rays.push_back({p, 1e-4f, light - p, 1.0f});
    }
  ASSERT_TRUE(worth_sorting(rays.data(), rays.size(), octree.root_size()));
  const std::vector<Triangle> triangles = mesh.triangles();
  for (Query q : {Query::Any, Query::Closest}) {
    const std::string what = std::string("shadow rows") + (q == Query::Any ? ", any" : ", closest");
    size_t hits = 0;
    EXPECT_EQ(differences(rays, triangles, q, nullptr, walk(k, v, q, rays, nullptr), traced(octree, rays, q, nullptr), what, hits), 0u) << what;
    EXPECT_GT(hits, rays.size() / 20) << what;
  }
}

// trace() hands a camera's rays, and narrow tiles of rays toward one point, to the descent, and
// other rays to the walk; either way the answers are the walk's (above), so this checks only
// the choice.
TEST(TileDescent, WhoDescends) {
  const Mesh mesh = make_procedural_scene({10000, 68});
  const Octree octree = build_octree(mesh);
  const float size = octree.root_size();
  Camera camera = camera_of(mesh, 512, 512);
  camera.fov_degrees = 20.0f;  // pixels as wide as 1024^2 at 40 degrees
  const auto rows = primary_rays(camera), tiles = in_tiles(camera);
  EXPECT_FALSE(worth_descending(rows.data(), rows.size(), size));  // 2.5 degrees long: faster walked
  EXPECT_TRUE(worth_descending(tiles.data(), tiles.size(), size));
  const Camera small = camera_of(mesh, 128, 128);  // tiles 2.5 degrees wide: faster walked
  const auto small_tiles = in_tiles(small);
  EXPECT_FALSE(worth_descending(small_tiles.data(), small_tiles.size(), size));
  const auto random = random_rays(mesh, 1000, 69);
  EXPECT_FALSE(worth_descending(random.data(), random.size(), size));
  // A hemisphere of rays around one point shares the origin but not the direction.
  std::vector<Ray> hemisphere(random.begin(), random.end());
  for (Ray& r : hemisphere) r.org = rows[0].org;
  EXPECT_FALSE(worth_descending(hemisphere.data(), hemisphere.size(), size));
  // Rays toward one point from a tile of nearby points descend; from points spread along a
  // row across the scene they do not.
  auto toward = [&](float spread) {
    std::vector<Ray> rays(640);
    const Vec3 light = to_world(octree, 0.5f, 3.0f, 0.5f);
    for (size_t i = 0; i < rays.size(); ++i) {
      const float u = static_cast<float>(i % kTileRays) / kTileRays;
      const Vec3 p = to_world(octree, 0.4f + spread * u, 0.5f, 0.5f + spread * u * 0.5f);
      rays[i] = {p, 1e-4f, light - p, 1.0f};
    }
    return rays;
  };
  EXPECT_TRUE(worth_descending(toward(0.01f).data(), 640, size));
  EXPECT_FALSE(worth_descending(toward(0.2f).data(), 640, size));
  std::vector<Ray> nan = rows;
  for (Ray& r : nan) r.dir.x = std::nanf("");
  EXPECT_FALSE(worth_descending(nan.data(), nan.size(), size));
  EXPECT_FALSE(worth_descending(rows.data(), 0, size));
  // Sorting by origin makes no narrow tiles of a camera's rays (one origin), of random rays or
  // of a hemisphere, and is not asked of rays already in tiles.
  EXPECT_FALSE(worth_sorting(rows.data(), rows.size(), size));
  EXPECT_FALSE(worth_sorting(tiles.data(), tiles.size(), size));
  const auto many = random_rays(mesh, 20000, 74);
  EXPECT_FALSE(worth_sorting(many.data(), many.size(), size));
  std::vector<Ray> hemispheres(many.begin(), many.end());
  for (size_t i = 0; i < hemispheres.size(); ++i) hemispheres[i].org = many[i / 64 * 64].org;
  EXPECT_FALSE(worth_sorting(hemispheres.data(), hemispheres.size(), size));
}

}  // namespace
}  // namespace octrace::test
