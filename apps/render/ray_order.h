// Orders in which a batch of image rays can be handed to an accelerator. A packet or stream
// tracer shares work between consecutive rays, so it is fastest when they are neighbors in the
// image: Embree's documentation asks for tiles. Morton order of the pixels gives every tile
// size at once: any 4^k consecutive rays of a full image are a 2^k x 2^k square (4: 2x2,
// 8: 4x2, 16: 4x4, 64: an 8x8 tile).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace octrace {

/// The positions of `pixel` (row-major pixel indices of an image `width` wide, one per ray)
/// sorted by the Morton code of the pixel, stably: ordered[j] = rays[order[j]].
std::vector<uint32_t> morton_order(const std::vector<uint32_t>& pixel, uint32_t width);

/// items[order[j]] for each j.
template <class T>
std::vector<T> permuted(const std::vector<T>& items, const std::vector<uint32_t>& order) {
  std::vector<T> out(order.size());
  for (size_t j = 0; j < order.size(); ++j) out[j] = items[order[j]];
  return out;
}

/// The inverse of permuted(): out[order[j]] = items[j].
template <class T>
std::vector<T> unpermuted(const std::vector<T>& items, const std::vector<uint32_t>& order) {
  std::vector<T> out(order.size());
  for (size_t j = 0; j < order.size(); ++j) out[order[j]] = items[j];
  return out;
}

}  // namespace octrace
