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
OCTRACE_HD inline bool intersect_each(const RayShear& shear, const TriangleRun& run, const Ray& ray, Hit& best, Stats& stats) {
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
OCTRACE_HD inline bool intersect_leaf(const RayShear& shear, const TriangleRun& run, const Ray& ray, Hit& best, Stats& stats) {
  bool found = false;
#if OCTRACE_TRIANGLE_SIMD
  const uint32_t n = run.n;
  // Eight lanes while more than four are left (where the host has AVX-512), then four.
  for (uint32_t i = 0; i < n;) {
    const uint32_t left = n - i;
#if OCTRACE_TRIANGLE_LANES8
    const uint32_t k = left > 4 ? (left < 8 ? left : 8) : left;
    found |= k > 4 ? intersect_lanes<simd::TriangleLanes8>(shear, run, i, k, ray.tmin, ray.tmax, best)
                   : intersect_lanes<simd::TriangleLanes4>(shear, run, i, k, ray.tmin, ray.tmax, best);
#else
    const uint32_t k = left < 4 ? left : 4;
    found |= intersect_lanes<simd::TriangleLanes4>(shear, run, i, k, ray.tmin, ray.tmax, best);
#endif
    for (uint32_t j = 0; j < k; ++j) stats.tri();
    i += k;
    if (Q == Query::Any && found) return true;
  }
#else
  found = intersect_each<Q>(shear, run, ray, best, stats);
#endif
  return found;
}

}  // namespace octrace
