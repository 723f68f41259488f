// Exact triangle/box overlap by the separating axis theorem: Akenine-Möller, "Fast 3D
// Triangle-Box Overlap Testing", JGT 6(1), 2001 -- 13 axes: the box's 3, the triangle's normal
// and the 9 cross products of their edges. Evaluated in double on a box padded by `pad`.
#pragma once
#include <algorithm>
#include <cmath>

#include "cpu/clones.h"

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

/// overlaps_box for the 8 children of one cell at once, as the subdivision asks it (§2.2). The
/// 13 axes do not depend on the child, and neither do the triangle's projections relative to the
/// parent's center: a child's center only shifts each projection by q (A_x s_x + A_y s_y + A_z s_z),
/// where q is a quarter of the parent's side and s its octant's signs. So the axes, projections and
/// radii are computed once per triangle and each child costs 20 comparisons. The box axes are
/// left to the caller, which decides them on bounding boxes. The arithmetic differs from
/// overlaps_box's by a few double roundings (1e-16 in root units) at the padded boundary, far
/// inside the pad itself (kOverlapPad = 2^-18).
class ChildSeparation {
 public:
  /// `tri` in the local frame, `parent_center` the split point, `half` a child's padded
  /// half side.
  OCTRACE_CLONE_INLINE ChildSeparation(const TriangleD& tri, const double parent_center[3], double half) {
    double w[3][3];
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) w[k][a] = tri.v[k][a] - parent_center[a];
    const double e[3][3] = {{w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]},
                            {w[2][0] - w[1][0], w[2][1] - w[1][1], w[2][2] - w[1][2]},
                            {w[0][0] - w[2][0], w[0][1] - w[2][1], w[0][2] - w[2][2]}};
    auto add = [&](double x, double y, double z) {
      double* axis = axes_[count_];
      axis[0] = x, axis[1] = y, axis[2] = z;
      lo_[count_] = hi_[count_] = x * w[0][0] + y * w[0][1] + z * w[0][2];
      for (int k = 1; k < 3; ++k) {
        const double p = x * w[k][0] + y * w[k][1] + z * w[k][2];
        lo_[count_] = std::min(lo_[count_], p);
        hi_[count_] = std::max(hi_[count_], p);
      }
      radius_[count_] = half * (std::fabs(x) + std::fabs(y) + std::fabs(z));
      ++count_;
    };
    // The triangle's plane, then each edge crossed with the box's axes (a zero axis separates
    // nothing: its radius and projections are all 0).
    add(e[0][1] * e[1][2] - e[0][2] * e[1][1], e[0][2] * e[1][0] - e[0][0] * e[1][2], e[0][0] * e[1][1] - e[0][1] * e[1][0]);
    for (const auto& edge : e) {
      add(0, -edge[2], edge[1]);
      add(edge[2], 0, -edge[0]);
      add(-edge[1], edge[0], 0);
    }
  }

  /// Whether one of the 10 axes separates the triangle from child `c` (Morton order: bit 0 is
  /// x's high half), whose center lies `quarter` from the parent's on each axis.
  OCTRACE_CLONE_INLINE bool separated(int c, double quarter) const {
    const double s[3] = {c & 1 ? quarter : -quarter, c & 2 ? quarter : -quarter, c & 4 ? quarter : -quarter};
    for (int i = 0; i < count_; ++i) {
      const double shift = axes_[i][0] * s[0] + axes_[i][1] * s[1] + axes_[i][2] * s[2];
      if (lo_[i] - shift > radius_[i] || hi_[i] - shift < -radius_[i]) return true;
    }
    return false;
  }

 private:
  double axes_[10][3], lo_[10], hi_[10], radius_[10];
  int count_ = 0;
};

}  // namespace octrace
