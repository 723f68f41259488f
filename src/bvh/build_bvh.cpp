// Binned SAH: at each node, triangles are binned by centroid into 16 bins along each axis and
// the plane of least surface-area cost splits them (Wald 2007). Subtrees are built in parallel.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <future>

#include "../cpu/clock.h"
#include "../cpu/parallel.h"
#include "octrace/bvh.h"
#include "../scene/leaf_blocks.h"
#include "octrace/error.h"

namespace octrace {

namespace {

constexpr int kBins = 16;
constexpr int kMedianDepth = 32;  // below this depth, split by count: the depth stays under 64

struct Box {
  float lo[3] = {kInf, kInf, kInf}, hi[3] = {-kInf, -kInf, -kInf};
  void grow(const Box& b) {
    for (int a = 0; a < 3; ++a) { lo[a] = std::min(lo[a], b.lo[a]); hi[a] = std::max(hi[a], b.hi[a]); }
  }
  void grow(const float p[3]) {
    for (int a = 0; a < 3; ++a) { lo[a] = std::min(lo[a], p[a]); hi[a] = std::max(hi[a], p[a]); }
  }
  /// In double: at coordinates near 1e30 a float area overflows to inf and every cost ties.
  double area() const {
    const double dx = double(hi[0]) - lo[0], dy = double(hi[1]) - lo[1], dz = double(hi[2]) - lo[2];
    return dx < 0 ? 0.0 : 2.0 * (dx * dy + dy * dz + dz * dx);
  }
};

/// The bin of a centroid coordinate, clamped, and 0 for NaN (never an index out of range).
int bin_of(float x, float lo, float scale) {
  const float f = (x - lo) * scale;
  return f > 0.0f ? (f < static_cast<float>(kBins) ? static_cast<int>(f) : kBins - 1) : 0;
}

struct Prim {
  Box box;
  float center[3];
  uint32_t index;
};

struct Node {
  Box box;
  uint32_t left = 0, right = 0;  // children (inner) ...
  uint32_t begin = 0, count = 0;  // ... or a leaf's range of prims
};

class Builder {
 public:
  Builder(std::vector<Prim>& prims, const BvhOptions& o) : prims_(prims), o_(o), nodes_(2 * std::max<size_t>(prims.size(), 1)) {}

  uint32_t build(uint32_t begin, uint32_t end, int depth) {
    const uint32_t id = next_++;
    Node& node = nodes_[id];
    Box centers;  // of the prims' centroids: the bins span it
    for (uint32_t i = begin; i < end; ++i) {
      node.box.grow(prims_[i].box);
      centers.grow(prims_[i].center);
    }
    const uint32_t n = end - begin;
    uint32_t mid = begin;
    if (n > 1 && !split(begin, end, depth, node.box, centers, mid)) mid = begin;
    if (mid == begin) {
      node.begin = begin;
      node.count = n;
      return id;
    }
    // Large subtrees on other threads while this one builds the other half.
    if (n > 20000 && depth < 6) {
      auto left = std::async(std::launch::async, [&] { return build(begin, mid, depth + 1); });
      const uint32_t right = build(mid, end, depth + 1);
      nodes_[id].left = left.get();
      nodes_[id].right = right;
    } else {
      const uint32_t left = build(begin, mid, depth + 1);
      nodes_[id].left = left;
      nodes_[id].right = build(mid, end, depth + 1);
    }
    return id;
  }

  const std::vector<Node>& nodes() const { return nodes_; }
  uint32_t node_count() const { return next_; }

