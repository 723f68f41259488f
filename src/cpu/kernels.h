// The host's traversal kernels, compiled once per instruction set and chosen at run time, so
// that one binary runs on any x86-64 and at full speed on each (issue 13, item 6; Embree
// chooses its kernels the same way). kernels.cpp is compiled for the x86-64 baseline (the
// library's own compilation), for AVX2 (x86-64-v3) and for AVX-512 (x86-64-v4); each copy
// fills one table below with functions of its own instruction set, in its own namespace
// (OCTRACE_ISA, device/config.h). Everything else is compiled once, for the baseline, and
// calls the kernels through the table that kernels() returns.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "octrace/device/bvh_view.h"
#include "octrace/device/octree_view.h"
#include "octrace/device/query.h"
#include "octrace/device/ray.h"
#include "octrace/device/traverse_octree.h"

namespace octrace {

/// One instruction set's kernels. Each answers exactly as the others (every operation is the
/// same IEEE operation in the same order), only faster or slower: tests compare them ray by ray.
struct Kernels {
  const char* name;  ///< "x86-64", "avx2", "avx512", or "native" (built with OCTRACE_NATIVE)
  int lanes;         ///< rays the octree walk runs side by side: 8, 16, or 0 (one at a time)
  /// hits[i] for rays[i], i in [begin, end): the octree walked in lanes when `in_lanes` and the
  /// set has lanes, else ray by ray. stats[i] when `stats` is not null; skip[i] when `skip` is
  /// not null (TraceOptions::skip_prims).
  void (*octree)(const OctreeView& v, Query q, bool in_lanes, const Ray* rays, const int32_t* skip, Hit* hits,
                 RayStats* stats, size_t begin, size_t end);
  /// The same, the rays descending the octree's hierarchy a register at a time (tile_descent.h):
  /// for rays in tiles from one viewpoint, where it is faster; the same answers. Null in a set
  /// without lanes.
  void (*octree_tiles)(const OctreeView& v, Query q, const Ray* rays, const int32_t* skip, Hit* hits, RayStats* stats,
                       size_t begin, size_t end);
  /// The same over the baseline BVH.
  void (*bvh)(const BvhView& v, Query q, const Ray* rays, const int32_t* skip, Hit* hits, RayStats* stats, size_t begin,
              size_t end);
  /// The same against every one of `count` triangles: the reference answers.
  void (*brute_force)(const Triangle* tris, uint32_t count, Query q, const Ray* rays, const int32_t* skip, Hit* hits,
                      size_t begin, size_t end);
  /// For the tests, null in a set without lanes: out[l] = start_walk(v, rays[l]) for
  /// l < n <= lanes, computed in lanes (locate_guess as detail::locate_leaf takes it)...
  void (*start_lanes)(const OctreeView& v, const Ray* rays, uint32_t n, WalkRay* out, uint32_t& locate_guess);
  /// ... and the float filter's verdicts in lanes for references [first, first + n) of `run`,
  /// n <= 16 (two blocks of eight, in one register where the set has sixteen lanes), and the window [ray.tmin, limit]: bit i set where reference first + i may be hit
  /// (triangle_filter.h).
  uint32_t (*filter)(const Ray& ray, const TriangleRun& run, uint32_t first, uint32_t n, float limit);
};

/// The sets compiled into this binary (kernels.cpp, one per instruction set).
const Kernels& base_kernels();
#if defined(OCTRACE_HAVE_ISA_KERNELS)
const Kernels& avx2_kernels();
const Kernels& avx512_kernels();
#endif

/// The sets this binary holds and this CPU runs, widest first.
std::vector<const Kernels*> runnable_kernels();

/// The set traces use: the widest this CPU runs, or the one the environment variable
/// OCTRACE_ISA names ("x86-64", "avx2", "avx512": to compare them, or to rule one out).
/// Throws octrace::Error when OCTRACE_ISA names a set this binary or this CPU lacks.
const Kernels& kernels();

}  // namespace octrace
