// Reference answer: every triangle tested, with the same watertight test and tie rule as the
// structures, so any difference is the structure's fault.
#pragma once
#include <cstdint>

#include "query.h"
#include "triangle.h"

namespace octrace {
OCTRACE_ISA_BEGIN

template <Query Q = Query::Closest>
OCTRACE_HD Hit trace_brute_force(const Triangle* tris, uint32_t count, const Ray& ray, int32_t skip = kNoSkip) {
  Nearest best;
  best.skip = skip;
  if (!is_valid(ray)) return best.hit;
  const RayShear shear = make_shear(ray);
  for (uint32_t i = 0; i < count; ++i)
    if (intersect(shear, tris[i], ray.tmin, ray.tmax, best) && Q == Query::Any) return best.hit;
  return best.hit;
}

OCTRACE_ISA_END
}  // namespace octrace
