// Rays walking the octree side by side, one per SIMD lane (host only): eight in AVX2, sixteen
// in AVX-512.
//
// The one-ray walk (device/traverse_octree.h) is a chain of dependent steps: load the record,
// load the box, three Plücker signs, a table, the neighbor's address, the next record. On a CPU
// that chain, not arithmetic, sets the pace (docs/results.md). Independent rays in the lanes of
// one register run their chains at once, and the branch-free step of the paper (§4.2) is
// exactly what lanes need: every lane does the same operations, only the table entries differ.
// A lane whose ray is done takes the next ray of the chunk at once, so lanes stay busy.
//
// Each lane performs the IEEE operations of leaf_exit(), leaf_misses_slab() and next_leaf() in
// the same order, and its triangles are tested by the same intersect_leaf(), so every answer
// is bit-identical to trace_octree()'s (tested ray by ray, at each width, in tests/property/walk_lanes_test.cpp).
#pragma once

#include <cstddef>

#if !defined(__CUDACC__) && defined(__AVX2__)

#include "lane_ops.h"
#include "octrace/device/traverse_octree.h"

#define OCTRACE_WALK_LANES 1

namespace octrace {

/// Whether the lanes can address this octree: gathers take signed 32-bit word indices.
inline bool walk_lanes_supports(size_t cell_words) { return cell_words < (size_t{1} << 31); }

/// The widths this host runs; the widest is what trace() uses.
#if OCTRACE_LANES16
constexpr int kWidestLanes = 16;
#else
constexpr int kWidestLanes = 8;
#endif

/// hits[i] for rays[i], i in [begin, end), as trace_octree<Q>() gives them, walked `Width`
/// rays at a time (8, or 16 where kWidestLanes is 16); when `stats` is not null, stats[i] as
/// the one-ray walk counts them. `skip`, when not null, names per ray a triangle it ignores
/// (Nearest::skip).
template <Query Q, int Width>
void trace_octree_lanes(const OctreeView& v, const Ray* rays, Hit* hits, RayStats* stats, size_t begin, size_t end,
                        const int32_t* skip = nullptr);

}  // namespace octrace

#else
#define OCTRACE_WALK_LANES 0
namespace octrace {
inline bool walk_lanes_supports(size_t) { return false; }  // no lanes on this host
}  // namespace octrace
#endif
