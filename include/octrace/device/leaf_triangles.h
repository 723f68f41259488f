// The triangles of one leaf (octree leaf or BVH leaf) against one ray: eight at a time with
// AVX-512, four with AVX2 (triangle_simd.h, bit-identical to the scalar test), one at a time
// elsewhere.
#pragma once
#include <cstdint>

#include "config.h"
#include "query.h"
#include "triangle.h"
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
  // As many lanes as the host has: a masked load costs the same for a short last group
  // (measured: eight-only beat eight-then-four by 2-5% once the runs were transposed).
  using Lanes = simd::WidestTriangleLanes;
  for (uint32_t i = 0; i < n; i += Lanes::kWidth) {
    const uint32_t k = n - i < Lanes::kWidth ? n - i : Lanes::kWidth;
    found |= intersect_lanes<Lanes>(shear, run, i, k, ray.tmin, ray.tmax, best);
    for (uint32_t j = 0; j < k; ++j) stats.tri();
    if (Q == Query::Any && found) return true;
  }
#else
  found = intersect_each<Q>(shear, run, ray, best, stats);
#endif
  return found;
}

}  // namespace octrace
