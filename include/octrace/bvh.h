// The baseline BVH: binned SAH build (Wald 2007, "On fast Construction of SAH-based Bounding
// Volume Hierarchies"), laid out as Aila & Laine 2009.
#pragma once
#include <cstdint>
#include <vector>

#include "device/bvh_view.h"
#include "large_array.h"
#include "mesh.h"

namespace octrace {

struct BvhOptions {
  uint32_t max_leaf_size = 8;  ///< a leaf never holds more (unless its triangles are identical)
  float traversal_cost = 1.0f;  ///< SAH cost of a node visit, in triangle tests
  unsigned threads = 0;         ///< 0: every core
};

struct Bvh {
  LargeArray<BvhNode> nodes;
  LargeArray<uint32_t> triangles;  ///< each leaf's triangle block (triangle_run.h)
  uint32_t source_triangles = 0;
  double build_ms = 0;
  BvhView view() const { return {nodes.data(), triangles.data(), static_cast<uint32_t>(nodes.size())}; }
};

Bvh build_bvh(const Mesh& mesh, const BvhOptions& options = {});

}  // namespace octrace
