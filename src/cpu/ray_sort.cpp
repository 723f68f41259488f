#include "ray_sort.h"

#include <algorithm>
#include <cmath>

#include "octrace/device/octree_view.h"
#include "parallel.h"

namespace octrace {

namespace {

constexpr int kAxisBits = 9;                     // 3 x 9 Morton bits and the octant: a 30-bit key
constexpr int kDigitBits = 10, kDigits = 3;      // sorted in three passes of ten bits
constexpr uint32_t kAxisCells = 1u << kAxisBits;

/// The key of each ray in its high 32 bits, its index in the low: the origin's Morton code in
/// [lo, hi].
std::vector<uint64_t> keyed(const Ray* rays, size_t n, const float lo[3], const float hi[3]) {
  double scale[3];
  for (int a = 0; a < 3; ++a) scale[a] = hi[a] > lo[a] ? kAxisCells / (static_cast<double>(hi[a]) - lo[a]) : 0.0;
  std::vector<uint64_t> items(n);
  parallel_for(n, 1 << 16, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const Ray& r = rays[i];
      uint32_t q[3];
      bool finite = true;
      for (int a = 0; a < 3; ++a) {
        const double x = (static_cast<double>(r.org[a]) - lo[a]) * scale[a];
        finite &= std::isfinite(r.org[a]);
        q[a] = x > 0.0 ? static_cast<uint32_t>(std::min(x, kAxisCells - 1.0)) : 0u;  // NaN and below: 0
      }
      const uint32_t octant = (r.dir.x > 0.0f) | (r.dir.y > 0.0f) << 1 | (r.dir.z > 0.0f) << 2;
      const uint64_t key = finite ? morton3(q[0], q[1], q[2]) << 3 | octant : 0;
      items[i] = key << 32 | i;
    }
  });
  return items;
}

}  // namespace

void origin_bounds(const Ray* rays, size_t n, float lo[3], float hi[3]) {
  for (int a = 0; a < 3; ++a) lo[a] = INFINITY, hi[a] = -INFINITY;
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      if (std::isfinite(rays[i].org[a])) lo[a] = std::min(lo[a], rays[i].org[a]), hi[a] = std::max(hi[a], rays[i].org[a]);
}

std::vector<uint32_t> coherent_order(const Ray* rays, size_t n) {
  float lo[3], hi[3];
  origin_bounds(rays, n, lo, hi);
  return coherent_order(rays, n, lo, hi);
}

std::vector<uint32_t> coherent_order(const Ray* rays, size_t n, const float lo[3], const float hi[3]) {
  std::vector<uint64_t> items = keyed(rays, n, lo, hi), other(n);
  // Least significant digit first: each pass is stable, so ties keep the caller's order.
  for (int d = 0; d < kDigits; ++d) {
    const int shift = 32 + d * kDigitBits;
    auto digit = [shift](uint64_t x) { return (x >> shift) & ((1u << kDigitBits) - 1); };
    std::vector<size_t> start((1u << kDigitBits) + 1, 0);
    for (uint64_t x : items) ++start[digit(x) + 1];
    for (size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
    for (uint64_t x : items) other[start[digit(x)]++] = x;
    items.swap(other);
  }
  std::vector<uint32_t> order(n);
  for (size_t j = 0; j < n; ++j) order[j] = static_cast<uint32_t>(items[j]);
  return order;
}

bool trace_sorted_if_asked(const Ray* rays, Hit* hits, size_t n, RayStats* stats, const TraceOptions& options, const TraceAsGiven& trace) {
  if (!options.reorder || !worth_reordering(n)) return false;
  const std::vector<uint32_t> order = coherent_order(rays, n);
  std::vector<Ray> sorted(n);
  std::vector<Hit> found(n);
  std::vector<RayStats> counted(stats ? n : 0);
  std::vector<int32_t> skip(options.skip_prims ? n : 0);
  parallel_for(n, 1 << 16, [&](size_t begin, size_t end) {
    for (size_t j = begin; j < end; ++j) sorted[j] = rays[order[j]];
    if (options.skip_prims)
      for (size_t j = begin; j < end; ++j) skip[j] = options.skip_prims[order[j]];
  }, options.threads);
  TraceOptions as_given = options;
  as_given.reorder = false;
  if (options.skip_prims) as_given.skip_prims = skip.data();
  trace(sorted.data(), found.data(), n, stats ? counted.data() : nullptr, as_given);
  parallel_for(n, 1 << 16, [&](size_t begin, size_t end) {
    for (size_t j = begin; j < end; ++j) {
      hits[order[j]] = found[j];
      if (stats) stats[order[j]] = counted[j];
    }
  }, options.threads);
  return true;
}

}  // namespace octrace
