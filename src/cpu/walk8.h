// Eight rays walking the octree side by side in AVX2 lanes (host only).
//
// The one-ray walk (device/traverse_octree.h) is a chain of dependent steps: load the record,
// load the box, three Plücker signs, a table, the neighbor's address, the next record. On a CPU
// that chain, not arithmetic, sets the pace (docs/results.md). Eight independent rays in the
// lanes of one register run eight chains at once, and the branch-free step of the paper (§4.2)
// is exactly what lanes need: every lane does the same operations, only the table entries
// differ. A lane whose ray is done takes the next ray of the chunk at once, so lanes stay busy.
//
// Each lane performs the IEEE operations of leaf_exit() and next_leaf() in the same order, and
// its triangles are tested by the same intersect_leaf(), so every answer is bit-identical to
// trace_octree()'s (tested ray by ray in tests/property/walk8_test.cpp).
#pragma once

#include <cstddef>

#if !defined(__CUDACC__) && defined(__AVX2__)

#include "octrace/device/traverse_octree.h"

#define OCTRACE_WALK8 1

namespace octrace {

/// Whether walk8 can address this octree: gathers take signed 32-bit word indices.
inline bool walk8_supports(size_t cell_words) { return cell_words < (size_t{1} << 31); }

/// hits[i] for rays[i], i in [begin, end), as trace_octree<Q>() gives them; when `stats` is not
/// null, stats[i] as the one-ray walk counts them.
template <Query Q>
void trace_octree_walk8(const OctreeView& v, const Ray* rays, Hit* hits, RayStats* stats, size_t begin, size_t end);

extern template void trace_octree_walk8<Query::Closest>(const OctreeView&, const Ray*, Hit*, RayStats*, size_t, size_t);
extern template void trace_octree_walk8<Query::Any>(const OctreeView&, const Ray*, Hit*, RayStats*, size_t, size_t);

}  // namespace octrace

#else
#define OCTRACE_WALK8 0
namespace octrace {
inline bool walk8_supports(size_t) { return false; }  // no lanes on this host
}  // namespace octrace
#endif
