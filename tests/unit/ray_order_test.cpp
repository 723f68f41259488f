// Morton order of image rays: any 4^k consecutive rays of a full image are a 2^k x 2^k square.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "render/ray_order.h"

namespace octrace {
namespace {

TEST(RayOrder, MortonOrderTilesTheImage) {
  const uint32_t w = 16, h = 8;
  std::vector<uint32_t> pixel(w * h);
  std::iota(pixel.begin(), pixel.end(), 0u);
  const std::vector<uint32_t> order = morton_order(pixel, w);
  std::vector<uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, pixel);  // a permutation
  EXPECT_EQ(std::vector<uint32_t>(order.begin(), order.begin() + 4), (std::vector<uint32_t>{0, 1, 16, 17}));
  for (size_t tile = 0; tile < order.size() / 64; ++tile) {  // each 64 consecutive rays: one 8x8 tile
    uint32_t x0 = w, y0 = h, x1 = 0, y1 = 0;
    for (size_t j = 64 * tile; j < 64 * (tile + 1); ++j) {
      x0 = std::min(x0, order[j] % w), x1 = std::max(x1, order[j] % w);
      y0 = std::min(y0, order[j] / w), y1 = std::max(y1, order[j] / w);
    }
    EXPECT_EQ(x1 - x0, 7u);
    EXPECT_EQ(y1 - y0, 7u);
  }
}

TEST(RayOrder, PermutedAndBackIsTheIdentity) {
  const std::vector<uint32_t> pixel = {5, 3, 3, 0, 9};  // secondary rays: some pixels twice, some not at all
  const std::vector<uint32_t> order = morton_order(pixel, 4);
  EXPECT_EQ(order, (std::vector<uint32_t>{3, 0, 1, 2, 4}));  // (0,0) (1,1) (3,0) (3,0) (1,2): Morton codes 0 3 5 5 9, ties in order
  const std::vector<int> items = {10, 11, 12, 13, 14};
  EXPECT_EQ(unpermuted(permuted(items, order), order), items);
}

}  // namespace
}  // namespace octrace
