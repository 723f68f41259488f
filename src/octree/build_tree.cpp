#include "build_tree.h"

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <unistd.h>

#include "../cpu/parallel.h"
#include "octrace/error.h"

namespace octrace {

BuildTree::BuildTree(const Mesh& mesh, Vec3 root_lo, float root_size, const std::vector<uint8_t>& valid)
    : mesh_(mesh), root_lo_(root_lo), root_size_(root_size) {
  nodes.emplace_back();
  for (uint32_t i = 0; i < valid.size(); ++i)
    if (valid[i]) nodes[0].tris.push_back(i);
}

TriangleD BuildTree::local(uint32_t i) const {
  const Triangle t = mesh_.triangle(i);
  const Vec3 v[3] = {t.v0, t.v1, t.v2};
  TriangleD d;
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) d.v[k][a] = (static_cast<double>(v[k][a]) - root_lo_[a]) / root_size_;
  return d;
}

void BuildTree::child_lists(const BuildNode& parent, std::array<std::vector<uint32_t>, 8>& lists) const {
  const double size = 1.0 / static_cast<double>(1ull << (parent.level + 1));
  double center[8][3];
  for (int c = 0; c < 8; ++c) {
    center[c][0] = (2.0 * parent.x + (c & 1) + 0.5) * size;
    center[c][1] = (2.0 * parent.y + ((c >> 1) & 1) + 0.5) * size;
    center[c][2] = (2.0 * parent.z + ((c >> 2) & 1) + 0.5) * size;
  }
  const double half = 0.5 * size + kOverlapPad;
  for (uint32_t t : parent.tris) {
    const TriangleD tri = local(t);
    // overlaps_box's first test (the bounding boxes meet) decides most children alone, and a
    // triangle whose bounding box lies inside a child's box overlaps it: only the others need
    // the separating axes. Per axis a child's center takes one of two values (low or high half),
    // so the test is taken per axis and side, on the triangle's bounding box: rounding is
    // monotonic, so min(v - c) is min(v) - c and the decisions are overlaps_box's.
    bool apart[3][2], inside[3][2];
    for (int a = 0; a < 3; ++a) {
      const double lo = std::min({tri.v[0][a], tri.v[1][a], tri.v[2][a]}), hi = std::max({tri.v[0][a], tri.v[1][a], tri.v[2][a]});
      for (int side = 0; side < 2; ++side) {
        const double c = center[side << a][a], l = lo - c, h = hi - c;
        apart[a][side] = l > half || h < -half;
        inside[a][side] = l >= -half && h <= half;
      }
    }
    for (int c = 0; c < 8; ++c) {
      const int x = c & 1, y = (c >> 1) & 1, z = c >> 2;
      if (apart[0][x] || apart[1][y] || apart[2][z]) continue;
      if ((inside[0][x] && inside[1][y] && inside[2][z]) || overlaps_box(tri, center[c], half)) lists[c].push_back(t);
    }
  }
}

namespace {
void add_children(BuildTree& tree, uint32_t node, std::array<std::vector<uint32_t>, 8>& lists) {
  const BuildNode parent = {tree.nodes[node].x, tree.nodes[node].y, tree.nodes[node].z, tree.nodes[node].level, -1, 0, {}};
  tree.nodes[node].first_child = static_cast<int64_t>(tree.nodes.size());
  tree.nodes[node].tris.clear();
  tree.nodes[node].tris.shrink_to_fit();
  for (int c = 0; c < 8; ++c) {
    BuildNode child;
    child.x = 2 * parent.x + (c & 1);
    child.y = 2 * parent.y + ((c >> 1) & 1);
    child.z = 2 * parent.z + ((c >> 2) & 1);
    child.level = parent.level + 1;
    child.parent = node;
    child.tris = std::move(lists[c]);
    tree.nodes.push_back(std::move(child));
  }
}
}  // namespace

void BuildTree::split(uint32_t node) {
  OCTRACE_CHECK(nodes[node].leaf());
  std::array<std::vector<uint32_t>, 8> lists;
  child_lists(nodes[node], lists);
  add_children(*this, node, lists);
}