 private:
  /// Partitions [begin, end) at `mid`; false makes a leaf.
  bool split(uint32_t begin, uint32_t end, int depth, const Box& bounds, const Box& centers, uint32_t& mid) {
    const uint32_t n = end - begin;
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (centers.hi[a] - centers.lo[a] > centers.hi[axis] - centers.lo[axis]) axis = a;
    const float extent = centers.hi[axis] - centers.lo[axis];
    if (!(extent > 0.0f)) return false;  // identical centroids: nothing can separate them
    auto by_count = [&] {
      std::nth_element(prims_.begin() + begin, prims_.begin() + begin + n / 2, prims_.begin() + end,
                       [axis](const Prim& a, const Prim& b) { return a.center[axis] < b.center[axis]; });
      mid = begin + n / 2;
      return true;
    };
    if (depth >= kMedianDepth) return n > o_.max_leaf_size ? by_count() : false;

    // The three axes' bins in one pass over the prims (a pass an axis read them three times).
    Box bins[3][kBins];
    uint32_t counts[3][kBins] = {};
    float lows[3], scales[3];
    for (int a = 0; a < 3; ++a) {
      const float ext = centers.hi[a] - centers.lo[a];
      lows[a] = centers.lo[a];
      scales[a] = ext > 0.0f ? kBins / ext : 0.0f;
    }
    for (uint32_t i = begin; i < end; ++i)
      for (int a = 0; a < 3; ++a) {
        const int b = bin_of(prims_[i].center[a], lows[a], scales[a]);
        bins[a][b].grow(prims_[i].box);
        ++counts[a][b];
      }
    double best_cost = 1e308;
    int best_axis = -1, best_split = 0;
    float best_lo = 0, best_scale = 0;
    for (int a = 0; a < 3; ++a) {
      const float lo = lows[a], scale = scales[a];
      if (!(centers.hi[a] - lo > 0.0f)) continue;
      double right_area[kBins];
      uint32_t right_count[kBins];
      Box acc;
      uint32_t c = 0;
      for (int b = kBins - 1; b > 0; --b) {
        acc.grow(bins[a][b]);
        c += counts[a][b];
        right_area[b] = acc.area();
        right_count[b] = c;
      }
      acc = Box{};
      c = 0;
      for (int b = 0; b < kBins - 1; ++b) {
        acc.grow(bins[a][b]);
        c += counts[a][b];
        const double cost = acc.area() * c + right_area[b + 1] * right_count[b + 1];
        if (c > 0 && right_count[b + 1] > 0 && cost < best_cost) {
          best_cost = cost;
          best_axis = a;
          best_split = b + 1;
          best_lo = lo;
          best_scale = scale;
        }
      }
    }
    const double leaf_cost = static_cast<double>(n) * bounds.area();
    const double split_cost = o_.traversal_cost * bounds.area() + best_cost;
    if (best_axis < 0) return n > o_.max_leaf_size ? by_count() : false;
    if (split_cost >= leaf_cost && n <= o_.max_leaf_size) return false;
    auto it = std::partition(prims_.begin() + begin, prims_.begin() + end, [&](const Prim& p) {
      return bin_of(p.center[best_axis], best_lo, best_scale) < best_split;
    });
    mid = static_cast<uint32_t>(it - prims_.begin());
    if (mid == begin || mid == end) return n > o_.max_leaf_size ? by_count() : false;
    return true;
  }

