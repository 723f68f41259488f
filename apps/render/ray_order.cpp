#include "ray_order.h"

#include <algorithm>
#include <numeric>

namespace octrace {

namespace {

/// Spreads the low 16 bits of x to the even bits.
uint64_t spread(uint32_t x) {
  uint64_t v = x & 0xFFFFu;
  v = (v | v << 8) & 0x00FF00FFu;
  v = (v | v << 4) & 0x0F0F0F0Fu;
  v = (v | v << 2) & 0x33333333u;
  v = (v | v << 1) & 0x55555555u;
  return v;
}

}  // namespace

std::vector<uint32_t> morton_order(const std::vector<uint32_t>& pixel, uint32_t width) {
  std::vector<uint64_t> key(pixel.size());
  for (size_t i = 0; i < pixel.size(); ++i) key[i] = spread(pixel[i] % width) | spread(pixel[i] / width) << 1;  // images are at most 16384 wide
  std::vector<uint32_t> order(pixel.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key[a] < key[b]; });
  return order;
}

}  // namespace octrace
