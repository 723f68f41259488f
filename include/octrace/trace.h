// Tracing batches of rays on the CPU, over every core.
#pragma once
#include <cstddef>

#include "device/query.h"
#include "device/ray.h"
#include "octree.h"

namespace octrace {

struct TraceOptions {
  Query query = Query::Closest;
  unsigned threads = 0;  ///< 0: every core
};

/// hits[i] = the answer for rays[i]. When `stats` is not null, stats[i] receives the leaves
/// visited and triangles tested by ray i. Arrays are the caller's (a binding can pass NumPy
/// buffers straight through).
void trace(const Octree& octree, const Ray* rays, Hit* hits, size_t count, const TraceOptions& options = {},
           RayStats* stats = nullptr);

/// The reference answers: every triangle of `mesh` tested for every ray.
void trace_brute_force(const Mesh& mesh, const Ray* rays, Hit* hits, size_t count, const TraceOptions& options = {});

}  // namespace octrace
