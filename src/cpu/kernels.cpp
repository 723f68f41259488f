// One instruction set's kernels (kernels.h). This file is compiled once per instruction set,
// with OCTRACE_ISA naming the namespace of that copy and OCTRACE_ISA_ENTRY the function that
// hands out its table; the instruction set itself comes from the compiler's flags (-march),
// which the headers read (__AVX2__, __AVX512F__: the lanes, the double lanes of the triangle
// test). Nothing here may be emitted under a name another copy also emits: everything is in
// the OCTRACE_ISA namespace, but the entry.
#include "kernels.h"

#include "host_leaf.h"
#include "octrace/device/brute_force.h"
#include "octrace/device/traverse_bvh.h"
#include "octrace/device/traverse_octree.h"
#include "start_lanes.h"
#include "tile_descent.h"
#include "walk_lanes.h"

#ifndef OCTRACE_ISA_ENTRY  // the library's own compilation: the baseline
#define OCTRACE_ISA_ENTRY base_kernels
#endif
#ifndef OCTRACE_ISA_NAME
#if defined(__x86_64__)
#define OCTRACE_ISA_NAME "x86-64"
#else
#define OCTRACE_ISA_NAME "portable"
#endif
#endif

namespace octrace {
OCTRACE_ISA_BEGIN

namespace {

template <Query Q>
void octree_range(const OctreeView& v, bool in_lanes, const Ray* rays, const int32_t* skip, Hit* hits, RayStats* stats,
                  size_t begin, size_t end) {
#if OCTRACE_WALK_LANES
  if (in_lanes) return trace_octree_lanes<Q, kWidestLanes>(v, rays, hits, stats, begin, end, skip);
#endif
  (void)in_lanes;
  if (stats) {
    for (size_t i = begin; i < end; ++i) {
      stats[i] = RayStats{};
      hits[i] = trace_octree<Q, RayStats, HostLeaf>(v, rays[i], stats[i], skip_of(skip, i));
    }
  } else {
    for (size_t i = begin; i < end; ++i) hits[i] = trace_octree<Q, HostLeaf>(v, rays[i], skip_of(skip, i));
  }
}

void octree_rays(const OctreeView& v, Query q, bool in_lanes, const Ray* rays, const int32_t* skip, Hit* hits, RayStats* stats,
            size_t begin, size_t end) {
  if (q == Query::Any) octree_range<Query::Any>(v, in_lanes, rays, skip, hits, stats, begin, end);
  else octree_range<Query::Closest>(v, in_lanes, rays, skip, hits, stats, begin, end);
}

void bvh_rays(const BvhView& v, Query q, const Ray* rays, const int32_t* skip, Hit* hits, RayStats* stats, size_t begin, size_t end) {
  for (size_t i = begin; i < end; ++i) {
    RayStats local;
    const int32_t s = skip_of(skip, i);
    hits[i] = q == Query::Any ? trace_bvh<Query::Any>(v, rays[i], local, s) : trace_bvh<Query::Closest>(v, rays[i], local, s);
    if (stats) stats[i] = local;
  }
}

void brute_force_rays(const Triangle* tris, uint32_t count, Query q, const Ray* rays, const int32_t* skip, Hit* hits, size_t begin,
                 size_t end) {
  for (size_t i = begin; i < end; ++i) {
    const int32_t s = skip_of(skip, i);
    hits[i] = q == Query::Any ? trace_brute_force<Query::Any>(tris, count, rays[i], s)
                              : trace_brute_force<Query::Closest>(tris, count, rays[i], s);
  }
}

#if OCTRACE_WALK_LANES
void octree_tile_rays(const OctreeView& v, Query q, const Ray* rays, const int32_t* skip, Hit* hits, RayStats* stats, size_t begin, size_t end) {
  if (q == Query::Any) trace_octree_tiles<Query::Any, kWidestLanes>(v, rays, hits, stats, begin, end, skip);
  else trace_octree_tiles<Query::Closest, kWidestLanes>(v, rays, hits, stats, begin, end, skip);
}
void lanes_start(const OctreeView& v, const Ray* rays, uint32_t n, WalkRay* out, uint32_t& locate_guess) {
  start_walk_lanes<kWidestLanes>(v, rays, n, out, locate_guess);
}
uint32_t lanes_filter(const Ray& ray, const TriangleRun& run, uint32_t first, uint32_t n, float limit) {
  const RayShear s = make_shear(ray);
  if (n <= kFilterGroup) return filter_lanes(s, ray, TriangleBlock(run, first, n), limit);
  const TriangleBlock a(run, first, kFilterGroup), b(run, first + kFilterGroup, n - kFilterGroup);
#if OCTRACE_LANES16
  return filter_pair(s, ray, a, b, limit);  // what intersect_blocks asks of an any-hit ray's block pairs
#else
  return filter_lanes(s, ray, a, limit) | filter_lanes(s, ray, b, limit) << kFilterGroup;
#endif
}
constexpr Kernels kKernels{OCTRACE_ISA_NAME, kWidestLanes, octree_rays, octree_tile_rays, bvh_rays, brute_force_rays, lanes_start, lanes_filter};
#else
constexpr Kernels kKernels{OCTRACE_ISA_NAME, 0, octree_rays, nullptr, bvh_rays, brute_force_rays, nullptr, nullptr};
#endif

}  // namespace

OCTRACE_ISA_END

const Kernels& OCTRACE_ISA_ENTRY() { return kKernels; }

}  // namespace octrace
