// Which rays descend the octree's hierarchy together (tile_descent.h) and which walk it leaf by
// leaf (walk_lanes.h). Both give the same answers; only the time differs. Measured on the Bunny
// (docs/results.md, sixteenth session): a camera's rays in tiles or rows run faster descending,
// secondary and random rays, which share no cube below the root's, about half as fast.
#pragma once

#include <cstddef>

#include "octrace/device/ray.h"

namespace octrace {

/// True when at least three in four pairs of consecutive rays of rays[0, n) (every seventh
/// pair: the choice needs no more) leave the same point in directions within about 2.6 degrees
/// of each other: a camera's rays in tiles or rows (and a jump at the end of each row), not
/// the rays of a hemisphere around a point.
inline bool from_one_viewpoint(const Ray* rays, size_t n) {
  constexpr size_t kStride = 7;
  size_t alike = 0, pairs = 0;
  for (size_t i = 1; i < n; i += kStride, ++pairs) {
    const Ray& a = rays[i - 1];
    const Ray& b = rays[i];
    const float dot = a.dir.x * b.dir.x + a.dir.y * b.dir.y + a.dir.z * b.dir.z;
    const float aa = a.dir.x * a.dir.x + a.dir.y * a.dir.y + a.dir.z * a.dir.z;
    const float bb = b.dir.x * b.dir.x + b.dir.y * b.dir.y + b.dir.z * b.dir.z;
    const bool same_origin = a.org.x == b.org.x && a.org.y == b.org.y && a.org.z == b.org.z;
    alike += same_origin && dot > 0.0f && dot * dot >= 0.998f * (aa * bb);  // cos >= 0.999; NaN is not
  }
  return pairs > 0 && 4 * alike >= 3 * pairs;
}

}  // namespace octrace
