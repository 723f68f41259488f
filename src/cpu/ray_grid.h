// Batches that are an image's rays in row-major order (a camera's, as Open3D's
// create_rays_pinhole and most renderers lay them out; a scan's, row by row) descend the
// octree fastest in 8x8 tiles (tile_descent.h), where a row of 64 pixels walks (coherence.h:
// too long a frustum). A stream API reorders such a batch itself (issue 12: "the octree may tile
// or sort a batch itself"); here the grid is recognized from the rays alone and its tiles are
// gathered chunk by chunk, without a sort: a chunk's rays are copied into its tiles' order,
// traced, and their answers put back. Any order gives the same answers, so a grid recognized
// wrongly costs only the copies.
#pragma once

#include <cstddef>

#include "octrace/device/ray.h"

namespace octrace {

/// `rows` full rows of `width` rays each, row-major, at the front of a batch; the rays after
/// them (fewer than a row) are not part of it. width = 0: the batch is no grid.
struct RayGrid {
  size_t width = 0;
  size_t rows = 0;
};

/// The grid rays[0, n) lie in, recognized from their steps: consecutive rays (origin over
/// `root_size`, unit direction) a like step apart within a row, and a jump at least four
/// times the steps before it at each row's end, recurring every `width` rays. A width from 8
/// up, and at least 8 rows; otherwise, or where rays are invalid, width 0.
RayGrid find_grid(const Ray* rays, size_t n, float root_size);

/// out[k] = the index of the ray at position begin + k of the grid's tiled order, k < n: bands
/// of 8 rows, each cut into tiles of 8 columns left to right (the last band and column may be
/// narrower), a full 8x8 tile in Morton order (its 8 consecutive rays a 4x2 block, ray_order.h),
/// a partial one row by row; the rays after the grid where they are. A permutation of the batch.
void tiled_indices(const RayGrid& grid, size_t begin, size_t n, size_t* out);

}  // namespace octrace
