// Exact triangle/box overlap by the separating axis theorem: Akenine-Möller, "Fast 3D
// Triangle-Box Overlap Testing", JGT 6(1), 2001 -- 13 axes: the box's 3, the triangle's normal
// and the 9 cross products of their edges. Evaluated in double on a box padded by `pad`.
#pragma once
#include <algorithm>
#include <cmath>

namespace octrace {

struct TriangleD {
  double v[3][3];  ///< vertices in the octree's local frame
};

inline bool overlaps_box(const TriangleD& tri, const double center[3], double half) {
  double v[3][3];
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a) v[k][a] = tri.v[k][a] - center[a];
  // The box's own axes: bounding boxes overlap.
  for (int a = 0; a < 3; ++a) {
    const double lo = std::min({v[0][a], v[1][a], v[2][a]}), hi = std::max({v[0][a], v[1][a], v[2][a]});
    if (lo > half || hi < -half) return false;
  }
  const double e[3][3] = {{v[1][0] - v[0][0], v[1][1] - v[0][1], v[1][2] - v[0][2]},
                          {v[2][0] - v[1][0], v[2][1] - v[1][1], v[2][2] - v[1][2]},
                          {v[0][0] - v[2][0], v[0][1] - v[2][1], v[0][2] - v[2][2]}};
  auto separated = [&](const double axis[3]) {
    const double r = half * (std::fabs(axis[0]) + std::fabs(axis[1]) + std::fabs(axis[2]));
    double lo = 1e300, hi = -1e300;
    for (int k = 0; k < 3; ++k) {
      const double p = axis[0] * v[k][0] + axis[1] * v[k][1] + axis[2] * v[k][2];
      lo = std::min(lo, p);
      hi = std::max(hi, p);
    }
    return lo > r || hi < -r;
  };
  // The triangle's plane.
  const double n[3] = {e[0][1] * e[1][2] - e[0][2] * e[1][1], e[0][2] * e[1][0] - e[0][0] * e[1][2],
                       e[0][0] * e[1][1] - e[0][1] * e[1][0]};
  if (separated(n)) return false;
  // Edge x box-axis cross products (a zero axis separates nothing: r = 0 and all p = 0).
  for (const auto& edge : e) {
    const double axes[3][3] = {{0, -edge[2], edge[1]}, {edge[2], 0, -edge[0]}, {-edge[1], edge[0], 0}};
    for (const auto& axis : axes)
      if (separated(axis)) return false;
  }
  return true;
}

}  // namespace octrace
