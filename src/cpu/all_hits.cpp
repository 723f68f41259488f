// Every hit along each ray: the one-ray walk (trace_octree) with a leaf policy that keeps every
// hit instead of the nearest. It never reports a hit to the walk, so the walk's stop distance
// stays the ray's end and every leaf the ray crosses is tested.
#include <algorithm>

#include "host_leaf.h"
#include "trace.h"
#include "parallel.h"

namespace octrace {

namespace {

struct Found {
  double t;
  Hit hit;
};

/// The walk's per-ray counters, which the leaf policy below receives: here the hits found.
struct HitList {
  std::vector<Found>* found;
  void cell() {}
  void tri() {}
  void exact_test() {}
};

struct EveryHitLeaf {
  static LeafExit exit(const WalkRay& w, const LeafBox& box, float tau_stop) { return HostLeaf::exit(w, box, tau_stop); }
  template <Query, class Stats>
  static bool triangles(const RayShear& s, const TriangleRun& run, const Ray& ray, Nearest&, Stats& list) {
    for (uint32_t i = 0; i < run.n; ++i) {
      if (surely_rejected(s, ray, run, i, ray.tmax)) continue;
      Nearest one;
      if (intersect(s, run[i], ray.tmin, ray.tmax, one)) list.found->push_back({one.t, one.hit});
    }
    return false;  // the walk goes on to the ray's end
  }
};

/// Nearest first under the shared tie rule; a triangle referenced by several leaves gives the
/// same double t in each, so its copies end up side by side.
void sort_unique(std::vector<Found>& f) {
  std::sort(f.begin(), f.end(), [](const Found& a, const Found& b) {
    return a.t < b.t || (a.t == b.t && a.hit.prim < b.hit.prim);
  });
  f.erase(std::unique(f.begin(), f.end(), [](const Found& a, const Found& b) { return a.hit.prim == b.hit.prim; }), f.end());
}

}  // namespace

AllHits trace_all_hits(const Octree& octree, const Ray* rays, size_t count, const TraceOptions& options) {
  const OctreeView v = octree.view();
  constexpr size_t kChunk = 4096;
  std::vector<std::vector<Hit>> chunks((count + kChunk - 1) / kChunk);
  std::vector<uint32_t> counts(count);
  parallel_for(chunks.size(), 1, [&](size_t begin, size_t end) {
    std::vector<Found> found;
    HitList list{&found};
    for (size_t c = begin; c < end; ++c) {
      for (size_t i = c * kChunk; i < std::min(count, (c + 1) * kChunk); ++i) {
        found.clear();
        trace_octree<Query::Closest, HitList, EveryHitLeaf>(v, rays[i], list);
        sort_unique(found);
        counts[i] = static_cast<uint32_t>(found.size());
        for (const Found& f : found) chunks[c].push_back(f.hit);
      }
    }
  }, options.threads);
  AllHits all;
  all.first.resize(count + 1);
  for (size_t i = 0; i < count; ++i) all.first[i + 1] = all.first[i] + counts[i];
  all.hits.reserve(all.first[count]);
  for (const std::vector<Hit>& c : chunks) all.hits.insert(all.hits.end(), c.begin(), c.end());
  return all;
}

}  // namespace octrace