uint32_t BuildTree::descend_from(uint32_t near, uint32_t level, uint32_t x, uint32_t y, uint32_t z) const {
  uint32_t n = near;
  auto holds = [&](const BuildNode& a) {
    if (a.level > level) return false;
    const uint32_t shift = level - a.level;
    return (x >> shift) == a.x && (y >> shift) == a.y && (z >> shift) == a.z;
  };
  while (n != 0 && !holds(nodes[n])) n = nodes[n].parent;
  while (!nodes[n].leaf() && nodes[n].level < level) {
    const uint32_t shift = level - nodes[n].level - 1;
    const uint32_t child = ((x >> shift) & 1) | ((y >> shift) & 1) << 1 | ((z >> shift) & 1) << 2;
    n = static_cast<uint32_t>(nodes[n].first_child) + child;
  }
  return n;
}

void subdivide(BuildTree& tree, uint32_t max_depth, uint32_t leaf_size, unsigned threads, bool progress, uint64_t budget) {
  std::vector<uint32_t> frontier = {0};
  const uint64_t triangles = tree.nodes[0].tris.size();
  uint64_t references = triangles;  // in the leaves so far
  const auto start = std::chrono::steady_clock::now();
  for (uint32_t level = 0; level < max_depth && !frontier.empty(); ++level) {
    std::vector<uint32_t> to_split;
    for (uint32_t n : frontier)
      if (tree.nodes[n].tris.size() > leaf_size) to_split.push_back(n);
    std::vector<std::array<std::vector<uint32_t>, 8>> lists(to_split.size());
    // References grow as nodes split; each worker adds what it made, and the level stops as
    // soon as the estimate passes the budget (before the memory is really gone).
    std::atomic<uint64_t> grown{references};
    const uint64_t nodes_after = tree.nodes.size() + 8 * to_split.size();
    parallel_for(to_split.size(), 64, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) {
        tree.child_lists(tree.nodes[to_split[i]], lists[i]);
        uint64_t added = 0;
        for (int c = 0; c < 8; ++c) added += lists[i][c].size();
        const uint64_t now = grown.fetch_add(added) + added;
        if (estimated_build_bytes(triangles, now, nodes_after) > budget)
          throw Error("the octree would need more than " + std::to_string(budget >> 20) + " MiB (--max-memory) at level " +
                      std::to_string(level + 1) + ": lower --max-depth or raise --leaf-size");
      }
    }, threads);
    for (uint32_t n : to_split) references -= tree.nodes[n].tris.size();
    for (const auto& l : lists)
      for (const auto& c : l) references += c.size();
    frontier.clear();
    for (size_t i = 0; i < to_split.size(); ++i) {
      const size_t first = tree.nodes.size();
      add_children(tree, to_split[i], lists[i]);
      for (size_t c = 0; c < 8; ++c) frontier.push_back(static_cast<uint32_t>(first + c));
    }
    if (progress && isatty(2)) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::fprintf(stderr, "\r  subdivide: level %u, %zu nodes split, %.1f s   ", level + 1, to_split.size(), s);
    }
  }
  if (progress && isatty(2)) std::fprintf(stderr, "\n");
}

void balance(BuildTree& tree, uint32_t max_step) {
  std::vector<uint32_t> work;
  for (uint32_t n = 0; n < tree.nodes.size(); ++n)
    if (tree.nodes[n].leaf()) work.push_back(n);
  while (!work.empty()) {
    const uint32_t n = work.back();
    work.pop_back();
    if (!tree.nodes[n].leaf()) continue;
    const uint32_t level = tree.nodes[n].level;
    if (level < max_step + 1) continue;
    const uint32_t c[3] = {tree.nodes[n].x, tree.nodes[n].y, tree.nodes[n].z};
    const uint32_t last = (1u << level) - 1u;
    for (int face = 0; face < 6; ++face) {
      const int a = face >> 1;
      if ((face & 1) ? c[a] == last : c[a] == 0) continue;
      uint32_t q[3] = {c[0], c[1], c[2]};
      q[a] = (face & 1) ? q[a] + 1 : q[a] - 1;
      for (;;) {
        const uint32_t m = tree.descend_from(n, level, q[0], q[1], q[2]);
        if (!tree.nodes[m].leaf() || tree.nodes[m].level + max_step >= level) break;
        tree.split(m);
        const auto first = static_cast<uint32_t>(tree.nodes[m].first_child);
        for (uint32_t k = 0; k < 8; ++k) work.push_back(first + k);
      }
    }
  }
}

uint64_t count_leaves(const BuildTree& tree) {
  uint64_t n = 0;
  for (const auto& node : tree.nodes) n += node.leaf();
  return n;
}

}  // namespace octrace
