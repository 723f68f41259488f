// Turning hits into pictures: flat shading (paper Figure 5) and the heat map of leaves visited
// per ray (Figure 6).
#pragma once
#include <vector>

#include "../io/image.h"
#include "octrace/device/query.h"
#include "octrace/octree.h"

namespace octrace {

/// Face normals by triangle index, gathered from the octree's own triangle references (so a
/// scene loaded from an .oct file needs no mesh).
std::vector<Vec3> face_normals(const Octree& octree);

io::Image shade_flat(const std::vector<Ray>& rays, const std::vector<Hit>& hits, const std::vector<Vec3>& normals,
                     uint32_t width, uint32_t height);

/// Colors each pixel by the leaves its ray visited, 0 to `scale` on a black-purple-orange-
/// yellow ramp.
io::Image shade_cells(const std::vector<RayStats>& stats, float scale, uint32_t width, uint32_t height);

}  // namespace octrace
