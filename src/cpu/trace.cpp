// CPU drivers: the same trace_octree() the GPU will call, over chunks of rays per thread, in
// the kernels of this CPU's instruction set (kernels.h).
#include "trace.h"

#include "coherence.h"
#include "kernels.h"
#include "parallel.h"
#include "ray_sort.h"

namespace octrace {

namespace {
constexpr size_t kGrain = 1024;  // rays per chunk: small enough to balance, large enough to amortize
}  // namespace

void trace(const Octree& octree, const Ray* rays, Hit* hits, size_t count, const TraceOptions& options, RayStats* stats) {
  if (trace_sorted_if_asked(rays, hits, count, stats, options,
                            [&](const Ray* r, Hit* h, size_t n, RayStats* s, const TraceOptions& o) { trace(octree, r, h, n, o, s); }))
    return;
  const OctreeView v = octree.view();
  const Kernels& k = kernels();
  const bool lanes = octree.cells().size() < (size_t{1} << 31);  // the lanes gather cells by signed 32-bit index
  parallel_for(count, kGrain, [&](size_t begin, size_t end) {
    // Each chunk its own way: a batch may mix a camera's rays with others.
    if (lanes && k.octree_tiles && worth_descending(rays + begin, end - begin, v.root_size))
      return k.octree_tiles(v, options.query, rays, options.skip_prims, hits, stats, begin, end);
    k.octree(v, options.query, lanes, rays, options.skip_prims, hits, stats, begin, end);
  }, options.threads);
}

void trace_brute_force(const Mesh& mesh, const Ray* rays, Hit* hits, size_t count, const TraceOptions& options) {
  const std::vector<Triangle> tris = mesh.triangles();
  const auto n = static_cast<uint32_t>(tris.size());
  const Kernels& k = kernels();
  parallel_for(count, 64, [&](size_t begin, size_t end) {
    k.brute_force(tris.data(), n, options.query, rays, options.skip_prims, hits, begin, end);
  }, options.threads);
}

}  // namespace octrace
