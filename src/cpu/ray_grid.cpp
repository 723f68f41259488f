#include "ray_grid.h"

#include <algorithm>
#include <cmath>

namespace octrace {

namespace {

constexpr size_t kSide = 8;                 // a tile's side (kTileRays = 8 x 8, coherence.h)
constexpr size_t kWidest = size_t{1} << 16;  // widths searched: images are at most 16384 wide, scans wider
/// A row's end: the step to the next row's first ray is about as long as the row (at least 8
/// steps for 8 rays a row, more slanted), and a camera's steps change slowly along a row
/// (by cos^2 of the angle from its axis between neighbours).
constexpr float kJump = 4.0f;

/// How far apart two rays are: their origins (over the root's size) and unit directions, in
/// L1. NaN where either is invalid.
float distance(const Ray& a, const Ray& b, float inv_root) {
  auto unit = [](Vec3 d) { return d * (1.0f / std::sqrt(dot(d, d))); };
  const Vec3 o = (a.org - b.org) * inv_root, d = unit(a.dir) - unit(b.dir);
  return std::fabs(o.x) + std::fabs(o.y) + std::fabs(o.z) + std::fabs(d.x) + std::fabs(d.y) + std::fabs(d.z);
}

}  // namespace

RayGrid find_grid(const Ray* rays, size_t n, float root_size) {
  if (n < kSide * kSide || !(root_size > 0.0f)) return {};
  const float inv_root = 1.0f / root_size;
  auto step = [&](size_t i) { return distance(rays[i], rays[i + 1], inv_root); };
  // The step from ray i to ray i + 1 jumps: longer than kJump times either step before it
  // (two, so that rays given twice each, steps of 0 and s in turn, show no end). NaN: no.
  auto row_end = [&](size_t i) { return step(i) > kJump * std::max(step(i - 1), step(i - 2)); };
  size_t width = 0;
  for (size_t i = 0, widest = std::min(n / kSide, kWidest); i < widest && !width; ++i) {
    if (!std::isfinite(step(i))) return {};  // invalid rays: taken as given
    if (i + 1 >= kSide && row_end(i)) width = i + 1;
  }
  if (!width) return {};
  const size_t rows = n / width;
  // The same end at every row's end and nowhere in the middle of a row: rows 1 to 7 and two
  // far down the batch (the chunks' own test, coherence.h, judges the tiles themselves).
  const size_t sampled[] = {1, 2, 3, 4, 5, 6, 7, rows / 2, rows - 1};
  for (size_t r : sampled)
    if (!row_end(r * width - 1) || row_end(r * width - 1 - width / 2)) return {};
  return {width, rows};
}

void tiled_indices(const RayGrid& grid, size_t begin, size_t n, size_t* out) {
  const size_t w = grid.width, h = grid.rows, cells = w * h;
  // Where position `begin` lies: its band, its tile in the band, its place in the tile; then
  // one step at a time (no division per ray).
  size_t band = 0, column = 0, m = 0, band_rows = 0, tile_columns = 0;
  auto enter = [&](size_t j) {
    band = j / (kSide * w);
    band_rows = std::min(kSide, h - band * kSide);
    const size_t in_band = j - band * kSide * w;
    column = in_band / (kSide * band_rows);
    m = in_band - column * kSide * band_rows;
    tile_columns = std::min(kSide, w - column * kSide);
  };
  if (begin < cells) enter(begin);
  for (size_t j = begin; j < begin + n; ++j) {
    if (j >= cells) {
      out[j - begin] = j;  // the rest where it was
      continue;
    }
    size_t x, y;
    if (band_rows == kSide && tile_columns == kSide) {  // Morton: x in bits 0, 2, 4 of m, y in 1, 3, 5
      x = (m & 1) | (m >> 1 & 2) | (m >> 2 & 4);
      y = (m >> 1 & 1) | (m >> 2 & 2) | (m >> 3 & 4);
    } else {
      y = m / tile_columns;
      x = m % tile_columns;
    }
    out[j - begin] = (band * kSide + y) * w + column * kSide + x;
    if (++m == band_rows * tile_columns && j + 1 < cells) enter(j + 1);  // the next tile
  }
}

}  // namespace octrace
