// What a trace asks for, and optional per-ray counters, shared by every traversal.
#pragma once
#include <cstdint>

#include "config.h"

namespace octrace {

enum class Query {
  Closest,  ///< nearest hit in [tmin, tmax] under the shared tie rule
  Any,      ///< some hit in [tmin, tmax] (occlusion), returned as soon as one is found
};

/// Counters that compile to nothing when not wanted.
struct NoStats {
  OCTRACE_HD void cell() {}
  OCTRACE_HD void tri() {}
};
struct RayStats {
  uint32_t cells = 0;  ///< leaves (or BVH nodes) visited
  uint32_t tris = 0;   ///< ray/triangle tests
  OCTRACE_HD void cell() { ++cells; }
  OCTRACE_HD void tri() { ++tris; }
};

}  // namespace octrace
