// The baseline BVH as its traversal sees it: Aila & Laine 2009 ("Understanding the Efficiency
// of Ray Traversal on GPUs") layout, one 64-byte node holding the boxes of both children.
#pragma once
#include <cstdint>

#include "config.h"
#include "triangle.h"
#include "triangle_run.h"

namespace octrace {

/// Both children of an inner node. A child with count > 0 is a leaf: triangles
/// [child, child + count) of the BVH's triangle array; count == 0: an inner node index.
struct BvhNode {
  float lo[2][3];
  float hi[2][3];
  uint32_t child[2];
  uint32_t count[2];
};
static_assert(sizeof(BvhNode) == 64, "Aila-Laine node: two child boxes in one cache line");

struct BvhView {
  const BvhNode* nodes = nullptr;
  /// Each leaf's triangle block, as the octree stores its leaves' (triangle_run.h). Aila & Laine
  /// use 48-byte Woop unit-triangle transforms, but that test is not watertight and would give
  /// other answers; every backend here shares one test so that their hits are bit-identical.
  const uint32_t* triangles = nullptr;
  uint32_t node_count = 0;
};

}  // namespace octrace
