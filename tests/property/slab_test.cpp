// The leaves' slabs (LeafSlab, octree_view.h) and the test that skips a leaf's triangles when
// the ray passes it on one side of them (leaf_misses_slab, traverse_octree.h): every slab holds
// its leaf's triangles with the pad, the test does skip leaves, and rays that graze the
// surface, where a wrong skip would show, still get exactly the brute force's answers.
#include <filesystem>

#include "../fuzz/oct_checksums.h"
#include "helpers.h"
#include "octrace/device/traverse_octree.h"
#include "octrace/file_io.h"

namespace octrace::test {
namespace {

constexpr double kSlabPad = 1.0 / (1 << 16);

void expect_slabs_hold_their_triangles(const Octree& o, const std::string& label) {
  size_t with_normal = 0;
  for (uint32_t k = 0; k < o.leaf_count(); ++k) {
    const LeafSlab slab = o.leaf_slab(k);
    const TriangleRun run = o.view().leaf_triangles(o.cells().data() + o.leaf_cells()[k]);
    const double length = std::sqrt(double(slab.n[0]) * slab.n[0] + double(slab.n[1]) * slab.n[1] + double(slab.n[2]) * slab.n[2]);
    if (length == 0.0) {
      EXPECT_TRUE(slab.lo == -kInf && slab.hi == kInf) << label << " leaf " << k << ": no normal but finite bounds";
      continue;
    }
    ++with_normal;
    EXPECT_NEAR(length, 1.0, 1e-6) << label << " leaf " << k;
    EXPECT_GT(run.n, 0u) << label << " leaf " << k << ": a slab without triangles";
    for (uint32_t i = 0; i < run.n; ++i)
      for (int vertex = 0; vertex < 3; ++vertex) {
        double d = 0;
        for (int a = 0; a < 3; ++a) d += slab.n[a] * ((double(run.coordinate(3 * vertex + a, i)) - o.root_lo()[a]) / o.root_size());
        ASSERT_LE(slab.lo, d - 0.999 * kSlabPad) << label << " leaf " << k << " reference " << i << " vertex " << vertex;
        ASSERT_GE(slab.hi, d + 0.999 * kSlabPad) << label << " leaf " << k << " reference " << i << " vertex " << vertex;
      }
  }
  EXPECT_GT(with_normal, 0u) << label;
}

TEST(PropertySlab, SlabsHoldEveryVertexOfTheirLeafWithThePad) {
  Mesh soup = random_soup(3000, 71);
  add_degenerates(soup, 200, 72);
  expect_slabs_hold_their_triangles(build_octree(soup), "soup");
  expect_slabs_hold_their_triangles(build_octree(make_procedural_scene({30000, 73})), "built-in");
}

TEST(PropertySlab, LoadedOctreesDeriveTheSameSlabs) {
  const Octree built = build_octree(make_procedural_scene({20000, 74}));
  const std::string file = testing::TempDir() + "slabs.oct";
  save_octree(built, file);
  // The file's slab words are replaced by the loader's own: spoiled here, they come back.
  std::string bytes = io::read_file_bytes(file);
  const uint32_t* rec = built.cells().data() + built.leaf_cells()[built.leaf_count() / 2];
  ASSERT_GT(rec[cell::kTriCount], 0u);
  const size_t slab_at = 184 + 4 * (static_cast<size_t>(rec - built.cells().data()) + cell::slab_offset(rec[cell::kNeighborCounts]));
  bytes[slab_at + 1] ^= 0x10;
  fuzz::fix_checksums(bytes);
  for (const Octree& loaded : {load_octree(file), parse_octree(file, bytes)}) {
    ASSERT_EQ(loaded.leaf_count(), built.leaf_count());
    EXPECT_TRUE(std::equal(loaded.cells().begin(), loaded.cells().end(), built.cells().begin()));
    for (uint32_t k = 0; k < built.leaf_count(); ++k) {
      const LeafSlab a = loaded.leaf_slab(k), b = built.leaf_slab(k);
      ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "leaf " << k;
    }
  }
}

/// A flat square at z = 0.3 (and a small triangle above it, so that the plane falls inside
/// leaves rather than on their faces): the leaves it crosses get the normal (0, 0, +-1).
TEST(PropertySlab, RaysBesideAFlatSurfaceSkipItsLeaves) {
  const std::vector<Triangle> tris = {{{0, 0, 0.3f}, {1, 0, 0.3f}, {1, 1, 0.3f}, 0},
                                      {{0, 0, 0.3f}, {1, 1, 0.3f}, {0, 1, 0.3f}, 1},
                                      {{0.9f, 0.9f, 1.0f}, {1.0f, 0.9f, 1.0f}, {1.0f, 1.0f, 1.0f}, 2}};
  const Octree o = build_octree(mesh_of(tris), {6, 1, 0, 0, false});
  // A leaf with triangles that the plane crosses well inside, near the square's center.
  const float plane = (0.3f - o.root_lo().z) / o.root_size();
  const float center[2] = {(0.5f - o.root_lo().x) / o.root_size(), (0.5f - o.root_lo().y) / o.root_size()};
  uint32_t leaf = kNoCell;
  for (uint32_t k = 0; k < o.leaf_count() && leaf == kNoCell; ++k) {
    const LeafBox b = o.leaf_box(k);
    const bool holds_center = center[0] >= b.lo[0] && center[0] <= b.lo[0] + b.size && center[1] >= b.lo[1] && center[1] <= b.lo[1] + b.size;
    if (holds_center && plane > b.lo[2] + 0.02f * b.size && plane < b.lo[2] + 0.98f * b.size) leaf = k;
  }
  ASSERT_NE(leaf, kNoCell) << "no leaf with the plane inside";
  ASSERT_GT(o.cells()[o.leaf_cells()[leaf] + cell::kTriCount], 0u);
  const LeafBox box = o.leaf_box(leaf);
  const LeafSlab slab = o.leaf_slab(leaf);
  ASSERT_NEAR(std::fabs(slab.n[2]), 1.0f, 1e-6f);
  const float top = box.lo[2] + box.size;
  // Rays across the leaf along x, from its low side, rising by `rise` over the leaf's width.
  auto misses = [&](float z, float rise) {
    const float org[3] = {box.lo[0], box.lo[1] + 0.5f * box.size, z};
    const float dir[3] = {1.0f, tilted(0.0f), tilted(rise / box.size)};
    const float inv[3] = {1.0f / dir[0], 1.0f / dir[1], 1.0f / dir[2]};
    return leaf_misses_slab(org, dir, inv, box, slab);
  };
  const float above = 0.5f * (plane + top), below = 0.5f * (box.lo[2] + plane);
  EXPECT_TRUE(misses(above, 0.0f)) << "level, above the plane";
  EXPECT_TRUE(misses(below, 0.0f)) << "level, below it";
  EXPECT_FALSE(misses(plane, 0.0f)) << "in the plane";
  EXPECT_FALSE(misses(plane + 1e-6f, 0.0f)) << "within the pad";
  EXPECT_FALSE(misses(above, -(above - below))) << "descending through the plane inside the leaf";
  EXPECT_FALSE(misses(below, above - below)) << "ascending through it";
  EXPECT_TRUE(misses(above, 0.1f * (top - above))) << "rising away from it";
}

/// Rays that skim a surface: from a point on a triangle, along a direction in its plane tilted
/// out of it by a little or nothing, started well before the point.
std::vector<Ray> grazing_rays(const Mesh& mesh, size_t count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> normal;
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  const float reach = std::sqrt(dot(hi - lo, hi - lo));
  const float tilts[] = {0.0f, 1e-7f, -1e-7f, 1e-5f, -1e-5f, 1e-3f, -1e-3f, 3e-2f};
  std::vector<Ray> rays;
  for (size_t i = 0; i < count; ++i) {
    const Triangle t = mesh.triangle(static_cast<uint32_t>(rng() % mesh.triangle_count()));
    const Vec3 n = cross(t.v1 - t.v0, t.v2 - t.v0);
    if (!(dot(n, n) > 0.0f)) continue;
    const Vec3 unit_n = n * (1.0f / std::sqrt(dot(n, n)));
    float a = unit(rng), b = unit(rng);
    if (a + b > 1.0f) a = 1.0f - a, b = 1.0f - b;
    const Vec3 p = t.v0 + (t.v1 - t.v0) * a + (t.v2 - t.v0) * b;
    Vec3 g{normal(rng), normal(rng), normal(rng)};
    Vec3 along = g - unit_n * dot(g, unit_n);
    if (!(dot(along, along) > 0.0f)) continue;
    along = along * (1.0f / std::sqrt(dot(along, along)));
    const Vec3 d = along + unit_n * tilts[i % 8];
    rays.push_back({p - d * (0.5f * reach), 0.0f, d, kInf});
  }
  return rays;
}

TEST(PropertySlab, GrazingRaysAgreeWithBruteForce) {
  const Mesh scene = make_procedural_scene({40000, 75});
  const Octree o = build_octree(scene);
  const size_t hits = expect_same_as_brute_force(o, scene.triangles(), grazing_rays(scene, 20000, 76), "built-in grazing");
  EXPECT_GT(hits, 5000u);
  Mesh soup = random_soup(4000, 77, 0.05f);
  const size_t soup_hits = expect_same_as_brute_force(build_octree(soup), soup.triangles(), grazing_rays(soup, 20000, 78), "soup grazing");
  EXPECT_GT(soup_hits, 5000u);
}

TEST(PropertySlab, GrazingRaysOnTheBunny) {
  const std::string file = mesh_path("bun_zipper_le.ply");
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not present";
  const Mesh mesh = load_mesh(file);
  const size_t hits = expect_same_as_brute_force(build_octree(mesh), mesh.triangles(), grazing_rays(mesh, 3000, 79), "bunny grazing");
  EXPECT_GT(hits, 1000u);
}

/// The slabs do their work: rays through the built-in scene test far fewer triangles than the
/// leaves they visit hold.
TEST(PropertySlab, RaysSkipMostLeavesTheyCross) {
  const Mesh scene = make_procedural_scene({40000, 80});
  const Octree o = build_octree(scene);
  const OctreeView v = o.view();
  size_t held = 0, tested = 0;
  for (const Ray& ray : random_rays(scene, 5000, 81)) {
    RayStats stats;
    trace_octree<Query::Closest>(v, ray, stats);
    tested += stats.tris;
    // The same leaves again (the path does not depend on the hits), summing what they hold.
    const WalkRay w = start_walk(v, ray);
    uint32_t address = w.cell;
    for (uint32_t step = 0; address != kNoCell && step < stats.cells; ++step) {
      const uint32_t* rec = v.cells + address;
      held += rec[cell::kTriCount];
      const LeafBox box = record_box(rec);
      address = next_leaf(rec, leaf_exit(w, box, kInf), w, box);
    }
  }
  EXPECT_GT(tested, 0u);
  EXPECT_LT(tested, held * 3 / 4) << "triangles tested " << tested << " of " << held << " in the leaves visited";
}

}  // namespace
}  // namespace octrace::test
