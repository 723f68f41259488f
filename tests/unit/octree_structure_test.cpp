// The built structure: leaves tile the root, 4:1 holds, links are symmetric and in range
// (validate_octree checks all of it), and each leaf lists exactly the triangles it overlaps.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "helpers.h"
#include "octree/triangle_box.h"
#include "octree/build_tree.h"
#include "octree/octree_access.h"
#include "octree/validate.h"
#include "octrace/statistics.h"

namespace octrace::test {
namespace {

TEST(OctreeStructure, BuiltTreesAreValid) {
  Mesh soup = random_soup(3000, 1);
  add_degenerates(soup, 100, 2);
  for (const Mesh& mesh : {soup, make_procedural_scene({20000, 3})})
    for (const OctreeOptions& options : {OctreeOptions{}, OctreeOptions{5, 1, 0, 0, false}, OctreeOptions{9, 3, 4, 1, false}}) {
      Octree o = build_octree(mesh, options);
      EXPECT_NO_THROW(validate_octree(o, "built"));
      EXPECT_LE(o.key_level(), o.stats().max_depth);
      EXPECT_LE(o.stats().leaves_unbalanced, o.leaf_count());
      EXPECT_EQ(o.stats().leaves_unbalanced, count_unbalanced_leaves(mesh, options));
    }
}

// A triangle naming a vertex the mesh does not have stops the build, naming the first such
// triangle (the check runs on every core, over chunks of 65536 triangles).
TEST(OctreeStructure, AnIndexOutOfRangeNamesTheFirstTriangle) {
  Mesh mesh = random_soup(200000, 3);
  mesh.indices[3 * 150000 + 1] = 9999999;
  mesh.indices[3 * 70001 + 2] = static_cast<uint32_t>(mesh.vertex_count());
  try {
    build_octree(mesh);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("triangle 70001 uses vertex 600000 of 600000"), std::string::npos) << e.what();
  }
}

/// Every leaf lists exactly the triangles it overlaps, and its block (triangle_run.h) gives back
/// each one's vertices bit for bit, on a soup (every leaf wide: no vertex shared) and on a grid
/// whose leaves share vertices.
void expect_exact_leaf_lists(const Mesh& mesh) {
  const Octree o = build_octree(mesh, {7, 4, 0, 0, false});
  std::vector<uint32_t> refs(mesh.triangle_count(), 0);
  std::vector<TriangleD> local(mesh.triangle_count());  // every triangle in the local frame, once
  for (uint32_t t = 0; t < mesh.triangle_count(); ++t) {
    const Triangle w = mesh.triangle(t);
    const Vec3 v[3] = {w.v0, w.v1, w.v2};
    for (int j = 0; j < 3; ++j)
      for (int a = 0; a < 3; ++a) local[t].v[j][a] = (double(v[j][a]) - o.root_lo()[a]) / double(o.root_size());
  }
  for (uint32_t k = 0; k < o.leaf_count(); ++k) {
    const uint32_t* rec = o.cells().data() + o.leaf_cells()[k];
    const LeafBox b = o.leaf_box(k);
    std::vector<uint8_t> listed(mesh.triangle_count(), 0);
    const TriangleRun run = o.view().leaf_triangles(rec);
    for (uint32_t i = 0; i < run.n; ++i) {
      listed[run.prim(i)] = 1;
      const Triangle stored = run[i], source = mesh.triangle(run.prim(i));
      EXPECT_EQ(std::memcmp(&stored, &source, sizeof(Triangle)), 0) << "leaf " << k << " reference " << i;
    }
    const double center[3] = {b.lo[0] + 0.5 * b.size, b.lo[1] + 0.5 * b.size, b.lo[2] + 0.5 * b.size};
    for (uint32_t t = 0; t < mesh.triangle_count(); ++t) {
      const bool overlap = overlaps_box(local[t], center, 0.5 * b.size + kOverlapPad);
      // A leaf made by the balance may hold a superset only through its parents' lists,
      // which are themselves exact: listed == overlap either way.
      ASSERT_EQ(static_cast<bool>(listed[t]), overlap) << "leaf " << k << " triangle " << t;
      refs[t] += listed[t];
    }
  }
  for (uint32_t t = 0; t < mesh.triangle_count(); ++t) EXPECT_GE(refs[t], 1u) << "triangle " << t << " in no leaf";
}

TEST(OctreeStructure, LeavesListExactlyTheOverlappingTriangles) {
  expect_exact_leaf_lists(random_soup(2000, 5));
  expect_exact_leaf_lists(flat_grid(32, 5, 3.0f));
}

/// The first leaf with triangles whose block is narrow (shares vertices) or wide.
uint32_t leaf_with_block(const Octree& o, bool wide) {
  for (uint32_t address : o.leaf_cells()) {
    const uint32_t n = o.cells()[address + cell::kTriCount], first = o.cells()[address + cell::kTriOffset];
    if (n > 0 && static_cast<bool>(o.triangles()[first] & leaf_block::kWideLeaf) == wide) return address;
  }
  return kNoCell;
}

// A leaf whose triangles have more than 1024 vertices (here: a grid of 20,000 triangles in
// leaves of depth 1) keeps three vertices per reference, and answers as the brute force.
TEST(OctreeStructure, LeavesOfManyVerticesAreWide) {
  const Mesh mesh = flat_grid(100, 6, 5.0f);
  const Octree o = build_octree(mesh, {1, 4, 0, 0, false});
  const uint32_t wide = leaf_with_block(o, true);
  ASSERT_NE(wide, kNoCell);
  const TriangleRun run = o.view().leaf_triangles(o.cells().data() + wide);
  EXPECT_GT(run.n, leaf_block::kMaxVertices / 2);
  for (uint32_t i = 0; i < run.n; ++i) {
    const Triangle stored = run[i], source = mesh.triangle(run.prim(i));
    ASSERT_EQ(std::memcmp(&stored, &source, sizeof(Triangle)), 0) << "reference " << i;
  }
  EXPECT_GT(expect_same_as_brute_force(o, triangles_of(mesh), random_rays(mesh, 2000, 6), "wide leaves"), 500u);
}

TEST(OctreeStructure, OverlapTestIsExactNotBoundingBoxes) {
  // A thin diagonal triangle whose bounding box covers the whole unit box but which only
  // crosses near one corner.
  TriangleD t{{{0.9, 0.0, 0.0}, {0.0, 0.9, 0.0}, {0.0, 0.0, 0.9}}};
  const double c_far[3] = {0.75, 0.75, 0.75}, c_near[3] = {0.25, 0.25, 0.25};
  EXPECT_FALSE(overlaps_box(t, c_far, 0.25));
  EXPECT_TRUE(overlaps_box(t, c_near, 0.25));
}

// The subdivision's split of a cell's triangles among its 8 children (float thresholds for the
// bounding boxes, the one-axis shortcut, a vertex inside a child, ChildSeparation for the rest)
// decides as overlaps_box does, on random triangles of every size, degenerate ones, and ones
// whose corners sit on a child's padded or unpadded boundary or an ulp either side of it. Only a triangle that overlaps_box itself
// decides differently a billionth of the pad inward or outward may go either way.
TEST(OctreeStructure, ChildListsDecideAsTheOverlapTest) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  Mesh mesh;
  const Vec3 root_lo{-1.5f, 0.25f, 3.0f};
  const float root_size = 2.7f;
  const uint32_t level = 3, cell[3] = {5, 2, 7};
  const double child = 1.0 / (1 << (level + 1));
  auto world = [&](int a, double local) { return static_cast<float>(root_lo[a] + local * root_size); };
  auto add_vertex = [&](const double local[3]) {
    for (int a = 0; a < 3; ++a) mesh.positions.push_back(world(a, local[a]));
    return static_cast<uint32_t>(mesh.positions.size() / 3 - 1);
  };
  for (int t = 0; t < 20000; ++t) {
    const double scale = std::pow(2.0, -8.0 * unit(rng)) * child;  // from a child's size to 1/256 of it
    double base[3], p[3][3];
    for (int a = 0; a < 3; ++a) base[a] = (cell[a] * 2.0 + 2.0 * unit(rng)) * child;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) p[k][a] = base[a] + (unit(rng) - 0.5) * 2.0 * scale;
    if (t % 7 == 0)  // collinear
      for (int a = 0; a < 3; ++a) p[2][a] = 0.5 * (p[0][a] + p[1][a]);
    if (t % 5 == 0)  // a corner on a padded boundary of a child, or next to it
      for (int a = 0; a < 3; ++a) {
        const double boundary = (cell[a] * 2.0 + (rng() % 3)) * child + ((rng() & 1) ? kOverlapPad : -kOverlapPad);
        float w = world(a, boundary);
        if (const uint32_t step = rng() % 3) w = std::nextafter(w, step == 1 ? 1e30f : -1e30f);
        p[0][a] = (static_cast<double>(w) - root_lo[a]) / root_size;
      }
    if (t % 11 == 0)  // a corner on a child's own (unpadded) boundary, or next to it: where a vertex decides alone
      for (int a = 0; a < 3; ++a) {
        float w = world(a, (cell[a] * 2.0 + (rng() % 3)) * child);
        if (const uint32_t step = rng() % 3) w = std::nextafter(w, step == 1 ? 1e30f : -1e30f);
        p[1][a] = (static_cast<double>(w) - root_lo[a]) / root_size;
      }
    for (int k = 0; k < 3; ++k) mesh.indices.push_back(add_vertex(p[k]));
  }
  const std::vector<uint8_t> valid(mesh.triangle_count(), 1);
  BuildTree tree(triangle_corners(mesh), root_lo, root_size, valid);
  const BuildNode parent{cell[0], cell[1], cell[2], level, -1, 0, tree.nodes[0].tris};
  std::array<std::vector<uint32_t>, 8> lists;
  tree.child_lists(parent, parent.tris, lists);
  uint64_t listed = 0, undecided = 0;
  for (int c = 0; c < 8; ++c) {
    std::vector<uint8_t> in(mesh.triangle_count(), 0);
    for (uint32_t t : lists[c]) in[t] = 1;
    listed += lists[c].size();
    const double center[3] = {(2.0 * cell[0] + (c & 1) + 0.5) * child, (2.0 * cell[1] + ((c >> 1) & 1) + 0.5) * child,
                              (2.0 * cell[2] + (c >> 2) + 0.5) * child};
    for (uint32_t t = 0; t < mesh.triangle_count(); ++t) {
      const TriangleD local = tree.local(t);
      const bool inward = overlaps_box(local, center, 0.5 * child + kOverlapPad * (1 - 1e-9));
      const bool outward = overlaps_box(local, center, 0.5 * child + kOverlapPad * (1 + 1e-9));
      if (inward != outward) {
        ++undecided;
        continue;
      }
      ASSERT_EQ(static_cast<bool>(in[t]), overlaps_box(local, center, 0.5 * child + kOverlapPad)) << "child " << c << " triangle " << t;
    }
  }
  EXPECT_GT(listed, mesh.triangle_count());  // many straddle children
  EXPECT_LT(undecided, listed / 20);
}

