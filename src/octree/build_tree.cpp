#include "build_tree.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <bit>
#include <cmath>
#include <limits>
#include <unistd.h>

#include "../cpu/parallel.h"
#include "octrace/error.h"

namespace octrace {

Corners triangle_corners(const Mesh& mesh, unsigned threads) {
  const size_t n = mesh.triangle_count();
  Corners corners(n);
  std::atomic<size_t> bad{n};  // the first triangle with an index out of range
  parallel_for(n, 1 << 16, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      bool in_range = true;
      for (int k = 0; k < 3; ++k) in_range &= mesh.indices[3 * i + k] < mesh.vertex_count();
      if (!in_range) {
        size_t was = bad.load();
        while (i < was && !bad.compare_exchange_weak(was, i)) {
        }
        continue;
      }
      for (int k = 0; k < 3; ++k) {
        const Vec3 v = mesh.vertex(mesh.indices[3 * i + k]);
        for (int a = 0; a < 3; ++a) corners[i][3 * k + a] = v[a];
      }
    }
  }, threads);
  if (const size_t i = bad.load(); i < n)
    for (int k = 0; k < 3; ++k)
      if (mesh.indices[3 * i + k] >= mesh.vertex_count())
        throw Error(mesh.name + ": triangle " + std::to_string(i) + " uses vertex " + std::to_string(mesh.indices[3 * i + k]) + " of " +
                    std::to_string(mesh.vertex_count()));
  return corners;
}

BuildTree::BuildTree(Corners corners, Vec3 root_lo, float root_size, const std::vector<uint8_t>& valid)
    : root_lo_(root_lo), root_size_(root_size), corners_(std::move(corners)) {
  nodes.emplace_back();
  std::vector<uint32_t>& root = nodes[0].tris;
  root.reserve(static_cast<size_t>(std::count(valid.begin(), valid.end(), uint8_t{1})));  // one allocation instead of twenty
  for (uint32_t i = 0; i < valid.size(); ++i)
    if (valid[i]) root.push_back(i);
}

TriangleD BuildTree::local(uint32_t i) const {
  const std::array<float, 9>& c = corners_[i];
  TriangleD d;
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) d.v[k][a] = (static_cast<double>(c[3 * k + a]) - root_lo_[a]) / root_size_;
  return d;
}

double BuildTree::local_offset(int a, float v, double center) const {
  return (static_cast<double>(v) - root_lo_[a]) / root_size_ - center;
}

float BuildTree::last_at_most(int a, double center, double bound) const {
  constexpr float kUp = std::numeric_limits<float>::infinity();
  float v = static_cast<float>(root_lo_[a] + (center + bound) * root_size_);  // within an ulp or two
  while (local_offset(a, v, center) > bound) v = std::nextafter(v, -kUp);
  while (local_offset(a, std::nextafter(v, kUp), center) <= bound) v = std::nextafter(v, kUp);
  return v;
}

float BuildTree::first_at_least(int a, double center, double bound) const {
  constexpr float kUp = std::numeric_limits<float>::infinity();
  float v = static_cast<float>(root_lo_[a] + (center + bound) * root_size_);
  while (local_offset(a, v, center) < bound) v = std::nextafter(v, kUp);
  while (local_offset(a, std::nextafter(v, -kUp), center) >= bound) v = std::nextafter(v, -kUp);
  return v;
}

namespace {
constexpr size_t kCornersAhead = 8;  // triangles whose corners child_lists fetches ahead
}  // namespace

