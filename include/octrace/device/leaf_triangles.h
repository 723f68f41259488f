// The triangles of one leaf (octree leaf or BVH leaf) against one ray, one at a time as the
// device tests them: first the float filter (triangle_filter.h), then the exact double test
// for a triangle it could not rule out. The filter rules out only triangles the double test
// rejects, so the answers are the double test's. (The host tests eight at a time in lanes:
// intersect_leaf, src/cpu/triangle_lanes.h, with the same answers.)
#pragma once
#include <cstdint>

#include "config.h"
#include "query.h"
#include "triangle.h"
#include "triangle_filter.h"
#include "triangle_run.h"

namespace octrace {
OCTRACE_ISA_BEGIN

/// Tests the run's triangles one at a time; true when `best` changed (for any-hit: as soon as
/// a hit is found).
template <Query Q, class Stats>
OCTRACE_HD inline bool intersect_each(const RayShear& shear, const TriangleRun& run, const Ray& ray, Nearest& best, Stats& stats) {
  bool found = false;
  float limit = ray.tmax;
  for (uint32_t i = 0; i < run.n; ++i) {
    stats.tri();
    if (i % kFilterGroup == 0) limit = filter_limit(ray, best);  // as the host's lanes take them
    if (static_cast<int32_t>(run.prim(i)) == best.skip) continue;  // the ray's own surface: no test (Nearest::skip)
    if (surely_rejected(shear, ray, run, i, limit)) continue;
    stats.exact_test();
    found |= intersect(shear, run[i], ray.tmin, ray.tmax, best);
    if (Q == Query::Any && found) return true;
  }
  return found;
}

OCTRACE_ISA_END
}  // namespace octrace
