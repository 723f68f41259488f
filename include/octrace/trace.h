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
  /// Sort the rays by origin and direction before tracing them (the answers come back in the
  /// caller's order): for large batches in no coherent order, which then run up to 1.9x as
  /// fast, the sort included (docs/results.md). Rays already in a coherent order (a camera's,
  /// or secondary rays in their pixels' order) gain nothing and pay for the sort (20-40 ms a
  /// million rays). Batches under 4096 rays are traced as given.
  bool reorder = false;
};

/// hits[i] = the answer for rays[i]. When `stats` is not null, stats[i] receives the leaves
/// visited and triangles tested by ray i. Arrays are the caller's (a binding can pass NumPy
/// buffers straight through).
void trace(const Octree& octree, const Ray* rays, Hit* hits, size_t count, const TraceOptions& options = {},
           RayStats* stats = nullptr);

/// The reference answers: every triangle of `mesh` tested for every ray.
void trace_brute_force(const Mesh& mesh, const Ray* rays, Hit* hits, size_t count, const TraceOptions& options = {});

}  // namespace octrace