// subdivide()'s sorted top levels (subdivide.cpp) make the tree the level-by-level tests make:
// the same nodes, the same lists in the same order, on meshes whose triangles are small, large
// (across many cells), on cell faces (a grid in the plane z = 0.5 of its bounds), and clustered.
TEST(OctreeStructure, SortedTopLevelsMakeTheSameTree) {
  struct Case {
    Mesh mesh;
    Vec3 root_lo;
    float root_size;
  };
  std::vector<Case> cases;
  for (Mesh mesh : {make_procedural_scene({20000, 5}), random_soup(3000, 8), random_soup(400, 9, 0.9f)}) {
    Vec3 lo, hi;
    mesh.bounds(lo, hi);
    const float size = 1.01f * std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
    cases.push_back({std::move(mesh), lo - Vec3{0.005f, 0.005f, 0.005f} * size, size});
  }
  // A grid on the root's mid-plane, its border on faces of level-7 cells: triangles on faces.
  cases.push_back({flat_grid(64, 2), Vec3{-64.0f, -64.0f, -64.0f}, 128.0f});
  for (const Case& c : cases) {
    const std::vector<uint8_t> valid(c.mesh.triangle_count(), 1);
    std::vector<BuildTree> trees;
    for (uint32_t sorted : {0u, 3u, kSortedLevels}) {
      trees.emplace_back(triangle_corners(c.mesh), c.root_lo, c.root_size, valid);
      subdivide(trees.back(), 9, 4, 2, false, uint64_t{1} << 40, sorted);
    }
    for (size_t k = 1; k < trees.size(); ++k) {
      ASSERT_EQ(trees[k].nodes.size(), trees[0].nodes.size()) << c.mesh.name;
      for (size_t n = 0; n < trees[0].nodes.size(); ++n) {
        const BuildNode &a = trees[0].nodes[n], &b = trees[k].nodes[n];
        ASSERT_TRUE(a.x == b.x && a.y == b.y && a.z == b.z && a.level == b.level && a.first_child == b.first_child) << c.mesh.name << " node " << n;
        ASSERT_EQ(a.tris, b.tris) << c.mesh.name << " node " << n;
      }
    }
  }
}

