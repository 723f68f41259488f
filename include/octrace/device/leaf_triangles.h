// The triangles of one leaf (octree leaf or BVH leaf) against one ray: first the float filter
// (triangle_filter.h), eight triangles at a time on the host, then the exact double test for
// those it could not rule out: eight at a time with AVX-512, four with AVX2 (triangle_simd.h,
// bit-identical to the scalar test), one at a time elsewhere. The filter rules out only
// triangles the double test rejects, so the answers are the double test's.
#pragma once
#include <cstdint>

#include "config.h"
#include "query.h"
#include "triangle.h"
#include "triangle_filter.h"
#include "triangle_run.h"
#include "triangle_simd.h"

namespace octrace {

/// Tests the run's triangles one at a time; true when `best` changed (for any-hit: as soon as
/// a hit is found).
template <Query Q, class Stats>
OCTRACE_HD inline bool intersect_each(const RayShear& shear, const TriangleRun& run, const Ray& ray, Nearest& best, Stats& stats) {
  bool found = false;
  for (uint32_t i = 0; i < run.n; ++i) {
    stats.tri();
    if (surely_missed(shear, ray, run, i)) continue;
    stats.exact_test();
    found |= intersect(shear, run[i], ray.tmin, ray.tmax, best);
    if (Q == Query::Any && found) return true;
  }
  return found;
}

/// Tests the run's triangles in lanes where the host has them; true when `best` changed (for
/// any-hit: as soon as a hit is found).
template <Query Q, class Stats>
OCTRACE_HD inline bool intersect_leaf(const RayShear& shear, const TriangleRun& run, const Ray& ray, Nearest& best, Stats& stats) {
  bool found = false;
#if OCTRACE_TRIANGLE_SIMD
  const uint32_t n = run.n;
  // Eight triangles through the filter, then each group of the double lanes that holds one it
  // did not rule out. The double test of a whole group gives the same answer as of its
  // survivors alone: it rejects the others too.
  using Lanes = simd::WidestTriangleLanes;
  constexpr uint32_t kFilter = simd::vfloat8::kWidth;
  for (uint32_t i = 0; i < n; i += kFilter) {
    const uint32_t k = n - i < kFilter ? n - i : kFilter;
    const uint32_t maybe = filter_lanes(shear, ray, run, i, k);
    for (uint32_t j = 0; j < k; ++j) stats.tri();
    for (uint32_t m = maybe; m; m &= m - 1) stats.exact_test();
    for (uint32_t h = 0; h < k; h += Lanes::kWidth) {
      if (!((maybe >> h) & ((1u << Lanes::kWidth) - 1u))) continue;
      found |= intersect_lanes<Lanes>(shear, run, i + h, k - h < Lanes::kWidth ? k - h : Lanes::kWidth, ray.tmin, ray.tmax, best);
      if (Q == Query::Any && found) return true;
    }
  }
#else
  found = intersect_each<Q>(shear, run, ray, best, stats);
#endif
  return found;
}

}  // namespace octrace
