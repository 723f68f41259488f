// Which rays descend the octree's hierarchy together (tile_descent.h) and which walk it leaf by
// leaf (walk_lanes.h). Both give the same answers; only the time differs. Measured on the Bunny
// (docs/results.md, sixteenth session): a camera's rays, and shadow rays toward a light in
// tiles of their pixels, run faster descending; bounces and random rays, which share no cube
// below the root's, many times slower, and so do shadow rays in rows of pixels, whose tiles
// span a long stretch of the surface.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "octrace/device/ray.h"
#include "ray_grid.h"
#include "ray_sort.h"

namespace octrace {

/// The rays that descend as one tile: an 8x8 tile of a camera's rays in Morton order.
constexpr size_t kTileRays = 64;

/// True when at least three in four tiles of rays[0, n) (kTileRays consecutive rays each) are
/// narrow: their origins within 1/16 of `root_size` of each other on every axis, and the
/// directions of every eighth ray (at unit length, e_k their differences from the first's)
/// within 0.0176 of the first (1 degree), spanning parallelograms e_j x e_k of area at most
/// 2e-4 (the tile's solid angle, about 0.8 degrees squared). Measured on the Bunny and the
/// Dragon: 8x8 tiles of a camera descend faster from 512^2 pixels at 40 degrees up (0.9
/// degrees across) and break even at 256^2 (1.8); rows of 64 pixels at 1024^2 (2.5 degrees
/// long) descend 1.1x as fast on the Bunny but 0.8x on the Dragon, so rows walk; shadow rays
/// toward a light from a tile of pixels are narrow, from a row of 64 they are not (origins
/// 0.08 of the root apart: 1/64 kept the tiles out too, and on the Bunny they descend 1.2x as
/// fast); a hemisphere of rays around one point is not.
inline bool worth_descending(const Ray* rays, size_t n, float root_size) {
  constexpr size_t kStride = 8, kSamples = kTileRays / kStride;
  size_t tiles = 0, narrow = 0;
  for (size_t first = 0; first < n; first += kTileRays, ++tiles) {
    const size_t end = std::min(n, first + kTileRays);
    Vec3 lo = rays[first].org, hi = lo;
    for (size_t i = first + 1; i < end; ++i)
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], rays[i].org[a]), hi[a] = std::max(hi[a], rays[i].org[a]);
    const float near = root_size / 16;
    if (!(hi.x - lo.x <= near && hi.y - lo.y <= near && hi.z - lo.z <= near)) continue;  // NaN is not near
    auto unit = [](Vec3 d) { return d * (1.0f / std::sqrt(dot(d, d))); };
    const Vec3 d0 = unit(rays[first].dir);
    Vec3 e[kSamples];
    size_t k = 0;
    bool alike = true;
    for (size_t i = first + kStride; i < end && alike; i += kStride, ++k) {
      e[k] = unit(rays[i].dir) - d0;
      alike = dot(e[k], e[k]) <= 3.1e-4f;  // NaN is not
      for (size_t j = 0; j < k && alike; ++j) {
        const Vec3 c = cross(e[j], e[k]);
        alike = dot(c, c) <= 4e-8f;  // area <= 2e-4
      }
    }
    narrow += alike;
  }
  return tiles > 0 && 4 * narrow >= 3 * tiles;
}

/// rays[at[j]] for each j: a probe of a batch in another order.
template <class Index>
std::vector<Ray> gathered(const Ray* rays, const std::vector<Index>& at) {
  std::vector<Ray> out(at.size());
  for (size_t j = 0; j < at.size(); ++j) out[j] = rays[at[j]];
  return out;
}

/// The grid of a batch (ray_grid.h) to be traced in its tiles, or none: where its rows do not
/// descend but its tiles do, judged on one chunk of each order, of kProbe rays, from the
/// middle of the batch. A batch already in tiles keeps its order (Morton order's steps can
/// look like rows of 128), and so does an image whose tiles would walk too (128^2 pixels).
inline RayGrid grid_worth_tiling(const Ray* rays, size_t n, float root_size) {
  constexpr size_t kProbe = 1024;
  const RayGrid grid = find_grid(rays, n, root_size);
  if (!grid.width || n < kProbe) return {};
  const size_t from = (n - kProbe) / 2 / kTileRays * kTileRays;
  if (worth_descending(rays + from, kProbe, root_size)) return {};
  std::vector<size_t> at(kProbe);  // (on the heap: a caller's thread may have a small stack)
  tiled_indices(grid, from, kProbe, at.data());
  return worth_descending(gathered(rays, at).data(), kProbe, root_size) ? grid : RayGrid{};
}

/// True where a batch in no order that descends would descend sorted by origin (ray_sort.h):
/// shadow rays toward a light, one per hit pixel in the image's rows, whose 64 consecutive rays
/// spread along a row but whose neighbours in space share a tile's narrow frustum. Judged on
/// one chunk of kProbe rays from the middle of the batch, as given and sorted as the whole batch
/// would sort them (in the batch's bounds: the probe's own, a strip of a few rows, would stretch
/// its cells along the strip); where a probe, sparser than the batch, sorts into narrow tiles,
/// the batch does. The sort of the whole batch (sorting, tracing, putting back) then costs less
/// than the walk it saves (docs/results.md, seventeenth session). Bounces and random rays stay
/// wide sorted, and a camera's rays share one origin, which sorting does not reorder.
inline bool worth_sorting(const Ray* rays, size_t n, float root_size) {
  constexpr size_t kProbe = 4096;
  if (!worth_reordering(n) || n < kProbe) return false;
  const Ray* probe = rays + (n - kProbe) / 2 / kTileRays * kTileRays;
  if (worth_descending(probe, kProbe, root_size)) return false;
  float lo[3], hi[3];
  origin_bounds(rays, n, lo, hi);
  return worth_descending(gathered(probe, coherent_order(probe, kProbe, lo, hi)).data(), kProbe, root_size);
}

}  // namespace octrace
