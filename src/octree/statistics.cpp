#include "octrace/statistics.h"

#include <algorithm>
#include <cmath>

namespace octrace {

OctreeStatistics compute_statistics(const Octree& o) {
  OctreeStatistics s;
  s.leaves = o.leaf_count();
  s.leaves_per_depth.assign(o.key_level() + 1, 0);
  s.tris_per_leaf_histogram.assign(17, 0);
  s.neighbors_histogram.assign(25, 0);
  uint64_t neighbors = 0;
  for (uint32_t k = 0; k < o.leaf_count(); ++k) {
    const uint32_t* rec = o.cells().data() + o.leaf_cells()[k];
    const uint32_t n = rec[cell::kTriCount];
    const auto depth = static_cast<size_t>(cell::level_of(rec[cell::kNeighborCounts]));
    ++s.leaves_per_depth[std::min(depth, s.leaves_per_depth.size() - 1)];
    s.empty_leaves += n == 0;
    if (n > 0) {
      const uint32_t header = o.triangles()[rec[cell::kTriOffset]];
      s.block_vertices += header & ~leaf_block::kWideLeaf;
      s.wide_leaves += (header & leaf_block::kWideLeaf) != 0;
    }
    s.max_tris_per_leaf = std::max(s.max_tris_per_leaf, n);
    ++s.tris_per_leaf_histogram[std::min<uint32_t>(n, 16)];
    const uint32_t nb = cell::total_neighbors(rec[cell::kNeighborCounts]);
    for (int f = 0; f < 6; ++f) s.sixteen_faces += cell::neighbor_count(rec[cell::kNeighborCounts], f) == 16;
    neighbors += nb;
    ++s.neighbors_histogram[std::min<uint32_t>(nb, 24)];
  }
  s.references = o.references();
  s.tris_per_leaf = s.leaves ? static_cast<double>(s.references) / s.leaves : 0;
  s.tris_per_full_leaf = s.leaves > s.empty_leaves ? static_cast<double>(s.references) / (s.leaves - s.empty_leaves) : 0;
  s.neighbors_per_leaf = s.leaves ? static_cast<double>(neighbors) / s.leaves : 0;
  const uint64_t placed = o.source_triangles() - o.stats().skipped_triangles;
  s.references_per_triangle = placed ? static_cast<double>(s.references) / placed : 0;
  s.cells_bytes = o.cells().size() * sizeof(uint32_t);
  s.tris_bytes = o.triangles().size() * sizeof(uint32_t);
  s.cube_map_bytes = o.cube_map().size() * sizeof(uint32_t);
  s.locator_bytes = o.leaf_keys().size() * sizeof(uint64_t) + o.leaf_cells().size() * sizeof(uint32_t) + o.locate_table().size() * sizeof(uint32_t) +
                    o.bounds_map().size() * sizeof(uint32_t);
  s.hierarchy_bytes = o.hierarchy().size() * sizeof(HierarchyNode);
  return s;
}

}  // namespace octrace
