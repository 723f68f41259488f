// CPU drivers: the same trace_octree() the GPU will call, over chunks of rays per thread, in
// the kernels of this CPU's instruction set (kernels.h).
#include "trace.h"

#include <algorithm>
#include <vector>

#include "coherence.h"
#include "kernels.h"
#include "parallel.h"
#include "ray_sort.h"

namespace octrace {

namespace {
constexpr size_t kGrain = 1024;  // rays per chunk: small enough to balance, large enough to amortize

/// One chunk, rays[begin, end), its own way: descending in tiles where they are narrow
/// (coherence.h), walking otherwise. A batch may mix a camera's rays with others.
void trace_chunk(const OctreeView& v, const Kernels& k, bool lanes, Query q, const Ray* rays, const int32_t* skip, Hit* hits,
                 RayStats* stats, size_t begin, size_t end) {
  if (lanes && k.octree_tiles && worth_descending(rays + begin, end - begin, v.root_size))
    return k.octree_tiles(v, q, rays, skip, hits, stats, begin, end);
  k.octree(v, q, lanes, rays, skip, hits, stats, begin, end);
}

/// A grid's rays (ray_grid.h) a chunk of its tiled order at a time: gathered into the worker's
/// scratch, descending in their tiles, their answers put back where they came from. The grid's
/// tiles were judged once (grid_worth_tiling), so its chunks are not judged again: asking
/// worth_descending of each cost 2-3% of `octrace trace` on a camera's 6.3M rays (built-in
/// scene, one thread, this session's docs/results.md).
void trace_tiled(const OctreeView& v, const Kernels& k, const RayGrid& grid, const Ray* rays, Hit* hits, size_t count,
                 const TraceOptions& options, RayStats* stats) {
  struct Scratch {
    std::vector<size_t> from;
    std::vector<Ray> rays;
    std::vector<int32_t> skip;
    std::vector<Hit> hits;
    std::vector<RayStats> stats;
  };
  std::vector<Scratch> scratch(worker_count(count, kGrain, options.threads));
  parallel_for_workers(count, kGrain, [&](size_t from, size_t to, unsigned worker) {
    Scratch& s = scratch[worker];
    for (size_t begin = from; begin < to; begin += kGrain) {  // (one worker is given the whole batch at once)
      const size_t n = std::min(to - begin, kGrain);
      s.from.resize(n), s.rays.resize(n), s.hits.resize(n);
      s.skip.resize(options.skip_prims ? n : 0), s.stats.resize(stats ? n : 0);
      tiled_indices(grid, begin, n, s.from.data());
      for (size_t j = 0; j < n; ++j) {
        s.rays[j] = rays[s.from[j]];
        if (options.skip_prims) s.skip[j] = options.skip_prims[s.from[j]];
      }
      k.octree_tiles(v, options.query, s.rays.data(), options.skip_prims ? s.skip.data() : nullptr, s.hits.data(),
                     stats ? s.stats.data() : nullptr, 0, n);
      for (size_t j = 0; j < n; ++j) {
        hits[s.from[j]] = s.hits[j];
        if (stats) stats[s.from[j]] = s.stats[j];
      }
    }
  }, options.threads);
}

/// rays[0, count) in the order given, or, where `may_sort` and sorted they would descend and
/// as given not (worth_sorting), sorted: trace_sorted_if_asked, whose sorted batch comes back
/// here with `may_sort` false.
void trace_batch(const Octree& octree, const Ray* rays, Hit* hits, size_t count, const TraceOptions& options, RayStats* stats,
                 bool may_sort) {
  const OctreeView v = octree.view();
  const Kernels& k = kernels();
  const bool lanes = octree.cells().size() < (size_t{1} << 31);  // the lanes gather cells by signed 32-bit index
  if (lanes && k.octree_tiles) {
    const RayGrid grid = grid_worth_tiling(rays, count, v.root_size);
    if (grid.width) return trace_tiled(v, k, grid, rays, hits, count, options, stats);
    if (may_sort && worth_sorting(rays, count, v.root_size)) {
      TraceOptions sorted = options;
      sorted.reorder = true;
      trace_sorted_if_asked(rays, hits, count, stats, sorted,
                            [&](const Ray* r, Hit* h, size_t n, RayStats* s, const TraceOptions& o) { trace_batch(octree, r, h, n, o, s, false); });
      return;
    }
  }
  parallel_for(count, kGrain, [&](size_t begin, size_t end) {
    trace_chunk(v, k, lanes, options.query, rays, options.skip_prims, hits, stats, begin, end);
  }, options.threads);
}
}  // namespace

void trace(const Octree& octree, const Ray* rays, Hit* hits, size_t count, const TraceOptions& options, RayStats* stats) {
  if (trace_sorted_if_asked(rays, hits, count, stats, options, [&](const Ray* r, Hit* h, size_t n, RayStats* s, const TraceOptions& o) {
        trace_batch(octree, r, h, n, o, s, false);
      }))
    return;
  trace_batch(octree, rays, hits, count, options, stats, true);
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