OCTRACE_AVX2_CLONES void BuildTree::child_lists(const BuildNode& parent, std::span<const uint32_t> tris, std::array<std::vector<uint32_t>, 8>& lists) const {
  const double size = 1.0 / static_cast<double>(1ull << (parent.level + 1));
  const uint32_t cell[3] = {parent.x, parent.y, parent.z};
  const double split[3] = {(2.0 * cell[0] + 1) * size, (2.0 * cell[1] + 1) * size, (2.0 * cell[2] + 1) * size};
  const double half = 0.5 * size + kOverlapPad;
  // The box axes, decided on the triangle's bounding box: a child's padded slab on axis a is met
  // when the box's low end, in the local frame and minus the child's center, is at most `half`
  // and its high end at least -half; the box lies within it when its low end is at least -half
  // and its high end at most `half`. Each side of those tests is a monotonic function of the
  // float coordinate (a subtraction and a division, each rounded), so it holds exactly for the
  // floats up to (or from) one threshold: found once per child slab, they let every triangle be
  // decided on its float corners as the double arithmetic decides it, without converting them.
  float upper[3][2], lower[3][2];
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side) {
      const double center = (2.0 * cell[a] + side + 0.5) * size;
      upper[a][side] = last_at_most(a, center, half);
      lower[a][side] = first_at_least(a, center, -half);
    }
  // The children on each side of each axis, as bit masks over the Morton child order.
  constexpr uint8_t kSide[3][2] = {{0x55, 0xAA}, {0x33, 0xCC}, {0x0F, 0xF0}};
  // Each triangle's children are found first and the lists written after, at their final sizes:
  // no list grows (and copies itself) as it fills.
  thread_local std::vector<uint8_t> children;
  children.resize(tris.size());
  uint32_t count[8] = {};
  for (size_t i = 0; i < tris.size(); ++i) {
    // The corners of a cell's triangles lie all over the array: fetched ahead, their cache
    // misses overlap (a quarter of the subdivision's time otherwise).
    if (i + kCornersAhead < tris.size()) __builtin_prefetch(corners_[tris[i + kCornersAhead]].data());
    const uint32_t t = tris[i];
    const std::array<float, 9>& c = corners_[t];
    // `met` holds the children whose slab the bounding box meets on every axis, `beyond[a]`
    // those whose slab on axis a it does not lie within.
    unsigned met = 0xFF, beyond[3];
    for (int a = 0; a < 3; ++a) {
      const float lo = std::min({c[a], c[3 + a], c[6 + a]}), hi = std::max({c[a], c[3 + a], c[6 + a]});
      unsigned meets = 0;
      beyond[a] = 0;
      // In arithmetic on the comparisons' bits: GCC made branches of `&&` here, which
      // mispredicted on a triangle in five (half the subdivision's mispredictions).
      auto all = [](bool x) { return 0u - static_cast<unsigned>(x); };  // ~0u or 0u
      for (int side = 0; side < 2; ++side) {
        meets |= kSide[a][side] & all((lo <= upper[a][side]) & (hi >= lower[a][side]));
        beyond[a] |= kSide[a][side] & ~all((lo >= lower[a][side]) & (hi <= upper[a][side]));
      }
      met &= meets;
    }
    // A triangle that meets a child's slab on one axis and lies within its slabs on the other
    // two overlaps it (it is connected: some point of it is in the first slab, and every point
    // is in the other two). Only children beyond its slabs on two or three axes need the other
    // 10 axes.
    const unsigned doubtful = met & ((beyond[0] & beyond[1]) | (beyond[0] & beyond[2]) | (beyond[1] & beyond[2]));
    unsigned overlapped = met & ~doubtful;
    if (doubtful) {
      // A child whose closed cell holds a vertex overlaps the triangle, and the separating axes
      // would say so: a pad of room separates the cell from its padded box on every axis, far
      // above their rounding (design.md). 63% of the Dragon's doubtful children; where that
      // leaves none, the axes are not set up at all.
      const TriangleD tri = local(t);
      unsigned holding = 0;
      for (int k = 0; k < 3; ++k) {
        unsigned inside = 1, child = 0;
        for (int a = 0; a < 3; ++a) {
          const double w = tri.v[k][a] - split[a];  // as ChildSeparation forms it
          inside &= static_cast<unsigned>(std::fabs(w) <= size);
          child |= static_cast<unsigned>(w >= 0.0) << a;
        }
        holding |= inside << child;
      }
      overlapped |= doubtful & holding;
      if (const unsigned left = doubtful & ~holding) {
        const ChildSeparation axes(tri, split, half);
        for (unsigned d = left; d; d &= d - 1)
          if (!axes.separated(std::countr_zero(d), 0.5 * size)) overlapped |= 1u << std::countr_zero(d);
      }
    }
    children[i] = static_cast<uint8_t>(overlapped);
    for (int k = 0; k < 8; ++k) count[k] += (overlapped >> k) & 1;
  }
  uint32_t* out[8];
  for (int k = 0; k < 8; ++k) {
    const size_t had = lists[k].size();
    lists[k].resize(had + count[k]);
    out[k] = lists[k].data() + had;
  }
  for (size_t i = 0; i < tris.size(); ++i)
    for (unsigned m = children[i]; m; m &= m - 1) *out[std::countr_zero(m)]++ = tris[i];
}

void attach_children(BuildTree& tree, uint32_t node, size_t first, std::array<std::vector<uint32_t>, 8>& lists) {
  BuildNode& parent = tree.nodes[node];
  parent.first_child = static_cast<int64_t>(first);
  std::vector<uint32_t>().swap(parent.tris);
  for (uint32_t c = 0; c < 8; ++c) {
    BuildNode& child = tree.nodes[first + c];
    child.x = 2 * parent.x + (c & 1);
    child.y = 2 * parent.y + ((c >> 1) & 1);
    child.z = 2 * parent.z + ((c >> 2) & 1);
    child.level = parent.level + 1;
    child.parent = node;
    child.tris = std::move(lists[c]);
  }
}

