// Rays and hits in the layout of the `.npy` interface (DEVELOPERS.md): a ray is
// `ox oy oz tmin dx dy dz tmax` (32 bytes), a hit is `t prim u v` (16 bytes).
#pragma once
#include <cstdint>

#include "config.h"
#include "vec.h"

namespace octrace {

struct Ray {
  Vec3 org;
  float tmin;
  Vec3 dir;  ///< need not be unit length; t is measured in units of |dir|
  float tmax;
};
static_assert(sizeof(Ray) == 32, "Ray must match the (N,8) float32 .npy layout");

constexpr float kInf = __builtin_huge_valf();

struct Hit {
  float t = kInf;    ///< ray parameter of the hit, +inf on a miss
  int32_t prim = -1; ///< index of the triangle in the input mesh, -1 on a miss
  float u = 0.0f;    ///< barycentric weight of vertex 1: p = (1-u-v) v0 + u v1 + v v2
  float v = 0.0f;    ///< barycentric weight of vertex 2 (u, v >= -1e-7: edges are inclusive)
  OCTRACE_HD bool hit() const { return prim >= 0; }
};
static_assert(sizeof(Hit) == 16, "Hit must match the structured .npy layout");

/// Tie rule shared by every backend and the brute force: the smallest t wins and, at equal t
/// (a ray through an edge shared by two triangles), the smaller triangle index. This makes the
/// answer independent of the order in which a structure happens to test triangles.
OCTRACE_HD inline bool closer(float t, int32_t prim, const Hit& h) {
  return t < h.t || (t == h.t && static_cast<uint32_t>(prim) < static_cast<uint32_t>(h.prim));
}

/// A ray is traced only when its origin and direction are finite, the direction is not zero
/// and tmin <= tmax (tmin finite, tmax may be +inf). Any other ray is a documented miss.
OCTRACE_HD inline bool is_valid(const Ray& r) {
  const bool dir_nonzero = r.dir.x != 0.0f || r.dir.y != 0.0f || r.dir.z != 0.0f;
  return is_finite(r.org) && is_finite(r.dir) && dir_nonzero && is_finite_f(r.tmin) &&
         r.tmin <= r.tmax;  // false when tmax is NaN
}

}  // namespace octrace
