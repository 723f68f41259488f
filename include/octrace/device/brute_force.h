// Reference answer: every triangle tested, with the same watertight test and tie rule as the
// structures, so any difference is the structure's fault.
#pragma once
#include <cstdint>

#include "query.h"
#include "triangle.h"

namespace octrace {

template <Query Q = Query::Closest>
OCTRACE_HD Hit trace_brute_force(const Triangle* tris, uint32_t count, const Ray& ray) {
  Hit best;
  if (!is_valid(ray)) return best;
  const RayShear shear = make_shear(ray);
  for (uint32_t i = 0; i < count; ++i)
    if (intersect(shear, tris[i], ray.tmin, ray.tmax, best) && Q == Query::Any) return best;
  return best;
}

}  // namespace octrace