TEST(OctreeStructure, CorruptLinksAreRejected) {
  const Mesh mesh = random_soup(500, 7);
  const Octree good = build_octree(mesh);
  // Each mutation breaks one invariant the walk relies on.
  auto expect_invalid = [&](const char* what, auto mutate) {
    Octree o = good;
    mutate(OctreeAccess::data(o));
    EXPECT_THROW(validate_octree(o, what), Error) << what;
  };
  const uint32_t rec = good.leaf_cells()[good.leaf_count() / 2];
  expect_invalid("neighbor to itself", [&](OctreeData& o) {
    const uint32_t counts = o.cells[rec + cell::kNeighborCounts];
    for (int f = 0; f < 6; ++f)
      if (cell::neighbor_count(counts, f)) { o.cells[rec + cell::kHeaderWords + cell::neighbor_offset(counts, f)] = rec; break; }
  });
  expect_invalid("count of 3", [&](OctreeData& o) { o.cells[rec + cell::kNeighborCounts] = (o.cells[rec + cell::kNeighborCounts] & ~0xFu) | 3u; });
  expect_invalid("wrong leaf index", [&](OctreeData& o) { o.cells[rec + cell::kLeafIndex] += 1; });
  expect_invalid("triangles out of range", [&](OctreeData& o) { o.cells[rec + cell::kTriOffset] = 0xFFFFFFF0u; });
  // The box in the record (cell::kBoxCode).
  expect_invalid("box off grid", [&](OctreeData& o) { o.cells[rec + cell::kBoxCode] |= 1u << 19; });
  expect_invalid("box code off by one", [&](OctreeData& o) { o.cells[rec + cell::kBoxCode] ^= 1u; });
  expect_invalid("box code's z", [&](OctreeData& o) { o.cells[rec + cell::kBoxCode + 1] ^= 1u << 8; });
  expect_invalid("box code's level", [&](OctreeData& o) { o.cells[rec + cell::kNeighborCounts] += 1u << cell::kLevelShift; });
  expect_invalid("box code's stray bits", [&](OctreeData& o) { o.cells[rec + cell::kBoxCode + 1] |= 1u << 30; });
  expect_invalid("counts' stray bits", [&](OctreeData& o) { o.cells[rec + cell::kNeighborCounts] |= 1u << 29; });
  // The triangle blocks (triangle_run.h) of a grid's leaves, which share vertices.
  const Octree grid = build_octree(flat_grid(20, 7, 2.0f));
  const uint32_t narrow = leaf_with_block(grid, false);
  ASSERT_NE(narrow, kNoCell);
  const uint32_t first = grid.cells()[narrow + cell::kTriOffset], n = grid.cells()[narrow + cell::kTriCount];
  const uint32_t v = grid.triangles()[first], vertices = first + 1 + 2 * n;  // narrow: the header is the vertex count
  auto expect_invalid_block = [&](const char* what, auto mutate) {
    Octree o = grid;
    mutate(OctreeAccess::data(o).triangles);
    EXPECT_THROW(validate_octree(o, what), Error) << what;
  };
  auto set_float = [](uint32_t& word, float x) { std::memcpy(&word, &x, 4); };
  expect_invalid_block("bad prim", [&](LargeArray<uint32_t>& t) { t[first + 1] = 1u << 30; });
  expect_invalid_block("no vertices", [&](LargeArray<uint32_t>& t) { t[first] = 0; });
  expect_invalid_block("too many vertices", [&](LargeArray<uint32_t>& t) { t[first] = leaf_block::kMaxVertices + 1; });
  expect_invalid_block("wide with a wrong count", [&](LargeArray<uint32_t>& t) { t[first] = leaf_block::kWideLeaf | (3 * n + 1); });
  expect_invalid_block("corner beyond the vertices", [&](LargeArray<uint32_t>& t) { t[first + 1 + n] = v << leaf_block::kCornerBits; });
  expect_invalid_block("corner's stray bits", [&](LargeArray<uint32_t>& t) { t[first + 1 + n] |= 1u << 31; });
  expect_invalid_block("NaN coordinate", [&](LargeArray<uint32_t>& t) { set_float(t[vertices + 1], std::nanf("")); });
  expect_invalid_block("vertex far outside the root", [&](LargeArray<uint32_t>& t) { set_float(t[vertices + 2], 1e30f); });
  expect_invalid_block("vertex below the root", [&](LargeArray<uint32_t>& t) { set_float(t[vertices], grid.root_lo().x - 1e-3f * grid.root_size()); });
  expect_invalid_block("block past the end", [&](LargeArray<uint32_t>& t) { t.resize(first + 2); });
  expect_invalid_block("no pad word", [&](LargeArray<uint32_t>& t) { t.pop_back(); });
  // A face of sixteen: its entries out of order, and a count of sixteen on a face of four.
  uint32_t sixteen = kNoCell, four = kNoCell;
  int sixteen_face = 0, four_face = 0;
  for (uint32_t k = 0; k < good.leaf_count(); ++k)
    for (int f = 0; f < 6; ++f) {
      const uint32_t n = cell::neighbor_count(good.cells()[good.leaf_cells()[k] + cell::kNeighborCounts], f);
      if (n == 16 && sixteen == kNoCell) sixteen = good.leaf_cells()[k], sixteen_face = f;
      if (n == 4 && four == kNoCell) four = good.leaf_cells()[k], four_face = f;
    }
  ASSERT_NE(sixteen, kNoCell) << "the test scene needs a face of sixteen neighbors";
  ASSERT_NE(four, kNoCell);
  expect_invalid("sixteen out of order", [&](OctreeData& o) {
    uint32_t* list = o.cells.data() + sixteen + cell::kHeaderWords + cell::neighbor_offset(o.cells[sixteen + cell::kNeighborCounts], sixteen_face);
    std::swap(list[0], list[15]);
  });
  expect_invalid("sixteen where there are four", [&](OctreeData& o) {
    o.cells[four + cell::kNeighborCounts] |= cell::kSixteen << (4 * four_face);
  });
  expect_invalid("cube map", [&](OctreeData& o) {
    for (auto& e : o.cube_map) if (e != kNoCell && e != rec) { e = rec; break; }
  });
}

