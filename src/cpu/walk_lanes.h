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
OCTRACE_ISA_BEGIN

/// The lanes of this compilation's instruction set: sixteen with AVX-512, else eight.
#if OCTRACE_LANES16
constexpr int kWidestLanes = 16;
#else
constexpr int kWidestLanes = 8;
#endif

/// hits[i] for rays[i], i in [begin, end), as trace_octree<Q>() gives them, walked `Width`
/// (kWidestLanes) rays at a time; when `stats` is not null, stats[i] as the one-ray walk counts
/// them. `skip`, when not null, names per ray a triangle it ignores (Nearest::skip). The octree's
/// cells must be addressable by gathers: fewer than 2^31 words.
template <Query Q, int Width>
void trace_octree_lanes(const OctreeView& v, const Ray* rays, Hit* hits, RayStats* stats, size_t begin, size_t end,
                        const int32_t* skip = nullptr);

OCTRACE_ISA_END
}  // namespace octrace

#else
#define OCTRACE_WALK_LANES 0
#endif
