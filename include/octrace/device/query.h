// What a trace asks for, and optional per-ray counters, shared by every traversal.
#pragma once
#include <cstdint>

#include "config.h"

namespace octrace {

enum class Query {
  Closest,  ///< nearest hit in [tmin, tmax] under the shared tie rule
  Any,      ///< some hit in [tmin, tmax] (occlusion), returned as soon as one is found
};

struct RayStats {
  uint32_t cells = 0;  ///< leaves (or BVH nodes) visited
  uint32_t tris = 0;   ///< ray/triangle tests
  uint32_t exact = 0;  ///< of them, those the float filter could not rule out: the double test decided
  OCTRACE_HD_INLINE void cell() { ++cells; }
  OCTRACE_HD_INLINE void tri() { ++tris; }
  OCTRACE_HD_INLINE void exact_test() { ++exact; }
};

OCTRACE_ISA_BEGIN
/// Counters that compile to nothing when not wanted.
struct NoStats {
  OCTRACE_HD void cell() {}
  OCTRACE_HD void tri() {}
  OCTRACE_HD void exact_test() {}
};
OCTRACE_ISA_END

}  // namespace octrace