void BuildTree::split(uint32_t node) {
  OCTRACE_CHECK(nodes[node].leaf() && !corners_.empty());  // not after release_corners()
  std::array<std::vector<uint32_t>, 8> lists;
  child_lists(nodes[node], nodes[node].tris, lists);
  const size_t first = nodes.size();
  nodes.resize(first + 8);
  attach_children(*this, node, first, lists);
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

// A child's rope is its sibling where the face is inside the parent; else it is found from the
// parent's rope in one step: that node itself if it is a leaf (or none), or its child across
// from this one. Parents come before their children in `nodes`, so one pass in order makes
// them all, without a search through the tree.
Ropes BuildTree::ropes() const {
  Ropes rope(nodes.size());
  rope[0].fill(kNoNode);
  for (uint32_t p = 0; p < nodes.size(); ++p) {
    const BuildNode& parent = nodes[p];
    if (parent.leaf()) continue;
    const auto first = static_cast<uint32_t>(parent.first_child);
    for (uint32_t c = 0; c < 8; ++c)
      for (int face = 0; face < 6; ++face) {
        const uint32_t a = face >> 1, bit = 1u << a;
        const bool high = c & bit, towards_high = face & 1;
        uint32_t r;
        if (high != towards_high) r = first + (c ^ bit);  // the sibling across
        else if (rope[p][face] == kNoNode || nodes[rope[p][face]].leaf()) r = rope[p][face];
        else r = static_cast<uint32_t>(nodes[rope[p][face]].first_child) + (c ^ bit);
        rope[first + c][face] = r;
      }
  }
  return rope;
}

void balance(BuildTree& tree, uint32_t max_step, unsigned threads) {
  // In rounds: every leaf of `work` looks, on all cores, for face neighbors more than max_step
  // levels coarser (the tree is only read); those are split, one by one, and their children and
  // the finer leaves that asked are the next round's work (a split neighbor's child may still be
  // too coarse). Only leaves the constraint forces are split, so the result is the least
  // balanced refinement, whatever the order: the same tree as splitting one leaf at a time.
  std::vector<uint32_t> work;
  for (uint32_t n = 0; n < tree.nodes.size(); ++n)
    if (tree.nodes[n].leaf()) work.push_back(n);
  constexpr size_t kGrain = 4096;
  // The first round, over every leaf, reads the neighbors from the ropes (the same nodes
  // descend_from finds, in one pass over the tree); the later ones, over the few leaves made
  // or asked since, search.
  Ropes rope = tree.ropes();
  while (!work.empty()) {
    std::vector<std::vector<std::pair<uint32_t, uint32_t>>> found((work.size() + kGrain - 1) / kGrain);  // (coarse, fine)
    parallel_for(work.size(), kGrain, [&](size_t begin, size_t end) {
      auto& out = found[begin / kGrain];
      for (size_t i = begin; i < end; ++i) {
        const uint32_t n = work[i];
        const BuildNode& node = tree.nodes[n];
        if (!node.leaf() || node.level < max_step + 1) continue;
        const uint32_t c[3] = {node.x, node.y, node.z}, last = (1u << node.level) - 1u;
        for (int face = 0; face < 6; ++face) {
          const int a = face >> 1;
          if ((face & 1) ? c[a] == last : c[a] == 0) continue;
          uint32_t q[3] = {c[0], c[1], c[2]};
          q[a] = (face & 1) ? q[a] + 1 : q[a] - 1;
          const uint32_t m = n < rope.size() ? rope[n][face] : tree.descend_from(n, node.level, q[0], q[1], q[2]);
          if (tree.nodes[m].leaf() && tree.nodes[m].level + max_step < node.level) out.emplace_back(m, n);
        }
      }
    }, threads);
    std::vector<uint32_t> next;
    for (const auto& part : found)
      for (const auto& [coarse, fine] : part) {
        if (tree.nodes[coarse].leaf()) {
          tree.split(coarse);
          const auto first = static_cast<uint32_t>(tree.nodes[coarse].first_child);
          for (uint32_t k = 0; k < 8; ++k) next.push_back(first + k);
        }
        next.push_back(fine);
      }
    work.swap(next);
    Ropes().swap(rope);
  }
}

uint64_t count_leaves(const BuildTree& tree) {
  uint64_t n = 0;
  for (const auto& node : tree.nodes) n += node.leaf();
  return n;
}

}  // namespace octrace
