// CPU drivers: the same trace_octree() the GPU will call, over chunks of rays per thread.
#include "trace.h"

#include "octrace/device/brute_force.h"
#include "host_leaf.h"
#include "parallel.h"
#include "ray_sort.h"
#include "walk_lanes.h"

namespace octrace {

namespace {
constexpr size_t kGrain = 1024;  // rays per chunk: small enough to balance, large enough to amortize

template <Query Q>
void trace_chunk(const OctreeView& v, bool lanes, const Ray* rays, const int32_t* skip, Hit* hits, RayStats* stats, size_t begin, size_t end) {
#if OCTRACE_WALK_LANES
  if (lanes) return trace_octree_lanes<Q, kWidestLanes>(v, rays, hits, stats, begin, end, skip);
#endif
  (void)lanes;
  if (stats) {
    for (size_t i = begin; i < end; ++i) {
      stats[i] = RayStats{};
      hits[i] = trace_octree<Q, RayStats, HostLeaf>(v, rays[i], stats[i], skip_of(skip, i));
    }
  } else {
    for (size_t i = begin; i < end; ++i) hits[i] = trace_octree<Q, HostLeaf>(v, rays[i], skip_of(skip, i));
  }
}
}  // namespace

void trace(const Octree& octree, const Ray* rays, Hit* hits, size_t count, const TraceOptions& options, RayStats* stats) {
  if (trace_sorted_if_asked(rays, hits, count, stats, options,
                            [&](const Ray* r, Hit* h, size_t n, RayStats* s, const TraceOptions& o) { trace(octree, r, h, n, o, s); }))
    return;
  const OctreeView v = octree.view();
  const bool lanes = walk_lanes_supports(octree.cells().size());
  parallel_for(count, kGrain, [&](size_t begin, size_t end) {
    if (options.query == Query::Any) trace_chunk<Query::Any>(v, lanes, rays, options.skip_prims, hits, stats, begin, end);
    else trace_chunk<Query::Closest>(v, lanes, rays, options.skip_prims, hits, stats, begin, end);
  }, options.threads);
}

void trace_brute_force(const Mesh& mesh, const Ray* rays, Hit* hits, size_t count, const TraceOptions& options) {
  const std::vector<Triangle> tris = mesh.triangles();
  const auto n = static_cast<uint32_t>(tris.size());
  parallel_for(count, 64, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const int32_t skip = skip_of(options.skip_prims, i);
      hits[i] = options.query == Query::Any ? octrace::trace_brute_force<Query::Any>(tris.data(), n, rays[i], skip)
                                            : octrace::trace_brute_force<Query::Closest>(tris.data(), n, rays[i], skip);
    }
  }, options.threads);
}

}  // namespace octrace
