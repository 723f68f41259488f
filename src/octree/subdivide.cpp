// subdivide(): the paper's top-down split (§2.2), level by level, on every core.
//
// Most of a mesh's triangles are small against the cells of the first levels: each goes down
// one child per level, and testing it at each of those levels was half of the subdivision's
// work (the Dragon: 4.5 of 7.9 million triangle tests in levels 0 to 4), if the cheaper half:
// those triangles need no separating axis and their branches are predictable. A triangle whose
// bounding box lies inside one cell of level `top`, by twice the pad from its faces, meets one
// child, and lies within it, at every level above: the level-by-level tests would take it down
// that cell's chain of ancestors and nowhere else. Such triangles are sorted once by that cell
// (a counting sort on its Morton code), and a node above `top` holds them as a range of the
// sorted array, found from its own code, beside an explicit list of the others, which are
// tested level by level as before. A node that stops above `top`, and every node that reaches
// it, gets its range written into its list in ascending order: every list, every split and so
// every tree is the one the level-by-level tests make (tested: byte-identical files).
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <unistd.h>

#include "../cpu/parallel.h"
#include "build_tree.h"
#include "octrace/device/octree_view.h"
#include "octrace/error.h"

namespace octrace {

namespace {

/// The triangles that lie well inside one cell of level `top`, sorted by that cell.
struct SortedTop {
  uint32_t top = 0;                ///< 0: none sorted
  std::vector<uint32_t> sorted;    ///< triangles by cell code, ascending index within a cell
  std::vector<uint32_t> offsets;   ///< 8^top + 1: the cell with code c holds sorted[offsets[c] .. offsets[c + 1])

  /// The range of node `n`'s cell (a level at most `top`).
  std::pair<uint32_t, uint32_t> range(const BuildNode& n) const {
    if (top == 0 || n.level > top) return {0, 0};
    const uint32_t shift = 3 * (top - n.level);
    const uint64_t code = morton3(n.x, n.y, n.z);  // the cell's path of child indices from the root
    return {offsets[code << shift], offsets[(code + 1) << shift]};
  }
  uint32_t count(const BuildNode& n) const {
    const auto [a, b] = range(n);
    return b - a;
  }
  /// Writes node n's sorted triangles into its list, in ascending order with the others.
  void merge_into(BuildNode& n) const {
    const auto [a, b] = range(n);
    if (a == b) return;
    std::vector<uint32_t> mine(sorted.begin() + a, sorted.begin() + b), all(mine.size() + n.tris.size());
    std::sort(mine.begin(), mine.end());
    std::merge(mine.begin(), mine.end(), n.tris.begin(), n.tris.end(), all.begin());
    n.tris.swap(all);
  }
};

/// Sorts the root's triangles that lie at least 2 pads inside one cell of level `top` and
/// leaves the others in the root's list. The test is taken in float on the corners (their
/// offset from the root's corner times the inverse size: within about 2^-22 of the local
/// coordinate, far below the pad of slack the margin leaves).
SortedTop sort_top(BuildTree& tree, uint32_t top, unsigned threads) {
  SortedTop s;
  std::vector<uint32_t>& root = tree.nodes[0].tris;
  const float res = static_cast<float>(1u << top), margin = static_cast<float>(2 * kOverlapPad);
  const Vec3 lo_root = tree.root_lo();
  const float inv = 1.0f / tree.root_size();
  constexpr uint32_t kNone = ~0u;
  LargeArray<uint32_t> code(root.size());
  parallel_for(root.size(), 1 << 14, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const std::array<float, 9>& c = tree.corners(root[i]);
      uint32_t cell[3];
      bool inside = true;
      for (int a = 0; a < 3; ++a) {
        const float lo = (std::min({c[a], c[3 + a], c[6 + a]}) - lo_root[a]) * inv, hi = (std::max({c[a], c[3 + a], c[6 + a]}) - lo_root[a]) * inv;
        // floor(first) == floor(last) in [0, res), by truncation: std::floor is a call into libm
        // on the x86-64 baseline, six a triangle (sort_top on the Dragon took 26 ms with it, 15
        // without, at 2 threads). Where first >= 0 and last < res truncation is the floor;
        // elsewhere the floor is negative or at least res, outside the range either way.
        const float first = (lo - margin) * res, last = (hi + margin) * res;
        inside &= first >= 0.0f && last < res && static_cast<uint32_t>(first) == static_cast<uint32_t>(last);
        cell[a] = inside ? static_cast<uint32_t>(first) : 0u;
      }
      code[i] = inside ? static_cast<uint32_t>(morton3(cell[0], cell[1], cell[2])) : kNone;
    }
  }, threads);
  const size_t cells = size_t{1} << (3 * top);
  s.top = top;
  s.offsets.assign(cells + 1, 0);
  for (uint32_t c : code)
    if (c != kNone) ++s.offsets[c + 1];
  for (size_t c = 0; c < cells; ++c) s.offsets[c + 1] += s.offsets[c];
  s.sorted.resize(s.offsets[cells]);
  std::vector<uint32_t> at(s.offsets.begin(), s.offsets.end() - 1), rest;
  for (size_t i = 0; i < root.size(); ++i) {
    if (code[i] == kNone) rest.push_back(root[i]);
    else s.sorted[at[code[i]]++] = root[i];  // in root order: ascending within a cell
  }
  root.swap(rest);
  return s;
}

}  // namespace

