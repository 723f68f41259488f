// start_walk() for a register of rays at once (host only): eight in AVX2 lanes, sixteen in
// AVX-512.
//
// Setting a ray up for the walk (clip to the root and to the scene's bounds, the cube-map
// entry, §4.1) costs ten divisions and several unpredictable branches per ray: measured, a
// quarter of the lane walk's time when it ran ray by ray (docs/results.md). In lanes the
// divisions are shared and the branches become selects. Every lane performs start_walk's IEEE
// operations in its order, so each WalkRay is bit-identical to start_walk's (tested).
#pragma once

#if !defined(__CUDACC__) && defined(__AVX2__)
#include <cstdint>

#include "lane_ops.h"
#include "octrace/device/traverse_octree.h"

namespace octrace {
OCTRACE_ISA_BEGIN

/// out[l] = start_walk(v, rays[l]) for l < n (n <= Width; Width 8, or 16 where the host has
/// AVX-512). `locate_guess`: the leaf index the last ray from inside started in, kept by the
/// caller from batch to batch (detail::locate_leaf: a guess that cannot change the answer).
template <int Width>
void start_walk_lanes(const OctreeView& v, const Ray* rays, uint32_t n, WalkRay* out, uint32_t& locate_guess);

OCTRACE_ISA_END
}  // namespace octrace

#endif
