// The point on the surface nearest to each query point (Open3D's compute_closest_points): a
// depth-first search of the BVH, nearer child first, that passes over every box farther than
// the nearest triangle found so far. (Not the octree: its leaves fill space, and a point in
// the open had to visit every small empty leaf inside the ball that reaches the surface, five
// to six times Open3D's time; a BVH's boxes hug the triangles.)
#pragma once
#include <cstddef>
#include <cstdint>

#include "octrace/bvh.h"

namespace octrace {

/// The nearest point of one triangle, in double from its float vertices.
struct PointOnTriangle {
  double d2 = __builtin_huge_val();  ///< squared distance from the query point
  double q[3] = {0, 0, 0};           ///< the point
  double u = 0, v = 0;               ///< its barycentric weights of the second and third vertices
};

/// The nearest point of `t` to `p`: inside the triangle, its projection onto the plane; else,
/// or for a triangle with no area to speak of (sin^2 of its angle at v0 below 1e-12), the
/// nearest point of its three edges (ties to the first of v0v1, v1v2, v2v0).
PointOnTriangle closest_on_triangle(const double p[3], const Triangle& t);

/// The nearest surface point of a query point: the triangle (its index in the BVH's mesh,
/// -1 when there is none or the point is NaN or infinite) and the point on it.
struct ClosestPoint {
  PointOnTriangle at;
  int32_t prim = -1;
  /// Takes triangle `prim`'s nearest point where it is nearer, or as near and of a smaller
  /// index: the tie rule that makes the answer independent of the search order.
  void consider(const PointOnTriangle& c, int32_t triangle) {
    if (c.d2 < at.d2 || (c.d2 == at.d2 && triangle < prim)) at = c, prim = triangle;
  }
};

/// The closest point of each of `n` points (x y z floats), on every core. Ties between
/// triangles go to the smaller index, so the answer is the brute force's over every triangle,
/// whatever the order the boxes are searched in.
void closest_points(const Bvh& bvh, const float* points, size_t n, ClosestPoint* out, unsigned threads = 0);

}  // namespace octrace
