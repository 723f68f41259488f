// A batch recognized as an image's rows (src/cpu/ray_grid.h) and its tiled order: a
// permutation whose full tiles are 8x8 squares, 8 consecutive rays a 4x2 block; cameras of
// every shape recognized with their width, orthographic grids too; random rays, rays in tiles
// already and invalid rays not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "cpu/coherence.h"
#include "cpu/ray_grid.h"
#include "render/camera.h"
#include "render/ray_order.h"

namespace octrace {
namespace {

Camera camera(uint32_t width, uint32_t height, float fov) {
  Camera c;
  c.eye = {0.3f, 0.2f, 3.0f};
  c.target = {0.5f, 0.5f, 0.5f};
  c.width = width, c.height = height, c.fov_degrees = fov;
  return c;
}

TEST(RayGrid, TiledOrderIsAPermutationOfSquareTiles) {
  const size_t shapes[][3] = {{8, 8, 0}, {13, 9, 5}, {64, 64, 0}, {1000, 750, 17}, {17, 23, 16}};
  for (const auto& s : shapes) {
    const RayGrid g{s[0], s[1]};
    const size_t n = s[0] * s[1] + s[2];
    std::vector<size_t> at(n);
    tiled_indices(g, 0, n, at.data());
    for (size_t begin = 0, step = 1; begin < n; begin += step, step = step % 97 + 13) {  // any piece alike
      std::vector<size_t> piece(std::min(step, n - begin));
      tiled_indices(g, begin, piece.size(), piece.data());
      for (size_t k = 0; k < piece.size(); ++k) ASSERT_EQ(piece[k], at[begin + k]) << begin + k;
    }
    std::vector<size_t> sorted = at;
    std::sort(sorted.begin(), sorted.end());
    for (size_t j = 0; j < n; ++j) ASSERT_EQ(sorted[j], j) << s[0] << "x" << s[1] << "+" << s[2];
    for (size_t j = g.width * g.rows; j < n; ++j) EXPECT_EQ(at[j], j);  // the rest where it was
    // Bands of 8 rows, tiles of 8 columns: every block of 64 positions in a full band is one
    // tile, and every 8 of a full tile a 4x2 block.
    for (size_t band = 0; band < g.rows / 8; ++band)
      for (size_t tile = 0; tile < g.width / 8; ++tile)
        for (size_t block = 0; block < 8; ++block) {
          size_t x0 = g.width, y0 = g.rows, x1 = 0, y1 = 0;
          for (size_t k = 0; k < 8; ++k) {
            const size_t i = at[band * 8 * g.width + tile * 64 + block * 8 + k];
            x0 = std::min(x0, i % g.width), x1 = std::max(x1, i % g.width);
            y0 = std::min(y0, i / g.width), y1 = std::max(y1, i / g.width);
          }
          EXPECT_EQ(x1 - x0, 3u);
          EXPECT_EQ(y1 - y0, 1u);
          EXPECT_EQ(y0 / 8, band);
          EXPECT_EQ(x0 / 8, tile);
        }
  }
}

TEST(RayGrid, CamerasAreRecognizedWithTheirWidth) {
  const uint32_t shapes[][2] = {{1024, 40}, {1000, 75}, {64, 48}, {333, 200}, {8, 8}, {9, 40}};
  for (float fov : {40.0f, 90.0f, 150.0f})
    for (const auto& s : shapes) {
      std::vector<Ray> rays = primary_rays(camera(s[0], s[1], fov));
      RayGrid g = find_grid(rays.data(), rays.size(), 1.0f);
      EXPECT_EQ(g.width, s[0]) << s[0] << "x" << s[1] << " at " << fov;
      EXPECT_EQ(g.rows, s[1]) << s[0] << "x" << s[1] << " at " << fov;
      rays.resize(rays.size() + 5, rays[0]);  // a few more rays after the image
      g = find_grid(rays.data(), rays.size(), 1.0f);
      EXPECT_EQ(g.width, s[0]);
      EXPECT_EQ(g.rows, s[1]);
    }
  // An orthographic camera: one direction, origins on a grid.
  std::vector<Ray> ortho;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 30; ++x) ortho.push_back({{0.01f * x, 0.01f * y, 2.0f}, 0.0f, {0.0f, 0.0f, -1.0f}, kInf});
  const RayGrid g = find_grid(ortho.data(), ortho.size(), 1.0f);
  EXPECT_EQ(g.width, 30u);
  EXPECT_EQ(g.rows, 40u);
}

TEST(RayGrid, OtherBatchesAreNoGrid) {
  std::mt19937 rng(70);
  std::normal_distribution<float> normal;
  std::vector<Ray> random(20000);
  for (Ray& r : random) r = {{normal(rng), normal(rng), normal(rng)}, 0.0f, {normal(rng), normal(rng), normal(rng)}, kInf};
  EXPECT_EQ(find_grid(random.data(), random.size(), 1.0f).width, 0u);
  const std::vector<Ray> rows = primary_rays(camera(640, 480, 40.0f));
  std::vector<Ray> broken = rows;
  broken[3].dir.y = std::nanf("");
  EXPECT_EQ(find_grid(broken.data(), broken.size(), 1.0f).width, 0u);
  EXPECT_EQ(find_grid(rows.data(), 63, 1.0f).width, 0u);  // fewer than a tile
  EXPECT_EQ(find_grid(rows.data(), 7 * 640, 1.0f).width, 0u);  // fewer than 8 rows
  std::vector<Ray> same(4096, rows[0]);  // one ray many times: no steps
  EXPECT_EQ(find_grid(same.data(), same.size(), 1.0f).width, 0u);
}

// The choice trace() makes: a camera's rows of 1024 pixels (as narrow as 1024^2 at 40 degrees)
// are traced in tiles; its rays in Morton order already keep their order, and so do the rows of
// a small image, whose tiles walk.
TEST(RayGrid, WhichGridsAreTiled) {
  const std::vector<Ray> rows = primary_rays(camera(1024, 128, 5.0f));
  const RayGrid g = grid_worth_tiling(rows.data(), rows.size(), 1.0f);
  EXPECT_EQ(g.width, 1024u);
  std::vector<uint32_t> pixel(rows.size());
  std::iota(pixel.begin(), pixel.end(), 0u);
  const std::vector<Ray> tiles = permuted(rows, morton_order(pixel, 1024));
  EXPECT_EQ(grid_worth_tiling(tiles.data(), tiles.size(), 1.0f).width, 0u);
  const std::vector<Ray> small = primary_rays(camera(128, 128, 40.0f));
  EXPECT_EQ(grid_worth_tiling(small.data(), small.size(), 1.0f).width, 0u);
}

}  // namespace
}  // namespace octrace
