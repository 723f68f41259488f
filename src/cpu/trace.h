// Tracing batches of rays on the CPU, over every core: what the octree backend runs
// (Accelerator::trace and Scene are the public ways to trace; the tests call these to see the
// walk's own answers).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "octrace/backend.h"
#include "octrace/device/query.h"
#include "octrace/device/ray.h"
#include "octrace/octree.h"

namespace octrace {

/// hits[i] = the answer for rays[i]. When `stats` is not null, stats[i] receives the leaves
/// visited and triangles tested by ray i. Arrays are the caller's (a binding can pass NumPy
/// buffers straight through).
void trace(const Octree& octree, const Ray* rays, Hit* hits, size_t count, const TraceOptions& options = {},
           RayStats* stats = nullptr);

/// Every hit of every ray: those of ray i are hits[first[i]] .. hits[first[i + 1] - 1].
struct AllHits {
  std::vector<uint64_t> first;  ///< count + 1 entries
  std::vector<Hit> hits;
};
/// Every triangle each ray meets in [tmin, tmax], once each, nearest first (ties by triangle
/// index): what counting and listing intersections (scene.h) ask. The octree is walked to the
/// ray's end, every hit of every leaf kept.
AllHits trace_all_hits(const Octree& octree, const Ray* rays, size_t count, const TraceOptions& options = {});

/// The reference answers: every triangle of `mesh` tested for every ray.
void trace_brute_force(const Mesh& mesh, const Ray* rays, Hit* hits, size_t count, const TraceOptions& options = {});

}  // namespace octrace