  std::vector<Prim>& prims_;
  const BvhOptions& o_;
  std::vector<Node> nodes_;
  std::atomic<uint32_t> next_{0};
};

}  // namespace

Bvh build_bvh(const Mesh& mesh, const BvhOptions& options) {
  const auto t0 = Clock::now();
  if (mesh.triangle_count() > 0x7FFFFFFFull) throw Error(mesh.name + ": more than 2^31 triangles");
  Bvh bvh;
  bvh.source_triangles = static_cast<uint32_t>(mesh.triangle_count());
  std::vector<Triangle> world(mesh.triangle_count());
  std::vector<Prim> prims;
  for (uint32_t i = 0; i < world.size(); ++i) {
    for (int k = 0; k < 3; ++k)
      if (mesh.indices[3 * i + k] >= mesh.vertex_count()) throw Error(mesh.name + ": triangle " + std::to_string(i) + " uses a vertex out of range");
    world[i] = mesh.triangle(i);
    const Triangle& t = world[i];
    if (!is_finite(t.v0) || !is_finite(t.v1) || !is_finite(t.v2)) continue;  // never hit, as in the octree
    Prim p;
    for (const Vec3& v : {t.v0, t.v1, t.v2}) {
      const float q[3] = {v.x, v.y, v.z};
      p.box.grow(q);
    }
    for (int a = 0; a < 3; ++a) p.center[a] = 0.5f * (p.box.lo[a] + p.box.hi[a]);
    p.index = i;
    prims.push_back(p);
  }
  if (prims.empty()) {  // nothing to hit: no nodes, and the traversal answers miss at once
    bvh.build_ms = ms_since(t0);
    return bvh;
  }
  Builder builder(prims, options);
  const uint32_t root = builder.build(0, static_cast<uint32_t>(prims.size()), 0);
  const auto& nodes = builder.nodes();
  // Boxes are widened by 2^-20 of the scene's extent (and at least one float step) so that
  // they hold every point the triangle test accepts: edges are inclusive by 1e-7 in barycentric
  // terms, up to 3e-7 of a triangle's extent outside it, and a direction's zero component is
  // tilted by 2^-60 per unit of travel (vec.h), which behind the origin (tmin < 0) leaves a
  // flat box whose plane holds the ray. Unpadded, the BVH missed edge-touching hits of a
  // grid-aligned mesh that the brute force returns.
  const Box& all = nodes[root].box;
  float pad = 0.0f;
  for (int a = 0; a < 3; ++a) pad = std::max(pad, (all.hi[a] - all.lo[a]) * 9.5367432e-7f);
  auto widen = [pad](float x, float toward) { return std::nextafter(toward < 0 ? x - pad : x + pad, toward); };
  auto is_leaf = [&](uint32_t n) { return nodes[n].count > 0; };

  // Aila-Laine layout: inner nodes only, each holding its children's boxes, depth first.
  std::vector<uint32_t> inner_id(builder.node_count(), 0), order;
  for (std::vector<uint32_t> stack = {root}; !stack.empty();) {
    const uint32_t n = stack.back();
    stack.pop_back();
    if (is_leaf(n) && n != root) continue;
    inner_id[n] = static_cast<uint32_t>(order.size());
    order.push_back(n);
    if (!is_leaf(n)) {
      stack.push_back(nodes[n].right);
      stack.push_back(nodes[n].left);
    }
  }
  VertexNumbering scratch(mesh.vertex_count());
  std::vector<uint32_t> blocks, tris;  // the leaves' triangle blocks (triangle_run.h), in leaf order
  bvh.nodes.resize(order.size());
  auto set_child = [&](BvhNode& out, int slot, uint32_t n) {
    const Node& c = nodes[n];
    for (int a = 0; a < 3; ++a) {
      out.lo[slot][a] = widen(c.box.lo[a], -kInf);
      out.hi[slot][a] = widen(c.box.hi[a], kInf);
    }
    if (is_leaf(n)) {
      if (blocks.size() >= 0xFFFFFFFFull) throw Error(mesh.name + ": too many triangles for the BVH's 32-bit leaf offsets");
      out.child[slot] = static_cast<uint32_t>(blocks.size());
      out.count[slot] = c.count;
      tris.clear();
      for (uint32_t i = 0; i < c.count; ++i) tris.push_back(prims[c.begin + i].index);
      const LeafBlock block(mesh, tris.data(), c.count, scratch);
      blocks.resize(blocks.size() + block.words());
      block.write(blocks.data() + out.child[slot]);
    } else {
      out.child[slot] = inner_id[n];
      out.count[slot] = 0;
    }
  };
  for (size_t k = 0; k < order.size(); ++k) {
    const uint32_t n = order[k];
    BvhNode& out = bvh.nodes[k];
    if (is_leaf(n)) {  // the whole scene is one leaf: both slots name it (a tiny scene only)
      set_child(out, 0, n);
      out.child[1] = out.child[0];
      out.count[1] = out.count[0];
      for (int a = 0; a < 3; ++a) {
        out.lo[1][a] = out.lo[0][a];
        out.hi[1][a] = out.hi[0][a];
      }
    } else {
      set_child(out, 0, nodes[n].left);
      set_child(out, 1, nodes[n].right);
    }
  }
  blocks.push_back(0);  // the pad word of triangle_run.h
  bvh.triangles.assign(blocks.begin(), blocks.end());
  bvh.build_ms = ms_since(t0);
  return bvh;
}

}  // namespace octrace