void subdivide(BuildTree& tree, uint32_t max_depth, uint32_t leaf_size, unsigned threads, bool progress, uint64_t budget, uint32_t sorted_levels) {
  // Nodes are split in pieces of at most kPiece triangles, so that the top levels, with a few
  // nodes of many triangles, keep every core busy too; a node's pieces are joined in order.
  constexpr size_t kPiece = 1 << 14;
  struct Piece {
    uint32_t split;  // index into to_split
    uint32_t begin, end;
  };
  std::vector<uint32_t> frontier = {0};
  const uint64_t triangles = tree.nodes[0].tris.size();
  uint64_t references = triangles;  // in the leaves so far, sorted ones included
  const auto start = std::chrono::steady_clock::now();
  // Room for the nodes a typical tree ends with (2 for every leaf_size triangles; the pages are
  // touched only as nodes come), so that the levels do not move the ones made before (12 ms
  // a level on the Dragon).
  tree.nodes.reserve(static_cast<size_t>(std::min<uint64_t>(16 * triangles / std::max(leaf_size, 1u) + 1024, uint64_t{1} << 28)));
  // The sorted levels end above max_depth, so that every node that reaches `top` is visited.
  const uint32_t top = max_depth > 2 ? std::min(sorted_levels, max_depth - 1) : 0;
  SortedTop sorted = top ? sort_top(tree, top, threads) : SortedTop{};
  auto count = [&](const BuildNode& n) { return n.tris.size() + sorted.count(n); };
  for (uint32_t level = 0; level < max_depth && !frontier.empty(); ++level) {
    std::vector<uint32_t> to_split, merged;
    for (uint32_t n : frontier) {
      const bool splits = count(tree.nodes[n]) > leaf_size;
      if (splits) to_split.push_back(n);
      if (sorted.top && (!splits || level == top)) merged.push_back(n);
    }
    // Leaves above `top`, and every node at it: their sorted triangles join their lists (those
    // at `top` go on from there as before, level by level).
    parallel_for(merged.size(), 64, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) sorted.merge_into(tree.nodes[merged[i]]);
    }, threads);
    if (level == top) sorted = SortedTop{};
    std::vector<Piece> pieces;
    std::vector<size_t> head_of(to_split.size());  // each split node's first piece
    for (size_t k = 0; k < to_split.size(); ++k) {
      const size_t size = tree.nodes[to_split[k]].tris.size();
      head_of[k] = pieces.size();
      for (size_t b = 0; b < size; b += kPiece)
        pieces.push_back({static_cast<uint32_t>(k), static_cast<uint32_t>(b), static_cast<uint32_t>(std::min(size, b + kPiece))});
      if (size == 0) pieces.push_back({static_cast<uint32_t>(k), 0, 0});  // a node of sorted triangles only
    }
    LargeArray<std::array<std::vector<uint32_t>, 8>> lists(pieces.size());
    // References grow as nodes split; each worker adds what it made, and the level stops as
    // soon as the estimate passes the budget (before the memory is really gone).
    std::atomic<uint64_t> grown{references};
    const size_t first_child = tree.nodes.size();
    const uint64_t nodes_after = first_child + 8 * to_split.size();
    parallel_for(pieces.size(), 4, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) {
        const BuildNode& node = tree.nodes[to_split[pieces[i].split]];
        tree.child_lists(node, std::span<const uint32_t>(node.tris).subspan(pieces[i].begin, pieces[i].end - pieces[i].begin), lists[i]);
        uint64_t added = 0;
        for (int c = 0; c < 8; ++c) added += lists[i][c].size();
        const uint64_t now = grown.fetch_add(added) + added;
        if (estimated_build_bytes(triangles, now, nodes_after) > budget)
          throw Error("the octree would need more than " + std::to_string(budget >> 20) + " MiB (--max-memory) at level " +
                      std::to_string(level + 1) + ": lower --max-depth or raise --leaf-size");
      }
    }, threads);
    // A node's first piece collects its other pieces' lists, in order.
    for (size_t i = 0; i < pieces.size(); ++i) {
      const size_t head = head_of[pieces[i].split];
      if (i == head) continue;
      for (int c = 0; c < 8; ++c) lists[head][c].insert(lists[head][c].end(), lists[i][c].begin(), lists[i][c].end());
      lists[i] = {};
    }
    // The split nodes' lists go, their children's stay (sorted triangles only move down).
    references = grown.load();
    for (uint32_t n : to_split) references -= tree.nodes[n].tris.size();
    tree.nodes.resize(nodes_after);
    parallel_for(to_split.size(), 256, [&](size_t begin, size_t end) {
      for (size_t k = begin; k < end; ++k) attach_children(tree, to_split[k], first_child + 8 * k, lists[head_of[k]]);
    }, threads);
    frontier.resize(8 * to_split.size());
    for (size_t i = 0; i < frontier.size(); ++i) frontier[i] = static_cast<uint32_t>(first_child + i);
    if (progress && isatty(2)) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::fprintf(stderr, "\r  subdivide: level %u, %zu nodes split, %.1f s   ", level + 1, to_split.size(), s);
    }
  }
  if (progress && isatty(2)) std::fprintf(stderr, "\n");
}

}  // namespace octrace