TEST(OctreeStructure, StatisticsAddUp) {
  const Octree o = build_octree(make_procedural_scene({20000, 1}));
  const OctreeStatistics s = compute_statistics(o);
  uint64_t leaves = 0, hist = 0;
  for (uint64_t n : s.leaves_per_depth) leaves += n;
  for (uint64_t n : s.tris_per_leaf_histogram) hist += n;
  EXPECT_EQ(leaves, o.leaf_count());
  EXPECT_EQ(hist, o.leaf_count());
  uint64_t references = 0;
  for (uint32_t address : o.leaf_cells()) references += o.cells()[address + cell::kTriCount];
  EXPECT_EQ(s.references, references);
  // The procedural scene's triangles share vertices: its leaves keep well under three vertices
  // a reference, and only some (those of one triangle) are wide.
  EXPECT_GT(s.block_vertices, s.references / 2);
  EXPECT_LT(s.block_vertices, 2 * s.references);
  EXPECT_LT(s.wide_leaves, (s.leaves - s.empty_leaves) / 4);
  EXPECT_GE(s.references_per_triangle, 1.0);
  EXPECT_EQ(s.cells_bytes, o.cells().size() * 4);
}

// The build's memory as `info` reports it: the resident memory at its start, then the peak
// after each stage, which can only grow. (Linux: /proc/self/status. How far the peak rises above
// the start is checked in a fresh process, cli_test.cpp: here earlier tests' freed memory may be
// reused.)
TEST(OctreeStructure, BuildMemoryIsRecordedInOrder) {
  if (resident_bytes() == 0) GTEST_SKIP() << "no /proc/self/status here";
  const Octree o = build_octree(make_procedural_scene({200000, 2}));
  const BuildStats& b = o.stats();
  EXPECT_GT(b.resident_start, 0u);
  EXPECT_LE(b.resident_start, b.peak_start);
  EXPECT_LE(b.peak_start, b.peak_subdivide);
  EXPECT_LE(b.peak_subdivide, b.peak_balance);
  EXPECT_LE(b.peak_balance, b.peak_pack);
  EXPECT_GE(b.peak_pack, resident_bytes());  // the octree is still held
}

