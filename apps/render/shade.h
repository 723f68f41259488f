// Turning hits into pictures: flat shading (paper Figure 5) and the heat map of leaves visited
// per ray (Figure 6).
#pragma once
#include <string>
#include <vector>

#include "image.h"
#include "octrace/device/query.h"
#include "octrace/octree.h"

namespace octrace {

io::Image shade_flat(const std::vector<Ray>& rays, const std::vector<Hit>& hits, const std::vector<Vec3>& normals,
                     uint32_t width, uint32_t height);

/// Colors each pixel by the leaves its ray visited, 0 to `scale` on a black-purple-orange-
/// yellow ramp, with a legend of the ramp along the bottom when the image is wide enough.
io::Image shade_cells(const std::vector<RayStats>& stats, float scale, uint32_t width, uint32_t height, const std::string& what = "leaves per ray");

/// The distance to the hit (t |d|), near bright and far dark between the 1st and 99th
/// percentiles of the frame's distances; misses black. `range`, when given, receives them.
io::Image shade_depth(const std::vector<Ray>& rays, const std::vector<Hit>& hits, uint32_t width, uint32_t height, float range[2] = nullptr);

/// The hit triangle's unit geometric normal as a color, (n + 1) / 2; misses black.
io::Image shade_normal(const std::vector<Hit>& hits, const std::vector<Vec3>& normals, uint32_t width, uint32_t height);

}  // namespace octrace
