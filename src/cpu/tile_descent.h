// Coherent rays descending the octree's hierarchy together (host only): the 64 rays of a tile
// (kTileRays, in several registers of lanes) enter each cube of the subdivision at once, front
// to back, each register tested against the cube by its own frustum (the eight side by side),
// and each ray tests a leaf's triangles only where its own stretch through the leaf meets its
// slab.
//
// The leaf-to-leaf walk (walk_lanes.h) gives every ray its own chain of steps through the empty
// leaves before the surface, each a record that misses the cache: for a primary ray 6.5-8.6 of
// its 8.5-11 steps (docs/results.md). Rays of one tile cross the same cubes, so here one load
// of a cube and one test of it serve the whole tile, the empty space below a cube is skipped
// whole (the hierarchy holds no cube without triangles), and a lane skips a leaf once its
// nearest hit lies before it. Each lane's answer is the one-ray walk's (tested ray by ray): the nearest hit
// among the triangles of every leaf whose padded box and slab its line meets, under the shared
// tie rule, which does not depend on the order in which leaves are tested.
#pragma once

#include <cstddef>

#if !defined(__CUDACC__) && defined(__AVX2__)

#include "lane_ops.h"
#include "octrace/device/traverse_octree.h"

#define OCTRACE_TILE_DESCENT 1

namespace octrace {
OCTRACE_ISA_BEGIN

/// hits[i] for rays[i], i in [begin, end), as trace_octree<Q>() gives them; rays taken kTileRays
/// at a time in their order (consecutive rays should be neighbours: a tile's, coherence.h says
/// when they are), a tile of several octants descending once per octant. Rays that cannot
/// descend (an origin far from the root, an extreme direction, invalid) take the one-ray walk.
/// `stats` as in trace_octree_lanes, counting the leaves a lane enters.
template <Query Q, int Width>
void trace_octree_tiles(const OctreeView& v, const Ray* rays, Hit* hits, RayStats* stats, size_t begin, size_t end,
                        const int32_t* skip = nullptr);

OCTRACE_ISA_END
}  // namespace octrace

#else
#define OCTRACE_TILE_DESCENT 0
#endif
