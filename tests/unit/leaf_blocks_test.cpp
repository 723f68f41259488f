// Leaf blocks (triangle_run.h) written by LeafBlock: every reference decodes to its mesh
// triangle, the vertices are exactly the distinct corners, and a numbering scratch reused from
// leaf to leaf writes the same words as a fresh one (its stale numbers never leak).
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>

#include "octrace/device/triangle_run.h"
#include "octrace/mesh.h"
#include "scene/leaf_blocks.h"

namespace octrace {
namespace {

/// A grid of (k+1)^2 vertices and 2 k^2 triangles: neighbouring triangles share vertices, as a
/// scanned mesh's do.
Mesh grid(uint32_t k) {
  Mesh m;
  m.name = "grid";
  for (uint32_t y = 0; y <= k; ++y)
    for (uint32_t x = 0; x <= k; ++x) m.positions.insert(m.positions.end(), {float(x), float(y), float(x * y % 7)});
  for (uint32_t y = 0; y < k; ++y)
    for (uint32_t x = 0; x < k; ++x) {
      const uint32_t a = y * (k + 1) + x, b = a + 1, c = a + k + 1, d = c + 1;
      m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
    }
  return m;
}

std::vector<uint32_t> written(const Mesh& mesh, const std::vector<uint32_t>& tris, VertexNumbering& scratch) {
  const LeafBlock block(mesh, tris.data(), static_cast<uint32_t>(tris.size()), scratch);
  std::vector<uint32_t> words(block.words() + 1, 0);  // and the pad word
  block.write(words.data());
  return words;
}

TEST(LeafBlocks, ReusedNumberingWritesWhatAFreshOneWrites) {
  const Mesh mesh = grid(40);
  const auto triangles = static_cast<uint32_t>(mesh.triangle_count());
  std::mt19937 rng(7);
  VertexNumbering reused(mesh.vertex_count());
  for (int leaf = 0; leaf < 3000; ++leaf) {
    // A leaf's references: a patch of neighbours (shared vertices) or triangles drawn
    // anywhere (a soup: a wide block), in no particular order, at most 1100 of them (more
    // than 1024 vertices: wide).
    std::vector<uint32_t> tris;
    const uint32_t n = leaf % 50 == 0 ? 1100 : 1 + rng() % 40;
    if (leaf % 3 == 0) {
      std::set<uint32_t> drawn;
      while (drawn.size() < n) drawn.insert(rng() % triangles);
      tris.assign(drawn.begin(), drawn.end());
    } else {
      const uint32_t first = rng() % (triangles - n);
      tris.resize(n);
      std::iota(tris.begin(), tris.end(), first);
    }
    std::shuffle(tris.begin(), tris.end(), rng);

    const std::vector<uint32_t> words = written(mesh, tris, reused);
    VertexNumbering fresh(mesh.vertex_count());
    ASSERT_EQ(words, written(mesh, tris, fresh)) << "leaf " << leaf;

    std::set<uint32_t> distinct;
    for (uint32_t t : tris)
      for (int k = 0; k < 3; ++k) distinct.insert(mesh.indices[3 * t + k]);
    const bool wide = distinct.size() > leaf_block::kMaxVertices || distinct.size() == 3 * tris.size();
    ASSERT_EQ(static_cast<bool>(words[0] & leaf_block::kWideLeaf), wide) << "leaf " << leaf;
    if (!wide) {
      ASSERT_EQ(words[0], distinct.size()) << "leaf " << leaf;
    }
    const TriangleRun run = triangle_run(words.data(), 0, n);
    for (uint32_t i = 0; i < n; ++i) {
      ASSERT_EQ(run.prim(i), tris[i]);
      const Triangle t = run[i];
      const Vec3 corner[3] = {t.v0, t.v1, t.v2};
      for (int k = 0; k < 3; ++k) {
        const Vec3 want = mesh.vertex(mesh.indices[3 * tris[i] + k]);
        ASSERT_TRUE(corner[k].x == want.x && corner[k].y == want.y && corner[k].z == want.z) << "leaf " << leaf << ", reference " << i;
      }
    }
  }
}

TEST(LeafBlocks, LeavesPastTwoBytesOfNumbersStayWideAndLeaveNoTrace) {
  // A leaf of 30000 triangles over 90000 distinct vertices: its numbers wrap past 65535 (two
  // bytes); it must come out wide, and the narrow leaves after it must not see its numbers.
  Mesh soup;
  for (uint32_t t = 0; t < 30000; ++t)
    for (uint32_t k = 0; k < 3; ++k) {
      soup.positions.insert(soup.positions.end(), {float(t), float(k), float(t % 13)});
      soup.indices.push_back(3 * t + k);
    }
  // Patches of it sharing vertices: triangles (0 1 2) (0 2 3)... over the soup's own vertices.
  const auto first_patch = static_cast<uint32_t>(soup.triangle_count());
  for (uint32_t t = 0; t < 200; ++t) soup.indices.insert(soup.indices.end(), {5 * t, 5 * t + 1, 5 * t + 2, 5 * t, 5 * t + 2, 5 * t + 3});
  VertexNumbering reused(soup.vertex_count());
  std::vector<uint32_t> all(30000);
  std::iota(all.begin(), all.end(), 0u);
  const std::vector<uint32_t> wide = written(soup, all, reused);
  ASSERT_TRUE(wide[0] & leaf_block::kWideLeaf);
  EXPECT_EQ(wide[0] & ~leaf_block::kWideLeaf, 90000u);
  const TriangleRun run = triangle_run(wide.data(), 0, 30000);
  EXPECT_EQ(run[29999].v2.x, 29999.0f);
  for (uint32_t leaf = 0; leaf < 100; ++leaf) {
    const std::vector<uint32_t> patch = {first_patch + 4 * leaf, first_patch + 4 * leaf + 1, first_patch + 4 * leaf + 2, first_patch + 4 * leaf + 3};
    VertexNumbering fresh(soup.vertex_count());
    const std::vector<uint32_t> words = written(soup, patch, reused);
    ASSERT_EQ(words, written(soup, patch, fresh)) << "leaf " << leaf;
    ASSERT_EQ(words[0], 8u) << "leaf " << leaf;  // two fans of two triangles: 4 + 4 vertices, narrow
  }
}

}  // namespace
}  // namespace octrace
