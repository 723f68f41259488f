// Batches of rays in no coherent order (a shuffled wavefront, rays gathered from many sources)
// walk faster sorted: consecutive rays then start near each other and head alike, so they meet
// the same leaves and triangles in the cache and the same branches (issue 13, item 3; ray
// sorting as in Embree's stream mode and Pharr et al. 1997, "Rendering complex scenes with
// memory-coherent ray tracing"). Measured in docs/results.md: shuffled secondary rays on the
// Dragon run 1.6-1.9x as fast sorted, the sort included; rays already in pixel order gain nothing
// and pay for the sort, so it is asked for (TraceOptions::reorder), not automatic.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "octrace/backend.h"
#include "octrace/device/query.h"
#include "octrace/device/ray.h"

namespace octrace {

/// Below this many rays a batch is traced as given (the sort would cost more than it saves), and
/// from 2^32 on (the order is kept in 32-bit indices).
constexpr size_t kReorderMin = 4096, kReorderMax = size_t{1} << 32;
inline bool worth_reordering(size_t n) { return n >= kReorderMin && n < kReorderMax; }

/// The order in which to trace `rays`: by the Morton code of the origin within the origins'
/// bounding box (9 bits an axis), then by the direction's octant, stable. Rays with a
/// non-finite origin sort first. n < kReorderMax. order[j] is the index of the j-th ray to trace.
std::vector<uint32_t> coherent_order(const Ray* rays, size_t n);
/// The same with the origins quantized in [lo, hi] rather than in their own bounds: a sample of
/// a batch ordered as within the whole batch (its bounds, origin_bounds()).
std::vector<uint32_t> coherent_order(const Ray* rays, size_t n, const float lo[3], const float hi[3]);
/// The bounds of the finite origins of rays[0, n), axis by axis.
void origin_bounds(const Ray* rays, size_t n, float lo[3], float hi[3]);

/// The traversal a backend runs on rays as given: (rays, hits, n, stats or null, options).
using TraceAsGiven = std::function<void(const Ray*, Hit*, size_t, RayStats*, const TraceOptions&)>;

/// Where `options` asks for reordering and the batch is worth it (worth_reordering), traces the
/// rays in coherent_order() with `trace`, reordering off, puts the answers (and counts) back in
/// the caller's order and returns true; otherwise does nothing and returns false.
bool trace_sorted_if_asked(const Ray* rays, Hit* hits, size_t n, RayStats* stats, const TraceOptions& options, const TraceAsGiven& trace);

}  // namespace octrace
