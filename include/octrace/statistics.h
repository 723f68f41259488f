// What `octrace info` reports: the structure's shape and memory (paper Tables 1 and 4).
#pragma once
#include <cstdint>
#include <vector>

#include "octree.h"

namespace octrace {

struct OctreeStatistics {
  uint64_t leaves = 0, empty_leaves = 0;
  std::vector<uint64_t> leaves_per_depth;       ///< index = depth
  uint64_t references = 0;                       ///< triangle references (triangles in leaf order)
  double tris_per_leaf = 0, tris_per_full_leaf = 0;
  uint32_t max_tris_per_leaf = 0;
  std::vector<uint64_t> tris_per_leaf_histogram;  ///< buckets 0,1,2,...,15, 16+
  double neighbors_per_leaf = 0;
  std::vector<uint64_t> neighbors_histogram;     ///< leaves by total neighbor count, 0..24
  uint64_t sixteen_faces = 0;                    ///< leaf faces with 16 neighbors (4:1)
  double references_per_triangle = 0;            ///< over the triangles that were placed
  /// The leaves' triangle blocks (device/triangle_run.h): vertices kept, and leaves that keep
  /// three per reference (no vertex shared, or more than 1024).
  uint64_t block_vertices = 0, wide_leaves = 0;
  uint64_t cells_bytes = 0, tris_bytes = 0, cube_map_bytes = 0;  ///< the boxes and slabs are in the cells
  /// Derived at build or load, not stored in files. The locator is what finds a ray's first
  /// leaf besides the cube map: Morton keys, record addresses, coarse table, bounds map.
  /// The hierarchy: the inner cubes a camera's rays descend (HierarchyNode).
  uint64_t locator_bytes = 0, hierarchy_bytes = 0;
  uint64_t total_bytes() const {
    return cells_bytes + tris_bytes + cube_map_bytes + locator_bytes + hierarchy_bytes;
  }
};

OctreeStatistics compute_statistics(const Octree& octree);

}  // namespace octrace