// What bench does before each octree build: the process's earlier peak is forgotten, so the
// build's stats see its own. A large block touched and freed first must not stay the peak.
TEST(OctreeStructure, PeakCanBeResetBeforeABuild) {
  if (resident_bytes() == 0) GTEST_SKIP() << "no /proc/self/status here";
  const uint64_t before = resident_bytes();
  {
    std::vector<char> big(size_t{256} << 20, 1);  // 256 MiB touched, then freed
    ASSERT_GE(peak_resident_bytes(), before + (size_t{200} << 20)) << "the block was not touched";
  }
  ASSERT_TRUE(reset_peak_resident_bytes());
  const uint64_t after = peak_resident_bytes();
  EXPECT_LT(after, resident_bytes() + (size_t{64} << 20)) << "the 256 MiB block still counts as the peak";
  const Octree o = build_octree(make_procedural_scene({20000, 2}));
  EXPECT_LT(o.stats().peak_start, after + (size_t{64} << 20));
  EXPECT_GT(o.stats().peak_pack, o.stats().resident_start);  // the build's own pages are seen
}

// The derived sizes follow the scene: the locator's coarse table has at most twice as many cells
// as leaves (8^6 at most), and the root's cube map, which rays from outside never reach (they
// start on the scene bounds' map), is 2^4 a side unless asked finer.
TEST(OctreeStructure, LocatorAndCubeMapAreSizedToTheScene) {
  for (const uint32_t triangles : {10000u, 100000u}) {
    const Octree o = build_octree(make_procedural_scene({triangles, 2}));
    const uint64_t cells = o.locate_table().size() - 1, leaves = o.leaf_count();
    uint32_t level = 0;
    while ((1ull << (3 * (level + 1))) <= cells) ++level;
    ASSERT_EQ(cells, 1ull << (3 * level)) << triangles << " triangles";
    EXPECT_LE(level, std::min(o.key_level(), 6u)) << triangles;
    EXPECT_LE(cells, 2 * leaves) << triangles << ": level " << level << ", " << leaves << " leaves";
    EXPECT_TRUE(level == std::min(o.key_level(), 6u) || 8 * cells > 2 * leaves) << triangles << ": a level finer would do";
    EXPECT_LE(o.map_level(), 4u) << triangles;
    EXPECT_EQ(o.cube_map().size(), 6ull << (2 * o.map_level()));
  }
  OctreeOptions fine;
  fine.map_level = 7;
  const Octree o = build_octree(make_procedural_scene({100000, 2}), fine);
  EXPECT_GT(o.map_level(), 4u) << "--map-level 7 (as fine as the finest boundary leaf)";
}

}  // namespace
}  // namespace octrace::test
